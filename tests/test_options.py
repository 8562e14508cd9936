"""The options object: presets, overrides, validation of every field, the fallback, the memory
refusal, max_edge by group or CAD selection, groups checked before meshing, repr, the plugin."""

import math
import subprocess
import sys
import time

import numpy as np
import pytest
import shapely

import cad_cornerlop as cl
from cad_cornerlop import options as O
from cad_cornerlop.options import PROVEN_MIN_ANGLE, Options

BOX = shapely.box(0, 0, 2, 1)
ARRAYS = ("points", "triangles", "regions", "edges")


def same(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ARRAYS)


def edge_lengths(m, curves=None):
    e = m.edges if curves is None else m.edges[np.isin(m.edge_curve, curves)]
    return np.hypot(*(m.points[e[:, 1]] - m.points[e[:, 0]]).T)


# ---------------------------------------------------------------------------------------------
# presets and overrides


def test_presets_and_overrides():
    proven = Options.preset("proven")
    assert proven.min_angle == PROVEN_MIN_ANGLE and proven.steiner == "offcenter"
    assert proven.lop_angle == 90.0 and proven.fallback is None and proven.uses_proven_settings
    assert Options.preset("lean").lop_angle == 60.0 and Options.preset("lean").coarsen == 3
    assert Options() == Options.preset(O.DEFAULT_PRESET)
    assert Options.preset("proven", max_area=0.1).max_area == 0.1
    assert Options.preset("lean").preset_name == "lean"
    assert Options.preset("proven", min_angle=34).preset_name is None  # rules of one's own
    with pytest.raises(cl.InputError, match="unknown preset 'fast'.*'quality', 'proven', 'lean'"):
        Options.preset("fast")
    with pytest.raises(cl.InputError, match="unknown preset"):
        cl.mesh(BOX, "fast")


def test_a_preset_name_an_options_and_keywords_give_one_mesh():
    by_name = cl.mesh(BOX, "proven", max_area=0.05)
    by_object = cl.mesh(BOX, Options.preset("proven", max_area=0.05))
    by_dict = cl.mesh(BOX, {**{k: getattr(Options.preset("proven"), k) for k in O.QUALITY_FIELDS},
                            "max_area": 0.05})
    assert same(by_name, by_object) and same(by_name, by_dict)
    assert by_name.options == Options.preset("proven", max_area=0.05)
    # the control: another preset's rules give another mesh
    lean = cl.mesh(BOX, "lean", max_area=0.05)
    assert not same(by_name, lean)


def test_lean_gives_fewer_points_than_proven():
    triangle = pytest.importorskip("triangle")
    from cad_cornerlop.io.poly import from_triangle

    prcc = from_triangle(triangle.get_data("A"))
    proven, lean = cl.mesh(prcc, "proven"), cl.mesh(prcc, "lean")
    assert lean.n_points < 0.9 * proven.n_points
    assert lean.angles().min() >= 0  # verify() (conftest) checked kappa away from lopped corners


def test_calls_of_the_old_keyword_style_keep_working():
    old = cl.mesh(BOX, min_angle=None, max_area=0.05, region_max_area=None, max_edge=None,
                  offcenters=True, steiner="offcenter")
    assert same(old, cl.mesh(BOX, max_area=0.05))
    triangle = pytest.importorskip("triangle")
    from cad_cornerlop.io.poly import from_triangle

    a = from_triangle(triangle.get_data("A"))
    circ = cl.mesh(a, offcenters=False)
    assert circ.options.steiner == "circumcenter"
    assert same(circ, cl.mesh(a, steiner="circumcenter"))
    assert not same(circ, cl.mesh(a))  # the control: off-centres give another mesh
    p2 = cl.mesh(BOX, max_area=0.05, order=2)
    assert p2.order == 2 and p2.triangles.shape[1] == 6


