"""``mesh_many()``: many sources meshed on a process pool, any executor, or a Dask cluster.

One 2D face meshes in well under a second, so a sweep or a catalogue is many small,
independent jobs. Each source goes to a worker as bytes (pickled; CadQuery / build123d / OCC
shapes as one binary BREP, which the worker reads back), the worker meshes it with
:func:`cad_cornerlop.mesh`, and the mesh comes back as arrays (a :class:`~cad_cornerlop.Mesh`
with no live kernel state). Results arrive in input order; an item that fails gives its error
object in its place and the batch goes on.

When the numba disk cache lacks a kernel, the first item runs alone before the others are
sent: the worker that meets the kernels first compiles them (minutes on an empty cache) and
writes them to the on-disk cache, which every other worker on the same machine then loads (the
package's ``__pycache__``, or ``NUMBA_CACHE_DIR`` when set: give Dask workers the same one).
When every kernel is there (``cornerlop compile`` puts them all there), all workers start at
once and each loads the kernels itself.

A worker process sets its C allocator as :data:`WORKER_MALLOC` says before its first item.
"""

from __future__ import annotations

import os
import pickle
import sys
import threading
import time
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures import as_completed as _cf_as_completed

from .errors import CornerlopError, InputError

__all__ = ["mesh_many", "Deferred", "TransportError", "QUIET_DASK", "WORKER_MALLOC"]


#: Dask settings for a cluster on a small machine, to set (``dask.config.set(QUIET_DASK)``)
#: before the cluster starts: Dask's event-loop tick (20 ms), system monitor (0.5 s) and memory
#: monitor (0.1 s), with the statistical profiler (it samples every worker thread each 10 ms),
#: cost a two-worker LocalCluster 0.08-0.15 CPU s per second of wall clock when idle
#: (scheduler, workers, nannies; 0.014-0.021 with these), and 0.2-0.4 s more than these per
#: airfoil sweep while it runs: CPU that the meshes of a 2-core machine do not get. None of
#: these changes what runs, only how often Dask looks at it.
QUIET_DASK = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
}


#: glibc ``mallopt`` settings that a batch's worker processes (the process pool's, an
#: Executor's, Dask's; not "serial" or threads: those run in your process) make before their
#: first item, and keep: arrays up to ``mmap_threshold`` bytes come from the heap, not from
#: ``mmap``, and the heap keeps up to ``trim_threshold`` bytes free instead of returning them to
#: the system. A mesh allocates and frees megabytes of arrays; with glibc's defaults the
#: system maps fresh pages for many of them (a page fault per 4 KiB page, zeroed): in the
#: airfoil sweep here 150-260 thousand faults and 0.5-0.9 system CPU s of 2.9-4.4, and under
#: Dask, whose nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (which also turns
#: glibc's adaptive thresholds off), 450 thousand and 1.1-1.6 s; with these settings a few
#: thousand and 0.01-0.05 s. The values are glibc's own adaptive ceilings (32 MiB, twice that
#: to trim); a worker keeps up to 64 MiB that it no longer uses. None leaves the workers'
#: allocator alone; without glibc nothing is done.
WORKER_MALLOC = {"mmap_threshold": 32 * 2**20, "trim_threshold": 64 * 2**20}

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's malloc.h
_malloc_set = None  # on a worker: the WORKER_MALLOC it set


def _set_malloc(settings):
    """On a worker: ``mallopt`` as ``settings`` says, once per process and setting (a no-op
    without glibc). Returns whether the settings are in force."""
    global _malloc_set
    if not settings or _malloc_set == settings:
        return bool(settings)
    import ctypes

    try:
        libc = ctypes.CDLL(None)
        libc.gnu_get_libc_version  # noqa: B018  (glibc only: AttributeError elsewhere)
        mallopt = libc.mallopt
    except (AttributeError, OSError, TypeError):  # not glibc: macOS, Windows, musl
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    ok = (mallopt(_M_MMAP_THRESHOLD, int(settings["mmap_threshold"])) == 1
          and mallopt(_M_TRIM_THRESHOLD, int(settings["trim_threshold"])) == 1)
    _malloc_set = dict(settings) if ok else None
    return ok


class TransportError(CornerlopError):
    """A source, an option or a result that cannot be sent between processes (it does not
    pickle: a lambda, an OCC curve evaluator), or a worker that died."""


