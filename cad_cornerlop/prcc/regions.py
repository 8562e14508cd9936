"""Regions of a curve complex: the faces of the curve arrangement, and which region each is.

Faces are traced combinatorially (no polyline noding, so tangent curves are fine): curve c has
half-edges ``2c`` (along increasing parameter) and ``2c + 1`` (against it).  Around each point
the outgoing half-edges are sorted counter-clockwise by the direction to the point at a small
distance ``rho`` along each curve (not the tangent: tangent curves tie there).  Walking with the
face on the left, the half-edge after ``h = u -> v`` is the one just clockwise of ``twin(h)``::

              next(h)
                 ^
                 |      face
        ---h---> v <----twin(h)---   (twin(h) leaves v back towards u)

Every cycle has a signed (shoelace) area on the curves' broad-phase polylines.  In each
connected component the most negative cycle is its outer boundary; the others are bounded
faces.  A component's outer boundary lies in the smallest face of another component that
contains it (or in the unbounded face, -1).  A dangling curve thus has the same face on both
sides.  ``faces`` are shapely polygons (exterior counter-clockwise) used to locate points.
"""

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely import STRtree

from .validate import curve_xy
from ..curves.arc import CircleArc
from ..curves._many import pack, packable, points_at
from ..errors import GeometryError, fmt_point


def _out_angles(points, curves, ends, is_line, polys):
    """Angle of each half-edge leaving its start point, measured at a small distance rho."""
    nc = len(curves)
    chord = np.linalg.norm(points[ends[:, 1]] - points[ends[:, 0]], axis=1)
    first = np.r_[chord, chord]  # lines: the whole chord; curves: their first / last chord
    nl = np.flatnonzero(~np.asarray(is_line, bool))
    if len(nl):
        xy = np.array([polys[c][1][[0, 1, -2, -1]] for c in nl])  # (m, 4, 2)
        first[nl] = np.hypot(*(xy[:, 1] - xy[:, 0]).T)
        first[nc + nl] = np.hypot(*(xy[:, 2] - xy[:, 3]).T)
    rho = np.full(len(points), np.inf)
    np.minimum.at(rho, np.r_[ends[:, 0], ends[:, 1]], first)
    d = (points[ends[:, ::-1]] - points[ends]).reshape(-1, 2)  # lines: towards the other end
    if len(nl):
        # half-edges 2c (from the start, bracket [t0, t1]) and 2c + 1 (from the end, [t-1, t-2])
        h = (2 * nl[:, None] + np.arange(2)).ravel()
        c = h >> 1
        v = ends.ravel()[h]
        t = np.array([polys[k][0][[0, 1, -1, -2]] for k in nl]).reshape(-1, 2)
        d[h] = _points_at_distance(curves, c, t[:, 0], t[:, 1], points[v], 1e-3 * rho[v]) - points[v]
    ang = np.arctan2(d[:, 1], d[:, 0])
    return ang


def _points_at_distance(curves, c, lo, hi, v, rho):
    """The point of ``curves[c[i]]`` at distance ``rho[i]`` from its end ``v[i]``, by bisection
    of ``[lo[i], hi[i]]`` (the curve's first or last polyline piece, ``lo`` at ``v``): 60 steps,
    all ends at once (packed curves in one compiled call per step)."""
    c, lo, hi = np.asarray(c, np.int64), np.array(lo, np.float64), np.array(hi, np.float64)
    out = np.empty((len(c), 2))
    uc, inv = np.unique(c, return_inverse=True)
    sub = [curves[k] for k in uc.tolist()]
    ok = packable(sub)
    fast = ok[inv]
    arc = _arc_points_at_distance(sub, inv, lo, hi, v, rho, out)
    fast &= ~arc
    if fast.any():
        kind, off, data = pack([x for x, y in zip(sub, ok) if y])
        ci, a, b, vv, r = (np.cumsum(ok) - 1)[inv[fast]], lo[fast], hi[fast], v[fast], rho[fast]
        for _ in range(60):
            mid = 0.5 * (a + b)
            p = points_at(kind, off, data, ci, mid, False)
            inside = np.hypot(p[:, 0] - vv[:, 0], p[:, 1] - vv[:, 1]) < r
            a = np.where(inside, mid, a)
            b = np.where(inside, b, mid)
        out[fast] = points_at(kind, off, data, ci, 0.5 * (a + b), False)
    for i in np.flatnonzero(~fast & ~arc):
        out[i] = _point_at_distance(curves[c[i]], lo[i], hi[i], v[i], rho[i])
    return out


