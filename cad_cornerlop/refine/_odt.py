"""Size-evening smoothing after the refinement: optimal Delaunay triangulation (ODT) steps.

Delaunay refinement under an area bound leaves triangles anywhere between a third of the bound
and the bound, and many of them right-angled rather than equilateral; the P1 interpolation
error of a triangle grows with the sum of its squared edges over its area, so per triangle such
a mesh is less accurate than a frontal one. Chen and Xu's ODT step (uniform density) moves each
free point to the area-weighted mean of the circumcentres of its star,

    x* = sum_T |T| c_T / sum_T |T|,

the minimiser, with the star's connectivity fixed, of the L1 error of interpolating |x|^2:
iterated with Lawson flips it evens the sizes and shapes of the triangles (a uniform mesh tends
to equilateral triangles of one size). As in :mod:`._smooth`, a move is kept only if the exact
checks there hold (every star triangle counter-clockwise, inside its area bound, no protective
ball or closed diametral disk of a subcurve entered) and no star triangle falls below the floor
(kappa: the move creates no bad triangle, so the refinement's rules have nothing to repair but
what a flip may do to an area bound); points on curves move along them toward the parameter
midpoint of their neighbours on the curve (evening the boundary edges), under the same checks
and the curve's edge-length bound. Then flips make the mesh Delaunay again.
"""

import numpy as np
from .._jit import njit

from ..engine._predicates import incircle, indiametral, orient2d
from ._construct import sin2_min_angle
from ._smooth import _AREA_MARGIN, _gather_star, _in_ball, _repair, _slide
from ._topo import vindex


#: A point stays if its ODT step is shorter than sqrt(_STILL2) times its shortest spoke.
_STILL2 = 0.01 ** 2


@njit(cache=True, inline="always")
def _star_q_at(lx, ly, n, x, y, floor):
    """:func:`._smooth._star_q` for a star whose link coordinates are cached in ``lx, ly``
    (every triangle in the domain): the smallest sin^2-angle of the triangles (x, y),
    (lx[i], ly[i]), (lx[i + 1], ly[i + 1]), stopping early once one is no better than ``floor``."""
    m = 2.0
    for i in range(n):
        q = sin2_min_angle(x, y, lx[i], ly[i], lx[i + 1], ly[i + 1])
        if q < m:
            m = q
            if m <= floor:
                return m
    return m


@njit(cache=True)
def _valid_at(xy, vinc, inext, sa, sb, link, outer, amax, lx, ly, n, x, y, balls, bd2):
    """:func:`._smooth._valid` (the same exact checks, in the same order) reading the link
    coordinates from ``lx, ly``: a copy, part of the change that made a sweep ~35% faster
    (:func:`odt_sweep`: the coordinates are read from ``xy`` through ``link`` once per star)."""
    for i in range(n):
        o = outer[i]  # flips may make the vertex across a link edge a neighbour
        if o >= 0:
            r = vinc[o]
            while r >= 0:
                s = r >> 1
                if indiametral(xy[sa[s], 0], xy[sa[s], 1], xy[sb[s], 0], xy[sb[s], 1], x, y) <= 0.0:
                    return False
                r = inext[r]
        ax, ay = lx[i], ly[i]
        bx, by = lx[i + 1], ly[i + 1]
        if orient2d(x, y, ax, ay, bx, by) <= 0.0:
            return False
        if 0.5 * ((ax - x) * (by - y) - (ay - y) * (bx - x)) > _AREA_MARGIN * amax[i]:
            return False
        r = vinc[link[i]]  # subcurves at a link vertex: their diametral disks stay empty
        while r >= 0:
            s = r >> 1
            if indiametral(xy[sa[s], 0], xy[sa[s], 1], xy[sb[s], 0], xy[sb[s], 1], x, y) <= 0.0:
                return False
            r = inext[r]
    for k in range(len(balls)):
        p = balls[k]
        if (xy[p, 0] - x) ** 2 + (xy[p, 1] - y) ** 2 < bd2[p]:
            return False
    return True


@njit(cache=True)
def _repair_moved(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, star, outer, lx, ly, n,
                  v, tmask):
    """Lawson flips after free point v moved (its star all in the domain, no ghost): as
    :func:`._smooth._repair_star`, but only the star edges that fail the exact in-circle test
    now go on the stack (a moved star's other edges stay locally Delaunay, and only a flip's
    quad sides can stop being so). The test is the one :func:`._smooth._repair` makes, from
    the cached link coordinates and the vertices across (``outer``); 2.6% of the moves flip at
    all, and skipping the topology look-ups of the edges that pass took 15-25% off a sweep
    (single runs at 1.58M triangles, load ~4). The star's slots and the flipped ones are set
    in ``tmask``. Returns the flips (-1: the stack overflowed)."""
    top = 0
    x, y = xy[v, 0], xy[v, 1]
    for i in range(n):
        t = star[i]
        tmask[t] = True
        j = vindex(tri, t, v)
        o = outer[i]  # the link edge (opposite v) against the vertex across it
        if o >= 0 and incircle(x, y, lx[i], ly[i], lx[i + 1], ly[i + 1], xy[o, 0], xy[o, 1]) > 0.0:
            stack[2 * top], stack[2 * top + 1] = t, j
            top += 1
        k = i + 2 if i + 2 <= n else 1  # the spoke v-link[i + 1] against link[i + 2]
        if incircle(lx[i], ly[i], lx[i + 1], ly[i + 1], x, y, lx[k], ly[k]) > 0.0:
            stack[2 * top], stack[2 * top + 1] = t, (j + 1) % 3
            top += 1
    if top == 0:
        return 0
    return _repair(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, top, tmask)


