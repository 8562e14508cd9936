"""Mesh files: MSH 4.1 / 2.2 (ASCII, binary) and meshio formats, read back by us, gmsh, meshio
and scikit-fem; pyvista grids; bad input.

The test meshes come from :func:`square_with_hole` (scipy Delaunay of a jittered grid), wrapped in
the ``mesh`` / ``named_mesh`` fixtures so they can later be swapped for the real mesher's output.
"""

import os

import meshio
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay

from cad_cornerlop.errors import FormatError, InputError
from cad_cornerlop.io import SUPPORTED, read, write
from cad_cornerlop.io.msh import read_msh, write_msh
from cad_cornerlop.result import Mesh

from hypothesis_profiles import examples

#: curve index -> CAD edge (source): bottom-left, bottom-right, right, top-right, top-left, left,
#: the 4 sides of the hole (one CAD edge, a closed loop), the interface x = 1 between the regions
CURVE_SOURCE = np.array([0, 1, 2, 3, 4, 5, 6, 6, 6, 6, 7])
NAMED = dict(
    boundary_groups={"outer": np.array([0, 1, 2, 3, 4, 5]), "hole": np.array([6]), "walls": np.array([6, 0])},
    region_groups={"steel": np.array([0])},
)
#: the same groups without the overlap ("walls" shares CAD edges 0 and 6), which MSH 2.2 refuses
DISJOINT = dict(boundary_groups={"outer": np.array([0, 1, 2, 3, 4, 5]), "hole": np.array([6])},
                region_groups={"steel": np.array([0])})
#: the physical groups the layout rule of io/groups.py promises, written out by hand: tags unique
#: across dimensions, the edge groups numbered after the largest region tag (2, or 3 when named)
GROUPS_DEFAULT = {(2, 1): "left", (2, 2): "right", **{(1, s + 3): f"edge_{s + 1}" for s in range(8)}}
GROUPS_NAMED = {(2, 1): "steel", (2, 3): "right", (1, 4): "outer", (1, 5): "hole", (1, 6): "walls", (1, 14): "edge_8"}
GROUPS_DISJOINT = {(2, 1): "steel", (2, 3): "right", (1, 4): "outer", (1, 5): "hole", (1, 13): "edge_8"}
#: group -> regions / CAD edges it holds (by the same rule)
MEMBERS_DEFAULT = {**{(2, r + 1): {r} for r in range(2)}, **{(1, s + 3): {s} for s in range(8)}}
MEMBERS_NAMED = {(2, 1): {0}, (2, 3): {1}, (1, 4): {0, 1, 2, 3, 4, 5}, (1, 5): {6}, (1, 6): {0, 6}, (1, 14): {7}}
MEMBERS_DISJOINT = {(2, 1): {0}, (2, 3): {1}, (1, 4): {0, 1, 2, 3, 4, 5}, (1, 5): {6}, (1, 13): {7}}


def square_with_hole(h=0.125, named=False):
    """``named``: False (default groups), True (named, overlapping) or "disjoint"."""
    return _square_with_hole(h, {False: {}, True: NAMED, "disjoint": DISJOINT}[named])


def _square_with_hole(h, groups):
    """[0, 2] x [0, 1] minus the hole [0.25, 0.75]^2, regions x < 1 and x > 1, 11 curves."""
    xs, ys = np.arange(0, 2 + h / 2, h), np.arange(0, 1 + h / 2, h)
    p = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
    x, y = p[:, 0], p[:, 1]
    strictly_in = (x > 0.25 + 1e-9) & (x < 0.75 - 1e-9) & (y > 0.25 + 1e-9) & (y < 0.75 - 1e-9)
    p = p[~strictly_in]
    x, y = p[:, 0], p[:, 1]
    near = lambda a, b: np.isclose(a, b)  # noqa: E731
    in_band = lambda a: (a > 0.24) & (a < 0.76)  # noqa: E731
    on_hole = ((near(x, 0.25) | near(x, 0.75)) & in_band(y)) | ((near(y, 0.25) | near(y, 0.75)) & in_band(x))
    fixed = on_hole | near(x, 0) | near(x, 1) | near(x, 2) | near(y, 0) | near(y, 1)
    rng = np.random.default_rng(0)  # jitter the free points: a unique Delaunay triangulation
    p[~fixed] += rng.uniform(-0.1 * h, 0.1 * h, (int((~fixed).sum()), 2))
    t = Delaunay(p).simplices.astype(np.int64)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    cw = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
    t[cw] = t[cw][:, [0, 2, 1]]
    g = p[t].mean(1)
    t = t[~((g[:, 0] > 0.25) & (g[:, 0] < 0.75) & (g[:, 1] > 0.25) & (g[:, 1] < 0.75))]
    regions = (p[t].mean(1)[:, 0] > 1).astype(np.int64)
    half = {(int(u), int(v)): r for k in range(3) for (u, v), r in zip(t[:, [k, (k + 1) % 3]], regions)}
    edges, curve = [], []
    for (u, v), r in half.items():
        mx, my = (p[u] + p[v]) / 2
        if (v, u) not in half:  # boundary edge, oriented with the domain on its left
            k = (0 if mx < 1 else 1) if near(my, 0) else 2 if near(mx, 2) else (3 if mx > 1 else 4) if near(my, 1) \
                else 5 if near(mx, 0) else 6 if near(my, 0.25) else 7 if near(mx, 0.75) else 8 if near(my, 0.75) else 9
            edges.append((u, v))
            curve.append(k)
        elif half[(v, u)] != r and p[v, 1] > p[u, 1]:  # interface, oriented upwards
            edges.append((u, v))
            curve.append(10)
    corners = [int(np.flatnonzero(np.all(np.isclose(p, q), 1))[0]) for q in [(0, 0), (2, 0)]]
    edges = np.array(edges, np.int64)
    m = Mesh(points=p, triangles=t, regions=regions, edges=edges, edge_curve=np.array(curve, np.int64),
                edge_param=np.sort(rng.uniform(0, 1, (len(edges), 2)), 1), curve_source=CURVE_SOURCE.copy(),
                region_names=["left", "right"], **groups, lopped=np.array(corners),
                ball_radius=np.array([0.1, 0.15]), n_input=12, min_angle=20.0,
                plane=(np.array([0.0, 1.0, 0.0]), np.array([1.0, 0, 0]), np.array([0, 0, 1.0])),
                stats={"ball_splits": 3, "curve_splits": np.int64(7)})
    m.verify()  # the project's invariant checker (no PRCC here: the curve checks do not apply)
    return m


