"""Circular arcs (kind 1): P(t) = c + u cos t + v sin t with u ⊥ v, |u| = |v| = r."""

import math

import numpy as np

from ..errors import GeometryError
from . import _eval
from .base import PackedCurve, as_param, as_point, check_tau

#: Relative tolerance for "u ⊥ v and |u| = |v|" in ``CircleArc.from_frame``.
FRAME_RTOL = 1e-9


def conic_bbox(c, u, v, t0, t1):
    """Enclosing box of c + u cos t + v sin t over [t0, t1]: endpoints and axis extremes."""
    ts = [t0, t1]
    for k in range(2):  # x (k = 0) and y (k = 1) extremes at t* + j pi
        ts0 = math.atan2(v[k], u[k])
        j0 = math.ceil((t0 - ts0) / math.pi)
        j1 = math.floor((t1 - ts0) / math.pi)
        ts.extend(ts0 + j * math.pi for j in range(j0, j1 + 1))
    ts = np.clip(np.array(ts), t0, t1)
    pts = c + np.outer(np.cos(ts), u) + np.outer(np.sin(ts), v)
    pad = 8 * np.finfo(float).eps * (np.abs(c).max() + np.hypot(*u) + np.hypot(*v))
    lo = pts.min(axis=0) - pad
    hi = pts.max(axis=0) + pad
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


#: Axis extremes per coordinate an arc of at most 2 pi can have (the columns of conic_bboxes)
_MAX_EXTREMES = 3


def conic_bboxes(c, u, v, t0, t1):
    """``(m, 4)``: :func:`conic_bbox` of m conics at once (``c, u, v (m, 2)``, ``t0, t1 (m,)``),
    the same numbers: the same candidate parameters (a conic with fewer axis extremes repeats
    ``t0``), evaluated and padded by the same operations."""
    c, u, v = (np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in (c, u, v))
    t0, t1 = (np.asarray(a, dtype=np.float64).reshape(-1) for a in (t0, t1))
    cols, njs = [t0, t1], []
    for k in range(2):
        # math.atan2, as conic_bbox: numpy's arctan2 may take a SIMD path that differs from
        # the C library's in the last bit
        ts0 = np.array([math.atan2(a, b) for a, b in zip(v[:, k].tolist(), u[:, k].tolist())])
        j0 = np.ceil((t0 - ts0) / math.pi)
        j1 = np.floor((t1 - ts0) / math.pi)
        nj = np.maximum(j1 - j0 + 1, 0)
        njs.append(nj)
        for i in range(int(min(nj.max(initial=0), _MAX_EXTREMES))):
            cols.append(np.where(i < nj, ts0 + (j0 + i) * math.pi, t0))
    ts = np.clip(np.stack(cols, axis=1), t0[:, None], t1[:, None])
    cs, sn = np.cos(ts), np.sin(ts)
    out = np.empty((len(t0), 4))
    pad = 8 * np.finfo(float).eps * (np.abs(c).max(axis=1) + np.hypot(u[:, 0], u[:, 1]) + np.hypot(v[:, 0], v[:, 1]))
    for k in range(2):
        pts = c[:, k:k + 1] + cs * u[:, k:k + 1] + sn * v[:, k:k + 1]
        out[:, k] = pts.min(axis=1) - pad
        out[:, k + 2] = pts.max(axis=1) + pad
    # arcs turning more than 2 pi (hand-made ones: a CAD edge cannot) have more extremes than
    # the table holds: one by one, rather than a table as wide as the longest arc
    for i in np.flatnonzero(np.maximum(njs[0], njs[1]) > _MAX_EXTREMES):
        out[i] = conic_bbox(c[i], u[i], v[i], float(t0[i]), float(t1[i]))
    return out


def fill_bboxes(curves):
    """Compute the boxes of the conic arcs among ``curves`` that have none yet, in bulk
    (:func:`conic_bboxes`), and keep them as each would its own :meth:`_Conic.bbox`."""
    todo = [x for x in curves if isinstance(x, _Conic) and x._bbox is None and type(x).bbox is _Conic.bbox]
    if not todo:
        return
    box = conic_bboxes(np.array([x.center for x in todo]), np.array([x.u for x in todo]),
                       np.array([x.v for x in todo]), np.array([x.t0 for x in todo]),
                       np.array([x.t1 for x in todo]))
    for x, b in zip(todo, box.tolist()):
        x._bbox = tuple(b)


class _Conic(PackedCurve):
    """Shared by circular and elliptic arcs: record cx cy ux uy vx vy."""

    def _set_frame(self, center, u, v, t0, t1):
        self.center = as_point(center, "center")
        self.u = as_point(u, "u")
        self.v = as_point(v, "v")
        self._set_interval(t0, t1)
        self._record = np.concatenate([self.center, self.u, self.v])

    _bbox = None

    def bbox(self):
        if self._bbox is None:  # asked twice per curve when a complex is built: kept
            self._bbox = conic_bbox(self.center, self.u, self.v, self.t0, self.t1)
        return self._bbox

    def is_closed(self):
        return self.t1 - self.t0 >= 2 * math.pi * (1 - 1e-12)


