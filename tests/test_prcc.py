"""PRCC construction, validation (Definition 1), regions, acute corners, presplit.

References are independent of the code under test: shapely polygons built from the input,
exact Fraction segment intersection, scipy distances, the curves' own total variation.
"""

import math
import time
from fractions import Fraction

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist

from cad_cornerlop.curves import Bezier, CircleArc, EllipseArc, Line
from cad_cornerlop.errors import GeometryError
from cad_cornerlop.prcc import PRCC

import shapes  # tests/shapes.py

from hypothesis_profiles import examples


def square(x0, y0, x1, y1, ccw=True):
    p = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    if not ccw:
        p = p[::-1]
    return [Line(p[i], p[(i + 1) % 4]) for i in range(4)]


def side_points(prcc, delta=1e-4):
    """Points just left and right of each curve's parameter midpoint."""
    left, right = [], []
    for c in prcc.curves:
        tm = 0.5 * (c.t0 + c.t1)
        p = np.asarray(c.point(tm))
        d = np.asarray(c.tangent(tm))
        n = np.array([-d[1], d[0]]) / np.hypot(*d)
        left.append(p + delta * n)
        right.append(p - delta * n)
    return np.array(left), np.array(right)


def region_by_polygons(xy, polygons):
    """Index of the shapely polygon containing each point (-1 none): the reference."""
    out = np.full(len(xy), -1)
    for k, poly in enumerate(polygons):
        out[shapely.contains_xy(poly, xy[:, 0], xy[:, 1])] = k
    return out


# --------------------------------------------------------------------------- invalid input
INVALID = {
    "crossing lines": (lambda: PRCC.from_curves([Line((0, 0), (1, 1)), Line((0, 1), (1, 0))]),
                       "cross at (0.5, 0.5)", (0, 1)),
    "arc crosses line": (lambda: PRCC.from_curves([CircleArc((0, 0), 1, 0, math.pi), Line((-2, 0.5), (2, 0.5))]),
                         "cross at (", (0, 1)),
    "arc crosses line at common end": (
        lambda: PRCC.from_curves([CircleArc((0, 1), 1, -math.pi / 2, 0), Line((0, 0), (2, 0.5))]),
        "cross at (0.470588, 0.117647)", (0, 1)),
    "overlapping collinear": (lambda: PRCC.from_curves([Line((0, 0), (2, 0)), Line((1, 0), (3, 0))]),
                              "lies on curve", None),
    "coincident lines": (lambda: PRCC.from_curves([Line((0, 0), (2, 0)), Line((2, 0), (0, 0))]),
                         "overlap", (0, 1)),
    "T-junction": (lambda: PRCC.from_curves([Line((0, 0), (2, 0)), Line((1, 0), (1, 1))]),
                   "point 2 lies on curve 0 (source 0) away from its endpoints, at (1, 0)", (0,)),
    "point on arc": (lambda: PRCC.from_curves([CircleArc((0, 0), 1, 0, 2)], points=[(math.cos(1), math.sin(1))]),
                     "point 0 lies on curve 0", (0,)),
    "bow-tie loop": (lambda: PRCC.from_faces([[[Line((0, 0), (1, 1)), Line((1, 1), (1, 0)),
                                                 Line((1, 0), (0, 1)), Line((0, 1), (0, 0))]]]),
                     "cross at (0.5, 0.5)", (0, 2)),
    "self-intersecting curve": (lambda: PRCC.from_curves([Bezier([(0, 0), (3, 2), (-2, 2), (1, 0)])]),
                                "curve 0 (source 0) intersects itself", (0,)),
    # conics skip the chord-level self-check only when they cannot come within tol of
    # themselves (validate._apart_from_itself): these two can, and are still checked
    "flat ellipse folding back": (lambda: PRCC.from_curves([EllipseArc((0, 0), (1, 0), (0, 1e-9), 0.1, 6.0)]),
                                  "curve 0 (source 0) intersects itself", (0,)),
    "arc over more than a turn": (lambda: PRCC.from_curves([CircleArc((0, 0), 1, 0.0, 7.0)]),
                                  "curve 0 (source 0) intersects itself", (0,)),
    "zero length": (lambda: PRCC(np.zeros((1, 2)), [Line((0, 0), (1e-14, 0))], [[0, 0]]),
                    "zero length", (0,)),
    "non-finite point": (lambda: PRCC.from_curves([], points=[(0, 0), (np.nan, 1)]), "non-finite", None),
    "non-finite array": (lambda: PRCC(np.array([[0, 0], [np.inf, 0]]), [], np.zeros((0, 2))),
                         "point 1 has non-finite", None),
    "empty curves": (lambda: PRCC.from_curves([]), "empty input", None),
    "empty faces": (lambda: PRCC.from_faces([]), "empty input", None),
    "open loop": (lambda: PRCC.from_faces([[[Line((0, 0), (1, 0)), Line((1, 0), (1, 1)), Line((1, 1), (0, 1))]]]),
                  "face 0, loop 0 is open", None),
    "gap in loop": (lambda: PRCC.from_faces([[[Line((0, 0), (1, 0)), Line((1, 0.1), (1, 1)), Line((1, 1), (0, 0))]]]),
                    "curve 1 does not start or end where curve 0 ends, at (1, 0)", None),
    "nested face not a hole": (lambda: PRCC.from_faces([[square(0, 0, 3, 3)], [square(1, 1, 2, 2)]]),
                               "regions overlap", None),
    "same face twice": (lambda: PRCC.from_faces([[square(0, 0, 1, 1)], [square(0, 0, 1, 1)]]),
                        "faces 0 and 1 overlap", None),
    "overlapping faces": (lambda: PRCC.from_faces([[square(0, 0, 2, 2)], [square(1, 1, 3, 3)]]),
                          "cross at (2, 1)", (1, 4)),
    "coincident points": (lambda: PRCC(np.array([[0.5, 0.5], [0.5, 0.5], [0, 0], [1, 0]]), [Line((0, 0), (1, 0))],
                                       [[2, 3]]),
                          "points 0 and 1 coincide", None),
}


