"""Spatial insertion order: BRIO rounds (Amenta, Choi and Rote), Hilbert order within a round.

A point goes to round ``r`` with probability about ``2**-(r+1)`` (the trailing zeros of a hashed
index), rounds are inserted from the sparsest to the densest, and within a round along a Hilbert
curve over a grid on the bounding square with about one point per cell (at most ``2**16`` cells
per axis). The sort is an LSD radix sort of (round, Hilbert index, point index) packed in one
int64, so ordering costs a few linear passes.
"""

import numpy as np
from .._jit import njit

_MAX_BITS = 16  # finest Hilbert grid: 2**16 cells per axis
_CHUNK = 4  # grid bits consumed per table lookup


def _hilbert_tables(chunk):
    """Tables of the Hilbert curve, ``chunk`` levels per lookup.

    At each level the curve reads one bit of x and y, after the transformation accumulated so far
    (a state: bit 0 swap x and y, bit 1 complement both; they commute, so composing is XOR). The
    quadrant gives two index bits ``(3 rx) ^ ry``; the lower-left quadrant swaps, the lower-right
    swaps and complements. Entry ``state << 2*chunk | cx << chunk | cy`` holds
    ``digits << 2 | next_state``.
    """
    size = 1 << chunk
    table = np.empty(4 * size * size, dtype=np.int64)
    for state in range(4):
        for cx in range(size):
            for cy in range(size):
                s = state
                digits = 0
                for level in range(chunk - 1, -1, -1):
                    bx = (cx >> level) & 1
                    by = (cy >> level) & 1
                    if s & 1:
                        bx, by = by, bx
                    if s & 2:
                        bx, by = 1 - bx, 1 - by
                    digits = (digits << 2) | ((3 * bx) ^ by)
                    if by == 0:
                        s ^= 3 if bx == 1 else 1
                table[(state << (2 * chunk)) | (cx << chunk) | cy] = (digits << 2) | s
    return table


_TABLE = _hilbert_tables(_CHUNK)


@njit(cache=True)
def _hilbert_d(ix, iy, bits):
    """Distance of cell (ix, iy) along the Hilbert curve over a ``2**bits`` grid (``bits % 4 == 0``)."""
    d = 0
    state = 0
    mask = (1 << _CHUNK) - 1
    for shift in range(bits - _CHUNK, -1, -_CHUNK):
        e = _TABLE[(state << (2 * _CHUNK)) | (((ix >> shift) & mask) << _CHUNK) | ((iy >> shift) & mask)]
        d = (d << (2 * _CHUNK)) | (e >> 2)
        state = e & 3
    return d


def grid_bits(n):
    """Hilbert grid bits per axis for ``n`` points: about one point per cell, a multiple of 4."""
    bits = _CHUNK
    while bits < _MAX_BITS and (1 << (2 * bits)) < 4 * n:
        bits += _CHUNK
    return bits


@njit(cache=True)
def hilbert_keys(xy, bits):
    """Hilbert index (int64) of each point of ``xy (n, 2)`` on a ``2**bits`` grid over its bounding square."""
    n = xy.shape[0]
    xmin = xy[0, 0]
    xmax = xmin
    ymin = xy[0, 1]
    ymax = ymin
    for i in range(n):
        xmin = min(xmin, xy[i, 0])
        xmax = max(xmax, xy[i, 0])
        ymin = min(ymin, xy[i, 1])
        ymax = max(ymax, xy[i, 1])
    side = max(xmax - xmin, ymax - ymin)
    top = (1 << bits) - 1
    scale = top / side if side > 0 else 0.0
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        ix = min(top, max(0, np.int64((xy[i, 0] - xmin) * scale)))
        iy = min(top, max(0, np.int64((xy[i, 1] - ymin) * scale)))
        keys[i] = _hilbert_d(ix, iy, bits)
    return keys


@njit(cache=True)
def _splitmix(i):
    z = np.uint64(i) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(0x632BE59BD9B4E019)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def radix_sort(a, lo, hi):
    """``a`` (non-negative int64) sorted by bits ``[lo, hi)`` only: stable LSD radix sort, a new array."""
    n = a.shape[0]
    npass = max(1, (hi - lo + 10) // 11)
    radix = (hi - lo + npass - 1) // npass  # <= 11 bits: the buckets stay in cache
    nb = 1 << radix
    cur = a.copy()
    tmp = np.empty(n, dtype=np.int64)
    count = np.empty(nb, dtype=np.int64)
    for shift in range(lo, lo + npass * radix, radix):
        count[:] = 0
        for i in range(n):
            count[(cur[i] >> shift) & (nb - 1)] += 1
        total = 0
        for b in range(nb):
            c = count[b]
            count[b] = total
            total += c
        for i in range(n):
            x = cur[i]
            b = (x >> shift) & (nb - 1)
            p = count[b]
            count[b] = p + 1
            tmp[p] = x
        cur, tmp = tmp, cur
    return cur


@njit(cache=True)
def brio_order(xy, bits, min_round):
    """Insertion order (a permutation, int64) of the points ``xy (n, 2)``: BRIO rounds, Hilbert in each.

    ``bits`` is the Hilbert grid resolution (:func:`grid_bits`); the first (sparsest) round holds
    about ``min_round`` points, and ``min_round >= n`` gives a plain Hilbert order. Deterministic
    (a point's round comes from a hash of its index).
    """
    n = xy.shape[0]
    nr = 0
    while (n >> (nr + 1)) >= min_round:
        nr += 1
    rbits = 0
    while (nr >> rbits) > 0:
        rbits += 1
    ibits = 1
    while (1 << ibits) < n:
        ibits += 1
    while bits > _CHUNK and 2 * bits + rbits + ibits > 62:  # round, cell and index in one int64
        bits -= _CHUNK
    keys = hilbert_keys(xy, bits)
    if nr > 0:
        for i in range(n):
            z = _splitmix(i)
            r = 0
            while r < nr and (z & np.uint64(1)) == np.uint64(0):
                z >>= np.uint64(1)
                r += 1
            keys[i] |= np.int64(nr - r) << (2 * bits)
    kbits = 2 * bits + rbits
    packed = np.empty(n, dtype=np.int64)
    for i in range(n):
        packed[i] = (keys[i] << ibits) | i
    packed = radix_sort(packed, ibits, ibits + kbits)
    order = np.empty(n, dtype=np.int64)
    low = (np.int64(1) << ibits) - 1
    for i in range(n):
        order[i] = packed[i] & low
    return order


@njit(cache=True)
def gather_rows(xy, order):
    """``xy[order]`` as a new C-contiguous ``(n, 2)`` array."""
    out = np.empty((order.shape[0], 2), dtype=xy.dtype)
    for i in range(order.shape[0]):
        out[i, 0] = xy[order[i], 0]
        out[i, 1] = xy[order[i], 1]
    return out
