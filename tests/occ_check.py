"""An independent check of a Mesh against the OCC faces it was made from.

Nothing here reads the PRCC, the curve classes or any other intermediate data of cad_cornerlop:
the only inputs are the user's OCC faces (``TopoDS_Face``) and the returned ``Mesh``'s
``points``, ``triangles``, ``regions`` and ``plane`` (the 2D -> 3D placement, itself checked
against the faces' planes). Every reference quantity comes from OCC:

- area: ``BRepGProp.SurfaceProperties`` (adaptive, 1e-12) of each face, within ``rtol`` and within twice the sum
  over boundary chords of chord length x measured deflection (its largest distance from the
  OCC edge, sampled at 1/4, 1/2, 3/4);
- inside: triangle centroids classified in the face (``BRepTopAdaptor_FClass2d``, and OCC's exact
  ``BRepClass_FaceClassifier`` for those it does not call IN); one that is not IN must lie within
  twice the measured chordal deflection of the boundary (a hole meshed as material puts centroids
  deep in the hole);
- boundary: every boundary (or interface) edge of a region joins two points on one OCC edge of
  its face (``Extrema_ExtPC`` on the edge's own parameter range, plus its end points), and the
  chords on each OCC edge add up to that edge's length (``GCPnts_AbscissaPoint``, adaptive);
- regions: region ``r`` covers exactly face ``r`` (the documented order), one face each.

The chordal loss is bounded by ``rtol`` (relative 1e-2 at the default options: a circle cut in
chords of 0.5 rad, the tau bound, loses 1.0% of its length and 4% of its segment area).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepGProp import BRepGProp
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.Extrema import Extrema_ExtPC
from OCP.GeomAbs import GeomAbs_C1, GeomAbs_Plane
from OCP.GCPnts import GCPnts_AbscissaPoint
from OCP.GProp import GProp_GProps
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Trsf, gp_Vec
from OCP.TColStd import TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_REVERSED
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS

# Triangle centroids classified per region at most (a deterministic sample when there are more).
MAX_CENTROIDS = 1500


class CheckFailed(AssertionError):
    """The mesh disagrees with the OCC geometry."""


# ---------------------------------------------------------------------------------------------
# getting OCC faces out of user objects (independent of cad_cornerlop.cad)


def occ_faces(obj):
    """The TopoDS faces of a CadQuery / build123d / OCP object, in TopExp order."""
    shapes = []

    def collect(o):
        if isinstance(o, (list, tuple)):
            for v in o:
                collect(v)
            return
        name = type(o).__name__
        if name == "Sketch" and hasattr(o, "_faces"):  # cadquery Sketch
            shapes.append(o._faces.wrapped)
        elif name == "Workplane":
            for v in o.vals():
                collect(v)
        elif name == "BuildSketch":
            collect(o.sketch)
        elif hasattr(o, "wrapped"):
            shapes.append(o.wrapped)
        elif hasattr(o, "ShapeType"):
            shapes.append(o)
        else:
            raise TypeError(f"no OCC shape in a {type(o).__name__}")

    collect(obj)
    out = []
    for s in shapes:
        ex = TopExp_Explorer(s, TopAbs_FACE)
        while ex.More():
            f = TopoDS.Face_s(ex.Current())
            if not any(f.IsSame(g) for g in out):
                out.append(f)
            ex.Next()
    return out


def face_edges(face):
    out = []
    ex = TopExp_Explorer(face, TopAbs_EDGE)
    while ex.More():
        e = TopoDS.Edge_s(ex.Current())
        if not BRep_Tool.Degenerated_s(e) and not any(e.IsSame(g) for g in out):
            out.append(e)
        ex.Next()
    return out


def face_area(face):
    """OCC's area of the face, by its adaptive integration (relative precision 1e-12): the
    default fixed-order rule is off by 2.6e-3 relative on a B-spline with a C0 knot and by
    1.1e-3 on a letter of text."""
    p = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, p, 1e-12)
    return abs(p.Mass())


def edge_length(edge):
    """OCC's length of the edge: adaptive arc length (GCPnts_AbscissaPoint) on each C1 piece."""
    ad = BRepAdaptor_Curve(edge)
    return sum(GCPnts_AbscissaPoint.Length_s(ad, a, b, 1e-13) for a, b in _c1_pieces(ad))


