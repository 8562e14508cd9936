"""The piecewise regular curve complex (PRCC, Definition 1 of Pav & Walkington).

Points, and non-closed curves meeting only at endpoints, with the regions on either side of
each curve.  Every constructor validates (see :mod:`cad_cornerlop.prcc.validate`); regions
are the faces of the curve arrangement (see :mod:`cad_cornerlop.prcc.regions`).
"""

from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from . import regions as _reg
from . import validate as _val
from ..curves import CircleArc, EllipseArc, Line, pack_curves
from ..curves.arc import fill_bboxes
from ..curves._many import pack, packable, points_at
from ..errors import GeometryError, InputError

#: Default snapping / validation tolerance, relative to the model size.
TOL_REL = 1e-9


class PackedPRCC(NamedTuple):
    """The PRCC as plain arrays for the refinement kernel (nc curves, n points)."""

    points: np.ndarray  # (n, 2) float64
    ends: np.ndarray  # (nc, 2) int64 point ids of P(t0), P(t1)
    left: np.ndarray  # (nc,) int64 region left of each curve, -1 outside
    right: np.ndarray  # (nc,) int64 region right of each curve, -1 outside
    kind: np.ndarray  # (nc,) int64 curve kinds (curves/_eval.py)
    off: np.ndarray  # (nc+1,) int64 record offsets into data
    data: np.ndarray  # (L,) float64 curve records
    t0: np.ndarray  # (nc,) float64 parameter interval start
    t1: np.ndarray  # (nc,) float64 parameter interval end
    source: np.ndarray  # (nc,) int64 input / CAD edge id
    max_length: np.ndarray  # (nc,) float64 largest allowed subcurve length, inf = none