@pytest.mark.parametrize("name", list(INVALID))
def test_invalid_input_raises_named_error(name):
    build, text, curves = INVALID[name]
    with pytest.raises(GeometryError) as err:
        build()
    assert text in str(err.value)
    assert isinstance(err.value, ValueError)
    if curves is not None:
        assert err.value.curves == curves


def test_crossing_location_is_the_exact_intersection():
    with pytest.raises(GeometryError) as err:
        PRCC.from_curves([CircleArc((0, 0), 1, 0, math.pi), Line((-2, 0.5), (2, 0.5))])
    x, y = err.value.location
    assert abs(y - 0.5) < 1e-12 and abs(abs(x) - math.sqrt(0.75)) < 1e-12


# --------------------------------------------------------------------------- valid input
def test_polygon_with_holes_regions_match_shapely():
    geom = shapely.Polygon([(0, 0), (4, 0), (4, 3), (0, 3)],
                           [[(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)], [(2, 1), (3, 1), (2.5, 2)]])
    c = PRCC.from_shapely(geom)
    assert len(c.curves) == 11 and len(c.points) == 11
    lp, rp = side_points(c)
    assert np.array_equal(c.left, region_by_polygons(lp, [geom]))
    assert np.array_equal(c.right, region_by_polygons(rp, [geom]))


def test_two_faces_sharing_an_edge_make_one_curve_with_both_regions():
    a = square(0, 0, 1, 1)
    b = square(1, 0, 2, 1)  # its left side is a's right side, reversed and a different object
    c = PRCC.from_faces([[a], [b]], region_names=["A", "B"])
    assert len(c.curves) == 7
    shared = [k for k in range(7) if {c.left[k], c.right[k]} == {0, 1}]
    assert len(shared) == 1
    lp, rp = side_points(c)
    polys = [shapely.box(0, 0, 1, 1), shapely.box(1, 0, 2, 1)]
    assert np.array_equal(c.left, region_by_polygons(lp, polys))
    assert np.array_equal(c.right, region_by_polygons(rp, polys))


