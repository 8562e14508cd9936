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
4. :func:`face_curves` - every unique edge (``IsSame``, then geometric coincidence) to ONE exact 2D
   curve (:func:`edge_curve`), joined by OCC's vertices, with the faces on its sides read off the
   edges' orientations in the faces;
5. :func:`check_against_occ` - the complex's exact area and boundary length of every face against
   OCC's own (``GProp``), so that a complex that lost or misplaced an edge is refused.
"""

import io
import math
import os
from typing import NamedTuple

import numpy as np
from OCP.BinTools import BinTools
from OCP.BOPAlgo import BOPAlgo_Builder
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import (BRepBuilderAPI_Copy, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex,
                                BRepBuilderAPI_Transform)
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepGProp import BRepGProp
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.GeomAbs import (
    GeomAbs_BezierCurve,
    GeomAbs_BSplineCurve,
    GeomAbs_C2,
    GeomAbs_Circle,
    GeomAbs_Ellipse,
    GeomAbs_Line,
    GeomAbs_Plane,
)
from OCP.GCPnts import GCPnts_AbscissaPoint
from OCP.GProp import GProp_GProps
from OCP.gp import gp_Pnt, gp_Trsf, gp_Vec
from OCP.IFSelect import IFSelect_RetDone
from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
from OCP.ShapeFix import ShapeFix_Face
from OCP.STEPControl import STEPControl_Reader
from OCP.TColStd import TColStd_Array1OfReal
from OCP.TopAbs import (
    TopAbs_EDGE,
    TopAbs_EXTERNAL,
    TopAbs_FACE,
    TopAbs_FORWARD,
    TopAbs_IN,
    TopAbs_INTERNAL,
    TopAbs_REVERSED,
    TopAbs_VERTEX,
    TopAbs_WIRE,
)
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Iterator, TopoDS_Shape
from OCP.TopTools import TopTools_HSequenceOfShape, TopTools_IndexedMapOfShape

from ..curves import Bezier, CircleArc, EllipseArc, Line, Nurbs, PyCurve
from ..curves.arc import conic_bboxes, fill_bboxes
from ..curves.base import PackedCurve
from ..errors import CADError
from ._numbers import vector

__all__ = [
    "read_cad_file",
    "collect_faces",
    "sketch_frame",
    "check_coplanar",
    "check_overlap",
    "fuse_faces",
    "history_alias",
    "Complex",
    "face_curves",
    "edge_curve",
    "model_size",
    "EdgeIndex",
    "match_edges",
    "check_against_occ",
    "face_measures",
    "match_faces",
    "subshapes",
    "shapes_to_bytes",
    "shapes_from_bytes",
]

# Relative tolerances (times the model size): coplanarity and coincidence of separately built edges.
REL_TOL = 1e-7
# Relative floor (times the model size) of the distance within which vertices are merged; OCC's
# own vertex tolerance decides above it.
TOL_FLOOR = 1e-9
# Total-variation bound of a sampled (PyCurve) edge: sampled turning times this factor, plus a floor.
TV_SAFETY = 1.5
TV_SAMPLES = 256


# ---------------------------------------------------------------------------------------------
# files


def read_cad_file(path, *, timeout=None):
    """Read a ``.step``/``.stp``/``.brep``/``.dxf``/``.svg`` file to one TopoDS shape, by OCC in a
    child process (see :mod:`cad_cornerlop.cad.files`)."""
    from . import files

    return files.read_cad_file(path, timeout=timeout)


# ---------------------------------------------------------------------------------------------
# transport between processes


def shapes_to_bytes(shapes) -> bytes:
    """TopoDS shapes as one binary BREP (OCC's BinTools), to send them to another process.

    The shapes are the children of one compound, so sub-shapes they share stay shared; binary
    BREP keeps every double exactly (the text format of ``BRepTools.Write`` rounds to 15
    digits). :func:`shapes_from_bytes` gives the same shapes back, in order.
    """
    comp, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(comp)
    for shape in shapes:
        builder.Add(comp, shape)
    buf = io.BytesIO()
    BinTools.Write_s(comp, buf)
    return buf.getvalue()


def shapes_from_bytes(data: bytes) -> list:
    """The list of shapes that :func:`shapes_to_bytes` wrote."""
    comp = TopoDS_Shape()
    BinTools.Read_s(comp, io.BytesIO(data))
    if comp.IsNull():
        raise CADError("the binary BREP holds no shape")
    out, it = [], TopoDS_Iterator(comp)
    while it.More():
        out.append(it.Value())
        it.Next()
    return out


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
    """OCC's area of ``face``, adaptive to 1e-9 relative (GProp's default Gauss points are
    0.26% off on a spline with a C0 knot, 0.1% on text glyphs; this costs about 1 ms a face)."""
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props, 1e-9)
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
    per line), all their edges reconnected into wires by ``ShapeAnalysis_FreeBounds`` - refused
    (:func:`_check_simple_junctions`) where more than two edge ends meet at a point."""
    wires = [w for s in shapes for w in subshapes(s, TopAbs_WIRE)]
    edges = [e for s in shapes for e in subshapes(s, TopAbs_EDGE)]
    if not edges:
        raise CADError("the CAD object holds no faces, wires or edges")
    n_wired = sum(len(subshapes(w, TopAbs_EDGE)) for w in wires)
    if n_wired == len(edges) and all(BRep_Tool.IsClosed_s(w) for w in wires):
        return wires
    tol = REL_TOL * model_size(shapes)
    _check_simple_junctions(edges, tol)
    seq, out = TopTools_HSequenceOfShape(), TopTools_HSequenceOfShape()
    for e in edges:
        seq.Append(e)
    ShapeAnalysis_FreeBounds.ConnectEdgesToWires_s(seq, tol, False, out)
    return [TopoDS.Wire_s(out.Value(i)) for i in range(1, out.Length() + 1)]