def _arc_points_at_distance(sub, inv, lo, hi, v, rho, out):
    """Where ``sub[inv[i]]`` is a circular arc starting (at ``lo[i]``) on ``v[i]`` itself, its
    point at distance ``rho[i]`` in closed form: a chord ``rho`` spans ``2 asin(rho / 2r)``.
    Written into ``out``; returns which. The directions agree with the bisection's to 1.2e-14
    rad on the 6,400-hole plate's 12,800 half-edges, where this halves ``_out_angles`` (0.08 ->
    0.044 s)."""
    radius = np.array([c.radius if type(c) is CircleArc else np.nan for c in sub])[inv]
    arc = np.isfinite(radius)
    if not arc.any():
        return arc
    k = np.flatnonzero(arc)
    rec = np.array([sub[j]._record for j in inv[k].tolist()]).reshape(-1, 6)
    cen, u, w = rec[:, 0:2], rec[:, 2:4], rec[:, 4:6]
    t0 = lo[k]
    p0 = cen + u * np.cos(t0)[:, None] + w * np.sin(t0)[:, None]
    r = radius[k]
    # the end on the point (to rounding: CAD ends are moved onto their points), a chord that
    # fits in the piece: else bisection, as for the other curves
    good = (np.hypot(*(p0 - v[k]).T) <= 1e-9 * rho[k]) & (rho[k] < 2.0 * r) & (hi[k] != t0)
    k, cen, u, w, t0, r = k[good], cen[good], u[good], w[good], t0[good], r[good]
    t = t0 + np.sign(hi[k] - t0) * 2.0 * np.arcsin(0.5 * rho[k] / r)
    out[k] = cen + u * np.cos(t)[:, None] + w * np.sin(t)[:, None]
    arc[:] = False
    arc[k] = True
    return arc


def _point_at_distance(curve, lo, hi, v, rho):
    """The point of ``curve`` at distance ``rho`` from its end ``v``: bisection of [lo, hi]."""
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        p = curve_xy(curve, mid)[0]
        if np.hypot(*(p - v)) < rho:
            lo = mid
        else:
            hi = mid
    return curve_xy(curve, 0.5 * (lo + hi))[0]


