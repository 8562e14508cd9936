"""cad_cornerlop: quality triangular meshes of CAD sketch faces by Ruppert's corner lopping.

The public API: :func:`mesh` (any source to a :class:`Mesh`), :func:`mesh_many` (many sources,
on all cores or a Dask cluster), :func:`delaunay` (points to
triangles), :func:`read` (a mesh file back), :class:`PRCC` (the curve complex), :class:`Options`,
and the curve classes in :mod:`cad_cornerlop.curves`. CAD libraries are imported only when a CAD
object is meshed; numba kernels compile (once, cached on disk) on first use, and
``cornerlop compile`` compiles all of them ahead of time.

Importing the package is cheap: each public name is imported on first use (PEP 562), so
``import cad_cornerlop`` (and the ``cornerlop`` command's start, which must answer Ctrl-C from
its first moment) loads neither numba nor scipy.
"""

import importlib
import os
import sys

__version__ = "0.1.0"


def _cache_fallback():
    """Where numba caches the compiled kernels when the package directory is read-only.

    numba writes its cache next to the sources (``__pycache__``), else in the per-user
    ``$XDG_CACHE_HOME/numba`` (``~/.cache/numba``); with neither writable it refuses to define
    the kernels at all. Then (and only then) this sets ``NUMBA_CACHE_DIR`` to a directory of
    this user's own (mode 0700, so no other user can plant code in it) in the temporary
    directory. An explicit ``NUMBA_CACHE_DIR`` always wins. Returns the directory chosen, or None.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    here = os.path.dirname(os.path.abspath(__file__))
    if all(os.access(os.path.join(here, sub), os.W_OK) for sub in ("engine", "refine", "curves")):
        return None
    user = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "numba")
    try:
        os.makedirs(user, exist_ok=True)
        if os.access(user, os.W_OK):
            return None
    except OSError:
        pass
    import tempfile

    uid = os.getuid() if hasattr(os, "getuid") else "user"
    path = os.path.join(tempfile.gettempdir(), f"cad_cornerlop-numba-{uid}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.stat(path)
        if hasattr(os, "getuid") and (st.st_uid != os.getuid() or st.st_mode & 0o022):
            return None  # not ours, or others may write there: let numba decide
    except OSError:
        return None
    os.environ["NUMBA_CACHE_DIR"] = path
    numba_config = sys.modules.get("numba.core.config")
    if numba_config is not None:  # numba already imported: it read the variable already
        numba_config.CACHE_DIR = path
    return path


_cache_fallback()

from .errors import (  # noqa: E402  (stdlib only)
    BundleWarning,
    CADError,
    CornerlopError,
    FormatError,
    GeometryError,
    InputError,
    RefinementError,
)

#: public name -> the submodule that defines it (imported on first use)
_LAZY = {
    "mesh": ".api",
    "to_prcc": ".api",
    "mesh_many": ".batch",
    "delaunay": ".engine.delaunay",
    "read": ".io",
    "Mesh": ".result",
    "Options": ".options",
    "PROVEN_MIN_ANGLE": ".options",
    "PRCC": ".prcc",
    "VerificationError": ".verify",
}

__all__ = [
    "__version__",
    "mesh",
    "mesh_many",
    "to_prcc",
    "delaunay",
    "read",
    "Mesh",
    "Options",
    "PRCC",
    "PROVEN_MIN_ANGLE",
    "BundleWarning",
    "CADError",
    "CornerlopError",
    "FormatError",
    "GeometryError",
    "InputError",
    "RefinementError",
    "VerificationError",
]


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
