"""The invariant checker and the quality report of a :class:`~cad_cornerlop.result.Mesh`.

:func:`verify` checks what Lemma 6 of Pav & Walkington promises, with exact predicates:

1. every triangle is counter-clockwise;
2. it is a triangulation (each directed edge once) and Delaunay: every interior edge is locally
   Delaunay and no mesh point lies strictly inside a triangle's circumcircle;
3. every input curve is the union of mesh edges, tiling its parameter interval, whose end points
   lie on the true curve, and each such edge has an empty closed diametral disk (Lemma 6(1));
4. every triangle with an angle below kappa has its three vertices within 2 d(p) of a lopped
   input point p (Lemma 6(2));
5. regions agree with the curves' sides, and neighbours across a non-curve edge share a region;
6. for CAD input, each region's area (its triangles plus the exact segments between its boundary
   edges and their curves) equals the CAD face's area by OCC to 2e-9: a check against the
   model itself, which sees what the others cannot (a hole meshed as material because the
   curve complex was already wrong).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .edgekeys import edge_keys, side_keys, triangles_on_sides, undirected_keys
from .engine._predicates import incircle_many, indiametral_many, orient2d_many
from .errors import CornerlopError
from .measures import circumcircles, radius_edge, smallest_angle_below


class VerificationError(CornerlopError):
    """The mesh breaks one of the invariants :func:`verify` checks."""


@dataclass
class Quality:
    """Angle and shape figures of a mesh (angles in degrees)."""

    min_angle: float
    max_angle: float
    histogram: np.ndarray  # (36,) counts of every triangle's smallest angle in 5-degree... see bins
    bins: np.ndarray  # (37,) bin edges, degrees
    radius_edge: np.ndarray  # (M,) circumradius / shortest edge
    below: np.ndarray  # (k,) triangles whose smallest angle is below kappa
    explained_by: np.ndarray  # (k,) the lopped input point p with the triangle inside B(p, 2 d(p)), or -1

    @property
    def unexplained(self) -> np.ndarray:
        """Triangles below kappa that no ball explains (Lemma 6(2) says there are none)."""
        return self.below[self.explained_by < 0]

    def __repr__(self):
        return (f"Quality(min_angle={self.min_angle:.3f}, max_angle={self.max_angle:.3f}, "
                f"below_kappa={len(self.below)}, unexplained={len(self.unexplained)})")


@dataclass
class Report:
    """What :func:`verify` found: ``ok`` and a list of failed checks with details."""

    ok: bool = True
    problems: list = field(default_factory=list)
    checked: dict = field(default_factory=dict)

    def fail(self, what):
        self.ok = False
        self.problems.append(what)


def _pairs_within(tree, centers, radii):
    """(query index, point index) pairs with the point within ``radii`` (slightly enlarged)."""
    lists = tree.query_ball_point(centers, radii * (1 + 1e-7) + 1e-300, return_sorted=False)
    lens = np.fromiter((len(x) for x in lists), np.int64, len(lists))
    q = np.repeat(np.arange(len(lists)), lens)
    j = np.fromiter((i for x in lists for i in x), np.int64, int(lens.sum()))
    return q, j


def explain(mesh, below: np.ndarray) -> np.ndarray:
    """For each triangle in ``below``, a lopped point p with all its vertices within 2 d(p), or -1."""
    out = np.full(len(below), -1, np.int64)
    if not len(below) or not len(mesh.lopped):
        return out
    centers = mesh.points[mesh.lopped]
    r2 = 2.0 * mesh.ball_radius * (1 + 1e-12)
    tree = cKDTree(centers)
    tp = mesh.points[mesh.triangles[below]]
    q, j = _pairs_within(tree, tp[:, 0], np.full(len(below), r2.max()))
    d = np.sqrt(((tp[q][:, :, :] - centers[j][:, None, :]) ** 2).sum(2)).max(1)
    ok = d <= r2[j]
    out[q[ok]] = mesh.lopped[j[ok]]
    return out


def quality(mesh) -> Quality:
    """Angles, radius-edge ratios, and the triangles below kappa with the ball explaining each."""
    ang = mesh.angles()
    p = mesh.points[mesh.triangles]
    below = np.flatnonzero(smallest_angle_below(p, mesh.min_angle))
    bins = np.linspace(0.0, 180.0, 37)
    return Quality(
        min_angle=float(ang.min()) if len(ang) else float("nan"),
        max_angle=float(ang.max()) if len(ang) else float("nan"),
        histogram=np.histogram(ang.min(1), bins)[0],
        bins=bins,
        radius_edge=radius_edge(p),
        below=below,
        explained_by=explain(mesh, below),
    )


def verify(mesh, *, raise_on_error=True) -> Report:
    """Check the invariants of Lemma 6 on ``mesh`` (see the module docstring).

    Raises
    ------
    VerificationError
        With every failed check listed, when ``raise_on_error`` (the default).
    """
    rep = Report()
    pts, tri = mesh.points, mesh.triangles
    n, m = len(pts), len(tri)
    if m == 0:
        rep.fail("the mesh has no triangles")
    if m and (tri.min() < 0 or tri.max() >= n):
        rep.fail("triangle vertex ids out of range")
        return _finish(rep, raise_on_error)
    p = pts[tri]
    # 1. orientation
    o = orient2d_many(p[:, 0], p[:, 1], p[:, 2])
    if (o <= 0).any():
        rep.fail(f"{int((o <= 0).sum())} triangles are not counter-clockwise (first: {int(np.flatnonzero(o <= 0)[0])})")
    rep.checked["ccw"] = m
    # a triangulation: each directed edge once (no duplicated or overlapping triangle)
    dk = side_keys(tri, n)
    u, cnt = np.unique(dk, return_counts=True)
    if (cnt > 1).any():
        rep.fail(f"{int((cnt > 1).sum())} directed edges belong to more than one triangle")
    # 2. Delaunay, exactly: (a) across every interior edge the opposite vertex is not inside the
    # circumcircle; (b) no mesh point at all inside any circumcircle (candidates by a k-d tree)
    _check_local_delaunay(tri, pts, rep)
    tree = cKDTree(pts)
    cen, rad = circumcircles(p)
    q, j = _pairs_within(tree, cen, rad)
    own = (tri[q] == j[:, None]).any(1)
    q, j = q[~own], j[~own]
    ins = incircle_many(p[q, 0], p[q, 1], p[q, 2], pts[j]) > 0
    if ins.any():
        rep.fail(f"{int(np.unique(q[ins]).size)} triangles have a point inside their circumcircle "
                 f"(first: triangle {int(q[ins][0])}, point {int(j[ins][0])})")
    rep.checked["delaunay_pairs"] = len(q)
    # 3. conformity to the curves
    _check_curves(mesh, tree, rep)
    # 4. Lemma 6(2)
    below = np.flatnonzero(smallest_angle_below(p, mesh.min_angle))
    why = explain(mesh, below)
    if (why < 0).any():
        t = int(below[why < 0][0])
        rep.fail(f"{int((why < 0).sum())} triangles below {mesh.min_angle:.3f} deg lie in no ball "
                 f"B(p, 2 d(p)) (first: triangle {t} at {tuple(map(float, np.round(p[t].mean(0), 9)))})")
    rep.checked["below_kappa"] = len(below)
    # 5. regions
    _check_regions(mesh, rep)
    # 6. the source: each region's area against the CAD model's own (OCC) face area
    _check_cad_areas(mesh, rep)
    return _finish(rep, raise_on_error)


def _check_local_delaunay(tri, pts, rep):
    n = len(pts)
    m = len(tri)
    fwd = side_keys(tri, n, first=1)  # the side opposite vertex i first
    rev = np.concatenate([edge_keys(tri[:, (i + 2) % 3], tri[:, (i + 1) % 3], n) for i in range(3)])
    owner = np.tile(np.arange(m), 3)
    apex = np.concatenate([tri[:, i] for i in range(3)])
    order = np.argsort(fwd)
    pos = np.searchsorted(fwd[order], rev)
    pos = np.minimum(pos, len(fwd) - 1)
    twin = order[pos]
    has = fwd[twin] == rev
    t = owner[has]
    d = apex[twin[has]]
    p = pts[tri[t]]
    bad = incircle_many(p[:, 0], p[:, 1], p[:, 2], pts[d]) > 0
    if bad.any():
        rep.fail(f"{int(bad.sum())} interior edges are not locally Delaunay "
                 f"(first: triangle {int(t[bad][0])}, opposite vertex {int(d[bad][0])})")
    rep.checked["interior_edges"] = int(has.sum()) // 2


def _finish(rep, raise_on_error):
    if raise_on_error and not rep.ok:
        raise VerificationError("mesh verification failed: " + "; ".join(rep.problems))
    return rep


def encroached_edges(pts, edges, tree=None):
    """(edge, point) pairs with the point in the edge's closed diametral disk (exact test),
    the edge's own end points excepted; ``tree`` a k-d tree of ``pts`` if one is at hand."""
    tree = cKDTree(pts) if tree is None else tree
    a, b = pts[edges[:, 0]], pts[edges[:, 1]]
    q, j = _pairs_within(tree, 0.5 * (a + b), 0.5 * np.hypot(*(b - a).T))
    own = (edges[q] == j[:, None]).any(1)
    q, j = q[~own], j[~own]
    enc = indiametral_many(a[q], b[q], pts[j]) <= 0
    return q[enc], j[enc]


