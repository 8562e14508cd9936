"""Exact curves against OCC's own evaluation of the same geometry, and the split rules
against the paper's geometric statements (Definition 4, Lemma 1, Corollary 2)."""

import math
import time

import numpy as np
import pytest
from hypothesis import given, reject, settings
from hypothesis import strategies as st
from numba import njit

from cad_cornerlop.curves import (
    Bezier, CircleArc, EllipseArc, Line, Nurbs, PyCurve, pack_curves,
)
from cad_cornerlop.curves import _eval
from cad_cornerlop.errors import GeometryError, InputError

import OCP as occ
from OCP.GC import GC_MakeSegment  # noqa: E402
from OCP.Geom import Geom_BezierCurve, Geom_BSplineCurve, Geom_Circle, Geom_Ellipse  # noqa: E402
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve  # noqa: E402
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Vec  # noqa: E402
from OCP.TColgp import TColgp_Array1OfPnt  # noqa: E402
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal  # noqa: E402

from hypothesis_profiles import examples  # noqa: E402

SETTINGS = settings(max_examples=examples(25), deadline=None)


# --------------------------------------------------------------------------- OCC builders
def _pnts(poles):
    arr = TColgp_Array1OfPnt(1, len(poles))
    for i, (x, y) in enumerate(poles):
        arr.SetValue(i + 1, gp_Pnt(float(x), float(y), 0.0))
    return arr


def _reals(vals):
    arr = TColStd_Array1OfReal(1, len(vals))
    for i, v in enumerate(vals):
        arr.SetValue(i + 1, float(v))
    return arr


def _ints(vals):
    arr = TColStd_Array1OfInteger(1, len(vals))
    for i, v in enumerate(vals):
        arr.SetValue(i + 1, int(v))
    return arr


def _frame(c, phi, ccw):
    return gp_Ax2(gp_Pnt(c[0], c[1], 0.0), gp_Dir(0, 0, 1 if ccw else -1),
                  gp_Dir(math.cos(phi), math.sin(phi), 0.0))


def occ_value(g, t):
    p = g.Value(float(t))
    return np.array([p.X(), p.Y()])


def occ_d1(g, t):
    p, v = gp_Pnt(), gp_Vec()
    g.D1(float(t), p, v)
    return np.array([v.X(), v.Y()])


def occ_distance(g, p, lo, hi):
    """Distance from p to the OCC curve on [lo, hi].

    OCC's projection onto a C0 B-spline can miss the foot point, so it is run on each
    knot span inside [lo, hi] separately."""
    cuts = [lo, hi]
    if hasattr(g, "NbKnots"):
        cuts += [g.Knot(i) for i in range(1, g.NbKnots() + 1) if lo < g.Knot(i) < hi]
    cuts = sorted(cuts)
    q = gp_Pnt(p[0], p[1], 0.0)
    best = math.inf
    for a, b in zip(cuts[:-1], cuts[1:]):
        proj = GeomAPI_ProjectPointOnCurve(q, g, a, b)
        if proj.NbPoints():
            best = min(best, proj.LowerDistance())
    return best


def random_bspline(rng, n, p, rational, repeat=0):
    """Clamped B-spline with n poles of degree p; ``repeat`` interior knots of multiplicity p."""
    inner = np.sort(rng.uniform(0.0, 2.0, n - p - 1 - (p - 1) * repeat))
    mults = [1] * len(inner)
    for i in range(min(repeat, len(inner))):
        mults[i] = p
    knots = [0.0] * (p + 1)
    for u, m in zip(inner, mults):
        knots += [u] * m
    knots += [2.0] * (p + 1)
    uniq = [0.0] + list(inner) + [2.0]
    mults = [p + 1] + mults + [p + 1]
    poles = rng.uniform(-1.0, 1.0, (n, 2)) * 3.0 + 1.0
    w = rng.uniform(0.3, 3.0, n) if rational else None
    ours = Nurbs(poles, knots, p, w)
    theirs = Geom_BSplineCurve(_pnts(poles), _reals(w if rational else np.ones(n)),
                               _reals(uniq), _ints(mults), p)
    return ours, theirs


