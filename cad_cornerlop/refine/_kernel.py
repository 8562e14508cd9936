"""Algorithm 1 (CORNERLOP) of Pav & Walkington, compiled.

The loop executes the highest-priority rule that applies (step 10 of Algorithm 1):

1. rule 11, SPLITBALL(p, beta): a point lies in the open ball B(p) of a lopped input point p;
2. rule 12, SPLITCURVE(c, z): a vertex z encroaches subcurve c (lies in the closed diametral
   disk of its chord; a subcurve that is not a mesh edge is encroached too);
3. (bookkeeping) triangles whose region is unknown after a boundary insertion are labelled;
   with rules 11-12 exhausted every subcurve is a Gabriel edge of the Delaunay triangulation, so
   the labels follow from the curves' sides;
4. rule 13, SPLITTRI: a triangle inside the domain with an angle below kappa (or too large)
   gets its circumcentre / off-centre, unless that point lies in a ball B(q) (then the triangle
   is left alone: Lemma 6(2) explains it), or it encroaches a subcurve (step 25: that subcurve
   is split instead).

Encroachment is tracked, never searched for: a vertex z inside the diametral disk of a
subcurve that is an edge of the Delaunay triangulation forces one of the edge's two apices into
that disk, and a new point's Bowyer-Watson cavity contains every edge whose diametral disk it
enters; so each insertion checks only the subcurves on its cavity. Likewise the nearest
neighbour of a ball centre is one of its Delaunay neighbours, so balls are checked on stars.

Rule 13, where most points come from, runs in its own flat loop (``_triangles.tri_phase``).
The kernel is resumable: it returns GROW when the arrays are nearly full, CAP at the point cap
and PAUSE at the progress budget; the driver grows the arrays (``_state.grow``), reports, and
calls :func:`run` again.

The kernels only compiled code calls are ``no_cpython_wrapper=True``: the Python wrapper that
unboxes the state's arrays is most of a small kernel's compile time (measured 0.79 s against
0.32 s per helper taking a 43-array tuple). Python must never call one (it would crash);
``tests/test_coldstart.py`` checks that no Python code refers to them.
"""

import math

import numpy as np
from numba import njit

from ..engine._insert import cavity, fill_cavity, locate
from ..engine._predicates import indiametral
from . import _state as S
from ._construct import BALL_PER_LFS0, bad_bucket
from ._curves import distance_param, point, split_param
from ._triangles import ENCROACH, grid_area, queue_push, tri_phase
from ._topo import apex_across, find_edge, find_sub, inc_add, inc_remove, is_ghost, vindex

DONE = 0
GROW = 1
CAP = 2
STUCK = 3  # a split point could not be placed in floating point (a subcurve or triangle too small)
PAUSE = 4  # the progress budget was reached: report and call again
ARC_STEP = 5  # a step of Section 6's ball arcs is due: run _arcs.step, then call again. The arcs are
#           a kernel of their own, so a mesh without them never compiles them (they are big).

# what the kernel was doing (State.cnt[LAST_KIND])
DOING_BALL = 1
DOING_CURVE = 2
DOING_TRI = 3


# ---------------------------------------------------------------------------------------
# small queries
# ---------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _d2(st, u, x, y):
    dx = st.xy[u, 0] - x
    dy = st.xy[u, 1] - y
    return dx * dx + dy * dy


@njit(cache=True, no_cpython_wrapper=True)
def nearest2(st, p):
    """Squared distance from vertex p to its nearest neighbour (one of its Delaunay neighbours)."""
    best = np.inf
    t0 = st.vtri[p]
    t = t0
    for _ in range(1 << 30):
        j = vindex(st.tri, t, p)
        w = st.tri[t, (j + 1) % 3]
        if w >= 0:
            d = _d2(st, w, st.xy[p, 0], st.xy[p, 1])
            if d < best:
                best = d
        t = st.nbr[t, (j + 2) % 3]
        if t == t0:
            break
    return best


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
def size_area(st, t):
    """Largest area the size function allows triangle t (at its centroid)."""
    a, b, c = st.tri[t, 0], st.tri[t, 1], st.tri[t, 2]
    return grid_area(st.hgrid, st.hpar, (st.xy[a, 0] + st.xy[b, 0] + st.xy[c, 0]) / 3.0,
                     (st.xy[a, 1] + st.xy[b, 1] + st.xy[c, 1]) / 3.0)


