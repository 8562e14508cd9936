"""Optional angle smoothing after the refinement, with Lawson flips to stay Delaunay.

Each sweep visits the free points (Steiner points of triangles: not input points, not on a
curve, away from the protective balls) whose star has an angle below a target, and moves
each to the position, among a few candidates, that most raises the smallest angle of its
star. A move is kept only if every star triangle stays counter-clockwise (exact ``orient2d``),
the point enters no protective ball and no closed diametral disk of a subcurve at its
neighbours, and no star triangle outgrows its area bound. Then Lawson flips (exact
``incircle``; subcurve edges are never flipped, both sides of any other edge lie in the same
region) make the triangulation Delaunay again, so the kernel can resume on it: the driver
then queues every subcurve and every bad triangle once more, and rules 11-13 repair whatever a
move may have spoiled (an encroached subcurve, a triangle below kappa) before the mesh is
returned and checked.

The objective is sin^2 of the smallest angle, (2A)^2 / (l2 l3) with l1 <= l2 <= l3 the squared
edge lengths: no trigonometry.
"""

import math

import numpy as np
from .._jit import njit

from ..engine._predicates import incircle, indiametral, orient2d
from ._construct import sin2_min_angle
from . import _state as S
from ._curves import PYTHON_KIND, point
from ._topo import find_sub, vindex

#: Star triangles keep this much below their area bound, so that the triangles the flips make
#: out of them mostly keep below it too (those that do not are split by rule 13 afterwards).
_AREA_MARGIN = 1.0

_DIRS = np.array([(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0),
                  (0.7071067811865476, 0.7071067811865476), (-0.7071067811865476, 0.7071067811865476),
                  (0.7071067811865476, -0.7071067811865476), (-0.7071067811865476, -0.7071067811865476)])


@njit(cache=True, inline="always")
def _star_q(xy, link, dom, n, x, y, floor=-2.0):
    """Smallest sin^2-angle of the star of a point at (x, y) (triangles (v, link[i],
    link[i + 1]), ``link[n] = link[0]``) over the triangles with ``dom[i]``; stops early
    (returning a value <= ``floor``) once a triangle is no better than ``floor``."""
    m = 2.0
    for i in range(n):
        if dom[i]:
            q = sin2_min_angle(x, y, xy[link[i], 0], xy[link[i], 1],
                               xy[link[i + 1], 0], xy[link[i + 1], 1])
            if q < m:
                m = q
                if m <= floor:
                    return m
    return m


@njit(cache=True, inline="always")
def _in_ball(xy, balls, bd2, x, y, factor):
    """Whether (x, y) lies within ``sqrt(factor)`` times the radius of a protective ball."""
    for k in range(len(balls)):
        p = balls[k]
        if (xy[p, 0] - x) ** 2 + (xy[p, 1] - y) ** 2 < factor * bd2[p]:
            return True
    return False


@njit(cache=True, inline="always")
def _encroaches_at(xy, vinc, inext, sa, sb, w, x, y, skip1, skip2):
    """Whether (x, y) lies in the closed diametral disk of a subcurve at vertex w (other than
    subcurves ``skip1``, ``skip2``)."""
    r = vinc[w]
    while r >= 0:
        s = r >> 1
        if s != skip1 and s != skip2 and indiametral(
                xy[sa[s], 0], xy[sa[s], 1], xy[sb[s], 0], xy[sb[s], 1], x, y) <= 0.0:
            return True
        r = inext[r]
    return False


@njit(cache=True)
def _valid(xy, vinc, inext, sa, sb, link, outer, amax, n, x, y, balls, bd2):
    """Exact checks of a candidate position (see the module docstring).

    The hottest check of the smoothing: its loops are written out here (the same tests through
    :func:`_encroaches_at` / :func:`_in_ball` made the first sweep ~60% slower)."""
    for i in range(n):
        o = outer[i]  # flips may make the vertex across a link edge a neighbour
        if o >= 0:
            r = vinc[o]
            while r >= 0:
                s = r >> 1
                if indiametral(xy[sa[s], 0], xy[sa[s], 1], xy[sb[s], 0], xy[sb[s], 1], x, y) <= 0.0:
                    return False
                r = inext[r]
        a = link[i]
        b = link[i + 1]
        ax, ay = xy[a, 0], xy[a, 1]
        bx, by = xy[b, 0], xy[b, 1]
        if orient2d(x, y, ax, ay, bx, by) <= 0.0:
            return False
        if 0.5 * ((ax - x) * (by - y) - (ay - y) * (bx - x)) > _AREA_MARGIN * amax[i]:
            return False
        r = vinc[a]  # subcurves at a link vertex: their diametral disks stay empty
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


