"""Tests of the Delaunay engine: the public delaunay(), the batch build and the insertion primitives.

Every triangulation a test makes goes through ``check_triangulation``: CCW, a closed manifold
boundary, Euler's formula, the hull against scipy's, and the empty-circle property on every
interior edge decided by the exact predicates.
"""

from fractions import Fraction

import numpy as np
import pytest
import scipy.spatial
import triangle
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from cad_cornerlop import InputError, delaunay
from cad_cornerlop.engine import _insert as ins
from cad_cornerlop.engine._order import brio_order, grid_bits, radix_sort
from cad_cornerlop.engine._predicates import incircle, orient2d
from cad_cornerlop.engine.delaunay import build

from hypothesis_profiles import examples


# ----------------------------------------------------------------- the invariant checker


@njit
def _orient_signs(xy, tri):
    out = np.empty(tri.shape[0], dtype=np.int64)
    for t in range(tri.shape[0]):
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        o = orient2d(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1])
        out[t] = 1 if o > 0 else (-1 if o < 0 else 0)
    return out


@njit
def _incircle_signs(xy, quads):
    out = np.empty(quads.shape[0], dtype=np.int64)
    for q in range(quads.shape[0]):
        a, b, c, d = quads[q, 0], quads[q, 1], quads[q, 2], quads[q, 3]
        s = incircle(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1], xy[d, 0], xy[d, 1])
        out[q] = 1 if s > 0 else (-1 if s < 0 else 0)
    return out


@njit
def _on_hull_boundary(xy, hull):
    """For each point: is it on the closed boundary of the convex polygon ``hull`` (exact)?"""
    out = np.zeros(xy.shape[0], dtype=np.bool_)
    h = hull.shape[0]
    for i in range(xy.shape[0]):
        x, y = xy[i, 0], xy[i, 1]
        for j in range(h):
            a, b = hull[j], hull[(j + 1) % h]
            ax, ay, bx, by = xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1]
            if orient2d(ax, ay, bx, by, x, y) == 0 and min(ax, bx) <= x <= max(ax, bx) \
                    and min(ay, by) <= y <= max(ay, by):
                out[i] = True
                break
    return out


