"""Coarsening (``coarsen=True``): remove the Steiner points the finished mesh does not need.

After refinement every Steiner point is tried, newest first, then again the neighbours of the
points removed (up to three sweeps). Removing a point v from the Delaunay triangulation leaves
its star polygon (the link of v), which is filled with
the Delaunay triangulation of the link (Devillers' ears: a convex ear of the polygon whose
circumcircle holds no link vertex, exact ``orient2d`` / ``incircle``). The removal is kept only
if the mesh still satisfies everything :func:`cad_cornerlop.verify.verify` checks:

- every new triangle inside the domain has all angles >= kappa, or its circumcentre lies in a
  ball B(q) (step 13 as the paper states it leaves such a triangle alone, and Lemma 6(2)
  explains it), and fits its area bound (the region's max area, the size function at its
  centroid, and the old star's smallest bound);
- a point inside a curve (between subcurves a-v and v-b of the same curve) is removed only if
  the merged chord a-b is an edge of the new triangulation, no longer than the curve allows,
  and its closed diametral disk holds no vertex (both apices tested, Lemma 6(1));
- a point on the convex hull only if it lies on the hull edge that replaces it (a straight
  outer boundary);
- input points, points on pseudo-input ball arcs (Section 6) and points where three or more
  subcurves meet are never removed.

Removing a point cannot put a vertex into a ball or a diametral disk, so every other subcurve
stays a Gabriel edge and every other triangle is unchanged. The freed triangle slots become
dead ghosts (``tri = -1``, region OUTSIDE) and the removed vertices get ``vtri = -1``; the
driver compacts the vertex ids when it builds the Mesh.

After the removals, edge collapses (:func:`collapse`): two free Steiner points joined by an
edge (on no curve, off the hull, in one region) become one point at their midpoint. The union
of their stars is refilled by the fan from the midpoint (which must see the whole polygon) and
Lawson-flipped until every inner edge is locally Delaunay; the same kappa and area checks
apply, and every polygon edge must be locally Delaunay against the triangle outside it, so by
the Delaunay lemma the whole mesh is Delaunay. The midpoint lies in no ball and in no diametral
disk of a subcurve on the polygon (only those can hold it, the mesh being Delaunay).

Dead triangle slots are not reused (``cnt[NT]`` keeps them; two per removal or collapse).

The driver (``refine``) runs removals and collapses ``coarsen`` times, with three sweeps of
angle smoothing and the repair by rules 11-13 in between: stars the smoothing relaxed have room
for more.
"""

import numpy as np
from .._jit import njit

from ..engine._predicates import incircle, indiametral, orient2d
from . import _state as S
from ._construct import circumcenter, sin2_min_angle
from ._triangles import grid_area
from ._topo import find_sub, inc_add, inc_remove, vindex

#: Largest star handled (a larger one is left alone).
MAXK = 48

#: Neighbours tried per point for an edge collapse, nearest first.
NTRY = 3


@njit(cache=True)
def _star(tri, nbr, vtri, v, T, L):
    """Triangles around v counter-clockwise, T[i] = (v, L[i], L[i+1]); returns k or -1."""
    t0 = vtri[v]
    if t0 < 0:
        return -1
    t = t0
    k = 0
    while True:
        j = vindex(tri, t, v)
        if j < 0 or k >= MAXK:
            return -1
        T[k] = t
        L[k] = tri[t, (j + 1) % 3]
        k += 1
        t = nbr[t, (j + 1) % 3]
        if t == t0:
            return k


@njit(cache=True)
def _ears(xy, P, m, out):
    """Delaunay triangulation of the simple CCW polygon P[:m] by ears; ``out[:m-2]`` gets the
    triangles. Every ear is checked against all m polygon vertices. Returns False if stuck."""
    nxt = np.empty(m, np.int64)
    prv = np.empty(m, np.int64)
    for i in range(m):
        nxt[i] = (i + 1) % m
        prv[i] = (i - 1) % m
    left = m
    i = 0
    nout = 0
    tries = 0
    while left > 3:
        p = prv[i]
        n = nxt[i]
        a, b, c = P[p], P[i], P[n]
        ok = orient2d(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1]) > 0.0
        if ok:
            for j in range(m):
                w = P[j]
                if w == a or w == b or w == c:
                    continue
                if incircle(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1],
                            xy[w, 0], xy[w, 1]) > 0.0:
                    ok = False
                    break
        if ok:
            out[nout, 0] = a
            out[nout, 1] = b
            out[nout, 2] = c
            nout += 1
            nxt[p] = n
            prv[n] = p
            left -= 1
            i = n
            tries = 0
        else:
            i = nxt[i]
            tries += 1
            if tries > left:
                return False
    p = prv[i]
    n = nxt[i]
    a, b, c = P[p], P[i], P[n]
    if orient2d(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1]) <= 0.0:
        return False
    out[nout, 0] = a
    out[nout, 1] = b
    out[nout, 2] = c
    return True