def pairs(rng):
    """(our curve, OCC curve, parameter map t -> OCC parameter) for every kind."""
    out = []
    p0, p1 = rng.uniform(-5, 5, 2), rng.uniform(-5, 5, 2)
    seg = GC_MakeSegment(gp_Pnt(*p0, 0.0), gp_Pnt(*p1, 0.0)).Value()
    f, l = seg.FirstParameter(), seg.LastParameter()
    out.append((Line(p0, p1), seg, lambda t, f=f, l=l: f + t * (l - f)))
    c, r, phi = rng.uniform(-3, 3, 2), rng.uniform(0.1, 4), rng.uniform(0, 6)
    for ccw in (True, False):
        g = Geom_Circle(_frame(c, phi, ccw), r)
        ax = g.Position()
        u = r * np.array([ax.XDirection().X(), ax.XDirection().Y()])
        v = r * np.array([ax.YDirection().X(), ax.YDirection().Y()])
        out.append((CircleArc.from_frame(c, u, v, -1.0, 2.5), g, lambda t: t))
    g = Geom_Circle(_frame(c, 0.0, False), r)
    out.append((CircleArc(c, r, 0.5, 4.0, ccw=False), g, lambda t: t))
    a, b = rng.uniform(1, 4), rng.uniform(0.2, 1)
    g = Geom_Ellipse(_frame(c, phi, True), a, b)
    ax = g.Position()
    u = a * np.array([ax.XDirection().X(), ax.XDirection().Y()])
    v = b * np.array([ax.YDirection().X(), ax.YDirection().Y()])
    out.append((EllipseArc(c, u, v, 0.2, 5.0), g, lambda t: t))
    for m in (1, 3, 6):
        poles = rng.uniform(-2, 2, (m + 1, 2))
        w = rng.uniform(0.5, 2.0, m + 1)
        out.append((Bezier(poles, w), Geom_BezierCurve(_pnts(poles), _reals(w)), lambda t: t))
    for p, rational, repeat in ((1, False, 0), (2, True, 1), (3, False, 0), (3, True, 2), (5, True, 1)):
        ours, theirs = random_bspline(rng, 12, p, rational, repeat)
        out.append((ours, theirs, lambda t: t))
    return out


def cross(a, b):
    return float(a[0] * b[1] - a[1] * b[0])


def size_of(curve):
    x0, y0, x1, y1 = curve.bbox()
    return max(x1 - x0, y1 - y0, 1e-300)


# --------------------------------------------------------------------------- evaluation
@pytest.mark.parametrize("seed", [0, 1])
def test_points_and_tangents_match_occ(seed):
    rng = np.random.default_rng(seed)
    for ours, g, tmap in pairs(rng):
        ts = np.linspace(ours.t0, ours.t1, 97)
        pts = ours.point(ts)
        der = ours.tangent(ts)
        scale = size_of(ours) + np.abs(pts).max()
        for t, p, d in zip(ts, pts, der):
            assert np.abs(p - occ_value(g, tmap(t))).max() <= 1e-12 * scale, (ours, t)
            dq = occ_d1(g, tmap(t)) * (tmap(1.0) - tmap(0.0))  # chain rule for the line map
            assert np.abs(d - dq).max() <= 1e-11 * (np.abs(dq).max() + scale), (ours, t)


@pytest.mark.slow
def test_vectorised_shapes_and_bitwise_agreement_with_kernel():
    rng = np.random.default_rng(3)
    curves = [c for c, _, _ in pairs(rng)]
    kind, off, data = pack_curves(curves)
    for i, c in enumerate(curves):
        assert c.point(c.t0).shape == (2,)
        assert c.point(np.array([c.t0, c.t1])).shape == (2, 2)
        assert c.point(np.full((3, 4), c.t0)).shape == (3, 4, 2)
        t = c.t0 + 0.37 * (c.t1 - c.t0)
        assert tuple(c.point(t)) == _eval.curve_point(kind[i], data, off[i], t)
        assert tuple(c.tangent(t)) == _eval.curve_tangent(kind[i], data, off[i], t)
        ta, tb = c.t0, c.t0 + 0.6 * (c.t1 - c.t0)
        assert c.split_param(ta, tb) == _eval.split_bisector(kind[i], data, off[i], ta, tb)
        s = c.sub(ta, tb)
        assert (s.t0, s.t1) == (ta, tb) and tuple(s.point(t)) == tuple(c.point(t))
        assert np.array_equal(c.start, c.point(c.t0))
        assert c.chord() == float(np.hypot(*(c.end - c.start)))


