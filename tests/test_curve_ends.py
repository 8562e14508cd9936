"""Curve ends with a vanishing or one-sided derivative (issue 13, item 3), against OCC.

A Bezier with a repeated end pole has P' = 0 at that end: its tangent direction is the limit of
P'/|P'|, and the total-variation bound must not count a cusp there. A B-spline with a C0 knot
(a kink) is cut at the knot, and each piece's end tangents must be its own one-sided limits, so
an acute kink is lopped. The references are OCC's: ``LocalD1`` with the span indices on each side
of every knot, ``D1``/``DN`` just inside each side, ``GProp`` for the face area; the mesh checks
(``check_mesh_against_face``) project the mesh's own boundary onto the OCC edges, not the PRCC.
"""

import math

import numpy as np
import pytest

import build123d as bd
import cadquery as cq
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepGProp import BRepGProp
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
from OCP.Geom import Geom_BezierCurve, Geom_BSplineCurve
from OCP.GProp import GProp_GProps
from OCP.gp import gp_Pnt, gp_Vec
from OCP.TColgp import TColgp_Array1OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

import cad_cornerlop as cl
from cad_cornerlop.cad.occ import edge_curve
from cad_cornerlop.curves import Bezier, Nurbs
from cad_cornerlop.errors import GeometryError

XY = (np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))


# --------------------------------------------------------------------------- OCC builders
def _pnts(poles):
    arr = TColgp_Array1OfPnt(1, len(poles))
    for i, (x, y) in enumerate(poles):
        arr.SetValue(i + 1, gp_Pnt(float(x), float(y), 0.0))
    return arr


def _array(cls, vals):
    arr = cls(1, len(vals))
    for i, v in enumerate(vals):
        arr.SetValue(i + 1, v)
    return arr


def bspline(poles, knots, mults, degree, weights=None, periodic=False):
    k = _array(TColStd_Array1OfReal, [float(u) for u in knots])
    m = _array(TColStd_Array1OfInteger, [int(u) for u in mults])
    if weights is None:
        return Geom_BSplineCurve(_pnts(poles), k, m, degree, periodic)
    w = _array(TColStd_Array1OfReal, [float(u) for u in weights])
    return Geom_BSplineCurve(_pnts(poles), w, k, m, degree, periodic)


def kinked(degree, arrive=(0.4, 2.8), weights=False):
    """A spike: a degree-``degree`` B-spline from (0, 0) to (2, 0) with a C0 knot at u = 1 at
    the apex (1, arrive[1] + 0.2), which it reaches along ``arrive`` and leaves along its mirror
    image (the default: a 16.3 degree kink, the issue's [0.4, 2.8] and [0.4, -2.8])."""
    ax, ay = 1.0, arrive[1] + 0.2
    left = [tuple(p) for p in np.linspace((0.0, 0.0), (ax - arrive[0], ay - arrive[1]), degree)]
    right = [tuple(p) for p in np.linspace((ax + arrive[0], ay - arrive[1]), (2.0, 0.0), degree)]
    w = None
    if weights:
        w = 1.0 + 0.5 * np.sin(np.arange(2 * degree + 1))
    return bspline(left + [(ax, ay)] + right, [0, 1, 2], [degree + 1, degree, degree + 1], degree, w)


def cusp_at_knot():
    """A cubic with a double knot at u = 1 (C1 in u) and the two poles there equal: P'(1) = 0,
    and the curve arrives along (1, 2) and leaves along (-1, -2): a cusp, at (2, 2)."""
    poles = [(0, 0), (1, 0), (2, 2), (2, 2), (1.5, 1), (0, 1.5)]
    return bspline(poles, [0, 1, 2], [4, 2, 4], 3)


def flower(mults):
    """A periodic cubic through a three-lobed flower's 8 poles; ``mults`` at knots 0 .. k."""
    a = np.linspace(0.0, 2.0 * np.pi, 9)[:-1]
    r = 1.0 + 0.3 * np.cos(3.0 * a)
    poles = np.column_stack([r * np.cos(a), r * np.sin(a)])
    return bspline(poles, range(len(mults)), mults, 3, periodic=True)