@njit(cache=True, inline="always")
def tri_bucket(st, t):
    """-1 if triangle t needs no split (good, outside the domain, or a ghost), else its bucket."""
    if st.treg[t] < 0 or is_ghost(st.tri, t):
        return -1
    a, b, c = st.tri[t, 0], st.tri[t, 1], st.tri[t, 2]
    return bad_bucket(st.xy[a, 0], st.xy[a, 1], st.xy[b, 0], st.xy[b, 1], st.xy[c, 0], st.xy[c, 1],
                      st.par[S.SIN_KAPPA] ** 2, st.tmax[t], int(st.par[S.EXP0]), S.N_BUCKET)


# ---------------------------------------------------------------------------------------
# queues
# ---------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def push_tri(st, t, b):
    """Queue slot t in bucket b (each slot at most once, in the bucket of its current triangle)."""
    queue_push(st.qe, st.qn, st.qeb, st.qhead, st.tq, st.cnt, t, b)


@njit(cache=True, inline="always")
def push_sub(st, s):
    if st.sq[s] == 0:
        st.qs[st.cnt[S.QS_LEN]] = s
        st.cnt[S.QS_LEN] += 1
        st.sq[s] = 1


@njit(cache=True, inline="always")
def push_ball(st, p):
    if st.bq[p] == 0:
        st.qb[st.cnt[S.QB_LEN]] = p
        st.cnt[S.QB_LEN] += 1
        st.bq[p] = 1


@njit(cache=True, inline="always")
def push_dirty(st, t):
    if st.treg[t] != S.UNKNOWN:
        st.treg[t] = S.UNKNOWN
        st.dirty[st.cnt[S.NDIRTY]] = t
        st.cnt[S.NDIRTY] += 1


# ---------------------------------------------------------------------------------------
# insertion with the bookkeeping of Algorithm 1
# ---------------------------------------------------------------------------------------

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


# ---------------------------------------------------------------------------------------
# the three rules
# ---------------------------------------------------------------------------------------

@njit(cache=True, no_cpython_wrapper=True)
def split_ball(st, p, factor, near2, sbuf, work):
    """SPLITBALL(p, factor): shrink d(p) and split every subcurve at p where it leaves the ball.

    The new radius is ``factor * min(d(p), |p - q|)`` with q the nearest point (the encroacher):
    one shrink instead of a run of beta-steps that each add a ring of points. Lemma 4 still
    holds: q lies on a curve disjoint from p (Lemma 3), so lfs(p) <= |p - q| = d(p) / beta; and
    Theorem 1(b) only uses d_-(x) >= d(x) / beta, which the jump keeps.

    A subcurve whose far end lies inside the smaller ball is left alone (a guard: with the radius
    below the nearest point's distance it does not happen); the radius actually kept is the
    smallest distance to the new points, so none of them lies inside B(p) in floating point.
    """
    d2 = min(st.bd2[p], near2) * factor * factor
    px, py = st.xy[p, 0], st.xy[p, 1]
    n = 0
    r = st.vinc[p]
    while r >= 0:
        s = r >> 1
        e = r & 1
        far = st.sb[s] if e == 0 else st.sa[s]
        if _d2(st, far, px, py) > d2 and n < len(work):
            work[n] = s
            n += 1
        r = st.inext[r]
    st.bd2[p] = d2
    d = math.sqrt(d2)
    ok = True
    for q in range(n):
        s = work[q]
        c = st.sc[s]
        from_start = st.sa[s] == p
        t = distance_param(st.ckind, st.cdata, st.coff, c, st.sta[s], st.stb[s], d, from_start)
        x, y = point(st.ckind, st.cdata, st.coff, c, t)
        dd = (x - px) ** 2 + (y - py) ** 2
        if dd < st.bd2[p]:
            st.bd2[p] = dd
        if insert_on_subcurve(st, s, t, sbuf):
            st.cnt[S.N_BALL_SPLIT] += 1
        else:
            ok = False
    return ok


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


