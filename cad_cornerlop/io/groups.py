"""The gmsh physical-group layout of a :class:`~cad_cornerlop.result.Mesh`: entities, groups, tags.

Every writer that knows about named groups (``io/msh/``, ``io/meshio_bridge.py``) takes its
numbering from here, so a mesh is numbered the same way in every file.

Entities (gmsh's "elementary" entities)
--------------------------------------
- one 2D entity per region ``r``, tag ``r + 1``;
- one 1D entity per CAD edge (``source``) id ``s`` that occurs in ``mesh.edges``, tag ``s + 1``;
  the source of edge ``e`` is ``curve_source[edge_curve[e]]`` (``edge_curve[e]`` itself when
  ``curve_source`` is empty);
- 0D entities only in the MSH 4.1 ``$Entities`` section (``io/msh/v41.py``), for the vertices where
  CAD edges end; they carry no elements and no groups.

Physical groups (2: regions, then 1: CAD edges), tags unique across dimensions
-----------------------------------------------------------------------------
1. Per dimension, the user-named groups (``region_groups`` for dimension 2, ``boundary_groups``
   for dimension 1) come first, local numbers ``1 .. k`` in dict insertion order.
2. Every entity ``e`` (tag ``e + 1``) that no named group contains then gets a default group of its
   own, local number ``k + e + 1``, named ``region_names[e]`` (or ``"region_{e+1}"``) for regions
   and ``"edge_{e+1}"`` for CAD edges.
3. The dimension-2 groups keep their local numbers as tags; the dimension-1 tags are their local
   numbers plus ``offset``, the largest dimension-2 tag. No tag names two groups, as gmsh
   numbers them: readers that look a name up by tag alone (scikit-fem, NGSolve, Medit refs) cannot
   confuse an edge group with a region.

So without named groups region ``r`` is group ``r + 1`` and CAD edge ``s`` is group ``R + s + 1``
(R regions), and every element lies in at least one group (gmsh drops elements outside all
physical groups when it saves). :func:`names_from_groups` inverts the rule.
"""

from __future__ import annotations

import numpy as np

from ..edgekeys import triangles_on_sides
from ..errors import InputError


def check_mesh(mesh):
    """Raise :class:`InputError` unless the arrays of ``mesh`` have the documented shapes:
    triangles ``(m, 3)`` with edges ``(E, 2)``, or second order ``(m, 6)`` with ``(E, 3)``."""
    pts = np.asarray(mesh.points)
    tri = np.asarray(mesh.triangles)
    edges = np.asarray(mesh.edges)
    n = len(pts)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"mesh.points must have shape (n, 2), not {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InputError("mesh.points has non-finite coordinates")
    order = 2 if tri.ndim == 2 and tri.shape[1] == 6 else 1
    for name, arr, k in (("triangles", tri, (3, 6)), ("edges", edges, (order + 1,))):
        if arr.size == 0:
            continue
        if arr.ndim != 2 or arr.shape[1] not in k:
            want = " or ".join(f"(m, {j})" for j in k)
            raise InputError(f"mesh.{name} must have shape {want}, not {arr.shape}"
                             + (" (second-order triangles need 3-node edges)" if name == "edges" and order == 2 else ""))
        if arr.min() < 0 or arr.max() >= n:
            raise InputError(f"mesh.{name} refers to vertices outside 0..{n - 1}")
    if len(np.asarray(mesh.regions)) != len(tri):
        raise InputError(
            f"mesh.regions has {len(np.asarray(mesh.regions))} entries for {len(tri)} triangles"
        )
    if len(np.asarray(mesh.regions)) and np.asarray(mesh.regions).min() < 0:
        raise InputError("mesh.regions has negative region ids")
    if len(np.asarray(mesh.edge_curve)) != len(edges):
        raise InputError(
            f"mesh.edge_curve has {len(np.asarray(mesh.edge_curve))} entries for {len(edges)} edges"
        )
    return order


def edge_sources(mesh) -> np.ndarray:
    """The CAD edge (source) id of every edge of ``mesh``, ``(E,) int64``."""
    curve = np.asarray(mesh.edge_curve, dtype=np.int64)
    source = np.asarray(mesh.curve_source, dtype=np.int64)
    if len(source) == 0:
        return curve.copy()
    if len(curve) and (curve.min() < 0 or curve.max() >= len(source)):
        raise InputError(
            f"edge_curve has ids outside 0..{len(source) - 1} (the curve_source range)"
        )
    return source[curve]


