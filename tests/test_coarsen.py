"""coarsen=True: Steiner points the finished mesh does not need are removed, guarantees kept.

Every mesh here also goes through Mesh.verify() in the driver (conftest): exact Delaunay, the
curves as unions of edges with empty closed diametral disks, vertices on the exact curves,
orientation, regions, and Lemma 6(2) for every triangle below kappa.
"""

import math

import numpy as np
import pytest
import shapely
import triangle
from scipy.spatial import cKDTree
from hypothesis import given, reject, settings, strategies as st

import cad_cornerlop as cl
from cad_cornerlop import InputError, Options
from cad_cornerlop.bench.refine import square_with_polygon_hole
from cad_cornerlop.io.poly import from_triangle
from cad_cornerlop.cli import main
from cad_cornerlop.refine.driver import refine

import shapes
from hypothesis_profiles import examples


def _areas(m):
    p = m.points[m.triangles]
    return 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                  - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))


def _pair(source, **kw):
    def make(**k):
        return refine(source, Options(**k)) if isinstance(source, cl.PRCC) else cl.mesh(source, **k)

    return make(**kw), make(coarsen=True, **kw)


def _same_input_points(plain, fewer):
    assert fewer.n_input == plain.n_input
    assert np.array_equal(fewer.points[: fewer.n_input], plain.points[: plain.n_input])
    assert np.array_equal(fewer.lopped, plain.lopped)
    assert np.array_equal(fewer.ball_radius, plain.ball_radius)


@pytest.mark.parametrize("name", ["A", "face", "la"])
@pytest.mark.parametrize("kappa", [cl.PROVEN_MIN_ANGLE, 30.0])
def test_triangle_examples_lose_points_and_keep_lemma_6(name, kappa):
    """Triangle's own examples: fewer points, the same input points and balls, nothing below
    kappa that Lemma 6(2) does not explain, and the points add up: input + every point a rule
    added (the repairs after the relaxing smoothing included) - the removed ones."""
    prcc = from_triangle(triangle.get_data(name))
    plain = refine(prcc, Options(min_angle=kappa))
    fewer = refine(prcc, Options(min_angle=kappa, coarsen=True))
    assert fewer.n_points < plain.n_points
    assert plain.stats["coarsened"] == 0 and fewer.stats["coarsened"] >= plain.n_points - fewer.n_points
    for m in (plain, fewer):
        st = m.stats
        added = st["ball_splits"] + st["curve_splits"] + st["steiner_triangle"] + st["ball_arc_points"]
        assert m.n_points == m.n_input + added - st["coarsened"]
    _same_input_points(plain, fewer)
    q = fewer.quality()
    assert len(q.unexplained) == 0
    # the same domain: the areas add up to the same total (straight boundary)
    assert math.isclose(_areas(fewer).sum(), _areas(plain).sum(), rel_tol=1e-12)


def test_points_inside_straight_curves_and_on_the_hull_are_merged_away():
    """On the square with a 256-gon hole some points on the square's sides (the convex hull)
    go; the sides are still tiled by mesh edges on the lines."""
    d = square_with_polygon_hole()
    prcc = from_triangle(d)
    plain, fewer = _pair(prcc, min_angle=cl.PROVEN_MIN_ANGLE)

    def on_square(m):
        p = m.points[np.unique(m.edges[m.edge_curve < 4])]
        return len(p)

    assert on_square(fewer) < on_square(plain)
    assert len(fewer.edges) < len(plain.edges)
    # the outer sides still lie on the lines x, y in {0, 1}
    p = fewer.points[np.unique(fewer.edges[fewer.edge_curve < 4])]
    assert (np.minimum(np.minimum(np.abs(p[:, 0]), np.abs(p[:, 0] - 1)),
                       np.minimum(np.abs(p[:, 1]), np.abs(p[:, 1] - 1))) == 0).all()


def test_curved_boundary_points_stay_on_the_circle():
    """A plate with a round hole: points leave the circle too, the rest are on it exactly."""
    box = [cl.curves.Line((0, 0), (2, 0)), cl.curves.Line((2, 0), (2, 1)),
           cl.curves.Line((2, 1), (0, 1)), cl.curves.Line((0, 1), (0, 0))]
    hole = [cl.curves.CircleArc((1.0, 0.5), 0.3, 0.0, 2 * math.pi)]
    prcc = cl.PRCC.from_faces([[box, hole]])
    # curve_size=None: with the default 0.8 the circle's edges are already at their bound
    # (0.8 of the side at max_area), so no circle point can go
    plain, fewer = _pair(prcc, min_angle=25.0, max_area=0.002, curve_size=None)
    assert fewer.n_points < plain.n_points
    circle = [c for c, crv in enumerate(prcc.curves) if isinstance(crv, cl.curves.CircleArc)]
    sel = np.isin(fewer.edge_curve, circle)
    sel0 = np.isin(plain.edge_curve, circle)
    assert sel.sum() < sel0.sum()  # some circle points were removed
    on = fewer.points[np.unique(fewer.edges[sel])]
    assert np.abs(np.hypot(on[:, 0] - 1.0, on[:, 1] - 0.5) - 0.3).max() < 1e-15
    assert fewer.angles().min() >= 25.0 - 1e-9
    assert _areas(fewer).max() <= 0.002 * (1 + 1e-12)


