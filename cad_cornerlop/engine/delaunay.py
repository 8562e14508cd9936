"""Delaunay triangulation of a point set: the public :func:`delaunay` and the batch :func:`build`."""

import numpy as np
from .._jit import njit

from ..errors import InputError
from ._insert import build_flips
from ._order import brio_order, gather_rows, grid_bits
from ._predicates import orient2d

BRIO_FIRST_ROUND = 4096  # points in the first (sparsest) BRIO round; >= n: one Hilbert round


@njit(cache=True)
def _first_off_line(xy, a, b):
    """Index of the first point not on the line through points a and b (exact), or -1."""
    ax, ay, bx, by = xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1]
    for i in range(xy.shape[0]):
        if orient2d(ax, ay, bx, by, xy[i, 0], xy[i, 1]) != 0:
            return i
    return -1


def _as_points(points):
    """Validate ``points`` and return them as a C-contiguous ``(n, 2) float64`` array."""
    try:
        xy = np.ascontiguousarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"points must be an (n, 2) array of numbers: {exc}") from None
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise InputError(f"points must have shape (n, 2), got {xy.shape}")
    if not np.isfinite(xy).all():
        bad = ~np.isfinite(xy).all(axis=1)
        i = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"points must be finite: point {i} is {tuple(map(float, xy[i]))} ({bad.sum()} bad)"
        )
    return xy


def _first_triangle(xy):
    """Three point indices spanning a non-degenerate triangle, or :class:`InputError`."""
    n = xy.shape[0]
    if n < 3:
        raise InputError(f"need at least 3 distinct points, got {n} points")
    head = xy[: min(n, 64)]  # usually enough to find the second distinct point cheaply
    differs = np.flatnonzero((head != xy[0]).any(axis=1))
    if differs.size == 0:
        differs = np.flatnonzero((xy != xy[0]).any(axis=1))
    if differs.size == 0:
        raise InputError(f"need at least 3 distinct points, got 1 distinct point in {n}")
    b = int(differs[0])
    c = int(_first_off_line(xy, 0, b))
    if c < 0:
        if ((xy == xy[0]).all(axis=1) | (xy == xy[b]).all(axis=1)).all():
            raise InputError(f"need at least 3 distinct points, got 2 distinct points in {n}")
        pa, pb = tuple(map(float, xy[0])), tuple(map(float, xy[b]))
        raise InputError(
            f"all {n} points are collinear (on the line through point 0 {pa} and point {b} {pb}):"
            " no triangle exists"
        )
    return 0, b, c


def _triangulate(xy, brio_first_round, wide=False):
    """Build in spatial order; the state comes back in sorted ids, int32 when that fits (and
    not ``wide``: the refinement's kernels are int64, and an int32 build would compile the
    walk, the cavity and the topology a second time on its first mesh)."""
    a, b, c = _first_triangle(xy)
    n = xy.shape[0]
    order = brio_order(xy, grid_bits(n), brio_first_round)
    xs = gather_rows(xy, order)
    ia, ib, ic = (int(np.flatnonzero(order == i)[0]) for i in (a, b, c))
    cap = 2 * n + 4
    idt = np.int32 if cap < 2**31 - 1 and not wide else np.int64
    tri = np.empty((cap, 3), dtype=idt)
    nbr = np.empty((cap, 3), dtype=idt)
    vtri = np.empty(n, dtype=idt)
    same = np.empty(n, dtype=idt)
    nt = build_flips(xs, np.arange(n), ia, ib, ic, tri, nbr, vtri, same)
    if (same == -2).any():  # pragma: no cover - location cannot fail on a valid state
        raise RuntimeError("internal error: point location failed during Delaunay construction")
    return order, tri, nbr, vtri, nt, same


