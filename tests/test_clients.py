"""Our files in the programs that read them: scikit-fem, NGSolve, gmsh (issue 14).

The geometry is a square [-1, 1]^2 with a circular inclusion of radius 1/2 (two regions,
"matrix" and "inclusion", the circle an interface), meshed by the real mesher. Its CAD edges are
known in closed form (:func:`off_edge`), so every name a solver reports is checked facet by facet
against the geometry, not against our own arrays; a control with the groups swapped must fail
the same check.

- scikit-fem reads MSH 4.1 and 2.2, first and second order (``cad_cornerlop.io.skfem.load`` for
  the 6-node files: scikit-fem's own loader finds no boundaries among 3-node lines);
- NGSolve (its ``netgen.read_gmsh.ReadGmsh``, MSH 2.2 ASCII, and our in-memory
  ``cad_cornerlop.io.ngsolve.to_ngsolve``) gets the names, the outward normal (the closed
  integral of (x, y).n is twice the area), and solves a Neumann problem exactly; the control
  with every line reversed gets -2 area and a wrong solution;
- gmsh rebuilds the geometry of our files (``createGeometry``) and ``optimize`` moves the nodes.
"""

import inspect

import numpy as np
import pytest

import cad_cornerlop as cl
from cad_cornerlop.curves import CircleArc, Line
from cad_cornerlop.io import groups as io_groups
from cad_cornerlop.io.skfem import load as skfem_load

R = 0.5
#: CAD edge ids of the PRCC below: the square's sides (counter-clockwise from the bottom), the circle
BOTTOM, RIGHT, TOP, LEFT, CIRCLE = range(5)
GROUPS = {"left": [LEFT], "interface": [CIRCLE]}
#: what each file's boundary names must hold (the unnamed sides keep their default edge_<s+1>)
NAMES = {"left": {LEFT}, "interface": {CIRCLE}, "edge_1": {BOTTOM}, "edge_2": {RIGHT}, "edge_3": {TOP}}


def inclusion():
    sq = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    loop = [Line(sq[i], sq[(i + 1) % 4]) for i in range(4)]
    circ = CircleArc(center=(0.0, 0.0), radius=R, t0=0.0, t1=2 * np.pi)
    return cl.PRCC.from_faces([[loop, [circ]], [[circ]]], region_names=["matrix", "inclusion"])


def off_edge(s, xy):
    """Distance of the points ``xy`` (2, k) from CAD edge ``s``, from the geometry itself."""
    x, y = xy
    inside = lambda a: np.maximum(np.abs(a) - 1, 0)  # noqa: E731  (beyond the side's ends)
    return {BOTTOM: np.hypot(y + 1, inside(x)), RIGHT: np.hypot(x - 1, inside(y)),
            TOP: np.hypot(y - 1, inside(x)), LEFT: np.hypot(x + 1, inside(y)),
            CIRCLE: np.abs(np.hypot(x, y) - R)}[s]


def misplaced(xy, ids):
    """How many of the facets (nodes ``xy`` of shape (2, nodes per facet, F)) have a node on no
    CAD edge of ``ids``."""
    d = np.min([off_edge(s, xy.reshape(2, -1)) for s in ids], axis=0).reshape(xy.shape[1:])
    return int((d.max(0) > 1e-12).sum())


@pytest.fixture(scope="module")
def mesh1():
    return cl.mesh(inclusion(), max_area=0.02, boundaries=GROUPS)


@pytest.fixture(scope="module")
def mesh2(mesh1):
    m = mesh1.elevate(2)
    m.verify()
    return m


def area2(p):
    """Twice the signed areas of the triangles ``p`` (m, 3, 2)."""
    u, v = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]


def lines_per_name(m):
    src = m.curve_source[m.edge_curve]
    return {name: int(np.isin(src, list(ids)).sum()) for name, ids in NAMES.items()}


# ---------------------------------------------------------------------------------------------
# scikit-fem


def skfem_facet_nodes(sk, facets):
    """The facets' nodes as (2, k, F): the end points, and for MeshTri2 the midpoint node."""
    import skfem

    ends = sk.p[:, sk.facets[:, facets]]
    if not isinstance(sk, skfem.MeshTri2):
        return ends
    basis = skfem.Basis(sk, skfem.ElementTriP2())
    mid = basis.doflocs[:, basis.nodal_dofs.shape[1] + facets]  # P2: one dof per facet, after the vertices
    return np.concatenate([ends, mid[:, None, :]], axis=1)