def _check_simple_junctions(edges, tol):
    """Raise :class:`CADError` if more than two ends of the loose ``edges`` meet at one point.

    ``ConnectEdgesToWires`` chains edges in input order and does not stop where a wire comes
    back to its start: at a point where four ends meet (two loops touching at a corner, or two
    rectangles' own edges with their common side twice) it runs on into the other loop, one
    self-touching wire that bounds one face (the union of two rectangles) or none, depending
    on the order of the edges. Loose edges say which faces they bound only when every point
    joins two ends (disjoint simple loops); otherwise the faces are the user's to make.
    """
    ends = []
    for e in edges:
        if BRep_Tool.Degenerated_s(e):
            continue
        ad = BRepAdaptor_Curve(e)
        ends.append(_xyz(ad.Value(ad.FirstParameter())))
        ends.append(_xyz(ad.Value(ad.LastParameter())))
    if len(ends) < 3:
        return
    from ..prcc.complex import _snap  # the complex's own merge of points within tol

    pts, cluster, _ = _snap(np.array(ends), 1.0, tol)
    count = np.bincount(cluster)
    worst = int(np.argmax(count))
    if count[worst] > 2:
        x, y, z = pts[worst]
        raise CADError(f"{int(count[worst])} ends of the loose edges meet at ({x:.6g}, {y:.6g}, {z:.6g}) "
                       "(loops touching there, a T-junction, or a side of two loops given twice): which "
                       "faces they bound is ambiguous, so none is made; pass faces or closed wires instead")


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
    # without the restriction to the face (False): its (u, v) bounds are not needed here, and
    # computing them walks every edge's pcurve (0.5 s on a face with 6,400 holes)
    surf = BRepAdaptor_Surface(face, False)
    if surf.GetType() != GeomAbs_Plane:
        raise CADError(f"face {k} is not planar (its surface is {surf.GetType().name[7:]}); only planar sketches can be meshed")
    pos = surf.Plane().Position()
    # the surface's normal is Du x Dv = X x Y: Direction() is the opposite for a left-handed
    # frame (a mirrored face's plane), which flipped every side of a valid face
    normal = np.cross(_xyz(pos.XDirection()), _xyz(pos.YDirection()))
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
            raise CADError(f"face {k} is not in the sketch plane (origin {vector(origin)}, normal {vector(n)}): "
                           "all faces must be coplanar")
        # each vertex once (a map of the face's vertices: 0.04 s on 6,400 holes, where two per
        # edge took 0.12), in bulk, with a bound on the rounding of the products; a vertex
        # near tol is measured as before, one by one (which also names the first one off it)
        vmap = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(f, TopAbs_VERTEX, vmap)
        pts = [BRep_Tool.Pnt_s(TopoDS.Vertex_s(vmap.FindKey(i))) for i in range(1, vmap.Size() + 1)]
        xyz = np.array([(p.X(), p.Y(), p.Z()) for p in pts], np.float64).reshape(-1, 3) - origin
        if (np.abs(xyz @ n) + 1e-12 * (np.abs(xyz) @ np.abs(n)) <= tol).all():
            continue
        for p in pts:
            d = abs(np.dot(_xyz(p) - origin, n))
            if d > tol:
                raise CADError(f"face {k} has a vertex {d:.3g} off the sketch plane")


def _vertices(edge):
    return [TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)]


def check_overlap(faces, rel_tol):
    """Raise :class:`CADError` naming two faces whose common area exceeds ``rel_tol`` times the larger."""
    if len(faces) < 2:
        return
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

    def points(self, p):
        """:meth:`point` of each row of ``p (n, 3)``: a stacked matmul, the same numbers."""
        return np.matmul(self.m, (np.asarray(p, np.float64).reshape(-1, 3) - self.origin)[..., None])[..., 0]

    def vectors(self, v):
        """:meth:`vector` of each row of ``v (n, 3)``."""
        return np.matmul(self.m, np.asarray(v, np.float64).reshape(-1, 3)[..., None])[..., 0]


def edge_curve(edge, frame):
    """The exact 2D curve of a TopoDS edge in the sketch plane ``frame = (origin, xdir, ydir)``.

    Lines, circles, ellipses, Bezier and B-spline curves map exactly (parameters equal OCC's, except a
    line, which runs over [0, 1]); any other geometry becomes a :class:`PyCurve` over OCC's evaluator.
    """
    fr = frame if isinstance(frame, _Frame) else _Frame(frame)
    return _adaptor_curve(BRepAdaptor_Curve(edge), fr)


def _edge_curves(edges, fr):
    """``(curves, adaptors)``: :func:`edge_curve` of each edge and its ``BRepAdaptor_Curve``;
    circles (a plate's thousands of holes) projected and made in bulk, the same curves."""
    curves, ads, circ = [], [], []
    for i, e in enumerate(edges):
        ad = BRepAdaptor_Curve(e)
        ads.append(ad)
        if ad.GetType() == GeomAbs_Circle:
            g = ad.Circle()
            p, x, y = g.Location(), g.XAxis().Direction(), g.YAxis().Direction()
            circ.append((i, ad.FirstParameter(), ad.LastParameter(), g.Radius(), p.X(), p.Y(), p.Z(),
                         x.X(), x.Y(), x.Z(), y.X(), y.Y(), y.Z()))
            curves.append(None)
        else:
            curves.append(_adaptor_curve(ad, fr))
    if circ:
        d = np.array([x[1:] for x in circ], np.float64)
        r = d[:, 2:3]
        arcs = CircleArc.from_frames(fr.points(d[:, 3:6]), r * fr.vectors(d[:, 6:9]),
                                     r * fr.vectors(d[:, 9:12]), d[:, 0], d[:, 1])
        for x, arc in zip(circ, arcs):
            curves[x[0]] = arc
    return curves, ads


def _adaptor_curve(ad, fr):
    """:func:`edge_curve` of the edge of the adaptor ``ad``."""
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

    return PyCurve(point, tangent, a, b, tv_bound_fn=tv_bound, vectorized=True, breaks=_kink_breaks(ad, a, b))