@njit(cache=True, inline="always")
def _twice_area(xy, tri, t):
    a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
    return ((xy[b, 0] - xy[a, 0]) * (xy[c, 1] - xy[a, 1])
            - (xy[b, 1] - xy[a, 1]) * (xy[c, 0] - xy[a, 0]))


@njit(cache=True)
def _has_edge(nt, a, b):
    for q in range(len(nt)):
        for e in range(3):
            if nt[q, e] == a and nt[q, (e + 1) % 3] == b:
                return q
    return -1


@njit(cache=True)
def _note_skipped(st, t, sin2k):
    """A new triangle t below kappa (kept because its circumcentre is in a ball) goes on
    rule 13's list of triangles left alone, so a later round re-queues it (a ball that shrinks
    in a repair may free it), as for the ones rule 13 itself leaves."""
    xy, tri = st.xy, st.tri
    a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
    if sin2_min_angle(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1]) >= sin2k:
        return
    if st.cnt[S.N_SKIPPED] < len(st.skipped):
        st.skipped[st.cnt[S.N_SKIPPED]] = t
        st.cnt[S.N_SKIPPED] += 1
    else:
        st.cnt[S.SKIP_LOST] = 1


@njit(cache=True)
def _left_alone(xy, bd2, balls, x, y, z):
    """Whether step 13 of Algorithm 1, as the paper states it, leaves triangle xyz alone: its
    circumcentre lies in a ball B(q). (Then Lemma 6(2) explains it: it lies within 2 d(q).)"""
    cx, cy = circumcenter(xy[x, 0], xy[x, 1], xy[y, 0], xy[y, 1], xy[z, 0], xy[z, 1])
    for q in balls:
        if (cx - xy[q, 0]) ** 2 + (cy - xy[q, 1]) ** 2 < bd2[q]:
            return True
    return False


@njit(cache=True, inline="always")
def _fits(xy, bd2, regmax, hgrid, hpar, balls, x, y, z, r, amin, sin2k):
    """The area bound of a new triangle xyz of region r if it may stay: counter-clockwise in
    floats, kappa met (or its circumcentre in a ball: step 13 leaves it), its area within the
    region's max area, the size function at its centroid and ``amin``; else -1. (Arrays, not
    the state tuple: a call taking the tuple pays a reference count per array.)"""
    ax, ay, bx, by, cx, cy = xy[x, 0], xy[x, 1], xy[y, 0], xy[y, 1], xy[z, 0], xy[z, 1]
    s2m = sin2_min_angle(ax, ay, bx, by, cx, cy)
    if s2m < 0.0 or (s2m < sin2k and not _left_alone(xy, bd2, balls, x, y, z)):
        return -1.0
    bound = min(amin, regmax[r], grid_area(hgrid, hpar, (ax + bx + cx) / 3.0, (ay + by + cy) / 3.0))
    if 0.5 * ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)) > bound:
        return -1.0
    return bound


@njit(cache=True)
def _commit(st, sl, ns, nt, nn, nnb, O, nreg, amax, sin2k):
    """Write the new triangles ``nt[:nn]`` into the slots ``sl[:nn]`` and kill ``sl[nn:ns]``.
    ``nnb[q, e]``: the new triangle across the edge opposite vertex e, or ``-2 - i`` for the
    outer triangle ``O[i]`` (whose pointer back is updated); regions ``nreg``, area bounds
    ``amax`` (domain triangles), a triangle left below kappa noted as skipped."""
    tri, nbr = st.tri, st.nbr
    for q in range(nn):
        t = sl[q]
        for e in range(3):
            tri[t, e] = nt[q, e]
    for q in range(nn):
        t = sl[q]
        for e in range(3):
            o = nnb[q, e]
            if o >= 0:
                nbr[t, e] = sl[o]
                continue
            w = O[-2 - o]
            nbr[t, e] = w
            x, y = nt[q, (e + 1) % 3], nt[q, (e + 2) % 3]
            for f in range(3):  # w's edge y -> x now faces t
                if tri[w, (f + 1) % 3] == y and tri[w, (f + 2) % 3] == x:
                    nbr[w, f] = t
        st.treg[t] = nreg[q]
        st.tmax[t] = amax[q] if nreg[q] >= 0 else np.inf
        if nreg[q] >= 0:
            _note_skipped(st, t, sin2k)
        if nt[q, 0] >= 0 and nt[q, 1] >= 0 and nt[q, 2] >= 0:
            for e in range(3):
                st.vtri[nt[q, e]] = t
    for q in range(nn, ns):
        t = sl[q]
        for e in range(3):
            tri[t, e] = -1
            nbr[t, e] = -1
        st.treg[t] = S.OUTSIDE
        st.tq[t] = 0


