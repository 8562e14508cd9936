"""The CAD adapter: CadQuery / build123d / OCC sketches to exact 2D curves, checked against OCC itself.

The reference for every curve is OCC's own evaluation of the same edge (``BRepAdaptor_Curve.Value``
and ``.D1``) mapped to the sketch frame by the plane returned in ``CadInfo`` - independent of the
curve classes' evaluators.
"""

import math

import numpy as np
import pytest

import cadquery as cq
import build123d as bd

from OCP.BRepAdaptor import BRepAdaptor_Curve  # noqa: E402
from OCP.BRepBuilderAPI import (  # noqa: E402
    BRepBuilderAPI_MakeEdge,
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakeWire,
)
from OCP.Geom import Geom_BezierCurve  # noqa: E402
from OCP.gp import gp_Pnt, gp_Vec  # noqa: E402
from OCP.TColgp import TColgp_Array1OfPnt  # noqa: E402
from OCP.TopAbs import TopAbs_EDGE, TopAbs_REVERSED  # noqa: E402
from OCP.TopExp import TopExp_Explorer  # noqa: E402

import cad_cornerlop as cl  # noqa: E402
from cad_cornerlop.cad import CadInfo, from_cad, read_cad_file  # noqa: E402
from cad_cornerlop.cad import occ  # noqa: E402
from cad_cornerlop.errors import CADError  # noqa: E402

import shapes  # noqa: E402  (tests/shapes.py)

# ---------------------------------------------------------------------------------------------
# helpers: OCC's evaluation of an edge, in the frame of CadInfo.plane


def _to2d(info, p):
    o, x, y = info.plane
    q = np.array([p.X(), p.Y(), p.Z()]) - o
    return np.array([q @ x, q @ y])


def _vec2d(info, v):
    _, x, y = info.plane
    q = np.array([v.X(), v.Y(), v.Z()])
    return np.array([q @ x, q @ y])


def _occ_params(edge, curve, n=41):
    """OCC parameters of ``edge`` and the matching parameters of ``curve`` (lines run over [0, 1])."""
    ad = BRepAdaptor_Curve(edge)
    a, b = ad.FirstParameter(), ad.LastParameter()
    s = np.linspace(0.0, 1.0, n)
    ts = a + s * (b - a)
    if type(curve).__name__ == "Line":
        return ts, s
    return ts, ts


def _assert_matches_occ(info, edge, curve, *, tangent=True, rtol=1e-12):
    """Points (and tangents) of ``curve`` equal OCC's evaluation of ``edge`` to ``rtol`` of the size."""
    ad = BRepAdaptor_Curve(edge)
    ts, cs = _occ_params(edge, curve)
    ref = np.array([_to2d(info, ad.Value(t)) for t in ts])
    got = np.asarray(curve.point(cs))
    scale = max(1.0, float(np.abs(ref).max()))
    np.testing.assert_allclose(got, ref, rtol=0, atol=rtol * scale)
    if tangent:
        p, v = gp_Pnt(), gp_Vec()
        dref = []
        for t in ts:
            ad.D1(t, p, v)
            dref.append(_vec2d(info, v))
        dref = np.array(dref)
        if type(curve).__name__ == "Line":
            dref = dref * (ad.LastParameter() - ad.FirstParameter())
        dscale = max(1.0, float(np.abs(dref).max()))
        np.testing.assert_allclose(np.asarray(curve.tangent(cs)), dref, rtol=0, atol=1e-10 * dscale)


def _all_edges_match(obj, **kw):
    """from_cad(obj), and every unique edge's curve checked against OCC; returns (prcc, info, curves)."""
    fr = occ._Frame
    prcc, info = from_cad(obj, **kw)
    curves = [occ.edge_curve(e, fr(info.plane)) for e in info.edges]
    for e, c in zip(info.edges, curves):
        _assert_matches_occ(info, e, c)
    return prcc, info, curves


def _kinds(curves):
    return sorted({type(c).__name__ for c in curves})


def _region_areas(prcc):
    """Signed area of each region from the complex's exact curves and sides (positive when the
    sides are right); compared below with OCC's own face areas."""
    from cad_cornerlop.curves.measure import region_measures

    return region_measures(prcc.curves, prcc.left, prcc.right, len(prcc.region_names))[0]


# ---------------------------------------------------------------------------------------------
# every kind of edge, exactly


def test_lines_and_fillet_arcs_match_occ():
    s = cq.Sketch().rect(4, 2).vertices().fillet(0.3)
    _, info, curves = _all_edges_match(s)
    assert _kinds(curves) == ["CircleArc", "Line"]
    assert len(info.edges) == 8 and len(info.faces) == 1


