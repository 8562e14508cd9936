"""Corner-lopping refinement (Algorithm 1) on straight and curved input.

Every mesh made here is checked by Mesh.verify() (conftest turns the check on in the driver):
exact Delaunay, conformity to the exact curves, orientation, and Lemma 6(2).
"""

import math

import numpy as np
import pytest
import shapely
import triangle
from hypothesis import given, settings, strategies as st

import cad_cornerlop as cl
from cad_cornerlop import Options, PRCC
from cad_cornerlop.bench.refine import max_angle_near_balls
from cad_cornerlop.curves import CircleArc, Line
from cad_cornerlop.refine.driver import refine

import shapes
from hypothesis_profiles import examples


def _areas(m):
    p = m.points[m.triangles]
    return 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                  - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))


def _assert_no_small_angle(m, kappa):
    assert m.angles().min() >= kappa - 1e-9
    assert len(m.quality().below) == 0


def test_box_with_hole_quality_size_and_area():
    g = shapely.box(0, 0, 2, 1).difference(shapely.box(0.5, 0.25, 1.0, 0.75))
    m = cl.mesh(g, max_area=0.002)
    a = _areas(m)
    assert (a > 0).all() and a.max() <= 0.002 * (1 + 1e-12)
    assert math.isclose(a.sum(), g.area, rel_tol=1e-12)  # straight boundary: exact area
    _assert_no_small_angle(m, cl.PROVEN_MIN_ANGLE)  # no acute input corner
    assert len(m.lopped) == 0
    # the hole stays empty
    cen = m.points[m.triangles].mean(1)
    assert not shapely.contains_xy(shapely.box(0.5, 0.25, 1.0, 0.75), cen[:, 0], cen[:, 1]).any()


@pytest.mark.parametrize("kappa", [25.0, 30.0, 33.0])
def test_angles_above_the_proof_on_ordinary_input(kappa):
    g = shapely.box(0, 0, 3, 1).difference(shapely.Point(1.5, 0.5).buffer(0.3, 32))
    m = cl.mesh(g, min_angle=kappa)
    _assert_no_small_angle(m, kappa)


@pytest.mark.parametrize("deg", [1.0, 5.0, 15.0])
def test_tiny_input_angles_are_lopped_and_explained(deg):
    m = refine(shapes.wedge(deg), Options())
    assert 0 in m.lopped  # the apex is an acute corner
    q = m.quality()
    # the smallest angle is the input angle itself (one triangle fills the apex: nothing
    # splits it further) and Lemma 6(2) explains it
    assert q.min_angle == pytest.approx(deg, abs=1e-9)
    assert len(q.unexplained) == 0
    r = m.ball_radius[list(m.lopped).index(0)]
    far = np.hypot(*m.points[m.triangles[q.below]].reshape(-1, 2).T).max()
    assert far <= 2 * r * (1 + 1e-12)


def test_near_parallel_segments():
    # a long sliver slot: two nearly parallel sides 1e-3 apart at one end
    g = shapely.Polygon([(0, 0), (10, 0), (10, 0.01), (0, 0.001)])
    m = cl.mesh(g)
    assert len(m.quality().unexplained) == 0
    assert math.isclose(_areas(m).sum(), g.area, rel_tol=1e-10)


def test_curved_boundary_vertices_on_the_true_circle():
    m = refine(shapes.disk(1.0), Options(max_area=0.01))
    on = m.points[np.unique(m.edges)]
    assert np.abs(np.hypot(on[:, 0], on[:, 1]) - 1.0).max() < 4e-16
    _assert_no_small_angle(m, cl.PROVEN_MIN_ANGLE)
    # the inscribed polygon's area tends to pi from below
    assert math.pi - 0.05 < _areas(m).sum() < math.pi


@pytest.mark.parametrize("make", [shapes.ellipse_in_box, shapes.slot, shapes.spline_blob])
def test_curved_faces(make):
    prcc = make()
    m = refine(prcc, Options(max_area=0.05))
    assert len(m.quality().unexplained) == 0
    # every input curve is covered, and vertices are on it (verify checks this exactly)
    assert set(np.unique(m.edge_curve)) == set(range(len(prcc.curves)))


def test_zero_tangent_angle_figure4():
    prcc = shapes.tangent_figure4()
    acute = prcc.acute_corners()
    o = int(np.argmin(np.hypot(*prcc.points.T)))
    assert acute[o]
    m = refine(prcc, Options())
    assert o in m.lopped
    q = m.quality()
    assert len(q.below) > 0 and len(q.unexplained) == 0
    assert set(q.explained_by) <= set(m.lopped)


def _wedge_over_a_plate():
    """A 10-degree wedge whose apex sits 0.01 above a plate's edge: midpoints of that edge
    (a curve disjoint from the apex) fall in the apex's ball, so rule 11 fires (Lemma 3)."""
    t = math.radians(10)
    wedge = shapely.Polygon([(0, 0), (1, 0), (math.cos(t), math.sin(t))])
    plate = shapely.box(-0.5, -0.3, 0.5, -0.01)
    return shapely.MultiPolygon([wedge, plate])


