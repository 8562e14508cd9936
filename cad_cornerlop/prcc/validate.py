"""Validation of a curve complex against Definition 1 of Pav & Walkington.

A PRCC is a set of points and non-closed curves such that (i) curve endpoints are points,
(ii) two curves meet only at common endpoints, (iii) a point lies on a curve only at its endpoints.
The checks here work in two phases:

* broad phase: every curve is drawn as a polyline (lines: one chord; other curves: a chord per
  0.04 rad of total variation), each chord gets a *sagitta* bound (twice the distance of the
  curve's mid-piece point from the chord), and a uniform grid of the chords' boxes
  (``prcc/broadphase.py``) finds chord pairs that come within ``tol + sagittas`` of each other;
* narrow phase: line/line pairs are decided on the chords themselves (they are the curves);
  every other candidate is confirmed on the exact curves by a damped Gauss-Newton search for
  the closest pair of points in the two parameter boxes.

Near a common endpoint ``v`` two curves may be tangent (zero angle, valid input), so there the
distance is judged *relative* to the distance from ``v`` (Definition 3's curve separation is a
ratio), and the pieces next to ``v`` are cut into geometric rings ``|z - v| ~ 2**-k``::

        v ---- ring K ---- ring K-1 ----------- ring 1 --------------------- ring 0 ----
           (skipped when       each ring pair is tested on its own parameter box
            both sides touch v)

Crossings closer to ``v`` than 1e-5 of the model size are not resolved (documented limit):
below that, in float64, a tangency (separation ~ r**2 curvature) cannot be told from a crossing.
"""

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from .broadphase import BoxGrid
from ..curves._eval import ARC
from ..curves.arc import CircleArc
from ..curves.ellipse import EllipseArc
from ..curves._many import pack, packable, points_at
from ..errors import GeometryError, fmt_point

_SEP = 1e-9  # relative separation below which curves near a common endpoint are said to meet
_RING_MIN = 1e-5  # innermost ring radius, relative to the model size
_NOISE_NEAR = 16 * np.finfo(np.float64).eps  # evaluation noise floor near a common endpoint
_ROUNDING = 8 * np.finfo(np.float64).eps  # a curve point's rounding, relative to its coordinates


def curve_xy(curve, t):
    """Points ``(k, 2) float64`` of ``curve`` at the parameters ``t``."""
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    return np.asarray(curve.point(t), dtype=np.float64).reshape(-1, 2)


def points_on(curves, which, ts):
    """``(sum len(ts), 2)`` points of ``curves[which[i]]`` at the parameters ``ts[i]``, in that
    order: packed curves in one compiled call, the others through :func:`curve_xy`."""
    if not len(which):
        return np.zeros((0, 2))
    sub = [curves[c] for c in which]
    ok = packable(sub)
    idx = np.repeat(np.arange(len(sub)), [len(t) for t in ts])
    t = np.concatenate(ts)
    out = np.empty((len(t), 2))
    fast = ok[idx]
    if fast.any():
        kind, off, data = pack([c for c, y in zip(sub, ok) if y])
        out[fast] = points_at(kind, off, data, (np.cumsum(ok) - 1)[idx[fast]], t[fast], False)
    start = np.cumsum([0] + [len(t) for t in ts])
    for i in np.flatnonzero(~ok):
        out[start[i]:start[i + 1]] = curve_xy(sub[i], ts[i])
    return out