def skfem_misplaced(sk, names):
    return {name: misplaced(skfem_facet_nodes(sk, f), names[name]) for name, f in sk.boundaries.items()}


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("version", ["4.1", "2.2"])
def test_skfem_names_facet_by_facet(mesh1, mesh2, tmp_path, version, order):
    import skfem

    m = mesh1 if order == 1 else mesh2
    path = tmp_path / "m.msh"
    m.write(path, version=version)
    sk = skfem_load(path)
    assert isinstance(sk, skfem.MeshTri1 if order == 1 else skfem.MeshTri2)
    # scikit-fem's 2.2 reader looks names up among boundary facets only: an interface is lost
    expect = set(NAMES) - ({"interface"} if version == "2.2" else set())
    assert set(sk.boundaries) == expect
    assert skfem_misplaced(sk, NAMES) == {name: 0 for name in expect}
    count = lines_per_name(m)
    assert {name: len(f) for name, f in sk.boundaries.items()} == {name: count[name] for name in expect}
    centre = sk.p[:, sk.t].mean(1)
    r = np.hypot(*centre)
    sub = {k: v for k, v in sk.subdomains.items() if not k.startswith("gmsh:")}
    assert set(sub) == {"matrix", "inclusion"}
    assert np.all(r[sub["inclusion"]] < R) and np.all(r[sub["matrix"]] > R)
    assert len(sub["matrix"]) + len(sub["inclusion"]) == m.n_triangles
    # the control: "left" given the right side's CAD edge must be found off the left side
    swapped = m.__class__(**{**m.__dict__, "boundary_groups": {"left": np.array([RIGHT]), "interface": np.array([CIRCLE])}})
    swapped.write(tmp_path / "swapped.msh", version=version)
    sk = skfem_load(tmp_path / "swapped.msh")
    bad = skfem_misplaced(sk, {**NAMES, "edge_4": {LEFT}})
    assert bad["left"] == len(sk.boundaries["left"]) > 0


def test_skfem_p2_disk_rate(tmp_path):
    """P2 Poisson on the unit disk with the midpoints on the circle: L2 rate >= 2.8 (P1 and P2 on
    straight edges: 2, the chord sag caps it)."""
    import skfem
    from skfem.helpers import dot, grad

    disk = cl.PRCC.from_faces([[[CircleArc(center=(0.0, 0.0), radius=1.0, t0=0.0, t1=2 * np.pi)]]])
    h, err = [], []
    for area in (0.02, 0.005, 0.00125):
        m = cl.mesh(disk, max_area=area, boundaries={"circle": [0]}, order=2)
        assert np.allclose(np.hypot(*m.points[m.edges[:, 2]].T), 1.0, rtol=0, atol=4e-16)
        m.write(tmp_path / "d.msh")
        sk = skfem_load(tmp_path / "d.msh")
        basis = skfem.Basis(sk, skfem.ElementTriP2(), intorder=8)
        A = skfem.BilinearForm(lambda u, v, _: dot(grad(u), grad(v))).assemble(basis)
        b = skfem.LinearForm(lambda v, _: 4.0 * v).assemble(basis)
        uh = skfem.solve(*skfem.condense(A, b, D=basis.get_dofs("circle")))
        e2 = skfem.Functional(lambda w: (w["uh"] - (1 - w.x[0] ** 2 - w.x[1] ** 2)) ** 2)
        err.append(float(np.sqrt(e2.assemble(basis, uh=basis.interpolate(uh)))))
        h.append(1 / np.sqrt(m.vertex_mesh().n_points))  # h ~ N^(-1/2), not trusting max_area
    assert np.polyfit(np.log(h), np.log(err), 1)[0] >= 2.8, err


# ---------------------------------------------------------------------------------------------
# NGSolve


def ngsolve_mesh(path, second_order=False):
    """NGSolve's mesh of a MSH 2.2 file, read by netgen's own ``ReadGmsh``.

    ``second_order``: netgen 6.2's ReadGmsh takes element types > 3 for 3D, so a 2D file with
    6-node triangles (type 9) and 3-node lines (type 8) comes back as an empty 3D mesh, ours and
    gmsh's alike; the same reader with that one test corrected reads it.
    """
    import ngsolve
    import netgen.read_gmsh as rg

    read = rg.ReadGmsh
    if second_order:
        src = inspect.getsource(rg)
        fixed = src.replace("if eltype > 3 and eltype != 15:", "if eltype > 3 and eltype not in (8, 9, 15):")
        assert fixed != src
        scope = {}
        exec(compile(fixed, rg.__file__, "exec"), scope)  # noqa: S102
        read = scope["ReadGmsh"]
    return ngsolve.Mesh(read(str(path)))


