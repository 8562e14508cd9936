"""The real-world sketch corpus of issue 13 (tests/cad_corpus.py), checked against OCC itself.

"mesh" cases must mesh and agree with their OCC faces by tests/occ_check.py (area, centroids
inside, boundary vertices on the OCC edges, chord lengths per edge, regions = faces), a check
that never reads the PRCC. "refuse" cases must raise a cad_cornerlop error naming the problem.
The controls at the end show the checker failing on wrong meshes (a hole meshed as material, a
lost hole, swapped regions, a boundary vertex off its curve).
"""

import os
import re

import numpy as np
import pytest

import cad_corpus
import cad_cornerlop as cl
from cad_cornerlop.errors import CornerlopError
from occ_check import CheckFailed, check_mesh, face_area, occ_faces

XY = (np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
CASES = {c.name: c for c in cad_corpus.CASES}


def _cleanup(source):
    if isinstance(source, str) and os.path.basename(source).startswith("cornerlop_corpus_"):
        os.remove(source)


def mesh_case(c):
    """``(mesh, truth faces)`` of a "mesh" case at its small max_area (a file it wrote, removed)."""
    source = c.build()
    try:
        faces = (c.truth or occ_faces)(source)
        area = sum(face_area(f) for f in faces)
        return cl.mesh(source, max_area=area / c.n_tri, **c.options), faces
    finally:
        _cleanup(source)


def test_corpus_size():
    assert len(CASES) >= 45
    assert sum(c.expect == "mesh" for c in CASES.values()) >= 40
    assert sum(c.expect == "refuse" for c in CASES.values()) >= 5


@pytest.mark.parametrize("name", [c.name for c in cad_corpus.CASES if c.expect == "mesh"])
@pytest.mark.slow
def test_meshes_like_occ(name):
    m, faces = mesh_case(CASES[name])
    check_mesh(faces, m, plane=XY)


@pytest.mark.parametrize("name", [c.name for c in cad_corpus.CASES if c.expect == "refuse"])
def test_refused(name):
    c = CASES[name]
    source = c.build()
    try:
        with pytest.raises(CornerlopError) as exc:
            m = cl.mesh(source, max_area=0.05, **c.options)
            pytest.fail(f"{name} ({c.why}) was meshed: {m.n_triangles} triangles")
    finally:
        _cleanup(source)
    msg = str(exc.value)
    assert re.search(c.match, msg, re.IGNORECASE), f"the message does not name the problem ({c.why}): {msg}"
    assert not re.search(r"np\.float|array\(", msg), f"the message prints numpy reprs: {msg}"


# ---------------------------------------------------------------------------------------------
# controls: the checker fails on wrong meshes


def test_control_hole_meshed_as_material():
    """The plate meshed without its hole, checked against the plate with the hole."""
    import cadquery as cq

    m = cl.mesh(cq.Sketch().rect(4, 2), max_area=0.03)
    with pytest.raises(CheckFailed):
        check_mesh(occ_faces(cq.Sketch().rect(4, 2).circle(0.5, mode="s")), m)


def test_control_one_small_hole_lost():
    """Eight of nine small holes: the area is within 1% (0.5%), the centroids catch it."""
    import cadquery as cq

    pts = [(x, y) for x in (-1.5, 0, 1.5) for y in (-1, 0, 1)]
    full = cq.Sketch().rect(6, 4).push(pts).circle(0.2, mode="s").reset()
    lost = cq.Sketch().rect(6, 4).push(pts[1:]).circle(0.2, mode="s").reset()
    faces = occ_faces(full)
    m = cl.mesh(lost, max_area=0.05)
    assert abs(m_area(m) - face_area(faces[0])) < 1e-2 * face_area(faces[0])
    with pytest.raises(CheckFailed):
        check_mesh(faces, m)


def test_control_hole_lost_mesh_hole_missing():
    """The plate with a hole meshed, checked against the plate without: the hole boundary is
    on no OCC edge of the face."""
    import cadquery as cq

    m = cl.mesh(cq.Sketch().rect(4, 2).circle(0.5, mode="s"), max_area=0.03)
    with pytest.raises(CheckFailed):
        check_mesh(occ_faces(cq.Sketch().rect(4, 2)), m)


def test_control_regions_swapped():
    """Two equal squares sharing an edge: the check passes in the documented order (region r =
    face r) and fails with the two swapped (same areas, same lengths: the edges and centroids
    tell them apart)."""
    c = CASES["faces_two_adjacent"]
    m, faces = mesh_case(c)
    check_mesh(faces, m)
    with pytest.raises(CheckFailed):
        check_mesh(faces[::-1], m)
    m.regions = 1 - m.regions
    with pytest.raises(CheckFailed):
        check_mesh(faces, m)


def test_control_boundary_vertex_off_curve():
    """One boundary vertex of a disk mesh moved 1e-6 along the radius: off the OCC circle."""
    import cadquery as cq

    s = cq.Sketch().circle(1.0)
    m = cl.mesh(s, max_area=0.02)
    faces = occ_faces(s)
    check_mesh(faces, m)
    r = np.hypot(*m.points.T)
    k = int(np.argmax(r))
    m.points = m.points.copy()
    m.points[k] *= 1 + 1e-6
    with pytest.raises(CheckFailed, match="no OCC edge"):
        check_mesh(faces, m)


def m_area(m):
    p = m.points[m.triangles]
    return float(0.5 * np.sum((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                              - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])))