def _check_curves(mesh, tree, rep):
    pts, tri = mesh.points, mesh.triangles
    n = len(pts)
    edges = mesh.edges
    if mesh.prcc is None or not len(edges):
        rep.checked["curve_edges"] = len(edges)
        return
    curves = mesh.prcc.curves
    scale = max(float(np.ptp(pts, axis=0).max()), 1e-300)
    # every curve edge is a triangle edge of the mesh (on a side that is inside the domain)
    tk = np.concatenate([undirected_keys(tri[:, i], tri[:, (i + 1) % 3], n) for i in range(3)])
    ek = undirected_keys(edges[:, 0], edges[:, 1], n)
    left = np.asarray(mesh.prcc.left)[mesh.edge_curve]
    right = np.asarray(mesh.prcc.right)[mesh.edge_curve]
    need = (left >= 0) | (right >= 0)
    missing = need & ~np.isin(ek, tk)
    if missing.any():
        rep.fail(f"{int(missing.sum())} curve edges are not mesh edges (first: edge {int(np.flatnonzero(missing)[0])})")
    # empty closed diametral disks (Lemma 6(1))
    q, j = encroached_edges(pts, edges, tree)
    if len(q):
        rep.fail(f"{int(np.unique(q).size)} curve edges are encroached (first: edge {int(q[0])}, point {int(j[0])})")
    # vertices on the true curves, edges tiling each curve's interval
    par = mesh.edge_param
    if par is not None and len(par) == len(edges):
        # an input point is on its curves to the complex's tolerance (a CAD model's ends within
        # OCC's vertex tolerance of each other were merged: the PRCC's tol covers that gap), a
        # point the refinement put on a curve to rounding
        n_in = len(mesh.prcc.points)
        off = off_in = 0.0
        for c in range(len(curves)):
            sel = np.flatnonzero(mesh.edge_curve == c)
            if not len(sel):
                rep.fail(f"input curve {c} has no mesh edges")
                continue
            sel = sel[np.argsort(par[sel, 0])]
            crv = curves[c]
            for k in (0, 1):
                d = np.abs(crv.point(par[sel, k]) - pts[edges[sel, k]]).max(axis=1)
                given = edges[sel, k] < n_in
                off = max(off, float(d[~given].max(initial=0.0)))
                off_in = max(off_in, float(d[given].max(initial=0.0)))
            chain = (edges[sel[1:], 0] == edges[sel[:-1], 1]).all() and (par[sel[1:], 0] == par[sel[:-1], 1]).all()
            ends = abs(par[sel[0], 0] - crv.t0) <= 1e-14 * max(1.0, abs(crv.t0)) and \
                abs(par[sel[-1], 1] - crv.t1) <= 1e-14 * max(1.0, abs(crv.t1))
            if not (chain and ends):
                rep.fail(f"the edges of input curve {int(c)} do not tile it from end to end")
        # a vertex is on its curve to the rounding of its coordinates: far from the origin
        # (survey coordinates, 1e6) one unit in the last place is more than 1e-12 of the size
        tol = max(1e-12 * scale, 4.0 * float(np.spacing(np.abs(pts).max(initial=0.0))))
        if off > tol:
            rep.fail(f"curve vertices lie up to {off:.3g} off their curves (size {scale:.3g}, "
                     f"tolerance {tol:.3g})")
        if off_in > max(tol, mesh.prcc.tol):
            rep.fail(f"input points lie up to {off_in:.3g} off their curves (the curve complex's "
                     f"tolerance {mesh.prcc.tol:.3g})")
        rep.checked["max_off_curve"] = off
        rep.checked["max_input_off_curve"] = off_in
    rep.checked["curve_edges"] = len(edges)