def _kink_breaks(ad, a, b):
    """The parameters inside (a, b) where OCC's curve is less than C2 (its ``Intervals`` at
    ``GeomAbs_C2``), where its tangent direction may turn at once: a C0 knot, or a C1 knot where
    the derivative vanishes (a repeated pole), both kinks the pre-split must cut at. A C1 knot
    whose direction is continuous costs one more input point, which no corner check lops."""
    n = ad.NbIntervals(GeomAbs_C2)
    if n <= 1:
        return ()
    iv = TColStd_Array1OfReal(1, n + 1)
    ad.Intervals(iv, GeomAbs_C2)
    t = np.array([iv.Value(i) for i in range(2, n + 1)])
    return t[(t > a) & (t < b)]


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



class Complex(NamedTuple):
    """The curve complex of a set of faces, read off OCC's topology by :func:`face_curves`."""

    points: np.ndarray  # (n, 2) float64, one per vertex (cluster) used
    curves: list  # exact 2D curves, one per unique edge
    ends: np.ndarray  # (nc, 2) int64 point of each curve's P(t0), P(t1)
    left: np.ndarray  # (nc,) int64 face on the left (increasing parameter), -1 none
    right: np.ndarray  # (nc,) int64 face on the right, -1 none
    source: np.ndarray  # (nc,) int64 the edge (index into edges) each curve lies on
    edges: list  # representative TopoDS edge of each source id
    alias: list  # (TopoDS_Edge, id) for every OCC edge met
    gap: float  # largest distance between a curve's end and its point (within vertex tolerance)


def face_curves(faces, frame, size):
    """The curve complex of ``faces`` from OCC's topology: one exact 2D curve per unique edge.

    Each face's edges come with their orientation in the face (``TopExp_Explorer`` composes the
    face's, the wire's and the edge's), and OCC keeps the face's material on the left of its
    oriented edges as seen against the face's normal.  So the side of every curve follows from
    the edge's orientation, the face normal against the sketch normal, and whether the curve's
    parameter runs with the edge: no loop is traced, and a wire holding several loops (CadQuery's
    ``Sketch.fillet`` on a face with holes), pinched loops and tangent holes need nothing
    special.  An edge a face holds twice with opposite orientations (a slit) has the face on both
    sides.

    Curve ends are joined by OCC's vertices, not by distance: the vertices of a face are merged
    when they are within the larger of their tolerances and ``TOL_FLOOR * size`` (tolerant STEP
    files), and each merged vertex becomes one point, placed on the end of a curve that cannot
    move (an arc, ellipse or spline end; lines are rebuilt between the points).  Edges of
    different faces that coincide geometrically (the same end vertices and every sample point of
    each within tolerance of the other *on its own parameter range*) become one curve.

    Raises
    ------
    CADError
        A curve end farther from its vertex than the vertex's tolerance, an edge a face holds
        twice with one orientation, two faces on the same side of an edge (overlap).
    """
    fr = _Frame(frame)
    normal = np.cross(fr.xdir, fr.ydir)
    emap, vmap = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
    for f in faces:
        TopExp.MapShapes_s(f, TopAbs_EDGE, emap)
        TopExp.MapShapes_s(f, TopAbs_VERTEX, vmap)
    raw = [TopoDS.Edge_s(emap.FindKey(i)) for i in range(1, emap.Size() + 1)]
    floor = TOL_FLOOR * size
    cluster, ctol, vxy = _vertex_clusters(vmap, fr, floor)
    keep, curves, vend = [], {}, {}
    live = [k for k, e in enumerate(raw) if not BRep_Tool.Degenerated_s(e)]
    for k, crv, ad in zip(live, *_edge_curves([raw[k] for k in live], fr)):
        e = raw[k]
        curves[k] = crv
        vend[k] = tuple(int(cluster[v]) for v in _end_vertices(e, vmap, k, ad))
        if vend[k][0] == vend[k][1] and isinstance(curves[k], Line):
            continue  # a straight edge shorter than its vertices' tolerance: not a curve
        keep.append(k)
    rep, along = _coincident(raw, keep, curves, vend, ctol)
    uniq = [k for k in keep if rep[k] == k]
    uid = {k: i for i, k in enumerate(uniq)}
    # the faces on each side of each unique curve
    side = np.full((len(uniq), 2), -1, np.int64)
    for fi, f in enumerate(faces):
        up = float(_plane_of(f, fi)[2] @ normal) > 0.0
        ex = TopExp_Explorer(f, TopAbs_EDGE)
        while ex.More():
            e = ex.Current()
            ex.Next()
            k = emap.FindIndex(e) - 1
            if k not in rep:  # degenerated, or collapsed into a vertex
                continue
            u, ori = uid[rep[k]], e.Orientation()
            if ori == TopAbs_INTERNAL:
                sides = (0, 1)
            elif ori == TopAbs_EXTERNAL:
                continue
            else:
                fwd = (ori == TopAbs_FORWARD) == along[k]
                sides = (0 if fwd == up else 1,)
            for s_ in sides:
                if side[u, s_] == fi:
                    raise CADError(f"face {fi} holds edge {u} twice with the same orientation "
                                   f"(near {vector(curves[k].point(0.5 * (curves[k].t0 + curves[k].t1)))})")
                if side[u, s_] >= 0:
                    raise CADError(f"faces {side[u, s_]} and {fi} overlap: both lie on the "
                                   f"{('left', 'right')[s_]} of edge {u} (near "
                                   f"{vector(curves[k].point(0.5 * (curves[k].t0 + curves[k].t1)))})")
                side[u, s_] = fi
    # curves in the order the faces' wires run (points in the order the curves' ends come), as
    # loops are usually traced: the refinement's order, hence the mesh, is that of a sketch
    # drawn edge after edge; edges no wire explorer reaches (a wire of several loops) last
    corder = _wire_order(faces, emap, rep, uniq, curves, fr, max(1e-6 * size, 100.0 * float(ctol.max(initial=0.0))))
    used, index = [], {}
    for k in corder:
        for c in vend[k]:
            if c not in index:
                index[c] = len(used)
                used.append(c)
    members = [[] for _ in used]
    for k in corder:
        for end, c in enumerate(vend[k]):
            members[index[c]].append((k, end))
    pts = vxy[used].copy()
    for i in _placed_as_ends(pts, members, corder, curves):
        pts[i] = _place_point(pts[i], members[i], curves)
    ends = np.array([(index[vend[k][0]], index[vend[k][1]]) for k in corder], np.int64).reshape(-1, 2)
    # every curve end within its vertex's tolerance of its point (in bulk)
    g = np.hypot(*np.moveaxis(_curve_ends([curves[k] for k in corder]) - pts[ends], 2, 0))
    allowed = np.array([(ctol[vend[k][0]], ctol[vend[k][1]]) for k in corder]).reshape(-1, 2)
    bad = ~(g <= allowed)
    if bad.any():
        j, end = (int(x) for x in np.argwhere(bad)[0])
        crv, i = curves[corder[j]], ends[j, end]
        raise CADError(f"edge {j} ({type(crv).__name__}) {'ends' if end else 'starts'} "
                       f"{g[j, end]:.3g} from its vertex at {vector(pts[i])}, beyond the vertex "
                       f"tolerance {allowed[j, end]:.3g}: the face is not closed")
    gap = float(g.max(initial=0.0))  # a line is moved by as much, the others stay that far off
    out_curves = [Line(pts[a], pts[b]) if isinstance(curves[k], Line) else curves[k]
                  for k, (a, b) in zip(corder, ends.tolist())]
    ptol = np.array([ctol[c] for c in used])
    out_curves, ends, piece_of, g2 = _split_at_points(pts, ptol, out_curves, ends)
    alias = [(raw[k], uid[rep[k]]) for k in keep]
    src = np.array([uid[k] for k in corder], np.int64)[piece_of]
    return Complex(pts, out_curves, ends, side[src, 0].copy(), side[src, 1].copy(),
                   src, [raw[k] for k in uniq], alias, max(gap, g2))