@pytest.fixture
def mesh():
    return square_with_hole()


@pytest.fixture
def named_mesh():
    return square_with_hole(named=True)


@pytest.fixture(params=[False, True, "disjoint"], ids=["default_groups", "named_groups", "disjoint_groups"])
def any_mesh(request):
    return square_with_hole(named=request.param)


def expected_groups(m):
    if not m.region_groups:
        return GROUPS_DEFAULT, MEMBERS_DEFAULT
    return (GROUPS_NAMED, MEMBERS_NAMED) if "walls" in m.boundary_groups else (GROUPS_DISJOINT, MEMBERS_DISJOINT)


def refused_in_22(m, path, version, **options):
    """MSH 2.2 cannot give an element two physical groups: the overlapping groups are refused
    with an InputError that points to 4.1 (and no file is left behind). True when refused."""
    if version != "2.2" or "walls" not in m.boundary_groups:
        return False
    with pytest.raises(InputError, match=r"'outer', 'walls'.*version='4.1'"):
        write_msh(m, path, version=version, **options)
    assert not os.path.exists(path)
    return True


def check_invariants(m):
    """Independent sanity of a test mesh: CCW triangles, edges are triangle sides, ids in range."""
    p = m.points[m.triangles]
    area = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    assert np.all(area > 0)
    sides = {frozenset(e) for k in range(3) for e in m.triangles[:, [k, (k + 1) % 3]].tolist()}
    assert all(frozenset(e) in sides for e in m.edges.tolist())
    assert len(m.regions) == len(m.triangles) and m.regions.min() >= 0
    assert len(m.edge_curve) == len(m.edges)


def test_factory_mesh_is_sound(any_mesh):
    check_invariants(any_mesh)
    assert set(any_mesh.edge_curve.tolist()) == set(range(11))
    assert np.bincount(any_mesh.regions).tolist() == [96, 128]


VARIANTS = [("4.1", False), ("4.1", True), ("2.2", False), ("2.2", True)]
VARIANT_IDS = [f"{v}-{'bin' if b else 'ascii'}" for v, b in VARIANTS]


def sources_of(m):
    return m.curve_source[m.edge_curve]


def same_groups(a, b):
    return {k: set(np.asarray(v).tolist()) for k, v in a.items()} == {k: set(np.asarray(v).tolist()) for k, v in b.items()}


@pytest.mark.parametrize("version,binary", VARIANTS, ids=VARIANT_IDS)
def test_msh_round_trip_with_metadata(any_mesh, tmp_path, version, binary):
    m = any_mesh
    path = tmp_path / "m.msh"
    if refused_in_22(m, path, version, binary=binary):
        return
    write(m, path, version=version, binary=binary)
    r = read(path)
    check_invariants(r)
    for f in ("points", "triangles", "regions", "edges", "edge_curve", "edge_param", "curve_source", "lopped",
              "ball_radius"):
        assert np.array_equal(getattr(r, f), getattr(m, f)), f
    assert r.region_names == m.region_names and same_groups(r.boundary_groups, m.boundary_groups)
    assert same_groups(r.region_groups, m.region_groups)
    assert (r.n_input, r.min_angle, r.completed) == (m.n_input, m.min_angle, m.completed)
    assert r.stats == {"ball_splits": 3, "curve_splits": 7}
    assert all(np.array_equal(a, b) for a, b in zip(r.plane, m.plane))


@pytest.mark.parametrize("version,binary", VARIANTS, ids=VARIANT_IDS)
def test_msh_round_trip_from_groups_only(any_mesh, tmp_path, version, binary):
    """Without $CornerlopMesh the groups are rebuilt from the physical groups alone."""
    m = any_mesh
    path = tmp_path / "m.msh"
    if refused_in_22(m, path, version, binary=binary, metadata=False):
        return
    write_msh(m, path, version=version, binary=binary, metadata=False)
    assert b"CornerlopMesh" not in path.read_bytes()
    r = read_msh(path)
    assert np.array_equal(r.points, m.points) and np.array_equal(r.triangles, m.triangles)
    assert np.array_equal(r.regions, m.regions) and np.array_equal(r.edges, m.edges)
    assert np.array_equal(sources_of(r), sources_of(m))
    assert same_groups(r.boundary_groups, m.boundary_groups)
    assert same_groups(r.region_groups, m.region_groups)
    if not m.region_groups:
        assert r.region_names == m.region_names
    # the inverse is exact up to what the file holds: writing it again gives the same bytes
    again = tmp_path / "again.msh"
    write_msh(r, again, version=version, binary=binary, metadata=False)
    assert again.read_bytes() == path.read_bytes()


