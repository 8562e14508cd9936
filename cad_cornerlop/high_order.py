"""Second-order meshes: 6-node triangles with the midpoints of curve edges on the exact curves.

:func:`elevate` turns a first-order :class:`~cad_cornerlop.result.Mesh` into a second-order one:

- ``triangles`` become ``(m, 6)`` in gmsh's (and VTK's, meshio's) node order, the three vertices
  then the midpoints of the edges 0-1, 1-2, 2-0; ``edges`` become ``(E, 3)``, the midpoint last;
- the midpoint of an edge that lies on an input curve is the curve's point at the parameter of
  the arc-length midpoint between the edge's end parameters (``edge_param``): for lines and
  circular arcs that is the parameter midpoint, for ellipses, NURBS and Python curves it is found
  by Newton's method on a 16-point Gauss-Legendre arc length; every other midpoint is the chord's;
- the midpoint nodes are appended after the vertices, so ``points[:n_vertices]`` and
  ``triangles[:, :3]`` are the first-order mesh unchanged (:meth:`Mesh.vertex_mesh`);
- a curved triangle whose Jacobian determinant is not positive everywhere is repaired by
  straightening its curved edges (their midpoints back to the chord's): positivity is decided on
  the six Bernstein coefficients of the determinant (a quadratic), all positive being sufficient,
  and the repair is repeated until every triangle passes. The repaired edges are listed in
  ``stats["straightened_edges"]`` and counted in ``stats["straightened"]``.

:func:`check` is the order-2 part of :meth:`Mesh.verify`.
"""

from __future__ import annotations

import numpy as np

from .edgekeys import undirected_keys
from .errors import InputError

#: the Gauss-Legendre rule of the arc lengths (16 points: exact to rounding on the short,
#: smooth pieces a refined mesh has, total variation below tau)
_GAUSS = np.polynomial.legendre.leggauss(16)
#: curve kinds whose parameter is proportional to arc length (curves/_eval.py: LINE, ARC)
_UNIFORM_KINDS = (0, 1)


def arc_length(curve, ta, tb):
    """Arc length of ``curve`` between the parameters ``ta`` and ``tb`` (arrays, Gauss-Legendre)."""
    ta, tb = np.asarray(ta, np.float64), np.asarray(tb, np.float64)
    x, w = _GAUSS
    half = 0.5 * (tb - ta)
    t = (0.5 * (ta + tb))[..., None] + half[..., None] * x
    d = np.asarray(curve.tangent(t.reshape(-1)), np.float64).reshape(t.shape + (2,))
    return half * (np.hypot(d[..., 0], d[..., 1]) * w).sum(-1)


def arc_midpoint_param(curve, ta, tb):
    """Parameters ``tm`` in ``(ta, tb)`` with equal arc length on either side (arrays)."""
    ta, tb = np.asarray(ta, np.float64), np.asarray(tb, np.float64)
    tm = 0.5 * (ta + tb)
    if getattr(curve, "kind", -1) in _UNIFORM_KINDS:
        return tm
    half = 0.5 * arc_length(curve, ta, tb)
    for _ in range(8):  # Newton on s(ta, t) - S / 2, ds/dt = |P'(t)|
        speed = np.hypot(*np.asarray(curve.tangent(tm), np.float64).reshape(-1, 2).T)
        step = (arc_length(curve, ta, tm) - half) / np.maximum(speed, 1e-300)
        tm = np.clip(tm - step, ta, tb)
        if np.all(np.abs(step) <= 1e-15 * np.maximum(np.abs(tb - ta), 1e-300)):
            break
    return tm


def n_vertices(mesh) -> int:
    """The number of vertices of a second-order ``mesh``: the midpoint nodes come after them."""
    mids = [np.asarray(mesh.triangles)[:, 3:].ravel(), np.asarray(mesh.edges)[:, 2:].ravel()]
    mids = np.concatenate(mids)
    return int(mids.min()) if len(mids) else len(mesh.points)


def jacobian_bernstein(p):
    """The six Bernstein coefficients of det J of 6-node triangles ``p`` (m, 6, 2), (m, 6).

    With the quadratic Bezier control points c200 = p0, c020 = p1, c002 = p2 and
    c110 = 2 p3 - (p0 + p1) / 2 (likewise c011 from p4, c101 from p5), the derivatives in the
    reference coordinates are linear: dx/dxi = sum_i B_i a_i, dx/deta = sum_i B_i b_i, and det J
    = sum over |g| = 2 of B_g D_g with D_ii = a_i x b_i, D_ij = (a_i x b_j + a_j x b_i) / 2.
    det J > 0 on the whole triangle when every D_g > 0 (the Bernstein polynomials are
    non-negative and sum to one); D_ii are its values at the vertices.
    """
    p = np.asarray(p, np.float64)
    c200, c020, c002 = p[:, 0], p[:, 1], p[:, 2]
    c110 = 2 * p[:, 3] - 0.5 * (c200 + c020)
    c011 = 2 * p[:, 4] - 0.5 * (c020 + c002)
    c101 = 2 * p[:, 5] - 0.5 * (c002 + c200)
    a = [2 * (c110 - c200), 2 * (c020 - c110), 2 * (c011 - c101)]
    b = [2 * (c101 - c200), 2 * (c011 - c110), 2 * (c002 - c101)]

    def cross(u, v):
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    d = [cross(a[i], b[i]) for i in range(3)]
    d += [0.5 * (cross(a[i], b[j]) + cross(a[j], b[i])) for i, j in ((0, 1), (1, 2), (2, 0))]
    return np.stack(d, 1)


