"""The quality settings (issue 15): kappa 30, size-evening ODT sweeps, curve edges at the size.

Every mesh here goes through Mesh.verify() (conftest: exact Delaunay, conformity, Lemma 6); the
accuracy per element against gmsh is measured by ``python -m cad_cornerlop.bench quality``.
"""

import math

import build123d as bd
import cadquery as cq
import numpy as np
import pytest
import shapely

import cad_cornerlop as cl
from cad_cornerlop.curves import CircleArc, Line
from cad_cornerlop.prcc import PRCC
from cad_cornerlop.bench.quality import CANDIDATES, RECOMMENDED, area_cv, min_angles
from cad_cornerlop.options import Options
from cad_cornerlop.verify import explain

from shapes import tangent_figure4, wedge

#: What the "quality" preset is to hold (the benchmark's recommended candidate).
QUALITY = CANDIDATES[RECOMMENDED]


def _cq_plate():
    return (cq.Sketch().rect(4.0, 2.0).vertices().fillet(0.3)
            .push([(-1.2, 0.4), (1.2, -0.4)]).circle(0.25, mode="s")
            .push([(0.0, -0.3)]).slot(1.0, 0.3, angle=20, mode="s").reset())


def _b123d_bracket():
    with bd.BuildSketch() as s:
        bd.Rectangle(3.0, 2.0)
        bd.fillet(s.vertices(), 0.4)
        bd.Circle(0.45, mode=bd.Mode.SUBTRACT)
        with bd.Locations((1.0, 0.5)):
            bd.Ellipse(0.3, 0.15, mode=bd.Mode.SUBTRACT)
    return s.sketch


def _cq_spline_face():
    pts = [(0, 0), (2.0, -0.3), (3.0, 0.8), (1.5, 2.0), (-0.5, 1.2)]
    return cq.Sketch().face(cq.Workplane().spline(pts, periodic=True).close().wires().val()).reset()


def _outside(m):
    """Triangles not within 2 d(p) of a lopped corner p (Lemma 6(2)'s zone)."""
    return explain(m, np.arange(m.n_triangles)) < 0


def _curve_edge_lengths(m):
    return np.hypot(*(m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]).T)


@pytest.mark.parametrize("face, area", [(_cq_plate, 4e-3), (_b123d_bracket, 3e-3),
                                        (_cq_spline_face, 3e-3)])
def test_quality_settings_on_cad_faces(face, area):
    """CAD faces (CadQuery, build123d; arcs, an ellipse, a spline): no triangle below 30 deg
    outside the lopped zones, the mesh verifies, curve edges keep to the side of the
    equilateral triangle at the bound, and the areas are more even than the default's."""
    src = face()
    m = cl.mesh(src, max_area=area, **QUALITY)
    assert m.verify().ok and m.completed
    out = _outside(m)
    assert out.mean() > 0.95
    assert min_angles(m.points, m.triangles)[out].min() >= 30.0 - 1e-9
    side = math.sqrt(4.0 * area / math.sqrt(3.0))
    assert _curve_edge_lengths(m).max() <= QUALITY["curve_size"] * side * (1 + 1e-9)
    plain = cl.mesh(src, max_area=area, min_angle=QUALITY["min_angle"], odt=0, curve_size=None)
    assert _curve_edge_lengths(plain).max() > side  # so the bound above did something
    assert area_cv(m.points, m.triangles) < 0.75 * area_cv(plain.points, plain.triangles)


def test_odt_moves_points_and_keeps_the_area_bound_and_kappa():
    """ODT sweeps move Steiner points (not the input points, points on curves stay on them) and
    keep kappa and the area bound; the triangle areas come out more even."""
    box = [Line((0, 0), (2, 0)), Line((2, 0), (2, 1)), Line((2, 1), (0, 1)), Line((0, 1), (0, 0))]
    g = PRCC.from_faces([[box, [CircleArc((0.7, 0.5), 0.25, 0, 2 * math.pi)]]])
    plain = cl.mesh(g, max_area=2e-3, min_angle=30, odt=0)
    even = cl.mesh(g, max_area=2e-3, min_angle=30, odt=3)
    assert even.verify().ok
    assert min_angles(even.points, even.triangles).min() >= 30.0 - 1e-9
    p = even.points[even.triangles]
    a = 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
               - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    # the domain covered, plus the segments between the hole's chords and the circle (each
    # chord within max_deflection = 1e-3 of the model size of the circle)
    exact = 2.0 - math.pi * 0.25**2
    assert a.max() <= 2e-3 and exact < a.sum() < exact + 2e-3 * math.hypot(2, 1) * 0.5 * math.pi
    assert np.array_equal(even.points[:even.n_input], plain.points[:plain.n_input])
    assert area_cv(even.points, even.triangles) < 0.7 * area_cv(plain.points, plain.triangles)
    before = {tuple(q) for q in plain.points}
    assert sum(tuple(q) not in before for q in even.points) > 0.5 * even.n_points
    on = np.unique(even.edges[even.edge_curve == 4])  # points on the hole: on the exact circle
    assert len(on) > 20
    assert np.abs(np.hypot(*(even.points[on] - (0.7, 0.5)).T) - 0.25).max() < 1e-15


@pytest.mark.parametrize("prcc", [wedge(5.0), tangent_figure4()], ids=["wedge5", "figure4"])
def test_quality_settings_next_to_acute_corners_and_tangencies(prcc):
    """Without a size bound (curve_size then bounds nothing) on inputs Algorithm 1 lops: the
    mesh verifies (Lemma 6 explains every triangle below 30 deg)."""
    m = cl.mesh(prcc, **QUALITY)
    assert m.verify().ok and len(m.quality().unexplained) == 0


def test_curve_size_follows_a_size_function():
    """With size(x, y), every curve edge is at most curve_size times the size along it (linear
    size on straight sides: the least of it over each piece is at one of its ends)."""
    size = lambda x, y: 0.03 + 0.1 * x  # noqa: E731
    m = cl.mesh(shapely.box(0, 0, 1, 1), size=size, curve_size=0.8, odt=0)
    mid = 0.5 * (m.points[m.edges[:, 0]] + m.points[m.edges[:, 1]])
    ell = _curve_edge_lengths(m)
    assert (ell <= 0.8 * size(mid[:, 0], mid[:, 1]) * (1 + 1e-9) + 0.5 * 0.1 * ell).all()
    assert ell.max() > 0.3 * 0.8 * 0.13  # graded: the long edges are where the size is large


@pytest.mark.parametrize("field, bad", [("odt", -1), ("odt", 2.5), ("odt", True), ("odt", "3"),
                                        ("curve_size", 0.0), ("curve_size", -1.0),
                                        ("curve_size", math.nan), ("curve_size", "1"),
                                        ("curve_size", True), ("curve_size", math.inf)])
def test_bad_quality_values_are_refused(field, bad):
    with pytest.raises(ValueError, match=field):
        Options(**{field: bad})
    with pytest.raises(ValueError, match=field):
        cl.mesh(shapely.box(0, 0, 1, 1), **{field: bad})
