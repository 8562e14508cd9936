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
from .pycurve import PyCurve

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
_RTOL = 1e-14  # agreement of two quadrature levels, relative to the piece's own scale
_MAX_DEPTH = 14  # bisections per smooth piece (2**14 sub-pieces at most)
#: The same for a curve evaluated in Python (an OCC edge's adaptor, ~10 us a point): at most
#: 2**11 sub-pieces at the last level, 65k evaluations a piece in all (measured: 65,568). A smooth piece converges long before; one that
#: does not (an OCC offset curve with a cusp inside a piece took minutes at 2**14) returns its
#: best estimate, and the checks that use it (the area against OCC's to 1e-9) refuse the face.
_MAX_DEPTH_PYTHON = 10


def _breaks(curve):
    """[t0, ..., t1] with the curve's interior knots (where derivatives may jump) in between."""
    t0, t1 = curve.t0, curve.t1
    if isinstance(curve, Nurbs):
        inner = np.unique(curve.knots)
        inner = inner[(inner > t0) & (inner < t1)]
        return np.r_[t0, inner, t1]
    return np.array([t0, t1])


def _level(curve, f, a, b, m):
    """Gauss-Legendre of ``f(points, tangents) -> (k,)`` on ``m`` equal parts of [a, b]:
    ``(integral, integral of |f|)``."""
    edges = np.linspace(a, b, m + 1)
    h = 0.5 * np.diff(edges)
    t = (0.5 * (edges[:-1] + edges[1:])[:, None] + h[:, None] * _NODES[None, :]).ravel()
    p = np.asarray(curve.point(t), np.float64).reshape(-1, 2)
    d = np.asarray(curve.tangent(t), np.float64).reshape(-1, 2)
    v = f(p, d).reshape(m, -1)
    return float((h * (v * _WEIGHTS).sum(1)).sum()), float((np.abs(h[:, None] * v) * _WEIGHTS).sum())


def _quad(curve, f, ta, tb, quick=False):
    """Adaptive Gauss-Legendre of ``f(points, tangents) -> (k,)`` over [ta, tb] (``quick``: one
    16-point rule on each half, an estimate)."""
    if quick:
        return _level(curve, f, ta, tb, 2)[0]
    top = 2 ** (_MAX_DEPTH_PYTHON if isinstance(curve, PyCurve) else _MAX_DEPTH)
    m = 1
    coarse, scale = _level(curve, f, ta, tb, m)
    while True:
        fine, scale = _level(curve, f, ta, tb, 2 * m)
        if abs(fine - coarse) <= _RTOL * max(scale, 1e-300) or m >= top:
            return fine
        coarse, m = fine, 2 * m


def sweep(curve, origin=(0.0, 0.0), quick=False):
    """``1/2 * integral (P - origin) x P' dt`` over the curve's interval (see the module
    docstring; ``quick``: an estimate, a fixed rule per smooth piece)."""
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
    return 0.5 * sum(_quad(curve, f, a, b, quick) for a, b in zip(br[:-1], br[1:]))


def conic_sweeps(curve, ta, tb, origin):
    """``(k,)`` sweeps of a conic arc (``c + u cos t + v sin t``) over ``[ta[i], tb[i]]`` about
    ``origin[i]`` (``(k, 2)``), in closed form: ``(P - o) x P' = (c - o) x P' + u x v``."""
    c = curve.center[None, :] - origin
    d = np.asarray(curve.point(tb), np.float64).reshape(-1, 2) - np.asarray(curve.point(ta), np.float64).reshape(-1, 2)
    uv = curve.u[0] * curve.v[1] - curve.u[1] * curve.v[0]
    return 0.5 * (c[:, 0] * d[:, 1] - c[:, 1] * d[:, 0] + uv * (tb - ta))