def test_an_unknown_keyword_lists_the_valid_ones():
    with pytest.raises(cl.InputError, match=r"unknown option 'max_aera'; the options are min_angle, max_area"):
        cl.mesh(BOX, max_aera=0.1)
    with pytest.raises(cl.InputError, match="unknown option"):
        Options().replace(kappa=30)
    with pytest.raises(cl.InputError, match="options must be None, a preset name"):
        cl.mesh(BOX, 30)


# ---------------------------------------------------------------------------------------------
# every field checked when the Options is made


@pytest.mark.parametrize("field, value", [
    ("min_angle", "abc"), ("min_angle", 60), ("min_angle", float("nan")), ("min_angle", True),
    ("max_points", "100"), ("max_points", 2.5), ("max_points", 2),
    ("max_area", 5e-324), ("max_area", 0.0), ("max_area", -1.0), ("max_area", math.inf), ("max_area", "1"),
    ("beta", 1.0), ("beta", 0.4), ("tau", 2.0), ("tau", 0), ("lop_angle", 0), ("lop_angle", 91),
    ("offcenter_angle", 60), ("smooth", 1.5), ("smooth", -1), ("coarsen", "yes"), ("coarsen", 21),
    ("steiner", "centroid"), ("split", "middle"), ("order", 3), ("ball_arcs", "no"),
    ("size", "x"), ("size", 0.0), ("size", float("nan")), ("size", -2.0),
    ("max_edge", -1.0), ("max_edge", {0: 0.0}), ("max_edge", {-1: 0.1}), ("max_edge", "0.1"),
    ("region_max_area", {0: -1.0}), ("region_max_area", {"a": 0.1}), ("region_max_area", 0.1),
    ("max_deflection", 0.0), ("max_deflection", "small"), ("fallback", "fast"),
])
def test_every_field_is_checked(field, value):
    with pytest.raises(cl.InputError, match=f"option {field}"):
        Options(**{field: value})


@pytest.mark.parametrize("size, what", [
    (lambda x, y: "big", "must return numbers"),
    (lambda x, y: x[:3], "returned shape"),
    (lambda x, y: np.full_like(x, np.nan), "positive and finite"),
    (lambda x, y: 0 * x, "positive and finite"),
    (lambda x, y: -1 + 0 * x, "positive and finite"),
    (lambda x, y: 1 / 0, "raised ZeroDivisionError"),
])
def test_a_bad_size_function_is_an_input_error(size, what):
    with pytest.raises(cl.InputError, match=f"option size: .*{what}"):
        cl.mesh(BOX, size=size)


def test_a_constant_size_is_a_number():
    m = cl.mesh(BOX, size=0.1)
    assert same(m, cl.mesh(BOX, size=lambda x, y: 0.1 + 0 * x))


def test_a_mesh_that_cannot_fit_in_memory_is_refused_before_allocating():
    t = time.process_time()
    with pytest.raises(cl.InputError, match=r"max_area=1e-08 asks for about 1.1e\+08 mesh points.*"
                                            r"GiB.*max_points=\d+"):
        cl.mesh(shapely.box(0, 0, 1, 1), max_area=1e-8)
    assert time.process_time() - t < 5.0


# ---------------------------------------------------------------------------------------------
# the fallback


def _quad(corner_deg=110.0):
    a = math.radians(corner_deg)
    return shapely.Polygon([(0, 0), (2, 0), (2, 1.2), (math.cos(a), math.sin(a))])