def build(points, *, brio_first_round=BRIO_FIRST_ROUND):
    """Delaunay triangulation state of ``points`` in engine form (ghost triangles included).

    Parameters
    ----------
    points : (n, 2) array_like of float
        The vertices; duplicates are allowed and are not inserted.
    brio_first_round : int
        Size of the first (sparsest) BRIO round; ``>= n`` gives a single Hilbert-ordered round.

    Returns
    -------
    tri, nbr : (nt, 3) int64
        Triangles (vertex ids into ``points``, ``-1`` the ghost vertex) and their neighbours,
        ``nt = 2 k - 2`` for ``k`` distinct points (grow them with ``grow_tri`` before inserting).
    vtri : (n,) int64
        One triangle of each vertex, ``-1`` for a duplicate.
    nt : int
        Number of triangles, ghosts included.
    same : (n,) int64
        ``-1`` for each inserted point, else the index of the inserted point it coincides with.

    Raises
    ------
    InputError
        Not an ``(n, 2)`` array, non-finite values, fewer than 3 distinct points, all collinear.
    """
    xy = _as_points(points)
    order, tri, nbr, vtri_s, nt, same_s = _triangulate(xy, brio_first_round, wide=True)
    relabel = np.append(order, -1)  # sorted id -> original id; index -1 keeps the ghost at -1
    tri = relabel[tri[:nt]]
    nbr = nbr[:nt].astype(np.int64)
    vtri = np.empty(xy.shape[0], dtype=np.int64)
    vtri[order] = vtri_s
    same = np.empty(xy.shape[0], dtype=np.int64)
    same[order] = relabel[same_s]
    return tri, nbr, vtri, nt, same


def delaunay(points, *, return_index=False):
    """Delaunay triangulation of a set of points, with exact predicates.

    Duplicated points are merged; on cocircular points (a regular grid) any one of the valid
    Delaunay triangulations is returned.

    Parameters
    ----------
    points : (n, 2) array_like of float
        The points.
    return_index : bool, optional
        Also return, for each input point, the index of its first copy.

    Returns
    -------
    triangles : (m, 3) int64
        Counter-clockwise triangles, indices into ``points`` (a duplicate's first copy);
        ``m = 2 k - 2 - h`` for ``k`` distinct points of which ``h`` lie on the hull boundary.
    index : (n,) int64
        Only with ``return_index``: ``points[index[i]] == points[i]`` and ``index[i] <= i``.

    Raises
    ------
    InputError
        If ``points`` is not ``(n, 2)``, has non-finite values, fewer than 3 distinct points,
        or all points are collinear.

    Examples
    --------
    >>> import numpy as np
    >>> from cad_cornerlop import delaunay
    >>> delaunay(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])).shape
    (2, 3)
    >>> delaunay([[0, 0], [1, 0], [0, 1], [0, 0]], return_index=True)[1]
    array([0, 1, 2, 0])
    """
    xy = _as_points(points)
    order, tri, _nbr, _vtri, nt, same = _triangulate(xy, BRIO_FIRST_ROUND)
    triangles, index = _real_triangles(tri, nt, order, same)
    if return_index:
        return triangles, index
    return triangles


@njit(cache=True)
def _real_triangles(tri, nt, order, same_sorted):
    """The real triangles among ``tri[:nt]`` (sorted ids) in original ids, and the first copies.

    Returns ``(triangles (m, 3) int64, index (n,) int64)`` where ``index[i]`` is the smallest
    original index of a point equal to point ``i``; triangles use those first copies.
    """
    n = order.shape[0]
    index = np.arange(n)  # original id -> first copy; first the inserted representative's own id
    for k in range(n):
        r = same_sorted[k]
        if r >= 0:
            rep = order[r]
            i = order[k]
            if i < index[rep]:
                index[rep] = i
    for k in range(n):
        r = same_sorted[k]
        if r >= 0:
            index[order[k]] = index[order[r]]
    m = 0
    for t in range(nt):
        if tri[t, 0] >= 0 and tri[t, 1] >= 0 and tri[t, 2] >= 0:
            m += 1
    out = np.empty((m, 3), dtype=np.int64)
    j = 0
    for t in range(nt):
        if tri[t, 0] >= 0 and tri[t, 1] >= 0 and tri[t, 2] >= 0:
            for i in range(3):
                out[j, i] = index[order[tri[t, i]]]
            j += 1
    return out, index
