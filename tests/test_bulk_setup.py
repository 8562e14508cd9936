"""The bulk (vectorised) set-up paths give the same numbers as the per-curve ones they replace.

Issue 13: thousands of curves are set up in bulk (boxes, frames, end angles, polylines); the
mesh depends on these numbers bit for bit, so each bulk path is compared with the per-curve
computation on random arcs and ellipses (wide ranges of centres, radii and parameters).
"""

import numpy as np
import pytest

from cad_cornerlop.prcc import validate as val
from cad_cornerlop.prcc import complex as prcc_mod
from cad_cornerlop.curves import CircleArc, EllipseArc, Line, Nurbs
from cad_cornerlop.curves.arc import conic_bbox, conic_bboxes, fill_bboxes
from cad_cornerlop.errors import GeometryError


def _random_conics(n, seed=7):
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-3, 5, size=(n, 1))
    u, v = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    t0 = rng.uniform(-40, 40, n)
    t1 = t0 + 10.0 ** rng.uniform(-8, np.log10(2 * np.pi), n)
    t0[:20], t1[:20] = 0.0, 2 * np.pi  # full circles: two extremes per axis
    return c, u, v, t0, t1


def test_conic_bboxes_are_conic_bbox():
    c, u, v, t0, t1 = _random_conics(3000)
    ref = np.array([conic_bbox(c[i], u[i], v[i], t0[i], t1[i]) for i in range(len(t0))])
    assert np.array_equal(conic_bboxes(c, u, v, t0, t1), ref)
    arcs = [EllipseArc(c[i], u[i], v[i], t0[i], t1[i]) for i in range(200)]
    fill_bboxes(arcs)
    assert [a._bbox for a in arcs] == [tuple(r) for r in ref[:200].tolist()]


def test_from_frames_is_from_frame():
    c, u, _, t0, t1 = _random_conics(500)
    v = np.stack([-u[:, 1], u[:, 0]], axis=1) * np.where(np.arange(500) % 2, 1.0, -1.0)[:, None]
    bulk = CircleArc.from_frames(c, u, v, t0, t1)
    for i, b in enumerate(bulk):
        a = CircleArc.from_frame(c[i], u[i], v[i], t0[i], t1[i])
        for name in ("center", "u", "v", "_record"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
        assert (a.t0, a.t1, a.radius, a.ccw) == (b.t0, b.t1, b.radius, b.ccw)
    with pytest.raises(GeometryError, match="not perpendicular"):
        CircleArc.from_frames(c[:3], u[:3], u[:3] + v[:3], t0[:3], t1[:3])


@pytest.mark.slow
def test_end_angles_and_polylines_are_per_curve():
    c, u, v, t0, t1 = _random_conics(1000)
    curves = []
    for i in range(len(t0)):
        curves.append(EllipseArc(c[i], u[i], v[i], t0[i], t1[i]))
        curves.append(CircleArc(c[i], 0.1 + abs(u[i, 0]), t0[i], t1[i], ccw=bool(i % 2)))
        curves.append(Line(c[i], c[i] + u[i]))
    curves.append(Nurbs(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]), np.array([0, 0, 0, 1, 1, 1.0]), 2))
    which = np.arange(len(curves))
    ref = np.array([prcc_mod._direction_angles(x) for x in curves])
    assert np.array_equal(prcc_mod._end_angles(curves, which), ref)
    is_line = np.array([isinstance(x, Line) for x in curves])
    points = val.endpoints(curves, is_line).reshape(-1, 2)
    ends = np.arange(len(points)).reshape(-1, 2)
    got = val.polylines(points, curves, ends, is_line)
    for k, x in enumerate(curves):
        t = np.array([x.t0, x.t1]) if is_line[k] else val.sample_params(x, False)
        xy = points[ends[k]] if is_line[k] else val.curve_xy(x, t)
        xy[0], xy[-1] = points[ends[k]]
        assert np.array_equal(got[k][0], t) and np.array_equal(got[k][1], xy)


def _outer(sketch):
    from OCP.BRepTools import BRepTools
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_WIRE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    from cad_cornerlop.cad import _shapes, occ

    face = occ.collect_faces(_shapes(sketch))[0] if not isinstance(sketch, occ.TopoDS_Shape) else sketch
    fr = occ._Frame(occ.sketch_frame(face))
    emap = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(face, TopAbs_EDGE, emap)
    curves, _ = occ._edge_curves([occ.TopoDS.Edge_s(emap.FindKey(i)) for i in range(1, emap.Size() + 1)], fr)
    wires = occ.subshapes(face, TopAbs_WIRE)
    fast = occ._outer_wire(face, wires, emap, dict(enumerate(curves)), fr, 1e-6 * occ.model_size([face]))
    return fast, BRepTools.OuterWire_s(face)


def test_outer_wire_is_occs_or_left_to_occ():
    cq = pytest.importorskip("cadquery")
    certain = [cq.Sketch().rect(10, 10).rarray(1.5, 1.5, 5, 5).circle(0.3, mode="s").reset(),
               cq.Sketch().ellipse(3, 1).push([(0.5, 0)]).circle(0.4, mode="s").reset(),
               cq.Sketch().circle(5).push([(1, 1)]).slot(2, 0.5, angle=30, mode="s").reset()]
    for sk in certain:
        fast, occ_outer = _outer(sk)
        assert fast is not None and fast.IsSame(occ_outer) and fast.Orientation() == occ_outer.Orientation()
    # a hole reaching the outer loop's extreme within the margin: OCC is asked
    fast, _ = _outer(cq.Sketch().rect(4, 4).rect(3.999999, 1, mode="s").reset())
    assert fast is None