def test_pack_rejects_python_curves_unless_allowed():
    py = PyCurve(lambda t: np.array([t, 0.0]), lambda t: np.array([1.0, 0.0]), 0.0, 1.0)
    line = Line((0, 0), (1, 1))
    with pytest.raises(InputError):
        pack_curves([line, py])
    kind, off, data = pack_curves([line, py, line], allow_python=True)
    assert kind.tolist() == [0, 4, 0] and off.tolist() == [0, 4, 4, 8]
    assert kind.dtype == np.int64 and off.dtype == np.int64 and data.dtype == np.float64


def test_vectorised_evaluation_speed():
    rng = np.random.default_rng(4)
    ours, _ = random_bspline(rng, 40, 3, True)
    ell = EllipseArc((0, 0), (2, 0), (0, 1), 0, 6)
    ts = np.linspace(0, 2, 100_000)
    ours.point(ts[:10]), ell.point(ts[:10])
    best = {}
    for name, c in (("nurbs", ours), ("ellipse", ell)):
        t0 = time.perf_counter()
        c.point(ts)
        best[name] = time.perf_counter() - t0
    print(f"1e5 evaluations: {best}")
    assert best["nurbs"] < 0.5 and best["ellipse"] < 0.5


# --------------------------------------------------------------------------- validation
def test_bad_input_raises_named_errors():
    with pytest.raises(GeometryError):
        Line((1, 1), (1, 1))
    with pytest.raises(GeometryError):
        CircleArc((0, 0), 0.0, 0, 1)
    with pytest.raises(GeometryError):
        CircleArc.from_frame((0, 0), (1, 0), (0, 2), 0, 1)
    with pytest.raises(GeometryError):
        EllipseArc((0, 0), (1, 0), (2, 0), 0, 1)
    with pytest.raises(InputError):
        Line((0, 0), (1, np.nan))
    with pytest.raises(InputError):
        CircleArc((0, 0), 1.0, 1.0, 1.0)
    poles = [(0, 0), (1, 1), (2, 0), (3, 1)]
    with pytest.raises(InputError, match="clamped"):
        Nurbs(poles, [0, 1, 2, 3, 4, 5, 6, 7], 3)
    with pytest.raises(InputError, match="interior knot"):
        Nurbs(poles, [0, 0, 0.5, 0.5, 1, 1], 1)
    with pytest.raises(InputError, match="weights"):
        Nurbs(poles, [0, 0, 0, 0, 1, 1, 1, 1], 3, weights=[1, -1, 1, 1])
    with pytest.raises(InputError, match="knot"):
        Nurbs(poles, [0, 0, 0, 1, 1, 1], 3)
    with pytest.raises(InputError):
        Bezier(poles).split_param(0.5, 0.5)
    with pytest.raises(InputError):
        Bezier(poles).split_param(0.0, 1.0, mode="angle")
    with pytest.raises(InputError):
        Bezier(poles).split_param(0.0, 1.0, mode="middle")
    with pytest.raises(InputError):
        Bezier(poles).presplit(0.0)


# --------------------------------------------------------------------------- splits
@pytest.mark.parametrize("seed", [5, 6])
def test_bisector_split_on_occ_curve_and_on_bisector(seed):
    rng = np.random.default_rng(seed)
    for ours, g, tmap in pairs(rng):
        size = size_of(ours)
        for _ in range(8):
            ta, tb = np.sort(rng.uniform(ours.t0, ours.t1, 2))
            a, b = ours.point(ta), ours.point(tb)
            chord = float(np.hypot(*(b - a)))
            if chord < 1e-3 * size:
                continue
            t = ours.split_param(ta, tb)
            assert ta < t < tb
            p = ours.point(t)
            assert occ_distance(g, p, tmap(ta), tmap(tb)) <= 1e-12 * size
            off_bisector = abs((p - 0.5 * (a + b)) @ (b - a)) / chord
            assert off_bisector <= 1e-13 * size, (ours, off_bisector / size)


