"""Point location and insertion into a Delaunay triangulation with ghost triangles.

Two ways to insert a vertex, both with the exact predicates of :mod:`._predicates`:

- Bowyer-Watson, for the refinement kernel: :func:`locate`, then :func:`cavity` (the triangles
  in conflict with the point), then :func:`fill_cavity` (the star of the new vertex);
- Lawson flips, for the batch :func:`build_flips`: split the triangle (or edge) holding the point,
  then flip the link edges of the new vertex that fail the in-circle test.

Conflict with a ghost triangle ``(u, w, -1)`` (its "circumcircle" in the limit): the point is in
the open half-plane outside the hull edge, ``orient2d(u, w, p) > 0``, or on the open hull edge
itself. The state arrays are those of :mod:`._topology`.
"""

import numpy as np
from .._jit import njit

from ._predicates import incircle, orient2d
from ._topology import (  # noqa: F401  (re-exported: the refinement kernel's toolbox)
    back_index,
    check_topology,
    edge_index,
    flip,
    ghost_index,
    grow_tri,
    grow_vertices,
    init_triangle,
    split3,
    split4,
    vertex_index,
)


@njit(cache=True)
def _orient_edge(xy, tri, t, i, x, y):
    """orient2d of edge ``i`` of the real triangle ``t`` with the point (x, y)."""
    a = tri[t, (i + 1) % 3]
    b = tri[t, (i + 2) % 3]
    return orient2d(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], x, y)


@njit(cache=True)
def _walk(xy, tri, nbr, x, y, t_start, stochastic, max_steps):
    """Visibility walk from ``t_start`` towards (x, y); returns ``(t, zero_mask, ok)``.

    ``t`` is a real triangle whose closure holds the point, with bit ``i`` of ``zero_mask`` set when
    the point is on the line of edge ``i``, or a ghost whose open outer half-plane holds it
    (``zero_mask`` 0). The walk never re-tests the edge it came through (its side is known);
    ``stochastic`` picks the first edge to test at random (Devillers' remembering stochastic walk,
    which terminates on any triangulation); ``ok`` is False after ``max_steps`` steps.
    """
    t = t_start
    entry = -1
    g = ghost_index(tri, t)
    if g >= 0:
        u = tri[t, (g + 1) % 3]
        w = tri[t, (g + 2) % 3]
        o = orient2d(xy[u, 0], xy[u, 1], xy[w, 0], xy[w, 1], x, y)
        if o > 0:
            return t, 0, True
        n = nbr[t, g]
        if o < 0:
            entry = back_index(nbr, n, t)  # else on the hull line: test all three edges
        t = n
    seed = np.uint64(0x9E3779B97F4A7C15)
    for _ in range(max_steps):
        first = 0
        if entry >= 0:
            first = entry + 1
        if stochastic:
            seed ^= seed << np.uint64(13)
            seed ^= seed >> np.uint64(7)
            seed ^= seed << np.uint64(17)
            first += np.int64(seed & np.uint64(1))
        mask = 0
        moved = False
        for k in range(3):
            i = (first + k) % 3
            if i == entry:
                continue
            o = _orient_edge(xy, tri, t, i, x, y)
            if o < 0:
                n = nbr[t, i]
                entry = back_index(nbr, n, t)
                if tri[n, entry] == -1:  # crossed a hull edge: the point is outside it
                    return n, 0, True
                t = n
                moved = True
                break
            if o == 0:
                mask |= 1 << i
        if not moved:
            return t, mask, True
    return t, 0, False


@njit(cache=True)
def _locate(xy, tri, nbr, x, y, t_start):
    """:func:`locate` that also returns the zero mask of the final triangle (-1, 0 on failure)."""
    cap = tri.shape[0]
    # np.bool_, not a bare True / False: numba types a constant argument as a literal and
    # compiles the callee (with its callees) once per literal value
    t, mask, ok = _walk(xy, tri, nbr, x, y, t_start, np.bool_(False), cap + 16)
    if not ok:
        t, mask, ok = _walk(xy, tri, nbr, x, y, t, np.bool_(True), 64 * cap + 1024)
    if not ok:
        return -1, 0
    return t, mask


@njit(cache=True)
def locate(xy, tri, nbr, x, y, t_start):
    """Triangle whose closure contains (x, y), walking from triangle ``t_start``.

    Returns a real triangle when the point is in the closed hull, else a ghost triangle whose open
    outer half-plane contains it; -1 only if the arrays are not a valid triangulation.
    """
    return _locate(xy, tri, nbr, x, y, t_start)[0]