def endpoints(curves, is_line):
    """``(nc, 2, 2)`` points of each curve at t0 and t1 (lines in bulk, as the LINE kernel)."""
    out = np.empty((len(curves), 2, 2))
    li = np.flatnonzero(is_line)
    if len(li):
        rec = np.array([curves[c]._record for c in li]).reshape(-1, 2, 2)
        t = np.array([(curves[c].t0, curves[c].t1) for c in li])[:, :, None]
        out[li] = (1.0 - t) * rec[:, :1] + t * rec[:, 1:]
    cs = np.flatnonzero(~np.asarray(is_line, bool))
    if len(cs):  # packed curves in one compiled call (the kernel of their point method)
        sub = [curves[c] for c in cs.tolist()]
        ok = packable(sub)
        if ok.any():
            kind, off, data = pack([x for x, y in zip(sub, ok) if y])
            t = np.array([(x.t0, x.t1) for x, y in zip(sub, ok) if y], dtype=np.float64).reshape(-1)
            out[cs[ok]] = points_at(kind, off, data, np.repeat(np.arange(len(kind)), 2), t, False).reshape(-1, 2, 2)
        for c in cs[~ok].tolist():
            out[c] = curve_xy(curves[c], [curves[c].t0, curves[c].t1])
    return out


def sample_params(curve, is_line):
    """Parameters of the broad-phase polyline: the ends for a line, ~0.04 rad per chord else."""
    if is_line:
        return np.array([curve.t0, curve.t1], dtype=np.float64)
    tv = float(curve.total_variation())
    n = int(np.clip(np.ceil(tv / 0.04) if np.isfinite(tv) else 4096, 16, 4096))
    return np.linspace(curve.t0, curve.t1, n + 1)


def polylines(points, curves, ends, is_line):
    """The broad-phase polylines ``[(params (k,), xy (k, 2)), ...]`` of the curves, ends exactly
    on their points: a line's chord, else ``xy = curve_xy(curve, sample_params(curve))``.

    Packed curves in bulk (one ``linspace`` computed for all of them as ``np.linspace`` does,
    ``start + k * step`` with the last parameter ``stop`` itself; their points in one
    ``points_at`` call), so the polylines are the same as curve by curve."""
    nc = len(curves)
    out = [None] * nc
    pe = points[ends]
    li = np.flatnonzero(is_line)
    if len(li):
        t = np.array([(curves[c].t0, curves[c].t1) for c in li.tolist()], dtype=np.float64).reshape(-1, 2)
        for c, tc, xy in zip(li.tolist(), t, pe[li].copy()):
            out[c] = (tc, xy)
    cs = np.flatnonzero(~np.asarray(is_line, bool))
    if not len(cs):
        return out
    sub = [curves[c] for c in cs.tolist()]
    t0 = np.array([c.t0 for c in sub], dtype=np.float64)
    t1 = np.array([c.t1 for c in sub], dtype=np.float64)
    tv = np.array([float(c.total_variation()) for c in sub], dtype=np.float64)
    with np.errstate(invalid="ignore"):
        n = np.where(np.isfinite(tv), np.ceil(tv / 0.04), 4096.0)
    n = np.clip(n, 16, 4096).astype(np.int64)
    step = (t1 - t0) / n
    bulk = packable(sub) & (step != 0.0)  # a zero step: np.linspace's denormal branch
    if bulk.any():
        b = np.flatnonzero(bulk)
        m = n[b] + 1
        first = np.cumsum(m) - m
        k = np.arange(int(m.sum()), dtype=np.float64) - np.repeat(first, m)
        which = np.repeat(np.arange(len(b)), m)
        t = k * step[b][which] + t0[b][which]
        t[first + m - 1] = t1[b]
        kind, off, data = pack([sub[i] for i in b.tolist()])
        xy = points_at(kind, off, data, which, t, False)
        xy[first] = pe[cs[b], 0]
        xy[first + m - 1] = pe[cs[b], 1]
        for i, tc, xc in zip(b.tolist(), np.split(t, first[1:]), np.split(xy, first[1:])):
            out[cs[i]] = (tc, xc)
    for i in np.flatnonzero(~bulk).tolist():
        c = cs[i]
        t = sample_params(curves[c], False)
        xy = curve_xy(curves[c], t)
        xy[0], xy[-1] = pe[c]
        out[c] = (t, xy)
    return out