def ngsolve_misplaced(mesh):
    import ngsolve

    out = {}
    for el in mesh.Elements(ngsolve.BND):
        xy = np.array([mesh[v].point for v in el.vertices]).T[:, :, None]
        out[el.mat] = out.get(el.mat, 0) + misplaced(xy, NAMES[el.mat])
    return out


def ngsolve_neumann_error(mesh):
    """P1 Laplace, u = x + 2y on "left", du/dn = grad(u).n (NGSolve's normal) on the other sides:
    reproduced to rounding exactly when the normals point out."""
    import ngsolve as ng

    fes = ng.H1(mesh, order=1, dirichlet="left")
    u, v = fes.TnT()
    n = ng.specialcf.normal(2)
    a = ng.BilinearForm(ng.grad(u) * ng.grad(v) * ng.dx).Assemble()
    f = ng.LinearForm((n[0] + 2 * n[1]) * v * ng.ds("edge_.*")).Assemble()
    gfu = ng.GridFunction(fes)
    gfu.Set(ng.x + 2 * ng.y, ng.BND, definedon=mesh.Boundaries("left"))
    r = f.vec.CreateVector()
    r.data = f.vec - a.mat * gfu.vec
    gfu.vec.data += a.mat.Inverse(fes.FreeDofs()) * r
    return np.sqrt(ng.Integrate((gfu - ng.x - 2 * ng.y) ** 2, mesh))


def ngsolve_fluxes(mesh):
    """The integrals of (x, y).n over the outer sides and over the interface, and the areas."""
    import ngsolve as ng

    n = ng.specialcf.normal(2)
    xn = ng.x * n[0] + ng.y * n[1]
    outer = ng.Integrate(xn * ng.ds("left|edge_.*"), mesh)
    inner = ng.Integrate(xn * ng.ds("interface"), mesh)
    return outer, inner, ng.Integrate(1, mesh), ng.Integrate(ng.CF(1) * ng.dx("inclusion"), mesh)


@pytest.fixture(scope="module")
def ngsolve_file(mesh1, tmp_path_factory):
    path = tmp_path_factory.mktemp("ng") / "m.msh"
    mesh1.write(path, version="2.2")
    return path


@pytest.mark.slow
def test_ngsolve_names_normals_and_solve(mesh1, ngsolve_file):
    pytest.importorskip("ngsolve")  # a test dependency: pip install -e ".[test]"
    mesh = ngsolve_mesh(ngsolve_file)
    assert set(mesh.GetBoundaries()) == set(NAMES) and set(mesh.GetMaterials()) == {"matrix", "inclusion"}
    assert ngsolve_misplaced(mesh) == {name: 0 for name in NAMES}
    n_bnd = sum(1 for _ in mesh.Elements(__import__("ngsolve").BND))
    assert n_bnd == len(mesh1.edges)  # each line once
    outer, inner, area, incl = ngsolve_fluxes(mesh)
    shoelace = area2(mesh1.points[mesh1.triangles]).sum() / 2
    assert area == pytest.approx(shoelace, rel=1e-13)
    assert outer == pytest.approx(2 * area, rel=1e-12)  # outward: the domain on the left
    assert inner == pytest.approx(-2 * incl, rel=1e-12)  # the lower region (matrix) on the left
    assert ngsolve_neumann_error(mesh) < 1e-10


def test_ngsolve_control_reversed_lines_fail(mesh1, tmp_path, monkeypatch):
    """The same mesh with every line turned the other way: NGSolve's normals point in, the
    integral is -2 area and the Neumann solve is visibly wrong. The checks above can fail."""
    pytest.importorskip("ngsolve")
    right = io_groups.domain_left
    monkeypatch.setattr(io_groups, "domain_left", lambda m: ~right(m))
    mesh1.write(tmp_path / "reversed.msh", version="2.2")
    mesh = ngsolve_mesh(tmp_path / "reversed.msh")
    outer, inner, area, incl = ngsolve_fluxes(mesh)
    assert outer == pytest.approx(-2 * area, rel=1e-12) and inner == pytest.approx(2 * incl, rel=1e-12)
    assert ngsolve_neumann_error(mesh) > 0.1