@njit(cache=True)
def _strictly_between(xy, u, w, x, y):
    """For (x, y) on the line through u and w: is it strictly between them (exact)?"""
    ux, uy, wx, wy = xy[u, 0], xy[u, 1], xy[w, 0], xy[w, 1]
    if ux != wx:
        return min(ux, wx) < x < max(ux, wx)
    return min(uy, wy) < y < max(uy, wy)


@njit(cache=True)
def in_conflict(xy, tri, t, x, y):
    """Is (x, y) strictly inside the circumcircle of ``t`` (ghosts: see the module docstring)?"""
    g = ghost_index(tri, t)
    if g < 0:
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        return (
            incircle(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1], x, y) > 0
        )
    u = tri[t, (g + 1) % 3]
    w = tri[t, (g + 2) % 3]
    o = orient2d(xy[u, 0], xy[u, 1], xy[w, 0], xy[w, 1], x, y)
    if o > 0:
        return True
    return o == 0 and _strictly_between(xy, u, w, x, y)


@njit(cache=True)
def cavity(xy, tri, nbr, x, y, t0, mark, stamp, cav):
    """Bowyer-Watson cavity of (x, y): the triangles in conflict with it, grown from ``t0``.

    ``t0`` must contain the point (as :func:`locate` returns it). Writes the ids to ``cav[:k]``
    and sets ``mark[t] = stamp`` for them; other ``mark`` entries are untouched.

    Returns ``k``; 0 if ``t0`` is not in conflict (the point is a vertex already); -1 if ``cav``
    is too short (grow it and retry with a new stamp).
    """
    if not in_conflict(xy, tri, t0, x, y):
        return 0
    cap = cav.shape[0]
    if cap < 1:
        return -1
    cav[0] = t0
    mark[t0] = stamp
    k = 1
    i = 0
    while i < k:
        t = cav[i]
        i += 1
        for e in range(3):
            n = nbr[t, e]
            if mark[n] == stamp or not in_conflict(xy, tri, n, x, y):
                continue
            if k >= cap:
                return -1
            mark[n] = stamp
            cav[k] = n
            k += 1
    return k


@njit(cache=True)
def fill_cavity(xy, tri, nbr, vtri, v, cav, k, nt, mark, stamp, newt):
    """Replace the cavity ``cav[:k]`` (marked ``stamp``) by the star of vertex ``v``.

    The boundary of a cavity with ``k`` triangles has ``k + 2`` edges; the new triangle on boundary
    edge ``a -> b`` is ``(a, b, v)`` (``v`` at index 2), in the ``k`` cavity slots and then slots
    ``nt`` and ``nt + 1``. Returns ``(nt + 2, k + 2)`` with the new ids in ``newt[:k + 2]``, or
    ``(nt, -1)`` and no change if ``newt`` or ``tri`` is too short or the cavity is not a disc.
    With ``4 (k + 2)`` entries or more, ``newt`` past the new ids is scratch.
    """
    knew = k + 2
    if k < 1 or newt.shape[0] < knew or nt + 2 > tri.shape[0]:
        return nt, -1
    t0 = -1
    i0 = -1
    for m in range(k):
        t = cav[m]
        for i in range(3):
            if mark[nbr[t, i]] != stamp:
                t0 = t
                i0 = i
                break
        if t0 >= 0:
            break
    if t0 < 0:
        return nt, -1
    # Walk the boundary counter-clockwise: after edge a -> b, turn around b inside the cavity.
    # the boundary: start vertex, outside triangle, its edge index; in newt[knew:4 knew] when
    # there is room (no allocation per insertion), else in an array of its own (a huge cavity)
    if newt.shape[0] >= 4 * knew:
        bnd = newt
        o = knew
    else:
        bnd = np.empty(3 * knew, dtype=np.int64)
        o = 0
    t = t0
    i = i0
    cnt = 0
    while True:
        if cnt >= knew:
            return nt, -1
        a = tri[t, (i + 1) % 3]
        b = tri[t, (i + 2) % 3]
        n = nbr[t, i]
        bnd[o + 3 * cnt] = a
        bnd[o + 3 * cnt + 1] = n
        bnd[o + 3 * cnt + 2] = edge_index(tri, n, a, b)
        cnt += 1
        i = (i + 1) % 3  # the edge of t that starts at b
        turns = 0
        while mark[nbr[t, i]] == stamp:
            t = nbr[t, i]
            i = (vertex_index(tri, t, b) + 2) % 3
            turns += 1
            if turns > k:
                return nt, -1
        if t == t0 and i == i0:
            break
    if cnt != knew:
        return nt, -1
    for j in range(knew):
        newt[j] = cav[j] if j < k else nt + (j - k)
    for j in range(knew):
        s = newt[j]
        a = bnd[o + 3 * j]
        n = bnd[o + 3 * j + 1]
        tri[s, 0] = a
        tri[s, 1] = bnd[o + 3 * ((j + 1) % knew)]
        tri[s, 2] = v
        nbr[s, 0] = newt[(j + 1) % knew]
        nbr[s, 1] = newt[(j - 1) % knew]
        nbr[s, 2] = n
        nbr[n, bnd[o + 3 * j + 2]] = s
        if a >= 0:
            vtri[a] = s
    vtri[v] = newt[0]
    return nt + 2, knew