def _gmsh_model(path):
    import gmsh
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.logger.start()
    gmsh.open(str(path))
    complaints = [line for line in gmsh.logger.get() if not line.startswith("Info")]
    gmsh.logger.stop()
    return gmsh, complaints


@pytest.mark.parametrize("version,binary", VARIANTS, ids=VARIANT_IDS)
def test_gmsh_reads_our_msh(any_mesh, tmp_path, version, binary):
    m = any_mesh
    path = tmp_path / "m.msh"
    if refused_in_22(m, path, version, binary=binary):
        return
    write(m, path, version=version, binary=binary)
    gmsh, complaints = _gmsh_model(path)
    try:
        assert complaints == []  # no warnings or errors while reading
        tags, coords, _ = gmsh.model.mesh.getNodes()
        assert len(tags) == m.n_points
        assert np.array_equal(coords.reshape(-1, 3)[:, :2], m.points[np.asarray(tags, np.int64) - 1])
        types, etags, _ = gmsh.model.mesh.getElements()
        counts = dict(zip(map(int, types), map(len, etags)))
        assert counts == {1: len(m.edges), 2: m.n_triangles}
        names, members = expected_groups(m)
        groups = gmsh.model.getPhysicalGroups()
        assert {(d, t): gmsh.model.getPhysicalName(d, t) for d, t in groups} == names
        src = sources_of(m)
        for d, t in groups:
            ents = {int(e) - 1 for e in gmsh.model.getEntitiesForPhysicalGroup(d, t)}
            assert ents == members[(d, t)]
            n_el = sum(len(x) for e in ents for x in gmsh.model.mesh.getElements(d, e + 1)[1])
            expect = np.isin(m.regions, list(ents)).sum() if d == 2 else np.isin(src, list(ents)).sum()
            assert n_el == expect
        if version == "4.1":  # the $Entities boundaries: region "left" is bounded by 5 CAD edges
            bound = {abs(t) for _, t in gmsh.model.getBoundary([(2, 1)], oriented=True)}
            assert bound == {1, 5, 6, 7, 8}
    finally:
        gmsh.finalize()


def _sorted_triangles(points, tri):
    return np.array(sorted(map(tuple, np.sort(points[tri].reshape(len(tri), -1), axis=1).tolist())))


@pytest.mark.parametrize("version,binary", VARIANTS, ids=VARIANT_IDS)
def test_meshio_reads_our_msh(mesh, tmp_path, version, binary):
    path = tmp_path / "m.msh"
    write(mesh, path, version=version, binary=binary)
    r = meshio.read(path)
    tri = np.concatenate([b.data for b in r.cells if b.type == "triangle"])
    lines = np.concatenate([b.data for b in r.cells if b.type == "line"])
    assert len(tri) == mesh.n_triangles and len(lines) == len(mesh.edges)
    assert np.array_equal(_sorted_triangles(r.points[:, :2], tri), _sorted_triangles(mesh.points, mesh.triangles))
    phys = np.concatenate([a for b, a in zip(r.cells, r.cell_data["gmsh:physical"]) if b.type == "triangle"])
    # triangles come back grouped by region; region r is physical group r + 1 ("left", "right")
    assert np.bincount(phys).tolist() == [0, 96, 128]
    assert {k: v.tolist() for k, v in r.field_data.items()} == {n: [t, d] for (d, t), n in GROUPS_DEFAULT.items()}


@pytest.mark.parametrize("binary", [False, True], ids=["ascii", "bin"])
def test_skfem_loads_named_groups(any_mesh, tmp_path, binary):
    import skfem
    m = any_mesh
    path = tmp_path / "m.msh"
    write(m, path, binary=binary)
    sk = skfem.MeshTri.load(str(path))
    assert sk.p.shape == (2, m.n_points) and sk.t.shape == (3, m.n_triangles)
    names, members = expected_groups(m)
    src = sources_of(m)
    for (d, t), name in names.items():
        if d == 1:
            facets = sk.boundaries[name]
            assert len(facets) == np.isin(src, list(members[(d, t)])).sum(), name
        else:
            assert len(sk.subdomains[name]) == np.isin(m.regions, list(members[(d, t)])).sum(), name
    if "hole" in names.values():  # the facets of "hole" really lie on the hole's boundary
        mid = sk.p[:, sk.facets[:, sk.boundaries["hole"]]].mean(1)
        dist = np.maximum(np.abs(mid[0] - 0.5), np.abs(mid[1] - 0.5))
        assert np.allclose(dist, 0.25)