def test_beta_changes_ball_schedule_but_not_guarantees():
    g = _wedge_over_a_plate()
    m1 = cl.mesh(g, beta=0.5)
    m2 = cl.mesh(g, beta=0.95)
    for m in (m1, m2):
        assert len(m.quality().unexplained) == 0
        # more ball splits than the initial lopping (two curves at each of 3 acute corners)
        assert m.stats["ball_splits"] > 6
    apex = int(np.argmin(np.hypot(*m1.points[: m1.n_input].T)))
    r1 = m1.ball_radius[list(m1.lopped).index(apex)]
    r2 = m2.ball_radius[list(m2.lopped).index(apex)]
    d0 = (math.sqrt(2) - 1) * 0.5  # lfs_0(apex): the plate's corner at (0.5, -0.01) ~ 0.5 away
    assert r1 < 0.6 * d0 and r2 < d0  # both shrank; the ball never holds a point
    for m in (m1, m2):
        p = m.points[apex]
        d = np.hypot(*(m.points - p).T)
        d[apex] = np.inf
        r = m.ball_radius[list(m.lopped).index(apex)]
        assert d.min() >= r * (1 - 1e-12)


def test_angle_bisector_split_mode():
    m = refine(shapes.ellipse_in_box(), Options(split="angle", max_area=0.05))
    assert len(m.quality().unexplained) == 0


def test_multi_face_shared_interface():
    prcc = shapes.two_faces()
    m = refine(prcc, Options(max_area=0.01, region_max_area={1: 0.002}))
    a = _areas(m)
    for r, amax in ((0, 0.01), (1, 0.002)):
        sel = m.regions == r
        assert math.isclose(a[sel].sum(), 1.0, rel_tol=1e-12)
        assert a[sel].max() <= amax * (1 + 1e-12)
    shared = [c for c in range(len(prcc.curves)) if prcc.left[c] >= 0 and prcc.right[c] >= 0]
    assert len(shared) == 1
    assert (m.edge_curve == shared[0]).sum() >= 2


def test_size_function_grades_the_mesh():
    def size(x, y):
        return 0.02 + 0.3 * np.hypot(x, y)

    m = refine(shapes.disk(1.0), Options(size=size))
    cen = m.points[m.triangles].mean(1)
    h = size(cen[:, 0], cen[:, 1])
    assert (_areas(m) <= math.sqrt(3) / 4 * h * h * (1 + 1e-9)).all()
    near = np.hypot(cen[:, 0], cen[:, 1]) < 0.2
    far = np.hypot(cen[:, 0], cen[:, 1]) > 0.8
    assert _areas(m)[near].mean() < 0.2 * _areas(m)[far].mean()


def test_per_curve_max_edge():
    prcc = PRCC.from_shapely(shapely.box(0, 0, 1, 1))
    bottom = int(np.flatnonzero(np.abs(prcc.points[prcc.ends][:, :, 1]).max(1) == 0)[0])
    m = refine(prcc, Options(max_edge={bottom: 0.05}))
    e = m.edges[m.edge_curve == bottom]
    lengths = np.hypot(*(m.points[e[:, 1]] - m.points[e[:, 0]]).T)
    assert lengths.max() <= 0.05 and len(e) >= 20


def test_point_cap_raises_with_the_partial_mesh():
    with pytest.raises(cl.RefinementError, match="max_points=60") as err:
        cl.mesh(shapely.box(0, 0, 1, 1), max_area=1e-4, max_points=60)
    part = err.value.result
    assert part is not None and not part.completed and part.n_points >= 60


def test_bad_options_are_value_errors():
    with pytest.raises(ValueError, match="beta"):
        Options(beta=1.0)
    with pytest.raises(ValueError, match="tau"):
        Options(tau=2.0)
    with pytest.raises(ValueError, match="min_angle"):
        Options(min_angle=61)
    for bad in (0.0, 95.0):
        with pytest.raises(ValueError, match="lop_angle"):
            Options(lop_angle=bad)
    with pytest.raises(ValueError, match="size"):
        refine(shapes.disk(), Options(size=lambda x, y: -1.0 + 0 * x))


def test_triangle_example_poly_files():
    for name in ("A", "face", "la"):
        path = triangle.get_data(name)  # noqa: F841  (the data dict, for the reference mesh)
        import os

        fn = os.path.join(os.path.dirname(triangle.__file__), "data", name + ".poly")
        m = cl.mesh(fn)
        assert len(m.quality().unexplained) == 0
        ref = triangle.triangulate(triangle.load(os.path.dirname(fn), name), "pq20.7")
        rp = ref["vertices"][ref["triangles"]]
        ref_area = 0.5 * np.abs((rp[:, 1, 0] - rp[:, 0, 0]) * (rp[:, 2, 1] - rp[:, 0, 1])
                                - (rp[:, 1, 1] - rp[:, 0, 1]) * (rp[:, 2, 0] - rp[:, 0, 0])).sum()
        assert math.isclose(_areas(m).sum(), ref_area, rel_tol=1e-9)


@settings(max_examples=examples(12), deadline=None)
@given(st.lists(st.floats(0.3, 1.0), min_size=5, max_size=14), st.floats(0.0, 1.0))
def test_random_star_polygons(radii, phase):
    n = len(radii)
    ang = phase + np.arange(n) * 2 * np.pi / n
    pts = np.c_[np.array(radii) * np.cos(ang), np.array(radii) * np.sin(ang)]
    g = shapely.Polygon(pts)
    m = cl.mesh(g, max_area=0.02)
    assert math.isclose(_areas(m).sum(), g.area, rel_tol=1e-9)
    assert len(m.quality().unexplained) == 0


