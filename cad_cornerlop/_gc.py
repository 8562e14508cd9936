"""Python's cyclic garbage collector paused for one bulk call."""

import contextlib
import gc
import threading

_lock = threading.Lock()
_depth = 0  # pauses in progress, over all threads
_was_enabled = False  # the collector's state when the first of them began


@contextlib.contextmanager
def paused():
    """The cyclic garbage collector off for the ``with`` block (or the decorated call), back on
    after if it was on.

    Meshing allocates and frees a few Python objects per curve, per OCC edge and per array, all
    freed by their reference counts (nothing here is cyclic garbage: ``gc.collect()`` after a
    paused mesh of a 784-hole plate finds none), yet with a CAD session's heap alive they set off
    full collections that walk every object of the process. Measured on the 6,400-hole CadQuery
    plate (``bench holes``): 0.4-0.6 s of collections in a 3.6-4.2 s mesh, none with the
    collector paused.

    gc's switch belongs to the process, and meshes may run in several threads at once
    (``mesh_many(..., executor="threads")``): one count over all threads, under a lock, so the
    first pause to begin records the state and turns the collector off, and the last to end
    restores it (reading the state and switching it per pause left it off for good when two
    threads interleaved)."""
    global _depth, _was_enabled
    with _lock:
        if _depth == 0:
            _was_enabled = gc.isenabled()
            gc.disable()
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0 and _was_enabled:
                gc.enable()
