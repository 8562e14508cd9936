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

This file is the loop itself (:func:`run`) and the set-up (:func:`setup`); the rules live by
the paper's structure: the balls (steps 3-9, rule 11) in ``_balls.py`` and Section 6's arcs in
``_arcs.py``; points on curves (rule 12, and the insertion every curve point goes through) in
``_subcurves.py``; region labels in ``_regions.py``; the queues and the driver's re-queue rounds
in ``_queues.py``. Rule 13, where most points come from, runs in its own flat loop
(``_triangles.tri_phase``).
The kernel is resumable: it returns GROW when the arrays are nearly full, CAP at the point cap
and PAUSE at the progress budget; the driver grows the arrays (``_state.grow``), reports, and
calls :func:`run` again.

The kernels only compiled code calls are ``no_cpython_wrapper=True``: the Python wrapper that
unboxes the state's arrays is most of a small kernel's compile time (measured 0.79 s against
0.32 s per helper taking a 43-array tuple). Python must never call one (it would crash);
``tests/test_coldstart.py`` checks that no Python code refers to them.
"""

import numpy as np
from .._jit import njit

from . import _state as S
from ._balls import lop_corners, nearest2, split_ball
from ._queues import push_sub, push_tri, tri_bucket
from ._regions import mark_all_dirty, relabel_dirty
from ._subcurves import encroacher, split_curve
from ._topo import inc_add
from ._triangles import ENCROACH, tri_phase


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
            code, s, t = tri_phase(st, margin, optimal)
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
