"""Exact geometric predicates: ``orient2d``, ``incircle``, ``indiametral``.

Each predicate returns a float whose **sign is the exact sign** of its determinant for any finite
double input (no perturbation, no assumption on magnitudes). Only the sign is promised: the
magnitude roughly approximates the determinant when it comes from stage 1 or the unscaled stage 2,
and is 1.0 otherwise. Non-finite input gives NaN.

Stages (after Shewchuk, "Adaptive precision floating-point arithmetic and fast robust geometric
predicates", 1997; cited below as [S97]):

1. **Filter** (a handful of flops, inlined into jitted callers; LLVM does this for orient2d and
   indiametral, ``inline="always"`` does it for incircle): the determinant in
   floating point against [S97]'s a-priori bound (``ccwerrboundA``, ``iccerrboundA``), widened by
   ``1 + 2**-30``. [S97] ignores underflow; here the bound is ``max(A * permanent, 2**-1000 * L)``
   (``L = 1`` for the degree-2 predicates, ``1 + alift + blift + clift`` for incircle). An underflowed
   product has absolute error below ``2**-1075``; the lift factors bound what multiplies it, so this
   floor keeps all underflow error below ``2**-70 |det|``. Overflow gives inf or NaN, and both fail
   the strict test ``abs(det) > errbound``, so those cases fall through to the exact stage. The
   test is written as one comparison of ``abs(det)``: ``det > e or -det > e`` is a branch on the
   sign, which mispredicts half the time on random input and cost 4x in a loop.
2. **Expansion arithmetic** (``_*_expansion``): the translated differences as exact two-component
   expansions (``two_diff``), then ``two_product`` (Veltkamp/Dekker split), ``scale_expansion`` and
   ``fast_expansion_sum`` with zero elimination ([S97] section 2). These are exact as long as no
   intermediate value overflows and none needs bits below ``2**-1074``. Every value is an integer
   multiple of ``2**(k*g)`` (``2**g`` = lowest set bit of any input, ``k`` = its degree), so the
   condition holds when every nonzero input lies in ``[2**-200, 2**200]`` (incircle, degree 4) or
   ``[2**-450, 2**450]`` (degree 2). The margins are worked out next to ``_W4`` / ``_W2``. Inputs
   outside that window are multiplied by a power of two ``2**s`` (exact, and the sign is unchanged
   because the determinants are homogeneous) so that the lowest set bit lands at the bottom of the
   window. That works whenever the bit span ``h - g`` of the inputs fits in the window.
   When the differences are exact doubles (grids, integers: the usual exact degeneracies), two
   shortcuts avoid building expansions. ``_difference_of_products`` uses monotone rounding.
   ``_incircle_if_exact`` evaluates in floating point and checks that every error term is zero.
3. **Fixed-point integers** (``_bigint_sign``), used only when the span does not fit (say 1e-300
   next to 1e300 in one call). Each coordinate is ``m * 2**k`` with an integer ``m < 2**53``. The
   determinant expands into signed monomials of those integers. They are summed exactly in two
   accumulators of 30-bit limbs (positive and negative terms), and the sign comes from comparing
   the two. Slow, but no overflow is possible.

Layout: stage 2, stage 3, the exact-stage dispatch, then the public filters and the vectorised
helpers. Nothing compiles at import: every kernel compiles on its first call (and is cached on
disk); the filters convert their arguments to float first, so a caller passing integers gets the
float64 exact stages, not a second specialisation of them.
"""

import math
from itertools import permutations

import numpy as np
from .._jit import njit

from ..errors import InputError

_EPS = 2.0**-53                     # half an ulp of 1.0: the unit roundoff of binary64
_SPLITTER = 2.0**27 + 1.0           # Veltkamp splitter for 53-bit significands
_SAFETY = 1.0 + 2.0**-30
_CCW_A = (3.0 + 16.0 * _EPS) * _EPS * _SAFETY    # [S97] ccwerrboundA (also indiametral: same shape)
_ICC_A = (10.0 + 96.0 * _EPS) * _EPS * _SAFETY   # [S97] iccerrboundA
_FLOOR = 2.0**-1000                  # underflow floor of the filters (a normal double)

