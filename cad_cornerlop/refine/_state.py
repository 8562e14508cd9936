"""The refinement state: every array the compiled kernel reads and writes, and its growth.

The kernel (``_kernel.run``) is resumable: all of its state lives in these arrays and in the
counters ``cnt``, so it can return to Python (to grow the arrays, or when it hits the point cap)
and be called again where it stopped.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

# -- counters: indices into State.cnt -----------------------------------------------------
NV = 0  # vertices in use
NT = 1  # triangle slots in use (ghosts included)
NS = 2  # subcurve slots in use
QT_HEAD = 3  # bad-triangle queue: lowest bucket that may be non-empty
QT_LEN = 4  # bad-triangle queue: length
QS_LEN = 5  # encroached-subcurve stack length
QB_LEN = 6  # encroached-ball stack length
NDIRTY = 7  # triangles whose region is unknown
STAMP = 8  # cavity mark stamp
N_IN = 9  # input points (they come first)
MAX_POINTS = 10  # the cap
N_BALL_SPLIT = 11  # points added by SPLITBALL
N_CURVE_SPLIT = 12  # points added by SPLITCURVE (rule 12 and step 26)
N_CIRC = 13  # circumcentres / off-centres added (step 28)
N_REJECT = 14  # circumcentres rejected for encroaching a subcurve (step 25)
N_SKIP_BALL = 15  # bad triangles left alone: Steiner point inside a ball B(q) (rule 13)
N_SKIP_OTHER = 16  # bad triangles left alone for numerical reasons (point would coincide)
LAST_KIND = 17  # what the kernel was doing at its last step (for error messages)
LAST_V = 18  # the last vertex inserted
BUDGET = 19  # pause (PAUSE) once this many points exist, for progress reports
NC_REAL = 20  # curve records of the PRCC; records from here on are pseudo-input ball arcs
N_ARC_POINT = 21  # points added on pseudo-input arcs (Section 6)
ARC_TODO = 22  # input points below this have had their arcs made (Section 6)
N_ARC_RETIRE = 23  # pseudo-input arcs retired because their ball shrank
QT_FREE = 24  # bad-triangle queue: head of the free-entry list, -1 none
QT_BUMP = 25  # bad-triangle queue: entries ever used (the rest of qe is untouched)
QT_DROP = 26  # pushes dropped for want of an entry (the final re-queue round finds them)
N_SKIPPED = 27  # bad triangles left alone (in a ball, or no room in floating point) since the
#                 last re-queue: listed in State.skipped
SKIP_LOST = 28  # 1 once State.skipped overflowed (the next round re-queues everything)
N_COLLAPSE = 29  # edge collapses made by coarsening (each takes one point out)
SHRUNK = 30  # the subcurve a split was refused for: shorter than sqrt(par[TINY2]) (-1 none)
N_CNT = 32

#: Generations of pseudo-input arcs per lopped ball (a ball that shrinks more often than this
#: keeps its last arcs' points but gets no new arcs).
N_ARC_GEN = 6

#: Bad-triangle buckets, by log2 of the shortest edge squared (shortest first).
N_BUCKET = 160

# -- parameters: indices into State.par ---------------------------------------------------
SIN_KAPPA = 0
BETA = 1
SPLIT_MODE = 2  # 0 perpendicular bisector, 1 angle bisector
OFFCENTER = 3  # the off-centre constant (0: circumcentres)
EXP0 = 4  # binary exponent of (model size)^2 minus 120: bucket 0
ARCS = 5  # 1: protect lopped balls with pseudo-input arcs (Section 6)
STEINER = 6  # 0 off-centre / circumcentre, 1 locally optimal point on the bisector
TINY2 = 7  # squared length below which a subcurve is not split: 2^-80 of the model's diagonal^2
OPT_FLOOR = 8  # optimal points: least distance from the shortest edge, per its length (0: none)
N_PAR = 9

# -- region labels --------------------------------------------------------------------------
OUTSIDE = -1
UNKNOWN = -2

State = namedtuple(
    "State",
    [
        # vertices
        "xy",  # (cap_v, 2) float64 coordinates
        "vtri",  # (cap_v,) int64 one incident triangle
        "vinc",  # (cap_v,) int64 head of the vertex's subcurve-incidence list, -1 if none
        # triangles
        "tri",  # (cap_t, 3) int64 CCW vertex ids, -1 the ghost vertex
        "nbr",  # (cap_t, 3) int64 neighbour across the edge opposite vertex i
        "treg",  # (cap_t,) int64 region id, OUTSIDE, or UNKNOWN
        "tmax",  # (cap_t,) float64 largest allowed area
        "tq",  # (cap_t,) int64 1 + the slot's valid queue entry, 0 if none
        "mark",  # (cap_t,) int64 cavity stamps
        "cav",  # (cap_t,) int64 scratch: cavity triangles
        "newt",  # (cap_t,) int64 scratch: new triangles
        "qe",  # (2 cap_t,) int64 bad-triangle queue entries: the slot queued
        "qn",  # (2 cap_t,) int64 next entry in the same bucket (or in the free list), -1 last
        "qeb",  # (2 cap_t,) int64 the entry's bucket
        "qhead",  # (N_BUCKET,) int64 first entry of each bucket (a LIFO list), -1 empty
        "dirty",  # (cap_t,) int64 triangles whose region is UNKNOWN
        "skipped",  # (cap_t,) int64 bad triangle slots left alone since the last re-queue
        # subcurves (members of C' in the paper)
        "sa",  # (cap_s,) int64 start vertex
        "sb",  # (cap_s,) int64 end vertex
        "sc",  # (cap_s,) int64 the PRCC curve it is part of
        "sta",  # (cap_s,) float64 start parameter
        "stb",  # (cap_s,) float64 end parameter
        "sq",  # (cap_s,) int64 1 while in the encroached-subcurve stack
        "qs",  # (cap_s,) int64 encroached-subcurve stack
        "inext",  # (2 cap_s,) int64 incidence lists: record 2 s + end (0 at sa, 1 at sb)
        # protective balls, one per input point
        "bd2",  # (n_in,) float64 d(p)^2, 0 where the corner is not lopped
        "bq",  # (n_in,) int64 1 while in the ball stack
        "qb",  # (n_in,) int64 encroached-ball stack
        "arc0",  # (n_in,) int64 first pseudo-arc curve record of the ball, -1 if none
        "arcn",  # (n_in,) int64 records per generation (the curves at the corner)
        "arcg",  # (n_in,) int64 generations of arcs made so far
        # curves of the PRCC (after tau pre-splitting)
        "ckind",  # (nc,) int64 curve kind
        "coff",  # (nc + 1,) int64 offsets into cdata
        "cdata",  # (L,) float64 packed curve records
        "cleft",  # (nc,) int64 region on the left
        "cright",  # (nc,) int64 region on the right
        "cmaxlen2",  # (nc,) float64 squared maximum edge length on the curve (inf: none)
        "arcv",  # (nc,) int64 a pseudo-arc record's first vertex, -1 while unused
        "regmax",  # (R,) float64 largest area per region
        "hgrid",  # (ny, nx) float64 the size function sampled on a grid (1 x 1 of inf: none)
        "hpar",  # (4,) float64 grid origin x0, y0 and inverse spacings 1/dx, 1/dy
        "par",  # (N_PAR,) float64 parameters
        "cnt",  # (N_CNT,) int64 counters
    ],
)

_VERTEX = ("xy", "vtri", "vinc")
_TRIANGLE = ("tri", "nbr", "treg", "tmax", "tq", "mark", "cav", "newt", "dirty", "skipped")
_SUBCURVE = ("sa", "sb", "sc", "sta", "stb", "sq", "qs")


def _grown(a: np.ndarray, cap: int, fill) -> np.ndarray:
    out = np.empty((cap,) + a.shape[1:], a.dtype)
    out[: len(a)] = a
    if fill is not None:
        out[len(a):] = fill
    return out


def _own(a, dtype):
    """``a`` as a C-contiguous, aligned, writable array of ``dtype`` (copied only if need be).
    A read-only array (``np.broadcast_to``, a frozen input) is another numba type: the kernels
    and their whole call tree would compile again for it."""
    return np.require(a, dtype, ("C", "A", "W"))


def allocate(n_in, cap_v, cap_t, cap_s, curves, regmax, par, max_points, hgrid=None, hpar=None,
             arcs=None) -> State:
    """Empty state with the given capacities; ``curves`` is ``(kind, off, data, left, right, maxlen2)``,
    ``arcs`` ``(arc0, arcn, n_real)`` when lopped balls get pseudo-input arcs (their records
    follow the PRCC's ``n_real`` curves in ``curves``)."""
    ckind, coff, cdata, cleft, cright, cmaxlen2 = curves
    cnt = np.zeros(N_CNT, np.int64)
    cnt[N_IN] = n_in
    cnt[MAX_POINTS] = max_points
    cnt[QT_FREE] = -1
    cnt[SHRUNK] = -1
    cnt[NC_REAL] = len(ckind) if arcs is None else arcs[2]
    i8 = np.int64
    return State(
        xy=np.zeros((cap_v, 2)),
        vtri=np.full(cap_v, -1, i8),
        vinc=np.full(cap_v, -1, i8),
        # slots below cnt[NT] only are read (fill_cavity writes a slot before it counts): no
        # fill, so the unused capacity is never touched (first touch is slow on some machines)
        tri=np.empty((cap_t, 3), i8),
        nbr=np.empty((cap_t, 3), i8),
        treg=np.full(cap_t, OUTSIDE, i8),
        tmax=np.full(cap_t, np.inf),
        tq=np.zeros(cap_t, i8),
        mark=np.zeros(cap_t, i8),
        cav=np.empty(cap_t, i8),  # scratch
        newt=np.empty(cap_t, i8),  # scratch
        qe=np.empty(2 * cap_t, i8),  # read below cnt[QT_BUMP] only
        qn=np.empty(2 * cap_t, i8),  # read below cnt[QT_BUMP] only
        qeb=np.empty(2 * cap_t, i8),  # read below cnt[QT_BUMP] only
        qhead=np.full(N_BUCKET, -1, i8),
        dirty=np.empty(cap_t, i8),  # scratch
        skipped=np.empty(cap_t, i8),  # below cnt[N_SKIPPED] only
        sa=np.full(cap_s, -1, i8),
        sb=np.full(cap_s, -1, i8),
        sc=np.full(cap_s, -1, i8),
        sta=np.zeros(cap_s),
        stb=np.zeros(cap_s),
        sq=np.zeros(cap_s, i8),
        qs=np.zeros(cap_s, i8),
        inext=np.full(2 * cap_s, -1, i8),
        bd2=np.zeros(n_in),
        bq=np.zeros(n_in, i8),
        qb=np.zeros(n_in, i8),
        arc0=np.full(n_in, -1, i8) if arcs is None else _own(arcs[0], i8),
        arcn=np.zeros(n_in, i8) if arcs is None else _own(arcs[1], i8),
        arcg=np.zeros(n_in, i8),
        ckind=_own(ckind, i8),
        coff=_own(coff, i8),
        cdata=_own(cdata, np.float64),
        cleft=_own(cleft, i8),
        cright=_own(cright, i8),
        cmaxlen2=_own(cmaxlen2, np.float64),
        arcv=np.full(len(ckind), -1, i8),
        regmax=_own(regmax, np.float64),
        hgrid=np.full((1, 1), np.inf) if hgrid is None else _own(hgrid, np.float64),
        hpar=np.zeros(4) if hpar is None else _own(hpar, np.float64),
        par=_own(par, np.float64),
        cnt=cnt,
    )


def grow(st: State, margin=None) -> State:
    """Double the capacities that are nearly full: vertices, triangles, subcurves, each on its
    own (the kernel's tests, with ``margin``); all three when none is, or without ``margin``
    (a caller that needs more room than the margin, e.g. for ball arcs). Slot ids, hence the
    queues' lists, are unchanged."""
    nv, nt, ns = int(st.cnt[NV]), int(st.cnt[NT]), int(st.cnt[NS])
    cap_v, cap_t, cap_s = len(st.xy), len(st.tri), len(st.sa)
    need = (True, True, True) if margin is None else (
        nv + margin >= cap_v, nt + 2 * margin >= cap_t, ns + margin >= cap_s)
    if not any(need):
        need = (True, True, True)
    cap_v, cap_t, cap_s = (2 * c if n else c for c, n in zip((cap_v, cap_t, cap_s), need))
    d = st._asdict()
    fills = {"vtri": -1, "vinc": -1, "tri": None, "nbr": None, "treg": OUTSIDE, "tmax": np.inf,
             "sa": -1, "sb": -1, "sc": -1, "cav": None, "newt": None, "dirty": None,
             "skipped": None}
    if need[0]:
        for k in _VERTEX:
            d[k] = _grown(d[k], cap_v, fills.get(k, 0))
    if need[1]:
        for k in _TRIANGLE:
            d[k] = _grown(d[k], cap_t, fills.get(k, 0))
        for k in ("qe", "qn", "qeb"):  # entries past cnt[QT_BUMP] are never read
            d[k] = _grown(d[k], 2 * cap_t, None)
    if need[2]:
        for k in _SUBCURVE:
            d[k] = _grown(d[k], cap_s, fills.get(k, 0))
        d["inext"] = _grown(st.inext, 2 * cap_s, -1)
    return State(**d)
