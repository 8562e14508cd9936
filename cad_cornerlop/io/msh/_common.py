"""What both MSH versions share: the layout of a mesh as a file (entities, node classification,
physical groups), the output buffer, the common sections, and the input streams."""

from __future__ import annotations

import json
from typing import NamedTuple

import numpy as np

from ...edgekeys import triangles_on_sides
from ...errors import FormatError
from .. import groups as _groups

#: gmsh element types: 2-node line, 3-node triangle, 3-node line, 6-node triangle, 1-node point
NODES_PER_TYPE = {1: 2, 2: 3, 8: 3, 9: 6, 15: 1}
LINE_OF_ORDER, TRI_OF_ORDER = {1: 1, 2: 8}, {1: 2, 2: 9}

I4, SIZE, F8 = "<i4", "<u8", "<f8"  # int, size_t, double (data-size 8)


class Layout(NamedTuple):
    """A mesh as both format versions write it, computed once (:func:`layout`)."""

    pts: np.ndarray  # (n, 2) node coordinates
    tri: np.ndarray  # (m, 3 order) triangles
    reg: np.ndarray  # (m,) region of each triangle
    edges: np.ndarray  # (E, order + 1) lines, domain on the left
    flipped: np.ndarray  # (E,) bool: lines written reversed
    src: np.ndarray  # (E,) CAD edge of each line
    n: int  # nodes
    nreg: int  # regions
    order: int  # 1 or 2
    groups: list  # physical groups, groups.physical_groups
    phys: dict  # (dim, entity tag) -> physical tags
    sources: np.ndarray  # the CAD edges present, sorted
    node_dim: np.ndarray  # (n,) dimension of each node's entity
    node_ent: np.ndarray  # (n,) entity index of each node (region, CAD edge, point ordinal)
    corners: np.ndarray  # nodes on 0D point entities
    curve_bound: dict  # CAD edge -> signed bounding point tags
    surf_bound: dict  # region -> {CAD edge: orientation votes}


# ------------------------------------------------------------------------------------------
# the layout: entities, node classification, bounding boxes
# ------------------------------------------------------------------------------------------
def layout(mesh) -> Layout:
    """Everything both format versions need, computed once from the mesh.

    The lines are written with their domain on the left (:func:`groups.oriented_edges`); a
    second-order mesh has ``(m, 6)`` triangles and ``(E, 3)`` lines, the midpoint nodes of the
    lines on the CAD edge's entity, the others on the region's surface.
    """
    order = _groups.check_mesh(mesh)
    pts = np.asarray(mesh.points, np.float64)
    tri = np.asarray(mesh.triangles, np.int64).reshape(-1, 3 * order)
    reg = np.asarray(mesh.regions, np.int64)
    edges, flipped = _groups.oriented_edges(mesh)
    edges = edges.reshape(-1, order + 1)
    src = _groups.edge_sources(mesh)
    n, nreg = len(pts), _groups.n_regions(mesh)
    groups = _groups.physical_groups(mesh)
    phys = _groups.entity_physicals(groups)
    sources = np.unique(src)

    # node classification: 2D first, then overwritten by 1D, then by 0D (lowest dim wins)
    node_dim = np.full(n, 2, np.int64)
    node_ent = np.zeros(n, np.int64)  # entity index (region, source, or 0D ordinal)
    if len(tri):
        big = np.full(n, nreg, np.int64)
        np.minimum.at(big, tri.ravel(), np.repeat(reg, tri.shape[1]))
        node_ent = np.where(big == nreg, 0, big)
    corner = np.zeros(n, bool)
    if len(edges):
        node_dim[edges.ravel()] = 1
        node_ent[edges.ravel()] = np.repeat(src, edges.shape[1])
        vs = np.concatenate([edges[:, 0], edges[:, 1]])
        ss = np.concatenate([src, src])
        pair = np.unique(np.stack([vs, ss], 1), axis=0)
        n_src = np.bincount(pair[:, 0], minlength=n)
        degree = np.bincount(vs, minlength=n)  # degree counted over all sources
        node_ent[pair[:, 0]] = pair[:, 1]
        corner = (n_src > 1) | ((n_src == 1) & (degree != 2))
        # a closed CAD edge (a loop touching nothing) gets its first line's start as its point
        # entity, as gmsh gives a circle its start point: without one, gmsh's createGeometry()
        # fails ("Could not create geometry of discrete curve") and optimize() does nothing
        for s in sources:
            first = np.flatnonzero(src == s)[0]
            if not corner[edges[src == s, :2]].any():
                corner[edges[first, 0]] = True
    node_dim[corner] = 0
    corners = np.flatnonzero(node_dim == 0)
    ptag = np.zeros(n, np.int64)
    ptag[corners] = np.arange(1, len(corners) + 1)
    node_ent[corners] = np.arange(len(corners))

    # bounding entities with gmsh's sign convention (negative: the entity's end, or reversed);
    # a closed curve is bounded by its point twice, "2 p -p", as gmsh writes a circle
    curve_bound = {}
    for s in sources:
        es = edges[src == s, :2]
        starts, ends = set(es[:, 0].tolist()), set(es[:, 1].tolist())
        ends_of = [int(v) for v in np.unique(es) if node_dim[v] == 0]
        if len(ends_of) == 1 and ends_of[0] in starts and ends_of[0] in ends:  # a loop
            curve_bound[int(s)] = [int(ptag[ends_of[0]]), -int(ptag[ends_of[0]])]
            continue
        curve_bound[int(s)] = [int(ptag[v]) if v in starts else -int(ptag[v])
                               for v in ends_of if (v in starts) != (v in ends)]
    # surface boundary: the CAD edges along each region, signed by majority orientation
    # (positive when the region lies to the left of the edge, i.e. the edge runs CCW around it)
    surf_bound = {r: {} for r in range(nreg)}
    if len(tri) and len(edges):
        t3 = tri[:, :3]
        for (a, b), sign in (((edges[:, 0], edges[:, 1]), 1), ((edges[:, 1], edges[:, 0]), -1)):
            t = triangles_on_sides(t3, n, a, b)
            for e in np.flatnonzero(t >= 0):
                votes = surf_bound[int(reg[t[e]])]
                votes[int(src[e])] = votes.get(int(src[e]), 0) + sign
    return Layout(pts=pts, tri=tri, reg=reg, edges=edges, flipped=flipped, src=src, n=n, nreg=nreg,
                  order=order, groups=groups, phys=phys, sources=sources, node_dim=node_dim,
                  node_ent=node_ent, corners=corners, curve_bound=curve_bound, surf_bound=surf_bound)


