"""cad_cornerlop: quality triangular meshes of CAD sketch faces by Ruppert's corner lopping.

The public API: :func:`mesh` (any source to a :class:`Mesh`), :func:`mesh_many` (many sources,
on all cores or a Dask cluster), :func:`delaunay` (points to
triangles), :func:`read` (a mesh file back), :class:`PRCC` (the curve complex), :class:`Options`,
and the curve classes in :mod:`cad_cornerlop.curves`. CAD libraries are imported only when a CAD
object is meshed; numba kernels compile (once, cached on disk) on first use.
"""

__version__ = "0.1.0"

from .engine.delaunay import delaunay
from .errors import (
    CADError,
    CornerlopError,
    FormatError,
    GeometryError,
    InputError,
    RefinementError,
)
from .io import read
from .mesh import Mesh
from .options import PROVEN_MIN_ANGLE, Options
from .prcc import PRCC
from .verify import VerificationError

# Last: the function ``mesh`` must win over the submodule ``cad_cornerlop.mesh`` (importing a
# submodule sets the package attribute of the same name).
from .api import mesh, to_prcc  # noqa: E402
from .batch import mesh_many  # noqa: E402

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
    "CADError",
    "CornerlopError",
    "FormatError",
    "GeometryError",
    "InputError",
    "RefinementError",
    "VerificationError",
]
