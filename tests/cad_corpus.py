"""A corpus of real-world sketches, drawn the way CadQuery and build123d users draw them (issue 13).

Each :class:`Case` has a name, a builder returning what a user would pass to ``cl.mesh`` (a
CadQuery / build123d / OCC object, a file path or a shapely polygon), the OCC faces that object
means (``truth``; by default the object's own faces) and what must happen:

- ``"mesh"``: the input is a valid planar region, so it must mesh and the mesh must agree with
  the OCC faces (``tests/occ_check.py``);
- ``"refuse"``: the input is not a region one can mesh (a self-intersecting wire, an open wire,
  a solid, a curved face, overlapping faces, a hole crossing its face's boundary), so it must be
  refused with a cad_cornerlop error.

The expectation of every case is decided from its geometry (written in ``why``), never from
what the code does today. The cases of the failure classes of issue 13 carry the issue's class
number in their name (``c1_``, ``c2_``, ...).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, field
from typing import Callable

import build123d as bd
import cadquery as cq
from OCP.BRepAlgoAPI import BRepAlgoAPI_Splitter
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.Geom import Geom_BezierCurve
from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pnt
from OCP.TColgp import TColgp_Array1OfPnt
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_ListOfShape

from occ_check import occ_faces


@dataclass(frozen=True)
class Case:
    """One corpus sketch.

    Attributes
    ----------
    name : str
    build : callable
        ``build() -> source`` for ``cl.mesh(source, ...)``.
    expect : {"mesh", "refuse"}
    why : str
        The geometric reason for ``expect`` (and what a wrong mesh would look like).
    truth : callable or None
        ``truth(source) -> list of TopoDS_Face``: the faces the mesh must reproduce, region r =
        face r; default :func:`occ_check.occ_faces` of the source.
    n_tri : int
        Rough number of triangles wanted: ``max_area`` is the faces' area over this.
    options : dict
        Extra ``cl.mesh`` options.
    match : str or None
        For a "refuse" case: a regular expression (case-insensitive) the error message must
        match, i.e. the words that name the problem.
    """

    name: str
    build: Callable
    expect: str
    why: str
    truth: Callable | None = None
    n_tri: int = 300
    options: dict = field(default_factory=dict)
    match: str | None = None


CASES: list[Case] = []


def case(name, expect, why, *, truth=None, n_tri=300, match=None, **options):
    """Decorator: register the builder below as a corpus case."""
    assert expect in ("mesh", "refuse")
    assert (match is not None) == (expect == "refuse"), name

    def register(build):
        assert all(c.name != name for c in CASES), name
        CASES.append(Case(name, build, expect, why, truth, n_tri, options, match))
        return build

    return register


# ---------------------------------------------------------------------------------------------
# helpers (OCC and CadQuery primitives only)


def _pnt(p):
    return gp_Pnt(float(p[0]), float(p[1]), 0.0 if len(p) < 3 else float(p[2]))


def _line(a, b):
    return BRepBuilderAPI_MakeEdge(_pnt(a), _pnt(b)).Edge()


def _circle_edge(c, r):
    return BRepBuilderAPI_MakeEdge(gp_Circ(gp_Ax2(_pnt(c), gp_Dir(0, 0, 1)), r)).Edge()


def _bezier_edge(poles):
    arr = TColgp_Array1OfPnt(1, len(poles))
    for i, p in enumerate(poles):
        arr.SetValue(i + 1, _pnt(p))
    return BRepBuilderAPI_MakeEdge(Geom_BezierCurve(arr)).Edge()


def _wire(edges):
    mk = BRepBuilderAPI_MakeWire()
    for e in edges:
        mk.Add(e)
    assert mk.IsDone(), "wire not made"
    return mk.Wire()


def _poly_wire(pts):
    return _wire([_line(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))])


def _face(outer, *holes):
    """A planar face from an outer wire and hole wires (reversed so they run clockwise)."""
    mk = BRepBuilderAPI_MakeFace(outer, True)
    for h in holes:
        mk.Add(TopoDS.Wire_s(h.Reversed()))
    assert mk.IsDone(), "face not made"
    from OCP.ShapeFix import ShapeFix_Face

    fix = ShapeFix_Face(mk.Face())
    fix.FixOrientation()
    fix.Perform()
    return fix.Face()


def _split(face, tools):
    """``face`` split by the edges ``tools`` (OCC's BRepAlgoAPI_Splitter): a compound of faces."""
    sp = BRepAlgoAPI_Splitter()
    args, tl = TopTools_ListOfShape(), TopTools_ListOfShape()
    args.Append(face)
    for t in tools:
        tl.Append(t)
    sp.SetArguments(args)
    sp.SetTools(tl)
    sp.Build()
    assert sp.IsDone(), "split failed"
    return sp.Shape()


def _wp_faces(wp):
    """The faces a Workplane's closed wires mean: the largest wire outside, the others holes."""
    wires = [w for w in wp.ctx.pendingWires] or [w for w in wp.vals() if isinstance(w, cq.Wire)]
    wires = sorted(wires, key=lambda w: -cq.Face.makeFromWires(w).Area())
    return [cq.Face.makeFromWires(wires[0], wires[1:]).wrapped]


def _tmp(suffix):
    fd, path = tempfile.mkstemp(suffix=suffix, prefix="cornerlop_corpus_")
    os.close(fd)
    return path


# ---------------------------------------------------------------------------------------------
# tutorial sketches (CadQuery)


@case("cq_rect_hole", "mesh", "a rectangle with a centred hole: the first Sketch tutorial")
def _():
    return cq.Sketch().rect(4, 2).circle(0.5, mode="s")


@case("cq_readme_plate", "mesh", "rounded rectangle with two holes (the README's plate)")
def _():
    return (cq.Sketch().rect(4, 2).vertices().fillet(0.3)
            .push([(-1, 0), (1, 0)]).circle(0.3, mode="s").reset())


@case("cq_trapezoid", "mesh", "a trapezoid: four straight sides, two acute corners")
def _():
    return cq.Sketch().trapezoid(4, 2, 70)


@case("cq_hexagon_hole", "mesh", "a regular hexagon with a round hole (a nut)")
def _():
    return cq.Sketch().regularPolygon(1.0, 6).circle(0.45, mode="s")


@case("cq_rarray_holes", "mesh", "a 3 x 3 rectangular array of holes well inside a plate")
def _():
    return cq.Sketch().rect(6, 4).rarray(1.5, 1.0, 3, 3).circle(0.2, mode="s").reset()


@case("cq_polar_holes", "mesh", "a flange: disk, centre bore and six bolt holes on a circle")
def _():
    return (cq.Sketch().circle(2.0).circle(0.5, mode="s")
            .parray(1.3, 0, 360, 6).circle(0.25, mode="s").reset())


@case("cq_slots", "mesh", "two parallel slots cut from a plate (slot: two lines, two half circles)")
def _():
    return cq.Sketch().rect(6, 3).push([(0, 0.7), (0, -0.7)]).slot(2.0, 0.5, mode="s").reset()


@case("cq_slot_angled", "mesh", "one slot at 30 degrees in a square")
def _():
    return cq.Sketch().rect(5, 5).slot(3.0, 0.6, angle=30, mode="s")


@case("cq_fillet", "mesh", "a rectangle with all four corners filleted")
def _():
    return cq.Sketch().rect(3, 2).vertices().fillet(0.4)


@case("cq_chamfer", "mesh", "a rectangle with all four corners chamfered")
def _():
    return cq.Sketch().rect(3, 2).vertices().chamfer(0.4)


@case("cq_ellipse_hole", "mesh", "an ellipse with an elliptical hole at an angle")
def _():
    return cq.Sketch().ellipse(2.0, 1.0).ellipse(0.8, 0.3, angle=30, mode="s")


@case("cq_sketch_edges_assemble", "mesh", "the edge-mode Sketch: segments and an arc, closed and assembled")
def _():
    return cq.Sketch().segment((0, 0), (2, 0)).segment((2, 1)).arc((1, 1.5), (0, 1)).close().assemble()


@case("cq_sketch_hull", "mesh", "Sketch.hull of two circles and a segment (the CadQuery docs' example)")
def _():
    return cq.Sketch().arc((0, 0), 1.0, 0.0, 360.0).arc((1, 1.5), 0.5, 0.0, 360.0).segment((0.0, 2), (-1, 3.0)).hull()


@case("cq_sketch_intersect", "mesh", "a disk intersected with a square (mode='i'): four arcs and four lines")
def _():
    return cq.Sketch().circle(1.0).rect(1.5, 1.5, mode="i")


@case("cq_sketch_polygon_notch", "mesh", "Sketch.polygon with a V notch in its top (a reflex corner)")
def _():
    return cq.Sketch().polygon([(0, 0), (2, 0), (2, 1), (1, 0.4), (0, 1), (0, 0)])


@case("cq_wp_polyline", "mesh", "an L-shaped bracket as a closed Workplane polyline (reflex corner)",
      truth=_wp_faces)
def _():
    return cq.Workplane().polyline([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2.5), (0, 2.5)]).close()