def occ_face(curve, a=None, b=None):
    """The face bounded by ``curve`` on [a, b], closed by a line unless the curve is closed."""
    a = curve.FirstParameter() if a is None else a
    b = curve.LastParameter() if b is None else b
    edge = BRepBuilderAPI_MakeEdge(curve, a, b).Edge()
    p0, p1 = curve.Value(a), curve.Value(b)
    if p0.Distance(p1) < 1e-12:
        wire = BRepBuilderAPI_MakeWire(edge).Wire()
    else:
        wire = BRepBuilderAPI_MakeWire(edge, BRepBuilderAPI_MakeEdge(p1, p0).Edge()).Wire()
    return cq.Face(BRepBuilderAPI_MakeFace(wire).Face())


def our_curve(curve):
    """The curve the CAD adapter makes of an edge on the whole of ``curve``."""
    return edge_curve(BRepBuilderAPI_MakeEdge(curve).Edge(), XY)


def local_d1(bs, u, k1, k2):
    p, v = gp_Pnt(), gp_Vec()
    bs.LocalD1(u, k1, k2, p, v)
    return np.array([v.X(), v.Y()])


def occ_dn(g, t, n):
    v = g.DN(float(t), n)
    return np.array([v.X(), v.Y()])


def unit(v):
    return v / np.hypot(*v)


def angle(a, b):
    return math.atan2(abs(a[0] * b[1] - a[1] * b[0]), a[0] * b[0] + a[1] * b[1])


# --------------------------------------------------------------------------- mesh vs OCC face
def _edges(face):
    out = []
    exp = TopExp_Explorer(face.wrapped, TopAbs_EDGE)
    while exp.More():
        e = TopoDS.Edge_s(exp.Current())
        ad = BRepAdaptor_Curve(e)
        a, b = ad.FirstParameter(), ad.LastParameter()
        g = BRep_Tool.Curve_s(e, a, b)
        n = ad.NbIntervals(GeomAbs_C2)
        cuts = TColStd_Array1OfReal(1, n + 1)
        ad.Intervals(cuts, GeomAbs_C2)
        out.append((ad, g, a, b, [cuts.Value(i) for i in range(1, n + 2)]))
        exp.Next()
    return out


def _on_edge(edge, q, tol):
    """Parameters of ``edge`` within ``tol`` of the 3D point ``q`` (one per C2 interval)."""
    ad, g, a, b, cuts = edge
    out = [s for s in (a, b) if ad.Value(s).Distance(q) <= tol]
    for lo, hi in zip(cuts[:-1], cuts[1:]):  # OCC's projection can miss at a C0 knot
        proj = GeomAPI_ProjectPointOnCurve(q, g, lo, hi)
        if proj.NbPoints() and proj.LowerDistance() <= tol:
            out.append(proj.LowerDistanceParameter())
    return out


def check_mesh_against_face(m, face, rtol=1e-9):
    """The mesh's boundary (edges of one triangle) lies on the OCC edges, covers each exactly
    once, and the mesh area equals OCC's face area within the chord deflection.

    Each boundary vertex is projected onto the OCC edges (tolerance ``rtol`` of the size); a
    boundary edge belongs to an OCC edge both its ends lie on (the one its chord deviates least
    from); the parameter intervals of each OCC edge's chords must tile its range. The area
    between a chord and its curve piece is at most the chord's length times the piece's largest
    distance from it (sampled from OCC), and their sum bounds |mesh area - face area|.
    Returns (area difference, that bound, the largest deflection).
    """
    o, ex, ey = m.plane
    to3d = lambda p: gp_Pnt(*(o + p[0] * ex + p[1] * ey))  # noqa: E731
    to2d = lambda q: np.array([(np.array(q.Coord()) - o) @ ex, (np.array(q.Coord()) - o) @ ey])  # noqa: E731
    edges = _edges(face)
    tri = m.triangles
    und = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    key, count = np.unique(und, axis=0, return_counts=True)
    bnd = key[count == 1]
    size = float(np.ptp(m.points, axis=0).max())
    tol = rtol * size
    params = {v: [_on_edge(e, to3d(m.points[v]), tol) for e in edges] for v in np.unique(bnd)}
    for v, ps in params.items():
        assert any(ps), f"boundary vertex {m.points[v]} is on no OCC edge"
    covered = [[] for _ in edges]
    bound = 0.0
    worst = 0.0
    for u, v in bnd:
        pu, pv = m.points[u], m.points[v]
        chord = pv - pu
        length = float(np.hypot(*chord))
        best = None
        for i, (ad, _, a, b, _) in enumerate(edges):
            for su in params[u][i]:
                for sv in params[v][i]:
                    if su == sv:
                        continue
                    s = np.linspace(min(su, sv), max(su, sv), 65)
                    q = np.array([to2d(ad.Value(t)) for t in s]) - pu
                    f = np.clip(q @ chord / length ** 2, 0.0, 1.0)
                    dev = float(np.hypot(*(q - f[:, None] * chord).T).max())
                    if best is None or dev < best[0]:
                        best = (dev, i, min(su, sv), max(su, sv))
        assert best is not None, f"boundary edge {pu} - {pv} lies on no OCC edge"
        dev, i, s0, s1 = best
        covered[i].append((s0, s1))
        bound += length * dev
        worst = max(worst, dev)
    for (ad, _, a, b, _), iv in zip(edges, covered):
        iv.sort()
        eps = 1e-9 * (b - a)
        assert iv and abs(iv[0][0] - a) <= eps and abs(iv[-1][1] - b) <= eps, (a, b, iv[:1], iv[-1:])
        for (_, e0), (s0, _) in zip(iv[:-1], iv[1:]):
            assert abs(s0 - e0) <= eps, f"OCC edge [{a}, {b}]: chords leave a gap or overlap at {e0}, {s0}"
    p = m.points[tri]
    area = 0.5 * float(np.sum((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                              - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])))
    props = GProp_GProps()  # adaptive (relative error 1e-12): the fixed-point default (and
    BRepGProp.SurfaceProperties_s(face.wrapped, props, 1e-12)  # Face.Area) is 1-2% off at a kink
    diff = abs(area - props.Mass())
    assert diff <= 1.01 * bound + 1e-12 * props.Mass(), (area, props.Mass(), bound)
    return diff, bound, worst