@settings(max_examples=examples(14), deadline=None)
@given(st.lists(st.floats(0.3, 1.0), min_size=5, max_size=14), st.floats(0.0, 1.0),
       st.sampled_from([dict(steiner="optimal"), dict(steiner="optimal", min_angle=30),
                        dict(min_angle=34, offcenter_angle=42, smooth=6),
                        dict(min_angle=30, offcenter_angle=40, steiner="optimal", smooth=3),
                        dict(coarsen=2), dict(min_angle=30, steiner="optimal", coarsen=3, smooth=2),
                        dict(min_angle=30, odt=3, curve_size=1.0)]))
def test_random_star_polygons_with_the_steiner_options(radii, phase, kw):
    """Random star polygons (acute corners included) under optimal points, aimed off-centres,
    smoothing, coarsening and the quality settings (ODT sweeps, curve edges at the size): the domain is covered, kappa holds outside the balls (Lemma 6), and the
    mesh verifies."""
    n = len(radii)
    ang = phase + np.arange(n) * 2 * np.pi / n
    pts = np.c_[np.array(radii) * np.cos(ang), np.array(radii) * np.sin(ang)]
    g = shapely.Polygon(pts)
    m = cl.mesh(g, max_area=0.01, **kw)
    assert math.isclose(_areas(m).sum(), g.area, rel_tol=1e-9)
    assert len(m.quality().unexplained) == 0 and m.verify().ok


@st.composite
def plates(draw):
    """A plate with curved holes and several regions: a W x 1 box, k circles along its middle
    (each a hole, or an inner region sharing its circle with the plate), and maybe a curved top
    side (an arc bulging up)."""
    w = draw(st.floats(1.0, 3.0))
    k = draw(st.integers(1, 3))
    holes, inner = [], []
    for i in range(k):
        cx = (i + 0.5) * w / k
        r = draw(st.floats(0.06, min(0.3, 0.5 * w / k - 0.05)))
        cy = draw(st.floats(0.3 + r * 0.3, 0.7 - r * 0.3))
        circle = [CircleArc((cx, cy), r, 0.0, 2 * math.pi)]
        holes.append(circle)
        if draw(st.booleans()):
            inner.append([circle])
    bulge = draw(st.sampled_from([0.0, 0.0, 0.2, 0.6]))
    if bulge:
        # the arc through (0, 1), (w / 2, 1 + bulge), (w, 1)
        rr = (0.25 * w * w + bulge * bulge) / (2 * bulge)
        c = (0.5 * w, 1 + bulge - rr)
        a0 = math.atan2(1 - c[1], w - c[0])
        top = [CircleArc(c, rr, a0, math.pi - a0)]  # from (w, 1) to (0, 1)
    else:
        top = [Line((w, 1), (0, 1))]
    outer = [Line((0, 0), (w, 0)), Line((w, 0), (w, 1))] + top + [Line((0, 1), (0, 0))]
    faces = [[outer] + holes] + inner
    kw = draw(st.sampled_from([dict(preset="proven"), dict(preset="quality"),
                               dict(preset="proven", ball_arcs=True),
                               dict(preset="proven", coarsen=1)]))
    return PRCC.from_faces(faces), kw


@settings(max_examples=examples(6), deadline=None)
@given(plates())
def test_random_plates_with_curved_holes_and_regions(case):
    """Curves, holes and several regions (not only star polygons): each region's triangles
    cover exactly its area, kappa holds outside the balls, and the mesh verifies."""
    prcc, kw = case
    kw = dict(kw)
    opts = Options.preset(kw.pop("preset"), max_area=0.02, **kw)
    m = refine(prcc, opts)
    assert m.verify().ok and len(m.quality().unexplained) == 0
    a = _areas(m)
    assert (a > 0).all()
    # each region's triangles: its exact area, less the circular segment between each mesh
    # edge on an arc and the arc where the region is on the centre's side, plus it where not
    from cad_cornerlop.curves.measure import region_measures

    q = m.prcc
    want, _ = region_measures(q.curves, q.left, q.right, len(q.region_names))
    for (i, j), c in zip(m.edges[:, :2], m.edge_curve):
        crv = q.curves[c]
        if not isinstance(crv, CircleArc):
            continue
        (x0, y0), (x1, y1), (cx, cy) = m.points[i], m.points[j], crv.center
        theta = 2 * math.asin(min(1.0, math.hypot(x1 - x0, y1 - y0) / (2 * crv.radius)))
        seg = 0.5 * crv.radius ** 2 * (theta - math.sin(theta))
        centre_left = (x1 - x0) * (cy - y0) - (y1 - y0) * (cx - x0) > 0
        lose, gain = (q.left[c], q.right[c]) if centre_left else (q.right[c], q.left[c])
        if lose >= 0:
            want[lose] -= seg
        if gain >= 0:
            want[gain] += seg
    got = np.bincount(m.regions, weights=a, minlength=len(want))
    assert np.allclose(got, want, rtol=1e-9, atol=0), (got, want)


