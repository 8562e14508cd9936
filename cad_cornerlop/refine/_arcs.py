"""Section 6 of Pav & Walkington: pseudo-input arcs on the boundary of a lopped ball.

Only with ``Options(ball_arcs=True)``. The loop of ``_kernel.run`` returns ``ARC_STEP`` when a step
of this section is due (a lopped ball to shrink and protect again, or the next ball to protect
once C' is free of encroachment); the driver runs :func:`step` and calls ``run`` again. The
steps happen in the same order as when ``run`` did them itself; being a kernel of their own,
they are compiled only by the meshes that use them.
"""

import math

import numpy as np
from .._jit import njit

from ..engine._predicates import indiametral
from . import _state as S
from ._balls import nearest2, split_ball
from ._kernel import GROW, STUCK
from ._queues import push_sub
from ._subcurves import _d2, cavity_subcurves, insert_on_subcurve, open_cavity, split_curve
from ._topo import inc_add, inc_remove

#: step() returns this when the step is done (else GROW or STUCK, as run does)
STEPPED = -1


ARC_OK = 0  # arcs made (or none to make)
ARC_SHRINK = 1  # a pseudo-midpoint would be too close to a point, or encroach a long subcurve

#: The arcs' radius is d(p) times this, so that their points, evaluated in floating point,
#: never fall inside the open ball B(p) (which would make rule 11 shrink it at once).
_ARC_PAD = 1.0 + 1e-13


@njit(cache=True, no_cpython_wrapper=True)
def retire_arcs(st, p):
    """Take p's current pseudo-input arcs out of C' (their points stay in P' as free points)."""
    g = st.arcg[p] - 1
    if st.arc0[p] < 0 or g < 0 or g >= S.N_ARC_GEN:
        return
    st.cnt[S.N_ARC_RETIRE] += 1
    k = st.arcn[p]
    for j in range(k):
        rec = st.arc0[p] + g * k + j
        v = st.arcv[rec]
        for _ in range(1 << 30):
            if v < 0:
                break
            nxt = -1
            r = st.vinc[v]
            while r >= 0:
                if (r & 1) == 0 and st.sc[r >> 1] == rec:
                    nxt = r >> 1
                    break
                r = st.inext[r]
            if nxt < 0:
                break
            b = st.sb[nxt]
            inc_remove(st.vinc, st.inext, v, nxt, 0)
            inc_remove(st.vinc, st.inext, b, nxt, 1)
            st.sc[nxt] = -1  # dead: skipped if it is still in the subcurve stack
            v = b
        st.arcv[rec] = -1


@njit(cache=True, no_cpython_wrapper=True)
def _ball_sectors(st, p, ang, far, reg):
    """The curves leaving lopped point p, by angle: ``ang[j]`` the direction of ball point
    ``far[j]``, ``reg[j]`` the region of the sector from it counter-clockwise to the next.
    Returns their number, or -1 when they do not match the corner's set-up."""
    k = st.arcn[p]
    px, py = st.xy[p, 0], st.xy[p, 1]
    n = 0
    r = st.vinc[p]
    while r >= 0:
        s = r >> 1
        if n >= k:
            return -1
        f = st.sb[s] if (r & 1) == 0 else st.sa[s]
        ang[n] = math.atan2(st.xy[f, 1] - py, st.xy[f, 0] - px)
        far[n] = f
        # the sector counter-clockwise of the curve is on its left when it leaves p
        reg[n] = st.cleft[st.sc[s]] if (r & 1) == 0 else st.cright[st.sc[s]]
        n += 1
        r = st.inext[r]
    if n != k or k < 2:
        return -1
    for i in range(1, n):  # insertion sort by angle
        j = i
        while j > 0 and ang[j - 1] > ang[j]:
            ang[j - 1], ang[j] = ang[j], ang[j - 1]
            far[j - 1], far[j] = far[j], far[j - 1]
            reg[j - 1], reg[j] = reg[j], reg[j - 1]
            j -= 1
    return n


