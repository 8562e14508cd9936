"""Batch throughput: the NACA 4-digit sweep by ``mesh_many`` serial, on a process pool and on a
two-worker Dask LocalCluster; the overhead per item of each on a tiny mesh.

``python -m cad_cornerlop.bench batch [--jobs 2] [--repeat 3] [--only sweep,overhead]``

- sweep: the 104 airfoils of ``demo.naca4_family()`` in the far-field box, with the options of
  ``examples/airfoil_sweep.py`` (min_angle 25, ``demo.graded_size(0.015, 0.3, 0.25)``): meshes
  per second and triangles per second of each way, the speed-up over serial (goals: >= 1.7 for
  ``--jobs 2``, >= 1.6 for two Dask workers, on a 2-core machine), and a check that every mesh
  is identical (points, triangles, edges) to the serial one. Dask with its defaults and with
  :data:`cad_cornerlop.batch.QUIET_DASK`, each as a fresh cluster's start-up and first batch
  (once) and as a cluster kept up across batches (an optimisation loop: the least of
  ``--repeat``);
- overhead: ``--tiny`` unit squares of a few triangles: (time - serial time) / items for the
  pool (start-up included) and for Dask (cluster up).

Both end by serial again with this process's allocator set as the batch's workers set theirs
(:data:`cad_cornerlop.batch.WORKER_MALLOC`): the like-for-like reference, which tells the
parallel speed-up apart from the allocator's.

Times are the least of ``--repeat`` runs (wall clock and CPU each), after a warm-up. Beside the
wall clock, the CPU seconds of every process of a run (this one, which hosts a LocalCluster's
scheduler and nannies, and the pool's or Dask's workers, each counted once) give what the run
would take on ``--jobs`` cores of its own; on a machine shared with other work only those are
trustworthy (the load average is printed). The sources are built before the clock starts. Dask
needs ``dask[distributed]``. On a quiet machine ``python -m cad_cornerlop.bench batch --only
sweep`` gives the wall-clock ratios.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

#: the options of examples/airfoil_sweep.py: min angle 25, graded_size(0.015, 0.3, 0.25)
MIN_ANGLE, GRADING = 25.0, (0.015, 0.3, 0.25)
_ARRAYS = ("points", "triangles", "regions", "edges", "edge_curve", "edge_param")


def _same(a, b) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in _ARRAYS)


def _children_cpu() -> float:
    """CPU seconds of this process's children so far: the ones it reaped, and (with psutil)
    the live ones with what they reaped (a forkserver's workers are its children, not ours)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = r.ru_utime + r.ru_stime
    try:
        import psutil
    except ImportError:
        return total
    for child in psutil.Process().children():
        try:
            t = child.cpu_times()
        except psutil.Error:  # it ended meanwhile: counted by the next getrusage
            continue
        total += t.user + t.system + t.children_user + t.children_system
    return total


def _dask_cpu(client) -> float:
    """CPU seconds so far of the Dask worker processes and their nannies, this process (which
    hosts a LocalCluster's scheduler and nannies) not included: each process once."""
    def own():
        import psutil

        out = {}
        for p in (psutil.Process(), psutil.Process().parent()):
            t = p.cpu_times()
            out[p.pid] = t.user + t.system
        return out

    seen = {}
    for per_pid in client.run(own).values():
        seen.update(per_pid)
    seen.pop(os.getpid(), None)
    return sum(seen.values())


def _measure(run, repeat, other_cpu):
    """``repeat`` runs of ``run()`` (a list of results): ``(wall, cpu, results, split)``, the
    least wall time and the least CPU seconds (each the least disturbed by other work), cpu the
    CPU of this process plus ``other_cpu()`` (the workers) over a run, and the results and
    ``split``, ``(this process, the others)``, of that least-CPU run."""
    wall, cpu, out, split = np.inf, np.inf, None, None
    for _ in range(repeat):
        w0, c0, o0 = time.perf_counter(), time.process_time(), other_cpu()
        res = run()
        wall = min(wall, time.perf_counter() - w0)
        here, other = time.process_time() - c0, other_cpu() - o0
        if here + other < cpu:
            cpu, split, out = here + other, (here, other), res
    return wall, cpu, out, split


def _idle_rate(client, seconds=3.0) -> float:
    """CPU seconds per second that the Dask processes (scheduler here, workers, nannies) spend
    doing nothing: heartbeats and monitors, which grow with the wall clock, not the work."""
    c0, o0, w0 = time.process_time(), _dask_cpu(client), time.perf_counter()
    time.sleep(seconds)
    return (time.process_time() - c0 + _dask_cpu(client) - o0) / (time.perf_counter() - w0)


def _dask_cluster(n, quiet=True):
    """A LocalCluster of ``n`` single-thread worker processes, with Dask's defaults or (``quiet``)
    with :data:`cad_cornerlop.batch.QUIET_DASK`: no statistical profiler (it samples the
    worker threads every 10 ms: the meshes took twice the wall time with it here, on a loaded
    machine), slower ticks and monitors."""
    import dask
    from distributed import Client, LocalCluster

    from ..batch import QUIET_DASK

    with dask.config.set(QUIET_DASK if quiet else {}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, worker_dashboard_address=None)
        return cluster, Client(cluster)


def _cache_stats():
    """On a worker: numba cache hits and misses of the package's kernels there (a kernel
    loaded from the disk cache is a hit; one compiled, a miss)."""
    from .. import precompile

    hits = misses = 0
    for d in precompile.kernels().values():
        hits += sum(d.stats.cache_hits.values())
        misses += sum(d.stats.cache_misses.values())
    return hits, misses


def _meshes_cpu(out) -> float:
    return sum(m.stats["cpu_seconds"] for m in out if not isinstance(m, Exception))


def _set_own_malloc():
    """This process's allocator as the batch's workers set theirs (for the second serial
    reference); irreversible, hence last."""
    from ..batch import WORKER_MALLOC, _set_malloc

    return _set_malloc(WORKER_MALLOC)


def sweep(jobs, repeat, use_dask=True):
    """The sweep serial, on ``jobs`` processes, on ``jobs`` Dask workers (a fresh cluster's
    first batch, then the steady state of a cluster kept up), and serial again with this
    process's allocator set as the workers set theirs (:data:`cad_cornerlop.batch.WORKER_MALLOC`).

    Besides the wall clock, the CPU seconds of all the processes of each run (this one, which
    also hosts a LocalCluster's scheduler and nannies, and the workers) give the speed-up the
    run would have on ``jobs`` cores of its own: T = (CPU + first) / jobs, ``first`` the CPU
    of the first item when it runs alone (the numba cache lacked a kernel). For Dask the idle
    CPU of its processes (measured beforehand, per second of wall clock) is taken out of the
    run's CPU and put back at the estimated wall clock: T = (CPU - idle * wall + first) /
    (jobs - idle)."""
    import cad_cornerlop as cl
    from cad_cornerlop import demo

    from ..batch import _kernels_cached

    codes = demo.naca4_family()
    options = {"min_angle": MIN_ANGLE, "size": demo.graded_size(*GRADING)}
    t0 = time.process_time()
    srcs = [demo.naca4(c) for c in codes]
    build = time.process_time() - t0
    for s in srcs[:2]:  # warm-up: compile / load the kernels here
        cl.mesh(s, **options)
    solo = not _kernels_cached()
    print(f"sweep: {len(srcs)} NACA airfoils, min angle {MIN_ANGLE}, graded_size{GRADING}, least "
          f"of {repeat} (building the sources: {build:.2f} s CPU, not counted); numba cache "
          f"{'incomplete: the first item runs alone' if solo else 'complete'}; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    refs = {}  # name -> (wall, cpu) of the serial references
    runs = []  # (name, wall, estimated T) of the parallel runs

    def line(name, wall, cpu, out, est=None, cores=1, extra=""):
        ok = [m for m in out if not isinstance(m, Exception)]
        tri = sum(m.n_triangles for m in ok)
        est = cpu if est is None else est
        ref = refs.get("serial", (wall, est))
        if "serial" not in refs:
            same = "(the reference)"
        else:
            n_same = sum(isinstance(a, cl.Mesh) and isinstance(b, cl.Mesh) and _same(a, b)
                         for a, b in zip(out, serial_out))
            same = f"identical to serial: {n_same}/{len(out)}"
        print(f"  {name:22s} wall {wall:6.2f} s ({len(ok) / wall:5.1f} meshes/s, {tri / wall:7.0f} "
              f"triangles/s, x{ref[0] / wall:4.2f});  CPU {cpu:6.2f} s, on {cores} core(s) of its "
              f"own {est:5.2f} s ({len(ok) / est:5.1f} meshes/s, {tri / est:7.0f} triangles/s, "
              f"x{ref[1] / est:4.2f});  load {os.getloadavg()[0]:.1f};  {len(out) - len(ok)} "
              f"failed;  {same}{extra}")

    def first_cpu(out):
        return out[0].stats["cpu_seconds"] if solo and isinstance(out[0], cl.Mesh) else 0.0

    run = lambda: list(cl.mesh_many(srcs, options, executor="serial", progress=False))  # noqa: E731
    wall, cpu, serial_out, _ = _measure(run, repeat, lambda: 0.0)
    line("serial", wall, cpu, serial_out, extra=f";  meshes {_meshes_cpu(serial_out):.2f} s")
    refs["serial"] = (wall, cpu)
    run = lambda: list(cl.mesh_many(srcs, options, jobs=jobs, progress=False))  # noqa: E731
    wall, cpu, out, _ = _measure(run, repeat, _children_cpu)
    est = (cpu + first_cpu(out)) / jobs
    runs.append((f"--jobs {jobs}", wall, est))
    line(f"--jobs {jobs}", wall, cpu, out, est, jobs)
    if use_dask:
        for quiet in (False, True):  # after the pool: with Dask's threads running, the pool would not fork
            if not _dask_sweep(jobs, repeat, quiet, srcs, options, line, runs, first_cpu):
                break

    def serial_with_workers_malloc():
        """The same allocator settings as the workers: what the parallel runs gain by running
        in parallel, the allocator's gain aside. Irreversible in this process, hence last."""
        _set_own_malloc()
        run = lambda: list(cl.mesh_many(srcs, options, executor="serial", progress=False))  # noqa: E731
        wall, cpu, out, _ = _measure(run, repeat, lambda: 0.0)
        print("sweep again:")
        line("serial, workers' malloc", wall, cpu, out, extra=f";  meshes {_meshes_cpu(out):.2f} s")
        print(f"  over serial with the workers' malloc ({wall:.2f} s wall, {cpu:.2f} s CPU): "
              + ", ".join(f"{name} x{wall / w:4.2f} wall, x{cpu / e:4.2f} CPU" for name, w, e in runs))

    return serial_with_workers_malloc


def _dask_sweep(jobs, repeat, quiet, srcs, options, line, runs, first_cpu):
    """The sweep on a fresh LocalCluster (start-up and first batch, once), then on the same
    cluster kept up (least of ``repeat``). False if Dask is not installed."""
    import cad_cornerlop as cl

    what = "quiet" if quiet else "dflt"
    c0, w0 = time.process_time(), time.perf_counter()
    try:
        cluster, client = _dask_cluster(jobs, quiet)
    except ImportError as exc:
        print(f"  dask: skipped ({exc})")
        return False
    try:
        w_up, c_up = time.perf_counter() - w0, time.process_time() - c0
        workers_up = _dask_cpu(client)  # their CPU since they started
        out = list(cl.mesh_many(srcs, options, executor=client, progress=False))
        wall, here, workers = time.perf_counter() - w0, time.process_time() - c0, _dask_cpu(client)
        cpu = here + workers
        est = (cpu + first_cpu(out)) / jobs
        runs.append((f"dask {what} fresh", wall, est))
        line(f"dask, {jobs} w, {what}, fresh", wall, cpu, out, est, jobs,
             f";  start-up {w_up:.2f} s wall, {c_up + workers_up:.2f} s CPU (workers "
             f"{workers_up:.2f}), then meshes {_meshes_cpu(out):.2f} s, workers beside them "
             f"{workers - workers_up - _meshes_cpu(out):.2f} s, this process {here - c_up:.2f} s")
        idle = _idle_rate(client)
        run = lambda: list(cl.mesh_many(srcs, options, executor=client, progress=False))  # noqa: E731
        wall, cpu, out, (here, workers) = _measure(run, repeat, lambda: _dask_cpu(client))
        est = (cpu - idle * wall + first_cpu(out)) / (jobs - idle)
        runs.append((f"dask {what} steady", wall, est))
        line(f"dask, {jobs} w, {what}, kept up", wall, cpu, out, est, jobs,
             f";  meshes {_meshes_cpu(out):.2f} s, workers beside them "
             f"{workers - _meshes_cpu(out):.2f} s, this process (client, scheduler, nannies) "
             f"{here:.2f} s, idle {idle:.3f} CPU s per s;  numba cache (hits, misses) per "
             f"worker {sorted(client.run(_cache_stats).values())}")
    finally:
        client.close()
        cluster.close()
    return True


def overhead(repeat, n, use_dask=True):
    """Per item, over serial: the CPU (all processes) and the wall time of a process pool and
    of Dask, one worker each, on ``n`` unit squares. Returns what to run last: the same over
    serial with this process's allocator set as the workers set theirs."""
    import shapely

    import cad_cornerlop as cl

    srcs = [shapely.box(0, 0, 1, 1)] * n
    kw = {"max_area": 0.5}
    tri = cl.mesh(srcs[0], **kw).n_triangles
    serial = lambda: list(cl.mesh_many(srcs, kw, executor="serial", progress=False))  # noqa: E731
    w_s, c_s, _, _ = _measure(serial, repeat, lambda: 0.0)
    print(f"overhead: {n} unit squares of {tri} triangles; serial {1e3 * w_s / n:.3f} ms wall, "
          f"{1e3 * c_s / n:.3f} ms CPU per item; load average {os.getloadavg()[0]:.1f}")
    got = []  # (name, wall, cpu, cpu without the idle)
    w, c, _, _ = _measure(lambda: list(cl.mesh_many(srcs, kw, jobs=1, progress=False)), repeat,
                          _children_cpu)
    got.append(("process pool, 1 worker (start-up included)", w, c, c))
    if use_dask:
        try:
            cluster, client = _dask_cluster(1)
        except ImportError as exc:
            print(f"  dask: skipped ({exc})")
            cluster = None
        if cluster is not None:
            try:
                list(cl.mesh_many(srcs[:4], kw, executor=client, progress=False))  # warm
                idle = _idle_rate(client)
                w, c, _, _ = _measure(lambda: list(cl.mesh_many(srcs, kw, executor=client, progress=False)),
                                      repeat, lambda: _dask_cpu(client))
                got.append((f"dask, 1 worker, QUIET_DASK (cluster up; idle {idle:.3f} CPU s per s)",
                            w, c, c - idle * w))
            finally:
                client.close()
                cluster.close()

    def show(ws, cs, what):
        for name, w, c, c_busy in got:
            print(f"  {name}: +{1e3 * (c - cs) / n:.3f} ms CPU (+{1e3 * (c_busy - cs) / n:.3f} "
                  f"without the idle), +{1e3 * (w - ws) / n:.3f} ms wall per item, over {what}")

    show(w_s, c_s, "serial")

    def over_serial_with_workers_malloc():
        _set_own_malloc()
        w_m, c_m, _, _ = _measure(serial, repeat, lambda: 0.0)
        print(f"overhead again: serial with the workers' malloc {1e3 * w_m / n:.3f} ms wall, "
              f"{1e3 * c_m / n:.3f} ms CPU per item; load average {os.getloadavg()[0]:.1f}")
        show(w_m, c_m, "serial with the workers' malloc")

    return over_serial_with_workers_malloc


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m cad_cornerlop.bench batch", description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2, help="worker processes / Dask workers (default 2)")
    p.add_argument("--repeat", type=int, default=3, help="runs of each, the least wall and CPU are kept (default 3)")
    p.add_argument("--tiny", type=int, default=200, help="items of the overhead run (default 200)")
    p.add_argument("--only", default="sweep,overhead", help="comma-separated: sweep, overhead")
    p.add_argument("--no-dask", action="store_true", help="skip the Dask runs")
    p.add_argument("--first-alone", action="store_true", help="run the first item alone as with "
                   "an incomplete numba cache, to compare")
    a = p.parse_args(argv)
    if a.first_alone:
        from .. import batch

        batch._solo_first = lambda pool, kind: True
        batch._kernels_cached = lambda: False  # for the estimate on cores of their own
    parts = set(a.only.split(","))
    last = []  # the runs under the workers' allocator settings, which this process keeps
    if "sweep" in parts:
        last.append(sweep(a.jobs, a.repeat, not a.no_dask))
    if "overhead" in parts:
        last.append(overhead(a.repeat, a.tiny, not a.no_dask))
    for run in last:
        run()
    return 0