@njit(cache=True, inline="always")
def _other(tri, u, a, b):
    for k in range(3):
        w = tri[u, k]
        if w != a and w != b:
            return k
    return -1


@njit(cache=True)
def _repair(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, top, tmask):
    """Lawson flips until no edge on the stack (pairs triangle, index) fails the in-circle test.
    Subcurve edges and edges next to a ghost triangle are not flipped; the slots a flip rewrites
    are set in ``tmask``. Returns the flips."""
    flips = 0
    while top > 0:
        top -= 1
        t = stack[2 * top]
        i = stack[2 * top + 1]
        a = tri[t, i]
        b = tri[t, (i + 1) % 3]
        c = tri[t, (i + 2) % 3]
        u = nbr[t, i]
        if a < 0 or b < 0 or c < 0 or u < 0:
            continue
        j = _other(tri, u, b, c)
        d = tri[u, j] if j >= 0 else -1
        if d < 0:
            continue
        kb = (j + 2) % 3  # u = (d, c, b), counter-clockwise like t
        kc = (j + 1) % 3
        if vinc[b] >= 0 and vinc[c] >= 0 and find_sub(vinc, inext, sa, sb, b, c) >= 0:
            continue
        if incircle(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1],
                    xy[d, 0], xy[d, 1]) <= 0.0:
            continue
        # t = (a, b, c), u = (d, c, b) -> t = (a, b, d), u = (a, d, c)
        x1 = nbr[t, (i + 2) % 3]  # across a-b
        x2 = nbr[t, (i + 1) % 3]  # across c-a
        y1 = nbr[u, kc]  # across b-d
        y2 = nbr[u, kb]  # across d-c
        tri[t, 0], tri[t, 1], tri[t, 2] = a, b, d
        nbr[t, 0], nbr[t, 1], nbr[t, 2] = y1, u, x1
        tri[u, 0], tri[u, 1], tri[u, 2] = a, d, c
        nbr[u, 0], nbr[u, 1], nbr[u, 2] = y2, x2, t
        for k in range(3):
            if nbr[y1, k] == u:
                nbr[y1, k] = t
            if nbr[x2, k] == t:
                nbr[x2, k] = u
        vtri[a] = t
        vtri[b] = t
        vtri[d] = t
        vtri[c] = u
        m = min(tmax[t], tmax[u])
        tmax[t] = m
        tmax[u] = m
        tmask[t] = True
        tmask[u] = True
        flips += 1
        if 2 * top + 8 > len(stack):
            return -1  # the caller falls back to a pass over every edge
        stack[2 * top], stack[2 * top + 1] = t, 0  # the quad's four sides
        stack[2 * top + 2], stack[2 * top + 3] = t, 2
        stack[2 * top + 4], stack[2 * top + 5] = u, 0
        stack[2 * top + 6], stack[2 * top + 7] = u, 1
        top += 4
    return flips


@njit(cache=True)
def repair_all(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, nt, tmask):
    """Lawson flips over every edge, pass after pass, until a pass flips nothing."""
    stack = np.empty(2 * 4 * 65536, np.int64)
    for _ in range(1 << 20):
        flips = 0
        for t0 in range(0, nt, 65536):
            top = 0
            for t in range(t0, min(nt, t0 + 65536)):
                for i in range(3):
                    stack[2 * top], stack[2 * top + 1] = t, i
                    top += 1
            f = _repair(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, top, tmask)
            flips += abs(f)
        if flips == 0:
            return