# Expansion-arithmetic windows: (lowest |x|, highest |x|, lowest bit exponent g_min, exponent h_max)
# with h_max such that every input is below 2**h_max.
# Degree 4: bits >= 2**(4 * -252) = 2**-1008 >= 2**-1074. Differences < 2**202, values < 2**812,
#   largest number split is < 2**608, times the splitter < 2**636 (all well below 2**1023).
# Degree 2: bits >= 2**(2 * -502) = 2**-1004. Differences < 2**452, values < 2**906.
_W4 = (2.0**-200, 2.0**200, -252, 201)
_W2 = (2.0**-450, 2.0**450, -502, 451)


# ---------------------------------------------------------------- stage 2: expansions [S97 sec. 2]
# An expansion of length n at offset e of the workspace w is w[e:e+n]: nonoverlapping components
# in increasing magnitude. Its sign is the sign of w[e+n-1]; zero elimination keeps at least one
# component, possibly 0.0. Offsets into one array, not slices: every numba array view costs a
# reference-count round trip, which dominated the exact stage.

@njit(cache=True)
def _fast_two_sum(a, b):            # requires |a| >= |b|
    x = a + b
    return x, b - (x - a)


@njit(cache=True)
def _two_sum(a, b):
    x = a + b
    bvirt = x - a
    avirt = x - bvirt
    return x, (a - avirt) + (b - bvirt)


@njit(cache=True)
def _two_diff(a, b):
    x = a - b
    bvirt = a - x
    avirt = x + bvirt
    return x, (a - avirt) + (bvirt - b)


@njit(cache=True)
def _split(a):
    c = _SPLITTER * a
    hi = c - (c - a)
    return hi, a - hi


@njit(cache=True)
def _two_product_presplit(a, b, bhi, blo):
    x = a * b
    ahi, alo = _split(a)
    err = x - ahi * bhi
    err -= alo * bhi
    err -= ahi * blo
    return x, alo * blo - err


@njit(cache=True)
def _two_product(a, b):
    bhi, blo = _split(b)
    return _two_product_presplit(a, b, bhi, blo)


@njit(cache=True)
def _scale_expansion(w, e, elen, b, h):
    """w[h:] = b * w[e:e+elen] (at most 2*elen components); returns the length."""
    bhi, blo = _split(b)
    q, hh = _two_product_presplit(w[e], b, bhi, blo)
    n = 0
    if hh != 0.0:
        w[h + n] = hh
        n += 1
    for i in range(1, elen):
        p1, p0 = _two_product_presplit(w[e + i], b, bhi, blo)
        s, hh = _two_sum(q, p0)
        if hh != 0.0:
            w[h + n] = hh
            n += 1
        q, hh = _fast_two_sum(p1, s)
        if hh != 0.0:
            w[h + n] = hh
            n += 1
    if q != 0.0 or n == 0:
        w[h + n] = q
        n += 1
    return n


@njit(cache=True)
def _expansion_sum(w, e, elen, f, flen, h):
    """w[h:] = w[e:e+elen] + w[f:f+flen] (fast_expansion_sum_zeroelim); returns the length."""
    i = 0
    j = 0
    enow = w[e]
    fnow = w[f]
    if (fnow > enow) == (fnow > -enow):
        q = enow
        i += 1
    else:
        q = fnow
        j += 1
    n = 0
    first = True
    while i < elen and j < flen:
        enow = w[e + i]
        fnow = w[f + j]
        if (fnow > enow) == (fnow > -enow):
            nxt = enow
            i += 1
        else:
            nxt = fnow
            j += 1
        if first:
            q, hh = _fast_two_sum(nxt, q)
            first = False
        else:
            q, hh = _two_sum(q, nxt)
        if hh != 0.0:
            w[h + n] = hh
            n += 1
    while i < elen:
        q, hh = _two_sum(q, w[e + i])
        i += 1
        if hh != 0.0:
            w[h + n] = hh
            n += 1
    while j < flen:
        q, hh = _two_sum(q, w[f + j])
        j += 1
        if hh != 0.0:
            w[h + n] = hh
            n += 1
    if q != 0.0 or n == 0:
        w[h + n] = q
        n += 1
    return n


