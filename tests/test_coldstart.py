"""The first run: a cheap import, the compile notice and its time, Ctrl-C at any moment, and
``cornerlop compile`` reaching every kernel."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import cad_cornerlop as cl
from cad_cornerlop import cli

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _python(code, **kw):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=300, **kw)


def test_import_loads_no_numba_and_compiles_nothing():
    r = _python("import sys, cad_cornerlop as cl\n"
                "print(sorted(m for m in ('numba', 'scipy', 'numpy') if m in sys.modules))\n"
                "cl.Options\n"  # a public name imports its module on first use
                "print('numpy' in sys.modules, 'numba' in sys.modules)")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[:2] == ["[]", "True False"]


def test_mesh_is_the_function_whatever_is_imported_first():
    # the Mesh class lives in cad_cornerlop.result: no submodule shares the function's name,
    # so importing the modules that use the class first leaves cl.mesh the function
    r = _python("import cad_cornerlop.result, cad_cornerlop.io, sys, cad_cornerlop as cl\n"
                "print(callable(cl.mesh), 'cad_cornerlop.mesh' in sys.modules,\n"
                "      cl.mesh.__module__, cl.Mesh.__module__)")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "False", "cad_cornerlop.api", "cad_cornerlop.result"]


def test_compile_watch_tells_once_and_times(capsys):
    from numba import njit

    args = cli.build_parser().parse_args(["demo"])

    def fresh(x):  # a new function: nothing cached, so calling it compiles
        return x + 1

    with cli._watch_compilation(args) as watch:
        cl.delaunay(np.random.default_rng(0).random((10, 2)))  # compiled or cached: no matter
        before = watch.seconds
        f = njit(fresh)
        assert f(1) == 2 and njit(lambda x: x * 2)(2) == 4
    err = capsys.readouterr().err
    assert watch.seconds > before
    assert err.count(cli.COMPILING) == 1  # two compilations, one notice
    with cli._watch_compilation(args) as idle:
        assert f(2) == 3  # compiled already
    assert idle.seconds == 0.0 and capsys.readouterr().err == ""


OBJMODE_KERNEL = """
import numba
from numba import objmode

@numba.njit(cache=True)
def calls_back(x):
    with objmode(y="float64"):
        y = float(x) * 3.0
    return y
"""

WATCHED = """
import sys
from numba.core import event
from cad_cornerlop import cli
import objk
seen = []
class L(event.Listener):
    def on_start(self, ev): seen.append(type(ev.data["dispatcher"]).__name__)
    def on_end(self, ev): pass
event.register("numba:compile", L())
args = cli.build_parser().parse_args(["demo"])
with cli._watch_compilation(args) as watch:
    assert objk.calls_back(2.0) == 6.0
print(objk.calls_back.stats.cache_hits and "hit", watch.seconds, seen)
"""


def test_an_objmode_block_alone_is_not_reported_as_compiling(tmp_path):
    """numba does not cache objmode blocks: a cached kernel that has one compiles it in every
    process (the Python-curve callbacks). The CLI neither says "first run only" for that nor
    counts it as compile time; the same kernel's first compile it does report."""
    (tmp_path / "objk.py").write_text(OBJMODE_KERNEL)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), ROOT]))
    env.pop("NUMBA_CACHE_DIR", None)
    runs = [subprocess.run([sys.executable, "-c", WATCHED], capture_output=True, text=True,
                           env=env, cwd=str(tmp_path), timeout=300) for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[-1].stderr
    first, second = (r.stdout.split(" ", 2) for r in runs)
    assert first[0] != "hit" and float(first[1]) > 0 and cli.COMPILING in runs[0].stderr
    assert second[0] == "hit" and "ObjModeLiftedWith" in second[2]  # it did compile the block
    assert float(second[1]) == 0.0 and cli.COMPILING not in runs[1].stderr


def test_outputs_removes_partial_files(tmp_path):
    part, keep = tmp_path / "part.msh", tmp_path / "keep.msh"
    with pytest.raises(KeyboardInterrupt):
        with cli._Outputs() as files:
            files.start(part)
            part.write_text("$MeshFormat\n")  # half written
            raise KeyboardInterrupt
    assert not part.exists()
    with cli._Outputs() as files:
        files.start(keep)
        keep.write_text("done")
        files.done()
    assert keep.read_text() == "done"


def _swallowing(kind):
    """A command that gets a SIGINT and, as a library may, turns the KeyboardInterrupt into
    ``kind`` (numpy's import, interrupted while it loads datetime, raised this ImportError), or
    swallows it (``kind=None``) and goes on to write its output file."""

    def cmd(args):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)  # the handler raises in here
        except KeyboardInterrupt:
            if kind is not None:
                raise kind("PyCapsule_Import could not import module \"datetime\"") from None
        with cli._Outputs() as files:
            files.start(args.output)
            with open(args.output, "w") as f:
                f.write("$MeshFormat\n")
            files.done()
        return 0

    return cmd


