"""Rule 13 (SPLITTRI) in one tight compiled loop: the hot path of the refinement.

Most of a mesh's points are triangle Steiner points, so this loop is written flat over plain
arrays: it takes the state tuple once, unpacks it at the top, and inside calls nothing but the
engine's point location / cavity / fill and scalar helpers. (Passing the 37-array state tuple
to a helper costs an atomic reference-count update per array and call, which used to dominate
the run time when it happened per point; once per call of tri_phase it is free.)

The loop leaves as soon as anything but a triangle needs attention: a subcurve the Steiner
point would encroach (step 25: the caller splits it, step 26), the arrays nearly full, the
point cap or the progress budget reached. A circumcentre / off-centre that is inserted
encroaches no subcurve and lies in no ball (both are checked first), so it never queues work
for rules 11-12 and never changes a region: the new triangles inherit the bad triangle's.
"""

import math

from .._jit import njit

from ..engine._insert import cavity, fill_cavity, locate
from . import _state as S
from ._construct import SQRT3_4, bad_bucket, sin2_min_angle, steiner_point
from ._steiner import cavity_encroaches, optimal_point

EMPTY = 0  # the bad-triangle queue is empty
STOP = 1  # capacity, cap or budget: the caller decides
ENCROACH = 2  # the Steiner point of triangle t encroaches subcurve s

# What became of one bad triangle's Steiner point (tri_phase's ``res``), in the manner of CGAL's
# Mesher_level_conflict_status: inserted; or left alone and listed for the driver's later
# rounds (in a ball, or no room in floating point); or handed back because it encroaches.
PENDING = -1  # not decided yet: try the (next) candidate point
INSERTED = 0  # step 28: the point is in the mesh
IN_BALL = 1  # rule 13: the circumcentre lies in a ball B(q): left alone, Lemma 6(2) explains it
NO_ROOM = 2  # not finite, on a vertex, or no cavity / fill: no room in floating point
ENCROACHES = 3  # step 25: encroaches subcurve ``enc``; tri_phase returns ENCROACH (step 26)


@njit(cache=True, inline="always")
def grid_area(hgrid, hpar, x, y):
    """Largest area the size function allows at (x, y): the equilateral triangle of side h,
    h interpolated bilinearly on the size grid (inf without a grid)."""
    ny, nx = hgrid.shape
    if nx < 2:
        return math.inf
    fx = min(max((x - hpar[0]) * hpar[2], 0.0), nx - 1.000001)
    fy = min(max((y - hpar[1]) * hpar[3], 0.0), ny - 1.000001)
    i = int(fx)
    j = int(fy)
    u = fx - i
    w = fy - j
    h = ((1 - u) * (1 - w) * hgrid[j, i] + u * (1 - w) * hgrid[j, i + 1]
         + (1 - u) * w * hgrid[j + 1, i] + u * w * hgrid[j + 1, i + 1])
    return SQRT3_4 * h * h


@njit(cache=True, inline="always")
def queue_push(qe, qn, qeb, qhead, tq, cnt, t, b):
    """Queue slot t in bucket b, at the head (LIFO within a bucket: the newest triangles, next
    to the last insertion, come first and the memory stays warm).

    Entries are separate from slots and checked when popped: the slot's ``tq`` names its one
    valid entry. Triangle slots are reused by every cavity; a slot queued for its old triangle
    gets a new entry in the bucket of its new one, and the old entry goes stale. (Keeping the
    old position, as slot-linked lists must, served small bad triangles late, out of
    shortest-edge order: the mesh graded ~15% worse at 30 deg than Triangle's -D mode.) Entries
    are recycled most recent first, so pushes and pops touch warm memory only. Without a free
    entry the push is dropped and counted; the driver's final re-queue round finds the triangle.
    """
    old = tq[t] - 1
    if old >= 0 and qe[old] == t and qeb[old] == b:
        return  # already waiting in this bucket: keep its place
    e = cnt[S.QT_FREE]
    if e >= 0:
        cnt[S.QT_FREE] = qn[e]
    else:
        e = cnt[S.QT_BUMP]
        if e >= len(qe):
            cnt[S.QT_DROP] += 1
            return
        cnt[S.QT_BUMP] = e + 1
    qe[e] = t
    qeb[e] = b
    qn[e] = qhead[b]
    qhead[b] = e
    tq[t] = e + 1
    cnt[S.QT_LEN] += 1
    if b < cnt[S.QT_HEAD]:
        cnt[S.QT_HEAD] = b


