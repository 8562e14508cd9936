"""gmsh MSH files: a writer (4.1 and 2.2, ASCII and binary) and a reader for the files it writes.

The layout (entities and physical groups) is :func:`cad_cornerlop.io.groups.physical_groups`.
Quotations are from the gmsh reference manual, section "MSH file format". The spec:

    "The MSH file format version 4 (current revision: version 4.1) contains one mandatory section
    giving information about the file ($MeshFormat), followed by several optional sections
    defining the physical group names ($PhysicalName), the elementary model entities
    ($Entities), ..., nodes ($Nodes), elements ($Elements) ..."

    "Any section with an unrecognized header is simply ignored"

The last rule lets us add a ``$CornerlopMesh`` section (one line of JSON: curve ids, group
definitions, lopped vertices, ball radii, ...) that gmsh, meshio and scikit-fem skip, so that
:func:`read_msh` gives back the whole :class:`~cad_cornerlop.mesh.Mesh` (``prcc`` excepted).

Nodes are classified as gmsh itself does: on the lowest-dimensional entity that contains them
(0D point entities where CAD edges end, then 1D CAD-edge entities, then the region surfaces).
Node tags are ``index + 1``; line ``e`` has element tag ``e + 1`` and triangle ``t`` has tag
``E + t + 1``, so :func:`read_msh` restores the original order (meshio keeps file order).
Lines run with their domain on the left (interfaces: the lower region on the left), see
:func:`cad_cornerlop.io.groups.domain_left`; ``$CornerlopMesh`` lists the lines so reversed.
A second-order mesh is written as 6-node triangles (type 9) and 3-node lines (type 8).
"""

from __future__ import annotations

import json

import numpy as np

from ..errors import FormatError
from ..mesh import Mesh
from . import groups as _groups

#: gmsh element types: 2-node line, 3-node triangle, 3-node line, 6-node triangle, 1-node point
_NODES_PER_TYPE = {1: 2, 2: 3, 8: 3, 9: 6, 15: 1}
_LINE_OF_ORDER, _TRI_OF_ORDER = {1: 1, 2: 8}, {1: 2, 2: 9}


# ------------------------------------------------------------------------------------------
# the layout: entities, node classification, bounding boxes
# ------------------------------------------------------------------------------------------
def _layout(mesh):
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
        dk = t3[:, [1, 2, 0]].ravel() * n + t3[:, [2, 0, 1]].ravel()
        key, owner = np.sort(dk), np.argsort(dk) // 3
        for k, sign in ((edges[:, 0] * n + edges[:, 1], 1), (edges[:, 1] * n + edges[:, 0], -1)):
            i = np.minimum(np.searchsorted(key, k), len(key) - 1)
            for e in np.flatnonzero(key[i] == k):
                votes = surf_bound[int(reg[owner[i[e]]])]
                votes[int(src[e])] = votes.get(int(src[e]), 0) + sign
    return dict(pts=pts, tri=tri, reg=reg, edges=edges, flipped=flipped, src=src, n=n, nreg=nreg,
                order=order, groups=groups, phys=phys, sources=sources, node_dim=node_dim,
                node_ent=node_ent, corners=corners, curve_bound=curve_bound, surf_bound=surf_bound)


def _bbox(pts):
    if len(pts) == 0:
        return [0.0] * 6
    lo, hi = pts.min(0), pts.max(0)
    return [lo[0], lo[1], 0.0, hi[0], hi[1], 0.0]


class _Out:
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


_I, _S, _D = "<i4", "<u8", "<f8"  # int, size_t, double (data-size 8)


def _header(out, version, binary):
    # "$MeshFormat / version(ASCII double; currently 4.1) file-type(ASCII int; 0 for ASCII mode,
    #  1 for binary mode) data-size(ASCII int; sizeof(size_t)) / < int with value one; only in
    #  binary mode, to detect endianness > / $EndMeshFormat"
    out.text(f"$MeshFormat\n{version} {int(binary)} 8\n")
    if binary:
        out.parts.append(np.int32(1).tobytes())
        out.text("\n")
    out.text("$EndMeshFormat\n")


def _physical_names(out, groups):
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


