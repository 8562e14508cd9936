"""A :class:`~cad_cornerlop.Mesh` as an NGSolve mesh, in memory, first or second order.

The file route works at first order (``m.write("m.msh", version="2.2")`` then netgen's
``ReadGmsh``), but netgen 6.2's ``ReadGmsh`` takes any element type above 3 for a volume
element, so a 2D file with 6-node triangles comes back as an empty 3D mesh, gmsh's own files
included. :func:`to_ngsolve` builds the netgen mesh from the arrays instead, with what the files
carry: a material per region (its physical-group name), a boundary condition name per line,
every line with its domain on its left (so ``specialcf.normal`` points out of the domain, and
interfaces have the lower region on the left), and at second order the curve-edge midpoints on
the exact curves (6-node triangles, 3-node segments). As with MSH 2.2, an edge can have one
name only: overlapping boundary groups are refused. netgen is imported here only.
"""

from __future__ import annotations

import numpy as np

from . import groups as _groups


def to_ngsolve(mesh):
    """The ``ngsolve.Mesh`` of ``mesh`` (first or second order), names and normals as in the files.

    Raises
    ------
    InputError
        If an edge or a region lies in two named groups (one name per element, as MSH 2.2).

    Examples
    --------
    >>> import shapely, ngsolve, cad_cornerlop as cl
    >>> from cad_cornerlop.io.ngsolve import to_ngsolve
    >>> m = cl.mesh(shapely.box(0, 0, 2, 1), max_area=0.1, boundaries={"left": [3]})
    >>> ng = to_ngsolve(m)
    >>> sorted(set(ng.GetBoundaries())), round(ngsolve.Integrate(1, ng), 12)
    (['edge_1', 'edge_2', 'edge_3', 'left'], 2.0)
    """
    import netgen.meshing as nm
    import ngsolve

    groups = _groups.physical_groups(mesh)
    _groups.refuse_overlaps(groups, None, "an NGSolve mesh")
    name_of = {(dim, e): name for dim, _, name, ents in groups for e in ents}
    order = mesh.order
    tri = np.asarray(mesh.triangles, np.int64)
    reg = np.asarray(mesh.regions, np.int64)
    edges, _ = _groups.oriented_edges(mesh)
    src = _groups.edge_sources(mesh)

    ng = nm.Mesh(dim=2)
    pts = np.asarray(mesh.points, float)
    ng.AddPoints(np.ascontiguousarray(np.c_[pts, np.zeros(len(pts))]))
    # netgen's 6-node triangle: the vertices, then the midpoint opposite each vertex
    # (gmsh's midpoints are those of the edges 01, 12, 20)
    cols = [0, 1, 2] if order == 1 else [0, 1, 2, 4, 5, 3]
    materials = {}
    for r in np.unique(reg):
        name = name_of.get((2, int(r) + 1), f"region_{int(r) + 1}")
        index = materials.setdefault(name, len(materials) + 1)
        ng.SetMaterial(index, name)
        ng.AddElements(dim=2, index=index, data=np.ascontiguousarray(tri[reg == r][:, cols]), base=0)
    bcs = {}
    for s in np.unique(src):
        name = name_of.get((1, int(s) + 1), f"edge_{int(s) + 1}")
        if name not in bcs:
            bcs[name] = len(bcs) + 1
            ng.Add(nm.FaceDescriptor(bc=bcs[name], surfnr=1, domin=1, domout=0))
            ng.SetBCName(bcs[name] - 1, name)
        ng.AddElements(dim=1, index=bcs[name], data=np.ascontiguousarray(edges[src == s]), base=0)
    return ngsolve.Mesh(ng)