class Segments(NamedTuple):
    """The chords of all curve polylines, flat arrays of length m."""

    a: np.ndarray  # (m, 2) float64 chord start
    b: np.ndarray  # (m, 2) float64 chord end
    cid: np.ndarray  # (m,) int64 curve of the chord
    sa: np.ndarray  # (m,) float64 parameter at a
    sb: np.ndarray  # (m,) float64 parameter at b
    sag: np.ndarray  # (m,) float64 bound on the curve's distance from the chord
    va: np.ndarray  # (m,) int64 input point at a when a is the curve's start, else -1
    vb: np.ndarray  # (m,) int64 input point at b when b is the curve's end, else -1
    k: np.ndarray  # (m,) int64 index of the chord along its curve
    last: np.ndarray  # (m,) int64 index of the curve's last chord


def segments(curves, ends, is_line, polys):
    """Flatten the polylines ``polys = [(params, xy), ...]`` into a :class:`Segments` table: the
    lines' chords first, then the other curves' (written in place: a plate's million chords)."""
    li = np.flatnonzero(is_line)
    cs = np.flatnonzero(~np.asarray(is_line, bool))
    m = np.array([len(polys[c][0]) - 1 for c in cs.tolist()], np.int64)
    nl, total = len(li), len(li) + int(m.sum())
    out = Segments(np.empty((total, 2)), np.empty((total, 2)), np.empty(total, np.int64), np.empty(total),
                   np.empty(total), np.empty(total), np.empty(total, np.int64), np.empty(total, np.int64),
                   np.empty(total, np.int64), np.empty(total, np.int64))
    if nl:
        xy = np.array([polys[c][1] for c in li.tolist()]).reshape(-1, 2, 2)
        t = np.array([polys[c][0] for c in li.tolist()]).reshape(-1, 2)
        out.a[:nl], out.b[:nl], out.cid[:nl], out.sa[:nl], out.sb[:nl] = xy[:, 0], xy[:, 1], li, t[:, 0], t[:, 1]
        out.sag[:nl], out.va[:nl], out.vb[:nl], out.k[:nl], out.last[:nl] = 0.0, ends[li, 0], ends[li, 1], 0, 0
    if len(cs):  # all other curves at once: chord j of curve c joins its points j and j + 1
        ts = np.concatenate([polys[c][0] for c in cs.tolist()])
        xy = np.concatenate([polys[c][1] for c in cs.tolist()])
        last = np.repeat(m - 1, m)
        k = np.arange(len(last)) - np.repeat(np.cumsum(m) - m, m)  # chord index along its curve
        a = np.repeat(np.cumsum(m + 1) - m - 1, m) + k  # its first point in xy
        A, B, sa, sb = out.a[nl:], out.b[nl:], out.sa[nl:], out.sb[nl:]
        np.take(xy, a, axis=0, out=A)
        np.take(xy, a + 1, axis=0, out=B)
        np.take(ts, a, out=sa)
        np.take(ts, a + 1, out=sb)
        sub = [curves[c] for c in cs.tolist()]
        ok = packable(sub)
        # a circular arc's chord between two of its points lies r (1 - cos(dt / 2)) from the arc
        # at most: its sagitta, in closed form; the first and last chords end at the input points
        # (within tol of the curve ends), so they are measured as the other curves' chords are
        radius = np.array([c.radius if y and c.kind == ARC else np.nan for c, y in zip(sub, ok)])
        arc = np.repeat(np.isfinite(radius), m) & (k != 0) & (k != last)
        out.sag[nl:][arc] = 4.0 * np.repeat(radius, m)[arc] * np.sin(0.25 * (sb[arc] - sa[arc])) ** 2
        rest = np.flatnonzero(~arc)
        tm = 0.5 * (sa[rest] + sb[rest])  # each other chord's middle parameter
        mid = np.empty((len(rest), 2))
        which = np.repeat(np.arange(len(sub)), m)[rest]
        fast = ok[which]
        if fast.any():  # packed curves in one compiled call, as points_on
            kind, off, data = pack([x for x, y in zip(sub, ok) if y])
            mid[fast] = points_at(kind, off, data, (np.cumsum(ok) - 1)[which[fast]], tm[fast], False)
        for i in np.flatnonzero(~ok).tolist():  # which is sorted: curve i's chords are a run
            here = slice(*np.searchsorted(which, [i, i + 1]))
            mid[here] = curve_xy(sub[i], tm[here])
        out.sag[nl:][rest] = 2.0 * _point_seg(mid, A[rest], B[rest])[0]
        # and room for the rounding of the points themselves: far from the origin a small
        # model's tol can be below their last bit, which the middle-point measure then picked
        # up by accident (review: a point on a 4e-7 circle at 1e8 was accepted without it)
        # (the largest coordinate of either end column by column: numpy's max along a row of
        # two is ten times slower, 0.09 s on the plate's chords)
        big = np.maximum(np.maximum(np.abs(A[:, 0]), np.abs(A[:, 1])), np.maximum(np.abs(B[:, 0]), np.abs(B[:, 1])))
        out.sag[nl:] += 1e-12 * np.hypot(B[:, 0] - A[:, 0], B[:, 1] - A[:, 1]) + _ROUNDING * big
        out.cid[nl:] = np.repeat(cs, m)
        out.va[nl:] = np.where(k == 0, np.repeat(ends[cs, 0], m), -1)
        out.vb[nl:] = np.where(k == last, np.repeat(ends[cs, 1], m), -1)
        out.k[nl:], out.last[nl:] = k, last
    return out