def arrangement(points, curves, ends, is_line, polys):
    """Faces of the arrangement of the curves (see the module docstring).

    Returns
    -------
    faces : list of shapely.Polygon
        The bounded faces, exteriors counter-clockwise.
    lf, rf : (nc,) int64
        Face on the left / right of each curve w.r.t. increasing parameter, -1 unbounded.
    """
    nc = len(curves)
    if nc == 0:
        return [], np.zeros(0, np.int64), np.zeros(0, np.int64)
    ang = _out_angles(points, curves, ends, is_line, polys)
    tail = ends.ravel()  # half-edge h leaves point ends.ravel()[h]
    order = np.lexsort((ang, tail))
    pos = np.empty_like(order)
    pos[order] = np.arange(2 * nc)
    grp_start = np.searchsorted(tail[order], tail[order], side="left")[pos]
    deg = np.bincount(tail, minlength=len(points))[tail]
    twin = np.arange(2 * nc) ^ 1
    pt = pos[twin]
    gs, dg = grp_start[twin], deg[twin]
    nxt = order[gs + (pt - gs - 1) % dg]  # clockwise of twin(h) around the head of h
    cycle = np.full(2 * nc, -1, np.int64)
    cycles = []
    for h0 in range(2 * nc):
        if cycle[h0] >= 0:
            continue
        k, h, hs = len(cycles), h0, []
        while cycle[h] < 0:
            cycle[h] = k
            hs.append(h)
            h = nxt[h]
        cycles.append(hs)
    # ring of each cycle: its half-edges' polylines, each without its last point
    seq = np.concatenate(cycles)
    cyc_len = np.array([len(hs) for hs in cycles])
    pieces = [(polys[h >> 1][1] if h % 2 == 0 else polys[h >> 1][1][::-1])[:-1] for h in seq.tolist()]
    npts = np.array([len(x) for x in pieces])
    xy = np.concatenate(pieces)
    ring_len = np.add.reduceat(npts, np.r_[0, np.cumsum(cyc_len)[:-1]])
    ring_start = np.r_[0, np.cumsum(ring_len)[:-1]]
    ring_id = np.repeat(np.arange(len(cycles)), ring_len)
    nxt_pt = np.arange(len(xy)) + 1
    nxt_pt[ring_start + ring_len - 1] = ring_start
    # shoelace about a point of the model: on raw coordinates far from the origin (survey data
    # at 1.5e6) the products cancel and a small hole's orientation comes out at random
    lo = np.array([xy[:, 0].min(), xy[:, 1].min()])  # by column: the same, a fraction of the time
    hi = np.array([xy[:, 0].max(), xy[:, 1].max()])
    loc = xy - 0.5 * (lo + hi)
    area = 0.5 * np.bincount(ring_id, loc[:, 0] * loc[nxt_pt, 1] - loc[:, 1] * loc[nxt_pt, 0], len(cycles))
    ring = lambda k: xy[ring_start[k]:ring_start[k] + ring_len[k]]  # noqa: E731
    g = coo_matrix((np.ones(nc), (ends[:, 0], ends[:, 1])), shape=(len(points),) * 2)
    comp_of_point = connected_components(g, directed=False)[1]
    comp = comp_of_point[tail[[hs[0] for hs in cycles]]]
    outer = np.zeros(len(cycles), dtype=bool)
    order_c = np.lexsort((area, comp))
    first_c = np.r_[True, comp[order_c][1:] != comp[order_c][:-1]]
    outer[order_c[first_c]] = True  # the most negative cycle of each component
    bounded = np.flatnonzero(~outer)
    face_of = np.full(len(cycles), -1, np.int64)
    face_of[bounded] = np.arange(len(bounded))
    sel = np.isin(ring_id, bounded) if len(bounded) else np.zeros(len(xy), bool)
    shells = shapely.polygons(shapely.linearrings(xy[sel], indices=np.searchsorted(bounded, ring_id[sel])))
    holes = {}
    if len(bounded):
        tree = STRtree(shells)
        ko = np.flatnonzero(outer)
        pi, fi = tree.query(shapely.points(points[tail[[cycles[k][0] for k in ko]]]), predicate="within")
        best = {}
        for i, f in zip(pi.tolist(), fi.tolist()):
            k = ko[i]
            if comp[bounded[f]] != comp[k] and (k not in best or area[bounded[f]] < area[bounded[best[k]]]):
                best[k] = f
        for k, f in best.items():
            face_of[k] = f
            if -area[k] > 0 and ring_len[k] >= 3:
                holes.setdefault(f, []).append(ring(k))
    for f, hs in holes.items():  # all holes of a face in one call (a plate has thousands)
        ids = np.repeat(np.arange(len(hs)), [len(h) for h in hs])
        rings = shapely.linearrings(np.concatenate(hs), indices=ids)
        shells[f] = shapely.polygons(shapely.linearrings(ring(bounded[f])), holes=rings)
    faces = list(shapely.orient_polygons(shells)) if len(bounded) else []
    return faces, face_of[cycle[0::2]], face_of[cycle[1::2]]


