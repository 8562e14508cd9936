"""A real solve: scikit-fem on our ``.msh`` files, read by its own loader (issue 5).

- the unit disk: -Laplace(u) = 4, u = 1 - r^2; the P1 L2 error falls at rate 2 in h, and is as
  small as on a Triangle (Shewchuk) mesh with the same boundary vertices on the circle;
- the CadQuery plate with holes and a slot: mixed Dirichlet / Neumann data on named groups,
  reproduced to rounding by P1 and P2 only when the groups are right (a swapped-group control
  fails);
- the groups scikit-fem finds lie on their CAD edges: "left" on x = -2, "right" on x = 2, the
  "holes" chords inscribed in their circles, covering each circle exactly once.

Both examples are imported and run here (``examples/poisson_disk.py``,
``examples/cadquery_plate.py``).
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import skfem

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _example(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# ---------------------------------------------------------------------------------------------
# the unit disk


@pytest.fixture(scope="module")
def disk_example():
    return _example("poisson_disk")


@pytest.fixture(scope="module")
def disk_run(disk_example, tmp_path_factory):
    return disk_example.main(out=tmp_path_factory.mktemp("disk"), plot=True)


@pytest.mark.slow
def test_disk_p1_rate_two(disk_run):
    err, h = np.array(disk_run["l2_error"]), np.array(disk_run["h"])
    assert np.all(np.diff(err) < 0)
    assert disk_run["rate"] > 1.8, disk_run
    assert min(disk_run["rates"]) > 1.8, disk_run
    # the same rate against the vertex count (h ~ N^(-1/2)), which does not trust max_area
    n = np.array(disk_run["n_points"], float)
    assert np.polyfit(np.log(n ** -0.5), np.log(err), 1)[0] > 1.8
    # P1 on a mesh of size h: |u - u_h| ~ C h^2 |u''| with |u''| = 2 and C of order 1/8 to 1/2
    # (it depends on the triangles' shapes); not orders of magnitude off
    assert np.all(err < 2 * h**2)


def test_disk_meshes_as_skfem_reads_them(disk_run):
    """The files hold what the rate assumes: triangles below max_area, vertices of the "circle"
    group on the unit circle, and that group is exactly scikit-fem's own boundary."""
    run = disk_run
    for path, area, bfac, cfac in zip(
        run["files"], run["max_area"], run["boundary_facets"], run["circle_facets"]
    ):
        m = skfem.MeshTri.load(str(path))
        p = m.p[:, m.t]
        # (scikit-fem sorts each triangle's vertex ids, so orientation is not kept)
        u, v = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        area2 = np.abs(u[0] * v[1] - u[1] * v[0])
        assert area2.min() > 0 and area2.max() / 2 <= area
        assert np.array_equal(bfac, cfac)
        r = np.hypot(*m.p[:, np.unique(m.facets[:, cfac])])
        np.testing.assert_allclose(r, 1.0, rtol=0, atol=4e-16)
    assert disk_run["png"].stat().st_size > 1000


def test_disk_p2_rate(disk_example, disk_run):
    """P2 on the polygonal domain: the chord sag O(h^2) caps the rate at 2; it still reaches 2."""
    err = np.array([disk_example.solve(p, order=2)[1] for p in disk_run["files"]])
    assert disk_example.observed_rate(np.array(disk_run["h"]), err) > 1.8


def _circle_polygon(n):
    t = 2 * np.pi * np.arange(n) / n
    pts = np.stack([np.cos(t), np.sin(t)], axis=1)
    seg = np.stack([np.arange(n), (np.arange(n) + 1) % n], axis=1)
    return pts, seg


def test_disk_error_matches_triangle_mesh(disk_example, disk_run):
    """Against an independent mesher: Triangle with the same number of boundary vertices on the
    circle (no Steiner points on the boundary, -Y) and the same area bound, solved the same way."""
    import triangle
    from skfem.helpers import dot, grad

    run = disk_run
    for area, cfac, ours in zip(run["max_area"], run["circle_facets"], run["l2_error"]):
        pts, seg = _circle_polygon(len(cfac))
        tr = triangle.triangulate({"vertices": pts, "segments": seg}, f"pq20a{area}Y")
        m = skfem.MeshTri(tr["vertices"].T.copy(), tr["triangles"].T.copy())
        basis = skfem.Basis(m, skfem.ElementTriP1(), intorder=6)
        A = skfem.BilinearForm(lambda u, v, _: dot(grad(u), grad(v))).assemble(basis)
        b = skfem.LinearForm(lambda v, _: 4.0 * v).assemble(basis)
        uh = skfem.solve(*skfem.condense(A, b, D=m.boundary_nodes()))
        err = skfem.Functional(lambda w: (w["uh"] - disk_example.exact(w.x)) ** 2)
        ref = float(np.sqrt(err.assemble(basis, uh=basis.interpolate(uh))))
        assert 1 / 3 < ours / ref < 3, (area, ours, ref)


# ---------------------------------------------------------------------------------------------
# the CadQuery plate


