"""Straight segments (kind 0): P(t) = (1 - t) p0 + t p1, t in [0, 1]."""

import numpy as np

from ..errors import GeometryError
from . import _eval
from .base import PackedCurve, as_point, check_tau


class Line(PackedCurve):
    """The segment from ``p0`` to ``p1``, parameter t in [t0, t1] (default [0, 1]).

    Parameters
    ----------
    p0, p1 : array_like (2,)
        The points at t = 0 and t = 1; they must differ.
    t0, t1 : float
        The parameter interval (a subsegment keeps p0, p1 and narrows [t0, t1]).

    Examples
    --------
    >>> seg = Line((0.0, 0.0), (2.0, 0.0))
    >>> seg.point(0.25).tolist(), seg.total_variation()
    ([0.5, 0.0], 0.0)
    """

    kind = _eval.LINE

    def __init__(self, p0, p1, t0=0.0, t1=1.0):
        self.p0 = as_point(p0, "p0")
        self.p1 = as_point(p1, "p1")
        if np.array_equal(self.p0, self.p1):
            raise GeometryError(f"Line: zero-length segment at {tuple(map(float, self.p0))}", location=self.p0)
        self._set_interval(t0, t1)
        self._record = np.concatenate([self.p0, self.p1])

    def total_variation(self, ta=None, tb=None):
        self._interval(ta, tb)
        return 0.0

    def sub(self, ta, tb):
        return Line(self.p0, self.p1, ta, tb)

    def presplit(self, tau):
        check_tau(tau)
        return np.empty(0)

    def is_closed(self):
        return False

    def bbox(self):
        a, b = self.start, self.end
        return (float(min(a[0], b[0])), float(min(a[1], b[1])),
                float(max(a[0], b[0])), float(max(a[1], b[1])))

    def __repr__(self):
        return f"Line({tuple(map(float, self.p0))}, {tuple(map(float, self.p1))}, t0={self.t0!r}, t1={self.t1!r})"