@njit(cache=True)
def _slide_valid(xy, vinc, inext, sa, sb, link, outer, dom, amax, n, x, y, a, b, s_in, s_out,
                 maxlen2, balls, bd2, hp, hq):
    """Exact checks of a new position (x, y) of a curve point between its curve neighbours a
    and b: every star triangle counter-clockwise, the domain ones within their area bounds, the
    two subcurves a-v and v-b no longer than allowed and with empty closed diametral disks, the
    point in no other subcurve's disk nearby and in no ball."""
    ax, ay = xy[a, 0], xy[a, 1]
    bx, by = xy[b, 0], xy[b, 1]
    if (ax - x) ** 2 + (ay - y) ** 2 > maxlen2 or (bx - x) ** 2 + (by - y) ** 2 > maxlen2:
        return False
    # on the hull the point must not go inside it: the hull stays convex at it (exact)
    if hp >= 0 and orient2d(x, y, xy[hq, 0], xy[hq, 1], xy[hp, 0], xy[hp, 1]) < 0.0:
        return False
    for i in range(n):
        p = link[i]
        q = link[i + 1]
        if p < 0 or q < 0:
            continue  # a ghost triangle: the hull test above stands for it
        px, py = xy[p, 0], xy[p, 1]
        qx, qy = xy[q, 0], xy[q, 1]
        if orient2d(x, y, px, py, qx, qy) <= 0.0:
            return False
        if dom[i] and 0.5 * ((px - x) * (qy - y) - (py - y) * (qx - x)) > _AREA_MARGIN * amax[i]:
            return False
        for w in (p, outer[i]):
            if w < 0:
                continue
            if w != a and indiametral(ax, ay, x, y, xy[w, 0], xy[w, 1]) <= 0.0:
                return False
            if w != b and indiametral(x, y, bx, by, xy[w, 0], xy[w, 1]) <= 0.0:
                return False
            if _encroaches_at(xy, vinc, inext, sa, sb, w, x, y, s_in, s_out):
                return False
    return not _in_ball(xy, balls, bd2, x, y, 1.0)


@njit(cache=True)
def _gather_star(tri, nbr, vtri, treg, tmax, v, link, star, outer, dom, amax, inside_only):
    """The star of v, counter-clockwise: triangles ``star[i] = (v, link[i], link[i + 1])``,
    ``link[n] = link[0]`` (``-1``, the ghost vertex, when v is on the convex hull), ``dom[i]``
    for the real triangles inside the domain, ``outer[i]`` the vertex across the link edge
    (-1 for a ghost triangle), ``amax[i]`` the area bound. Returns n, or 0 for a star that
    cannot be walked (or, with ``inside_only``, that has a triangle outside the domain)."""
    t0 = vtri[v]
    t = t0
    n = 0
    for _ in range(64):
        j = vindex(tri, t, v)
        if j < 0 or n >= 62:
            return 0
        p = tri[t, (j + 1) % 3]
        q = tri[t, (j + 2) % 3]
        link[n] = p
        star[n] = t
        amax[n] = tmax[t]
        dom[n] = treg[t] >= 0 and p >= 0 and q >= 0
        if inside_only and not dom[n]:
            return 0
        outer[n] = -1
        if p >= 0 and q >= 0:
            u = nbr[t, j]
            k = _other(tri, u, p, q)
            outer[n] = tri[u, k] if k >= 0 else -1
        n += 1
        t = nbr[t, (j + 1) % 3]  # across the spoke v-b: the next triangle counter-clockwise
        if t == t0:
            break
    if t != t0 or n < 3:
        return 0
    link[n] = link[0]
    return n


@njit(cache=True)
def _repair_star(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, star, n, v, tmask):
    """Lawson flips from the spokes and link edges of v's old star (see :func:`_repair`); the
    star's slots and the flipped ones are set in ``tmask``."""
    top = 0
    for i in range(n):
        t = star[i]
        tmask[t] = True
        j = vindex(tri, t, v)
        stack[2 * top], stack[2 * top + 1] = t, j  # link edge, opposite v
        stack[2 * top + 2], stack[2 * top + 3] = t, (j + 1) % 3  # spoke v-b
        top += 2
    return _repair(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, top, tmask)


@njit(cache=True, inline="always")
def _curve_star(tri, nbr, vtri, vinc, inext, sa, sb, sc, treg, tmax, ckind, nc_real, v, link, star,
                outer, dom, amax):
    """The star of a curve point v that may slide along its curve (:func:`_slide`):
    ``(n, c, s_in, s_out, hp, hq)``, the star's size (0: v may not slide: an end of several curves or of a curve, a pseudo-input arc or a Python curve, or
    no star), the curve, the subcurves ending and starting at v, and on the hull the hull
    neighbours before and after the ghost vertex (CCW; else -1).  Inlined: no call and no
    reference counts in the sweeps."""
    r1 = vinc[v]
    r2 = inext[r1]
    if r2 < 0 or inext[r2] >= 0:
        return 0, -1, -1, -1, -1, -1  # an end of several curves
    if (r1 & 1) == 1:
        s_in, s_out = r1 >> 1, r2 >> 1
    else:
        s_in, s_out = r2 >> 1, r1 >> 1
    if sb[s_in] != v or sa[s_out] != v:
        return 0, -1, -1, -1, -1, -1
    c = sc[s_in]
    if sc[s_out] != c or c < 0 or c >= nc_real or ckind[c] == PYTHON_KIND:
        return 0, -1, -1, -1, -1, -1
    n = _gather_star(tri, nbr, vtri, treg, tmax, v, link, star, outer, dom, amax, False)
    hp = -1
    hq = -1
    for i in range(n):
        if link[i] < 0:
            hp = link[i - 1] if i > 0 else link[n - 1]
            hq = link[i + 1]
    return n, c, s_in, s_out, hp, hq


