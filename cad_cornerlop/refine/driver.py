"""Orchestration of the refinement: PRCC in, :class:`~cad_cornerlop.result.Mesh` out.

Python does the set-up, grows the arrays when the kernel asks, and runs the final rounds
(every bad triangle queued once more; ``size(x, y)`` evaluated vectorised on the triangles'
centroids between kernel runs, never per triangle) until a round adds no point.
"""

from __future__ import annotations

import math
import os

import numpy as np

from .._gc import paused
from ..engine.delaunay import build
from ..errors import RefinementError, fmt_point
from ..result import Mesh
from ..curves import ARC as _ARC, LINE as _LINE
from ..prcc.complex import lfs0
from ..options import (BYTES_PER_POINT, DEFLECTION_REL, FACE_DEFLECTION_REL, Options,
                       default_max_points)
from . import _curves, _kernel as K, _queues as Q
from . import _state as S
from ._construct import BALL_PER_LFS0, OFFCENTER_FACTOR, SQRT3_4
from ._odt import odt_sweep
from ._smooth import candidates, repair_all, smooth_sweep

#: When True, every mesh is checked with :meth:`Mesh.verify` before it is returned (the test
#: suite turns this on, so no mesh a test makes escapes the invariant checker).
CHECK_EVERY_MESH = False
_MAX_ROUNDS = 60


def _region_max_area(prcc, opts: Options) -> np.ndarray:
    n_reg = max(len(prcc.region_names), 1)
    amax = np.full(n_reg, np.inf)
    own = getattr(prcc, "region_max_area", None)
    if own is not None and len(own):
        amax[: len(own)] = np.minimum(amax[: len(own)], np.asarray(own, float))
    if opts.max_area is not None:
        amax = np.minimum(amax, opts.max_area)
    for r, a in opts.region_max_area.items():
        if not 0 <= int(r) < n_reg:
            from ..errors import InputError

            raise InputError(f"region_max_area names region {r}, but the input has regions 0..{n_reg - 1}")
        amax[int(r)] = min(amax[int(r)], a)
    return amax


def _areas_and_perimeter(pk, n_reg):
    """Area of each region and the total length, from the curves' chords (after the tau
    pre-split every curve turns by at most tau, so the chords are close): an estimate for the
    array sizes only."""
    p = np.asarray(pk.points, float)
    ends = np.asarray(pk.ends, np.int64)
    a, b = p[ends[:, 0]], p[ends[:, 1]]
    cross = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    area = np.zeros(n_reg)
    for side, sign in ((np.asarray(pk.left, np.int64), 1.0), (np.asarray(pk.right, np.int64), -1.0)):
        ok = (side >= 0) & (side < n_reg)
        np.add.at(area, side[ok], sign * cross[ok])
    return np.abs(area), float(np.hypot(*(b - a).T).sum())


def _bound_side(pk, opts: Options, regmax) -> np.ndarray:
    """``(nc,)`` for each curve piece, the side of the equilateral triangle at the smallest size
    bound next to it: the area bounds of the regions on its two sides, and ``size(x, y)`` at
    five points along its chord (after the tau pre-split a piece turns by at most tau, so the
    chord is near it); inf where there is none."""
    h = np.sqrt(_side_min(pk, regmax) / SQRT3_4)
    if opts.size is not None and len(h):
        p = np.asarray(pk.points, float)
        ends = np.asarray(pk.ends, np.int64)
        f = np.linspace(0.0, 1.0, 5)[None, :, None]
        xy = (p[ends[:, 0]][:, None, :] * (1.0 - f) + p[ends[:, 1]][:, None, :] * f).reshape(-1, 2)
        hs = size_values(opts.size_function, np.ascontiguousarray(xy[:, 0]),
                         np.ascontiguousarray(xy[:, 1]))
        h = np.minimum(h, hs.reshape(len(h), 5).min(1))
    return h


def _curve_max_len2(pk, parent, opts: Options, pieces=(), size=1.0, regmax=()) -> np.ndarray:
    ml = np.asarray(pk.max_length, float).copy() if getattr(pk, "max_length", None) is not None \
        else np.full(len(pk.t0), np.inf)
    if opts.curve_size is not None:
        ml = np.minimum(ml, opts.curve_size * _bound_side(pk, opts, regmax))
    for c, h in curve_max_edge(opts.max_edge, int(parent.max(initial=-1)) + 1).items():
        ml[parent == c] = np.minimum(ml[parent == c], h)
    if opts.max_deflection is None:
        delta = np.minimum(DEFLECTION_REL * size, _face_deflection(pk, pieces, len(regmax)))
    else:
        delta = np.full(len(ml), float(opts.max_deflection))
    if len(pieces) and np.isfinite(delta).any():
        ml = np.minimum(ml, deflection_length(pieces, delta))
    return ml * ml