def exact_hull(xy, ids):
    """Strict convex hull vertices of ``xy[ids]`` (CCW): Andrew's monotone chain, exact orient2d."""
    ids = sorted(ids.tolist(), key=lambda i: (xy[i, 0], xy[i, 1]))

    def chain(seq):
        out = []
        for i in seq:
            while len(out) >= 2 and orient2d(*xy[out[-2]], *xy[out[-1]], *xy[i]) <= 0:
                out.pop()
            out.append(i)
        return out

    lower, upper = chain(ids), chain(ids[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=np.int64)


def check_triangulation(points, tris, index=None):
    """Assert that ``tris`` is a Delaunay triangulation of the distinct points of ``points``."""
    xy = np.asarray(points, dtype=np.float64)
    assert tris.dtype == np.int64 and tris.ndim == 2 and tris.shape[1] == 3
    assert tris.min() >= 0 and tris.max() < len(xy)
    if index is None:
        _, first = np.unique(xy, axis=0, return_index=True)
        index = np.arange(len(xy))
    else:
        first = np.flatnonzero(index == np.arange(len(xy)))
    used = np.unique(tris)
    np.testing.assert_array_equal(used, np.sort(first))  # every distinct point, first copies only
    k = len(first)
    assert (_orient_signs(xy, tris) > 0).all(), "a triangle is not strictly counter-clockwise"
    # Directed edges: each appears once; an interior edge also appears reversed.
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    opp = np.concatenate([tris[:, 2], tris[:, 0], tris[:, 1]])
    code = e[:, 0] * len(xy) + e[:, 1]
    assert len(np.unique(code)) == len(code), "a directed edge is used twice"
    rev = e[:, 1] * len(xy) + e[:, 0]
    pos = {c: i for i, c in enumerate(code.tolist())}
    mate = np.array([pos.get(c, -1) for c in rev.tolist()])
    boundary = e[mate < 0]
    # The boundary is one closed cycle through h vertices; Euler: M = 2k - 2 - h.
    h = len(boundary)
    nxt = dict(zip(boundary[:, 0].tolist(), boundary[:, 1].tolist()))
    assert len(nxt) == h, "a boundary vertex is pinched"
    v, steps = boundary[0, 0], 0
    while True:
        v = nxt[v]
        steps += 1
        if v == boundary[0, 0]:
            break
    assert steps == h, "the boundary is not a single cycle"
    assert len(tris) == 2 * k - 2 - h
    # Hull: our boundary vertices are exactly the points on the boundary of the exact hull
    # (collinear ones included); scipy's hull vertices are among them and give the same area.
    hull = exact_hull(xy, first)
    on = first[_on_hull_boundary(xy, hull)[first]]
    assert set(boundary[:, 0].tolist()) == set(on.tolist())
    p = xy[tris]
    area = 0.5 * np.sum(
        (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
        - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    )
    try:
        sh = scipy.spatial.ConvexHull(xy[first])
    except scipy.spatial.QhullError:  # Qhull gives up on nearly flat sets; the exact check stands
        sh = None
    if sh is not None:
        assert set(first[sh.vertices].tolist()) <= set(boundary[:, 0].tolist())
        assert area == pytest.approx(sh.volume, rel=1e-9, abs=1e-300)
    # Empty circles: the apex across each interior edge is not strictly inside.
    inner = np.flatnonzero(mate >= 0)
    quads = np.column_stack([e[inner, 0], e[inner, 1], opp[inner], opp[mate[inner]]])
    assert (_incircle_signs(xy, quads) <= 0).all(), "an interior edge is not locally Delaunay"
    return h


def tri_set(tris):
    """The triangles as a set of rotation-normalised tuples (orientation kept)."""
    out = set()
    for a, b, c in np.asarray(tris).tolist():
        m = min(a, b, c)
        while a != m:
            a, b, c = b, c, a
        out.add((a, b, c))
    return out


# ----------------------------------------------------------------- general position vs Triangle


@pytest.mark.parametrize("n, seed", [(3, 0), (4, 1), (10, 2), (100, 3), (3000, 4), (20000, 5)])
@pytest.mark.slow
def test_random_points_equal_triangle(n, seed):
    pts = np.random.default_rng(seed).random((n, 2))
    tris = delaunay(pts)
    check_triangulation(pts, tris)
    assert tri_set(tris) == tri_set(triangle.delaunay(pts))


@pytest.mark.slow
def test_gaussian_clusters_equal_triangle():
    rng = np.random.default_rng(7)
    centres = rng.random((5, 2)) * 100
    pts = np.concatenate([c + rng.normal(scale=0.5, size=(2000, 2)) for c in centres])
    tris = delaunay(pts)
    check_triangulation(pts, tris)
    assert tri_set(tris) == tri_set(triangle.delaunay(pts))


def test_input_order_does_not_matter():
    pts = np.random.default_rng(8).random((2000, 2))
    perm = np.random.default_rng(9).permutation(len(pts))
    t1 = tri_set(delaunay(pts))
    t2 = tri_set(perm[delaunay(pts[perm])])
    assert t1 == t2


# ----------------------------------------------------------------- degenerate families


@pytest.mark.parametrize("m, scale", [(2, 1.0), (3, 1.0), (7, 0.1), (40, 1.0), (120, 0.1)])
@pytest.mark.slow
def test_grid(m, scale):
    g = np.arange(m) * scale
    pts = np.array([(x, y) for x in g for y in g])
    tris = delaunay(pts)
    h = check_triangulation(pts, tris)
    assert h == 4 * (m - 1)
    assert len(tris) == 2 * (m - 1) ** 2


def test_grid_with_offset_and_shuffle():
    g = np.arange(30, dtype=float)
    pts = np.array([(1e6 + x, -3e5 + 0.5 * y) for x in g for y in g])
    pts = pts[np.random.default_rng(10).permutation(len(pts))]
    check_triangulation(pts, delaunay(pts))


def test_cocircular_integer_points():
    # All 12 lattice points on the circle x^2 + y^2 = 25, their 4-fold copies on 65^2, and centre.
    r5 = [(x, y) for x in range(-5, 6) for y in range(-5, 6) if x * x + y * y == 25]
    r65 = [(x, y) for x in range(-65, 66) for y in range(-65, 66) if x * x + y * y == 65 * 65]
    for pts in (r5, r65, r5 + [(0, 0)], r65 + [(0, 0)] + [(13 * x, 13 * y) for x, y in r5]):
        pts = np.array(pts, dtype=float)
        check_triangulation(pts, delaunay(pts))


def test_regular_polygon_points():
    ang = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    pts = np.column_stack([np.cos(ang), np.sin(ang)])
    check_triangulation(pts, delaunay(pts))
    pts = np.concatenate([pts, 0.5 * pts, [[0.0, 0.0]]])
    check_triangulation(pts, delaunay(pts))


def test_collinear_runs():
    line = np.column_stack([np.arange(200.0), np.zeros(200)])
    pts = np.concatenate([line, [[50.0, 1.0]]])  # the only off-line point comes last
    tris = delaunay(pts)
    assert check_triangulation(pts, tris) == 201
    assert len(tris) == 199
    pts = np.concatenate([line, [[50.0, 1.0], [120.0, -2.0]], line[::-1] + [0.0, 3.0]])
    check_triangulation(pts, delaunay(pts))


def test_collinear_points_on_hull_edges():
    t = np.linspace(0.0, 1.0, 33)  # exact binary fractions
    sq = np.concatenate([np.column_stack([t, 0 * t]), np.column_stack([t, 0 * t + 1]),
                         np.column_stack([0 * t, t]), np.column_stack([0 * t + 1, t])])
    inside = np.random.default_rng(11).random((300, 2)) * 0.9 + 0.05
    pts = np.concatenate([inside, sq])
    h = check_triangulation(pts, delaunay(pts), delaunay(pts, return_index=True)[1])
    assert h == 4 * 32


def test_near_collinear_ulp_perturbed():
    rng = np.random.default_rng(12)
    x = np.sort(rng.random(400))
    y = x.copy()
    k = rng.integers(-3, 4, size=len(x))
    for i in range(len(y)):
        for _ in range(abs(k[i])):
            y[i] = np.nextafter(y[i], np.inf if k[i] > 0 else -np.inf)
    pts = np.column_stack([x, y])
    assert (k != 0).any()
    check_triangulation(pts, delaunay(pts))


def test_rounded_line_is_not_collinear():
    # (i, 0.1 i) is not exactly collinear in binary: a valid (very flat) triangulation exists.
    pts = np.column_stack([np.arange(300.0), 0.1 * np.arange(300.0)])
    check_triangulation(pts, delaunay(pts))


def test_points_near_edges():
    # Midpoints of the edges of a coarse triangulation, nudged by an ulp or exactly on the edge.
    rng = np.random.default_rng(13)
    base = rng.random((60, 2))
    tris = delaunay(base)
    mids = 0.5 * (base[tris[:, 0]] + base[tris[:, 1]])
    nudged = np.nextafter(mids, mids + rng.choice([-1.0, 0.0, 1.0], size=mids.shape))
    pts = np.concatenate([base, mids, nudged])
    check_triangulation(pts, delaunay(pts), delaunay(pts, return_index=True)[1])


def test_duplicates_and_return_index():
    rng = np.random.default_rng(14)
    base = rng.random((300, 2))
    pick = rng.integers(0, 300, size=900)
    pts = base[pick]
    tris, index = delaunay(pts, return_index=True)
    assert index.dtype == np.int64 and index.shape == (900,)
    np.testing.assert_array_equal(pts[index], pts)
    # index[i] is the first occurrence of pts[i]
    first = {}
    for i, row in enumerate(map(tuple, pts)):
        first.setdefault(row, i)
    np.testing.assert_array_equal(index, [first[tuple(r)] for r in pts])
    check_triangulation(pts, tris, index)
    tris2 = delaunay(pts)
    assert tri_set(tris2) == tri_set(tris)
    uniq = np.unique(index)
    assert tri_set(uniq[triangle.delaunay(pts[uniq])]) == tri_set(tris)


def test_duplicates_of_the_first_points():
    pts = np.array([[0, 0], [0, 0], [1, 0], [0, 0], [1, 0], [2, 0], [0, 1], [1, 0]], dtype=float)
    tris, index = delaunay(pts, return_index=True)
    np.testing.assert_array_equal(index, [0, 0, 2, 0, 2, 5, 6, 2])
    check_triangulation(pts, tris, index)


@settings(max_examples=examples(60), deadline=None)
@given(st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4)), min_size=3, max_size=60))
def test_property_small_integer_sets(raw):
    pts = np.array(raw, dtype=float)
    uniq = np.unique(pts, axis=0)
    if len(uniq) < 3 or np.linalg.matrix_rank(uniq[1:] - uniq[0]) < 2:
        with pytest.raises(InputError):
            delaunay(pts)
        return
    tris, index = delaunay(pts, return_index=True)
    check_triangulation(pts, tris, index)


