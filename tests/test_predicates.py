"""Exact predicates checked against exact rational arithmetic (``fractions.Fraction``).

Each stage of the predicates is also checked on its own (expansion arithmetic, rescaling,
fixed-point integers). The filter settles almost every random input, so random inputs
alone would leave the exact stages untested.
"""

import math
from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cad_cornerlop.errors import InputError
from cad_cornerlop.engine import _predicates as P
from cad_cornerlop.engine._predicates import (
    incircle,
    incircle_many,
    indiametral,
    indiametral_many,
    orient2d,
    orient2d_many,
)

from hypothesis_profiles import examples


def sign(v):
    return (v > 0) - (v < 0)


def orient_ref(ax, ay, bx, by, cx, cy):
    ax, ay, bx, by, cx, cy = map(F, (ax, ay, bx, by, cx, cy))
    return sign((ax - cx) * (by - cy) - (ay - cy) * (bx - cx))


def incircle_ref(ax, ay, bx, by, cx, cy, dx, dy):
    ax, ay, bx, by, cx, cy, dx, dy = map(F, (ax, ay, bx, by, cx, cy, dx, dy))
    adx, ady, bdx, bdy, cdx, cdy = ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy
    return sign((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
                + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
                + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))


def indiametral_ref(ax, ay, bx, by, px, py):
    ax, ay, bx, by, px, py = map(F, (ax, ay, bx, by, px, py))
    return sign((ax - px) * (bx - px) + (ay - py) * (by - py))


def walk(x, k):
    """x moved by k ulps (k may be negative)."""
    for _ in range(abs(k)):
        x = np.nextafter(x, math.inf if k > 0 else -math.inf)
    return float(x)


def check_orient(*c):
    assert sign(orient2d(*c)) == orient_ref(*c), c


def check_incircle(*c):
    assert sign(incircle(*c)) == incircle_ref(*c), c


def check_indiametral(*c):
    assert sign(indiametral(*c)) == indiametral_ref(*c), c


# ---------------------------------------------------------------- exact degeneracies

def test_exact_zeros():
    assert orient2d(0.0, 0.0, 1.0, 1.0, 3.0, 3.0) == 0.0
    assert orient2d(0.1, 0.2, 0.1, 0.7, 0.1, -5.0) == 0.0           # a vertical line
    assert orient2d(1.5, 2.5, 1.5, 2.5, 7.0, 1.0) == 0.0             # repeated point
    assert incircle(0.0, 0.0, 2.0, 0.0, 2.0, 3.0, 0.0, 3.0) == 0.0   # rectangle corners
    assert incircle(3.0, 4.0, -4.0, 3.0, 0.0, -5.0, 5.0, 0.0) == 0.0  # on x² + y² = 25
    assert incircle(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0) == 0.0
    assert indiametral(-5.0, 0.0, 5.0, 0.0, 3.0, 4.0) == 0.0        # Thales
    check_indiametral(-1.0, 0.0, 1.0, 0.0, 0.6, 0.8)                 # 0.6, 0.8 inexact in binary
    assert indiametral(0.25, 0.5, 0.25, 0.5, 0.25, 0.5) == 0.0


def test_signs_and_conventions():
    assert orient2d(0.0, 0.0, 1.0, 0.0, 0.0, 1.0) > 0
    assert orient2d(0.0, 0.0, 0.0, 1.0, 1.0, 0.0) < 0
    assert incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.3, 0.3) > 0
    assert incircle(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 2.0, 2.0) < 0
    assert indiametral(-1.0, 0.0, 1.0, 0.0, 0.0, 0.5) < 0
    assert indiametral(-1.0, 0.0, 1.0, 0.0, 0.0, 1.5) > 0


# ---------------------------------------------------------------- ulp walks

@pytest.mark.parametrize("scale", [1.0, 2.0**-600, 2.0**-1000, 2.0**500, 2.0**1010])
def test_orient_nextafter_walk(scale):
    """Shewchuk's figure: p = (0.5, 0.5) moved ulp by ulp around the line through (12, 12), (24, 24)."""
    b = (12.0 * scale, 12.0 * scale)
    c = (24.0 * scale, 24.0 * scale)
    for i in range(-12, 13):
        for j in range(-12, 13):
            p = (walk(0.5 * scale, i), walk(0.5 * scale, j))
            check_orient(*p, *b, *c)
            check_orient(*b, *p, *c)


