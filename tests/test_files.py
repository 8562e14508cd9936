"""Bad files give the project's errors in bounded time: CAD files are read by OCC in a child
process (cad/files.py), so a crash or a hang of OCC's reader costs the child, not the tests.

Named after what broke (issue 13, item 7): one corrupted byte of a STEP file segfaulted the
process, one of a BREP file made OCC's reader spin forever, another raised OCP's
Standard_OutOfRange; a non-UTF-8 .poly and a directory named x.step gave foreign errors.
The mutation fuzz here is a small fixed sample; ``python tests/test_files.py N`` runs N by hand.
"""

import os
import random
import re
import signal
import sys
import time

import pytest

cq = pytest.importorskip("cadquery")

from OCP.BRepGProp import BRepGProp  # noqa: E402
from OCP.GProp import GProp_GProps  # noqa: E402

from cad_cornerlop import CADError, FormatError, PRCC  # noqa: E402
from cad_cornerlop.cad import _read_child, files, read_cad_file  # noqa: E402

# a 2 x 1 plate with a round hole: area 2 - pi 0.2^2
FACE = cq.Sketch().rect(2, 1).push([(0.3, 0)]).circle(0.2, mode="s")._faces.Faces()[0]


def occ_area(shape):
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, props)
    return props.Mass()


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    d = tmp_path_factory.mktemp("good")
    step, brep = d / "plate.step", d / "plate.brep"
    cq.exporters.export(cq.Workplane().add(FACE), str(step))
    FACE.exportBrep(str(brep))
    return {"step": step, "brep": brep}


def test_good_files_read_back_with_occs_area(good):
    for path in good.values():
        shape = read_cad_file(path)
        assert occ_area(shape) == pytest.approx(FACE.Area(), rel=1e-12)
        assert _read_child._counts(shape)["edges"] == 5