@njit(cache=True)
def _slide(st, balls, v, sin2_kappa, target_q, iters, even, link, star, outer, dom, amax, stack,
           tmask):
    """Move curve point v along its curve, between its neighbours on it: 1 if it moved, -1 if
    it moved and the flips outgrew their stack (:func:`repair_all` must follow), else 0.

    Smoothing (``even`` False): only a star whose smallest angle is in [kappa, target) moves;
    toward the parameter midpoint of its neighbours (the full step, a half, a quarter), then a
    compass search of ``iters`` steps, to the best star better than the current one. ODT's
    evening (``even`` True, ``sin2_kappa`` its floor, ``iters`` 0): the full step to the
    midpoint, else half, the first whose star beats min(current, floor).
    (Called per curve point with the state tuple: its reference counts are paid on the curve
    points only, a few per cent of the sweep's points.)"""
    xy, tri, nbr, vtri, vinc, inext, sa, sb = (st.xy, st.tri, st.nbr, st.vtri, st.vinc, st.inext,
                                               st.sa, st.sb)
    sc, sta, stb, treg, tmax, bd2 = st.sc, st.sta, st.stb, st.treg, st.tmax, st.bd2
    ckind, coff, cdata, cmaxlen2 = st.ckind, st.coff, st.cdata, st.cmaxlen2
    nc_real = st.cnt[S.NC_REAL]
    n, c, s_in, s_out, hp, hq = _curve_star(tri, nbr, vtri, vinc, inext, sa, sb, sc, treg, tmax,
                                            ckind, nc_real, v, link, star, outer, dom, amax)
    if n == 0:
        return 0
    a = sa[s_in]
    b = sb[s_out]
    ox, oy = xy[v, 0], xy[v, 1]
    cur = _star_q(xy, link, dom, n, ox, oy)
    if not even and (cur >= target_q or cur < sin2_kappa):
        return 0
    if _in_ball(xy, balls, bd2, ox, oy, 9.0):
        return 0
    best = min(cur, sin2_kappa) if even else cur
    ta = sta[s_in]
    tv = stb[s_in]
    tb = stb[s_out]
    bt = tv
    found = False
    tm = 0.5 * (ta + tb)
    f = 1.0
    for _ in range(2 if even else 3):  # toward the parameter midpoint, then a compass search
        tt = tv + f * (tm - tv)
        x, y = point(ckind, cdata, coff, c, tt)
        qq = _star_q(xy, link, dom, n, x, y, best)
        if qq > best and _slide_valid(xy, vinc, inext, sa, sb, link, outer, dom, amax, n, x, y, a,
                                      b, s_in, s_out, cmaxlen2[c], balls, bd2, hp, hq):
            best = qq
            bt = tt
            found = True
            break
        f *= 0.5
    step = 0.1 * min(tv - ta, tb - tv)
    for _ in range(iters):
        if best >= target_q:
            break
        improved = False
        c0 = bt
        for sgn in (1.0, -1.0):
            tt = c0 + sgn * step
            if not (ta < tt < tb):
                continue
            x, y = point(ckind, cdata, coff, c, tt)
            qq = _star_q(xy, link, dom, n, x, y, best)
            if qq > best and _slide_valid(xy, vinc, inext, sa, sb, link, outer, dom, amax, n, x,
                                          y, a, b, s_in, s_out, cmaxlen2[c], balls, bd2, hp, hq):
                best = qq
                bt = tt
                improved = True
                found = True
        if not improved:
            step *= 0.5
    if not found:
        return 0
    x, y = point(ckind, cdata, coff, c, bt)
    xy[v, 0] = x
    xy[v, 1] = y
    stb[s_in] = bt
    sta[s_out] = bt
    if _repair_star(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, star, n, v, tmask) < 0:
        return -1  # moved, but the flips outgrew the stack
    return 1


