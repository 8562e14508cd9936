"""Many curves: a 100 x 100 plate with an 80 x 80 array of holes, against the square benchmark.

``python -m cad_cornerlop.bench holes [--n 80] [--repeat 1] [--no-groups] [--no-cad]``

- cad: the plate as a CadQuery sketch (``rect(100, 100).rarray(1.25, 1.25, n, n).circle(0.3,
  mode="s")``: 4 n^2 + 4 curves), meshed with ``--preset`` (default proven) from the sketch, stage by stage, then
  with a named boundary group of all the holes (``boundaries={"holes": ...}``);
- prcc: the same plate built from exact curves (``CircleArc``, ``Line``) without OCC;
- square: ``bench refine``'s square with a 256-gon hole at max_area 1e-6 (~1.25M triangles, the same preset),
  in the same run.

The goal (issue 13): the plate end to end in at most 3x the square's time, and named groups
that cost little beyond the mesh. CPU seconds (``time.process_time``: the machine may be
shared), best of ``--repeat`` runs after a warm-up (compilation excluded).
"""

from __future__ import annotations

import argparse
import collections
import functools
import os
import platform
import time

import numpy as np

from . import least_cpu

#: What the stage table times: (module or class path, attribute, label). A missing one is skipped.
_STAGES = (
    ("cad_cornerlop.cad.occ", "face_curves", "OCC faces to curves (occ.face_curves)"),
    ("cad_cornerlop.cad.occ", "check_against_occ", "PRCC against OCC (occ.check_against_occ)"),
    ("cad_cornerlop.prcc:PRCC", "from_faces", "PRCC.from_faces (validation, regions)"),
    ("cad_cornerlop.prcc:PRCC", "validate", "PRCC.validate (Definition 1, regions)"),
    ("cad_cornerlop.prcc:PRCC", "presplit", "tau pre-split"),
    ("cad_cornerlop.prcc:PRCC", "acute_corners", "acute corners"),
    ("cad_cornerlop.refine.driver", "build", "Delaunay of the input points"),
    ("cad_cornerlop.refine._kernel", "setup", "lopping set-up (compiled)"),
    ("cad_cornerlop.refine._kernel", "run", "refinement, rules 11-13 (compiled)"),
)


class _Timed:
    """While active, adds the CPU time spent in each of ``_STAGES`` to ``self.acc`` (the
    functions are wrapped on entry and restored on exit; nested calls count once)."""

    def __init__(self):
        self.acc = collections.defaultdict(float)
        self._saved = []

    def __enter__(self):
        import importlib

        for path, attr, label in _STAGES:
            mod, _, cls = path.partition(":")
            owner = importlib.import_module(mod)
            owner = getattr(owner, cls) if cls else owner
            raw = vars(owner).get(attr)
            if raw is None:
                continue
            self._saved.append((owner, attr, raw))
            setattr(owner, attr, self._wrap(raw, label))
        return self

    def __exit__(self, *exc):
        for owner, attr, raw in reversed(self._saved):
            setattr(owner, attr, raw)
        self._saved.clear()

    def _wrap(self, raw, label):
        acc, depth = self.acc, [0]
        is_cm = isinstance(raw, classmethod)
        f = raw.__func__ if is_cm else raw

        @functools.wraps(f)
        def timed(*a, **k):
            depth[0] += 1
            t = time.process_time()
            try:
                return f(*a, **k)
            finally:
                depth[0] -= 1
                if not depth[0]:
                    acc[label] += time.process_time() - t

        return classmethod(timed) if is_cm else timed


def sketch(n=80):
    """The CadQuery plate: 100 x 100 with an n x n array of holes of radius 0.3 at pitch 1.25."""
    import cadquery as cq

    return cq.Sketch().rect(100, 100).rarray(1.25, 1.25, n, n).circle(0.3, mode="s").reset()


def plate_prcc(n=80):
    """The same plate as a PRCC of exact curves, without OCC."""
    from ..curves import CircleArc, Line
    from ..prcc import PRCC

    sq = [(-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0)]
    outer = [Line(sq[i], sq[(i + 1) % 4]) for i in range(4)]
    x = 1.25 * (np.arange(n) - 0.5 * (n - 1))
    holes = [[CircleArc((cx, cy), 0.3, 0.0, 2 * np.pi)] for cx in x for cy in x]
    return PRCC.from_faces([[outer, *holes]])


def bench_square(repeat, preset="proven"):
    from ..options import Options
    from ..refine.driver import refine
    from ..io.poly import from_triangle
    from .refine import square_with_polygon_hole

    prcc = from_triangle(square_with_polygon_hole())
    refine(prcc, Options.preset(preset, max_area=1e-3))  # warm (compilation)
    t, m = least_cpu(lambda: refine(prcc, Options.preset(preset, max_area=1e-6)), repeat)
    print(f"square with a 256-gon hole, max_area 1e-06 ({preset}): {t:7.3f} s  {m.n_triangles} triangles")
    return t