def test_arc_circle_slot_match_occ():
    arc = cq.Sketch().segment((0, 0), (2, 0)).arc((2, 0), (2.5, 0.5), (2, 1)).segment((0, 1)).close().assemble()
    slot = cq.Sketch().push([(5, 0)]).slot(2, 0.6, angle=30)
    disk = cq.Sketch().push([(0, 4)]).circle(0.7)
    for obj in (arc, slot, disk):
        _, _, curves = _all_edges_match(obj)
        assert "CircleArc" in _kinds(curves)


def test_full_circle_is_one_closed_curve():
    _, info, curves = _all_edges_match(cq.Sketch().circle(1.5))
    assert len(curves) == 1
    c = curves[0]
    assert c.t1 - c.t0 == pytest.approx(2 * math.pi, rel=1e-15)
    np.testing.assert_allclose(c.point(c.t0), c.point(c.t1), atol=1e-14)


def test_ellipse_match_occ():
    full = cq.Sketch().ellipse(2.0, 0.7, angle=20)
    part = cq.Workplane().ellipseArc(2, 1, 10, 200).close()
    for obj in (full, part):
        _, _, curves = _all_edges_match(obj)
        assert "EllipseArc" in _kinds(curves)


def test_bezier_match_occ():
    w = cq.Workplane().bezier([(0, 0), (1, 2), (2, 1.5), (3, 0)]).close()
    _, _, curves = _all_edges_match(w)
    assert _kinds(curves) == ["Bezier", "Line"] and len(curves) == 2


def test_rational_bezier_match_occ():
    poles = TColgp_Array1OfPnt(1, 3)
    for i, (x, y) in enumerate([(0, 0), (1, 1), (2, 0)], start=1):
        poles.SetValue(i, gp_Pnt(x, y, 0))
    from OCP.TColStd import TColStd_Array1OfReal

    w = TColStd_Array1OfReal(1, 3)
    for i, wi in enumerate([1.0, 0.4, 1.0], start=1):
        w.SetValue(i, wi)
    bz = Geom_BezierCurve(poles, w)
    e1 = BRepBuilderAPI_MakeEdge(bz).Edge()
    e2 = BRepBuilderAPI_MakeEdge(gp_Pnt(2, 0, 0), gp_Pnt(0, 0, 0)).Edge()
    face = BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(e1, e2).Wire()).Face()
    _, _, curves = _all_edges_match(face)
    assert _kinds(curves) == ["Bezier", "Line"]
    assert next(c for c in curves if type(c).__name__ == "Bezier").rational


def test_bspline_match_occ():
    open_ = cq.Workplane().spline([(0, 0), (1, 1), (2, 0.5), (3, 0)]).close()
    periodic = cq.Workplane().spline([(0, 0), (1, 1), (2, 0), (1, -1.5)], periodic=True).close()
    for obj in (open_, periodic):
        _, _, curves = _all_edges_match(obj)
        assert "Nurbs" in _kinds(curves)  # exact, not the PyCurve fallback


def test_offset_curve_through_pycurve():
    _, info, curves = _all_edges_match(shapes.offset_face())
    py = [c for c in curves if type(c).__name__ == "PyCurve"]
    assert len(py) == 1
    c = py[0]
    # the total-variation bound is >= the turning of the tangent sampled much finer
    ts = np.linspace(c.t0, c.t1, 20001)
    d = np.asarray(c.tangent(ts))
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    assert c.total_variation() >= np.abs(np.diff(ang)).sum()


# ---------------------------------------------------------------------------------------------
# planes, orientation, loops


def test_tilted_plane_outer_ccw_with_hole():
    normal = np.array([1.0, -2.0, 2.0]) / 3.0
    plane = cq.Plane(origin=(1, 2, 3), xDir=(2, 1, 0), normal=tuple(normal))
    w = cq.Workplane(plane).rect(3, 2).circle(0.5)
    prcc, info = from_cad(w)
    o, x, y = info.plane
    np.testing.assert_allclose(np.cross(x, y), normal, atol=1e-14)  # the face normal (+z of the sketch)
    assert len(info.faces) == 1 and len(prcc.curves) == 5
    # the rectangle has the face on its left (counter-clockwise), the circle on its right
    assert _region_areas(prcc)[0] == pytest.approx(6.0 - math.pi * 0.25, rel=1e-12)
    # the nested circle became a hole of a valid face (a one-curve loop has no traversal direction)
    from OCP.BRepCheck import BRepCheck_Analyzer

    assert BRepCheck_Analyzer(info.faces[0]).IsValid()
    assert occ._area(info.faces[0]) == pytest.approx(6.0 - math.pi * 0.25, rel=1e-12)
    # 2D points lifted back to 3D are OCC's 3D points
    for e in info.edges:
        c = occ.edge_curve(e, info.plane)
        ad = BRepAdaptor_Curve(e)
        ts, cs = _occ_params(e, c, 9)
        lifted = o + np.asarray(c.point(cs)) @ np.stack([x, y])
        ref = np.array([[ad.Value(t).X(), ad.Value(t).Y(), ad.Value(t).Z()] for t in ts])
        np.testing.assert_allclose(lifted, ref, atol=1e-12 * 5)