def test_mesh_of_the_same_input_is_deterministic():
    g = shapely.box(0, 0, 1, 2).difference(shapely.Point(0.5, 1).buffer(0.2, 24))
    a = cl.mesh(g, max_area=0.01)
    b = cl.mesh(g, max_area=0.01)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.triangles, b.triangles)


def test_circle_arc_hole_in_square_prcc_by_faces():
    box = [Line((0, 0), (2, 0)), Line((2, 0), (2, 2)), Line((2, 2), (0, 2)), Line((0, 2), (0, 0))]
    hole = [CircleArc((1, 1), 0.5, 0, 2 * math.pi)]
    m = refine(PRCC.from_faces([[box, hole]]), Options(min_angle=30, max_area=0.01))
    _assert_no_small_angle(m, 30.0)
    on = m.points[np.unique(m.edges[m.edge_curve == 4])]
    assert np.abs(np.hypot(on[:, 0] - 1, on[:, 1] - 1) - 0.5).max() < 1e-15


def test_progress_callback_reports_growing_counts():
    seen = []
    m = refine(PRCC.from_shapely(shapely.box(0, 0, 1, 1)), Options(max_area=2e-5),
               progress=lambda n, est: seen.append((n, est)))
    assert len(seen) >= 1
    counts = [n for n, _ in seen]
    assert counts == sorted(counts) and counts[-1] <= m.n_points
    assert all(est >= n for n, est in seen)


@pytest.mark.parametrize("deg", [5.0, 30.0])
def test_max_area_holds_next_to_lopped_corners(deg):
    # the ball radius is capped at half the target edge length, so the triangles rule 13
    # leaves alone inside 2 d(p) are small enough too
    m = refine(shapes.wedge(deg), Options(max_area=1e-3))
    assert len(m.lopped) > 0
    assert _areas(m).max() <= 1e-3 * (1 + 1e-12)
    h = math.sqrt(4e-3 / math.sqrt(3))
    assert (m.ball_radius <= 0.5 * h * (1 + 1e-12)).all()


def test_input_that_encloses_no_region_is_refused():
    # Regression: Triangle's box.poly protects only one side of its outer box with a segment;
    # its only closed face is a hole, so the mesh came back with no triangle and no error.
    import os

    fn = os.path.join(os.path.dirname(triangle.__file__), "data", "box.poly")
    with pytest.raises(cl.GeometryError, match="enclose no region"):
        cl.mesh(fn)


def _sawtooth(n_teeth):
    """A comb whose every corner is acute (the reflex ones count by their 20-degree outer gap)."""
    xs = np.linspace(0, 1, 2 * n_teeth + 1)
    top = [(x, 0.2 + (0.0 if k % 2 == 0 else 0.5)) for k, x in enumerate(xs)]
    return shapely.Polygon([(0, 0), (1, 0)] + top[::-1])


@pytest.mark.parametrize("cap", [50, 1100])
def test_small_point_cap_with_many_lopped_corners(cap):
    # Regression (review): the arrays were sized from max_points, and corner lopping (which runs
    # before the kernel can ask for more room) wrote past their end: a segfault.
    g = _sawtooth(200)
    with pytest.raises(cl.RefinementError, match=f"max_points={cap}"):
        cl.mesh(g, max_points=cap)


def test_max_edge_caps_the_ball_at_a_lopped_corner():
    # Regression (review): with max_edge below d(p) the subcurve p-x was split inside B(p)
    # (against Lemma 3), the ball shrank in steps and left points clustered at its rings.
    # A max_area whose own cap is looser used to replace the max_edge cap instead of adding to it.
    prcc = shapes.wedge(8.0)
    for extra in (dict(), dict(max_area=0.01)):
        m = refine(prcc, Options(max_edge={0: 0.05, 2: 0.05}, **extra))
        apex = list(m.lopped).index(0)
        assert m.ball_radius[apex] <= 0.025 * (1 + 1e-12)
        assert m.stats["ball_splits"] == 2 * len(m.lopped)  # lopping only, no shrinking
        for c in (0, 2):
            e = m.edges[m.edge_curve == c]
            lengths = np.hypot(*(m.points[e[:, 1]] - m.points[e[:, 0]]).T)
            assert lengths.max() <= 0.05 * (1 + 1e-12)


#: Random polygons with steep cone-shaped size functions (found by a stress test): a triangle
#: left alone because its circumcentre was in a ball broke the size bound at its centroid by
#: 3.1% (20.7 deg) and 0.9% (30 deg): the ball was capped by the size at the corner only.
_SIZE_NEAR_BALLS = [
    ([(0.44125, 0.46166), (-0.19905, 0.37662), (-0.39753, 0.26307), (-0.96513, 0.15139),
      (0.50699, -0.76279)],
     [[(-0.14708, 0.18987), (-0.11451, 0.07244), (-0.16707, -0.00167), (-0.11850, 0.00989),
       (-0.25430, -0.11025), (0.06654, 0.03276)],
      [(-0.47486, -0.11463), (-0.41352, -0.01300), (-0.23119, -0.06126)]],
     cl.PROVEN_MIN_ANGLE, (0.029524, 0.385623, 0.279927, -0.141455)),
    ([(0.48803, 0.47703), (0.35587, 0.45778), (0.47277, 0.66532), (0.27035, 0.80556),
      (0.28821, 0.94238), (-0.40664, 0.75834), (-0.21602, 0.24820), (-0.23230, 0.24776),
      (-0.48798, 0.27655), (-0.96849, -0.11816), (-0.57000, -0.11460), (0.13036, -0.59807),
      (0.19143, -0.45709), (0.89692, -0.43790)], [], 30.0, (0.036426, 0.552892, 0.327552, 0.584684)),
]