@pytest.mark.parametrize("seed", [7])
def test_angle_split_bisects_angle_xzy(seed):
    rng = np.random.default_rng(seed)
    for ours, g, tmap in pairs(rng):
        pieces = np.concatenate([[ours.t0], ours.presplit(0.5), [ours.t1]])
        for ta, tb in list(zip(pieces[:-1], pieces[1:]))[:4]:
            x, y = ours.point(ta), ours.point(tb)
            m, r = 0.5 * (x + y), 0.5 * float(np.hypot(*(y - x)))
            z = m + 0.6 * r * np.array([math.cos(ta), math.sin(ta)])  # inside the diametral circle
            t = ours.split_param(ta, tb, mode="angle", z=z)
            assert ta < t < tb
            p = ours.point(t)
            assert occ_distance(g, p, tmap(ta), tmap(tb)) <= 1e-12 * size_of(ours)

            def ang(q):
                return math.atan2(abs(cross(q - z, p - z)), (q - z) @ (p - z))

            # on either ray of the bisector line the angles to x and to y are equal
            assert abs(ang(x) - ang(y)) <= 1e-10


@pytest.mark.parametrize("seed", [8])
def test_param_at_distance(seed):
    rng = np.random.default_rng(seed)
    for ours, g, _ in pairs(rng):
        pieces = np.concatenate([[ours.t0], ours.presplit(0.8), [ours.t1]])
        for ta, tb in list(zip(pieces[:-1], pieces[1:]))[:5]:
            chord = float(np.hypot(*(ours.point(tb) - ours.point(ta))))
            for frac in (0.05, 0.4, 0.9):
                d = frac * chord
                for from_start in (True, False):
                    t = ours.param_at_distance(ta, tb, d, from_start)
                    assert ta < t < tb
                    anchor = ours.point(ta if from_start else tb)
                    dist = float(np.hypot(*(ours.point(t) - anchor)))
                    # rounding of the coordinates themselves: a few ulps of |P|
                    scale = size_of(ours) + np.abs(anchor).max()
                    assert abs(dist - d) <= 1e-14 * d + 1e-15 * scale
            with pytest.raises(GeometryError, match="chord"):
                ours.param_at_distance(ta, tb, 1.01 * chord)


def test_python_curve_wrapping_occ_matches_packed_nurbs():
    rng = np.random.default_rng(9)
    ours, g = random_bspline(rng, 9, 3, True, 0)  # C1: PyCurve knows no knots to cut at
    py = PyCurve(lambda t: occ_value(g, t), lambda t: occ_d1(g, t), 0.0, 2.0,
                 tv_bound_fn=ours.total_variation)
    assert py.kind == 4
    with pytest.raises(InputError):
        py.packed()
    cuts = np.concatenate([[0.0], ours.presplit(0.4), [2.0]])
    assert np.array_equal(py.presplit(0.4), cuts[1:-1])
    for ta, tb in zip(cuts[:-1], cuts[1:]):
        t_py, t_nb = py.split_param(ta, tb), ours.split_param(ta, tb)
        assert abs(t_py - t_nb) <= 1e-12 * (tb - ta) + 1e-14
        d = 0.3 * float(np.hypot(*(py.point(tb) - py.point(ta))))
        t = py.param_at_distance(ta, tb, d)
        # brentq stops within 4 ulps of t: allow that times the speed, plus coordinate rounding
        slack = 8 * np.finfo(float).eps * abs(t) * np.hypot(*py.tangent(t))
        scale = np.abs(py.point(ta)).max() + 1.0
        err = abs(float(np.hypot(*(py.point(t) - py.point(ta)))) - d)
        assert err <= 1e-14 * d + 1e-15 * scale + slack
        z = 0.5 * (py.point(ta) + py.point(tb))
        assert abs(py.split_param(ta, tb, "angle", z) - ours.split_param(ta, tb, "angle", z)) <= 1e-9


