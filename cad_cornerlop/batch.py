"""``mesh_many()``: many sources meshed on a process pool, any executor, or a Dask cluster.

One 2D face meshes in well under a second, so a sweep or a catalogue is many small,
independent jobs. Each source goes to a worker as bytes (pickled; CadQuery / build123d / OCC
shapes as one binary BREP, which the worker reads back), the worker meshes it with
:func:`cad_cornerlop.mesh`, and the mesh comes back as arrays (a :class:`~cad_cornerlop.Mesh`
with no live kernel state). Results arrive in input order; an item that fails gives its error
object in its place and the batch goes on.

The first item runs alone before the others are sent: a worker that meets the numba kernels
first compiles them (minutes on an empty cache) and writes them to the on-disk cache, which
every other worker on the same machine then loads (the package's ``__pycache__``, or
``NUMBA_CACHE_DIR`` when set: give Dask workers the same one).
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

__all__ = ["mesh_many", "Deferred", "TransportError", "QUIET_DASK"]


#: Dask settings for a cluster on a small machine, to set (``dask.config.set(QUIET_DASK)``)
#: before the cluster starts: Dask's event-loop tick (20 ms), system monitor (0.5 s) and memory
#: monitor (0.1 s) cost a two-worker LocalCluster 0.23 CPU s per second of wall clock when idle
#: (scheduler, workers, nannies; 0.04 with these), a tenth of a 2-core machine that the meshes
#: do not get; the statistical profiler samples every worker thread each 10 ms. None of these
#: changes what runs, only how often Dask looks at it.
QUIET_DASK = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
}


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
        reading and meshing it. A mesh made in another process has ``prcc=None`` when its
        curves do not pickle (Python-evaluated curves such as OCC offset curves: the arrays
        are all there, :meth:`~cad_cornerlop.Mesh.verify` needs the PRCC), and
        ``options=None`` when its size function does not.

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
    return _results(tasks, kwargs, kind, executor, n_jobs, _Progress(len(items), progress))


def _results(tasks, kwargs, kind, executor, n_jobs, bar):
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
            yield from _in_order(pool, kind, tasks, bar)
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

    try:
        if is_cad(src):
            return _work, ("brep", to_brep_bytes(src), opts_bytes, check)
        if isinstance(src, (str, os.PathLike)):
            src = os.path.abspath(os.fspath(src))
        return _work, ("pickle", _dumps(src), opts_bytes, check)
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
    without its PRCC if that does not pickle; an error that does not pickle as a
    TransportError with its text)."""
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


def _chunks(todo, n_workers, threads):
    """The first item alone (it fills the numba cache), then chunks of the rest, largest first
    ("guided"): a task per item costs a round trip (milliseconds on Dask), so an item that
    meshes in milliseconds goes with others, and the chunks shrink toward the end (a quarter
    of what is left per worker, at most 16 items) so that no worker is left with a long last
    chunk while the others wait: 103 airfoils on 2 workers go as 12, 11, 10, 8, ..., 2, 1, 1."""
    first, rest = todo[:1], todo[1:]
    out = [first] * bool(first)
    k = 0
    while k < len(rest):
        left = len(rest) - k
        size = 1 if threads else max(1, min(16, left // (4 * n_workers)))
        out.append(rest[k:k + size])
        k += size
    return out


def _run_chunk(tasks):
    """On the worker: the tasks of one chunk, one after the other."""
    return [fn(*args) for fn, args in tasks]


def _in_order(pool, kind, tasks, bar):
    """Submit the tasks (the first alone, so that one worker fills the numba cache for the
    others, then the rest in chunks), and yield each result as soon as it and all before it
    are in."""
    results, pending = {}, {}
    for i, t in enumerate(tasks):
        if isinstance(t, Exception):
            results[i] = t
            bar.done(t)
    todo = [i for i, t in enumerate(tasks) if not isinstance(t, Exception)]
    chunks = _chunks(todo, _workers(pool, kind), kind == "threads")

    def submit(chunk):
        args = ([tasks[i] for i in chunk],)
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
            results[i] = out
            bar.done(out)

    nxt = 0
    try:
        if chunks:
            submit(chunks[0])
            collect(next(iter(pending)))  # waits for it
        for chunk in chunks[1:]:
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
