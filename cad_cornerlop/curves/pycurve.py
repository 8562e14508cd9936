"""General curves evaluated in Python (kind 4), e.g. a wrapped OCC ``BRepAdaptor_Curve``.

The numba kernels cannot evaluate these; splits use ``scipy.optimize.brentq`` on the Python
evaluator with the same root functions as ``_eval._g``.
"""

import math

import numpy as np
from scipy.optimize import brentq

from ..errors import GeometryError, InputError
from . import _eval
from .base import Curve, as_param, bisect_presplit, check_mode, check_tau

_EPS = float(np.finfo(float).eps)
_SAMPLES = 256  # tangent samples for the total-variation estimate without tv_bound_fn


def _cross(a, b):
    return float(a[0] * b[1] - a[1] * b[0])


class PyCurve(Curve):
    """A curve given by Python callables, t in [t0, t1].

    Parameters
    ----------
    point_fn : callable
        ``point_fn(t) -> (2,)`` for a float ``t`` (or ``(k,) -> (k, 2)`` if ``vectorized``).
    tangent_fn : callable
        ``tangent_fn(t) -> (2,)``, the derivative dP/dt (same calling convention).
    t0, t1 : float
        Parameter interval, t0 < t1.
    tv_bound_fn : callable, optional
        ``tv_bound_fn(ta, tb) -> float``, a guaranteed upper bound on the total variation over
        [ta, tb]. Without it, ``total_variation`` is an estimate from 256 tangent samples
        (sum of the angles between consecutive ones): exact in the limit, NOT a guaranteed
        bound; provide ``tv_bound_fn`` when one is known.
    vectorized : bool
        Whether ``point_fn`` and ``tangent_fn`` accept arrays.
    breaks : sequence of float, optional
        Parameters inside (t0, t1) where the tangent direction may jump (a kink: OCC's C1
        interval ends). The pre-split cuts the curve there, so each kink is an input point
        that may be lopped; and where a piece ends at a break, its end tangent and its total
        variation are taken from inside the piece, whatever side ``tangent_fn`` reports
        there (OCC's ``D1`` at an interior knot is the right-hand span's).

    Examples
    --------
    >>> import numpy as np
    >>> par = PyCurve(lambda t: np.array([t, t * t]), lambda t: np.array([1.0, 2 * t]), 0.0, 1.0)
    >>> round(par.param_at_distance(0.0, 1.0, 0.5), 12) == round(float(np.sqrt((np.sqrt(2) - 1) / 2)), 12)
    True
    """

    kind = _eval.PYTHON

    def __init__(self, point_fn, tangent_fn, t0, t1, tv_bound_fn=None, vectorized=False, breaks=()):
        if not (callable(point_fn) and callable(tangent_fn)):
            raise InputError("PyCurve: point_fn and tangent_fn must be callables")
        self.point_fn = point_fn
        self.tangent_fn = tangent_fn
        self.tv_bound_fn = tv_bound_fn
        self.vectorized = bool(vectorized)
        self._set_interval(t0, t1)
        b = np.unique(np.asarray(breaks, dtype=np.float64).reshape(-1))
        if not np.isfinite(b).all():
            raise InputError(f"PyCurve: breaks must be finite parameters, got {b.tolist()}")
        self.breaks = b

    def _at_break(self, t):
        """Whether ``t`` is one of the breaks (to 1e-12 of the interval: a piece's end is the
        break's float itself, this allows for a parameter recomputed on the way)."""
        if not len(self.breaks):
            return False
        return bool(np.abs(self.breaks - t).min() <= 1e-12 * (self.t1 - self.t0 + abs(t)))

    def _inside(self, ta, tb):
        """``(ta, tb)`` moved 1e-9 of the interval into it at the ends that are breaks."""
        h = 1e-9 * (tb - ta)
        return (ta + h if self._at_break(ta) else ta), (tb - h if self._at_break(tb) else tb)

    def _call(self, fn, t):
        t = np.asarray(t, dtype=np.float64)
        if t.ndim == 0:
            return np.asarray(fn(float(t)), dtype=np.float64).reshape(2)
        flat = t.reshape(-1)
        if self.vectorized:
            out = np.asarray(fn(flat), dtype=np.float64).reshape(flat.shape[0], 2)
        else:
            out = np.array([np.asarray(fn(float(s)), dtype=np.float64).reshape(2) for s in flat])
            out = out.reshape(flat.shape[0], 2)
        return out.reshape(t.shape + (2,))

    def point(self, t):
        return self._call(self.point_fn, t)

    def tangent(self, t):
        return self._call(self.tangent_fn, t)

    def total_variation(self, ta=None, tb=None):
        ta, tb = self._interval(ta, tb)
        if ta == tb:
            return 0.0
        # at a break the tangent_fn may report the other side's tangent: the piece's variation
        # is taken to 1e-9 of its interval from the break (the turn over that sliver is below
        # the bound's own margin)
        ta, tb = self._inside(ta, tb)
        if self.tv_bound_fn is not None:
            return float(self.tv_bound_fn(ta, tb))
        d = self.tangent(np.linspace(ta, tb, _SAMPLES + 1))
        cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
        dot = np.einsum("ij,ij->i", d[:-1], d[1:])
        return float(np.arctan2(np.abs(cross), dot).sum())

    def sub(self, ta, tb):
        return PyCurve(self.point_fn, self.tangent_fn, ta, tb, self.tv_bound_fn, self.vectorized, self.breaks)

    def presplit(self, tau):
        tau = check_tau(tau)
        return bisect_presplit(self, tau, self.t0, self.t1, self.breaks, 3 if self.is_closed() else 1)

    def end_tangents(self):
        """The generic one-sided limits (:meth:`Curve.end_tangents`); at an end that is a break,
        the limit of the direction from inside the piece: ``tangent_fn`` 1e-6, 1e-8 and 1e-10 of
        the interval in, the last that does not vanish (the direction to about that fraction)."""
        out = super().end_tangents()
        span = self.t1 - self.t0
        for end, t in ((0, self.t0), (1, self.t1)):
            if not self._at_break(t):
                continue
            v = None
            for f in (1e-6, 1e-8, 1e-10):
                w = np.asarray(self.tangent(t - f * span if end else t + f * span), np.float64).reshape(2)
                if not np.hypot(*w) > 0.0:
                    break
                v = w
            if v is None:
                raise GeometryError(f"{self!r}: no tangent direction at t={t!r} (the curve stays at a point)",
                                    location=self.point(t))
            out[end] = v / np.hypot(*v)
        return out

    def bbox(self):
        """Box of a 257-point polyline padded by its longest segment (not a strict bound)."""
        pts = self.polyline(_SAMPLES + 1)
        pad = float(np.hypot(*np.diff(pts, axis=0).T).max())
        lo = pts.min(axis=0) - pad
        hi = pts.max(axis=0) + pad
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    # ----------------------------------------------------------------- splits (brentq)
    def _root(self, g, ta, tb):
        ga, gb = g(ta), g(tb)
        if not ((ga < 0 < gb) or (gb < 0 < ga)):
            return math.nan
        xtol = 4 * _EPS * max(abs(ta), abs(tb), 1e-300)
        return brentq(g, ta, tb, xtol=xtol, rtol=4 * _EPS, maxiter=400)

    def split_param(self, ta, tb, mode="bisector", z=None):
        ta, tb = self._bracket(ta, tb)
        z = check_mode(mode, z)
        a, b = self.point(ta), self.point(tb)
        if z is not None:
            la, lb = np.hypot(*(a - z)), np.hypot(*(b - z))
            if la > 0 and lb > 0:
                w = (a - z) / la + (b - z) / lb
                if np.hypot(*w) >= 1e-12:
                    t = self._root(lambda t: _cross(w, self.point(t) - z), ta, tb)
                    if not math.isnan(t):
                        return t
        t = self._root(lambda t: float((2 * self.point(t) - a - b) @ (b - a)), ta, tb)
        return ta + 0.5 * (tb - ta) if math.isnan(t) else t

    def param_at_distance(self, ta, tb, d, from_start=True):
        ta, tb = self._bracket(ta, tb)
        d = as_param(d, "d")
        q = self.point(ta if from_start else tb)
        chord = float(np.hypot(*(self.point(tb) - self.point(ta))))
        t = math.nan
        if d > 0 and chord > d:
            t = self._root(lambda t: float(np.hypot(*(self.point(t) - q)) - d), ta, tb)
        if math.isnan(t):
            raise GeometryError(
                f"{self!r}: no point at distance d={d!r} from the {'start' if from_start else 'end'} "
                f"on [{ta!r}, {tb!r}]: the chord {chord!r} must exceed d > 0", location=q)
        return t