def _point_seg(p, a, b):
    """Distance from points p to segments ab (all ``(m, 2)``) and the nearest points."""
    ab = b - a
    l2 = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(l2 > 0, np.einsum("ij,ij->i", p - a, ab) / l2, 0.0)
    q = a + np.clip(s, 0.0, 1.0)[:, None] * ab
    return np.linalg.norm(p - q, axis=1), q


def _cross(u, v):
    return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]


def seg_seg(a, b, c, d):
    """Distance between segments ab and cd (all ``(m, 2)``) and a point where they are closest."""
    o1, o2 = _cross(b - a, c - a), _cross(b - a, d - a)
    o3, o4 = _cross(d - c, a - c), _cross(d - c, b - c)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    cands = [_point_seg(c, a, b), _point_seg(d, a, b), _point_seg(a, c, d), _point_seg(b, c, d)]
    dist = np.stack([x[0] for x in cands])
    loc = np.stack([x[1] for x in cands])
    i = np.argmin(dist, axis=0)
    out_d = dist[i, np.arange(len(a))]
    out_p = loc[i, np.arange(len(a))]
    if proper.any():
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(proper, o3 / (o3 - o4), 0.0)  # (inf or nan where not proper: unused)
        out_d = np.where(proper, 0.0, out_d)
        out_p = np.where(proper[:, None], a + s[:, None] * (b - a), out_p)
    return out_d, out_p


def closest(ca, a0, a1, cb, b0, b1, iters=40):
    """Closest points of two exact curve pieces: ``(distance, s, t, point_on_a, point_on_b)``.

    A 9 x 9 grid start, then damped Gauss-Newton on ``|A(s) - B(t)|**2`` in the box
    ``[a0, a1] x [b0, b1]`` with finite-difference derivatives (no assumption on how a curve
    class scales its tangent).
    """
    sa, sb = np.linspace(a0, a1, 9), np.linspace(b0, b1, 9)
    pa, pb = curve_xy(ca, sa), curve_xy(cb, sb)
    d2 = np.einsum("ijk,ijk->ij", pa[:, None] - pb[None], pa[:, None] - pb[None])
    i, j = np.unravel_index(np.argmin(d2), d2.shape)
    s, t = sa[i], sb[j]
    best = (float(np.sqrt(d2[i, j])), s, t, pa[i], pb[j])
    ha, hb = 1e-7 * (a1 - a0), 1e-7 * (b1 - b0)
    for _ in range(iters):
        ds = ha if s + ha <= a1 else -ha
        dt = hb if t + hb <= b1 else -hb
        p, q = curve_xy(ca, [s, s + ds]), curve_xy(cb, [t, t + dt])
        r = p[0] - q[0]
        d = float(np.hypot(r[0], r[1]))
        if d < best[0]:
            best = (d, s, t, p[0], q[0])
        if d == 0.0 or ha == 0.0 or hb == 0.0:
            break
        jac = np.column_stack(((p[1] - p[0]) / ds, -(q[1] - q[0]) / dt))
        a = jac.T @ jac
        step = -np.linalg.solve(a + (1e-9 * np.trace(a) + 1e-300) * np.eye(2), jac.T @ r)
        s_new, t_new = np.clip(s + step[0], a0, a1), np.clip(t + step[1], b0, b1)
        if abs(s_new - s) <= 1e-15 * (a1 - a0) and abs(t_new - t) <= 1e-15 * (b1 - b0):
            break
        s, t = s_new, t_new
    return best


