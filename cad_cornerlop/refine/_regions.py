"""Region labels: which face of the complex each triangle lies in.

After a point goes onto a curve its new triangles are UNKNOWN (``_queues.push_dirty``); with
rules 11-12 exhausted every subcurve is a Gabriel edge of the Delaunay triangulation, so a
flood across non-subcurve edges labels each component from the side of a curve on its border
(:func:`relabel_dirty`), and the wave carries it into neighbours a curved split left stale
(:func:`_propagate`). Rule 13's insertions keep their triangle's region and need none of this.
"""

from .._jit import njit

from . import _state as S
from ._queues import push_dirty, push_tri, size_area, tri_bucket
from ._topo import find_sub, is_ghost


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