def test_multipolygon_touching_along_an_edge():
    g = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(1, 0, 2, 1, ccw=False)])
    c = PRCC.from_shapely(g)
    lp, rp = side_points(c)
    assert np.array_equal(c.left, region_by_polygons(lp, list(g.geoms)))
    assert np.array_equal(c.right, region_by_polygons(rp, list(g.geoms)))


def test_tangent_circles_meeting_a_line_are_valid():
    # circles of radius 1 above, 1/2 above, 1 below, all tangent to y = 0 at the origin (zero angle)
    arcs = []
    for cy, r in ((1, 1), (0.5, 0.5), (-1, 1)):
        arcs += [CircleArc((0, cy), r, -math.pi / 2, math.pi / 2), CircleArc((0, cy), r, math.pi / 2, 3 * math.pi / 2)]
    c = PRCC.from_curves([Line((-2, 0), (0, 0)), Line((0, 0), (2, 0))] + arcs)
    assert len(c.region_names) == 3
    origin = int(np.flatnonzero(np.all(np.abs(c.points) < 1e-12, axis=1))[0])
    assert c.acute_corners()[origin]
    # reference regions: crescent, small disk, lower disk
    big, small, low = (shapely.Point(0, 1).buffer(1, 256), shapely.Point(0, 0.5).buffer(0.5, 256),
                       shapely.Point(0, -1).buffer(1, 256))
    for xy, want in (((0, 1.5), big.difference(small)), ((0, 0.5), small), ((0, -1), low)):
        assert shapely.contains_xy(want, *xy)
    r = c.region_at([(0, 1.5), (0, 0.5), (0, -1), (0, 2.5)])
    assert len(set(r[:3].tolist())) == 3 and r[3] == -1
    lp, rp = side_points(c, 1e-3)
    for pts, got in ((lp, c.left), (rp, c.right)):
        assert np.array_equal(got, c.region_at(pts))


def test_from_faces_with_arcs_left_right_by_point_in_polygon():
    outer = [Line((-2, -2), (2, -2)), Line((2, -2), (2, 2)), Line((2, 2), (-2, 2)), Line((-2, 2), (-2, -2))]
    hole = [CircleArc((0, 0), 1, 0, math.pi), CircleArc((0, 0), 1, math.pi, 2 * math.pi)]
    disk = [hole[1], hole[0]]  # the same objects, another face: the hole is filled by face 1
    c = PRCC.from_faces([[outer, hole], [disk]])
    assert len(c.curves) == 6
    ref = [shapely.box(-2, -2, 2, 2).difference(shapely.Point(0, 0).buffer(1, 512)),
           shapely.Point(0, 0).buffer(1, 512)]
    lp, rp = side_points(c, 1e-3)
    assert np.array_equal(c.left, region_by_polygons(lp, ref))
    assert np.array_equal(c.right, region_by_polygons(rp, ref))


def test_seeds_and_holes_like_triangle():
    curves = square(0, 0, 3, 3) + square(1, 1, 2, 2, ccw=False) + square(4, 0, 5, 1)
    c = PRCC.from_curves(curves, holes=[(1.5, 1.5)], regions=[(0.5, 0.5, "ring", 0.1)])
    r = c.region_at([(0.5, 0.5), (1.5, 1.5), (4.5, 0.5), (10, 10)])
    assert [c.region_names[k] if k >= 0 else None for k in r] == ["ring", None, "default", None]
    assert c.region_max_area[c.region_names.index("ring")] == 0.1


# --------------------------------------------------------------------------- acute corners
@pytest.mark.parametrize("deg, acute", [(1, True), (5, True), (89, True), (90, False), (91, False),
                                        (180, False), (300, True), (359, True)])
def test_acute_corner_of_two_segments(deg, acute):
    t = math.radians(deg)
    c = PRCC.from_curves([Line((0, 0), (1, 0)), Line((0, 0), (math.cos(t), math.sin(t)))])
    assert c.acute_corners().tolist() == [acute, False, False]