@pytest.fixture(scope="module")
def plate_example():
    import cadquery  # noqa: F401
    return _example("cadquery_plate")


@pytest.fixture(scope="module")
def plate_run(plate_example, tmp_path_factory):
    return plate_example.main(out=tmp_path_factory.mktemp("plate"), plot=True)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.slow
def test_plate_manufactured_solution_exact(plate_run, order):
    res = plate_run[f"P{order}"]
    assert res["l2_error"] < 1e-10 * res["l2_norm"], res
    assert res["max_nodal_error"] < 1e-10, res
    assert "holes" in res["neumann_groups"] and len(res["neumann_groups"]) >= 3
    assert plate_run["min_angle"] >= 20.7


@pytest.mark.parametrize("order", [1, 2])
def test_plate_msh22_solution_exact(plate_example, plate_run, tmp_path, order):
    """The same solve on the MSH 2.2 file: its physical tags are unique across dimensions, so
    scikit-fem (which looks 2.2 names up by tag alone) finds "left" and "right"."""
    from cad_cornerlop import read

    read(plate_run["msh"]).write(tmp_path / "p22.msh", version="2.2")
    _, res = plate_example.solve(tmp_path / "p22.msh", order=order)
    assert res["l2_error"] < 1e-10 * res["l2_norm"] and res["max_nodal_error"] < 1e-10, res


@pytest.mark.parametrize("version", ["4.1", "2.2"])
def test_plate_swapped_groups_fail(plate_example, plate_run, tmp_path, version):
    """The control: the same mesh with "left" and "right" swapped gives a large error, so the
    exact reproduction above depends on the groups being where they claim."""
    from cad_cornerlop import read

    m = read(plate_run["msh"])
    g = dict(m.boundary_groups)
    g["left"], g["right"] = g["right"], g["left"]
    m.boundary_groups = g
    m.write(tmp_path / "swapped.msh", version=version)
    _, res = plate_example.solve(tmp_path / "swapped.msh", order=1)
    assert res["l2_error"] > 1e-2 * res["l2_norm"], res


@pytest.fixture(scope="module", params=["4.1", "2.2"])
def plate_skfem(plate_run, request, tmp_path_factory):
    if request.param == "4.1":
        return skfem.MeshTri.load(str(plate_run["msh"]))
    from cad_cornerlop import read

    path = tmp_path_factory.mktemp("plate22") / "p22.msh"
    read(plate_run["msh"]).write(path, version="2.2")
    return skfem.MeshTri.load(str(path))


def _facet_ends(m, name):
    f = m.facets[:, m.boundaries[name]]
    return m.p[:, f[0]], m.p[:, f[1]]


@pytest.mark.parametrize("name,x", [("left", -2.0), ("right", 2.0)])
def test_plate_straight_groups_on_their_edges(plate_example, plate_skfem, name, x):
    a, b = _facet_ends(plate_skfem, name)
    assert np.all(a[0] == x) and np.all(b[0] == x)
    # they cover the straight part of the side, between the fillets, exactly once
    half = plate_example.HEIGHT / 2 - plate_example.FILLET
    np.testing.assert_allclose(np.abs(a[1] - b[1]).sum(), 2 * half, rtol=1e-13)
    assert min(a[1].min(), b[1].min()) == pytest.approx(-half, abs=1e-14)
    assert max(a[1].max(), b[1].max()) == pytest.approx(half, abs=1e-14)


def test_plate_hole_facets_inscribed_in_their_circles(plate_example, plate_skfem):
    a, b = _facet_ends(plate_skfem, "holes")
    mid = (a + b) / 2
    half = np.hypot(*(b - a)) / 2
    turned = np.zeros(len(plate_example.HOLES))
    owner = np.full(a.shape[1], -1)
    for k, (cx, cy, r) in enumerate(plate_example.HOLES):
        ra, rb = np.hypot(a[0] - cx, a[1] - cy), np.hypot(b[0] - cx, b[1] - cy)
        on = (np.abs(ra - r) < 1e-12 * r) & (np.abs(rb - r) < 1e-12 * r)
        assert np.all(owner[on] == -1)
        owner[on] = k
        # the chord's midpoint is inside the circle by exactly the sag r - sqrt(r^2 - (L/2)^2)
        sag = r - np.sqrt(r**2 - half[on] ** 2)
        rm = np.hypot(mid[0, on] - cx, mid[1, on] - cy)
        np.testing.assert_allclose(r - rm, sag, rtol=0, atol=1e-12)
        # the central angles of the chords add up to one full turn: no gap, no overlap
        turned[k] = (2 * np.arcsin(np.minimum(half[on] / r, 1.0))).sum()
    assert np.all(owner >= 0)
    np.testing.assert_allclose(turned, 2 * np.pi, rtol=1e-10)