@njit(cache=True)
def _times(w, e, elen, bhi, blo, h, t):
    """w[h:] = w[e:e+elen] * (bhi + blo), a two-component factor; scratch w[t:t+4*elen]."""
    if blo == 0.0:
        return _scale_expansion(w, e, elen, bhi, h)
    n1 = _scale_expansion(w, e, elen, bhi, t)
    n2 = _scale_expansion(w, e, elen, blo, t + 2 * elen)
    return _expansion_sum(w, t, n1, t + 2 * elen, n2, h)


@njit(cache=True)
def _pair(w, hi, lo, out):
    """The difference (hi, lo) from _two_diff as an expansion at w[out]; returns its length."""
    if lo == 0.0:
        w[out] = hi
        return 1
    w[out] = lo
    w[out + 1] = hi
    return 2


@njit(cache=True)
def _difference_of_products(p, q, r, s):
    """Exact sign of p*q - r*s (window inputs), without arrays.

    Rounding is monotone, so fl(pq) > fl(rs) implies pq > rs; if they round equal,
    pq - rs equals the difference of the two rounding errors exactly.
    """
    x1, y1 = _two_product(p, q)
    x2, y2 = _two_product(r, s)
    if x1 != x2:
        return x1 - x2
    return y1 - y2


@njit(cache=True)
def _cross(w, out, t, x1, x1t, y1, y1t, x2, x2t, y2, y2t):
    """w[out:] = x1*y1 - x2*y2 (two-component factors, at most 16 terms); scratch w[t:t+28]."""
    n1 = _times(w, t, _pair(w, x1, x1t, t), y1, y1t, t + 4, t + 20)
    n2 = _times(w, t + 2, _pair(w, x2, x2t, t + 2), y2, y2t, t + 12, t + 20)
    for i in range(n2):
        w[t + 12 + i] = -w[t + 12 + i]
    return _expansion_sum(w, t + 4, n1, t + 12, n2, out)


@njit(cache=True)
def _orient2d_expansion(ax, ay, bx, by, cx, cy):
    acx, acxt = _two_diff(ax, cx)
    bcx, bcxt = _two_diff(bx, cx)
    acy, acyt = _two_diff(ay, cy)
    bcy, bcyt = _two_diff(by, cy)
    if acxt == 0.0 and bcxt == 0.0 and acyt == 0.0 and bcyt == 0.0:
        return _difference_of_products(acx, bcy, acy, bcx)
    w = np.empty(44)
    n = _cross(w, np.int64(0), np.int64(16), acx, acxt, bcy, bcyt, acy, acyt, bcx, bcxt)
    return w[n - 1]


@njit(cache=True)
def _indiametral_expansion(ax, ay, bx, by, px, py):
    apx, apxt = _two_diff(ax, px)
    bpx, bpxt = _two_diff(bx, px)
    apy, apyt = _two_diff(ay, py)
    bpy, bpyt = _two_diff(by, py)
    if apxt == 0.0 and bpxt == 0.0 and apyt == 0.0 and bpyt == 0.0:
        return _difference_of_products(apx, bpx, -apy, bpy)
    w = np.empty(44)
    n = _cross(w, np.int64(0), np.int64(16), apx, apxt, bpx, bpxt, -apy, -apyt, bpy, bpyt)
    return w[n - 1]


@njit(cache=True)
def _lifted(w, out, m, mlen, t, x, xt, y, yt):
    """w[out:] = (x² + y²) * w[m:m+mlen] as x*(x*m) + y*(y*m); scratch w[t:t+56*mlen]."""
    k = 4 * mlen                        # bound on the length of x*m for a two-component x
    n = _times(w, m, mlen, x, xt, t, t + 10 * k)
    nx = _times(w, t, n, x, xt, t + k, t + 10 * k)
    n = _times(w, m, mlen, y, yt, t + 5 * k, t + 10 * k)
    ny = _times(w, t + 5 * k, n, y, yt, t + 6 * k, t + 10 * k)
    return _expansion_sum(w, t + k, nx, t + 6 * k, ny, out)