# ---------------------------------------------------------------------------------------
# regions
# ---------------------------------------------------------------------------------------

@njit(cache=True, no_cpython_wrapper=True)
def relabel_dirty(st):
    """Label every UNKNOWN triangle by flooding across non-subcurve edges.

    A component's label comes from a subcurve edge on its border (the curve's left or right
    region, by the side the triangle is on), else from a labelled neighbour, else OUTSIDE.
    """
    for qd in range(st.cnt[S.NDIRTY]):
        t = st.dirty[qd]
        if st.treg[t] != S.UNKNOWN:
            continue
        st.cnt[S.STAMP] += 1
        stamp = st.cnt[S.STAMP]
        st.mark[t] = stamp
        st.cav[0] = t
        top = 1
        ncomp = 0
        from_curve = S.UNKNOWN
        from_nbr = S.UNKNOWN
        while top > 0:
            top -= 1
            u = st.cav[top]
            st.newt[ncomp] = u
            ncomp += 1
            for i in range(3):
                a = st.tri[u, (i + 1) % 3]
                b = st.tri[u, (i + 2) % 3]
                s = -1
                if a >= 0 and b >= 0 and st.vinc[a] >= 0 and st.vinc[b] >= 0:
                    s = find_sub(st.vinc, st.inext, st.sa, st.sb, a, b)
                if s >= 0:
                    if from_curve == S.UNKNOWN:
                        cc = st.sc[s]
                        # u is on the left of its edge a -> b
                        from_curve = st.cleft[cc] if st.sa[s] == a else st.cright[cc]
                    continue
                w = st.nbr[u, i]
                if st.treg[w] == S.UNKNOWN:
                    if st.mark[w] != stamp:
                        st.mark[w] = stamp
                        st.cav[top] = w
                        top += 1
                elif from_nbr == S.UNKNOWN:
                    from_nbr = st.treg[w]
        label = from_curve if from_curve != S.UNKNOWN else from_nbr
        if label == S.UNKNOWN:
            label = S.OUTSIDE
        for q in range(ncomp):
            _set_region(st, st.newt[q], label)
        if from_curve != S.UNKNOWN:
            _propagate(st, ncomp, label)
    st.cnt[S.NDIRTY] = 0


@njit(cache=True, inline="always")
def _set_region(st, u, label):
    st.treg[u] = label
    bk = -1
    if label >= 0:
        st.tmax[u] = min(st.regmax[label], size_area(st, u))
        bk = tri_bucket(st, u)
    if bk >= 0:
        push_tri(st, u, bk)


@njit(cache=True, no_cpython_wrapper=True)
def _propagate(st, n, label):
    """Carry a component's label (read off a subcurve's side, hence right) across non-subcurve
    edges into neighbours that disagree.

    Splitting a curved subcurve (a, b) at m moves the sliver between the chord ab and the new
    chords am, mb to the curve's other side; triangles there that the insertion did not touch
    keep a stale label. They border the new (relabelled) triangles across non-subcurve edges,
    and regions must agree across such edges, so the wave reaches exactly them.
    """
    top = n  # st.newt[:n] holds the component: use it as the stack
    while top > 0:
        top -= 1
        u = st.newt[top]
        for i in range(3):
            w = st.nbr[u, i]
            if st.treg[w] == label or st.treg[w] == S.UNKNOWN or is_ghost(st.tri, w):
                continue
            a = st.tri[u, (i + 1) % 3]
            b = st.tri[u, (i + 2) % 3]
            if st.vinc[a] >= 0 and st.vinc[b] >= 0 and find_sub(st.vinc, st.inext, st.sa, st.sb, a, b) >= 0:
                continue
            _set_region(st, w, label)
            st.newt[top] = w
            top += 1


