"""Per-triangle measures, vectorised over numpy arrays: the one home of the angle and
radius-edge formulas that :class:`~cad_cornerlop.Mesh`, the invariant checker, the pyvista
cell data and the benchmarks use (the numba kernels have their own, ``refine/_construct.py``).

``p`` is always an ``(M, 3, 2)`` array of triangle corners (``points[triangles[:, :3]]``).
"""

from __future__ import annotations

import math

import numpy as np


def angles(p) -> np.ndarray:
    """Interior angles, ``(M, 3)`` degrees, the angle at each corner (``arctan2`` of the cross
    and dot products: accurate for slivers too)."""
    p = np.asarray(p, np.float64)
    e0, e1, e2 = p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]
    cross = np.abs(e2[:, 0] * (-e1[:, 1]) - e2[:, 1] * (-e1[:, 0]))
    a0 = np.arctan2(cross, -(e2 * e1).sum(1))
    a1 = np.arctan2(cross, -(e0 * e2).sum(1))
    return np.degrees(np.stack([a0, a1, np.pi - a0 - a1], axis=1))


def smallest_angle_below(p, kappa_deg, rel=1e-9) -> np.ndarray:
    """Mask of the triangles whose smallest angle is below kappa, by the test the kernel uses:
    (2A)^2 < sin^2(kappa) l2 l3 (the two longer sides, squared), with a relative slack against
    rounding."""
    p = np.asarray(p, np.float64)
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    l = np.stack([((b - c) ** 2).sum(1), ((c - a) ** 2).sum(1), ((a - b) ** 2).sum(1)], 1)
    l.sort(axis=1)
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    s2 = math.sin(math.radians(kappa_deg)) ** 2
    return cross * cross < s2 * l[:, 1] * l[:, 2] * (1.0 - rel)


def circumcircles(p):
    """``(centres (M, 2), radii (M,))`` of the circumcircles (inf / nan for degenerate ones)."""
    p = np.asarray(p, np.float64)
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    bx, by = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    cx, cy = c[:, 0] - a[:, 0], c[:, 1] - a[:, 1]
    d = 2.0 * (bx * cy - by * cx)
    b2, c2 = bx * bx + by * by, cx * cx + cy * cy
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = (cy * b2 - by * c2) / d
        uy = (bx * c2 - cx * b2) / d
    return np.stack([a[:, 0] + ux, a[:, 1] + uy], 1), np.hypot(ux, uy)


def radius_edge(p) -> np.ndarray:
    """Circumradius over shortest edge, ``(M,)``: the ratio Delaunay refinement bounds
    (``1 / (2 sin kappa)`` for a smallest angle kappa); ``inf`` for a degenerate triangle.
    Computed as R = abc / (4 area)."""
    p = np.asarray(p, np.float64)
    lens = np.stack([np.hypot(*(p[:, (i + 2) % 3] - p[:, (i + 1) % 3]).T) for i in range(3)], 1)
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area2 = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(area2 > 0, lens.prod(1) / (2.0 * area2) / lens.min(1), np.inf)
