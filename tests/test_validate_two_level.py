"""Review of issue 13's speed-ups of Definition 1's check (the two-level broad phase, the arcs'
closed-form sagitta) and of the collector pause: they must never change an outcome.

The two-level broad phase (``prcc.validate._chords_that_may_meet``) drops the chords of curves
that cannot meet anything; the reference here is the one-level broad phase it replaced, the same
module with that filter made the identity. Outcomes of the known-geometry cases are decided from
the geometry (a gap in units of the tolerance), never from what the code does.
"""

import gc
import math
import threading

import numpy as np
import pytest

from cad_cornerlop.prcc import validate as val
from cad_cornerlop.curves import Bezier, CircleArc, EllipseArc, Line, PyCurve
from cad_cornerlop.errors import GeometryError
from cad_cornerlop.prcc import PRCC

TWO_PI = 2.0 * math.pi


class _KernelArc(CircleArc):
    """A subclass that keeps the packed kernels (packable, but not type-exact)."""


class _WobblyArc(CircleArc):
    """A subclass with its own point(): c + r (sin t, sin t cos t), a figure eight crossing itself
    at c (its geometry is not a circle's: it must not be taken for one)."""

    def point(self, t):
        t = np.asarray(t, dtype=np.float64)
        return self.center + self.radius * np.stack([np.sin(t), np.sin(t) * np.cos(t)], -1)


def _complex(curves, extra=(), merge=0.0):
    """``PRCC(points, curves, ends, validate=False)``: the points are the curves' ends (an end
    within ``merge``, or 64 ulps, of an earlier point is that point) and then ``extra``."""
    pts, ends = [], []
    for c in curves:
        e = []
        for q in (np.asarray(c.point(c.t0), float).reshape(2), np.asarray(c.point(c.t1), float).reshape(2)):
            near = max(merge, 64.0 * float(np.spacing(np.abs(q).max())))
            k = next((i for i, x in enumerate(pts) if np.hypot(*(x - q)) <= near), None)
            if k is None:
                pts.append(q)
                k = len(pts) - 1
            e.append(k)
        ends.append(e)
    pts += [np.asarray(x, float).reshape(2) for x in extra]
    return PRCC(np.array(pts).reshape(-1, 2), curves, np.array(ends).reshape(-1, 2), validate=False)


def _outcome(p):
    try:
        val.check_points(p.points, p.tol)
    except GeometryError as e:
        return "points: " + str(e)
    try:
        val.check_curves(p.points, p.curves, p.ends, p._is_line, p._polylines(), p.tol, p.size, p._label)
        return "ok"
    except GeometryError as e:
        return str(e)


def _curve(rng, org, scale):
    k = int(rng.integers(0, 7))
    c = org + rng.normal(size=2) * scale
    r = scale * 10 ** rng.uniform(-4, 0.5)
    t0 = rng.uniform(-10, 10)
    span = [rng.uniform(0.01, TWO_PI), TWO_PI, TWO_PI * (1 - 10 ** rng.uniform(-12, -3)),
            TWO_PI * (1 + 10 ** rng.uniform(-12, -1)), rng.uniform(TWO_PI, 3 * TWO_PI)][int(rng.integers(5))]
    if k == 0:
        return Line(c, c + rng.normal(size=2) * r)
    if k == 1:
        return CircleArc(c, r, t0, t0 + span, bool(rng.integers(2)))
    if k == 2:  # flat frames, u and v at any angle
        u = rng.normal(size=2) * r
        a = [math.pi / 2, rng.uniform(0.001, math.pi - 0.001)][int(rng.integers(2))]
        v = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]) @ u * 10 ** rng.uniform(-10, 0)
        try:
            return EllipseArc(c, u, v, t0, t0 + span)
        except GeometryError:
            return Line(c, c + u)
    if k == 3:
        poles = c + np.cumsum(rng.normal(size=(int(rng.integers(3, 7)), 2)) * r, axis=0)
        if rng.random() < 0.3:
            poles[-1] = poles[0]  # a closed spline
        return Bezier(poles)
    if k == 4:
        return PyCurve(lambda t, c=c.copy(), r=r: c + r * np.stack([np.cos(t), 0.5 * np.sin(2 * t)], -1),
                       lambda t, r=r: r * np.stack([-np.sin(t), np.cos(2 * t)], -1),
                       0.0, float(min(span, TWO_PI)), vectorized=True)
    if k == 5:
        return _KernelArc(c, r, t0, t0 + span)
    return _WobblyArc(c, r, t0, t0 + min(span, TWO_PI))  # crosses itself if it spans t = k pi twice


def _random_complex(rng):
    # offsets and scales with the tolerance (1e-9 of the size) well above the coordinates' ulp
    org = np.array([[0.0, 1e3, 1e5][int(rng.integers(3))], 0.0]) * np.array([1.0, rng.uniform(-1, 1)])
    scale = 10 ** rng.uniform(-1, 3)
    curves = [_curve(rng, org, scale) for _ in range(int(rng.integers(1, 7)))]
    extra = []
    for _ in range(int(rng.integers(0, 4))):  # points on, within tol of, or near a curve
        c = curves[int(rng.integers(len(curves)))]
        q = np.asarray(c.point(rng.uniform(c.t0, c.t1)), float).reshape(2)
        extra.append(q + rng.normal(size=2) * scale * 1e-9 * [0, 0.3, 1, 3, 30][int(rng.integers(5))])
    return _complex(curves, extra, merge=[0.0, 1e-9 * scale][int(rng.integers(2))])