#: Relative agreement of a region's area with its CAD face's (``_check_cad_areas``): twice the
#: 1e-9 within which ``from_cad`` found the curves' exact area and OCC's to agree.
CAD_AREA_RTOL = 2e-9

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)


def segment_areas(curve, ta, tb, a, b):
    """``(k,)`` signed areas enclosed by the curve over ``[ta[i], tb[i]]`` followed by its chord
    back from ``b[i]`` to ``a[i]`` (positive when counter-clockwise, i.e. when the curve bulges
    to the right of the chord ``a -> b``): what a region left of the curve has beyond its
    triangles. Closed form for conic arcs, 16-point Gauss-Legendre otherwise, taken about each
    chord's midpoint so that nothing cancels."""
    from .curves.arc import _Conic
    from .curves.measure import conic_sweeps

    o = 0.5 * (a + b)
    qa, qb = a - o, b - o
    chord = 0.5 * (qa[:, 0] * qb[:, 1] - qa[:, 1] * qb[:, 0])  # the chord's own sweep about o
    if isinstance(curve, _Conic):
        return conic_sweeps(curve, ta, tb, o) - chord
    h = 0.5 * (tb - ta)
    t = (0.5 * (ta + tb))[:, None] + h[:, None] * _GL_NODES[None, :]
    p = np.asarray(curve.point(t.ravel()), np.float64).reshape(len(ta), -1, 2) - o[:, None, :]
    d = np.asarray(curve.tangent(t.ravel()), np.float64).reshape(len(ta), -1, 2)
    sweep = 0.5 * h * ((p[..., 0] * d[..., 1] - p[..., 1] * d[..., 0]) * _GL_WEIGHTS).sum(1)
    return sweep - chord