def lopped_at(m, xy):
    """Whether the input point at (sketch-frame) ``xy`` was corner-lopped."""
    d = np.hypot(*(m.points[m.lopped] - np.asarray(xy)).T) if len(m.lopped) else np.array([np.inf])
    return bool(d.min() <= 1e-9 * float(np.ptp(m.points, axis=0).max()))


def sketch_xy(m, x, y):
    """A point of the OCC face's plane (z = 0) in the mesh's sketch frame."""
    o, ex, ey = m.plane
    q = np.array([x, y, 0.0]) - o
    return np.array([q @ ex, q @ ey])


# --------------------------------------------------------------------------- one-sided tangents
KNOTTED = {
    "degree 2, C0 knot": lambda: kinked(2),
    "degree 3, C0 knot": lambda: kinked(3),
    "degree 5, C0 knot": lambda: kinked(5),
    "rational degree 3, C0 knot": lambda: kinked(3, weights=True),
    "degree 2, two C0 knots": lambda: bspline([(0, 0), (1, 0), (1, 1), (2, 2), (3, 1), (3, 3), (4, 4)],
                                              [0, 1, 2, 3], [3, 2, 2, 3], 2),
    "degree 3, repeated pole at a double knot (cusp)": cusp_at_knot,
    "periodic degree 3, C0 knot": lambda: flower([1, 1, 1, 3, 1, 1, 1]),
}


@pytest.mark.parametrize("name", list(KNOTTED))
def test_one_sided_tangents_match_occ_at_every_knot(name):
    """Each piece between knots reports, at its ends, the tangent of its own span: OCC's LocalD1
    on the spans left and right of the knot, and (as unit directions) OCC's D1 just inside."""
    g = KNOTTED[name]()
    ours = our_curve(g)
    scale = max(abs(ours.bbox()[i]) for i in range(4)) + 1.0
    turned = 0.0
    for i in range(2, g.NbKnots()):
        lo, u, hi = g.Knot(i - 1), g.Knot(i), g.Knot(i + 1)
        left, right = ours.sub(lo, u), ours.sub(u, hi)
        d_left, d_right = local_d1(g, u, i - 1, i), local_d1(g, u, i, i + 1)
        for d, ref in ((left.tangent(u), d_left), (right.tangent(u), d_right),
                       (left.tangent(np.array([lo, u]))[1], d_left)):
            assert np.abs(d - ref).max() <= 1e-11 * (np.abs(ref).max() + scale), (name, u, d, ref)
        h = 1e-7 * (hi - lo)
        occ_left, occ_right = unit(occ_dn(g, u - h, 1)), unit(occ_dn(g, u + h, 1))
        assert angle(left.end_tangents()[1], occ_left) <= 1e-5, (name, u)
        assert angle(right.end_tangents()[0], occ_right) <= 1e-5, (name, u)
        if min(np.hypot(*d_left), np.hypot(*d_right)) > 1e-9 * scale:
            turn = angle(d_left, d_right)  # exact one-sided derivatives
        else:  # P' = 0 at the knot: the limits, to O(h)
            turn = angle(occ_left, occ_right)
        assert (u in ours.corner_knots()) == (turn > 1e-6), (name, u, turn)
        turned = max(turned, turn)
    assert turned > 0.5  # every case has a real corner: the other side's tangent would fail


