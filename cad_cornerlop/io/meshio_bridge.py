"""Other mesh formats through meshio: VTK (``.vtu``, ``.vtk``), XDMF, Medit (``.mesh``), MED
(``.med``, Salome / code_aster), Wavefront ``.obj``.

Cells are two meshio blocks per file, ``line`` (the marked edges, ``mesh.edges``) and
``triangle``, in that order (``line3`` and ``triangle6`` for a second-order mesh, meshio's and
VTK's node order being gmsh's), with integer cell data (``-1`` where a field does not apply).
Lines run with their domain on the left, interfaces with the lower region on the left
(:func:`cad_cornerlop.io.groups.domain_left`); ``edge_t0`` / ``edge_t1`` follow the line's
nodes, so a line with ``edge_t0 > edge_t1`` was reversed and :func:`read_meshio` turns it back.

- ``region``: region id of each triangle (``-1`` on lines);
- ``marker``: CAD edge (source) id of each line (``-1`` on triangles);
- ``curve``: input curve id of each line, ``edge_curve`` (``-1`` on triangles);
- ``edge_t0``, ``edge_t1``: curve parameters of each line's end points (``edge_param``), when
  the mesh has them (NaN on triangles);
- ``gmsh:physical`` / ``gmsh:geometrical``: the tag of the first physical group of the cell's
  entity and the entity tag (:mod:`cad_cornerlop.io.groups`), under meshio's own names. The
  group names are not in these files, so a meshio conversion of them to ``.msh`` cannot name
  the groups (with meshio 5.3.5 it fails outright on mixed line / triangle files): write
  ``.msh`` with :func:`cad_cornerlop.io.write` instead.

Medit (``Dimension 2``: x, y only) keeps one integer per cell, ``medit:ref``, unique across
dimensions: region + 1 for triangles, ``R + s + 1`` for the lines of CAD edge s (R = the number
of regions that have triangles, the largest triangle ref). Wavefront ``.obj`` holds triangles only (no lines, no data). MED keeps
the fields above and the named groups, as MED element families: the triangles of region r are
family ``-(r + 1)``, the lines of CAD edge s family ``-(R + s + 1)`` (R regions), and each family
lists the physical groups (:mod:`cad_cornerlop.io.groups`) its entity belongs to, so Salome and
code_aster see the ``.msh`` file's groups. The other meshio formats store no group names.
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError
from ..result import Mesh
from . import groups as _groups

#: extension -> (meshio format name, what survives a round trip)
FORMATS = {
    ".vtu": ("vtu", "points, triangles, edges, regions, markers, curves"),
    ".vtk": ("vtk", "points, triangles, edges, regions, markers, curves"),
    ".xdmf": ("xdmf", "points, triangles, edges, regions, markers, curves"),  # HDF5 via h5py
    ".mesh": ("medit", "points, triangles, edges, regions, markers"),
    ".med": ("med", "points, triangles, edges, regions, markers, curves, named groups"),
    ".obj": ("obj", "points, triangles"),
}


#: formats that refuse second-order meshes, and why
_FIRST_ORDER_ONLY = {
    ".mesh": "meshio's Medit writer skips 6-node triangles and 3-node lines without an error",
    ".obj": "Wavefront .obj has no quadratic faces",
    ".xdmf": "meshio 5.3 cannot read back its own mixed XDMF topology with quadratic cells",
}


def to_meshio(mesh):
    """The mesh as a ``meshio.Mesh`` with ``line`` and ``triangle`` blocks and cell data.

    Parameters
    ----------
    mesh : Mesh

    Returns
    -------
    meshio.Mesh
        Points with ``z = 0``; cell data ``region``, ``marker``, ``curve``, ``gmsh:physical``,
        ``gmsh:geometrical`` (see the module docstring).
    """
    import meshio

    order = _groups.check_mesh(mesh)
    tri = np.asarray(mesh.triangles, np.int64).reshape(-1, 3 * order)
    edges, flipped = _groups.oriented_edges(mesh)
    edges = edges.reshape(-1, order + 1)
    reg = np.asarray(mesh.regions, np.int64)
    src = _groups.edge_sources(mesh)
    curve = np.asarray(mesh.edge_curve, np.int64)
    phys = _groups.entity_physicals(_groups.physical_groups(mesh))
    first = {k: v[0] for k, v in phys.items()}
    xyz = np.zeros((len(mesh.points), 3))
    xyz[:, :2] = mesh.points
    ne, nt = len(edges), len(tri)
    data = {
        "region": [np.full(ne, -1), reg],
        "marker": [src, np.full(nt, -1)],
        "curve": [curve, np.full(nt, -1)],
        "gmsh:physical": [np.array([first.get((1, s + 1), 0) for s in src], np.int64),
                          np.array([first.get((2, r + 1), 0) for r in reg], np.int64)],
        "gmsh:geometrical": [src + 1, reg + 1],
    }
    param = getattr(mesh, "edge_param", None)
    if param is not None:
        param = np.asarray(param, np.float64).reshape(-1, 2).copy()
        param[flipped] = param[flipped][:, ::-1]
        data["edge_t0"] = [param[:, 0], np.full(nt, np.nan)]  # scalars: VTK pads 2-vectors to 3
        data["edge_t1"] = [param[:, 1], np.full(nt, np.nan)]
    kinds = ("line", "triangle") if order == 1 else ("line3", "triangle6")
    return meshio.Mesh(xyz, [(kinds[0], edges), (kinds[1], tri)], cell_data=data)


def write_meshio(mesh, path, **options):
    """Write ``mesh`` with meshio; the format follows the extension (see :data:`FORMATS`).

    Parameters
    ----------
    mesh : Mesh
    path : str or path-like
    **options
        Passed to ``meshio.write`` (for example ``binary=False`` for ``.vtu`` / ``.vtk``).
    """
    import meshio

    ext = _extension(path)
    fmt = FORMATS[ext][0]
    if ext in _FIRST_ORDER_ONLY and _groups.check_mesh(mesh) == 2:
        raise FormatError(f"{ext} files cannot hold this second-order mesh: {_FIRST_ORDER_ONLY[ext]}; "
                          "write .msh, .vtu, .vtk or .med, or mesh.vertex_mesh()")
    m = to_meshio(mesh)
    if fmt == "medit":  # 2D points: meshio writes "Dimension" from their number of columns
        n_reg = int(np.asarray(mesh.regions).max(initial=-1)) + 1
        line_ref, tri_ref = m.cell_data["gmsh:geometrical"]
        m = meshio.Mesh(m.points[:, :2], m.cells, cell_data={"medit:ref": [line_ref + n_reg, tri_ref]})
    elif fmt == "med":
        _med_families(mesh, m)
    elif fmt == "obj":
        m = meshio.Mesh(m.points, [m.cells[1]])
    keep = [i for i, b in enumerate(m.cells) if len(b.data)]  # a mesh without edges: meshio's
    if len(keep) < len(m.cells):  # VTK / XDMF writers and its MED reader fail on empty blocks
        m.cells = [m.cells[i] for i in keep]
        m.cell_data = {k: [v[i] for i in keep] for k, v in m.cell_data.items()}
    from .atomic import replacing_files

    with replacing_files(path) as tmp:  # XDMF writes an .h5 beside it: move both
        try:
            meshio.write(tmp, m, file_format=fmt, **options)
        except OSError as exc:
            raise FormatError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc
        except TypeError as exc:
            raise FormatError(f"bad option for {ext} files {sorted(options)}: {exc}") from exc
        except meshio.WriteError as exc:
            raise FormatError(f"cannot write {str(path)!r}: {exc}") from exc


def _med_families(mesh, m):
    """MED element families for the triangles (by region) and lines (by CAD edge) of ``m``,
    each carrying the names of the physical groups that contain its entity."""
    groups = _groups.physical_groups(mesh)
    names = {}
    for dim, _, name, ents in groups:
        for e in ents:
            names.setdefault((dim, e), []).append(name)
    reg = np.asarray(mesh.regions, np.int64)
    src = _groups.edge_sources(mesh)
    n_reg = int(max(reg.max(initial=-1) + 1, len(getattr(mesh, "region_names", []) or [])))
    fam_tri = -(reg + 1)
    fam_line = -(n_reg + src + 1)
    tags = {}
    for r in np.unique(reg):
        tags[int(-(r + 1))] = names.get((2, int(r) + 1), [f"region_{int(r)}"])
    for e in np.unique(src):
        tags[int(-(n_reg + e + 1))] = names.get((1, int(e) + 1), [f"edge_{int(e)}"])
    # meshio's MED writer takes the families from cell_data["cell_tags"] and m.cell_tags;
    # the other fields go out as MED fields (NaN padding is fine for floats)
    m.cell_data["cell_tags"] = [fam_line.astype(np.int64), fam_tri.astype(np.int64)]
    m.cell_data = {k.replace(":", "_"): v for k, v in m.cell_data.items()}
    m.cell_tags = tags


def _extension(path):
    ext = "." + str(path).rsplit(".", 1)[-1].lower() if "." in str(path) else ""
    if ext not in FORMATS:
        raise FormatError(
            f"meshio bridge: unsupported extension {ext!r} (supported: {', '.join(FORMATS)})"
        )
    return ext


def _cell_field(m, names, kind, n, default):
    """The first of ``names`` present in the cell data, over the blocks of ``kind``."""
    blocks = [i for i, b in enumerate(m.cells) if b.type == kind]
    if not blocks:
        return np.full(n, default, np.int64)
    for name, shift in names:
        if name in m.cell_data:
            return np.concatenate([np.asarray(m.cell_data[name][i], np.int64) for i in blocks]) + shift
    return np.full(n, default, np.int64)


def read_meshio(path) -> Mesh:
    """Read a mesh with meshio, best effort: points, triangles, edges, regions and markers.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Mesh
        ``regions`` from cell data ``region`` (else ``gmsh:geometrical - 1`` or
        ``medit:ref - 1``, else 0); CAD edge ids from ``marker`` (same fallbacks); curve ids from
        ``curve`` (else one curve per CAD edge). Group names are not recovered.
    """
    import meshio

    try:
        m = meshio.read(path)
    except OSError as exc:
        raise FormatError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from exc
    except Exception as exc:  # meshio raises its own ReadError and assorted parse errors
        raise FormatError(f"cannot read {str(path)!r} with meshio: {exc}") from exc
    points = np.ascontiguousarray(m.points[:, :2], np.float64)
    quadratic = any(b.type == "triangle6" for b in m.cells)
    tkind, lkind = ("triangle6", "line3") if quadratic else ("triangle", "line")
    if quadratic and any(b.type in ("triangle", "line") for b in m.cells):
        raise FormatError(f"{str(path)!r}: first- and second-order cells mixed")
    tri = [b.data for b in m.cells if b.type == tkind]
    lines = [b.data for b in m.cells if b.type == lkind]
    k = 2 if quadratic else 1
    tri = np.concatenate(tri).astype(np.int64) if tri else np.zeros((0, 3 * k), np.int64)
    edges = np.concatenate(lines).astype(np.int64) if lines else np.zeros((0, k + 1), np.int64)
    fall = [("gmsh:geometrical", -1), ("medit:ref", -1)]
    regions = _cell_field(m, [("region", 0)] + fall, tkind, len(tri), 0)
    n_reg = int(regions.max(initial=-1)) + 1  # Medit line refs start after the regions
    src = _cell_field(m, [("marker", 0), ("gmsh:geometrical", -1), ("medit:ref", -1 - n_reg)],
                      lkind, len(edges), 0)
    curve = _cell_field(m, [("curve", 0)], lkind, len(edges), -1)
    if len(curve) and curve.min() >= 0:
        curve_source = np.zeros(curve.max() + 1, np.int64)
        curve_source[curve] = src
    else:
        curve_source, curve = np.unique(src, return_inverse=True)
    param = None
    if "edge_t0" in m.cell_data and "edge_t1" in m.cell_data and lines:
        blocks = [i for i, b in enumerate(m.cells) if b.type == lkind]
        param = np.column_stack(
            [np.concatenate([np.asarray(m.cell_data[k][i], float) for i in blocks]) for k in ("edge_t0", "edge_t1")]
        )
        flip = param[:, 0] > param[:, 1]  # reversed for the file (domain left): turn back
        edges[flip, 0], edges[flip, 1] = edges[flip, 1], edges[flip, 0].copy()
        param[flip] = param[flip][:, ::-1]
    return Mesh(points=points, triangles=tri, regions=regions, edges=edges, edge_param=param,
                edge_curve=curve.astype(np.int64), curve_source=curve_source.astype(np.int64))