def test_acute_corner_of_arcs_and_a_triangle():
    tri = PRCC.from_shapely(shapely.Polygon([(0, 0), (1, 0), (0.5, 0.2)]))  # angles 21.8, 21.8, 136.4
    want = [True, True, False]
    got = tri.acute_corners()
    for p, w in zip([(0, 0), (1, 0), (0.5, 0.2)], want):
        assert got[int(np.argmin(np.hypot(*(tri.points - p).T)))] == w
    # an arc tangent to a line at their common end: zero angle
    c = PRCC.from_curves([CircleArc((0, 1), 1, -math.pi / 2, 0), Line((0, 0), (2, 0))])
    assert c.acute_corners()[0]
    # a smooth join (180 degrees) is not acute
    c = PRCC.from_curves([CircleArc((0, 1), 1, -math.pi / 2, 0), Line((0, 0), (-2, 0))])
    assert not c.acute_corners().any()


# --------------------------------------------------------------------------- presplit, lfs0, packing
def test_presplit_bounds_total_variation_and_keeps_attributes():
    outer = square(-2, -2, 2, 2)
    circle = [CircleArc((0, 0), 1, 0, 2 * math.pi)]
    c = PRCC.from_faces([[outer, circle]], sources=[[[10, 11, 12, 13], [20]]], region_names=["plate"])
    assert c.ends[4, 0] == c.ends[4, 1]  # the closed circle
    s = c.presplit(0.5)
    assert all(k.total_variation() <= 0.5 + 1e-12 for k in s.curves)
    pieces = np.flatnonzero(s.source == 20)
    assert len(pieces) >= math.ceil(2 * math.pi / 0.5)
    assert set(s.source.tolist()) == {10, 11, 12, 13, 20}
    assert np.allclose(np.hypot(*s.points[s.ends[pieces, 0]].T), 1.0, atol=1e-12)
    assert (s.right[pieces] == 0).all() and (s.left[pieces] == -1).all()
    lp, rp = side_points(s, 1e-3)
    ref = [shapely.box(-2, -2, 2, 2).difference(shapely.Point(0, 0).buffer(1, 512))]
    assert np.array_equal(s.left, region_by_polygons(lp, ref))
    assert np.array_equal(s.right, region_by_polygons(rp, ref))
    assert not (s.acute_corners()[len(c.points):]).any()  # split points are smooth


def test_lfs0_against_scipy():
    rng = np.random.default_rng(1)
    pts = rng.random((40, 2))
    c = PRCC.from_curves([], points=pts)
    d = cdist(pts, pts)
    np.fill_diagonal(d, np.inf)
    assert np.allclose(c.lfs0(), d.min(axis=1))


def test_packed_arrays():
    c = PRCC.from_curves([CircleArc((0, 0), 1, 0, math.pi), Line((-1, 0), (1, 0))])
    p = c.packed()
    assert p.kind.tolist() == [1, 0] and p.off.shape == (3,) and p.data.dtype == np.float64
    assert p.t0.tolist() == [0.0, 0.0] and p.t1.tolist() == [math.pi, 1.0]
    assert p.ends.dtype == np.int64 and p.max_length.tolist() == [np.inf, np.inf]
    assert c.size == pytest.approx(math.hypot(2, 1), rel=1e-9)


# --------------------------------------------------------------------------- properties
def _exact_segments_meet(a, b, c, d):
    """Closed segments ab and cd intersect (exact, on Fractions)."""
    a, b, c, d = ([Fraction(v) for v in p] for p in (a, b, c, d))

    def orient(p, q, r):
        s = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        return (s > 0) - (s < 0)

    def on(p, q, r):
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    return any(o == 0 and on(p, q, r) for o, p, q, r in ((o1, a, b, c), (o2, a, b, d), (o3, c, d, a), (o4, c, d, b)))


coord = st.integers(0, 6).map(float)
seg = st.tuples(st.tuples(coord, coord), st.tuples(coord, coord)).filter(lambda s: s[0] != s[1])


@settings(max_examples=examples(150), deadline=None)
@given(seg, seg)
@pytest.mark.slow
def test_two_segments_valid_iff_exactly_disjoint_or_sharing_an_end(s1, s2):
    shared = {s1[0], s1[1]} & {s2[0], s2[1]}
    if len(shared) == 2:
        expect_valid = False
    elif shared:
        v = shared.pop()
        f1 = s1[1] if s1[0] == v else s1[0]
        f2 = s2[1] if s2[0] == v else s2[0]
        # meeting only at v: neither far end lies on the other segment
        expect_valid = not (_exact_segments_meet(v, f1, f2, f2) or _exact_segments_meet(v, f2, f1, f1))
    else:
        expect_valid = not _exact_segments_meet(*s1, *s2)
    try:
        PRCC.from_curves([Line(*s1), Line(*s2)])
        valid = True
    except GeometryError:
        valid = False
    assert valid == expect_valid


