"""Points on curves: rule 12 (SPLITCURVE) and the insertion every curve point goes through.

A point on a subcurve is inserted with the bookkeeping of Algorithm 1 (:func:`commit`): its
new triangles are marked for relabelling (a point on a curve can move triangles to the curve's
other side), a lopped input point's ball it enters is queued for rule 11, and the subcurves on
its cavity whose closed diametral disk now holds it are queued for rule 12 (encroachment is
tracked, never searched for: see :mod:`._kernel`). :func:`encroacher` tells whether a subcurve
is encroached; :func:`split_curve` is rule 12's split point.
"""

import math

from .._jit import njit

from ..engine._insert import cavity, fill_cavity, locate
from ..engine._predicates import indiametral
from . import _state as S
from ._curves import distance_param, point, split_param
from ._queues import push_ball, push_dirty, push_sub
from ._topo import apex_across, find_edge, find_sub, inc_add, inc_remove, is_ghost


@njit(cache=True, inline="always")
def _d2(st, u, x, y):
    dx = st.xy[u, 0] - x
    dy = st.xy[u, 1] - y
    return dx * dx + dy * dy


@njit(cache=True, no_cpython_wrapper=True)
def encroacher(st, s):
    """Whether subcurve s is encroached: -1 no; a vertex id in its closed diametral disk; or -2
    when it is not an edge of the triangulation or is longer than its curve allows."""
    a = st.sa[s]
    b = st.sb[s]
    ax, ay = st.xy[a, 0], st.xy[a, 1]
    bx, by = st.xy[b, 0], st.xy[b, 1]
    if (ax - bx) ** 2 + (ay - by) ** 2 > st.cmaxlen2[st.sc[s]]:
        return -2
    t, i = find_edge(st.tri, st.nbr, st.vtri, a, b)
    if t < 0:
        return -2
    c = st.tri[t, i]
    if c >= 0 and indiametral(ax, ay, bx, by, st.xy[c, 0], st.xy[c, 1]) <= 0.0:
        return c
    d = apex_across(st.tri, st.nbr, t, i)
    if d >= 0 and indiametral(ax, ay, bx, by, st.xy[d, 0], st.xy[d, 1]) <= 0.0:
        return d
    return -1


@njit(cache=True, inline="always")
def open_cavity(st, x, y, hint):
    """Locate (x, y) from ``hint`` and compute its Bowyer-Watson cavity; -1 if it is a vertex."""
    t0 = locate(st.xy, st.tri, st.nbr, x, y, hint)
    for k in range(3):
        v = st.tri[t0, k]
        if v >= 0 and st.xy[v, 0] == x and st.xy[v, 1] == y:
            return -1
    st.cnt[S.STAMP] += 1
    k = cavity(st.xy, st.tri, st.nbr, x, y, t0, st.mark, st.cnt[S.STAMP], st.cav)
    return k if k > 0 else -1


@njit(cache=True, inline="always")
def cavity_subcurves(st, k, sbuf):
    """The subcurves that are edges of the open cavity's triangles, each listed once.

    An edge between two cavity triangles is seen twice: it is kept from its a < b side only;
    an edge on the cavity's boundary is seen once and always kept.
    """
    stamp = st.cnt[S.STAMP]
    n = 0
    for q in range(k):
        t = st.cav[q]
        for i in range(3):
            a = st.tri[t, (i + 1) % 3]
            b = st.tri[t, (i + 2) % 3]
            if a < 0 or b < 0 or st.vinc[a] < 0 or st.vinc[b] < 0:
                continue
            if a > b and st.mark[st.nbr[t, i]] == stamp:
                continue
            s = find_sub(st.vinc, st.inext, st.sa, st.sb, a, b)
            if s >= 0 and n < len(sbuf):
                sbuf[n] = s
                n += 1
    return n


@njit(cache=True, inline="always")
def commit(st, x, y, k, sbuf, nsub, skip_sub):
    """Insert the point (x, y) of a curve into the open cavity; queue and check what it touched.

    Its new triangles are marked for relabelling: a point on a curve can move triangles to the
    curve's other side. (Steiner points of triangles go in through ``_triangles.tri_phase``,
    which keeps the bad triangle's region.)
    """
    v = st.cnt[S.NV]
    st.xy[v, 0] = x
    st.xy[v, 1] = y
    st.cnt[S.NV] = v + 1
    nt, knew = fill_cavity(st.xy, st.tri, st.nbr, st.vtri, v, st.cav, k, st.cnt[S.NT],
                           st.mark, st.cnt[S.STAMP], st.newt)
    if knew < 0:  # not a disc: cannot happen with exact predicates; refuse rather than corrupt
        st.cnt[S.NV] = v
        return -1
    st.cnt[S.NT] = nt
    st.cnt[S.LAST_V] = v
    n_in = st.cnt[S.N_IN]
    for q in range(knew):
        t = st.newt[q]
        if is_ghost(st.tri, t):
            st.treg[t] = S.OUTSIDE
            continue
        push_dirty(st, t)
        # rule 11: a new Delaunay neighbour of a lopped input point inside its ball
        for j in range(3):
            p = st.tri[t, j]
            if 0 <= p < n_in and p != v and st.bd2[p] > 0.0:
                if _d2(st, p, x, y) < st.bd2[p]:
                    push_ball(st, p)
    # rule 12: subcurves on the cavity whose diametral disk now holds v
    for q in range(nsub):
        s = sbuf[q]
        if s == skip_sub:
            continue
        a = st.sa[s]
        b = st.sb[s]
        if indiametral(st.xy[a, 0], st.xy[a, 1], st.xy[b, 0], st.xy[b, 1], x, y) <= 0.0:
            push_sub(st, s)
    return v