@settings(max_examples=examples(40), deadline=None)
@given(st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=3, max_size=40),
       st.integers(0, 3))
def test_property_float_sets_snapped(raw, snap):
    pts = np.array(raw, dtype=float)
    if snap:  # snap to a coarse grid now and then to create degeneracies
        pts = np.round(pts / 10**snap) * 10**snap
    uniq = np.unique(pts, axis=0)
    if len(uniq) < 3 or np.all(_orient_signs(uniq, np.array([[0, 1, i] for i in range(len(uniq))])) == 0):
        with pytest.raises(InputError):
            delaunay(pts)
        return
    tris, index = delaunay(pts, return_index=True)
    check_triangulation(pts, tris, index)


# ----------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "bad, words",
    [
        (np.zeros((4, 3)), "shape"),
        (np.zeros(6), "shape"),
        ([[0, 0], [1, "x"], [0, 1]], "numbers"),
        ([[0, 0], [1, np.nan], [0, 1]], "finite"),
        ([[0, 0], [1, 0], [0, np.inf]], "finite"),
        ([[0, 0], [1, 1]], "3 distinct"),
        ([[0, 0], [1, 1]] * 5, "3 distinct"),
        ([[2.5, 2.5]] * 7, "3 distinct"),
        ([[0, 0], [1, 1], [2, 2], [0, 0], [3, 3]], "collinear"),
        (np.column_stack([np.arange(1000.0), 0.375 * np.arange(1000.0) - 7]), "collinear"),
    ],
)
def test_bad_input(bad, words):
    with pytest.raises(InputError, match=words):
        delaunay(bad)
    assert issubclass(InputError, ValueError)


