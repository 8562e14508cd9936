"""Mesh files: :func:`write` and :func:`read`, the format chosen by the file extension.

``.msh`` is gmsh's MSH format, written by our own :mod:`cad_cornerlop.io.msh` (4.1 by default,
2.2 on request, ASCII or binary) with named physical groups; the other extensions go through
meshio (:mod:`cad_cornerlop.io.meshio_bridge`). Pictures: :mod:`cad_cornerlop.io.pyvista` and
:mod:`cad_cornerlop.io.plot`.
"""

from __future__ import annotations

import os

from ..errors import FormatError
from .meshio_bridge import FORMATS as _MESHIO_FORMATS

#: every extension :func:`write` and :func:`read` accept
SUPPORTED = (".msh",) + tuple(_MESHIO_FORMATS)


def _extension(path):
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in SUPPORTED:
        raise FormatError(
            f"unknown mesh file extension {ext or '(none)'!r} in {os.fspath(path)!r}; "
            f"supported: {', '.join(SUPPORTED)}"
        )
    return ext


def write(mesh, path, **options):
    """Write ``mesh`` to ``path``; the format follows the extension.

    Parameters
    ----------
    mesh : Mesh
    path : str or path-like
        ``.msh`` (gmsh), ``.vtu``, ``.vtk``, ``.mesh`` (Medit) or ``.obj``.
    **options
        For ``.msh``: ``version="4.1"`` or ``"2.2"``, ``binary=False``, ``metadata=True``
        (see :func:`cad_cornerlop.io.msh.write_msh`); otherwise passed to ``meshio.write``.

    Notes
    -----
    Every format follows :mod:`cad_cornerlop.io.groups`: physical tags unique across dimensions,
    lines with their domain on the left (outward normal on their right), interface lines with
    the lower region on the left. The write is atomic (a temporary file beside ``path``, then
    renamed over it).

    Raises
    ------
    FormatError
        Unknown extension (the message lists the supported ones), or a path that cannot be
        written (missing directory, no permission), or a second-order mesh for a format that
        cannot hold it (``.mesh``, ``.obj``, ``.xdmf``).
    InputError
        MSH 2.2 and a region or CAD edge in two physical groups.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from cad_cornerlop.result import Mesh
    >>> m = Mesh(np.array([[0., 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]), np.array([0]))
    >>> d = tempfile.mkdtemp()
    >>> write(m, os.path.join(d, "t.msh"), binary=True)
    >>> read(os.path.join(d, "t.msh")).n_triangles
    1
    """
    ext = _extension(path)
    directory = os.path.dirname(os.path.abspath(os.fspath(path)))
    if not os.path.isdir(directory):
        raise FormatError(f"cannot write {os.fspath(path)!r}: directory {directory!r} does not exist")
    if ext == ".msh":
        from .msh import write_msh

        unknown = set(options) - {"version", "binary", "metadata"}
        if unknown:
            raise FormatError(
                f"unknown option(s) {sorted(unknown)} for .msh files (version, binary, metadata)"
            )
        return write_msh(mesh, path, **options)
    from .meshio_bridge import write_meshio

    return write_meshio(mesh, path, **options)


def read(path):
    """Read a mesh file written by :func:`write` (format by extension); returns a ``Mesh``.

    ``.msh`` files come back whole (see :func:`cad_cornerlop.io.msh.read_msh`); the other formats
    best effort (:func:`cad_cornerlop.io.meshio_bridge.read_meshio`).
    """
    ext = _extension(path)
    if not os.path.isfile(os.fspath(path)):
        raise FormatError(f"cannot read {os.fspath(path)!r}: no such file")
    if ext == ".msh":
        from .msh import read_msh

        return read_msh(path)
    from .meshio_bridge import read_meshio

    return read_meshio(path)


__all__ = ["SUPPORTED", "read", "write"]
