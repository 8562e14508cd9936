"""Dispatcher: ``python -m cad_cornerlop.bench NAME [options]`` runs ``BENCHMARKS[NAME].main``."""

import argparse
import importlib
import sys

# name -> module (in this package) with a ``main(argv)``; add a line to register a benchmark.
BENCHMARKS = {
    "delaunay": "cad_cornerlop.bench.delaunay",
    "holes": "cad_cornerlop.bench.holes",
    "coldstart": "cad_cornerlop.bench.coldstart",
    "refine": "cad_cornerlop.bench.refine",
    "batch": "cad_cornerlop.bench.batch",
    "io": "cad_cornerlop.bench.io",
    "quality": "cad_cornerlop.bench.quality",
}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(
        prog="python -m cad_cornerlop.bench",
        description="Run one of the shipped benchmarks; NAME --help shows its options.",
    )
    parser.add_argument("name", choices=sorted(BENCHMARKS), help="benchmark to run")
    parser.add_argument("args", nargs=argparse.REMAINDER, help="options of the benchmark")
    ns = parser.parse_args(argv[:1])
    return importlib.import_module(BENCHMARKS[ns.name]).main(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