# ----------------------------------------------------------------- engine state and primitives


@pytest.mark.slow
def test_build_state_is_consistent():
    pts = np.random.default_rng(15).random((500, 2))
    pts = np.concatenate([pts, pts[:50]])
    tri, nbr, vtri, nt, same = build(pts)
    assert tri.dtype == nbr.dtype == vtri.dtype == np.int64
    assert nt == 2 * 500 - 2 == len(tri)
    assert ins.check_topology(tri, nbr, vtri, nt) == 0
    assert ((tri == -1).sum(axis=1) <= 1).all()
    np.testing.assert_array_equal(same[500:], np.arange(50))
    assert (same[:500] == -1).all() and (vtri[500:] == -1).all()


def _insert_incrementally(pts, first3, rest, cap_t=8, cap_cav=4):
    """Drive locate / cavity / fill_cavity from Python, growing every array on demand."""
    xy = np.asarray(pts, dtype=np.float64)
    tri = np.full((cap_t, 3), -1, dtype=np.int64)
    nbr = np.full((cap_t, 3), -1, dtype=np.int64)
    vtri = np.full(len(xy), -1, dtype=np.int64)
    a, b, c = first3
    if orient2d(*xy[a], *xy[b], *xy[c]) < 0:
        b, c = c, b
    nt = ins.init_triangle(tri, nbr, vtri, a, b, c)
    mark = np.zeros(cap_t, dtype=np.int64)
    cav = np.empty(cap_cav, dtype=np.int64)
    newt = np.empty(cap_cav, dtype=np.int64)
    stamp = 0
    hint = 0
    dups = []
    for v in rest:
        tri, nbr = ins.grow_tri(tri, nbr, nt + 2)
        if len(mark) < len(tri):
            mark = np.concatenate([mark, np.zeros(len(tri) - len(mark), dtype=np.int64)])
        t = ins.locate(xy, tri, nbr, xy[v, 0], xy[v, 1], hint)
        assert t >= 0
        while True:
            stamp += 1
            k = ins.cavity(xy, tri, nbr, xy[v, 0], xy[v, 1], t, mark, stamp, cav)
            if k >= 0:
                break
            cav = np.empty(2 * len(cav), dtype=np.int64)
        if k == 0:
            dups.append(v)
            continue
        if len(newt) < k + 2:
            newt = np.empty(2 * (k + 2), dtype=np.int64)
        nt2, knew = ins.fill_cavity(xy, tri, nbr, vtri, v, cav, k, nt, mark, stamp, newt)
        assert knew == k + 2 and nt2 == nt + 2
        assert set(newt[:knew]) == set(cav[:k]) | {nt, nt + 1}
        assert all(tri[s, 2] == v for s in newt[:knew])
        nt = nt2
        hint = vtri[v]
    assert ins.check_topology(tri, nbr, vtri, nt) == 0
    real = tri[:nt][(tri[:nt] >= 0).all(axis=1)]
    return real, nt, dups