@pytest.mark.parametrize("name", list(KNOTTED))
def test_python_curve_fallback_has_one_sided_end_tangents(name):
    """An edge that ends at a knot and becomes a :class:`PyCurve` over OCC's adaptor (the
    fallback for geometry the adapter cannot map exactly) reports, at each end, the tangent of
    its own span: OCC's LocalD1 on the span inside the edge, never the neighbour's across the
    knot (the adaptor's D1 at a trimmed end is one-sided; a plain Geom D1 at a knot is not)."""
    from cad_cornerlop.cad.occ import _Frame, _py_curve

    g = KNOTTED[name]()
    fr = _Frame(XY)
    turned = 0.0
    for i in range(1, g.NbKnots()):
        lo, hi = g.Knot(i), g.Knot(i + 1)
        py = _py_curve(BRepAdaptor_Curve(BRepBuilderAPI_MakeEdge(g, lo, hi).Edge()), lo, hi, fr)
        d = np.asarray(py.tangent(np.array([lo, hi])))
        for end, (u, ref) in enumerate(((lo, local_d1(g, lo, i, i + 1)), (hi, local_d1(g, hi, i, i + 1)))):
            scale = np.abs(ref).max() + 1.0
            assert np.abs(d[end] - ref).max() <= 1e-11 * scale, (name, u, d[end], ref)
            h = 1e-7 * (hi - lo)
            inside = unit(occ_dn(g, u + h if end == 0 else u - h, 1))
            assert angle(py.end_tangents()[end], inside) <= 1e-5, (name, u)
            if 1 < i + end < g.NbKnots():  # an interior knot: the other span's direction there
                other = unit(occ_dn(g, u - h if end == 0 else u + h, 1))
                turned = max(turned, angle(inside, other))
    assert turned > 0.5  # each case has a real corner: the neighbour's tangent would fail above


def test_smooth_knots_are_no_corner_knots():
    """A periodic spline with simple knots (C2) has no corner knot and a one-sided tangent at
    the seam that matches OCC from both sides."""
    g = flower([1] * 9)
    ours = our_curve(g)
    assert len(ours.corner_knots()) == 0
    t0, t1 = ours.end_tangents()
    assert angle(t0, unit(occ_dn(g, g.FirstParameter(), 1))) <= 1e-12
    assert angle(t1, unit(occ_dn(g, g.LastParameter(), 1))) <= 1e-12


REPEATED = {
    "last two poles": ([(0, 0), (1, 0), (1, 1), (1, 1)], None),
    "first two poles": ([(1, 1), (1, 1), (1, 0), (0, 0)], None),
    "both ends, degree 4": ([(0, 0), (0, 0), (1, -0.5), (2, 1), (2, 1)], None),
    "rational, last two poles": ([(0, 0), (1, 0), (1, 1), (1, 1)], [1.0, 2.0, 0.5, 1.5]),
}


