"""Compile every numba kernel ahead of time (``cornerlop compile``), and list what is compiled.

numba compiles a kernel the first time it is called, with the argument types of that call, and
caches the machine code on disk (``cache=True``): in the package's ``__pycache__``, or, when that
is not writable (a system-wide or read-only install), in the per-user cache directory numba falls
back to (``~/.cache/numba``); ``NUMBA_CACHE_DIR`` overrides both. The cache files are written
atomically (a temporary file renamed into place), so processes starting at once each compile
what they need and the last writer wins; none reads a half-written file. A wheel also ships every
kernel compiled (``_kernels/``, see ``_jit``), and a kernel is looked up there first.

:func:`compile_all` runs small meshes that reach every kernel with the argument types real runs
use (the options that have kernels of their own: smoothing, ODT steps, coarsening, optimal
points, ball arcs, the angle-bisector split, a size function, NURBS and Python curves, the
invariant checker), so that a later run in any process loads everything from the cache.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field


@dataclass
class Report:
    """What :func:`compile_all` left in the cache."""

    n_kernels: int  #: kernels with machine code (compiled now or loaded from the cache)
    cache_dirs: list = field(default_factory=list)  #: where their cache files are
    missing: list = field(default_factory=list)  #: kernels no workload reached ("module.name")


def kernels():
    """Every numba dispatcher defined in the package's imported modules: ``{"module.name": d}``
    (the ``inline="always"`` ones excluded: they are compiled into their callers)."""
    from numba.core.registry import CPUDispatcher

    out = {}
    for name, mod in list(sys.modules.items()):
        if not (name == "cad_cornerlop" or name.startswith("cad_cornerlop.")) or mod is None:
            continue
        for attr, d in list(vars(mod).items()):
            if (isinstance(d, CPUDispatcher) and d.py_func.__module__ == name
                    and d.targetoptions.get("inline", "never") != "always"):
                out[f"{name}.{attr}"] = d
    return out


#: Kernels only the tests call (they check the engine piece by piece): ``cornerlop compile``
#: leaves them to the test run.
TEST_ONLY = frozenset({
    "cad_cornerlop.curves._eval.curve_tangent",
    "cad_cornerlop.engine._insert.insert_flip",
    "cad_cornerlop.engine._insert._legalize",
    "cad_cornerlop.engine._topology.check_topology",
    "cad_cornerlop.engine._topology.grow_tri",
    "cad_cornerlop.engine._topology.grow_vertices",
})


def _import_kernel_modules():
    import importlib

    # every module that defines kernels, the optional stages' too (refine._arcs is imported
    # only when a step of Section 6 is due, refine._steiner only for steiner="optimal"): a
    # kernel no workload reaches is then reported, whatever else the process imported
    for mod in ("engine.delaunay", "engine._predicates", "refine.driver", "refine._arcs",
                "refine._steiner", "refine._coarsen", "refine._smooth", "curves", "verify", "prcc"):
        importlib.import_module(f"cad_cornerlop.{mod}")


def _workloads():
    """Small meshes, each a few milliseconds once compiled."""
    import numpy as np

    from . import demo
    from .api import mesh
    from .curves import CircleArc, EllipseArc, Line, PyCurve
    from .engine import _predicates as P
    from .engine.delaunay import delaunay
    from .prcc import PRCC

    rng = np.random.default_rng(0)
    pts = rng.random((64, 2))
    delaunay(pts)
    a, b, c, d = (rng.random((8, 2)) for _ in range(4))
    P.orient2d_many(a, b, c)
    P.incircle_many(a, b, c, d)
    P.indiametral_many(a, b, c)
    P.orient2d(0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
    P.incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.5, 0.5)
    P.indiametral(0.0, 0.0, 2.0, 0.0, 1.0, 0.5)

    plate = demo.plate_with_holes()
    for opts in (dict(max_area=0.05),  # the default path: lines and arcs
                 dict(max_area=0.05, min_angle=30.0, steiner="optimal", coarsen=2, smooth=2, odt=1),
                 dict(split="angle", ball_arcs=True, min_angle=25.0)):
        mesh(plate, **opts).verify()
    # an acute corner (lopped, with ball arcs), an ellipse and a size function
    wedge = PRCC.from_faces([[[Line((0, 0), (1, 0)),
                               EllipseArc((0, 0), (1, 0), (0, 0.4), 0.0, math.pi / 2),
                               Line((0, 0.4), (0, 0))]]])
    mesh(wedge, ball_arcs=True, smooth=1, coarsen=1, size=lambda x, y: 0.05 + 0.2 * x).verify()
    mesh(wedge, min_angle=30.0, split="angle", steiner="optimal").quality()
    # a 5 degree corner: lopped, and its ball shrinks, so Section 6's step runs (the wedge
    # above reaches no such step under the quality preset's curve sizes)
    tip = (math.cos(math.radians(5.0)), math.sin(math.radians(5.0)))
    mesh(PRCC.from_faces([[[Line((0, 0), (1, 0)), Line((1, 0), tip), Line(tip, (0, 0))]]]),
         "proven", ball_arcs=True).verify()
    # NURBS with a graded size function
    mesh(demo.naca4(), size=demo.graded_size(0.05, 0.4, 0.5)).verify()
    # a curve evaluated in Python (an OCC edge, say): the kernels' objmode callbacks
    circle = PyCurve(lambda t: np.array([math.cos(t), math.sin(t)]),
                     lambda t: np.array([-math.sin(t), math.cos(t)]), 0.0, 2.0 * math.pi,
                     tv_bound_fn=lambda ta, tb: tb - ta)
    mesh(PRCC.from_faces([[[circle], [CircleArc((0, 0), 0.3, 0.0, 2.0 * math.pi)]]]),
         max_area=0.05).verify()
    # after that fallback the driver re-queues everything: requeue_all on an empty state of the
    # driver's types (numba.typeof equal to a real run's, checked when this was written)
    from .refine import _queues as Q, _state as S

    i8, f8 = np.int64, np.float64
    curves = (np.zeros(1, i8), np.zeros(1, i8), np.zeros(6, f8), np.zeros(1, i8), np.zeros(1, i8),
              np.zeros(1, f8))
    Q.requeue_all(S.allocate(3, 16, 40, 16, curves, np.full(1, np.inf), np.zeros(S.N_PAR), 100))
    # smoothing's fallback when a flip cascade outgrows its stack (rare): the driver's types
    from .engine.delaunay import build
    from .refine._smooth import repair_all

    tri, nbr, vtri, nt, _ = build(pts)
    none = np.full(len(pts), -1, np.int64)
    repair_all(np.ascontiguousarray(pts), tri, nbr, vtri, none, np.empty(0, np.int64),
               np.empty(0, np.int64), np.empty(0, np.int64), np.full(len(tri), np.inf), int(nt),
               np.zeros(len(tri), np.bool_))


def _ready(d) -> bool:
    """Has kernel ``d`` machine code: compiled in this process, or in the disk cache for its
    current source? (A kernel loaded from the cache brings its callees' code along, so they are
    not compiled again and have no signatures here; their own cache entries are what count.)"""
    if d.signatures:
        return True
    try:
        return d._cache.has_entries()  # the wheel's bundle, or numba's cache for this source
    except (AttributeError, OSError, EOFError):
        return False


def compile_all() -> Report:
    """Compile (or load from the cache) every kernel; returns what is there and what is not."""
    from . import _jit

    _import_kernel_modules()
    _workloads()
    ks = kernels()
    done = {k: d for k, d in ks.items() if _ready(d)}
    dirs = sorted({d._cache._cache_path for d in done.values() if hasattr(d._cache, "_cache_path")})
    if _jit.bundle_magic() is not None:  # a wheel's kernels (read only), looked up first
        dirs.insert(0, _jit.BUNDLE)
    return Report(len(done), dirs, sorted(set(ks) - set(done) - TEST_ONLY))


def make_bundle() -> Report:
    """Compile every kernel of this package for numba's ``generic`` CPU and move the machine code
    into ``_kernels/`` with its manifest (see ``_jit``): what a wheel ships.

    The wheel build (``_build/backend.py``) runs this in a fresh process, on a writable copy of
    the package that has no cache yet, with ``NUMBA_CPU_NAME=generic`` and no ``NUMBA_CACHE_DIR``:
    the kernels then compile into that copy's ``__pycache__`` directories, which this empties.
    """
    import os

    from . import _jit

    if os.path.exists(_jit.BUNDLE):
        raise RuntimeError(f"make_bundle: {_jit.BUNDLE} exists already")
    _jit.portable_magic()  # the settings, checked before minutes of compiling
    report = compile_all()
    if report.missing:
        raise RuntimeError(f"make_bundle: no workload reached {', '.join(report.missing)}")
    _jit.write_bundle(kernels=report.n_kernels)
    return Report(report.n_kernels, [_jit.BUNDLE], [])


if __name__ == "__main__":
    if sys.argv[1:] != ["--bundle"]:
        raise SystemExit("usage: python -m cad_cornerlop.precompile --bundle  (the wheel build's step)")
    r = make_bundle()
    print(f"{r.n_kernels} kernels bundled in {r.cache_dirs[0]}")