@njit(cache=True)
def _legalize(xy, tri, nbr, vtri, v, stack, sp):
    """Lawson flips of the link edges of ``v`` queued in ``stack[:sp]`` (edge 2 of each).

    A ghost pair flips when the point sees the neighbouring hull edge strictly (the new real
    triangle is CCW); a real/ghost pair (a hull edge) never does. Each flip pops one edge and
    pushes two, and adds one edge at ``v``, so the stack never holds more than ``4 + deg(v)``
    entries: a stack of ``n + 8`` entries cannot overflow.
    """
    vx = xy[v, 0]
    vy = xy[v, 1]
    while sp > 0:
        sp -= 1
        t = stack[sp]
        n = nbr[t, 2]
        j = back_index(nbr, n, t)
        s = tri[n, j]
        if s < 0:
            continue
        x = tri[t, 0]
        y = tri[t, 1]
        if x < 0:
            do_flip = orient2d(xy[s, 0], xy[s, 1], xy[y, 0], xy[y, 1], vx, vy) > 0
        elif y < 0:
            do_flip = orient2d(xy[x, 0], xy[x, 1], xy[s, 0], xy[s, 1], vx, vy) > 0
        else:
            do_flip = (
                incircle(xy[x, 0], xy[x, 1], xy[y, 0], xy[y, 1], vx, vy, xy[s, 0], xy[s, 1]) > 0
            )
        if do_flip:
            flip(tri, nbr, vtri, t, n, j)
            stack[sp] = t
            stack[sp + 1] = n
            sp += 2


@njit(cache=True)
def insert_flip(xy, tri, nbr, vtri, v, t_start, nt, stack):
    """Insert vertex ``v`` (coordinates in ``xy[v]``) by a split and Lawson flips.

    The caller guarantees room for two more triangles and ``stack`` of at least ``nv + 8``
    entries (``nv`` the number of vertices, see :func:`_legalize`). Returns ``(nt, same)``:
    ``same`` is -1 if ``v`` was inserted, the id of an existing vertex at the same point (``v`` not
    inserted), or -2 if location failed.
    """
    x = xy[v, 0]
    y = xy[v, 1]
    t, mask = _locate(xy, tri, nbr, x, y, t_start)
    if t < 0:
        return nt, -2
    if mask == 0:
        n1 = nt
        nt = split3(tri, nbr, vtri, t, v, nt)
        stack[0] = t
        stack[1] = n1
        stack[2] = n1 + 1
        sp = 3
    elif mask == 1 or mask == 2 or mask == 4:
        i = 0 if mask == 1 else (1 if mask == 2 else 2)
        n = nbr[t, i]
        n1 = nt
        nt = split4(tri, nbr, vtri, t, i, v, nt)
        stack[0] = t
        stack[1] = n
        stack[2] = n1
        stack[3] = n1 + 1
        sp = 4
    else:  # on two edge lines: the point is their common vertex
        m = 0 if (mask & 1) == 0 else (1 if (mask & 2) == 0 else 2)
        return nt, tri[t, m]
    _legalize(xy, tri, nbr, vtri, v, stack, sp)
    return nt, -1