class Deferred:
    """A source loaded on the worker: subclass it with a ``load()`` that returns
    ``(prcc, info)`` (as :func:`cad_cornerlop.cad.from_cad`; ``info`` may be None), and make
    the subclass importable and its instances picklable (e.g. a file path and options)."""

    def load(self):  # pragma: no cover - the interface
        raise NotImplementedError


def mesh_many(sources, options=None, *, executor=None, jobs=None, progress=None, **overrides):
    """Mesh many sources; an iterator of the results in input order.

    Parameters
    ----------
    sources : iterable
        What :func:`cad_cornerlop.mesh` accepts (PRCC, shapely geometry, file path, CadQuery /
        build123d / OCC object), or a :class:`Deferred`. File paths are read by the worker
        (made absolute here; on a remote Dask worker the file must be at the same path).
    options : None, str, Options or dict, optional
        As :func:`cad_cornerlop.mesh` takes it (None: the default preset; a preset name; an
        :class:`~cad_cornerlop.Options`; a dict of its fields, and ``boundaries`` / ``regions``);
        ``overrides`` go on top. ``boundaries`` / ``regions`` may hold integer ids only: CAD
        edges belong to one sketch.
    executor : None, "serial", concurrent.futures.Executor or dask.distributed.Client
        None: a process pool of ``jobs`` workers (default ``os.cpu_count()``), shut down at the
        end. "serial": one after the other in this thread. A ``ThreadPoolExecutor`` gets the
        sources as they are (meshing is thread-safe, but the kernels hold the GIL: threads
        give no speed-up); any other executor, and a Dask client, get them as bytes.
    jobs : int, optional
        Workers of the default process pool.
    progress : bool, optional
        A progress bar on stderr: None (default) on a terminal only, True always, False never.

    Yields
    ------
    Mesh or Exception
        Per source, in order: its mesh, or the error it raised (a ``CornerlopError`` for bad
        input; :class:`TransportError` if it could not be sent or its worker died). The mesh's
        ``stats`` gain ``"seconds"`` (wall) and ``"cpu_seconds"`` (the worker thread's CPU) of
        reading and meshing it. The mesh of a PRCC has that PRCC (``m.prcc is source``, as
        from :func:`cad_cornerlop.mesh`; it is not sent back). A mesh of another source made
        in another process has ``prcc=None`` when its curves do not pickle (Python-evaluated
        curves such as OCC offset curves: the arrays are all there,
        :meth:`~cad_cornerlop.Mesh.verify` needs the PRCC), and ``options=None`` when its
        size function does not.

    Raises
    ------
    InputError
        Unknown options, option values that do not pickle for a process executor, CAD
        objects in ``boundaries`` / ``regions``: before anything is meshed.

    Examples
    --------
    >>> import shapely
    >>> import cad_cornerlop as cl
    >>> shapes = [shapely.box(0, 0, 1, 1), shapely.Point(0, 0), shapely.box(0, 0, 2, 1)]
    >>> out = list(cl.mesh_many(shapes, executor="serial", max_area=0.1))
    >>> [type(r).__name__ for r in out]
    ['Mesh', 'InputError', 'Mesh']
    """
    kwargs = _options(options, overrides)
    kind = _executor_kind(executor)
    if jobs is not None and executor is not None:
        raise InputError("mesh_many: jobs sets the size of the default process pool; "
                         "with an executor, size the executor instead")
    n_jobs = _jobs(jobs)
    from .prcc import PRCC

    if isinstance(sources, (str, bytes, os.PathLike, PRCC)) or not hasattr(sources, "__iter__"):
        raise InputError(f"mesh_many takes an iterable of sources, got one {type(sources).__name__}: "
                         "put it in a list, or use cl.mesh")
    items = list(sources)
    if kind == "serial":
        tasks = items
    elif kind == "threads":
        tasks = [(_work_in_thread, (src, kwargs)) for src in items]
    else:
        opts_bytes = _dumps_options(kwargs)
        from .refine import driver

        check = bool(driver.CHECK_EVERY_MESH)  # the tests' invariant checker, on workers too
        tasks = [_task(src, opts_bytes, check) for src in items]
    return _results(tasks, items, kwargs, kind, executor, n_jobs, _Progress(len(items), progress))