@njit(cache=True)
def _incircle_if_exact(adx, ady, bdx, bdy, cdx, cdy):
    """``(det, exact)``: incircle of exact differences in floating point, and whether every
    operation was exact (all error terms zero), in which case ``det`` is the exact value.

    This settles small-integer and grid-like input (the usual exact degeneracy in meshes)
    without building expansions.
    """
    p, e1 = _two_product(bdx, cdy)
    q, e2 = _two_product(cdx, bdy)
    bc, e3 = _two_diff(p, q)
    p, e4 = _two_product(cdx, ady)
    q, e5 = _two_product(adx, cdy)
    ca, e6 = _two_diff(p, q)
    p, e7 = _two_product(adx, bdy)
    q, e8 = _two_product(bdx, ady)
    ab, e9 = _two_diff(p, q)
    err = abs(e1) + abs(e2) + abs(e3) + abs(e4) + abs(e5) + abs(e6) + abs(e7) + abs(e8) + abs(e9)
    p, e1 = _two_product(adx, adx)
    q, e2 = _two_product(ady, ady)
    alift, e3 = _two_sum(p, q)
    p, e4 = _two_product(bdx, bdx)
    q, e5 = _two_product(bdy, bdy)
    blift, e6 = _two_sum(p, q)
    p, e7 = _two_product(cdx, cdx)
    q, e8 = _two_product(cdy, cdy)
    clift, e9 = _two_sum(p, q)
    err += abs(e1) + abs(e2) + abs(e3) + abs(e4) + abs(e5) + abs(e6) + abs(e7) + abs(e8) + abs(e9)
    p, e1 = _two_product(alift, bc)
    q, e2 = _two_product(blift, ca)
    r, e3 = _two_product(clift, ab)
    p, e4 = _two_sum(p, q)
    det, e5 = _two_sum(p, r)
    err += abs(e1) + abs(e2) + abs(e3) + abs(e4) + abs(e5)
    return det, err == 0.0          # nonzero errors are >= 2**-1074 in the window: no cancellation


@njit(cache=True)
def _incircle_expansion(ax, ay, bx, by, cx, cy, dx, dy):
    adx, adxt = _two_diff(ax, dx)
    bdx, bdxt = _two_diff(bx, dx)
    cdx, cdxt = _two_diff(cx, dx)
    ady, adyt = _two_diff(ay, dy)
    bdy, bdyt = _two_diff(by, dy)
    cdy, cdyt = _two_diff(cy, dy)
    exact = (adxt == 0.0 and bdxt == 0.0 and cdxt == 0.0
             and adyt == 0.0 and bdyt == 0.0 and cdyt == 0.0)
    if exact:
        det, ok = _incircle_if_exact(adx, ady, bdx, bdy, cdx, cdy)
        if ok:
            return det
    nc = 4 if exact else 16             # components of a cross term
    nl = 8 * nc if exact else 32 * nc   # components of a lifted term
    bc, ca, ab = np.int64(0), nc, 2 * nc  # layout of the workspace (np.int64: a literal 0
    #                                     would compile _cross/_lifted once more)
    adet, bdet, cdet = 3 * nc, 3 * nc + nl, 3 * nc + 2 * nl
    abdet = 3 * nc + 3 * nl
    det = abdet + 2 * nl
    t = det + 3 * nl
    w = np.empty(t + 56 * nc + 28)
    nbc = _cross(w, bc, t, bdx, bdxt, cdy, cdyt, cdx, cdxt, bdy, bdyt)
    nca = _cross(w, ca, t, cdx, cdxt, ady, adyt, adx, adxt, cdy, cdyt)
    nab = _cross(w, ab, t, adx, adxt, bdy, bdyt, bdx, bdxt, ady, adyt)
    na = _lifted(w, adet, bc, nbc, t, adx, adxt, ady, adyt)
    nb = _lifted(w, bdet, ca, nca, t, bdx, bdxt, bdy, bdyt)
    nn = _lifted(w, cdet, ab, nab, t, cdx, cdxt, cdy, cdyt)
    n = _expansion_sum(w, adet, na, bdet, nb, abdet)
    n = _expansion_sum(w, abdet, n, cdet, nn, det)
    return w[det + n - 1]


