"""The package's build backend: setuptools', with the compiled kernels added to wheels.

``pip install .``, ``pip wheel .`` and ``python -m build`` build a wheel as setuptools does, then
compile every numba kernel into it (``python -m cad_cornerlop.precompile --bundle`` on the
unpacked wheel, for numba's ``generic`` CPU): the wheel carries ``cad_cornerlop/_kernels/`` and
is tagged for this Python and platform, since it now holds machine code. A first run from it
compiles nothing (``cad_cornerlop/_jit.py`` says when the bundle is used), and its numba
requirement is pinned to the numba that compiled it. That costs the build about two and a half
minutes of CPU. Linux only, for now: elsewhere the plain wheel is built. ``-C kernels=no`` (or
``CORNERLOP_WHEEL_KERNELS=0``) builds the plain pure-Python wheel, whose kernels compile on first
use.

Editable installs (``pip install -e .``, the README's set-up) and sdists are setuptools' own:
a source checkout compiles its kernels on first use into its ``__pycache__``.
"""

import base64
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F401,F403  (sdist, editable and metadata hooks)

#: what ``precompile --bundle`` imports, with the specifiers of ``[project].dependencies``
KERNEL_REQUIRES = ("numpy", "numba", "scipy", "shapely")


def _with_kernels(config_settings) -> bool:
    setting = (config_settings or {}).get("kernels", os.environ.get("CORNERLOP_WHEEL_KERNELS", "yes"))
    return str(setting).lower() not in ("no", "0", "false")


def _name(spec: str) -> str:
    """A requirement's project name, normalised as PEP 503 does (``Numba_X`` -> ``numba-x``)."""
    m = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", spec)
    return re.sub(r"[-_.]+", "-", m.group(1)).lower() if m else ""


def kernel_requires(dependencies) -> list:
    """The entries of ``dependencies`` (``[project].dependencies``) for ``KERNEL_REQUIRES``, in
    that order; a RuntimeError if one is missing or listed twice."""
    found = [[d for d in dependencies if _name(d) == want] for want in KERNEL_REQUIRES]
    if any(len(f) != 1 for f in found):
        raise RuntimeError(f"backend: pyproject's dependencies must list each of {KERNEL_REQUIRES} "
                           f"once (found {found})")
    return [f[0] for f in found]


def _pyproject_dependencies() -> list:
    try:
        import tomllib
    except ImportError:  # Python 3.10: tomli is in [build-system] requires for it
        import tomli as tomllib
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(here, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)["project"]["dependencies"]


def get_requires_for_build_wheel(config_settings=None):
    extra = kernel_requires(_pyproject_dependencies()) if _with_kernels(config_settings) else []
    return _setuptools.get_requires_for_build_wheel(config_settings) + extra


def _tag() -> str:
    py = f"cp{sys.version_info[0]}{sys.version_info[1]}"
    return f"{py}-{py}{sys.abiflags}-{sysconfig.get_platform().replace('-', '_').replace('.', '_')}"


def _record_line(root, rel):
    with open(os.path.join(root, rel), "rb") as f:
        data = f.read()
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{rel},sha256={digest},{len(data)}"


def bundle_env(environ, tree) -> dict:
    """The bundle step's environment: ``environ`` without its numba settings (a user's
    ``NUMBA_OPT`` or ``NUMBA_CPU_FEATURES`` must not reach the shipped code), with the unpacked
    wheel ``tree`` in front of its ``PYTHONPATH`` (behind it, pip's isolated build puts the build
    requirements), compiling for the generic CPU without Intel's SVML (a library other machines
    may lack)."""
    env = {k: v for k, v in environ.items() if not k.startswith("NUMBA_")}
    env.update(NUMBA_CPU_NAME="generic", NUMBA_DISABLE_INTEL_SVML="1", PYTHONDONTWRITEBYTECODE="1",
               MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([tree] + [p for p in [environ.get("PYTHONPATH")] if p]))
    return env


def _bundle(tree):
    """Compile the kernels of the unpacked wheel ``tree`` into its ``cad_cornerlop/_kernels``."""
    subprocess.run([sys.executable, "-m", "cad_cornerlop.precompile", "--bundle"], cwd=tree,
                   env=bundle_env(os.environ, tree), check=True)
    for dirpath, dirnames, files in os.walk(tree, topdown=False):
        if os.path.basename(dirpath) == "__pycache__":
            shutil.rmtree(dirpath)


_REQUIRES_DIST = re.compile(r"^Requires-Dist: ([A-Za-z0-9][A-Za-z0-9._-]*)(\[[^\]]*\])?([^;\n]*)(;[^\n]*)?$",
                            re.M)