def _results(tasks, sources, kwargs, kind, executor, n_jobs, bar):
    try:
        if kind == "serial":
            for src in tasks:
                out = _mesh_here(src, kwargs)
                bar.done(out)
                yield out
            return
        own = executor is None
        pool = ProcessPoolExecutor(max_workers=n_jobs, mp_context=_mp_context()) if own else executor
        try:
            yield from _in_order(pool, kind, tasks, sources, bar)
        finally:
            if own:
                pool.shutdown(wait=True, cancel_futures=True)
    finally:
        bar.close()


# ---------------------------------------------------------------------------------------------
# options and executors


def _options(options, overrides) -> dict:
    """The keyword arguments of :func:`cad_cornerlop.mesh` for every item: the resolved
    :class:`~cad_cornerlop.Options` (checked here, once, not on every item) and the groups."""
    from .options import resolve

    overrides = dict(overrides)
    if isinstance(options, dict):
        options = dict(options)
        groups = {k: options.pop(k) for k in ("boundaries", "regions") if k in options}
    else:
        groups = {}
    groups.update({k: overrides.pop(k) for k in ("boundaries", "regions") if k in overrides})
    for name, spec in groups.items():
        for group, ids in (spec or {}).items():
            items = ids if isinstance(ids, (list, tuple, range)) else [ids]
            if not all(isinstance(i, int) or type(i).__module__ == "numpy" for i in items):
                raise InputError(f"mesh_many: {name}[{group!r}] must be integer ids: CAD edges and "
                                 "faces belong to one sketch, not to every source of a batch")
    opts = resolve(options, overrides)
    if isinstance(opts.max_edge, tuple):
        raise InputError("mesh_many: max_edge by CAD selection names edges of one sketch; use "
                         "curve indices or group names")
    return {"options": opts, **groups}


def _executor_kind(executor) -> str:
    if executor is None:
        return "processes"
    if isinstance(executor, str):
        if executor != "serial":
            raise InputError(f"executor must be None, 'serial', an Executor or a dask Client, got {executor!r}")
        return "serial"
    if isinstance(executor, ThreadPoolExecutor):
        return "threads"
    if isinstance(executor, Executor):
        return "processes"
    if type(executor).__module__.split(".")[0] == "distributed" and hasattr(executor, "submit"):
        return "dask"
    raise InputError(f"executor must be None, 'serial', a concurrent.futures.Executor or a "
                     f"dask.distributed.Client, got {type(executor).__name__}")


def _mp_context():
    """The platform's way to start workers, except fork while other threads run (a Dask client,
    say): a child forked then can inherit a lock held by one of them. Forked workers share the
    kernels compiled here; forkserver's load them from the numba disk cache."""
    import multiprocessing as mp

    if mp.get_start_method(allow_none=False) == "fork" and threading.active_count() > 1:
        return mp.get_context("forkserver")
    return mp.get_context()


def _jobs(jobs) -> int:
    if jobs is None:
        return os.cpu_count() or 1
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"jobs must be a positive number of worker processes, got {jobs!r}")
    return jobs


def _dumps(obj) -> bytes:
    """pickle, else cloudpickle (closures, lambdas) when it is installed (it comes with dask)."""
    try:
        return pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as first:
        try:
            import cloudpickle
        except ImportError:
            raise first from None
        return cloudpickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)


def _dumps_options(kw) -> bytes:
    try:
        return _dumps(kw)
    except Exception as exc:
        raise InputError(f"mesh_many: the options cannot be sent to worker processes ({exc}); "
                         "pass a module-level size function, install cloudpickle "
                         "(pip install 'cad_cornerlop[dask]'), or use executor='serial'") from exc


# ---------------------------------------------------------------------------------------------
# transport: source -> task (here), task -> result bytes (worker), bytes -> result (here)


def _task(src, opts_bytes, check):
    """``(function, args)`` for the worker, or the TransportError the item gives."""
    from .cad import is_cad, to_brep_bytes
    from .prcc import PRCC

    try:
        if is_cad(src):
            return _work, ("brep", to_brep_bytes(src), opts_bytes, check)
        if isinstance(src, (str, os.PathLike)):
            src = os.path.abspath(os.fspath(src))
        how = "prcc" if isinstance(src, PRCC) else "pickle"  # its mesh comes back without it
        return _work, (how, _dumps(src), opts_bytes, check)
    except CornerlopError as exc:
        return exc
    except Exception as exc:
        return TransportError(f"cannot send a {type(src).__name__} to a worker process: "
                              f"{type(exc).__name__}: {exc}; executor='serial' meshes it here")