@njit(cache=True, no_cpython_wrapper=True)
def mark_all_dirty(st):
    for t in range(st.cnt[S.NT]):
        if is_ghost(st.tri, t):
            st.treg[t] = S.OUTSIDE
        else:
            push_dirty(st, t)


@njit(cache=True, inline="always")
def _queue_subcurves(st):
    """Queue every live subcurve for the encroachment test."""
    for s in range(st.cnt[S.NS]):
        if st.sc[s] >= 0:
            push_sub(st, s)


@njit(cache=True)
def requeue_all(st):
    """Queue every live subcurve for the encroachment test and every bad triangle (after
    smoothing moved points); returns how many triangles are queued."""
    _queue_subcurves(st)
    return requeue_bad(st)


@njit(cache=True)
def requeue_skipped(st):
    """Queue again the bad triangles rule 13 left alone since the last call (listed in
    ``skipped``); returns how many are queued."""
    for i in range(st.cnt[S.N_SKIPPED]):
        t = st.skipped[i]
        if t < st.cnt[S.NT]:
            bk = tri_bucket(st, t)
            if bk >= 0:
                push_tri(st, t, bk)
    st.cnt[S.N_SKIPPED] = 0
    return st.cnt[S.QT_LEN]


@njit(cache=True)
def requeue_some(st, ts):
    """Queue every live subcurve and the bad triangles among slots ``ts`` (the ones smoothing
    rewrote); returns how many triangles are queued."""
    _queue_subcurves(st)
    for t in ts:
        bk = tri_bucket(st, t)
        if bk >= 0:
            push_tri(st, t, bk)
    return st.cnt[S.QT_LEN]


@njit(cache=True)
def requeue_bad(st):
    """Queue every bad triangle in the domain; returns how many are queued."""
    st.cnt[S.N_SKIPPED] = 0
    st.cnt[S.SKIP_LOST] = 0
    for t in range(st.cnt[S.NT]):
        bk = tri_bucket(st, t)
        if bk >= 0:
            push_tri(st, t, bk)
    return st.cnt[S.QT_LEN]


# ---------------------------------------------------------------------------------------
# set-up and the loop
# ---------------------------------------------------------------------------------------

@njit(cache=True, no_cpython_wrapper=True)
def lop_corners(st, acute, cap2, sbuf, work):
    """Steps 3-9: d(p) = (sqrt 2 - 1) lfs_0(p) and SPLITBALL(p, 1) at every acute corner.

    ``cap2[p]`` caps d(p)^2 where a size bound applies (half the target edge length), so that
    the triangles rule 13 leaves alone inside 2 d(p) respect the size bound too; termination
    then rests on the size bound rather than on Lemma 4 near p.
    """
    c0 = BALL_PER_LFS0
    n_in = st.cnt[S.N_IN]
    lfs2 = np.empty(n_in)
    for p in range(n_in):  # lfs_0 from D(P), before any Steiner point exists
        lfs2[p] = nearest2(st, p)
    for p in range(n_in):
        if acute[p]:
            st.bd2[p] = min(c0 * c0 * lfs2[p], cap2[p])
    for p in range(n_in):
        if acute[p]:
            if not split_ball(st, p, 1.0, np.inf, sbuf, work):
                return False
    return True