def test_area_bounds_hold_for_the_new_triangles():
    g = shapely.box(0, 0, 2, 1).difference(shapely.Point(0.7, 0.5).buffer(0.25, 32))
    plain, fewer = _pair(g, max_area=0.004)
    assert fewer.n_points < plain.n_points
    assert _areas(fewer).max() <= 0.004 * (1 + 1e-12)
    assert math.isclose(_areas(fewer).sum(), _areas(plain).sum(), rel_tol=1e-12)
    assert fewer.angles().min() >= cl.PROVEN_MIN_ANGLE - 1e-9


def test_region_bounds_and_the_shared_interface():
    prcc = shapes.two_faces()
    plain, fewer = _pair(prcc, max_area=0.01, region_max_area={1: 0.002})
    assert fewer.n_points < plain.n_points
    a = _areas(fewer)
    for r, amax in ((0, 0.01), (1, 0.002)):
        sel = fewer.regions == r
        assert math.isclose(a[sel].sum(), 1.0, rel_tol=1e-12)
        assert a[sel].max() <= amax * (1 + 1e-12)


def test_size_function_bound_at_every_centroid():
    def size(x, y):
        return 0.02 + 0.1 * np.abs(x)

    plain, fewer = _pair(shapes.disk(1.0), size=size)
    assert fewer.n_points < plain.n_points
    cen = fewer.points[fewer.triangles].mean(1)
    h = size(cen[:, 0], cen[:, 1])
    assert (_areas(fewer) <= math.sqrt(3) / 4 * h * h * (1 + 1e-9)).all()


#: A random polygon with small corners and a steep cone-shaped size function (found by a
#: stress test): coarsening left triangles below kappa with their circumcentre in a ball, as
#: step 13 allows, but rule 13 then inserted their off-centres, which lay outside the balls;
#: the repair shrank a ball and the mesh ended with more points than without coarsening.
_STEEP = shapely.from_wkt(
    "POLYGON ((0.321774727398062 0.1112955377657971, 0.2075039081141891 0.7562450903634519, "
    "-0.4768899788594276 0.5931121711336662, -0.257377791179094 0.3194482954467448, "
    "-0.3999594038380417 0.4181192238288546, 0.1675644986055594 -0.433805878691468, "
    "0.215373054138905 -0.4920124974615018, 0.4698388237830959 -0.643569874915445, "
    "0.4885413235608363 -0.0594955641262912, 0.321774727398062 0.1112955377657971))")


def _steep_size(x, y):
    return 0.0423 + 0.4815 * np.hypot(np.asarray(x) - 0.2552, np.asarray(y) + 0.2595)


@pytest.mark.parametrize("kw", [{}, dict(lop_angle=60.0, steiner="optimal")])
def test_size_function_with_balls_never_adds_points(kw):
    plain, fewer = _pair(_STEEP, min_angle=30.0, size=_steep_size, **kw)
    assert fewer.n_points < plain.n_points
    assert np.array_equal(fewer.ball_radius, plain.ball_radius)  # no ball shrank in a repair
    for m in (plain, fewer):
        _circumcentres_of_bad_triangles_in_balls(m)


def _circumcentres_of_bad_triangles_in_balls(m):
    """Step 13's fixed point, stronger than Lemma 6(2): every triangle below kappa has its
    circumcentre inside a ball B(p) (open disk of radius d(p))."""
    from cad_cornerlop.measures import circumcircles, smallest_angle_below

    p = m.points[m.triangles]
    bad = np.flatnonzero(smallest_angle_below(p, m.min_angle))
    cen, _ = circumcircles(p[bad])
    inside = np.zeros(len(bad), bool)
    for q, r in zip(m.lopped, m.ball_radius):
        inside |= ((cen - m.points[q]) ** 2).sum(1) < r * r
    assert inside.all(), f"{int((~inside).sum())} of {len(bad)} triangles below kappa"


