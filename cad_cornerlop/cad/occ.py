"""Everything that touches OCP (the OpenCASCADE bindings): faces of a planar sketch to exact 2D curves.

This is the only module of cad_cornerlop that imports OCP; ``cad/__init__.py`` imports it lazily, so
the mesher runs without any CAD library installed.

The pipeline, called by :func:`cad_cornerlop.cad.from_cad`:

1. :func:`collect_faces` - TopoDS shapes to a list of planar TopoDS faces (closed wires become faces,
   nested wires become holes);
2. :func:`sketch_frame` - the sketch plane ``(origin, xdir, ydir)`` from the first face, oriented so
   that ``xdir x ydir`` is that face's normal (outer loops come out counter-clockwise);
3. :func:`check_coplanar`, :func:`check_overlap` - refuse what cannot be one 2D sketch;
   :func:`fuse_faces` - split edges at T-junctions so touching faces share boundary edges;
4. :func:`face_loops` - every unique edge (``IsSame``, then geometric coincidence) to ONE exact 2D
   curve (:func:`edge_curve`), the faces as loops of those curve objects, the edge ids as sources.
"""

import os

import numpy as np
from OCP.BOPAlgo import BOPAlgo_Builder
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepGProp import BRepGProp
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.GeomAbs import (
    GeomAbs_BezierCurve,
    GeomAbs_BSplineCurve,
    GeomAbs_Circle,
    GeomAbs_Ellipse,
    GeomAbs_Line,
    GeomAbs_Plane,
)
from OCP.GProp import GProp_GProps
from OCP.gp import gp_Pnt, gp_Vec
from OCP.IFSelect import IFSelect_RetDone
from OCP.ShapeAnalysis import ShapeAnalysis_Curve, ShapeAnalysis_FreeBounds
from OCP.ShapeFix import ShapeFix_Face
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_REVERSED, TopAbs_WIRE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Shape
from OCP.TopTools import TopTools_HSequenceOfShape, TopTools_IndexedMapOfShape

from ..curves import Bezier, CircleArc, EllipseArc, Line, Nurbs, PyCurve
from ..errors import CADError

__all__ = [
    "read_cad_file",
    "collect_faces",
    "sketch_frame",
    "check_coplanar",
    "check_overlap",
    "fuse_faces",
    "history_alias",
    "face_loops",
    "edge_curve",
    "model_size",
    "match_edges",
    "match_faces",
    "subshapes",
]

# Relative tolerances (times the model size): coplanarity and coincidence of separately built edges.
REL_TOL = 1e-7
# Total-variation bound of a sampled (PyCurve) edge: sampled turning times this factor, plus a floor.
TV_SAFETY = 1.5
TV_SAMPLES = 256


# ---------------------------------------------------------------------------------------------
# files