def _curve_midpoints(mesh):
    """The exact-curve midpoint of every edge of ``mesh.edges``, (E, 2)."""
    edges, par, curves = mesh.edges, np.asarray(mesh.edge_param, np.float64), mesh.prcc.curves
    out = np.empty((len(edges), 2))
    for c in np.unique(mesh.edge_curve):
        sel = np.flatnonzero(mesh.edge_curve == c)
        tm = arc_midpoint_param(curves[int(c)], par[sel, 0], par[sel, 1])
        out[sel] = np.asarray(curves[int(c)].point(tm), np.float64).reshape(-1, 2)
    return out


def elevate(mesh, order=2):
    """The second-order version of a first-order ``mesh`` (see the module docstring).

    Parameters
    ----------
    mesh : Mesh
        A first-order mesh made by the mesher (it needs ``prcc`` and ``edge_param``: the exact
        curves and each curve edge's parameters).
    order : int
        2 (6-node triangles); other orders are refused.

    Returns
    -------
    Mesh
        A new mesh; the input is not changed.

    Raises
    ------
    InputError
        Another order, a mesh that is already second order, or one without its curves (a mesh
        read from a file: elevate the mesh the mesher returned instead).

    Examples
    --------
    >>> import shapely
    >>> import cad_cornerlop as cl
    >>> m = cl.mesh(shapely.box(0, 0, 1, 1), max_area=0.1).elevate(2)
    >>> m.triangles.shape[1], m.edges.shape[1], m.stats["straightened"]
    (6, 3, 0)
    """
    from dataclasses import replace

    if order != 2:
        raise InputError(f"elevate: order {order!r} is not supported (2: 6-node triangles)")
    tri = np.asarray(mesh.triangles, np.int64)
    if tri.ndim != 2 or tri.shape[1] != 3:
        raise InputError(f"elevate: needs a first-order mesh, (m, 3) triangles, not {tri.shape}")
    edges = np.asarray(mesh.edges, np.int64).reshape(-1, 2)
    if len(edges) and (mesh.prcc is None or mesh.edge_param is None):
        raise InputError(
            "elevate: the mesh has no curve complex or no edge parameters (a mesh read from a "
            "file?), so the midpoints cannot be put on the exact curves; elevate the mesh that "
            "cad_cornerlop.mesh() returned, or use cad_cornerlop.mesh(..., order=2)")
    pts = np.asarray(mesh.points, np.float64)
    n = len(pts)
    # one midpoint per undirected edge: the triangles' sides 0-1, 1-2, 2-0 and the curve edges
    sides = np.stack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]], 1)  # (m, 3, 2)
    keys = np.concatenate([np.sort(sides, -1).reshape(-1, 2), np.sort(edges, 1)])
    uniq, inv = np.unique(undirected_keys(keys[:, 0], keys[:, 1], n), return_inverse=True)
    a, b = uniq // n, uniq % n
    mid = 0.5 * (pts[a] + pts[b])
    tri_mid, edge_mid = inv[: 3 * len(tri)].reshape(-1, 3), inv[3 * len(tri):]
    if len(edges):
        mid[edge_mid] = _curve_midpoints(mesh)
    chord = 0.5 * (pts[a] + pts[b])
    tri6 = np.column_stack([tri, n + tri_mid])
    # repair: straighten the curved edges of triangles whose Jacobian may not be positive
    curved = np.zeros(len(uniq), bool)
    curved[edge_mid] = True
    straight = np.zeros(len(uniq), bool)
    while True:
        p = np.concatenate([pts, mid])[tri6]
        bad = jacobian_bernstein(p).min(1) <= 0
        fix = np.unique(tri_mid[bad])
        fix = fix[curved[fix] & ~straight[fix]]
        if not len(fix):
            break
        mid[fix], straight[fix] = chord[fix], True
    if bad.any():  # only straight sides left: the vertex triangle itself is not counter-clockwise
        raise InputError(f"elevate: {int(bad.sum())} triangles are not counter-clockwise")
    edge_index = np.full(len(uniq), -1, np.int64)
    edge_index[edge_mid] = np.arange(len(edges))
    straightened = np.sort(edge_index[straight & (edge_index >= 0)])
    stats = dict(mesh.stats or {})
    stats["straightened"] = int(straight.sum())
    stats["straightened_edges"] = straightened.tolist()
    return replace(mesh, points=np.concatenate([pts, mid]), triangles=tri6,
                   edges=np.column_stack([edges, n + edge_mid]).astype(np.int64), stats=stats)