@pytest.mark.parametrize("name", ["A", "face", "la"])
@pytest.mark.parametrize("kw", [{}, dict(steiner="optimal"), dict(offcenters=False),
                                dict(lop_angle=60.0, steiner="optimal", coarsen=True)])
def test_bad_triangles_are_the_ones_step_13_leaves(name, kw):
    for kappa in (cl.PROVEN_MIN_ANGLE, 33.0):
        _circumcentres_of_bad_triangles_in_balls(
            refine(from_triangle(triangle.get_data(name)), Options(min_angle=kappa, **kw)))


@pytest.mark.parametrize("deg", [2.0, 10.0])
def test_next_to_lopped_wedges(deg):
    """Points near a lopped corner may go; whatever is below kappa is still within 2 d(p)."""
    plain, fewer = _pair(shapes.wedge(deg), max_area=0.01)
    assert fewer.n_points < plain.n_points
    _same_input_points(plain, fewer)
    assert len(fewer.quality().unexplained) == 0


def test_with_smoothing_and_optimal_points():
    g = shapely.box(0, 0, 2, 1).difference(shapely.Point(0.7, 0.5).buffer(0.25, 48))
    plain, fewer = _pair(g, min_angle=30, max_area=0.002, steiner="optimal", smooth=3)
    assert fewer.n_points < plain.n_points
    assert fewer.angles().min() >= 30 - 1e-9


@settings(max_examples=examples(60), deadline=None)
@given(st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), min_size=8, max_size=40, unique=True),
       st.integers(0, 10**6))
@pytest.mark.slow
def test_ears_fill_a_removed_star_with_delaunay_triangles(pts, pick):
    """The star of an interior vertex of a Delaunay triangulation of lattice points (many
    cocircular quadruples), emptied: the ears tile it with k - 2 counter-clockwise triangles
    whose circumcircles hold none of the remaining points (exact predicates)."""
    from scipy.spatial import Delaunay

    from cad_cornerlop.engine._predicates import incircle_many, orient2d_many
    from cad_cornerlop.refine._coarsen import MAXK, _ears

    xy = np.asarray(pts, float)
    try:
        d = Delaunay(xy)
    except Exception:
        reject()
    hull = set(d.convex_hull.ravel().tolist())
    inner = [v for v in range(len(xy)) if v not in hull]
    if not inner:
        reject()
    v = inner[pick % len(inner)]
    star = d.simplices[(d.simplices == v).any(1)]
    # the link, counter-clockwise around v
    link = np.unique(star[star != v])
    ang = np.arctan2(xy[link, 1] - xy[v, 1], xy[link, 0] - xy[v, 0])
    link = link[np.argsort(ang)]
    k = len(link)
    out = np.empty((MAXK, 3), np.int64)
    assert _ears(xy, link.astype(np.int64), k, out)
    new = out[: k - 2]
    p = xy[new]
    assert (orient2d_many(p[:, 0], p[:, 1], p[:, 2]) > 0).all()
    def twice_area(a, b, c):
        return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])

    s = xy[star]
    star_area = 0.5 * np.abs(twice_area(s[:, 0], s[:, 1], s[:, 2])).sum()
    area = 0.5 * twice_area(p[:, 0], p[:, 1], p[:, 2]).sum()
    assert area == pytest.approx(star_area, rel=1e-12)
    rest = np.array([w for w in range(len(xy)) if w != v])
    for t in new:
        q = xy[np.repeat(t[None], len(rest), 0)]
        assert (incircle_many(q[:, 0], q[:, 1], q[:, 2], xy[rest]) <= 0).all()


def test_lean_settings_beat_both_triangle_runs_on_the_square():
    """lop_angle=60, optimal points and coarsening (removals and collapses) on the square with
    a 256-gon hole: fewer points than Triangle -q and -D at 20.7 and 30 degrees, kappa held."""
    d = square_with_polygon_hole()
    prcc = from_triangle(d)
    for kappa in (cl.PROVEN_MIN_ANGLE, 30.0):
        m = refine(prcc, Options(min_angle=kappa, lop_angle=60, steiner="optimal", coarsen=3))
        assert m.stats["collapsed"] > 0
        assert m.angles().min() >= kappa - 1e-9
        for sw in ("pq", "pDq"):
            r = triangle.triangulate(d, f"{sw}{kappa:.4f}")
            assert m.n_points < len(r["vertices"])


def test_bad_value_is_refused():
    for bad in ("yes", 2.5, -1, 21):
        with pytest.raises(InputError, match="coarsen"):
            Options(coarsen=bad)
    assert Options(coarsen=np.bool_(True)).coarsen == 3 and Options(coarsen=np.int64(1)).coarsen == 1
    assert Options(coarsen=False).coarsen == 0