def test_ngsolve_reads_second_order(mesh2, tmp_path):
    """The 2.2 file with 6-node triangles and 3-node lines: names, curved elements (the
    inclusion's area pi R^2 within 1% of the polygon's error), outward normals, and every
    midpoint on its CAD edge."""
    ng = pytest.importorskip("ngsolve")
    mesh2.write(tmp_path / "m2.msh", version="2.2")
    mesh = ngsolve_mesh(tmp_path / "m2.msh", second_order=True)
    assert mesh.dim == 2 and mesh.ne == mesh2.n_triangles
    assert set(mesh.GetBoundaries()) == set(NAMES) and set(mesh.GetMaterials()) == {"matrix", "inclusion"}
    assert ngsolve_misplaced(mesh) == {name: 0 for name in NAMES}  # the 3 nodes of each line
    incl = ng.Integrate(ng.CF(1), mesh, definedon=mesh.Materials("inclusion"), order=8)
    straight = mesh2.vertex_mesh()
    p = straight.points[straight.triangles[straight.regions == 1]]
    polygon = area2(p).sum() / 2
    assert abs(incl - np.pi * R**2) < 1e-2 * abs(polygon - np.pi * R**2)
    outer, _, area, _ = ngsolve_fluxes(mesh)
    assert outer == pytest.approx(8.0, rel=1e-12)  # 2 x the square's area: outward normals


def test_to_ngsolve_in_memory_names_normals_and_solve(mesh1):
    """The in-memory route (``cad_cornerlop.io.ngsolve.to_ngsolve``) gives what the 2.2 file
    gives netgen's reader: names facet by facet, outward normals, the exact Neumann solve."""
    ng = pytest.importorskip("ngsolve")
    from cad_cornerlop.io.ngsolve import to_ngsolve

    mesh = to_ngsolve(mesh1)
    assert mesh.dim == 2 and mesh.ne == mesh1.n_triangles
    assert set(mesh.GetBoundaries()) == set(NAMES) and set(mesh.GetMaterials()) == {"matrix", "inclusion"}
    assert ngsolve_misplaced(mesh) == {name: 0 for name in NAMES}
    assert sum(1 for _ in mesh.Elements(ng.BND)) == len(mesh1.edges)
    outer, inner, area, incl = ngsolve_fluxes(mesh)
    assert area == pytest.approx(area2(mesh1.points[mesh1.triangles]).sum() / 2, rel=1e-13)
    assert outer == pytest.approx(2 * area, rel=1e-12) and inner == pytest.approx(-2 * incl, rel=1e-12)
    assert ngsolve_neumann_error(mesh) < 1e-10
    inc = ng.Integrate(ng.CF(1), mesh, definedon=mesh.Materials("inclusion"))
    assert inc == pytest.approx(area2(mesh1.points[mesh1.triangles[mesh1.regions == 1]]).sum() / 2,
                                rel=1e-13)  # the materials are on their own regions


def test_to_ngsolve_controls_fail(mesh1, monkeypatch):
    """Swapped groups put names on the wrong facets; reversed lines turn the normals inward."""
    pytest.importorskip("ngsolve")
    from dataclasses import replace

    from cad_cornerlop.io.ngsolve import to_ngsolve

    swapped = replace(mesh1, boundary_groups={"left": np.array([CIRCLE]), "interface": np.array([LEFT])})
    bad = ngsolve_misplaced(to_ngsolve(swapped))
    assert bad["left"] > 0 and bad["interface"] > 0
    right = io_groups.domain_left
    monkeypatch.setattr(io_groups, "domain_left", lambda m: ~right(m))
    outer, _, area, _ = ngsolve_fluxes(to_ngsolve(mesh1))
    assert outer == pytest.approx(-2 * area, rel=1e-12)


