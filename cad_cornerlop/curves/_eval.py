"""Numba kernels that evaluate and split packed curves (kinds 0-3); the kernel contract.

A set of curves is packed into three flat arrays (see ``pack_curves``):

- ``kind (nc,) int64``: 0 LINE, 1 ARC, 2 ELLIPSE, 3 NURBS (4 PYTHON has no record);
- ``off (nc+1,) int64``: curve ``i`` owns ``data[off[i]:off[i+1]]``;
- ``data (L,) float64``, one record per curve:

  ======== ==========================================================================
  kind     record
  ======== ==========================================================================
  0 LINE   x0 y0 x1 y1                        P(t) = (1-t) p0 + t p1
  1 ARC    cx cy ux uy vx vy (u ⊥ v, |u|=|v|) P(t) = c + u cos t + v sin t
  2 ELLIPSE cx cy ux uy vx vy                 P(t) = c + u cos t + v sin t
  3 NURBS  p, n, nk, knots[nk], (x y w) * n   rational B-spline, clamped knots, nk = n+p+1
  ======== ==========================================================================

The parameter interval of a (sub)curve is not part of its record: the same record serves
every subcurve, which is what lets the refinement kernel split curves by parameter alone.

Every kernel takes ``(kind, data, o, ...)`` with ``o = off[i]`` and returns scalars, so it
can be called from other ``@njit`` code. Root solves (``split_bisector``, ``split_angle``,
``param_at_distance``) share one bracketing solver (``_solve``): false position with the
Anderson-Bjorck modification, Brent-style minimum steps and a bisection safeguard,
iterated until the bracket cannot shrink in floating point (at most ``_MAX_ITER`` steps).
An invalid bracket gives ``nan`` (``param_at_distance``) or the bisector fallback
(``split_angle``); the Python side turns ``nan`` into an error.
"""

import numpy as np
from .._jit import njit

LINE, ARC, ELLIPSE, NURBS, PYTHON = 0, 1, 2, 3, 4

_MAX_ITER = 400
_EPS = 2.220446049250313e-16

# Root-function modes of _g.
# passed as np.int64(...): numba types a module constant as a literal, and each literal value
# would compile _solve (and _g, and the curve evaluators) once more
_BISECTOR, _ANGLE, _DISTANCE = 0, 1, 2


# --------------------------------------------------------------------------- evaluation
@njit(cache=True)
def _eval_conic(kind, data, o, t):
    """Point and derivative of a LINE, ARC or ELLIPSE record at ``t``: (x, y, dx, dy)."""
    if kind == LINE:
        x0 = data[o]
        y0 = data[o + 1]
        x1 = data[o + 2]
        y1 = data[o + 3]
        return (1.0 - t) * x0 + t * x1, (1.0 - t) * y0 + t * y1, x1 - x0, y1 - y0
    c = np.cos(t)
    s = np.sin(t)
    ux = data[o + 2]
    uy = data[o + 3]
    vx = data[o + 4]
    vy = data[o + 5]
    return (data[o] + ux * c + vx * s, data[o + 1] + uy * c + vy * s,
            -ux * s + vx * c, -uy * s + vy * c)


@njit(cache=True)
def _find_span(data, ko, n, p, t):
    """Knot span ``k`` in [p, n-1] with knots[k] <= t < knots[k+1] (clamped to the domain)."""
    if t >= data[ko + n]:
        return n - 1
    if t <= data[ko + p]:
        return p
    lo = p
    hi = n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t < data[ko + mid]:
            hi = mid
        else:
            lo = mid
    return lo


@njit(cache=True)
def _find_span_left(data, ko, n, p, t):
    """Knot span ``k`` in [p, n-1] with knots[k] < t <= knots[k+1]: the span a parameter at a
    knot ends (``_find_span`` gives the one it starts), for left-sided limits."""
    k = _find_span(data, ko, n, p, t)
    while k > p and t <= data[ko + k]:
        k -= 1
    return k


@njit(cache=True)
def _nurbs_work(data, o):
    """Scratch buffer for ``_eval_nurbs``: 3 (p+1) homogeneous coordinates."""
    return np.empty(3 * (int(data[o]) + 1))


@njit(cache=True, inline="always")
def _nurbs_clamp(data, o, t):
    """``(degree p, pole count n, knot offset ko, t)`` of the spline record at ``data[o:]``,
    with t clamped to its domain ``[knot p, knot n]``."""
    p = int(data[o])
    n = int(data[o + 1])
    ko = o + 3
    if t < data[ko + p]:
        t = data[ko + p]
    elif t > data[ko + n]:
        t = data[ko + n]
    return p, n, ko, t