@njit(cache=True)
def run(st, sbuf, work, margin, optimal):
    """Execute rules 11-13 by priority until none applies (or GROW / CAP / STUCK).
    ``optimal``: None, or True for ``steiner="optimal"`` (see ``_triangles.tri_phase``)."""
    cap_v = len(st.xy)
    cap_t = len(st.tri)
    cap_s = len(st.sa)
    beta = st.par[S.BETA]
    while True:
        if (st.cnt[S.NV] + margin >= cap_v or st.cnt[S.NT] + 2 * margin >= cap_t
                or st.cnt[S.NS] + margin >= cap_s):
            return GROW
        if st.cnt[S.NV] >= st.cnt[S.MAX_POINTS]:
            return CAP
        if st.cnt[S.NV] >= st.cnt[S.BUDGET]:
            return PAUSE
        if st.cnt[S.QB_LEN] > 0:  # rule 11
            st.cnt[S.LAST_KIND] = DOING_BALL
            p = st.qb[st.cnt[S.QB_LEN] - 1]
            near2 = nearest2(st, p)
            if near2 < st.bd2[p]:
                if st.par[S.ARCS] == 1.0:
                    return ARC_STEP  # the driver runs _arcs.step: shrink and re-protect B(p)
                if not split_ball(st, p, beta, near2, sbuf, work):
                    return STUCK
            else:
                st.cnt[S.QB_LEN] -= 1
                st.bq[p] = 0
            continue
        if st.cnt[S.QS_LEN] > 0:  # rule 12
            st.cnt[S.LAST_KIND] = DOING_CURVE
            st.cnt[S.QS_LEN] -= 1
            s = st.qs[st.cnt[S.QS_LEN]]
            st.sq[s] = 0
            if st.sc[s] < 0:  # a retired pseudo-input arc
                continue
            z = encroacher(st, s)
            if z != -1:
                if not split_curve(st, s, z, sbuf):
                    return STUCK
            continue
        if st.cnt[S.NDIRTY] > 0:
            relabel_dirty(st)
            continue
        if st.par[S.ARCS] == 1.0 and st.cnt[S.ARC_TODO] < st.cnt[S.N_IN]:
            # Section 6's arcs, once C' is free of encroachment: ball by ball, one per pass
            return ARC_STEP
        if st.cnt[S.QT_LEN] > 0:  # rule 13, in its own tight loop
            st.cnt[S.LAST_KIND] = DOING_TRI
            code, s, t = tri_phase(st.xy, st.tri, st.nbr, st.vtri, st.vinc, st.inext, st.sa,
                                   st.sb, st.treg, st.tmax, st.tq, st.mark, st.cav, st.newt,
                                   st.qe, st.qn, st.qeb, st.qhead, st.bd2, st.hgrid, st.hpar, st.regmax,
                                   st.cnt, st.par, margin, st.skipped, optimal)
            if code == ENCROACH:
                # step 26: SPLITCURVE(s) with no z (Assumption 1(2)); t goes back in the queue
                # (np.int64(-1): a literal -1 would compile split_curve's call tree again)
                if not split_curve(st, s, np.int64(-1), sbuf):
                    return STUCK
                st.cnt[S.N_REJECT] += 1
                bk = tri_bucket(st, t)
                if bk >= 0:
                    push_tri(st, t, bk)
            continue
        return DONE


@njit(cache=True)
def setup(st, ends, t0, t1, acute, cap2, sbuf, work):
    """Steps 1-9: subcurves C' = C, every triangle unlabelled, corners lopped, all subcurves
    queued for the encroachment test (those missing from D(P) are encroached)."""
    nc = len(t0)
    for c in range(nc):
        st.sa[c] = ends[c, 0]
        st.sb[c] = ends[c, 1]
        st.sc[c] = c
        st.sta[c] = t0[c]
        st.stb[c] = t1[c]
        inc_add(st.vinc, st.inext, ends[c, 0], c, 0)
        inc_add(st.vinc, st.inext, ends[c, 1], c, 1)
    st.cnt[S.NS] = nc
    mark_all_dirty(st)
    if not lop_corners(st, acute, cap2, sbuf, work):
        return False
    for s in range(st.cnt[S.NS]):
        push_sub(st, s)
    return True