@pytest.mark.parametrize("name", list(REPEATED))
def test_repeated_end_pole_tangent_is_the_limit(name):
    """P' = 0 at a repeated end pole; the end direction is the first non-vanishing derivative's
    (OCC's DN, signed for the side), the limit of OCC's D1, and the total-variation bound is the
    sampled one, not a cusp's pi more."""
    poles, w = REPEATED[name]
    g = Geom_BezierCurve(_pnts(poles)) if w is None else Geom_BezierCurve(
        _pnts(poles), _array(TColStd_Array1OfReal, w))
    ours = our_curve(g)
    assert isinstance(ours, Bezier)
    ends = ours.end_tangents()
    for end, t in ((0, 0.0), (1, 1.0)):
        k = next(k for k in range(1, 6) if np.hypot(*occ_dn(g, t, k)) > 1e-9)
        sign = (-1.0) ** (k - 1) if end else 1.0  # P'(t) ~ (t - t1)^(k-1) P^(k)(t1) / (k-1)!
        assert angle(ends[end], sign * unit(occ_dn(g, t, k))) <= 1e-12, (name, end, k)
        inside = unit(occ_dn(g, t - 1e-7 if end else t + 1e-7, 1))
        assert angle(ends[end], inside) <= 1e-5, (name, end)
    ts = np.linspace(1e-5, 1 - 1e-5, 20001)  # nearer the ends OCC's D1 (~ t) has no digits left
    d = np.array([occ_dn(g, t, 1) for t in ts])
    ref = float(np.arctan2(np.abs(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]),
                           np.einsum("ij,ij->i", d[:-1], d[1:])).sum())
    tv = ours.total_variation()
    assert ref - 1e-9 <= tv <= ref + 0.25, (name, tv, ref)
    for a, b in ((0.0, 1e-3), (1 - 1e-3, 1.0)):  # a piece at the repeated pole is nearly straight
        assert ours.total_variation(a, b) <= 0.01
    cuts = np.r_[0.0, ours.presplit(0.5), 1.0]
    assert all(ours.total_variation(a, b) <= 0.5 for a, b in zip(cuts[:-1], cuts[1:]))


def test_removable_root_is_not_a_cusp_but_a_cusp_is():
    """The same curve cut at its cusp: each piece is smooth (a root at its end divided out),
    while the piece across the cusp counts pi; a cusp inside the curve is refused, named."""
    b = Bezier([(0, 0), (1, 1), (0, 1), (1, 0)])  # P'(0.5) = 0 and P' reverses there
    assert b.total_variation(0.0, 0.5) < 0.8 and b.total_variation(0.5, 1.0) < 0.8
    assert b.total_variation(0.4, 0.6) >= math.pi
    t_in, t_out = b.sub(0.0, 0.5).end_tangents()[1], b.sub(0.5, 1.0).end_tangents()[0]
    assert angle(t_in, -t_out) <= 1e-12  # arrives along (0, 1), leaves along (0, -1)
    assert angle(t_in, np.array([0.0, 1.0])) <= 1e-12
    with pytest.raises(GeometryError, match="cusp"):
        Bezier([(0, 0), (1, 1), (0, 1), (1, 0)], t1=0.9).presplit(0.5)


def test_point_like_span_has_no_tangent():
    c = Nurbs([(0, 0), (1, 1), (1, 1), (1, 1)], [0, 0, 0, 1, 2, 2, 2], 2)  # [1, 2] stays at (1, 1)
    with pytest.raises(GeometryError, match="no tangent direction"):
        c.sub(1.0, 2.0).end_tangents()
    assert angle(c.sub(0.0, 1.0).end_tangents()[1], unit(np.array([1.0, 1.0]))) <= 1e-12


# --------------------------------------------------------------------------- faces, meshed
def test_bezier_with_repeated_end_pole_meshes_build123d():
    """The issue's build123d sketch: Bezier((0,0),(1,0),(1,1),(1,1)) closed by a line (it was
    refused as a cusp). Its corners at (0, 0) and (1, 1) are 45 degrees: lopped."""
    with bd.BuildSketch() as s:
        with bd.BuildLine():
            bd.Bezier((0, 0), (1, 0), (1, 1), (1, 1))
            bd.Line((1, 1), (0, 0))
        bd.make_face()
    face = cq.Face(s.sketch.faces()[0].wrapped)
    m = cl.mesh(s.sketch, max_area=0.002)
    check_mesh_against_face(m, face)
    assert lopped_at(m, sketch_xy(m, 1, 1)) and lopped_at(m, sketch_xy(m, 0, 0))


def test_bezier_with_repeated_first_pole_meshes_cadquery():
    edge = cq.Edge.makeBezier([cq.Vector(1, 1), cq.Vector(1, 1), cq.Vector(1, 0), cq.Vector(0, 0)])
    face = cq.Face.makeFromWires(cq.Wire.assembleEdges([edge, cq.Edge.makeLine(cq.Vector(0, 0),
                                                                               cq.Vector(1, 1))]))
    m = cl.mesh(face, max_area=0.002)
    check_mesh_against_face(m, face)
    assert lopped_at(m, sketch_xy(m, 1, 1))