def test_a_preset_that_cannot_finish_falls_back_to_proven(monkeypatch):
    # min_angle 36 with a size bound and curve edges up to the bound's side cannot finish next
    # to a 110 degree corner (it hits the point cap; with the default curve_size 0.8 it does);
    # a preset with those rules falls back to Algorithm 1 and says so
    monkeypatch.setitem(O.PRESETS, "strict", {"min_angle": 36.0, "curve_size": 1.0,
                                              "fallback": "proven"})
    kw = dict(max_area=0.01, max_points=20_000)
    with pytest.raises(cl.RefinementError, match="max_points=20000"):
        cl.mesh(_quad(), "proven", min_angle=36.0, **kw)  # rules of one's own: no fallback
    m = cl.mesh(_quad(), "strict", **kw)
    assert m.fallback.startswith("proven: the 'strict' settings could not finish")
    assert "max_points=20000" in m.fallback
    assert m.min_angle == PROVEN_MIN_ANGLE and m.options.min_angle == PROVEN_MIN_ANGLE
    assert m.options.max_area == 0.01  # the size options are kept
    assert same(m, cl.mesh(_quad(), "proven", **kw))
    assert "fell back to 'proven'" in repr(m)
    from cad_cornerlop.cli import summary

    assert "fell back to the proven preset" in summary(m, 0.0)
    # the control: what finishes does not fall back
    ok = cl.mesh(_quad(), "strict", max_area=0.05)
    assert ok.fallback is None and ok.min_angle == 36.0


# ---------------------------------------------------------------------------------------------
# max_edge and the groups


def test_max_edge_as_one_length_and_by_curve():
    m = cl.mesh(BOX, max_edge=0.1)
    assert edge_lengths(m).max() <= 0.1 + 1e-12
    with pytest.raises(cl.InputError, match="max_edge names curve 9, but the input has curves 0..3"):
        cl.mesh(BOX, max_edge={9: 0.1})
    with pytest.raises(cl.InputError, match="group 'left', which is not in boundaries"):
        cl.mesh(BOX, max_edge={"left": 0.1})


def test_max_edge_by_group_name_and_cad_selection():
    cq = pytest.importorskip("cadquery")
    sk = cq.Sketch().rect(4, 2).push([(1, 0)]).circle(0.4, mode="s")
    holes = sk.reset().edges("%CIRCLE").vals()
    by_name = cl.mesh(sk, boundaries={"holes": holes}, max_edge={"holes": 0.05})
    by_sel = cl.mesh(sk, max_edge=[(holes, 0.05)])
    assert same(by_name, by_sel)
    src = by_name.curve_source[by_name.edge_curve]
    on_hole = np.isin(src, by_name.boundary_groups["holes"])
    lengths = edge_lengths(by_name)
    assert on_hole.any() and lengths[on_hole].max() <= 0.05 + 1e-12
    assert lengths[~on_hole].max() > 0.2  # the control: the outer edges are not limited
    plain = cl.mesh(sk)
    assert edge_lengths(plain)[np.isin(plain.curve_source[plain.edge_curve],
                                       by_name.boundary_groups["holes"])].max() > 0.05


def test_groups_are_checked_before_meshing(monkeypatch):
    from cad_cornerlop.refine import driver

    def no_meshing(*a, **k):
        raise AssertionError("refine ran before the groups were checked")

    monkeypatch.setattr(driver, "refine", no_meshing)
    with pytest.raises(cl.InputError, match="boundary group 'far' names edge 7"):
        cl.mesh(BOX, boundaries={"far": [7]})
    with pytest.raises(cl.InputError, match="region group 'r' names region 3"):
        cl.mesh(BOX, regions={"r": [3]})


def test_repr_is_one_line():
    m = cl.mesh(BOX, max_area=0.05)
    text = repr(m)
    assert "\n" not in text and len(text) < 200
    assert f"{m.n_points} points, {m.n_triangles} triangles, 1 region" in text and "completed" in text


# ---------------------------------------------------------------------------------------------
# the CAD plugin