@njit(cache=True)
def _sector(ang, j, k):
    """Start angle, angular width and number of pieces (each at most pi / 3) of sector j."""
    t0 = ang[j]
    t1 = ang[j + 1] if j + 1 < k else ang[0] + 2.0 * math.pi
    gap = t1 - t0
    npc = max(1, int(math.ceil(gap / (math.pi / 3.0) - 1e-9)))
    return t0, gap, npc


@njit(cache=True, no_cpython_wrapper=True)
def make_arcs(st, p, sbuf):
    """Section 6: protect B(p) with pseudo-input arcs of radius d(p).

    In every sector between two consecutive curves at p that lies in the domain, the arc of
    dB(p) between their ball points becomes a subcurve of C' (on a circle record of its own,
    so rule 12 splits it on the circle), cut into pieces of turning at most pi / 3 at
    pseudo-midpoints. First, as the paper says: if a pseudo-midpoint would have a point nearer
    than d(p) / 2, or would encroach a subcurve at least d(p) long, the ball must shrink again
    (ARC_SHRINK, nothing made); a shorter encroached subcurve is split and the check redone.
    """
    if st.arc0[p] < 0 or st.arcg[p] >= S.N_ARC_GEN or st.bd2[p] <= 0.0:
        return ARC_OK
    k = st.arcn[p]
    ang = np.empty(k)
    far = np.empty(k, np.int64)
    reg = np.empty(k, np.int64)
    if _ball_sectors(st, p, ang, far, reg) < 0:
        return ARC_OK
    px, py = st.xy[p, 0], st.xy[p, 1]
    d = math.sqrt(st.bd2[p]) * _ARC_PAD
    for j in range(k):  # every curve must leave the ball at a ball point on dB(p)
        r2 = _d2(st, far[j], px, py)
        if not (st.bd2[p] <= r2 <= st.bd2[p] * (1.0 + 1e-9)):
            return ARC_OK
    for _ in range(64):
        redo = False
        for j in range(k):
            if reg[j] < 0:
                continue
            t0, gap, npc = _sector(ang, j, k)
            for i in range(1, npc):
                th = t0 + i * gap / npc
                x = px + d * math.cos(th)
                y = py + d * math.sin(th)
                kk = open_cavity(st, x, y, st.vtri[p])
                if kk < 0:
                    return ARC_SHRINK
                near = np.inf
                for q in range(kk):
                    t = st.cav[q]
                    for jj in range(3):
                        w = st.tri[t, jj]
                        if w >= 0:
                            near = min(near, _d2(st, w, x, y))
                if near < 0.25 * d * d:
                    return ARC_SHRINK
                ns = cavity_subcurves(st, kk, sbuf)
                for q in range(ns):
                    s = sbuf[q]
                    a = st.sa[s]
                    b = st.sb[s]
                    if indiametral(st.xy[a, 0], st.xy[a, 1], st.xy[b, 0], st.xy[b, 1], x, y) <= 0.0:
                        if (st.xy[a, 0] - st.xy[b, 0]) ** 2 + (st.xy[a, 1] - st.xy[b, 1]) ** 2 >= d * d:
                            return ARC_SHRINK
                        if not split_curve(st, s, np.int64(-1), sbuf):
                            return ARC_SHRINK
                        redo = True
                        break
                if redo:
                    break
            if redo:
                break
        if not redo:
            break
    else:
        return ARC_SHRINK
    g = st.arcg[p]
    for j in range(k):
        if reg[j] < 0:
            continue
        t0, gap, npc = _sector(ang, j, k)
        rec = st.arc0[p] + g * k + j
        o = st.coff[rec]
        st.cdata[o] = px
        st.cdata[o + 1] = py
        st.cdata[o + 2] = d
        st.cdata[o + 3] = 0.0
        st.cdata[o + 4] = 0.0
        st.cdata[o + 5] = d
        st.cleft[rec] = reg[j]
        st.cright[rec] = reg[j]
        a = far[j]
        b = far[(j + 1) % k]
        s = st.cnt[S.NS]
        st.cnt[S.NS] = s + 1
        st.sa[s] = a
        st.sb[s] = b
        st.sc[s] = rec
        st.sta[s] = t0
        st.stb[s] = t0 + gap
        inc_add(st.vinc, st.inext, a, s, 0)
        inc_add(st.vinc, st.inext, b, s, 1)
        st.arcv[rec] = a
        push_sub(st, s)
        cur = s
        for i in range(1, npc):
            if insert_on_subcurve(st, cur, t0 + i * gap / npc, sbuf):
                cur = st.cnt[S.NS] - 1
                st.cnt[S.N_ARC_POINT] += 1
                v = st.cnt[S.NV] - 1
                st.bd2[p] = min(st.bd2[p], _d2(st, v, px, py))
        push_sub(st, cur)
    st.arcg[p] = g + 1
    return ARC_OK