def check(mesh, rep):
    """The order-2 checks of :meth:`Mesh.verify`, added to the report ``rep``.

    Node order and chords: every midpoint node is the chord midpoint of its triangle side or, on
    a curve edge, a point of the exact curve (its nearest point found by Newton's method from the
    parameter midpoint) splitting the edge's arc into halves of equal length (by the trapezoid
    rule on 257 samples, independent of :func:`elevate`'s Gauss rule), except the edges listed as
    straightened, at their chord midpoints; and every Jacobian has positive Bernstein coefficients.
    """
    pts, tri, edges = mesh.points, mesh.triangles, mesh.edges
    nv = n_vertices(mesh)
    scale = max(float(np.ptp(pts, axis=0).max()), 1e-300) if len(pts) else 1.0
    p = pts[tri]
    chord = 0.5 * (p[:, [0, 1, 2]] + p[:, [1, 2, 0]])
    on_curve = np.zeros(len(pts), bool)
    if len(edges):
        on_curve[edges[:, 2]] = True
    off = np.abs(p[:, 3:] - chord).max(-1)
    interior = ~on_curve[tri[:, 3:]]
    if (off[interior] > 1e-14 * scale).any():
        rep.fail(f"{int((off[interior] > 1e-14 * scale).sum())} interior midpoints are off their chords")
    if (len(tri) and tri[:, :3].max() >= nv) or (len(edges) and edges[:, :2].max() >= nv):
        rep.fail("midpoint nodes are not numbered after the vertices")
    coeff = jacobian_bernstein(p).min(1)
    if (coeff <= 0).any():
        rep.fail(f"{int((coeff <= 0).sum())} curved triangles may have a non-positive Jacobian")
    rep.checked["min_jacobian_coefficient"] = float(coeff.min()) if len(coeff) else np.nan
    if not len(edges) or mesh.prcc is None or mesh.edge_param is None:
        return
    straight = np.zeros(len(edges), bool)
    straight[np.asarray((mesh.stats or {}).get("straightened_edges", []), np.int64)] = True
    par = np.asarray(mesh.edge_param, np.float64)
    worst_off, worst_balance = 0.0, 0.0
    for c in np.unique(mesh.edge_curve):
        sel = np.flatnonzero((mesh.edge_curve == c) & ~straight)
        if not len(sel):
            continue
        crv = mesh.prcc.curves[int(c)]
        ta, tb, m = par[sel, 0], par[sel, 1], pts[edges[sel, 2]]
        t = 0.5 * (ta + tb)
        for _ in range(20):  # nearest point: (P(t) - m) . P'(t) = 0
            d = crv.point(t).reshape(-1, 2) - m
            tg = crv.tangent(t).reshape(-1, 2)
            t = np.clip(t - (d * tg).sum(1) / np.maximum((tg * tg).sum(1), 1e-300), ta, tb)
        worst_off = max(worst_off, float(np.hypot(*(crv.point(t).reshape(-1, 2) - m).T).max()))
        first, second = _polyline_length(crv, ta, t), _polyline_length(crv, t, tb)
        balance = np.abs(first - second) / np.maximum(first + second, 1e-300)
        worst_balance = max(worst_balance, float(balance.max()))
    if len(edges[straight]):
        e = edges[straight]
        if (np.abs(pts[e[:, 2]] - 0.5 * (pts[e[:, 0]] + pts[e[:, 1]])).max() > 1e-14 * scale):
            rep.fail("straightened curve edges have midpoints off their chords")
    if worst_off > 1e-12 * scale:
        rep.fail(f"curve-edge midpoints lie up to {worst_off:.3g} off their curves")
    if worst_balance > 1e-6:
        rep.fail(f"curve-edge midpoints split their arcs unevenly (relative {worst_balance:.3g})")
    rep.checked["max_midpoint_off_curve"] = worst_off
    rep.checked["max_midpoint_arc_imbalance"] = worst_balance


def _polyline_length(curve, lo, hi, k=257):
    """Length of the ``k``-point polyline of ``curve`` on each ``[lo, hi]`` (arrays)."""
    s = np.linspace(0.0, 1.0, k)
    q = np.asarray(curve.point((lo[:, None] + (hi - lo)[:, None] * s).reshape(-1)), np.float64)
    d = np.diff(q.reshape(len(lo), k, 2), axis=1)
    return np.hypot(d[..., 0], d[..., 1]).sum(1)