def test_sketch_off_the_origin_is_meshed_in_global_coordinates():
    """OCC places a face's plane where its first primitive was (a pushed rectangle: at its
    centre); the mesh frame depends on the plane only: an XY sketch keeps its own coordinates,
    a face facing -Z has y mirrored, and the plane lifts the mesh back onto the face in 3D."""
    sk = cq.Sketch().push([(3.0, 4.0)]).rect(2.0, 1.0).reset().push([(3.2, 4.1)]).circle(0.2, mode="s")
    m = cl.mesh(sk, max_area=0.05)
    np.testing.assert_allclose(m.points.min(0), (2.0, 3.5), atol=1e-12)
    np.testing.assert_allclose(m.points.max(0), (4.0, 4.5), atol=1e-12)
    r = np.hypot(m.points[:, 0] - 3.2, m.points[:, 1] - 4.1)
    assert r.min() >= 0.2 - 1e-12 and np.sum(np.abs(r - 0.2) < 1e-12) >= 8
    bottom = cq.Workplane().center(3.0, 4.0).box(2.0, 1.0, 1.0).faces("<Z").val()
    mb = cl.mesh(bottom, max_area=0.05)
    o, x, y = mb.plane
    np.testing.assert_allclose(np.cross(x, y), (0, 0, -1), atol=1e-14)
    np.testing.assert_allclose(mb.points.min(0), (2.0, -4.5), atol=1e-12)
    np.testing.assert_allclose(mb.points.max(0), (4.0, -3.5), atol=1e-12)
    lifted = o + mb.points @ np.stack([x, y])
    np.testing.assert_allclose(lifted[:, 2], -0.5, atol=1e-12)
    np.testing.assert_allclose(lifted[:, :2].min(0), (2.0, 3.5), atol=1e-12)


def test_explicit_plane_flips_orientation():
    s = cq.Sketch().rect(2, 1)
    prcc, info = from_cad(s, plane=((0, 0, 0), (1, 0, 0), (0, 0, -1)))
    np.testing.assert_allclose(np.cross(*info.plane[1:]), (0, 0, -1), atol=1e-14)
    # y is mirrored, so the edges' orientations are read against the flipped normal: the
    # face's area from the sides is still OCC's, and the face is inside
    assert _region_areas(prcc)[0] == pytest.approx(2.0, rel=1e-12)
    assert prcc.region_at([(0.0, 0.0), (0.0, 0.7)]).tolist() == [0, -1]


def test_reversed_edges_give_connected_loops():
    s = cq.Sketch().rect(4, 2).vertices().fillet(0.3).reset().push([(0.5, 0)]).slot(1.5, 0.4, mode="s")
    prcc, info = from_cad(s)
    face = info.faces[0]
    exp, n_rev = TopExp_Explorer(face, TopAbs_EDGE), 0
    while exp.More():
        n_rev += exp.Current().Orientation() == TopAbs_REVERSED
        exp.Next()
    assert n_rev > 0  # the hole's edges are reversed in the face
    # every curve end is a point shared with the next curve (no open loop), and the sides read
    # off the edge orientations give OCC's area
    deg = np.bincount(prcc.ends.ravel(), minlength=len(prcc.points))
    assert np.all(deg == 2)
    assert _region_areas(prcc)[0] == pytest.approx(occ._area(face), rel=1e-12)
    assert np.all((prcc.left == 0) != (prcc.right == 0))


def test_non_planar_face_refused():
    cyl = cq.Workplane().cylinder(2, 1).faces("not %PLANE")
    with pytest.raises(CADError, match="not planar"):
        from_cad(cyl)


def test_non_coplanar_faces_refused():
    box = cq.Workplane().box(1, 1, 1).faces("<Z or <X")
    with pytest.raises(CADError, match="sketch plane"):
        from_cad(box)


def test_unknown_object_refused():
    with pytest.raises(CADError, match="cannot read a sketch"):
        from_cad(object())
    with pytest.raises(CADError):
        from_cad(cq.Workplane().polyline([(0, 0), (1, 0), (1, 1)]))  # an open wire


# ---------------------------------------------------------------------------------------------
# sharing, merging, overlap


