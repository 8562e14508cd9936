"""Shipped benchmarks: ``python -m cad_cornerlop.bench NAME [options]`` (see ``--help``).

Each benchmark is a module of this package with a ``main(argv)`` function, registered by name in
:data:`cad_cornerlop.bench.__main__.BENCHMARKS`.
"""

import time


def least_cpu(f, repeat):
    """``(the least CPU seconds of repeat calls of f(), the last result)`` (``time.process_time``:
    steadier than the wall clock on a shared machine)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.process_time()
        out = f()
        best = min(best, time.process_time() - t)
    return best, out