def _metadata(out, mesh, flipped):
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
def _entities41(out, L):
    # "$Entities / numPoints(size_t) numCurves(size_t) numSurfaces(size_t) numVolumes(size_t)
    #  pointTag(int) X(double) Y(double) Z(double) numPhysicalTags(size_t) physicalTag(int) ...
    #  curveTag(int) minX minY minZ maxX maxY maxZ(double) numPhysicalTags(size_t)
    #    physicalTag(int) ... numBoundingPoints(size_t) pointTag(int; sign encodes orientation)
    #  surfaceTag(int) minX ... maxZ(double) numPhysicalTags(size_t) physicalTag(int) ...
    #    numBoundingCurves(size_t) curveTag(int; sign encodes orientation) ... / $EndEntities"
    pts, edges, src = L["pts"], L["edges"], L["src"]
    out.text("$Entities\n")
    out.record((_S, [len(L["corners"]), len(L["sources"]), L["nreg"], 0]))
    for i, v in enumerate(L["corners"]):
        out.record((_I, i + 1), (_D, [pts[v, 0], pts[v, 1], 0.0]), (_S, 0))
    for s in L["sources"]:
        ph, bd = L["phys"].get((1, s + 1), []), L["curve_bound"][int(s)]
        out.record((_I, s + 1), (_D, _bbox(pts[np.unique(edges[src == s])])), (_S, len(ph)),
                   (_I, ph), (_S, len(bd)), (_I, bd))
    for r in range(L["nreg"]):
        ph = L["phys"].get((2, r + 1), [])
        votes = L["surf_bound"][r]
        bd = [(s + 1) * (1 if votes[s] >= 0 else -1) for s in sorted(votes)]
        vs = np.unique(L["tri"][L["reg"] == r])
        out.record((_I, r + 1), (_D, _bbox(pts[vs])), (_S, len(ph)), (_I, ph), (_S, len(bd)), (_I, bd))
    out.end("Entities")


def _blocks(L):
    """Node blocks ``(dim, entity tag, node ids)`` in gmsh's order (by dimension, then tag)."""
    dim, ent = L["node_dim"], L["node_ent"]
    out = []
    for d in (0, 1, 2):
        ids = np.flatnonzero(dim == d)
        tags = ent[ids] + 1
        for t in np.unique(tags):
            out.append((d, int(t), ids[tags == t]))
    return out


def _nodes41(out, L):
    # "$Nodes / numEntityBlocks(size_t) numNodes(size_t) minNodeTag(size_t) maxNodeTag(size_t)
    #  entityDim(int) entityTag(int) parametric(int; 0 or 1) numNodesInBlock(size_t)
    #    nodeTag(size_t) ... x(double) y(double) z(double) ... / $EndNodes"
    blocks, n = _blocks(L), L["n"]
    out.text("$Nodes\n")
    out.record((_S, [len(blocks), n, min(n, 1), n]))
    xyz = np.zeros((n, 3))
    xyz[:, :2] = L["pts"]
    for d, t, ids in blocks:
        out.record((_I, [d, t, 0]), (_S, len(ids)))
        out.table((ids + 1)[:, None], _S)
        out.table(xyz[ids], _D)
    out.end("Nodes")


def _element_blocks(L):
    """Element blocks ``(dim, entity tag, type, element tags, node tags)``: lines, then triangles.

    "Line3: 0 1 2 (the midpoint last); Triangle6: 0 1 2 3 4 5, 3 on edge 0-1, 4 on 1-2, 5 on
    2-0" (the manual's node ordering), which is the order of ``Mesh.triangles`` at order 2.
    """
    edges, src, tri, reg = L["edges"], L["src"], L["tri"], L["reg"]
    line, trig = _LINE_OF_ORDER[L["order"]], _TRI_OF_ORDER[L["order"]]
    out = []
    for s in L["sources"]:
        ids = np.flatnonzero(src == s)
        out.append((1, int(s) + 1, line, ids + 1, edges[ids] + 1))
    for r in range(L["nreg"]):
        ids = np.flatnonzero(reg == r)
        if len(ids):
            out.append((2, r + 1, trig, len(edges) + ids + 1, tri[ids] + 1))
    return out


def _elements41(out, L):
    # "$Elements / numEntityBlocks(size_t) numElements(size_t) minElementTag(size_t)
    #  maxElementTag(size_t) / entityDim(int) entityTag(int) elementType(int; see below)
    #  numElementsInBlock(size_t) / elementTag(size_t) nodeTag(size_t) ... / $EndElements"
    blocks = _element_blocks(L)
    total = len(L["edges"]) + len(L["tri"])
    out.text("$Elements\n")
    out.record((_S, [len(blocks), total, min(total, 1), total]))
    for d, t, typ, tags, nodes in blocks:
        out.record((_I, [d, t, typ]), (_S, len(tags)))
        out.table(np.column_stack([tags, nodes]), _S)
    out.end("Elements")