@pytest.mark.parametrize("case", range(len(_SIZE_NEAR_BALLS)))
@pytest.mark.parametrize("kw", [{}, dict(steiner="optimal"), dict(steiner="optimal", coarsen=True)])
def test_size_bound_holds_next_to_lopped_corners(case, kw):
    shell, holes, kappa, (h0, g, cx, cy) = _SIZE_NEAR_BALLS[case]

    def size(x, y):
        return h0 + g * np.hypot(np.asarray(x) - cx, np.asarray(y) - cy)

    m = cl.mesh(shapely.Polygon(shell, holes), min_angle=kappa, size=size, **kw)
    cen = m.points[m.triangles].mean(1)
    h = size(cen[:, 0], cen[:, 1])
    assert (_areas(m) <= math.sqrt(3) / 4 * h * h * (1 + 1e-9)).all()
    assert len(m.lopped) > 0 and len(m.quality().unexplained) == 0


@pytest.mark.parametrize("theta", [0.013, 0.313])
def test_grading_matches_triangle_conforming_at_30_degrees(theta):
    """The bad-triangle queue serves every triangle at its own shortest-edge priority.

    Triangle slots are reused by each cavity; a slot still queued under its old triangle's
    bucket used to keep that position, so small bad triangles were served late and the mesh
    graded out of a fine boundary ~15% worse than Triangle's conforming (-D) mode, the same
    rules in the same order (1003-1080 points against 889-929 here). Now within 10%.
    """
    n = 256
    ang = np.linspace(0, 2 * np.pi, n + 1)[:-1]
    hole = np.c_[0.5 + 0.25 * np.cos(ang), 0.5 + 0.25 * np.sin(ang)]
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    verts = (np.r_[[(0, 0), (1, 0), (1, 1), (0, 1)], hole] - 0.5) @ rot.T + 0.5
    segs = np.r_[[(0, 1), (1, 2), (2, 3), (3, 0)], [(4 + i, 4 + (i + 1) % n) for i in range(n)]]
    prcc = PRCC.from_curves([Line(verts[a], verts[b]) for a, b in segs], holes=[(0.5, 0.5)])
    m = refine(prcc, Options(min_angle=30.0))
    _assert_no_small_angle(m, 30.0)
    ref = triangle.triangulate(dict(vertices=verts, segments=segs, holes=[(0.5, 0.5)]), "pDq30")
    assert m.n_points <= 1.10 * len(ref["vertices"])


def _corner_angles(prcc):
    """Smallest angle (degrees) between the chords leaving each input point of a straight PRCC."""
    out = {}
    for v in range(len(prcc.points)):
        dirs = [prcc.points[b if a == v else a] - prcc.points[v]
                for a, b in prcc.ends if v in (a, b)]
        ang = sorted(math.atan2(d[1], d[0]) for d in dirs)
        gaps = [(ang[(i + 1) % len(ang)] - ang[i]) % (2 * math.pi) for i in range(len(ang))]
        if len(dirs) >= 2:
            out[v] = math.degrees(min(min(g, 2 * math.pi - g) for g in gaps))
    return out


@pytest.mark.parametrize("kappa", [20.7, 30.0])
def test_lop_angle_lops_only_the_corners_below_it(kappa):
    """lop_angle=60 leaves A.poly's 67 deg corners to Ruppert's rules and lops the 45 deg one;
    the mesh still verifies (Lemma 6) and, on this input, needs fewer points."""
    d = triangle.get_data("A")
    segs = np.asarray(d["segments"], int)
    v = np.asarray(d["vertices"], float)
    prcc = PRCC.from_curves([Line(v[a], v[b]) for a, b in segs])
    ang = _corner_angles(prcc)
    m90 = refine(prcc, Options(min_angle=kappa))
    m60 = refine(prcc, Options(min_angle=kappa, lop_angle=60.0))
    assert sorted(m90.lopped) == sorted(p for p, a in ang.items() if a < 90.0)
    assert sorted(m60.lopped) == sorted(p for p, a in ang.items() if a < 60.0)
    assert 0 < len(m60.lopped) < len(m90.lopped)
    assert len(m60.quality().unexplained) == 0
    assert m60.n_points < m90.n_points


def test_ball_arcs_cut_the_large_angles_at_a_zero_angle_tangency():
    """Section 6's fix on the paper's Figure 4 input (five curves tangent at one point): the
    largest angle near the lopped tangency drops (159 deg without arcs, 136 with, measured)."""
    from cad_cornerlop import demo

    prcc = demo.tangent_curves()
    plain = refine(prcc, Options.preset("proven", tau=0.5))
    arcs = refine(prcc, Options.preset("proven", tau=0.5, ball_arcs=True))
    assert arcs.stats["ball_arc_points"] > 0 and plain.stats["ball_arc_points"] == 0
    assert len(arcs.quality().unexplained) == 0
    assert max_angle_near_balls(arcs) < 150.0 < max_angle_near_balls(plain)
    # the arcs are not input curves: every mesh edge lies on a curve of the PRCC
    assert set(np.unique(arcs.edge_curve)) <= set(range(len(prcc.curves)))


