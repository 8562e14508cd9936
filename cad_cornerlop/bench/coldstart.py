"""Cold start: what a first run on a clean machine costs, in CPU seconds per stage.

``python -m cad_cornerlop.bench coldstart [--profile N] [--keep DIR] [--wheel FILE]``

Every stage runs in a fresh Python subprocess; the CPU time is the child's user + system time
(``resource.getrusage(RUSAGE_CHILDREN)``), which a busy shared machine blurs far less than wall
time, though not entirely (``import cadquery`` took 3.4 and 5.7 s CPU in two runs here, 2026-12-17):
compare the stages of one run, and runs on a quiet machine. All stages
share one compiled-kernel cache directory (``NUMBA_CACHE_DIR``), empty at the start:

- base: ``import numpy, numba, shapely`` (what the package cannot avoid);
- import (cold): ``import cad_cornerlop``, cache empty (it loads none of base), then with every
  public name loaded (numpy, numba, scipy, shapely and the package's modules, nothing compiled);
  the goal is <= 3 s beyond base;
- cadquery: ``import cadquery`` alone;
- first mesh (cold): the README's CadQuery plate, import + ``cl.mesh``, cache still empty
  (a separate empty cache from the import stage); goal <= 30 s beyond cadquery, aim 10;
- warm: the same again with the cache the cold stage filled; goal <= 1.5 s beyond cadquery.

"beyond" is a stage's CPU time less that of the ``import cadquery`` stage, two processes; the
mesh stages also time themselves from after their own ``import cadquery`` ("in-process"), which
the spread of CadQuery's import time (2.1-2.9 s in one hour here) does not blur.

``--profile N`` adds one more cold run of the plate that records numba's ``numba:compile``
events and prints the N functions with the most compile time (self time: the nested compiles
of the functions it calls are subtracted) and how many specialisations each got.

``--wheel FILE`` measures an installed wheel instead of this source tree: a wheel built by
``pip wheel --no-deps -w dist .`` carries every kernel compiled (``_build/backend.py``). It is
installed (without its dependencies, which this environment has) into a fresh virtual
environment that sees this one's packages, and the stages run there, from an empty numba cache;
the first mesh also counts the kernels that compiled (none, when the bundle is used).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile

# The README's quick start (CadQuery), without the output files.
PLATE = """
import cadquery as cq
import cad_cornerlop as cl

sketch = (cq.Sketch().rect(4, 2).vertices().fillet(0.3)
          .push([(-1, 0), (1, 0)]).circle(0.3, mode="s").reset())
m = cl.mesh(sketch, max_area=0.01,
            boundaries={"left": sketch.reset().edges("<X").vals(),
                        "holes": sketch.reset().edges("%CIRCLE").vals()})
assert m.n_triangles > 0
"""

#: the plate, printing its CPU seconds from after ``import cadquery``
TIMED = PLATE.replace("import cad_cornerlop as cl", "import time\n_t0 = time.process_time()\n"
                      "import cad_cornerlop as cl") + "print(time.process_time() - _t0)\n"

STAGES = {
    "base": "import numpy, numba, shapely",
    "import": "import cad_cornerlop",
    "names": "import cad_cornerlop as cl\nfor n in cl.__all__: getattr(cl, n)",
    "cadquery": "import cadquery",
    "mesh": TIMED,
}

PROFILE = """
import time, collections
from numba.core import event

rows = collections.defaultdict(lambda: [0.0, 0])   # name -> [self CPU s, specialisations]
stack = []                                          # [start CPU, time spent in nested compiles]
sigs = collections.defaultdict(list)                # name -> argument types of each specialisation

class Timer(event.Listener):
    def on_start(self, ev):
        stack.append([time.process_time(), 0.0])

    def on_end(self, ev):
        t0, nested = stack.pop()
        total = time.process_time() - t0
        d = ev.data["dispatcher"]
        key = d.py_func.__module__ + "." + d.py_func.__qualname__
        rows[key][0] += total - nested
        rows[key][1] += 1
        sigs[key].append(ev.data["args"])
        if stack:
            stack[-1][1] += total

event.register("numba:compile", Timer())
""" + PLATE + """
for key, (t, n) in sorted(rows.items(), key=lambda kv: -kv[1][0])[:TOP]:
    print(f"{t:8.2f} s  {n:3d}x  {key}")
print(f"{sum(r[0] for r in rows.values()):8.2f} s  {sum(r[1] for r in rows.values()):3d}x  "
      f"all {len(rows)} functions (self compile time, specialisations)")
print("functions compiled more than once, the arguments whose types differ:")
for key, (t, n) in sorted(rows.items(), key=lambda kv: -kv[1][0]):
    if n > 1 and key.startswith("cad_cornerlop"):
        args = sigs[key]
        diff = [i for i in range(min(map(len, args))) if len({str(a[i]) for a in args}) > 1]
        print(f"  {key} ({t:.2f} s, {n}x): " + "; ".join(
            f"arg {i}: " + " / ".join(sorted({str(a[i])[:40] for a in args})) for i in diff))