class PRCC:
    """A validated curve complex with regions.

    Attributes
    ----------
    points : (n, 2) float64
        Input points: curve endpoints and isolated points.
    curves : list of Curve
    ends : (nc, 2) int64
        Point ids of each curve's ``P(t0)`` and ``P(t1)``.
    left, right : (nc,) int64
        Region on the left / right of each curve w.r.t. increasing parameter; -1 = outside.
    region_names : list of str
    region_max_area : (R,) float64
        Area bound per region (inf = none).
    source : (nc,) int64
        Input / CAD edge each curve came from (pieces of a split curve keep it).
    source_names : dict of int to str
    curve_max_length : (nc,) float64
        Length bound per curve (inf = none).
    tol : float
        Snapping and validation tolerance (default ``1e-9 * size``).

    Use the constructors :meth:`from_faces`, :meth:`from_curves`, :meth:`from_shapely`,
    :meth:`from_poly`; ``PRCC(points, curves, ends, left, right, ...)`` takes the arrays as
    they are and validates them.

    Examples
    --------
    >>> import shapely
    >>> c = PRCC.from_shapely(shapely.box(0, 0, 2, 1).difference(shapely.box(0.5, 0.25, 1, 0.75)))
    >>> len(c.points), len(c.curves), c.region_names
    (8, 8, ['region0'])
    >>> c.region_at([(0.1, 0.1), (0.7, 0.5), (3, 3)]).tolist()
    [0, -1, -1]
    """

    def __init__(self, points, curves, ends, left=None, right=None, *, region_names=None,
                 region_max_area=None, source=None, source_names=None, curve_max_length=None,
                 tol=None, validate=True):
        self.points = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))
        self.curves = list(curves)
        nc = len(self.curves)
        self.ends = np.asarray(ends, dtype=np.int64).reshape(nc, 2)
        self.left = np.full(nc, -1, np.int64) if left is None else np.asarray(left, np.int64).reshape(nc)
        self.right = np.full(nc, -1, np.int64) if right is None else np.asarray(right, np.int64).reshape(nc)
        nr = int(max(self.left.max(initial=-1), self.right.max(initial=-1))) + 1
        names = [f"region{r}" for r in range(nr)] if region_names is None else [str(n) for n in region_names]
        self.region_names = names
        self.region_max_area = (np.full(len(names), np.inf) if region_max_area is None
                                else np.asarray(region_max_area, np.float64).reshape(len(names)))
        self.source = np.arange(nc, dtype=np.int64) if source is None else np.asarray(source, np.int64).reshape(nc)
        self.source_names = dict(source_names or {})
        self.curve_max_length = (np.full(nc, np.inf) if curve_max_length is None
                                 else np.asarray(curve_max_length, np.float64).reshape(nc))
        self._is_line = np.array([isinstance(c, Line) for c in self.curves], dtype=bool)
        self._polys = None
        self._faces = None
        self.tol = TOL_REL * self.size if tol is None else float(tol)
        if validate:
            self.validate()

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_faces(cls, faces, *, sources=None, region_names=None, region_max_area=None,
                   source_names=None, points=(), tol=None):
        """Build from faces, each a list of loops (outer first, then holes) of curves in order.

        Parameters
        ----------
        faces : list of list of list of Curve
            ``faces[f][l]`` is loop ``l`` of face ``f``; consecutive curves share endpoints, each
            curve may run either way.  A curve on two faces (the same object, or the same
            endpoints and the same point halfway) becomes one curve with a face on each side.
        sources : nested like ``faces`` of int, optional
            CAD edge id of each curve (default: the distinct curve's index).
        region_names : list of str, optional
            One per face (default ``"region<f>"``).
        region_max_area : sequence of float, optional
            One per face (inf = none).
        points : (k, 2) array_like
            Extra isolated points.
        tol : float, optional
            Snapping tolerance (default ``1e-9`` of the model size).

        Examples
        --------
        >>> from cad_cornerlop.curves import Line
        >>> sq = [(0, 0), (1, 0), (1, 1), (0, 1)]
        >>> loop = [Line(sq[i], sq[(i + 1) % 4]) for i in range(4)]
        >>> PRCC.from_faces([[loop]]).left.tolist()
        [0, 0, 0, 0]
        """
        occ = [(f, l, k, c) for f, loops in enumerate(faces) for l, loop in enumerate(loops)
               for k, c in enumerate(loop)]
        if not occ:
            raise GeometryError("empty input: no faces with curves")
        ocurves = [c for *_, c in occ]
        is_line = np.array([isinstance(c, Line) for c in ocurves], bool)
        xy = [np.asarray(points, np.float64).reshape(-1, 2), _val.endpoints(ocurves, is_line).reshape(-1, 2)]
        pts, idx, tol = _snap(np.concatenate(xy), _bbox_size(xy, ocurves), tol, _end_rank(len(xy[0]), is_line))
        nfree = len(xy[0])
        collapsed = is_line & (idx[nfree::2] == idx[nfree + 1::2])
        if collapsed.any():  # a straight piece shorter than the tolerance: its ends merge
            gone = {occ[n][:3] for n in np.flatnonzero(collapsed)}
            keep = [[[k for k in range(len(loop)) if (f, l, k) not in gone] for l, loop in enumerate(loops)]
                    for f, loops in enumerate(faces)]
            faces = [[[loop[k] for k in ks] for loop, ks in zip(loops, kl)] for loops, kl in zip(faces, keep)]
            if sources is not None:
                sources = [[[sources[f][l][k] for k in ks] for l, ks in enumerate(kl)] for f, kl in enumerate(keep)]
            return cls.from_faces(faces, sources=sources, region_names=region_names,
                                  region_max_area=region_max_area, source_names=source_names,
                                  points=points, tol=tol)
        uid, uniq, ends, by_pair, occ_ends, occ_uid, occ_flip = {}, [], [], {}, {}, {}, {}
        for n, (f, l, k, c) in enumerate(occ):
            a, b = idx[nfree + 2 * n], idx[nfree + 2 * n + 1]
            occ_ends[(f, l, k)] = (a, b)
            u = uid.get(id(c))
            if u is None:
                u = _same_curve(c, by_pair.get(frozenset((a, b)), ()), uniq, tol)
            if u is None:
                u = len(uniq)
                uniq.append(_snapped_line(c, pts[a], pts[b], xy[1][2 * n:2 * n + 2]))
                ends.append((a, b))
                by_pair.setdefault(frozenset((a, b)), []).append(u)
            uid[id(c)] = u
            occ_uid[(f, l, k)] = u
            occ_flip[(f, l, k)] = c is not uniq[u] and _reversed(c, (a, b), uniq[u], tuple(ends[u]))
        src = np.arange(len(uniq), dtype=np.int64)
        if sources is not None:
            for f, l, k, _ in occ[::-1]:
                src[occ_uid[(f, l, k)]] = int(sources[f][l][k])
        tmp = cls(pts, uniq, ends, tol=tol, validate=False)
        tmp._validate_curves()
        left, right = _reg.chain_faces(faces, occ_ends, occ_uid, occ_flip, lambda u: tmp._polylines()[u][1],
                                       len(uniq))
        out = cls(pts, uniq, ends, left, right, region_names=region_names or [f"region{f}" for f in range(len(faces))],
                  region_max_area=region_max_area, source=src, source_names=source_names, tol=tol,
                  validate=False)
        out._polys = tmp._polys
        out._validate_sides()
        return out

    @classmethod
    def from_curves(cls, curves, *, points=(), holes=(), regions=None, sources=None,
                    source_names=None, curve_max_length=None, tol=None):
        """Build from curves in any order; regions are the faces the curves enclose.

        Parameters
        ----------
        curves : list of Curve
        points : (k, 2) array_like
            Isolated input points (they come first in ``points``).
        holes : (h, 2) array_like
            Points inside holes: their faces are outside (-1).
        regions : list of ``(x, y, name, max_area)``, optional
            Seed points like Triangle's regional attributes; seeds with the same
            ``(name, max_area)`` are one region; faces no seed reaches form region
            ``"default"``.  Without seeds every bounded face is its own region.

        Examples
        --------
        >>> import math
        >>> from cad_cornerlop.curves import CircleArc, Line
        >>> arc = CircleArc((0, 0), 1.0, 0.0, math.pi)
        >>> c = PRCC.from_curves([arc, Line((-1, 0), (1, 0))])
        >>> c.left.tolist(), c.right.tolist()
        ([0, 0], [-1, -1])
        """
        curves = list(curves)
        free = np.asarray(points, np.float64).reshape(-1, 2)
        if not curves and not len(free):
            raise GeometryError("empty input: no points and no curves")
        is_line = np.array([isinstance(c, Line) for c in curves], bool)
        raw = _val.endpoints(curves, is_line)
        xy = [free, raw.reshape(-1, 2)]
        pts, idx, tol = _snap(np.concatenate(xy), _bbox_size(xy, curves), tol, _end_rank(len(free), is_line))
        ends = idx[len(free):].reshape(-1, 2)
        moved = np.flatnonzero((pts[ends] != raw).any(axis=(1, 2)))
        for c in moved:
            curves[c] = _snapped_line(curves[c], *pts[ends[c]], raw[c])
        return cls.from_arrangement(pts, curves, ends, holes=holes, seeds=regions or (), sources=sources,
                                    source_names=source_names, curve_max_length=curve_max_length, tol=tol)

    @classmethod
    def from_shapely(cls, geom, *, tol=None):
        """Build from a shapely Polygon or MultiPolygon: one region per polygon, edges as Lines.

        Examples
        --------
        >>> import shapely
        >>> PRCC.from_shapely(shapely.box(0, 0, 1, 1))
        PRCC(4 points, 4 curves, 1 regions)
        """
        import shapely

        if isinstance(geom, shapely.Polygon):
            polys = [geom]
        elif isinstance(geom, shapely.MultiPolygon):
            polys = list(geom.geoms)
        else:
            raise InputError(f"from_shapely needs a Polygon or MultiPolygon, got {geom.geom_type}")
        faces = []
        for g in polys:
            if g.is_empty:
                continue
            rings = [_ring_xy(r) for r in (g.exterior, *g.interiors)]
            size = float(np.hypot(*(np.ptp(rings[0], axis=0))))
            rings = _node_rings(rings, TOL_REL * (size or 1.0) if tol is None else float(tol))
            faces.append([[Line(r[i], r[(i + 1) % len(r)]) for i in range(len(r))] for r in rings])
        return cls.from_faces(faces, tol=tol)

    @classmethod
    def from_poly(cls, path):
        """Read a Triangle ``.poly`` file: :func:`cad_cornerlop.io.poly.from_poly` (the format's
        reader and what its segments, holes and regional attributes mean live there).

        Examples
        --------
        >>> import os, tempfile
        >>> p = os.path.join(tempfile.mkdtemp(), "tri.poly")
        >>> _ = open(p, "w").write("3 2 0 0\\n1 0 0\\n2 1 0\\n3 0 1\\n3 0\\n1 1 2\\n2 2 3\\n3 3 1\\n0\\n")
        >>> PRCC.from_poly(p)
        PRCC(3 points, 3 curves, 1 regions)
        """
        from ..io.poly import from_poly

        return from_poly(path)

    @classmethod
    def from_arrangement(cls, points, curves, ends, *, holes=(), seeds=(), default_region="default",
                         one_region=False, sources=None, source_names=None, curve_max_length=None,
                         tol=None):
        """Build from points and curves as they are (no snapping): ``ends (nc, 2)`` index
        ``points``; the regions are the faces of the curves' arrangement.

        Parameters
        ----------
        holes : (h, 2) array_like
            Points inside holes: their faces are outside (-1).
        seeds : list of ``(x, y, name, max_area)``
            Region seeds (Triangle's regional attributes): seeds with the same
            ``(name, max_area)`` are one region; faces no seed reaches form the region
            ``default_region``.  Without seeds every bounded face is its own region, or with
            ``one_region`` the whole domain is one region ``default_region``.

        Examples
        --------
        >>> from cad_cornerlop.curves import Line
        >>> pts = [(0, 0), (1, 0), (0, 1)]
        >>> c = PRCC.from_arrangement(pts, [Line(pts[0], pts[1]), Line(pts[1], pts[2]), Line(pts[2], pts[0])],
        ...                           [(0, 1), (1, 2), (2, 0)], seeds=[(0.2, 0.2, "tri", 0.01)])
        >>> c.region_names, c.region_max_area.tolist()
        (['tri'], [0.01])
        """
        out = cls(points, curves, ends, source=sources, source_names=source_names,
                  curve_max_length=curve_max_length, tol=tol, validate=False)
        out._validate_curves()
        faces, lf, rf = _reg.arrangement(out.points, out.curves, out.ends, out._is_line, out._polylines())
        holes = np.asarray(holes, np.float64).reshape(-1, 2)
        left, right, names, area, _ = _reg.assign_regions(faces, lf, rf, holes, seeds, default_region, one_region)
        out.left, out.right, out.region_names, out.region_max_area = left, right, names, area
        out._validate_sides(faces, lf, rf)
        return out

    # ------------------------------------------------------------------ validation
    def validate(self):
        """Check Definition 1 and the regions; raise GeometryError naming curves and a location."""
        self._validate_curves()
        self._validate_sides()

    def _validate_curves(self):
        nc, n = len(self.curves), len(self.points)
        if nc == 0 and n == 0:
            raise GeometryError("empty input: no points and no curves")
        if len(self.ends) and (self.ends.min() < 0 or self.ends.max() >= n):
            raise InputError(f"ends must index the {n} points, got ids in [{self.ends.min()}, {self.ends.max()}]")
        r = len(self.region_names)
        for name, a in (("left", self.left), ("right", self.right)):
            if len(a) and (a.min() < -1 or a.max() >= r):
                raise InputError(f"{name} must be region ids in [-1, {r}), got [{a.min()}, {a.max()}]")
        _val.check_points(self.points, self.tol)
        _val.check_curves(self.points, self.curves, self.ends, self._is_line, self._polylines(),
                          self.tol, self.size, self._label)

    def _validate_sides(self, faces=None, lf=None, rf=None):
        if faces is None:
            faces, lf, rf = _reg.arrangement(self.points, self.curves, self.ends, self._is_line, self._polylines())
        self._faces = faces
        self._face_region = _reg.check_sides(self.left, self.right, faces, lf, rf, self._polylines(), self._label)

    def _label(self, c):
        s = int(self.source[c])
        name = self.source_names.get(s)
        return f"curve {c} (source {s}{'' if name is None else ' ' + repr(name)})"

    def _polylines(self):
        """Broad-phase polylines ``[(params (k,), xy (k, 2)), ...]``, ends exactly on points."""
        if self._polys is None:
            self._polys = _val.polylines(self.points, self.curves, self.ends, self._is_line)
        return self._polys

    # ------------------------------------------------------------------ queries
    def faces(self):
        """The faces of the curve arrangement: ``(polygons, region)``, a list of F shapely
        polygons (on the curves' broad-phase polylines) and ``region (F,) int64``, the region
        of each (-1 outside)."""
        if self._faces is None:
            self._validate_sides()
        return self._faces, self._face_region

    def region_at(self, xy):
        """Region id ``(k,) int64`` at each point ``xy (k, 2)``; -1 outside or on a curve."""
        faces, region = self.faces()
        return np.append(region, -1)[_reg.locate(faces, xy)]

    def acute_corners(self, below=90.0):
        """``(n,) bool``: two curves at the point meet at a tangent angle below ``below``
        degrees (90: the acute corners of Algorithm 1, step 5).

        The angle is the unsigned angle between outgoing tangent directions (a reflex
        300-degree corner counts as 60 degrees); tangency (0 degrees) is acute.
        """
        out = np.zeros(len(self.points), dtype=bool)
        if not self.curves:
            return out
        ang = np.empty((len(self.curves), 2))
        lines = np.flatnonzero(self._is_line)
        if len(lines):  # straight segments: the directions of the chord, vectorised
            d = self.points[self.ends[lines, 1]] - self.points[self.ends[lines, 0]]
            ang[lines, 0] = np.arctan2(d[:, 1], d[:, 0])
            ang[lines, 1] = np.arctan2(-d[:, 1], -d[:, 0])
        smooth = getattr(self, "_smooth_cut", None)  # set by presplit: never a corner
        skip = np.zeros(len(self.curves), bool) if smooth is None else smooth[self.ends].all(axis=1)
        curved = np.flatnonzero(~self._is_line & ~skip)
        if len(curved):  # (a plate's 6,400 circles in 83,200 pieces: 12,800 of them here)
            ang[curved] = _end_angles(self.curves, curved)
        ang[skip] = 0.0  # both ends at smooth cuts: their points are set to False below
        ang = ang.ravel()
        vert = self.ends.ravel()
        order = np.lexsort((ang, vert))
        v, a = vert[order], ang[order]
        gap = np.diff(a)
        same = v[1:] == v[:-1]
        first = np.r_[True, ~same]
        last = np.r_[~same, True]
        wrap = a[last] - a[first]  # first-to-last gap; the circular gap is 2 pi minus it
        lim = np.radians(below) - 1e-12
        acute = np.minimum(gap, 2 * np.pi - gap) < lim
        out[v[1:][same & acute]] = True
        multi = np.flatnonzero(first) != np.flatnonzero(last)  # points with >= 2 curve ends
        with np.errstate(invalid="ignore"):
            wa = np.minimum(wrap, 2 * np.pi - wrap) < lim
        out[v[first][multi & wa]] = True
        if smooth is not None:
            out[smooth] = False
        return out

    def lfs0(self):
        """``(n,) float64``: lfs_0, the distance from each input point to the nearest other
        input point (:func:`lfs0`)."""
        return lfs0(self.points)

    def presplit(self, tau=0.5):
        """A new PRCC whose curves all have total variation <= ``tau``.

        Curves over ``tau`` are cut at ``curve.presplit(tau)``; the cut points become input
        points (as for the paper's Fig. 4); sources, sides and length bounds carry over.
        """
        nc, n = len(self.curves), len(self.points)
        cuts = [np.asarray(c.presplit(tau), dtype=np.float64).reshape(-1) for c in self.curves]
        m = np.array([len(x) for x in cuts], dtype=np.int64).reshape(nc)  # cuts per curve
        first = np.cumsum(m) - m  # index of each curve's first cut among all cuts
        keep = np.repeat(np.arange(nc, dtype=np.int64), m + 1)  # the curve of each piece
        k = np.arange(len(keep)) - np.repeat(first + np.arange(nc), m + 1)  # piece k of its curve
        new = n + first[keep] + k  # the cut point at the end of piece k (for k < m)
        ends = np.stack([np.where(k == 0, self.ends[keep, 0], new - 1),
                         np.where(k == m[keep], self.ends[keep, 1], new)], axis=1)
        split = np.flatnonzero(m)
        pts = [self.points, _val.points_on(self.curves, split, [cuts[c] for c in split])]
        curves = []
        for c, curve in enumerate(self.curves):
            if not m[c]:
                curves.append(curve)
                continue
            curves.extend(_pieces(curve, np.concatenate(([curve.t0], cuts[c], [curve.t1]))))
        # pieces of a valid complex cut at interior points of their own curves are valid:
        # no new contact between curves arises, so the validation is not repeated
        out = PRCC(np.concatenate(pts), curves, ends, self.left[keep],
                   self.right[keep], region_names=self.region_names, region_max_area=self.region_max_area,
                   source=self.source[keep], source_names=self.source_names,
                   curve_max_length=self.curve_max_length[keep], tol=self.tol, validate=False)
        out.parent = keep  # (nc',) int64: the curve of self each piece came from
        # (n',) bool: the cut points of circular and elliptic arcs, where two pieces of one
        # conic meet at a straight angle (their tangents are one continuous derivative's)
        out._smooth_cut = np.zeros(len(out.points), bool)
        conic = np.array([type(c) in (CircleArc, EllipseArc) for c in self.curves], bool)
        out._smooth_cut[n:] = np.repeat(conic, m)
        return out

    def packed(self):
        """The complex as a :class:`PackedPRCC` of plain arrays (``pack_curves`` records)."""
        if packable(self.curves).all():  # the same arrays, without a copy of each record
            kind, off, data = pack(self.curves)
        else:
            kind, off, data = pack_curves(self.curves, allow_python=True)
        t0 = np.array([c.t0 for c in self.curves], dtype=np.float64)
        t1 = np.array([c.t1 for c in self.curves], dtype=np.float64)
        return PackedPRCC(self.points, self.ends, self.left, self.right, kind, off, data, t0, t1,
                          self.source, self.curve_max_length)

    @property
    def bbox(self):
        """``(xmin, ymin, xmax, ymax)`` of the points and the curves' enclosing boxes."""
        boxes = [tuple(self.points.min(axis=0)) + tuple(self.points.max(axis=0))] if len(self.points) else []
        fill_bboxes(self.curves)
        boxes += [c.bbox() for c, line in zip(self.curves, self._is_line) if not line]
        b = np.array(boxes, dtype=np.float64)
        return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max()))

    @property
    def size(self):
        """Diameter (diagonal) of :attr:`bbox`; 1.0 for a single point."""
        if not len(self.points) and not self.curves:
            return 1.0
        x0, y0, x1, y1 = self.bbox
        d = float(np.hypot(x1 - x0, y1 - y0))
        return d if d > 0 and np.isfinite(d) else 1.0

    def __repr__(self):
        return (f"PRCC({len(self.points)} points, {len(self.curves)} curves, "
                f"{len(self.region_names)} regions)")