def read_cad_file(path):
    """Read a ``.step``/``.stp``/``.brep`` (OCC) or ``.dxf``/``.svg`` (build123d) file to one TopoDS shape."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if not os.path.isfile(path):
        raise CADError(f"CAD file {path!r} does not exist")
    if ext in (".step", ".stp"):
        reader = STEPControl_Reader()
        if reader.ReadFile(path) != IFSelect_RetDone:
            raise CADError(f"cannot read STEP file {path!r}")
        reader.TransferRoots()
        shape = reader.OneShape()
    elif ext == ".brep":
        shape = TopoDS_Shape()
        if not BRepTools.Read_s(shape, path, BRep_Builder()):
            raise CADError(f"cannot read BREP file {path!r}")
    elif ext in (".dxf", ".svg"):
        import build123d as bd  # the importers live in build123d

        try:
            objs = bd.import_dxf(path) if ext == ".dxf" else bd.import_svg(path)
        except Exception as exc:  # the importers raise many kinds
            raise CADError(f"cannot read {ext[1:].upper()} file {path!r}: {exc}") from exc
        objs = objs if isinstance(objs, (list, tuple, bd.ShapeList)) else [objs]
        shape = bd.Compound(list(objs)).wrapped
    else:
        raise CADError(f"unknown CAD file extension {ext!r} of {path!r} (expected .step, .stp, .brep, .dxf, .svg)")
    if shape.IsNull():
        raise CADError(f"CAD file {path!r} holds no shape")
    return shape


# ---------------------------------------------------------------------------------------------
# small helpers


def subshapes(shape, kind):
    """The distinct (``IsSame``) sub-shapes of ``shape`` of TopAbs type ``kind``, downcast, in map order."""
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, m)
    cast = {TopAbs_FACE: TopoDS.Face_s, TopAbs_EDGE: TopoDS.Edge_s, TopAbs_WIRE: TopoDS.Wire_s}[kind]
    return [cast(m.FindKey(i)) for i in range(1, m.Size() + 1)]


def _xyz(p):
    return np.array([p.X(), p.Y(), p.Z()], dtype=np.float64)


def _area(face):
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    return abs(props.Mass())


def _bbox(shape):
    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box)
    if box.IsVoid():
        return None
    return np.array(box.Get(), dtype=np.float64)  # xmin ymin zmin xmax ymax zmax


def model_size(shapes):
    """Diameter of the bounding box of ``shapes`` (1.0 for an empty or degenerate box)."""
    boxes = [b for b in (_bbox(s) for s in shapes) if b is not None]
    if not boxes:
        return 1.0
    b = np.array(boxes)
    d = float(np.linalg.norm(b[:, 3:].max(axis=0) - b[:, :3].min(axis=0)))
    return d if d > 0 else 1.0


# ---------------------------------------------------------------------------------------------
# shapes -> faces


def collect_faces(shapes):
    """Planar TopoDS faces of ``shapes``: their faces, or, for shapes without faces, faces made of
    their closed wires (a wire nested inside another becomes a hole of it, even/odd by depth)."""
    faces, seen, loose = [], TopTools_IndexedMapOfShape(), []
    for shape in shapes:
        fs = subshapes(shape, TopAbs_FACE)
        for f in fs:
            if not seen.Contains(f):
                seen.Add(f)
                faces.append(f)
        if not fs:
            loose.append(shape)
    if loose:
        faces.extend(_faces_from_wires(_closed_wires(loose)))
    if not faces:
        raise CADError("the CAD object holds no faces")
    return faces


def _closed_wires(shapes):
    """The wires of face-less shapes; if some are open or edges are loose (DXF imports: one wire
    per line), all their edges reconnected into wires by ``ShapeAnalysis_FreeBounds``."""
    wires = [w for s in shapes for w in subshapes(s, TopAbs_WIRE)]
    edges = [e for s in shapes for e in subshapes(s, TopAbs_EDGE)]
    if not edges:
        raise CADError("the CAD object holds no faces, wires or edges")
    n_wired = sum(len(subshapes(w, TopAbs_EDGE)) for w in wires)
    if n_wired == len(edges) and all(BRep_Tool.IsClosed_s(w) for w in wires):
        return wires
    seq, out = TopTools_HSequenceOfShape(), TopTools_HSequenceOfShape()
    for e in edges:
        seq.Append(e)
    tol = REL_TOL * model_size(shapes)
    ShapeAnalysis_FreeBounds.ConnectEdgesToWires_s(seq, tol, False, out)
    return [TopoDS.Wire_s(out.Value(i)) for i in range(1, out.Length() + 1)]


def _faces_from_wires(wires):
    """Closed planar wires to faces; wires nested at odd depth become holes of the smallest container."""
    plain = []
    for k, w in enumerate(wires):
        if not BRep_Tool.IsClosed_s(w):
            raise CADError(f"wire {k} is not closed, so it bounds no face (open chain of edges)")
        mk = BRepBuilderAPI_MakeFace(w, True)
        if not mk.IsDone():
            raise CADError(f"wire {k} is not planar, so it bounds no planar face")
        plain.append(mk.Face())
    area = np.array([_area(f) for f in plain])
    order = np.argsort(-area, kind="stable")
    parent = {}
    for a, i in enumerate(order):
        probe = _wire_probe(wires[i])
        inside = [j for j in order[:a] if _contains(plain[j], probe)]
        parent[i] = inside[-1] if inside else -1  # the smallest larger wire containing it
    depth = {}
    for i in order:
        depth[i] = 0 if parent[i] < 0 else depth[parent[i]] + 1
    faces = []
    for i in order:
        if depth[i] % 2:
            continue
        holes = [j for j in order if parent[j] == i and depth[j] % 2]
        if not holes:
            faces.append(plain[i])
            continue
        mk = BRepBuilderAPI_MakeFace(plain[i])
        for j in holes:
            mk.Add(TopoDS.Wire_s(wires[j].Reversed()))
        fix = ShapeFix_Face(mk.Face())
        fix.FixOrientation()
        fix.Perform()
        faces.append(fix.Face())
    return faces


def _wire_probe(wire):
    """A point on the wire away from its vertices (mid-parameter of its first edge)."""
    e = subshapes(wire, TopAbs_EDGE)[0]
    ad = BRepAdaptor_Curve(e)
    return ad.Value(0.5 * (ad.FirstParameter() + ad.LastParameter()))


def _contains(face, pnt):
    return BRepClass_FaceClassifier(face, pnt, 1e-9).State() == TopAbs_IN


# ---------------------------------------------------------------------------------------------
# the sketch plane


def _plane_of(face, k):
    surf = BRepAdaptor_Surface(face)
    if surf.GetType() != GeomAbs_Plane:
        raise CADError(f"face {k} is not planar (its surface is {surf.GetType().name[7:]}); only planar sketches can be meshed")
    pos = surf.Plane().Position()
    normal = _xyz(pos.Direction())
    if face.Orientation() == TopAbs_REVERSED:
        normal = -normal
    return _xyz(pos.Location()), _xyz(pos.XDirection()), normal


def sketch_frame(face):
    """``(origin, xdir, ydir)`` (3,) arrays of the plane of ``face`` with ``xdir x ydir`` its normal.

    The frame depends on the plane only, not on how the face was made (OCC places a face's plane
    at wherever its first primitive was, e.g. the centre of a pushed rectangle): the origin is
    the point of the plane nearest the global origin and ``xdir`` the global X axis projected on
    the plane (the Y axis if the plane is within ~26 degrees of perpendicular to X, so that the
    projection is never short). A sketch in the XY plane is thus meshed in its own global
    coordinates (y mirrored if its normal is -Z).
    """
    origin, _, normal = _plane_of(face, 0)
    normal = normal / np.linalg.norm(normal)
    origin = normal * float(origin @ normal)
    axis = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    xdir = axis - normal * float(axis @ normal)
    xdir = xdir / np.linalg.norm(xdir)
    return origin, xdir, np.cross(normal, xdir)


def check_coplanar(faces, frame, tol):
    """Raise :class:`CADError` unless every face is planar and lies in the plane of ``frame``."""
    origin, xdir, ydir = frame
    n = np.cross(xdir, ydir)
    for k, f in enumerate(faces):
        o, _, nk = _plane_of(f, k)
        if np.linalg.norm(np.cross(n, nk)) > 1e-9 or abs(np.dot(o - origin, n)) > tol:
            raise CADError(f"face {k} is not in the sketch plane (origin {tuple(origin)}, normal {tuple(n)}): all faces must be coplanar")
        for e in subshapes(f, TopAbs_EDGE):
            for v in (BRep_Tool.Pnt_s(x) for x in _vertices(e)):
                d = abs(np.dot(_xyz(v) - origin, n))
                if d > tol:
                    raise CADError(f"face {k} has a vertex {d:.3g} off the sketch plane")


def _vertices(edge):
    return [TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)]


def check_overlap(faces, rel_tol):
    """Raise :class:`CADError` naming two faces whose common area exceeds ``rel_tol`` times the larger."""
    boxes = [_bbox(f) for f in faces]
    areas = [_area(f) for f in faces]
    for i in range(len(faces)):
        for j in range(i + 1, len(faces)):
            bi, bj = boxes[i], boxes[j]
            if np.any(bi[:3] > bj[3:]) or np.any(bj[:3] > bi[3:]):
                continue
            common = BRepAlgoAPI_Common(faces[i], faces[j])
            a = _area(common.Shape()) if common.IsDone() else 0.0
            if a > rel_tol * max(areas[i], areas[j]):
                raise CADError(f"faces {i} and {j} overlap (common area {a:.6g}); the regions of a sketch must not overlap")


# ---------------------------------------------------------------------------------------------
# edges -> exact 2D curves


class _Frame:
    """Projection of 3D points/vectors to the sketch plane's 2D coordinates."""

    def __init__(self, frame):
        self.origin, self.xdir, self.ydir = (np.asarray(a, dtype=np.float64) for a in frame)
        self.m = np.stack([self.xdir, self.ydir])  # (2, 3)

    def point(self, p):
        return self.m @ (_xyz(p) - self.origin)

    def vector(self, v):
        return self.m @ _xyz(v)