def closest_to_point(c, a0, a1, p, iters=40):
    """Distance from point ``p`` to the piece ``[a0, a1]`` of curve ``c`` and the parameter."""
    ts = np.linspace(a0, a1, 9)
    d = np.linalg.norm(curve_xy(c, ts) - p, axis=1)
    t = ts[np.argmin(d)]
    best = (float(d.min()), t)
    h = 1e-7 * (a1 - a0)
    for _ in range(iters):
        dt = h if t + h <= a1 else -h
        q = curve_xy(c, [t, t + dt])
        r = q[0] - p
        dist = float(np.hypot(r[0], r[1]))
        if dist < best[0]:
            best = (dist, t)
        g = (q[1] - q[0]) / dt
        gg = float(g @ g)
        if gg == 0.0 or dist == 0.0:
            break
        t_new = float(np.clip(t - (g @ r) / gg, a0, a1))
        if abs(t_new - t) <= 1e-15 * (a1 - a0):
            break
        t = t_new
    return best


def check_points(points, tol):
    """Non-finite and coincident input points."""
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise GeometryError(f"point {i} has non-finite coordinates {tuple(map(float, points[i]))}", location=None)
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray") if len(points) > 1 else ()
    if len(pairs):
        i, j = sorted(pairs[0])
        raise GeometryError(f"points {i} and {j} coincide at {fmt_point(points[i])}", location=points[i])