def _touching_pair(rng):
    """A big circle or ellipse and a small circle (1 to 1e-7 of its size) a few tol apart."""
    R = 10 ** rng.uniform(-2, 3)
    r = R * 10 ** rng.uniform(-7, 0)
    span = [TWO_PI, rng.uniform(1, TWO_PI)][int(rng.integers(2))]
    big = (CircleArc((0.0, 0.0), R, 0.0, span) if rng.random() < 0.5
           else EllipseArc((0.0, 0.0), (R, 0.0), (0.0, R * rng.uniform(0.2, 1)), 0.0, span))
    gap = [0.0, 0.3, 0.9, 1.1, 2, 4, 10, 100, -0.5, -3][int(rng.integers(10))] * 1e-9 * 2 * R * math.sqrt(2)
    x = R + r + gap if rng.random() < 0.5 else R - r - gap
    t0 = rng.uniform(0, TWO_PI)
    return _complex([big, CircleArc((x, 0.0), r, t0, t0 + [TWO_PI, rng.uniform(0.5, TWO_PI)][int(rng.integers(2))])])


def _tiny_circles(rng):
    """Closed circles and ellipses of a few tol beside a line."""
    L = 10 ** rng.uniform(-2, 3)
    tol = 1e-9 * L
    curves = [Line((0.0, 0.0), (L, 0.0))]
    for _ in range(int(rng.integers(1, 4))):
        r = tol * [1, 1.5, 2, 5, 1e2, 1e4][int(rng.integers(6))]  # (0.5 tol: 2 s each)
        c = (rng.uniform(0, L), [0.0, r * rng.uniform(0.5, 3), 0.1 * L][int(rng.integers(3))])
        span = [TWO_PI, 0.99 * TWO_PI, math.pi][int(rng.integers(3))]
        curves.append(CircleArc(c, r, 0.0, span) if rng.random() < 0.6 else
                      EllipseArc(c, (r, 0.0), (r * rng.uniform(0.01, 1), r * rng.uniform(0, 1)), 0.0, span))
    return _complex(curves, merge=0.5 * tol)


def _tangent_arcs(rng):
    """Two arcs tangent at a shared end (inside or outside), maybe a line there too."""
    R = 10 ** rng.uniform(-2, 2)
    r2 = R * 10 ** rng.uniform(-5, 0.5)
    a = CircleArc((0.0, 0.0), R, -1.0, 0.0)
    p = np.asarray(a.point(0.0))
    s = [-1.0, 1.0][int(rng.integers(2))]
    c2 = p - s * p / R * r2
    th = math.atan2(s * p[1], s * p[0])
    span = [1.0, 3.0, TWO_PI * (1 - 10 ** rng.uniform(-10, -2))][int(rng.integers(3))]
    b = CircleArc(c2, r2, th, th + span) if rng.random() < 0.5 else CircleArc(c2, r2, th - span, th)
    curves = [a, b] + ([Line(p, p + rng.normal(size=2) * R)] if rng.random() < 0.5 else [])
    return _complex(curves, merge=1e-9 * R * [0.01, 1, 10][int(rng.integers(3))])


def test_two_level_broad_phase_decides_as_the_one_level_one(monkeypatch):
    """Random and adversarial complexes (nearly touching curves of very different sizes, circles
    of a few tol, arcs over about a turn, flat and skew ellipse frames, points on or near
    curves, tangent arcs at a shared end, closed curves, splines, PyCurves, subclasses of
    CircleArc): the same outcome, the same message, with and without the curve-level filter."""
    rng = np.random.default_rng(2026_12_23)
    cases = [f(rng) for _ in range(16) for f in (_random_complex, _touching_pair, _tiny_circles, _tangent_arcs)]
    dropped = 0
    filt = val._chords_that_may_meet

    def counting(*args):
        nonlocal dropped
        out = filt(*args)
        dropped += len(out[0].cid) < len(args[4].cid)
        return out

    monkeypatch.setattr(val, "_chords_that_may_meet", counting)
    two = [_outcome(p) for p in cases]
    monkeypatch.setattr(val, "_chords_that_may_meet", lambda points, curves, ends, is_line, seg, lo, hi, tol:
                        (seg, lo, hi))
    one = [_outcome(p) for p in cases]
    diff = [(k, a, b) for k, (a, b) in enumerate(zip(one, two)) if a != b]
    assert not diff, diff[:5]
    assert 10 <= sum(x == "ok" for x in two) <= len(two) - 10  # both outcomes are exercised
    assert dropped >= 10  # and the filter does drop chords