def test_rational_bezier_with_repeated_end_pole_meshes():
    g = Geom_BezierCurve(_pnts([(0, 0), (1, 0), (1, 1), (1, 1)]),
                         _array(TColStd_Array1OfReal, [1.0, 2.0, 0.5, 1.5]))
    face = occ_face(g)
    m = cl.mesh(face, max_area=0.002)
    check_mesh_against_face(m, face)


KINK_FACES = {
    "degree 2": lambda: kinked(2),
    "degree 3": lambda: kinked(3),
    "degree 5": lambda: kinked(5),  # stopped at the 2^-40 split guard before the fix
    "rational degree 3": lambda: kinked(3, weights=True),
    "degree 3, obtuse kink": lambda: kinked(3, arrive=(1.0, 0.6)),
    "periodic, C0 knot": lambda: flower([1, 1, 1, 3, 1, 1, 1]),
    "cusp at a knot": cusp_at_knot,
}


@pytest.mark.parametrize("name", list(KINK_FACES))
@pytest.mark.slow
def test_kinked_spline_face_lops_an_acute_kink(name):
    """The face of a spline with a kink meshes at the defaults and finer; the kink is lopped
    exactly when OCC's one-sided tangents there make an acute angle."""
    g = KINK_FACES[name]()
    face = occ_face(g)
    kinks = [i for i in range(2, g.NbKnots()) if g.Multiplicity(i) >= g.Degree() - (name == "cusp at a knot")]
    assert len(kinks) == 1
    u = g.Knot(kinks[0])
    h = 1e-7 * (g.LastParameter() - g.FirstParameter())
    acute = angle(-occ_dn(g, u - h, 1), occ_dn(g, u + h, 1)) < math.pi / 2
    assert acute == (name != "degree 3, obtuse kink")
    apex = g.Value(u)
    for opts in ({}, {"max_area": 0.005}):
        m = cl.mesh(face, **opts)
        assert m.completed
        check_mesh_against_face(m, face)
        assert lopped_at(m, sketch_xy(m, apex.X(), apex.Y())) == acute, (name, opts)


@pytest.mark.parametrize("name", list(KINK_FACES))
def test_kinked_face_through_the_python_curve_fallback(name, monkeypatch):
    """The same kinked faces with every B-spline taken as a PyCurve over OCC's adaptor (the
    fallback for geometry the adapter cannot map exactly): OCC's C2 interval ends become
    breaks, the pre-split cuts there, and the kink is lopped exactly when it is acute. Without
    the breaks each of these was refused (the 2^-40 split guard); with breaks but the
    tangent_fn's own end values, four ran into that guard and the periodic one meshed with its
    acute kink not lopped."""
    from cad_cornerlop.cad import occ

    monkeypatch.setattr(occ, "_bspline_curve", lambda *a: None)
    g = KINK_FACES[name]()
    face = occ_face(g)
    kinks = [i for i in range(2, g.NbKnots()) if g.Multiplicity(i) >= g.Degree() - (name == "cusp at a knot")]
    u = g.Knot(kinks[0])
    h = 1e-7 * (g.LastParameter() - g.FirstParameter())
    acute = angle(-occ_dn(g, u - h, 1), occ_dn(g, u + h, 1)) < math.pi / 2
    apex = g.Value(u)
    m = cl.mesh(face)
    assert m.completed
    assert any(type(c).__name__ == "PyCurve" for c in m.prcc.curves)  # the fallback was taken
    check_mesh_against_face(m, face)
    assert lopped_at(m, sketch_xy(m, apex.X(), apex.Y())) == acute, name


def test_periodic_spline_face_meshes():
    face = occ_face(flower([1] * 9))
    m = cl.mesh(face, max_area=0.005)
    _, _, worst = check_mesh_against_face(m, face)
    assert worst < 0.01
    assert len(m.lopped) == 0  # smooth everywhere: no corner


def test_cusp_inside_a_span_is_refused():
    """A cusp inside the curve (not at a knot, not at a cut): a clear error naming the place."""
    g = Geom_BezierCurve(_pnts([(0, 0), (1, 1), (0, 1), (1, 0)]))
    with pytest.raises(GeometryError, match="cusp") as err:
        cl.mesh(occ_face(g, 0.0, 0.9))
    assert "0.5" in str(err.value)