def n_regions(mesh) -> int:
    """Number of regions: ``len(region_names)`` or one more than the largest region id."""
    regions = np.asarray(mesh.regions, dtype=np.int64)
    top = int(regions.max()) + 1 if len(regions) else 0
    return max(len(mesh.region_names), top, 1)


def _layout(dim, named, entities, default_name, offset=0):
    """Groups of one dimension: ``named`` first, then a default group per uncovered entity;
    tags are the local numbers plus ``offset``."""
    groups = []
    covered = set()
    present = set(int(e) for e in entities)
    for tag, (name, ids) in enumerate(named.items(), start=1):
        ids = [int(i) for i in np.atleast_1d(np.asarray(ids, dtype=np.int64))]
        ents = sorted(set(i for i in ids if i in present))
        covered.update(ents)
        groups.append((dim, offset + tag, str(name), [e + 1 for e in ents]))
    k = len(named)
    for e in sorted(present - covered):
        groups.append((dim, offset + k + e + 1, default_name(e), [e + 1]))
    return groups


def tag_offset(groups) -> int:
    """The dimension-1 tag offset: the largest dimension-2 physical tag (0 without any)."""
    return max((g[1] for g in groups if g[0] == 2), default=0)


def physical_groups(mesh) -> list:
    """The physical groups of ``mesh``: ``[(dim, tag, name, entity_tags), ...]``.

    Parameters
    ----------
    mesh : Mesh

    Returns
    -------
    list of (int, int, str, list of int)
        Dimension 2 groups first, then dimension 1, each sorted by tag, no tag used twice
        (see the module docstring); ``entity_tags`` are the
        entity tags (region + 1, source + 1) the group contains. A named group that refers only
        to CAD edges absent from the mesh keeps its tag and has no entities.

    Examples
    --------
    >>> import numpy as np
    >>> from cad_cornerlop.result import Mesh
    >>> m = Mesh(np.array([[0., 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]), np.array([0]),
    ...          edges=np.array([[0, 1]]), edge_curve=np.array([0]), curve_source=np.array([3]))
    >>> physical_groups(m)
    [(2, 1, 'region_1', [1]), (1, 5, 'edge_4', [4])]
    """
    nreg = n_regions(mesh)
    for name, ids in mesh.region_groups.items():
        ids = np.atleast_1d(np.asarray(ids, dtype=np.int64))
        if len(ids) and (ids.min() < 0 or ids.max() >= nreg):
            raise InputError(f"region group {name!r} refers to regions outside 0..{nreg - 1}")
    names = list(mesh.region_names)

    def region_name(r):
        return str(names[r]) if r < len(names) and names[r] else f"region_{r + 1}"

    sources = np.unique(edge_sources(mesh))
    if len(sources) and sources.min() < 0:
        raise InputError("curve_source has negative CAD edge ids")
    regions = _layout(2, mesh.region_groups, range(nreg), region_name)
    return regions + _layout(1, mesh.boundary_groups, sources, lambda s: f"edge_{s + 1}",
                             tag_offset(regions))


def entity_physicals(groups) -> dict:
    """``{(dim, entity_tag): [physical tags]}`` from a :func:`physical_groups` list."""
    out = {}
    for dim, tag, _, ents in groups:
        for e in ents:
            out.setdefault((dim, e), []).append(tag)
    return out


def _invert(groups, default_name=None):
    """Split one dimension's groups into (default names by entity, named groups).

    The named groups are tags ``1..k``; find the smallest ``k`` for which every group with a
    larger tag is a default one: a singleton ``{e + 1}`` with tag ``k + e + 1``, ``e`` in no
    named group, and, when ``default_name`` is given, named ``default_name(e)``. A group with no
    entities also passes as the default group of ``e = tag - k - 1`` (an empty region in a 2.2
    file, where only elements carry the groups).
    """
    groups = sorted(groups, key=lambda g: g[1])

    def entity(g, k):
        return g[3][0] if len(g[3]) == 1 else g[1] - k if not g[3] else None

    for k in range(len(groups) + 1):
        named, default = groups[:k], groups[k:]
        if [g[1] for g in named] != list(range(1, k + 1)):
            continue
        covered = {e for g in named for e in g[3]}  # default groups exist for uncovered only
        if all(
            entity(g, k) is not None
            and entity(g, k) >= 1
            and g[1] == k + entity(g, k)
            and entity(g, k) not in covered
            and (default_name is None or g[2] == default_name(entity(g, k) - 1))
            for g in default
        ):
            return {entity(g, k) - 1: g[2] for g in default}, {
                g[2]: np.array(sorted(e - 1 for e in g[3]), np.int64) for g in named
            }
    # not our layout: every group is a named one
    return {}, {g[2]: np.array(sorted(e - 1 for e in g[3]), np.int64) for g in groups}