def test_skfem_loads_msh22(mesh, tmp_path):
    """scikit-fem reads 2.2 too (it matches names by tag only, so use 4.1 for named groups)."""
    import skfem
    write(mesh, tmp_path / "m.msh", version="2.2")
    sk = skfem.MeshTri.load(str(tmp_path / "m.msh"))
    assert sk.t.shape == (3, mesh.n_triangles)
    assert sorted(len(v) for v in sk.subdomains.values()) == [96, 128]


def test_reads_files_gmsh_wrote(tmp_path):
    """Our reader on gmsh's own output (point elements, its own entities and numbering)."""
    import gmsh
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.addRectangle(0, 0, 0, 2, 1)
        gmsh.model.occ.synchronize()
        gmsh.model.addPhysicalGroup(2, [1], 7, name="plate")
        gmsh.model.addPhysicalGroup(1, [1, 2], 3, name="bottom_right")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.3)
        gmsh.model.mesh.generate(2)
        n_nodes = len(gmsh.model.mesh.getNodes()[0])
        n_tri = len(gmsh.model.mesh.getElements(2)[1][0])
        n_lines = sum(len(gmsh.model.mesh.getElements(1, c)[1][0]) for c in (1, 2))
        out = {}
        for v, b in VARIANTS:
            gmsh.option.setNumber("Mesh.MshFileVersion", float(v))
            gmsh.option.setNumber("Mesh.Binary", int(b))
            out[(v, b)] = tmp_path / f"g{v}{b}.msh"
            gmsh.write(str(out[(v, b)]))
    finally:
        gmsh.finalize()
    for path in out.values():
        r = read_msh(path)
        assert r.n_triangles == n_tri and len(r.edges) == n_lines and r.n_points == n_nodes
        check_invariants(r)
        # gmsh's tags (7 and 3) do not follow our default rule: both come back as named groups
        assert r.region_names == ["region_1"] and same_groups(r.region_groups, {"plate": [0]})
        assert same_groups(r.boundary_groups, {"bottom_right": [0, 1]})
        assert set(sources_of(r).tolist()) == {0, 1}


@pytest.mark.parametrize("binary", [False, True], ids=["ascii", "bin"])
def test_reads_msh22_files_meshio_wrote(mesh, tmp_path, binary):
    src = sources_of(mesh)
    foreign = meshio.Mesh(
        np.column_stack([mesh.points, np.zeros(mesh.n_points)]),
        [("line", mesh.edges), ("triangle", mesh.triangles)],
        cell_data={"gmsh:physical": [src + 1, mesh.regions + 1], "gmsh:geometrical": [src + 1, mesh.regions + 1]},
        field_data={"left": np.array([1, 2]), "right": np.array([2, 2])},
    )
    meshio.write(tmp_path / "m.msh", foreign, file_format="gmsh22", binary=binary)
    r = read_msh(tmp_path / "m.msh")
    assert np.array_equal(r.points, mesh.points) and np.array_equal(r.triangles, mesh.triangles)
    assert np.array_equal(r.regions, mesh.regions) and np.array_equal(sources_of(r), src)
    assert r.region_names == ["left", "right"]


@pytest.mark.parametrize("ext,options", [(".vtu", {}), (".vtu", {"binary": False}), (".vtk", {}),
                                         (".vtk", {"binary": False}), (".xdmf", {}), (".mesh", {}),
                                         (".med", {}), (".obj", {})])
def test_meshio_formats_round_trip(mesh, tmp_path, ext, options):
    path = tmp_path / f"m{ext}"
    write(mesh, path, **options)
    r = read(path)
    lossy = ext == ".vtu" and not options.get("binary", True)  # meshio's ASCII VTU: 12 digits
    same = (lambda a, b: np.allclose(a, b, rtol=0, atol=1e-11)) if lossy else np.array_equal  # noqa: E731
    assert same(r.points, mesh.points) and np.array_equal(r.triangles, mesh.triangles)
    if ext == ".obj":  # triangles only
        return
    assert np.array_equal(r.regions, mesh.regions) and np.array_equal(r.edges, mesh.edges)
    assert np.array_equal(sources_of(r), sources_of(mesh))
    if ext != ".mesh":
        assert np.array_equal(r.edge_curve, mesh.edge_curve) and same(r.edge_param, mesh.edge_param)
    m = meshio.read(path)  # and what meshio itself sees
    assert sum(len(b.data) for b in m.cells if b.type == "triangle") == mesh.n_triangles


def test_vtu_cell_data_has_gmsh_style_tags(named_mesh, tmp_path):
    write(named_mesh, tmp_path / "m.vtu")
    m = meshio.read(tmp_path / "m.vtu")
    kinds = [b.type for b in m.cells]
    assert kinds == ["line", "triangle"]
    phys_tri = m.cell_data["gmsh:physical"][1]
    assert set(phys_tri.tolist()) == {1, 3}  # "steel" (tag 1) and the default group of region 1
    assert np.array_equal(m.cell_data["region"][1], named_mesh.regions)


@pytest.mark.parametrize("ext", [".vtu", ".vtk", ".xdmf", ".mesh", ".med", ".msh"])
def test_mesh_without_edges_round_trips(tmp_path, ext):
    """Triangles only (no marked edges): meshio's VTK / XDMF writers and its MED reader fail on
    an empty line block, so none is written."""
    p = np.array([[0, 0], [1, 0], [0, 1], [1, 1.0]])
    m = Mesh(points=p, triangles=np.array([[0, 1, 2], [1, 3, 2]]), regions=np.array([0, 1]),
             edges=np.zeros((0, 2), np.int64), edge_curve=np.zeros(0, np.int64),
             curve_source=np.zeros(0, np.int64))
    write(m, tmp_path / f"m{ext}")
    r = read(tmp_path / f"m{ext}")
    assert np.array_equal(r.points, p) and np.array_equal(r.triangles, m.triangles)
    assert np.array_equal(r.regions, [0, 1]) and len(r.edges) == 0


