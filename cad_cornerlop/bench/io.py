"""Write and read times per file format on a ~50k-triangle mesh, against meshio in the same run.

``python -m cad_cornerlop.bench io [--triangles 50000] [--repeat 3] [--order 1|2]``

The mesh: a 2 x 1 rectangle with a hole of radius 0.3 at the defaults and a size bound giving
about ``--triangles`` triangles, with a named boundary group. Each format is written and read
back with ``Mesh.write`` / ``cl.read`` (MSH: our own writer and reader; the others through
meshio); for MSH 4.1 the same arrays written by meshio itself (``meshio.write``, gmsh format
4.1 ASCII) give the peer's time. Times are CPU seconds (``time.process_time``), the least of
``--repeat``; the read-back mesh is checked to have the same points and triangles.
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

from . import least_cpu

#: (label, extension, Mesh.write keywords)
FORMATS = [
    ("MSH 4.1 ASCII", ".msh", {}),
    ("MSH 4.1 binary", ".msh", {"binary": True}),
    ("MSH 2.2 ASCII", ".msh", {"version": "2.2"}),
    ("MSH 2.2 binary", ".msh", {"version": "2.2", "binary": True}),
    ("VTU", ".vtu", {}),
    ("VTK", ".vtk", {}),
    ("XDMF", ".xdmf", {}),
    ("Medit", ".mesh", {}),
    ("MED", ".med", {}),
]


def sample_mesh(triangles, order):
    import shapely

    import cad_cornerlop as cl

    shape = shapely.box(0, 0, 2, 1).difference(shapely.Point(1.4, 0.5).buffer(0.3, 64))
    area = shape.area
    # (refinement under an area bound leaves triangles of 0.7 times it on average)
    m = cl.mesh(shape, max_area=1.4 * area / triangles, boundaries={"left": [3]})
    return m.elevate(2) if order == 2 else m


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m cad_cornerlop.bench io", description=__doc__.splitlines()[0])
    p.add_argument("--triangles", type=int, default=50_000)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--order", type=int, choices=(1, 2), default=1)
    a = p.parse_args(argv)
    import cad_cornerlop as cl

    m = sample_mesh(a.triangles, a.order)
    print(f"io: {m.n_triangles} triangles, {m.n_points} nodes, order {m.order}; CPU s, least of "
          f"{a.repeat}; load average {os.getloadavg()[0]:.1f}")
    print(f"  {'format':16s} {'write':>8s} {'read':>8s} {'size':>9s}  same")
    with tempfile.TemporaryDirectory() as d:
        for label, ext, kw in FORMATS:
            path = os.path.join(d, "m" + ext)
            try:
                w, _ = least_cpu(lambda: m.write(path, **kw), a.repeat)
                r, back = least_cpu(lambda: cl.read(path), a.repeat)
            except cl.CornerlopError as exc:  # a format that refuses this mesh (order 2)
                print(f"  {label:16s} refused: {exc}")
                continue
            same = (np.array_equal(np.asarray(back.points)[:, :2], m.points)
                    and np.array_equal(back.triangles, m.triangles))
            print(f"  {label:16s} {w:8.3f} {r:8.3f} {os.path.getsize(path) / 2**20:7.2f} MB  {same}")
        try:
            import meshio
        except ImportError:  # pragma: no cover - meshio is a dependency
            return 0
        kind = "triangle" if m.order == 1 else "triangle6"
        mm = meshio.Mesh(np.c_[m.points, np.zeros(len(m.points))], [(kind, m.triangles)])
        path = os.path.join(d, "peer.msh")
        w, _ = least_cpu(lambda: meshio.write(path, mm, file_format="gmsh", binary=False), a.repeat)
        r, _ = least_cpu(lambda: meshio.read(path), a.repeat)
        print(f"  {'meshio MSH 4.1':16s} {w:8.3f} {r:8.3f} {os.path.getsize(path) / 2**20:7.2f} MB  "
              "(the peer: triangles only, no groups)")
    return 0