@pytest.fixture
def foreground_sigint():
    """SIGINT as Python sets it up in a terminal's foreground job (the suite may run in a
    background job, where SIGINT is ignored, or after a library reset it), handed back after."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


@pytest.mark.parametrize("kind", [ImportError, RuntimeError, None])
def test_ctrl_c_a_library_swallowed_is_still_an_interrupt(tmp_path, monkeypatch, capsys, kind,
                                                          foreground_sigint):
    out = tmp_path / "x.msh"
    monkeypatch.setattr(cli, "cmd_mesh", _swallowing(kind))
    assert cli.main(["mesh", "in.poly", "-o", str(out)]) == 130
    assert capsys.readouterr().err == "cornerlop: interrupted\n"
    assert not out.exists()  # a swallowed interrupt: no file begun after it
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handed back


def test_the_same_failure_without_ctrl_c_is_an_error(tmp_path, monkeypatch, capsys):
    """The control: the command's own ImportError, with no SIGINT, is reported as an error."""

    def cmd(args):
        raise ImportError("PyCapsule_Import could not import module \"datetime\"")

    monkeypatch.setattr(cli, "cmd_mesh", cmd)
    assert cli.main(["mesh", "in.poly", "-o", str(tmp_path / "x.msh")]) == 1
    assert capsys.readouterr().err.startswith("cornerlop: error: internal error: ImportError: PyCapsule_Import")


@pytest.mark.parametrize("delay", [0.2, 1.0, 3.0])
@pytest.mark.slow
def test_ctrl_c_at_any_moment(tmp_path, delay):
    """SIGINT while importing, compiling or meshing: one line, status 130, no output file.

    The child runs what the ``cornerlop`` console script runs, saying "r" once it has imported
    ``cad_cornerlop.cli`` (the standard library and the package's ``errors.py``: a SIGINT before
    that, in Python's own start-up, is the interpreter's to report); every other import (numpy,
    numba, scipy, the kernels) happens inside ``main``. The signal comes ``delay`` s later (at
    least 0.2 s: the child must have got from its print into ``main``)."""
    poly = tmp_path / "sq.poly"
    poly.write_text("4 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 0 1\n4 0\n1 1 2\n2 2 3\n3 3 4\n4 4 1\n0\n")
    out = tmp_path / "sq.msh"
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg")
    # 2e-7: ~6M triangles, well over the longest delay even on a fast machine
    code = ("import sys\nfrom cad_cornerlop.cli import main\n"
            "sys.stdout.write('r\\n'); sys.stdout.flush()\n"
            f"sys.exit(main(['mesh', {str(poly)!r}, '-o', {str(out)!r}, '--max-area', '2e-7']))")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline() == "r\n"
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=300)
    assert p.returncode == 130 and stdout == "", (p.returncode, stdout, stderr)
    lines = stderr.splitlines()
    assert lines[-1] == "cornerlop: interrupted" and set(lines[:-1]) <= {f"cornerlop: {cli.COMPILING}"}, stderr
    assert not out.exists()


def test_compile_all_reaches_every_kernel():
    from cad_cornerlop.precompile import TEST_ONLY, compile_all, kernels

    report = compile_all()
    assert report.missing == []
    ks = kernels()
    assert TEST_ONLY <= set(ks)  # the exceptions are kernels that exist
    assert len(ks) - len(TEST_ONLY) <= report.n_kernels <= len(ks) and report.n_kernels > 100
    assert report.cache_dirs and all(os.path.isdir(d) for d in report.cache_dirs)


def _python_references(roots):
    """Names that plain Python code (not a jitted function) refers to, over the .py files."""
    import ast

    def jitted(fn):
        return any("njit" in ast.unparse(d) for d in fn.decorator_list)

    names = set()
    for root in roots:
        for dirpath, _, files in os.walk(root):
            for f in files:
                if not f.endswith(".py"):
                    continue
                stack = [(ast.parse(open(os.path.join(dirpath, f)).read()), False)]
                while stack:
                    node, inside = stack.pop()
                    if isinstance(node, ast.FunctionDef) and jitted(node):
                        inside = True
                    if not inside and isinstance(node, ast.Name):
                        names.add(node.id)
                    if not inside and isinstance(node, ast.Attribute):
                        names.add(node.attr)
                    stack.extend((c, inside) for c in ast.iter_child_nodes(node))
    return names


@pytest.mark.slow
def test_kernels_without_python_wrapper_are_not_called_from_python():
    """A kernel compiled with no_cpython_wrapper (cheaper to compile) crashes if Python calls it:
    no Python code in the package, the tests or the examples may refer to one."""
    from cad_cornerlop.precompile import _import_kernel_modules, kernels

    _import_kernel_modules()
    import cad_cornerlop.refine._arcs  # noqa: F401

    bare = {k.rsplit(".", 1)[1] for k, d in kernels().items()
            if d.targetoptions.get("no_cpython_wrapper")}
    used = _python_references([os.path.join(ROOT, d) for d in ("cad_cornerlop", "tests", "examples")])
    assert len(bare) >= 10 and "split_curve" in bare
    assert "run" in used and "tri_phase" not in used  # the scan sees driver's K.run(...)
    assert bare & used == set()
