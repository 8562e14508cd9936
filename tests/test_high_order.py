"""Second-order elements (cad_cornerlop/high_order.py): midpoints on the exact curve at the
arc-length midpoint, the Jacobian repair, checked against closed forms and scipy's quadrature."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import quad

import cad_cornerlop as cl
from cad_cornerlop.curves import CircleArc, EllipseArc
from cad_cornerlop.high_order import elevate, jacobian_bernstein
from cad_cornerlop.result import Mesh


def test_ellipse_midpoints_halve_the_arc_length():
    """An ellipse's parameter is not its arc length: each boundary midpoint must split its edge's
    arc into halves, measured here by scipy's adaptive quadrature of |P'(t)|."""
    a, b = 1.0, 0.4
    ell = EllipseArc(center=(0.0, 0.0), u=(a, 0.0), v=(0.0, b), t0=0.0, t1=2 * np.pi)
    m = cl.mesh(cl.PRCC.from_faces([[[ell]]]), max_area=0.02, order=2)
    m.verify()
    speed = lambda t: np.hypot(a * np.sin(t), b * np.cos(t))  # noqa: E731
    pts = m.points
    worst, param_mid_off = 0.0, 0.0
    for (i, j, k), (ta, tb) in zip(m.edges, m.edge_param):
        mid = pts[k]
        assert abs((mid[0] / a) ** 2 + (mid[1] / b) ** 2 - 1) < 1e-14  # on the ellipse
        tm = np.arctan2(mid[1] / b, mid[0] / a) % (2 * np.pi)
        tm = tm if ta - 1e-9 <= tm <= tb + 1e-9 else tm + 2 * np.pi
        first, second = quad(speed, ta, tm, epsabs=0, epsrel=1e-13)[0], quad(speed, tm, tb, epsabs=0, epsrel=1e-13)[0]
        worst = max(worst, abs(first - second) / (first + second))
        param_mid_off = max(param_mid_off, abs(tm - 0.5 * (ta + tb)) / (tb - ta))
    assert worst < 1e-12
    assert param_mid_off > 1e-3  # so the test would see a parameter midpoint used instead


def _one_triangle(apex):
    """One triangle (0, 0), (1, 0), ``apex`` whose bottom side lies on a circle arc bulging up to
    y = 0.283 (centre (0.5, -0.3)): past an apex at height 0.1, the P2 element folds over."""
    c = np.array([0.5, -0.3])
    arc = CircleArc(center=c, radius=float(np.hypot(0.5, 0.3)), t0=np.arctan2(0.3, 0.5), t1=np.arctan2(0.3, -0.5))
    pts = np.array([[0.0, 0.0], [1.0, 0.0], apex])
    return Mesh(points=pts, triangles=np.array([[0, 1, 2]]), regions=np.array([0]),
                edges=np.array([[1, 0]]), edge_curve=np.array([0]), edge_param=np.array([[arc.t0, arc.t1]]),
                curve_source=np.array([0]), region_names=["r"], prcc=SimpleNamespace(curves=[arc]))


def test_folded_element_is_straightened_and_counted():
    low = elevate(_one_triangle((0.5, 0.1)))
    assert low.stats["straightened"] == 1 and low.stats["straightened_edges"] == [0]
    np.testing.assert_allclose(low.points[low.edges[0, 2]], [0.5, 0.0], atol=1e-15)
    assert jacobian_bernstein(low.points[low.triangles]).min() > 0
    # the control: a tall triangle keeps its curved side, midpoint on the arc's top
    high = elevate(_one_triangle((0.5, 1.0)))
    assert high.stats["straightened"] == 0
    top = 0.5 * np.hypot(0.5, 0.3) * 2 - 0.3
    np.testing.assert_allclose(high.points[high.edges[0, 2]], [0.5, top], atol=1e-15)
    # with the curved side the low triangle's Jacobian changes sign inside it: sampled directly
    p = low.points[low.triangles][0].copy()
    p[3] = [0.5, top]
    xi, eta = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41))
    keep = xi + eta <= 1
    xi, eta = xi[keep], eta[keep]
    l0 = 1 - xi - eta
    # dx/dxi and dx/deta of the P2 map (nodes 0..5 in gmsh's order)
    dxi = ((4 * xi - 1)[:, None] * p[1] - (4 * l0 - 1)[:, None] * p[0] + 4 * ((l0 - xi)[:, None] * p[3]
           + eta[:, None] * (p[4] - p[5])))
    deta = ((4 * eta - 1)[:, None] * p[2] - (4 * l0 - 1)[:, None] * p[0] + 4 * ((l0 - eta)[:, None] * p[5]
            + xi[:, None] * (p[4] - p[3])))
    det = dxi[:, 0] * deta[:, 1] - dxi[:, 1] * deta[:, 0]
    assert det.min() < 0 < det.max()


def test_bernstein_coefficients_bound_the_jacobian():
    """min of the Bernstein coefficients <= min of det J sampled (sufficient test), equal at the
    vertices; on random curved triangles."""
    rng = np.random.default_rng(3)
    p = np.array([[0.0, 0], [1, 0], [0, 1]])
    mids = 0.5 * (p[[0, 1, 2]] + p[[1, 2, 0]])
    tri = np.concatenate([np.broadcast_to(p, (200, 3, 2)), mids + rng.normal(0, 0.15, (200, 3, 2))], 1)
    coeff = jacobian_bernstein(tri)
    xi, eta = np.meshgrid(np.linspace(0, 1, 21), np.linspace(0, 1, 21))
    keep = xi + eta <= 1
    xi, eta, l0 = xi[keep], eta[keep], 1 - xi[keep] - eta[keep]
    for q, c in zip(tri, coeff):
        dxi = ((4 * xi - 1)[:, None] * q[1] - (4 * l0 - 1)[:, None] * q[0]
               + 4 * ((l0 - xi)[:, None] * q[3] + eta[:, None] * (q[4] - q[5])))
        deta = ((4 * eta - 1)[:, None] * q[2] - (4 * l0 - 1)[:, None] * q[0]
                + 4 * ((l0 - eta)[:, None] * q[5] + xi[:, None] * (q[4] - q[3])))
        det = dxi[:, 0] * deta[:, 1] - dxi[:, 1] * deta[:, 0]
        assert c.min() <= det.min() + 1e-12
        corners = [np.flatnonzero((xi == 0) & (eta == 0))[0], np.flatnonzero(xi == 1)[0], np.flatnonzero(eta == 1)[0]]
        np.testing.assert_allclose(c[:3], det[corners], atol=1e-12)


def test_mesh_order_parameter_is_checked():
    import shapely

    from cad_cornerlop.errors import InputError

    with pytest.raises(InputError, match="order"):
        cl.mesh(shapely.box(0, 0, 1, 1), order=3)
