"""Figure 4 of Pav & Walkington: five curves meeting at one point at zero tangent angle.

A line, two circles and two cubic Beziers all pass through the origin tangent to the x axis
(:func:`cad_cornerlop.demo.tangent_curves`). Theorem 1 needs no lower bound on input angles, only
a positive minimum curve separation sigma, so the algorithm terminates; near the tangency the
separation is tiny, so the mesh is dense there and keeps small angles, all inside twice the
protective ball of the lopped point (Lemma 6(2)).

The paper reports about 32% more points with beta = 0.5 than with beta = 0.95 on its input, and
about 10% more with the angle-bisector split heuristic (Section 6). This example measures both on
ours and reports what it finds; it does not force the paper's numbers (the paper's exact input is
not published, and the ratio depends on whether rule 11 ever fires: with beta the ball shrinks
only when a Steiner point on a curve *not* incident to the lopped point enters it).

Run ``python examples/tangent_curves.py [OUT_DIR]``; PNGs go to OUT_DIR, else ``$CORNERLOP_OUT``,
else a fresh temporary folder.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from pathlib import Path

#: (label, mesh() options) of the runs compared
RUNS = (("beta=0.95", {"beta": 0.95}), ("beta=0.5", {"beta": 0.5}),
        ("beta=0.95, angle split", {"beta": 0.95, "split": "angle"}))


def out_dir(out=None) -> Path:
    """The output folder: ``out``, else ``$CORNERLOP_OUT``, else a new temporary folder."""
    path = Path(out or os.environ.get("CORNERLOP_OUT") or tempfile.mkdtemp(prefix="cornerlop_"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def main(*, out=None, plot=True) -> dict:
    """Mesh the tangent curves once per entry of :data:`RUNS`; return per-run figures
    (``n_points``, ``n_triangles``, ``min_angle``, ``ball_radius`` of the lopped origin, ``mesh``,
    ``png``) and the ``ratio`` of points beta=0.5 / beta=0.95."""
    import numpy as np

    from cad_cornerlop import demo
    from cad_cornerlop.api import mesh

    folder = out_dir(out)
    prcc = demo.tangent_curves()
    result = {"out": folder, "runs": {}}
    for label, options in RUNS:
        m = mesh(prcc, tau=0.5, **options)  # the paper's set-up: tau = 0.5, kappa = arcsin(1/(2 sqrt 2))
        origin = np.flatnonzero(np.hypot(*m.points[m.lopped].T) < 1e-12)  # on every curve to rounding
        fig = {
            "n_points": m.n_points,
            "n_triangles": m.n_triangles,
            "min_angle": float(m.angles().min()),
            "lopped": len(m.lopped),
            "ball_radius": float(m.ball_radius[origin[0]]) if len(origin) else math.nan,
            "mesh": m,
            "png": None,
        }
        if plot:
            fig["png"] = folder / ("tangent_" + label.replace("=", "").replace(", ", "_").replace(" ", "_") + ".png")
            m.plot(screenshot=fig["png"])
        result["runs"][label] = fig
        print(f"{label:>24}: {fig['n_points']:5d} points, {fig['n_triangles']:5d} triangles, min angle "
              f"{fig['min_angle']:.2f} deg, ball radius at the tangency {fig['ball_radius']:.4g}")
    runs = result["runs"]
    result["ratio"] = runs["beta=0.5"]["n_points"] / runs["beta=0.95"]["n_points"]
    result["angle_split_ratio"] = runs["beta=0.95, angle split"]["n_points"] / runs["beta=0.95"]["n_points"]
    print(f"points beta=0.5 / beta=0.95: {result['ratio']:.3f} (the paper: about 1.32 on its input); "
          f"angle split / bisector split: {result['angle_split_ratio']:.3f} (the paper: about 1.10) "
          f"(files in {folder})")
    return result


if __name__ == "__main__":
    main(out=sys.argv[1] if len(sys.argv) > 1 else None)