# --------------------------------------------------------------------------- total variation
def sampled_tv(g, tmap, ta, tb, n=4001):
    """Sum of angles between OCC tangents at n samples: converges to TV from below.

    The end samples are nudged inside so that a piece ending at a C0 knot uses the
    one-sided tangent of the piece itself."""
    h = 1e-12 * (tb - ta)
    d = np.array([occ_d1(g, tmap(t)) for t in np.linspace(ta + h, tb - h, n)])
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    return float(np.arctan2(np.abs(cross), np.einsum("ij,ij->i", d[:-1], d[1:])).sum())


@pytest.mark.parametrize("seed", [10])
@pytest.mark.slow
def test_total_variation_bounds_dense_integration(seed):
    rng = np.random.default_rng(seed)
    for ours, g, tmap in pairs(rng):
        for _ in range(3):
            ta, tb = np.sort(rng.uniform(ours.t0, ours.t1, 2))
            ref = sampled_tv(g, tmap, ta, tb)
            tv = ours.total_variation(ta, tb)
            assert tv >= ref - 1e-12, (ours, tv, ref)
            if ours.kind in (0, 1, 2):  # exact closed forms
                assert tv == pytest.approx(ref, abs=1e-6)
            # the bound tightens on short pieces: summed over pieces of TV <= 0.02 it is
            # within 5% of the sampled total variation
            cuts = np.concatenate([[ta], ours.sub(ta, tb).presplit(0.02), [tb]])
            total = sum(ours.total_variation(a, b) for a, b in zip(cuts[:-1], cuts[1:]))
            assert total <= 1.05 * ref + 1e-9, (ours, total, ref)


def test_ellipse_total_variation_against_curvature_quadrature():
    from scipy.integrate import quad

    u, v = np.array([2.5, 1.0]), np.array([-0.3, 0.8])  # conjugate, not perpendicular
    e = EllipseArc((1.0, -2.0), u, v, -0.7, 7.9)
    det = abs(u[0] * v[1] - u[1] * v[0])

    def kappa_ds(t):  # |x'y'' - y'x''| / |P'|^2
        d = -u * math.sin(t) + v * math.cos(t)
        return det / (d @ d)

    for ta, tb in [(-0.7, 7.9), (0.1, 0.2), (2.0, 5.5)]:
        ref, _ = quad(kappa_ds, ta, tb, epsabs=1e-14, epsrel=1e-13, limit=200)
        assert e.total_variation(ta, tb) == pytest.approx(ref, rel=1e-12)
        assert e.total_variation(ta, tb) >= ref * (1 - 1e-15)


def test_cusp_cannot_be_presplit():
    b = Bezier([(0, 0), (1, 1), (0, 1), (1, 0)], t1=0.9)  # P'(0.5) = 0: a cusp
    assert b.total_variation(0.4, 0.6) >= math.pi * (1 - 1e-12)
    with pytest.raises(GeometryError, match="cusp"):
        b.presplit(0.5)


def test_c0_knot_corner_counts_and_is_a_cut():
    poles = [(0, 0), (1, 0), (1, 1)]  # degree 1: a right-angle corner at the knot 0.5
    c = Nurbs(poles, [0, 0, 0.5, 1, 1], 1)
    assert c.total_variation() == pytest.approx(math.pi / 2, rel=1e-11)
    assert c.total_variation(0, 0.5) == pytest.approx(0.0, abs=1e-12)
    assert c.presplit(1.0).tolist() == [0.5]


