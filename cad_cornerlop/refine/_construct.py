"""Geometric constructions and the quality test (floating point; decisions use exact predicates)."""

import math

from .._jit import njit


@njit(cache=True)
def circumcenter(ax, ay, bx, by, cx, cy):
    """Circumcentre of triangle abc, computed relative to ``a`` for accuracy."""
    bx -= ax
    by -= ay
    cx -= ax
    cy -= ay
    d = 2.0 * (bx * cy - by * cx)
    b2 = bx * bx + by * by
    c2 = cx * cx + cy * cy
    ux = (cy * b2 - by * c2) / d
    uy = (bx * c2 - cx * b2) / d
    return ax + ux, ay + uy


@njit(cache=True, inline="always")
def shortest_edge(ax, ay, bx, by, cx, cy):
    """The shortest edge of triangle abc (ties to the first in the order ab, bc, ca), as
    ``(px, py, qx, qy, l2)`` with its squared length."""
    lab = (ax - bx) ** 2 + (ay - by) ** 2
    lbc = (bx - cx) ** 2 + (by - cy) ** 2
    lca = (cx - ax) ** 2 + (cy - ay) ** 2
    if lab <= lbc and lab <= lca:
        return ax, ay, bx, by, lab
    if lbc <= lca:
        return bx, by, cx, cy, lbc
    return cx, cy, ax, ay, lca


@njit(cache=True, inline="always")
def sin2_min_angle(ax, ay, bx, by, cx, cy):
    """sin^2 of the smallest angle of abc, (2A)^2 / (l2 l3) with l1 <= l2 <= l3 the squared
    edge lengths, or -1 if abc is not counter-clockwise (in floats)."""
    cross = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if cross <= 0.0:
        return -1.0
    la = (bx - cx) ** 2 + (by - cy) ** 2
    lb = (ax - cx) ** 2 + (ay - cy) ** 2
    lc = (ax - bx) ** 2 + (ay - by) ** 2
    if la <= lb and la <= lc:
        return cross * cross / (lb * lc)
    if lb <= lc:
        return cross * cross / (la * lc)
    return cross * cross / (la * lb)


#: sqrt(3) / 4: the area of the equilateral triangle of unit side (a size h allows
#: ``SQRT3_4 * h * h``).
SQRT3_4 = math.sqrt(3.0) / 4.0

#: Ungor's off-centre constant: ``OFFCENTER_FACTOR * cot(kappa / 2)`` times the shortest edge is
#: the off-centre's distance from that edge's midpoint (:func:`steiner_point`), which builds the
#: new triangle on the shortest edge just better than kappa (0.5 would build it exactly at kappa).
OFFCENTER_FACTOR = 0.475

#: d_0(p) = BALL_PER_LFS0 * lfs_0(p) = (sqrt 2 - 1) lfs_0(p): the initial radius of the ball at
#: an acute corner (Algorithm 1, steps 3-4).
BALL_PER_LFS0 = math.sqrt(2.0) - 1.0


@njit(cache=True)
def steiner_point(ax, ay, bx, by, cx, cy, offconst):
    """The point SPLITTRI inserts for triangle abc: circumcentre, or Ungor's off-centre.

    The off-centre lies on the segment from the midpoint m of the shortest edge to the
    circumcentre, at distance ``offconst * |shortest edge|`` from m when that is nearer than the
    circumcentre (offconst = OFFCENTER_FACTOR cot(kappa / 2) makes the new triangle on the shortest edge
    just better than kappa). ``offconst <= 0`` gives the circumcentre. Returns (x, y, is_off).
    """
    ox, oy = circumcenter(ax, ay, bx, by, cx, cy)
    if offconst <= 0.0:
        return ox, oy, False
    px, py, qx, qy, l2 = shortest_edge(ax, ay, bx, by, cx, cy)
    mx = 0.5 * (px + qx)
    my = 0.5 * (py + qy)
    dx = ox - mx
    dy = oy - my
    dist = math.sqrt(dx * dx + dy * dy)
    h = offconst * math.sqrt(l2)
    if dist <= h or dist == 0.0:
        return ox, oy, False
    f = h / dist
    return mx + f * dx, my + f * dy, True


@njit(cache=True)
def bad_bucket(ax, ay, bx, by, cx, cy, sin2_kappa, max_area, exp0, n_bucket):
    """-1 for a good triangle, else its queue bucket, by the length of its shortest edge.

    Like Triangle, the queue serves triangles with the shortest shortest-edge first: bucket
    ``floor(log2(l_min^2)) - exp0``, clamped to ``0 .. n_bucket - 1``, the lowest served first.

    With the squared edge lengths sorted l1 <= l2 <= l3 and 2A = |cross|, the smallest angle
    theta (opposite the shortest edge) has sin^2(theta) = (2A)^2 / (l2 l3); theta < kappa iff
    (2A)^2 < sin^2(kappa) l2 l3. No trigonometry, no square roots.
    """
    lab = (ax - bx) ** 2 + (ay - by) ** 2
    lbc = (bx - cx) ** 2 + (by - cy) ** 2
    lca = (cx - ax) ** 2 + (cy - ay) ** 2
    cross = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if lab <= lbc and lab <= lca:
        lmin, prod = lab, lbc * lca
    elif lbc <= lca:
        lmin, prod = lbc, lab * lca
    else:
        lmin, prod = lca, lab * lbc
    if not (cross * cross < sin2_kappa * prod or 0.5 * abs(cross) > max_area):
        return -1
    _, e = math.frexp(lmin)
    return min(max(e - exp0, 0), n_bucket - 1)