# ---------------------------------------------------------------- stage 3: fixed-point integers

_LIMB = 30
_MASK = (1 << _LIMB) - 1


def _permutation_sign(p):
    sign = 1
    for i in range(len(p)):
        for j in range(i + 1, len(p)):
            if p[i] > p[j]:
                sign = -sign
    return sign


def _monomials():
    """Signed monomials (indices into the coordinate tuple) of the three determinants.

    orient2d = det[[ax ay 1], [bx by 1], [cx cy 1]];
    incircle = det[[ax ay ax²+ay² 1], ..., [dx dy dx²+dy² 1]] (equal to the translated 3x3 form);
    indiametral = (ax-px)(bx-px) + (ay-py)(by-py) written out.
    """
    o_idx, o_sgn = [], []
    for p in permutations(range(3)):
        o_idx.append((2 * p[0], 2 * p[1] + 1))
        o_sgn.append(_permutation_sign(p))
    i_idx, i_sgn = [], []
    for p in permutations(range(4)):
        for lift in (2 * p[2], 2 * p[2] + 1):
            i_idx.append((2 * p[0], 2 * p[1] + 1, lift, lift))
            i_sgn.append(_permutation_sign(p))
    d_idx = [(0, 2), (0, 4), (4, 2), (4, 4), (1, 3), (1, 5), (5, 3), (5, 5)]
    d_sgn = [1, -1, -1, 1, 1, -1, -1, 1]
    as_arrays = [np.array(v, np.int64) for v in (o_idx, o_sgn, i_idx, i_sgn, d_idx, d_sgn)]
    return tuple(as_arrays)


(_ORIENT_MONOMIALS, _ORIENT_SIGNS, _INCIRCLE_MONOMIALS, _INCIRCLE_SIGNS,
 _DIAMETRAL_MONOMIALS, _DIAMETRAL_SIGNS) = _monomials()


@njit(cache=True)
def _mul_limbs(prod, plen, v, tmp):
    """prod[:plen] *= v (0 <= v < 2**60) in 30-bit limbs; returns the new length."""
    v0 = v & _MASK
    v1 = v >> _LIMB
    for i in range(plen + 2):
        tmp[i] = 0
    for i in range(plen):
        t = tmp[i] + prod[i] * v0
        tmp[i] = t & _MASK
        t = tmp[i + 1] + prod[i] * v1 + (t >> _LIMB)
        tmp[i + 1] = t & _MASK
        tmp[i + 2] += t >> _LIMB
    for i in range(plen + 2):
        prod[i] = tmp[i]
    return plen + 2


