"""Accuracy per element against gmsh's Frontal-Delaunay, same run, as ratios (issue 15).

``python -m cad_cornerlop.bench quality [--large] [--inputs] [--repeat N] [--only NAME,...]``

The CAD plate with arcs (filleted rectangle, three holes, a slot: the plate of ``bench
refine``'s gmsh section) at about 10k triangles (``--large``: about 1M as well), meshed by
each candidate configuration below and by gmsh (algorithm 6, Frontal-Delaunay) at the matched
size: gmsh's target edge h everywhere, ours ``max_area`` = the equilateral triangle of side h.
On every mesh, scikit-fem solves P1 Poisson

    -Laplace(u) = f,  u = exp(x) sin(2y) + x^2,  u = exact on the whole boundary,

and the table gives, per mesh: triangles, the area coefficient of variation (std / mean),
the smallest angle (and outside 2 d(p) of the lopped corners), the L2 error of the discrete
solution against u on the mesh, **error x triangles against gmsh's** (the P1 L2 error falls
as h^2 ~ 1 / N, so error x N is what a triangle is worth, independent of the exact size),
CPU seconds per triangle, and gmsh's time per triangle over ours. Our times are the best of
``--repeat`` runs after a warm-up (numba compilation excluded); gmsh runs once.

``--inputs``: the recommended settings (:data:`RECOMMENDED`) against Algorithm 1 as analysed
("proven": kappa 20.7, off-centres) on inputs with acute corners and tangencies (Triangle's
``.poly`` examples, a 5 degree wedge, the paper's Figure 4 tangency, a NACA airfoil in a box),
without a size bound: whether each finishes (or where it stops), its points, its smallest angle
outside the lopped zones, and Triangle ``-q30``'s points (straight inputs).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from .refine import gmsh_plate

#: Candidates: name -> options on top of the "proven" preset (Algorithm 1 as analysed; no
#: fallback) and max_area; "default" is the default preset as it stands.
CANDIDATES = {
    "proven": {},
    "k30": dict(min_angle=30.0),
    "k34-oc42-s6": dict(min_angle=34.0, offcenter_angle=42.0, smooth=6),
    "k34-oc42-s6-cs1": dict(min_angle=34.0, offcenter_angle=42.0, smooth=6, curve_size=1.0),
    "odt2": dict(odt=2),
    "odt3": dict(odt=3),
    "odt6": dict(odt=6),
    "odt3-cs1": dict(odt=3, curve_size=1.0),
    "k30-odt2-cs1": dict(min_angle=30.0, odt=2, curve_size=1.0),
    "k30-odt3-cs1": dict(min_angle=30.0, odt=3, curve_size=1.0),
    "k30-odt3-cs1-s3": dict(min_angle=30.0, odt=3, curve_size=1.0, smooth=3),
    "k30-odt2-cs0.8": dict(min_angle=30.0, odt=2, curve_size=0.8),
    "k30-odt3-cs0.8": dict(min_angle=30.0, odt=3, curve_size=0.8),
    "default": None,
}

#: The settings recommended for the "quality" preset (issue 15).
RECOMMENDED = "k30-odt3-cs0.8"


def plate():
    """The plate of ``bench refine``'s gmsh section (a CadQuery sketch)."""
    from .refine import _plate

    return _plate()


def exact(x, y):
    return np.exp(x) * np.sin(2.0 * y) + x * x


def rhs(x, y):
    """-Laplace(u) for :func:`exact`."""
    return 3.0 * np.exp(x) * np.sin(2.0 * y) - 2.0


