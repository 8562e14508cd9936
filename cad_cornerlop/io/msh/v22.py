"""MSH 2.2: the ``$Nodes`` and ``$Elements`` sections, written and read. In a binary 2.2 file a
section's count line is ASCII and the records follow it; one physical tag per element, so an
element in two groups is written twice (``write_msh`` refuses meshes where that would happen)."""

from __future__ import annotations

import numpy as np

from ._common import F8, I4, Bin, element_blocks, nodes_per


# ------------------------------------------------------------------------------------------
# writing
# ------------------------------------------------------------------------------------------
def write_nodes(out, L):
    # "$Nodes / number-of-nodes / node-number x-coord y-coord z-coord / ... / $EndNodes";
    # binary: "node-number (int) followed by the three coordinates (doubles)" per node.
    n = L.n
    out.text(f"$Nodes\n{n}\n")
    rec = np.zeros(n, [("tag", I4), ("xyz", F8, 3)])
    rec["tag"] = np.arange(1, n + 1)
    rec["xyz"][:, :2] = L.pts
    if out.binary:
        out.parts.append(rec.tobytes())
    else:
        out.table(np.column_stack([rec["tag"], rec["xyz"]]), F8, ["%d"] + ["%.17g"] * 3)
    out.end("Nodes")


def write_elements(out, L):
    # "$Elements / number-of-elements / elm-number elm-type number-of-tags < tag > ...
    #  node-number-list / $EndElements"; "the first tag is the number of the physical entity to
    #  which the element belongs; the second is the number of the elementary model entity".
    # Binary: "header: elm-type (int) num-elm-follow (int) num-tags (int)", then per element
    # "num-elm (int) tags (ints) nodes (ints)". One physical tag per element: write_msh refuses
    # meshes where an entity is in several groups (see groups.refuse_overlaps).
    blocks = element_blocks(L)
    rows = []
    for d, t, typ, tags, nodes in blocks:
        for p in L.phys.get((d, t), [0]):
            head = np.column_stack([tags, np.full(len(tags), p), np.full(len(tags), t)])
            rows.append((typ, np.column_stack([head, nodes])))
    out.text(f"$Elements\n{sum(len(r) for _, r in rows)}\n")
    for typ, r in rows:
        if out.binary:
            out.record((I4, [typ, len(r), 2]))
            out.table(r, I4)
        else:
            r = np.column_stack([r[:, :1], np.full((len(r), 1), typ), np.full((len(r), 1), 2), r[:, 1:]])
            out.table(r, I4)
    out.end("Elements")


def write_body(out, L):
    write_nodes(out, L)
    write_elements(out, L)


# ------------------------------------------------------------------------------------------
# reading
# ------------------------------------------------------------------------------------------
def read_nodes(s, count=None):
    """``([tags], [xyz])`` of a ``Tok`` body (``count`` None: the count is its first number)
    or of a ``Bin`` stream after the ASCII count line (``count`` given)."""
    if isinstance(s, Bin):
        rec = np.frombuffer(s.buf, [("tag", I4), ("xyz", F8, 3)], count, s.pos)
        s.pos += rec.nbytes
        return [rec["tag"].astype(np.int64)], [rec["xyz"].astype(np.float64)]
    (count,) = s.take(I4, 1)
    rows = s.take(F8, 4 * count).reshape(-1, 4)
    return [rows[:, 0].astype(np.int64)], [rows[:, 1:]]


def read_elements(s, count=None):
    """Element runs ``(type, entity, tags, nodes, physical)`` of a ``Tok`` body or a ``Bin``
    stream (as :func:`read_nodes`)."""
    return _elements_binary(s, count) if isinstance(s, Bin) else _elements_ascii(s)


def _elements_ascii(s):
    """The 2.2 ASCII elements, ``elm-number elm-type number-of-tags tags... nodes...`` per line,
    read in runs of consecutive elements of one type and tag count (a run is one reshape)."""
    (count,) = s.take(I4, 1)
    t, i, out, seen, chunk = s.t, s.i, [], 0, 64
    while seen < int(count):
        if i + 3 > len(t):
            raise FormatError(f"{s.where}: section ends early")
        typ, ntags = int(t[i + 1]), int(t[i + 2])
        width = 3 + ntags + nodes_per(typ, s.where)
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


def _elements_binary(s, count):
    out, seen = [], 0
    while seen < count:
        typ, k, ntags = s.take(I4, 3)
        npe = nodes_per(typ, s.where)
        rows = s.take(I4, k * (1 + ntags + npe)).reshape(-1, 1 + ntags + npe)
        ph = rows[:, 1] if ntags else np.zeros(len(rows), np.int64)
        ent = rows[:, 2] if ntags > 1 else ph
        out.append((int(typ), ent, rows[:, 0], rows[:, 1 + ntags :], ph))
        seen += k
    return out


#: section name -> reader (``reader(stream, count)``)
READERS = {"Nodes": read_nodes, "Elements": read_elements}
