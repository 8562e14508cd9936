"""Triangulation topology on flat arrays: links, splits, flips, growth (no coordinates here).

The state is the one in ARCHITECTURE.md:

- ``tri (cap_t, 3) int64``: vertex ids of each triangle, counter-clockwise; ``-1`` is the ghost
  vertex at infinity, and a ghost triangle ``(u, w, -1)`` (in any rotation) lies outside the
  hull edge ``u -> w``;
- ``nbr (cap_t, 3) int64``: ``nbr[t, i]`` is the triangle across edge ``i`` of ``t``, the edge
  opposite ``tri[t, i]``, which runs from ``tri[t, (i+1)%3]`` to ``tri[t, (i+2)%3]``;
- ``vtri (cap_v,) int64``: one triangle incident to each vertex (``-1`` if none).

With the ghost triangles the triangulation is a closed sphere, so every ``nbr`` entry of a live
triangle is a live triangle and ``n`` vertices give exactly ``2n - 2`` triangles (ghosts included).

Every new triangle made by :func:`split3`, :func:`split4` and :func:`flip` has the inserted vertex
at index 2, so the edge to test afterwards is always edge 2 (the "link edge" of the new vertex).
"""

import numpy as np
from .._jit import njit


@njit(cache=True)
def vertex_index(tri, t, v):
    """Index (0, 1, 2) of vertex ``v`` in triangle ``t``, or -1 if ``v`` is not a vertex of it."""
    if tri[t, 0] == v:
        return 0
    if tri[t, 1] == v:
        return 1
    if tri[t, 2] == v:
        return 2
    return -1


@njit(cache=True)
def edge_index(tri, t, a, b):
    """Index ``i`` of the edge of triangle ``t`` joining ``a`` and ``b`` (either direction), or -1."""
    for i in range(3):
        p = tri[t, (i + 1) % 3]
        q = tri[t, (i + 2) % 3]
        if (p == a and q == b) or (p == b and q == a):
            return i
    return -1


@njit(cache=True)
def back_index(nbr, n, t):
    """Index ``j`` with ``nbr[n, j] == t``: the edge of ``n`` that it shares with ``t``, or -1."""
    if nbr[n, 0] == t:
        return 0
    if nbr[n, 1] == t:
        return 1
    if nbr[n, 2] == t:
        return 2
    return -1


@njit(cache=True)
def ghost_index(tri, t):
    """Index of the ghost vertex ``-1`` in triangle ``t``, or -1 for a real triangle."""
    return vertex_index(tri, t, np.int64(-1))  # np.int64: a literal -1 compiles it again


@njit(cache=True)
def _replace_nbr(nbr, n, old, new):
    """In triangle ``n``, point the edge that pointed at ``old`` to ``new`` instead."""
    j = back_index(nbr, n, old)
    nbr[n, j] = new


@njit(cache=True)
def _set_vtri(vtri, v, t):
    if v >= 0:
        vtri[v] = t


@njit(cache=True)
def init_triangle(tri, nbr, vtri, a, b, c):
    """Start a triangulation from the CCW triangle ``(a, b, c)``: slot 0 and three ghosts.

    Returns the number of triangles used, 4.  Ghost ``(b, a, -1)`` lies across edge ``a -> b``,
    and so on; the ghosts are linked to each other across their edges through ``-1``.
    """
    tri[0, 0], tri[0, 1], tri[0, 2] = a, b, c
    tri[1, 0], tri[1, 1], tri[1, 2] = c, b, -1  # across edge 0 (b -> c)
    tri[2, 0], tri[2, 1], tri[2, 2] = a, c, -1  # across edge 1 (c -> a)
    tri[3, 0], tri[3, 1], tri[3, 2] = b, a, -1  # across edge 2 (a -> b)
    nbr[0, 0], nbr[0, 1], nbr[0, 2] = 1, 2, 3
    # ghost (c, b, -1): edge 0 = (b, -1) shared with ghost (b, a, -1); edge 1 = (-1, c) with (a, c, -1)
    nbr[1, 0], nbr[1, 1], nbr[1, 2] = 3, 2, 0
    nbr[2, 0], nbr[2, 1], nbr[2, 2] = 1, 3, 0
    nbr[3, 0], nbr[3, 1], nbr[3, 2] = 2, 1, 0
    vtri[a] = 0
    vtri[b] = 0
    vtri[c] = 0
    return np.int64(4)  # a literal 4 would make split3/split4 compile once more