def _two_faces_one_edge():
    """Two unit squares built from OCC edges, the middle edge the SAME TopoDS edge in both."""
    P = [gp_Pnt(x, y, 0) for x, y in [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)]]
    E = lambda a, b: BRepBuilderAPI_MakeEdge(P[a], P[b]).Edge()  # noqa: E731
    mid = E(1, 4)
    w1 = BRepBuilderAPI_MakeWire(E(0, 1), mid, E(4, 5), E(5, 0)).Wire()
    w2 = BRepBuilderAPI_MakeWire(E(1, 2), E(2, 3), E(3, 4), mid).Wire()
    return [BRepBuilderAPI_MakeFace(w).Face() for w in (w1, w2)], mid


def test_shared_edge_one_curve_both_regions():
    faces, mid = _two_faces_one_edge()
    prcc, info = from_cad(faces)
    assert len(info.edges) == 7 and len(info.faces) == 2
    (sid,) = info.edge_ids([cq.Edge(mid)])
    assert len(prcc.curves) == 7
    (k,) = np.flatnonzero(np.asarray(prcc.source) == sid)
    assert sorted((int(prcc.left[k]), int(prcc.right[k]))) == [0, 1]
    assert np.count_nonzero(np.minimum(prcc.left, prcc.right) == -1) == 6


def test_separately_built_squares_merge_edge():
    a = cq.Sketch().push([(0.5, 0.5)]).rect(1, 1)
    b = cq.Sketch().push([(1.5, 0.5)]).rect(1, 1)
    prcc, info = from_cad([a, b])
    assert len(info.edges) == 7 and len(prcc.curves) == 7
    both = np.flatnonzero((prcc.left >= 0) & (prcc.right >= 0))
    assert len(both) == 1
    np.testing.assert_allclose(prcc.curves[both[0]].point(0.5), (1.0, 0.5), atol=1e-14)
    np.testing.assert_allclose(_region_areas(prcc), [1.0, 1.0], rtol=1e-12)


def test_disk_and_plate_with_hole_merge_circle():
    plate = cq.Sketch().rect(4, 4).circle(1, mode="s")
    disk = cq.Sketch().circle(1)
    prcc, info = from_cad([plate, disk])
    assert len(info.faces) == 2 and len(info.edges) == 5
    assert len(prcc.curves) == 5
    inner = np.flatnonzero([type(c).__name__ == "CircleArc" for c in prcc.curves])
    assert len(inner) == 1
    np.testing.assert_allclose(_region_areas(prcc), [16.0 - math.pi, math.pi], rtol=1e-12)
    for k in inner:  # the plate on one side, the disk on the other
        assert sorted((int(prcc.left[k]), int(prcc.right[k]))) == [0, 1]


def test_overlapping_faces_refused():
    a = cq.Sketch().rect(2, 2)
    b = cq.Sketch().push([(1, 1)]).rect(2, 2)
    with pytest.raises(CADError, match="overlap"):
        from_cad([a, b])
    with pytest.raises(CADError, match="overlap"):  # a disk on a plate without a hole
        from_cad([cq.Sketch().rect(4, 4), cq.Sketch().circle(1)])


# ---------------------------------------------------------------------------------------------
# selections -> ids, dispatch, files


def test_edge_ids_from_cadquery_selector():
    s = cq.Sketch().rect(4, 2).vertices().fillet(0.3)
    _, info = from_cad(s.reset())
    ids = info.edge_ids(s.reset().edges(">X"))
    assert len(ids) == 1
    c = occ.edge_curve(info.edges[ids[0]], info.plane)
    np.testing.assert_allclose(np.asarray(c.point(np.array([c.t0, c.t1])))[:, 0], 2.0, atol=1e-14)
    assert info.face_ids(s.reset()) == [0]
    with pytest.raises(CADError, match="not an edge of the sketch"):
        info.edge_ids(cq.Sketch().push([(9, 9)]).rect(1, 1).reset().edges(">X"))


def test_edge_ids_from_build123d_filter_by():
    with bd.BuildSketch() as sk:
        bd.Rectangle(3, 2)
        bd.Circle(0.5, mode=bd.Mode.SUBTRACT)
    prcc, info = from_cad(sk)
    ids = info.edge_ids(sk.sketch.edges().filter_by(bd.Axis.Y))
    assert len(ids) == 2
    xs = sorted(float(occ.edge_curve(info.edges[i], info.plane).point(0.5)[0]) for i in ids)
    np.testing.assert_allclose(xs, [-1.5, 1.5], atol=1e-14)
    assert info.face_ids(sk.sketch.faces()) == [0]
    assert info.face_ids(sk.sketch.faces()[0]) == [0]
    other = bd.Rectangle(1, 1).edges()
    with pytest.raises(CADError, match="not an edge"):
        info.edge_ids(other)