def length(curve, quick=False):
    """Arc length of the curve over its interval (``quick``: an estimate, as :func:`sweep`)."""
    if isinstance(curve, Line):
        return float(np.hypot(*(curve.end - curve.start)))
    if isinstance(curve, _Conic) and abs(np.hypot(*curve.u) - np.hypot(*curve.v)) <= 1e-12 * np.hypot(*curve.u):
        return float(np.hypot(*curve.u) * (curve.t1 - curve.t0))
    br = _breaks(curve)
    return sum(_quad(curve, lambda p, d: np.hypot(d[:, 0], d[:, 1]), a, b, quick) for a, b in zip(br[:-1], br[1:]))


def _measures(curves, origin, quick=False):
    """``(sweep (n,), length (n,))`` of each curve about ``origin``: lines and conic arcs in bulk
    (their ends in one ``points_at`` call, the kernel of their ``point``; then the same
    operations as :func:`sweep` and :func:`length`, array-wise), the others one by one."""
    from ._many import pack, packable, points_at

    o = np.asarray(origin, np.float64)
    n = len(curves)
    sw, ell = np.empty(n), np.empty(n)
    ok = packable(curves) & np.array([isinstance(c, (Line, _Conic)) for c in curves], dtype=bool)
    idx = np.flatnonzero(ok)
    if len(idx):
        sub = [curves[i] for i in idx.tolist()]
        kind, off, data = pack(sub)
        t = np.array([(c.t0, c.t1) for c in sub], np.float64).reshape(-1, 2)
        e = points_at(kind, off, data, np.repeat(np.arange(len(sub)), 2), t.reshape(-1), False).reshape(-1, 2, 2)
        line = np.array([isinstance(c, Line) for c in sub], dtype=bool)
        a, b = e[:, 0] - o, e[:, 1] - o
        s_line = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        d = e[:, 1] - e[:, 0]
        l_line = np.hypot(d[:, 0], d[:, 1])
        rec = np.zeros((len(sub), 6))  # conics: c u v
        rec[~line] = data[off[:-1][~line, None] + np.arange(6)[None, :]]
        c, u, v = rec[:, 0:2] - o, rec[:, 2:4], rec[:, 4:6]
        uv = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
        s_conic = 0.5 * (c[:, 0] * d[:, 1] - c[:, 1] * d[:, 0] + uv * (t[:, 1] - t[:, 0]))
        ru, rv = np.hypot(u[:, 0], u[:, 1]), np.hypot(v[:, 0], v[:, 1])
        circle = np.abs(ru - rv) <= 1e-12 * ru
        sw[idx] = np.where(line, s_line, s_conic)
        ell[idx] = np.where(line, l_line, ru * (t[:, 1] - t[:, 0]))
        for i in idx[~line & ~circle].tolist():  # an ellipse: its length by quadrature
            ell[i] = length(curves[i], quick)
    for i in np.flatnonzero(~ok).tolist():
        sw[i], ell[i] = sweep(curves[i], origin, quick), length(curves[i], quick)
    return sw, ell


def region_measures(curves, left, right, n_regions, origin=(0.0, 0.0), quick=False):
    """``(area (R,), boundary length (R,))`` of each region of a curve complex: the sweeps of the
    curves with the region on their left minus those with it on their right, and the lengths of
    the curves bounding it (a curve with the region on both sides counts twice).

    The per-curve figures come in bulk (:func:`_measures`); they are added up in the order of
    the curves, each curve's left side before its right, as one curve at a time would."""
    area = np.zeros(n_regions)
    perim = np.zeros(n_regions)
    if not len(curves):
        return area, perim
    sw, ell = _measures(curves, origin, quick)
    left, right = np.asarray(left, np.int64), np.asarray(right, np.int64)
    reg = np.stack([left, right], axis=1).reshape(-1)
    sgn = np.stack([sw, -sw], axis=1).reshape(-1)
    ln = np.repeat(ell, 2)
    on = reg >= 0
    np.add.at(area, reg[on], sgn[on])  # unbuffered, in order: the same sums as a loop
    np.add.at(perim, reg[on], ln[on])
    return area, perim


__all__ = ["conic_sweeps", "length", "region_measures", "sweep"]