def pin_numba(metadata: str, version: str) -> str:
    """METADATA with its numba requirement replaced by ``numba==version`` (its extras and
    environment marker kept): the bundle is used only with the numba it was compiled by, so the
    wheel must install that one."""
    hits = []

    def pin(m):
        if _name(m.group(1)) != "numba":
            return m.group(0)
        hits.append(m.group(0))
        marker = f" ; {m.group(4)[1:].strip()}" if m.group(4) else ""
        return f"Requires-Dist: {m.group(1)}{m.group(2) or ''}=={version}{marker}"

    pinned = _REQUIRES_DIST.sub(pin, metadata)
    if len(hits) != 1:
        raise RuntimeError(f"backend: {len(hits)} numba requirements in the wheel's METADATA, not 1")
    return pinned


def _bundles() -> bool:
    # the tag (macOS: universal2 for one architecture) and the target triple (macOS: with the
    # OS release) are not worked out, nor tested, elsewhere: there the kernels compile on use
    return sys.platform.startswith("linux")


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    """setuptools' metadata, with numba pinned as the wheel will pin it: pip resolves the
    dependencies from this, before the wheel exists."""
    name = _setuptools.prepare_metadata_for_build_wheel(metadata_directory, config_settings)
    if _with_kernels(config_settings) and _bundles():
        from importlib.metadata import version

        path = os.path.join(metadata_directory, name, "METADATA")
        with open(path, encoding="utf-8") as f:
            text = f.read()
        with open(path, "w", encoding="utf-8") as f:
            f.write(pin_numba(text, version("numba")))
    return name


def repack(tree, name, wheel_directory, numba_version=None) -> str:
    """Write the unpacked wheel ``tree`` (setuptools' wheel ``name``, now with machine code) as a
    wheel tagged for this Python and platform, with a new RECORD (and numba pinned to
    ``numba_version`` if given); returns its file name."""
    dist_version = name.rsplit("-", 3)[0]
    info = f"{dist_version}.dist-info"
    if numba_version is not None:
        path = os.path.join(tree, info, "METADATA")
        with open(path, encoding="utf-8") as f:
            text = f.read()
        with open(path, "w", encoding="utf-8") as f:
            f.write(pin_numba(text, numba_version))
    wheel_meta = os.path.join(tree, info, "WHEEL")
    with open(wheel_meta) as f:
        meta = f.read()
    meta = re.sub(r"^Root-Is-Purelib: .*$", "Root-Is-Purelib: false", meta, flags=re.M)
    meta = re.sub(r"^Tag: .*$", f"Tag: {_tag()}", meta, flags=re.M)
    with open(wheel_meta, "w") as f:
        f.write(meta)
    files = []
    for dirpath, _, fs in os.walk(tree):
        for f in fs:
            rel = os.path.relpath(os.path.join(dirpath, f), tree).replace(os.sep, "/")
            if rel != f"{info}/RECORD":
                files.append(rel)
    files.sort(key=lambda r: (r.startswith(info + "/"), r))  # dist-info last
    record = [_record_line(tree, rel) for rel in files] + [f"{info}/RECORD,,"]
    with open(os.path.join(tree, info, "RECORD"), "w") as f:
        f.write("\n".join(record) + "\n")
    out = f"{dist_version}-{_tag()}.whl"
    with zipfile.ZipFile(os.path.join(wheel_directory, out), "w", zipfile.ZIP_DEFLATED) as z:
        for rel in files + [f"{info}/RECORD"]:
            z.write(os.path.join(tree, rel), rel)
    return out


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    if not _with_kernels(config_settings):
        return _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)
    if not _bundles():
        print("cad_cornerlop: kernels are bundled into Linux wheels only; this one compiles them "
              "on first use", file=sys.stderr)
        return _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)
    from importlib.metadata import version

    with tempfile.TemporaryDirectory(prefix="cornerlop_wheel_") as work:
        # setuptools' pure wheel goes to a scratch directory: a failed bundle step leaves no
        # wheel without kernels where the wheel was asked for
        name = _setuptools.build_wheel(work, config_settings, metadata_directory)
        tree = os.path.join(work, "tree")
        with zipfile.ZipFile(os.path.join(work, name)) as z:
            z.extractall(tree)
        meta = os.path.join(tree, f"{name.rsplit('-', 3)[0]}.dist-info", "METADATA")
        with open(meta, encoding="utf-8") as f:
            pin_numba(f.read(), "0")  # fails now, not after minutes of compiling
        _bundle(tree)
        with open(os.path.join(tree, "cad_cornerlop", "_kernels", "MANIFEST.json")) as f:
            numba_version = json.load(f)["numba"]
        if numba_version != version("numba"):  # the numba prepare_metadata pinned
            raise RuntimeError(f"backend: the bundle was compiled by numba {numba_version}, and "
                               f"this build environment has {version('numba')}")
        return repack(tree, name, wheel_directory, numba_version)
