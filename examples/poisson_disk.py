"""Poisson's equation on the unit disk, solved by scikit-fem on our meshes read from ``.msh``.

    -Laplace(u) = 4 in the disk r < 1,   u = 0 on the circle,   exact u = 1 - r^2.

Each mesh is refined to a sequence of ``max_area`` bounds, written as gmsh MSH 4.1 with the
circle as the physical group ``"circle"``, and loaded back with scikit-fem's own reader
(``skfem.MeshTri.load``). P1 elements; the L2 error against the exact solution is integrated with
a degree-6 rule. The boundary vertices lie on the true circle, so the polygonal domain misses the
disk only by the chord sag O(h^2) and the error falls at the optimal rate 2 in h ~ sqrt(max_area).

Run ``python examples/poisson_disk.py``; the ``.msh`` files and a PNG go to ``$CORNERLOP_OUT``
(or a fresh temporary folder).
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np

MAX_AREAS = (0.02, 0.005, 0.00125)


def out_dir(out=None) -> Path:
    """The output folder: ``out``, else ``$CORNERLOP_OUT``, else a new temporary folder."""
    path = out or os.environ.get("CORNERLOP_OUT") or tempfile.mkdtemp(prefix="cornerlop_")
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    return path


def unit_disk():
    """The unit disk as a PRCC: one full circle of radius 1 about the origin."""
    from cad_cornerlop import PRCC
    from cad_cornerlop.curves import CircleArc

    return PRCC.from_faces([[[CircleArc(center=(0.0, 0.0), radius=1.0, t0=0.0, t1=2 * np.pi)]]])


def exact(x):
    """u = 1 - r^2 at the points ``x`` of shape ``(2, ...)``."""
    return 1.0 - x[0] ** 2 - x[1] ** 2


def solve(path, *, order=1):
    """Solve -Laplace(u) = 4, u = 0 on ``"circle"``, on the mesh in ``path``.

    Returns
    -------
    (skfem.MeshTri, float)
        The mesh scikit-fem read and the L2 error of the Lagrange P``order`` solution.
    """
    import skfem
    from skfem.helpers import dot, grad

    m = skfem.MeshTri.load(str(path))
    elem = skfem.ElementTriP1() if order == 1 else skfem.ElementTriP2()
    basis = skfem.Basis(m, elem, intorder=6)

    @skfem.BilinearForm
    def laplace(u, v, _):
        return dot(grad(u), grad(v))

    @skfem.LinearForm
    def load(v, _):
        return 4.0 * v

    @skfem.Functional
    def sq_error(w):
        return (w["uh"] - exact(w.x)) ** 2

    A, b = laplace.assemble(basis), load.assemble(basis)
    uh = skfem.solve(*skfem.condense(A, b, D=basis.get_dofs("circle")))
    return m, float(np.sqrt(sq_error.assemble(basis, uh=basis.interpolate(uh))))


def observed_rate(h, err) -> float:
    """Least-squares slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


def main(max_areas=MAX_AREAS, *, out=None, order=1, plot=True) -> dict:
    """Mesh, write, load, solve for every ``max_area``; print and return the figures.

    Returns
    -------
    dict
        ``max_area``, ``h`` (= sqrt(max_area)), ``n_points``, ``n_triangles``, ``l2_error``
        (lists, one entry per mesh), ``rates`` (between consecutive meshes), ``rate`` (fitted
        slope), ``boundary_facets`` / ``circle_facets`` (per mesh, as scikit-fem found them),
        ``files`` (the ``.msh`` paths), ``png`` (the picture of the first mesh, or None) and
        ``out`` (the folder).
    """
    from cad_cornerlop.api import mesh

    folder = out_dir(out)
    disk = unit_disk()
    names = ("max_area", "h", "n_points", "n_triangles", "l2_error")
    names += ("boundary_facets", "circle_facets", "files")
    fig = {k: [] for k in names}
    fig["png"] = None
    for k, area in enumerate(max_areas):
        # a convergence study refines h everywhere alike: the chordal tolerance (on by default,
        # 1e-3 of the model size) would keep the coarse meshes' boundary finer than h
        m = mesh(disk, max_area=area, boundaries={"circle": [0]}, max_deflection=math.inf)
        path = folder / f"disk_{k}.msh"
        m.write(path)
        sk, err = solve(path, order=order)
        fig["max_area"].append(float(area))
        fig["h"].append(float(np.sqrt(area)))
        fig["n_points"].append(m.n_points)
        fig["n_triangles"].append(m.n_triangles)
        fig["l2_error"].append(err)
        fig["boundary_facets"].append(np.sort(sk.boundary_facets()))
        fig["circle_facets"].append(np.sort(sk.boundaries["circle"]))
        fig["files"].append(path)
        if plot and k == 0:
            fig["png"] = folder / "disk.png"
            m.plot(screenshot=fig["png"], show_balls=False)
    h, err = np.array(fig["h"]), np.array(fig["l2_error"])
    fig["rates"] = (np.log(err[1:] / err[:-1]) / np.log(h[1:] / h[:-1])).tolist()
    fig["rate"] = observed_rate(h, err) if len(h) > 1 else float("nan")
    fig["out"] = folder
    print(f"P{order} on the unit disk, -Laplace(u) = 4, u = 1 - r^2 (files in {folder})")
    print(f"{'max_area':>10} {'points':>7} {'triangles':>9} {'L2 error':>11} {'rate':>5}")
    for k in range(len(h)):
        rate = f"{fig['rates'][k - 1]:5.2f}" if k else ""
        area, npt, ntri = fig["max_area"][k], fig["n_points"][k], fig["n_triangles"][k]
        print(f"{area:10.5f} {npt:7d} {ntri:9d} {err[k]:11.3e} {rate:>5}")
    print(f"fitted rate {fig['rate']:.3f}")
    return fig


if __name__ == "__main__":
    main()