def bbox(pts):
    if len(pts) == 0:
        return [0.0] * 6
    lo, hi = pts.min(0), pts.max(0)
    return [lo[0], lo[1], 0.0, hi[0], hi[1], 0.0]


class Out:
    """Accumulates a file: text lines, or records of C types when ``binary`` (little-endian)."""

    def __init__(self, binary):
        self.binary, self.parts = binary, []

    def text(self, s):
        self.parts.append(s.encode())

    def record(self, *fields):
        """One record of ``(dtype, values)`` fields: a line in ASCII, packed bytes in binary."""
        if self.binary:
            self.parts.extend(np.asarray(v, dt).tobytes() for dt, v in fields)
        else:
            words = [_fmt(dt, x) for dt, v in fields for x in np.atleast_1d(v)]
            self.text(" ".join(words) + "\n")

    def table(self, arr, dt, fmt=None):
        """Rows of a 2D array; ``dt`` is the C type of every entry (``fmt``: ASCII override)."""
        arr = np.asarray(arr)
        if self.binary:
            self.parts.append(np.ascontiguousarray(arr, dt).tobytes())
        elif arr.size:  # one %-format of the whole table: what np.savetxt does row by row
            arr = arr.reshape(len(arr), -1)
            fmt = fmt or ["%.17g" if np.dtype(dt).kind == "f" else "%d"] * arr.shape[1]
            row = " ".join(fmt) + "\n"
            self.text((row * len(arr)) % tuple(arr.ravel().tolist()))

    def end(self, name):
        self.text(("\n" if self.binary else "") + f"$End{name}\n")


def _fmt(dt, x):
    return repr(float(x)) if np.dtype(dt).kind == "f" else str(int(x))


def header(out, version, binary):
    # "$MeshFormat / version(ASCII double; currently 4.1) file-type(ASCII int; 0 for ASCII mode,
    #  1 for binary mode) data-size(ASCII int; sizeof(size_t)) / < int with value one; only in
    #  binary mode, to detect endianness > / $EndMeshFormat"
    out.text(f"$MeshFormat\n{version} {int(binary)} 8\n")
    if binary:
        out.parts.append(np.int32(1).tobytes())
        out.text("\n")
    out.text("$EndMeshFormat\n")


def physical_names(out, groups):
    # "$PhysicalNames / numPhysicalNames(ASCII int) / dimension(ASCII int) physicalTag(ASCII int)
    #  "name"(127 characters max) / ..." -- always ASCII, also in binary files.
    out.text(f"$PhysicalNames\n{len(groups)}\n")
    for dim, tag, name, _ in groups:
        name = name.replace('"', "'").replace("\n", " ")[:127]  # the name is one quoted line
        out.text(f'{dim} {tag} "{name}"\n')
    out.text("$EndPhysicalNames\n")


def _jsonable(v):
    """A stats value as JSON: numpy scalars and arrays become Python numbers and lists."""
    return np.asarray(v).tolist() if isinstance(v, (np.ndarray, np.generic)) else v