def test_spline_pcurves_keep_the_geometric_outer_wire():
    """A conic edge whose stored pcurve is a rational spline (as STEP files carry them): OCC
    boxes it by its poles, so OCC's outer wire may differ; the fast path still picks the wire
    that bounds the others (the order of the curves only), and the face meshes right."""
    cq = pytest.importorskip("cadquery")
    import cad_cornerlop as cl
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.Geom2d import Geom2d_Circle, Geom2d_TrimmedCurve
    from OCP.Geom2dConvert import Geom2dConvert
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    from cad_cornerlop.cad import _shapes, occ
    from occ_check import check_mesh

    sk = cq.Sketch().rect(4, 4).circle(1.95, mode="s").reset()
    before = _outer(sk)[0]
    assert before is not None  # lines and a circle: the fast path decides
    face = occ.collect_faces(_shapes(sk))[0]
    ex, replaced = TopExp_Explorer(face, TopAbs_EDGE), 0
    while ex.More():
        e = TopoDS.Edge_s(ex.Current())
        ex.Next()
        pc = BRep_Tool.CurveOnSurface_s(e, face, 0.0, 1.0)
        if isinstance(pc.BasisCurve() if isinstance(pc, Geom2d_TrimmedCurve) else pc, Geom2d_Circle):
            BRep_Builder().UpdateEdge(e, Geom2dConvert.CurveToBSplineCurve_s(pc), face,
                                      BRep_Tool.Tolerance_s(e))
            replaced += 1
    assert replaced == 1
    after = _outer(face)[0]
    assert after is not None and after.IsSame(before)  # the square's wire, not the hole's
    m = cl.mesh(face, "proven")
    m.verify()
    check_mesh([face], m)


def test_points_at_mixed_splines_is_point():
    from cad_cornerlop.curves._many import pack, points_at

    rng = np.random.default_rng(11)
    curves = [Nurbs(rng.normal(size=(5, 2)), np.array([0, 0, 0, 0.3, 0.6, 1, 1, 1.0]), 2),
              CircleArc((1.0, 2.0), 0.5, 0.0, 3.0),
              Nurbs(rng.normal(size=(6, 2)), np.array([0, 0, 0, 0, 0.5, 0.5, 1, 1, 1, 1.0]), 3, rng.uniform(0.5, 2, 6))]
    kind, off, data = pack(curves)
    which = rng.integers(0, 3, 400)  # splines of different degrees interleaved
    t = np.array([rng.uniform(curves[c].t0, curves[c].t1) for c in which])
    for derivative in (False, True):
        got = points_at(kind, off, data, which, t, derivative)
        ref = np.array([curves[c].point(s) for c, s in zip(which, t)]) if not derivative else None
        if derivative:  # the kernel's derivative: the right-hand one, as curve_points gives it
            from cad_cornerlop.curves import _eval
            ref = np.array([_eval.curve_points(curves[c].kind, curves[c]._record, 0, np.array([s]), True)[0]
                            for c, s in zip(which, t)])
        assert np.array_equal(got, ref)


def test_arc_chord_sagitta_is_twice_the_arcs_distance():
    """Broad phase: an arc's inner chords get the sagitta in closed form, the others from the
    middle point; each must be twice the curve's largest distance from its chord (a bound with
    room), measured here on 200 points per chord."""
    rng = np.random.default_rng(5)
    curves = [CircleArc(rng.normal(size=2) * 10 ** rng.uniform(-2, 4), 10 ** rng.uniform(-3, 3),
                        a, a + rng.uniform(0.3, 6.2)) for a in rng.uniform(-9, 9, 40)]
    curves.append(EllipseArc((1.0, 2.0), (3.0, 0.0), (0.0, 0.5), 0.2, 2.9))
    is_line = np.zeros(len(curves), bool)
    points = val.endpoints(curves, is_line).reshape(-1, 2)
    ends = np.arange(len(points)).reshape(-1, 2)
    seg = val.segments(curves, ends, is_line, val.polylines(points, curves, ends, is_line))
    s = np.linspace(0.0, 1.0, 200)
    worst = []
    for j in range(len(seg.cid)):
        xy = val.curve_xy(curves[seg.cid[j]], seg.sa[j] + s * (seg.sb[j] - seg.sa[j]))
        d, _ = val._point_seg(xy, np.repeat(seg.a[j:j + 1], len(s), 0), np.repeat(seg.b[j:j + 1], len(s), 0))
        worst.append(d.max())
    worst = np.array(worst)
    ratio = seg.sag / worst
    inner = (seg.k != 0) & (seg.k != seg.last) & (seg.cid < 40)
    assert inner.sum() > 1000 and (~inner).sum() > 80  # both ways of bounding are exercised
    assert np.all(ratio[inner] >= 1.999) and np.all(ratio[inner] <= 2.001)
    assert np.all(ratio[~inner] >= 1.99)