@pytest.mark.parametrize("kappa", [cl.PROVEN_MIN_ANGLE, 30.0])
def test_ball_arcs_do_not_halve_a_ball_into_a_horn(kappa):
    """Two circles internally tangent at the origin inside a box (found by a stress test): the
    arcs could not be made, the ball was halved eight times to 1/256 of its radius, and the
    circles leaving it had to be split down to the horn's width there: max_points (60,000)
    within a second. A ball with a horn is no longer halved for its arcs."""
    R, r, w = 0.6874, 0.6187, 4.0
    c = [(-w, -w), (w, -w), (w, w), (-w, w)]
    prcc = PRCC.from_curves([Line(c[i], c[(i + 1) % 4]) for i in range(4)]
                            + [CircleArc((0.0, R), R, -math.pi / 2, 3 * math.pi / 2),
                               CircleArc((0.0, r), r, -math.pi / 2, 3 * math.pi / 2)])
    opts = dict(min_angle=kappa, max_area=0.0149, max_points=20_000)
    plain = refine(prcc, Options(**opts))
    arcs = refine(prcc, Options(ball_arcs=True, **opts))
    assert arcs.n_points <= 1.1 * plain.n_points
    assert np.array_equal(arcs.ball_radius, plain.ball_radius)
    assert len(arcs.quality().unexplained) == 0


@pytest.mark.parametrize("gap", [0.05, 0.01])
def test_ball_arcs_are_retired_and_remade_when_a_ball_shrinks(gap):
    """A 10-degree wedge over a plate whose corner (1, -gap) sits under the wedge's corner
    (1, 0): after the arcs are made, a midpoint on the plate (a curve disjoint from the
    corner) enters the ball, rule 11 shrinks it, its arcs are retired (their points stay) and
    new ones are made at the new radius; the mesh still verifies and no point is in a ball."""
    t = math.radians(10.0)
    wedge = shapely.Polygon([(0, 0), (1, 0), (math.cos(t), math.sin(t))])
    plate = shapely.box(-1.0, -0.3, 1.0, -gap)
    m = cl.mesh(shapely.MultiPolygon([wedge, plate]), ball_arcs=True)
    assert m.stats["ball_arcs_retired"] >= 1 and m.stats["ball_arc_points"] > 0
    assert len(m.quality().unexplained) == 0
    for p, r in zip(m.lopped, m.ball_radius):
        d = np.hypot(*(m.points - m.points[p]).T)
        d[p] = np.inf
        assert d.min() >= r * (1 - 1e-12)


def test_smoothing_raises_the_smallest_angle_and_keeps_every_guarantee():
    """A plate with a circular hole, kappa 30: smoothing (points move, flips restore Delaunay,
    rules 11-13 run again) lifts the smallest angle; the mesh verifies and the area bound holds."""
    plate = shapely.box(0, 0, 2, 1).difference(shapely.Point(0.7, 0.5).buffer(0.25, 64))
    plain = cl.mesh(plate, min_angle=30, max_area=2e-3)
    smooth = cl.mesh(plate, min_angle=30, max_area=2e-3, smooth=6)
    assert smooth.angles().min() > plain.angles().min() + 2.0
    assert _areas(smooth).max() <= 2e-3
    # points on the circle slid along it: still on the exact curve
    on = np.unique(smooth.edges)
    r = np.hypot(smooth.points[on, 0] - 0.7, smooth.points[on, 1] - 0.5)
    near_hole = r < 0.3
    assert near_hole.sum() > 20 and np.abs(r[near_hole] - 0.25).max() < 1e-12
    # points on the outer edges (the convex hull) slid too, and stay on their lines exactly
    outer = on[r > 0.3]
    x, y = smooth.points[outer].T
    assert (np.minimum.reduce([x, 2 - x, y, 1 - y]) == 0.0).all()
    before = {tuple(q) for q in plain.points[np.unique(plain.edges)]}
    assert sum(tuple(q) not in before for q in smooth.points[outer]) > 5


@pytest.mark.parametrize("deg", [5.0, 15.0])
def test_smoothing_next_to_lopped_corners(deg):
    t = math.radians(deg)
    wedge = shapely.Polygon([(0, 0), (1, 0), (math.cos(t), math.sin(t))])
    m = cl.mesh(wedge, max_area=1e-3, smooth=4)
    assert len(m.quality().unexplained) == 0
    assert _areas(m).max() <= 1e-3


def test_smoothing_with_a_size_function_keeps_the_size():
    size = lambda x, y: 0.02 + 0.1 * x  # noqa: E731
    m = cl.mesh(shapely.box(0, 0, 1, 1), size=size, smooth=4)
    p = m.points[m.triangles]
    c = p.mean(1)
    h = size(c[:, 0], c[:, 1])
    assert (_areas(m) <= math.sqrt(3) / 4 * h * h * (1 + 1e-9)).all()