def edge_curve(edge, frame):
    """The exact 2D curve of a TopoDS edge in the sketch plane ``frame = (origin, xdir, ydir)``.

    Lines, circles, ellipses, Bezier and B-spline curves map exactly (parameters equal OCC's, except a
    line, which runs over [0, 1]); any other geometry becomes a :class:`PyCurve` over OCC's evaluator.
    """
    fr = frame if isinstance(frame, _Frame) else _Frame(frame)
    ad = BRepAdaptor_Curve(edge)
    a, b = ad.FirstParameter(), ad.LastParameter()
    kind = ad.GetType()
    if kind == GeomAbs_Line:
        return Line(fr.point(ad.Value(a)), fr.point(ad.Value(b)))
    if kind in (GeomAbs_Circle, GeomAbs_Ellipse):
        g = ad.Circle() if kind == GeomAbs_Circle else ad.Ellipse()
        ru, rv = (g.Radius(), g.Radius()) if kind == GeomAbs_Circle else (g.MajorRadius(), g.MinorRadius())
        c = fr.point(g.Location())
        u = ru * fr.vector(g.XAxis().Direction())
        v = rv * fr.vector(g.YAxis().Direction())
        if kind == GeomAbs_Circle:
            return CircleArc.from_frame(c, u, v, a, b)
        return EllipseArc(c, u, v, a, b)
    if kind == GeomAbs_BezierCurve:
        bz = ad.Bezier()
        poles = np.array([fr.point(bz.Pole(i)) for i in range(1, bz.NbPoles() + 1)])
        w = np.array([bz.Weight(i) for i in range(1, bz.NbPoles() + 1)]) if bz.IsRational() else None
        return Bezier(poles, w, t0=a, t1=b)
    if kind == GeomAbs_BSplineCurve:
        curve = _bspline_curve(ad.BSpline(), a, b, fr)
        if curve is not None:
            return curve
    return _py_curve(ad, a, b, fr)