@njit(cache=True, inline="always")
def queue_pop(qe, qn, qhead, tq, cnt):
    """The slot of the first entry of the lowest non-empty bucket, or -1 if that entry is
    stale; the entry is freed. Call only while cnt[QT_LEN] > 0."""
    b = cnt[S.QT_HEAD]
    while qhead[b] < 0:
        b += 1
    cnt[S.QT_HEAD] = b
    e = qhead[b]
    qhead[b] = qn[e]
    cnt[S.QT_LEN] -= 1
    t = qe[e]
    qn[e] = cnt[S.QT_FREE]
    cnt[S.QT_FREE] = e
    if tq[t] != e + 1:
        return -1
    tq[t] = 0
    return t


@njit(cache=True, inline="always")
def _skinny(ax, ay, bx, by, cx, cy, sin2):
    """Has triangle abc an angle below kappa (not only too large an area)?"""
    return sin2_min_angle(ax, ay, bx, by, cx, cy) < sin2


@njit(cache=True, no_cpython_wrapper=True)
def tri_phase(st, margin, optimal):
    """Pop bad triangles (lowest bucket first) and insert their Steiner points.

    ``optimal`` is None, or True for ``steiner="optimal"``: with None numba prunes the branch
    before typing it, so a mesh that does not ask for optimal points never compiles
    ``_steiner.optimal_point`` (a tenth of the first mesh's compile time).

    Returns ``(code, s, t)``: EMPTY, STOP, or ENCROACH with the subcurve s to split for the
    (still queued-worthy) triangle t.
    """
    # The state once, unpacked here: the loop below sees plain arrays, as it did when they were
    # 26 arguments. Measured against the 26-argument version (the square with the 256-gon hole
    # at max_area 1e-6, CPU best of 5, five alternating rounds, the same meshes): median 0.93 s
    # against 0.97 s, within this machine's noise.
    xy, tri, nbr, vtri, vinc, inext, sa, sb = (st.xy, st.tri, st.nbr, st.vtri, st.vinc, st.inext,
                                               st.sa, st.sb)
    treg, tmax, tq, mark, cav, newt = st.treg, st.tmax, st.tq, st.mark, st.cav, st.newt
    qe, qn, qeb, qhead, skipped = st.qe, st.qn, st.qeb, st.qhead, st.skipped
    bd2, hgrid, hpar, regmax, cnt, par = st.bd2, st.hgrid, st.hpar, st.regmax, st.cnt, st.par
    cap_v = xy.shape[0]
    cap_t = tri.shape[0]
    sin2 = par[S.SIN_KAPPA] ** 2
    offc = par[S.OFFCENTER]
    b2 = 0.25 / sin2 if sin2 > 0.0 else 0.0
    ofloor = par[S.OPT_FLOOR]
    exp0 = int(par[S.EXP0])
    n_in = cnt[S.N_IN]
    while cnt[S.QT_LEN] > 0:
        nv = cnt[S.NV]
        if (nv + margin >= cap_v or cnt[S.NT] + 2 * margin >= cap_t
                or nv >= cnt[S.MAX_POINTS] or nv >= cnt[S.BUDGET]):
            return STOP, -1, -1
        t = queue_pop(qe, qn, qhead, tq, cnt)
        if t < 0:
            continue
        r = treg[t]
        ta, tb, tc = tri[t, 0], tri[t, 1], tri[t, 2]
        if r < 0 or ta < 0 or tb < 0 or tc < 0:
            continue
        ax, ay = xy[ta, 0], xy[ta, 1]
        bx, by = xy[tb, 0], xy[tb, 1]
        cx, cy = xy[tc, 0], xy[tc, 1]
        if bad_bucket(ax, ay, bx, by, cx, cy, sin2, tmax[t], exp0, S.N_BUCKET) < 0:
            continue
        found = False
        x = y = 0.0
        if optimal is not None:  # pruned at compile time when None
            if _skinny(ax, ay, bx, by, cx, cy, sin2):
                x, y, found = optimal_point(xy, tri, nbr, vinc, inext, sa, sb, treg, mark, cav,
                                            bd2, cnt, S.STAMP, n_in, t, ax, ay, bx, by, cx, cy,
                                            b2, sin2, ofloor)
        if not found:
            x, y, _ = steiner_point(ax, ay, bx, by, cx, cy, offc)
        ccx, ccy, _ = steiner_point(ax, ay, bx, by, cx, cy, 0.0)  # the circumcentre
        res = PENDING
        enc = -1  # the subcurve encroached, when res is ENCROACHES
        while res == PENDING:
            if not (math.isfinite(x) and math.isfinite(y)):
                res = NO_ROOM
                break
            t0 = locate(xy, tri, nbr, x, y, t)
            dup = False
            for q in range(3):
                w = tri[t0, q]
                if w >= 0 and xy[w, 0] == x and xy[w, 1] == y:
                    dup = True
            if dup:
                res = NO_ROOM
                break
            cnt[S.STAMP] += 1
            stamp = cnt[S.STAMP]
            k = cavity(xy, tri, nbr, x, y, t0, mark, stamp, cav)
            if k <= 0:
                res = NO_ROOM
                break
            # rule 13: a triangle whose circumcentre lies in a ball B(q) is left alone (Lemma
            # 6(2) explains it), and no point goes inside a ball. The balls tested are those
            # of the cavity's vertices (q would be a Delaunay neighbour of the point).
            inball = False
            cin = False
            for q in range(k):
                u = cav[q]
                for j in range(3):
                    p = tri[u, j]
                    if 0 <= p < n_in and bd2[p] > 0.0:
                        if (xy[p, 0] - x) ** 2 + (xy[p, 1] - y) ** 2 < bd2[p]:
                            inball = True
                        if (xy[p, 0] - ccx) ** 2 + (xy[p, 1] - ccy) ** 2 < bd2[p]:
                            cin = True
            if cin:
                res = IN_BALL
                break
            if inball:  # the off-centre or optimal point is in a ball, the circumcentre not
                x, y = ccx, ccy
                continue
            # step 25: a subcurve on the cavity whose closed diametral disk holds the point
            enc = cavity_encroaches(xy, tri, nbr, vinc, inext, sa, sb, mark, stamp, cav, k, x, y)
            if enc >= 0:
                res = ENCROACHES
                break
            # step 28: insert; the new triangles inherit t's region
            v = cnt[S.NV]
            xy[v, 0] = x
            xy[v, 1] = y
            nt, knew = fill_cavity(xy, tri, nbr, vtri, v, cav, k, cnt[S.NT], mark, stamp, newt)
            if knew < 0:
                res = NO_ROOM
                break
            cnt[S.NV] = v + 1
            cnt[S.NT] = nt
            cnt[S.LAST_V] = v
            for q in range(knew):
                u = newt[q]
                p0, p1, p2 = tri[u, 0], tri[u, 1], tri[u, 2]
                if p0 < 0 or p1 < 0 or p2 < 0:
                    treg[u] = S.OUTSIDE
                    continue
                treg[u] = r
                ux0, uy0 = xy[p0, 0], xy[p0, 1]
                ux1, uy1 = xy[p1, 0], xy[p1, 1]
                ux2, uy2 = xy[p2, 0], xy[p2, 1]
                amax = min(regmax[r], grid_area(hgrid, hpar, (ux0 + ux1 + ux2) / 3.0,
                                                (uy0 + uy1 + uy2) / 3.0))
                tmax[u] = amax
                bk = bad_bucket(ux0, uy0, ux1, uy1, ux2, uy2, sin2, amax, exp0, S.N_BUCKET)
                if bk >= 0:
                    queue_push(qe, qn, qeb, qhead, tq, cnt, u, bk)
            cnt[S.N_CIRC] += 1
            res = INSERTED
        if res == IN_BALL or res == NO_ROOM:
            if res == IN_BALL:
                cnt[S.N_SKIP_BALL] += 1
            else:
                cnt[S.N_SKIP_OTHER] += 1
            # left alone for now: a later insertion nearby (a smaller cavity, a shrunk ball)
            # may free it; the driver's rounds queue these slots again
            if cnt[S.N_SKIPPED] < len(skipped):
                skipped[cnt[S.N_SKIPPED]] = t
                cnt[S.N_SKIPPED] += 1
            else:
                cnt[S.SKIP_LOST] = 1
        elif res == ENCROACHES:
            return ENCROACH, enc, t
    return EMPTY, -1, -1
