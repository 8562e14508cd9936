"""The package's build backend: setuptools', with the compiled kernels added to wheels.

``pip install .``, ``pip wheel .`` and ``python -m build`` build a wheel as setuptools does, then
compile every numba kernel into it (``python -m cad_cornerlop.precompile --bundle`` on the
unpacked wheel, for numba's ``generic`` CPU): the wheel carries ``cad_cornerlop/_kernels/`` and
is tagged for this Python and platform, since it now holds machine code. A first run from it
compiles nothing (``cad_cornerlop/_jit.py`` says when the bundle is used). That costs the build
about two and a half minutes of CPU. ``-C kernels=no`` (or ``CORNERLOP_WHEEL_KERNELS=0``)
builds the plain pure-Python wheel instead, whose kernels compile on first use.

Editable installs (``pip install -e .``, the README's set-up) and sdists are setuptools' own:
a source checkout compiles its kernels on first use into its ``__pycache__``.
"""

import base64
import hashlib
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


def _kernel_requires():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(here, "pyproject.toml")) as f:
        text = f.read()
    deps = re.search(r"^dependencies = \[(.*?)^\]", text, re.S | re.M).group(1)
    found = re.findall(r'^\s*"((%s)\b[^"]*)"' % "|".join(KERNEL_REQUIRES), deps, re.M)
    if len(found) != len(KERNEL_REQUIRES):
        raise RuntimeError(f"backend: {KERNEL_REQUIRES} not all in pyproject's dependencies")
    return [spec for spec, _ in found]


def get_requires_for_build_wheel(config_settings=None):
    extra = _kernel_requires() if _with_kernels(config_settings) else []
    return _setuptools.get_requires_for_build_wheel(config_settings) + extra


def _tag() -> str:
    py = f"cp{sys.version_info[0]}{sys.version_info[1]}"
    return f"{py}-{py}{sys.abiflags}-{sysconfig.get_platform().replace('-', '_').replace('.', '_')}"


def _record_line(root, rel):
    with open(os.path.join(root, rel), "rb") as f:
        data = f.read()
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{rel},sha256={digest},{len(data)}"


def _bundle(tree):
    """Compile the kernels of the unpacked wheel ``tree`` into its ``cad_cornerlop/_kernels``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(NUMBA_CPU_NAME="generic", PYTHONPATH=tree, PYTHONDONTWRITEBYTECODE="1",
               MPLBACKEND="Agg")
    subprocess.run([sys.executable, "-m", "cad_cornerlop.precompile", "--bundle"], cwd=tree,
                   env=env, check=True)
    for dirpath, dirnames, files in os.walk(tree, topdown=False):
        if os.path.basename(dirpath) == "__pycache__":
            shutil.rmtree(dirpath)


def repack(tree, name, wheel_directory) -> str:
    """Write the unpacked wheel ``tree`` (setuptools' wheel ``name``, now with machine code) as a
    wheel tagged for this Python and platform, with a new RECORD; returns its file name."""
    dist_version = name.rsplit("-", 3)[0]
    info = f"{dist_version}.dist-info"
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
    name = _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)
    if not _with_kernels(config_settings):
        return name
    pure = os.path.join(wheel_directory, name)
    with tempfile.TemporaryDirectory(prefix="cornerlop_wheel_") as tree:
        with zipfile.ZipFile(pure) as z:
            z.extractall(tree)
        _bundle(tree)
        out = repack(tree, name, wheel_directory)
    os.remove(pure)
    return out