@pytest.mark.parametrize("offset", [0.0, 1e9, 1e15, -3e200])
def test_orient_walk_on_offset_line(offset):
    """Points on an inexact line y = x / 3 near a large offset, moved by a few ulps."""
    a = (offset, offset)
    b = (offset + 3.0, offset + 1.0)
    for t in (0.1, 1.7, 2.9, 5.0):
        x = offset + 3.0 * t
        y = offset + t
        for i in range(-3, 4):
            for j in range(-3, 4):
                check_orient(*a, *b, walk(x, i), walk(y, j))


@pytest.mark.parametrize("offset", [0.0, 1e9, 1e15])
@pytest.mark.parametrize("scale", [1.0, 2.0**-250, 2.0**300])
def test_incircle_near_cocircular(offset, scale):
    """d on the circle x² + y² = 25 through three grid points, moved by ulps; plus offsets."""
    a = (3.0, 4.0)
    b = (-4.0, 3.0)
    c = (0.0, -5.0)
    rng = np.random.default_rng(7)
    ds = [(5.0, 0.0), (-3.0, -4.0)] + [(5.0 * math.cos(t), 5.0 * math.sin(t))
                                       for t in rng.uniform(0, 2 * math.pi, 4)]
    for dx, dy in ds:
        for i in range(-3, 4):
            for j in range(-3, 4):
                pts = [(offset + scale * x, offset + scale * y) for x, y in (a, b, c)]
                d = (walk(offset + scale * dx, i), walk(offset + scale * dy, j))
                check_incircle(*pts[0], *pts[1], *pts[2], *d)
                check_incircle(*pts[1], *d, *pts[2], *pts[0])


def test_indiametral_near_circle():
    """p on the circle with diameter ab (Thales), moved by ulps, at several scales/offsets."""
    rng = np.random.default_rng(3)
    for offset, scale in [(0.0, 1.0), (1e9, 1.0), (1e15, 1.0), (0.0, 2.0**-700), (0.0, 2.0**900)]:
        a = (offset - scale, offset)
        b = (offset + scale, offset)
        for t in rng.uniform(0, 2 * math.pi, 4):
            x = offset + scale * math.cos(t)
            y = offset + scale * math.sin(t)
            for i in range(-3, 4):
                for j in range(-3, 4):
                    check_indiametral(*a, *b, walk(x, i), walk(y, j))


# ---------------------------------------------------------------- hard-case fixture sets
# The published 1000-case files (Nanevski, Blelloch and Harper's, shipped as test/fixtures by
# mourner/robust-predicates) could not be fetched here, so these sets are built from the
# published constructions instead, each checked against exact rational arithmetic, each case
# also with its points permuted (orient2d: sign flips on a swap; incircle: likewise).

def _grid_near_line():
    """robust-predicates' near-collinear grid: (0.95, 0.95) + 2^-43 (i, j) / 128 against the
    line through (18, 18) and (16.8, 16.8) (Shewchuk's Figure 6 at another scale)."""
    w = 2.0**-43
    return [(0.95 + w * i / 128, 0.95 + w * j / 128, 18.0, 18.0, 16.8, 16.8)
            for i in range(0, 128, 3) for j in range(0, 128, 3)]


def _ulp_off_diagonal():
    """c = (x, x (1 + k 2^-53)) next to the exact line y = x through a = (1, 1), b = (2^k, 2^k)."""
    out = []
    for x in (0.5, 1.0 / 3.0, 7.0, 1e-10, 3e10, 2.0**-1000, 2.0**1000):
        for k in (-2, -1, 1, 2):
            for e in (1, 30, 52):
                out.append((1.0, 1.0, 2.0**e, 2.0**e, x, x * (1.0 + k * 2.0**-53)))
    return out


def _nearly_parallel_far():
    """Three points on y = x / 10 with a far third point and one-ulp tilts (a long thin
    triangle: the sign rests on the last bit of a product)."""
    out = []
    for far in (1e3, 1e8, 1e15):
        for k in range(-2, 3):
            out.append((0.0, 0.0, far, walk(far / 10, k), 0.1, 0.01))
    return out


