"""Locally optimal Steiner points for rule 13 (after Erten & Ungor's idea, our own choice).

A circumcentre kills its bad triangle and lies at distance R >= B l from every vertex (R the
circumradius, l the shortest edge, B = 1 / (2 sin kappa)); that distance is all the
analysis uses (Lemma 5's case 2: |x - z| = 2 R sin(theta) <= 2 R sin(kappa), and the classical
sqrt 2 argument when it is rejected for encroaching a subcurve). Any point x inside the bad
triangle's circumcircle whose nearest vertex is at least B l away serves the proof as well;
Ungor's off-centre is one. Among such points on the perpendicular bisector of the shortest
edge, from the nearest admissible one (|x - p| = B l; above kappa = 30 degrees, where B < 1,
no nearer than the off-centre: at 33 degrees a corner's edges otherwise shrank geometrically
until no point could be placed) to the circumcentre, this picks the one
whose new triangles (x joined to the boundary of its Bowyer-Watson cavity) all meet kappa,
the farthest from the edge first (the largest triangles). Candidates that would leave the
triangle's region, lie in a ball B(q) or encroach a subcurve on their cavity are not taken; if
none is left the caller falls back to the off-centre / circumcentre and Algorithm 1's own
rules. (Taking the candidate with the best smallest angle instead, when none meets kappa, gave
1773 points instead of 916 at 30 degrees on the 256-gon square: it picks points near the edge
and small triangles.)
"""

import math

from .._jit import njit

from ..engine._insert import cavity, locate
from ..engine._predicates import indiametral
from ._construct import circumcenter, shortest_edge, sin2_min_angle

N_CAND = 6  # candidates on the bisector


@njit(cache=True, inline="always")
def cavity_encroaches(xy, tri, nbr, vinc, inext, sa, sb, mark, stamp, cav, k, x, y):
    """A subcurve on cavity ``cav[:k]`` (marked ``stamp``) whose closed diametral disk holds
    (x, y), or -1 (step 25 of Algorithm 1)."""
    for q in range(k):
        u = cav[q]
        for i in range(3):
            e0 = tri[u, (i + 1) % 3]
            e1 = tri[u, (i + 2) % 3]
            if e0 < 0 or e1 < 0 or vinc[e0] < 0 or vinc[e1] < 0:
                continue
            if e0 > e1 and mark[nbr[u, i]] == stamp:
                continue  # an inner cavity edge, seen from its other side too
            rr = vinc[e0]
            while rr >= 0:
                s = rr >> 1
                other = sb[s] if (rr & 1) == 0 else sa[s]
                if other == e1:
                    if indiametral(xy[sa[s], 0], xy[sa[s], 1], xy[sb[s], 0], xy[sb[s], 1],
                                   x, y) <= 0.0:
                        return s
                    break
                rr = inext[rr]
    return -1


@njit(cache=True)
def optimal_point(xy, tri, nbr, vinc, inext, sa, sb, treg, mark, cav, bd2, cnt, stamp_slot,
                  n_in, t, ax, ay, bx, by, cx, cy, b2, sin2, hfloor):
    """The chosen point for bad triangle t = abc, as (x, y, found); found is False when no
    candidate qualifies.

    ``b2`` is B^2 (the admissible squared distance per squared shortest edge), ``sin2`` is
    sin^2(kappa); no candidate is nearer the shortest edge's midpoint than ``hfloor`` times its
    length (the caller's off-centre distance above 30 degrees, else 0). Uses and advances
    ``cnt[stamp_slot]`` for the cavity marks.
    """
    px, py, qx, qy, l2 = shortest_edge(ax, ay, bx, by, cx, cy)
    if (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) == 0.0:
        return 0.0, 0.0, False  # degenerate: no circumcentre
    ox, oy = circumcenter(ax, ay, bx, by, cx, cy)
    mx = 0.5 * (px + qx)
    my = 0.5 * (py + qy)
    dx = ox - mx
    dy = oy - my
    hc = math.sqrt(dx * dx + dy * dy)
    if not (hc > 0.0) or not math.isfinite(hc):
        return 0.0, 0.0, False
    dx /= hc
    dy /= hc
    lo2 = b2 * l2 - 0.25 * l2
    hlo = math.sqrt(lo2) * (1.0 + 1e-9) if lo2 > 0.0 else 0.0
    hlo = max(hlo, hfloor * math.sqrt(l2))
    if hlo >= hc:
        return 0.0, 0.0, False  # only the circumcentre is admissible: the caller's default
    need2 = b2 * l2 * (1.0 - 1e-12)
    for j in range(N_CAND - 1, -1, -1):  # from the circumcentre down to the nearest admissible
        h = hlo + (hc - hlo) * j / (N_CAND - 1)
        x = mx + h * dx
        y = my + h * dy
        t0 = locate(xy, tri, nbr, x, y, t)
        if t0 < 0:
            continue
        cnt[stamp_slot] += 1
        stamp = cnt[stamp_slot]
        k = cavity(xy, tri, nbr, x, y, t0, mark, stamp, cav)
        if k <= 0 or mark[t] != stamp:
            continue
        r = treg[t]
        ok = True
        score = 1.0
        for q in range(k):
            u = cav[q]
            if treg[u] != r:
                ok = False
                break
            for i in range(3):
                if mark[nbr[u, i]] == stamp:
                    continue
                e0 = tri[u, (i + 1) % 3]
                e1 = tri[u, (i + 2) % 3]
                if e0 < 0 or e1 < 0:
                    ok = False
                    break
                x0, y0 = xy[e0, 0], xy[e0, 1]
                x1, y1 = xy[e1, 0], xy[e1, 1]
                dd = (x0 - x) ** 2 + (y0 - y) ** 2
                if dd < need2 or (e0 < n_in and bd2[e0] > 0.0 and dd < bd2[e0]):
                    ok = False
                    break
                s2 = sin2_min_angle(x0, y0, x1, y1, x, y)
                if s2 < score:
                    score = s2
            if not ok:
                break
        if not ok:
            continue
        if cavity_encroaches(xy, tri, nbr, vinc, inext, sa, sb, mark, stamp, cav, k, x, y) >= 0:
            continue
        if score >= sin2:
            # all new triangles meet kappa: the farthest such point wins (largest triangles)
            return x, y, True
    return 0.0, 0.0, False