def _c1_pieces(ad):
    n = ad.NbIntervals(GeomAbs_C1)
    cuts = TColStd_Array1OfReal(1, n + 1)
    ad.Intervals(cuts, GeomAbs_C1)
    knots = [cuts.Value(i) for i in range(1, n + 2)]
    return list(zip(knots[:-1], knots[1:]))


def _bbox(shape):
    b = Bnd_Box()
    BRepBndLib.Add_s(shape, b)
    return np.array(b.Get(), dtype=np.float64)


# ---------------------------------------------------------------------------------------------
# distances on the edge's own range


class _Edge:
    """One OCC edge: its adaptor (bounded to the edge's range), box, tolerance and length."""

    def __init__(self, edge, floor):
        self.edge = edge
        self.ad = BRepAdaptor_Curve(edge)
        self.a, self.b = self.ad.FirstParameter(), self.ad.LastParameter()
        self.ends = [self.ad.Value(self.a), self.ad.Value(self.b)]
        self.pieces = _c1_pieces(self.ad)
        # an edge's points are known to its tolerance, its ends to its vertices' tolerances
        vtol = [BRep_Tool.Tolerance_s(v) for v in (TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge))]
        self.tol = max(BRep_Tool.Tolerance_s(edge), *vtol, floor)
        self.box = _bbox(edge)
        self.length = edge_length(edge)

    def near_box(self, p, slack):
        return bool(np.all(p >= self.box[:3] - slack) and np.all(p <= self.box[3:] + slack))

    def distance(self, p, within=0.0):
        """Distance from 3D point ``p`` to the edge (its parameter range only, ends included).

        OCC's Extrema first, on each C1 piece of the curve on its own; its answer is a true
        distance to a curve point, so one at most ``within`` is final. Otherwise (Extrema finds no
        extremum at all near the end of a piece before a C0 knot, for a point ON the curve) each
        piece is sampled and the best sample refined by golden-section search."""
        q = gp_Pnt(*map(float, p))
        d = min(e.Distance(q) for e in self.ends)
        for a, b in self.pieces:
            ext = Extrema_ExtPC(q, self.ad, a, b, 1e-13)
            if ext.IsDone():
                for i in range(1, ext.NbExt() + 1):
                    d = min(d, float(np.sqrt(ext.SquareDistance(i))))
        if d <= within:
            return d
        for a, b in self.pieces:
            d = min(d, self._search(q, a, b))
        return d

    def _search(self, q, a, b, n=48):
        ts = np.linspace(a, b, n + 1)
        ds = [self.ad.Value(float(t)).Distance(q) for t in ts]
        k = int(np.argmin(ds))
        lo, hi = ts[max(k - 1, 0)], ts[min(k + 1, n)]
        g = 0.5 * (np.sqrt(5.0) - 1.0)
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        f1, f2 = self.ad.Value(x1).Distance(q), self.ad.Value(x2).Distance(q)
        while hi - lo > 1e-15 * max(1.0, abs(a), abs(b)):
            if f1 < f2:
                hi, x2, f2 = x2, x1, f1
                x1 = hi - g * (hi - lo)
                f1 = self.ad.Value(x1).Distance(q)
            else:
                lo, x1, f1 = x1, x2, f2
                x2 = lo + g * (hi - lo)
                f2 = self.ad.Value(x2).Distance(q)
        return min(ds[k], f1, f2)


@dataclass
class Report:
    """What the check measured, per face: areas, lengths, deflection, misclassified centroids."""

    faces: list = field(default_factory=list)

    def __str__(self):
        rows = [f"face {k}: area {r['mesh_area']:.10g} / OCC {r['occ_area']:.10g} (rel {r['area_err']:.2e}), "
                f"length {r['mesh_length']:.10g} / OCC {r['occ_length']:.10g}, deflection {r['deflection']:.2e}"
                for k, r in enumerate(self.faces)]
        return "\n".join(rows)


