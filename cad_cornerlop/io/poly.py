"""Triangle's ``.poly`` files (planar straight line graphs), read and written.

The format (Shewchuk, Triangle's documentation of .poly files)::

    First line: <# of vertices> <dimension (must be 2)> <# of attributes> <# of boundary markers (0 or 1)>
    Following lines: <vertex #> <x> <y> [attributes] [boundary marker]
    One line: <# of segments> <# of boundary markers (0 or 1)>
    Following lines: <segment #> <endpoint> <endpoint> [boundary marker]
    One line: <# of holes>
    Following lines: <hole #> <x> <y>
    Optional line: <# of regional attributes and/or area constraints>
    Optional following lines: <region #> <x> <y> <attribute> <maximum area>

``#`` starts a comment that runs to the end of the line; blank lines are ignored.  Vertices
are numbered from 0 or 1 (whichever the first vertex uses) and segments refer to those
numbers.  A vertex count of 0 means the vertices are in the ``.node`` file of the same name.
A negative maximum area means no area constraint; a region line without one repeats its
attribute as the area (as Triangle's own reader does: one number serves ``-A`` or ``-a``).
"""

from pathlib import Path

import numpy as np

from ..errors import FormatError, GeometryError, fmt_point


def _lines(path):
    """Tokens of each non-blank line of ``path`` after removing comments: [(line no, [tok])]."""
    try:
        data = Path(path).read_bytes()
    except IsADirectoryError:
        raise FormatError(f"cannot read {path}: it is a directory, not a file") from None
    except OSError as e:
        raise FormatError(f"cannot read {path}: {e.strerror}") from None
    try:
        text = data.decode("ascii")  # the format is numbers, '#' comments and blanks
    except UnicodeDecodeError as e:
        try:  # UTF-8 comments are fine; the numbers are checked token by token below
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            no = data.count(b"\n", 0, e.start) + 1
            raise FormatError(f"{path}, line {no}: byte 0x{data[e.start]:02x} at offset {e.start} is "
                              "not text (a .poly file holds numbers and # comments)") from None
    out = []
    for no, line in enumerate(text.splitlines(), 1):
        tok = line.split("#", 1)[0].split()
        if tok:
            out.append((no, tok))
    return out


class _Reader:
    def __init__(self, path):
        self.path = path
        self.lines = _lines(path)
        self.i = 0

    def row(self, what, need, optional=False):
        if self.i >= len(self.lines):
            if optional:
                return None, None
            raise FormatError(f"{self.path}: file ends before the {what}")
        no, tok = self.lines[self.i]
        self.i += 1
        if len(tok) < need:
            raise FormatError(f"{self.path}, line {no}: the {what} needs {need} numbers, got {len(tok)}")
        return no, tok

    def num(self, tok, k, no, what, kind=float):
        try:
            v = float(tok[k])
            if not np.isfinite(v):  # 'nan', 'inf' parse as floats
                raise ValueError
            if kind is int:
                if not v.is_integer():
                    raise ValueError
                return int(v)
            return v
        except (ValueError, IndexError):
            got = tok[k] if k < len(tok) else "nothing"
            raise FormatError(f"{self.path}, line {no}: bad {what} {got!r}") from None


def _read_nodes(rd):
    no, tok = rd.row("vertex header", 1)
    n = rd.num(tok, 0, no, "vertex count", int)
    nattr = rd.num(tok, 2, no, "attribute count", int) if len(tok) > 2 else 0
    nmark = rd.num(tok, 3, no, "marker count", int) if len(tok) > 3 else 0
    if len(tok) > 1 and rd.num(tok, 1, no, "dimension", int) != 2:
        raise FormatError(f"{rd.path}, line {no}: dimension must be 2, got {tok[1]}")
    xy = np.empty((n, 2))
    attr = np.empty((n, nattr))
    mark = np.zeros(n, dtype=np.int64) if nmark else None
    ids = np.empty(n, dtype=np.int64)
    for k in range(n):
        no, tok = rd.row(f"vertex {k}", 3 + nattr + (1 if nmark else 0))
        ids[k] = rd.num(tok, 0, no, "vertex number", int)
        xy[k] = rd.num(tok, 1, no, "x"), rd.num(tok, 2, no, "y")
        attr[k] = [rd.num(tok, 3 + a, no, "attribute") for a in range(nattr)]
        if nmark:
            mark[k] = rd.num(tok, 3 + nattr, no, "vertex marker", int)
    base = int(ids[0]) if n else 0
    if n and (base not in (0, 1) or not np.array_equal(ids, base + np.arange(n))):
        raise FormatError(f"{rd.path}: vertices must be numbered consecutively from 0 or 1")
    return xy, attr, mark, base, n


