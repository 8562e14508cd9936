"""Rational B-splines (kind 3) with clamped knot vectors, and Bezier curves as a special case.

Evaluation is de Boor's algorithm on homogeneous coordinates (``_eval._eval_nurbs``); the
total-variation bound comes from the control vectors of the hodograph (``_tv``).
"""

import numpy as np

from ..errors import GeometryError, InputError
from . import _eval
from ._tv import nurbs_end_tangent, nurbs_tv_bound
from .base import PackedCurve, as_param, bisect_presplit, check_tau

_MARGIN = 1e-12  # relative rounding margin on the total-variation bound
_TURN = 1e-9  # one-sided tangents at a knot further apart than this (rad): a corner knot


def _validate(poles, knots, degree, weights):
    poles = np.array(poles, dtype=np.float64)
    if poles.ndim != 2 or poles.shape[1] != 2 or not np.all(np.isfinite(poles)):
        raise InputError(f"Nurbs: poles must be a finite (n, 2) array, got shape {poles.shape}")
    n = poles.shape[0]
    if int(degree) != degree or degree < 1:
        raise InputError(f"Nurbs: degree must be an integer >= 1, got {degree!r}")
    p = int(degree)
    if n < p + 1:
        raise InputError(f"Nurbs: degree {p} needs at least {p + 1} poles, got {n}")
    knots = np.array(knots, dtype=np.float64).reshape(-1)
    if knots.shape[0] != n + p + 1:
        raise InputError(
            f"Nurbs: {n} poles of degree {p} need a full knot vector of {n + p + 1} knots "
            f"(expand OCC knots by their multiplicities), got {knots.shape[0]}")
    if not np.all(np.isfinite(knots)) or np.any(np.diff(knots) < 0):
        raise InputError(f"Nurbs: knots must be finite and non-decreasing, got {knots.tolist()}")
    if np.any(knots[: p + 1] != knots[0]) or np.any(knots[n:] != knots[-1]):
        raise InputError(
            f"Nurbs: only clamped knot vectors are accepted (first and last knots repeated "
            f"degree+1 = {p + 1} times), got {knots.tolist()}; unperiodize periodic B-splines first")
    if not knots[p] < knots[n]:
        raise InputError(f"Nurbs: empty parameter domain, knots {knots.tolist()}")
    inner, counts = np.unique(knots[p + 1 : n], return_counts=True)
    if np.any(counts > p):
        raise InputError(
            f"Nurbs: interior knot {inner[counts > p][0]!r} has multiplicity "
            f"{counts[counts > p][0]} > degree {p} (the curve would be discontinuous)")
    if weights is None:
        w = np.ones(n)
    else:
        w = np.array(weights, dtype=np.float64).reshape(-1)
        if w.shape[0] != n or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise InputError(f"Nurbs: need {n} finite positive weights, got {np.asarray(weights).tolist()}")
    return poles, knots, p, w