def _wire_order(faces, emap, rep, uniq, curves=None, fr=None, margin=None):
    """The unique edges (their representatives in ``uniq``) in the order ``BRepTools_WireExplorer``
    meets them, face by face, outer wire first (``BRepTools::OuterWire``'s, see
    :func:`_outer_wire`); those it does not reach after, in map order."""
    order, seen = [], set()
    for f in faces:
        wires = subshapes(f, TopAbs_WIRE)
        outer = None if curves is None else _outer_wire(f, wires, emap, curves, fr, margin)
        if outer is None:
            outer = BRepTools.OuterWire_s(f)
        for w in [outer] + [w for w in wires if not w.IsSame(outer)]:
            if w.NbChildren() == 1:  # one edge (a hole's circle): no need to walk it
                edges = [TopoDS_Iterator(w).Value()]
            else:
                edges, exp = [], BRepTools_WireExplorer(w, f)
                while exp.More():
                    edges.append(exp.Current())
                    exp.Next()
            for e in edges:
                k = rep.get(emap.FindIndex(e) - 1)
                if k is not None and k not in seen:
                    seen.add(k)
                    order.append(k)
    return order + [k for k in uniq if k not in seen]


def _outer_wire(face, wires, emap, curves, fr, margin):
    """The wire that bounds the others, from the exact curves, where that is certain, else
    ``None`` (then ``BRepTools::OuterWire`` decides, which bounds every edge's pcurve: 0.5 s on a
    face with 6,400 holes).

    The outer wire only sets the order the curves are numbered in (the outer loop first, as a
    sketch is drawn), never a side or a region: those come from each edge's orientation in its
    face. So this need not be OCC's pick, only the same on every run: the wire whose box contains
    every other wire's box strictly (by ``margin`` on all four sides). The boxes are in the
    plane's own (u, v) frame: the arc's box for the candidate, each other wire's curves' full
    conic (or segment) box. It is OCC's pick too wherever the pcurves are lines and conics (OCC
    takes the explorer's first wire, then any later one whose (u, v) box contains the current
    one's); a STEP file may store a conic edge's pcurve as a rational spline, which OCC boxes by
    its poles, and may then pick another wire (the curves are numbered in another order; the
    mesh is as right). Faces with curves other than lines and conics: ``None``.

    Measured on the 6,400-hole plate: asking OCC for each edge's pcurve type, to be OCC's pick
    there too, cost 0.44 s of the 0.73 s this took (``BRep_Tool::CurveOnSurface`` projects the
    3D curve anew on every call on a plane)."""
    if len(wires) == 1:
        return wires[0]
    pos = BRepAdaptor_Surface(face, False).Plane().Position()
    X, Y, L = (_xyz(q) for q in (pos.XDirection(), pos.YDirection(), pos.Location()))
    A = np.array([[fr.xdir @ X, fr.ydir @ X], [fr.xdir @ Y, fr.ydir @ Y]])
    b = np.array([(fr.origin - L) @ X, (fr.origin - L) @ Y])
    wid, seg, con = [], [], []  # per curve: its wire, and (wire, ends) / (wire, conic) records
    for i, w in enumerate(wires):
        ex, n = TopExp_Explorer(w, TopAbs_EDGE), 0
        while ex.More():
            edge = ex.Current()
            c = curves.get(emap.FindIndex(edge) - 1)
            ex.Next()
            if c is None:
                continue
            n += 1
            if isinstance(c, Line):
                seg.append((i, *c.start, *c.end))
            elif isinstance(c, (CircleArc, EllipseArc)) and type(c).point is PackedCurve.point:
                con.append((i, *c.center, *c.u, *c.v, c.t0, c.t1))
            else:
                return None
        if not n:
            return None
    whole, exact, owner = [], [], []
    if seg:
        d = np.array(seg)
        p, q = d[:, 1:3] @ A.T + b, d[:, 3:5] @ A.T + b
        box = np.concatenate([np.minimum(p, q), np.maximum(p, q)], axis=1)
        whole.append(box)
        exact.append(box)
        owner.append(d[:, 0])
    if con:
        d = np.array(con)
        c, u, v = d[:, 1:3] @ A.T + b, d[:, 3:5] @ A.T, d[:, 5:7] @ A.T
        rx, ry = np.hypot(u[:, 0], v[:, 0]), np.hypot(u[:, 1], v[:, 1])  # the full conic's half-extents
        whole.append(np.stack([c[:, 0] - rx, c[:, 1] - ry, c[:, 0] + rx, c[:, 1] + ry], axis=1))
        exact.append(conic_bboxes(c, u, v, d[:, 7], d[:, 8]))
        owner.append(d[:, 0])
    whole, exact, owner = np.concatenate(whole), np.concatenate(exact), np.concatenate(owner).astype(np.int64)
    nw = len(wires)
    lo, arc_lo = np.full((nw, 2), np.inf), np.full((nw, 2), np.inf)
    hi, arc_hi = np.full((nw, 2), -np.inf), np.full((nw, 2), -np.inf)
    np.minimum.at(lo, owner, whole[:, :2])
    np.maximum.at(hi, owner, whole[:, 2:])
    np.minimum.at(arc_lo, owner, exact[:, :2])
    np.maximum.at(arc_hi, owner, exact[:, 2:])
    o = int(np.argmax(np.prod(arc_hi - arc_lo, axis=1)))
    others = np.arange(nw) != o
    inside = bool(((lo[others] >= arc_lo[o] + margin) & (hi[others] <= arc_hi[o] - margin)).all())
    return wires[o] if inside else None