"""


COUNTED = """
from numba.core import event
compiles = []
class Count(event.Listener):
    def on_start(self, ev): compiles.append(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev): pass
event.register("numba:compile", Count())
""" + TIMED + """
print(len(compiles))
"""


def _stages(import_cache, mesh_cache, counted=False, **run):
    """CPU seconds of each stage, each in a fresh process (``run``: ``_cpu``'s python, cwd);
    ``counted``: the cold mesh also counts the kernels that compiled."""
    t = {}
    for stage in ("base", "import", "names"):
        t[stage], _ = _cpu(STAGES[stage], import_cache, **run)
    t["cadquery"], _ = _cpu(STAGES["cadquery"], mesh_cache, **run)
    t["cold"], out = _cpu(COUNTED if counted else STAGES["mesh"], mesh_cache, capture=True, **run)
    t["cold_in"], *compiled = (float(v) for v in out.split())
    t["compiled"] = int(compiled[0]) if compiled else None
    t["warm"], out = _cpu(STAGES["mesh"], mesh_cache, capture=True, **run)
    t["warm_in"] = float(out)
    return t


def _report(t):
    base, cq = t["base"], t["cadquery"]
    compiled = "" if t["compiled"] is None else f"; {t['compiled']} kernels compiled"
    print("stage                          CPU s   beyond   goal")
    print(f"import numpy, numba, shapely  {base:7.2f}")
    print(f"import cad_cornerlop (cold)   {t['import']:7.2f}            (loads none of them)")
    print(f"  and every public name       {t['names']:7.2f}  {t['names'] - base:7.2f}   <= 3")
    print(f"import cadquery               {cq:7.2f}")
    print(f"first mesh, README plate      {t['cold']:7.2f}  {t['cold'] - cq:7.2f}   <= 30 (aim 10); "
          f"in-process {t['cold_in']:.2f}{compiled}")
    print(f"warm start, README plate      {t['warm']:7.2f}  {t['warm'] - cq:7.2f}   <= 1.5; "
          f"in-process {t['warm_in']:.2f}")


def _cpu(code, cache_dir, capture=False, python=sys.executable, cwd=None):
    """CPU seconds (user + system) of ``python -c code`` in a fresh process."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([python, "-c", code], env=env, check=True, cwd=cwd,
                         stdout=subprocess.PIPE if capture else None, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, out.stdout


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m cad_cornerlop.bench coldstart",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="also list the N functions that take the most compile time")
    ap.add_argument("--keep", metavar="DIR", help="put the caches under DIR and keep them")
    ap.add_argument("--wheel", metavar="FILE", help="measure this wheel, installed in a fresh venv")
    ns = ap.parse_args(argv)
    if ns.wheel:
        return _wheel(os.path.abspath(ns.wheel))
    root = ns.keep or tempfile.mkdtemp(prefix="cornerlop_coldstart_")
    caches = {k: os.path.join(root, k) for k in ("import", "mesh", "profile")}
    for d in caches.values():
        os.makedirs(d, exist_ok=True)
        if os.listdir(d):
            raise SystemExit(f"coldstart: {d} is not empty; the cold stages need an empty cache")

    _report(_stages(caches["import"], caches["mesh"]))
    if ns.profile:
        _, out = _cpu(PROFILE.replace("TOP", str(ns.profile)), caches["profile"], capture=True)
        print(f"\ncompile time per function, cold first mesh (top {ns.profile}):")
        print(out, end="")
    if not ns.keep:
        import shutil

        shutil.rmtree(root, ignore_errors=True)
    return 0


def _wheel(wheel):
    """The stages for an installed wheel (``--wheel``)."""
    import shutil

    root = tempfile.mkdtemp(prefix="cornerlop_wheel_")
    try:
        venv = os.path.join(root, "venv")
        subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", venv], check=True)
        py = os.path.join(venv, "bin", "python")
        subprocess.run([py, "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel],
                       check=True)
        caches = {k: os.path.join(root, k) for k in ("import", "mesh")}
        for d in caches.values():
            os.makedirs(d)
        run = dict(python=py, cwd=root)  # cwd: no source tree on sys.path
        _, where = _cpu("import cad_cornerlop, cad_cornerlop._jit as j\n"
                        "print(cad_cornerlop.__file__, j.bundle_magic() is not None)",
                        caches["import"], capture=True, **run)
        path, bundled = where.split()
        if not path.startswith(venv) or bundled != "True":
            raise SystemExit(f"coldstart --wheel: imported {path}, bundle used: {bundled}")
        t = _stages(caches["import"], caches["mesh"], counted=True, **run)
        print(f"wheel {os.path.basename(wheel)}, installed in a fresh venv, empty numba cache")
        _report(t)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    return 0