def locate(faces, xy):
    """Index of the face whose interior contains each point ``xy (k, 2)``, -1 if none."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    out = np.full(len(xy), -1, dtype=np.int64)
    if faces and len(xy):
        p, f = STRtree(faces).query(shapely.points(xy), predicate="within")
        out[p] = f
    return out


def check_sides(left, right, faces, lf, rf, polys, label):
    """Each face must be one region on every side that bounds it; returns ``face_region (F,)``.

    Detects overlapping faces (a face inside another one that does not list it as a hole)
    and regions that are not closed (a side says region r but that side is outside).
    """
    face_region = np.full(len(faces), -3, dtype=np.int64)
    witness = np.full(len(faces), -1, dtype=np.int64)
    for c in range(len(left)):
        for side, f, r in (("left", lf[c], left[c]), ("right", rf[c], right[c])):
            if f < 0:
                if r >= 0:
                    xy = polys[c][1][len(polys[c][1]) // 2]
                    raise GeometryError(
                        f"{label(c)} has region {r} on its {side}, but that side is outside every "
                        "closed loop of curves (an open boundary?)", curves=(c,), location=xy)
                continue
            if face_region[f] == -3:
                face_region[f], witness[f] = r, c
            elif face_region[f] != r:
                c0 = witness[f]
                p = faces[f].representative_point()
                raise GeometryError(
                    f"regions overlap or do not close near {fmt_point((p.x, p.y))}: {label(c0)} "
                    f"puts region {face_region[f]} there and {label(c)} puts region {r} "
                    f"(-1 = outside)", curves=(c0, c), location=(p.x, p.y))
    face_region[face_region == -3] = -1
    return face_region


def assign_regions(faces, lf, rf, holes=(), seeds=(), default_name="default", one_region=False):
    """Triangle-style regions: holes carve faces out, seeds name the face they fall in.

    Parameters
    ----------
    faces, lf, rf : from :func:`arrangement`.
    holes : (h, 2) points; the face containing one is outside the domain (-1).
    seeds : list of ``(x, y, name, max_area)``; seeds with equal ``(name, max_area)`` form one
        region.  A later seed in the same face wins (as in Triangle).  Seeds on a curve or
        outside every face are ignored.  With no seeds every bounded face is its own region.
    default_name : str
        Region of the bounded faces no seed reaches when there are seeds (Triangle gives them
        attribute 0).
    one_region : bool
        With no seeds, make all bounded faces one region ``default_name`` (Triangle's view of a
        .poly file without regional attributes) instead of one region per face.

    Returns
    -------
    left, right : (nc,) int64; names : list of str; max_area : (R,) float64; face_region : (F,)
    """
    nf = len(faces)
    if not len(seeds) and one_region:
        face_region = np.zeros(nf, dtype=np.int64)
        names, max_area = [default_name], [np.inf]
    elif not len(seeds):
        face_region = np.arange(nf, dtype=np.int64)
        names = [f"region{f}" for f in range(nf)]
        max_area = [np.inf] * nf
    else:
        keys, names, max_area = {}, [], []
        face_region = np.full(nf, -2, dtype=np.int64)
        where = locate(faces, np.array([s[:2] for s in seeds], dtype=np.float64))
        for (x, y, name, area), f in zip(seeds, where):
            area = np.inf if area is None or not area > 0 else float(area)
            k = keys.setdefault((str(name), area), len(names))
            if k == len(names):
                names.append(str(name))
                max_area.append(area)
            if f >= 0:
                face_region[f] = k
        if (face_region == -2).any():
            k = keys.get((default_name, np.inf))
            if k is None:
                k = len(names)
                names.append(default_name)
                max_area.append(np.inf)
            face_region[face_region == -2] = k
    if len(holes):
        carved = locate(faces, holes)
        face_region[carved[carved >= 0]] = -1
    ext = np.append(face_region, -1)  # index -1 -> outside
    return ext[lf], ext[rf], names, np.array(max_area, dtype=np.float64), face_region


def loop_orientation_area(xy):
    """Signed (shoelace) area of a closed polyline ``xy (k, 2)``: > 0 counter-clockwise.

    Taken about the polyline's own box centre, so coordinates far from the origin do not cancel."""
    lo = np.array([xy[:, 0].min(), xy[:, 1].min()])  # by column: the same, faster
    hi = np.array([xy[:, 0].max(), xy[:, 1].max()])
    xy = xy - 0.5 * (lo + hi)
    x, y = xy[:, 0], xy[:, 1]
    # np.roll(v, -1) without its generality (a plate has thousands of loops)
    return 0.5 * float(np.dot(x, np.concatenate((y[1:], y[:1]))) - np.dot(y, np.concatenate((x[1:], x[:1]))))