def test_geometric_fallback_for_copied_edges():
    s = cq.Sketch().rect(2, 2)
    _, info = from_cad(s)
    copy = cq.Sketch().rect(2, 2).reset().edges("<X")  # a different OCC edge at the same place
    ids = info.edge_ids(copy)
    c = occ.edge_curve(info.edges[ids[0]], info.plane)
    np.testing.assert_allclose(c.point(0.5), [-1.0, 0.0], atol=1e-14)


def test_dispatch_of_library_objects():
    with bd.BuildSketch() as sk:
        bd.Rectangle(2, 1)
    objs = [
        sk,
        sk.sketch,
        sk.sketch.faces()[0],
        sk.sketch.faces(),
        sk.sketch.wrapped,
        cq.Sketch().rect(2, 1)._faces,
        cq.Sketch().rect(2, 1)._faces.Faces()[0],
        cq.Workplane().rect(2, 1).val(),  # a closed cq.Wire
        cq.Workplane().rect(2, 1),
        cq.Workplane().rect(2, 1).extrude(1).faces(">Z"),
    ]
    for obj in objs:
        _, info = from_cad(obj)
        assert isinstance(info, CadInfo) and len(info.edges) == 4 and len(info.faces) == 1, type(obj)


def test_faces_argument_selects():
    a = cq.Sketch().push([(0.5, 0.5)]).rect(1, 1)
    b = cq.Sketch().push([(3, 0.5)]).rect(1, 1)
    _, info = from_cad([a, b], faces=[1])
    assert len(info.faces) == 1 and len(info.edges) == 4
    with pytest.raises(CADError, match="out of range"):
        from_cad([a, b], faces=[2])


def test_read_cad_files_roundtrip(tmp_path):
    s = cq.Sketch().rect(4, 2).vertices().fillet(0.3)
    face = s._faces.Faces()[0]
    step, brep = tmp_path / "s.step", tmp_path / "s.brep"
    cq.exporters.export(cq.Workplane().add(face), str(step))
    face.exportBrep(str(brep))
    for path in (step, brep):
        shape = read_cad_file(path)
        _, info, curves = _all_edges_match(shape)
        assert len(info.edges) == 8 and _kinds(curves) == ["CircleArc", "Line"]
    with pytest.raises(CADError, match="extension"):
        read_cad_file(_touch(tmp_path / "x.iges"))
    with pytest.raises(CADError, match="does not exist"):
        read_cad_file(tmp_path / "missing.step")


def test_read_svg(tmp_path):
    svg = tmp_path / "r.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">'
                   '<path d="M 1 1 L 9 1 L 9 6 Q 5 9 1 6 Z"/></svg>')
    shape = read_cad_file(svg)
    _, info, curves = _all_edges_match(shape)
    assert len(info.faces) == 1 and len(curves) == 4


def _touch(p):
    p.write_text("")
    return p


def test_read_dxf_loose_lines_become_plate_with_hole(tmp_path):
    import ezdxf
    doc = ezdxf.new()
    msp = doc.modelspace()
    for a, b in [((0, 0), (4, 0)), ((4, 0), (4, 3)), ((4, 3), (0, 3)), ((0, 3), (0, 0))]:
        msp.add_line(a, b)
    msp.add_circle((2, 1.5), 0.5)
    path = tmp_path / "plate.dxf"
    doc.saveas(path)
    _, info, curves = _all_edges_match(read_cad_file(path))
    assert len(info.faces) == 1 and len(info.edges) == 5
    assert occ._area(info.faces[0]) == pytest.approx(12 - math.pi * 0.25, rel=1e-12)


def _loop_edges(pts):
    return [cq.Edge.makeLine(cq.Vector(*pts[i], 0), cq.Vector(*pts[(i + 1) % len(pts)], 0)) for i in range(len(pts))]


def test_loose_edges_of_one_loop_make_its_face_in_any_order():
    """A Workplane holding the loose edges of a closed loop (``rect().edges()``, stress seed
    4000152) is the face they bound, centred where the rectangle is, whatever the edges' order."""
    w, h = 3.5892095265, 1.2729753489
    wp = cq.Workplane().rect(w, h).edges()
    for obj in (wp, wp.vals()[::-1], [wp.vals()[k] for k in (2, 0, 3, 1)]):
        prcc, info = from_cad(obj)
        assert len(info.faces) == 1 and len(prcc.curves) == 4
        assert _region_areas(prcc)[0] == pytest.approx(w * h, rel=1e-12)
        np.testing.assert_allclose(prcc.points.min(axis=0), [-w / 2, -h / 2], atol=1e-12)
    m = cl.mesh(wp)
    assert shapes.mesh_area(m) == pytest.approx(w * h, rel=1e-12)