# ------------------------------------------------------------------------------------------
# MSH 2.2
# ------------------------------------------------------------------------------------------
def _nodes22(out, L):
    # "$Nodes / number-of-nodes / node-number x-coord y-coord z-coord / ... / $EndNodes";
    # binary: "node-number (int) followed by the three coordinates (doubles)" per node.
    n = L["n"]
    out.text(f"$Nodes\n{n}\n")
    rec = np.zeros(n, [("tag", _I), ("xyz", _D, 3)])
    rec["tag"] = np.arange(1, n + 1)
    rec["xyz"][:, :2] = L["pts"]
    if out.binary:
        out.parts.append(rec.tobytes())
    else:
        out.table(np.column_stack([rec["tag"], rec["xyz"]]), _D, ["%d"] + ["%.17g"] * 3)
    out.end("Nodes")


def _elements22(out, L):
    # "$Elements / number-of-elements / elm-number elm-type number-of-tags < tag > ...
    #  node-number-list / $EndElements"; "the first tag is the number of the physical entity to
    #  which the element belongs; the second is the number of the elementary model entity".
    # Binary: "header: elm-type (int) num-elm-follow (int) num-tags (int)", then per element
    # "num-elm (int) tags (ints) nodes (ints)". One physical tag per element: write_msh refuses
    # meshes where an entity is in several groups (see groups.refuse_overlaps).
    blocks = _element_blocks(L)
    rows = []
    for d, t, typ, tags, nodes in blocks:
        for p in L["phys"].get((d, t), [0]):
            head = np.column_stack([tags, np.full(len(tags), p), np.full(len(tags), t)])
            rows.append((typ, np.column_stack([head, nodes])))
    out.text(f"$Elements\n{sum(len(r) for _, r in rows)}\n")
    for typ, r in rows:
        if out.binary:
            out.record((_I, [typ, len(r), 2]))
            out.table(r, _I)
        else:
            r = np.column_stack([r[:, :1], np.full((len(r), 1), typ), np.full((len(r), 1), 2), r[:, 1:]])
            out.table(r, _I)
    out.end("Elements")


def write_msh(mesh, path, *, version="4.1", binary=False, metadata=True):
    """Write ``mesh`` as a gmsh MSH file.

    Parameters
    ----------
    mesh : Mesh
    path : str or path-like
    version : {"4.1", "2.2"}
        MSH format version.
    binary : bool
        Binary instead of ASCII bodies (little-endian, 8-byte ``size_t``).
    metadata : bool
        Add the ``$CornerlopMesh`` section (ignored by other readers) so that
        :func:`read_msh` recovers curve ids, group definitions, lopped vertices and ball radii.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from cad_cornerlop.mesh import Mesh
    >>> m = Mesh(np.array([[0., 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]), np.array([0]))
    >>> path = os.path.join(tempfile.mkdtemp(), "t.msh")
    >>> write_msh(m, path, version="2.2")
    >>> read_msh(path).triangles.tolist()
    [[0, 1, 2]]
    """
    version = str(version)
    if version not in ("4.1", "2.2"):
        raise FormatError(f"MSH version {version!r} is not supported (use '4.1' or '2.2')")
    L = _layout(mesh)
    if version == "2.2":
        _groups.refuse_overlaps(L["groups"], version)
    out = _Out(bool(binary))
    _header(out, version, bool(binary))
    _physical_names(out, L["groups"])
    if version == "4.1":
        _entities41(out, L)
        _nodes41(out, L)
        _elements41(out, L)
    else:
        _nodes22(out, L)
        _elements22(out, L)
    if metadata:
        _metadata(out, mesh, L["flipped"])
    write_bytes(path, b"".join(out.parts))


def write_bytes(path, data):
    """Write ``data`` to ``path`` atomically: into a temporary file beside it, then renamed over
    it (``os.replace``), so a crash or Ctrl-C leaves the old file whole. An OS error becomes a
    :class:`FormatError` naming the path."""
    from .atomic import replacing

    with replacing(path) as tmp:
        try:
            with open(tmp, "wb") as f:
                f.write(data)
        except OSError as exc:
            raise FormatError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc


# ------------------------------------------------------------------------------------------
# reader (the files written above: 4.1 and 2.2, ASCII and binary)
# ------------------------------------------------------------------------------------------
class _Bin:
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


class _Tok:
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