def chain_faces(faces, occ_ends, occ_uid, occ_flip, polys_of, nu):
    """Left/right of each distinct curve from faces given as loops of curves (``from_faces``).

    Parameters
    ----------
    faces : list of list of list of Curve
        ``faces[f][l][k]``: face f, loop l (0 = outer boundary, others holes), k-th curve.
    occ_ends : dict ``(f, l, k) -> (a, b)`` snapped vertex ids of the curve's start and end.
    occ_uid : dict ``(f, l, k) -> u`` distinct-curve index of each occurrence.
    occ_flip : dict ``(f, l, k) -> bool`` the occurrence runs against its distinct curve.
    polys_of : callable ``u -> (k, 2)`` polyline of distinct curve u in increasing parameter.
    nu : int, number of distinct curves.

    Returns
    -------
    left, right : (nu,) int64 (-1 where no face lies)

    Each loop's curves are chained by their endpoints (each may run either way); the loop's
    orientation is the sign of the shoelace area of its polyline through the exact curves;
    the face lies left of a counter-clockwise outer loop and right of a counter-clockwise hole.
    """
    side = np.full((nu, 2), -2, dtype=np.int64)  # [:, 0] left, [:, 1] right
    for f, loops in enumerate(faces):
        if not len(loops):
            raise GeometryError(f"face {f} has no loops")
        for l, loop in enumerate(loops):
            where = f"face {f}, loop {l}"
            if not len(loop):
                raise GeometryError(f"{where} has no curves")
            ab = [occ_ends[(f, l, k)] for k in range(len(loop))]
            if len(loop) == 1:
                fwd = [True]
                if ab[0][0] != ab[0][1]:
                    raise GeometryError(f"{where} is not closed: its only curve is open",
                                        location=loop[0].end)
            else:
                a0, b0 = ab[0]
                fwd = [bool(b0 in ab[1] or a0 not in ab[1])]  # else the gap is reported at k = 1
                cur = b0 if fwd[0] else a0
                for k in range(1, len(loop)):
                    a, b = ab[k]
                    if a == cur:
                        fwd.append(True)
                        cur = b
                    elif b == cur:
                        fwd.append(False)
                        cur = a
                    else:
                        p = loop[k - 1].end if fwd[-1] else loop[k - 1].start
                        raise GeometryError(
                            f"{where} is open: curve {k} does not start or end where curve {k - 1} "
                            f"ends, at {fmt_point(p)}", location=p)
                if cur != (a0 if fwd[0] else b0):
                    p = loop[-1].end if fwd[-1] else loop[-1].start
                    raise GeometryError(f"{where} is open: its last curve ends at {fmt_point(p)}, "
                                        "not where the first starts", location=p)
            fwd = [fw != occ_flip[(f, l, k)] for k, fw in enumerate(fwd)]  # along the distinct curve
            xy = np.concatenate([polys_of(occ_uid[(f, l, k)])[:: 1 if fw else -1][:-1]
                                 for k, fw in enumerate(fwd)])
            area = loop_orientation_area(xy)
            if area == 0.0:
                raise GeometryError(f"{where} encloses no area", location=xy[0])
            face_left = (area > 0) == (l == 0)
            for k, fw in enumerate(fwd):
                u = occ_uid[(f, l, k)]
                s = 0 if fw == face_left else 1
                if side[u, s] == -2 or side[u, s] == f:
                    side[u, s] = f
                else:
                    name = ("left", "right")[s]
                    raise GeometryError(
                        f"faces {side[u, s]} and {f} overlap: both lie on the {name} of curve {k} "
                        f"of {where}", location=polys_of(u)[len(polys_of(u)) // 2])
    side[side == -2] = -1
    return side[:, 0].copy(), side[:, 1].copy()