def _unit_circle_ulps():
    """robust-predicates' incircle cases: d one ulp inside and outside the unit circle through
    (1, 0), (-1, 0), (0, 1), at (0, -1) moved by +-1 ulp, and by up to 3 ulps in each axis."""
    out = []
    for dy in (np.nextafter(-1.0, 0.0), np.nextafter(-1.0, -2.0), -1.0):
        out.append((1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, float(dy)))
    for i in range(-3, 4):
        for j in range(-3, 4):
            out.append((1.0, 0.0, -1.0, 0.0, 0.0, 1.0, walk(0.6, i), walk(-0.8, j)))
    return out


def _scaled_triangles():
    """robust-predicates' incircle scaling cases: the triangle (0, x), (-x, -x), (x, -x) and
    d = (0, 0) (inside), (0, 2x) (outside), (0, x) (a vertex: cocircular), x = 1e-64 .. 1e63."""
    out = []
    x = 1e-64
    for _ in range(128):
        for d in ((0.0, 0.0), (0.0, 2 * x), (0.0, x)):
            out.append((0.0, x, -x, -x, x, -x, *d))
        x *= 10
    return out


def _shifted_cocircular():
    """Four points of the circle x^2 + y^2 = 25 shifted by 2^k (exact for k <= 49, rounded after),
    the fourth moved by one ulp: the offset swamps the circle's own bits."""
    out = []
    for k in (0, 20, 40, 49, 50, 51, 52, 60):
        o = 2.0**k
        for m in (-1, 0, 1):
            out.append((o + 3.0, o + 4.0, o - 4.0, o + 3.0, o + 0.0, o - 5.0, walk(o + 5.0, m), o + 0.0))
    return out


ORIENT_SETS = {"grid_near_line": _grid_near_line, "ulp_off_diagonal": _ulp_off_diagonal,
               "nearly_parallel_far": _nearly_parallel_far}
INCIRCLE_SETS = {"unit_circle_ulps": _unit_circle_ulps, "scaled_triangles": _scaled_triangles,
                 "shifted_cocircular": _shifted_cocircular}


@pytest.mark.parametrize("name", sorted(ORIENT_SETS))
def test_orient_hard_case_sets(name):
    cases = ORIENT_SETS[name]()
    signs = set()
    for ax, ay, bx, by, cx, cy in cases:
        want = orient_ref(ax, ay, bx, by, cx, cy)
        signs.add(want)
        assert sign(orient2d(ax, ay, bx, by, cx, cy)) == want, (ax, ay, bx, by, cx, cy)
        assert sign(orient2d(bx, by, ax, ay, cx, cy)) == -want
        assert sign(orient2d(cx, cy, ax, ay, bx, by)) == want
    assert len(signs) >= 2, signs  # a set whose cases all had one sign would test little


@pytest.mark.parametrize("name", sorted(INCIRCLE_SETS))
def test_incircle_hard_case_sets(name):
    cases = INCIRCLE_SETS[name]()
    signs = set()
    for c in cases:
        want = incircle_ref(*c)
        signs.add(want)
        assert sign(incircle(*c)) == want, c
        a, b, cc, d = c[0:2], c[2:4], c[4:6], c[6:8]
        assert sign(incircle(*b, *a, *cc, *d)) == -want  # a swap of a, b flips the sign
        assert sign(incircle(*b, *cc, *a, *d)) == want
    assert len(signs) >= 2, signs


def test_hard_case_sets_hold_the_published_signs():
    """The signs robust-predicates' own tests state for these constructions, in Shewchuk's
    convention as ours: positive when d is inside the circle of a counter-clockwise abc (the
    unit-circle cases' abc is clockwise, so inside is negative there)."""
    assert incircle(1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, float(np.nextafter(-1.0, 0.0))) < 0
    assert incircle(1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, float(np.nextafter(-1.0, -2.0))) > 0
    x = 1e-64
    for _ in range(128):
        assert incircle(0.0, x, -x, -x, x, -x, 0.0, 0.0) > 0  # inside (ours: CCW triangle)
        assert incircle(0.0, x, -x, -x, x, -x, 0.0, 2 * x) < 0
        assert incircle(0.0, x, -x, -x, x, -x, 0.0, x) == 0
        x *= 10


# ---------------------------------------------------------------- extreme magnitudes