def _split_at_points(pts, ptol, curves, ends):
    """Curves cut wherever a point lies on them away from their ends (within the point's vertex
    tolerance): OCC accepts a face whose hole touches its outer wire at one point without
    splitting the outer edge there, but in a curve complex curves meet only at their ends.
    Returns ``(curves, ends, piece_of (nc',), gap)``: ``piece_of`` the input curve of each piece,
    ``gap`` how far a point is from the curve it cuts (lines go through it exactly)."""
    import shapely

    from ..prcc.validate import closest_to_point

    fill_bboxes(curves)  # the arcs' boxes in bulk (kept: the complex asks for them again)
    is_line = np.array([isinstance(c, Line) for c in curves], dtype=bool)
    box = np.empty((len(curves), 4))
    pa, pb = pts[ends[is_line, 0]], pts[ends[is_line, 1]]
    box[is_line] = np.concatenate([np.minimum(pa, pb), np.maximum(pa, pb)], axis=1)
    box[~is_line] = np.array([c.bbox() for c, y in zip(curves, is_line) if not y], np.float64).reshape(-1, 4)
    pad = float(ptol.max(initial=0.0))
    tree = shapely.STRtree(shapely.points(pts))
    ci, pi = tree.query(shapely.box(box[:, 0] - pad, box[:, 1] - pad, box[:, 2] + pad, box[:, 3] + pad))
    cuts, gap = {}, 0.0
    for c, p in zip(ci.tolist(), pi.tolist()):
        crv = curves[c]
        if p in ends[c]:
            continue
        if isinstance(crv, Line):
            a, b = pts[ends[c, 0]], pts[ends[c, 1]]
            d = b - a
            t = float(np.clip((pts[p] - a) @ d / (d @ d), 0.0, 1.0))
            dist = float(np.hypot(*(a + t * d - pts[p])))
            t = crv.t0 + t * (crv.t1 - crv.t0)
        else:
            dist, t = closest_to_point(crv, crv.t0, crv.t1, pts[p])
        span = crv.t1 - crv.t0
        if dist <= ptol[p] and crv.t0 + 1e-9 * span < t < crv.t1 - 1e-9 * span:
            cuts.setdefault(c, []).append((t, p))
            if not isinstance(crv, Line):
                gap = max(gap, dist)
    if not cuts:
        return curves, ends, np.arange(len(curves)), 0.0
    out, oends, piece_of = [], [], []
    for c, crv in enumerate(curves):
        ts = sorted(cuts.get(c, []))
        par = [crv.t0] + [t for t, _ in ts] + [crv.t1]
        ids = [int(ends[c, 0])] + [p for _, p in ts] + [int(ends[c, 1])]
        for k in range(len(par) - 1):
            a, b = ids[k], ids[k + 1]
            out.append(Line(pts[a], pts[b]) if isinstance(crv, Line) else
                       (crv if len(par) == 2 else crv.sub(par[k], par[k + 1])))
            oends.append((a, b))
            piece_of.append(c)
    return out, np.array(oends, np.int64), np.array(piece_of, np.int64), gap


def _curve_ends(curves):
    """``(n, 2, 2)``: each curve's ``point(t0)``, ``point(t1)``; packed curves and lines in bulk
    (:func:`~cad_cornerlop.prcc.validate.endpoints`, the same numbers), the others one by one."""
    from ..prcc.validate import endpoints
    from ..curves._many import packable

    is_line = np.array([isinstance(c, Line) for c in curves], dtype=bool)
    bulk = is_line | packable(curves)
    out = np.empty((len(curves), 2, 2))
    sel = np.flatnonzero(bulk)
    out[sel] = endpoints([curves[c] for c in sel.tolist()], is_line[sel])
    for c in np.flatnonzero(~bulk).tolist():
        out[c] = curves[c].point(curves[c].t0), curves[c].point(curves[c].t1)
    return out