@njit(cache=True)
def _try_remove(st, v, sin2k, balls, T, L, P, O, nt, nreg, nnb, amax, todo):
    """Remove vertex v if the mesh keeps its guarantees; True if removed."""
    tri, nbr, xy = st.tri, st.nbr, st.xy
    k = _star(tri, nbr, st.vtri, v, T, L)
    if k < 3:
        return False
    # the subcurves at v: none, or exactly s1 = a -> v and s2 = v -> b on one curve
    s1 = -1
    s2 = -1
    r = st.vinc[v]
    nrec = 0
    while r >= 0:
        nrec += 1
        if (r & 1) == 1:
            s1 = r >> 1
        else:
            s2 = r >> 1
        r = st.inext[r]
    on_curve = nrec > 0
    if on_curve:
        if nrec != 2 or s1 < 0 or s2 < 0 or st.sc[s1] != st.sc[s2]:
            return False
        if st.sc[s1] < 0 or st.sc[s1] >= st.cnt[S.NC_REAL]:  # dead, or a Section 6 arc
            return False
    a = st.sa[s1] if on_curve else -1
    b = st.sb[s2] if on_curve else -1
    # the link; on the convex hull the ghost vertex is rotated to the end
    g = -1
    for i in range(k):
        if L[i] < 0:
            if g >= 0:
                return False
            g = i
    amin = np.inf
    reg0 = S.UNKNOWN
    for i in range(k):
        t = T[i]
        if tri[t, 0] >= 0 and tri[t, 1] >= 0 and tri[t, 2] >= 0:
            amin = min(amin, st.tmax[t])
            if not on_curve:
                if reg0 == S.UNKNOWN:
                    reg0 = st.treg[t]
                elif st.treg[t] != reg0:
                    return False
    if not on_curve:
        # k - 2 triangles replace k: one has at least the mean area, so a star already fuller
        # than (k - 2) times the bound cannot lose its point (most stars of a size-driven mesh)
        if reg0 < 0:
            return False
        star = 0.0
        for i in range(k):
            star += _twice_area(xy, tri, T[i])
        if 0.5 * star > (k - 2) * min(amin, st.regmax[reg0]) * (1.0 + 1e-9):
            return False
    return _refill(st, v, k, g, on_curve, a, b, s1, s2, reg0, amin, sin2k, balls, T, L, P, O, nt,
                   nreg, nnb, amax, todo)