def lfs0(points, at=None):
    """lfs_0 (Pav & Walkington): the distance from each point ``points[at]`` (default: all) to
    the nearest other of ``points (n, 2)``; inf with fewer than two points.  The one home of
    this k-d tree query: ``PRCC.lfs0`` and the initial ball radius d_0 = (sqrt 2 - 1) lfs_0
    (``refine.driver.initial_ball_radius``) call it.

    Examples
    --------
    >>> lfs0(np.array([(0.0, 0.0), (3.0, 4.0), (3.0, 5.0)])).tolist()
    [5.0, 1.0, 1.0]
    """
    points = np.asarray(points, np.float64).reshape(-1, 2)
    query = points if at is None else points[at]
    if len(points) < 2:
        return np.full(len(query), np.inf)
    return cKDTree(points).query(query, k=2)[0][:, 1]


# ---------------------------------------------------------------------- helpers
def _bbox_size(xy, curves):
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    fill_bboxes(curves)
    for a in xy:
        if len(a) and np.isfinite(a).all():
            lo, hi = np.minimum(lo, a.min(axis=0)), np.maximum(hi, a.max(axis=0))
    for c in curves:
        if isinstance(c, Line):
            continue  # its ends are in xy
        b = np.asarray(c.bbox(), dtype=np.float64)
        if np.isfinite(b).all():
            lo, hi = np.minimum(lo, b[:2]), np.maximum(hi, b[2:])
    d = float(np.hypot(*(hi - lo))) if np.isfinite(lo).all() else 0.0
    return d if d > 0 else 1.0