def _mesh_here(src, kwargs):
    """Mesh one source in this thread: the Mesh (with its timing in ``stats``) or the error."""
    from .api import mesh

    t0, c0 = time.perf_counter(), time.thread_time()
    try:
        if isinstance(src, Deferred):
            prcc, info = src.load()
            m = mesh(prcc, **kwargs)
            if info is not None:
                m.plane = info.plane
        else:
            m = mesh(src, **kwargs)
    except Exception as exc:  # the item's error, whatever it is: the batch goes on
        return exc
    m.stats = {**m.stats, "seconds": time.perf_counter() - t0, "cpu_seconds": time.thread_time() - c0}
    return m


def _work_in_thread(src, kwargs):
    return _mesh_here(src, kwargs)


def _work(how, payload, opts_bytes, check):
    """On the worker: rebuild the source, mesh it, and return the result pickled (a Mesh
    without its PRCC if that is the source, a PRCC the caller has, or does not pickle; an error
    that does not pickle as a TransportError with its text)."""
    from .refine import driver

    driver.CHECK_EVERY_MESH = check
    try:
        if how == "brep":
            from .cad import from_brep_bytes

            src = from_brep_bytes(payload)
        else:
            src = pickle.loads(payload)
        kwargs = pickle.loads(opts_bytes)
    except Exception as exc:
        out = TransportError(f"the worker could not rebuild the source: {type(exc).__name__}: {exc}")
    else:
        out = _mesh_here(src, kwargs)
        if how == "prcc" and getattr(out, "prcc", None) is src:
            out.prcc = None  # the caller has it: the source (see _in_order)
    return _dumps_result(out)


def _dumps_result(out) -> bytes:
    mesh = getattr(out, "result", None) if isinstance(out, Exception) else out
    try:
        return pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        pass
    # Python-evaluated curves (closures over OCC evaluators) stay here, then the options if
    # their size function does not pickle (the caller has them)
    for attr in ("prcc", "options"):
        if mesh is not None and getattr(mesh, attr, None) is not None:
            setattr(mesh, attr, None)
            try:
                return pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
            except Exception:
                pass
    text = f"{type(out).__name__}: {out}" if isinstance(out, Exception) else f"a {type(out).__name__}"
    return pickle.dumps(TransportError(f"the worker's result could not be sent back ({text})"))


def _loads_result(data):
    try:
        return pickle.loads(data)
    except Exception as exc:
        return TransportError(f"the worker's result could not be read: {type(exc).__name__}: {exc}")


# ---------------------------------------------------------------------------------------------
# scheduling


def _workers(pool, kind) -> int:
    if kind == "dask":
        return max(1, sum(pool.nthreads().values()))
    return getattr(pool, "_max_workers", None) or os.cpu_count() or 1