@njit(cache=True)
def _refill(st, v, k, g, on_curve, a, b, s1, s2, reg0, amin, sin2k, balls, T, L, P, O, nt, nreg,
            nnb, amax, todo):
    """Fill the star of v (k triangles, the ghost at link index g or -1) with Delaunay ears and
    commit if every check passes; True if v is gone."""
    tri, nbr, xy = st.tri, st.nbr, st.xy
    m = k if g < 0 else k - 1
    if m < 3:
        return False
    for i in range(m):
        P[i] = L[(g + 1 + i) % k] if g >= 0 else L[i]
    if g >= 0:
        # v must lie on the hull edge P[m-1] -> P[0] that replaces it, the rest strictly inside
        if not on_curve:
            return False
        u, w = P[m - 1], P[0]
        if orient2d(xy[u, 0], xy[u, 1], xy[v, 0], xy[v, 1], xy[w, 0], xy[w, 1]) != 0.0:
            return False
        if not ((u == a and w == b) or (u == b and w == a)):
            return False
    if not _ears(xy, P, m, nt):
        return False
    nn = m - 2
    if g >= 0:  # the hull edge P[0] -> P[m-1] gets one ghost (outside on its left)
        nt[nn, 0] = P[0]
        nt[nn, 1] = P[m - 1]
        nt[nn, 2] = -1
        nn += 1
    # regions of the new triangles
    if on_curve:
        qa = _has_edge(nt[:nn], a, b)
        qb = _has_edge(nt[:nn], b, a)
        if qa < 0 and qb < 0:
            return False
        c = st.sc[s1]
        for q in range(nn):
            nreg[q] = S.UNKNOWN
        if qa >= 0:
            nreg[qa] = st.cleft[c]
        if qb >= 0:
            nreg[qb] = st.cright[c]
        # flood over the new triangles, never across a-b
        for _ in range(nn):
            changed = False
            for q in range(nn):
                if nreg[q] != S.UNKNOWN:
                    continue
                for e in range(3):
                    x, y = nt[q, e], nt[q, (e + 1) % 3]
                    if (x == a and y == b) or (x == b and y == a):
                        continue
                    o = _has_edge(nt[:nn], y, x)
                    if o >= 0 and nreg[o] != S.UNKNOWN:
                        nreg[q] = nreg[o]
                        changed = True
                        break
            if not changed:
                break
        # the merged subcurve: short enough, closed diametral disk empty (both apices)
        ax, ay, bx, by = xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1]
        if (ax - bx) ** 2 + (ay - by) ** 2 > st.cmaxlen2[c]:
            return False
        for q in (qa, qb):
            if q < 0:
                continue
            for e in range(3):
                w = nt[q, e]
                if w >= 0 and w != a and w != b and \
                        indiametral(ax, ay, bx, by, xy[w, 0], xy[w, 1]) <= 0.0:
                    return False
    else:
        for q in range(nn):
            nreg[q] = reg0
    for q in range(nn):
        x, y, z = nt[q, 0], nt[q, 1], nt[q, 2]
        if x < 0 or y < 0 or z < 0:
            nreg[q] = S.OUTSIDE
            continue
        if nreg[q] == S.UNKNOWN:
            return False
        if nreg[q] < 0:
            continue
        amax[q] = _fits(xy, st.bd2, st.regmax, st.hgrid, st.hpar, balls, x, y, z, nreg[q], amin,
                        sin2k)
        if amax[q] < 0.0:
            return False
    # neighbours: a link edge L[i] -> L[i+1] faces the old outer triangle, others pair up
    for i in range(k):
        t = T[i]
        O[i] = nbr[t, vindex(tri, t, v)]
    for q in range(nn):
        for e in range(3):
            x, y = nt[q, (e + 1) % 3], nt[q, (e + 2) % 3]
            found = False
            for i in range(k):
                if L[i] == x and L[(i + 1) % k] == y:
                    nnb[q, e] = -2 - i  # the link edge i: faces O[i]
                    found = True
                    break
            if not found:
                o = _has_edge(nt[:nn], y, x)
                if o < 0:
                    return False
                nnb[q, e] = o
    _commit(st, T, k, nt, nn, nnb, O, nreg, amax, sin2k)
    st.vtri[v] = -1
    for i in range(k):
        if L[i] >= 0:
            todo[L[i]] = True
    if on_curve:  # s1 becomes a -> b, s2 dies
        inc_remove(st.vinc, st.inext, v, s1, 1)
        inc_remove(st.vinc, st.inext, v, s2, 0)
        inc_remove(st.vinc, st.inext, b, s2, 1)
        st.sb[s1] = b
        st.stb[s1] = st.stb[s2]
        inc_add(st.vinc, st.inext, b, s1, 1)
        st.sc[s2] = -1
        st.sa[s2] = -1
        st.sb[s2] = -1
    return True


# -- edge collapse: two free Steiner points become one at their midpoint ---------------------

@njit(cache=True)
def _interior_star(st, v, T, L):
    """The star of a free point v (on no curve, off the hull, all in one region r >= 0):
    (k, r), or (-1, -1)."""
    if st.vinc[v] >= 0:
        return -1, -1
    k = _star(st.tri, st.nbr, st.vtri, v, T, L)
    if k < 3:
        return -1, -1
    r = st.treg[T[0]]
    if r < 0:
        return -1, -1
    for i in range(k):
        if L[i] < 0 or st.treg[T[i]] != r:
            return -1, -1
    return k, r