def _end_rank(nfree, is_line):
    """Which input row of a snapped cluster gives its coordinates: isolated points first, then
    the ends of curves that cannot move (arcs, splines: the point must stay on them), then line
    ends (lines are rebuilt between the snapped points)."""
    return np.r_[np.zeros(nfree, np.int64), np.repeat(np.where(is_line, 2, 1), 2)]


def _snap(xy, size, tol, priority=None):
    """Merge points closer than ``tol``: ``(points, index into points per input row, tol)``.

    Clusters come in order of first appearance; each takes the coordinates of its row of the
    lowest ``priority`` (the first such row), so a line end snapped onto an arc's end leaves the
    point on the arc."""
    tol = TOL_REL * size if tol is None else float(tol)
    if not np.isfinite(xy).all():
        i = int(np.flatnonzero(~np.isfinite(xy).all(axis=1))[0])
        raise GeometryError(f"non-finite coordinates ({xy[i, 0]}, {xy[i, 1]}) (input point or curve end {i})")
    pairs = cKDTree(xy).query_pairs(tol, output_type="ndarray")
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(xy), len(xy)))
    _, lab = connected_components(g, directed=False)
    first = np.full(lab.max() + 1 if len(lab) else 0, len(xy))
    np.minimum.at(first, lab, np.arange(len(xy)))
    order = np.argsort(first)  # clusters in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    pick = np.sort(first)
    if priority is not None and len(pairs):
        key = np.asarray(priority, np.int64) * len(xy) + np.arange(len(xy))  # lowest priority, then first
        best = np.full(len(first), np.iinfo(np.int64).max)
        np.minimum.at(best, rank[lab], key)
        pick = best % len(xy)
    return xy[pick], rank[lab], tol