def _chunks(todo, n_workers, threads, solo):
    """The first item alone when ``solo`` (it fills the numba cache), then chunks of the rest,
    largest first ("guided"): a task costs a round trip (on Dask here 7 ms of CPU, client,
    scheduler and worker, even for a task that does nothing), so items go in chunks, and the
    chunks shrink toward the end (half of what is left per worker, at most 16 items) so that no
    worker is left with a long last chunk while the others wait: 104 airfoils on 2 workers go
    as 16, 16, 16, 14, 10, 8, 6, 4, 3, 2, 2, then 1 each (18 tasks; a quarter per worker made
    31)."""
    first, rest = (todo[:1], todo[1:]) if solo else ([], todo)
    out = [first] * bool(first)
    k = 0
    while k < len(rest):
        left = len(rest) - k
        size = 1 if threads else max(1, min(16, left // (2 * n_workers)))
        out.append(rest[k:k + size])
        k += size
    return out


def _run_chunk(tasks, malloc=None):
    """On the worker: the allocator set (:data:`WORKER_MALLOC`), then the tasks of one chunk,
    one after the other."""
    _set_malloc(malloc)
    return [fn(*args) for fn, args in tasks]


def _kernels_cached() -> bool:
    """Has every kernel of the package machine code for its current source, in the numba disk
    cache or compiled in this process (the kernels only the tests call aside)? Then a batch
    need not run its first item alone: each worker loads the kernels, none compiles. About
    20 ms beyond importing the kernels' modules, which a worker needs anyway."""
    from . import precompile as P

    P._import_kernel_modules()
    return all(P._ready(d) for name, d in P.kernels().items() if name not in P.TEST_ONLY)


def _solo_first(pool, kind) -> bool:
    """Must the first item run alone, because some worker would compile kernels? Threads share
    this process's kernels (numba compiles each once, under its lock); processes of this
    machine share its disk cache; each Dask worker is asked (its own cache directory, maybe
    its own machine), by a task that waits for no other."""
    if kind == "threads":
        return False
    if kind != "dask":
        return not _kernels_cached()
    workers = list(pool.scheduler_info().get("workers", ()))
    if not workers:  # none yet (a cluster scaling up): the first to come fills the cache
        return True
    futs = [pool.submit(_kernels_cached, workers=[w], allow_other_workers=False, pure=False)
            for w in workers]
    try:
        return not all(pool.gather(futs))
    except Exception:  # a worker left meanwhile: be careful
        return True


def _in_order(pool, kind, tasks, sources, bar):
    """Submit the tasks (the first alone if a worker must compile kernels, so that one worker
    fills the numba cache for the others, then the rest in chunks), and yield each result as
    soon as it and all before it are in. A mesh of a PRCC comes back without it: the source
    goes back in (``m.prcc is source``, as from :func:`cad_cornerlop.mesh`)."""
    results, pending = {}, {}
    for i, t in enumerate(tasks):
        if isinstance(t, Exception):
            results[i] = t
            bar.done(t)
    todo = [i for i, t in enumerate(tasks) if not isinstance(t, Exception)]
    solo = bool(todo) and _solo_first(pool, kind)
    chunks = _chunks(todo, _workers(pool, kind), kind == "threads", solo)
    malloc = None if kind == "threads" else WORKER_MALLOC

    def submit(chunk):
        args = ([tasks[i] for i in chunk], malloc)
        fut = pool.submit(_run_chunk, *args, pure=False) if kind == "dask" else pool.submit(_run_chunk, *args)
        pending[fut] = chunk

    def collect(fut):
        chunk = pending.pop(fut)
        try:
            outs = fut.result()
        except Exception as exc:  # the worker died, or the executor failed the task
            outs = [TransportError(f"item {i}: the worker failed: {type(exc).__name__}: {exc}")
                    for i in chunk]
        for i, out in zip(chunk, outs):
            if kind != "threads" and isinstance(out, bytes):
                out = _loads_result(out)
                if tasks[i][1][0] == "prcc" and getattr(out, "prcc", 0) is None:
                    out.prcc = sources[i]
            results[i] = out
            bar.done(out)

    nxt = 0
    try:
        if solo:
            submit(chunks[0])
            collect(next(iter(pending)))  # waits for it
        for chunk in chunks[solo:]:
            submit(chunk)
        done = iter(_as_completed(list(pending), kind))  # one iterator: O(n) bookkeeping
        while nxt < len(tasks):
            if nxt in results:
                yield results.pop(nxt)
                nxt += 1
            else:
                collect(next(done))
    finally:
        for fut in list(pending):
            fut.cancel()


def _as_completed(futs, kind):
    if kind == "dask":
        from distributed import as_completed

        return as_completed(futs)
    return _cf_as_completed(futs)


# ---------------------------------------------------------------------------------------------


class _Progress:
    """``meshed 37/120, 2 failed, 12 s, ~28 s left`` on stderr, redrawn in place."""

    def __init__(self, total, show):
        self.total, self.n, self.failed = total, 0, 0
        self.show = (sys.stderr.isatty() if show is None else bool(show)) and total > 0
        self.t0 = time.perf_counter()
        self.lock = threading.Lock()
        self.drawn = 0.0

    def done(self, out):
        with self.lock:
            self.n += 1
            self.failed += isinstance(out, Exception)
            now = time.perf_counter()
            if self.show and (now - self.drawn > 0.1 or self.n == self.total):
                self.drawn = now
                el = now - self.t0
                left = el / self.n * (self.total - self.n)
                sys.stderr.write(f"\r\x1b[Kmeshed {self.n}/{self.total}, {self.failed} failed, "
                                 f"{el:.0f} s, ~{left:.0f} s left")
                sys.stderr.flush()

    def close(self):
        if self.show and self.n:
            sys.stderr.write("\n")
            sys.stderr.flush()