@njit(cache=True)
def candidates(xy, tri, treg, n_in, nv, nt, target_q):
    """The points that may move: the corners (not input points) of the triangles in the domain
    whose smallest angle is below the target. Moves only raise the angles of the mover's star
    and flips only raise angles, so no point outside this set needs a sweep later."""
    todo = np.zeros(nv, np.bool_)
    for t in range(nt):
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        if a < 0 or b < 0 or c < 0 or treg[t] < 0 or a >= nv or b >= nv or c >= nv:
            continue
        if sin2_min_angle(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1]) < target_q:
            todo[a] = True
            todo[b] = True
            todo[c] = True
    todo[:n_in] = False
    return np.flatnonzero(todo)


@njit(cache=True)
def smooth_sweep(st, balls, todo, keep, sin2_kappa, target_q, iters, slide, tmask):
    """One Gauss-Seidel sweep over the points ``todo`` (from :func:`candidates`): free points,
    and with ``slide`` points inside a curve, which move along it. The points that moved go to
    ``keep[:moved]`` (the next sweep's list: the others are at the target or stuck), every
    triangle slot a move or a flip rewrote is set in ``tmask``; returns
    how many moved, as ``-moved - 1``
    if a flip cascade outgrew its stack (then :func:`repair_all` must run before anything
    else uses the triangulation)."""
    xy, tri, nbr, vtri, vinc, inext, sa, sb = (st.xy, st.tri, st.nbr, st.vtri, st.vinc, st.inext,
                                               st.sa, st.sb)
    treg, tmax, bd2 = st.treg, st.tmax, st.bd2
    link = np.empty(64, np.int64)
    star = np.empty(64, np.int64)
    outer = np.empty(64, np.int64)
    amax = np.empty(64)
    stack = np.empty(2 * 65536, np.int64)
    overflow = False
    moved = 0
    dom = np.zeros(64, np.bool_)
    for iv in range(len(todo)):
        v = todo[iv]
        if vinc[v] >= 0:
            if slide:
                res = _slide(st, balls, v, sin2_kappa, target_q, iters, False, link, star, outer,
                             dom, amax, stack, tmask)
                if res != 0:
                    keep[moved] = v
                    moved += 1
                if res < 0:
                    overflow = True
            continue  # on a curve
        n = _gather_star(tri, nbr, vtri, treg, tmax, v, link, star, outer, dom, amax, True)
        if n == 0:
            continue  # a hull or outside star: leave the point where it is
        ox, oy = xy[v, 0], xy[v, 1]
        cur = _star_q(xy, link, dom, n, ox, oy)
        if cur >= target_q or cur < sin2_kappa:
            continue  # good enough, or a triangle of Lemma 6(2) next to a ball
        if _in_ball(xy, balls, bd2, ox, oy, 9.0):
            continue
        best = cur
        bx, by = ox, oy
        sx = 0.0
        sy = 0.0
        ell = 0.0
        for i in range(n):
            sx += xy[link[i], 0]
            sy += xy[link[i], 1]
            ell += math.sqrt((xy[link[i], 0] - ox) ** 2 + (xy[link[i], 1] - oy) ** 2)
        sx /= n
        sy /= n
        for f in (1.0, 0.5, 0.25):  # the Laplacian point of the link, and steps toward it
            x = ox + f * (sx - ox)
            y = oy + f * (sy - oy)
            q = _star_q(xy, link, dom, n, x, y, best)
            if q > best and _valid(xy, vinc, inext, sa, sb, link, outer, amax, n, x, y, balls, bd2):
                best = q
                bx, by = x, y
                break
        step = 0.05 * ell / n  # compass search from the best so far
        for _ in range(iters):
            if best >= target_q:
                break  # good enough: leave the rest of the budget to the others
            improved = False
            cx, cy = bx, by
            for k in range(8):
                x = cx + step * _DIRS[k, 0]
                y = cy + step * _DIRS[k, 1]
                q = _star_q(xy, link, dom, n, x, y, best)
                if q > best and _valid(xy, vinc, inext, sa, sb, link, outer, amax, n, x, y, balls, bd2):
                    best = q
                    bx, by = x, y
                    improved = True
            if not improved:
                step *= 0.5
        if best > cur:
            xy[v, 0] = bx
            xy[v, 1] = by
            keep[moved] = v
            moved += 1
            if _repair_star(xy, tri, nbr, vtri, vinc, inext, sa, sb, tmax, stack, star, n, v, tmask) < 0:
                overflow = True
    return -moved - 1 if overflow else moved
