"""Integrals along exact curves: the signed area a curve sweeps (Green's theorem) and its length.

``sweep(curve, origin)`` is ``1/2 * integral of (P(t) - origin) x P'(t) dt`` over [t0, t1]: the
area a closed chain of curves encloses is the sum of its pieces' sweeps (counter-clockwise
positive), whatever ``origin`` is; taking ``origin`` near the curves keeps far-from-origin
coordinates (survey data in metres) from cancelling.  Lines and conic arcs are integrated in
closed form; other curves by Gauss-Legendre on their smooth pieces (knot spans), bisected until
two levels agree to near rounding.  Used to check a curve complex against the CAD model it came
from (:func:`cad_cornerlop.cad.occ.check_against_occ`), independently of the mesh.
"""

import numpy as np

from .arc import _Conic
from .line import Line
from .nurbs import Nurbs

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
_RTOL = 1e-14  # agreement of two quadrature levels, relative to the piece's own scale
_MAX_DEPTH = 14  # bisections per smooth piece (2**14 sub-pieces at most)


def _breaks(curve):
    """[t0, ..., t1] with the curve's interior knots (where derivatives may jump) in between."""
    t0, t1 = curve.t0, curve.t1
    if isinstance(curve, Nurbs):
        inner = np.unique(curve.knots)
        inner = inner[(inner > t0) & (inner < t1)]
        return np.r_[t0, inner, t1]
    return np.array([t0, t1])


def _quad(curve, f, ta, tb, depth=0):
    """Adaptive Gauss-Legendre of ``f(points, tangents) -> (k,)`` over [ta, tb]."""

    def level(a, b, m):
        edges = np.linspace(a, b, m + 1)
        h = 0.5 * np.diff(edges)
        t = (0.5 * (edges[:-1] + edges[1:])[:, None] + h[:, None] * _NODES[None, :]).ravel()
        p = np.asarray(curve.point(t), np.float64).reshape(-1, 2)
        d = np.asarray(curve.tangent(t), np.float64).reshape(-1, 2)
        v = f(p, d).reshape(m, -1)
        return float((h * (v * _WEIGHTS).sum(1)).sum()), float((np.abs(h[:, None] * v) * _WEIGHTS).sum())

    m = 1
    coarse, scale = level(ta, tb, m)
    while True:
        fine, scale = level(ta, tb, 2 * m)
        if abs(fine - coarse) <= _RTOL * max(scale, 1e-300) or m >= 2 ** _MAX_DEPTH:
            return fine
        coarse, m = fine, 2 * m


def sweep(curve, origin=(0.0, 0.0)):
    """``1/2 * integral (P - origin) x P' dt`` over the curve's interval (see the module docstring)."""
    o = np.asarray(origin, np.float64)
    if isinstance(curve, Line):
        a, b = curve.start - o, curve.end - o
        return 0.5 * float(a[0] * b[1] - a[1] * b[0])
    if isinstance(curve, _Conic):
        return float(conic_sweeps(curve, np.array([curve.t0]), np.array([curve.t1]), o[None, :])[0])

    def f(p, d):
        q = p - o
        return q[:, 0] * d[:, 1] - q[:, 1] * d[:, 0]

    br = _breaks(curve)
    return 0.5 * sum(_quad(curve, f, a, b) for a, b in zip(br[:-1], br[1:]))


def conic_sweeps(curve, ta, tb, origin):
    """``(k,)`` sweeps of a conic arc (``c + u cos t + v sin t``) over ``[ta[i], tb[i]]`` about
    ``origin[i]`` (``(k, 2)``), in closed form: ``(P - o) x P' = (c - o) x P' + u x v``."""
    c = curve.center[None, :] - origin
    d = np.asarray(curve.point(tb), np.float64).reshape(-1, 2) - np.asarray(curve.point(ta), np.float64).reshape(-1, 2)
    uv = curve.u[0] * curve.v[1] - curve.u[1] * curve.v[0]
    return 0.5 * (c[:, 0] * d[:, 1] - c[:, 1] * d[:, 0] + uv * (tb - ta))


def length(curve):
    """Arc length of the curve over its interval."""
    if isinstance(curve, Line):
        return float(np.hypot(*(curve.end - curve.start)))
    if isinstance(curve, _Conic) and abs(np.hypot(*curve.u) - np.hypot(*curve.v)) <= 1e-12 * np.hypot(*curve.u):
        return float(np.hypot(*curve.u) * (curve.t1 - curve.t0))
    br = _breaks(curve)
    return sum(_quad(curve, lambda p, d: np.hypot(d[:, 0], d[:, 1]), a, b) for a, b in zip(br[:-1], br[1:]))


def region_measures(curves, left, right, n_regions, origin=(0.0, 0.0)):
    """``(area (R,), boundary length (R,))`` of each region of a curve complex: the sweeps of the
    curves with the region on their left minus those with it on their right, and the lengths of
    the curves bounding it (a curve with the region on both sides counts twice)."""
    area = np.zeros(n_regions)
    perim = np.zeros(n_regions)
    for c, curve in enumerate(curves):
        lt, rt = int(left[c]), int(right[c])
        if lt < 0 and rt < 0:
            continue
        s, ell = sweep(curve, origin), length(curve)
        if lt >= 0:
            area[lt] += s
            perim[lt] += ell
        if rt >= 0:
            area[rt] -= s
            perim[rt] += ell
    return area, perim


__all__ = ["conic_sweeps", "length", "region_measures", "sweep"]