@njit(cache=True)
def split3(tri, nbr, vtri, t, v, nt):
    """Split triangle ``t = (a, b, c)`` at a new vertex ``v`` inside it into three.

    ``t`` becomes ``(b, c, v)``, slot ``nt`` becomes ``(c, a, v)``, slot ``nt + 1`` ``(a, b, v)``::

                 c
               / | \\
             /   v   \\          each new triangle keeps its outer edge as edge 2
           /  /     \\  \\
          a ----------- b

    Works unchanged when ``t`` is a ghost (one of a, b, c is -1). Returns the new ``nt``.
    """
    a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
    na, nb, nc = nbr[t, 0], nbr[t, 1], nbr[t, 2]
    t1 = nt
    t2 = nt + 1
    tri[t, 0], tri[t, 1], tri[t, 2] = b, c, v
    tri[t1, 0], tri[t1, 1], tri[t1, 2] = c, a, v
    tri[t2, 0], tri[t2, 1], tri[t2, 2] = a, b, v
    nbr[t, 0], nbr[t, 1], nbr[t, 2] = t1, t2, na
    nbr[t1, 0], nbr[t1, 1], nbr[t1, 2] = t2, t, nb
    nbr[t2, 0], nbr[t2, 1], nbr[t2, 2] = t, t1, nc
    _replace_nbr(nbr, nb, t, t1)
    _replace_nbr(nbr, nc, t, t2)
    _set_vtri(vtri, a, t2)
    _set_vtri(vtri, b, t)
    _set_vtri(vtri, c, t)
    vtri[v] = t
    return nt + 2


@njit(cache=True)
def split4(tri, nbr, vtri, t, i, v, nt):
    """Split edge ``i`` of ``t`` and the triangle ``n`` across it at a new vertex ``v`` on that edge.

    With ``t = (a, b, c)`` rotated so that the edge is ``b -> c`` and ``n = (d, c, b)``::

              c                      c
            / | \\                  / | \\
          a   |   d     ->       a - v - d      t = (a,b,v), n = (b,d,v),
            \\ | /                  \\ | /         nt = (d,c,v), nt+1 = (c,a,v)
              b                      b

    Either triangle may be a ghost. Returns the new ``nt``.
    """
    n = nbr[t, i]
    j = back_index(nbr, n, t)
    a = tri[t, i]
    b = tri[t, (i + 1) % 3]
    c = tri[t, (i + 2) % 3]
    d = tri[n, j]
    nca = nbr[t, (i + 1) % 3]
    nab = nbr[t, (i + 2) % 3]
    nbd = nbr[n, (j + 1) % 3]
    ndc = nbr[n, (j + 2) % 3]
    t2 = nt
    t3 = nt + 1
    tri[t, 0], tri[t, 1], tri[t, 2] = a, b, v
    tri[n, 0], tri[n, 1], tri[n, 2] = b, d, v
    tri[t2, 0], tri[t2, 1], tri[t2, 2] = d, c, v
    tri[t3, 0], tri[t3, 1], tri[t3, 2] = c, a, v
    nbr[t, 0], nbr[t, 1], nbr[t, 2] = n, t3, nab
    nbr[n, 0], nbr[n, 1], nbr[n, 2] = t2, t, nbd
    nbr[t2, 0], nbr[t2, 1], nbr[t2, 2] = t3, n, ndc
    nbr[t3, 0], nbr[t3, 1], nbr[t3, 2] = t, t2, nca
    _replace_nbr(nbr, ndc, n, t2)
    _replace_nbr(nbr, nca, t, t3)
    _set_vtri(vtri, a, t)
    _set_vtri(vtri, b, t)
    _set_vtri(vtri, d, n)
    _set_vtri(vtri, c, t2)
    vtri[v] = t
    return nt + 2