@pytest.mark.slow
def test_primitives_random_order_equal_triangle():
    pts = np.random.default_rng(16).random((400, 2))
    real, nt, dups = _insert_incrementally(pts, (0, 1, 2), range(3, 400))
    assert nt == 2 * 400 - 2 and not dups
    check_triangulation(pts, real)
    assert tri_set(real) == tri_set(triangle.delaunay(pts))


def test_primitives_grid_edges_hull_and_duplicates():
    # A shuffled grid: points land on edges, on hull edges, on hull lines outside, cocircular.
    g = np.arange(12, dtype=float)
    pts = np.array([(x, y) for x in g for y in g])
    pts = pts[np.random.default_rng(17).permutation(len(pts))]
    pts = np.concatenate([pts, pts[:20]])  # exact duplicates at the end
    i0 = 0
    i1 = 1
    i2 = 2
    while orient2d(*pts[i0], *pts[i1], *pts[i2]) == 0:
        i2 += 1
    rest = [i for i in range(len(pts)) if i not in (i0, i1, i2)]
    real, nt, dups = _insert_incrementally(pts, (i0, i1, i2), rest)
    assert sorted(dups) == list(range(144, 164))
    check_triangulation(pts[:144], real)


def test_primitives_collinear_start_then_outside():
    # Points along a line first (on the hull line, beyond the hull), then on both sides.
    line = [(float(i), 0.0) for i in range(10)]
    pts = np.array(line[:2] + [(4.5, 1.0)] + line[2:] + [(3.0, -2.0), (-5.0, 0.0), (20.0, 0.0)])
    real, nt, dups = _insert_incrementally(pts, (0, 1, 2), range(3, len(pts)))
    check_triangulation(pts, real)


@pytest.mark.slow
def test_locate_contains_point():
    pts = np.random.default_rng(18).random((300, 2))
    tri, nbr, vtri, nt, _ = build(pts)
    q = np.random.default_rng(19).random((200, 2)) * 1.4 - 0.2
    for x, y in q:
        t = ins.locate(pts, tri, nbr, x, y, 0)
        vs = tri[t]
        if (vs >= 0).all():
            for i in range(3):
                a, b = vs[(i + 1) % 3], vs[(i + 2) % 3]
                assert orient2d(*pts[a], *pts[b], x, y) >= 0
        else:
            g = list(vs).index(-1)
            a, b = vs[(g + 1) % 3], vs[(g + 2) % 3]
            assert orient2d(*pts[a], *pts[b], x, y) > 0
            assert not scipy.spatial.Delaunay(pts).find_simplex([[x, y]])[0] >= 0


def test_cavity_too_small_and_fill_refuses():
    pts = np.random.default_rng(20).random((50, 2))
    tri, nbr, vtri, nt, _ = build(pts)
    x, y = 0.5, 0.5
    t = ins.locate(pts, tri, nbr, x, y, 0)
    mark = np.zeros(nt + 2, dtype=np.int64)
    assert ins.cavity(pts, tri, nbr, x, y, t, mark, 1, np.empty(1, dtype=np.int64)) == -1
    cav = np.empty(64, dtype=np.int64)
    k = ins.cavity(pts, tri, nbr, x, y, t, mark, 2, cav)
    assert k >= 1
    xy = np.concatenate([pts, [[x, y]]])
    vt = np.concatenate([vtri, [-1]])
    # no room in tri for the two extra triangles: refused, nothing changed
    before = tri.copy()
    assert ins.fill_cavity(xy, tri, nbr, vt, 50, cav, k, nt, mark, 2, np.empty(64, np.int64))[1] == -1
    np.testing.assert_array_equal(tri, before)