@settings(max_examples=examples(25), deadline=None)
@given(st.lists(st.floats(0.3, 1.0), min_size=3, max_size=12), st.floats(0, 2 * math.pi))
@pytest.mark.slow
def test_star_polygons_regions_match_shapely(radii, phase):
    n = len(radii)
    xy = [(r * math.cos(phase + 2 * math.pi * k / n), r * math.sin(phase + 2 * math.pi * k / n))
          for k, r in enumerate(radii)]
    geom = shapely.Polygon(xy).difference(shapely.box(-0.1, -0.1, 0.1, 0.1))
    c = PRCC.from_shapely(geom)
    lp, rp = side_points(c, 1e-6)
    assert np.array_equal(c.left, region_by_polygons(lp, [geom]))
    assert np.array_equal(c.right, region_by_polygons(rp, [geom]))


@pytest.mark.slow
def test_validation_speed_10k_segments():
    n = 71
    segs = [Line((i, j), (i, j + 1)) for i in range(n + 1) for j in range(n)]
    segs += [Line((i, j), (i + 1, j)) for j in range(n + 1) for i in range(n)]
    t = time.perf_counter()
    c = PRCC.from_curves(segs)
    elapsed = time.perf_counter() - t
    assert len(c.curves) == 10224 and len(c.region_names) == n * n
    assert elapsed < 5.0  # ~0.6 s measured on the 2-core dev box


def test_acute_corner_across_the_angle_wraparound_la_poly_vertex_99():
    # Regression: Triangle's la.poly vertex 99 has curves leaving at 176.8, 6.7 and -174.8
    # degrees; the acute pair (8.4 degrees apart) straddles the -180/180 cut and was missed,
    # so refinement ran away next to it.
    import math

    from cad_cornerlop.curves import Line
    from cad_cornerlop.prcc import PRCC

    def ray(deg):
        return (math.cos(math.radians(deg)), math.sin(math.radians(deg)))

    o = (0.0, 0.0)
    curves = [Line(ray(176.78), o), Line(o, ray(6.74)), Line(ray(-174.81), o)]
    c = PRCC(np.array([o, ray(176.78), ray(6.74), ray(-174.81)]), curves,
             [(1, 0), (0, 2), (3, 0)])
    acute = c.acute_corners()
    assert acute[0]
    assert not acute[1:].any()  # single curve ends are not corners


# --------------------------------------------------------------------------- issue 13 inputs
@pytest.mark.parametrize("off, r", [(1.5e6, 0.01), (1.5e6, 0.001), (1e8, 0.001)])
def test_far_from_origin_keeps_the_hole_a_hole(off, r):
    """Survey coordinates: the loop orientations are shoelace sums, taken about the model
    (on raw coordinates at 1.5e6 a 0.01 hole's area cancels and the hole was meshed instead)."""
    import cad_cornerlop as cl

    g = shapely.box(off, off, off + 2, off + 2).difference(shapely.Point(off + 1.3, off + 1.2).buffer(r, 8))
    c = PRCC.from_shapely(g)
    assert c.region_at([(off + 1.3, off + 1.2), (off + 0.5, off + 0.5)]).tolist() == [-1, 0]
    m = cl.mesh(g, max_area=0.05)
    assert shapes.mesh_area(m) == pytest.approx(g.area, rel=1e-9)
    assert m.points.min(0) == pytest.approx((off, off), abs=1e-6)


def test_unit_square_at_1e8():
    import cad_cornerlop as cl

    m = cl.mesh(shapely.box(1e8, 1e8, 1e8 + 1, 1e8 + 1), max_area=0.1)
    assert shapes.mesh_area(m) == pytest.approx(1.0, rel=1e-9)


