"""The kernel bundle a wheel ships (``cad_cornerlop/_jit.py``, ``_build/backend.py``).

A small package of two kernels in two files stands in for cad_cornerlop: its kernels are
compiled for the ``generic`` CPU and bundled as the wheel build does, then loaded in fresh
processes with an empty numba cache. The whole wheel (every kernel, installed in a fresh virtual
environment) is ``python -m cad_cornerlop.bench coldstart --wheel``: minutes of compiling, so a
benchmark, not a test.
"""

import base64
import csv
import hashlib
import importlib.util
import io
import json
import os
import subprocess
import sys
import textwrap
import zipfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

KERNELS = {
    "outer.py": """
        import os
        import numba
        from cad_cornerlop._jit import KernelCache
        from inner import half

        BUNDLE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_kernels")

        def outer_py(x):
            return half(x) + 1.0

        outer = numba.njit(outer_py)
        outer._cache = KernelCache(outer_py, BUNDLE)
    """,
    "inner.py": """
        import numba

        @numba.njit
        def half(x):
            return x / 2.0
    """,
}

#: what a fresh process reports: the result, and whether the kernel compiled or was loaded
PROBE = """
import json, sys
from numba.core import event
compiled = []
class L(event.Listener):
    def on_start(self, ev): compiled.append(ev.data["dispatcher"].py_func.__name__)
    def on_end(self, ev): pass
event.register("numba:compile", L())
import outer
print(json.dumps({"value": outer.outer(6.0), "compiled": compiled,
                  "hits": sum(outer.outer.stats.cache_hits.values())}))
"""


def _run(pkg, code, **env):
    e = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    e.update(PYTHONPATH=os.pathsep.join([str(pkg), ROOT]), PYTHONDONTWRITEBYTECODE="1", **env)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e,
                       timeout=300, cwd=str(pkg))
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.fixture
def bundled(tmp_path):
    """The small package, its kernels compiled for the generic CPU and bundled."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    for name, text in KERNELS.items():
        (pkg / name).write_text(textwrap.dedent(text))
    out = _run(pkg, "import outer; outer.outer(6.0)\n"
                    "from cad_cornerlop import _jit; print(_jit.write_bundle('.'))",
               NUMBA_CPU_NAME="generic")
    assert int(out) >= 2  # an index and a data file
    return pkg


def _probe(pkg, tmp_path):
    empty = tmp_path / f"cache{len(os.listdir(tmp_path))}"
    empty.mkdir()
    return json.loads(_run(pkg, PROBE, NUMBA_CACHE_DIR=str(empty)))


def test_the_bundle_loads_on_the_host_cpu_without_compiling(bundled, tmp_path):
    got = _probe(bundled, tmp_path)
    assert got == {"value": 4.0, "compiled": [], "hits": 1}
    manifest = json.loads((bundled / "_kernels" / "MANIFEST.json").read_text())
    assert manifest["magic"][1:] == ["generic", ""]
    left = os.listdir(bundled / "__pycache__") if (bundled / "__pycache__").exists() else []
    assert not [f for f in left if f.endswith((".nbi", ".nbc"))]  # all moved into the bundle


def test_a_new_kernel_calling_a_bundled_one_compiles_and_links_it(bundled, tmp_path):
    """A kernel the bundle lacks (here one defined on the spot) compiles on the host CPU and
    takes the bundled callee's code."""
    empty = tmp_path / "cache"
    empty.mkdir()
    code = ("import numba, outer\n"
            "twice = numba.njit(lambda x: 2.0 * outer.outer(x))\n"
            "print(twice(6.0), sum(outer.outer.stats.cache_hits.values()))")
    assert _run(bundled, code, NUMBA_CACHE_DIR=str(empty)).split() == ["8.0", "1"]


def test_without_the_bundle_it_compiles(bundled, tmp_path):
    """The control: the same probe compiles when the bundle is gone."""
    os.rename(bundled / "_kernels", tmp_path / "moved")
    got = _probe(bundled, tmp_path)
    assert got["value"] == 4.0 and "outer_py" in got["compiled"] and got["hits"] == 0