def read_poly(path):
    """Read a Triangle ``.poly`` file.

    Returns
    -------
    dict with
        ``vertices`` (n, 2) float64; ``vertex_attributes`` (n, a) float64;
        ``vertex_markers`` (n,) int64 or None; ``segments`` (m, 2) int64, zero-based;
        ``segment_markers`` (m,) int64 or None; ``holes`` (h, 2) float64;
        ``regions`` (r, 4) float64 rows ``x, y, attribute, max_area`` (max_area < 0: none);
        ``first_index`` 0 or 1, the numbering the file used.

    Raises
    ------
    FormatError
        Unreadable or malformed file (the message names the line).

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "tri.poly")
    >>> _ = open(p, "w").write("3 2 0 0\\n1 0 0\\n2 1 0\\n3 0 1\\n3 0\\n1 1 2\\n2 2 3\\n3 3 1\\n0\\n")
    >>> read_poly(p)["segments"].tolist()
    [[0, 1], [1, 2], [2, 0]]
    """
    rd = _Reader(path)
    xy, attr, vmark, base, n = _read_nodes(rd)
    if n == 0:  # the vertices live in the .node file
        node = Path(path).with_suffix(".node")
        nd = _Reader(node)
        xy, attr, vmark, base, n = _read_nodes(nd)
    no, tok = rd.row("segment header", 1)
    m = rd.num(tok, 0, no, "segment count", int)
    smark_on = len(tok) > 1 and rd.num(tok, 1, no, "segment marker count", int) > 0
    seg = np.empty((m, 2), dtype=np.int64)
    smark = np.zeros(m, dtype=np.int64) if smark_on else None
    for k in range(m):
        no, tok = rd.row(f"segment {k}", 3 + smark_on)
        seg[k] = rd.num(tok, 1, no, "endpoint", int) - base, rd.num(tok, 2, no, "endpoint", int) - base
        if smark_on:
            smark[k] = rd.num(tok, 3, no, "segment marker", int)
        if seg[k].min() < 0 or seg[k].max() >= n:
            raise FormatError(f"{path}, line {no}: segment {k} refers to vertex outside 0..{n - 1} "
                              f"(numbered from {base})")
    no, tok = rd.row("hole count", 1)
    holes = np.array([[rd.num(t, 1, q, "hole x"), rd.num(t, 2, q, "hole y")]
                      for q, t in (rd.row(f"hole {k}", 3) for k in range(rd.num(tok, 0, no, "hole count", int)))],
                     dtype=np.float64).reshape(-1, 2)
    regions = np.zeros((0, 4))
    no, tok = rd.row("region count", 1, optional=True)
    if tok is not None:
        rows = []
        for k in range(rd.num(tok, 0, no, "region count", int)):
            q, t = rd.row(f"region {k}", 3)
            ra = rd.num(t, 3, q, "regional attribute") if len(t) > 3 else 0.0
            # a missing area repeats the attribute (Triangle's / TetGen's readers do this)
            rows.append([rd.num(t, 1, q, "region x"), rd.num(t, 2, q, "region y"), ra,
                         rd.num(t, 4, q, "maximum area") if len(t) > 4 else ra])
        regions = np.array(rows, dtype=np.float64).reshape(-1, 4)
    return {"vertices": xy, "vertex_attributes": attr, "vertex_markers": vmark, "segments": seg,
            "segment_markers": smark, "holes": holes, "regions": regions, "first_index": base}