def _table(rows, cols):
    print(f"{'stage':52s}" + "".join(f"{c:>10s}" for c in cols))
    for label, vals in rows:
        print(f"{label:52s}" + "".join("" if v is None else f"{v:10.3f}" for v in vals))


def bench_plate(n, repeat, groups, cad, preset="proven"):
    import cad_cornerlop as cl

    from ..options import Options
    from ..refine.driver import refine

    cl.mesh(sketch(2), preset)  # warm: compilation, OCC's first calls
    res = {}
    kinds = (["cad"] if cad else []) + ["prcc"]
    for kind in kinds:
        best = None
        for _ in range(repeat):
            with _Timed() as tm:
                t0 = time.process_time()
                if kind == "cad":
                    sk = sketch(n)
                    t1 = time.process_time()
                    prcc, info = cl.to_prcc(sk)
                else:
                    t1 = time.process_time()
                    prcc, info = plate_prcc(n), None
                t2 = time.process_time()
                m = refine(prcc, Options.preset(preset))
                t3 = time.process_time()
            r = dict(stages=dict(tm.acc), build_sketch=t1 - t0, to_prcc=t2 - t1, refine=t3 - t2,
                     total=t3 - t1, m=m, prcc=prcc, info=info, sk=sk if kind == "cad" else None)
            if best is None or r["total"] < best["total"]:
                best = r
        res[kind] = best
    if groups and cad:
        sk = res["cad"]["sk"]
        sel = sk.reset().edges("%CIRCLE").vals()
        t_plain, _ = least_cpu(lambda: cl.mesh(sk, preset), repeat)  # the same call without the group
        t_group, mg = least_cpu(lambda: cl.mesh(sk, preset, boundaries={"holes": sel}), repeat)
        res["cad"]["groups"] = (t_plain, t_group, len(mg.boundary_groups["holes"]))
    c0 = res[kinds[0]]
    print(f"\n== {n} x {n} holes in a 100 x 100 plate: {len(c0['prcc'].curves)} curves, "
          f"{c0['m'].n_triangles} triangles, {c0['m'].n_points} points (the {preset} preset) ==")
    labels = [lab for _, _, lab in _STAGES]
    seen = [lab for lab in labels if any(lab in res[k]["stages"] for k in kinds)]
    rows = [("to PRCC (cad: from_cad; prcc: PRCC.from_faces)", [res[k]["to_prcc"] for k in kinds])]
    for lab in [x for x in labels[:4] if x in seen]:
        rows.append(("  " + lab, [res[k]["stages"].get(lab, 0.0) for k in kinds]))
    rows.append(("refine (driver.refine)", [res[k]["refine"] for k in kinds]))
    for lab in labels[4:]:
        rows.append(("  " + lab, [res[k]["stages"].get(lab, 0.0) for k in kinds]))
    rest = [res[k]["refine"] - sum(res[k]["stages"].get(lab, 0.0) for lab in labels[4:]) for k in kinds]
    rows.append(("  the rest of the driver (Python set-up, arrays, Mesh)", rest))
    rows.append(("end to end (to PRCC + refine)", [res[k]["total"] for k in kinds]))
    _table(rows, kinds)
    if "groups" in res.get("cad", {}):
        t_plain, t_group, k = res["cad"]["groups"]
        print(f"cl.mesh(sketch): {t_plain:.3f} s; with boundaries={{'holes': {k} edges}}: {t_group:.3f} s "
              f"({t_group - t_plain:+.3f} s for the named group)")
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m cad_cornerlop.bench holes", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=80, help="holes per row (default 80)")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--no-groups", action="store_true", help="skip the named group of all holes")
    ap.add_argument("--no-cad", action="store_true", help="only the PRCC plate (no OCC)")
    ap.add_argument("--preset", default="proven", help="the options of the plate and of the square "
                    "(default proven: the square as bench refine runs it against Triangle)")
    ns = ap.parse_args(argv)
    print(f"cad_cornerlop many-curves benchmark, {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
          f"{os.cpu_count()} cores, python {platform.python_version()}; CPU seconds")
    res = bench_plate(ns.n, ns.repeat, not ns.no_groups, not ns.no_cad, ns.preset)
    t_sq = bench_square(ns.repeat, ns.preset)
    for kind, r in res.items():
        print(f"plate ({kind}) end to end / square: {r['total'] / t_sq:.2f}  (goal <= 3)")
    if "groups" in res.get("cad", {}):
        print(f"plate (cad) with the named group / square: {res['cad']['groups'][1] / t_sq:.2f}")
    return 0