# ---------------------------------------------------------------------------------------------
# the check


def _plane_placement(mesh, faces, scale, plane):
    """The mesh's 2D -> 3D placement, after checking it against the faces' own planes."""
    plane = mesh.plane if mesh.plane is not None else plane
    if plane is None:
        raise CheckFailed("the mesh of a CAD input carries no plane")
    o, x, y = (np.asarray(a, dtype=np.float64) for a in plane)
    if abs(x @ x - 1) > 1e-12 or abs(y @ y - 1) > 1e-12 or abs(x @ y) > 1e-12:
        raise CheckFailed(f"mesh.plane axes are not orthonormal: {x}, {y}")
    n = np.cross(x, y)
    for k, f in enumerate(faces):
        surf = BRepAdaptor_Surface(f)
        if surf.GetType() != GeomAbs_Plane:
            raise CheckFailed(f"face {k} is not planar")
        pos = surf.Plane().Position()
        d = pos.Direction()
        nk = np.array([d.X(), d.Y(), d.Z()])
        loc = pos.Location()
        if np.linalg.norm(np.cross(n, nk)) > 1e-9:
            raise CheckFailed(f"mesh.plane normal {n} is not the normal {nk} of face {k}")
        if abs((np.array([loc.X(), loc.Y(), loc.Z()]) - o) @ n) > 1e-9 * scale:
            raise CheckFailed(f"mesh.plane origin is off the plane of face {k}")
    return o, x, y