def test_one_pass_only_removes_and_collapses_and_more_passes_remove_more():
    """coarsen=1: one pass, no smoothing, so every surviving point is where refinement put it
    or, for each edge collapse, at the midpoint of two points it put; three passes (smoothing
    between) leave fewer points still."""
    prcc = from_triangle(square_with_polygon_hole())
    plain = refine(prcc, Options.preset("proven", min_angle=30))
    one = refine(prcc, Options.preset("proven", min_angle=30, coarsen=1))
    three = refine(prcc, Options.preset("proven", min_angle=30, coarsen=3))
    assert three.n_points < one.n_points < plain.n_points
    assert one.stats["coarsened"] == plain.n_points - one.n_points
    assert 0 < one.stats["collapsed"] < one.stats["coarsened"]
    old = {tuple(p) for p in plain.points}
    moved = np.array([p for p in one.points if tuple(p) not in old])
    # each collapse moves one point to a midpoint (a later collapse may move it again)
    assert 0 < len(moved) <= one.stats["collapsed"]
    tree = cKDTree(plain.points)
    exact = 0
    for p in moved:
        near = plain.points[tree.query(p, k=12)[1]]
        mids = 0.5 * (near[:, None, :] + near[None, :, :])
        exact += np.abs(mids - p).max(axis=2).min() == 0.0
    assert exact >= 0.5 * len(moved)
    assert not all(tuple(p) in old for p in three.points)  # smoothing moved some


def test_command_line_flag(tmp_path, capsys):
    poly = tmp_path / "a.poly"
    d = triangle.get_data("A")
    lines = [f"{len(d['vertices'])} 2 0 0"]
    lines += [f"{i + 1} {float(x)!r} {float(y)!r}" for i, (x, y) in enumerate(d["vertices"])]
    lines += [f"{len(d['segments'])} 0"]
    lines += [f"{i + 1} {a + 1} {b + 1}" for i, (a, b) in enumerate(d["segments"])]
    holes = d.get("holes", np.zeros((0, 2)))
    lines += [f"{len(holes)}"] + [f"{i + 1} {float(x)!r} {float(y)!r}" for i, (x, y) in enumerate(holes)]
    poly.write_text("\n".join(lines) + "\n")
    counts = []
    for extra in ([], ["--coarsen"]):
        out = tmp_path / f"m{len(extra)}.msh"
        assert main(["mesh", str(poly), "-o", str(out), *extra]) == 0
        capsys.readouterr()
        m = cl.read(out)
        counts.append(m.n_points)
    assert counts[1] < counts[0]


def test_arrays_growing_after_coarsening_still_renumber_the_points(monkeypatch):
    """A repair after coarsening that needs many points (forced here: the final smoothing
    tightens every area bound) grows the arrays; the mesh still comes out, renumbered right."""
    from cad_cornerlop.refine import driver

    smooth = driver._smooth

    def tightening(st, acute, min_angle, sweeps):
        touched = smooth(st, acute, min_angle, sweeps)
        if sweeps == 5:  # the user's smoothing (coarsening's own uses 3 sweeps)
            nt = int(st.cnt[1])
            st.tmax[:nt] = np.minimum(st.tmax[:nt], 2e-4)
            return None
        return touched

    g = shapely.box(0, 0, 2, 1).difference(shapely.Point(0.7, 0.5).buffer(0.25, 32))
    before = cl.mesh(g, coarsen=True, smooth=5, min_angle=25)
    monkeypatch.setattr(driver, "_smooth", tightening)
    m = cl.mesh(g, coarsen=True, smooth=5, min_angle=25)
    assert m.stats["coarsened"] > 0
    assert m.n_points > 4 * before.n_points  # the repair added far more than the spare room
    assert math.isclose(_areas(m).sum(), 2.0 - shapely.Point(0.7, 0.5).buffer(0.25, 32).area,
                        rel_tol=1e-9)


def test_a_graded_size_function_gets_one_pass():
    """With a size function the passes after the first would smooth, and the repair at the
    exact centroid sizes adds more points than they take out: one pass only, never more points
    than without coarsening."""
    from cad_cornerlop.curves import CircleArc

    disk = cl.PRCC.from_faces([[[CircleArc((0, 0), 1.0, 0, 2 * math.pi)]]])

    def size(x, y):
        return 0.02 + 0.3 * np.abs(y)

    counts = [refine(disk, Options(size=size, coarsen=c)).n_points for c in (0, 1, 3)]
    assert counts[1] < counts[0] and counts[2] == counts[1]