def poisson_l2_error(points, triangles) -> float:
    """L2 error of the P1 solution (scikit-fem) of the problem above on this mesh, with the
    exact Dirichlet data at every boundary node (6th-order quadrature for the error)."""
    import skfem
    from scipy.sparse.linalg import spsolve
    from skfem.models.poisson import laplace

    m = skfem.MeshTri(np.ascontiguousarray(points[:, :2].T), np.ascontiguousarray(triangles.T))
    basis = skfem.Basis(m, skfem.ElementTriP1(), intorder=6)

    @skfem.LinearForm
    def load(v, w):
        return rhs(w.x[0], w.x[1]) * v

    @skfem.Functional
    def err2(w):
        return (w["uh"] - exact(w.x[0], w.x[1])) ** 2

    A = laplace.assemble(basis)
    b = load.assemble(basis)
    D = m.boundary_nodes()
    u = np.zeros(basis.N)
    u[D] = exact(*m.p[:, D])
    I = basis.complement_dofs(D)
    Aii, bi = A[I][:, I].tocsc(), b[I] - A[I][:, D] @ u[D]
    u[I] = spsolve(Aii, bi)
    return math.sqrt(err2.assemble(basis, uh=basis.interpolate(u)))


def area_cv(points, triangles) -> float:
    p = points[triangles][:, :, :2]
    a = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                     - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    return float(a.std() / a.mean())


def min_angles(points, triangles):
    """(M,) smallest angle of each triangle, degrees."""
    p = points[triangles][:, :, :2]
    out = np.full(len(p), 180.0)
    for i in range(3):
        u = p[:, (i + 1) % 3] - p[:, i]
        v = p[:, (i + 2) % 3] - p[:, i]
        ang = np.degrees(np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), (u * v).sum(1)))
        out = np.minimum(out, ang)
    return out


def _outside_balls(m):
    """Mask of the triangles of our mesh not within 2 d(p) of a lopped point (Lemma 6(2)'s zone)."""
    from ..verify import explain

    return explain(m, np.arange(m.n_triangles)) < 0


def _ours(sk, a, kw, repeat):
    import cad_cornerlop as cl

    preset, kw = ("proven", kw) if kw is not None else (None, {})
    best, m = math.inf, None
    for _ in range(repeat):
        t = time.process_time()
        m = cl.mesh(sk, preset, max_area=a, **kw)
        best = min(best, time.process_time() - t)
    return m, best


def run(n_target, names, repeat):
    import cadquery as cq

    import cad_cornerlop as cl

    sk = plate()
    face = cq.Workplane().placeSketch(sk).extrude(1).faces("<Z").val()
    area = face.Area()
    a = area / n_target  # gmsh's triangles at side h come out near this mean area
    h = math.sqrt(4.0 * a / math.sqrt(3.0))  # the equilateral triangle of area a
    for name in names:  # warm (compilation, cache loading): a coarse mesh each
        _ours(sk, 50 * a, CANDIDATES[name], 1)
    gp, gt, g_cpu = gmsh_plate(face, h)  # CPU seconds
    g_err = poisson_l2_error(gp, gt)
    g_eN = g_err * len(gt)
    g_us = 1e6 * g_cpu / len(gt)
    print(f"\n== CAD plate, h = {h:.4g} (max_area {a:.4g}), target ~{n_target:,} triangles ==")
    print(f"{'mesh':22s} {'triangles':>9s} {'area CV':>7s} {'min ang':>7s} {'outside':>7s} "
          f"{'L2 error':>9s} {'err*N/gmsh':>10s} {'us/tri':>7s} {'gmsh/ours':>9s}  verify")
    gang = min_angles(gp, gt)
    print(f"{'gmsh (alg. 6)':22s} {len(gt):9d} {area_cv(gp, gt):7.3f} {gang.min():7.2f} "
          f"{gang.min():7.2f} {g_err:9.3e} {1.0:10.3f} {g_us:7.3f} {1.0:9.1f}")
    rows = {}
    for name in names:
        m, cpu = _ours(sk, a, CANDIDATES[name], repeat)
        ang = min_angles(m.points, m.triangles)
        out = _outside_balls(m)
        err = poisson_l2_error(m.points, m.triangles)
        ratio = err * m.n_triangles / g_eN
        us = 1e6 * cpu / m.n_triangles
        ok = m.verify(raise_on_error=False).ok
        rows[name] = ratio
        print(f"{name:22s} {m.n_triangles:9d} {area_cv(m.points, m.triangles):7.3f} "
              f"{ang.min():7.2f} {ang[out].min() if out.any() else float('nan'):7.2f} "
              f"{err:9.3e} {ratio:10.3f} {us:7.3f} {g_us / us:9.1f}  {'ok' if ok else 'FAILED'}")
    return rows