@pytest.mark.slow
def test_the_plugin_gives_sketches_a_mesh_method(tmp_path):
    cq = pytest.importorskip("cadquery")
    bd = pytest.importorskip("build123d")
    import cad_cornerlop.plugin  # noqa: F401

    sk = cq.Sketch().rect(4, 2).push([(1, 0)]).circle(0.4, mode="s")
    m = sk.mesh("quality", max_area=0.01)
    assert same(m, cl.mesh(sk, "quality", max_area=0.01))
    m.write(str(tmp_path / "plate.msh"))
    assert (tmp_path / "plate.msh").stat().st_size > 0
    wp = cq.Workplane().rect(2, 1).extrude(0.1).faces(">Z")
    assert same(wp.mesh(max_area=0.1), cl.mesh(wp, max_area=0.1))
    face = (bd.Rectangle(2, 1) - bd.Circle(0.2)).faces()[0]
    fm = face.mesh(max_area=0.05)
    assert same(fm, cl.mesh(face, max_area=0.05))
    sketch = bd.Rectangle(2, 1) - bd.Circle(0.2)
    assert same(sketch.mesh("proven"), cl.mesh(sketch, "proven"))
    with bd.BuildSketch() as b:
        bd.Rectangle(2, 1)
    assert b.mesh(max_area=0.1).n_triangles > 0
    # build123d's own mesh (OCC's triangulation, which its exporters call) still works
    assert face.mesh(0.01) is None
    bd.export_stl(bd.extrude(face, 0.1), str(tmp_path / "part.stl"))
    assert (tmp_path / "part.stl").stat().st_size > 0


def test_a_null_build123d_shape_is_a_cad_error():
    bd = pytest.importorskip("build123d")
    with pytest.raises(cl.CADError, match="null shape"):
        cl.mesh(bd.Face(bd.Rectangle(2, 1)))


@pytest.mark.slow
def test_nothing_is_patched_unless_the_plugin_is_imported():
    pytest.importorskip("cadquery")
    code = ("import cadquery as cq, cad_cornerlop as cl, cad_cornerlop.api, cad_cornerlop.cad; "
            "cl.cad.from_cad(cq.Sketch().rect(1, 1)); "
            "print(hasattr(cq.Sketch, 'mesh'), hasattr(cq.Workplane, 'mesh'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"]


# ---------------------------------------------------------------------------------------------
# the command line's flags come from the fields


def test_the_cli_has_a_flag_per_field_and_the_preset(tmp_path, capsys):
    from cad_cornerlop.cli import build_parser, main

    mesh_cmd = build_parser()._subparsers._group_actions[0].choices["mesh"]
    flags = {s for a in mesh_cmd._actions for s in a.option_strings}
    want = {"--" + f.name.replace("_", "-") for f in __import__("dataclasses").fields(Options)
            if f.metadata["flag"] is not None}
    assert want <= flags and "--preset" in flags and "--order" in flags and "--no-ball-arcs" in flags
    poly = tmp_path / "a.poly"
    triangle = pytest.importorskip("triangle")
    from cad_cornerlop.io.poly import write_poly
    from cad_cornerlop.io.poly import from_triangle

    write_poly(str(poly), from_triangle(triangle.get_data("A")))
    counts = {}
    for preset in ("proven", "lean"):
        out = tmp_path / f"{preset}.msh"
        assert main(["mesh", str(poly), "-o", str(out), "--preset", preset, "-q"]) == 0
        counts[preset] = cl.read(str(out)).n_points
    assert counts["lean"] < counts["proven"]
    out = tmp_path / "p2.msh"
    assert main(["mesh", str(poly), "-o", str(out), "--order", "2", "--min-angle", "30",
                 "--max-edge", "0.05", "-q"]) == 0
    m = cl.read(str(out))
    assert m.order == 2 and m.vertex_mesh().angles().min() >= 30.0 - 1e-9
    e = m.edges[:, :2]
    assert np.hypot(*(m.points[e[:, 1]] - m.points[e[:, 0]]).T).max() <= 0.05 + 1e-12
    with pytest.raises(SystemExit) as exit_:
        main(["mesh", str(poly), "-o", str(out), "--steiner", "centroid"])
    assert exit_.value.code == 2
    capsys.readouterr()
    assert main(["mesh", str(poly), "-o", str(out), "--region-max-area", "0.01"]) != 0
    assert "--region-max-area takes ID=A" in capsys.readouterr().err
