"""The invariant checker itself: it passes good meshes and names what is wrong in broken ones."""

import copy

import numpy as np
import pytest
import shapely

import cad_cornerlop as cl
from cad_cornerlop.options import Options
from cad_cornerlop.refine.driver import refine
from cad_cornerlop.verify import VerificationError

import shapes


@pytest.fixture(scope="module")
def good():
    return cl.mesh(shapely.box(0, 0, 2, 1).difference(shapely.box(0.5, 0.25, 1, 0.75)), max_area=0.01)


def _broken(m, **changes):
    b = copy.copy(m)
    for k, v in changes.items():
        setattr(b, k, v)
    return b


def test_good_mesh_passes(good):
    rep = good.verify()
    assert rep.ok and rep.checked["ccw"] == good.n_triangles
    assert rep.checked["curve_edges"] == len(good.edges) and rep.checked["max_off_curve"] <= 1e-15


def test_clockwise_triangle_is_caught(good):
    tri = good.triangles.copy()
    tri[3] = tri[3, ::-1]
    with pytest.raises(VerificationError, match="not counter-clockwise"):
        _broken(good, triangles=tri).verify()


def test_non_delaunay_point_is_caught(good):
    pts = good.points.copy()
    on_curves = np.unique(good.edges)
    interior = np.setdiff1d(np.arange(good.n_input, good.n_points), on_curves)
    # the interior vertex v farthest from the curves, moved to just short of a link edge ab: it
    # is then inside the circumcircle of the triangle abw across that edge (the chord's inner
    # points are), whatever the mesh
    dist = np.min(np.hypot(*(pts[interior][:, None] - pts[on_curves][None]).transpose(2, 0, 1)), axis=1)
    v = interior[np.argmax(dist)]
    t = np.flatnonzero((good.triangles == v).any(1))[0]
    a, b = (w for w in good.triangles[t] if w != v)
    mid = 0.5 * (pts[a] + pts[b])
    pts[v] = mid + 0.02 * (pts[v] - mid)
    rep = _broken(good, points=pts).verify(raise_on_error=False)
    assert not rep.ok and any("circumcircle" in p for p in rep.problems)


def test_vertex_off_its_curve_is_caught(good):
    pts = good.points.copy()
    v = good.edges[len(good.edges) // 2, 1]
    pts[v] += 1e-9
    rep = _broken(good, points=pts).verify(raise_on_error=False)
    assert not rep.ok and any("off their curves" in p for p in rep.problems)


def test_wrong_region_is_caught():
    m = refine(shapes.two_faces(), Options(max_area=0.05))
    reg = m.regions.copy()
    reg[0] = 1 - reg[0]
    with pytest.raises(VerificationError, match="region"):
        _broken(m, regions=reg).verify()


def test_missing_triangle_is_caught(good):
    with pytest.raises(VerificationError, match="border edges|not mesh edges"):
        _broken(good, triangles=good.triangles[1:], regions=good.regions[1:]).verify()


def test_unexplained_small_angle_is_caught():
    m = refine(shapes.wedge(5.0), Options())
    assert len(m.quality().below) > 0  # explained by the apex ball
    with pytest.raises(VerificationError, match="lie in no ball"):
        _broken(m, lopped=m.lopped[:0], ball_radius=m.ball_radius[:0]).verify()


def test_quality_report_explains_small_angles():
    m = refine(shapes.wedge(3.0), Options())
    q = m.quality()
    assert q.min_angle == pytest.approx(3.0, abs=1e-9)
    assert len(q.unexplained) == 0 and (q.explained_by == 0).all()
    assert q.histogram.sum() == m.n_triangles
    assert (q.radius_edge >= 1 / np.sqrt(3) - 1e-12).all()


def test_duplicated_triangle_is_caught(good):
    # Regression (review): an appended copy of a triangle passed every check.
    tri = np.vstack([good.triangles, good.triangles[:1]])
    reg = np.append(good.regions, good.regions[0])
    with pytest.raises(VerificationError, match="more than one triangle"):
        _broken(good, triangles=tri, regions=reg).verify()


def test_curve_without_edges_is_caught():
    # Regression (review): a curve with the same region on both sides could lose all its edges.
    m = refine(shapes.two_faces(), Options(max_area=0.05))
    shared = int(np.flatnonzero((m.prcc.left >= 0) & (m.prcc.right >= 0))[0])
    keep = m.edge_curve != shared
    rep = _broken(m, edges=m.edges[keep], edge_curve=m.edge_curve[keep],
                  edge_param=m.edge_param[keep]).verify(raise_on_error=False)
    assert not rep.ok and any(f"input curve {shared} has no mesh edges" in p for p in rep.problems)


def test_locally_non_delaunay_edge_is_caught(good):
    # flip one interior edge of two triangles: still a triangulation, no longer Delaunay
    tri = good.triangles.copy()
    n = good.n_points
    for t in range(len(tri)):
        for i in range(3):
            a, b, c = tri[t, (i + 1) % 3], tri[t, (i + 2) % 3], tri[t, i]
            u = np.flatnonzero(((tri == b).any(1)) & ((tri == a).any(1)))
            u = [w for w in u if w != t]
            if not u:
                continue
            u = u[0]
            d = [w for w in tri[u] if w not in (a, b)][0]
            from cad_cornerlop.engine._predicates import orient2d
            P = good.points
            # the quad a c b d must be convex for the flip to give CCW triangles
            if orient2d(*P[c], *P[d], *P[b]) > 0 and orient2d(*P[d], *P[c], *P[a]) > 0:
                if a in good.edges or b in good.edges:
                    continue
                tri[t] = (c, d, b)
                tri[u] = (d, c, a)
                rep = _broken(good, triangles=tri).verify(raise_on_error=False)
                assert not rep.ok and any("not locally Delaunay" in p for p in rep.problems)
                return
    raise AssertionError("no flippable interior edge found")