def names_from_groups(groups, n_regions):
    """Invert :func:`physical_groups`: ``(region_names, region_groups, boundary_groups)``.

    Parameters
    ----------
    groups : list of (dim, tag, name, entity_tags)
    n_regions : int
        Number of regions in the mesh read back.

    Notes
    -----
    Exact for files written by this package up to one ambiguity: named groups that are
    singletons covering regions in order cannot be told from default groups; they come back as
    ``region_names``, which writes the same file again.
    """
    default2, region_groups = _invert([g for g in groups if g[0] == 2])
    offset = tag_offset(groups)
    _, boundary_groups = _invert([(d, t - offset, name, ents) for d, t, name, ents in groups if d == 1],
                                 lambda s: f"edge_{s + 1}")
    region_names = [default2.get(r, f"region_{r + 1}") for r in range(n_regions)]
    return region_names, region_groups, boundary_groups


def refuse_overlaps(groups, version, target=None):
    """Raise :class:`InputError` if an entity lies in two physical groups (MSH 2.2, one physical
    tag per element, cannot say so: gmsh repeats the element per group, NGSolve then keeps the
    first name and counts the edge twice). ``target``: what cannot say it, if not the file
    format (e.g. "an NGSolve mesh")."""
    names = {}
    for dim, _, name, ents in groups:
        for e in ents:
            names.setdefault((dim, e), []).append(name)
    for (dim, e), ns in names.items():
        if len(ns) > 1:
            what = f"region {e - 1}" if dim == 2 else f"CAD edge {e - 1}"
            raise InputError(
                f"{what} is in {len(ns)} physical groups ({', '.join(map(repr, ns))}): "
                + (f"{target} gives each element one name; make the groups disjoint" if target else
                   f"MSH {version} gives each element one physical tag, so readers would keep one "
                   "name and count the element twice; write version='4.1' (any number of groups "
                   "per entity) or make the groups disjoint"))


def _as_2d(a, k):
    """``a`` as a 2D int64 array (an empty one of any shape as ``(0, k)``)."""
    a = np.asarray(a, np.int64)
    return a if a.ndim == 2 else a.reshape(-1, k)


def edge_sides(mesh):
    """The region on the left and on the right of every edge of ``mesh``, ``(E, 2) int64``.

    The left region is that of the triangle having the directed edge ``edges[e, 0] ->
    edges[e, 1]`` as a counter-clockwise side, the right one that of the triangle with the
    reverse side; ``-1`` where there is no triangle (outside the domain).
    """
    tri = _as_2d(mesh.triangles, 3)[:, :3]
    reg = np.asarray(mesh.regions, np.int64)
    edges = _as_2d(mesh.edges, 2)[:, :2]
    n = len(mesh.points)
    out = np.full((len(edges), 2), -1, np.int64)
    if not len(tri) or not len(edges):
        return out
    for side, (a, b) in enumerate(((edges[:, 0], edges[:, 1]), (edges[:, 1], edges[:, 0]))):
        t = triangles_on_sides(tri, n, a, b)
        hit = t >= 0
        out[hit, side] = reg[t[hit]]
    return out


def domain_left(mesh) -> np.ndarray:
    """Which edges the writers reverse, ``(E,) bool``, so that every line has its domain on the left.

    The rule every file follows: a boundary line (a triangle on one side only) runs with the
    domain on its left, so its outward normal is its right-hand side, ``(dy, -dx)``; an
    interface line (triangles on both sides) has the lower region id on its left. A line with
    the same region on both sides (a curve inside one region) or none keeps its direction.
    ``mesh.edges`` itself stays oriented along the curve parameters.
    """
    left, right = edge_sides(mesh).T
    return ((left < 0) & (right >= 0)) | ((left >= 0) & (right >= 0) & (right < left))


def oriented_edges(mesh):
    """``mesh.edges`` with the lines :func:`domain_left` names reversed (end nodes swapped; a
    midpoint node stays last), and that mask."""
    edges = _as_2d(mesh.edges, 2).copy()
    flip = domain_left(mesh)
    edges[flip, 0], edges[flip, 1] = edges[flip, 1], edges[flip, 0].copy()
    return edges, flip