@njit(cache=True)
def build_flips(xy, order, a, b, c, tri, nbr, vtri, same):
    """Delaunay triangulation of ``xy`` by Lawson insertion in the order ``order``; returns ``nt``.

    ``a, b, c`` is a non-degenerate first triangle (any orientation); every other vertex of
    ``order`` is inserted after it, walking from the triangle of the previous one. The caller
    passes the state arrays (any integer dtype: int32 halves the memory traffic), ``tri`` and
    ``nbr`` with room for ``2 n + 4`` triangles; ``vtri`` and ``same`` are overwritten, ``same[v]``
    being the vertex that ``v`` coincides with (-1 for the inserted ones, -2 if location failed).

    This is :func:`insert_flip` fused by hand into one loop: a numba function that takes arrays
    and calls the (opaque) exact stage of a predicate pays atomic reference counting on every
    call, which cost a third of the run time. The walk is the plain visibility walk, falling back
    to :func:`_locate` (with its stochastic walk) after a step bound.
    """
    vtri[:] = -1
    same[:] = -1
    if orient2d(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1]) < 0:
        b, c = c, b
    nt = init_triangle(tri, nbr, vtri, a, b, c)
    stack = np.empty(xy.shape[0] + 8, dtype=np.int64)  # enough: see _legalize
    max_steps = tri.shape[0] + 16
    t = 0
    for k in range(order.shape[0]):
        v = order[k]
        if v == a or v == b or v == c:
            continue
        x = xy[v, 0]
        y = xy[v, 1]
        # --- locate: visibility walk from the last triangle (see _walk)
        entry = -1
        g = ghost_index(tri, t)
        if g >= 0:
            u = tri[t, (g + 1) % 3]
            w = tri[t, (g + 2) % 3]
            o = orient2d(xy[u, 0], xy[u, 1], xy[w, 0], xy[w, 1], x, y)
            if o <= 0:
                n = nbr[t, g]
                if o < 0:
                    entry = back_index(nbr, n, t)
                t = n
        mask = 0
        if g < 0 or entry >= 0 or tri[t, 0] >= 0 and tri[t, 1] >= 0 and tri[t, 2] >= 0:
            found = False
            for _ in range(max_steps):
                mask = 0
                moved = False
                for kk in range(3):
                    i = (entry + 1 + kk) % 3
                    if i == entry:
                        continue
                    p = tri[t, (i + 1) % 3]
                    q = tri[t, (i + 2) % 3]
                    o = orient2d(xy[p, 0], xy[p, 1], xy[q, 0], xy[q, 1], x, y)
                    if o < 0:
                        n = nbr[t, i]
                        entry = back_index(nbr, n, t)
                        t = n
                        moved = True
                        break
                    if o == 0:
                        mask |= 1 << i
                if not moved:
                    found = True
                    break
                if tri[t, entry] == -1:  # crossed a hull edge: the point is outside it
                    mask = 0
                    found = True
                    break
            if not found:
                t, mask = _locate(xy, tri, nbr, x, y, t)
                if t < 0:
                    same[v] = -2
                    t = 0
                    continue
        # --- split the triangle or edge holding the point
        if mask == 0:
            n1 = nt
            nt = split3(tri, nbr, vtri, t, v, nt)
            stack[0] = t
            stack[1] = n1
            stack[2] = n1 + 1
            sp = 3
        elif mask == 1 or mask == 2 or mask == 4:
            i = 0 if mask == 1 else (1 if mask == 2 else 2)
            n = nbr[t, i]
            n1 = nt
            nt = split4(tri, nbr, vtri, t, i, v, nt)
            stack[0] = t
            stack[1] = n
            stack[2] = n1
            stack[3] = n1 + 1
            sp = 4
        else:  # on two edge lines: the point is their common vertex
            m = 0 if (mask & 1) == 0 else (1 if (mask & 2) == 0 else 2)
            same[v] = tri[t, m]
            continue
        # --- Lawson flips: a copy of _legalize's loop (x, y for vx, vy), fused by hand like the
        # walk above; a call here cost a third of the run time (see the docstring)
        while sp > 0:
            sp -= 1
            f = stack[sp]
            n = nbr[f, 2]
            j = back_index(nbr, n, f)
            s = tri[n, j]
            if s < 0:
                continue
            p = tri[f, 0]
            q = tri[f, 1]
            if p < 0:
                do_flip = orient2d(xy[s, 0], xy[s, 1], xy[q, 0], xy[q, 1], x, y) > 0
            elif q < 0:
                do_flip = orient2d(xy[p, 0], xy[p, 1], xy[s, 0], xy[s, 1], x, y) > 0
            else:
                do_flip = (
                    incircle(xy[p, 0], xy[p, 1], xy[q, 0], xy[q, 1], x, y, xy[s, 0], xy[s, 1]) > 0
                )
            if do_flip:
                flip(tri, nbr, vtri, f, n, j)
                stack[sp] = f
                stack[sp + 1] = n
                sp += 2
        t = vtri[v]
    return nt
