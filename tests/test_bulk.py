"""The bulk set-up paths (one compiled call for all curves) agree bit for bit with the
per-curve Python ones they replace: the same PRCC, faces and corners, so the same mesh."""

import math

import numpy as np

from cad_cornerlop.prcc import regions as R
from cad_cornerlop.curves import Bezier, CircleArc, EllipseArc, Line, Nurbs, PyCurve
from cad_cornerlop.curves._many import pack, packable, points_at


def _curves():
    rng = np.random.default_rng(7)
    out = [Line((0, 0), (1, 2), 0.25, 0.75), Line((-3, 1), (2, 2))]
    for _ in range(6):
        c, r = rng.normal(size=2) * 10, rng.uniform(0.01, 5)
        a = rng.uniform(-4, 4)
        out.append(CircleArc(c, r, a, a + rng.uniform(0.1, 6), ccw=bool(rng.integers(2))))
        phi = rng.uniform(0, 6)
        u = r * np.array([math.cos(phi), math.sin(phi)])
        out.append(CircleArc.from_frame(c, u, (-u[1], u[0]), a, a + 1.0))
        out.append(EllipseArc(c, (r, 0.3), (-0.2, 0.5 * r), a, a + 2.0))
    out.append(Bezier([(0, 0), (1, 0), (1, 1), (2, 1)]))
    out.append(Nurbs([(0, 0), (1, 2), (2, -1), (3, 1), (4, 0)], [0, 0, 0, 0.3, 0.6, 1, 1, 1], 2,
                     weights=[1, 2, 0.5, 1, 1]))
    return out


def test_points_at_is_each_curves_own_evaluation():
    curves = _curves()
    assert packable(curves).all()
    kind, off, data = pack(curves)
    rng = np.random.default_rng(1)
    idx = rng.integers(0, len(curves), 400)
    t = np.array([curves[i].t0 + rng.uniform() * (curves[i].t1 - curves[i].t0) for i in idx])
    for deriv in (False, True):
        got = points_at(kind, off, data, idx, t, deriv)
        want = np.array([(curves[i].tangent if deriv else curves[i].point)(s) for i, s in zip(idx, t)])
        assert np.array_equal(got, want)


def test_points_at_distance_is_the_per_curve_bisection():
    curves = _curves()
    curves.append(PyCurve(lambda t: np.array([t, t * t]), lambda t: np.array([1.0, 2 * t]), 0.0, 1.0))
    c = np.repeat(np.arange(len(curves)), 2)
    lo = np.array([(x.t0, x.t1) for x in curves]).ravel()
    hi = np.array([(x.t0 + 0.1 * (x.t1 - x.t0), x.t1 - 0.2 * (x.t1 - x.t0)) for x in curves]).ravel()
    v = np.array([x.point(s) for x, s in zip([curves[k] for k in c], lo)])
    rho = np.array([0.5 * np.hypot(*(curves[k].point(h) - p)) for k, h, p in zip(c, hi, v)])
    got = R._points_at_distance(curves, c, lo, hi, v, rho)
    want = np.array([R._point_at_distance(curves[k], a, b, p, r) for k, a, b, p, r in zip(c, lo, hi, v, rho)])
    arc = np.array([type(curves[k]) is CircleArc for k in c])
    assert arc.any() and (~arc).any()
    assert np.array_equal(got[~arc], want[~arc])  # the bisection, in bulk
    # circular arcs in closed form: on the arc, at the distance, where the bisection ends
    scale = np.abs(v).max(axis=1) + rho
    assert np.allclose(got[arc], want[arc], rtol=0, atol=1e-12 * scale[arc].max())
    for k, g in zip(c[arc], got[arc]):
        assert abs(np.hypot(*(g - curves[k].center)) - curves[k].radius) <= 1e-12 * (curves[k].radius + np.abs(curves[k].center).max())
    assert np.allclose(np.hypot(*(got - v).T), rho, rtol=1e-9)