@pytest.mark.parametrize("code,n", [("0012", 40), ("0209", 28), ("0118", 39)])
def test_cut_an_ulp_from_a_knot(code, n):
    """The airfoil spline's leading-edge knot lands an ulp off the cut at 0.5; the sliver
    between them must not count pi per hodograph vector (it made naca4("0012")
    unmeshable: no presplit could bring a piece starting at 0.5 under tau)."""
    from cad_cornerlop import demo, mesh

    c = demo.naca4_curve(code, n, cuts=())[0]
    assert np.abs(c.knots - 0.5).min() <= 4e-16 and 0.5 not in c.knots
    tv = c.total_variation(0.5, 0.501)
    assert tv <= c.total_variation(0.499, 0.501) and tv < 0.5
    # dense sampling of the tangent angle from the right of the knot: the bound covers it
    t = np.linspace(0.5, 0.501, 2001)
    d = c.tangent(t)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    assert tv >= np.abs(np.diff(ang)).sum() * (1 - 1e-9)
    m = mesh(demo.naca4(code, n=n))
    assert m.completed and len(m.quality().unexplained) == 0


# --------------------------------------------------------------------------- presplit
@pytest.mark.parametrize("tau", [math.pi / 3, 0.25])
@pytest.mark.slow
def test_presplit_pieces_within_tau(tau):
    rng = np.random.default_rng(11)
    for ours, g, tmap in pairs(rng):
        cuts = ours.presplit(tau)
        assert np.all(np.diff(cuts) > 0) and np.all((cuts > ours.t0) & (cuts < ours.t1))
        ends = np.concatenate([[ours.t0], cuts, [ours.t1]])
        for a, b in zip(ends[:-1], ends[1:]):
            assert ours.total_variation(a, b) <= tau
            assert sampled_tv(g, tmap, a, b, 101) <= tau + 1e-12


def test_closed_curves_split_into_three_or_more():
    rng = np.random.default_rng(12)
    full = [CircleArc((1, 2), 3.0, 0.3, 0.3 + 2 * math.pi),
            EllipseArc((0, 0), (3, 1), (0.5, 1), 0, 2 * math.pi)]
    # OCC's rational circle: 9 poles, degree 2, knots 0, 1/4, ... with multiplicity 2
    s = 2 ** -0.5
    circ = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0)]
    knots = [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]
    full.append(Nurbs(circ, knots, 2, [1, s, 1, s, 1, s, 1, s, 1]))
    loop = rng.uniform(-1, 1, (6, 2))
    loop[-1] = loop[0]
    full.append(Nurbs(loop, [0, 0, 0, 0, 0.4, 0.6, 1, 1, 1, 1], 3))
    for c in full:
        assert c.is_closed()
        for tau in (10.0, 1.0):
            cuts = c.presplit(tau)
            assert len(cuts) >= 2
            ends = np.concatenate([[c.t0], cuts, [c.t1]])
            for a, b in zip(ends[:-1], ends[1:]):
                assert not c.sub(a, b).is_closed()
                assert c.total_variation(a, b) <= tau
    circle = full[2]
    assert circle.total_variation() == pytest.approx(2 * math.pi, rel=1e-11)


# --------------------------------------------------------------------------- the paper
@st.composite
def small_tv_curves(draw):
    """A random arc or rational spline piece with total variation <= tau (tau <= pi/3)."""
    seed = draw(st.integers(0, 2**32 - 1))
    tau = draw(st.floats(0.05, math.pi / 3))
    rng = np.random.default_rng(seed)
    if draw(st.booleans()):
        t0 = rng.uniform(-4, 4)
        c = CircleArc(rng.uniform(-2, 2, 2), rng.uniform(0.01, 10), t0, t0 + tau * rng.uniform(0.2, 1),
                      ccw=bool(rng.integers(2)))
        return c, tau
    c, _ = random_bspline(rng, 8, int(rng.integers(2, 5)), True)
    try:
        cuts = np.concatenate([[c.t0], c.presplit(tau), [c.t1]])
    except GeometryError:  # a random spline with a cusp: presplit rightly refuses it
        reject()
    i = int(rng.integers(len(cuts) - 1))
    return c.sub(cuts[i], cuts[i + 1]), tau