@pytest.mark.slow
def test_spawned_child_reads_the_same(good, monkeypatch):
    """The fresh-interpreter child (for platforms without fork) reads the module by path."""
    monkeypatch.setattr(files, "START", "spawn")
    shape = read_cad_file(good["brep"], timeout=300)
    assert occ_area(shape) == pytest.approx(FACE.Area(), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# the failures of issue 13, item 7, each as a file that shows it


def _write(path, text):
    path.write_bytes(text.encode("latin-1"))
    return path


def test_step_entity_with_broken_reference_is_refused_before_the_transfer_crashes(good, tmp_path, monkeypatch):
    # a VECTOR whose direction is no longer a reference: OCC's transfer of this file segfaults
    bad = _write(tmp_path / "vector.step", re.sub(r"VECTOR\('',#", "VECTOR('',", good["step"].read_text(), count=1))
    with pytest.raises(CADError, match=r"vector\.step.*malformed entities.*StepGeom_Vector"):
        read_cad_file(bad)
    # control: without the load check the same file kills the child with SIGSEGV, and that too
    # is a CADError naming the file and the signal; this process lives on
    monkeypatch.setattr(_read_child, "_refuse_fails", lambda *args: None)
    with pytest.raises(CADError, match=r"vector\.step.*crashed \(signal 11 \(SIGSEGV\)\)"):
        read_cad_file(bad)


@pytest.mark.slow
def test_brep_reader_that_spins_is_killed(good, tmp_path):
    # an edge's curve record '1  13 0 0 6.28...' with its location replaced by '-': OCC's BREP
    # reader never returns (issue 13: no answer in 45 s)
    text, n = re.subn(r"(?m)^1  (\d+) 0 0 6\.28318530717959$", r"1  \1 - 0 6.28318530717959",
                      good["brep"].read_text(), count=1)
    assert n == 1
    bad = _write(tmp_path / "spin.brep", text)
    t0 = time.monotonic()
    with pytest.raises(CADError, match=r"spin\.brep.*did not finish in 3 s"):
        read_cad_file(bad, timeout=3)
    assert time.monotonic() - t0 < 30


def test_occ_exception_is_a_cad_error(good, tmp_path):
    # a location matrix of zeros: OCC raises Standard_ConstructionError in gp_Trsf::SetValues
    text = good["brep"].read_text()
    head, rest = text.split("Locations ", 1)
    n, rest = rest.split("\n", 1)
    if int(n) == 0:
        pytest.skip("this cadquery writes no locations")
    rows = rest.split("\n", 4)
    rows[1:4] = [" ".join(["0"] * 4)] * 3  # the 3 x 4 matrix of location 1
    bad = _write(tmp_path / "trsf.brep", head + "Locations " + n + "\n" + "\n".join(rows))
    with pytest.raises(CADError, match=r"trsf\.brep.*OCC raised Standard_ConstructionError"):
        read_cad_file(bad)


def test_edges_occs_checker_calls_invalid_are_refused(good, tmp_path):
    # the hole's circle moved in 2D only: its curve on the face leaves its 3D curve
    head, rest = good["brep"].read_text().split("Curve2ds ", 1)
    c2d, tail = rest.split("Curves ", 1)
    rows = c2d.split("\n")
    for k, row in enumerate(rows):
        tok = row.split()
        if tok and tok[0] == "2":  # a 2D circle: 2 cx cy ...
            tok[1] = repr(float(tok[1]) + 0.1)
            rows[k] = " ".join(tok)
    bad = _write(tmp_path / "pcurve.brep", head + "Curve2ds " + "\n".join(rows) + "Curves " + tail)
    with pytest.raises(CADError, match=r"pcurve\.brep.*BRepCheck.*invalid edge.*CurveOnSurface"):
        read_cad_file(bad)
    shape = read_cad_file(bad, check=False)  # on request, such shapes pass
    assert _read_child._counts(shape)["edges"] == 5


@pytest.mark.parametrize("how", ["segfault", "hang", "exit"])
@pytest.mark.slow
def test_a_dying_child_is_a_cad_error(good, monkeypatch, how):
    """The mapping of each way a child can end, with a real signal, a real hang, a real exit."""
    def die(*args):
        if how == "segfault":
            os.kill(os.getpid(), signal.SIGSEGV)
        elif how == "hang":
            while True:
                time.sleep(1)
        os._exit(7)

    monkeypatch.setattr(_read_child, "read_to_brep", die)
    expect = {"segfault": r"crashed \(signal 11 \(SIGSEGV\)\)", "hang": "did not finish in 1 s",
              "exit": "exited without a result"}[how]
    with pytest.raises(CADError, match=r"plate\.step.*" + expect):
        read_cad_file(good["step"], timeout=1)


def test_tampered_brep_is_not_read_back(good, monkeypatch):
    real = _read_child.read_to_brep

    def tamper(path, ext, folder, check=True):
        result = real(path, ext, folder, check)
        with open(os.path.join(folder, _read_child.BREP), "a") as f:
            f.write("\n")
        return result

    monkeypatch.setattr(_read_child, "read_to_brep", tamper)
    with pytest.raises(CADError, match="changed before it was read back"):
        read_cad_file(good["step"])


# ---------------------------------------------------------------------------------------------
# files that are not files of their kind


def test_directory_named_step(tmp_path):
    (tmp_path / "x.step").mkdir()
    with pytest.raises(CADError, match=r"x\.step.*is a directory"):
        read_cad_file(tmp_path / "x.step")


@pytest.mark.parametrize("name", ["e.step", "e.brep", "e.dxf", "e.svg"])
def test_empty_file(tmp_path, name):
    (tmp_path / name).write_bytes(b"")
    with pytest.raises(CADError, match=re.escape(name) + ".*is empty"):
        read_cad_file(tmp_path / name)


def test_text_that_is_not_step_or_brep(tmp_path):
    for name, magic in (("t.step", "ISO-10303-21;"), ("t.brep", "CASCADE Topology V")):
        (tmp_path / name).write_text("solid cube\nendsolid\n")
        with pytest.raises(CADError, match=re.escape(name) + ".*does not begin with " + re.escape(repr(magic))):
            read_cad_file(tmp_path / name)


def test_garbage_svg_and_dxf(tmp_path):
    for name in ("g.svg", "g.dxf"):
        (tmp_path / name).write_bytes(bytes(range(256)) * 4)
        with pytest.raises(CADError, match=re.escape(name)):
            read_cad_file(tmp_path / name)


def test_non_utf8_poly(tmp_path):
    p = tmp_path / "latin1.poly"
    p.write_bytes(b"3 2 0 0\n1 0 0\n2 1 0 # caf\xe9\n3 0 1\n3 0\n1 1 2\n2 2 3\n3 3 1\n0\n")
    with pytest.raises(FormatError, match=r"latin1\.poly, line 3: byte 0xe9"):
        PRCC.from_poly(p)
    p.write_bytes(p.read_bytes().replace(b"\xe9", "\u00e9".encode()))  # the same comment in UTF-8 reads
    assert len(PRCC.from_poly(p).curves) == 3


def test_poly_directory_empty_and_nan(tmp_path):
    (tmp_path / "d.poly").mkdir()
    with pytest.raises(FormatError, match="is a directory"):
        PRCC.from_poly(tmp_path / "d.poly")
    (tmp_path / "e.poly").write_bytes(b"")
    with pytest.raises(FormatError, match="ends before the vertex header"):
        PRCC.from_poly(tmp_path / "e.poly")
    (tmp_path / "n.poly").write_text("3 2 0 0\n1 0 0\n2 nan 0\n3 0 1\n3 0\n1 1 2\n2 2 3\n3 3 1\n0\n")
    with pytest.raises(FormatError, match="line 3: bad x 'nan'"):
        PRCC.from_poly(tmp_path / "n.poly")


# ---------------------------------------------------------------------------------------------
# mutation fuzz: one byte changed, a fixed seeded sample (CI) or many (by hand)

ALPHABET = b"0123456789#,()'.-E;=\n "


def mutations(data, n, seed):
    """``n`` copies of ``data`` with one byte changed: half any byte, half a syntax character."""
    rng = random.Random(seed)
    for _ in range(n):
        b = bytearray(data)
        i = rng.randrange(len(b))
        b[i] = rng.randrange(256) if rng.random() < 0.5 else rng.choice(ALPHABET)
        yield i, bytes(b)


def fuzz(path, n, seed, folder, timeout=10.0):
    """Read ``n`` one-byte mutations of ``path``: {"read": k, "refused": k}; anything else raises."""
    seen = {"read": 0, "refused": 0}
    for k, (i, data) in enumerate(mutations(path.read_bytes(), n, seed)):
        m = folder / f"m{k}{path.suffix}"
        m.write_bytes(data)
        t0 = time.monotonic()
        try:
            read_cad_file(m, timeout=timeout)
            seen["read"] += 1
        except CADError as exc:
            assert str(m) in str(exc), exc
            seen["refused"] += 1
        assert time.monotonic() - t0 < timeout + 20, (path.name, i)
    return seen


@pytest.mark.parametrize("kind", ["step", "brep"])
@pytest.mark.slow
def test_one_byte_mutations_are_read_or_refused(good, tmp_path, kind):
    seen = fuzz(good[kind], 8, seed=13, folder=tmp_path)
    assert seen["read"] + seen["refused"] == 8
    assert seen["refused"] > 0  # the sample does hold corrupt files


if __name__ == "__main__":  # the bigger run, by hand: python tests/test_files.py 200
    import tempfile
    from pathlib import Path

    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        paths = {"step": d / "p.step", "brep": d / "p.brep"}
        plate = (cq.Workplane().rect(4, 2).extrude(0.5).edges("|Z").fillet(0.3)
                 .faces(">Z").workplane().pushPoints([(-1, 0), (1, 0)]).hole(0.5))
        cq.exporters.export(plate, str(paths["step"]))
        plate.val().exportBrep(str(paths["brep"]))
        for kind, p in paths.items():
            t0 = time.monotonic()
            print(kind, fuzz(p, n, seed=1, folder=d), f"{time.monotonic() - t0:.0f} s", flush=True)


def test_invalid_offset_face_is_refused_in_bounded_time():
    """A build123d sketch after offset(), scaled 0.01 and moved to (9.4e4, -3.4e4) (stress seed
    6004788): its face 0 is invalid to BRepCheck (an offset curve with a cusp). cl.mesh spent
    minutes in the adaptive area integral over the curve; now the area does not match OCC's
    and the face is refused, in seconds."""
    import time

    import cad_cornerlop as cl

    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    path = os.path.join(os.path.dirname(__file__), "data", "offset_ellipse_invalid.brep")
    with pytest.raises(CADError, match=r"BRepCheck.*InvalidCurveOnSurface"):
        cl.mesh(path)  # as a file: OCC's checker refuses it first
    shape = TopoDS_Shape()  # as the object the user's script holds: no such check
    assert BRepTools.Read_s(shape, path, BRep_Builder())
    t = time.process_time()
    with pytest.raises(CADError, match=r"face 0: the curves read from it enclose an area"):
        cl.mesh(shape)
    assert time.process_time() - t < 30.0  # 2.9 s here; > 120 s before
