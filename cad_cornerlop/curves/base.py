"""The curve protocol: geometry plus a parameter interval [t0, t1], t0 < t1.

``Curve`` is the abstract protocol every curve follows; ``PackedCurve`` implements it for
the kinds the numba kernels understand (0-3) by calling those kernels on the curve's own
packed record, so a Python call and the refinement kernel agree bit for bit.
"""

import math

import numpy as np

from ..errors import GeometryError, InputError
from . import _eval

#: Relative size below which a curve's chord counts as zero: the curve is closed.
CLOSED_RTOL = 1e-9


def as_point(p, name):
    """``p`` as a finite (2,) float64 point, or InputError naming ``name``."""
    a = np.asarray(p, dtype=np.float64).reshape(-1)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be a finite 2D point, got {p!r}")
    return a


def as_param(t, name):
    """``t`` as a finite float, or InputError naming ``name``."""
    try:
        v = float(t)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a real number, got {t!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{name} must be finite, got {t!r}")
    return v


class Curve:
    """Abstract curve: ``point(t)`` for ``t`` in ``[t0, t1]``.

    Attributes
    ----------
    kind : int
        0 LINE, 1 ARC, 2 ELLIPSE, 3 NURBS, 4 PYTHON.
    t0, t1 : float
        The parameter interval, ``t0 < t1``.
    """

    kind = -1

    def _set_interval(self, t0, t1):
        t0 = as_param(t0, "t0")
        t1 = as_param(t1, "t1")
        if not t0 < t1:
            raise InputError(f"{type(self).__name__}: need t0 < t1, got t0={t0!r}, t1={t1!r}")
        self.t0 = t0
        self.t1 = t1

    # ----------------------------------------------------------------- to implement
    def point(self, t):
        """Point(s) at ``t``: scalar -> (2,), array (k,) -> (k, 2)."""
        raise NotImplementedError

    def tangent(self, t):
        """Derivative dP/dt at ``t``: scalar -> (2,), array (k,) -> (k, 2).

        One-sided where the derivative jumps (a knot): the curve's own limit at its ends
        (from the left at ``t1``, from the right at ``t0``), the right-sided one inside.
        """
        raise NotImplementedError

    def total_variation(self, ta=None, tb=None):
        """Integral of |d theta| of the tangent angle over [ta, tb] (paper, Definition 4).

        Exact for lines and circular arcs, a guaranteed upper bound otherwise.
        """
        raise NotImplementedError

    def sub(self, ta, tb):
        """The same geometry on the sub-interval [ta, tb] (a new curve)."""
        raise NotImplementedError

    def split_param(self, ta, tb, mode="bisector", z=None):
        """Split parameter in (ta, tb): the curve meets the perpendicular bisector of
        the chord P(ta)P(tb) (``mode="bisector"``, paper Corollaries 1-2) or the bisector
        of angle x z y (``mode="angle"``, x = P(ta), y = P(tb)).
        """
        raise NotImplementedError

    def param_at_distance(self, ta, tb, d, from_start=True):
        """Parameter t in (ta, tb) with |P(t) - P(ta)| = d (from P(tb) if not ``from_start``)."""
        raise NotImplementedError

    def packed(self):
        """``(kind, record (L,) float64)`` for the numba kernels (see ``curves/_eval.py``)."""
        raise InputError(f"{type(self).__name__} (kind {self.kind}) has no packed form")

    def bbox(self):
        """A guaranteed enclosing box ``(xmin, ymin, xmax, ymax)`` of the curve on [t0, t1]."""
        raise NotImplementedError

    # ----------------------------------------------------------------- shared
    @property
    def start(self):
        """(2,) point at t0."""
        return self.point(self.t0)

    @property
    def end(self):
        """(2,) point at t1."""
        return self.point(self.t1)

    def end_tangents(self):
        """``(2, 2) float64``: the unit tangent directions (of increasing t) at the ends, the
        curve's own one-sided limits: row 0 as t -> t0 from above, row 1 as t -> t1 from below.

        Where the derivative vanishes (a repeated end pole) the direction is the limit of
        P'/|P'| there; this generic version takes P' ever nearer the end inside the curve, at
        1e-4 ... 1e-10 of the interval (the direction to about that fraction at a simple root).
        """
        span = self.t1 - self.t0
        d = np.asarray(self.tangent(np.array([self.t0, self.t1])), dtype=np.float64).reshape(2, 2)
        tiny = 1e-13 * (np.abs(np.array([self.start, self.end])).max() + 1.0) / span
        out = np.empty((2, 2))
        for end in (0, 1):
            v = d[end]
            if not np.hypot(*v) > tiny:  # vanishing derivative: its direction just inside
                for f in (1e-4, 1e-6, 1e-8, 1e-10):
                    w = np.asarray(self.tangent(self.t1 - f * span if end else self.t0 + f * span),
                                   dtype=np.float64).reshape(2)
                    if not np.hypot(*w) > tiny:
                        break
                    v = w
            n = float(np.hypot(*v))
            if not n > tiny:
                t = self.t1 if end else self.t0
                raise GeometryError(f"{self!r}: no tangent direction at t={t!r} (the curve stays at a point)",
                                    location=self.point(t))
            out[end] = v / n
        return out

    def chord(self):
        """``|end - start|``."""
        return float(np.hypot(*(self.end - self.start)))

    def polyline(self, n=64):
        """``(n, 2)`` points at ``n`` equally spaced parameters of [t0, t1]."""
        n = int(n)
        if n < 2:
            raise InputError(f"polyline needs n >= 2 points, got {n}")
        return self.point(np.linspace(self.t0, self.t1, n))

    def is_closed(self):
        """True if start and end coincide (relative to the curve's size)."""
        box = self.bbox()
        size = max(box[2] - box[0], box[3] - box[1])
        return self.chord() <= CLOSED_RTOL * size

    def presplit(self, tau):
        """Sorted interior parameters that cut the curve into pieces of total variation <= tau.

        A closed curve is always cut into at least 3 pieces, so that no piece is closed.
        """
        tau = check_tau(tau)
        return bisect_presplit(self, tau, self.t0, self.t1, (), 3 if self.is_closed() else 1)

    def _interval(self, ta, tb):
        ta = self.t0 if ta is None else as_param(ta, "ta")
        tb = self.t1 if tb is None else as_param(tb, "tb")
        if ta > tb:
            raise InputError(f"{type(self).__name__}: need ta <= tb, got ta={ta!r}, tb={tb!r}")
        return ta, tb

    def _bracket(self, ta, tb):
        ta = as_param(ta, "ta")
        tb = as_param(tb, "tb")
        if not ta < tb:
            raise InputError(f"{type(self).__name__}: need ta < tb, got ta={ta!r}, tb={tb!r}")
        return ta, tb

    def __repr__(self):
        return f"{type(self).__name__}(t0={self.t0!r}, t1={self.t1!r})"


def check_tau(tau):
    tau = as_param(tau, "tau")
    if not tau > 0.0:
        raise InputError(f"presplit needs tau > 0, got {tau!r}")
    return tau


def check_mode(mode, z):
    if mode == "bisector":
        return None
    if mode == "angle":
        if z is None:
            raise InputError('split_param(mode="angle") needs the encroaching point z')
        return as_point(z, "z")
    raise InputError(f'split_param mode must be "bisector" or "angle", got {mode!r}')


def bisect_presplit(curve, tau, ta, tb, breaks=(), min_pieces=1, max_pieces=100000):
    """Cuts of [ta, tb] so every piece has ``curve.total_variation <= tau``.

    Starts from the pieces between ``breaks`` (e.g. C0 knots), bisects the longest pieces
    until there are ``min_pieces``, then bisects any piece over ``tau`` in parameter.
    Raises GeometryError when a piece cannot be brought under ``tau`` (a cusp or a corner
    sharper than tau inside the curve).
    """
    cuts = sorted({ta, tb, *[float(b) for b in breaks if ta < b < tb]})
    pieces = list(zip(cuts[:-1], cuts[1:]))
    while len(pieces) < min_pieces:
        i = max(range(len(pieces)), key=lambda j: pieces[j][1] - pieces[j][0])
        a, b = pieces[i]
        m = a + 0.5 * (b - a)
        pieces[i : i + 1] = [(a, m), (m, b)]
    tiny = 1e-10 * (tb - ta)
    out = []
    stack = pieces[::-1]
    while stack:
        a, b = stack.pop()
        if curve.total_variation(a, b) <= tau:
            out.append(a)
            continue
        if len(out) + len(stack) > max_pieces:
            raise GeometryError(
                f"{curve!r}: more than {max_pieces} pieces needed for tau={tau:g}; tau is too small")
        if b - a <= tiny:
            where = curve.point(a + 0.5 * (b - a))
            raise GeometryError(
                f"{curve!r}: the tangent turns by more than tau={tau:g} within [{a!r}, {b!r}] "
                "(a cusp or a sharp corner inside the curve); split the curve there",
                location=where,
            )
        m = a + 0.5 * (b - a)
        stack.append((m, b))
        stack.append((a, m))
    return np.array(sorted(out)[1:], dtype=np.float64)


def _shape_out(t, pts):
    return pts[0] if t.ndim == 0 else pts.reshape(t.shape + (2,))


class PackedCurve(Curve):
    """A curve of kind 0-3, evaluated and split by the numba kernels on ``self._record``."""

    _record = None

    def packed(self):
        return self.kind, self._record.copy()

    def point(self, t):
        t = np.asarray(t, dtype=np.float64)
        return _shape_out(t, _eval.curve_points(self.kind, self._record, 0, t.reshape(-1), False))

    def tangent(self, t):
        t = np.asarray(t, dtype=np.float64)
        flat = t.reshape(-1)
        d = _eval.curve_points(self.kind, self._record, 0, flat, True)
        at_end = flat == self.t1
        if at_end.any():  # the curve's own (left-sided) limit at t1, e.g. at a C0 knot
            d[at_end] = _eval.curve_tangent_left(self.kind, self._record, 0, self.t1)
        return _shape_out(t, d)

    def split_param(self, ta, tb, mode="bisector", z=None):
        ta, tb = self._bracket(ta, tb)
        z = check_mode(mode, z)
        if z is None:
            return _eval.split_bisector(self.kind, self._record, 0, ta, tb)
        return _eval.split_angle(self.kind, self._record, 0, ta, tb, z[0], z[1])

    def param_at_distance(self, ta, tb, d, from_start=True):
        ta, tb = self._bracket(ta, tb)
        d = as_param(d, "d")
        t = _eval.param_at_distance(self.kind, self._record, 0, ta, tb, d, bool(from_start))
        if math.isnan(t):
            raise GeometryError(
                f"{self!r}: no point at distance d={d!r} from P({ta if from_start else tb!r}) "
                f"on [{ta!r}, {tb!r}]: the chord {self._chord(ta, tb)!r} must exceed d > 0",
                location=self.point(ta if from_start else tb),
            )
        return t

    def end_tangents(self):
        # lines, arcs and ellipses: P' never vanishes, and is the same from either side
        d = _eval.curve_points(self.kind, self._record, 0, np.array([self.t0, self.t1]), True)
        n = np.hypot(d[:, 0], d[:, 1])
        if not (n > 0.0).all():
            return super().end_tangents()
        return d / n[:, None]

    def _chord(self, ta, tb):
        return float(np.hypot(*(self.point(tb) - self.point(ta))))
