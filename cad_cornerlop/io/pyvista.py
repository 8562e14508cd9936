"""The mesh as pyvista objects, with per-triangle quality as cell data.

pyvista is imported inside the functions only. For pictures without a display set
``pyvista.OFF_SCREEN = True``.
"""

from __future__ import annotations

import numpy as np

from . import groups as _groups


def cell_quality(mesh):
    """Per-triangle ``(min_angle_deg, radius_edge)``, both ``(M,) float64``, of the vertex
    triangles (see :mod:`cad_cornerlop.measures`; degenerate triangles have ``inf``)."""
    from ..measures import angles, radius_edge

    tri = np.asarray(mesh.triangles, np.int64)
    p = np.asarray(mesh.points, np.float64)[tri.reshape(len(tri), -1)[:, :3]]  # the vertices
    return (angles(p).min(1) if len(p) else np.zeros(0)), radius_edge(p)


def _xyz(mesh, in_3d):
    pts = np.asarray(mesh.points, np.float64)
    if in_3d and mesh.plane is not None:
        o, u, v = (np.asarray(a, np.float64) for a in mesh.plane)
        return o + pts[:, :1] * u + pts[:, 1:2] * v
    return np.column_stack([pts, np.zeros(len(pts))])


def to_pyvista(mesh, *, in_3d=False):
    """The triangles as a ``pyvista.UnstructuredGrid``.

    Parameters
    ----------
    mesh : Mesh
    in_3d : bool
        Place the points on the sketch plane, ``origin + x * xdir + y * ydir`` (when
        ``mesh.plane`` is set); otherwise ``z = 0``.

    Returns
    -------
    pyvista.UnstructuredGrid
        One ``TRIANGLE`` cell per triangle (``QUADRATIC_TRIANGLE`` for a second-order mesh: VTK's
        node order is gmsh's), cell data ``region`` (int), ``min_angle`` (degrees) and
        ``radius_edge`` (circumradius / shortest edge), both of the vertex triangle.

    Examples
    --------
    >>> import numpy as np
    >>> from cad_cornerlop.result import Mesh
    >>> m = Mesh(np.array([[0., 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]), np.array([0]))
    >>> grid = to_pyvista(m)
    >>> grid.n_cells, round(float(grid.cell_data["min_angle"][0]), 6)
    (1, 45.0)
    """
    import pyvista as pv

    order = _groups.check_mesh(mesh)
    tri = np.asarray(mesh.triangles, np.int64).reshape(-1, 3 * order)
    cells = np.column_stack([np.full(len(tri), 3 * order), tri]).ravel()
    kind = pv.CellType.TRIANGLE if order == 1 else pv.CellType.QUADRATIC_TRIANGLE
    types = np.full(len(tri), kind, np.uint8)
    grid = pv.UnstructuredGrid(cells, types, _xyz(mesh, in_3d))
    min_angle, ratio = cell_quality(mesh)
    grid.cell_data["region"] = np.asarray(mesh.regions, np.int64)
    grid.cell_data["min_angle"] = min_angle
    grid.cell_data["radius_edge"] = ratio
    return grid


def boundary_to_pyvista(mesh, *, in_3d=False):
    """The marked edges (boundaries and interfaces) as a ``pyvista.PolyData`` of lines.

    Parameters
    ----------
    mesh : Mesh
    in_3d : bool
        As in :func:`to_pyvista`.

    Returns
    -------
    pyvista.PolyData
        One line per edge of ``mesh.edges`` (a 3-point polyline end, midpoint, end for a
        second-order mesh), cell data ``marker`` (CAD edge / source id) and ``curve`` (input
        curve id).
    """
    import pyvista as pv

    order = _groups.check_mesh(mesh)
    edges = np.asarray(mesh.edges, np.int64).reshape(-1, order + 1)
    if order == 2:
        edges = edges[:, [0, 2, 1]]
    lines = np.column_stack([np.full(len(edges), order + 1), edges]).ravel()
    poly = pv.PolyData(_xyz(mesh, in_3d), lines=lines if len(edges) else None)
    poly.cell_data["marker"] = _groups.edge_sources(mesh)
    poly.cell_data["curve"] = np.asarray(mesh.edge_curve, np.int64)
    return poly
