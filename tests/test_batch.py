"""mesh_many and the batch command line: results in input order and identical to one-at-a-time
meshing (serial, process pool, threads, a two-worker Dask LocalCluster), a bad item giving its
error without stopping the batch, CAD shapes sent as binary BREP, and the thread safety of the
refinement with Python-evaluated curves (two threads give what one thread gives)."""

import math
import os
import pickle
import sys
import threading
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
import shapely

import cad_cornerlop as cl
from cad_cornerlop import batch
from cad_cornerlop.curves import PyCurve
from cad_cornerlop.refine import _curves

import shapes  # noqa: E402  (tests/shapes.py)

ARRAYS = ("points", "triangles", "regions", "edges", "edge_curve", "edge_param", "curve_source",
          "lopped", "ball_radius")


def same_mesh(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.region_names == b.region_names


def py_ellipse(a, b):
    """An ellipse evaluated in Python (kind 4: the kernels call back for every point)."""
    return PyCurve(lambda t: np.array([a * math.cos(t), b * math.sin(t)]),
                   lambda t: np.array([-a * math.sin(t), b * math.cos(t)]), 0.0, 2 * math.pi)


def py_disk(a, b):
    return cl.PRCC.from_faces([[[py_ellipse(a, b)]]])


@pytest.mark.slow
def test_two_threads_with_python_curves_give_the_one_thread_meshes():
    """Before the binding was per thread, the two runs replaced each other's curves: an
    IndexError in one and a RefinementError (split point off the curve) in the other."""
    srcs = {"wide": py_disk(1.0, 0.6), "round": py_disk(0.7, 0.7)}
    ref = {k: cl.mesh(s, max_area=0.002) for k, s in srcs.items()}
    assert ref["wide"].n_triangles != ref["round"].n_triangles
    out, gate = {}, threading.Barrier(2)

    def work(key):
        gate.wait()
        try:
            out[key] = cl.mesh(srcs[key], max_area=0.002)
        except Exception as exc:  # reported by the assertion below
            out[key] = exc

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as the interpreter can
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in srcs]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    for key in srcs:
        assert isinstance(out[key], cl.Mesh), out[key]
        same_mesh(out[key], ref[key])
    assert getattr(_curves._bound, "curves", None) is None  # unbound after the runs


def test_python_curves_unbound_is_an_error_not_a_wrong_curve():
    with pytest.raises(RuntimeError, match="no curves bound"):
        _curves._py_point(0, 0.0)
    with _curves.python_curves([py_ellipse(1.0, 0.5)]):
        assert _curves._py_point(0, 0.0) == (1.0, 0.0)
        with _curves.python_curves([py_ellipse(2.0, 0.5)]):  # nested: the outer comes back
            assert _curves._py_point(0, 0.0) == (2.0, 0.0)
        assert _curves._py_point(0, 0.0) == (1.0, 0.0)


def test_serial_in_order_with_errors():
    srcs = [shapely.box(0, 0, 2, 1), shapely.Point(0, 0), "missing.poly", shapely.box(0, 0, 1, 1)]
    out = list(cl.mesh_many(srcs, executor="serial", max_area=0.05))
    assert isinstance(out[0], cl.Mesh) and isinstance(out[3], cl.Mesh)
    assert isinstance(out[1], cl.CornerlopError) and isinstance(out[2], cl.CornerlopError)
    assert "missing.poly" in str(out[2])
    same_mesh(out[0], cl.mesh(srcs[0], max_area=0.05))
    same_mesh(out[3], cl.mesh(srcs[3], max_area=0.05))
    assert out[0].n_triangles > out[3].n_triangles  # the order is the input's
    assert out[0].stats["seconds"] > 0 and out[0].stats["cpu_seconds"] >= 0


def test_options_are_checked_before_anything_runs():
    with pytest.raises(cl.InputError, match="unknown option .max_aera.; the options are min_angle, max_area"):
        cl.mesh_many([shapely.box(0, 0, 1, 1)], max_aera=0.1)
    with pytest.raises(cl.InputError, match="min_angle"):
        cl.mesh_many([shapely.box(0, 0, 1, 1)], {"min_angle": 70})
    with pytest.raises(cl.InputError, match="integer ids"):
        cl.mesh_many([shapely.box(0, 0, 1, 1)], boundaries={"left": [object()]})
    with pytest.raises(cl.InputError, match="executor"):
        cl.mesh_many([shapely.box(0, 0, 1, 1)], executor="threads")
    with pytest.raises(cl.InputError, match="iterable of sources"):
        cl.mesh_many("part.step")  # not one file per character


def test_mesh_pickles_as_arrays():
    m = cl.mesh(shapely.box(0, 0, 1, 1), max_area=0.1)
    back = pickle.loads(pickle.dumps(m))
    same_mesh(back, m)
    assert back.verify().ok