def test_arc_sub_is_from_frame():
    for arc in (c for c in _curves() if type(c) is CircleArc):
        ta, tb = arc.t0 + 0.25 * (arc.t1 - arc.t0), arc.t1 - 0.125 * (arc.t1 - arc.t0)
        a, b = arc.sub(ta, tb), CircleArc.from_frame(arc.center, arc.u, arc.v, ta, tb)
        for f in ("center", "u", "v", "_record"):
            assert np.array_equal(getattr(a, f), getattr(b, f))
        assert (a.radius, a.ccw, a.t0, a.t1) == (b.radius, b.ccw, b.t0, b.t1)
        assert np.array_equal(a.point(np.linspace(ta, tb, 7)), b.point(np.linspace(ta, tb, 7)))


def test_presplit_is_the_per_curve_split():
    """Pieces, cut points and ends as cutting one curve at a time gives them (the old loop)."""
    from cad_cornerlop.prcc import PRCC

    arc = CircleArc((0, 0), 1.0, 0.0, math.pi)
    ell = EllipseArc((0, -1.0), (1.0, 0.0), (0.0, 0.5), math.pi, 2 * math.pi)
    hole = CircleArc((0, 0), 0.3, 0.0, 2 * math.pi)
    c = PRCC.from_faces([[[arc, Line((-1, 0), (-1, -1)), ell, Line((1, -1), (1, 0))], [hole]]])
    c.curves.append(c.curves.pop(2))  # the ellipse last, a line first after the arc: any order
    c.ends = np.r_[c.ends[:2], c.ends[3:], c.ends[2:3]]
    for tau in (0.5, 0.2):
        out = c.presplit(tau)
        pts, ends, pieces, n = [c.points], [], [], len(c.points)
        for k, curve in enumerate(c.curves):
            cuts = curve.presplit(tau)
            ids = np.r_[c.ends[k, 0], n + np.arange(len(cuts)), c.ends[k, 1]]
            pts.append(curve.point(cuts).reshape(-1, 2))
            n += len(cuts)
            t = np.r_[curve.t0, cuts, curve.t1]
            pieces += [(type(curve), t[i], t[i + 1]) for i in range(len(t) - 1)]
            ends += [ids[i:i + 2] for i in range(len(t) - 1)]
        assert np.array_equal(out.points, np.concatenate(pts))
        assert np.array_equal(out.ends, np.array(ends))
        assert [(type(p), p.t0, p.t1) for p in out.curves] == pieces
        assert len(out.curves) > len(c.curves) + 10
        ends_xy = np.array([p.point([p.t0, p.t1]) for p in out.curves])
        assert np.allclose(out.points[out.ends], ends_xy, rtol=0, atol=1e-12)


def test_box_grid_finds_what_shapely_strtree_finds():
    """The validation's broad phase: the same closed-box overlaps and point-in-box hits as
    GEOS's envelope tests, on boxes of very different sizes, touching and degenerate ones."""
    import shapely

    from cad_cornerlop.prcc.broadphase import BoxGrid

    rng = np.random.default_rng(3)
    for _ in range(8):
        m = int(rng.integers(2, 1500))
        c = rng.normal(size=(m, 2)) * rng.uniform(0.1, 100)
        e = np.abs(rng.standard_cauchy(size=(m, 2))) * rng.uniform(1e-3, 1)
        e[rng.uniform(size=m) < 0.1] = 0.0  # points as boxes
        lo, hi = c - e, c + e
        k = m // 4
        lo[:k, 0] = np.minimum(hi[k:2 * k, 0], hi[:k, 0])  # edges exactly touching
        pts = np.r_[c[:30], lo[:30], hi[-30:], rng.normal(size=(30, 2)) * 100]
        boxes = shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])
        tree = shapely.STRtree(boxes)
        i, j = tree.query(boxes)
        want = sorted((a, b) for a, b in zip(i.tolist(), j.tolist()) if a < b)
        grid = BoxGrid(lo, hi)
        assert list(zip(*(x.tolist() for x in grid.pairs()))) == want
        p, s = tree.query(shapely.points(pts))
        assert list(zip(*(x.tolist() for x in grid.containing(pts)))) == sorted(zip(p.tolist(), s.tolist()))
        assert len(want) > 0