@njit(cache=True)
def _eval_nurbs(data, o, t, work):
    """De Boor on homogeneous coordinates (w x, w y, w): point and derivative at ``t``.

    At a knot this is the span the knot starts (the right-sided derivative); see
    ``_eval_nurbs_span`` for the evaluation itself.
    """
    p, n, ko, t = _nurbs_clamp(data, o, t)
    return _eval_nurbs_span(data, o, t, _find_span(data, ko, n, p, t), work)


@njit(cache=True)
def _eval_nurbs_span(data, o, t, k, work):
    """Point and derivative at ``t`` of the polynomial piece of knot span ``k``.

    The derivative of the homogeneous curve A(t) comes from the last-but-one de Boor level,
    A'(t) = p (d_k - d_{k-1}) / (u_{k+1} - u_k); then P' = (A'_xy - P A'_w) / A_w.
    """
    p = int(data[o])
    nk = int(data[o + 2])
    ko = o + 3
    pb = ko + nk
    for j in range(p + 1):
        i = pb + 3 * (k - p + j)
        w = data[i + 2]
        work[3 * j] = data[i] * w
        work[3 * j + 1] = data[i + 1] * w
        work[3 * j + 2] = w
    dX = 0.0
    dY = 0.0
    dW = 0.0
    for r in range(1, p + 1):
        if r == p:
            h = p / (data[ko + k + 1] - data[ko + k])
            dX = h * (work[3 * p] - work[3 * p - 3])
            dY = h * (work[3 * p + 1] - work[3 * p - 2])
            dW = h * (work[3 * p + 2] - work[3 * p - 1])
        for j in range(p, r - 1, -1):
            i = k - p + j
            left = data[ko + i]
            alpha = (t - left) / (data[ko + i + p + 1 - r] - left)
            beta = 1.0 - alpha
            q = 3 * j
            work[q] = beta * work[q - 3] + alpha * work[q]
            work[q + 1] = beta * work[q - 2] + alpha * work[q + 1]
            work[q + 2] = beta * work[q - 1] + alpha * work[q + 2]
    W = work[3 * p + 2]
    x = work[3 * p] / W
    y = work[3 * p + 1] / W
    return x, y, (dX - x * dW) / W, (dY - y * dW) / W


@njit(cache=True)
def _work_for(kind, data, o):
    if kind == NURBS:
        return _nurbs_work(data, o)
    return np.empty(1)


@njit(cache=True)
def _eval(kind, data, o, t, work):
    """Point and derivative (x, y, dx, dy) of any packed curve; ``work`` from ``_work_for``."""
    if kind == NURBS:
        return _eval_nurbs(data, o, t, work)
    return _eval_conic(kind, data, o, t)


@njit(cache=True, inline="always")
def _eval_once(kind, data, o, t):
    """:func:`_eval` for one parameter: a spline's scratch made here (none for the others)."""
    if kind == NURBS:
        return _eval_nurbs(data, o, t, _nurbs_work(data, o))
    return _eval_conic(kind, data, o, t)


@njit(cache=True)
def curve_point(kind, data, o, t):
    """The point (x, y) of packed curve ``(kind, data[o:])`` at parameter ``t``."""
    x, y, _, _ = _eval_once(kind, data, o, t)
    return x, y


@njit(cache=True)
def curve_tangent(kind, data, o, t):
    """The derivative dP/dt (dx, dy) of packed curve ``(kind, data[o:])`` at ``t``."""
    _, _, dx, dy = _eval_once(kind, data, o, t)
    return dx, dy


@njit(cache=True)
def curve_tangent_left(kind, data, o, t):
    """The left-sided derivative dP/dt (t -> t^-) of a packed curve: at a knot of a NURBS, the
    derivative of the span that ends there (``curve_tangent`` takes the span that starts there)."""
    if kind == NURBS:
        p, n, ko, t = _nurbs_clamp(data, o, t)
        k = _find_span_left(data, ko, n, p, t)
        _, _, dx, dy = _eval_nurbs_span(data, o, t, k, _nurbs_work(data, o))
    else:
        _, _, dx, dy = _eval_conic(kind, data, o, t)
    return dx, dy


@njit(cache=True)
def curve_points(kind, data, o, ts, derivative):
    """Points (or derivatives when ``derivative``) at every ``ts (k,)``: ``(k, 2) float64``."""
    out = np.empty((ts.shape[0], 2))
    work = _work_for(kind, data, o)
    for i in range(ts.shape[0]):
        x, y, dx, dy = _eval(kind, data, o, ts[i], work)
        put_point(out, i, x, y, dx, dy, derivative)
    return out


