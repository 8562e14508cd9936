"""Python's cyclic garbage collector paused for one bulk call."""

import contextlib
import gc


@contextlib.contextmanager
def paused():
    """The cyclic garbage collector off for the ``with`` block (or the decorated call), back on
    after if it was on; nested uses leave it to the outermost.

    Meshing allocates and frees a few Python objects per curve, per OCC edge and per array, all
    freed by their reference counts (nothing here is cyclic garbage), yet with a CAD session's
    heap alive they set off full collections that walk every object of the process. Measured on
    the 6,400-hole CadQuery plate (``bench holes``): 0.4-0.6 s of collections in a 3.6-4.2 s
    mesh, none with the collector paused. gc's switch is the process's: another thread's mesh
    may turn it back on early, which only costs that time."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