@njit(cache=True, inline="always")
def _arc_room(st, p, cap_v, cap_t, cap_s):
    """Room for protect_ball at p: up to 8 ball shrinks (one point per curve each), 64 splits
    of short subcurves and the arcs' own points."""
    need = 10 * st.arcn[p] + 96
    return (st.cnt[S.NV] + need < cap_v and st.cnt[S.NT] + 2 * need < cap_t
            and st.cnt[S.NS] + need < cap_s)


@njit(cache=True, no_cpython_wrapper=True)
def protect_ball(st, p, sbuf, work):
    """make_arcs; when they do not fit, "split the ball again" as Section 6 says, halving d(p)
    (SPLITBALL(p, 1/2): Lemma 4 holds for any factor in [1/2, 1), and halving needs fewer
    rings of ball points than beta = 0.95 would), at most 8 times; then p keeps no arcs.
    False if a shrink could not place its points."""
    for _ in range(8):
        if make_arcs(st, p, sbuf) == ARC_OK:
            return True
        if _narrowest_sector(st, p) < _HORN:
            break  # a horn (curves tangent at p): a smaller ball only narrows it, see _HORN
        if not split_ball(st, p, 0.5, np.inf, sbuf, work):
            return False
    st.arcg[p] = S.N_ARC_GEN
    return True


#: protect_ball does not halve a ball whose narrowest sector is below this (radians): where two
#: curves are tangent at p the gap between their ball points is proportional to d(p), and the
#: subcurves leaving a ball r times smaller must be split down to a gap r^2 times smaller (two
#: circles tangent inside a box: 60,000 points and counting after eight halvings).
_HORN = math.radians(2.0)


@njit(cache=True, no_cpython_wrapper=True)
def _narrowest_sector(st, p):
    """Smallest angle between consecutive curves' ball points around p (2 pi if unknown)."""
    k = st.arcn[p]
    ang = np.empty(k)
    far = np.empty(k, np.int64)
    reg = np.empty(k, np.int64)
    if _ball_sectors(st, p, ang, far, reg) < 0:
        return 2.0 * math.pi
    best = 2.0 * math.pi
    for j in range(k):
        best = min(best, _sector(ang, j, k)[1])
    return best


@njit(cache=True)
def step(st, sbuf, work):
    """The step of Section 6 that ``run`` handed over (it returned ``ARC_STEP``): rule 11 at the top
    of the ball stack (shrink B(p), with its arcs retired first and made again after), or else
    the arcs of the next lopped ball. Returns STEPPED, GROW or STUCK."""
    cap_v = len(st.xy)
    cap_t = len(st.tri)
    cap_s = len(st.sa)
    if st.cnt[S.QB_LEN] > 0:  # rule 11 (run found the ball encroached)
        p = st.qb[st.cnt[S.QB_LEN] - 1]
        near2 = nearest2(st, p)
        if not _arc_room(st, p, cap_v, cap_t, cap_s):
            return GROW
        retire_arcs(st, p)
        if not split_ball(st, p, st.par[S.BETA], near2, sbuf, work):
            return STUCK
        if not protect_ball(st, p, sbuf, work):
            return STUCK
        return STEPPED
    p = st.cnt[S.ARC_TODO]
    if not _arc_room(st, p, cap_v, cap_t, cap_s):
        return GROW
    st.cnt[S.ARC_TODO] = p + 1
    if st.arc0[p] >= 0 and st.arcg[p] == 0 and not protect_ball(st, p, sbuf, work):
        return STUCK
    return STEPPED
