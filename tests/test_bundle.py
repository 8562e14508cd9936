"""The kernel bundle a wheel ships (``cad_cornerlop/_jit.py``, ``_build/backend.py``).

A small package stands in for cad_cornerlop: a kernel in its top directory calls one in a
subpackage, both cached through ``_jit.KernelCache``. Its kernels are compiled for the
``generic`` CPU and bundled as the wheel build does, then loaded in fresh processes with an
empty numba cache. The backend's pieces are tested one by one, and the whole wheel in
``test_the_wheel_end_to_end`` (slow: pip builds it, minutes of compiling); its timings are
``python -m cad_cornerlop.bench coldstart --wheel``.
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
        from sub.inner import half

        BUNDLE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_kernels")

        def outer_py(x):
            return half(x) + 1.0

        outer = numba.njit(outer_py)
        outer._cache = KernelCache(outer_py, BUNDLE)
    """,
    "sub/__init__.py": "",
    "sub/inner.py": """
        import os
        import numba
        from cad_cornerlop._jit import KernelCache

        BUNDLE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "_kernels")

        def half_py(x):
            return x / 2.0

        half = numba.njit(half_py)
        half._cache = KernelCache(half_py, BUNDLE)
    """,
}

#: what a fresh process reports: the results, what compiled, and the cache hits
PROBE = """
import json, sys
from numba.core import event
compiled = []
class L(event.Listener):
    def on_start(self, ev): compiled.append(ev.data["dispatcher"].py_func.__name__)
    def on_end(self, ev): pass
event.register("numba:compile", L())
import outer
from sub import inner
value = outer.outer(6.0)
print(json.dumps({"value": value, "half": inner.half(5.0), "compiled": compiled,
                  "hits": sum(outer.outer.stats.cache_hits.values())
                          + sum(inner.half.stats.cache_hits.values())}))
"""


def _run(pkg, code, **env):
    e = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    e.update(PYTHONPATH=os.pathsep.join([str(pkg), ROOT]), PYTHONDONTWRITEBYTECODE="1", **env)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e,
                       timeout=300, cwd=str(pkg))
    assert r.returncode == 0, r.stderr
    return r


@pytest.fixture
def bundled(tmp_path):
    """The small package, its kernels compiled for the generic CPU and bundled."""
    pkg = tmp_path / "pkg"
    for name, text in KERNELS.items():
        (pkg / name).parent.mkdir(parents=True, exist_ok=True)
        (pkg / name).write_text(textwrap.dedent(text))
    out = _run(pkg, "import outer; from sub import inner; outer.outer(6.0); inner.half(5.0)\n"
                    "from cad_cornerlop import _jit; print(_jit.write_bundle('.'))",
               NUMBA_CPU_NAME="generic").stdout
    assert int(out) == 4  # an index and a data file per kernel
    return pkg


def _files(root):
    return sorted(os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs)


def _probe(pkg, tmp_path, code=PROBE, cache=None):
    if cache is None:
        cache = tmp_path / f"cache{len(os.listdir(tmp_path))}"
        cache.mkdir()
    r = _run(pkg, code, NUMBA_CACHE_DIR=str(cache))
    return json.loads(r.stdout), r.stderr, cache


def test_the_bundle_loads_on_the_host_cpu_without_compiling(bundled, tmp_path):
    got, err, cache = _probe(bundled, tmp_path)
    assert got == {"value": 4.0, "half": 2.5, "compiled": [], "hits": 2} and err == ""
    assert _files(cache) == []  # nothing compiled, nothing written
    manifest = json.loads((bundled / "_kernels" / "MANIFEST.json").read_text())
    assert manifest["magic"][1:] == ["generic", ""]
    # each kernel's files under its own directory's place in the bundle
    files = _files(bundled / "_kernels")
    assert [f for f in files if f.startswith("sub" + os.sep)] == [
        os.path.join("sub", f) for f in ("inner.half_py-8.py311.1.nbc", "inner.half_py-8.py311.nbi")]
    for d in (bundled / "__pycache__", bundled / "sub" / "__pycache__"):
        left = os.listdir(d) if d.exists() else []
        assert not [f for f in left if f.endswith((".nbi", ".nbc"))]  # all moved into the bundle