def test_med_families_carry_the_named_groups(named_mesh, tmp_path):
    """MED (Salome, code_aster): every triangle's and line's element family lists exactly the
    physical groups its region / CAD edge belongs to (the groups this file defines above), and
    the HDF5 layout is MED's (families under FAS, cells under MAI.TR3 / MAI.SE2)."""
    import h5py

    path = tmp_path / "m.med"
    write(named_mesh, path)
    m = meshio.read(path)
    kinds = [b.type for b in m.cells]
    tri = m.cells[kinds.index("triangle")].data
    lines = m.cells[kinds.index("line")].data
    assert np.array_equal(tri, named_mesh.triangles) and np.array_equal(lines, named_mesh.edges)
    fam_t = m.cell_data["cell_tags"][kinds.index("triangle")]
    fam_l = m.cell_data["cell_tags"][kinds.index("line")]
    assert (fam_t < 0).all() and (fam_l < 0).all()  # MED: element families are negative
    def groups_of(dim, ent):  # noqa: E306
        return sorted(GROUPS_NAMED[k] for k, mem in MEMBERS_NAMED.items() if k[0] == dim and ent in mem)
    for f, r in zip(fam_t, named_mesh.regions):
        assert sorted(m.cell_tags[f]) == groups_of(2, int(r))
    for f, e in zip(fam_l, sources_of(named_mesh)):
        assert sorted(m.cell_tags[f]) == groups_of(1, int(e))
    with h5py.File(path, "r") as h:
        step = next(iter(h["ENS_MAA/mesh"].values()))
        assert step["MAI/TR3/NOD"].attrs["NBR"] == named_mesh.n_triangles
        assert step["MAI/SE2/NOD"].attrs["NBR"] == len(named_mesh.edges)
        assert "ELEME" in h["FAS/mesh"]


# -- randomised round trips --------------------------------------------------------------------
@st.composite
def random_meshes(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(4, 40))
    p = rng.uniform(-1e3, 1e3, (n, 2))
    t = Delaunay(p).simplices.astype(np.int64)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    cw = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
    t[cw] = t[cw][:, [0, 2, 1]]
    nreg = min(draw(st.integers(1, 4)), len(t))
    regions = rng.permutation(np.arange(len(t)) % nreg)  # no empty region (2.2 cannot keep one)
    sides = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), 1), axis=0)
    edges = sides[rng.random(len(sides)) < 0.4]
    ncurve = draw(st.integers(1, 6))
    curve_source = rng.integers(0, 9, ncurve)
    edge_curve = rng.integers(0, ncurve, len(edges))
    named = draw(st.booleans())
    groups = {}
    if named:
        groups = dict(boundary_groups={f"b{i}": rng.choice(9, rng.integers(1, 4)) for i in range(2)},
                      region_groups={f"r {i}": rng.choice(nreg, 1) for i in range(draw(st.integers(0, 2)))})
    return Mesh(points=p, triangles=t, regions=regions, edges=edges, edge_curve=edge_curve,
                curve_source=curve_source, region_names=[f"reg{i}" for i in range(nreg)], **groups)


