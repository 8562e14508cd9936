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
    outside the lopped zones, the mesh verifies, curve edges keep to curve_size times the side
    of the equilateral triangle at the bound, and the ODT sweeps make the areas more even than
    the same settings without them. (Against curve_size=None the areas need not be more even
    on faces this small: curve edges between 0.4 and 0.8 of the side grade the mesh toward
    the boundary; the bracket at 3e-3 gives area CV 0.252 against 0.246 with neither.)"""
    src = face()
    m = cl.mesh(src, max_area=area, **QUALITY)
    assert m.verify().ok and m.completed
    out = _outside(m)
    assert out.mean() > 0.95
    assert min_angles(m.points, m.triangles)[out].min() >= 30.0 - 1e-9
    side = math.sqrt(4.0 * area / math.sqrt(3.0))
    assert _curve_edge_lengths(m).max() <= QUALITY["curve_size"] * side * (1 + 1e-9)
    plain = cl.mesh(src, max_area=area, min_angle=QUALITY["min_angle"], odt=0, curve_size=None)
    assert _curve_edge_lengths(plain).max() > QUALITY["curve_size"] * side  # the bound did something
    no_odt = cl.mesh(src, max_area=area, **{**QUALITY, "odt": 0})
    assert area_cv(m.points, m.triangles) < 0.75 * area_cv(no_odt.points, no_odt.triangles)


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


def _not_locally_delaunay(xy, tri, nbr, subcurves):
    """Interior edges (not subcurves, no ghost on either side) whose apex across lies strictly
    inside the circumcircle of the triangle on this side (exact signs): (t, i) pairs."""
    from cad_cornerlop.engine._predicates import incircle_many

    live = (tri >= 0).all(1)
    t, i = np.nonzero(live[:, None] & (nbr >= 0))
    u = nbr[t, i]
    ok = live[u]
    t, i, u = t[ok], i[ok], u[ok]
    b, c = tri[t, (i + 1) % 3], tri[t, (i + 2) % 3]
    keys = {(min(p, q), max(p, q)) for p, q in subcurves}
    free = np.array([(min(p, q), max(p, q)) not in keys for p, q in zip(b, c)], bool)
    t, i, u, b, c = t[free], i[free], u[free], b[free], c[free]
    across = tri[u]
    d = np.where((across != b[:, None]) & (across != c[:, None]), across, -1).max(1)
    a = tri[t, i]
    bad = incircle_many(xy[a], xy[b], xy[c], xy[d]) > 0
    return list(zip(t[bad], i[bad]))


def test_the_odt_sweeps_leave_the_triangulation_delaunay(monkeypatch):
    """The ODT stage's flips (only the failing edges of a moved star go on the stack) leave
    every interior edge locally Delaunay before rules 11-13 run again; a two-triangle quad
    with the wrong diagonal is the control the check must catch."""
    from cad_cornerlop.refine import driver
    from cad_cornerlop.refine import _state as S

    xy = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.2)])
    tri = np.array([(0, 1, 3), (1, 2, 3)])  # diagonal 1-3: point 2 is inside the circle of 013
    nbr = np.array([(1, -1, -1), (-1, 0, -1)])
    assert _not_locally_delaunay(xy, tri, nbr, []) == [(0, 0), (1, 1)]
    assert _not_locally_delaunay(xy, tri, nbr, [(1, 3)]) == []  # a subcurve is not flipped

    seen = []
    odt = driver._odt

    def checked(st, acute, min_angle, sweeps):
        touched = odt(st, acute, min_angle, sweeps)
        nt, ns = int(st.cnt[S.NT]), int(st.cnt[S.NS])
        live = st.sc[:ns] >= 0
        seen.append(_not_locally_delaunay(st.xy, st.tri[:nt], st.nbr[:nt],
                                          zip(st.sa[:ns][live], st.sb[:ns][live])))
        return touched

    monkeypatch.setattr(driver, "_odt", checked)
    m = cl.mesh(_cq_plate(), max_area=2e-3)
    assert m.verify().ok and seen == [[]]