def test_loose_edges_with_four_ends_at_a_point_are_refused():
    """Two rectangles given as loose edges, each with its own copy of the common side:
    ShapeAnalysis_FreeBounds chains edges in input order and runs on past a wire's start, so B's
    edges first made one self-touching wire round both, meshed as ONE region (their union) - A's
    first, two. Where more than two ends meet the faces are ambiguous: a CADError in any order
    (likewise two loops touching at a corner, which gave a GeometryError)."""
    a = _loop_edges([(0, 0), (2, 0), (2, 1), (0, 1)])
    b = _loop_edges([(2, 0), (4, 0), (4, 1), (2, 1)])
    for edges in (b + a, a + b):  # (B first: one region, silently, before)
        with pytest.raises(CADError, match=r"4 ends of the loose edges meet at \(2, [01], 0\)"):
            from_cad(edges)
    touching = _loop_edges([(0, 0), (2, 1), (2, -1)]) + _loop_edges([(0, 0), (-2, 1), (-2, -1)])
    with pytest.raises(CADError, match=r"4 ends of the loose edges meet at \(0, 0, 0\)"):
        cl.mesh(touching)
    prcc, info = from_cad(a + _loop_edges([(3, 0), (4, 0), (4, 1), (3, 1)]))  # disjoint loops: two faces
    np.testing.assert_allclose(sorted(_region_areas(prcc)), [1.0, 2.0], rtol=1e-12)


def test_t_junction_splits_edge_and_shares_pieces():
    big = cq.Sketch().rect(4, 2)
    small = cq.Sketch().push([(0.5, 1.5)]).rect(1, 1)  # sits on part of big's top edge
    prcc, info = from_cad([big, small])
    assert len(info.edges) == 9 and len(prcc.curves) == 9
    both = [k for k in range(9) if min(prcc.left[k], prcc.right[k]) >= 0]
    assert len(both) == 1  # the touching piece, with big on one side and small on the other
    c = prcc.curves[both[0]]
    np.testing.assert_allclose(np.sort(np.asarray(c.point(np.array([c.t0, c.t1])))[:, 0]), [0.0, 1.0], atol=1e-12)
    top = info.edge_ids(big.reset().edges(">Y"))  # the input edge -> the ids of its three pieces
    assert len(top) == 3 and int(prcc.source[both[0]]) in top
    assert info.face_ids(small.reset()) == [1]