def _offset_face():
    """A raw OCC face with an offset curve edge: that edge becomes a PyCurve over OCC's
    evaluator (nothing to pickle), so the face travels as BREP and the mesh comes back without
    its PRCC."""
    return shapes.offset_face()


def _mixed_batch():
    import cadquery as cq
    from build123d import BuildSketch, Circle, Mode, Rectangle

    plate = cq.Sketch().rect(4, 2).vertices().fillet(0.3).reset().push([(1, 0)]).circle(0.4, mode="s")
    with BuildSketch() as b3d:
        Rectangle(3, 2)
        Circle(0.5, mode=Mode.SUBTRACT)
    bad = cq.Sketch()  # empty: a CADError for this item only
    # a PRCC whose curve evaluates an OCC adaptor does not pickle, not even by cloudpickle
    occ_prcc = cl.to_prcc(_offset_face())[0]
    return [plate, shapely.box(0, 0, 2, 1), b3d.sketch, bad, _offset_face(), occ_prcc,
            py_disk(1.0, 0.5)]


def _check_mixed(out, srcs, kw):
    assert len(out) == len(srcs)
    assert isinstance(out[3], cl.CADError) and "empty" in str(out[3])
    # the item that cannot be sent gives its own error; nothing else stops
    assert isinstance(out[5], batch.TransportError) and "serial" in str(out[5])
    for k in (0, 1, 2, 4, 6):
        assert isinstance(out[k], cl.Mesh), out[k]
        same_mesh(out[k], cl.mesh(srcs[k], **kw))  # checked against meshing here, one at a time
    assert out[4].prcc is None  # Python-evaluated curves (OCC's) stay behind
    assert out[6].prcc is srcs[6] and out[6].verify().ok  # a PRCC source: its mesh gets it back
    assert out[0].prcc is not None and out[0].verify().ok
    assert out[0].plane is not None


@pytest.mark.slow
def test_process_pool_matches_serial_and_survives_bad_items():
    srcs = _mixed_batch()
    out = list(cl.mesh_many(srcs, executor=None, jobs=2, max_area=0.05))
    _check_mixed(out, srcs, {"max_area": 0.05})


def test_thread_pool_passes_sources_as_they_are():
    srcs = [py_disk(1.0, 0.6), py_disk(0.7, 0.7)] * 2
    with ThreadPoolExecutor(2) as pool:
        out = list(cl.mesh_many(srcs, executor=pool, max_area=0.004))
    ref = [cl.mesh(s, max_area=0.004) for s in srcs[:2]]
    for k, m in enumerate(out):
        same_mesh(m, ref[k % 2])
        assert m.prcc is srcs[k]  # not copied: the same objects, in this process


def test_unpicklable_size_goes_by_cloudpickle_and_a_user_executor():
    pytest.importorskip("cloudpickle")
    h = 0.2
    srcs = [shapely.box(0, 0, 2, 1), shapely.box(0, 0, 1, 3)]
    with ProcessPoolExecutor(1) as pool:
        out = list(cl.mesh_many(srcs, executor=pool, size=lambda x, y: h + 0 * x))
    for s, m in zip(srcs, out):
        same_mesh(m, cl.mesh(s, size=lambda x, y: h + 0 * x))


class _InlineExecutor(Executor):
    """Runs each task here when submitted, records the chunks and the allocator setting sent
    with them, and does not set this process's allocator."""

    def __init__(self):
        self.chunks, self.malloc = [], []

    def submit(self, fn, tasks, malloc):
        from concurrent.futures import Future

        assert fn is batch._run_chunk
        self.chunks.append(len(tasks))
        self.malloc.append(malloc)
        fut = Future()
        fut.set_result(fn(tasks, None))
        return fut


@pytest.mark.parametrize("cached", [True, False])
def test_first_item_alone_only_when_a_kernel_is_not_cached(monkeypatch, cached):
    """With every kernel in the disk cache, all workers start at once (no chunk of one item
    first); without, the first item goes alone. Both ways the meshes are the serial ones, the
    PRCC sources come back as themselves, and the workers are sent WORKER_MALLOC."""
    monkeypatch.setattr(batch, "_kernels_cached", lambda: cached)
    srcs = [cl.PRCC.from_shapely(shapely.box(0, 0, 1 + k / 10, 1)) for k in range(12)]
    pool = _InlineExecutor()
    out = list(cl.mesh_many(srcs, executor=pool, max_area=0.05))
    assert (pool.chunks[0] == 1) == (not cached)
    assert sum(pool.chunks) == len(srcs) and len(pool.chunks) < len(srcs)
    assert pool.malloc == [batch.WORKER_MALLOC] * len(pool.chunks)
    for s, m in zip(srcs, out):
        assert m.prcc is s and m.verify().ok
        same_mesh(m, cl.mesh(s, max_area=0.05))