def test_has_entries_sees_the_bundle(bundled, tmp_path):
    code = "import json, outer\nprint(json.dumps(outer.outer._cache.has_entries()))"
    assert _probe(bundled, tmp_path, code)[0] is True
    os.rename(bundled / "_kernels", tmp_path / "moved")
    assert _probe(bundled, tmp_path, code)[0] is False


def test_a_signature_the_bundle_lacks_compiles_into_numbas_cache(bundled, tmp_path):
    before = {f: os.path.getmtime(bundled / "_kernels" / f) for f in _files(bundled / "_kernels")}
    code = "import json, outer\nprint(json.dumps(outer.outer(6)))"  # an int: another signature
    got, err, cache = _probe(bundled, tmp_path, code)
    assert got == 4.0 and err == ""
    assert [f for f in _files(cache) if f.endswith(".nbi")]  # saved where numba caches
    assert {f: os.path.getmtime(bundled / "_kernels" / f) for f in _files(bundled / "_kernels")} == before


def test_a_new_kernel_calling_a_bundled_one_compiles_and_links_it(bundled, tmp_path):
    """A kernel the bundle lacks (here one defined on the spot) compiles on the host CPU and
    takes the bundled callee's code."""
    code = ("import json, numba, outer\n"
            "twice = numba.njit(lambda x: 2.0 * outer.outer(x))\n"
            "print(json.dumps([twice(6.0), sum(outer.outer.stats.cache_hits.values())]))")
    assert _probe(bundled, tmp_path, code)[0] == [8.0, 1]


def test_without_the_bundle_it_compiles(bundled, tmp_path):
    """The control: the same probe compiles when the bundle is gone, and says nothing."""
    os.rename(bundled / "_kernels", tmp_path / "moved")
    got, err, _ = _probe(bundled, tmp_path)
    assert got["value"] == 4.0 and "outer_py" in got["compiled"] and got["hits"] == 0
    assert err == ""


def test_a_changed_callee_file_retires_the_whole_bundle(bundled, tmp_path):
    """``outer.py`` is unchanged, so numba's own per-file index would still serve outer's
    machine code, which has the old ``half`` compiled in; the package digest refuses it."""
    (bundled / "sub" / "inner.py").write_text(
        textwrap.dedent(KERNELS["sub/inner.py"]).replace("2.0", "3.0"))
    got, err, _ = _probe(bundled, tmp_path)
    assert got["value"] == 3.0 and "outer_py" in got["compiled"] and got["hits"] == 0
    assert "BundleWarning" in err and "compiled from other sources" in err


@pytest.mark.parametrize("field, value", [("numba", "0.0.1"), ("triple", "aarch64-unknown-linux-gnu"),
                                          ("python", [2, 7]), ("numpy", 1)])
def test_a_bundle_for_another_setup_warns_when_it_compiles(bundled, tmp_path, field, value):
    path = bundled / "_kernels" / "MANIFEST.json"
    manifest = json.loads(path.read_text())
    manifest[field] = value
    path.write_text(json.dumps(manifest))
    got, err, cache = _probe(bundled, tmp_path)
    assert got["value"] == 4.0 and "outer_py" in got["compiled"]
    assert err.count("BundleWarning") == 1 and f"compiled for {field} {value}, and this is" in err
    # the next process finds the kernels in numba's cache: nothing compiles, nothing to say
    again, err2, _ = _probe(bundled, tmp_path, cache=cache)
    assert again["compiled"] == [] and again["hits"] == 2 and err2 == ""