def _check_cad_areas(mesh, rep):
    areas = getattr(mesh.prcc, "cad_areas", None)
    if areas is None or mesh.edge_param is None or not len(mesh.triangles):
        return
    pts, tri = mesh.points, mesh.triangles
    o = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    q = pts[tri] - o
    ta = 0.5 * ((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
                - (q[:, 1, 1] - q[:, 0, 1]) * (q[:, 2, 0] - q[:, 0, 0]))
    got = np.bincount(mesh.regions, ta, minlength=len(areas))[:len(areas)]
    left = np.asarray(mesh.prcc.left)[mesh.edge_curve]
    right = np.asarray(mesh.prcc.right)[mesh.edge_curve]
    perim = np.zeros(len(areas))
    for c in np.unique(mesh.edge_curve):
        crv = mesh.prcc.curves[c]
        if type(crv).__name__ == "Line":
            continue
        sel = np.flatnonzero(mesh.edge_curve == c)
        e = mesh.edges[sel]
        seg = segment_areas(crv, mesh.edge_param[sel, 0], mesh.edge_param[sel, 1], pts[e[:, 0]], pts[e[:, 1]])
        for side, sign in ((left[sel], 1.0), (right[sel], -1.0)):
            ok = side >= 0
            np.add.at(got, side[ok], sign * seg[ok])
    for side in (left, right):
        ok = side >= 0
        ell = np.hypot(*(pts[mesh.edges[ok, 1]] - pts[mesh.edges[ok, 0]]).T)
        np.add.at(perim, side[ok], ell)
    slack = CAD_AREA_RTOL * np.abs(areas) + 4.0 * float(getattr(mesh.prcc, "tol", 0.0)) * perim
    bad = np.flatnonzero(~(np.abs(got - areas) <= slack))
    if len(bad):
        r = int(bad[0])
        rep.fail(f"region {r} covers an area of {got[r]:.12g} (its triangles and the segments "
                 f"to its curves), but its CAD face has {areas[r]:.12g} by OCC")
    rep.checked["cad_area_error"] = float(np.max(np.abs(got - areas) / np.maximum(np.abs(areas), 1e-300)))


def _check_regions(mesh, rep):
    tri, reg = mesh.triangles, mesh.regions
    n = len(mesh.points)
    if len(reg) != len(tri):
        rep.fail("regions and triangles differ in length")
        return
    nreg = max(len(mesh.region_names), 1)
    if len(reg) and (reg.min() < 0 or reg.max() >= nreg):
        rep.fail("region ids out of range")
    # neighbours across non-curve edges share a region
    k = np.concatenate([undirected_keys(tri[:, i], tri[:, (i + 1) % 3], n) for i in range(3)])
    r = np.tile(reg, 3)
    order = np.argsort(k, kind="stable")
    ks, rs = k[order], r[order]
    same = ks[1:] == ks[:-1]
    curve_keys = undirected_keys(mesh.edges[:, 0], mesh.edges[:, 1], n) if len(mesh.edges) else np.zeros(0, np.int64)
    inner = same & ~np.isin(ks[1:], curve_keys)
    bad = inner & (rs[1:] != rs[:-1])
    if bad.any():
        rep.fail(f"{int(bad.sum())} non-curve edges separate different regions")
    # the triangle on each side of a curve edge is in that side's region (-1: no triangle)
    if len(mesh.edges) and mesh.prcc is not None:
        for side, want in ((0, np.asarray(mesh.prcc.left)[mesh.edge_curve]),
                           (1, np.asarray(mesh.prcc.right)[mesh.edge_curve])):
            a, b = (mesh.edges[:, 0], mesh.edges[:, 1]) if side == 0 else (mesh.edges[:, 1], mesh.edges[:, 0])
            t = triangles_on_sides(tri, n, a, b)
            got = np.where(t >= 0, reg[t], -1)
            wrong = got != want
            if wrong.any():
                e = int(np.flatnonzero(wrong)[0])
                rep.fail(f"{int(wrong.sum())} curve edges have the wrong region on their "
                         f"{'left' if side == 0 else 'right'} (first: edge {e}, region {int(got[e])}, "
                         f"expected {int(want[e])})")
    # a domain edge that is on the mesh's border must be a curve edge
    counts = np.bincount(np.searchsorted(np.unique(ks), ks))
    border = np.unique(ks)[counts == 1]
    loose = ~np.isin(border, curve_keys)
    if loose.any():
        rep.fail(f"{int(loose.sum())} border edges of the mesh lie on no input curve")
