"""Test inputs built from exact curves (no CAD kernel needed), and one OCC face (OCP imported
only when it is asked for)."""

import math

import numpy as np

from cad_cornerlop.curves import Bezier, CircleArc, EllipseArc, Line
from cad_cornerlop.prcc import PRCC


def disk(r=1.0, center=(0.0, 0.0)):
    """The disk of radius r as one closed circle (the PRCC pre-splits it)."""
    return PRCC.from_faces([[[CircleArc(center, r, 0.0, 2 * math.pi)]]])


def ellipse_in_box():
    box = [Line((-2, -1.5), (2, -1.5)), Line((2, -1.5), (2, 1.5)), Line((2, 1.5), (-2, 1.5)),
           Line((-2, 1.5), (-2, -1.5))]
    hole = [EllipseArc((0.2, 0.1), (1.2, 0.3), (-0.2, 0.8), 0.0, 2 * math.pi)]
    return PRCC.from_faces([[box, hole]])


def slot(length=2.0, r=0.5):
    """A stadium: two lines and two half circles meeting tangentially (180-degree corners)."""
    a = (0.0, -r)
    b = (length, -r)
    c = (length, r)
    d = (0.0, r)
    return PRCC.from_faces([[[
        Line(a, b),
        CircleArc((length, 0.0), r, -math.pi / 2, math.pi / 2),
        Line(c, d),
        CircleArc((0.0, 0.0), r, math.pi / 2, 3 * math.pi / 2),
    ]]])


def wedge(deg):
    """A triangle with one input angle of ``deg`` degrees at the origin."""
    t = math.radians(deg)
    return PRCC.from_faces([[[Line((0, 0), (1, 0)), Line((1, 0), (math.cos(t), math.sin(t))),
                              Line((math.cos(t), math.sin(t)), (0, 0))]]])


def spline_blob():
    """A face bounded by two cubic Beziers meeting at corners."""
    c1 = Bezier(np.array([(0, 0), (1, -0.8), (2, 0.8), (3, 0)], float))
    c2 = Bezier(np.array([(3, 0), (2.5, 1.5), (0.5, 1.2), (0, 0)], float))
    return PRCC.from_faces([[[c1, c2]]])


def tangent_figure4():
    """The paper's Figure 4 situation: a line, two circles tangent to it and to each other at
    the origin, and two cubics leaving the origin tangentially, inside a box.

    All five curves meet at (0, 0) with zero tangent angle. Regions: the box minus the disks,
    the two disks, and the pieces the cubics cut off.
    """
    W = 4.0
    box = [Line((-W, -W), (W, -W)), Line((W, -W), (W, -1.2)), Line((W, -1.2), (W, 1.5)),
           Line((W, 1.5), (W, W)), Line((W, W), (-W, W)), Line((-W, W), (-W, 0.0)),
           Line((-W, 0.0), (-W, -W))]
    o = (0.0, 0.0)
    big = CircleArc((0.0, 1.0), 1.0, -math.pi / 2, 3 * math.pi / 2)  # starts and ends at o
    small = CircleArc((0.0, -0.6), 0.6, math.pi / 2, 5 * math.pi / 2)
    line = Line((-3.0, 0.0), o)
    cub1 = Bezier(np.array([o, (1.0, 0.0), (2.0, 0.5), (3.0, 1.5)], float))
    cub2 = Bezier(np.array([o, (1.0, 0.0), (2.0, -0.3), (3.0, -1.2)], float))
    curves = box + [big, small, line, cub1, cub2,
                    Line((3.0, 1.5), (W, 1.5)), Line((3.0, -1.2), (W, -1.2)), Line((-W, 0.0), (-3.0, 0.0))]
    return PRCC.from_curves(curves)


def two_faces():
    """Two rectangles sharing an edge, given as faces (one shared curve, two regions)."""
    a, b, c, d, e, f = (0, 0), (1, 0), (1, 1), (0, 1), (2, 0), (2, 1)
    shared = Line(b, c)
    left = [[Line(a, b), shared, Line(c, d), Line(d, a)]]
    right = [[Line(b, e), Line(e, f), Line(f, c), shared]]
    return PRCC.from_faces([left, right], region_names=["left", "right"])


def offset_face():
    """A raw OCC face whose first edge is an offset of a Bezier curve (an OCC kind without a
    native evaluator: it becomes a PyCurve over OCC's own), closed by two lines."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.Geom import Geom_BezierCurve, Geom_OffsetCurve
    from OCP.gp import gp_Dir, gp_Pnt
    from OCP.TColgp import TColgp_Array1OfPnt

    poles = TColgp_Array1OfPnt(1, 4)
    for i, (x, y) in enumerate([(0, 0), (1, 1.0), (2, -1.0), (3, 0)], start=1):
        poles.SetValue(i, gp_Pnt(x, y, 0))
    off = Geom_OffsetCurve(Geom_BezierCurve(poles), 0.2, gp_Dir(0, 0, 1))
    e1 = BRepBuilderAPI_MakeEdge(off).Edge()
    ad = BRepAdaptor_Curve(e1)
    p0, p1 = ad.Value(ad.FirstParameter()), ad.Value(ad.LastParameter())
    below = gp_Pnt(1.5, -3, 0)
    e2 = BRepBuilderAPI_MakeEdge(p1, below).Edge()
    e3 = BRepBuilderAPI_MakeEdge(below, p0).Edge()
    return BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(e1, e2, e3).Wire()).Face()


def mesh_area(m):
    """The total (signed) area of a mesh's triangles."""
    p = m.points[m.triangles[:, :3]]
    return 0.5 * float(np.sum((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                              - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])))