@njit(cache=True, no_cpython_wrapper=True)
def split_subcurve(st, s, m, tm):
    """Replace subcurve s = (a, b) by (a, m), kept in slot s, and (m, b) in a new slot."""
    s2 = st.cnt[S.NS]
    st.cnt[S.NS] = s2 + 1
    b = st.sb[s]
    st.sa[s2] = m
    st.sb[s2] = b
    st.sc[s2] = st.sc[s]
    st.sta[s2] = tm
    st.stb[s2] = st.stb[s]
    inc_remove(st.vinc, st.inext, b, s, 1)
    inc_add(st.vinc, st.inext, b, s2, 1)
    st.sb[s] = m
    st.stb[s] = tm
    inc_add(st.vinc, st.inext, m, s, 1)
    inc_add(st.vinc, st.inext, m, s2, 0)
    return s2


@njit(cache=True, no_cpython_wrapper=True)
def insert_on_subcurve(st, s, t, sbuf):
    """Add the point at parameter t of subcurve s to P' and split s there. False if impossible."""
    c = st.sc[s]
    if not (st.sta[s] < t < st.stb[s]):
        return False
    x, y = point(st.ckind, st.cdata, st.coff, c, t)
    a = st.sa[s]
    b = st.sb[s]
    if (x == st.xy[a, 0] and y == st.xy[a, 1]) or (x == st.xy[b, 0] and y == st.xy[b, 1]):
        return False
    k = open_cavity(st, x, y, st.vtri[a])
    if k < 0:
        return False
    nsub = cavity_subcurves(st, k, sbuf)
    m = commit(st, x, y, k, sbuf, nsub, s)
    if m < 0:
        return False
    s2 = split_subcurve(st, s, m, t)
    if encroacher(st, s) != -1:
        push_sub(st, s)
    if encroacher(st, s2) != -1:
        push_sub(st, s2)
    return True


@njit(cache=True, no_cpython_wrapper=True)
def split_curve(st, s, z, sbuf):
    """SPLITCURVE(s, z): split at the perpendicular-bisector point (or the angle-bisector one;
    above 30 deg, at a concentric shell when one end is an input point).

    Refused (False, cnt[SHRUNK] = s) for a subcurve shorter than 2^-40 of the model's size: no
    input feature asks for that, but a corner whose triangle cannot meet kappa whatever its
    edges' ratio (a 100 deg corner above 32 deg) halves them in turn down to 1e-16."""
    a = st.sa[s]
    b = st.sb[s]
    ab2 = _d2(st, a, st.xy[b, 0], st.xy[b, 1])
    if ab2 < st.par[S.TINY2]:
        st.cnt[S.SHRUNK] = s
        st.cnt[S.LAST_V] = a
        return False
    mode = 0
    zx = 0.0
    zy = 0.0
    if st.par[S.SPLIT_MODE] == 1.0 and z >= 0:
        mode = 1
        zx, zy = st.xy[z, 0], st.xy[z, 1]
    n_in = st.cnt[S.N_IN]
    if mode == 0 and st.par[S.SIN_KAPPA] ** 2 > 0.25 and (a < n_in) != (b < n_in):
        # above 30 deg, Triangle's concentric shells: a subcurve with one input end is split
        # at a power-of-two distance from it, between a third and two thirds of its chord, so
        # that the edges at a corner reach equal lengths (at a 100 deg corner above 32 deg the
        # midpoints left them at 1 : 1.41, and the corner triangle bad, for ever)
        dist = 2.0 ** math.floor(math.log2(2.0 * math.sqrt(ab2) / 3.0))
        t = distance_param(st.ckind, st.cdata, st.coff, st.sc[s], st.sta[s], st.stb[s], dist,
                           a < n_in)
    else:
        t = split_param(st.ckind, st.cdata, st.coff, st.sc[s], st.sta[s], st.stb[s], mode, zx, zy)
    if insert_on_subcurve(st, s, t, sbuf):
        st.cnt[S.N_CURVE_SPLIT] += 1
        return True
    return False