def _bspline_curve(bs, a, b, fr):
    """A clamped :class:`Nurbs` of a Geom_BSplineCurve over the edge range [a, b], or ``None`` if OCC
    cannot clamp it (then the caller falls back to PyCurve).

    A periodic (or unclamped) spline is unperiodized and segmented to [a, b] on a copy: OCC's
    ``Segment`` inserts knots without reparametrising, so parameters still agree with the edge's.
    """
    n, d, knots = bs.NbPoles(), bs.Degree(), _flat_knots(bs)
    if bs.IsPeriodic() or not _clamped(knots, d, n):
        try:
            bs = bs.Copy()
            if bs.IsPeriodic():
                bs.SetNotPeriodic()
            bs.Segment(a, b)
        except Exception:  # OCC Standard_Failure: keep the exact evaluator instead
            return None
        n, d, knots = bs.NbPoles(), bs.Degree(), _flat_knots(bs)
        if not _clamped(knots, d, n):
            return None
    lo, hi = knots[d], knots[n]
    slack = 1e-12 * max(1.0, abs(lo), abs(hi))
    if a < lo - slack or b > hi + slack:
        return None
    poles = np.array([fr.point(bs.Pole(i)) for i in range(1, n + 1)])
    w = np.array([bs.Weight(i) for i in range(1, n + 1)]) if bs.IsRational() else None
    return Nurbs(poles, knots, d, w, t0=max(a, lo), t1=min(b, hi))


def _flat_knots(bs):
    ks = bs.KnotSequence()
    return np.array([ks.Value(i) for i in range(ks.Lower(), ks.Upper() + 1)])


def _clamped(knots, d, n):
    return len(knots) == n + d + 1 and np.all(knots[: d + 1] == knots[0]) and np.all(knots[n:] == knots[-1])


def _py_curve(ad, a, b, fr):
    """A :class:`PyCurve` evaluating the OCC adaptor, projected to 2D (offset, trimmed, other curves)."""

    def point(t):
        t = np.asarray(t, dtype=np.float64)
        out = np.array([fr.point(ad.Value(float(s))) for s in t.ravel()])
        return out.reshape(t.shape + (2,))

    def tangent(t):
        t = np.asarray(t, dtype=np.float64)
        p, v = gp_Pnt(), gp_Vec()
        out = []
        for s in t.ravel():
            ad.D1(float(s), p, v)
            out.append(fr.vector(v))
        return np.array(out).reshape(t.shape + (2,))

    def tv_bound(ta, tb):
        ts = np.linspace(ta, tb, TV_SAMPLES + 1)
        d = tangent(ts)
        ang = np.arctan2(d[:, 1], d[:, 0])
        turn = np.abs(np.angle(np.exp(1j * np.diff(ang))))
        return float(TV_SAFETY * turn.sum() + 1e-3 * (tb - ta) / (b - a))

    return PyCurve(point, tangent, a, b, tv_bound_fn=tv_bound, vectorized=True)