def check_curves(points, curves, ends, is_line, polys, tol, size, label):
    """Endpoints, finiteness, zero length; then Definition 1 (ii)-(iii) on the curves."""
    cs = np.flatnonzero(~np.asarray(is_line, bool))
    cxy = np.concatenate([polys[c][1] for c in cs.tolist()]) if len(cs) else np.zeros((0, 2))
    if not np.isfinite(cxy).all():  # name the first curve that is not finite
        for c in cs.tolist():
            t, xy = polys[c]
            if not np.isfinite(xy).all():
                k = int(np.flatnonzero(~np.isfinite(xy).all(axis=1))[0])
                raise GeometryError(f"{label(c)} evaluates to non-finite coordinates at t={t[k]:.6g}", curves=(c,))
    if not curves:
        return
    raw = endpoints(curves, is_line)
    gap = np.linalg.norm(raw - points[ends], axis=2)
    bad = ~(gap <= tol)
    if bad.any():
        c, side = np.argwhere(bad)[0]
        p = raw[c, side]
        raise GeometryError(
            f"{label(c)} {'ends' if side else 'starts'} at {fmt_point(p)}, not at its point "
            f"{ends[c, side]} {fmt_point(points[ends[c, side]])}", curves=(c,), location=p)
    length = np.linalg.norm(points[ends[:, 1]] - points[ends[:, 0]], axis=1)
    if len(cs):  # each polyline's length in bulk; those near tol again as the sum it was
        npts = np.array([len(polys[c][1]) for c in cs.tolist()])
        d = np.diff(cxy, axis=0)
        piece = np.hypot(d[:, 0], d[:, 1])
        start = np.cumsum(npts) - npts
        piece[start[1:] - 1] = 0.0  # from one polyline's last point to the next one's first
        length[cs] = np.add.reduceat(piece, start)
        for c in cs[length[cs] <= 2.0 * tol].tolist():
            length[c] = np.linalg.norm(np.diff(polys[c][1], axis=0), axis=1).sum()
    if (length <= tol).any():
        c = int(np.flatnonzero(length <= tol)[0])
        p = polys[c][1][0]
        raise GeometryError(f"{label(c)} has zero length at {fmt_point(p)}", curves=(c,), location=p)
    seg = segments(curves, ends, is_line, polys)
    # broad phase on chord boxes grown by tol + sagitta (bounding-box overlap only), in two
    # levels: each curve's box (the union of its chords' boxes) first, then the chords of the
    # curves that can meet something: another curve whose box overlaps theirs, a point in
    # their box that is not one of their ends, or themselves (all but lines and the conics
    # that cannot come within tol of themselves). A chord pair or (point, chord) the one-level
    # grid would find lies in such curves' boxes, so none is missed; a plate's 6,400 holes
    # reach no chord level at all (0.21 s of grid and pairs for its million chords)
    buf = (tol + seg.sag)[:, None]
    lo, hi = np.minimum(seg.a, seg.b) - buf, np.maximum(seg.a, seg.b) + buf
    seg, lo, hi = _chords_that_may_meet(points, curves, ends, is_line, seg, lo, hi, tol)
    grid = BoxGrid(lo, hi)
    _check_point_on_curve(points, curves, ends, is_line, seg, grid, tol, label)
    i, j = grid.pairs()  # i < j
    ci, cj = seg.cid[i], seg.cid[j]
    same = ci == cj
    closed = ends[ci, 0] == ends[ci, 1]
    adjacent = same & ((np.abs(seg.k[i] - seg.k[j]) == 1)
                       | (closed & (np.abs(seg.k[i] - seg.k[j]) == seg.last[i])))
    i, j = i[~adjacent], j[~adjacent]
    shared = _shared_vertex(seg, i, j)
    dist, loc = seg_seg(seg.a[i], seg.b[i], seg.a[j], seg.b[j])
    near = dist <= tol + seg.sag[i] + seg.sag[j]
    i, j, shared, dist, loc = i[near], j[near], shared[near], dist[near], loc[near]
    both_lines = is_line[seg.cid[i]] & is_line[seg.cid[j]]
    # line/line, no common point: the chords are the curves
    hit = both_lines & (shared < 0) & (dist <= tol)
    if hit.any():
        k = int(np.flatnonzero(hit)[0])
        _raise_pair(seg.cid[i[k]], seg.cid[j[k]], loc[k], label)
    # line/line with a common point: they meet elsewhere only if one's far end lies on the other
    ll = np.flatnonzero(both_lines & (shared >= 0))
    if len(ll):
        _check_line_overlap(seg, i[ll], j[ll], shared[ll], tol, label)
    for k in np.flatnonzero(~both_lines):
        p, q = i[k], j[k]
        if shared[k] >= 0:
            _check_incident(points, curves, seg, p, q, shared[k], size, label)
        else:
            _check_pair(points, curves, ends, seg, p, q, tol, label)


def _chords_that_may_meet(points, curves, ends, is_line, seg, lo, hi, tol):
    """``(seg, lo, hi)`` restricted to the chords of the curves that may meet something (see
    :func:`check_curves`). The table holds each curve's chords as one run, lines first."""
    nc = len(curves)
    run = np.flatnonzero(np.r_[True, seg.cid[1:] != seg.cid[:-1]])  # each curve's first chord
    cid = seg.cid[run]
    clo, chi = np.empty((nc, 2)), np.empty((nc, 2))
    clo[cid], chi[cid] = np.minimum.reduceat(lo, run), np.maximum.reduceat(hi, run)
    involved = ~_apart_from_itself(curves, ends, is_line, seg, tol)
    grid = BoxGrid(clo, chi)
    i, j = grid.pairs()
    involved[i] = involved[j] = True
    p, c = grid.containing(points)
    involved[c[(ends[c, 0] != p) & (ends[c, 1] != p)]] = True
    if involved.all():
        return seg, lo, hi
    keep = np.flatnonzero(involved[seg.cid])
    return Segments(*(x[keep] for x in seg)), lo[keep], hi[keep]