@njit(cache=True)
def _bigint_sign(coords, monomials, signs):
    """Exact sign (as -1.0, 0.0, 1.0) of sum_j signs[j] * prod_t coords[monomials[j, t]].

    coords[i] = mant[i] * 2**expo[i] exactly; every monomial is an integer times
    2**(deg * kmin), summed in 30-bit limbs (positive and negative parts apart, then compared).
    """
    n = coords.shape[0]
    mant = np.zeros(n, np.int64)
    expo = np.zeros(n, np.int64)
    kmin = 1 << 20
    kmax = -(1 << 20)
    for i in range(n):
        if coords[i] != 0.0:
            f, e = math.frexp(coords[i])
            mant[i] = np.int64(math.ldexp(f, 53))
            expo[i] = e - 53
            kmin = min(kmin, expo[i])
            kmax = max(kmax, expo[i])
    if kmin > kmax:
        return 0.0
    deg = monomials.shape[1]
    nlimbs = (deg * (kmax - kmin)) // _LIMB + 2 * deg + 6
    pos = np.zeros(nlimbs, np.int64)
    neg = np.zeros(nlimbs, np.int64)
    prod = np.zeros(2 * deg + 2, np.int64)
    tmp = np.zeros(2 * deg + 2, np.int64)
    for j in range(monomials.shape[0]):
        sign = signs[j]
        shift = 0
        plen = np.int64(0)  # not a literal: _mul_limbs would be compiled for Literal[int](0) too
        for t in range(deg):
            m = mant[monomials[j, t]]
            if m == 0:
                plen = -1
                break
            if m < 0:
                sign = -sign
                m = -m
            shift += expo[monomials[j, t]] - kmin
            if plen == 0:
                prod[0] = m & _MASK
                prod[1] = m >> _LIMB
                plen = 2
            else:
                plen = _mul_limbs(prod, plen, m, tmp)
        if plen < 0:
            continue
        acc = pos if sign > 0 else neg
        q = shift // _LIMB
        r = shift % _LIMB
        for i in range(plen):
            v = prod[i] << r
            acc[q + i] += v & _MASK
            acc[q + i + 1] += v >> _LIMB
    for acc in (pos, neg):
        carry = 0
        for i in range(nlimbs):
            t = acc[i] + carry
            acc[i] = t & _MASK
            carry = t >> _LIMB
    for i in range(nlimbs - 1, -1, -1):
        if pos[i] != neg[i]:
            return 1.0 if pos[i] > neg[i] else -1.0
    return 0.0


# ---------------------------------------------------------------- exact-stage dispatch

@njit(cache=True)
def _all_finite(coords):
    for x in coords:
        if not math.isfinite(x):
            return False
    return True


@njit(cache=True)
def _in_window(coords, window):
    lo, hi = window[0], window[1]
    for x in coords:
        m = abs(x)
        if m != 0.0 and (m < lo or m > hi):
            return False
    return True


@njit(cache=True)
def _rescale_exponent(coords, window):
    """``(ok, s)``: ``2**s * coords`` fits the window exactly; ok is False if the span is too wide."""
    g = 1 << 20
    h = -(1 << 20)
    for x in coords:
        if x != 0.0:
            f, e = math.frexp(x)
            m = np.int64(math.ldexp(abs(f), 53))
            tz = 0
            while m & 1 == 0:
                m >>= 1
                tz += 1
            g = min(g, e - 53 + tz)
            h = max(h, e)
    if g > h:                       # all zero
        return True, 0
    s = window[2] - g
    return h + s <= window[3], s


@njit(cache=True)
def _sign_as_float(v):
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


# The three exact-stage dispatchers below are one pattern, written once per predicate: NaN for
# non-finite input, stage 2 inside the window, stage 2 on inputs scaled by 2**s, else stage 3.
# A shared one would take the expansion as a function argument over a coordinate tuple of the
# predicate's arity (6, 6, 8); numba compiles such a function anew per argument function, so
# it would still be three compiled copies, behind one more call on the exact path.
@njit(cache=True)
def _orient2d_exact(ax, ay, bx, by, cx, cy):
    coords = (ax, ay, bx, by, cx, cy)
    if not _all_finite(coords):
        return np.nan
    if _in_window(coords, _W2):
        return _orient2d_expansion(ax, ay, bx, by, cx, cy)
    ok, s = _rescale_exponent(coords, _W2)
    if ok:
        return _sign_as_float(_orient2d_expansion(
            math.ldexp(ax, s), math.ldexp(ay, s), math.ldexp(bx, s),
            math.ldexp(by, s), math.ldexp(cx, s), math.ldexp(cy, s)))
    return _bigint_sign(np.array(coords), _ORIENT_MONOMIALS, _ORIENT_SIGNS)


@njit(cache=True)
def _indiametral_exact(ax, ay, bx, by, px, py):
    coords = (ax, ay, bx, by, px, py)
    if not _all_finite(coords):
        return np.nan
    if _in_window(coords, _W2):
        return _indiametral_expansion(ax, ay, bx, by, px, py)
    ok, s = _rescale_exponent(coords, _W2)
    if ok:
        return _sign_as_float(_indiametral_expansion(
            math.ldexp(ax, s), math.ldexp(ay, s), math.ldexp(bx, s),
            math.ldexp(by, s), math.ldexp(px, s), math.ldexp(py, s)))
    return _bigint_sign(np.array(coords), _DIAMETRAL_MONOMIALS, _DIAMETRAL_SIGNS)