@njit(cache=True, inline="always")
def put_point(out, i, x, y, dx, dy, derivative):
    """Row i of ``out (k, 2)``: the derivative (dx, dy) when ``derivative``, else the point."""
    if derivative:
        out[i, 0] = dx
        out[i, 1] = dy
    else:
        out[i, 0] = x
        out[i, 1] = y


# --------------------------------------------------------------------------- root solving
@njit(cache=True)
def _g(kind, data, o, t, work, mode, ax, ay, bx, by):
    """The root function of each split rule at ``t``.

    mode 0 (bisector of chord AB): (P - M).(B - A), M = (A + B) / 2, A = (ax, ay), B = (bx, by);
    mode 1 (angle bisector through z = (bx, by), direction w = (ax, ay)): w x (P - z);
    mode 2 (distance d = bx from Q = (ax, ay)): |P - Q| - d.
    """
    x, y, _, _ = _eval(kind, data, o, t, work)
    if mode == _BISECTOR:
        return ((x - ax) + (x - bx)) * (bx - ax) + ((y - ay) + (y - by)) * (by - ay)
    if mode == _ANGLE:
        return ax * (y - by) - ay * (x - bx)
    return np.hypot(x - ax, y - ay) - bx


@njit(cache=True)
def _solve(kind, data, o, ta, tb, ga, gb, work, mode, ax, ay, bx, by):
    """A root of ``_g`` in the open interval (ta, tb), given g(ta), g(tb) of opposite signs.

    False position with the Anderson-Bjorck scaling of the retained end, a step of at
    least ``tol`` (a few ulps) away from either end so the bracket closes from both sides
    once the estimate has converged (as in Brent's method), and a bisection step whenever
    three steps fail to halve the bracket. Stops when no float lies strictly inside the
    bracket or it is within 2 ulps, or after ``_MAX_ITER`` steps.
    """
    a = ta
    b = tb
    fa = ga  # true residuals at a, b (ga, gb are the scaled ones used for the secant)
    fb = gb
    side = 0
    width_ref = b - a
    steps = 0
    for _ in range(_MAX_ITER):
        mid = a + 0.5 * (b - a)
        scale = max(abs(a), abs(b))
        if mid <= a or mid >= b or b - a <= 2.0 * _EPS * scale:
            break
        steps += 1
        if steps == 3:
            steps = 0
            bisect = b - a > 0.5 * width_ref
            width_ref = b - a
        else:
            bisect = False
        if bisect:
            t = mid
        else:
            t = a - ga * ((b - a) / (gb - ga))
            tol = 2.0 * _EPS * scale
            if t - a < tol:
                t = a + tol
            elif b - t < tol:
                t = b - tol
            if not (t > a and t < b):
                t = mid
        gt = _g(kind, data, o, t, work, mode, ax, ay, bx, by)
        if gt == 0.0:
            return t
        if (gt < 0.0) == (ga < 0.0):
            if side == -1:  # b retained twice: Anderson-Bjorck scaling of g(b)
                m = 1.0 - gt / ga
                gb *= m if m > 0.0 else 0.5
            a = t
            ga = gt
            fa = gt
            side = -1
        else:
            if side == 1:
                m = 1.0 - gt / gb
                ga *= m if m > 0.0 else 0.5
            b = t
            gb = gt
            fb = gt
            side = 1
    # the end with the smaller residual, never an end of the original interval
    if a == ta and b == tb:
        return ta + 0.5 * (tb - ta)
    if a == ta:
        return b
    if b == tb:
        return a
    return a if abs(fa) <= abs(fb) else b


@njit(cache=True)
def split_bisector(kind, data, o, ta, tb):
    """Parameter in (ta, tb) where the curve meets the perpendicular bisector of its chord.

    Paper, Corollaries 1-2: for a curve of total variation < tau this point satisfies
    Assumption 1 with mu = 1 / (1 - tan(tau/2)). Closed form for LINE and ARC (the
    parameter midpoint); a bracketed root solve otherwise, g(ta) < 0 < g(tb).
    """
    if kind == LINE or kind == ARC:
        return ta + 0.5 * (tb - ta)
    work = _work_for(kind, data, o)
    ax, ay, _, _ = _eval(kind, data, o, ta, work)
    bx, by, _, _ = _eval(kind, data, o, tb, work)
    # g(ta) = -|B - A|^2 and g(tb) = |B - A|^2, exactly as _g would round them
    d2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
    if not d2 > 0.0:  # closed (sub)curve: chord of length zero
        return ta + 0.5 * (tb - ta)
    return _solve(kind, data, o, ta, tb, -d2, d2, work, np.int64(_BISECTOR), ax, ay, bx, by)