# ---------------------------------------------------------------------------------------------
# found by the random-sketch stress test, at the default options (the corpus meshes finer)


def _overlapping_circle_ellipse():
    """Three faces from mode="a" overlaps: a lens of 3.3e-5 between the circle and the ellipse
    in a model 8 across (the stress test's seed 58)."""
    import cadquery as cq

    return (cq.Sketch().push([(0.95, 1.93)]).circle(1.08).reset()
            .push([(-0.20, -0.59)]).ellipse(2.61, 0.6 * 2.61).reset()
            .push([(0, 0)]).circle(0.3, mode="s").reset())


def test_small_face_keeps_its_area_at_the_defaults():
    sketch = _overlapping_circle_ellipse()
    faces = occ_faces(sketch)
    assert len(faces) == 3 and min(face_area(f) for f in faces) < 1e-4
    from cad_cornerlop.options import FACE_DEFLECTION_REL

    rep = check_mesh(faces, cl.mesh(sketch), plane=XY)  # within 1% per face
    assert max(f["area_err"] for f in rep.faces) < 0.67 * FACE_DEFLECTION_REL  # the bound


def test_control_small_face_without_its_own_deflection_bound(monkeypatch):
    """The control: with the chordal tolerance from the model size alone (before), the lens
    lost 14% of its area to its chords."""
    from cad_cornerlop.refine import driver

    monkeypatch.setattr(driver, "FACE_DEFLECTION_REL", np.inf)
    sketch = _overlapping_circle_ellipse()
    with pytest.raises(CheckFailed, match=r"face 1: mesh area .*relative error 0\.1"):
        check_mesh(occ_faces(sketch), cl.mesh(sketch), plane=XY)


def _tiny_star(holes=True):
    """A filleted star with two holes, 6e-4 across: OCC's classifiers, with their absolute
    1e-7 tolerances, called points well inside it OUT (the stress test's seed 230)."""
    import math

    import cadquery as cq

    f = 1e-4
    pts = [((3.98 if i % 2 == 0 else 3.98 * 0.68) * f * math.cos(i * math.pi / 3),
            (3.98 if i % 2 == 0 else 3.98 * 0.68) * f * math.sin(i * math.pi / 3)) for i in range(6)]
    s = cq.Sketch().polygon(pts + [pts[0]])
    if holes:
        s = (s.push([(0.8 * f, 0.0)]).regularPolygon(0.602 * f, 8, mode="s").reset()
             .push([(-0.6 * f, 0.3 * f)]).slot(1.46 * f, 0.729 * f, mode="s").reset())
    return s.vertices(">Y or <X").fillet(0.323 * f)


def test_tiny_part_checks_against_occ():
    sketch = _tiny_star()
    check_mesh(occ_faces(sketch), cl.mesh(sketch), plane=XY)


def test_control_tiny_part_meshed_without_its_holes():
    with pytest.raises(CheckFailed):
        check_mesh(occ_faces(_tiny_star()), cl.mesh(_tiny_star(holes=False)), plane=XY)