# ---------------------------------------------------------------------------------------------
# faces -> loops of shared curve objects


def fuse_faces(faces):
    """Make the faces share their common boundary pieces (OCC General Fuse, ``BOPAlgo_Builder``).

    A face edge that another face touches along part of it (a T-junction) is split there, and
    coincident pieces become one OCC edge.  Call after :func:`check_overlap`: each face must come
    out as one face.  Returns ``(faces, history)`` with ``history`` a list of
    ``(input edge, [its image edges])`` for the edges that were split or replaced.
    """
    if len(faces) < 2:
        return list(faces), []
    gf = BOPAlgo_Builder()
    for f in faces:
        gf.AddArgument(f)
    gf.SetRunParallel(False)
    gf.Perform()
    if gf.HasErrors():
        raise CADError("OCC could not intersect the faces' boundaries (General Fuse failed)")
    out = []
    for k, f in enumerate(faces):
        images = [TopoDS.Face_s(g) for g in gf.Modified(f)]
        if len(images) > 1:
            raise CADError(f"face {k} is cut into {len(images)} pieces by the other faces: their boundaries cross")
        out.append(images[0] if images else f)
    history = []
    for f in faces:
        for e in subshapes(f, TopAbs_EDGE):
            images = [TopoDS.Edge_s(g) for g in gf.Modified(e)]
            if images:
                history.append((e, images))
    return out, history


def history_alias(history, alias):
    """``(input edge, id)`` for each image of each input edge in ``history`` (see :func:`fuse_faces`)."""
    index, ids = TopTools_IndexedMapOfShape(), []
    for ek, i in alias:
        index.Add(ek)
        ids.append(i)
    out = []
    for e, images in history:
        for g in images:
            k = index.FindIndex(g)  # 0 when absent (IsSame semantics)
            if k > 0:
                out.append((e, ids[k - 1]))
    return out



def face_loops(faces, frame, tol):
    """Loops of exact 2D curves for ``faces``, one curve object per unique edge.

    Returns ``(loops, sources, edges, alias)``: ``loops[f]`` the loops of face ``f`` (outer wire
    first, then holes), each a list of curves in wire order; ``sources`` the same nesting of edge
    ids; ``edges[i]`` the representative TopoDS edge of id ``i``; ``alias`` a list of
    ``(TopoDS_Edge, id)`` of every OCC edge met (edges coinciding geometrically share one id).
    """
    fr = _Frame(frame)
    emap = TopTools_IndexedMapOfShape()
    for f in faces:
        TopExp.MapShapes_s(f, TopAbs_EDGE, emap)
    raw = [TopoDS.Edge_s(emap.FindKey(i)) for i in range(1, emap.Size() + 1)]
    keep = [k for k, e in enumerate(raw) if not BRep_Tool.Degenerated_s(e)]
    curves = {k: edge_curve(raw[k], fr) for k in keep}
    rep = _coincident(raw, keep, curves, tol)
    ids = {}
    for k in keep:
        if rep[k] == k:
            ids[k] = len(ids)
    edges = [raw[k] for k in keep if rep[k] == k]
    alias = [(raw[k], ids[rep[k]]) for k in keep]
    loops, sources = [], []
    for fi, f in enumerate(faces):
        outer = BRepTools.OuterWire_s(f)
        wires = [outer] + [w for w in subshapes(f, TopAbs_WIRE) if not w.IsSame(outer)]
        floops, fsrc = [], []
        for w in wires:
            loop, src = [], []
            exp = BRepTools_WireExplorer(w, f)
            while exp.More():
                e = exp.Current()
                k = emap.FindIndex(e) - 1
                if k in curves and not BRep_Tool.IsClosed_s(e, f):  # skip degenerated and seam edges
                    loop.append(curves[rep[k]])
                    src.append(ids[rep[k]])
                exp.Next()
            if loop:
                floops.append(loop)
                fsrc.append(src)
        if not floops:
            raise CADError(f"face {fi} has no boundary edges")
        loops.append(floops)
        sources.append(fsrc)
    return loops, sources, edges, alias


def _ends(curve):
    p = curve.point(np.array([curve.t0, curve.t1], dtype=np.float64))
    return p[0], p[1]