@njit(cache=True)
def _incircle_exact(ax, ay, bx, by, cx, cy, dx, dy):
    coords = (ax, ay, bx, by, cx, cy, dx, dy)
    if not _all_finite(coords):
        return np.nan
    if _in_window(coords, _W4):
        return _incircle_expansion(ax, ay, bx, by, cx, cy, dx, dy)
    ok, s = _rescale_exponent(coords, _W4)
    if ok:
        return _sign_as_float(_incircle_expansion(
            math.ldexp(ax, s), math.ldexp(ay, s), math.ldexp(bx, s), math.ldexp(by, s),
            math.ldexp(cx, s), math.ldexp(cy, s), math.ldexp(dx, s), math.ldexp(dy, s)))
    return _bigint_sign(np.array(coords), _INCIRCLE_MONOMIALS, _INCIRCLE_SIGNS)


# ---------------------------------------------------------------- stage 1: filters (public)

@njit(cache=True)
def orient2d(ax, ay, bx, by, cx, cy):
    """Orientation of the triangle a, b, c, with the exact sign.

    Parameters
    ----------
    ax, ay, bx, by, cx, cy : float
        Coordinates of the three points (any finite doubles).

    Returns
    -------
    float
        Positive if a, b, c are counter-clockwise, negative if clockwise, zero if collinear:
        the exact sign of ``(ax-cx)(by-cy) - (ay-cy)(bx-cx)``.

    Examples
    --------
    >>> orient2d(0.0, 0.0, 1.0, 0.0, 0.0, 1.0) > 0
    True
    >>> orient2d(0.1, 0.1, 0.3, 0.3, 0.2, 0.2)   # collinear (in binary, too)
    0.0
    """
    ax, ay, bx, by, cx, cy = float(ax), float(ay), float(bx), float(by), float(cx), float(cy)
    detleft = (ax - cx) * (by - cy)
    detright = (ay - cy) * (bx - cx)
    det = detleft - detright
    errbound = max(_CCW_A * (abs(detleft) + abs(detright)), _FLOOR)
    if abs(det) > errbound:         # one predictable branch; NaN fails it
        return det
    return _orient2d_exact(ax, ay, bx, by, cx, cy)


# inline="always": LLVM declines to inline this filter on its own (orient2d and indiametral it
# does), and inlining saved about 12% per call in a loop. The first line converts a caller's
# integers (free for floats).
@njit(cache=True, inline="always")
def incircle(ax, ay, bx, by, cx, cy, dx, dy):
    """In-circle test of d against the circle through a, b, c, with the exact sign.

    Returns
    -------
    float
        For a counter-clockwise triangle a, b, c: positive if d is strictly inside its
        circumcircle, negative if outside, zero if the four points are cocircular (the sign
        flips for a clockwise triangle). The exact sign of the determinant
        ``| adx ady adx²+ady² ; bdx bdy bdx²+bdy² ; cdx cdy cdx²+cdy² |`` with ``adx = ax - dx`` etc.

    Examples
    --------
    >>> incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.5, 0.5) > 0
    True
    >>> incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0)   # unit square: cocircular
    0.0
    """
    ax, ay, bx, by, cx, cy, dx, dy = (float(ax), float(ay), float(bx), float(by),
                                      float(cx), float(cy), float(dx), float(dy))
    adx = ax - dx
    bdx = bx - dx
    cdx = cx - dx
    ady = ay - dy
    bdy = by - dy
    cdy = cy - dy
    bdxcdy = bdx * cdy
    cdxbdy = cdx * bdy
    cdxady = cdx * ady
    adxcdy = adx * cdy
    adxbdy = adx * bdy
    bdxady = bdx * ady
    alift = adx * adx + ady * ady
    blift = bdx * bdx + bdy * bdy
    clift = cdx * cdx + cdy * cdy
    det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady)
    permanent = ((abs(bdxcdy) + abs(cdxbdy)) * alift + (abs(cdxady) + abs(adxcdy)) * blift
                 + (abs(adxbdy) + abs(bdxady)) * clift)
    errbound = max(_ICC_A * permanent, _FLOOR * (1.0 + alift + blift + clift))
    if abs(det) > errbound:         # one predictable branch; NaN fails it
        return det
    return _incircle_exact(ax, ay, bx, by, cx, cy, dx, dy)