def _id_lists(groups):
    return {str(k): np.atleast_1d(np.asarray(v, np.int64)).tolist() for k, v in groups.items()}


def metadata(out, mesh, flipped):
    param = getattr(mesh, "edge_param", None)
    meta = {
        "format": "cad_cornerlop", "version": 1,
        "flipped": np.flatnonzero(flipped).tolist(),  # lines written reversed (domain left)
        "edge_curve": np.asarray(mesh.edge_curve, np.int64).tolist(),
        "curve_source": np.asarray(mesh.curve_source, np.int64).tolist(),
        "region_names": [str(x) for x in mesh.region_names],
        "boundary_groups": _id_lists(mesh.boundary_groups),
        "region_groups": _id_lists(mesh.region_groups),
        "lopped": np.asarray(mesh.lopped, np.int64).tolist(),
        "ball_radius": np.asarray(mesh.ball_radius, np.float64).tolist(),
        "n_input": int(mesh.n_input), "min_angle": float(mesh.min_angle),
        "completed": bool(mesh.completed),
        "plane": None if mesh.plane is None else [np.asarray(v, float).tolist() for v in mesh.plane],
        "edge_param": None if param is None else np.asarray(param, np.float64).tolist(),
        "stats": {str(k): _jsonable(v) for k, v in (getattr(mesh, "stats", None) or {}).items()},
    }
    out.text("$CornerlopMesh\n" + json.dumps(meta) + "\n$EndCornerlopMesh\n")


# ------------------------------------------------------------------------------------------
# MSH 4.1
# ------------------------------------------------------------------------------------------
def element_blocks(L):
    """Element blocks ``(dim, entity tag, type, element tags, node tags)``: lines, then triangles.

    "Line3: 0 1 2 (the midpoint last); Triangle6: 0 1 2 3 4 5, 3 on edge 0-1, 4 on 1-2, 5 on
    2-0" (the manual's node ordering), which is the order of ``Mesh.triangles`` at order 2.
    """
    edges, src, tri, reg = L.edges, L.src, L.tri, L.reg
    line, trig = LINE_OF_ORDER[L.order], TRI_OF_ORDER[L.order]
    out = []
    for s in L.sources:
        ids = np.flatnonzero(src == s)
        out.append((1, int(s) + 1, line, ids + 1, edges[ids] + 1))
    for r in range(L.nreg):
        ids = np.flatnonzero(reg == r)
        if len(ids):
            out.append((2, r + 1, trig, len(edges) + ids + 1, tri[ids] + 1))
    return out


def write_bytes(path, data):
    """Write ``data`` to ``path`` atomically: into a temporary file beside it, then renamed over
    it (``os.replace``), so a crash or Ctrl-C leaves the old file whole. An OS error becomes a
    :class:`FormatError` naming the path."""
    from ..atomic import replacing

    with replacing(path) as tmp:
        try:
            with open(tmp, "wb") as f:
                f.write(data)
        except OSError as exc:
            raise FormatError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc


# ------------------------------------------------------------------------------------------
# reader (the files written above: 4.1 and 2.2, ASCII and binary)
# ------------------------------------------------------------------------------------------
# ------------------------------------------------------------------------------------------
# input streams
# ------------------------------------------------------------------------------------------
class Bin:
    """Little-endian records from ``buf`` starting at ``pos``."""

    def __init__(self, buf, pos, where):
        self.buf, self.pos, self.where = buf, pos, where

    def take(self, dt, k):
        dt = np.dtype(dt)
        k = int(k)
        if k < 0 or self.pos + dt.itemsize * k > len(self.buf):
            raise FormatError(f"{self.where}: truncated binary data")
        a = np.frombuffer(self.buf, dt, k, self.pos)
        self.pos += dt.itemsize * k
        return a.astype(np.float64 if dt.kind == "f" else np.int64)


class Tok:
    """Whitespace-separated numbers of an ASCII section body."""

    def __init__(self, body, where):
        try:
            self.t = np.array(body.split(), dtype=np.float64)
        except ValueError as exc:
            raise FormatError(f"{where}: non-numeric data ({exc})") from None
        self.i, self.where = 0, where

    def take(self, dt, k):
        k = int(k)
        if k < 0 or self.i + k > len(self.t):
            raise FormatError(f"{self.where}: section ends early")
        a = self.t[self.i : self.i + k]
        self.i += k
        return a if np.dtype(dt).kind == "f" else a.astype(np.int64)


def nodes_per(typ, where):
    if int(typ) not in NODES_PER_TYPE:
        raise FormatError(
            f"{where}: element type {int(typ)} is not supported (only points, 2- and 3-node "
            "lines, 3- and 6-node triangles)"
        )
    return NODES_PER_TYPE[int(typ)]