@pytest.mark.slow
def test_edge_index_and_growth():
    tri = np.array([[4, 7, 9]], dtype=np.int64)
    assert ins.edge_index(tri, 0, 7, 9) == 0 and ins.edge_index(tri, 0, 4, 9) == 1
    assert ins.edge_index(tri, 0, 7, 4) == 2 and ins.edge_index(tri, 0, 4, 5) == -1
    t2, n2 = ins.grow_tri(tri, tri.copy(), 5)
    assert len(t2) >= 5 and (t2[0] == tri[0]).all() and (t2[1:] == -1).all()
    xy, vt = ins.grow_vertices(np.zeros((3, 2)), np.zeros(3, dtype=np.int64), 7)
    assert len(xy) >= 7 and len(vt) == len(xy)


# ----------------------------------------------------------------- ordering


def test_radix_sort_matches_numpy():
    keys = np.random.default_rng(21).integers(0, 2**40, size=5000)
    packed = (keys << 13) | np.arange(5000)
    out = radix_sort(packed, 13, 53)
    np.testing.assert_array_equal(out >> 13, np.sort(keys))
    np.testing.assert_array_equal(out & (2**13 - 1), np.argsort(keys, kind="stable"))


def test_brio_order_is_a_permutation():
    pts = np.random.default_rng(22).random((5000, 2))
    for first in (100, 1 << 30):
        order = brio_order(pts, grid_bits(len(pts)), first)
        np.testing.assert_array_equal(np.sort(order), np.arange(5000))


def test_cavity_of_a_point_on_an_edge_holds_both_triangles():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.0], [1.0, -1.0], [1.0, 0.0]])
    tri, nbr, vtri, nt, _ = build(pts[:4])
    shared = [t for t in range(nt) if (tri[t] >= 0).all()]
    assert len(shared) == 2  # the diagonal (0, 0)-(2, 0) splits the square
    t = ins.locate(pts, tri, nbr, 1.0, 0.0, 0)
    mark = np.zeros(nt + 2, dtype=np.int64)
    cav = np.empty(16, dtype=np.int64)
    k = ins.cavity(pts, tri, nbr, 1.0, 0.0, t, mark, 7, cav)
    assert set(shared) <= set(cav[:k].tolist())
    # ...and a point on a hull edge takes the ghost across it too.
    k = ins.cavity(pts, tri, nbr, 0.5, 0.5, ins.locate(pts, tri, nbr, 0.5, 0.5, 0), mark, 8, cav)
    assert any((tri[c] == -1).any() for c in cav[:k])


@pytest.mark.slow
def test_insert_flip_primitive():
    pts = np.random.default_rng(23).random((200, 2))
    tri = np.full((2 * 200 + 4, 3), -1, dtype=np.int64)
    nbr = tri.copy()
    vtri = np.full(200, -1, dtype=np.int64)
    a, b, c = (0, 1, 2) if orient2d(*pts[0], *pts[1], *pts[2]) > 0 else (0, 2, 1)
    nt = ins.init_triangle(tri, nbr, vtri, a, b, c)
    stack = np.empty(208, dtype=np.int64)
    for v in range(3, 200):
        nt, same = ins.insert_flip(pts, tri, nbr, vtri, v, 0, nt, stack)
        assert same == -1
    assert ins.check_topology(tri, nbr, vtri, nt) == 0
    real = tri[:nt][(tri[:nt] >= 0).all(axis=1)]
    assert tri_set(real) == tri_set(triangle.delaunay(pts))
    nt2, same = ins.insert_flip(np.concatenate([pts, pts[5:6]]), tri, nbr,
                                np.concatenate([vtri, [-1]]), 200, 0, nt, stack)
    assert same == 5 and nt2 == nt