def _read_entities41(s):
    cnt = s.take(_S, 4)
    phys, n2 = {}, 0
    for d in range(4):
        for _ in range(int(cnt[d])):
            (tag,) = s.take(_I, 1)
            s.take(_D, 3 if d == 0 else 6)  # position or bounding box
            ph = s.take(_I, s.take(_S, 1)[0])
            if d > 0:
                s.take(_I, s.take(_S, 1)[0])  # bounding entities
            phys[(d, int(tag))] = [int(p) for p in ph]
            n2 = max(n2, int(tag)) if d == 2 else n2
    return phys, n2


def _read_nodes41(s):
    nblocks = s.take(_S, 4)[0]
    tags, xyz = [], []
    for _ in range(int(nblocks)):
        _, _, parametric = s.take(_I, 3)
        k = s.take(_S, 1)[0]
        if parametric:
            raise FormatError(f"{s.where}: parametric nodes are not supported")
        tags.append(s.take(_S, k))
        xyz.append(s.take(_D, 3 * k).reshape(-1, 3))
    return tags, xyz


def _read_elements41(s):
    nblocks = s.take(_S, 4)[0]
    out = []
    for _ in range(int(nblocks)):
        _, ent, typ = s.take(_I, 3)
        k = s.take(_S, 1)[0]
        npe = _nodes_per(typ, s.where)
        rows = s.take(_S, k * (1 + npe)).reshape(-1, 1 + npe)
        out.append((int(typ), np.full(len(rows), ent), rows[:, 0], rows[:, 1:], None))
    return out


def _nodes_per(typ, where):
    if int(typ) not in _NODES_PER_TYPE:
        raise FormatError(
            f"{where}: element type {int(typ)} is not supported (only points, 2- and 3-node "
            "lines, 3- and 6-node triangles)"
        )
    return _NODES_PER_TYPE[int(typ)]