@njit(cache=True)
def odt_sweep(st, balls, todo, sin2_floor, slide, tmask, keep):
    """One Gauss-Seidel sweep of ODT steps over the Steiner points ``todo`` (see the module
    docstring); with ``slide``, points inside a curve even their curve edges. A free point
    whose ODT step is shorter than 1/100 of its shortest spoke stays. The points that moved go
    to ``keep[:moved]``, every triangle slot a move or a flip rewrote is set in ``tmask``.
    Returns how many moved, as
    ``-moved - 1`` if a flip cascade outgrew its stack (then :func:`._smooth.repair_all` must
    run before anything else uses the triangulation).

    Where a sweep's time goes (the CAD plate at 1.58M triangles, 790k free points, ~98% of them
    moving in each of the first three sweeps; CPU seconds, best of 3, load ~4 on 2 cores):
    walking the stars alone 0.22 s (the points in insertion order; a Morton order, 0.19 s to
    sort, walked no faster, a random order took 1.2 s: the arrays are ~100 MB, far over the
    cache, so the visiting order is what keeps the walk cheap); the ODT point +0.05 s; the
    smallest angle at the old and new positions +0.26 s; the exact checks +0.12 s; moving and
    the Lawson flips (~2.6% of the moves flip) the rest, 1.06 s a sweep in all. Reading the
    link coordinates once per star (``lx, ly``), the star's own smallest angle only when the
    new position is not above kappa, and only the failing star edges on the flip stack
    (:func:`_repair_moved`) made it 0.63-0.76 s, with bit-identical results (points,
    triangles, neighbours on the plate at 16k, 160k and 1.58M triangles)."""
    xy, tri, nbr, vtri, vinc, inext, sa, sb = (st.xy, st.tri, st.nbr, st.vtri, st.vinc, st.inext,
                                               st.sa, st.sb)
    treg, tmax, bd2 = st.treg, st.tmax, st.bd2
    link = np.empty(64, np.int64)
    star = np.empty(64, np.int64)
    outer = np.empty(64, np.int64)
    amax = np.empty(64)
    dom = np.zeros(64, np.bool_)
    lx = np.empty(64)  # the link's coordinates, read once per star
    ly = np.empty(64)
    stack = np.empty(2 * 65536, np.int64)
    overflow = False
    moved = 0
    for iv in range(len(todo)):
        v = todo[iv]
        if vtri[v] < 0:
            continue  # removed by coarsening
        if vinc[v] >= 0:
            if slide:
                res = _slide(st, balls, v, sin2_floor, 0.0, 0, True, link, star, outer, dom, amax,
                             stack, tmask)
                if res != 0:
                    keep[moved] = v
                    moved += 1
                if res < 0:
                    overflow = True
            continue
        n = _gather_star(tri, nbr, vtri, treg, tmax, v, link, star, outer, dom, amax, True)
        if n == 0:
            continue
        ox, oy = xy[v, 0], xy[v, 1]
        if len(balls) and _in_ball(xy, balls, bd2, ox, oy, 9.0):
            continue
        for i in range(n + 1):
            lx[i] = xy[link[i], 0]
            ly[i] = xy[link[i], 1]
        # the ODT point: the area-weighted mean of the star's circumcentres, relative to v
        # (circumcentre (by a2 - ay b2, ax b2 - bx a2) / d, d = 4 |T|), and the shortest spoke
        sx = 0.0
        sy = 0.0
        sw = 0.0
        ell2 = np.inf
        flat = False
        for i in range(n):
            ax = lx[i] - ox
            ay = ly[i] - oy
            bx = lx[i + 1] - ox
            by = ly[i + 1] - oy
            d = 2.0 * (ax * by - ay * bx)
            flat |= d <= 0.0
            a2 = ax * ax + ay * ay
            b2 = bx * bx + by * by
            sx += 0.25 * (by * a2 - ay * b2)
            sy += 0.25 * (ax * b2 - bx * a2)
            sw += 0.25 * d
            ell2 = min(ell2, a2)
        if flat or sw <= 0.0:
            continue  # a star triangle with no area (in floats): no ODT point
        tx = ox + sx / sw
        ty = oy + sy / sw
        if (tx - ox) ** 2 + (ty - oy) ** 2 < _STILL2 * ell2:
            continue  # (nearly) where ODT wants it: not worth the checks and the flips
        # the floor is min(star's smallest angle now, kappa); the star's own smallest angle is
        # needed only when the new position is not above kappa (after the refinement almost
        # never), so it is computed only then, with the same decisions (the smallest angles
        # at both positions cost 0.26 s of a 1.06 s sweep at 1.58M triangles)
        cur = -3.0
        for f in (1.0, 0.5):
            x = ox + f * (tx - ox)
            y = oy + f * (ty - oy)
            if not _star_q_at(lx, ly, n, x, y, sin2_floor) > sin2_floor:
                if cur == -3.0:
                    cur = _star_q_at(lx, ly, n, ox, oy, -2.0)
                if cur >= sin2_floor or not _star_q_at(lx, ly, n, x, y, cur) > cur:
                    continue
            if _valid_at(xy, vinc, inext, sa, sb, link, outer, amax, lx, ly, n, x, y, balls, bd2):
                xy[v, 0] = x
                xy[v, 1] = y
                keep[moved] = v
                moved += 1
                if _repair_moved(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, star,
                                 outer, lx, ly, n, v, tmask) < 0:
                    overflow = True
                break
    return -moved - 1 if overflow else moved