@SETTINGS
@given(small_tv_curves())
def test_corollary_2_split_point_far_from_diametral_circle(case):
    c, tau = case
    assert c.total_variation() <= tau
    x, y = c.start, c.end
    m, r = 0.5 * (x + y), 0.5 * float(np.hypot(*(y - x)))
    p = c.point(c.split_param(c.t0, c.t1))
    gap = abs(r - float(np.hypot(*(p - m))))  # |p - C_d(c)|
    assert gap >= r * (1 - math.tan(tau / 2)) * (1 - 1e-12)
    # Lemma 1 (lens containment): angle x p y >= pi - tau
    ang = math.atan2(abs(cross(x - p, y - p)), (x - p) @ (y - p))
    assert ang >= math.pi - tau - 1e-9


@SETTINGS
@given(small_tv_curves(), st.floats(0.0, 0.95), st.floats(0.0, 2 * math.pi))
def test_corollary_1_bisector_split_satisfies_eta(case, rho, phi):
    """Assumption 1 (1) with eta = (1 + tan(tau/2)) / (1 - tan(tau/2)) for z in C_d(c).

    Checked for the bisector split, which the paper's proof of Corollary 1 uses; the
    angle split (Section 6 heuristic) must still land strictly inside the curve."""
    c, tau = case
    x, y = c.start, c.end
    m, r = 0.5 * (x + y), 0.5 * float(np.hypot(*(y - x)))
    z = m + rho * r * np.array([math.cos(phi), math.sin(phi)])
    p = c.point(c.split_param(c.t0, c.t1))
    gap = abs(r - float(np.hypot(*(p - m))))
    k = math.tan(tau / 2)
    assert gap >= float(np.hypot(*(p - z))) * (1 - k) / (1 + k) * (1 - 1e-12)
    t = c.split_param(c.t0, c.t1, mode="angle", z=z)
    assert c.t0 < t < c.t1


# --------------------------------------------------------------------------- kernel speed
@njit
def _split_loop(kind, data, o, ta, tb, reps):
    acc = 0.0
    for i in range(reps):
        s = ta + (tb - ta) * (i % 97) * 1e-4
        acc += _eval.split_bisector(kind, data, o, s, tb)
    return acc


@pytest.mark.slow
def test_split_cost_in_numba_loop():
    rng = np.random.default_rng(13)
    nurbs, _ = random_bspline(rng, 30, 3, True)
    cuts = nurbs.presplit(0.5)
    ell = EllipseArc((0, 0), (3, 0.5), (0.2, 1), 0.0, 1.0)
    cost = {}
    for name, c, (ta, tb) in (("nurbs", nurbs, (cuts[0], cuts[1])), ("ellipse", ell, (0.0, 1.0))):
        kind, rec = c.packed()
        _split_loop(kind, rec, 0, ta, tb, 10)
        reps = 20000
        t0 = time.perf_counter()
        _split_loop(kind, rec, 0, ta, tb, reps)
        cost[name] = (time.perf_counter() - t0) / reps * 1e9
    print(f"ns per split_bisector: {cost}")
    assert cost["nurbs"] < 50_000 and cost["ellipse"] < 50_000


def test_measure_of_a_python_curve_with_a_kink_is_bounded():
    """A curve evaluated in Python with a kink inside its interval (no break there): the
    adaptive rule cannot reach 1e-14 and used to bisect 2**14 times per integral (an OCC offset
    curve with a cusp took minutes); it now stops at 2**10 with its best estimate."""
    from cad_cornerlop.curves import PyCurve
    from cad_cornerlop.curves.measure import length, sweep

    calls = [0]

    def point(t):
        calls[0] += 1
        return np.array([t, abs(t - 0.3)])

    c = PyCurve(point, lambda t: np.array([1.0, math.copysign(1.0, t - 0.3)]), 0.0, 1.0)
    assert sweep(c) == pytest.approx(0.5 * (0.7 * 0.3 - 0.3 * 0.3), abs=1e-5)  # exact: 0.06
    assert calls[0] <= 70_000  # 16 * (1 + 2 + ... + 2**11) = 65,520; 16 * (2**16 - 1) ~ 1M before
    assert length(c) == pytest.approx(math.sqrt(2), rel=1e-12)  # (straight halves: exact)