@settings(max_examples=examples(25), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(m=random_meshes(), variant=st.sampled_from(VARIANTS), metadata=st.booleans())
@pytest.mark.slow
def test_random_msh_round_trip(tmp_path, m, variant, metadata):
    from cad_cornerlop.io.groups import physical_groups

    path = tmp_path / "r.msh"
    ents = [e for g in physical_groups(m) for e in ((g[0], x) for x in g[3])]
    if variant[0] == "2.2" and len(ents) > len(set(ents)):  # an entity in two groups
        with pytest.raises(InputError, match="4.1"):
            write_msh(m, path, version=variant[0], binary=variant[1], metadata=metadata)
        return
    write_msh(m, path, version=variant[0], binary=variant[1], metadata=metadata)
    r = read_msh(path)
    assert np.array_equal(r.points, m.points) and np.array_equal(r.triangles, m.triangles)
    # the file's lines run with the domain on the left; the metadata turns them back
    assert np.array_equal(r.regions, m.regions)
    assert np.array_equal(r.edges, m.edges if metadata else domain_left_edges(m))
    assert np.array_equal(sources_of(r), sources_of(m))
    present = set(sources_of(m).tolist())
    for name, ids in m.boundary_groups.items():  # groups keep the CAD edges the mesh has
        expect = set(ids.tolist()) if metadata else set(ids.tolist()) & present
        assert set(r.boundary_groups[name].tolist()) == expect
    if not metadata:  # what the file holds is read back exactly: writing again, same bytes
        again = tmp_path / "again.msh"
        write_msh(r, again, version=variant[0], binary=variant[1], metadata=False)
        assert again.read_bytes() == path.read_bytes()


def domain_left_edges(m):
    """``m.edges`` turned, by a rule written out here, so that a triangle is on the left of each
    boundary edge and the lower region on the left of each interface."""
    left = {}
    for t, r in zip(m.triangles[:, :3].tolist(), m.regions.tolist()):
        for k in range(3):
            left[(t[k], t[(k + 1) % 3])] = r
    out = m.edges.copy()
    for i, (a, b) in enumerate(m.edges[:, :2].tolist()):
        la, lb = left.get((a, b)), left.get((b, a))
        if (la is None and lb is not None) or (la is not None and lb is not None and lb < la):
            out[i, 0], out[i, 1] = b, a
    return out


# -- pyvista ----------------------------------------------------------------------------------
def _circumradius(p):
    """Circumradius by solving for the circumcentre (independent of io/pyvista.py's formula)."""
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    lhs = np.stack([b - a, c - a], 1)  # |x - a|^2 = |x - b|^2 = |x - c|^2, with x - a = centre
    rhs = 0.5 * np.stack([((b - a) ** 2).sum(1), ((c - a) ** 2).sum(1)], 1)
    centre = np.linalg.solve(lhs, rhs[..., None])[..., 0]
    return np.hypot(*centre.T)


def test_to_pyvista(mesh):
    import pyvista as pv
    pv.OFF_SCREEN = True
    grid = mesh.to_pyvista()
    assert grid.n_cells == mesh.n_triangles and grid.n_points == mesh.n_points
    assert np.all(grid.celltypes == pv.CellType.TRIANGLE)
    assert np.array_equal(grid.cell_data["region"], mesh.regions)
    assert np.allclose(grid.points[:, 2], 0) and np.array_equal(grid.points[:, :2], mesh.points)
    assert np.allclose(grid.cell_data["min_angle"], mesh.angles().min(1))
    p = mesh.points[mesh.triangles]
    shortest = np.min([np.hypot(*(p[:, i] - p[:, (i + 1) % 3]).T) for i in range(3)], 0)
    assert np.allclose(grid.cell_data["radius_edge"], _circumradius(p) / shortest)
    # a quality mesh: radius-edge ratio and minimum angle agree, R/l = 1 / (2 sin(min angle))
    assert np.allclose(grid.cell_data["radius_edge"], 1 / (2 * np.sin(np.radians(grid.cell_data["min_angle"]))))


def test_to_pyvista_in_3d_lies_on_the_sketch_plane(mesh):
    import pyvista  # noqa: F401
    grid = mesh.to_pyvista(in_3d=True)  # plane: origin (0, 1, 0), xdir = X, ydir = Z
    assert np.array_equal(grid.points, np.column_stack([mesh.points[:, 0], np.ones(mesh.n_points), mesh.points[:, 1]]))


def test_boundary_to_pyvista(mesh):
    import pyvista  # noqa: F401
    from cad_cornerlop.io.pyvista import boundary_to_pyvista

    poly = boundary_to_pyvista(mesh)
    assert poly.n_lines == len(mesh.edges)
    assert np.array_equal(poly.lines.reshape(-1, 3)[:, 1:], mesh.edges)
    assert np.array_equal(poly.cell_data["marker"], sources_of(mesh))
    assert np.array_equal(poly.cell_data["curve"], mesh.edge_curve)


# -- bad input --------------------------------------------------------------------------------
def test_unknown_extension_names_it_and_the_supported_list(mesh, tmp_path):
    with pytest.raises(FormatError) as exc:
        write(mesh, tmp_path / "m.xyz")
    assert "'.xyz'" in str(exc.value) and all(e in str(exc.value) for e in SUPPORTED)
    with pytest.raises(FormatError, match="none"):
        read(tmp_path / "noextension")


@pytest.mark.parametrize("ext", [".msh", ".vtu"])
def test_unwritable_path_names_the_path(mesh, tmp_path, ext):
    missing = tmp_path / "no" / "such" / f"m{ext}"
    with pytest.raises(FormatError, match="does not exist"):
        write(mesh, missing)
    (tmp_path / "afile").write_text("x")
    under_a_file = tmp_path / "afile" / f"m{ext}"  # fails even as root
    with pytest.raises(FormatError) as exc:
        write(mesh, under_a_file)
    assert "afile" in str(exc.value)
    with pytest.raises(FormatError):
        write(mesh, tmp_path)  # a directory


def test_bad_options_and_versions(mesh, tmp_path):
    with pytest.raises(FormatError, match="3.0"):
        write(mesh, tmp_path / "m.msh", version="3.0")
    with pytest.raises(FormatError, match="binery"):
        write(mesh, tmp_path / "m.msh", binery=True)


def test_bad_mesh_arrays_raise_input_error(mesh, tmp_path):
    bad = Mesh(points=mesh.points, triangles=mesh.triangles + mesh.n_points, regions=mesh.regions)
    with pytest.raises(InputError, match="triangles"):
        write(bad, tmp_path / "m.msh")
    with pytest.raises(InputError, match="regions"):
        write(Mesh(points=mesh.points, triangles=mesh.triangles, regions=mesh.regions[:-1]), tmp_path / "m.vtu")


@pytest.mark.parametrize("version,binary", VARIANTS, ids=VARIANT_IDS)
def test_truncated_or_garbled_msh_raises_format_error(mesh, tmp_path, version, binary):
    path = tmp_path / "m.msh"
    write(mesh, path, version=version, binary=binary, metadata=False)
    data = path.read_bytes()
    for cut in (len(data) // 2, data.index(b"$Elements") + 12):
        path.write_bytes(data[:cut])
        with pytest.raises(FormatError):
            read(path)
    path.write_bytes(b"hello\n")
    with pytest.raises(FormatError, match="Section"):
        read(path)
    with pytest.raises(FormatError, match="no such file"):
        read(tmp_path / "missing.msh")


# -- the file rules of issue 14 -----------------------------------------------------------------
def test_physical_tags_unique_across_dimensions(any_mesh, tmp_path):
    """gmsh numbers physical groups globally; so do we (scikit-fem and Medit refs look up by tag
    alone). Read from the file by meshio, not by our reader."""
    m = any_mesh
    write_msh(m, tmp_path / "m.msh")
    tags = [int(v[0]) for v in meshio.read(tmp_path / "m.msh").field_data.values()]
    assert len(tags) == len(set(tags)) == len(expected_groups(m)[0])


@pytest.mark.parametrize("version", ["4.1", "2.2"])
def test_lines_have_the_domain_on_their_left(tmp_path, version):
    """Every line in the file, as meshio reads it, has a triangle on its left, and none on its
    right unless it is an interface, whose left triangle is then the lower region. The fixture's
    edges (already so) are first turned along made-up curve directions, half of them reversed."""
    m = square_with_hole()
    rev = np.arange(len(m.edges)) % 2 == 1
    m.edges[rev] = m.edges[rev][:, ::-1]
    write_msh(m, tmp_path / "m.msh", version=version)
    r = meshio.read(tmp_path / "m.msh")
    lines = np.concatenate([b.data for b in r.cells if b.type == "line"])
    tri = np.concatenate([b.data for b in r.cells if b.type == "triangle"])
    reg = np.concatenate([d for b, d in zip(r.cells, r.cell_data["gmsh:physical"]) if b.type == "triangle"])
    left = {(int(t[k]), int(t[(k + 1) % 3])): int(g) for t, g in zip(tri, reg) for k in range(3)}
    for a, b in lines.tolist():
        assert (a, b) in left
        if (b, a) in left:
            assert left[(a, b)] < left[(b, a)]
    assert len(lines) == len(m.edges)


def test_medit_is_2d_with_unique_refs(mesh, tmp_path):
    write(mesh, tmp_path / "m.mesh")
    text = (tmp_path / "m.mesh").read_text().split()
    assert text[text.index("Dimension") + 1] == "2"
    r = meshio.read(tmp_path / "m.mesh")
    refs = {b.type: set(d.tolist()) for b, d in zip(r.cells, r.cell_data["medit:ref"])}
    assert refs["triangle"] == {1, 2} and refs["line"] == {3 + s for s in range(8)}  # R + s + 1


@pytest.mark.parametrize("ext", [".msh", ".vtu", ".xdmf"])
def test_interrupted_write_leaves_the_old_file(mesh, tmp_path, monkeypatch, ext):
    """Ctrl-C in the middle of a write: the old file is intact and no temporary file is left."""
    import cad_cornerlop.io.msh as msh_mod

    path = tmp_path / f"m{ext}"
    write(mesh, path)
    old = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(msh_mod.v41, "write_elements", interrupted)  # .msh: after the nodes
    monkeypatch.setattr(meshio, "write", interrupted)  # the others
    changed = square_with_hole(h=0.25)
    with pytest.raises(KeyboardInterrupt):
        write(changed, path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == old


# -- second order ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mesh2():
    """A second-order mesh from the mesher: a square with a circular hole, groups named."""
    import cad_cornerlop as cl
    from cad_cornerlop.curves import CircleArc, Line

    sq = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    loop = [Line(sq[i], sq[(i + 1) % 4]) for i in range(4)]
    hole = CircleArc(center=(0.1, 0.0), radius=0.4, t0=0.0, t1=2 * np.pi)
    m = cl.mesh(cl.PRCC.from_faces([[loop, [hole]]]), max_area=0.05, order=2,
                boundaries={"hole": [4], "sides": [0, 1, 2, 3]})
    m.verify()
    return m


def test_second_order_mesh_is_what_it_says(mesh2):
    m = mesh2
    assert m.triangles.shape[1] == 6 and m.edges.shape[1] == 3 and m.order == 2
    v = m.vertex_mesh()
    nv = v.n_points
    assert np.all(m.triangles[:, 3:] >= nv) and np.all(m.edges[:, 2] >= nv)
    p = m.points
    for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):  # gmsh's order: midpoints of 01, 12, 20
        mid = p[m.triangles[:, 3 + k]]
        chord = 0.5 * (p[m.triangles[:, i]] + p[m.triangles[:, j]])
        on_hole = np.abs(np.hypot(mid[:, 0] - 0.1, mid[:, 1]) - 0.4) < 1e-15
        ends_on_hole = np.isin(m.triangles[:, [i, j]], m.edges[m.curve_source[m.edge_curve] == 4, :2]).all(1)
        assert np.allclose(mid[~on_hole], chord[~on_hole], rtol=0, atol=1e-15)
        # a side is curved exactly when it is a hole edge (both ends on the hole, midpoint on it)
        assert np.array_equal(on_hole, ends_on_hole & np.isin(m.triangles[:, 3 + k], m.edges[:, 2]))
    hole = m.edges[m.curve_source[m.edge_curve] == 4]
    r = np.hypot(p[hole, 0] - 0.1, p[hole, 1])
    np.testing.assert_allclose(r, 0.4, rtol=0, atol=1e-15)
    # the arc-length midpoint: equal angles on either side on a circle
    ang = np.arctan2(p[hole][..., 1], p[hole][..., 0] - 0.1)
    d0 = np.angle(np.exp(1j * (ang[:, 2] - ang[:, 0])))
    d1 = np.angle(np.exp(1j * (ang[:, 1] - ang[:, 2])))
    np.testing.assert_allclose(d0, d1, rtol=0, atol=1e-12)
    assert m.stats["straightened"] == 0


def test_verify_catches_a_midpoint_off_its_curve(mesh2):
    """The control: the checker fails when a hole midpoint is put on the chord."""
    from dataclasses import replace

    from cad_cornerlop.verify import VerificationError

    pts = mesh2.points.copy()
    e = mesh2.edges[np.flatnonzero(mesh2.curve_source[mesh2.edge_curve] == 4)[0]]
    pts[e[2]] = 0.5 * (pts[e[0]] + pts[e[1]])
    with pytest.raises(VerificationError, match="off their curves"):
        replace(mesh2, points=pts).verify()


@pytest.mark.parametrize("version,binary", VARIANTS, ids=VARIANT_IDS)
@pytest.mark.parametrize("metadata", [True, False])
def test_second_order_msh_round_trip(mesh2, tmp_path, version, binary, metadata):
    import gmsh

    path = tmp_path / "m.msh"
    write_msh(mesh2, path, version=version, binary=binary, metadata=metadata)
    r = read(path)
    assert np.array_equal(r.points, mesh2.points) and np.array_equal(r.triangles, mesh2.triangles)
    assert np.array_equal(r.edges, mesh2.edges if metadata else domain_left_edges(mesh2))
    assert np.array_equal(sources_of(r), sources_of(mesh2)) and np.array_equal(r.regions, mesh2.regions)
    assert same_groups(r.boundary_groups, mesh2.boundary_groups)
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        types, etags, _ = gmsh.model.mesh.getElements()
        assert dict(zip(map(int, types), map(len, etags))) == {8: len(mesh2.edges), 9: mesh2.n_triangles}
    finally:
        gmsh.finalize()


@pytest.mark.parametrize("ext", [".vtu", ".vtk", ".med"])
def test_second_order_meshio_round_trip(mesh2, tmp_path, ext):
    write(mesh2, tmp_path / f"m{ext}")
    m = meshio.read(tmp_path / f"m{ext}")
    assert {b.type for b in m.cells} == {"triangle6", "line3"}
    r = read(tmp_path / f"m{ext}")
    assert np.array_equal(r.points, mesh2.points) and np.array_equal(r.triangles, mesh2.triangles)
    assert np.array_equal(r.edges, mesh2.edges) and np.array_equal(r.regions, mesh2.regions)


@pytest.mark.parametrize("ext", [".mesh", ".obj", ".xdmf"])
def test_second_order_refused_where_the_format_cannot_hold_it(mesh2, tmp_path, ext):
    with pytest.raises(FormatError, match="second-order"):
        write(mesh2, tmp_path / f"m{ext}")
    assert not list(tmp_path.iterdir())


def test_second_order_pyvista(mesh2):
    import pyvista as pv

    from cad_cornerlop.io.pyvista import boundary_to_pyvista

    grid = mesh2.to_pyvista()
    assert np.all(grid.celltypes == pv.CellType.QUADRATIC_TRIANGLE) and grid.n_cells == mesh2.n_triangles
    assert np.array_equal(grid.cell_connectivity.reshape(-1, 6), mesh2.triangles)
    # VTK_QUADRATIC_TRIANGLE: "the three corner vertices, then the mid-edge nodes of (0,1), (1,2),
    # (2,0)": VTK's own parametric centre of each cell is the P2 map at barycentric (1/3, 1/3,
    # 1/3), where the vertex shape functions are -1/9 and the midpoint ones 4/9
    pc = grid.cell_centers().points[:, :2]
    p = mesh2.points[mesh2.triangles]
    np.testing.assert_allclose(pc, (4 * p[:, 3:].sum(1) - p[:, :3].sum(1)) / 9, rtol=0, atol=1e-12)
    assert boundary_to_pyvista(mesh2).n_lines == len(mesh2.edges)


@pytest.mark.slow
def test_second_order_plot(mesh2, tmp_path):
    mesh2.plot(screenshot=tmp_path / "m.png", histogram=False)
    assert (tmp_path / "m.png").stat().st_size > 1000


def test_elevate_refuses_what_it_cannot_do(mesh2, mesh, tmp_path):
    with pytest.raises(InputError, match="first-order"):
        mesh2.elevate(2)
    with pytest.raises(InputError, match="curve complex"):
        mesh.elevate(2)  # the fixture mesh has no curves
    with pytest.raises(InputError, match="order 3"):
        mesh2.vertex_mesh().elevate(3)
    mesh2.write(tmp_path / "m.msh")
    with pytest.raises(InputError, match="first-order"):
        read(tmp_path / "m.msh").elevate(2)