def _apart_from_itself(curves, ends, is_line, seg, tol):
    """``(nc,) bool``: the curve cannot come within ``tol`` of itself away from adjacent
    chords. Lines; and arcs of circles and ellipses ``c + u cos t + v sin t`` over at most one
    turn, whose points at parameters ``a, b`` are at least ``2 s sin(|a - b| / 2)`` apart
    (``s`` the frame's smaller singular value, bounded below by ``|u x v| / sqrt(|u|^2 +
    |v|^2)``): two chords that are not adjacent are a chord's parameter step apart (at the
    least) one way round and, if the arc is open, ``2 pi - span`` the other."""
    out = np.asarray(is_line, bool).copy()
    cs = np.flatnonzero(~out)
    conic = [k for k in cs.tolist() if type(curves[k]) in (CircleArc, EllipseArc)]  # their own point()
    if not conic:
        return out
    k = np.array(conic, np.int64)
    rec = np.array([curves[c]._record for c in conic]).reshape(-1, 6)
    u, v = rec[:, 2:4], rec[:, 4:6]
    smin = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / np.sqrt((u * u).sum(1) + (v * v).sum(1))
    span = np.array([curves[c].t1 - curves[c].t0 for c in conic])
    nchord = np.bincount(seg.cid, minlength=len(curves))[k]
    step = span / np.maximum(nchord, 1)
    other_way = np.where(ends[k, 0] == ends[k, 1], np.inf, 2.0 * np.pi - span)
    sep = np.minimum(np.minimum(step, other_way), np.pi)
    out[k] = (span <= 2.0 * np.pi) & (2.0 * smin * np.sin(0.5 * sep) > 4.0 * tol)
    return out


def _shared_vertex(seg, i, j):
    """The input point two chords both end at, as ends of their curves (-1 if none)."""
    out = np.full(len(i), -1)
    for x in (seg.va, seg.vb):
        for y in (seg.va, seg.vb):
            m = (x[i] >= 0) & (x[i] == y[j])
            out[m] = x[i][m]
    return out


def _raise_pair(c1, c2, p, label, how="cross"):
    c1, c2 = sorted((int(c1), int(c2)))
    if c1 == c2:
        raise GeometryError(f"{label(c1)} intersects itself at {fmt_point(p)}", curves=(c1,), location=p)
    raise GeometryError(f"{label(c1)} and {label(c2)} {how} at {fmt_point(p)}", curves=(c1, c2), location=p)


def _check_line_overlap(seg, i, j, v, tol, label):
    far_i = np.where((seg.va[i] == v)[:, None], seg.b[i], seg.a[i])
    far_j = np.where((seg.va[j] == v)[:, None], seg.b[j], seg.a[j])
    d1, q1 = _point_seg(far_i, seg.a[j], seg.b[j])
    d2, q2 = _point_seg(far_j, seg.a[i], seg.b[i])
    bad = (d1 <= tol) | (d2 <= tol)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        p = q1[k] if d1[k] <= tol else q2[k]
        _raise_pair(seg.cid[i[k]], seg.cid[j[k]], p, label, how="overlap")


def _check_point_on_curve(points, curves, ends, is_line, seg, grid, tol, label):
    """Definition 1 (iii): a point lies on a curve only at the curve's endpoints."""
    if not len(points):
        return
    p, s = grid.containing(points)
    c = seg.cid[s]
    not_end = (ends[c, 0] != p) & (ends[c, 1] != p)
    p, s, c = p[not_end], s[not_end], c[not_end]
    d, q = _point_seg(points[p], seg.a[s], seg.b[s])
    for k in range(len(p)):
        if is_line[c[k]]:
            dist, where = d[k], q[k]
        elif d[k] <= tol + seg.sag[s[k]]:
            dist, t = closest_to_point(curves[c[k]], seg.sa[s[k]], seg.sb[s[k]], points[p[k]])
            where = curve_xy(curves[c[k]], t)[0]
        else:
            continue
        if dist <= tol:
            raise GeometryError(f"point {p[k]} lies on {label(c[k])} away from its endpoints, at "
                                f"{fmt_point(where)}", curves=(c[k],), location=where)


