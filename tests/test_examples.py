"""The examples run as scripts would (``main(out=...)``) and their results hold up against
independent references: areas from shapely/OCC/dense curve samples, Triangle's own mesh, gmsh's
reading of the written files."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

import cad_cornerlop as cl

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def areas(points, triangles):
    p = np.asarray(points)[np.asarray(triangles)]
    u, v = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])


def dense_area(curves, reverse=(), n=2000):
    """Area enclosed by a loop of curves (``reverse[i]``: run curve i backwards), from dense
    samples (shapely)."""
    parts = []
    for i, c in enumerate(curves):
        t = np.linspace(c.t0, c.t1, n)
        parts.append(np.array([c.point(s) for s in (t[::-1] if i in reverse else t)]))
    return shapely.Polygon(np.concatenate(parts)).area


def check_written(path, m):
    assert Path(path).is_file()
    back = cl.read(path)
    assert back.n_points == m.n_points and back.n_triangles == m.n_triangles
    np.testing.assert_array_equal(back.points, m.points)


def outside_balls(m, xy):
    """Which of the points ``xy`` lie outside twice every protective ball: rule 13 leaves the
    triangles whose circumcentre is in a ball alone, size bounds included (Algorithm 1)."""
    if not len(m.lopped):
        return np.ones(len(xy), bool)
    d = np.hypot(*(xy[:, None, :] - m.points[m.lopped][None]).transpose(2, 0, 1))
    return np.all(d >= 2 * m.ball_radius[None], axis=1)


def check_png(path):
    from matplotlib.image import imread

    assert imread(path).shape[0] > 100


@pytest.mark.slow
def test_airfoil(tmp_path):
    ex = load("airfoil")
    r = ex.main(out=tmp_path)
    from cad_cornerlop import demo

    for key in ("naca", "mock"):
        f = r[key]
        check_written(f["msh"], f["mesh"])
        check_png(f["png"])
        assert f["unexplained"] == 0 and f["lopped"] >= 1  # the sharp trailing edge is lopped
    # NACA: the fluid is the box minus the airfoil; the airfoil's area from its formula points
    naca = r["naca"]["mesh"]
    foil = shapely.Polygon(demo.naca4_points(ex.CODE, 400)).area
    assert 0.08 < foil < 0.09  # 2412: about 0.685 * 0.12
    assert abs(areas(naca.points, naca.triangles).sum() - (15.0 - foil)) < 0.02 * foil
    # the size function: every triangle away from the trailing-edge ball at most the equilateral
    # triangle of side h(centroid)
    size = demo.graded_size(*ex.GRADING)
    cen = naca.points[naca.triangles].mean(axis=1)
    ok = areas(naca.points, naca.triangles) <= math.sqrt(3) / 4 * size(cen[:, 0], cen[:, 1]) ** 2 * (1 + 1e-9)
    assert np.all(ok | ~outside_balls(naca, cen))
    assert r["naca"]["h_near"] < 0.5 * r["naca"]["h_far"]
    # the mock air foil: the box minus the main element and the flap
    mock = r["mock"]["mesh"]
    c = demo.mock_airfoil().curves  # box sides, nose (top to bottom), upper, lower, flap
    holes = dense_area([c[4], c[6], c[5]], reverse={2}) + dense_area(c[7:])
    assert 0.1 < holes < 0.2
    # both holes are convex, so the mesh's chords cut into them: a little more area than exact
    # (the default quality bound alone leaves a coarse mesh, as in the paper's Figure 1)
    extra = areas(mock.points, mock.triangles).sum() - (3.5 * 2.0 - holes)
    assert 0 < extra < 0.35 * holes


@pytest.mark.slow
def test_tangent_curves(tmp_path):
    ex = load("tangent_curves")
    r = ex.main(out=tmp_path)
    runs = r["runs"]
    assert set(runs) == {label for label, _ in ex.RUNS}
    n = {k: v["n_points"] for k, v in runs.items()}
    assert r["ratio"] == n["beta=0.5"] / n["beta=0.95"]
    for label, f in runs.items():
        m = f["mesh"]
        check_png(f["png"])
        # the five curves' common point is an acute (zero) corner: lopped, with a ball
        assert f["ball_radius"] > 0
        q = m.quality()
        # as in the paper, small angles remain at the tangency, and only inside the balls
        assert q.min_angle < m.min_angle and len(q.unexplained) == 0
        near = np.hypot(*m.points[m.triangles[q.below]].mean(axis=1).T) < 2 * f["ball_radius"] + 1e-12
        assert near.any()
        # the domain is the whole box, split into faces by the curves
        assert abs(areas(m.points, m.triangles).sum() - 3.0 * 2.5) < 0.05
        assert len(m.region_names) >= 5


@pytest.mark.slow
def test_build123d_sketch(tmp_path):
    import build123d  # noqa: F401
    import gmsh
    ex = load("build123d_sketch")
    r = ex.main(out=tmp_path)
    m = r["mesh"]
    check_written(r["msh"], m)
    check_png(r["png"])
    assert abs(r["mesh_area"] - r["area"]) < 0.01 * r["area"]  # OCC's area of the sketch
    assert len(r["boundary_groups"]["holes"]) == 4 and len(r["boundary_groups"]["outer"]) == 8
    assert r["lopped"] == 3  # the triangular cut-out's 60-degree corners
    assert len(m.quality().unexplained) == 0
    gmsh.initialize(["-nopopup"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(r["msh"]))
        names = {gmsh.model.getPhysicalName(d, t): (d, t) for d, t in gmsh.model.getPhysicalGroups(1)}
        assert {"outer", "holes"} <= set(names)
        # the hole group: four circles of radius 0.25 -> its line elements lie on them
        nodes = set()
        for ent in gmsh.model.getEntitiesForPhysicalGroup(*names["holes"]):
            _, _, elem_nodes = gmsh.model.mesh.getElements(1, ent)
            nodes.update(np.concatenate(elem_nodes).tolist())
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        pos = dict(zip(tags.tolist(), xyz.reshape(-1, 3)[:, :2]))
        pts = np.array([pos[t] for t in nodes])
        r_hole = np.hypot(np.abs(pts[:, 0]) - 1.4, np.abs(pts[:, 1]) - 0.75)
        assert len(pts) >= 12 and np.allclose(r_hole, ex.HOLE_RADIUS, atol=1e-9)
    finally:
        gmsh.finalize()


@pytest.mark.slow
def test_triangle_poly(tmp_path):
    import triangle
    ex = load("triangle_poly")
    r = ex.main(out=tmp_path)
    check_written(r["msh"], r["ours"]["mesh"])
    check_png(r["png"])
    ours, ref = r["ours"], r["triangle"]
    # the same domain: both areas equal the polygon's (outer loop minus the hole), straight input
    d = triangle.get_data(ex.NAME)
    exact = triangle.triangulate(d, "p")
    area = areas(exact["vertices"], exact["triangles"]).sum()
    assert abs(ours["area"] - area) < 1e-12 and abs(ref["area"] - area) < 1e-12
    # both honour the area bound and the angle bound: Triangle everywhere, ours away from the balls
    assert areas(ref["points"], ref["triangles"]).max() <= ex.MAX_AREA * (1 + 1e-9)
    m = ours["mesh"]
    away = outside_balls(m, m.points[m.triangles].mean(axis=1))
    assert areas(m.points, m.triangles)[away].max() <= ex.MAX_AREA * (1 + 1e-9)
    assert ref["min_angle"] >= cl.PROVEN_MIN_ANGLE - 1e-6
    assert len(ours["mesh"].quality().unexplained) == 0
    assert 1 / 3 < ours["n_points"] / ref["n_points"] < 3
    # our min_angles() helper agrees with Mesh.angles()
    assert abs(ours["min_angle"] - ours["mesh"].angles().min()) < 1e-9
