"""Numba kernels: a guaranteed upper bound on the total variation of a packed NURBS, and
its one-sided tangent directions, both from the Bezier control vectors of its hodograph.

Total variation (paper, Definition 4) is the angle swept by the tangent direction. For a
rational curve P = A / W (A = (wx, wy) the homogeneous part) the tangent is parallel to the
piecewise polynomial hodograph

    H(t) = A'(t) W(t) - A(t) W'(t)        (degree 2p - 1 on each knot span).

By Crofton's formula, the angle swept by H equals the integral over line directions phi in
[0, pi) of the number of sign changes of cross(e_phi, H(t)). Bernstein (and B-spline) bases
are variation diminishing, so that count is at most the number of sign changes of
cross(e_phi, H_k) over the control vectors H_k; integrated over phi this is the sum of the
unsigned angles between consecutive (non-zero) control vectors. Concatenating the Bezier
control vectors of H on each span of [ta, tb] also counts any tangent jump at a knot (a C0
knot, or a knot where the derivative vanishes). A cusp inside a piece (H = 0 as H changes
sign) turns the control vectors by pi or more, as it should.

Removable roots: where H vanishes at an end of a piece (a repeated end pole; a cut at a knot
where the derivative vanishes), H = (t - a)^r G with G(a) != 0, and G's control vectors are
H_r, H_(r+1), ... times positive factors. So the vanishing vectors at either end of a span's
sequence are dropped: the direction of H on the open piece is G's, whose limit at the end is
the first non-vanishing derivative's direction (``nurbs_end_tangent``); no pi is added.

Rounding: poles are taken relative to the span's first pole (translation does not change
tangent directions), and a control vector of H below the rounding level of its span
(``_NOISE`` ulps of |A| |W|) has no reliable direction. At either end of a span's sequence
it counts as a removable root (any turn it stands for is within rounding of the end point);
between reliable vectors it adds 2 pi (the angles to both neighbours, at most pi each), and
a piece with no reliable vector adds 2 pi per vector, so a piece too short to resolve in
floating point is never reported as straight. A sliver of a knot span (a cut an ulp from a
knot) is measured over a wider piece of the same span that contains it (``_SLIVER``): a
superset, so still an upper bound. Every reliable vector adds its own angle uncertainty,
2 noise / |H_i|, to the bound.
"""

import math

import numpy as np
from .._jit import njit

from ._eval import _find_span, _find_span_left

_NOISE = 64 * 2.220446049250313e-16

#: A piece of a knot span narrower than this fraction of the span is measured over this much
#: of the span instead (a superset: still an upper bound).
_SLIVER = 1e-6


@njit(cache=True)
def _blossom(data, o, k, a, b, m, work):
    """Homogeneous blossom of span ``k`` at (a, ..., a, b, ..., b) with ``m`` copies of b.

    Coordinates are relative to pole ``k - p``.
    """
    p = int(data[o])
    nk = int(data[o + 2])
    ko = o + 3
    pb = ko + nk
    rx = data[pb + 3 * (k - p)]
    ry = data[pb + 3 * (k - p) + 1]
    for j in range(p + 1):
        i = pb + 3 * (k - p + j)
        w = data[i + 2]
        work[3 * j] = (data[i] - rx) * w
        work[3 * j + 1] = (data[i + 1] - ry) * w
        work[3 * j + 2] = w
    for r in range(1, p + 1):
        s = b if r <= m else a
        for j in range(p, r - 1, -1):
            i = k - p + j
            left = data[ko + i]
            alpha = (s - left) / (data[ko + i + p + 1 - r] - left)
            for c in range(3):
                work[3 * j + c] = (1.0 - alpha) * work[3 * j - 3 + c] + alpha * work[3 * j + c]
    return work[3 * p], work[3 * p + 1], work[3 * p + 2]


@njit(cache=True)
def _binomials(m):
    """Row ``m`` of Pascal's triangle as floats."""
    out = np.ones(m + 1)
    for i in range(1, m + 1):
        out[i] = out[i - 1] * (m - i + 1) / i
    return out


@njit(cache=True)
def _span_hodograph(data, o, k, a, b, work, q, h, c_d, c_p, c_h):
    """Bezier control vectors ``h (2p, 2)`` of the hodograph H = A'W - AW' of the polynomial
    piece of span ``k`` on [a, b] (any a < b: the piece's polynomial, extended if need be),
    poles relative to the span's first pole; returns the rounding level of the vectors.

    ``work``, ``q`` and the binomial rows ``c_d`` (p - 1), ``c_p`` (p), ``c_h`` (2p - 1) are
    the caller's scratch.
    """
    p = int(data[o])
    for m in range(p + 1):
        x, y, w = _blossom(data, o, k, a, b, m, work)
        q[m, 0] = x
        q[m, 1] = y
        q[m, 2] = w
    h[:, :] = 0.0
    qmax = 0.0
    wmax = 0.0
    for m in range(p + 1):
        qmax = max(qmax, abs(q[m, 0]), abs(q[m, 1]))
        wmax = max(wmax, q[m, 2])
    for i in range(p):
        dx = q[i + 1, 0] - q[i, 0]
        dy = q[i + 1, 1] - q[i, 1]
        dw = q[i + 1, 2] - q[i, 2]
        for j in range(p + 1):
            c = c_d[i] * c_p[j] / c_h[i + j]
            h[i + j, 0] += c * (dx * q[j, 2] - q[j, 0] * dw)
            h[i + j, 1] += c * (dy * q[j, 2] - q[j, 1] * dw)
    return _NOISE * qmax * wmax