def _placed_as_ends(pts, members, corder, curves):
    """Set ``pts[i]`` where :func:`_place_point` would take it as it is (the vertex and the ends
    of its curves agree to rounding: almost always), in bulk; returns the others' indices.

    Only a vertex's own curve ends are read, and :func:`_place_point` moves none but those, so
    the bulk ends taken before any vertex is placed are the ones it would see."""
    pos = {k: j for j, k in enumerate(corder)}
    nm = np.array([len(m) for m in members], np.int64)
    if not len(nm) or not nm.min() > 0:
        return range(len(members))
    flat = [(pos[k], e, 0 if isinstance(curves[k], Line) else 1) for mem in members for k, e in mem]
    j, e, rigid = (np.array(x, np.int64) for x in zip(*flat))
    ends = _curve_ends([curves[k] for k in corder])[j, e]
    first = np.cumsum(nm) - nm
    owner = np.repeat(np.arange(len(nm)), nm)
    v = pts[owner]
    scale = np.maximum.reduceat(np.abs(ends).max(axis=1), first) + np.abs(pts).max(axis=1) + 1e-300
    spread = np.maximum(np.maximum.reduceat(np.abs(ends - v).max(axis=1), first),
                        np.maximum.reduceat(np.abs(ends - ends[first][owner]).max(axis=1), first))
    same = spread <= 8 * np.finfo(float).eps * scale
    # the first end that cannot move (not a line), else the vertex itself
    key = np.where(rigid == 1, np.arange(len(j)), len(j))
    pick = np.minimum.reduceat(key, first)
    take = same & (pick < len(j))
    pts[take] = ends[pick[take]]
    return np.flatnonzero(~same).tolist()


def _place_point(v, members, curves):
    """The point of a vertex where the curves ``members`` (``(k, end)``) end: OCC's vertex ``v``
    or one of the curve ends, whichever lies nearest to all of the curves (measured to the
    curves, not to their ends: a line as the straight line through its OCC ends). Each arc,
    ellipse or spline has its end parameter moved to the foot of the point on it (``curves`` is
    updated), so the point is on every curve that it can be on; lines are rebuilt through it
    afterwards. Where the vertex and the ends agree to rounding (almost always) the first curve
    end that cannot move (else the vertex) is taken as it is."""
    ends = np.array([curves[k].point(curves[k].t1 if e else curves[k].t0) for k, e in members])
    scale = float(np.abs(ends).max()) + float(np.abs(v).max()) + 1e-300
    spread = max(float(np.abs(ends - v).max()), float(np.abs(ends - ends[0]).max()))
    rigid = [j for j, (k, _) in enumerate(members) if not isinstance(curves[k], Line)]
    if spread <= 8 * np.finfo(float).eps * scale:
        return ends[rigid[0]] if rigid else v
    best = None
    for p in (v, *ends):
        feet = [_foot(curves[k], e, p) for k, e in members]
        cost = max(d for d, _ in feet)
        if best is None or cost < best[0]:
            best = (cost, p, feet)
    _, p, feet = best
    for j in rigid:
        (k, e), t = members[j], feet[j][1]
        crv = curves[k]
        # a foot that moves the end by more than the ends disagree is another branch of the
        # curve (next to a cusp the curve doubles back): the end then stays where it is
        if t != (crv.t1 if e else crv.t0) and float(np.abs(crv.point(t) - ends[j]).max()) <= 2.0 * spread:
            curves[k] = crv.sub(crv.t0, t) if e else crv.sub(t, crv.t1)
    return p


def _foot(curve, end, p):
    """``(distance, t)``: the parameter near the curve's ``end`` (0: t0, 1: t1) nearest ``p``."""
    from ..prcc.validate import closest_to_point

    t_end = curve.t1 if end else curve.t0
    span = curve.t1 - curve.t0
    if isinstance(curve, Line):  # the distance to the straight line; lines are rebuilt, not moved
        a, b = curve.start, curve.end
        d = b - a
        return abs(float(d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0]))) / float(np.hypot(*d)), t_end
    if isinstance(curve, CircleArc):  # P = c + u cos t + v sin t, |u| = |v| = r, u perpendicular to v
        q = p - curve.center
        t = math.atan2(q @ curve.v, q @ curve.u)
        t = t_end + math.remainder(t - t_end, 2 * math.pi)
    else:
        lo, hi = (t_end - 0.01 * span, t_end) if end else (t_end, t_end + 0.01 * span)
        if isinstance(curve, Nurbs):  # not past the knot domain
            lo, hi = max(lo, curve.knots[curve.degree]), min(hi, curve.knots[-curve.degree - 1])
        t = closest_to_point(curve, lo, hi, p)[1]
    if not (curve.t0 < t if end else t < curve.t1):  # the piece would vanish: keep the end
        t = t_end
    return float(np.hypot(*(curve.point(t) - p))), float(t)


def _vertex_clusters(vmap, fr, floor):
    """``(cluster (nv,), tolerance (nc,), xy (nc, 2))``: vertices within the larger of their
    tolerances (and ``floor``) of each other form one cluster (union-find over k-d tree pairs)."""
    from scipy.spatial import cKDTree

    nv = vmap.Size()
    raw = []
    for i in range(nv):
        v = TopoDS.Vertex_s(vmap.FindKey(i + 1))
        p = BRep_Tool.Pnt_s(v)
        raw.append((p.X(), p.Y(), p.Z(), max(BRep_Tool.Tolerance_s(v), floor)))
    raw = np.array(raw, np.float64).reshape(-1, 4)
    xy, tol = fr.points(raw[:, :3]), raw[:, 3].copy()  # projected in bulk, the same numbers
    parent = np.arange(nv)

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if nv > 1:
        for i, j in cKDTree(xy).query_pairs(float(tol.max()), output_type="ndarray"):
            if np.hypot(*(xy[i] - xy[j])) <= max(tol[i], tol[j]):
                ri, rj = find(i), find(j)
                parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([find(i) for i in range(nv)], np.int64)
    ctol = np.zeros(nv)
    np.maximum.at(ctol, roots, tol)
    return roots, ctol, xy