def check_mesh(faces, mesh, *, rtol=1e-2, tau=0.5, plane=None):
    """Raise :class:`CheckFailed` unless ``mesh`` covers exactly the OCC ``faces``.

    Parameters
    ----------
    faces : list of TopoDS_Face
        The faces the user asked to mesh; region ``r`` of the mesh must be ``faces[r]``.
    mesh : cad_cornerlop.Mesh
    rtol : float
        Allowed relative chordal loss of area (per face) and of boundary length (per edge; at
        least what chords of a turning of ``tau`` lose: 1 - sin(tau/2) / (tau/2)).
    tau : float
        The largest turning of a boundary edge's curve the mesher allows (its documented
        default, 0.5 rad, as OCC's angular deflection): chords of 0.5 rad are 1.038% shorter
        than their arcs, whatever the chordal tolerance, on arcs too small for it to bind.
    plane : (origin, xdir, ydir), optional
        The placement of a mesh made from non-CAD input (a shapely polygon), which carries none.

    Returns
    -------
    Report
    """
    pts2 = np.asarray(mesh.points, dtype=np.float64)
    tri = np.asarray(mesh.triangles, dtype=np.int64)
    reg = np.asarray(mesh.regions, dtype=np.int64)
    length_rtol = max(rtol, 1.0 - math.sin(tau / 2) / (tau / 2) + 1e-6)
    if len(tri) == 0:
        raise CheckFailed("the mesh has no triangles")
    boxes = np.array([_bbox(f) for f in faces])
    lo, hi = boxes[:, :3].min(axis=0), boxes[:, 3:].max(axis=0)
    size = float(np.linalg.norm(hi - lo))
    magnitude = float(np.abs(np.r_[lo, hi]).max())
    floor = max(1e-9 * size, 256 * np.finfo(float).eps * magnitude)
    o, x, y = _plane_placement(mesh, faces, max(size, magnitude), plane)
    pts = o + pts2[:, :1] * x + pts2[:, 1:] * y

    a2 = pts2[tri]
    signed = 0.5 * ((a2[:, 1, 0] - a2[:, 0, 0]) * (a2[:, 2, 1] - a2[:, 0, 1])
                    - (a2[:, 1, 1] - a2[:, 0, 1]) * (a2[:, 2, 0] - a2[:, 0, 0]))
    if np.any(signed <= 0):
        raise CheckFailed(f"{int(np.sum(signed <= 0))} triangles are not counter-clockwise")
    present = sorted(set(reg.tolist()))
    if present != list(range(len(faces))):
        raise CheckFailed(f"the mesh has regions {present}, the CAD input {len(faces)} faces "
                          f"(expected regions 0..{len(faces) - 1})")

    report = Report()
    for r, face in enumerate(faces):
        rows = np.nonzero(reg == r)[0]
        edges = [_Edge(e, floor) for e in face_edges(face)]
        occ_area = face_area(face)
        mesh_area = float(signed[rows].sum())
        # --- boundary of the region: triangle sides not shared inside the region
        bnd = _region_boundary(tri[rows])
        on_edge = _edges_of_points(pts, np.unique(bnd), edges)
        bad = [int(v) for v, hit in on_edge.items() if not hit]
        if bad:
            p = pts2[bad[0]]
            raise CheckFailed(f"face {r}: {len(bad)} boundary vertices lie on no OCC edge of the face, "
                              f"e.g. vertex {bad[0]} at ({p[0]:.12g}, {p[1]:.12g}), "
                              f"{_nearest(pts[bad[0]], edges):.3g} from the nearest")
        chord_on = np.full(len(bnd), -1)
        sag = np.zeros(len(bnd))  # each chord's largest distance from its OCC edge (3 samples)
        for k, (i, j) in enumerate(bnd):
            common = on_edge[i] & on_edge[j]
            if not common:
                pi, pj = pts2[i], pts2[j]
                raise CheckFailed(f"face {r}: boundary chord ({pi[0]:.9g}, {pi[1]:.9g})-({pj[0]:.9g}, "
                                  f"{pj[1]:.9g}) joins two different OCC edges {sorted(on_edge[i])} and "
                                  f"{sorted(on_edge[j])} (a curve skipped or two curves merged)")
            # (Extrema's distance bounds the true one from above: accepted when below a tenth of
            # the chord, an honest chord's sagitta being far smaller)
            within = 0.1 * float(np.linalg.norm(pts[i] - pts[j]))
            d, e = min((edges[c].distance(0.5 * (pts[i] + pts[j]), within), c) for c in common)
            chord_on[k] = e
            sag[k] = max(d, *(edges[e].distance((1 - s) * pts[i] + s * pts[j], within) for s in (0.25, 0.75)))
        deflection = float(sag.max(initial=0.0))
        lengths = np.linalg.norm(pts[bnd[:, 0]] - pts[bnd[:, 1]], axis=1)
        for c, e in enumerate(edges):
            got = float(lengths[chord_on == c].sum())
            if not (e.length * (1 - length_rtol) - 2 * e.tol <= got <= e.length + 2 * e.tol + 1e-12 * e.length):
                raise CheckFailed(f"face {r}: the mesh chords on OCC edge {c} add up to {got:.10g}, "
                                  f"the edge is {e.length:.10g} long (rtol {length_rtol:.4g})")
        occ_length = sum(e.length for e in edges)
        mesh_length = float(lengths.sum())
        area_err = abs(mesh_area - occ_area) / occ_area
        if area_err > rtol:
            raise CheckFailed(f"face {r}: mesh area {mesh_area:.10g}, OCC face area {occ_area:.10g} "
                              f"(relative error {area_err:.3g} > {rtol})")
        # The region between a chord and its curve is at most chord x deflection (2/3 of it for
        # a circular segment); twice that, over every chord, bounds an honest mesh's area error,
        # plus a band of each edge's tolerance along it (OCC's area of a tolerant face counts
        # edges whose ends are up to the vertex tolerance apart).
        area_bound = (2.0 * float(np.sum(lengths * sag)) + 1e-9 * occ_area + floor * mesh_length
                      + sum(e.tol * e.length for e in edges))
        if abs(mesh_area - occ_area) > area_bound:
            raise CheckFailed(f"face {r}: mesh area {mesh_area:.12g}, OCC face area {occ_area:.12g}: "
                              f"off by {abs(mesh_area - occ_area):.3g}, more than the chords' "
                              f"deflection allows ({area_bound:.3g})")
        # --- every (sampled) centroid inside the face, or within the chordal band of its boundary
        sample = rows if len(rows) <= MAX_CENTROIDS else rows[np.linspace(0, len(rows) - 1, MAX_CENTROIDS).astype(int)]
        band = 2.0 * deflection + 4 * floor
        outside = []
        # OCC's classifiers work to absolute tolerances (Precision::Confusion, 1e-7): on a face
        # 7e-4 across they called points 5e-5 inside it OUT. They classify a copy of the face
        # moved to the origin and scaled to unit size; the distances stay the face's own.
        unit, centre, scale = _unit_copy(face)
        fast = BRepTopAdaptor_FClass2d(unit, floor / scale)
        uv0, uvm = _plane_uv(unit)
        for t in sample:
            c = pts[tri[t]].mean(axis=0)
            cu = (c - centre) / scale
            u, v = (cu - uv0) @ uvm
            if fast.Perform(gp_Pnt2d(float(u), float(v))) == TopAbs_IN:
                continue  # (a polygonal classifier: wrong only within its deflection of the boundary)
            state = BRepClass_FaceClassifier(unit, gp_Pnt(*map(float, cu)), floor / scale).State()
            if state != TopAbs_IN and _nearest(c, edges) > band:
                outside.append(t)
        if outside:
            c = pts2[tri[outside[0]]].mean(axis=0)
            raise CheckFailed(f"face {r}: {len(outside)} of {len(sample)} sampled triangles of region {r} "
                              f"lie outside OCC face {r} (a hole meshed as material, or another face), "
                              f"e.g. the one with centroid ({c[0]:.9g}, {c[1]:.9g})")
        report.faces.append(dict(mesh_area=mesh_area, occ_area=occ_area, area_err=area_err,
                                 mesh_length=mesh_length, occ_length=occ_length, deflection=deflection))
    return report