@case("cq_wp_rect_circle", "mesh", "Workplane rect().circle(): the circle is a hole of the rectangle",
      truth=_wp_faces)
def _():
    return cq.Workplane().rect(3, 2).circle(0.5)


@case("cq_wp_spline", "mesh", "a closed B-spline (Workplane.spline(periodic=True)) blob", truth=_wp_faces)
def _():
    pts = [(1.0, 0.0), (0.4, 0.9), (-0.8, 0.7), (-1.0, -0.3), (0.0, -1.0)]
    return cq.Workplane().spline(pts, periodic=True).close()


@case("cq_wp_spline_line", "mesh", "a spline arch closed by a straight base line", truth=_wp_faces)
def _():
    return (cq.Workplane().moveTo(0, 0).lineTo(3, 0)
            .spline([(2.5, 1.0), (1.5, 1.6), (0.5, 0.9), (0, 0)], includeCurrent=True).close())


@case("cq_wp_polararray_holes", "mesh", "Workplane.polarArray: five holes on a circle in a square",
      truth=_wp_faces)
def _():
    return cq.Workplane().rect(4, 4).polarArray(1.2, 0, 360, 5).circle(0.25)


@case("cq_wp_slot2d", "mesh", "Workplane.slot2D at two points: two slots in a rectangle", truth=_wp_faces)
def _():
    return cq.Workplane().rect(5, 3).pushPoints([(0, 0.7), (0, -0.7)]).slot2D(2.5, 0.5)


# ---------------------------------------------------------------------------------------------
# build123d