def _snapped_line(c, a, b, raw):
    """A Line whose ends are exactly the snapped points (other curves are kept as they are)."""
    if isinstance(c, Line) and not (np.array_equal(raw[0], a) and np.array_equal(raw[1], b)):
        return Line(a, b)
    return c


def _same_curve(c, candidates, uniq, tol):
    """Index of a distinct curve with the same ends whose geometry matches ``c``, or None."""
    for u in candidates:
        mid = _val.curve_xy(c, 0.5 * (c.t0 + c.t1))[0]
        d, _ = _val.closest_to_point(uniq[u], uniq[u].t0, uniq[u].t1, mid)
        if d <= 10 * tol:
            return u
    return None


def _reversed(c, ab, u, uab):
    """Whether curve ``c`` (ends ``ab``) runs against the distinct curve ``u`` it matched."""
    if ab[0] != ab[1]:
        return ab != uab
    s = [_val.closest_to_point(u, u.t0, u.t1, _val.curve_xy(c, c.t0 + f * (c.t1 - c.t0))[0])[1]
         for f in (0.25, 0.5)]
    return s[1] < s[0]


def _ring_xy(ring):
    """The distinct consecutive vertices of a shapely ring, without the closing repeat."""
    xy = np.asarray(ring.coords)[:, :2]
    keep = np.r_[True, np.any(np.diff(xy, axis=0) != 0, axis=1)]
    xy = xy[keep]
    if len(xy) > 1 and np.array_equal(xy[0], xy[-1]):
        xy = xy[:-1]
    return xy


