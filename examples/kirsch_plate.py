"""Linear elasticity on a CadQuery plate with a hole: Kirsch's stress concentration.

A quarter of a square plate of side 2 L with a circular hole of radius a at its centre, pulled
by a uniaxial stress s0 along x. The quarter is a CadQuery sketch (a square minus a disk); its
edges become named physical groups: ``"sym_x"`` (x = 0), ``"sym_y"`` (y = 0), ``"outer"``
(x = L and y = L) and ``"hole"`` (the quarter circle). The mesh goes out as gmsh MSH 4.1 and is
solved by scikit-fem (P2 vector elements, plane strain) with

- symmetry: u_x = 0 on "sym_x", u_y = 0 on "sym_y";
- the exact Kirsch traction sigma.n on "outer" (so the exact solution of this finite plate is
  Kirsch's infinite-plate field), and a free hole.

The stress is then independent of the elastic constants, and exact: sigma_xx = 3 s0 at the top
of the hole (0, a), sigma_yy = -s0 at its side (a, 0). The figures: the L2 error of the stress
field over the plate (falls as the mesh is refined) and the stress concentration factor read at
(0, a), a mesh vertex (the corner where the arc meets the symmetry line), from the stress
projected onto P1.

Run ``python examples/kirsch_plate.py``; the ``.msh`` files go to ``$CORNERLOP_OUT`` (or a fresh
temporary folder).
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np

A, L, S0 = 1.0, 5.0, 1.0  # hole radius, half side, applied stress
E, NU = 1.0, 0.3
MAX_AREAS = (0.2, 0.05, 0.0125)


def out_dir(out=None) -> Path:
    path = Path(out or os.environ.get("CORNERLOP_OUT") or tempfile.mkdtemp(prefix="cornerlop_"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def quarter_plate():
    """The quarter plate sketch and its named boundaries (lists of CadQuery edges)."""
    import cadquery as cq

    s = cq.Sketch().push([(L / 2, L / 2)]).rect(L, L).reset()
    s = s.push([(0.0, 0.0)]).circle(A, mode="s").reset()
    groups = {
        "sym_x": s.reset().edges("<X").vals(),
        "sym_y": s.reset().edges("<Y").vals(),
        "outer": s.reset().edges(">X").vals() + s.reset().edges(">Y").vals(),
        "hole": s.reset().edges("%CIRCLE").vals(),
    }
    s.reset()
    return s, groups


def kirsch(x, y):
    """Kirsch's stress field (sxx, syy, sxy) at points (x, y) around a hole of radius A."""
    r2 = x * x + y * y
    th = np.arctan2(y, x)
    c2, s2 = np.cos(2 * th), np.sin(2 * th)
    q = A * A / r2
    srr = 0.5 * S0 * (1 - q) + 0.5 * S0 * (1 - 4 * q + 3 * q * q) * c2
    stt = 0.5 * S0 * (1 + q) - 0.5 * S0 * (1 + 3 * q * q) * c2
    srt = -0.5 * S0 * (1 + 2 * q - 3 * q * q) * s2
    c, s = np.cos(th), np.sin(th)
    sxx = srr * c * c + stt * s * s - 2 * srt * s * c
    syy = srr * s * s + stt * c * c + 2 * srt * s * c
    sxy = (srr - stt) * s * c + srt * (c * c - s * s)
    return sxx, syy, sxy


def solve(path):
    """Solve on the mesh in ``path``; returns the figures (see the module docstring)."""
    import skfem
    from skfem.helpers import ddot, sym_grad
    from skfem.models.elasticity import lame_parameters, linear_elasticity, linear_stress

    m = skfem.MeshTri.load(str(path))
    lam, mu = lame_parameters(E, NU)
    e = skfem.ElementVector(skfem.ElementTriP2())
    basis = skfem.Basis(m, e, intorder=4)
    outer = skfem.FacetBasis(m, e, facets=m.boundaries["outer"], intorder=6)

    @skfem.LinearForm
    def traction(v, w):
        sxx, syy, sxy = kirsch(w.x[0], w.x[1])
        tx = sxx * w.n[0] + sxy * w.n[1]
        ty = sxy * w.n[0] + syy * w.n[1]
        return tx * v[0] + ty * v[1]

    K = linear_elasticity(lam, mu).assemble(basis)
    f = traction.assemble(outer)
    fixed = np.concatenate([basis.get_dofs("sym_x").nodal["u^1"],
                            basis.get_dofs("sym_x").facet.get("u^1", np.zeros(0, int)),
                            basis.get_dofs("sym_y").nodal["u^2"],
                            basis.get_dofs("sym_y").facet.get("u^2", np.zeros(0, int))])
    u = skfem.solve(*skfem.condense(K, f, D=fixed))

    stress = linear_stress(lam, mu)
    sig = stress(sym_grad(basis.interpolate(u)))  # (2, 2, elements, quadrature points)
    x, y = np.asarray(basis.global_coordinates())
    ex = kirsch(x, y)
    dx = basis.dx
    err2 = ((sig[0, 0] - ex[0]) ** 2 + (sig[1, 1] - ex[1]) ** 2 + 2 * (sig[0, 1] - ex[2]) ** 2)
    ref2 = ex[0] ** 2 + ex[1] ** 2 + 2 * ex[2] ** 2
    # sigma_xx and sigma_yy projected onto continuous P1, read at the hole's top and side
    p1 = skfem.Basis(m, skfem.ElementTriP1(), intorder=4)
    sxx = p1.project(sig[0, 0])
    syy = p1.project(sig[1, 1])
    top = int(np.argmin(np.hypot(m.p[0], m.p[1] - A)))
    side = int(np.argmin(np.hypot(m.p[0] - A, m.p[1])))
    return {
        "n_dofs": int(basis.N),
        "stress_l2_rel_error": float(np.sqrt((err2 * dx).sum() / (ref2 * dx).sum())),
        "scf": float(sxx[top] / S0),
        "side_syy": float(syy[side] / S0),
        "top_vertex_offset": float(np.hypot(m.p[0, top], m.p[1, top] - A)),
        "boundaries": {k: len(v) for k, v in m.boundaries.items()},
    }


def main(*, max_areas=MAX_AREAS, out=None) -> dict:
    """Mesh, write, solve at each max area; print and return the figures per mesh."""
    from cad_cornerlop.api import mesh

    folder = out_dir(out)
    sketch, groups = quarter_plate()
    runs = []
    for i, a in enumerate(max_areas):
        # h refined everywhere alike (no chordal tolerance: it would grade the coarse meshes)
        m = mesh(sketch, max_area=a, min_angle=30, boundaries=groups, max_deflection=math.inf)
        path = folder / f"kirsch_{i}.msh"
        m.write(path)
        res = solve(path)
        res.update(n_points=m.n_points, min_angle=float(m.angles().min()), max_area=a, mesh=m)
        runs.append(res)
        print(f"max_area {a:7.4f}: {m.n_points:6d} points, {res['n_dofs']:7d} dofs, stress L2 "
              f"error {res['stress_l2_rel_error']:.2e}, sigma_xx(0, a) = {res['scf']:.4f} s0 "
              f"(exact 3), sigma_yy(a, 0) = {res['side_syy']:.4f} s0 (exact -1)")
    return {"runs": runs, "out": folder}


if __name__ == "__main__":
    main()