@njit(cache=True)
def indiametral(ax, ay, bx, by, px, py):
    """Diametral-circle test of p against the segment ab, with the exact sign.

    Returns
    -------
    float
        The exact sign of ``(a - p) . (b - p)``: negative if p is strictly inside the circle
        with diameter ab (p encroaches ab), zero on the circle, positive outside.

    Examples
    --------
    >>> indiametral(0.0, 0.0, 2.0, 0.0, 1.0, 0.5) < 0
    True
    >>> indiametral(0.0, 0.0, 2.0, 0.0, 1.0, 1.0)   # on the circle
    0.0
    """
    ax, ay, bx, by, px, py = float(ax), float(ay), float(bx), float(by), float(px), float(py)
    left = (ax - px) * (bx - px)
    right = (ay - py) * (by - py)
    det = left + right
    errbound = max(_CCW_A * (abs(left) + abs(right)), _FLOOR)
    if abs(det) > errbound:         # one predictable branch; NaN fails it
        return det
    return _indiametral_exact(ax, ay, bx, by, px, py)


# ---------------------------------------------------------------- vectorised (checkers)

@njit(cache=True)
def _sign8(v):
    return np.int8(1) if v > 0.0 else (np.int8(-1) if v < 0.0 else np.int8(0))


@njit(cache=True)
def _check_rows(arr, n):
    if arr.ndim != 2 or arr.shape[0] != n or arr.shape[1] != 2:
        raise InputError("predicate arrays must all have shape (n, 2) with the same n")
    for i in range(n):
        if not (math.isfinite(arr[i, 0]) and math.isfinite(arr[i, 1])):
            raise InputError("predicate arrays contain a non-finite coordinate")


@njit(cache=True)
def orient2d_many(a, b, c):
    """Exact orientation signs, row by row: ``(n,) int8`` in {-1, 0, 1} for ``(n, 2)`` arrays.

    Raises ``InputError`` on mismatched shapes or non-finite coordinates.
    """
    n = a.shape[0]
    _check_rows(a, n)
    _check_rows(b, n)
    _check_rows(c, n)
    out = np.empty(n, np.int8)
    for i in range(n):
        out[i] = _sign8(orient2d(a[i, 0], a[i, 1], b[i, 0], b[i, 1], c[i, 0], c[i, 1]))
    return out


@njit(cache=True)
def incircle_many(a, b, c, d):
    """Exact in-circle signs, row by row: ``(n,) int8`` in {-1, 0, 1} for ``(n, 2)`` arrays."""
    n = a.shape[0]
    _check_rows(a, n)
    _check_rows(b, n)
    _check_rows(c, n)
    _check_rows(d, n)
    out = np.empty(n, np.int8)
    for i in range(n):
        out[i] = _sign8(incircle(a[i, 0], a[i, 1], b[i, 0], b[i, 1],
                                 c[i, 0], c[i, 1], d[i, 0], d[i, 1]))
    return out


@njit(cache=True)
def indiametral_many(a, b, p):
    """Exact diametral signs, row by row: ``(n,) int8``; -1 where p[i] encroaches a[i] b[i]."""
    n = a.shape[0]
    _check_rows(a, n)
    _check_rows(b, n)
    _check_rows(p, n)
    out = np.empty(n, np.int8)
    for i in range(n):
        out[i] = _sign8(indiametral(a[i, 0], a[i, 1], b[i, 0], b[i, 1], p[i, 0], p[i, 1]))
    return out