def test_bad_smooth_values_are_refused():
    for bad in (-1, 2.5, True, 5000, "3"):
        with pytest.raises(ValueError, match="smooth"):
            Options(smooth=bad)
        with pytest.raises(ValueError, match="smooth"):
            cl.mesh(shapely.box(0, 0, 1, 1), smooth=bad)
    assert Options(smooth=np.int64(2)).smooth == 2


def _share_below(m, deg):
    """Fraction of triangles with an angle below ``deg``."""
    a = m.angles()
    return float((a.min(axis=1) < deg).mean()) if a.ndim == 2 else float((a < deg).mean())


def test_offcenters_aimed_higher_leave_fewer_triangles_just_above_kappa():
    """offcenter_angle=42 at kappa 34: the off-centres sit nearer the shortest edge, so far fewer
    triangles end between 34 and 38 degrees (what smoothing must lift); kappa and every
    guarantee hold, and with smoothing the mesh reaches 37 degrees."""
    plate = shapely.box(0, 0, 2, 1).difference(shapely.Point(0.7, 0.5).buffer(0.25, 64))
    plain = cl.mesh(plate, "proven", min_angle=34, max_area=5e-4)
    aimed = cl.mesh(plate, "proven", min_angle=34, max_area=5e-4, offcenter_angle=42)
    _assert_no_small_angle(aimed, 34)
    assert _areas(aimed).max() <= 5e-4
    assert _share_below(aimed, 38) < 0.75 * _share_below(plain, 38)
    smooth = cl.mesh(plate, "proven", min_angle=34, max_area=5e-4, offcenter_angle=42, smooth=6)
    assert smooth.angles().min() > 37.0


def test_optimal_steiner_points_keep_kappa_and_use_no_more_points():
    """steiner='optimal' (the bisector point whose new triangles all meet kappa, farthest
    first): every guarantee holds, and on the square with a 256-gon hole it needs fewer points
    than the off-centres (measured 500 against 516 at 20.7 deg, 906 against 916 at 30)."""
    from cad_cornerlop.bench.refine import square_with_polygon_hole
    from cad_cornerlop.io.poly import from_triangle

    prcc = from_triangle(square_with_polygon_hole())
    for kappa in (cl.PROVEN_MIN_ANGLE, 30.0):
        off = refine(prcc, Options(min_angle=kappa))
        opt = refine(prcc, Options(min_angle=kappa, steiner="optimal"))
        _assert_no_small_angle(opt, kappa)
        assert opt.n_points <= off.n_points
    # next to lopped corners and curves too
    for m in (cl.mesh(shapes.wedge(5.0), steiner="optimal", min_angle=30),
              cl.mesh(shapes.disk(), steiner="optimal", max_area=0.01)):
        assert m.verify().ok


#: A random polygon (found by a stress test) with a 100 deg corner at (0.692, 0.600). At 33 deg
#: optimal points first diverged there (B = 1 / (2 sin kappa) < 1 let candidates sit nearer
#: than the shortest edge); with the off-centres, the edges at the corner were halved in turn
#: down to 1e-16 (a second stress test), which the run reported as finished.
_CORNER_100 = [(0.3752, 0.0776), (0.6803, 0.4755), (0.6921, 0.5997), (0.3407, 0.6967),
               (-0.4135, 0.9011), (-0.2735, 0.3293), (-0.3610, 0.1859), (-0.6528, -0.1137),
               (-0.4827, -0.4856), (-0.2324, -0.3273), (-0.2767, -0.7409), (0.4123, -0.6700),
               (0.5042, -0.3988)]
_CORNER_100_HOLES = [[(0.1607, 0.1149), (0.2304, 0.2465), (0.1152, 0.3153), (0.0674, 0.2842),
                      (0.0222, -0.0807), (0.1382, 0.0463)],
                     [(-0.1578, -0.2597), (-0.0522, -0.3252), (0.1695, -0.2698)]]


def _no_cascade(m, shortest):
    q = m.quality()  # below kappa only inside twice a ball (the inputs have acute corners)
    assert m.completed and len(q.unexplained) == 0
    e = m.edges
    assert np.hypot(*(m.points[e[:, 0]] - m.points[e[:, 1]]).T).min() > shortest


@pytest.mark.parametrize("steiner", ["optimal", "offcenter"])
def test_a_100_degree_corner_above_30_degrees(steiner):
    """With concentric shells above 30 deg the meshes at 32 and 33 deg, with off-centres or
    circumcentres, with or without a size function, have no edge cascade at the corner."""
    poly = shapely.Polygon(_CORNER_100, _CORNER_100_HOLES)

    def size(x, y):
        return 0.0254 + 0.3762 * np.hypot(np.asarray(x) - 0.8485, np.asarray(y) - 0.5402)

    for kw in (dict(size=size), dict()):
        for kappa in (32.0, 33.0, 34.0):
            for off in (True, False):
                _no_cascade(cl.mesh(poly, min_angle=kappa, steiner=steiner, offcenters=off,
                                    **kw), 1e-3)


