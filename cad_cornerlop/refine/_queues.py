"""The refinement's queues (Algorithm 1's bookkeeping), on the state tuple.

- bad triangles: ``_triangles.queue_push`` / ``queue_pop`` (buckets by shortest edge), through
  :func:`push_tri` with the bucket :func:`tri_bucket` gives;
- encroached subcurves (rule 12) and encroached balls (rule 11): stacks, each entry at most once;
- triangles whose region is unknown after a boundary insertion (``_regions.relabel_dirty``);
- the driver's rounds: :func:`requeue_bad`, :func:`requeue_skipped`, :func:`requeue_some`,
  :func:`requeue_all` queue again what a later insertion or a smoothing pass may have freed.
"""

from .._jit import njit

from . import _state as S
from ._construct import bad_bucket
from ._topo import is_ghost
from ._triangles import grid_area, queue_push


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


@njit(cache=True, inline="always")
def push_tri(st, t, b):
    """Queue slot t in bucket b (each slot at most once, in the bucket of its current triangle)."""
    queue_push(st.qe, st.qn, st.qeb, st.qhead, st.tq, st.cnt, t, b)


@njit(cache=True, inline="always")
def _push_once(stack, queued, cnt, length, x):
    """Push x on ``stack`` (its length in ``cnt[length]``) unless ``queued[x]`` says it is on it."""
    if queued[x] == 0:
        stack[cnt[length]] = x
        cnt[length] += 1
        queued[x] = 1


@njit(cache=True, inline="always")
def push_sub(st, s):
    """Queue subcurve s for rule 12 (at most once)."""
    _push_once(st.qs, st.sq, st.cnt, S.QS_LEN, s)


@njit(cache=True, inline="always")
def push_ball(st, p):
    """Queue the ball of input point p for rule 11 (at most once)."""
    _push_once(st.qb, st.bq, st.cnt, S.QB_LEN, p)


@njit(cache=True, inline="always")
def push_dirty(st, t):
    """Mark triangle slot t UNKNOWN and list it for ``_regions.relabel_dirty``."""
    if st.treg[t] != S.UNKNOWN:
        st.treg[t] = S.UNKNOWN
        if st.cnt[S.NDIRTY] == len(st.dirty):
            _compact_dirty(st, t)
        st.dirty[st.cnt[S.NDIRTY]] = t
        st.cnt[S.NDIRTY] += 1


@njit(cache=True)
def _compact_dirty(st, t):
    """Keep each listed slot that is still UNKNOWN once, t aside (its caller lists it next).

    The list has a slot per triangle, but a slot can be listed again before the relabelling:
    listed UNKNOWN, reused as a ghost (OUTSIDE) or by a triangle insertion (its region), then
    listed by a later boundary insertion. The relabelling waits for the ball and subcurve queues
    to empty, so on a long run of rule 11 and 12 splits the list outgrew its array and wrote
    past it (stress seed 8003505: heap corruption, the process aborted). Distinct UNKNOWN slots
    other than t are fewer than the slots, so after this there is room for t."""
    st.cnt[S.STAMP] += 1
    stamp = st.cnt[S.STAMP]
    n = 0
    for q in range(st.cnt[S.NDIRTY]):
        u = st.dirty[q]
        if u != t and st.treg[u] == S.UNKNOWN and st.mark[u] != stamp:
            st.mark[u] = stamp
            st.dirty[n] = u
            n += 1
    st.cnt[S.NDIRTY] = n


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
