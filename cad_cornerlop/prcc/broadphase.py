"""Broad phase of the PRCC validation: which axis-aligned boxes overlap, on a uniform grid.

The validation's chord boxes number ~160 per full circle (a million for 6,400 holes); shapely's
STRtree wants a polygon per box, which costs more than the whole refinement. Here the boxes
are plain arrays ``lo, hi (m, 2) float64``, hashed into the cells of a grid they cover; each
overlapping pair is reported by one cell only, the one holding the lower-left corner of the
two boxes' intersection (it lies in both boxes, so both are in that cell)::

        +---------+
        |    a  +-+-------+
        |       |#|       |     # = a ∩ b; its lower-left corner * picks the cell
        +-------*-+   b   |
                +---------+

Overlap is closed (touching boxes overlap), as GEOS's envelope test. A box's cells come from
``floor((x - x0) / h)``, monotone in x, so every point of a box lies in one of its cells.
"""

import numpy as np
from .._jit import njit


@njit(cache=True)
def _cell(x, x0, h, n):
    """Cell ``floor((x - x0) / h)`` clamped to [0, n - 1] (monotone in x)."""
    q = (x - x0) / h
    if not q >= 0.0:
        return 0
    if q >= n:
        return n - 1
    return int(q)


@njit(cache=True)
def _grid(lo, hi, x0, y0, h, nx, ny):
    """Cells of each box as CSR: ``start (nx*ny+1,)``, ``box (E,)`` in increasing box order."""
    m = lo.shape[0]
    count = np.zeros(nx * ny + 1, np.int64)
    for b in range(m):
        i0, i1 = _cell(lo[b, 0], x0, h, nx), _cell(hi[b, 0], x0, h, nx)
        j0, j1 = _cell(lo[b, 1], y0, h, ny), _cell(hi[b, 1], y0, h, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                count[j * nx + i + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    box = np.empty(start[-1], np.int64)
    for b in range(m):
        i0, i1 = _cell(lo[b, 0], x0, h, nx), _cell(hi[b, 0], x0, h, nx)
        j0, j1 = _cell(lo[b, 1], y0, h, ny), _cell(hi[b, 1], y0, h, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                box[fill[j * nx + i]] = b
                fill[j * nx + i] += 1
    return start, box


@njit(cache=True, inline="always")
def _append(out, k, a, b):
    """``out`` with row k set to (a, b): ``out (cap, 2) int64`` itself, or a copy of twice the
    rows when it is full."""
    if k == out.shape[0]:
        grown = np.empty((2 * k, 2), np.int64)
        grown[:k] = out
        out = grown
    out[k, 0] = a
    out[k, 1] = b
    return out


@njit(cache=True)
def _pairs(lo, hi, x0, y0, h, nx, ny, start, box):
    out = np.empty((max(16, 4 * lo.shape[0]), 2), np.int64)
    k = 0
    for c in range(nx * ny):
        ci, cj = c % nx, c // nx
        for p in range(start[c], start[c + 1]):
            a = box[p]
            for q in range(p + 1, start[c + 1]):
                b = box[q]
                if (lo[b, 0] > hi[a, 0] or hi[b, 0] < lo[a, 0] or lo[b, 1] > hi[a, 1]
                        or hi[b, 1] < lo[a, 1]):
                    continue
                if (_cell(max(lo[a, 0], lo[b, 0]), x0, h, nx) != ci
                        or _cell(max(lo[a, 1], lo[b, 1]), y0, h, ny) != cj):
                    continue  # another cell reports this pair
                out = _append(out, k, a, b)
                k += 1
    return out[:k]


@njit(cache=True)
def _points_in(px, lo, hi, x0, y0, h, nx, ny, start, box):
    out = np.empty((max(16, 2 * px.shape[0]), 2), np.int64)
    k = 0
    for p in range(px.shape[0]):
        x, y = px[p, 0], px[p, 1]
        c = _cell(y, y0, h, ny) * nx + _cell(x, x0, h, nx)
        for q in range(start[c], start[c + 1]):
            b = box[q]
            if lo[b, 0] <= x <= hi[b, 0] and lo[b, 1] <= y <= hi[b, 1]:
                out = _append(out, k, p, b)
                k += 1
    return out[:k]


class BoxGrid:
    """The boxes ``[lo[i], hi[i]]`` (finite, ``lo <= hi``) hashed into about one grid cell each.

    ``pairs()``: every overlapping pair ``(i, j)``, ``i < j``, sorted; ``containing(xy)``: every
    ``(point, box)`` with the point in the closed box, sorted.
    """

    def __init__(self, lo, hi):
        self.lo = np.ascontiguousarray(lo, dtype=np.float64).reshape(-1, 2)
        self.hi = np.ascontiguousarray(hi, dtype=np.float64).reshape(-1, 2)
        m = len(self.lo)
        if m:
            self.x0, self.y0 = self.lo[:, 0].min(), self.lo[:, 1].min()  # by column: faster
            w, hgt = np.array([self.hi[:, 0].max(), self.hi[:, 1].max()]) - (self.x0, self.y0)
            ext = np.max(self.hi - self.lo, axis=1)
            h = max(np.sqrt(w * hgt / m), float(np.median(ext)), 1e-300)
            self.h = float(h) if np.isfinite(h) else 1.0
        else:
            self.x0 = self.y0 = 0.0
            w = hgt = 0.0
            self.h = 1.0
        self.nx = int(min(w / self.h, 4 * m + 16)) + 1
        self.ny = int(min(hgt / self.h, (4 * m + 16) // self.nx)) + 1
        self.start, self.box = _grid(self.lo, self.hi, self.x0, self.y0, self.h, self.nx, self.ny)

    def pairs(self):
        p = _pairs(self.lo, self.hi, self.x0, self.y0, self.h, self.nx, self.ny, self.start, self.box)
        return _sorted(p)

    def containing(self, xy):
        xy = np.ascontiguousarray(xy, dtype=np.float64).reshape(-1, 2)
        p = _points_in(xy, self.lo, self.hi, self.x0, self.y0, self.h, self.nx, self.ny, self.start, self.box)
        return _sorted(p)


def _sorted(p):
    o = np.lexsort((p[:, 1], p[:, 0]))
    return p[o, 0], p[o, 1]