def test_far_part_verifies():
    """1e6 from the origin a vertex is on its curve to the rounding of its coordinates (a unit
    in the last place is 1.2e-10), more than 1e-12 of a model 8 across, all verify() allowed."""
    import cadquery as cq

    s = (cq.Sketch().push([(-1.13, -1.33)]).circle(2.34).reset().push([(-1.63, 1.03)]).circle(2.61)
         .reset().push([(0, 0)]).circle(0.3, mode="s").reset())
    s = cq.Compound.makeCompound([f.translate(cq.Vector(9.8e5, 1.8e5, 0)) for f in s.faces().vals()])
    m = cl.mesh(s)
    rep = m.verify()
    assert rep.checked["max_input_off_curve"] > 1e-12 * 8.0  # the case the old bound refused (size ~8)
    check_mesh(occ_faces(s), m, plane=XY)


def _near_tangent_hole():
    """A disk with a hole 1.6e-8 from internal tangency, inside OCC's 1e-7 vertex tolerance: the
    two circles are taken to touch, the point where they do is 6e-9 off each (seed 1000098)."""
    import cadquery as cq

    R, r = 4.28, 0.614
    return cq.Sketch().circle(R).push([(R - r - 1.62e-8, 0.0)]).circle(r, mode="s").reset()


def test_near_tangent_hole_verifies_within_the_complex_tolerance():
    sketch = _near_tangent_hole()
    m = cl.mesh(sketch)
    rep = m.verify()
    assert 1e-9 < rep.checked["max_input_off_curve"] <= m.prcc.tol
    assert rep.checked["max_off_curve"] <= 1e-12 * 8.56  # the refinement's own points: exact
    check_mesh(occ_faces(sketch), m, plane=XY)


def test_control_points_moved_off_their_curves_fail_verify():
    from dataclasses import replace

    from cad_cornerlop.verify import VerificationError

    m = cl.mesh(_near_tangent_hole())
    on_curve = np.unique(m.edges.ravel())
    given, steiner = on_curve[on_curve < len(m.prcc.points)], on_curve[on_curve >= len(m.prcc.points)]
    for v, by, what in ((given[0], 10 * m.prcc.tol, "input points lie"),
                        (steiner[0], 1e-9, "curve vertices lie")):
        moved = m.points.copy()
        moved[v] += by / np.sqrt(2)
        with pytest.raises(VerificationError, match=what):
            replace(m, points=moved).verify()


def test_faces_whose_occ_area_is_rounded_mesh():
    """OCC's own area was the one off: a disk 1e7 from the origin (0.2827433402 for
    0.2827433388: OCC integrates about its origin) and a 5.4e-6 sliver of a mode="a" sketch 5
    across (2e-9 of it: OCC's 1e-12 is relative to the terms it sums). Both were refused as
    "an edge of the face was lost"; a lost hole is still refused (test_cad.py's
    test_cross_check_refuses_a_complex_that_disagrees_with_occ)."""
    import cadquery as cq

    disk = cq.Sketch().circle(0.3).reset().faces().val().translate(cq.Vector(1e7, 0, 0))
    sliver = (cq.Sketch().push([(0.3941244436756097, 0.4229581442057322)])
              .rect(4.041380105234998, 2.020690052617499).reset()
              .push([(-0.6247428836549673, -0.33802428786003125)])
              .rect(2.4149307563132143, 1.2074653781566071).reset()
              .push([(-0.22118685686001127, -1.1007697342910103)])
              .ellipse(1.1710414737275259, 0.7026248842365155).reset())
    for obj in (disk, sliver):
        faces = occ_faces(obj)
        m = cl.mesh(obj)
        m.verify()
        check_mesh(faces, m, plane=XY)
    assert min(face_area(f) for f in occ_faces(sliver)) < 1e-5


def test_long_run_of_boundary_splits_does_not_overrun_the_relabel_list():
    """Stress seed 8003505: a rectangle and two slots in mode="a", cleaned, meshed at the
    defaults. Its long run of rule 11 and 12 splits before a relabelling listed triangle slots
    again and again, past the list's array: heap corruption, the process aborted (also before
    this stop's changes). Now the list is compacted when full; the mesh verifies and agrees
    with OCC."""
    import cadquery as cq

    s = (cq.Sketch().push([(0.9734827382723803, -1.3369240693806126)])
         .rect(2 * 1.4303073307810246, 1.4303073307810246).reset()
         .push([(1.6251750522716817, -1.4652122349738939)])
         .slot(2 * 1.688149014383161, 1.688149014383161).reset()
         .push([(-0.4722766767929203, -1.3890623948968068)])
         .slot(2 * 1.2203186610772927, 1.2203186610772927).reset().clean())
    m = cl.mesh(s)
    m.verify()
    check_mesh(occ_faces(s), m, plane=XY)