def _unit_copy(face):
    """``(copy, centre, scale)``: ``face`` moved by -centre (its bounding box's) and scaled by
    1 / scale (its diagonal), so that a point ``p`` of the face is ``(p - centre) / scale`` there."""
    b = _bbox(face)
    centre = 0.5 * (b[:3] + b[3:])
    scale = float(np.linalg.norm(b[3:] - b[:3])) or 1.0
    move, shrink = gp_Trsf(), gp_Trsf()
    move.SetTranslation(gp_Vec(*map(float, -centre)))
    shrink.SetScale(gp_Pnt(0.0, 0.0, 0.0), 1.0 / scale)
    return TopoDS.Face_s(BRepBuilderAPI_Transform(face, shrink * move, True).Shape()), centre, scale


def _plane_uv(face):
    """``(origin, (3, 2) matrix)`` taking a 3D point of the face's plane to its (u, v) parameters."""
    pos = BRepAdaptor_Surface(face).Plane().Position()
    vec = [np.array([d.X(), d.Y(), d.Z()]) for d in (pos.Location(), pos.XDirection(), pos.YDirection())]
    return vec[0], np.stack(vec[1:], axis=1)


def _region_boundary(tri):
    """Sides of ``tri`` (k, 3) that belong to one triangle of the set: (b, 2) vertex ids."""
    sides = np.concatenate([tri[:, [1, 2]], tri[:, [2, 0]], tri[:, [0, 1]]])
    key = np.sort(sides, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return sides[cnt[inv.ravel()] == 1]


def _edges_of_points(pts, vids, edges):
    """For each vertex id, the set of OCC edge indices it lies on (within each edge's tolerance)."""
    out = {}
    for v in vids:
        p = pts[v]
        out[int(v)] = {c for c, e in enumerate(edges)
                       if e.near_box(p, 2 * e.tol) and e.distance(p, within=e.tol) <= e.tol}
    return out


def _nearest(p, edges):
    return min(e.distance(p) for e in edges)