@njit(cache=True)
def _try_collapse(st, u, v, sin2k, balls, Tu, Lu, Tv, Lv, P, O, nt, nreg, nnb, amax, sl, todo):
    """Replace the free Steiner points u and v (a mesh edge) by one point at their midpoint,
    kept in v's slot, if the mesh keeps its guarantees; True if done.

    The union of the two stars is a polygon P (its edges P[i] -> P[i+1] face the outer
    triangles O[i]). It is refilled by the fan from the midpoint w (which must see all of P),
    flipped until every inner edge is locally Delaunay, and checked: every new triangle meets
    kappa (or has its circumcentre in a ball) and its area bound, every polygon edge is
    locally Delaunay against its outer apex (so the whole mesh is Delaunay, by the Delaunay
    lemma), and w lies in no ball and no diametral disk of a subcurve on P.
    """
    tri, nbr, xy = st.tri, st.nbr, st.xy
    ku, ru = _interior_star(st, u, Tu, Lu)
    if ku < 0:
        return False
    kv, rv = _interior_star(st, v, Tv, Lv)
    if kv < 0 or rv != ru or ku + kv - 4 > MAXK or ku + kv - 4 < 3:
        return False
    iv = -1
    for i in range(ku):
        if Lu[i] == v:
            iv = i
    iu = -1
    for i in range(kv):
        if Lv[i] == u:
            iu = i
    if iv < 0 or iu < 0:
        return False
    # P: around u from the vertex after v to the one before it, then around v from the vertex
    # two after u to the one two before it; O[i] faces P[i] -> P[i+1]
    m = 0
    amin = np.inf
    for j in range(ku - 1):
        i = (iv + 1 + j) % ku
        P[m] = Lu[i]
        if j < ku - 2:  # the edge Lu[i] -> Lu[i+1] of triangle Tu[i]
            t = Tu[i]
            O[m] = nbr[t, vindex(tri, t, u)]
        m += 1
    for j in range(kv - 3):
        i = (iu + 2 + j) % kv
        P[m] = Lv[i]
        m += 1
    # the v-side edges: Lv[iu+1] -> Lv[iu+2] ... Lv[iu-2] -> Lv[iu-1]
    for j in range(kv - 2):
        i = (iu + 1 + j) % kv
        t = Tv[i]
        O[ku - 2 + j] = nbr[t, vindex(tri, t, v)]
    area2 = 0.0  # twice the union's area (the two shared triangles once)
    for i in range(ku):
        t = Tu[i]
        amin = min(amin, st.tmax[t])
        area2 += _twice_area(xy, tri, t)
    for i in range(kv):
        t = Tv[i]
        amin = min(amin, st.tmax[t])
        if vindex(tri, t, u) < 0:
            area2 += _twice_area(xy, tri, t)
    # m triangles replace m + 2: one has at least the mean area
    if 0.5 * area2 > m * min(amin, st.regmax[ru]) * (1.0 + 1e-9):
        return False
    for i in range(m):  # a simple polygon: no vertex twice
        for j in range(i + 1, m):
            if P[i] == P[j]:
                return False
    wx = 0.5 * (xy[u, 0] + xy[v, 0])
    wy = 0.5 * (xy[u, 1] + xy[v, 1])
    # w out of the balls and of the diametral disks of the subcurves on P
    for q in balls:
        if (wx - xy[q, 0]) ** 2 + (wy - xy[q, 1]) ** 2 < st.bd2[q]:
            return False
    for i in range(m):
        x, y = P[i], P[(i + 1) % m]
        if st.vinc[x] < 0 or st.vinc[y] < 0 or find_sub(st.vinc, st.inext, st.sa, st.sb, x, y) < 0:
            continue
        if indiametral(xy[x, 0], xy[x, 1], xy[y, 0], xy[y, 1], wx, wy) <= 0.0:
            return False
    # the fan from w (kept in slot v: xy[v]) to P, flipped to Delaunay inside P
    ox, oy = xy[v, 0], xy[v, 1]
    xy[v, 0] = wx
    xy[v, 1] = wy
    ok = _fan_flip(xy, P, m, v, nt, nnb)
    if ok:
        ok = _check_local(st, nt, nnb, m, O, ru, amin, sin2k, balls, amax)
    if not ok:
        xy[v, 0] = ox
        xy[v, 1] = oy
        return False
    nn = m
    # commit: the new triangles go in the union's slots (the two shared ones count once)
    ns = 0
    for i in range(ku):
        sl[ns] = Tu[i]
        ns += 1
    for i in range(kv):
        t = Tv[i]
        dup = False
        for j in range(ku):
            if Tu[j] == t:
                dup = True
        if not dup:
            sl[ns] = t
            ns += 1
    for q in range(nn):
        nreg[q] = ru
    _commit(st, sl, ns, nt, nn, nnb, O, nreg, amax, sin2k)
    st.vtri[u] = -1
    for q in range(nn):
        for e in range(3):
            todo[nt[q, e]] = True
    return True