def write_poly(path, prcc):
    """Write a PRCC of straight segments as a Triangle ``.poly`` file (zero-based).

    Vertices are ``prcc.points``; segment markers are ``prcc.source``; every bounded face
    outside the domain gets a hole point, every face of region r a region line with
    attribute r (or the region's name when it is a number) and its area bound (-1: none).
    Curves must be ``Line``: presplit and polygonize other curves first.

    Examples
    --------
    >>> import os, tempfile, shapely
    >>> from cad_cornerlop.prcc import PRCC
    >>> p = os.path.join(tempfile.mkdtemp(), "box.poly")
    >>> write_poly(p, PRCC.from_shapely(shapely.box(0, 0, 1, 1)))
    >>> PRCC.from_poly(p)
    PRCC(4 points, 4 curves, 1 regions)
    """
    from ..curves import Line

    for c, curve in enumerate(prcc.curves):
        if not isinstance(curve, Line):
            raise FormatError(f"write_poly: curve {c} is a {type(curve).__name__}; .poly files hold "
                              "straight segments only")
    holes, regions = [], []
    faces, face_region = prcc.faces()
    for f, face in enumerate(faces):
        p = face.representative_point()
        r = int(face_region[f])
        if r < 0:
            holes.append((float(p.x), float(p.y)))
        else:
            attr = _number(prcc.region_names[r], r)
            area = prcc.region_max_area[r]
            regions.append((float(p.x), float(p.y), float(attr), float(area) if np.isfinite(area) else -1.0))
    out = [f"# {len(prcc.points)} vertices, {len(prcc.curves)} segments, written by cad_cornerlop",
           f"{len(prcc.points)} 2 0 0"]
    out += [f"{i} {x!r} {y!r}" for i, (x, y) in enumerate(prcc.points.tolist())]
    out.append(f"{len(prcc.curves)} 1")
    out += [f"{i} {a} {b} {s}" for i, ((a, b), s) in enumerate(zip(prcc.ends.tolist(), prcc.source.tolist()))]
    out.append(f"{len(holes)}")
    out += [f"{i} {x!r} {y!r}" for i, (x, y) in enumerate(holes)]
    out.append(f"{len(regions)}")
    out += [f"{i} {x!r} {y!r} {a!r} {m!r}" for i, (x, y, a, m) in enumerate(regions)]
    try:
        Path(path).write_text("\n".join(out) + "\n")
    except OSError as e:
        raise FormatError(f"cannot write {path}: {e.strerror}") from None


def _number(name, r):
    try:
        v = float(name)
        return v if np.isfinite(v) else float(r)
    except ValueError:
        return float(r)


def from_poly(path):
    """The PRCC of a Triangle ``.poly`` file (:func:`read_poly`); ``PRCC.from_poly`` calls this.

    Vertices become points (all of them, in file order), segments Lines with their markers
    as ``source``.  The domain is what Triangle's ``-p`` (without ``-c``) meshes: the faces
    enclosed by segments, minus the faces holding a hole point; faces outside every loop
    of segments are outside (-1).  Regional attributes name regions (seeds with the same
    attribute and area bound are one region); faces no seed reaches are region ``"0"``
    (attribute 0, as in Triangle's ``-A``); with no regional attributes the whole domain
    is one region ``"0"``.
    """
    from ..curves import Line
    from ..prcc import PRCC

    d = read_poly(path)
    v, seg = d["vertices"], d["segments"]
    curves = []
    for s, (a, b) in enumerate(seg):
        if a == b or np.array_equal(v[a], v[b]):
            raise GeometryError(f"{path}: segment {s} joins vertex {a} to itself {fmt_point(v[a])}: "
                                "zero length", location=v[a])
        curves.append(Line(v[a], v[b]))
    seeds = [(x, y, f"{attr:g}", area) for x, y, attr, area in d["regions"]]
    return PRCC.from_arrangement(v, curves, seg, holes=d["holes"], seeds=seeds, default_region="0",
                                 one_region=True, sources=d["segment_markers"])


def from_triangle(d):
    """The PRCC of a Triangle input dict (``vertices``, ``segments``, optional ``holes``: what
    ``triangle.get_data`` and ``triangle.triangulate`` take); vertices on no segment are
    isolated input points, as Triangle keeps them (face.poly has two)."""
    from ..curves import Line
    from ..prcc import PRCC

    v = np.asarray(d["vertices"], float)
    segs = np.asarray(d["segments"], int)
    free = np.setdiff1d(np.arange(len(v)), np.unique(segs))
    curves = [Line(v[a], v[b]) for a, b in segs]
    holes = [tuple(h) for h in d.get("holes", np.zeros((0, 2)))]
    return PRCC.from_curves(curves, points=v[free], holes=holes)