@pytest.mark.parametrize("damage", ["data", "index", "manifest", "missing data"])
def test_a_damaged_bundle_compiles_instead_with_a_warning(bundled, tmp_path, damage):
    kernels = bundled / "_kernels"
    target = {"data": next(kernels.glob("outer.outer_py-*.nbc")),
              "index": next(kernels.glob("outer.outer_py-*.nbi")),
              "manifest": kernels / "MANIFEST.json",
              "missing data": next(kernels.glob("outer.outer_py-*.nbc"))}[damage]
    if damage == "missing data":  # numba's own loader takes this for a miss, silently
        target.unlink()
    else:
        target.write_bytes(target.read_bytes()[: len(target.read_bytes()) // 3])
    got, err, _ = _probe(bundled, tmp_path)
    assert got["value"] == 4.0 and got["half"] == 2.5 and "outer_py" in got["compiled"]
    assert err.count("BundleWarning") == 1, err
    assert ("unreadable" if damage == "manifest" else "damaged file, for outer_py") in err, err
    if damage != "manifest":
        assert "half_py" not in got["compiled"]  # the undamaged kernel still loads


def test_has_entries_of_a_damaged_index_warns_and_is_false(bundled, tmp_path):
    index = next((bundled / "_kernels").glob("outer.outer_py-*.nbi"))
    index.write_bytes(index.read_bytes()[:20])
    code = "import json, outer\nprint(json.dumps(outer.outer._cache.has_entries()))"
    got, err, _ = _probe(bundled, tmp_path, code)
    assert got is False and "damaged file, for outer_py" in err


def test_bundling_refuses_host_cpu_code(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    code = ("from cad_cornerlop import _jit\ntry:\n    _jit.portable_magic()\n"
            "except RuntimeError as e:\n    print('refused:', e)\n")
    assert _run(pkg, code).stdout.startswith("refused: a kernel bundle needs NUMBA_CPU_NAME=generic")
    assert _run(pkg, code, NUMBA_CPU_NAME="generic").stdout == ""


def _backend():
    spec = importlib.util.spec_from_file_location("cornerlop_backend",
                                                  os.path.join(ROOT, "_build", "backend.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_backend_requires_what_the_bundle_step_imports(monkeypatch):
    monkeypatch.delenv("CORNERLOP_WHEEL_KERNELS", raising=False)
    backend = _backend()
    with_kernels = backend.get_requires_for_build_wheel()
    plain = backend.get_requires_for_build_wheel({"kernels": "no"})
    extra = [r for r in with_kernels if r not in plain]
    assert [r.split(">")[0].split("=")[0] for r in extra] == ["numpy", "numba", "scipy", "shapely"]
    assert all(">=" in r for r in extra)  # pyproject's specifiers, not bare names


def test_backend_requirement_names_match_exactly():
    backend = _backend()
    deps = ["numpy>=1", "Numba>=0.58", "scipy", "shapely >=2", "numba-progress>=1"]
    assert backend.kernel_requires(deps) == ["numpy>=1", "Numba>=0.58", "scipy", "shapely >=2"]
    with pytest.raises(RuntimeError, match="once"):  # shapely missing: numba-progress is not it
        backend.kernel_requires(["numpy", "numba", "scipy", "numba-progress", "shapely-x"])
    with pytest.raises(RuntimeError, match="once"):
        backend.kernel_requires(["numpy", "numba", "numba>=1", "scipy", "shapely"])


def test_backend_pins_the_numba_that_compiled_the_bundle():
    backend = _backend()
    meta = ("Name: cad_cornerlop\nRequires-Dist: numba-progress>=1\nRequires-Dist: numba>=0.58\n"
            "Requires-Dist: numpy>=1.24\n")
    assert backend.pin_numba(meta, "0.68.1") == meta.replace("numba>=0.58", "numba==0.68.1")
    odd = 'Requires-Dist: Numba[svml]>=0.58 ; python_version >= "3.10"\n'
    assert backend.pin_numba(odd, "0.68.1") == 'Requires-Dist: Numba[svml]==0.68.1 ; python_version >= "3.10"\n'
    with pytest.raises(RuntimeError):
        backend.pin_numba("Requires-Dist: numpy\nRequires-Dist: numba-progress\n", "0.68.1")


def test_backend_metadata_pins_numba_before_the_wheel_exists(tmp_path, monkeypatch):
    """pip resolves dependencies from prepare_metadata_for_build_wheel, not from the wheel: an
    unpinned numba there would keep an installed older numba, and the bundle unused."""
    import numba

    monkeypatch.delenv("CORNERLOP_WHEEL_KERNELS", raising=False)
    monkeypatch.chdir(ROOT)
    backend = _backend()
    for settings, want in ((None, f"Requires-Dist: numba=={numba.__version__}\n"),
                           ({"kernels": "no"}, "Requires-Dist: numba>=")):
        out = tmp_path / str(bool(settings))
        out.mkdir()
        info = backend.prepare_metadata_for_build_wheel(str(out), settings)
        assert want in (out / info / "METADATA").read_text(), settings


def test_backend_leaves_no_wheel_when_the_bundle_step_fails(tmp_path, monkeypatch):
    monkeypatch.delenv("CORNERLOP_WHEEL_KERNELS", raising=False)
    backend = _backend()

    def pure_wheel(directory, *args):
        name = "cad_cornerlop-0.1.0-py3-none-any.whl"
        with zipfile.ZipFile(os.path.join(directory, name), "w") as z:
            z.writestr("cad_cornerlop-0.1.0.dist-info/METADATA", "Requires-Dist: numba>=0.58\n")
        return name

    def broken(tree):
        raise subprocess.CalledProcessError(1, "precompile --bundle")

    monkeypatch.setattr(backend._setuptools, "build_wheel", pure_wheel)
    monkeypatch.setattr(backend, "_bundle", broken)
    out = tmp_path / "dist"
    out.mkdir()
    with pytest.raises(subprocess.CalledProcessError):
        backend.build_wheel(str(out))
    assert os.listdir(out) == []
    # the control, and the platforms without bundles: the pure wheel, where it was asked for
    monkeypatch.setattr(backend, "_bundles", lambda: False)
    assert backend.build_wheel(str(out)) == "cad_cornerlop-0.1.0-py3-none-any.whl"
    assert os.listdir(out) == ["cad_cornerlop-0.1.0-py3-none-any.whl"]


def test_backend_bundle_step_keeps_the_build_environment(tmp_path, monkeypatch):
    """pip's isolated build hands its requirements over in PYTHONPATH: the bundle step must see
    them behind the unpacked wheel, and none of the caller's numba settings."""
    backend = _backend()
    env = backend.bundle_env({"PYTHONPATH": "/build/env", "NUMBA_OPT": "0", "HOME": "/h"}, "/tree")
    assert env["PYTHONPATH"] == os.pathsep.join(["/tree", "/build/env"])
    assert env["NUMBA_CPU_NAME"] == "generic" and env["NUMBA_DISABLE_INTEL_SVML"] == "1"
    assert "NUMBA_OPT" not in env and env["HOME"] == "/h"
    # the step run for real on a stand-in package whose bundle step needs the build env
    build_env, tree = tmp_path / "build_env", tmp_path / "tree"
    build_env.mkdir()
    (build_env / "only_in_build_env.py").write_text("VALUE = 7\n")
    (tree / "cad_cornerlop").mkdir(parents=True)
    (tree / "cad_cornerlop" / "__init__.py").write_text("")
    (tree / "cad_cornerlop" / "precompile.py").write_text(
        "import os, only_in_build_env\n"
        "assert os.environ['NUMBA_CPU_NAME'] == 'generic' and 'NUMBA_OPT' not in os.environ\n"
        "os.makedirs('cad_cornerlop/__pycache__')\n"
        "open('cad_cornerlop/bundled.txt', 'w').write(str(only_in_build_env.VALUE))\n")
    monkeypatch.setenv("PYTHONPATH", str(build_env))
    monkeypatch.setenv("NUMBA_OPT", "0")
    backend._bundle(str(tree))
    assert (tree / "cad_cornerlop" / "bundled.txt").read_text() == "7"
    assert not (tree / "cad_cornerlop" / "__pycache__").exists()  # the step's leftovers go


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


#: the README's CadQuery plate, meshed in a fresh process: the kernels that compiled, the mesh
WHEEL_PROBE = """
import hashlib, json, sys
import numpy as np
from numba.core import event
compiled = []
class L(event.Listener):
    def on_start(self, ev): compiled.append(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev): pass
event.register("numba:compile", L())
import cadquery as cq
import cad_cornerlop as cl
from cad_cornerlop import _jit
sketch = (cq.Sketch().rect(4, 2).vertices().fillet(0.3)
          .push([(-1, 0), (1, 0)]).circle(0.3, mode="s").reset())
m = cl.mesh(sketch, max_area=0.01)
m.verify()
sys.path.insert(0, TESTS)  # the independent check against OCC's own faces (tests/occ_check.py)
from occ_check import check_mesh, occ_faces
check_mesh(occ_faces(sketch), m)
digest = hashlib.sha1(np.ascontiguousarray(m.points).tobytes()
                      + np.ascontiguousarray(m.triangles).tobytes()).hexdigest()
print(json.dumps({"file": cl.__file__, "bundle": _jit.bundle_magic() is not None,
                  "compiled": compiled, "mesh": digest}))
"""


def _run_group(cmd, timeout, **kw):
    """``cmd`` in a session of its own, killed whole on a timeout (pip's bundle step is a
    grandchild that would go on compiling)."""
    import signal

    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True, **kw)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        raise
    return p.returncode, out, err


@pytest.mark.slow
def test_the_wheel_end_to_end(tmp_path):
    """pip builds the wheel (its isolated build environment, the bundle step, the repack), a
    fresh virtual environment installs it, and the README plate meshes there from an empty
    numba cache with no kernel compiled, the same mesh as this source tree's; both pass
    ``verify()`` and the check against OCC's faces."""
    import shutil

    import numba

    pytest.importorskip("cadquery")
    # a copy of the sources, as a fresh clone has them: the build writes build/ and egg-info
    src = tmp_path / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md", "MANIFEST.in"):
        shutil.copy(os.path.join(ROOT, f), src / f)
    for d in ("cad_cornerlop", "_build"):
        shutil.copytree(os.path.join(ROOT, d), src / d, ignore=shutil.ignore_patterns(
            "__pycache__", "_kernels", "*.nbi", "*.nbc"))
    constraints = tmp_path / "constraints.txt"  # the build env's numba: the one tested here
    constraints.write_text(f"numba=={numba.__version__}\n")
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("NUMBA_", "PIP_", "CORNERLOP_", "PYTHONPATH"))}
    dist = tmp_path / "dist"
    # PIP_CONSTRAINT reaches the isolated build env up to pip 26.1, PIP_BUILD_CONSTRAINT after
    rc, _, err = _run_group([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(dist),
                             str(src)], 1800, env=dict(env, PIP_CONSTRAINT=str(constraints),
                                                      PIP_BUILD_CONSTRAINT=str(constraints)))
    assert rc == 0, err[-3000:]
    (wheel,) = os.listdir(dist)
    py = f"cp{sys.version_info[0]}{sys.version_info[1]}"
    assert wheel.startswith(f"cad_cornerlop-0.1.0-{py}-{py}")
    with zipfile.ZipFile(dist / wheel) as z:
        meta = z.read("cad_cornerlop-0.1.0.dist-info/METADATA").decode()
        manifest = json.loads(z.read("cad_cornerlop/_kernels/MANIFEST.json"))
    assert f"Requires-Dist: numba=={numba.__version__}\n" in meta
    assert manifest["numba"] == numba.__version__ and manifest["kernels"] > 100
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    vpy = str(venv / "bin" / "python")
    r = subprocess.run([vpy, "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(dist / wheel)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    cache = tmp_path / "cache"
    cache.mkdir()
    probe = WHEEL_PROBE.replace("TESTS", repr(os.path.join(ROOT, "tests")))
    r = subprocess.run([vpy, "-c", probe], capture_output=True, text=True, timeout=600,
                       cwd=str(tmp_path), env=dict(env, NUMBA_CACHE_DIR=str(cache)))
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["file"].startswith(str(venv)) and got["bundle"] is True
    assert got["compiled"] == [] and _files(cache) == []
    # the control: the source tree, host-CPU kernels (compiled or cached), the same mesh
    here = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=1800, cwd=ROOT, env=env)
    assert here.returncode == 0, here.stderr
    mine = json.loads(here.stdout)
    assert mine["file"].startswith(ROOT) and mine["bundle"] is False
    assert got["mesh"] == mine["mesh"]