def test_plate_groups_partition_the_boundary(plate_example, plate_skfem):
    """Every boundary facet scikit-fem computes is in exactly one group, and there is one group per
    OCC edge of the sketch not named (left, right and three hole circles are named)."""
    sketch, groups = plate_example.plate()
    n_occ = len(sketch.reset().edges().vals())
    sketch.reset()
    named = sum(len(v) for v in groups.values())
    assert named == 5
    assert len(plate_skfem.boundaries) == n_occ - named + len(groups)
    allf = np.concatenate(list(plate_skfem.boundaries.values()))
    assert len(np.unique(allf)) == len(allf)
    assert np.array_equal(np.sort(allf), np.sort(plate_skfem.boundary_facets()))


def test_plate_outputs(plate_run):
    msh, png = plate_run["msh"], plate_run["png"]
    assert msh.stat().st_size > 0 and png.stat().st_size > 1000
    assert plate_run["skfem_boundaries"]["left"] > 0 and plate_run["skfem_boundaries"]["holes"] > 0


# ---------------------------------------------------------------------------------------------
# linear elasticity: Kirsch's plate with a hole (examples/kirsch_plate.py)


@pytest.fixture(scope="module")
def kirsch_run(tmp_path_factory):
    return _example("kirsch_plate").main(out=tmp_path_factory.mktemp("kirsch"))


@pytest.mark.slow
def test_kirsch_stress_concentration_three(kirsch_run):
    """P2 plane-strain elasticity on the CadQuery quarter plate, exact Kirsch traction outside:
    the stress converges to Kirsch's field and sigma_xx at the top of the hole to 3 s0."""
    runs = kirsch_run["runs"]
    err = np.array([r["stress_l2_rel_error"] for r in runs])
    assert np.all(np.diff(err) < 0) and err[-1] < 5e-3
    assert np.polyfit(np.log([r["max_area"] for r in runs]), np.log(err), 1)[0] > 0.5  # > h^1
    scf = [r["scf"] for r in runs]
    # on straight-sided P2 triangles the hole is a polygon next to the node read: sigma_xx
    # there wanders by +-2% from mesh to mesh (2.94 to 3.05 measured over max_area 0.011 to
    # 0.014, 3.0169 at 0.003125), so the finest of these meshes is held to 2.5% (0.075 s0)
    assert abs(scf[-1] - 3.0) < 0.075 and abs(scf[-1] - 3.0) < abs(scf[0] - 3.0)
    assert abs(runs[-1]["side_syy"] + 1.0) < 0.05
    for r in runs:
        assert r["top_vertex_offset"] < 1e-12  # (0, a) is a vertex: the arc meets the line there
        assert set(r["boundaries"]) >= {"sym_x", "sym_y", "outer", "hole"}
        assert r["mesh"].verify().ok and r["min_angle"] >= 30.0 - 1e-9


def test_kirsch_needs_the_right_groups(kirsch_run, tmp_path):
    """The traction on the hole instead of the outer edges (groups swapped in the file) gives a
    different stress at (0, a): the figures above rest on the boundary groups."""
    ex = _example("kirsch_plate")
    sketch, groups = ex.quarter_plate()
    import cad_cornerlop as cl

    groups = dict(groups, outer=groups["hole"], hole=groups["outer"])
    m = cl.mesh(sketch, max_area=MAX_KIRSCH, min_angle=30, boundaries=groups)
    path = tmp_path / "swapped.msh"
    m.write(path)
    assert abs(ex.solve(path)["scf"] - 3.0) > 0.5


MAX_KIRSCH = 0.05


def test_plate_groups_on_their_occ_edges(plate_example, plate_run, plate_skfem):
    """Facet by facet against OCC's own geometry: both ends of every facet scikit-fem puts in a
    group lie on an OCC edge of that group (named groups: the CadQuery edges the example gave;
    default ones, edge_<s+1>: OCC edge s of the sketch); a facet moved to a neighbouring group
    would have an end off its edges."""
    import cadquery as cq

    import cad_cornerlop as cl

    sketch, groups = plate_example.plate()
    _, info = cl.to_prcc(sketch)
    edges = [cq.Edge(e) for e in info.edges]
    m = cl.read(plate_run["msh"])
    owners = {name: [edges[i] for i in ids] for name, ids in m.boundary_groups.items()}
    owners.update({f"edge_{s + 1}": [edges[s]] for s in range(len(edges)) if f"edge_{s + 1}" not in owners})
    assert set(plate_skfem.boundaries) <= set(owners)
    ends = {}
    for name, facets in plate_skfem.boundaries.items():
        for v in np.unique(plate_skfem.facets[:, facets]):
            x, y = plate_skfem.p[:, v]
            point = cq.Vertex.makeVertex(float(x), float(y), 0.0)
            ends[(name, int(v))] = min(e.distance(point) for e in owners[name])
    assert max(ends.values()) < 1e-9
    # the control: the "left" facets measured against the "right" edges are far off
    x, y = plate_skfem.p[:, plate_skfem.facets[0, plate_skfem.boundaries["left"][0]]]
    assert min(e.distance(cq.Vertex.makeVertex(float(x), float(y), 0.0)) for e in owners["right"]) > 1
