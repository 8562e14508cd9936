"""Curve evaluation for the kernel: compiled kinds 0-3, and kind 4 (Python curves) by callback.

Kinds 0-3 (line, arc, ellipse, NURBS) are evaluated by the compiled kernels of
``curves/_eval.py``. A kind-4 curve (a wrapped OCC edge, say) is evaluated through a numba
``objmode`` block that calls back into the curve objects of the PRCC being meshed, bound by
:func:`python_curves` for the calling thread; such curves are rare and each callback costs a
few microseconds.

The binding is per thread (``threading.local``): a kernel's callback runs in the thread that
called the kernel, so two threads meshing two inputs each see their own curves. One
process-global list, set and cleared by every run, let one thread's run evaluate (or lose)
another's curves.
"""

import threading
from contextlib import contextmanager

from numba import objmode

from .._jit import njit
from ..curves._eval import PYTHON as PYTHON_KIND  # kind 4; _smooth and _odt import it from here
from ..curves._eval import curve_point, param_at_distance, split_angle, split_bisector

#: ``_bound.curves``: this thread's PRCC curves, indexed like the packed arrays (see
#: :func:`python_curves`).
_bound = threading.local()


@contextmanager
def python_curves(curves):
    """Bind ``curves`` (the PRCC's, indexed like its packed arrays) for the kernels this
    thread runs inside the ``with`` block; the previous binding comes back after it (so a
    curve that meshes something itself does not lose the outer run's curves)."""
    before = getattr(_bound, "curves", None)
    _bound.curves = list(curves)
    try:
        yield
    finally:
        _bound.curves = before


def _curve(c):
    curves = getattr(_bound, "curves", None)
    if curves is None:  # a kernel run outside python_curves(): a bug, not bad input
        raise RuntimeError("a Python-evaluated curve was called with no curves bound to this "
                           "thread (run the kernel inside refine._curves.python_curves)")
    return curves[c]


def _py_point(c, t):
    p = _curve(c).point(t)
    return float(p[0]), float(p[1])


def _py_split(c, ta, tb, mode, zx, zy):
    curve = _curve(c)
    if mode == 1:
        return float(curve.split_param(ta, tb, mode="angle", z=(zx, zy)))
    return float(curve.split_param(ta, tb))


def _py_dist(c, ta, tb, d, from_start):
    return float(_curve(c).param_at_distance(ta, tb, d, from_start=from_start))


@njit(cache=True)
def point(kind, data, off, c, t):
    """The point of curve ``c`` at parameter ``t``."""
    if kind[c] == PYTHON_KIND:
        with objmode(x="float64", y="float64"):
            x, y = _py_point(c, t)
        return x, y
    return curve_point(kind[c], data, off[c], t)


@njit(cache=True)
def split_param(kind, data, off, c, ta, tb, mode, zx, zy):
    """SPLITCURVE's parameter: the perpendicular bisector of the chord (mode 0), or the
    bisector of the angle at the encroaching point z (mode 1, Section 6)."""
    if kind[c] == PYTHON_KIND:
        with objmode(t="float64"):
            t = _py_split(c, ta, tb, mode, zx, zy)
        return t
    if mode == 1:
        return split_angle(kind[c], data, off[c], ta, tb, zx, zy)
    return split_bisector(kind[c], data, off[c], ta, tb)


@njit(cache=True)
def distance_param(kind, data, off, c, ta, tb, d, from_start):
    """SPLITBALL's parameter: where the subcurve is at distance ``d`` from its start (or end)."""
    if kind[c] == PYTHON_KIND:
        with objmode(t="float64"):
            t = _py_dist(c, ta, tb, d, from_start)
        return t
    return param_at_distance(kind[c], data, off[c], ta, tb, d, from_start)
