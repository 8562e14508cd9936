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
from numba import njit

from ._curves import PYTHON_KIND, point
from ._smooth import (_gather_star, _in_ball, _repair_star, _slide_valid, _star_q, _valid)


#: A point stays if its ODT step is shorter than sqrt(_STILL2) times its shortest spoke.
_STILL2 = 0.01 ** 2


@njit(cache=True, inline="always")
def _odt_point(xy, link, n, ox, oy):
    """The area-weighted mean of the circumcentres of the star triangles (v, link[i],
    link[i + 1]) of a point at (ox, oy); (ox, oy) if the star has no area."""
    sx = 0.0
    sy = 0.0
    sw = 0.0
    for i in range(n):
        ax = xy[link[i], 0] - ox
        ay = xy[link[i], 1] - oy
        bx = xy[link[i + 1], 0] - ox
        by = xy[link[i + 1], 1] - oy
        d = 2.0 * (ax * by - ay * bx)  # 4 |T|
        if d <= 0.0:
            return ox, oy
        a2 = ax * ax + ay * ay
        b2 = bx * bx + by * by
        # the circumcentre relative to v is (by a2 - ay b2, ax b2 - bx a2) / d, |T| = d / 4
        sx += 0.25 * (by * a2 - ay * b2)
        sy += 0.25 * (ax * b2 - bx * a2)
        sw += 0.25 * d
    if sw <= 0.0:
        return ox, oy
    return ox + sx / sw, oy + sy / sw


@njit(cache=True)
def _slide_even(xy, tri, nbr, vtri, vinc, inext, sa, sb, sc, sta, stb, treg, tmax, bd2, balls,
                ckind, coff, cdata, cmaxlen2, nc_real, v, sin2_floor, link, star, outer, dom,
                amax, stack, tmask):
    """Move curve point v toward the parameter midpoint of its neighbours on the curve (full
    step, else half): 1 if it moved, -1 if it moved and the flips outgrew their stack."""
    r1 = vinc[v]
    r2 = inext[r1]
    if r2 < 0 or inext[r2] >= 0:
        return 0  # an end of several curves
    if (r1 & 1) == 1:
        s_in, s_out = r1 >> 1, r2 >> 1
    else:
        s_in, s_out = r2 >> 1, r1 >> 1
    if sb[s_in] != v or sa[s_out] != v:
        return 0
    c = sc[s_in]
    if sc[s_out] != c or c < 0 or c >= nc_real or ckind[c] == PYTHON_KIND:
        return 0
    a = sa[s_in]
    b = sb[s_out]
    n = _gather_star(tri, nbr, vtri, treg, tmax, v, link, star, outer, dom, amax, False)
    if n == 0:
        return 0
    hp = -1
    hq = -1
    for i in range(n):
        if link[i] < 0:
            hp = link[i - 1] if i > 0 else link[n - 1]
            hq = link[i + 1]
    ox, oy = xy[v, 0], xy[v, 1]
    if _in_ball(xy, balls, bd2, ox, oy, 9.0):
        return 0
    cur = _star_q(xy, link, dom, n, ox, oy)
    floor = min(cur, sin2_floor)
    tv = stb[s_in]
    tm = 0.5 * (sta[s_in] + stb[s_out])
    for f in (1.0, 0.5):
        tt = tv + f * (tm - tv)
        x, y = point(ckind, cdata, coff, c, tt)
        q = _star_q(xy, link, dom, n, x, y, floor)
        if q > floor and _slide_valid(xy, vinc, inext, sa, sb, link, outer, dom, amax, n, x, y,
                                      a, b, s_in, s_out, cmaxlen2[c], balls, bd2, hp, hq):
            xy[v, 0] = x
            xy[v, 1] = y
            stb[s_in] = tt
            sta[s_out] = tt
            if _repair_star(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, star, n, v,
                            tmask) < 0:
                return -1
            return 1
    return 0


@njit(cache=True)
def odt_sweep(xy, tri, nbr, vtri, vinc, inext, sa, sb, treg, tmax, bd2, balls, todo,
              sin2_floor, slide, sc, sta, stb, ckind, coff, cdata, cmaxlen2, nc_real, tmask,
              keep):
    """One Gauss-Seidel sweep of ODT steps over the Steiner points ``todo`` (see the module
    docstring); with ``slide``, points inside a curve even their curve edges. A free point
    whose ODT step is shorter than 1/100 of its shortest spoke stays. The points that moved go
    to ``keep[:moved]``, every triangle slot a move or a flip rewrote is set in ``tmask``.
    Returns how many moved, as
    ``-moved - 1`` if a flip cascade outgrew its stack (then :func:`._smooth.repair_all` must
    run before anything else uses the triangulation)."""
    link = np.empty(64, np.int64)
    star = np.empty(64, np.int64)
    outer = np.empty(64, np.int64)
    amax = np.empty(64)
    dom = np.zeros(64, np.bool_)
    stack = np.empty(2 * 65536, np.int64)
    overflow = False
    moved = 0
    for iv in range(len(todo)):
        v = todo[iv]
        if vtri[v] < 0:
            continue  # removed by coarsening
        if vinc[v] >= 0:
            if slide:
                res = _slide_even(xy, tri, nbr, vtri, vinc, inext, sa, sb, sc, sta, stb, treg,
                                  tmax, bd2, balls, ckind, coff, cdata, cmaxlen2, nc_real, v,
                                  sin2_floor, link, star, outer, dom, amax, stack, tmask)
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
        if _in_ball(xy, balls, bd2, ox, oy, 9.0):
            continue
        tx, ty = _odt_point(xy, link, n, ox, oy)
        ell2 = 0.0  # the shortest spoke, squared
        for i in range(n):
            d2 = (xy[link[i], 0] - ox) ** 2 + (xy[link[i], 1] - oy) ** 2
            if i == 0 or d2 < ell2:
                ell2 = d2
        if (tx - ox) ** 2 + (ty - oy) ** 2 < _STILL2 * ell2:
            continue  # (nearly) where ODT wants it: not worth the checks and the flips
        cur = _star_q(xy, link, dom, n, ox, oy)
        floor = min(cur, sin2_floor)
        for f in (1.0, 0.5):
            x = ox + f * (tx - ox)
            y = oy + f * (ty - oy)
            q = _star_q(xy, link, dom, n, x, y, floor)
            if q > floor and _valid(xy, vinc, inext, sa, sb, link, outer, amax, n, x, y, balls, bd2):
                xy[v, 0] = x
                xy[v, 1] = y
                keep[moved] = v
                moved += 1
                if _repair_star(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, star, n, v,
                                tmask) < 0:
                    overflow = True
                break
    return -moved - 1 if overflow else moved
