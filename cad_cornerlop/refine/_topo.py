"""Topology queries the refinement needs on the live triangulation (no coordinates here).

Edge ``i`` of triangle ``t`` joins ``tri[t, (i+1) % 3]`` and ``tri[t, (i+2) % 3]``; ``nbr[t, i]`` is
the triangle across it. Every vertex star is a closed cycle, thanks to the ghost triangles.
"""

from .._jit import njit

from ..engine._topology import vertex_index as vindex  # noqa: F401  (re-exported)


@njit(cache=True)
def find_edge(tri, nbr, vtri, a, b):
    """The triangle ``t`` to the left of a -> b and the index ``i`` of that edge in it.

    Rotates around ``a``: in each triangle (a, x, y) of its star, listed counter-clockwise,
    the edge a -> x has the triangle on its left; the next triangle around ``a`` is the one
    across the edge a-x (the edge opposite y). Returns (-1, -1) when a-b is not an edge.
    """
    t0 = vtri[a]
    t = t0
    for _ in range(1 << 30):
        j = vindex(tri, t, a)
        if j < 0:  # corrupted star: refuse rather than loop
            return -1, -1
        if tri[t, (j + 1) % 3] == b:
            return t, (j + 2) % 3
        t = nbr[t, (j + 2) % 3]
        if t == t0:
            break
    return -1, -1


@njit(cache=True)
def apex_across(tri, nbr, t, i):
    """The vertex of the neighbour across edge ``i`` of ``t`` that is not on that edge."""
    u = nbr[t, i]
    a = tri[t, (i + 1) % 3]
    b = tri[t, (i + 2) % 3]
    for k in range(3):
        w = tri[u, k]
        if w != a and w != b:
            return w
    return -1


@njit(cache=True, inline="always")
def is_ghost(tri, t):
    return tri[t, 0] < 0 or tri[t, 1] < 0 or tri[t, 2] < 0


# -- subcurve incidence lists: record r = 2 s + e is subcurve s at its end e (0 start, 1 end) --

@njit(cache=True)
def inc_add(vinc, inext, v, s, e):
    r = 2 * s + e
    inext[r] = vinc[v]
    vinc[v] = r


@njit(cache=True)
def inc_remove(vinc, inext, v, s, e):
    r = 2 * s + e
    if vinc[v] == r:
        vinc[v] = inext[r]
        inext[r] = -1
        return
    q = vinc[v]
    while q >= 0:
        if inext[q] == r:
            inext[q] = inext[r]
            inext[r] = -1
            return
        q = inext[q]


@njit(cache=True, inline="always")
def find_sub(vinc, inext, sa, sb, a, b):
    """The subcurve joining vertices ``a`` and ``b`` (either direction), or -1."""
    r = vinc[a]
    while r >= 0:
        s = r >> 1
        other = sb[s] if (r & 1) == 0 else sa[s]
        if other == b:
            return s
        r = inext[r]
    return -1