@njit(cache=True)
def _fan_flip(xy, P, m, w, nt, ln):
    """``nt[:m]``: the fan from w to the CCW polygon P[:m] (False unless every fan triangle is
    counter-clockwise: w sees all of P), then Lawson flips across its inner edges until each
    is locally Delaunay (exact incircle). ``ln[q, e]``: the triangle across the edge of
    ``nt[q]`` opposite vertex e, or ``-2 - i`` for the polygon edge P[i] -> P[i+1]."""
    for q in range(m):
        a, b = P[q], P[(q + 1) % m]
        if orient2d(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[w, 0], xy[w, 1]) <= 0.0:
            return False
        nt[q, 0], nt[q, 1], nt[q, 2] = a, b, w
        ln[q, 0] = (q + 1) % m  # across b - w
        ln[q, 1] = (q - 1) % m  # across w - a
        ln[q, 2] = -2 - q  # the polygon edge a -> b
    for _ in range(4 * m * m):
        flipped = False
        for t in range(m):
            for e in range(3):
                o = ln[t, e]
                if o < 0:
                    continue
                a = nt[t, e]
                x = nt[t, (e + 1) % 3]
                y = nt[t, (e + 2) % 3]
                f = 0
                while nt[o, f] == x or nt[o, f] == y:
                    f += 1
                d = nt[o, f]
                if incircle(xy[a, 0], xy[a, 1], xy[x, 0], xy[x, 1], xy[y, 0], xy[y, 1],
                            xy[d, 0], xy[d, 1]) <= 0.0:
                    continue
                # t = (a, x, y), o = (d, y, x)  ->  t = (a, x, d), o = (a, d, y): the diagonal swap
                # of engine/_topology.flip, on the fan's local arrays (see flip's docstring)
                n_ya = ln[t, (e + 1) % 3]  # across y - a
                n_ax = ln[t, (e + 2) % 3]  # across a - x
                n_xd = ln[o, (f + 1) % 3]  # across x - d (o is (d, y, x) from f)
                n_dy = ln[o, (f + 2) % 3]  # across d - y
                nt[t, 0], nt[t, 1], nt[t, 2] = a, x, d
                ln[t, 0], ln[t, 1], ln[t, 2] = n_xd, o, n_ax
                nt[o, 0], nt[o, 1], nt[o, 2] = a, d, y
                ln[o, 0], ln[o, 1], ln[o, 2] = n_dy, n_ya, t
                if n_xd >= 0:
                    for g in range(3):
                        if ln[n_xd, g] == o:
                            ln[n_xd, g] = t
                if n_ya >= 0:
                    for g in range(3):
                        if ln[n_ya, g] == t:
                            ln[n_ya, g] = o
                flipped = True
                break
        if not flipped:
            return True
    return False


@njit(cache=True)
def _check_local(st, nt, ln, nn, O, r, amin, sin2k, balls, amax):
    """The new triangles ``nt[:nn]`` of region r: kappa (or circumcentre in a ball) and the
    area bounds, then counter-clockwise, with every polygon edge locally Delaunay against the
    apex of its outer triangle (the inner edges are, after the flips: so the mesh is
    Delaunay)."""
    xy = st.xy
    for q in range(nn):
        amax[q] = _fits(xy, st.bd2, st.regmax, st.hgrid, st.hpar, balls, nt[q, 0], nt[q, 1],
                        nt[q, 2], r, amin, sin2k)
        if amax[q] < 0.0:
            return False
    for q in range(nn):
        a, b, c = nt[q, 0], nt[q, 1], nt[q, 2]
        ax, ay, bx, by, cx, cy = xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1]
        if orient2d(ax, ay, bx, by, cx, cy) <= 0.0:
            return False
        for e in range(3):
            if ln[q, e] >= 0:
                continue
            o = O[-2 - ln[q, e]]
            x, y = nt[q, (e + 1) % 3], nt[q, (e + 2) % 3]
            for f in range(3):
                z = st.tri[o, f]
                if z >= 0 and z != x and z != y and incircle(
                        ax, ay, bx, by, cx, cy, xy[z, 0], xy[z, 1]) > 0.0:
                    return False
    return True