PINCHED = {
    "hole touches a side": shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(2, 0), (3, 1), (1, 1)]]),
    "hole touches a corner": shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(0, 0), (2, 1), (1, 2)]]),
    "two holes touch": shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)],
                                       [[(1, 1), (2, 2), (1, 3)], [(2, 2), (3, 1), (3, 3)]]),
}


@pytest.mark.parametrize("name", PINCHED)
def test_pinched_polygons_mesh(name):
    """Shapely-valid polygons whose loops touch at one point: a zero input angle, meshed."""
    import cad_cornerlop as cl

    g = PINCHED[name]
    assert g.is_valid
    m = cl.mesh(g, max_area=0.1)
    assert shapes.mesh_area(m) == pytest.approx(g.area, rel=1e-12)
    hole = np.array([h.representative_point().coords[0] for h in map(shapely.Polygon, g.interiors)])
    assert (m.prcc.region_at(hole) == -1).all()
    cen = m.points[m.triangles].mean(1)
    assert shapely.contains_xy(g, cen[:, 0], cen[:, 1]).all()


def test_vertices_closer_than_the_tolerance_merge():
    """A polygon side with two vertices 1e-10 apart: the 1e-10 piece is merged away."""
    import cad_cornerlop as cl

    g = shapely.Polygon([(0, 0), (1, 0), (1 + 1e-10, 0), (2, 0), (2, 1), (0, 1)])
    c = PRCC.from_shapely(g)
    assert len(c.curves) == 5 and len(c.points) == 5
    assert shapes.mesh_area(cl.mesh(g, max_area=0.1)) == pytest.approx(2.0, rel=1e-9)


def test_line_end_snapped_onto_an_arc_stays_on_the_arc():
    """A line starting 1e-10 off an arc's end: the shared point is the arc's own end (the line
    is rebuilt through it), so every mesh vertex on the arc is on the arc."""
    import cad_cornerlop as cl

    arc = CircleArc((0, 0), 1.0, 0, math.pi / 2)
    loop = [arc, Line((1e-10, 1 + 1e-10), (-1, 1)), Line((-1, 1), (-1, 0)), Line((-1, 0), (1 - 1e-10, 0))]
    for order in (loop, loop[1:] + loop[:1]):  # whichever curve comes first
        c = PRCC.from_faces([[order]])
        ends = c.points[c.ends[[k for k, cv in enumerate(c.curves) if isinstance(cv, CircleArc)][0]]]
        np.testing.assert_array_equal(ends, np.asarray(arc.point(np.array([arc.t0, arc.t1]))))
        m = cl.mesh(c, max_area=0.05)  # verify() (conftest) checks vertices on the arc to 1e-12
        on_arc = m.edges[m.edge_curve == [k for k, cv in enumerate(c.curves) if isinstance(cv, CircleArc)][0]]
        r = np.hypot(*m.points[np.unique(on_arc)].T)
        assert np.abs(r - 1).max() < 1e-15


def test_presplit_acute_corners_skip_only_conic_cuts():
    """presplit marks the cut points of circles and ellipses (pieces of one conic meet there at
    a straight angle), and acute_corners skips them: the same answer as measuring every end,
    here with acute corners where arcs meet lines and a spline's kink at a knot."""
    from cad_cornerlop import demo

    tip = (math.cos(0.6), math.sin(0.6))  # a 34 degree sector: acute at the centre
    wedge = PRCC.from_faces([[[Line((0, 0), (1, 0)), CircleArc((0, 0), 1.0, 0.0, 0.6), Line(tip, (0, 0))]],
                             [[EllipseArc((3, 0), (1, 0), (0, 0.4), 0.0, 2 * math.pi)]]])
    for prcc, conics in ((demo.plate_with_holes(), True), (wedge, True), (demo.naca4(), False)):
        for tau in (0.5, 0.2):
            pr = prcc.presplit(tau)
            assert pr._smooth_cut[len(prcc.points):].any() == conics  # splines' cuts: measured
            got = pr.acute_corners()
            del pr._smooth_cut
            assert np.array_equal(got, pr.acute_corners())
    assert wedge.presplit(0.2).acute_corners().sum() == 1  # the sector's centre