def test_cad_package_imports_no_cad_library():
    import subprocess
    import sys

    code = ("import sys, cad_cornerlop.cad; "
            "bad = [m for m in ('OCP', 'cadquery', 'build123d') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_named_groups_refuse_empty_and_reused_selections():
    # Regressions found by the FEM tests: an empty CadQuery selection gave an empty group
    # silently, and two groups given the same Sketch object (CadQuery narrows its selection in
    # place) silently got the same edges.
    import cadquery as cq
    import pytest

    import cad_cornerlop as cl

    s = cq.Sketch().rect(2, 1)
    with pytest.raises(ValueError, match="holds no edges"):
        cl.mesh(s, boundaries={"x": s.reset().edges("%CIRCLE")})
    with pytest.raises(ValueError, match="same Sketch object"):
        cl.mesh(s, boundaries={"left": s.edges("<X"), "right": s.edges(">X")})
    m = cl.mesh(s, boundaries={"left": s.reset().edges("<X").vals(), "right": s.reset().edges(">X").vals()})
    assert len(m.boundary_groups["left"]) == 1 and len(m.boundary_groups["right"]) == 1
    assert m.boundary_groups["left"][0] != m.boundary_groups["right"][0]


# ---------------------------------------------------------------------------------------------
# issue 13: the curve complex against the CAD model it came from


def test_split_circle_halves_are_two_curves():
    """Two arcs of one circle share both end vertices; merging them (projection onto the whole
    circle) made a hole material. Each half is its own curve, with the plate on one side."""
    s = cq.Sketch().rect(4, 2).push([(-0.5, 0), (0.5, 0)]).circle(0.5, mode="s")
    prcc, info = from_cad(s)
    arcs = [k for k, c in enumerate(prcc.curves) if type(c).__name__ == "CircleArc"]
    assert len(arcs) == 3  # one full circle, one circle split in two at the tangency
    mids = np.array([prcc.curves[k].point(0.5 * (prcc.curves[k].t0 + prcc.curves[k].t1)) for k in arcs])
    assert len(np.unique(np.round(mids, 9), axis=0)) == 3
    assert _region_areas(prcc)[0] == pytest.approx(occ._area(info.faces[0]), rel=1e-12)
    assert info.checks[0].occ_area == pytest.approx(8 - 2 * math.pi * 0.25, rel=1e-12)


def test_wire_with_several_loops_keeps_its_holes():
    """Sketch.fillet on a face with a hole returns one wire holding both loops; the explorer
    that follows connectivity dropped the hole."""
    s = cq.Sketch().rect(2, 2).circle(0.3, mode="s").edges("%LINE").vertices().fillet(0.2)
    prcc, info = from_cad(s)
    hole = [c for c in prcc.curves if type(c).__name__ == "CircleArc" and abs(c.radius - 0.3) < 1e-12]
    assert len(hole) == 1
    assert _region_areas(prcc)[0] == pytest.approx(4 - (4 - math.pi) * 0.04 - math.pi * 0.09, rel=1e-12)
    m = cl.mesh(s, max_area=0.05)
    assert prcc.region_at([(0.0, 0.0)])[0] == -1
    cen = m.points[m.triangles].mean(1)
    assert np.all(np.hypot(*cen.T) > 0.3 - 0.01)  # no triangle in the hole (chords aside)


def test_cross_check_refuses_a_complex_that_disagrees_with_occ():
    """check_against_occ is the guard for a mistake made before the mesh: a curve put on the
    wrong side (here by hand) or lost is a CADError naming the face, never a mesh."""
    s = cq.Sketch().rect(2, 2).circle(0.3, mode="s")
    prcc, info = from_cad(s)
    o = np.zeros(2)
    occ.check_against_occ(prcc.curves, prcc.left, prcc.right, info.faces, o, 0.0)  # as built: fine
    k = next(k for k, c in enumerate(prcc.curves) if type(c).__name__ == "CircleArc")
    left, right = prcc.left.copy(), prcc.right.copy()
    left[k], right[k] = right[k], left[k]  # the hole as material
    with pytest.raises(CADError, match="face 0: the curves read from it enclose an area"):
        occ.check_against_occ(prcc.curves, left, right, info.faces, o, 0.0)
    keep = np.arange(len(prcc.curves)) != k  # the hole lost
    with pytest.raises(CADError, match="face 0"):
        occ.check_against_occ([c for c, kk in zip(prcc.curves, keep) if kk], prcc.left[keep],
                              prcc.right[keep], info.faces, o, 0.0)


def test_verify_checks_region_areas_against_occ():
    """Mesh.verify() compares each region (triangles plus the exact segments to its curves)
    with its OCC face; the control with the two faces' areas swapped must fail."""
    plate = cq.Sketch().rect(4, 4).circle(1, mode="s")
    disk = cq.Sketch().circle(1)
    m = cl.mesh([plate, disk], max_area=0.1)
    rep = m.verify()
    assert rep.checked["cad_area_error"] < 1e-12
    np.testing.assert_allclose(m.prcc.cad_areas, [16 - math.pi, math.pi], rtol=1e-12)
    m.prcc.cad_areas = m.prcc.cad_areas[::-1].copy()
    bad = m.verify(raise_on_error=False)
    assert not bad.ok and any("CAD face" in p for p in bad.problems)


def test_hole_touching_the_outer_edge_at_a_point():
    """OCC accepts a triangular hole whose corner touches the outer wire's edge without
    splitting it; the complex splits the edge at the touching vertex (a zero angle)."""
    outer = cq.Wire.makePolygon([(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0)], close=True)
    hole = cq.Wire.makePolygon([(1, 0, 0), (1.5, 0.8, 0), (0.5, 0.8, 0)], close=True)
    face = cq.Face.makeFromWires(outer, [hole])
    prcc, info = from_cad(face)
    assert len(prcc.curves) == 8  # the bottom side in two
    touch = np.flatnonzero(np.all(np.abs(prcc.points - (1, 0)) < 1e-15, axis=1))
    assert len(touch) == 1 and np.sum(prcc.ends == touch[0]) == 4
    m = cl.mesh(face, max_area=0.05)
    assert m.verify().checked["cad_area_error"] < 1e-12


def test_default_deflection_keeps_area_loss_under_one_percent():
    """The default chordal tolerance (1e-3 of the model size): a disk loses < 1% of its area
    (tau alone: 3.3%); an explicit max_deflection bounds every boundary edge's sagitta."""
    disk = cq.Sketch().circle(1.0)
    loss = lambda m: 1 - shapes.mesh_area(m) / math.pi  # noqa: E731
    assert 0 < loss(cl.mesh(disk)) < 0.01
    assert loss(cl.mesh(disk, max_deflection=math.inf)) > 0.02
    m = cl.mesh(disk, max_deflection=1e-4)
    e = m.points[m.edges]
    chord = np.hypot(*(e[:, 1] - e[:, 0]).T)
    sagitta = 1 - np.sqrt(1 - (chord / 2) ** 2)
    assert sagitta.max() <= 1e-4 * (1 + 1e-9) and sagitta.max() > 0.25e-4
    with pytest.raises(ValueError, match="max_deflection"):
        cl.mesh(disk, max_deflection=-1)
    with pytest.raises(ValueError, match="max_deflection"):
        cl.mesh(disk, max_deflection="0.1")


def test_edge_ids_of_many_holes_by_hashing():
    """Named groups on a plate with 400 holes: every hole edge found once (IsSame by hashing),
    and the control, the outer edges, gives the other ids."""
    s = cq.Sketch().rect(30, 30).rarray(1.4, 1.4, 20, 20).circle(0.3, mode="s")
    prcc, info = from_cad(s)
    holes = info.edge_ids(s.reset().edges("%CIRCLE").vals())
    sides = info.edge_ids(s.reset().edges("%LINE").vals())
    assert len(holes) == 400 and len(sides) == 4 and not set(holes) & set(sides)
    radius = {int(prcc.source[k]): c.radius for k, c in enumerate(prcc.curves) if hasattr(c, "radius")}
    assert set(holes) == set(radius) and set(radius.values()) == {0.3}


def test_a_sketch_without_cadquerys_private_attributes_is_a_cad_error():
    """The adapter reads Sketch._selection / _faces / _edges (CadQuery has no public accessor
    for the faces while a selection is held): a CadQuery that renames them gives a clear error."""
    from cad_cornerlop.cad import cadquery as adapter

    class Sketch:  # what a renamed CadQuery Sketch would look like to the adapter
        pass

    Sketch.__module__ = "cadquery.sketch"
    with pytest.raises(cl.CADError, match="has no _selection / _faces / _edges"):
        adapter.to_shapes(Sketch())


def test_occ_face_area_is_exact_on_a_kinked_spline():
    """``occ._area`` (the ``info`` table, wire nesting, face matching) on a quadratic B-spline
    with a double knot, closed by a line: two parabolic arcs, each 2/3 of its control triangle
    (0.3) inside the triangle (0,0) (1,2) (2,0), so the area is 2 - 0.4 = 1.6 exactly. GProp's
    default Gauss points give 1.604."""
    import cad_corpus

    face = next(c for c in cad_corpus.CASES if c.name == "c3_bspline_c0_knot_acute").build()
    assert occ._area(face) == pytest.approx(1.6, rel=1e-9)


def test_to_prcc_takes_faces_for_cad_input_only(tmp_path):
    """api.to_prcc is the one input -> PRCC dispatch (cli.load calls it): its faces choice on
    a CAD object, a CAD file and, refused, on input without faces."""
    import shapely

    from cad_cornerlop.errors import InputError

    sk = cq.Sketch().push([(-1.5, 0), (1.5, 0)]).rect(1.0, 1.0).reset()  # two separate faces
    both, _ = cl.to_prcc(sk)
    one, info = cl.to_prcc(sk, faces=["largest"])
    assert len(both.region_names) == 2 and len(one.region_names) == 1
    assert info is not None
    path = tmp_path / "two.brep"
    bottom = cq.Workplane().placeSketch(sk).extrude(1).faces("<Z").vals()
    cq.Compound.makeCompound(bottom).exportBrep(str(path))
    assert len(cl.to_prcc(str(path))[0].region_names) == 2
    assert len(cl.to_prcc(str(path), faces=[0])[0].region_names) == 1
    with pytest.raises(InputError, match="faces applies to CAD input"):
        cl.to_prcc(shapely.box(0, 0, 1, 1), faces=[0])
    poly = tmp_path / "sq.poly"
    poly.write_text("4 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 0 1\n4 0\n1 1 2\n2 2 3\n3 3 4\n4 4 1\n0\n")
    assert len(cl.to_prcc(str(poly))[0].region_names) == 1
    with pytest.raises(InputError, match="faces applies to CAD input"):
        cl.to_prcc(str(poly), faces=[0])


def test_a_vertex_off_the_sketch_plane_is_refused():
    """A face on the plane z = 0 whose wire has a vertex at z = 1e-3 (OCC makes it): each vertex
    is measured against the plane (check_coplanar), and this one is named; a control 1e-12
    off is within tolerance and meshes."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon
    from OCP.gp import gp_Dir, gp_Pln

    def face(z):
        wire = BRepBuilderAPI_MakePolygon(gp_Pnt(0, 0, 0), gp_Pnt(1, 0, 0), gp_Pnt(1, 1, z),
                                          gp_Pnt(0, 1, 0), True).Wire()
        return BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), wire, True).Face()

    with pytest.raises(CADError, match="face 0 has a vertex 0.001 off the sketch plane"):
        cl.mesh(face(1e-3), "proven")
    m = cl.mesh(face(1e-12), "proven")
    assert m.verify().ok and m.n_triangles > 0
