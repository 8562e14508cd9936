"""The ``cornerlop`` command: each subcommand on small inputs, the files it writes read back
(by our reader and by gmsh), the summary line, and every error case as one line on stderr."""

import math
import os
import re
import subprocess
import sys
import types

import numpy as np
import pytest
import shapely

import cad_cornerlop as cl
from cad_cornerlop.cli import COMPILING, main

SUMMARY = re.compile(r"^(\d+) points, (\d+) triangles, angles ([\d.]+)\.\.([\d.]+) deg .*?(\d+) lopped corners, [\d.]+ s")

# a 2 x 1 rectangle with a 0.5 x 0.5 square hole: every input angle is 90 degrees (no lopping)
RECT_HOLE = shapely.Polygon([(0, 0), (2, 0), (2, 1), (0, 1)], [[(1.2, 0.25), (1.7, 0.25), (1.7, 0.75), (1.2, 0.75)]])
POLY_TEXT = """# rectangle with a square hole
8 2 0 0
1 0 0
2 2 0
3 2 1
4 0 1
5 1.2 0.25
6 1.7 0.25
7 1.7 0.75
8 1.2 0.75
8 0
1 1 2
2 2 3
3 3 4
4 4 1
5 5 6
6 6 7
7 7 8
8 8 5
1
1 1.45 0.5
"""


def run(argv, capsys):
    """``cornerlop argv``: (status, stdout, stderr without the compile notice).

    On a cold kernel cache the command says once, as a line of its own on stderr, that it is
    compiling; a test's check of stderr must hold whether the kernels are cached or not, so the
    notice (that exact line, at most once, first) is taken out and everything else is kept."""
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    notice = f"cornerlop: {COMPILING}\n"
    assert err.count(notice) <= 1 and (notice not in err or err.startswith(notice)), err
    return rc, out, err.replace(notice, "", 1)


def tri_areas(m):
    p = m.points[m.triangles]
    return 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                  - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))


def check_summary(out, m):
    line = out.splitlines()[0]
    g = SUMMARY.match(line)
    assert g, line
    assert int(g[1]) == m.n_points and int(g[2]) == m.n_triangles
    a = m.angles()
    assert abs(float(g[3]) - a.min()) < 0.006 and abs(float(g[4]) - a.max()) < 0.006
    return int(g[5])