def _inputs():
    """name -> (PRCC, Triangle input dict or None)."""
    import triangle

    from .. import demo
    from ..io.poly import from_triangle
    from .refine import _straight_inputs

    out = {}
    straight = _straight_inputs()
    for name in ("box", "double_hex2", "double_hex3", "square_circle_hole"):
        try:
            straight[f"triangle:{name}.poly"] = triangle.get_data(name)
        except Exception:  # pragma: no cover - a data file missing from this triangle build
            pass
    for name, d in straight.items():
        out[name] = (from_triangle(d), d)
    out["Figure 4 tangency"] = (demo.tangent_curves(), None)
    out["NACA 2412 in a box"] = (demo.naca4("2412"), None)
    return out


def bench_inputs():
    import triangle

    from ..errors import GeometryError, RefinementError
    from ..options import Options
    from ..refine.driver import refine

    quality = CANDIDATES[RECOMMENDED]
    print(f"\n== acute corners and tangencies, no size bound: proven (Algorithm 1) vs {RECOMMENDED} "
          f"{quality} ==")
    print(f"{'input':26s} {'proven':>8s} {'quality':>8s} {'Tri -q30':>8s}  {'min angle outside zones':>24s}  verify")
    for name, (prcc, d) in _inputs().items():
        try:
            refine(prcc, Options.preset("proven", max_points=100))
        except GeometryError as exc:  # e.g. box.poly: segments enclose no region for us
            print(f"{name:26s} refused as input: {str(exc)[:70]}")
            continue
        except RefinementError:
            pass
        res = {}
        for key, kw in (("proven", {}), ("quality", quality)):
            t = time.process_time()
            try:  # the driver itself: no fallback
                m = refine(prcc, Options.preset("proven", **kw))
                out = _outside_balls(m)
                ang = min_angles(m.points, m.triangles)
                res[key] = (m.n_points, float(ang[out].min()) if out.any() else float("nan"),
                            m.verify(raise_on_error=False).ok, time.process_time() - t)
            except RefinementError as exc:
                res[key] = (None, str(exc)[:60], False, time.process_time() - t)
        tq = ""
        if d is not None:
            tin = {k: d[k] for k in ("vertices", "segments", "holes") if k in d and len(d[k])}
            tq = str(len(triangle.triangulate(tin, "pq30")["vertices"]))
        cell = {k: (str(v[0]) if v[0] is not None else "FAILED") for k, v in res.items()}
        angs = " / ".join(f"{v[1]:.2f}" if v[0] is not None else v[1] for v in res.values())
        print(f"{name:26s} {cell['proven']:>8s} {cell['quality']:>8s} {tq:>8s}  {angs:>24s}  "
              + "/".join("ok" if v[2] else "no" for v in res.values()))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m cad_cornerlop.bench quality", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default=",".join(n for n in CANDIDATES if n != "default"),
                    help=f"candidates, comma-separated, of {', '.join(CANDIDATES)}")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--large", action="store_true", help="also ~1M triangles (minutes)")
    ap.add_argument("--inputs", action="store_true",
                    help="also the recommended settings vs proven on acute and tangent inputs")
    ns = ap.parse_args(argv)
    names = [n for n in ns.only.split(",") if n]
    unknown = [n for n in names if n not in CANDIDATES]
    if unknown:
        ap.error(f"unknown candidates {unknown}; choose from {sorted(CANDIDATES)}")
    import platform

    print(f"cad_cornerlop quality benchmark, {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
          f"{os.cpu_count()} cores, python {platform.python_version()}; CPU seconds")
    if names:  # (--only "" --inputs: the inputs alone)
        run(10_000, names, ns.repeat)
        if ns.large:
            run(1_000_000, names, 1)
    if ns.inputs:
        bench_inputs()
    return 0