def test_to_ngsolve_second_order(mesh2):
    """6-node triangles in memory (the file route needs netgen's reader patched): NGSolve curves
    the inclusion from the midpoints on the circle (its area pi R^2 within 1% of the polygon's
    error), the names hold for the 3 nodes of every line, the normals point out."""
    ng = pytest.importorskip("ngsolve")
    from cad_cornerlop.io.ngsolve import to_ngsolve

    mesh = to_ngsolve(mesh2)
    assert mesh.dim == 2 and mesh.ne == mesh2.n_triangles
    assert ngsolve_misplaced(mesh) == {name: 0 for name in NAMES}
    incl = ng.Integrate(ng.CF(1), mesh, definedon=mesh.Materials("inclusion"), order=8)
    straight = mesh2.vertex_mesh()
    polygon = area2(straight.points[straight.triangles[straight.regions == 1]]).sum() / 2
    assert abs(incl - np.pi * R**2) < 1e-2 * abs(polygon - np.pi * R**2)
    outer, _, _, _ = ngsolve_fluxes(mesh)
    assert outer == pytest.approx(8.0, rel=1e-12)
    # the control: the same triangles without their midpoints are the polygon
    flat = to_ngsolve(straight)
    flat_incl = ng.Integrate(ng.CF(1), flat, definedon=flat.Materials("inclusion"), order=8)
    assert flat_incl == pytest.approx(polygon, rel=1e-12)


def test_to_ngsolve_refuses_overlapping_groups(mesh1):
    pytest.importorskip("ngsolve")
    from dataclasses import replace

    from cad_cornerlop.io.ngsolve import to_ngsolve

    both = replace(mesh1, boundary_groups={**mesh1.boundary_groups, "walls": np.array([LEFT, TOP])})
    with pytest.raises(cl.InputError, match="CAD edge 3 is in 2 physical groups .*an NGSolve mesh gives each element one name"):
        to_ngsolve(both)


# ---------------------------------------------------------------------------------------------
# gmsh


def _gmsh_open(path):
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.logger.stop()  # (the logger outlives gmsh.finalize())
    gmsh.logger.start()
    gmsh.open(str(path))
    return gmsh


def _gmsh_close(gmsh):
    gmsh.logger.stop()  # else the next gmsh session's logger.start() warns
    gmsh.finalize()


def _complaints(gmsh):
    out = [line for line in gmsh.logger.get() if not line.startswith(("Info", "Progress"))]
    gmsh.logger.stop()
    gmsh.logger.start()
    return out


@pytest.mark.parametrize("version", ["4.1", "2.2"])
def test_gmsh_create_geometry_and_optimize(mesh1, tmp_path, version):
    """gmsh rebuilds a geometry for the discrete entities of our file (the closed circle needs
    its point entity) and Laplace smoothing then moves the interior nodes, the boundary ones
    staying on their curves. MSH 2.2 has no $Entities, so no point entities: gmsh's
    ``createTopology()`` must make them first (gmsh's own 2.2 files need it too)."""
    path = tmp_path / "m.msh"
    mesh1.write(path, version=version)
    gmsh = _gmsh_open(path)
    try:
        assert _complaints(gmsh) == []
        if version == "2.2":
            gmsh.model.mesh.createTopology()
        gmsh.model.mesh.createGeometry()
        assert _complaints(gmsh) == []
        gmsh.model.mesh.optimize("Laplace2D", niter=3)
        assert _complaints(gmsh) == []
        n_nodes = 0
        for dim, tag in gmsh.model.getEntities():
            _, xyz, _ = gmsh.model.mesh.getNodes(dim, tag, includeBoundary=False)
            xy = xyz.reshape(-1, 3)[:, :2]
            n_nodes += len(xy)
            if dim == 1:  # the nodes of CAD edge s (entity s + 1) stayed on it
                assert off_edge(tag - 1, xy.T).max() < 1e-12, tag
            elif dim == 2:  # and the region's nodes moved: optimize did something
                from scipy.spatial import cKDTree

                dist, _ = cKDTree(mesh1.points).query(xy)
                assert (dist > 1e-3).sum() > len(xy) / 4, tag
        assert n_nodes == mesh1.n_points
    finally:
        _gmsh_close(gmsh)


def test_gmsh_reads_second_order(mesh2, tmp_path):
    """gmsh opens the 6-node files without a word, with element types 8 and 9 and the groups."""
    for version in ("4.1", "2.2"):
        path = tmp_path / f"m{version}.msh"
        mesh2.write(path, version=version)
        gmsh = _gmsh_open(path)
        try:
            assert _complaints(gmsh) == []
            types, etags, _ = gmsh.model.mesh.getElements()
            assert dict(zip(map(int, types), map(len, etags))) == {8: len(mesh2.edges), 9: mesh2.n_triangles}
            names = {gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups()}
            assert names == set(NAMES) | {"matrix", "inclusion"}
            if version == "4.1":
                gmsh.model.mesh.createGeometry()
                assert _complaints(gmsh) == []
        finally:
            _gmsh_close(gmsh)