@njit(cache=True)
def _collapse_at(st, v, sin2k, balls, n_in, T1, L1, T2, L2, P, O, nt, nreg, nnb, amax,
                 sl, nbrs, d2, todo):
    """Collapse the free Steiner point v with one of its NTRY nearest free Steiner neighbours;
    the neighbour that went, or -1."""
    k, r = _interior_star(st, v, T1, L1)
    if k < 0:
        return -1
    # the neighbours by distance, nearest first (the likeliest pair to merge)
    nk = 0
    for i in range(k):
        u = L1[i]
        if u < n_in or st.vtri[u] < 0:
            continue
        d2[nk] = (st.xy[u, 0] - st.xy[v, 0]) ** 2 + (st.xy[u, 1] - st.xy[v, 1]) ** 2
        nbrs[nk] = u
        nk += 1
    for i in range(1, nk):  # insertion sort (k is small)
        j = i
        while j > 0 and d2[j - 1] > d2[j]:
            d2[j - 1], d2[j] = d2[j], d2[j - 1]
            nbrs[j - 1], nbrs[j] = nbrs[j], nbrs[j - 1]
            j -= 1
    for i in range(min(nk, NTRY)):
        u = nbrs[i]
        if _try_collapse(st, u, v, sin2k, balls, T1, L1, T2, L2, P, O, nt, nreg, nnb, amax, sl,
                         todo):
            return u
    return -1


@njit(cache=True)
def _sweeps(st, sin2k, balls, passes, merge):
    """Up to ``passes`` sweeps over the Steiner points, newest first; after the first, only
    over the points whose star changed (the neighbours of the points that went). Each point
    is removed (``merge`` False) or collapsed with a neighbour (True); a point that went has
    ``vtri = -1``. Returns how many went."""
    T1 = np.empty(MAXK, np.int64)
    L1 = np.empty(MAXK, np.int64)
    T2 = np.empty(MAXK, np.int64)
    L2 = np.empty(MAXK, np.int64)
    P = np.empty(2 * MAXK, np.int64)
    O = np.empty(2 * MAXK, np.int64)
    nt = np.empty((2 * MAXK, 3), np.int64)
    nreg = np.empty(MAXK, np.int64)
    nnb = np.empty((MAXK, 3), np.int64)
    amax = np.empty(MAXK, np.float64)
    sl = np.empty(2 * MAXK, np.int64)
    nbrs = np.empty(MAXK, np.int64)
    d2 = np.empty(MAXK, np.float64)
    n_in = st.cnt[S.N_IN]
    nv = st.cnt[S.NV]
    todo = np.ones(nv, np.bool_)  # cleared when tried, set again when a neighbour goes
    total = 0
    for _ in range(passes):
        got = 0
        for v in range(nv - 1, n_in - 1, -1):
            if st.vtri[v] < 0 or not todo[v]:
                continue
            todo[v] = False
            if merge:
                u = _collapse_at(st, v, sin2k, balls, n_in, T1, L1, T2, L2, P, O, nt,
                                 nreg, nnb, amax, sl, nbrs, d2, todo)
                if u >= 0:
                    st.cnt[S.N_COLLAPSE] += 1
                    got += 1
            elif _try_remove(st, v, sin2k, balls, T1, L1, P, O, nt, nreg, nnb, amax, todo):
                got += 1
        total += got
        if got == 0:
            break
    return total


def coarsen(st, sin2k, balls, passes):
    """Point removals: up to ``passes`` sweeps (see :func:`_sweeps`). ``balls``: the lopped
    input points (a new triangle below kappa is allowed if its circumcentre is in one of their
    balls, the paper's step-13 condition for leaving a triangle alone). Returns how many went."""
    return _sweeps(st, sin2k, balls, passes, False)


def collapse(st, sin2k, balls, passes):
    """Edge collapses: up to ``passes`` sweeps over the free Steiner points, v and a neighbour
    u becoming one point at their midpoint (in v's slot; u gets ``vtri = -1``). Returns
    how many collapses were made."""
    return _sweeps(st, sin2k, balls, passes, True)