def test_kernels_cached_is_every_kernel_but_the_tests_own(monkeypatch):
    from cad_cornerlop import precompile

    names = set(precompile.kernels())
    assert names >= precompile.TEST_ONLY  # the test-only kernels are among them (imported)
    monkeypatch.setattr(precompile, "_ready", lambda d: True)
    assert batch._kernels_cached()
    some = next(iter(sorted(names - precompile.TEST_ONLY)))
    ready = lambda d: f"{d.py_func.__module__}.{d.__name__}" != some  # noqa: E731
    monkeypatch.setattr(precompile, "_ready", ready)
    assert not batch._kernels_cached()  # one kernel missing: the first item goes alone
    test_only = lambda d: f"{d.py_func.__module__}.{d.__name__}" not in precompile.TEST_ONLY  # noqa: E731
    monkeypatch.setattr(precompile, "_ready", test_only)
    assert batch._kernels_cached()


_FAULTS = """
import resource, sys
import numpy as np
from cad_cornerlop import batch
def faults():
    r0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(40):
        a = np.ones(2**18)  # 2 MiB (below numpy's huge pages), freed at once
        del a
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - r0
before = faults()
ok = batch._set_malloc(batch.WORKER_MALLOC)
print(before, faults(), ok, batch._set_malloc(batch.WORKER_MALLOC), batch._set_malloc(None))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_worker_allocator_keeps_freed_arrays():
    """As a Dask nanny starts its workers (MALLOC_TRIM_THRESHOLD_=65536): each 2 MiB array is
    mapped afresh (a page fault per 4 KiB page, 512 each) until the worker sets WORKER_MALLOC;
    then the freed arrays are reused."""
    import subprocess

    env = {**os.environ, "MALLOC_TRIM_THRESHOLD_": "65536"}
    out = subprocess.run([sys.executable, "-c", _FAULTS], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    before, after = int(out[0]), int(out[1])
    assert before > 40 * 400, out  # the control: without the setting, each array faults its pages
    assert after < 1024, out  # the first array at most
    assert out[2:] == ["True", "True", "False"]  # set, already set, None leaves it


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    import dask

    dask.config.set({"distributed.worker.profile.enabled": False})  # as the benchmark
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, worker_dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield client


@pytest.mark.slow
def test_dask_local_cluster_matches_serial(dask_client):
    srcs = _mixed_batch()
    out = list(cl.mesh_many(srcs, executor=dask_client, max_area=0.05))
    _check_mixed(out, srcs, {"max_area": 0.05})
    pids = dask_client.run(os.getpid)
    assert len(pids) == 2 and os.getpid() not in pids.values()  # two other processes
    # each worker set its allocator (glibc), and is known to have every kernel it needs
    malloc = dask_client.run(eval, "__import__('cad_cornerlop.batch').batch._malloc_set")
    if sys.platform.startswith("linux"):
        assert list(malloc.values()) == [batch.WORKER_MALLOC] * 2
    assert batch._solo_first(dask_client, "dask") == (not batch._kernels_cached())


@pytest.mark.slow
def test_cli_batch_writes_one_file_per_input(tmp_path, capsys):
    from cad_cornerlop.cli import main

    a, b = tmp_path / "a.poly", tmp_path / "b.poly"
    _poly(a, [(0, 0), (2, 0), (2, 1), (0, 1)])
    _poly(b, [(0, 0), (1, 0), (0.3, 0.8)])
    bad = tmp_path / "c.poly"
    bad.write_text("this is not a poly file\n")
    out = tmp_path / "out"
    rc = main(["mesh", str(a), str(bad), str(b), "-o", str(out), "--jobs", "2", "--max-area", "0.05"])
    o, e = capsys.readouterr()
    assert rc == 1
    lines = o.splitlines()
    assert lines[0].startswith(f"{a}: ") and lines[0].endswith(str(out / "a.msh"))
    assert lines[1].startswith(f"{b}: ")
    assert "meshed 2 of 3 inputs (1 refused)" in lines[-1]
    assert str(bad) in e and e.count("\n") == 1
    assert not (out / "c.msh").exists()
    for path in (a, b):
        m = cl.mesh(str(path), max_area=0.05)
        back = cl.read(out / (path.stem + ".msh"))
        np.testing.assert_array_equal(back.points[:, :2], m.points)
        assert back.n_triangles == m.n_triangles
        tri_count = int(lines[0 if path == a else 1].split(" points, ")[1].split()[0])
        assert tri_count == m.n_triangles


def _poly(path, corners):
    n = len(corners)
    text = [f"{n} 2 0 0"] + [f"{i + 1} {x} {y}" for i, (x, y) in enumerate(corners)]
    text += [f"{n} 0"] + [f"{i + 1} {i + 1} {(i + 1) % n + 1}" for i in range(n)] + ["0"]
    path.write_text("\n".join(text) + "\n")


def test_cli_batch_refuses_a_clash_and_a_file_output(tmp_path, capsys):
    from cad_cornerlop.cli import main

    (tmp_path / "x").mkdir()
    a, b = tmp_path / "a.poly", tmp_path / "x" / "a.poly"
    for p in (a, b):
        _poly(p, [(0, 0), (1, 0), (0, 1)])
    rc = main(["mesh", str(a), str(b), "-o", str(tmp_path / "out")])
    assert rc == 1 and "would both be written" in capsys.readouterr().err
    rc = main(["mesh", str(a), str(tmp_path / "b.poly"), "-o", str(tmp_path / "m.msh")])
    assert rc == 1 and "give a folder" in capsys.readouterr().err


@pytest.mark.slow
def test_airfoil_sweep_example(tmp_path):
    """A slice of the sweep on two worker processes: the CSV agrees with the meshes read back
    from the files, and each mesh covers the box minus the airfoil of the NACA formula."""
    import csv
    import importlib.util
    from pathlib import Path

    from cad_cornerlop import demo

    path = Path(__file__).resolve().parents[1] / "examples" / "airfoil_sweep.py"
    spec = importlib.util.spec_from_file_location("example_airfoil_sweep", path)
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    assert len(demo.naca4_family()) >= 100
    codes = ["0006", "0030", "2412", "7430"]
    r = ex.main(out=tmp_path, codes=codes, jobs=2)
    with open(tmp_path / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [row["code"] for row in rows] == codes
    for code, row in zip(codes, rows):
        assert row["error"] == ""
        back = cl.read(tmp_path / f"naca{code}.msh")
        assert int(row["points"]) == back.n_points and int(row["triangles"]) == back.n_triangles
        assert abs(float(row["min_angle"]) - cl.Mesh(back.points[:, :2], back.triangles,
                                                     back.regions).angles().min()) < 1e-3
        assert float(row["seconds"]) > 0
    for code, m in zip(codes, r["meshes"]):
        # against the NACA formula (densely sampled), not the spline the mesher was given: the
        # vertices on the airfoil lie on it, and the mesh covers the box minus the airfoil (a
        # little more: its edges on the airfoil are chords, mostly inside it)
        foil = shapely.Polygon(demo.naca4_points(code, n=4000))
        on = np.unique(m.edges[m.edge_curve >= 4])  # curves 0-3 are the box's sides
        assert len(on) > 50 and shapely.distance(foil.exterior, shapely.points(m.points[on])).max() < 1e-4
        p = m.points[m.triangles]
        area = 0.5 * np.sum((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                            - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
        excess = (area - (5.0 * 3.0 - foil.area)) / foil.area
        assert -5e-4 < excess < 5e-3, (code, excess)
    for k in (0, 3):  # the workers' meshes are the ones made here
        same_mesh(r["meshes"][k], cl.mesh(demo.naca4(codes[k]), **ex.options()))


def test_cli_batch_on_the_dask_scheduler(dask_client, tmp_path, capsys):
    from cad_cornerlop.cli import main

    a, b = tmp_path / "tri.poly", tmp_path / "quad.poly"
    _poly(a, [(0, 0), (1, 0), (0.3, 0.8)])
    _poly(b, [(0, 0), (2, 0), (2, 1), (0, 1)])
    addr = dask_client.scheduler.address
    rc = main(["mesh", str(a), str(b), "-o", str(tmp_path / "out"), "--scheduler", addr,
               "--max-area", "0.02"])
    o, e = capsys.readouterr()
    assert rc == 0, e
    assert "meshed 2 of 2 inputs (0 refused)" in o.splitlines()[-1]
    for path in (a, b):
        m = cl.mesh(str(path), max_area=0.02)
        np.testing.assert_array_equal(cl.read(tmp_path / "out" / f"{path.stem}.msh").points[:, :2], m.points)


@pytest.mark.slow
def test_progress_bar_on_request(capsys):
    srcs = [shapely.box(0, 0, 1, 1), shapely.Point(0, 0)]
    list(cl.mesh_many(srcs, executor="serial", progress=True))
    err = capsys.readouterr().err
    assert err.rstrip().endswith("meshed 2/2, 1 failed, 0 s, ~0 s left")
    list(cl.mesh_many(srcs, executor="serial"))  # not a terminal: nothing
    assert capsys.readouterr().err == ""