def test_periodic_spline_with_a_kink_at_its_seam():
    """A closed spline whose seam is a C0 knot: the corner is between the curve's own end and
    start, each taken from its own side (OCC's D1 just inside each end)."""
    g = flower([3, 1, 1, 1, 1, 1, 3])
    a, b = g.FirstParameter(), g.LastParameter()
    h = 1e-7 * (b - a)
    acute = angle(-occ_dn(g, b - h, 1), occ_dn(g, a + h, 1)) < math.pi / 2
    ours = our_curve(g)
    t0, t1 = ours.end_tangents()
    assert angle(t0, unit(occ_dn(g, a + h, 1))) <= 1e-5 and angle(t1, unit(occ_dn(g, b - h, 1))) <= 1e-5
    assert angle(t0, t1) > 0.5  # a real kink
    face = occ_face(g)
    m = cl.mesh(face, max_area=0.005)
    check_mesh_against_face(m, face)
    seam = g.Value(a)
    assert lopped_at(m, sketch_xy(m, seam.X(), seam.Y())) == acute


def test_cusp_at_a_cut_of_the_presplit_is_lopped():
    """A Bezier whose cusp falls where the presplit bisects (t = 1/2): both pieces end there
    smoothly (the root divided out) and meet at zero angle: a horn, lopped, and meshed right."""
    g = Geom_BezierCurve(_pnts([(0, 0), (1, 1), (0, 1), (1, 0)]))
    face = occ_face(g)
    m = cl.mesh(face, max_area=0.002)
    check_mesh_against_face(m, face)
    assert lopped_at(m, sketch_xy(m, 0.5, 0.75))


@pytest.mark.parametrize("seed", [0, 1])
def test_bound_with_removable_roots_covers_sampled_variation(seed):
    """Random B-splines (degree 2-5, some rational) with repeated poles, i.e. P' = 0 at knots
    and at the ends: the total-variation bound, which now drops the vanishing hodograph vectors,
    still covers the turning of OCC's tangent sampled densely on random pieces and on the
    pieces between knots (each one-sided, samples just inside)."""
    rng = np.random.default_rng(seed)
    for p in (2, 3, 5):
        n = 2 * p + 4
        poles = rng.uniform(-2.0, 2.0, (n, 2))
        for i in rng.choice(n - 1, 3, replace=False):
            poles[i + 1] = poles[i]  # a repeated pole
        inner = np.sort(rng.uniform(0.1, 1.9, n - p - 1 - (p - 1)))
        mults = [1] * len(inner)
        mults[0] = p  # one C0 knot
        w = rng.uniform(0.5, 2.0, n) if p == 3 else None
        g = bspline(poles, [0.0, *inner, 2.0], [p + 1, *mults, p + 1], p, w)
        ours = our_curve(g)
        knots = [g.Knot(i) for i in range(1, g.NbKnots() + 1)]
        pieces = [tuple(np.sort(rng.uniform(0.0, 2.0, 2))) for _ in range(4)]
        pieces += list(zip(knots[:-1], knots[1:])) + [(0.0, 2.0)]
        for a, b in pieces:
            h = 1e-9 * (b - a)
            ts = np.linspace(a + h, b - h, 2001)
            ts = ts[np.all(np.abs(ts[:, None] - np.array(knots)[None, :]) > 1e-6, axis=1)]
            d = np.array([occ_dn(g, t, 1) for t in ts])
            keep = np.hypot(d[:, 0], d[:, 1]) > 1e-6 * np.abs(d).max()
            d = d[keep]
            ref = float(np.arctan2(np.abs(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]),
                                   np.einsum("ij,ij->i", d[:-1], d[1:])).sum())
            # 1e-7: what rounding in 2000 sampled directions can sum to on a straight piece
            assert ours.total_variation(a, b) >= ref - 1e-7, (seed, p, a, b)


def test_python_curve_end_direction_is_the_limit():
    """The generic end direction (a PyCurve, e.g. an OCC offset curve) where P' = 0 at t0:
    P = (t^2, t^2 + t^3) leaves the origin along (1, 1)."""
    from cad_cornerlop.curves import PyCurve

    c = PyCurve(lambda t: np.array([t * t, t * t + t ** 3]), lambda t: np.array([2 * t, 2 * t + 3 * t * t]),
                0.0, 1.0)
    t0, t1 = c.end_tangents()
    assert angle(t0, np.array([1.0, 1.0])) <= 1e-9
    assert angle(t1, np.array([2.0, 5.0])) <= 1e-15