@njit(cache=True)
def _reliable(h, i, noise):
    """Whether hodograph control vector ``h[i]`` stands above the rounding level."""
    return math.hypot(h[i, 0], h[i, 1]) > 2.0 * noise


@njit(cache=True)
def nurbs_tv_bound(data, o, ta, tb):
    """Upper bound on the total variation of the NURBS record ``data[o:]`` over [ta, tb]."""
    p = int(data[o])
    n = int(data[o + 1])
    ko = o + 3
    work = np.empty(3 * (p + 1))
    q = np.empty((p + 1, 3))
    h = np.empty((2 * p, 2))
    c_d = _binomials(p - 1)
    c_p = _binomials(p)
    c_h = _binomials(2 * p - 1)
    total = 0.0
    have_prev = False
    px = 0.0
    py = 0.0
    for k in range(p, n):
        u0 = data[ko + k]
        u1 = data[ko + k + 1]
        a = max(ta, u0)
        b = min(tb, u1)
        if not (u1 > u0 and b > a):
            continue
        if b - a < _SLIVER * (u1 - u0):
            # a sliver of the span (a cut a few ulps from a knot): its hodograph is all
            # rounding and would count 2 pi per vector. The variation over a wider piece of
            # the same span, which contains it, is a bound as good and can be measured.
            if a > u0:
                a = max(u0, b - _SLIVER * (u1 - u0))
            else:
                b = min(u1, a + _SLIVER * (u1 - u0))
        noise = _span_hodograph(data, o, k, a, b, work, q, h, c_d, c_p, c_h)
        first = 0
        while first < 2 * p and not _reliable(h, first, noise):
            first += 1
        if first == 2 * p:  # no direction survives rounding anywhere on the piece
            total += 2.0 * math.pi * 2 * p
            continue
        last = 2 * p - 1
        while not _reliable(h, last, noise):
            last -= 1
        # vectors before `first` and after `last` are a root of H at an end of the piece
        # (a repeated pole, a cut at a cusp): divided out, they leave the directions alone
        for i in range(first, last + 1):
            hx = h[i, 0]
            hy = h[i, 1]
            hn = math.hypot(hx, hy)
            if hn <= 2.0 * noise:
                total += 2.0 * math.pi  # direction lost: the angles to both neighbours
                continue
            total += 2.0 * noise / hn  # rounding margin: the angle uncertainty of H_i
            if have_prev:
                total += math.atan2(abs(px * hy - py * hx), px * hx + py * hy)
            px = hx
            py = hy
            have_prev = True
    return total


@njit(cache=True)
def nurbs_end_tangent(data, o, t, left):
    """Unit tangent direction (dx, dy) of the NURBS record ``data[o:]`` at ``t``, one-sided:
    the limit of P'/|P'| as s -> t+ (s -> t- if ``left``), in the direction of increasing t.

    It is the direction of the hodograph's first Bezier control vector on [t, t + w] (its last
    on [t - w, t]), w the width of the span: H = (s - t)^r G with G(t) != 0 at a root of
    multiplicity r (a repeated pole), and G's control vectors are H_r, H_(r+1), ... times
    positive factors, so the first vector above the rounding level gives the limit, the
    first non-vanishing derivative's direction. (nan, nan) when no vector survives rounding
    (the span is a point).
    """
    p = int(data[o])
    n = int(data[o + 1])
    ko = o + 3
    lo = data[ko + p]
    hi = data[ko + n]
    if t < lo:
        t = lo
    elif t > hi:
        t = hi
    if left:
        k = _find_span_left(data, ko, n, p, t)
    else:
        k = _find_span(data, ko, n, p, t)
    w = data[ko + k + 1] - data[ko + k]
    work = np.empty(3 * (p + 1))
    q = np.empty((p + 1, 3))
    h = np.empty((2 * p, 2))
    if left:
        noise = _span_hodograph(data, o, k, t - w, t, work, q, h, _binomials(p - 1), _binomials(p),
                                _binomials(2 * p - 1))
    else:
        noise = _span_hodograph(data, o, k, t, t + w, work, q, h, _binomials(p - 1), _binomials(p),
                                _binomials(2 * p - 1))
    for j in range(2 * p):
        i = 2 * p - 1 - j if left else j
        if _reliable(h, i, noise):
            hn = math.hypot(h[i, 0], h[i, 1])
            return h[i, 0] / hn, h[i, 1] / hn
    return math.nan, math.nan