def _end_vertices(edge, vmap, k, ad=None):
    """Indices (into ``vmap``) of the vertices at the edge's first and last parameter (``ad``:
    the edge's ``BRepAdaptor_Curve`` if made already)."""
    vf, vl = TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)
    if not vf.IsNull() and vf.IsSame(vl):  # a closed edge (a circle): one vertex at both ends,
        i = vmap.FindIndex(vf) - 1  # whatever the parameters (with the one-edge wires of
        return i, i  # _wire_order: face_curves 0.54 -> 0.48 s on 6,400 holes)
    ad = BRepAdaptor_Curve(edge) if ad is None else ad
    a, b = ad.FirstParameter(), ad.LastParameter()
    found = []
    it = TopExp_Explorer(edge, TopAbs_VERTEX)
    while it.More():
        v = TopoDS.Vertex_s(it.Current())
        it.Next()
        try:
            t = BRep_Tool.Parameter_s(v, edge)
        except Exception:  # no parameter stored: place it by distance to the ends
            p = _xyz(BRep_Tool.Pnt_s(v))
            da = np.linalg.norm(p - _xyz(ad.Value(a)))
            db = np.linalg.norm(p - _xyz(ad.Value(b)))
            t = a if da <= db else b
        found.append((t, vmap.FindIndex(v) - 1))
    if not found:
        raise CADError(f"OCC edge {k} has no vertices (an infinite or unbounded curve)")
    first = min(found, key=lambda x: abs(x[0] - a))[1]
    last = min(found, key=lambda x: abs(x[0] - b))[1]
    return first, last


def _coincident(raw, keep, curves, vend, ctol):
    """``(rep, along)``: ``rep[k]`` the smallest edge index geometrically coincident with edge
    ``k``, ``along[k]`` whether ``k``'s parameter runs the same way as ``rep[k]``'s.

    Candidates share both end vertices (as clusters); they coincide when every sample point of
    each lies on the other within the vertices' tolerance, measured on the edge itself
    (``BRepExtrema_DistShapeShape`` respects the edge's parameter range: the two halves of a
    split circle are different edges).
    """
    rep, along = {k: k for k in keep}, {k: True for k in keep}
    groups = {}
    for k in keep:
        groups.setdefault(frozenset(vend[k]), []).append(k)
    for ks in groups.values():
        for a_, k in enumerate(ks):
            if rep[k] != k:
                continue
            for j in ks[a_ + 1:]:
                if rep[j] != j:
                    continue
                tol = max(ctol[c] for c in vend[k] + vend[j])
                if _same_edge(raw[k], raw[j], tol):
                    rep[j] = k
                    along[j] = _runs_along(curves[j], curves[k], vend[j], vend[k])
    return rep, along


def _runs_along(c, r, ce, re_):
    """Whether curve ``c`` (end clusters ``ce``) runs the same way as the coincident ``r``."""
    if ce[0] != ce[1]:
        return ce == re_
    from ..prcc.validate import closest_to_point

    s = [closest_to_point(r, r.t0, r.t1, c.point(c.t0 + f * (c.t1 - c.t0)))[1] for f in (0.25, 0.5)]
    return s[0] < s[1]


def _distance_to_edge(p, edge):
    """Distance from the 3D point ``p`` (gp_Pnt) to the edge, on the edge's own parameter range."""
    d = BRepExtrema_DistShapeShape(BRepBuilderAPI_MakeVertex(p).Vertex(), edge)
    return d.Value() if d.IsDone() else np.inf


def _same_edge(ea, eb, tol, fractions=(0.125, 0.375, 0.5, 0.625, 0.875)):
    """Whether two OCC edges coincide: interior sample points of each lie on the other within tol."""
    for e, other in ((ea, eb), (eb, ea)):
        ad = BRepAdaptor_Curve(e)
        a, b = ad.FirstParameter(), ad.LastParameter()
        for s in fractions:
            if not _distance_to_edge(ad.Value(a + s * (b - a)), other) <= tol:
                return False
    return True


# ---------------------------------------------------------------------------------------------
# the complex against the CAD model


#: Relative agreement required between the complex's exact area of a face and OCC's.
AREA_RTOL = 1e-9

#: OCC's adaptive area (``SurfaceProperties`` to 1e-12) is relative to the terms it sums, each
#: of the order of the model's size times an edge's length, not to the face's area: a sliver of
#: 5.4e-6 in a sketch 5 across came out 1.15e-14 off its exact area (2e-9 of it). The agreement
#: required also allows this times the model size times the face's boundary length.
OCC_AREA_EPS = 1e-12


class FaceCheck(NamedTuple):
    """One face of :func:`check_against_occ`: OCC's figures and the complex's."""

    occ_area: float
    area: float
    occ_length: float
    length: float


def face_measures(face, adaptive=True):
    """``(area, boundary length)`` of an OCC face: the area by ``GProp`` (``adaptive``: to a
    relative error of 1e-12; else its default Gauss points, 1e-13 from that on a plate of 6,400
    circular holes at 1/7 of the time, but 2e-6 off on rational splines), the length by
    ``GCPnts_AbscissaPoint`` on each edge the face holds (an edge held twice, a slit, counts
    twice; ``GProp``'s fixed-point length is 0.4% off on an ellipse).

    The area is taken of OCC's copy of the face (``BRepBuilderAPI_Copy``: the same geometry;
    OCC's quick area of it was the same to the last bit on all 123 faces of the test corpus and
    on the 6,400-hole plate). A planar face's edges need not store their curves in the plane's
    (u, v), and then ``GProp`` projects each edge's 3D curve anew, more than once; the copy
    stores them. On the face with 6,400 holes: copy 0.38 s + area 0.09 s, against 0.95 s for
    the area of the face itself."""
    return _gprop_area(_area_copy(face), adaptive), _boundary_length(face)


def _area_copy(face):
    """OCC's copy of ``face``, whose edges store their (u, v) curves (see :func:`face_measures`)."""
    return TopoDS.Face_s(BRepBuilderAPI_Copy(face, True, False).Shape())