@njit(cache=True)
def flip(tri, nbr, vtri, t, n, j):
    """Swap the diagonal shared by ``t = (x, y, v)`` (edge 2) and ``n``, where ``j`` is its index in ``n``.

    With ``n = (s, y, x)`` rotated to ``s`` at ``j``::

              v                    v
            /   \\                / | \\
          x ----- y     ->      x  |  y     t = (x, s, v), n = (s, y, v)
            \\   /                \\ | /
              s                    s

    Both results keep ``v`` at index 2. Either triangle may be a ghost.

    Two other kernels swap a diagonal in their own way, on purpose: ``refine/_smooth._repair``
    (Lawson flips after a smoothing move) writes ``t = (a, b, d), u = (a, d, c)`` and pushes the
    quad's sides by those slots, fused with its ``tmax`` / ``tmask`` updates; ``refine/_coarsen.
    _fan_flip`` flips inside a removed point's fan, in local arrays where polygon edges are
    ``-2 - i``. Calling this flip from either would change which slot holds which vertex, hence
    the order of later walks, flips and queue pops, and so could change the meshes (not tried;
    nor measured for speed).
    """
    x, y, v = tri[t, 0], tri[t, 1], tri[t, 2]
    s = tri[n, j]
    ty = nbr[t, 0]
    tx = nbr[t, 1]
    nxs = nbr[n, (j + 1) % 3]  # edge of n opposite y: x -> s
    nsy = nbr[n, (j + 2) % 3]  # edge of n opposite x: s -> y
    tri[t, 0], tri[t, 1], tri[t, 2] = x, s, v
    tri[n, 0], tri[n, 1], tri[n, 2] = s, y, v
    nbr[t, 0], nbr[t, 1], nbr[t, 2] = n, tx, nxs
    nbr[n, 0], nbr[n, 1], nbr[n, 2] = ty, t, nsy
    _replace_nbr(nbr, ty, t, n)
    _replace_nbr(nbr, nxs, n, t)
    _set_vtri(vtri, x, t)
    _set_vtri(vtri, s, t)
    _set_vtri(vtri, y, n)
    vtri[v] = t


@njit(cache=True)
def grow_tri(tri, nbr, need):
    """Return ``(tri, nbr)`` with room for at least ``need`` triangles (capacity doubled as needed).

    The old rows are copied; new rows are filled with -1. Returns the same arrays if they fit.
    """
    cap = tri.shape[0]
    if need <= cap:
        return tri, nbr
    new_cap = max(cap, 4)
    while new_cap < need:
        new_cap *= 2
    tri2 = np.full((new_cap, 3), -1, dtype=np.int64)
    nbr2 = np.full((new_cap, 3), -1, dtype=np.int64)
    tri2[:cap] = tri
    nbr2[:cap] = nbr
    return tri2, nbr2


@njit(cache=True)
def grow_vertices(xy, vtri, need):
    """Return ``(xy, vtri)`` with room for at least ``need`` vertices (capacity doubled as needed).

    New coordinate rows are NaN, new ``vtri`` entries -1. Returns the same arrays if they fit.
    """
    cap = xy.shape[0]
    if need <= cap:
        return xy, vtri
    new_cap = max(cap, 4)
    while new_cap < need:
        new_cap *= 2
    xy2 = np.full((new_cap, 2), np.nan)
    vtri2 = np.full(new_cap, -1, dtype=np.int64)
    xy2[:cap] = xy
    vtri2[:cap] = vtri
    return xy2, vtri2


@njit(cache=True)
def check_topology(tri, nbr, vtri, nt):
    """Consistency of the first ``nt`` triangles; returns 0 if consistent, else a nonzero code.

    Codes: 1 a triangle without exactly 0 or 1 ghost vertex or with a repeated vertex,
    2 a neighbour out of range, 3 a neighbour that does not point back, 4 a shared edge whose
    vertices do not match (reversed), 5 a ``vtri`` entry not incident to its vertex.
    """
    for t in range(nt):
        g = 0
        for i in range(3):
            if tri[t, i] == -1:
                g += 1
        if g > 1 or tri[t, 0] == tri[t, 1] or tri[t, 1] == tri[t, 2] or tri[t, 0] == tri[t, 2]:
            return 1
        for i in range(3):
            n = nbr[t, i]
            if n < 0 or n >= nt:
                return 2
            j = back_index(nbr, n, t)
            if j < 0:
                return 3
            a = tri[t, (i + 1) % 3]
            b = tri[t, (i + 2) % 3]
            if tri[n, (j + 1) % 3] != b or tri[n, (j + 2) % 3] != a:
                return 4
    for v in range(vtri.shape[0]):
        t = vtri[v]
        if t >= 0 and (t >= nt or vertex_index(tri, t, v) < 0):
            return 5
    return 0