def _check_pair(points, curves, ends, seg, p, q, tol, label):
    """Exact check of two chords that do not touch at a common endpoint of their curves."""
    c1, c2 = seg.cid[p], seg.cid[q]
    d, _, _, z, w = closest(curves[c1], seg.sa[p], seg.sb[p], curves[c2], seg.sa[q], seg.sb[q])
    common = set(ends[c1].tolist()) & set(ends[c2].tolist())
    scale = np.abs(z).max() + np.abs(points).max()
    thr = tol
    if common:  # near a common endpoint, closeness is relative (tangent curves are valid)
        r = min(max(np.hypot(*(z - points[v])), np.hypot(*(w - points[v]))) for v in common)
        thr = min(tol, max(_SEP * r, _NOISE_NEAR * scale))
    if d <= thr:
        _raise_pair(c1, c2, 0.5 * (z + w), label)


def _rings(s_v, s_o, length, size):
    """Parameters from the far end ``s_o`` of a piece to its end ``s_v`` at a vertex, halving."""
    n = int(np.clip(np.ceil(np.log2(max(length, 1e-300) / (_RING_MIN * size))), 1, 60))
    return s_v + (s_o - s_v) * 0.5 ** np.arange(n + 1), n


def _check_incident(points, curves, seg, p, q, v, size, label):
    """Two chords of different curves both ending at input point ``v`` (one curve not a line)."""
    c1, c2 = seg.cid[p], seg.cid[q]
    pv = points[v]
    scale = np.abs(points).max() + size
    t1, _ = _rings(*_ends_at(seg, p, v), np.hypot(*(seg.a[p] - seg.b[p])), size)
    t2, _ = _rings(*_ends_at(seg, q, v), np.hypot(*(seg.a[q] - seg.b[q])), size)
    x1, x2 = curve_xy(curves[c1], t1), curve_xy(curves[c2], t2)
    m1, m2 = len(t1) - 1, len(t2) - 1
    ii, jj = np.meshgrid(np.arange(m1), np.arange(m2), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    inner = (ii == m1 - 1) & (jj == m2 - 1)
    ii, jj = ii[~inner], jj[~inner]
    d, _ = seg_seg(x1[ii], x1[ii + 1], x2[jj], x2[jj + 1])
    sag1, sag2 = _ring_sagitta(curves[c1], t1, x1), _ring_sagitta(curves[c2], t2, x2)
    near = np.minimum(np.linalg.norm(x1[ii + 1] - pv, axis=1), np.linalg.norm(x2[jj + 1] - pv, axis=1))
    cand = d <= sag1[ii] + sag2[jj] + _SEP * near + _NOISE_NEAR * scale
    for a, b in zip(ii[cand], jj[cand]):
        lo1, hi1 = sorted((t1[a], t1[a + 1]))
        lo2, hi2 = sorted((t2[b], t2[b + 1]))
        dist, _, _, z, w = closest(curves[c1], lo1, hi1, curves[c2], lo2, hi2)
        r = max(np.hypot(*(z - pv)), np.hypot(*(w - pv)))
        if dist <= max(_SEP * r, _NOISE_NEAR * scale):
            _raise_pair(c1, c2, 0.5 * (z + w), label, how="cross or overlap")


def _ring_sagitta(curve, t, x):
    """Twice the distance of each ring piece's middle point from its chord."""
    mid = curve_xy(curve, 0.5 * (t[:-1] + t[1:]))
    return 2.0 * _point_seg(mid, x[:-1], x[1:])[0]


def _ends_at(seg, s, v):
    """``(parameter at v, parameter at the other end)`` of chord ``s`` ending at point ``v``."""
    if seg.va[s] == v:
        return seg.sa[s], seg.sb[s]
    return seg.sb[s], seg.sa[s]
