"""A sweep of the NACA 4-digit family in a far-field box, meshed on all cores by ``mesh_many``.

The family: maximum camber 0-7 % of the chord (at 40 % chord) times thickness 6-30 % in steps
of 2: 8 x 13 = 104 airfoils, NACA 0006 to NACA 7430, each a B-spline with a sharp trailing edge
(:func:`cad_cornerlop.demo.naca4`, codes from :func:`~cad_cornerlop.demo.naca4_family`)
inside the box [-2, 3] x [-1.5, 1.5], graded by ``demo.graded_size``: edges of 0.015 chord
at the airfoil, growing by 0.25 per unit distance up to 0.3 in the far field; min angle 25
degrees. One ``NAME.msh`` per airfoil goes to the output folder, with ``sweep.csv``: code, camber, thickness, points, triangles, min angle (deg),
seconds (wall) and CPU seconds of each mesh, and the error of any airfoil that failed.

Run ``python examples/airfoil_sweep.py [OUT_DIR] [--jobs N | --serial | --scheduler ADDRESS]``;
OUT_DIR defaults to ``$CORNERLOP_OUT``, else a fresh temporary folder.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import tempfile
import time
from pathlib import Path

MIN_ANGLE = 25.0
GRADING = (0.015, 0.3, 0.25)  # h_near, h_far, grade: as examples/airfoil.py
COLUMNS = ("code", "camber", "thickness", "points", "triangles", "min_angle", "seconds",
           "cpu_seconds", "error")


def out_dir(out=None) -> Path:
    path = Path(out or os.environ.get("CORNERLOP_OUT") or tempfile.mkdtemp(prefix="cornerlop_sweep_"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def options() -> dict:
    """The mesh options of every airfoil (the size function pickles: it goes to the workers)."""
    from cad_cornerlop import demo

    return {"min_angle": MIN_ANGLE, "size": demo.graded_size(*GRADING)}


def main(*, out=None, codes=None, executor=None, jobs=None, write=True, progress=None) -> dict:
    """Mesh the family (or ``codes``), write the meshes and ``sweep.csv``; return the rows, the
    meshes (or errors) in code order, and the wall time of the batch."""
    import cad_cornerlop as cl
    from cad_cornerlop import demo

    folder = out_dir(out)
    codes = demo.naca4_family() if codes is None else list(codes)
    sources = [demo.naca4(code) for code in codes]
    t0 = time.perf_counter()
    results = []
    for code, m in zip(codes, cl.mesh_many(sources, options(), executor=executor, jobs=jobs,
                                           progress=progress)):
        if write and not isinstance(m, Exception):
            m.write(folder / f"naca{code}.msh")
        results.append(m)
    wall = time.perf_counter() - t0
    rows = [_row(code, m) for code, m in zip(codes, results)]
    with open(folder / "sweep.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    return {"out": folder, "codes": codes, "rows": rows, "meshes": results, "seconds": wall}


def _row(code, m) -> dict:
    row = {"code": code, "camber": int(code[0]), "thickness": int(code[2:])}
    if isinstance(m, Exception):
        return {**row, "error": f"{type(m).__name__}: {m}"}
    return {**row, "points": m.n_points, "triangles": m.n_triangles,
            "min_angle": f"{m.angles().min():.4f}", "seconds": f"{m.stats['seconds']:.4f}",
            "cpu_seconds": f"{m.stats['cpu_seconds']:.4f}", "error": ""}


def _cli(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?")
    how = p.add_mutually_exclusive_group()
    how.add_argument("--jobs", type=int, help="worker processes (default: one per core)")
    how.add_argument("--serial", action="store_true", help="one after the other, in this process")
    how.add_argument("--scheduler", help="address of a Dask scheduler")
    a = p.parse_args(argv)
    client = None
    if a.scheduler:
        from distributed import Client

        client = Client(a.scheduler)
    executor = "serial" if a.serial else client
    try:
        r = main(out=a.out, executor=executor, jobs=a.jobs)
    finally:
        if client is not None:
            client.close()
    ok = [m for m in r["meshes"] if not isinstance(m, Exception)]
    tri = sum(m.n_triangles for m in ok)
    print(f"{len(ok)} of {len(r['codes'])} airfoils meshed, {tri} triangles, {r['seconds']:.2f} s "
          f"({len(ok) / r['seconds']:.1f} meshes/s, {tri / r['seconds']:.0f} triangles/s); "
          f"wrote {r['out']}/sweep.csv")
    return 0 if len(ok) == len(r["codes"]) else 1


if __name__ == "__main__":
    sys.exit(_cli())
