"""Edge keys: one int64 per edge of a mesh with ``n`` points, for sorting and matching edges.

A directed edge a -> b is ``a * n + b`` (:func:`edge_keys`); a triangle's sides run
counter-clockwise, so each interior edge appears once in each direction and a curve edge's
two directions find the triangles on its two sides (:func:`triangles_on_sides`). An undirected
edge is ``min * n + max`` (:func:`undirected_keys`).

Examples
--------
>>> import numpy as np
>>> tri = np.array([[0, 1, 2], [0, 2, 3]])
>>> triangles_on_sides(tri, 4, np.array([0, 2, 1]), np.array([2, 0, 0])).tolist()
[1, 0, -1]
"""

import numpy as np


def edge_keys(a, b, n):
    """Keys ``a * n + b`` of the directed edges a -> b (int64 arrays of one shape)."""
    return np.asarray(a, np.int64) * n + np.asarray(b, np.int64)


def undirected_keys(a, b, n):
    """Keys of the undirected edges {a, b}: the directed key of min(a, b) -> max(a, b)."""
    return edge_keys(np.minimum(a, b), np.maximum(a, b), n)


def side_keys(tri, n, first=0):
    """Keys of the triangles' sides, ``(3 m,)``: side ``i`` of triangle ``t`` is
    ``tri[t, i] -> tri[t, i + 1]`` (mod 3), at ``3 m`` slots ``i' m + t`` for ``i = first + i'``
    (first=0: the sides 0-1, 1-2, 2-0; first=1: the side opposite vertex 0 first)."""
    tri = np.asarray(tri)
    return np.concatenate([edge_keys(tri[:, (i + first) % 3], tri[:, (i + first + 1) % 3], n)
                           for i in range(3)])


def triangles_on_sides(tri, n, a, b):
    """For each directed edge a[k] -> b[k], the triangle with it as a side, or -1 if none (the
    first in sorted order if the mesh repeats a directed edge)."""
    tri = np.asarray(tri)
    key = side_keys(tri, n)
    order = np.argsort(key)
    key, owner = key[order], np.tile(np.arange(len(tri)), 3)[order]
    k = edge_keys(a, b, n)
    if not len(key):
        return np.full(k.shape, -1, np.int64)
    i = np.minimum(np.searchsorted(key, k), len(key) - 1)
    return np.where(key[i] == k, owner[i], -1)


__all__ = ["edge_keys", "side_keys", "triangles_on_sides", "undirected_keys"]