def _node_rings(rings, tol):
    """Rings with a vertex inserted wherever a vertex of another ring lies on one of their sides
    (within ``tol``, away from the side's ends): a hole touching the exterior, or another hole,
    at one point (valid in shapely: a zero input angle) then shares that point with it."""
    if len(rings) < 2:
        return rings
    import shapely

    owner = np.concatenate([np.full(len(r), k) for k, r in enumerate(rings)])
    allxy = np.concatenate(rings)
    tree = shapely.STRtree(shapely.points(allxy))
    out = []
    for k, r in enumerate(rings):
        a, b = r, np.roll(r, -1, axis=0)
        lo, hi = np.minimum(a, b) - tol, np.maximum(a, b) + tol
        seg, pt = tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        other = owner[pt] != k
        seg, pt = seg[other], pt[other]
        if not len(seg):
            out.append(r)
            continue
        d = b[seg] - a[seg]
        s = np.einsum("ij,ij->i", allxy[pt] - a[seg], d) / np.einsum("ij,ij->i", d, d)
        foot = a[seg] + s[:, None] * d
        length = np.hypot(d[:, 0], d[:, 1])
        on = (np.hypot(*(allxy[pt] - foot).T) <= tol) & (s * length > tol) & ((1 - s) * length > tol)
        seg, pt, s = seg[on], pt[on], s[on]
        pieces, start = [], 0
        for i in np.unique(seg):
            sel = np.flatnonzero(seg == i)
            sel = sel[np.argsort(s[sel])]
            pieces.append(r[start:i + 1])
            pieces.append(allxy[pt[sel]])
            start = i + 1
        pieces.append(r[start:])
        out.append(np.concatenate(pieces))
    return out


