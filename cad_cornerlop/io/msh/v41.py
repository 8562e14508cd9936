"""MSH 4.1: the ``$Entities``, ``$Nodes`` and ``$Elements`` sections, written and read (ASCII
and binary alike: ``Out`` and the streams ``Bin`` / ``Tok`` hide the difference)."""

from __future__ import annotations

import numpy as np

from ._common import F8, I4, SIZE, bbox, element_blocks, nodes_per


# ------------------------------------------------------------------------------------------
# writing
# ------------------------------------------------------------------------------------------
def write_entities(out, L):
    # "$Entities / numPoints(size_t) numCurves(size_t) numSurfaces(size_t) numVolumes(size_t)
    #  pointTag(int) X(double) Y(double) Z(double) numPhysicalTags(size_t) physicalTag(int) ...
    #  curveTag(int) minX minY minZ maxX maxY maxZ(double) numPhysicalTags(size_t)
    #    physicalTag(int) ... numBoundingPoints(size_t) pointTag(int; sign encodes orientation)
    #  surfaceTag(int) minX ... maxZ(double) numPhysicalTags(size_t) physicalTag(int) ...
    #    numBoundingCurves(size_t) curveTag(int; sign encodes orientation) ... / $EndEntities"
    pts, edges, src = L.pts, L.edges, L.src
    out.text("$Entities\n")
    out.record((SIZE, [len(L.corners), len(L.sources), L.nreg, 0]))
    for i, v in enumerate(L.corners):
        out.record((I4, i + 1), (F8, [pts[v, 0], pts[v, 1], 0.0]), (SIZE, 0))
    for s in L.sources:
        ph, bd = L.phys.get((1, s + 1), []), L.curve_bound[int(s)]
        out.record((I4, s + 1), (F8, bbox(pts[np.unique(edges[src == s])])), (SIZE, len(ph)),
                   (I4, ph), (SIZE, len(bd)), (I4, bd))
    for r in range(L.nreg):
        ph = L.phys.get((2, r + 1), [])
        votes = L.surf_bound[r]
        bd = [(s + 1) * (1 if votes[s] >= 0 else -1) for s in sorted(votes)]
        vs = np.unique(L.tri[L.reg == r])
        out.record((I4, r + 1), (F8, bbox(pts[vs])), (SIZE, len(ph)), (I4, ph), (SIZE, len(bd)), (I4, bd))
    out.end("Entities")


def node_blocks(L):
    """Node blocks ``(dim, entity tag, node ids)`` in gmsh's order (by dimension, then tag)."""
    dim, ent = L.node_dim, L.node_ent
    out = []
    for d in (0, 1, 2):
        ids = np.flatnonzero(dim == d)
        tags = ent[ids] + 1
        for t in np.unique(tags):
            out.append((d, int(t), ids[tags == t]))
    return out


def write_nodes(out, L):
    # "$Nodes / numEntityBlocks(size_t) numNodes(size_t) minNodeTag(size_t) maxNodeTag(size_t)
    #  entityDim(int) entityTag(int) parametric(int; 0 or 1) numNodesInBlock(size_t)
    #    nodeTag(size_t) ... x(double) y(double) z(double) ... / $EndNodes"
    blocks, n = node_blocks(L), L.n
    out.text("$Nodes\n")
    out.record((SIZE, [len(blocks), n, min(n, 1), n]))
    xyz = np.zeros((n, 3))
    xyz[:, :2] = L.pts
    for d, t, ids in blocks:
        out.record((I4, [d, t, 0]), (SIZE, len(ids)))
        out.table((ids + 1)[:, None], SIZE)
        out.table(xyz[ids], F8)
    out.end("Nodes")


def write_elements(out, L):
    # "$Elements / numEntityBlocks(size_t) numElements(size_t) minElementTag(size_t)
    #  maxElementTag(size_t) / entityDim(int) entityTag(int) elementType(int; see below)
    #  numElementsInBlock(size_t) / elementTag(size_t) nodeTag(size_t) ... / $EndElements"
    blocks = element_blocks(L)
    total = len(L.edges) + len(L.tri)
    out.text("$Elements\n")
    out.record((SIZE, [len(blocks), total, min(total, 1), total]))
    for d, t, typ, tags, nodes in blocks:
        out.record((I4, [d, t, typ]), (SIZE, len(tags)))
        out.table(np.column_stack([tags, nodes]), SIZE)
    out.end("Elements")


# ------------------------------------------------------------------------------------------
# MSH 2.2
# ------------------------------------------------------------------------------------------
def write_body(out, L):
    write_entities(out, L)
    write_nodes(out, L)
    write_elements(out, L)


# ------------------------------------------------------------------------------------------
# reading
# ------------------------------------------------------------------------------------------
def read_entities(s):
    cnt = s.take(SIZE, 4)
    phys, n2 = {}, 0
    for d in range(4):
        for _ in range(int(cnt[d])):
            (tag,) = s.take(I4, 1)
            s.take(F8, 3 if d == 0 else 6)  # position or bounding box
            ph = s.take(I4, s.take(SIZE, 1)[0])
            if d > 0:
                s.take(I4, s.take(SIZE, 1)[0])  # bounding entities
            phys[(d, int(tag))] = [int(p) for p in ph]
            n2 = max(n2, int(tag)) if d == 2 else n2
    return phys, n2


def read_nodes(s):
    nblocks = s.take(SIZE, 4)[0]
    tags, xyz = [], []
    for _ in range(int(nblocks)):
        _, _, parametric = s.take(I4, 3)
        k = s.take(SIZE, 1)[0]
        if parametric:
            raise FormatError(f"{s.where}: parametric nodes are not supported")
        tags.append(s.take(SIZE, k))
        xyz.append(s.take(F8, 3 * k).reshape(-1, 3))
    return tags, xyz


def read_elements(s):
    nblocks = s.take(SIZE, 4)[0]
    out = []
    for _ in range(int(nblocks)):
        _, ent, typ = s.take(I4, 3)
        k = s.take(SIZE, 1)[0]
        npe = nodes_per(typ, s.where)
        rows = s.take(SIZE, k * (1 + npe)).reshape(-1, 1 + npe)
        out.append((int(typ), np.full(len(rows), ent), rows[:, 0], rows[:, 1:], None))
    return out


#: section name -> reader of its body (a ``Bin`` or ``Tok`` stream)
READERS = {"Entities": read_entities, "Nodes": read_nodes, "Elements": read_elements}