@pytest.mark.parametrize("kw", [{}, dict(steiner="optimal"), dict(offcenters=False)])
def test_concentric_shells_at_a_100_degree_corner_above_32_degrees(kw):
    """A 100 deg corner above ~32 deg (found by a stress test): with midpoint splits the corner
    triangle cannot meet kappa at the ratio its two edges settle at (1 : 1.41), each new point
    is rejected for encroaching one of them, and the two are halved in turn: the refinement
    ran down to 1e-16 and stopped "stuck in floating point", or, on the triangle, finished with
    150 points within 1e-12 of the corner. Above 30 deg a subcurve with one input end is now
    split at a power-of-two distance from it (Triangle's concentric shells): the two edges at
    the corner reach equal lengths and the corner triangle is good. Triangle itself: 6 points."""
    pent = shapely.Polygon([(0, 0), (-0.12155, 0.68937), (0.37845, 1.0), (1.3, 0.6), (1.0, 0.0)])
    tri = shapely.Polygon([(0.68031, 0.47548), (0.69209, 0.59970), (0.34066, 0.69667)])
    for g in (pent, tri):
        for kappa in (32.8, 33.0, 34.0):
            m = cl.mesh(g, min_angle=kappa, **kw)
            _no_cascade(m, 1e-2)
            assert m.n_points < 60


def test_bad_steiner_options_are_refused():
    for kw in (dict(offcenter_angle=0.0), dict(offcenter_angle=60.0), dict(offcenter_angle=-5),
               dict(steiner="circumcentre")):
        with pytest.raises(ValueError, match=next(iter(kw))):
            Options(**kw)
        with pytest.raises(ValueError, match=next(iter(kw))):
            cl.mesh(shapely.box(0, 0, 1, 1), **kw)


@pytest.mark.slow
def test_arrays_grow_one_kind_at_a_time():
    """grow() doubles only the nearly full capacities (vertices, triangles or subcurves); the
    subcurve arrays start from the boundary estimate, so a fine max_edge on one curve makes
    them grow alone, and the mesh is right (verified, every edge on the curve short)."""
    from cad_cornerlop.refine import _state as S

    box = shapely.box(0, 0, 1, 1)
    prcc = PRCC.from_shapely(box)
    st = S.allocate(4, 1000, 2016, 5000, (np.zeros(1, np.int64), np.zeros(2, np.int64),
                                          np.zeros(0), np.zeros(1, np.int64),
                                          np.zeros(1, np.int64), np.full(1, np.inf)),
                    np.full(1, np.inf), np.zeros(S.N_PAR), 10_000)
    st.cnt[S.NV] = 990
    g = S.grow(st, 16)
    assert (len(g.xy), len(g.tri), len(g.sa), len(g.inext)) == (2000, 2016, 5000, 10000)
    st.cnt[S.NV] = 10
    st.cnt[S.NS] = 4990
    g = S.grow(st, 16)
    assert (len(g.xy), len(g.tri), len(g.sa), len(g.inext)) == (1000, 2016, 10000, 20000)
    st.cnt[S.NS] = 10
    g = S.grow(st, 16)  # nothing full: everything doubles (a caller needing more than the margin)
    assert (len(g.xy), len(g.tri), len(g.sa)) == (2000, 4032, 10000)
    curve = next(i for i, c in enumerate(prcc.curves) if abs(c.point(c.t0)[1]) < 1e-12
                 and abs(c.point(c.t1)[1]) < 1e-12)
    m = cl.mesh(prcc, max_area=0.05, max_edge={curve: 1e-4})
    on = m.edges[m.edge_curve == curve]
    length = np.hypot(*(m.points[on[:, 0]] - m.points[on[:, 1]]).T)
    assert len(on) >= 10_000 and length.max() <= 1e-4 * (1 + 1e-12)
    assert m.verify().ok


@pytest.mark.parametrize("name, kw", [("la", dict(min_angle=30, steiner="optimal")),
                                      ("la", dict(min_angle=30)), ("A", dict(min_angle=30)),
                                      ("face", dict(smooth=4, max_area=0.05))])
@pytest.mark.slow
def test_rounds_leave_nothing_a_full_requeue_would_split(name, kw, monkeypatch):
    """The final rounds re-queue only the triangles rule 13 skipped (in a ball, or no room in
    floating point) and, after smoothing, the rewritten ones; the mesh must be the one that
    re-queuing every bad triangle each round gives. (A gate on ball splits alone missed a
    skipped triangle that a later insertion had freed: la.poly at 30 deg, steiner='optimal',
    1163 points against 1164, a 27.7 deg triangle left.)"""
    from cad_cornerlop.refine import _kernel as K, _queues as Q, driver

    from cad_cornerlop.io.poly import from_triangle

    prcc = from_triangle(triangle.get_data(name))
    fast = refine(prcc, Options(**kw))

    def full_rounds(st, status, opts, regmax, margin, work, progress, est, drops):
        for _ in range(driver._MAX_ROUNDS):
            if status != K.DONE:
                break
            nv0 = int(st.cnt[driver.S.NV])
            if Q.requeue_bad(st) == 0:
                break
            st, status = driver._run(st, margin, work, progress, est)
            if int(st.cnt[driver.S.NV]) == nv0:
                break
        return st, status

    monkeypatch.setattr(driver, "_rounds", full_rounds)
    monkeypatch.setattr(Q, "requeue_some", lambda st, ts: Q.requeue_all(st))
    full = refine(prcc, Options(**kw))
    assert fast.n_points == full.n_points
    np.testing.assert_array_equal(fast.points, full.points)
