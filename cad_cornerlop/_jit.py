"""The package's ``njit``: numba's, plus a read-only kernel bundle that a wheel ships.

Every kernel is ``njit(cache=True)``: numba compiles it on first call and caches the machine code
(the package's ``__pycache__``, else numba's per-user directory; ``NUMBA_CACHE_DIR`` overrides).
A wheel built from this source (``_build/backend.py``) also carries ``_kernels/``: the cache
``cornerlop compile`` fills, compiled for numba's ``generic`` CPU, so that it runs on any machine
of the wheel's platform. A kernel is looked up there first, then in numba's own cache.

The bundle is used only when its ``MANIFEST.json`` matches this process: the same numba, NumPy
major version, Python and LLVM target triple, and the same sources. The source digest covers every ``.py`` file of the
package, not each kernel's own file as numba's index does: a cached caller carries its callees'
machine code, so a kernel whose file is unchanged is stale when a file it calls into has changed.
A bundle that does not match is ignored whole, and the kernels compile as they would without it;
a damaged file, the one kernel. Either gives one :class:`BundleWarning` per process, when a
kernel then compiles.

The ``generic`` code is as fast as code for the host CPU here, within the noise: the square with a
256-gon hole at ``max_area=1e-6`` (proven preset) took 0.82-0.89 s against 0.85 s, best of 5 in
alternating runs, 0.63-0.67 of Triangle's time against 0.62-0.66 (2026-12-25).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import sys
import warnings

import numba
from numba.core.caching import FunctionCache, IndexDataCacheFile
from numba.core.dispatcher import Dispatcher

from .errors import BundleWarning  # noqa: F401  (raised here; public in the package)

PACKAGE = os.path.dirname(os.path.abspath(__file__))
BUNDLE_NAME = "_kernels"
BUNDLE = os.path.join(PACKAGE, BUNDLE_NAME)
MANIFEST = "MANIFEST.json"


def source_digest(root: str = PACKAGE) -> str:
    """sha256 over the relative path and bytes of every ``.py`` file under ``root``."""
    h = hashlib.sha256()
    for dirpath, dirnames, files in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in ("__pycache__", BUNDLE_NAME))
        for f in sorted(files):
            if f.endswith(".py"):
                path = os.path.join(dirpath, f)
                h.update(os.path.relpath(path, root).replace(os.sep, "/").encode() + b"\0")
                with open(path, "rb") as fh:
                    h.update(hashlib.sha256(fh.read()).digest())
    return h.hexdigest()


def _magic() -> tuple:
    """This process's codegen key, numba's ``magic_tuple``: (target triple, CPU name, features)."""
    from numba.core.registry import cpu_target

    return cpu_target.target_context.codegen().magic_tuple()


def this_process() -> dict:
    """What a bundle must have been built for to be used here (all but the CPU). NumPy's major
    version too: numba types some operations by it (NumPy 2 changed scalar promotion)."""
    import numpy

    return {"numba": numba.__version__, "python": list(sys.version_info[:2]),
            "numpy": int(numpy.__version__.split(".")[0]), "triple": _magic()[0]}


#: why the bundle is not used (set once per process by :func:`bundle_magic`), warned about
#: only when a kernel then has to compile: a process whose kernels are all in numba's own cache
#: by now has nothing to be told
_unused = {}
_warned = set()


def _warn_once(what, message):
    if what not in _warned:
        _warned.add(what)
        warnings.warn(f"cad_cornerlop: {message}", BundleWarning, stacklevel=4)


@functools.lru_cache(maxsize=None)
def bundle_magic(bundle: str = BUNDLE):
    """The codegen key (numba's ``magic_tuple``) the bundle's kernels were compiled under, or
    None when there is no bundle or it does not match this process and these sources (the
    reason is kept for a :class:`BundleWarning`)."""
    try:
        with open(os.path.join(bundle, MANIFEST)) as f:
            m = json.load(f)
    except FileNotFoundError:
        return None  # a source checkout, or a wheel built without kernels
    except (OSError, ValueError) as exc:
        _unused[bundle] = f"its {MANIFEST} is unreadable ({exc})"
        return None
    if not isinstance(m, dict) or not isinstance(m.get("magic"), list) or len(m["magic"]) != 3:
        _unused[bundle] = f"its {MANIFEST} has no codegen key"
        return None
    for k, v in this_process().items():
        if m.get(k) != v:
            _unused[bundle] = f"it was compiled for {k} {m.get(k)}, and this is {v}"
            return None
    if m.get("digest") != source_digest(os.path.dirname(bundle)):
        _unused[bundle] = "it was compiled from other sources (a file of the package has changed)"
        return None
    return tuple(m["magic"])


def portable_magic() -> tuple:
    """This process's codegen key, checked to be one a bundle can ship: machine code for numba's
    ``generic`` CPU, cached in the source tree."""
    from numba.core import config

    magic = _magic()
    if magic[1:] != ("generic", "") or config.CACHE_DIR:
        raise RuntimeError("a kernel bundle needs NUMBA_CPU_NAME=generic, no NUMBA_CPU_FEATURES and "
                           "no NUMBA_CACHE_DIR (the kernels must cache in the source tree)")
    return magic


def write_bundle(package: str = PACKAGE, **extra) -> int:
    """Move the kernels cached in ``package``'s ``__pycache__`` directories into its bundle and
    write the manifest (``extra`` goes into it too); returns the number of files moved. The
    process must have compiled them for the ``generic`` CPU (``precompile.make_bundle``)."""
    import shutil

    magic = portable_magic()
    bundle = os.path.join(package, BUNDLE_NAME)
    moved = 0
    for dirpath, _, files in os.walk(package):
        if os.path.basename(dirpath) != "__pycache__" or dirpath.startswith(bundle):
            continue
        dest = os.path.join(bundle, os.path.relpath(os.path.dirname(dirpath), package))
        for f in files:
            if f.endswith((".nbi", ".nbc")):
                os.makedirs(dest, exist_ok=True)
                shutil.move(os.path.join(dirpath, f), os.path.join(dest, f))
                moved += 1
    manifest = dict(this_process(), digest=source_digest(package), magic=list(magic),
                    files=moved, **extra)
    with open(os.path.join(bundle, MANIFEST), "w") as f:
        json.dump(manifest, f, indent=1)
    return moved


class KernelCache(FunctionCache):
    """numba's per-function cache, with the bundle looked up first (read only)."""

    def __init__(self, py_func, bundle: str = BUNDLE):
        super().__init__(py_func)
        self._bundle = bundle
        self._bundled = None  # the bundle's index for this kernel, opened on the first call

    def _bundle_file(self):
        if self._bundled is None:
            self._bundled = False
            magic = bundle_magic(self._bundle)
            if magic is not None:
                src = os.path.dirname(os.path.abspath(self._py_func.__code__.co_filename))
                where = os.path.join(self._bundle, os.path.relpath(src, os.path.dirname(self._bundle)))
                self._bundled = (magic, IndexDataCacheFile(
                    where, self._impl.filename_base, self._impl.locator.get_source_stamp()))
        return self._bundled

    def _bundle_failed(self, exc):
        self._bundled = False
        _warn_once(("damaged", self._bundle), f"the compiled kernels in {self._bundle} hold a "
                   f"damaged file, for {self._py_func.__qualname__} ({type(exc).__name__}: {exc}); "
                   "that kernel compiles instead (cached on disk after)")

    def _bundled_entry(self, key):
        """The bundle's data for ``key``, None if it has none; a damaged or missing file (one
        the index lists) raises. (numba's ``IndexDataCacheFile.load`` would take a missing data
        file for a miss; the index and data helpers are numba's own, whose version the bundle
        pins.)"""
        index = self._bundled[1]
        name = index._load_index().get(key)
        return None if name is None else index._load_data(name)

    def has_entries(self) -> bool:
        """Does the bundle or numba's cache hold machine code of this kernel's current source?"""
        bundled = self._bundle_file()
        if bundled:
            try:
                if bundled[1]._load_index():
                    return True
            except Exception as exc:  # unpickling a damaged index: any of a dozen types
                self._bundle_failed(exc)
        return bool(self._cache_file._load_index())

    def load_overload(self, sig, target_context):
        bundled = self._bundle_file()
        if bundled:
            target_context.refresh()
            _, _, code = self._index_key(sig, target_context.codegen())
            try:
                data = self._bundled_entry((sig, bundled[0], code))
                if data is not None:
                    return self._impl.rebuild(target_context, data)
            except Exception as exc:  # a damaged file: compile, as without the bundle
                self._bundle_failed(exc)
        data = super().load_overload(sig, target_context)
        if data is None and self._bundle in _unused:  # about to compile what the bundle has
            _warn_once(("unused", self._bundle),
                       f"the compiled kernels in {self._bundle} are not used: {_unused[self._bundle]}; "
                       "the kernels compile on first use instead, as in a source checkout "
                       "(a minute or so, cached on disk after)")
        return data


def njit(**options):
    """``numba.njit(**options)``, with :class:`KernelCache` when ``cache=True``."""
    cache = options.pop("cache", False)
    jit = numba.njit(**options)

    def wrap(fn):
        d = jit(fn)
        if cache and isinstance(d, Dispatcher):  # NUMBA_DISABLE_JIT gives the function back
            d._cache = KernelCache(d.py_func)
        return d

    return wrap
