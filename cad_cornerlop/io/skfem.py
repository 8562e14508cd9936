"""Second-order files into scikit-fem with their named boundaries.

``skfem.Mesh.load`` reads a 6-node triangle file as ``MeshTri2`` with its subdomains, but it
looks the boundaries up among 2-node ``line`` cells only (scikit-fem 12: ``BOUNDARY_TYPE_MAPPING
'triangle6': 'line'  # TODO``), so the 3-node lines that gmsh's format requires at second order
(ours and gmsh's own files alike) give a mesh without ``boundaries``. :func:`load` reads the file
with meshio, numbers the vertex nodes first (``MeshTri2`` does so itself, but then matches the
lines against its facets in the file's numbering: with MSH 4.1, whose nodes come in entity
blocks, the names land on the wrong facets), hands the 3-node lines to scikit-fem as the 2-node
lines of their end points (what ``MeshTri2`` facets are), and lets scikit-fem's own loader do
the rest. First-order files go to scikit-fem's loader unchanged. scikit-fem is imported here only.
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError


def load(path):
    """A scikit-fem mesh (``MeshTri1`` or ``MeshTri2``) of the ``.msh`` file ``path``, with
    ``boundaries`` and ``subdomains`` by physical-group name.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from cad_cornerlop.result import Mesh
    >>> m = Mesh(np.array([[0., 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]), np.array([0]),
    ...          edges=np.array([[0, 1]]), edge_curve=np.array([0]))
    >>> path = os.path.join(tempfile.mkdtemp(), "t.msh")
    >>> m.write(path)
    >>> import contextlib, io
    >>> with contextlib.redirect_stdout(io.StringIO()):  # meshio prints an empty line
    ...     sk = load(path)
    >>> sorted(sk.boundaries)
    ['edge_1']
    """
    import meshio
    from skfem.io.meshio import from_meshio

    try:
        m = meshio.read(path)
    except Exception as exc:  # meshio raises its own ReadError and assorted parse errors
        raise FormatError(f"cannot read {str(path)!r} with meshio: {exc}") from exc
    quadratic = any(b.type == "triangle6" for b in m.cells)
    if not quadratic:
        return from_meshio(m)
    # MeshTri2 numbers its vertices 0..nv-1 and its midpoints after them, but matches the file's
    # lines against its facets in meshio's numbering, which for MSH 4.1 follows the node blocks
    # (vertices and midpoints mixed): renumber the vertices first, as a 2.2 file has them
    tri = np.concatenate([b.data for b in m.cells if b.type == "triangle6"])
    is_vertex = np.zeros(len(m.points), bool)
    is_vertex[tri[:, :3]] = True
    order = np.concatenate([np.flatnonzero(is_vertex), np.flatnonzero(~is_vertex)])
    new = np.empty_like(order)
    new[order] = np.arange(len(order))
    cells = []
    for b in m.cells:
        data = new[b.data]
        cells.append(meshio.CellBlock("line", np.ascontiguousarray(data[:, :2])) if b.type == "line3"
                     else meshio.CellBlock(b.type, data))
    m2 = meshio.Mesh(m.points[order], cells, cell_data=m.cell_data, field_data=m.field_data,
                     cell_sets=m.cell_sets)
    # (scikit-fem's boundary orientation does not handle 6-node triangles: it would only warn)
    return from_meshio(m2, ignore_orientation=True)