@case("b3d_readme", "mesh", "build123d rectangle minus a circle (the README)")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(3, 2)
        bd.Circle(0.5, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("b3d_grid_holes", "mesh", "GridLocations: a 4 x 3 grid of holes")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(5, 4)
        with bd.GridLocations(1.1, 1.1, 4, 3):
            bd.Circle(0.2, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("b3d_polar_holes", "mesh", "PolarLocations: eight holes on a circle in a disk")
def _():
    with bd.BuildSketch() as s:
        bd.Circle(2.0)
        with bd.PolarLocations(1.3, 8):
            bd.Circle(0.2, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("b3d_slot_overall", "mesh", "SlotOverall cut from a rectangle")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(6, 3)
        bd.SlotOverall(3.0, 0.8, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("b3d_slot_c2c", "mesh", "two SlotCenterToCenter slots, one rotated")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(6, 4)
        with bd.Locations((-1.2, 0.8)):
            bd.SlotCenterToCenter(1.5, 0.5, mode=bd.Mode.SUBTRACT)
        with bd.Locations((1.2, -0.6)):
            bd.SlotCenterToCenter(1.5, 0.5, rotation=45, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("b3d_fillet", "mesh", "build123d fillet of every corner of a rectangle with a square hole")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(3, 2)
        bd.Rectangle(1, 0.5, mode=bd.Mode.SUBTRACT)
        bd.fillet(s.vertices(), 0.1)
    return s.sketch


@case("b3d_chamfer", "mesh", "build123d chamfer of the corners of a triangle")
def _():
    with bd.BuildSketch() as s:
        bd.RegularPolygon(1.5, 3)
        bd.chamfer(s.vertices(), 0.2)
    return s.sketch


@case("b3d_ellipse_splines", "mesh", "an ellipse minus an off-centre circle")
def _():
    with bd.BuildSketch() as s:
        bd.Ellipse(2.0, 1.2)
        with bd.Locations((0.8, 0)):
            bd.Circle(0.3, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("b3d_spline_face", "mesh", "build123d Spline and Line made into a face (make_face)")
def _():
    with bd.BuildSketch() as s:
        with bd.BuildLine():
            bd.Spline((0, 0), (1, 0.6), (2, 0.2), (3, 1.0))
            bd.Polyline((3, 1.0), (3, -1), (0, -1), (0, 0))
        bd.make_face()
    return s.sketch


@case("b3d_bezier_face", "mesh", "build123d Bezier arch closed by a line")
def _():
    with bd.BuildSketch() as s:
        with bd.BuildLine():
            bd.Bezier((0, 0), (0.5, 1.5), (2.5, 1.5), (3, 0))
            bd.Line((3, 0), (0, 0))
        bd.make_face()
    return s.sketch


@case("b3d_polyline_star", "mesh", "a five-pointed star polygon: acute tips, reflex inner corners")
def _():
    pts = []
    for k in range(10):
        r = 1.0 if k % 2 == 0 else 0.4
        a = math.pi / 2 + k * math.pi / 5
        pts.append((r * math.cos(a), r * math.sin(a)))
    with bd.BuildSketch() as s:
        with bd.BuildLine():
            bd.Polyline(*pts, close=True)
        bd.make_face()
    return s.sketch


# ---------------------------------------------------------------------------------------------
# text (letters with holes)


@case("b3d_text_AB", "mesh", "Text('AB'): letters with counters (holes), several faces", n_tri=600)
def _():
    with bd.BuildSketch() as s:
        bd.Text("AB", 2.0)
    return s.sketch


@case("b3d_text_O8", "mesh", "Text('O8'): one hole in O, two in 8", n_tri=600)
def _():
    with bd.BuildSketch() as s:
        bd.Text("O8", 2.0)
    return s.sketch


@case("cq_text_B", "mesh", "CadQuery text('B') extruded, its bottom face: a letter with two holes", n_tri=400)
def _():
    return cq.Workplane().text("B", 2.0, 0.2).faces("<Z").vals()


# ---------------------------------------------------------------------------------------------
# offsets


@case("cq_offset2d_rect", "mesh", "offset2D of a rectangle: lines joined by quarter arcs", truth=_wp_faces)
def _():
    return cq.Workplane().rect(2, 1).offset2D(0.3)


@case("cq_offset2d_ellipse", "mesh", "offset2D of an ellipse: an offset curve (not an ellipse)",
      truth=_wp_faces)
def _():
    return cq.Workplane().ellipse(2.0, 1.0).offset2D(0.25)


@case("b3d_offset_face_hole", "mesh", "build123d offset of a face with a hole, outwards")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(3, 2)
        bd.Circle(0.5, mode=bd.Mode.SUBTRACT)
        bd.offset(amount=0.2, kind=bd.Kind.ARC)
    return s.sketch


@case("b3d_offset_spline_inward", "mesh", "a spline face offset inwards (an offset curve of a spline)")
def _():
    with bd.BuildSketch() as s:
        with bd.BuildLine():
            bd.Spline((0, 0), (1, 0.8), (2, 0.3), (3, 1.0))
            bd.Polyline((3, 1.0), (3, -1), (0, -1), (0, 0))
        bd.make_face()
        bd.offset(amount=-0.15, kind=bd.Kind.ARC)
    return s.sketch


@case("cq_sketch_offset_outward", "mesh", "Sketch.wires().offset(0.3, mode='r'): a rectangle grown by 0.3 (arcs at the corners)")
def _():
    return cq.Sketch().rect(3, 2).wires().offset(0.3, mode="r")


@case("cq_sketch_offset_frame", "mesh", "a rounded rectangle minus its own inward offset: a frame")
def _():
    return cq.Sketch().rect(3, 2).vertices().fillet(0.5).reset().wires().offset(-0.25, mode="s")


@case("cq_sketch_offset_ellipse_ring", "mesh",
      "an ellipse minus its inward offset: a ring whose hole is an offset curve of an ellipse")
def _():
    return cq.Sketch().ellipse(2, 1).reset().wires().offset(-0.2, mode="s")


@case("cq_sketch_offset_two_faces", "mesh",
      "Sketch offset in mode 'a': the rectangle and the ring around it, two faces sharing the rectangle")
def _():
    return cq.Sketch().rect(3, 2).reset().wires().offset(0.3)


# ---------------------------------------------------------------------------------------------
# multi-face partitions


@case("faces_two_adjacent", "mesh", "two unit squares sharing an edge: two regions, one interface")
def _():
    return [_face(_poly_wire([(0, 0), (1, 0), (1, 1), (0, 1)])),
            _face(_poly_wire([(1, 0), (2, 0), (2, 1), (1, 1)]))]


@case("faces_t_junction", "mesh", "a 2 x 1 bar under two unit squares: the bar's top edge meets a T")
def _():
    return [_face(_poly_wire([(0, 0), (2, 0), (2, 1), (0, 1)])),
            _face(_poly_wire([(0, 1), (1, 1), (1, 2), (0, 2)])),
            _face(_poly_wire([(1, 1), (2, 1), (2, 2), (1, 2)]))]


@case("faces_plate_and_insert", "mesh", "a plate with a hole and the disk filling it: shared circle")
def _():
    outer = _poly_wire([(-2, -1), (2, -1), (2, 1), (-2, 1)])
    hole = _wire([_circle_edge((0, 0), 0.6)])
    return [_face(outer, hole), _face(_wire([_circle_edge((0, 0), 0.6)]))]


@case("c1_disk_split_diameter", "mesh",
      "issue 13 class 1: a disk split along a diameter (BRepAlgoAPI_Splitter): two half disks whose "
      "arcs of one circle share both end vertices")
def _():
    return _split(cq.Face.makeFromWires(cq.Wire.makeCircle(1.0, cq.Vector(), cq.Vector(0, 0, 1))).wrapped,
                  [_line((-2, 0), (2, 0))])


@case("c1_ellipse_split_axis", "mesh",
      "issue 13 class 1: an ellipse split along its major axis: two halves of one ellipse")
def _():
    e = cq.Wire.assembleEdges([cq.Edge.makeEllipse(2.0, 1.0)])
    return _split(cq.Face.makeFromWires(e).wrapped, [_line((-3, 0), (3, 0))])


@case("disk_split_chord", "mesh", "a disk split by a chord off the centre (y = 0.2): two faces")
def _():
    return _split(cq.Face.makeFromWires(cq.Wire.makeCircle(1.0, cq.Vector(), cq.Vector(0, 0, 1))).wrapped,
                  [_line((-2, 0.2), (2, 0.2))])


@case("ellipse_split_oblique", "mesh", "an ellipse split by an oblique line: two faces")
def _():
    e = cq.Wire.assembleEdges([cq.Edge.makeEllipse(2.0, 1.0)])
    return _split(cq.Face.makeFromWires(e).wrapped, [_line((-0.5, -2), (0.7, 2))])


@case("faces_annulus_quadrants", "mesh", "an annulus cut in four by two lines: arcs of two circles")
def _():
    f = _face(_wire([_circle_edge((0, 0), 2.0)]), _wire([_circle_edge((0, 0), 1.0)]))
    return _split(f, [_line((-3, 0), (3, 0)), _line((0, -3), (0, 3))])


@case("c1_figure4_cad", "mesh",
      "the paper's Figure 4 from CAD: a box split by a line, two circles and two Beziers all "
      "tangent to the x axis at the origin (zero angles, valid: Theorem 1 needs no angle bound)",
      n_tri=600)
def _():
    x0, y0, x1, y1 = -1.5, -1.0, 1.5, 1.5
    box = _face(_poly_wire([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    tools = [_line((x0, 0), (x1, 0)), _circle_edge((0, 0.3), 0.3), _circle_edge((0, 0.6), 0.6),
             _bezier_edge([(0, 0), (0.5, 0), (1.0, 0.15), (x1, 0.6)]),
             _bezier_edge([(0, 0), (-0.5, 0), (-1.0, -0.15), (x0, -0.6)])]
    return _split(box, tools)


@case("faces_rect_split_line_circle", "mesh", "a rectangle split by a line and a circle crossing it")
def _():
    box = _face(_poly_wire([(0, 0), (4, 0), (4, 2), (0, 2)]))
    return _split(box, [_line((2.0, -1), (2.0, 3)), _circle_edge((2.0, 1.0), 0.7)])


# ---------------------------------------------------------------------------------------------
# tangencies (class 1 and 6 of issue 13)


@case("c1_two_overlapping_holes", "mesh",
      "issue 13 class 1: rect(4, 2) minus two overlapping circles: one peanut hole of two arcs "
      "(CAD area 6.429; meshing the hole as material gives 7.241)")
def _():
    return cq.Sketch().rect(4, 2).push([(-0.5, 0), (0.5, 0)]).circle(0.5, mode="s")


@case("c1_b3d_slots_tangent_hole", "mesh",
      "issue 13 class 1: Rectangle(4, 3) minus Circle(0.5) minus two Rectangle(1, 0.5) at "
      "(0, +-0.75), tangent to the hole: one hole (CAD area 10.215)")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(4, 3)
        bd.Circle(0.5, mode=bd.Mode.SUBTRACT)
        with bd.Locations((0, 0.75), (0, -0.75)):
            bd.Rectangle(1, 0.5, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("c1_wp_two_arcs_disk", "mesh",
      "issue 13 class 1: a disk drawn as two threePointArcs of one circle sharing both ends",
      truth=_wp_faces)
def _():
    return cq.Workplane().moveTo(1, 0).threePointArc((0, 1), (-1, 0)).threePointArc((0, -1), (1, 0)).close()


@case("c1_cq_hole_tangent_inside", "mesh",
      "issue 13 class 1/6: circle(0.55) minus circle(0.25) at (0, -0.3): the hole touches the "
      "outer circle from inside at (0, -0.55): a pinched but valid region (zero input angle)")
def _():
    return cq.Sketch().circle(0.55).push([(0, -0.3)]).circle(0.25, mode="s")


@case("c1_b3d_hole_tangent_inside", "mesh", "the build123d version of the tangent inner hole")
def _():
    with bd.BuildSketch() as s:
        bd.Circle(0.55)
        with bd.Locations((0, -0.3)):
            bd.Circle(0.25, mode=bd.Mode.SUBTRACT)
    return s.sketch


@case("c6_hole_tangent_to_side", "mesh",
      "a round hole touching the top side of its plate at one point: a pinched valid region")
def _():
    return cq.Sketch().rect(4, 2).push([(0, 0.5)]).circle(0.5, mode="s")


@case("tangent_two_holes", "mesh", "two equal holes touching each other at the plate centre")
def _():
    return cq.Sketch().rect(4, 2).push([(-0.5, 0), (0.5, 0)]).circle(0.5, mode="s")


@case("tangent_hole_internal_circle", "mesh",
      "disk of radius 1 minus a disk of radius 0.5 touching it inside at (1, 0) (a crescent)")
def _():
    return cq.Sketch().circle(1.0).push([(0.5, 0)]).circle(0.5, mode="s")


@case("c6_cq_triangle_hole_touching", "mesh",
      "a square with a triangular hole whose apex touches the bottom side: shapely-valid, pinched")
def _():
    outer = _poly_wire([(0, 0), (2, 0), (2, 2), (0, 2)])
    hole = _poly_wire([(1, 0), (1.5, 1), (0.5, 1)])
    return _face(outer, hole)


def _shapely_pinched_truth(_source):
    return [_face(_poly_wire([(0, 0), (2, 0), (2, 2), (0, 2)]), _poly_wire([(1, 0), (1.5, 1), (0.5, 1)]))]


@case("c6_shapely_hole_touching", "mesh",
      "issue 13 class 6: a shapely-valid polygon whose hole touches the exterior at one point",
      truth=_shapely_pinched_truth)
def _():
    import shapely

    poly = shapely.Polygon([(0, 0), (2, 0), (2, 2), (0, 2)], holes=[[(1, 0), (1.5, 1), (0.5, 1)]])
    assert poly.is_valid
    return poly


# ---------------------------------------------------------------------------------------------
# class 2: one wire holding several loops (fillet / chamfer on a face with holes)
#
# CadQuery's Sketch.fillet()/chamfer() on a face that already has holes returns ONE wire holding
# the outer loop and every hole loop (BRepCheck calls that face invalid, yet its area is right).
# The truth is the same region drawn in the other order (corners first, holes after): valid faces.


def _faces_of(sketch_fn):
    return lambda _source: occ_faces(sketch_fn())


@case("c2_fillet_with_hole", "mesh",
      "issue 13 class 2: rect(2, 2) minus circle(0.3), the square's corners filleted 0.2: the "
      "hole must stay a hole (CAD area 3.6829; 3.9625 when it is lost)",
      truth=_faces_of(lambda: cq.Sketch().rect(2, 2).vertices().fillet(0.2).reset().circle(0.3, mode="s")))
def _():
    return cq.Sketch().rect(2, 2).circle(0.3, mode="s").edges("%LINE").vertices().fillet(0.2)


@case("c2_chamfer_with_hole", "mesh", "rect(2, 2) minus circle(0.3), then the corners chamfered",
      truth=_faces_of(lambda: cq.Sketch().rect(2, 2).vertices().chamfer(0.2).reset().circle(0.3, mode="s")))
def _():
    return cq.Sketch().rect(2, 2).circle(0.3, mode="s").edges("%LINE").vertices().chamfer(0.2)


@case("c2_chamfer_two_holes", "mesh", "a plate with two holes, then its corners chamfered",
      truth=_faces_of(lambda: cq.Sketch().rect(3, 2).vertices().chamfer(0.25).reset()
                      .push([(-0.8, 0), (0.8, 0)]).circle(0.3, mode="s")))
def _():
    return (cq.Sketch().rect(3, 2).push([(-0.8, 0), (0.8, 0)]).circle(0.3, mode="s")
            .reset().vertices("<X or >X").chamfer(0.25))


@case("c2_fillet_with_hole_array", "mesh", "a plate with a 3 x 2 array of holes, then its corners filleted",
      truth=_faces_of(lambda: cq.Sketch().rect(4, 3).vertices().fillet(0.3).reset()
                      .rarray(1.2, 1.0, 3, 2).circle(0.2, mode="s")))
def _():
    return (cq.Sketch().rect(4, 3).rarray(1.2, 1.0, 3, 2).circle(0.2, mode="s")
            .reset().edges("%LINE").vertices().fillet(0.3))


def _rounded_square_holes():
    outer = cq.Sketch().rect(4, 3).vertices().fillet(0.1)._faces
    holes = cq.Sketch().push([(-1, 0), (1, 0)]).rect(0.6, 0.6).reset().vertices().fillet(0.1)._faces
    return outer.cut(holes)


@case("c2_fillet_all_with_square_holes", "mesh",
      "a plate with two square holes, then every vertex (outer and hole corners) filleted",
      truth=lambda _source: occ_faces(_rounded_square_holes()))
def _():
    return cq.Sketch().rect(4, 3).push([(-1, 0), (1, 0)]).rect(0.6, 0.6, mode="s").reset().vertices().fillet(0.1)


# ---------------------------------------------------------------------------------------------
# class 3: a curve end with a vanishing derivative (listed for completeness)


@case("c3_bezier_repeated_pole", "mesh",
      "Bezier((0,0),(1,0),(1,1),(1,1)) closed by a line: the end tangent is continuous (a vanishing "
      "hodograph, not a cusp)")
def _():
    e = _bezier_edge([(0, 0), (1, 0), (1, 1), (1, 1)])
    return _face(_wire([e, _line((1, 1), (0, 0))]))


def _bspline_face(pts, degree, knots_mults):
    from OCP.Geom import Geom_BSplineCurve
    from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal

    poles = TColgp_Array1OfPnt(1, len(pts))
    for i, p in enumerate(pts):
        poles.SetValue(i + 1, _pnt(p))
    knots, mults = TColStd_Array1OfReal(1, len(knots_mults)), TColStd_Array1OfInteger(1, len(knots_mults))
    for i, (k, m) in enumerate(knots_mults):
        knots.SetValue(i + 1, k)
        mults.SetValue(i + 1, m)
    e = BRepBuilderAPI_MakeEdge(Geom_BSplineCurve(poles, knots, mults, degree)).Edge()
    return _face(_wire([e, _line(pts[-1], pts[0])]))


@case("c3_bspline_c0_knot_acute", "mesh",
      "a quadratic B-spline with a double interior knot: a spike at (1, 2) of interior angle 22.6 "
      "deg inside one curve, closed by a line: valid, the acute kink must be lopped")
def _():
    return _bspline_face([(0, 0), (0.8, 1.0), (1, 2), (1.2, 1.0), (2, 0)], 2, ((0.0, 3), (0.5, 2), (1.0, 3)))


@case("c3_bspline_c0_knot_degree5", "mesh",
      "a degree-5 B-spline with a C0 knot (a 74 deg kink at (1, 2)) closed by a line")
def _():
    pts = [(0, 0), (0.3, 0.4), (0.5, 0.9), (0.7, 1.4), (0.85, 1.8), (1, 2),
           (1.15, 1.8), (1.3, 1.4), (1.5, 0.9), (1.7, 0.4), (2, 0)]
    return _bspline_face(pts, 5, ((0.0, 6), (0.5, 5), (1.0, 6)))


# ---------------------------------------------------------------------------------------------
# class 4: far from the origin


def _far_square(r):
    c = (1.5e6, 1.5e6)
    return lambda: cq.Sketch().push([c]).rect(2, 2).push([c]).circle(r, mode="s").reset()


for _r in (0.2, 0.1, 0.01):
    case(f"c4_square_hole_far_r{_r}", "mesh",
         f"issue 13 class 4: a 2 x 2 square with a hole of radius {_r} at (1.5e6, 1.5e6) (survey "
         "coordinates); meshing the hole instead of the square is the failure")(_far_square(_r))


@case("c4_unit_square_1e8", "mesh", "issue 13 class 4: a unit square at 1e8 (enclosed area 1)")
def _():
    x = 1e8
    return _face(_poly_wire([(x, x), (x + 1, x), (x + 1, x + 1), (x, x + 1)]))


@case("c4_b3d_plate_far", "mesh", "a build123d plate with fillets and holes moved to (1.5e6, -2e6)")
def _():
    with bd.BuildSketch(bd.Location((1.5e6, -2.0e6, 0))) as s:
        bd.Rectangle(4, 2)
        bd.fillet(s.vertices(), 0.3)
        with bd.GridLocations(2.0, 1.0, 2, 1):
            bd.Circle(0.3, mode=bd.Mode.SUBTRACT)
    return s.sketch


# ---------------------------------------------------------------------------------------------
# mirrored sketches: a plane with a left-handed frame (found in review: every side came out
# flipped and the valid face was refused)


@case("mirror_sketch_yz", "mesh", "a plate with a hole mirrored in the YZ plane (Shape.mirror): its "
      "plane's frame is left-handed")
def _():
    return cq.Sketch().rect(4, 2).push([(1, 0)]).circle(0.4, mode="s").reset()._faces.mirror("YZ")


@case("mirror_solid_face", "mesh", "the bottom face of a mirrored extrusion (Workplane.mirror)")
def _():
    sk = cq.Sketch().rect(4, 2).push([(1, 0)]).circle(0.4, mode="s").push([(-1, 0)]).rect(0.5, 0.5, mode="s")
    return cq.Workplane().placeSketch(sk).extrude(1).mirror("YZ").faces("<Z")


@case("mirror_b3d_fillet_plate", "mesh", "a build123d plate with fillets and an ellipse hole, mirrored")
def _():
    with bd.BuildSketch() as s:
        bd.Rectangle(4, 2)
        bd.fillet(s.vertices(), 0.3)
        bd.Ellipse(0.6, 0.3, mode=bd.Mode.SUBTRACT)
    return s.sketch.mirror(bd.Plane.YZ)


# ---------------------------------------------------------------------------------------------
# class 5: tolerances CAD files carry


def _tolerant_square(scale):
    """A square of side ``scale`` whose edges' ends are nudged 1e-8 off the corners, joined
    through OCC vertices of tolerance ~1e-7 (BRepBuilderAPI_MakeWire accepts them; the face is
    valid for OCC)."""
    g = 1e-8
    pts = [(0, 0), (scale, 0), (scale, scale), (0, scale)]
    edges = []
    for i in range(4):
        a, b = pts[i], pts[(i + 1) % 4]
        edges.append(_line((a[0] + g, a[1]), (b[0], b[1] + g)))  # ends nudged off the corners
    return _face(_wire(edges))


@case("c5_tolerant_ends_1e-8", "mesh",
      "issue 13 class 5: a unit square whose edge ends are 1e-8 apart, inside OCC's 1e-7 vertex "
      "tolerance: OCC calls the face valid, so it is a square")
def _():
    return _tolerant_square(1.0)


@case("c5_tolerant_ends_scaled", "mesh",
      "the same tolerant square scaled 100x by BRepBuilderAPI_Transform (ends and tolerances 100x)")
def _():
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Trsf

    t = gp_Trsf()
    t.SetScale(gp_Pnt(0, 0, 0), 100.0)
    return TopoDS.Face_s(BRepBuilderAPI_Transform(_tolerant_square(1.0), t, True).Shape())


@case("c5_line_off_arc_end", "mesh",
      "issue 13 class 5: a half disk whose diameter line starts 1e-10 off the arc's end")
def _():
    arc = cq.Edge.makeThreePointArc(cq.Vector(1, 0, 0), cq.Vector(0, 1, 0), cq.Vector(-1, 0, 0)).wrapped
    return _face(_wire([arc, _line((-1 + 1e-10, 0), (1, 0))]))


@case("c5_tiny_sweep_arc", "mesh",
      "issue 13 class 5: a rectangle whose top is an arc of tiny sweep (sagitta 1e-6)")
def _():
    arc = cq.Edge.makeThreePointArc(cq.Vector(1, 1, 0), cq.Vector(0.5, 1 + 1e-6, 0), cq.Vector(0, 1, 0)).wrapped
    return _face(_wire([_line((0, 0), (1, 0)), _line((1, 0), (1, 1)), arc, _line((0, 1), (0, 0))]))


@case("c5_line_off_arc_end_normal", "mesh",
      "a half disk whose diameter line starts 1e-10 off the arc's end across the line (inside "
      "OCC's vertex tolerance)")
def _():
    arc = cq.Edge.makeThreePointArc(cq.Vector(1, 0, 0), cq.Vector(0, 1, 0), cq.Vector(-1, 0, 0)).wrapped
    return _face(_wire([arc, _line((-1, 1e-10), (1, 0))]))


def _unit_square_truth(_source):
    return [_face(_poly_wire([(0, 0), (1, 0), (1, 1), (0, 1)]))]


@case("c5_close_vertices_shapely", "mesh",
      "issue 13 class 5: a unit square with two vertices 1e-10 apart on its bottom side: the same "
      "square (merge them within the tolerance)", truth=_unit_square_truth)
def _():
    import shapely

    return shapely.Polygon([(0, 0), (0.5, 0), (0.5 + 1e-10, 0), (1, 0), (1, 1), (0, 1)])


# ---------------------------------------------------------------------------------------------
# STEP and DXF round trips, sections of solids


def _holed_box():
    return (cq.Workplane().box(4, 3, 1).faces(">Z").workplane()
            .rarray(1.5, 1.0, 2, 2).hole(0.5))


@case("section_box_holes", "mesh", "the mid-height section of a box with four through holes")
def _():
    return _holed_box().section()


@case("solid_top_face", "mesh", "the top face (>Z, at z = 0.5) of the holed box: a face of a solid")
def _():
    return _holed_box().faces(">Z").val()


@case("solid_bottom_face", "mesh", "the bottom face (<Z) of the holed box: its normal is -Z")
def _():
    return _holed_box().faces("<Z").val()


@case("tilted_sketch", "mesh", "a plate with two holes moved onto a tilted plane (rotated 30 deg about (1, 1, 0))")
def _():
    s = cq.Sketch().rect(3, 2).push([(-0.7, 0), (0.7, 0)]).circle(0.3, mode="s").reset()
    return s._faces.moved(cq.Location(cq.Vector(1, 2, 3), cq.Vector(1, 1, 0), 30))


@case("step_section_roundtrip", "mesh", "the section of the holed box written to STEP and read back",
      truth=lambda path: occ_faces(_holed_box().section()))
def _():
    path = _tmp(".step")
    cq.exporters.export(_holed_box().section(), path)
    return path


@case("step_plate_roundtrip", "mesh", "the README plate exported to STEP by build123d, meshed from the file",
      truth=lambda path: occ_faces(_readme_b3d_plate()))
def _():
    path = _tmp(".step")
    bd.export_step(_readme_b3d_plate(), path)
    return path


def _read_step(path):
    """The faces of a STEP file, read by OCC's own reader here (not through cad_cornerlop)."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader

    reader = STEPControl_Reader()
    assert reader.ReadFile(path) == IFSelect_RetDone
    reader.TransferRoots()
    return occ_faces(reader.OneShape())


@case("step_partition_roundtrip", "mesh",
      "the annulus cut in four, written to STEP and read back: four regions from a file",
      truth=_read_step)
def _():
    path = _tmp(".step")
    f = _face(_wire([_circle_edge((0, 0), 2.0)]), _wire([_circle_edge((0, 0), 1.0)]))
    cq.exporters.export(cq.Shape.cast(_split(f, [_line((-3, 0), (3, 0)), _line((0, -3), (0, 3))])), path)
    return path


def _readme_b3d_plate():
    with bd.BuildSketch() as s:
        bd.Rectangle(4, 2)
        bd.fillet(s.vertices(), 0.3)
        with bd.Locations((-1, 0), (1, 0)):
            bd.Circle(0.3, mode=bd.Mode.SUBTRACT)
    return s.sketch


def _dxf_source():
    """A filleted plate with two slots: DXF LINE and ARC entities, no faces."""
    return (cq.Sketch().rect(4, 2).vertices().fillet(0.3).reset()
            .push([(-1, 0), (1, 0)]).slot(1.0, 0.4, mode="s")._faces)


@case("dxf_roundtrip", "mesh", "a filleted plate with two slots exported to DXF and read back (loose edges)",
      truth=lambda path: occ_faces(_dxf_source()))
def _():
    path = _tmp(".dxf")
    cq.exporters.export(cq.Workplane().add(_dxf_source()), path, "DXF")
    return path


@case("brep_roundtrip", "mesh", "the flange written to BREP and read back",
      truth=lambda path: occ_faces(_flange()))
def _():
    path = _tmp(".brep")
    _flange().exportBrep(path)
    return path


def _flange():
    return cq.Sketch().circle(2.0).circle(0.5, mode="s").parray(1.3, 0, 360, 6).circle(0.25, mode="s")._faces


# ---------------------------------------------------------------------------------------------
# truly invalid input: must be refused


@case("refuse_bowtie_wire", "refuse", "a self-intersecting polyline (bow tie) bounds no face", match=r"cross|intersect")
def _():
    return cq.Workplane().polyline([(0, 0), (2, 2), (2, 0), (0, 2)]).close()


@case("refuse_open_wire", "refuse", "an open polyline bounds no region", match=r"not closed|open")
def _():
    return cq.Workplane().polyline([(0, 0), (1, 0), (1, 1)])


@case("refuse_solid", "refuse", "a 3D box: its faces are not coplanar, so it is no sketch", match=r"planar|coplanar")
def _():
    return cq.Workplane().box(1, 2, 3)


@case("refuse_cylinder_face", "refuse", "the side face of a cylinder is not planar", match=r"not planar")
def _():
    return cq.Workplane().cylinder(1.0, 0.5).faces("%CYLINDER").val()


@case("refuse_hole_crossing_boundary", "refuse",
      "a face whose hole wire crosses the outer wire: not a valid region (the hole is half outside)", match=r"cross|intersect|outside")
def _():
    outer = _poly_wire([(0, 0), (2, 0), (2, 1), (0, 1)])
    return _face(outer, _wire([_circle_edge((2.0, 0.5), 0.3)]))


@case("refuse_overlapping_faces", "refuse", "two faces that overlap in a square: ambiguous regions", match=r"overlap")
def _():
    return [_face(_poly_wire([(0, 0), (2, 0), (2, 2), (0, 2)])),
            _face(_poly_wire([(1, 1), (3, 1), (3, 3), (1, 3)]))]


@case("refuse_step_solid", "refuse", "a STEP file of a holed box (a solid, faces not coplanar)", match=r"planar|coplanar")
def _():
    path = _tmp(".step")
    cq.exporters.export(_holed_box(), path)
    return path


@case("refuse_spline_crossing_line", "refuse",
      "a spline that crosses its own closing line: a self-intersecting wire", match=r"cross|intersect")
def _():
    return (cq.Workplane().moveTo(0, 0).lineTo(3, 0)
            .spline([(2.0, -0.8), (1.0, 0.8), (0, 0)], includeCurrent=True).close())


@case("refuse_empty_sketch", "refuse", "an empty Sketch holds no region", match=r"empty|no face")
def _():
    return cq.Sketch()


@case("refuse_holes_crossing", "refuse",
      "a face with two hole wires that cross each other: not a valid region", match=r"cross|intersect|overlap")
def _():
    outer = _poly_wire([(0, 0), (4, 0), (4, 2), (0, 2)])
    return _face(outer, _wire([_circle_edge((1.6, 1.0), 0.5)]), _wire([_circle_edge((2.4, 1.0), 0.5)]))


@case("refuse_hole_outside", "refuse",
      "a face whose 'hole' wire lies outside its outer wire (BRepCheck calls it valid, GProp gives outer - hole = "
      "1.717, the area of no point set): not a valid region", match=r"outside|hole|open|overlap")
def _():
    # built without ShapeFix_Face, which would drop the rectangle and hand back a valid disk
    outer = _poly_wire([(0, 0), (2, 0), (2, 1), (0, 1)])
    mk = BRepBuilderAPI_MakeFace(outer, True)
    mk.Add(TopoDS.Wire_s(_wire([_circle_edge((4.0, 0.5), 0.3)]).Reversed()))
    return mk.Face()
