"""Elliptic arcs (kind 2): P(t) = c + u cos t + v sin t, u and v conjugate semi-diameters.

The tangent angle has a closed form. Rotating the parameter by alpha (tan 2 alpha =
2 u.v / (u.u - v.v)) turns u, v into perpendicular semi-axes u', v' of lengths a, b:
P = c + u' cos s + v' sin s, s = t - alpha. In the frame (u'/a, v'/b) the tangent
(-a sin s, b cos s) is (b cos s, a sin s) turned by 90 degrees, whose continuous angle is

    F(s) = s + atan2((a - b) sin s cos s, b cos^2 s + a sin^2 s)

(the denominator is positive, so no branch cut). F is increasing, the total variation over
[ta, tb] is F(tb - alpha) - F(ta - alpha), and F^-1 is the same formula with a, b swapped.
"""

import math

import numpy as np

from ..errors import GeometryError
from . import _eval
from .arc import _Conic
from .base import check_tau

_EPS = float(np.finfo(float).eps)


def _turn(s, a, b):
    """F(s): continuous tangent angle (minus pi/2) of (a cos s, b sin s) in its own frame."""
    cs = np.cos(s)
    sn = np.sin(s)
    return s + np.arctan2((a - b) * sn * cs, b * cs * cs + a * sn * sn)


class EllipseArc(_Conic):
    """Elliptic arc P(t) = c + u cos t + v sin t, t in [t0, t1].

    Parameters
    ----------
    center : array_like (2,)
    u, v : array_like (2,)
        Semi-axis vectors (OCC: major radius times XAxis, minor radius times YAxis); any
        two independent conjugate semi-diameters are accepted.
    t0, t1 : float
        Parameter interval, t0 < t1.

    Examples
    --------
    >>> import math
    >>> e = EllipseArc((0.0, 0.0), (3.0, 0.0), (0.0, 1.0), 0.0, math.pi)
    >>> round(e.total_variation(), 12) == round(math.pi, 12)
    True
    """

    kind = _eval.ELLIPSE

    def __init__(self, center, u, v, t0, t1):
        self._set_frame(center, u, v, t0, t1)
        u, v = self.u, self.v
        uu, vv, uv = float(u @ u), float(v @ v), float(u @ v)
        cross = float(u[0] * v[1] - u[1] * v[0])
        if not abs(cross) > 1e-12 * (uu + vv):
            raise GeometryError(
                f"EllipseArc: degenerate frame u={tuple(map(float, u))}, v={tuple(map(float, v))} (u, v parallel or zero)",
                location=self.center,
            )
        alpha = 0.5 * math.atan2(2.0 * uv, uu - vv)
        ca, sa = math.cos(alpha), math.sin(alpha)
        self._alpha = alpha
        self._a = math.hypot(*(u * ca + v * sa))
        self._b = math.hypot(*(-u * sa + v * ca))

    def total_variation(self, ta=None, tb=None):
        ta, tb = self._interval(ta, tb)
        tv = float(_turn(tb - self._alpha, self._a, self._b) - _turn(ta - self._alpha, self._a, self._b))
        return max(tv, 0.0) * (1 + 8 * _EPS)  # rounding margin: never an underestimate

    def sub(self, ta, tb):
        return EllipseArc(self.center, self.u, self.v, ta, tb)

    def presplit(self, tau):
        tau = check_tau(tau)
        a, b, al = self._a, self._b, self._alpha
        f0 = float(_turn(self.t0 - al, a, b))
        f1 = float(_turn(self.t1 - al, a, b))
        n = max(math.ceil((f1 - f0) / tau), 3 if self.is_closed() else 1)
        while True:  # equal turning per piece; one more piece if rounding pushed one over tau
            phi = f0 + (f1 - f0) * (np.arange(1, n) / n)
            cuts = _turn(phi, b, a) + al  # F^-1: the same formula with a and b swapped
            ends = np.concatenate([[self.t0], cuts, [self.t1]])
            if all(self.total_variation(s, t) <= tau for s, t in zip(ends[:-1], ends[1:])):
                return cuts
            n += 1

    def __repr__(self):
        return (f"EllipseArc({tuple(map(float, self.center))}, {tuple(map(float, self.u))}, {tuple(map(float, self.v))}, "
                f"t0={self.t0!r}, t1={self.t1!r})")