def _elements22_ascii(s):
    """The 2.2 ASCII elements, ``elm-number elm-type number-of-tags tags... nodes...`` per line,
    read in runs of consecutive elements of one type and tag count (a run is one reshape)."""
    (count,) = s.take(_I, 1)
    t, i, out, seen, chunk = s.t, s.i, [], 0, 64
    while seen < int(count):
        if i + 3 > len(t):
            raise FormatError(f"{s.where}: section ends early")
        typ, ntags = int(t[i + 1]), int(t[i + 2])
        width = 3 + ntags + _nodes_per(typ, s.where)
        k = min(int(count) - seen, chunk, (len(t) - i) // width)
        if k <= 0:
            raise FormatError(f"{s.where}: section ends early")
        rec = t[i : i + k * width].reshape(k, width)
        same = (rec[:, 1] == typ) & (rec[:, 2] == ntags)
        k = k if same.all() else int(np.argmin(same))  # the run ends at the first other kind
        chunk = chunk * 2 if k == len(rec) else 64
        rows = rec[:k].astype(np.int64)
        ph = rows[:, 3] if ntags else np.zeros(k, np.int64)
        ent = rows[:, 4] if ntags > 1 else ph
        out.append((typ, ent, rows[:, 0], rows[:, 3 + ntags :], ph))
        i, seen = i + k * width, seen + k
    s.i = i
    return out


def _elements22_binary(s, count):
    out, seen = [], 0
    while seen < count:
        typ, k, ntags = s.take(_I, 3)
        npe = _nodes_per(typ, s.where)
        rows = s.take(_I, k * (1 + ntags + npe)).reshape(-1, 1 + ntags + npe)
        ph = rows[:, 1] if ntags else np.zeros(len(rows), np.int64)
        ent = rows[:, 2] if ntags > 1 else ph
        out.append((int(typ), ent, rows[:, 0], rows[:, 1 + ntags :], ph))
        seen += k
    return out


def _physical_names_read(body):
    lines = body.decode(errors="replace").strip().splitlines()
    names = {}
    for line in lines[1:]:
        dim, tag, name = line.split(maxsplit=2)
        names[(int(dim), int(tag))] = name.strip().strip('"')
    return names


_READERS41 = {"Entities": _read_entities41, "Nodes": _read_nodes41, "Elements": _read_elements41}


def _parse(buf, where):
    """Split an MSH file into its parsed sections (a dict)."""
    out = {"binary": False, "version": None}
    pos = 0
    while True:
        while pos < len(buf) and buf[pos : pos + 1].isspace():
            pos += 1
        if pos >= len(buf):
            return out
        eol = buf.find(b"\n", pos)
        eol = len(buf) if eol < 0 else eol
        line = buf[pos:eol].strip()
        if not line.startswith(b"$"):
            raise FormatError(f"{where}: expected a $Section header, found {line[:40]!r}")
        name = line[1:].decode(errors="replace")
        pos, sec = eol + 1, f"{where}: ${name}"
        binary = out["binary"] and name in ("Entities", "Nodes", "Elements")
        if binary and out["version"] == "2.2":  # the count line is ASCII in 2.2
            eol = buf.find(b"\n", pos)
            count = int(buf[pos:eol])
            s = _Bin(buf, eol + 1, sec)
            if name == "Nodes":
                rec = np.frombuffer(buf, [("tag", _I), ("xyz", _D, 3)], count, s.pos)
                out["nodes"] = ([rec["tag"].astype(np.int64)], [rec["xyz"].astype(np.float64)])
                s.pos += rec.nbytes
            elif name == "Elements":
                out["elements"] = _elements22_binary(s, count)
            pos = s.pos
        elif binary:
            s = _Bin(buf, pos, sec)
            out[name.lower()] = _READERS41[name](s)
            pos = s.pos
        end = buf.find(b"$End" + name.encode(), pos)
        if end < 0:
            raise FormatError(f"{sec} is not closed by $End{name}")
        body = buf[pos:end]
        if binary and body.strip():
            raise FormatError(f"{sec}: unexpected data before $End{name}")
        pos = end + len(name) + 4
        if name == "MeshFormat":
            words = body.split(b"\n", 1)[0].split()
            if len(words) != 3 or words[0] not in (b"4.1", b"2.2") or words[2] != b"8":
                raise FormatError(
                    f"{sec}: only MSH 4.1 and 2.2 with data-size 8 are supported, not {body[:20]!r}"
                )
            out["version"], out["binary"] = words[0].decode(), words[1] == b"1"
            if out["binary"] and np.frombuffer(body, "<i4", 1, body.index(b"\n") + 1)[0] != 1:
                raise FormatError(f"{sec}: big-endian binary files are not supported")
        elif name == "PhysicalNames":
            out["names"] = _physical_names_read(body)
        elif name == "CornerlopMesh":
            out["meta"] = json.loads(body)
        elif binary or name not in ("Entities", "Nodes", "Elements"):
            continue  # parsed above, or a section gmsh says to ignore
        elif out["version"] is None:
            raise FormatError(f"{sec} before $MeshFormat")
        else:
            s = _Tok(body, sec)
            if out["version"] == "4.1":
                out[name.lower()] = _READERS41[name](s)
            elif name == "Nodes":
                (count,) = s.take(_I, 1)
                rows = s.take(_D, 4 * count).reshape(-1, 4)
                out["nodes"] = ([rows[:, 0].astype(np.int64)], [rows[:, 1:]])
            elif name == "Elements":
                out["elements"] = _elements22_ascii(s)


def _unique_first(ent, nodes):
    """Indices of the first occurrence of each (entity, node set): 2.2 repeats elements per group."""
    key = np.column_stack([ent, np.sort(nodes, axis=1)])
    _, first = np.unique(key, axis=0, return_index=True)
    return np.sort(first)


def read_msh(path) -> Mesh:
    """Read a gmsh MSH file written by :func:`write_msh` (4.1 or 2.2, ASCII or binary).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Mesh
        Points (z dropped), triangles (region = 2D entity tag - 1; 6-node ones give a
        second-order mesh), edges (CAD edge = 1D entity tag - 1) in the order they were
        written; oriented along their curves again with ``$CornerlopMesh``, else as in the
        file (domain on the left). With the ``$CornerlopMesh`` section the
        curve ids, groups, names, lopped vertices and ball radii are restored exactly; without
        it the groups are inverted from the physical groups (:func:`groups.names_from_groups`)
        and each CAD edge becomes one curve.

    Raises
    ------
    FormatError
        Unreadable file, unsupported version or element type, or inconsistent content.
    """
    try:
        with open(path, "rb") as f:
            buf = f.read()
    except OSError as exc:
        raise FormatError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from exc
    where = str(path)
    sec = _parse(buf, where)
    if sec["version"] is None or "nodes" not in sec or "elements" not in sec:
        raise FormatError(f"{where}: not an MSH file ($MeshFormat, $Nodes and $Elements are required)")
    tags = np.concatenate(sec["nodes"][0]) if sec["nodes"][0] else np.zeros(0, np.int64)
    xyz = np.concatenate(sec["nodes"][1]) if sec["nodes"][1] else np.zeros((0, 3))
    perm = np.argsort(tags, kind="stable")
    tags, points = tags[perm], np.ascontiguousarray(xyz[perm, :2])

    def vertex_ids(nodetags):
        i = np.minimum(np.searchsorted(tags, nodetags), max(len(tags) - 1, 0))
        if len(tags) == 0 or np.any(tags[i] != nodetags):
            raise FormatError(f"{where}: an element refers to an undefined node")
        return i

    types = {b[0] for b in sec["elements"]}
    order = 2 if types & {8, 9} else 1
    if order == 2 and types & {1, 2}:
        raise FormatError(f"{where}: first- and second-order elements mixed (types {sorted(types)})")
    cells = {}
    for dim, typ in ((1, _LINE_OF_ORDER[order]), (2, _TRI_OF_ORDER[order])):
        blocks = [b for b in sec["elements"] if b[0] == typ]
        if not blocks:
            cells[dim] = (np.zeros(0, np.int64), np.zeros((0, _NODES_PER_TYPE[typ]), np.int64))
            continue
        ent, etag, nodes = (np.concatenate([b[k] for b in blocks]) for k in (1, 2, 3))
        ph = None if blocks[0][4] is None else np.concatenate([b[4] for b in blocks])
        order_ = np.argsort(etag, kind="stable")
        keep = order_[_unique_first(ent[order_], nodes[order_])]
        cells[dim] = (ent[keep], vertex_ids(nodes[keep]))
        if ph is not None:  # 2.2: groups from the (physical, elementary) pairs of the elements
            for p, e in np.unique(np.column_stack([ph, ent]), axis=0):
                sec.setdefault("pairs", {}).setdefault((dim, int(p)), set()).add(int(e))
    (line_ent, edges), (tri_ent, triangles) = cells[1], cells[2]
    regions = tri_ent - 1

    names = sec.get("names", {})
    if sec["version"] == "4.1":
        phys, n2 = sec.get("entities", ({}, 0))
        members = {}
        for (d, e), ph in phys.items():
            for p in ph:
                members.setdefault((d, p), set()).add(e)
    else:
        members, n2 = sec.get("pairs", {}), 0
    keys = sorted(set(members) | set(names), key=lambda k: (-k[0], k[1]))
    groups = [
        (d, t, names.get((d, t), f"group_{d}_{t}"), sorted(members.get((d, t), ()))) for d, t in keys
    ]
    nreg = max(int(regions.max()) + 1 if len(regions) else 0, n2, 1)

    meta = sec.get("meta")
    if meta is not None and meta.get("format") == "cad_cornerlop":
        edge_curve = np.asarray(meta["edge_curve"], np.int64)
        if len(edge_curve) != len(edges):
            raise FormatError(
                f"{where}: $CornerlopMesh has {len(edge_curve)} edge curves for {len(edges)} edges"
            )
        flip = np.asarray(meta.get("flipped", []), np.int64)  # back along the curve parameters
        edges[flip, 0], edges[flip, 1] = edges[flip, 1], edges[flip, 0].copy()
        plane, param = meta["plane"], meta.get("edge_param")
        return Mesh(
            points=points, triangles=triangles, regions=regions, edges=edges, edge_curve=edge_curve,
            edge_param=None if param is None else np.asarray(param, np.float64).reshape(-1, 2),
            curve_source=np.asarray(meta["curve_source"], np.int64),
            region_names=list(meta["region_names"]),
            boundary_groups={k: np.asarray(v, np.int64) for k, v in meta["boundary_groups"].items()},
            region_groups={k: np.asarray(v, np.int64) for k, v in meta["region_groups"].items()},
            lopped=np.asarray(meta["lopped"], np.int64),
            ball_radius=np.asarray(meta["ball_radius"], np.float64),
            n_input=int(meta["n_input"]), min_angle=float(meta["min_angle"]),
            completed=bool(meta["completed"]),
            plane=None if plane is None else tuple(np.asarray(v, np.float64) for v in plane),
            stats=dict(meta.get("stats", {})),
        )
    curve_source, edge_curve = np.unique(line_ent - 1, return_inverse=True)
    region_names, region_groups, boundary_groups = _groups.names_from_groups(groups, nreg)
    return Mesh(
        points=points, triangles=triangles, regions=regions, edges=edges,
        edge_curve=edge_curve.astype(np.int64), curve_source=curve_source.astype(np.int64),
        region_names=region_names, boundary_groups=boundary_groups, region_groups=region_groups,
    )