def gmsh_counts(path):
    """Nodes and triangles of an MSH file, as gmsh itself reads them."""
    import gmsh
    gmsh.initialize(["-nopopup"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        tags, _, _ = gmsh.model.mesh.getNodes()
        types_, etags, _ = gmsh.model.mesh.getElements(2)
        ntri = sum(len(t) for ty, t in zip(types_, etags) if ty == 2)
        return len(tags), ntri
    finally:
        gmsh.finalize()


@pytest.fixture
def poly_file(tmp_path):
    p = tmp_path / "rect_hole.poly"
    p.write_text(POLY_TEXT)
    return p


@pytest.fixture(scope="module")
def step_files(tmp_path_factory):
    import cadquery as cq
    d = tmp_path_factory.mktemp("step")
    plate = cq.Workplane().rect(2, 1).extrude(1).faces("<Z").workplane().center(0.3, 0).hole(0.4)
    face = plate.faces("<Z").val()  # a planar face with a round hole
    cq.exporters.export(cq.Workplane().add(face), str(d / "face.step"))
    cq.exporters.export(cq.Workplane().box(2, 1, 0.5), str(d / "box.step"))
    cq.exporters.export(cq.Workplane().circle(1).extrude(1), str(d / "cyl.step"))
    # a 2 x 1 x 0.5 block with a blind hole (d = 0.4, 0.2 deep) from the top: top and bottom differ
    cq.exporters.export(BLIND, str(d / "part.step"))
    return d, face.Area()


def _blind():
    import cadquery as cq
    return cq.Workplane().box(2, 1, 0.5).faces(">Z").workplane().hole(0.4, depth=0.2)


BLIND = _blind()
# (normal, area) of each face of BLIND by OCC (the object itself, before any file): the top with
# the hole's rim, the bottom, four sides, the hole's flat bottom at normal +Z; one cylinder
BLIND_FACES = sorted((tuple(round(c, 9) + 0.0 for c in f.normalAt().toTuple()) if f.geomType() == "PLANE" else None,
                      f.Area()) for f in BLIND.faces().vals() if f.geomType() == "PLANE")


# ---------------------------------------------------------------------------------------------
# mesh


def test_mesh_poly_reads_back(poly_file, tmp_path, capsys):
    out = tmp_path / "m.msh"
    rc, stdout, err = run(["mesh", poly_file, "-o", out, "--max-area", 0.02], capsys)
    assert rc == 0 and err == ""
    m = cl.read(out)
    assert check_summary(stdout, m) == 0
    assert f"wrote {out}" in stdout
    assert abs(tri_areas(m).sum() - RECT_HOLE.area) < 1e-12
    assert tri_areas(m).max() <= 0.02 * (1 + 1e-12)
    assert m.angles().min() >= cl.PROVEN_MIN_ANGLE - 1e-9
    assert gmsh_counts(out) == (m.n_points, m.n_triangles)


def test_mesh_poly_min_angle_size_and_vtu(poly_file, tmp_path, capsys):
    out = tmp_path / "m.vtu"
    rc, stdout, _ = run(["mesh", poly_file, "-o", out, "--min-angle", 28, "--size", 0.15], capsys)
    assert rc == 0
    import meshio

    mm = meshio.read(out)  # an independent reader of the written file
    pts, tri = mm.points[:, :2], mm.cells_dict["triangle"]
    u, v = pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]]
    a = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    assert abs(a.sum() - RECT_HOLE.area) < 1e-12
    # --size h: no triangle larger than the equilateral triangle of side h
    assert a.max() <= math.sqrt(3) / 4 * 0.15**2 * (1 + 1e-12)
    m = cl.Mesh(pts.copy(), tri.astype(np.int64), np.zeros(len(tri), np.int64))
    assert m.angles().min() >= 28 - 1e-9
    assert check_summary(stdout, m) == 0


@pytest.mark.slow
def test_mesh_step_face_msh22_binary(step_files, tmp_path, capsys):
    d, area = step_files
    out, pic = tmp_path / "face.msh", tmp_path / "face.png"
    rc, stdout, err = run(["mesh", d / "face.step", "-o", out, "--max-area", 0.05, "--format", "2.2",
                           "--binary", "--plot", pic], capsys)
    assert rc == 0, err
    head = out.read_bytes()[:40]
    assert head.startswith(b"$MeshFormat\n2.2 1 8\n")  # version 2.2, binary (file-type 1), 8-byte reals
    m = cl.read(out)
    check_summary(stdout, m)
    # the round hole is approximated by inscribed chords: the mesh area is a bit above the face's
    assert 0 < tri_areas(m).sum() - area < 0.01 * area
    assert gmsh_counts(out) == (m.n_points, m.n_triangles)
    from matplotlib.image import imread

    assert imread(pic).shape[0] > 100


def test_mesh_step_face_index_of_solid(step_files, tmp_path, capsys):
    d, _ = step_files
    out = tmp_path / "box.msh"
    rc, stdout, _ = run(["mesh", d / "box.step", "-o", out, "--face", 4], capsys)
    assert rc == 0
    m = cl.read(out)
    # some face of a 2 x 1 x 0.5 box: one of the three face areas
    assert min(abs(tri_areas(m).sum() - a) for a in (2.0, 1.0, 0.5)) < 1e-9
    check_summary(stdout, m)


INFO_ROW = re.compile(r"^\s*(\d+)\s+([\d.e+-]+)\s+(\(([^)]*)\)|not planar \((\w+)\))\s+(\d+)\s+(.*)$")


def info_rows(out):
    rows = {}
    for line in out.splitlines()[2:]:
        g = INFO_ROW.match(line)
        assert g, line
        normal = tuple(float(c) for c in g[4].split(",")) if g[4] else None
        edges = {k: int(n) for n, k in (e.split() for e in g[7].split(", "))}
        rows[int(g[1])] = (normal, float(g[2]), int(g[6]), edges)
    return rows