@pytest.mark.parametrize("small", [1.0, 1e-3, 1e-6])
@pytest.mark.parametrize("gap, valid", [(0.3, False), (5.0, True)])
@pytest.mark.parametrize("inside", [False, True])
def test_circles_of_very_different_sizes_a_few_tol_apart(small, gap, valid, inside):
    """A unit circle and one ``small`` times its size, ``gap`` tol apart (outside or inside it):
    closer than tol is refused (they meet), 5 tol apart is valid."""
    r = small * (0.5 if inside else 1.0)

    def pair(g):
        x = 1.0 + r + g if not inside else 1.0 - r - g
        return _complex([CircleArc((0.0, 0.0), 1.0, 0.5 * math.pi, 2.5 * math.pi), CircleArc((x, 0.0), r, 1.0, 1.0 + TWO_PI)])

    tol = pair(0.0).tol
    p = pair(gap * tol)
    assert p.tol == pytest.approx(tol, rel=1e-6)
    out = _outcome(p)
    if valid:
        assert out == "ok"
    else:
        assert "curve 0 (source 0) and curve 1 (source 1) cross" in out


@pytest.mark.parametrize("curve", [CircleArc((0.0, 0.0), 1.0, 0.5, 0.5 + TWO_PI),
                                   EllipseArc((0.0, 0.0), (1.0, 0.0), (0.3, 1e-3), 0.5, 0.5 + TWO_PI)])
@pytest.mark.parametrize("off, valid", [(0.0, False), (0.3, False), (5.0, True)])
def test_point_near_a_lone_closed_conic(curve, off, valid):
    """A closed circle or flat skew ellipse alone (so no other curve's box meets it) and a point
    ``off`` tol from it, off its end: within tol is refused (Definition 1 (iii))."""
    t = 2.0
    q = np.asarray(curve.point(t))
    d = np.asarray(curve.tangent(t))
    n = np.array([-d[1], d[0]]) / np.hypot(*d)
    p = _complex([curve])
    q = q + off * p.tol * n
    p = _complex([curve], [q])
    out = _outcome(p)
    assert (out == "ok") == valid, out
    if not valid:
        assert "point 1 lies on curve 0 (source 0) away from its endpoints" in out


@pytest.mark.parametrize("make", [lambda: _WobblyArc((0.0, 0.0), 1.0, 0.3, 0.3 + TWO_PI),
                                  lambda: _KernelArc((0.0, 0.0), 1.0, 0.0, 7.0),
                                  lambda: EllipseArc((0.0, 0.0), (1.0, 0.0), (0.0, 1e-10), 0.1, 6.0)])
def test_curves_that_meet_themselves_are_refused(make):
    """Subclasses of CircleArc are not taken for circles that cannot meet themselves: one with
    its own point() (a figure eight), one with the kernels over more than a turn; and a flat
    ellipse whose two sides are 2e-10 apart (within tol) folding back."""
    out = _outcome(_complex([make()]))
    assert "curve 0 (source 0) intersects itself" in out, out


def test_paused_never_leaves_the_collector_off(monkeypatch):
    """Thread A is paused; thread B enters a pause (reads the switch: off), A leaves (turns it
    on), then B turns it off and, having found it off, leaves it off: after both, the
    collector must be on again as it was before (forced here by holding B between its two
    steps for up to 0.5 s; a locked implementation just waits)."""
    from cad_cornerlop import _gc

    assert gc.isenabled()
    a_in, b_read, a_out = threading.Event(), threading.Event(), threading.Event()

    class Hooked:
        enable, disable = staticmethod(gc.enable), staticmethod(gc.disable)

        @staticmethod
        def isenabled():
            v = gc.isenabled()
            if threading.current_thread() is tb:
                b_read.set()
                a_out.wait(0.5)
            return v

    def a():
        with _gc.paused():
            a_in.set()
            b_read.wait(0.5)
        a_out.set()

    def b():
        a_in.wait(5)
        with _gc.paused():
            pass

    monkeypatch.setattr(_gc, "gc", Hooked)
    ta, tb = threading.Thread(target=a), threading.Thread(target=b)
    try:
        tb.start()
        ta.start()
        ta.join(10)
        tb.join(10)
        on = gc.isenabled()
    finally:
        gc.enable()
    assert on


def test_a_point_on_a_tiny_circle_far_out_is_refused():
    """Review: at (1e8, 3.7e7) a model 0.1 wide has tol 1e-10, below the coordinates' last bit
    (1.5e-8); a point the circle itself computes lies on it and must be refused as on the
    curve. The chords' sagitta bound in closed form lacked the points' rounding, which the
    middle-point measure had picked up by accident, and accepted it."""
    org = np.array([1e8, 3.7e7])
    r, half = 4.114414567497461e-07, 0.10308437525097132 / 2
    c = CircleArc(org, r, 0.3, 0.3 + 2 * math.pi)
    line = Line(org + [-half, 3 * r], org + [half, 3 * r])
    q = np.asarray(c.point(0.9257229402517602))
    with pytest.raises(GeometryError, match="point 0 lies on curve 0"):
        PRCC.from_curves([c, line], points=[q])