def _centred(face):
    """A copy of ``face`` moved so that its bounding box's centre is at the origin: OCC
    integrates about its origin, and 1e7 away a disk's area came out 5e-9 relative off
    (0.2827433402 for 0.2827433388)."""
    b = _bbox(face)
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(*map(float, -0.5 * (b[:3] + b[3:]))))
    return TopoDS.Face_s(BRepBuilderAPI_Transform(face, move, True).Shape())


def _gprop_area(face, adaptive):
    props = GProp_GProps()
    if adaptive:
        BRepGProp.SurfaceProperties_s(face, props, 1e-12)
    else:
        BRepGProp.SurfaceProperties_s(face, props)
    return abs(props.Mass())


def _boundary_length(face):
    total = 0.0
    ex = TopExp_Explorer(face, TopAbs_EDGE)
    while ex.More():
        e = TopoDS.Edge_s(ex.Current())
        ex.Next()
        if not BRep_Tool.Degenerated_s(e):
            total += GCPnts_AbscissaPoint.Length_s(BRepAdaptor_Curve(e), 1e-12)
    return total


def check_against_occ(curves, left, right, faces, origin, gap):
    """Each face's area and boundary length from the exact 2D curves of the complex (Green's
    theorem on the curves, with the face on their left or right) against OCC's own figures.

    The area must agree to ``AREA_RTOL`` relative, plus what the merged vertex gaps can account
    for (``gap`` times the boundary length); the length to 1e-6 relative (OCC integrates it with
    fixed Gauss points).  This sees what a check of the mesh against the complex cannot: a hole
    lost or meshed as material, an edge counted twice or dropped, a side taken for the other.

    Returns
    -------
    list of :class:`FaceCheck`, one per face.

    Raises
    ------
    CADError
        Naming the face and both figures, on a mismatch.
    """
    from ..curves.measure import region_measures

    area, length = region_measures(curves, left, right, len(faces), origin)
    size = None  # the model's, for OCC's rounding: only once a face needs the adaptive figure
    out = []
    for fi, f in enumerate(faces):
        copy, occ_len = _area_copy(f), _boundary_length(f)  # once, for both areas below
        occ_area = _gprop_area(copy, adaptive=False)
        slack = AREA_RTOL * occ_area + 4.0 * gap * occ_len
        if not abs(area[fi] - occ_area) <= slack:  # OCC's quick figure may be the one that is off
            size = model_size(faces) if size is None else size
            occ_area = _gprop_area(_area_copy(_centred(f)), adaptive=True)
            slack = AREA_RTOL * occ_area + 4.0 * gap * occ_len + OCC_AREA_EPS * size * occ_len
        out.append(FaceCheck(occ_area, float(area[fi]), occ_len, float(length[fi])))
        if not abs(area[fi] - occ_area) <= slack:
            raise CADError(
                f"face {fi}: the curves read from it enclose an area of {area[fi]:.10g}, but OCC "
                f"gives {occ_area:.10g} (difference {area[fi] - occ_area:.3g}): an edge of the "
                "face was lost, counted twice or put on the wrong side; the face is not meshed")
        if not abs(length[fi] - occ_len) <= 1e-6 * occ_len + 4.0 * gap:
            raise CADError(
                f"face {fi}: the curves read from it have a boundary length of {length[fi]:.10g}, "
                f"but OCC gives {occ_len:.10g}: an edge of the face was lost or counted twice")
    return out


# ---------------------------------------------------------------------------------------------
# user selections -> source / region ids


class EdgeIndex:
    """Source ids of OCC edges: ``IsSame`` through one ``TopTools_IndexedMapOfShape`` (hashing, so
    a selection of all 6,400 edges of a plate costs one look-up each), else geometric coincidence
    with an edge of the sketch (same end points within ``tol``, found through a k-d tree of the
    end points, and :func:`_same_edge` on the edges' own ranges)."""

    def __init__(self, alias, tol):
        self.map, self.ids, self.tol = TopTools_IndexedMapOfShape(), [], tol
        for e, i in alias:
            k = self.map.FindIndex(e)
            if k == 0:
                self.map.Add(e)
                self.ids.append({i})
            else:
                self.ids[k - 1].add(i)  # an input edge split into several pieces
        self._tree = None

    def __call__(self, shapes):
        """Source ids of the edges of ``shapes``, in order (several for a split edge); -1 if none."""
        out = []
        for shape in shapes:
            for e in subshapes(shape, TopAbs_EDGE):
                if BRep_Tool.Degenerated_s(e):
                    continue
                k = self.map.FindIndex(e)
                out.extend(sorted(self.ids[k - 1]) if k else [self._geometric(e)])
        return out

    def _geometric(self, e):
        from scipy.spatial import cKDTree

        if self._tree is None:
            keys = [TopoDS.Edge_s(self.map.FindKey(k)) for k in range(1, self.map.Size() + 1)]
            self._keys = keys
            self._tree = cKDTree(np.array([_xyz(BRep_Tool.Pnt_s(_vertices(k)[0])) for k in keys]))
        pa = [_xyz(BRep_Tool.Pnt_s(v)) for v in _vertices(e)]
        for p in pa:  # either end of e may be the candidate's first vertex
            for j in self._tree.query_ball_point(p, self.tol):
                g = self._keys[j]
                if _close_ends(g, e, self.tol) and _same_edge(g, e, self.tol):
                    return min(self.ids[j])
        return -1


def _close_ends(ea, eb, tol):
    pa = [_xyz(BRep_Tool.Pnt_s(v)) for v in _vertices(ea)]
    pb = [_xyz(BRep_Tool.Pnt_s(v)) for v in _vertices(eb)]
    d1 = max(np.linalg.norm(pa[0] - pb[0]), np.linalg.norm(pa[1] - pb[1]))
    d2 = max(np.linalg.norm(pa[0] - pb[1]), np.linalg.norm(pa[1] - pb[0]))
    return min(d1, d2) <= tol


def match_edges(shapes, alias, frame, tol):
    """Source ids of the edges of ``shapes`` (see :class:`EdgeIndex`); ``-1`` if none."""
    return EdgeIndex(alias, tol)(shapes)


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