def test_extreme_magnitudes_and_mixed_spans():
    big, tiny, sub = 1e300, 1e-300, 5e-324
    check_orient(big, tiny, -big, 3 * tiny, sub, 2 * tiny)
    check_orient(big, big, -big, -big, sub, 2 * sub)             # differences overflow
    check_orient(sub, sub, 2 * sub, 2 * sub, 3 * sub, 3 * sub)   # subnormal collinear
    check_orient(sub, 0.0, 0.0, sub, 0.0, 0.0)
    check_orient(1.7976931348623157e308, 0.0, 0.0, 1.7976931348623157e308, -1.7976931348623157e308, sub)
    check_incircle(1e200, 0.0, 0.0, 1e200, -1e200, 0.0, 0.0, -1e200)
    check_incircle(1e200, 0.0, 0.0, 1e200, -1e200, 0.0, sub, -1e200)
    check_incircle(big, 0.0, tiny, tiny, -tiny, tiny, sub, 0.0)
    check_incircle(2.0**500, 0.0, 2.0**-540, 0.0, 0.0, 2.0**-540, 0.0, 0.0)
    check_incircle(3 * sub, 0.0, 0.0, 3 * sub, -3 * sub, 0.0, 0.0, -3 * sub)
    check_incircle(1e150, 1.0, 2e150, 3.0, -1e150, 7.0, 5.0, 1e-150)
    check_indiametral(-big, 0.0, big, 0.0, sub, big)
    check_indiametral(-big, tiny, big, 0.0, 0.0, -tiny)
    check_indiametral(sub, 0.0, -sub, 0.0, 0.0, sub)


def test_underflow_is_not_trusted_by_the_filter():
    """Products that underflow to zero would fool a plain Shewchuk filter; each case has a sign."""
    t = 2.0**-540
    assert orient2d(t, 0.0, 0.0, t, 0.0, 0.0) > 0                     # t*t underflows to 0
    assert incircle(0.0, 0.0, t, 0.0, 0.0, t, t / 2, t / 2) > 0
    assert incircle(2.0**500, 0.0, t, 0.0, 0.0, t, 0.0, 0.0) != 0
    check_incircle(2.0**500, 0.0, t, 0.0, 0.0, t, 0.0, 0.0)
    assert indiametral(0.0, 0.0, t, 0.0, t / 2, t / 4) < 0


def test_non_finite_gives_nan_not_a_crash():
    assert math.isnan(orient2d(math.inf, 0.0, 1.0, 0.0, 0.0, 1.0))
    assert math.isnan(incircle(0.0, math.nan, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0))
    assert math.isnan(indiametral(0.0, 0.0, -math.inf, 0.0, 0.0, 1.0))


# ---------------------------------------------------------------- hypothesis properties

SPECIAL = [0.0, 1.0, -1.0, 0.5, 3.0, -2.0, 0.1, 1e-300, -1e-300, 1e300, 5e-324, 2.0**-1022,
           1e15, 1e15 + 1.0, 1e9 + 0.1, -1e9, 2.0**52 + 1.0, 1.7976931348623157e308]
special = st.sampled_from(SPECIAL)
anyfloat = st.floats(allow_nan=False, allow_infinity=False)
coord = st.one_of(special, anyfloat, st.floats(-10.0, 10.0),
                  st.builds(lambda m, e: math.ldexp(m, e), st.integers(-(2**53), 2**53),
                            st.integers(-1100, 960)))
points = st.tuples(coord, coord)
small = st.tuples(st.sampled_from([0.0, 1.0, 2.0, -1.0, 0.5]), st.sampled_from([0.0, 1.0, 2.0, -1.0, 0.5]))
pts = st.one_of(points, small)


@settings(max_examples=examples(400), deadline=None)
@given(pts, pts, pts)
@pytest.mark.slow
def test_orient_matches_fraction_and_antisymmetry(a, b, c):
    s = sign(orient2d(*a, *b, *c))
    assert s == orient_ref(*a, *b, *c)
    assert sign(orient2d(*b, *a, *c)) == -s
    assert sign(orient2d(*b, *c, *a)) == s


@settings(max_examples=examples(300), deadline=None)
@given(pts, pts, pts, pts)
@pytest.mark.slow
def test_incircle_matches_fraction_and_symmetries(a, b, c, d):
    s = sign(incircle(*a, *b, *c, *d))
    assert s == incircle_ref(*a, *b, *c, *d)
    assert sign(incircle(*b, *a, *c, *d)) == -s
    assert sign(incircle(*b, *c, *a, *d)) == s
    assert sign(incircle(*a, *b, *d, *c)) == -s    # the 4x4 form is alternating in all rows


