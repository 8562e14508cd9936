"""gmsh MSH files: a writer (4.1 and 2.2, ASCII and binary) and a reader for the files it writes.

The package: ``_common.py`` (the layout of a mesh as a file, the output buffer, the sections
both versions share, the input streams), ``v41.py`` and ``v22.py`` (each version's sections,
written and read), and here :func:`write_msh`, :func:`read_msh` and the section table.

The layout (entities and physical groups) is :func:`cad_cornerlop.io.groups.physical_groups`.
Quotations are from the gmsh reference manual, section "MSH file format". The spec:

    "The MSH file format version 4 (current revision: version 4.1) contains one mandatory section
    giving information about the file ($MeshFormat), followed by several optional sections
    defining the physical group names ($PhysicalName), the elementary model entities
    ($Entities), ..., nodes ($Nodes), elements ($Elements) ..."

    "Any section with an unrecognized header is simply ignored"

The last rule lets us add a ``$CornerlopMesh`` section (one line of JSON: curve ids, group
definitions, lopped vertices, ball radii, ...) that gmsh, meshio and scikit-fem skip, so that
:func:`read_msh` gives back the whole :class:`~cad_cornerlop.result.Mesh` (``prcc`` excepted).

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

from ...errors import FormatError
from ...result import Mesh
from .. import groups as _groups
from . import v22, v41
from ._common import (LINE_OF_ORDER, NODES_PER_TYPE, TRI_OF_ORDER, Bin, Out, Tok, header, layout,
                      physical_names, write_bytes)
from ._common import metadata as _metadata

__all__ = ["read_msh", "write_msh", "write_bytes"]

#: format version -> its module: ``write_body(out, layout)`` and ``READERS`` (section -> reader)
VERSIONS = {"4.1": v41, "2.2": v22}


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
    >>> from cad_cornerlop.result import Mesh
    >>> m = Mesh(np.array([[0., 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]), np.array([0]))
    >>> path = os.path.join(tempfile.mkdtemp(), "t.msh")
    >>> write_msh(m, path, version="2.2")
    >>> read_msh(path).triangles.tolist()
    [[0, 1, 2]]
    """
    version = str(version)
    if version not in ("4.1", "2.2"):
        raise FormatError(f"MSH version {version!r} is not supported (use '4.1' or '2.2')")
    L = layout(mesh)
    if version == "2.2":
        _groups.refuse_overlaps(L.groups, version)
    out = Out(bool(binary))
    header(out, version, bool(binary))
    physical_names(out, L.groups)
    VERSIONS[version].write_body(out, L)
    if metadata:
        _metadata(out, mesh, L.flipped)
    write_bytes(path, b"".join(out.parts))


def _physical_names_read(body):
    lines = body.decode(errors="replace").strip().splitlines()
    names = {}
    for line in lines[1:]:
        dim, tag, name = line.split(maxsplit=2)
        names[(int(dim), int(tag))] = name.strip().strip('"')
    return names


def _parse(buf, where):
    """Split an MSH file into its parsed sections (a dict), each version's sections read by the
    reader :data:`VERSIONS` gives (unknown sections are skipped, as gmsh says)."""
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
        version = out["version"]
        reader = VERSIONS[version].READERS.get(name) if version else None
        binary = out["binary"] and reader is not None
        if binary:
            if version == "2.2":  # the count line is ASCII in 2.2
                eol = buf.find(b"\n", pos)
                s = Bin(buf, eol + 1, sec)
                out[name.lower()] = reader(s, int(buf[pos:eol]))
            else:
                s = Bin(buf, pos, sec)
                out[name.lower()] = reader(s)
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
        elif version is None:
            raise FormatError(f"{sec} before $MeshFormat")
        elif reader is not None:
            out[name.lower()] = reader(Tok(body, sec))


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
    for dim, typ in ((1, LINE_OF_ORDER[order]), (2, TRI_OF_ORDER[order])):
        blocks = [b for b in sec["elements"] if b[0] == typ]
        if not blocks:
            cells[dim] = (np.zeros(0, np.int64), np.zeros((0, NODES_PER_TYPE[typ]), np.int64))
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