class Nurbs(PackedCurve):
    """Rational B-spline curve with a clamped knot vector.

    Parameters
    ----------
    poles : array_like (n, 2)
        Control points.
    knots : array_like (n + degree + 1,)
        Full, non-decreasing, clamped knot vector (interior multiplicity <= degree).
    degree : int, >= 1
    weights : array_like (n,) of positive floats, or None for a polynomial spline.
    t0, t1 : float, optional
        Parameter interval inside [knots[degree], knots[n]] (default: all of it).

    Examples
    --------
    >>> q = Nurbs([(1, 0), (1, 1), (0, 1)], [0, 0, 0, 1, 1, 1], 2, weights=[1, 2 ** -0.5, 1])
    >>> bool(abs(np.hypot(*q.point(0.3)) - 1) < 1e-15)   # a quarter of the unit circle
    True
    """

    kind = _eval.NURBS

    def __init__(self, poles, knots, degree, weights=None, t0=None, t1=None):
        self.poles, self.knots, self.degree, self.weights = _validate(poles, knots, degree, weights)
        self.rational = weights is not None
        n, p = self.poles.shape[0], self.degree
        lo, hi = self.knots[p], self.knots[n]
        t0 = lo if t0 is None else as_param(t0, "t0")
        t1 = hi if t1 is None else as_param(t1, "t1")
        if t0 < lo or t1 > hi:
            raise InputError(f"Nurbs: interval [{t0!r}, {t1!r}] outside the knot domain [{lo!r}, {hi!r}]")
        self._set_interval(t0, t1)
        pw = np.column_stack([self.poles, self.weights]).reshape(-1)
        self._record = np.concatenate([[p, n, self.knots.shape[0]], self.knots, pw])

    def total_variation(self, ta=None, tb=None):
        ta, tb = self._interval(ta, tb)
        return nurbs_tv_bound(self._record, 0, ta, tb) * (1 + _MARGIN)

    def sub(self, ta, tb):
        return Nurbs(self.poles, self.knots, self.degree, self.weights if self.rational else None, ta, tb)

    def corner_knots(self):
        """Knots inside (t0, t1) where the tangent direction may jump: the C0 knots, and the
        knots of lower multiplicity where the derivative vanishes and the one-sided directions
        differ (a repeated pole: the curve is C1 as a function of t, not as a curve)."""
        n, p = self.poles.shape[0], self.degree
        inner, counts = np.unique(self.knots[p + 1 : n], return_counts=True)
        live = (inner > self.t0) & (inner < self.t1)
        out = [u for u, m in zip(inner[live], counts[live]) if m >= p or self._turns_at(u)]
        return np.array(out, dtype=np.float64)

    def _turns_at(self, u):
        a = nurbs_end_tangent(self._record, 0, u, True)
        b = nurbs_end_tangent(self._record, 0, u, False)
        turn = np.arctan2(abs(a[0] * b[1] - a[1] * b[0]), a[0] * b[0] + a[1] * b[1])
        return not turn <= _TURN  # nan (a span that is a point) counts as a turn

    def end_tangents(self):
        """The one-sided unit tangents at t0 and t1 from the hodograph's control vectors (a
        vanishing derivative's root divided out): see ``_tv.nurbs_end_tangent``."""
        out = np.array([nurbs_end_tangent(self._record, 0, self.t0, False),
                        nurbs_end_tangent(self._record, 0, self.t1, True)])
        if not np.isfinite(out).all():
            end = int(not np.isfinite(out[0]).all())
            t = self.t1 if end else self.t0
            raise GeometryError(f"{self!r}: no tangent direction at t={t!r} (a knot span there is a point)",
                                location=self.point(t))
        return out

    def presplit(self, tau):
        tau = check_tau(tau)
        return bisect_presplit(self, tau, self.t0, self.t1, self.corner_knots(), 3 if self.is_closed() else 1)

    def bbox(self):
        """Box of the poles whose basis functions are non-zero on [t0, t1] (control hull)."""
        n, p, u = self.poles.shape[0], self.degree, self.knots
        i = np.arange(n)
        live = (u[i] < self.t1) & (u[i + p + 1] > self.t0)
        lo = self.poles[live].min(axis=0)
        hi = self.poles[live].max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def __repr__(self):
        return (f"{type(self).__name__}(degree={self.degree}, n_poles={self.poles.shape[0]}, "
                f"rational={self.rational}, t0={self.t0!r}, t1={self.t1!r})")


class Bezier(Nurbs):
    """Bezier curve of any degree (``len(poles) - 1``), t in [0, 1]: a clamped Nurbs.

    Examples
    --------
    >>> b = Bezier([(0, 0), (1, 2), (2, 0)])
    >>> b.point(0.5).tolist()
    [1.0, 1.0]
    """

    def __init__(self, poles, weights=None, t0=0.0, t1=1.0):
        m = len(poles) - 1
        if m < 1:
            raise InputError(f"Bezier: need at least 2 poles, got {len(poles)}")
        super().__init__(poles, [0.0] * (m + 1) + [1.0] * (m + 1), m, weights, t0, t1)