@settings(max_examples=examples(300), deadline=None)
@given(pts, pts, pts)
@pytest.mark.slow
def test_indiametral_matches_fraction_and_symmetry(a, b, p):
    s = sign(indiametral(*a, *b, *p))
    assert s == indiametral_ref(*a, *b, *p)
    assert sign(indiametral(*b, *a, *p)) == s


# ---------------------------------------------------------------- each exact stage on its own

window_coord = st.one_of(
    st.floats(-1e6, 1e6), st.sampled_from([0.0, 1.0, 0.1, 1e9 + 0.1, 1e15]),
    st.floats(2.0**-190, 2.0**190), st.floats(-(2.0**190), -(2.0**-190)),
).filter(lambda x: x == 0.0 or 2.0**-200 <= abs(x) <= 2.0**200)   # the window of _W4 (inside _W2)


@settings(max_examples=examples(200), deadline=None)
@given(st.lists(window_coord, min_size=8, max_size=8))
@pytest.mark.slow
def test_expansion_stage(c):
    assert sign(P._orient2d_expansion(*c[:6])) == orient_ref(*c[:6])
    assert sign(P._indiametral_expansion(*c[:6])) == indiametral_ref(*c[:6])
    assert sign(P._incircle_expansion(*c)) == incircle_ref(*c)


@settings(max_examples=examples(200), deadline=None)
@given(st.lists(coord, min_size=8, max_size=8))
@pytest.mark.slow
def test_fixed_point_stage(c):
    c6 = np.array(c[:6])
    assert P._bigint_sign(c6, P._ORIENT_MONOMIALS, P._ORIENT_SIGNS) == orient_ref(*c[:6])
    assert P._bigint_sign(c6, P._DIAMETRAL_MONOMIALS, P._DIAMETRAL_SIGNS) == indiametral_ref(*c[:6])
    assert P._bigint_sign(np.array(c), P._INCIRCLE_MONOMIALS, P._INCIRCLE_SIGNS) == incircle_ref(*c)


@settings(max_examples=examples(200), deadline=None)
@given(st.lists(coord, min_size=8, max_size=8))
@pytest.mark.slow
def test_exact_dispatch(c):
    """The exact entry points (rescaled expansions or fixed point) on arbitrary finite input."""
    assert sign(P._orient2d_exact(*c[:6])) == orient_ref(*c[:6])
    assert sign(P._indiametral_exact(*c[:6])) == indiametral_ref(*c[:6])
    assert sign(P._incircle_exact(*c)) == incircle_ref(*c)


def test_rescaling_reaches_every_path():
    """_rescale_exponent accepts spans that fit the window and refuses wider ones."""
    assert P._rescale_exponent((1e-300, 3e-300, 0.0, 1e-299, 0.0, 0.0), P._W2)[0]
    assert P._rescale_exponent((1e300, 3e300, 0.0, 1e299, 0.0, 0.0, 5e299, 2e300), P._W4)[0]
    assert not P._rescale_exponent((1e300, 1e-300, 0.0, 0.0, 0.0, 0.0), P._W2)[0]
    assert not P._rescale_exponent((1e100, 1e-100, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), P._W4)[0]


# ---------------------------------------------------------------- vectorised helpers

def test_many_match_reference():
    rng = np.random.default_rng(11)
    n = 300
    grid = rng.integers(-3, 4, size=(4, n, 2)).astype(np.float64) * 0.1   # many degeneracies
    noise = rng.standard_normal((4, n, 2))
    for a, b, c, d in (grid, noise):
        so = orient2d_many(a, b, c)
        si = incircle_many(a, b, c, d)
        sd = indiametral_many(a, b, c)
        assert so.dtype == np.int8 and so.shape == (n,)
        for i in range(n):
            assert so[i] == orient_ref(*a[i], *b[i], *c[i])
            assert si[i] == incircle_ref(*a[i], *b[i], *c[i], *d[i])
            assert sd[i] == indiametral_ref(*a[i], *b[i], *c[i])
    assert (orient2d_many(grid[0], grid[1], grid[2]) == 0).sum() > 10


def test_many_rejects_bad_input():
    a = np.zeros((3, 2))
    with pytest.raises(InputError, match="shape"):
        orient2d_many(a, a, np.zeros((4, 2)))
    with pytest.raises(InputError, match="shape"):
        incircle_many(a, a, a, np.zeros((3, 3)))
    bad = a.copy()
    bad[1, 0] = np.nan
    with pytest.raises(InputError, match="non-finite"):
        indiametral_many(a, a, bad)
