"""Packed curves evaluated in bulk: one compiled call for many (curve, parameter) pairs.

The set-up of a complex with thousands of curves (curve ends, tangents, the directions around
each point) asks for a few points on every curve; one Python call per curve costs more than
the refinement. ``points_at`` evaluates them all in one call with the same kernel
(``_eval._eval``) as ``PackedCurve.point``, so the points agree bit for bit.
"""

import numpy as np
from .._jit import njit

from . import _eval
from .base import PackedCurve


@njit(cache=True)
def points_at(kind, off, data, curve, ts, derivative):
    """Points (derivatives when ``derivative``: ``_eval._eval``'s, the right-hand limit at a
    knot, not ``curve.tangent``'s one-sided end value) ``(k, 2) float64`` of packed curve
    ``curve[i]`` at ``ts[i]``; ``kind, off, data`` as from ``pack_curves`` (no PYTHON records)."""
    out = np.empty((ts.shape[0], 2))
    work = np.empty(1)
    last = -1
    for i in range(ts.shape[0]):
        c = curve[i]
        o = off[c]
        if kind[c] == _eval.NURBS and c != last:  # scratch per spline, not per point (it is
            work = _eval._nurbs_work(data, o)  # written before it is read); none for the others
            last = c
        x, y, dx, dy = _eval._eval(kind[c], data, o, ts[i], work)
        _eval.put_point(out, i, x, y, dx, dy, derivative)
    return out


def packable(curves):
    """``(nc,) bool``: the curves ``points_at`` evaluates as their own ``point`` does (packed
    kinds whose class keeps ``PackedCurve``'s evaluators)."""
    return np.array([isinstance(c, PackedCurve) and type(c).point is PackedCurve.point
                     and type(c).tangent is PackedCurve.tangent for c in curves], dtype=bool)


def pack(curves):
    """``(kind (nc,) int64, off (nc+1,) int64, data (L,) float64)`` of packable curves, without
    copying each record first (``pack_curves`` copies them)."""
    kind = np.array([c.kind for c in curves], dtype=np.int64)
    rec = [c._record for c in curves]
    off = np.zeros(len(curves) + 1, dtype=np.int64)
    np.cumsum([len(r) for r in rec], out=off[1:])
    data = np.concatenate(rec) if rec else np.empty(0)
    return kind, off, np.ascontiguousarray(data, dtype=np.float64)