def test_info_lists_the_faces_as_occ_has_them(step_files, capsys):
    d, _ = step_files
    rc, out, err = run(["info", d / "part.step"], capsys)
    assert rc == 0 and err == ""
    assert out.splitlines()[0] == f"{d / 'part.step'}: 8 faces, in 7 planes and 1 curved face"
    rows = info_rows(out)
    assert sorted(rows) == list(range(8))
    # the planar faces' normals and areas are those of the CadQuery object the file came from
    planar = sorted((n, a) for n, a, _, _ in rows.values() if n is not None)
    assert [n for n, _ in planar] == [n for n, _ in BLIND_FACES]
    assert [a for _, a in planar] == pytest.approx([a for _, a in BLIND_FACES], rel=1e-7)  # 8 digits printed
    top = next(r for r in rows.values() if r[0] == (0, 0, 1) and r[1] > 1)
    assert top[1] == pytest.approx(2 - math.pi * 0.04, rel=1e-7)
    assert top[2] == 1 and top[3] == {"circle": 1, "line": 4}  # the hole's rim: one hole, one circle
    curved = [r for r in rows.values() if r[0] is None]
    assert len(curved) == 1 and "not planar (cylinder)" in out
    assert curved[0][1] == pytest.approx(math.pi * 0.4 * 0.2, rel=1e-7)  # the hole's wall


@pytest.mark.slow
def test_info_face_selector_picks_the_face_cadquery_picks(step_files, capsys):
    d, _ = step_files
    for sel, normal, area in ((">Z", (0, 0, 1), 2 - math.pi * 0.04), ("<Z", (0, 0, -1), 2.0),
                              ("largest", (0, 0, -1), 2.0), (">X", (1, 0, 0), 0.5)):
        rc, out, _ = run(["info", d / "part.step", "--face", sel], capsys)
        assert rc == 0
        rows = list(info_rows(out).values())
        assert len(rows) == 1 and rows[0][0] == normal, (sel, out)
        assert rows[0][1] == pytest.approx(area, rel=1e-7), sel


@pytest.mark.slow
def test_mesh_face_by_selector_and_largest(step_files, tmp_path, capsys):
    d, _ = step_files
    areas = {}
    for sel in (">Z", "<Z", "largest"):
        out = tmp_path / "sel.msh"
        rc, stdout, err = run(["mesh", d / "part.step", "-o", out, "--face", sel, "--max-area", 0.05], capsys)
        assert rc == 0, err
        m = cl.read(out)
        check_summary(stdout, m)
        areas[sel] = tri_areas(m).sum()
    # the top face has the hole's rim (inscribed chords: a little more than the exact area), the
    # bottom none: swapping the selectors swaps the meshes
    top = 2 - math.pi * 0.04
    assert 0 < areas[">Z"] - top < 0.01 * top
    assert areas["<Z"] == pytest.approx(2.0, abs=1e-12) and areas["largest"] == pytest.approx(2.0, abs=1e-12)


def test_3d_part_without_face_lists_its_planar_faces(step_files, capsys):
    d, _ = step_files
    rc, out, err = run(["mesh", d / "part.step", "-o", d / "never.msh"], capsys)
    assert rc == 1 and len(err.splitlines()) == 1
    assert "a 3D part" in err and "--face N" in err and "--face largest" in err and "--face '>Z'" in err
    listed = re.findall(r"face (\d+) \(area ([\d.e+-]+), normal \(([^)]*)\)\)", err)
    assert len(listed) == 7  # every planar face, largest first
    assert [float(a) for _, a, _ in listed] == pytest.approx(sorted((a for _, a in BLIND_FACES), reverse=True), rel=1e-5)
    rc, out, _ = run(["info", d / "part.step"], capsys)
    rows = info_rows(out)
    for k, a, n in listed:  # each index is the face info (and --face) numbers so
        assert rows[int(k)][1] == pytest.approx(float(a), rel=1e-5)
        assert rows[int(k)][0] == tuple(float(c) for c in n.split(","))
    assert "np." not in err and "float64" not in err