def _face_deflection(pk, pieces, n_reg) -> np.ndarray:
    """``(nc,)`` the default chordal tolerance's bound from the faces on each curve piece's two
    sides: :data:`~cad_cornerlop.options.FACE_DEFLECTION_REL` times the face's area over its
    boundary length, both from the exact curves (a lens of two arcs has no area between its
    chords; inf where no face is next to a piece). Lines and conics in closed form, other
    curves by one 16-point rule per half piece (``quick``): an estimate for a tolerance, where
    the adaptive rule cost 12 s on a sketch with OCC offset curves evaluated in Python."""
    from ..curves.measure import region_measures

    p = np.asarray(pk.points, float)
    origin = 0.5 * (p.min(axis=0) + p.max(axis=0)) if len(p) else np.zeros(2)
    area, length = region_measures(pieces, pk.left, pk.right, n_reg, tuple(map(float, origin)),
                                   quick=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        own = np.where(length > 0, FACE_DEFLECTION_REL * np.abs(area) / length, np.inf)
    return _side_min(pk, own)


def _side_min(pk, per_region) -> np.ndarray:
    """``(nc,)`` for each curve piece, the smaller of ``per_region`` of the regions on its two
    sides (inf where neither side is a region)."""
    out = np.full(len(pk.t0), np.inf)
    for side in (np.asarray(pk.left, np.int64), np.asarray(pk.right, np.int64)):
        ok = (side >= 0) & (side < len(per_region))
        out[ok] = np.minimum(out[ok], per_region[side[ok]])
    return out


def curve_max_edge(max_edge, n_curves) -> dict:
    """``Options.max_edge`` as a dict of curve index to length: a number applies to every
    curve; a curve index must exist (group names and CAD selections are resolved by
    :func:`cad_cornerlop.mesh`, which knows the groups)."""
    from ..errors import InputError

    if not isinstance(max_edge, dict):
        if isinstance(max_edge, (int, float)):
            return dict.fromkeys(range(n_curves), float(max_edge))
        raise InputError("option max_edge: CAD selections need cad_cornerlop.mesh (which reads "
                         "the CAD edges); refine() takes a length or curve indices")
    out = {}
    for c, h in max_edge.items():
        if isinstance(c, str):
            raise InputError(f"option max_edge names group {c!r}: group names need "
                             "cad_cornerlop.mesh with that group in boundaries")
        if not 0 <= int(c) < n_curves:
            raise InputError(f"option max_edge names curve {int(c)}, but the input has curves "
                             f"0..{n_curves - 1}")
        out[int(c)] = min(float(h), out.get(int(c), math.inf))
    return out


def deflection_length(curves, delta, samples=64):
    """``(nc,)`` the longest chord of each curve that keeps within ``delta`` (a number, or one
    per curve) of it: the chord of
    a circle of radius 1/k whose sagitta is ``delta``, k the curve's largest curvature (exact for
    circular arcs; for other curves the turning of the tangent over ``samples`` equal parameter
    steps divided by their chord, the largest of these, times 1.25 for what falls between the
    samples). Lines, and curves no more curved than 1/delta: inf."""
    out = np.full(len(curves), np.inf)
    deltas = np.broadcast_to(np.asarray(delta, np.float64), (len(curves),))
    kinds = np.array([getattr(crv, "kind", -1) for crv in curves], dtype=np.int64)
    arcs = np.flatnonzero(kinds == _ARC)
    if len(arcs):  # circular arcs (a plate's 83k pre-split pieces) in bulk, the same operations
        k = 1.0 / np.array([curves[c].radius for c in arcs.tolist()], dtype=np.float64)
        with np.errstate(divide="ignore"):
            r = np.where(k > 0, 1.0 / k, np.inf)
        d = deltas[arcs]
        ok = (d < r) & (r < np.inf)
        out[arcs[ok]] = 2.0 * np.sqrt(2.0 * r[ok] * d[ok] - d[ok] * d[ok])
    for c in np.flatnonzero((kinds != _LINE) & (kinds != _ARC) & np.isfinite(deltas)).tolist():
        crv, delta = curves[c], float(deltas[c])
        t = np.linspace(crv.t0, crv.t1, samples + 1)
        d = np.asarray(crv.tangent(t), np.float64).reshape(-1, 2)
        p = np.asarray(crv.point(t), np.float64).reshape(-1, 2)
        turn = np.abs(np.angle(np.exp(1j * np.diff(np.arctan2(d[:, 1], d[:, 0])))))
        step = np.hypot(*np.diff(p, axis=0).T)
        with np.errstate(divide="ignore", invalid="ignore"):
            k = 1.25 * float(np.nanmax(np.where(step > 0, turn / step, 0.0)))
        r = 1.0 / k if k > 0 else np.inf  # k = inf or nan (a cusp at an end): no bound from it
        if delta < r < np.inf:  # radius <= delta: even a half circle keeps within delta
            out[c] = 2.0 * math.sqrt(2.0 * r * delta - delta * delta)
    return out


def _rounds(st, status, opts, regmax, margin, work, progress, est, drops):
    """Give rule 13 another go at what it left: the bad triangles it skipped (in a ball B(q),
    or with no floating-point room for their point; a later insertion nearby, a ball that
    shrank, may have freed them), every bad triangle after a dropped queue push (``drops``:
    cnt[QT_DROP] before the last run) or a lost skip list, and with a size function every
    triangle checked exactly at its centroid (the kernel interpolated it on a grid). Stops when
    a round adds no point."""
    for _ in range(_MAX_ROUNDS):
        if status != K.DONE:
            break
        nv0 = int(st.cnt[S.NV])
        if opts.size is not None:
            Q.requeue_skipped(st)
            _apply_size(st, opts.size_function, regmax)
        elif int(st.cnt[S.QT_DROP]) > drops or st.cnt[S.SKIP_LOST]:
            Q.requeue_bad(st)
        elif st.cnt[S.N_SKIPPED] == 0 or Q.requeue_skipped(st) == 0:
            break
        drops = int(st.cnt[S.QT_DROP])
        st, status = _run(st, margin, work, progress, est)
        if int(st.cnt[S.NV]) == nv0:
            break
    return st, status


#: Smoothing, then repair by rules 11-13, at most this many times.
_SMOOTH_CYCLES = 4

#: Smoothing works on stars with an angle below this (degrees).
SMOOTH_TARGET = 38.0


def _sweeps(st, todo, sweeps, full, sweep):
    """Up to ``sweeps`` calls of ``sweep(todo, keep, tmask) -> moved`` (a compiled sweep over the
    points ``todo`` that records in ``keep[:moved]`` the ones it moved and in ``tmask`` the
    triangle slots it rewrote; ``-moved - 1`` when a flip cascade outgrew its stack), until
    nothing moves: the first ``full`` over ``todo``, the others over the points still moving.
    Returns the rewritten slots, or None after a :func:`_smooth.repair_all` (any slot may have
    changed)."""
    tmask = np.zeros(len(st.tri), np.bool_)
    full_repair = False
    keep = np.empty_like(todo)
    for k in range(int(sweeps)):
        moved = sweep(todo, keep, tmask)
        if moved < 0:
            repair_all(st.xy, st.tri, st.nbr, st.vtri, st.vinc, st.inext, st.sa, st.sb, st.tmax,
                       int(st.cnt[S.NT]), tmask)
            full_repair = True
            moved = -moved - 1
        if moved == 0:
            break
        if k >= full - 1:
            todo = keep[:moved].copy()
    return None if full_repair else np.flatnonzero(tmask[: int(st.cnt[S.NT])])


def _smooth(st, acute, min_angle, sweeps):
    """``sweeps`` sweeps of :func:`_smooth.smooth_sweep` over the free points with a star
    below the target (:func:`_sweeps`: two full sweeps, then the moving points)."""
    balls = np.flatnonzero(acute & (st.bd2 > 0)).astype(np.int64)
    n_in, nv = int(st.cnt[S.N_IN]), int(st.cnt[S.NV])
    sin2k = math.sin(math.radians(min_angle)) ** 2
    target = math.sin(math.radians(max(SMOOTH_TARGET, min_angle))) ** 2
    todo = candidates(st.xy, st.tri, st.treg, n_in, nv, int(st.cnt[S.NT]), target)
    return _sweeps(st, todo, sweeps, 2, lambda todo, keep, tmask: smooth_sweep(
        st, balls, todo, keep, sin2k, target, 6, True, tmask))


#: ODT sweeps over every Steiner point before the sweeps go over the moving ones only.
_ODT_FULL = 2


def _odt(st, acute, min_angle, sweeps):
    """``sweeps`` sweeps of :func:`_odt.odt_sweep` (size-evening ODT steps) over every Steiner
    point (:func:`_sweeps`: ``_ODT_FULL`` full sweeps, then the moving points)."""
    balls = np.flatnonzero(acute & (st.bd2 > 0)).astype(np.int64)
    sin2k = math.sin(math.radians(min_angle)) ** 2
    n_in, nv = int(st.cnt[S.N_IN]), int(st.cnt[S.NV])
    todo = np.arange(n_in, nv)  # (in the order of the triangles' slots, or in strips: slower)
    return _sweeps(st, todo, sweeps, _ODT_FULL, lambda todo, keep, tmask: odt_sweep(
        st, balls, todo, sin2k, True, tmask, keep))


def _with_arc_records(curves, acute, deg):
    """Append the circle records of Section 6's pseudo-input arcs to the packed curves:
    S.N_ARC_GEN generations of one record per curve at every lopped corner (filled by the
    kernel). Returns the curves and ``(arc0, arcn, n_real)`` for :func:`_state.allocate`."""
    kind, off, data, left, right, maxlen2 = (np.asarray(a) for a in curves)
    n_real = len(kind)
    arcn = np.where(acute, deg, 0).astype(np.int64)
    per = S.N_ARC_GEN * arcn
    arc0 = np.where(acute, n_real + np.cumsum(per) - per, -1).astype(np.int64)
    n_new = int(per.sum())
    rec = 6  # ARC: cx cy ux uy vx vy
    kind = np.r_[kind, np.full(n_new, _ARC, np.int64)]
    off = np.r_[off[:-1], off[-1] + rec * np.arange(n_new + 1)]
    data = np.r_[data, np.zeros(rec * n_new)]
    left = np.r_[left, np.full(n_new, -1, np.int64)]
    right = np.r_[right, np.full(n_new, -1, np.int64)]
    maxlen2 = np.r_[maxlen2, np.full(n_new, np.inf)]
    return (kind, off, data, left, right, maxlen2), (arc0, arcn, n_real)


def initial_ball_radius(pts, corners) -> np.ndarray:
    """d_0(p) = (sqrt 2 - 1) lfs_0(p) at the input points ``corners`` (steps 3-4): lfs_0 the
    distance to the nearest other input point (:func:`~cad_cornerlop.prcc.lfs0`).  The one
    home of d_0 in Python; the kernel's ``_balls.lop_corners`` takes lfs_0 from D(P) and the
    same constant ``BALL_PER_LFS0``."""
    return BALL_PER_LFS0 * lfs0(pts, corners)


def _ball_caps(pts, regmax, opts, ends, maxlen2, acute) -> np.ndarray:
    """Cap on d(p)^2 at each input point: (h / 2)^2 for the target edge length h (from the
    smallest area bound, and the least of the size function over B(p, 2 d(p))), and half the
    max edge length of the curves at p, squared (else the subcurve p-x would be split inside
    B(p), against Lemma 3); inf without size control.

    Why 2 d(p): rule 13 leaves a triangle alone, too big or not, when its circumcentre c is in
    B(p). Its circumcircle is empty of p, so its radius is below |c - p| < d(p): the triangle
    lies within 2 d(p) of p and its area is below (3 sqrt 3 / 4) d^2 <= (3 sqrt 3 / 16) h^2, under
    the bound sqrt(3) / 4 h^2, if h is the least size anywhere there (its centroid included).
    The least is taken over rings of samples (the corners' d_0(p) is used when smaller)."""
    cap = np.full(len(pts), np.inf)
    ends = np.asarray(ends, np.int64)
    for e in (0, 1):  # half the max edge: the subcurve p-x then stays clear of the length test
        np.minimum.at(cap, ends[:, e], 0.25 * maxlen2)
    amin = float(np.min(regmax)) if len(regmax) else np.inf
    if np.isfinite(amin):
        cap = np.minimum(cap, amin / math.sqrt(3.0))  # (h / 2)^2 with sqrt(3) / 4 h^2 = amin
    if opts.size is not None:
        h = size_values(opts.size_function, pts[:, 0], pts[:, 1])
        cap = np.minimum(cap, 0.25 * h * h)
        corners = np.flatnonzero(acute)
        if len(corners):
            d0 = initial_ball_radius(pts, corners)
            ang = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
            ring = np.stack([np.cos(ang), np.sin(ang)], 1)
            frac = np.array([0.25, 0.5, 0.75, 1.0])
            for _ in range(3):  # d shrinks with the cap, and so does the disk it covers
                d = np.minimum(np.sqrt(cap[corners]), d0)
                xy = (pts[corners, None, None, :] + (2.0 * d)[:, None, None, None]
                      * frac[None, :, None, None] * ring[None, None, :, :]).reshape(-1, 2)
                hs = size_values(opts.size_function, xy[:, 0], xy[:, 1])
                hmin = hs.reshape(len(corners), -1).min(1)
                cap[corners] = np.minimum(cap[corners], 0.25 * hmin * hmin)
    return cap


def available_memory() -> int:
    """Bytes of memory this process may still take (Linux: MemAvailable; else all of it)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (OSError, ValueError, AttributeError):
        return 1 << 62


def _refuse_what_cannot_fit(points, opts):
    """An InputError, before anything is allocated, when the arrays for the estimated mesh
    cannot fit in memory (about ``BYTES_PER_POINT`` per point at the peak)."""
    need, have = points * BYTES_PER_POINT, available_memory()
    if need <= have:
        return
    from ..errors import InputError

    asked = ", ".join(f"{k}={getattr(opts, k)!r}" for k in ("max_area", "region_max_area", "size")
                      if getattr(opts, k) not in (None, {})) or "the input's own size bounds"
    fits = max(3, int(0.5 * have / BYTES_PER_POINT))
    raise InputError(
        f"{asked} asks for about {points:.3g} mesh points (about {need / 2**30:.1f} GiB of "
        f"working memory), more than the {have / 2**30:.1f} GiB this machine has available; "
        f"raise the size bound, or pass max_points={fits} (what fits, with room to spare) to "
        "stop there with a partial mesh (RefinementError.result)")


def _out_of_memory(points):
    from ..errors import RefinementError

    raise RefinementError(f"out of memory growing the mesh arrays to {points} points "
                          f"(about {points * BYTES_PER_POINT / 2**30:.1f} GiB); raise the size "
                          "bound or lower max_points") from None


def _message(st, status) -> str:
    nv = int(st.cnt[S.NV])
    doing = {K.DOING_BALL: "splitting protective balls (rule 11)",
             K.DOING_CURVE: "splitting encroached subcurves (rule 12)",
             K.DOING_TRI: "splitting bad triangles (rule 13)"}.get(int(st.cnt[S.LAST_KIND]), "setting up")
    v = int(st.cnt[S.LAST_V])
    where = f" near {fmt_point(st.xy[v])}" if 0 <= v < nv else ""
    s = int(st.cnt[S.SHRUNK])
    if status == K.STUCK and s >= 0:
        a, b = int(st.sa[s]), int(st.sb[s])
        n_in = int(st.cnt[S.N_IN])
        at = next((p for p in (a, b) if p < n_in), a)
        length = float(np.hypot(*(st.xy[a] - st.xy[b])))
        return (f"refinement stopped while {doing}: the curve edges at "
                f"{fmt_point(st.xy[at])} were split down to {length:.3g} "
                "(2^-40 of the model's size) and still had to be split; a corner whose "
                "triangles cannot reach min_angle does this (e.g. a 100 deg corner above 32 "
                "deg): lower min_angle, or check the input for a tiny feature there")
    if status == K.CAP:
        return (f"refinement hit max_points={int(st.cnt[S.MAX_POINTS])} while {doing}{where}; "
                "raise max_points, relax min_angle / max_area, or check the input for tiny features")
    return (f"refinement stuck while {doing}{where}: a split point could not be placed in "
            "floating point (features near the limit of double precision)")


def _run(st, margin, work, progress=None, estimate=0):
    """Run the kernel to completion, growing the arrays whenever it asks; with ``progress``,
    pause every ~2% of ``estimate`` points to call ``progress(points, estimate)``."""
    sbuf = np.empty(len(st.sa), np.int64)
    chunk = max(20_000, estimate // 50)
    optimal = True if st.par[S.STEINER] == 1.0 else None  # None: optimal points not compiled
    while True:
        st.cnt[S.BUDGET] = st.cnt[S.NV] + chunk if progress is not None else np.iinfo(np.int64).max
        status = K.run(st, sbuf, work, margin, optimal)
        while status == K.ARC_STEP:  # Section 6's arcs (ball_arcs=True): a kernel of their own
            from . import _arcs

            status = _arcs.step(st, sbuf, work)
            if status == _arcs.STEPPED:
                status = K.run(st, sbuf, work, margin, optimal)
        if status == K.GROW:
            try:
                st = S.grow(st, margin)
            except MemoryError:
                _out_of_memory(2 * len(st.xy))
            sbuf = np.empty(len(st.sa), np.int64)
            continue
        if status == K.PAUSE:
            progress(int(st.cnt[S.NV]), max(estimate, int(st.cnt[S.NV])))
            continue
        return st, status


@paused()
def refine(prcc, opts: Options | None = None, *, progress=None) -> Mesh:
    """Mesh a PRCC with Algorithm 1; see :func:`cad_cornerlop.mesh` for the parameters.

    Raises
    ------
    RefinementError
        The point cap was hit (the partial mesh is in ``err.result``), or a split point could
        not be represented in floating point.
    """
    opts = opts or Options()
    if not ((np.asarray(prcc.left) >= 0).any() or (np.asarray(prcc.right) >= 0).any()):
        from ..errors import GeometryError

        raise GeometryError(
            f"the input's {len(prcc.curves)} curves enclose no region: nothing to mesh "
            "(a face needs a closed loop of curves; a .poly file needs segments all around, "
            "as with Triangle's -c)")
    pr = prcc.presplit(opts.tau)
    pk = pr.packed()
    parent = np.asarray(getattr(pr, "parent", np.arange(len(pk.t0))), np.int64)
    pts = np.ascontiguousarray(pk.points, np.float64)
    n_in = len(pts)
    nc = len(pk.t0)
    acute = np.ascontiguousarray(pr.acute_corners(opts.lop_angle), np.bool_)

    tri0, nbr0, vtri0, nt0, same = build(pts)
    if (same >= 0).any():  # validation snaps coincident points; this guards hand-made PRCCs
        from ..errors import GeometryError

        i = int(np.flatnonzero(same >= 0)[0])
        raise GeometryError(f"input points {int(same[i])} and {i} coincide at {tuple(map(float, pts[i]))}",
                            location=pts[i])

    regmax = _region_max_area(pr, opts)
    bbox_area = float(np.prod(pts.max(0) - pts.min(0)))
    max_points = opts.max_points or default_max_points(n_in, bbox_area, opts)

    deg = np.bincount(np.asarray(pk.ends, np.int64).ravel(), minlength=n_in)
    margin = int(16 + 2 * deg.max(initial=0))
    # points: about 0.93 area / max_area per region from the size bound (the CAD plate at 1M
    # triangles: 0.93), boundary points about perimeter / h; the arrays grow (doubling) if short
    reg_area, perimeter = _areas_and_perimeter(pk, len(regmax))
    bounded = np.isfinite(regmax) & (reg_area > 0)
    est = n_in + 4 * nc + 64 + int(np.sum(1.1 * reg_area[bounded] / regmax[bounded]))
    # room for the set-up (corner lopping adds at most one point per curve end) whatever
    # max_points is: set-up does not stop to grow the arrays
    cap_v = max(1024, min(est, max_points + margin + 16) + 2 * margin, n_in + 2 * nc + 4 * margin)
    _refuse_what_cannot_fit(cap_v, opts)
    cap_t = 2 * cap_v + 16
    cap_s = max(3 * nc + 2 * margin, 4096)
    if bounded.any() and opts.size is None:
        h = math.sqrt(4.0 * float(np.min(regmax[bounded])) / math.sqrt(3.0))
        cap_s = max(cap_s, 2 * n_in + int(2.0 * perimeter / h))
    else:
        cap_s = max(cap_s, cap_v)

    kappa = math.radians(opts.min_angle)
    par = np.zeros(S.N_PAR)
    par[S.SIN_KAPPA] = math.sin(kappa)
    par[S.BETA] = opts.beta
    par[S.SPLIT_MODE] = 1.0 if opts.split == "angle" else 0.0
    aim = math.radians(opts.min_angle if opts.offcenter_angle is None else opts.offcenter_angle)
    par[S.OFFCENTER] = OFFCENTER_FACTOR / math.tan(aim / 2.0) if (opts.steiner != "circumcenter" and kappa > 0) else 0.0
    # optimal points above 30 deg: not nearer the shortest edge than the off-centre (B < 1
    # there, and at 33 deg a corner's edges shrank geometrically until no point could be
    # placed); with circumcentres, the off-centre kappa would give
    if par[S.SIN_KAPPA] ** 2 > 0.25:
        par[S.OPT_FLOOR] = par[S.OFFCENTER] or OFFCENTER_FACTOR / math.tan(kappa / 2.0)
    par[S.STEINER] = 1.0 if opts.steiner == "optimal" else 0.0
    diag2 = float(((pts.max(0) - pts.min(0)) ** 2).sum())
    par[S.EXP0] = math.frexp(diag2)[1] - 120
    par[S.TINY2] = diag2 * 2.0 ** -80

    curves = (pk.kind, pk.off, pk.data, pk.left, pk.right,
              _curve_max_len2(pk, parent, opts, pr.curves, prcc.size, regmax))
    arcs = None
    if opts.ball_arcs and acute.any():
        curves, arcs = _with_arc_records(curves, acute, deg)
        cap_v += 12 * int(deg[acute].sum())
        cap_t = 2 * cap_v + 16
        cap_s += 12 * int(deg[acute].sum())
    hgrid, hpar = (None, None) if opts.size is None else _size_grid(opts.size_function, pr)
    par[S.ARCS] = 1.0 if arcs is not None else 0.0
    try:
        st = S.allocate(n_in, cap_v, cap_t, cap_s, curves, regmax, par, max_points, hgrid, hpar, arcs)
    except MemoryError:
        _out_of_memory(cap_v)
    st.xy[:n_in] = pts
    st.tri[:nt0] = tri0
    st.nbr[:nt0] = nbr0
    st.vtri[:n_in] = vtri0
    st.cnt[S.NV] = n_in
    st.cnt[S.NT] = nt0

    with _curves.python_curves(pr.curves):  # kind-4 curves call back into these (this thread's)
        work = np.empty(int(deg.max(initial=0)) + 8, np.int64)
        st.cnt[S.BUDGET] = np.iinfo(np.int64).max
        if not K.setup(st, np.ascontiguousarray(pk.ends, np.int64), np.asarray(pk.t0, float),
                       np.asarray(pk.t1, float), acute,
                       _ball_caps(pts, regmax, opts, pk.ends, st.cmaxlen2[:nc], acute),
                       np.empty(cap_s, np.int64), work):
            raise RefinementError(_message(st, K.STUCK))
        drops = int(st.cnt[S.QT_DROP])
        st, status = _run(st, margin, work, progress, est)
        st, status = _rounds(st, status, opts, regmax, margin, work, progress, est, drops)

        def repair(st, touched):
            # whatever a move spoiled (a subcurve it encroached, a triangle below kappa, an area
            # bound broken by a flip) goes back through rules 11-13. Only the rewritten
            # triangles can have changed (touched; None: any of them).
            if touched is None:
                Q.requeue_all(st)
            else:
                Q.requeue_some(st, touched)
            drops = int(st.cnt[S.QT_DROP])
            st, status = _run(st, margin, work, progress, est)
            return _rounds(st, status, opts, regmax, margin, work, progress, est, drops)

        if opts.coarsen and status == K.DONE:  # before smoothing, which then polishes the rest
            # smoothing moves the triangles' centroids, where a size function is checked
            # exactly, and the repair then adds more points than another pass takes out
            # (a graded disk: 1102 points after one pass, 1121 after three): one pass there
            passes = opts.coarsen if opts.size is None else 1
            for cycle in range(passes):
                got = _coarsen(st, opts, acute)
                if opts.size is not None:  # the exact size at the centroids, as after refinement
                    st, status = _rounds(st, status, opts, regmax, margin, work, progress, est,
                                         int(st.cnt[S.QT_DROP]))
                if got == 0 or cycle == passes - 1 or status != K.DONE:
                    break
                # relax the points left: smoothing gives their stars room for more removals
                st, status = repair(st, _smooth(st, acute, opts.min_angle, _COARSEN_SWEEPS))
                if status != K.DONE:
                    break
        if opts.odt and status == K.DONE:  # even the sizes first; the angle smoothing follows
            st, status = repair(st, _odt(st, acute, opts.min_angle, opts.odt))
        for _ in range(_SMOOTH_CYCLES if opts.smooth else 0):
            if status != K.DONE:
                break
            nv0 = int(st.cnt[S.NV])
            st, status = repair(st, _smooth(st, acute, opts.min_angle, opts.smooth))
            if int(st.cnt[S.NV]) == nv0:  # smooth again only if the repair added points
                break
        mesh = _to_mesh(st, pr, prcc, parent, acute, opts, completed=status == K.DONE)
    if status != K.DONE:
        raise RefinementError(_message(st, status), result=mesh)
    if CHECK_EVERY_MESH:
        mesh.verify()
    return mesh


#: Coarsening sweeps over the Steiner points per pass (a removal can free a neighbour's).
_COARSEN_PASSES = 3

#: Sweeps of smoothing between two coarsening passes.
_COARSEN_SWEEPS = 3


def _coarsen(st, opts, acute) -> int:
    """Remove the Steiner points the mesh does not need (``_coarsen.coarsen``), then merge
    pairs of free ones (``_coarsen.collapse``); returns how many went (they keep their slots,
    with ``vtri = -1``)."""
    from . import _coarsen as C

    sin2k = math.sin(math.radians(opts.min_angle)) ** 2
    balls = np.flatnonzero(acute & (st.bd2 > 0)).astype(np.int64)
    got = int(C.coarsen(st, sin2k, balls, _COARSEN_PASSES))
    return got + int(C.collapse(st, sin2k, balls, _COARSEN_PASSES))


_GRID = 384


def _size_grid(size, pr):
    """The size function sampled on a grid over the input's bounding box (one vectorised call);
    the kernel interpolates it, and the rounds then check the exact values at the centroids."""
    x0, y0, x1, y1 = pr.bbox
    pad = 0.01 * max(x1 - x0, y1 - y0)
    xs = np.linspace(x0 - pad, x1 + pad, _GRID)
    ys = np.linspace(y0 - pad, y1 + pad, _GRID)
    gx, gy = np.meshgrid(xs, ys)
    h = size_values(size, gx.ravel(), gy.ravel()).reshape(gx.shape)
    hpar = np.array([xs[0], ys[0], 1.0 / (xs[1] - xs[0]), 1.0 / (ys[1] - ys[0])])
    return np.ascontiguousarray(h), hpar


def size_values(size, x, y) -> np.ndarray:
    """``size(x, y)`` as a float array of the shape of ``x`` (a scalar is broadcast), or an
    :class:`~cad_cornerlop.InputError` saying what is wrong with it: an exception, values that
    are not numbers, the wrong shape, or values that are not positive and finite."""
    from ..errors import InputError

    try:
        raw = size(x, y)
    except Exception as exc:
        raise InputError(f"option size: size(x, y) raised {type(exc).__name__}: {exc} "
                         f"(called with arrays of {len(x)} points)") from exc
    try:
        h = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"option size: size(x, y) must return numbers, got {type(raw).__name__} "
                         f"{raw!r:.60}") from None
    if h.shape not in ((), np.shape(x)):
        raise InputError(f"option size: size(x, y) returned shape {h.shape} for {len(x)} points; "
                         "it must return one value per point (or one for all)")
    # writable and contiguous: a read-only array (broadcast_to gives one) reaching a kernel
    # compiles a second specialisation of its whole call tree
    h = np.require(np.broadcast_to(h, np.shape(x)), np.float64, ["C", "W"])
    ok = np.isfinite(h) & (h > 0)
    if not ok.all():
        bad = int(np.flatnonzero(~ok.ravel())[0])
        where = (float(np.ravel(x)[bad]), float(np.ravel(y)[bad]))
        raise InputError(f"option size: size(x, y) must be positive and finite; got "
                         f"{h.ravel()[bad]} at {tuple(round(v, 12) for v in where)}")
    return h


def _apply_size(st, size, regmax) -> int:
    """One size round: tmax of every domain triangle from size() at its centroid."""
    nt = int(st.cnt[S.NT])
    tri = st.tri[:nt]
    inside = (st.treg[:nt] >= 0) & (tri[:, 0] >= 0) & (tri[:, 1] >= 0) & (tri[:, 2] >= 0)
    ids = np.flatnonzero(inside)
    if not len(ids):
        return 0
    cen = st.xy[tri[ids]].mean(axis=1)
    h = size_values(size, cen[:, 0], cen[:, 1])
    st.tmax[ids] = np.minimum(st.tmax[ids], SQRT3_4 * h * h)
    return int(Q.requeue_bad(st))


def _to_mesh(st, pr, prcc, parent, acute, opts, completed) -> Mesh:
    nv, nt, ns = (int(st.cnt[i]) for i in (S.NV, S.NT, S.NS))
    tri = st.tri[:nt]
    # (column by column: numpy's min over an axis of length 3 is ~10x slower)
    keep = (st.treg[:nt] >= 0) & (tri[:, 0] >= 0) & (tri[:, 1] >= 0) & (tri[:, 2] >= 0)
    sc = st.sc[:ns]
    real = np.flatnonzero((sc >= 0) & (sc < st.cnt[S.NC_REAL]))  # not Section 6's arcs
    sc = sc[real]
    edges = np.stack([st.sa[real], st.sb[real]], axis=1)
    points = st.xy[:nv]
    n_removed = 0
    alive = st.vtri[:nv] >= 0 if opts.coarsen else None  # coarsening's points have vtri -1
    if alive is not None and not alive.all():
        # coarsening took points out: renumber the rest (input points come first and stay)
        n_removed = int(nv - alive.sum())
        new_id = np.cumsum(alive) - 1
        points = points[alive]
        tri = np.where(tri >= 0, new_id[np.maximum(tri, 0)], -1)
        edges = new_id[edges]
    sta, stb = st.sta[real], st.stb[real]
    order = np.lexsort((sta, sc))
    lopped = np.flatnonzero(acute & (st.bd2 > 0))
    src = np.asarray(getattr(prcc, "source", np.arange(len(prcc.curves))), np.int64)
    return Mesh(
        points=points.copy(),
        triangles=tri[keep].copy(),
        regions=st.treg[:nt][keep].copy(),
        edges=edges[order],
        edge_curve=parent[sc[order]],
        edge_param=np.stack([sta, stb], axis=1)[order],
        curve_source=src,
        region_names=list(prcc.region_names),
        lopped=lopped,
        ball_radius=np.sqrt(st.bd2[lopped]),
        n_input=int(st.cnt[S.N_IN]),
        min_angle=float(opts.min_angle),
        completed=completed,
        prcc=prcc,
        stats={
            "ball_splits": int(st.cnt[S.N_BALL_SPLIT]),
            "curve_splits": int(st.cnt[S.N_CURVE_SPLIT]),
            "steiner_triangle": int(st.cnt[S.N_CIRC]),
            "rejected": int(st.cnt[S.N_REJECT]),
            "skipped_in_ball": int(st.cnt[S.N_SKIP_BALL]),
            "skipped_numeric": int(st.cnt[S.N_SKIP_OTHER]),
            "ball_arc_points": int(st.cnt[S.N_ARC_POINT]),
            "ball_arcs_retired": int(st.cnt[S.N_ARC_RETIRE]),
            "coarsened": n_removed,
            "collapsed": int(st.cnt[S.N_COLLAPSE]),
        },
    )