@njit(cache=True)
def split_angle(kind, data, o, ta, tb, zx, zy):
    """Parameter in (ta, tb) where the curve meets the bisector of angle x z y.

    x = P(ta), y = P(tb), z the encroaching point (paper, Section 6 heuristic). Falls back
    to ``split_bisector`` when the angle is degenerate or the bracket is invalid.
    """
    work = _work_for(kind, data, o)
    x0, y0, _, _ = _eval(kind, data, o, ta, work)
    x1, y1, _, _ = _eval(kind, data, o, tb, work)
    la = np.hypot(x0 - zx, y0 - zy)
    lb = np.hypot(x1 - zx, y1 - zy)
    if not (la > 0.0 and lb > 0.0):
        return split_bisector(kind, data, o, ta, tb)
    if kind == LINE:
        # angle bisector theorem: the bisector divides xy in the ratio |zx| : |zy|
        return ta + (tb - ta) * (la / (la + lb))
    wx = (x0 - zx) / la + (x1 - zx) / lb
    wy = (y0 - zy) / la + (y1 - zy) / lb
    if np.hypot(wx, wy) < 1e-12:  # z on the chord: the angle is pi
        return split_bisector(kind, data, o, ta, tb)
    ga = wx * (y0 - zy) - wy * (x0 - zx)  # _g(ta) and _g(tb) without re-evaluating
    gb = wx * (y1 - zy) - wy * (x1 - zx)
    if not ((ga < 0.0 and gb > 0.0) or (ga > 0.0 and gb < 0.0)):
        return split_bisector(kind, data, o, ta, tb)
    return _solve(kind, data, o, ta, tb, ga, gb, work, np.int64(_ANGLE), wx, wy, zx, zy)


@njit(cache=True)
def param_at_distance(kind, data, o, ta, tb, d, from_start):
    """Parameter t in (ta, tb) with |P(t) - P(ta)| = d (from P(tb) if not ``from_start``).

    The SPLITBALL point (Algorithm 1, step 17). Returns ``nan`` when there is no sign
    change, i.e. when d <= 0 or the chord |P(tb) - P(ta)| does not exceed d.
    """
    work = _work_for(kind, data, o)
    x0, y0, _, _ = _eval(kind, data, o, ta, work)
    x1, y1, _, _ = _eval(kind, data, o, tb, work)
    chord = np.hypot(x1 - x0, y1 - y0)
    if not (d > 0.0 and chord > d and tb > ta):
        return np.nan
    if kind == LINE:
        f = d / chord
        return ta + (tb - ta) * f if from_start else tb - (tb - ta) * f
    if kind == ARC:
        # chord of an arc of angle D on radius r: 2 r sin(D / 2)
        r = np.hypot(data[o + 2], data[o + 3])
        s = d / (2.0 * r)
        if s < 1.0:
            delta = 2.0 * np.arcsin(s)
            if delta < tb - ta:
                return ta + delta if from_start else tb - delta
    if from_start:
        qx, qy = x0, y0
    else:
        qx, qy = x1, y1
    # _g(ta), _g(tb): |P - Q| - d is -d at the anchor and chord - d > 0 at the other end
    ga = -d if from_start else chord - d
    gb = chord - d if from_start else -d
    return _solve(kind, data, o, ta, tb, ga, gb, work, np.int64(_DISTANCE), qx, qy, d, 0.0)


# --------------------------------------------------------------------------- packing
def pack_curves(curves, allow_python=False):
    """Pack curves into the kernel arrays ``(kind (nc,) int64, off (nc+1,) int64, data (L,))``.

    Parameters
    ----------
    curves : sequence of Curve
    allow_python : bool
        If True, a ``PyCurve`` (kind 4) gets an empty record instead of raising; the caller
        must then evaluate it on the Python side.

    Returns
    -------
    kind : (nc,) int64
    off : (nc+1,) int64
        Curve ``i`` owns ``data[off[i]:off[i+1]]``.
    data : (L,) float64
    """
    kinds = np.empty(len(curves), dtype=np.int64)
    off = np.zeros(len(curves) + 1, dtype=np.int64)
    records = []
    for i, c in enumerate(curves):
        if c.kind == PYTHON and allow_python:
            kinds[i] = PYTHON
            rec = np.empty(0)
        else:
            kinds[i], rec = c.packed()
        records.append(rec)
        off[i + 1] = off[i] + rec.shape[0]
    data = np.concatenate(records) if records else np.empty(0)
    return kinds, off, np.ascontiguousarray(data, dtype=np.float64)