def test_a_changed_callee_file_retires_the_whole_bundle(bundled, tmp_path):
    """``outer.py`` is unchanged, so numba's own per-file index would still serve outer's
    machine code, which has the old ``half`` compiled in; the package digest refuses it."""
    (bundled / "inner.py").write_text(textwrap.dedent(KERNELS["inner.py"]).replace("2.0", "3.0"))
    got = _probe(bundled, tmp_path)
    assert got["value"] == 3.0 and "outer_py" in got["compiled"] and got["hits"] == 0


@pytest.mark.parametrize("field, value", [("numba", "0.0.1"), ("triple", "aarch64-unknown-linux-gnu"),
                                          ("python", [2, 7])])
def test_a_bundle_for_another_setup_is_ignored(bundled, tmp_path, field, value):
    path = bundled / "_kernels" / "MANIFEST.json"
    manifest = json.loads(path.read_text())
    manifest[field] = value
    path.write_text(json.dumps(manifest))
    got = _probe(bundled, tmp_path)
    assert got["value"] == 4.0 and "outer_py" in got["compiled"]


def test_bundling_refuses_host_cpu_code(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    code = ("from cad_cornerlop import _jit\ntry:\n    _jit.portable_magic()\n"
            "except RuntimeError as e:\n    print('refused:', e)\n")
    assert _run(pkg, code).startswith("refused: a kernel bundle needs NUMBA_CPU_NAME=generic")
    assert _run(pkg, code, NUMBA_CPU_NAME="generic") == ""


def _backend():
    spec = importlib.util.spec_from_file_location("cornerlop_backend",
                                                  os.path.join(ROOT, "_build", "backend.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_backend_requires_what_the_bundle_step_imports():
    backend = _backend()
    with_kernels = backend.get_requires_for_build_wheel()
    plain = backend.get_requires_for_build_wheel({"kernels": "no"})
    extra = [r for r in with_kernels if r not in plain]
    assert [r.split(">")[0].split("=")[0] for r in extra] == ["numpy", "numba", "scipy", "shapely"]
    assert all(">=" in r for r in extra)  # pyproject's specifiers, not bare names


def test_backend_wheel_is_platform_tagged_with_a_valid_record(tmp_path):
    """The wheel assembly, on an unpacked pure wheel with a stand-in bundle; pip must accept
    the result as a wheel for this interpreter and install it."""
    backend = _backend()
    tree, info = tmp_path / "tree", "cad_cornerlop-0.1.0.dist-info"
    (tree / "cad_cornerlop" / "_kernels").mkdir(parents=True)
    (tree / "cad_cornerlop" / "__init__.py").write_text("X = 1\n")
    (tree / "cad_cornerlop" / "_kernels" / "MANIFEST.json").write_text("{}")
    (tree / info).mkdir()
    (tree / info / "METADATA").write_text("Metadata-Version: 2.1\nName: cad_cornerlop\nVersion: 0.1.0\n")
    (tree / info / "WHEEL").write_text("Wheel-Version: 1.0\nGenerator: setuptools\n"
                                       "Root-Is-Purelib: true\nTag: py3-none-any\n")
    (tree / info / "RECORD").write_text("stale,,\n")
    out = tmp_path / "dist"
    out.mkdir()
    name = backend.repack(str(tree), "cad_cornerlop-0.1.0-py3-none-any.whl", str(out))
    py = f"cp{sys.version_info[0]}{sys.version_info[1]}"
    assert name.startswith(f"cad_cornerlop-0.1.0-{py}-{py}") and name.endswith(".whl")
    with zipfile.ZipFile(out / name) as z:
        names = z.namelist()
        meta = z.read(f"{info}/WHEEL").decode()
        assert "Root-Is-Purelib: false" in meta and f"Tag: {name[len('cad_cornerlop-0.1.0-'):-4]}" in meta
        rows = list(csv.reader(io.StringIO(z.read(f"{info}/RECORD").decode())))
        assert {r[0] for r in rows} == set(names) and names[-1] == f"{info}/RECORD"
        for path, digest, size in rows:
            if path.endswith("RECORD"):
                assert digest == size == ""
                continue
            data = z.read(path)
            want = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            assert digest == f"sha256={want}" and int(size) == len(data), path
    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q",
                        "--target", str(target), str(out / name)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (target / "cad_cornerlop" / "_kernels" / "MANIFEST.json").exists()