def test_mesh_python_result_and_show_object(tmp_path, capsys):
    import cadquery  # noqa: F401
    import build123d  # noqa: F401
    a = tmp_path / "a.py"
    a.write_text("import cadquery as cq\nresult = cq.Sketch().rect(2, 1)\n")
    b = tmp_path / "b.py"
    b.write_text("import build123d as bd\nshow_object(bd.Rectangle(1, 3), name='r')\nresult = None\n")
    for src, area in ((a, 2.0), (b, 3.0)):
        out = tmp_path / (src.stem + ".msh")
        rc, stdout, err = run(["mesh", src, "-o", out, "--max-area", 0.1, "-q"], capsys)
        assert rc == 0 and stdout == "" and err == ""  # --quiet
        m = cl.read(out)
        assert abs(tri_areas(m).sum() - area) < 1e-12
        assert tri_areas(m).max() <= 0.1 * (1 + 1e-12)


def test_mesh_default_output_name(poly_file, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, stdout, _ = run(["mesh", poly_file], capsys)
    assert rc == 0 and (tmp_path / "rect_hole.msh").is_file()


# ---------------------------------------------------------------------------------------------
# demo and bench


@pytest.mark.slow
def test_demo_writes_mesh_and_picture(tmp_path, capsys):
    rc, stdout, err = run(["demo", "-o", tmp_path], capsys)
    assert rc == 0 and err == ""
    msh, png = tmp_path / "cornerlop_demo_plate.msh", tmp_path / "cornerlop_demo_plate.png"
    assert f"wrote {msh}" in stdout and f"wrote {png}" in stdout
    m = cl.read(msh)
    check_summary(stdout, m)
    # the plate: 4 x 2 rectangle, four r = 0.3 fillets, two r = 0.3 holes, a 1 x 0.4 slot
    exact = 8 - (4 - math.pi) * 0.09 - 2 * math.pi * 0.09 - (0.6 * 0.4 + math.pi * 0.04)
    assert abs(exact - tri_areas(m).sum()) < 0.01 * exact  # chords on the fillets and holes
    from matplotlib.image import imread

    assert imread(png).ndim == 3


@pytest.mark.slow
def test_demo_into_current_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, stdout, _ = run(["demo", "--airfoil", "-q"], capsys)
    assert rc == 0 and stdout == ""
    assert sorted(os.listdir(tmp_path)) == ["cornerlop_demo_airfoil.msh", "cornerlop_demo_airfoil.png"]


def test_bench_forwards_its_arguments(monkeypatch, capsys):
    seen = []
    pkg = types.ModuleType("cad_cornerlop.bench")
    pkg.__path__ = []
    mod = types.ModuleType("cad_cornerlop.bench.__main__")
    mod.main = lambda argv: seen.append(argv) or 3
    monkeypatch.setitem(sys.modules, "cad_cornerlop.bench", pkg)
    monkeypatch.setitem(sys.modules, "cad_cornerlop.bench.__main__", mod)
    assert main(["bench", "--quick", "-o", "x"]) == 3
    assert seen == [["--quick", "-o", "x"]]


# ---------------------------------------------------------------------------------------------
# errors: one line on stderr, non-zero exit, no traceback


def _error_cases(tmp, poly, steps):
    d = steps[0]
    bad_py = tmp / "bad.py"
    bad_py.write_text("x = 1\ny = 1 / 0\n")
    empty_py = tmp / "empty.py"
    empty_py.write_text("x = 1\n")
    garbage = tmp / "garbage.step"
    garbage.write_text("this is not a STEP file\n")
    crossing = tmp / "crossing.poly"
    crossing.write_text("4 2 0 0\n1 0 0\n2 1 1\n3 1 0\n4 0 1\n2 0\n1 1 2\n2 3 4\n0\n")
    o = tmp / "o.msh"
    return {
        "missing file": (["mesh", tmp / "missing.step", "-o", o], "no such file"),
        "unknown input": (["mesh", tmp / "x.iges", "-o", o], "unknown input type"),
        "unreadable step": (["mesh", garbage, "-o", o], "cannot read STEP"),
        "non-planar face": (["mesh", d / "cyl.step", "-o", o, "--face", 0], "plan"),
        "non-coplanar faces": (["mesh", d / "box.step", "-o", o], "--face N"),
        "bad selector": (["mesh", d / "part.step", "-o", o, "--face", ">>Q"], "nor a CadQuery selector string (CadQuery cannot parse it at character"),
        "selector selects nothing": (["mesh", d / "part.step", "-o", o, "--face", "%SPHERE"], "selects no face"),
        "info of a poly": (["info", poly], "a .poly file has none"),
        "directory named x.step": (["mesh", tmp / "dir.step", "-o", o], "is a directory"),
        "face out of range": (["mesh", d / "box.step", "-o", o, "--face", 99], "out of range"),
        "crossing segments": (["mesh", crossing, "-o", o], "cross"),
        "bad beta": (["mesh", poly, "-o", o, "--beta", 2], "beta"),
        "bad min angle": (["mesh", poly, "-o", o, "--min-angle", 75], "min_angle"),
        "bad output": (["mesh", poly, "-o", tmp / "o.xyz"], "extension"),
        "bad picture": (["mesh", poly, "-o", o, "--plot", tmp / "p.doc"], "picture"),
        "script error": (["mesh", bad_py, "-o", o], "line 2"),
        "script without shape": (["mesh", empty_py, "-o", o], "show_object"),
        "format on vtu": (["mesh", poly, "-o", tmp / "o.vtu", "--format", "2.2"], "--format"),
    }


CASES = ["missing file", "unknown input", "unreadable step", "non-planar face", "non-coplanar faces",
         "bad selector", "selector selects nothing", "info of a poly", "directory named x.step",
         "face out of range", "crossing segments", "bad beta", "bad min angle", "bad output",
         "bad picture", "script error", "script without shape", "format on vtu"]


@pytest.mark.parametrize("case", CASES)
def test_error_is_one_line(case, tmp_path, poly_file, step_files, capsys):
    argv, needle = _error_cases(tmp_path, poly_file, step_files)[case]
    (tmp_path / "dir.step").mkdir()
    rc, out, err = run(argv, capsys)
    assert rc == 1
    assert len(err.splitlines()) == 1 and err.startswith("cornerlop: error: "), err
    assert needle.lower() in err.lower(), err
    assert "Traceback" not in err + out
    assert "np." not in err and "float64" not in err and "array(" not in err  # plain numbers
    assert not (tmp_path / "o.msh").exists()


@pytest.mark.parametrize("argv", [["mesh"], ["mesh", "a.poly", "--max-area", "-1"],
                                  ["mesh", "a.poly", "--size", "abc"], ["mesh", "a.poly", "--face", "1", "--all-faces"],
                                  ["nosuchcommand"], []])
def test_bad_command_line_is_one_line(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    _, err = capsys.readouterr()
    assert e.value.code == 2
    assert len(err.splitlines()) == 1 and "error" in err


def test_debug_shows_the_exception(tmp_path, capsys):
    with pytest.raises(cl.InputError, match="no such file"):
        main(["mesh", str(tmp_path / "missing.poly"), "--debug"])


@pytest.mark.slow
def test_subprocess_exit_status_and_stderr(tmp_path, poly_file):
    env = dict(os.environ, MPLBACKEND="Agg")
    bad = subprocess.run([sys.executable, "-m", "cad_cornerlop", "mesh", str(tmp_path / "nope.step")],
                         capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 1 and bad.stderr.strip().count("\n") == 0 and "Traceback" not in bad.stderr
    assert "nope.step" in bad.stderr
    good = subprocess.run([sys.executable, "-m", "cad_cornerlop", "mesh", str(poly_file), "-o",
                           str(tmp_path / "p.msh")], capture_output=True, text=True, env=env, timeout=300)
    assert good.returncode == 0, good.stderr
    assert SUMMARY.match(good.stdout) and (tmp_path / "p.msh").is_file()