class CircleArc(_Conic):
    """Circular arc P(t) = c + r (cos t, sin t) (``ccw``) or c + r (cos t, -sin t), t in [t0, t1].

    Parameters
    ----------
    center : array_like (2,)
    radius : float, > 0
    t0, t1 : float
        Parameter interval, t0 < t1; t1 - t0 = 2 pi is the full circle.
    ccw : bool
        Counter-clockwise as t increases (default) or clockwise.

    Examples
    --------
    >>> import math
    >>> quarter = CircleArc((0.0, 0.0), 2.0, 0.0, math.pi / 2)
    >>> quarter.end.round(12).tolist(), quarter.total_variation() == math.pi / 2
    ([0.0, 2.0], True)
    """

    kind = _eval.ARC

    def __init__(self, center, radius, t0, t1, ccw=True):
        r = as_param(radius, "radius")
        if not r > 0.0:
            raise GeometryError(f"CircleArc: radius must be > 0, got {radius!r}", location=center)
        self.radius = r
        self.ccw = bool(ccw)
        self._set_frame(center, (r, 0.0), (0.0, r if ccw else -r), t0, t1)

    @classmethod
    def from_frame(cls, center, u, v, t0, t1):
        """Arc P(t) = c + u cos t + v sin t with u ⊥ v, |u| = |v| (an OCC circle's frame).

        Raises GeometryError if u and v are not perpendicular of equal length (use
        ``EllipseArc`` for a general frame).
        """
        self = cls.__new__(cls)
        self._set_frame(center, u, v, t0, t1)
        ru = math.hypot(*self.u)
        rv = math.hypot(*self.v)
        if not (ru > 0.0 and rv > 0.0):
            raise GeometryError("CircleArc.from_frame: zero frame vector", location=self.center)
        if abs(ru - rv) > FRAME_RTOL * ru or abs(float(self.u @ self.v)) > FRAME_RTOL * ru * rv:
            raise GeometryError(
                f"CircleArc.from_frame: u={tuple(map(float, self.u))}, v={tuple(map(float, self.v))} are not perpendicular "
                "and of equal length; use EllipseArc",
                location=self.center,
            )
        self.radius = ru
        self.ccw = bool(self.u[0] * self.v[1] - self.u[1] * self.v[0] > 0)
        return self

    @classmethod
    def from_frames(cls, c, u, v, t0, t1):
        """``[CircleArc.from_frame(c[i], u[i], v[i], t0[i], t1[i]) for i ...]`` (``c, u, v
        (m, 2)``, ``t0, t1 (m,)``) at a fraction of the cost: the same arcs, the same checks
        (any arc that fails one is made by ``from_frame``, which raises its error)."""
        c, u, v = (np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in (c, u, v))
        rec = np.concatenate([c, u, v], axis=1)
        t0 = np.asarray(t0, dtype=np.float64).reshape(-1)
        t1 = np.asarray(t1, dtype=np.float64).reshape(-1)
        fine = np.isfinite(rec).all(axis=1) & np.isfinite(t0) & np.isfinite(t1) & (t0 < t1)
        out = []
        for i, (ux, uy, vx, vy), a, b in zip(range(len(rec)), rec[:, 2:].tolist(), t0.tolist(), t1.tolist()):
            ru, rv = math.hypot(ux, uy), math.hypot(vx, vy)
            if not (fine[i] and ru > 0.0 and rv > 0.0 and not abs(ru - rv) > FRAME_RTOL * ru
                    and not abs(float(u[i] @ v[i])) > FRAME_RTOL * ru * rv):
                out.append(cls.from_frame(c[i], u[i], v[i], a, b))  # raises the error
                continue
            self = cls.__new__(cls)
            self.center, self.u, self.v, self._record = c[i], u[i], v[i], rec[i]
            self.t0, self.t1, self.radius, self.ccw = a, b, ru, ux * vy - uy * vx > 0
            out.append(self)
        return out

    def total_variation(self, ta=None, tb=None):
        ta, tb = self._interval(ta, tb)
        return tb - ta

    def sub(self, ta, tb):
        # the same circle: its frame was checked when it was made, and its arrays are never
        # written, so the piece shares them (the tau pre-split makes one piece per 0.5 rad)
        out = CircleArc.__new__(CircleArc)
        out.center, out.u, out.v, out._record = self.center, self.u, self.v, self._record
        out.radius, out.ccw = self.radius, self.ccw
        out._set_interval(ta, tb)
        return out

    def pieces(self, t):
        """``[self.sub(t[k], t[k + 1]) for k in range(len(t) - 1)]`` for a sorted ``t`` (the
        pre-split's thousands of pieces at the cost of one object each)."""
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        if not (np.isfinite(t).all() and (t[1:] > t[:-1]).all()):
            return [self.sub(a, b) for a, b in zip(t[:-1], t[1:])]  # sub raises the error
        c, u, v, rec, r, ccw = self.center, self.u, self.v, self._record, self.radius, self.ccw
        out = []
        for ta, tb in zip(t[:-1].tolist(), t[1:].tolist()):
            p = CircleArc.__new__(CircleArc)
            p.center, p.u, p.v, p._record, p.radius, p.ccw, p.t0, p.t1 = c, u, v, rec, r, ccw, ta, tb
            out.append(p)
        return out

    def presplit(self, tau):
        tau = check_tau(tau)
        span = self.t1 - self.t0
        n = max(math.ceil(span / tau), 3 if self.is_closed() else 1)
        while span / n > tau:
            n += 1
        return self.t0 + span * (np.arange(1, n) / n)

    def __repr__(self):
        return (f"CircleArc({tuple(map(float, self.center))}, {self.radius!r}, t0={self.t0!r}, "
                f"t1={self.t1!r}, ccw={self.ccw})")