def _pieces(curve, t):
    """``[curve.sub(t[k], t[k + 1]) for k ...]`` (circular arcs without re-checking their frame)."""
    if type(curve) is CircleArc:
        return curve.pieces(t)
    return [curve.sub(a, b) for a, b in zip(t[:-1], t[1:])]


def _end_angles(curves, which):
    """``(len(which), 2)``: :func:`_direction_angles` of ``curves[c]`` for each ``c`` in ``which``.

    Arcs and ellipses that keep ``PackedCurve``'s evaluators (the pre-split's tens of thousands
    of pieces) in bulk: their derivatives at t0 and t1 in one compiled call (``points_at``, the
    kernel ``PackedCurve.end_tangents`` calls), normalised and turned to angles as it does; the
    others, and any with a vanishing derivative, one by one."""
    from ..curves.base import PackedCurve
    from ..curves._eval import ARC, ELLIPSE

    sub = [curves[c] for c in which.tolist()]
    bulk = packable(sub) & np.array([c.kind in (ARC, ELLIPSE) and type(c).end_tangents is PackedCurve.end_tangents
                                     for c in sub], dtype=bool)
    out = np.empty((len(sub), 2))
    if bulk.any():
        kind, off, data = pack([c for c, y in zip(sub, bulk) if y])
        m = len(kind)
        t = np.array([(c.t0, c.t1) for c, y in zip(sub, bulk) if y], dtype=np.float64).reshape(-1)
        d = points_at(kind, off, data, np.repeat(np.arange(m, dtype=np.int64), 2), t, True).reshape(m, 2, 2)
        n = np.hypot(d[..., 0], d[..., 1])
        ok = (n > 0.0).all(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            d = d / n[..., None] * np.array([[1.0], [-1.0]])
        idx = np.flatnonzero(bulk)
        out[idx] = np.arctan2(d[..., 1], d[..., 0])
        bulk[idx[~ok]] = False  # a vanishing derivative: the curve's own end_tangents
    for i in np.flatnonzero(~bulk):
        out[i] = _direction_angles(sub[i])
    return out


def _direction_angles(curve):
    """Angles of the outgoing tangents at P(t0) and P(t1): the curve's own one-sided limits
    there (``Curve.end_tangents``; where the derivative vanishes, the limit of its direction)."""
    d = curve.end_tangents() * np.array([[1.0], [-1.0]])
    return np.arctan2(d[:, 1], d[:, 0])
