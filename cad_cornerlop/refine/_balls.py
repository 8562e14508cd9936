"""The balls of corner lopping: steps 3-9 (:func:`lop_corners`) and rule 11 (SPLITBALL).

An acute input corner p gets the ball B(p) of radius d_0(p) = (sqrt 2 - 1) lfs_0(p), and
every curve at p is split where it leaves the ball; rule 11 shrinks a ball a point has entered
and splits its curves again. Section 6's pseudo-input arcs around the balls are ``_arcs.py``.
"""

import math

import numpy as np
from .._jit import njit

from . import _state as S
from ._construct import BALL_PER_LFS0
from ._curves import distance_param, point
from ._subcurves import _d2, insert_on_subcurve
from ._topo import vindex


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
def lop_corners(st, acute, cap2, sbuf, work):
    """Steps 3-9: d(p) = (sqrt 2 - 1) lfs_0(p) and SPLITBALL(p, 1) at every acute corner.

    ``cap2[p]`` caps d(p)^2 where a size bound applies (half the target edge length), so that
    the triangles rule 13 leaves alone inside 2 d(p) respect the size bound too; termination
    then rests on the size bound rather than on Lemma 4 near p.
    """
    n_in = st.cnt[S.N_IN]
    lfs2 = np.empty(n_in)
    for p in range(n_in):  # lfs_0 from D(P), before any Steiner point exists
        lfs2[p] = nearest2(st, p)
    for p in range(n_in):
        if acute[p]:  # d_0^2, squared as it is used (driver.initial_ball_radius gives d_0 itself)
            st.bd2[p] = min(BALL_PER_LFS0 * BALL_PER_LFS0 * lfs2[p], cap2[p])
    for p in range(n_in):
        if acute[p]:
            if not split_ball(st, p, 1.0, np.inf, sbuf, work):
                return False
    return True