def _coincident(raw, keep, curves, tol):
    """``rep[k]``: the smallest edge index geometrically coincident with edge ``k`` (union-find)."""
    rep = {k: k for k in keep}

    def find(k):
        while rep[k] != k:
            k = rep[k]
        return k

    ends = {k: _ends(curves[k]) for k in keep}
    closed = [k for k in keep if np.linalg.norm(ends[k][0] - ends[k][1]) <= tol]
    open_ = [k for k in keep if k not in set(closed)]
    pairs = []
    if len(open_) > 1:
        from scipy.spatial import cKDTree

        fwd = np.array([np.r_[ends[k][0], ends[k][1]] for k in open_])
        bwd = np.array([np.r_[ends[k][1], ends[k][0]] for k in open_])
        tree = cKDTree(fwd)
        for q in (fwd, bwd):
            for a, hits in enumerate(tree.query_ball_point(q, 2.0 * tol)):
                pairs.extend((open_[a], open_[b]) for b in hits if b > a)
    if len(closed) > 1:  # closed curves (their seams may differ): coarse boxes of 64-point polylines
        box = np.array([np.r_[p.min(axis=0), p.max(axis=0)] for p in (curves[k].polyline(64) for k in closed)])
        slack = 0.05 * (box[:, 2:] - box[:, :2]).max(axis=1) + tol
        near = np.abs(box[:, None, :] - box[None, :, :]).max(axis=2) <= np.maximum(slack[:, None], slack[None, :])
        pairs.extend((closed[i], closed[j]) for i, j in zip(*np.nonzero(np.triu(near, 1))))
    for a, b in sorted(set(pairs)):
        if find(a) != find(b) and _same_edge(raw[a], raw[b], tol):
            ra, rb = find(a), find(b)
            rep[max(ra, rb)] = min(ra, rb)
    return {k: find(k) for k in keep}


def _same_edge(ea, eb, tol, fractions=(0.125, 0.375, 0.5, 0.625, 0.875)):
    """Whether two OCC edges coincide: interior sample points of each lie on the other within tol."""
    sa = ShapeAnalysis_Curve()
    for e, other in ((ea, eb), (eb, ea)):
        ad, ado = BRepAdaptor_Curve(e), BRepAdaptor_Curve(other)
        a, b = ad.FirstParameter(), ad.LastParameter()
        for s in fractions:
            p = ad.Value(a + s * (b - a))
            if sa.Project(ado, p, tol, gp_Pnt(), 0.0) > tol:
                return False
    return True


# ---------------------------------------------------------------------------------------------
# user selections -> source / region ids


def match_edges(shapes, alias, frame, tol):
    """Source ids of the edges of ``shapes`` (``IsSame``, else geometric coincidence); ``-1`` if none."""
    out = []
    for shape in shapes:
        for e in subshapes(shape, TopAbs_EDGE):
            if BRep_Tool.Degenerated_s(e):
                continue
            hits = sorted({i for ek, i in alias if ek.IsSame(e)})  # several for a split edge
            if not hits:
                hits = [next((i for ek, i in alias if _close_ends(ek, e, tol) and _same_edge(ek, e, tol)), -1)]
            out.extend(hits)
    return out


def _close_ends(ea, eb, tol):
    pa = [_xyz(BRep_Tool.Pnt_s(v)) for v in _vertices(ea)]
    pb = [_xyz(BRep_Tool.Pnt_s(v)) for v in _vertices(eb)]
    d1 = max(np.linalg.norm(pa[0] - pb[0]), np.linalg.norm(pa[1] - pb[1]))
    d2 = max(np.linalg.norm(pa[0] - pb[1]), np.linalg.norm(pa[1] - pb[0]))
    return min(d1, d2) <= tol


def match_faces(shapes, faces, rel_tol, alias=()):
    """Region ids of the faces of ``shapes`` (``IsSame`` to ``faces`` or to an ``(input face, id)`` of
    ``alias``, else equal area and full overlap); ``-1`` if none."""
    out = []
    pairs = list(enumerate(faces)) + [(i, g) for g, i in alias]
    for shape in shapes:
        for f in subshapes(shape, TopAbs_FACE):
            hit = next((i for i, g in pairs if g.IsSame(f)), None)
            if hit is None:
                af = _area(f)
                hit = -1
                for i, g in enumerate(faces):
                    ag = _area(g)
                    if abs(ag - af) <= rel_tol * max(ag, af):
                        common = BRepAlgoAPI_Common(f, g)
                        if common.IsDone() and abs(_area(common.Shape()) - af) <= rel_tol * af:
                            hit = i
                            break
            out.append(hit)
    return out
