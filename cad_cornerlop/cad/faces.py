"""The faces of a CAD part as a user holds it: a table of them, and choosing the ones to mesh.

A STEP part is usually a solid: its faces are not coplanar, so one (or a few coplanar ones) must
be chosen. :func:`face_table` describes every face (index, OCC's area, plane normal, holes, edges
by kind) in the order :func:`cad_cornerlop.cad.from_cad` numbers them (``faces=[i]``);
:func:`choose_faces` turns a user's choice (an index, ``"largest"``, or a CadQuery selector
string such as ``">Z"``) into those indices.
"""

from collections import Counter
from dataclasses import dataclass

from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepTools import BRepTools
from OCP.GeomAbs import GeomAbs_Plane
from OCP.TopAbs import TopAbs_EDGE, TopAbs_REVERSED, TopAbs_WIRE

from ..errors import CADError
from . import occ
from ._numbers import num, vector

__all__ = ["FaceRow", "face_table", "format_table", "planar_summary", "choose_faces"]

# OCC's curve types (GeomAbs_*) as the table names them
_KIND = {"Line": "line", "Circle": "circle", "Ellipse": "ellipse", "Hyperbola": "hyperbola",
         "Parabola": "parabola", "BezierCurve": "bezier", "BSplineCurve": "bspline",
         "OffsetCurve": "offset", "OtherCurve": "other"}


@dataclass(frozen=True)
class FaceRow:
    """One face of a part.

    Attributes
    ----------
    index : int
        Its number for ``from_cad(obj, faces=[index])`` and ``cornerlop mesh --face index``.
    area : float
        OCC's area (GProp) of the face.
    normal : tuple of 3 float or None
        The outward normal of a planar face (its plane's axis, flipped for a reversed face);
        None for a face that is not planar.
    surface : str
        OCC's surface type ("Plane", "Cylinder", ...).
    holes : int
        Wires of the face besides its outer wire.
    edges : dict
        Edge kind ("line", "circle", "ellipse", "bezier", "bspline", ...) to count.
    offset : float or None
        The plane's signed distance from the origin along ``normal`` (planar faces).
    """

    index: int
    area: float
    normal: tuple
    surface: str
    holes: int
    edges: dict
    offset: float = None


def face_table(shapes):
    """A :class:`FaceRow` for each face of ``shapes`` (a list of TopoDS shapes), in
    :func:`~cad_cornerlop.cad.from_cad`'s order."""
    return [_row(k, f) for k, f in enumerate(occ.collect_faces(shapes))]


def _row(k, face):
    surf = BRepAdaptor_Surface(face)
    kind = surf.GetType()
    normal = offset = None
    if kind == GeomAbs_Plane:
        pos = surf.Plane().Position()
        d, o = pos.Direction(), pos.Location()
        s = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
        normal = tuple(s * v for v in (d.X(), d.Y(), d.Z()))
        offset = normal[0] * o.X() + normal[1] * o.Y() + normal[2] * o.Z()
    wires = occ.subshapes(face, TopAbs_WIRE)
    outer = BRepTools.OuterWire_s(face)
    holes = len(wires) - (0 if outer.IsNull() else 1)
    edges = Counter(_KIND.get(BRepAdaptor_Curve(e).GetType().name[len("GeomAbs_"):], "other")
                    for e in occ.subshapes(face, TopAbs_EDGE))
    return FaceRow(index=k, area=float(occ._area(face)), normal=normal,
                   surface=kind.name[len("GeomAbs_"):], holes=holes, edges=dict(sorted(edges.items())),
                   offset=offset)


def format_table(rows):
    """The table ``cornerlop info`` prints: one line per face."""
    lines = [f"{'face':>4}  {'area':>12}  {'normal':<24}  {'holes':>5}  edges"]
    for r in rows:
        normal = vector(r.normal, 4) if r.normal is not None else f"not planar ({r.surface.lower()})"
        edges = ", ".join(f"{n} {k}" for k, n in r.edges.items())
        lines.append(f"{r.index:>4}  {num(r.area, 8):>12}  {normal:<24}  {r.holes:>5}  {edges}")
    return lines


def planar_summary(rows, limit=12):
    """``face 0 (area 8, normal (0, 0, -1)); ...``: the planar faces, largest first (for errors)."""
    planar = sorted((r for r in rows if r.normal is not None), key=lambda r: -r.area)
    text = "; ".join(f"face {r.index} (area {num(r.area)}, normal {vector(r.normal, 4)})" for r in planar[:limit])
    if len(planar) > limit:
        text += f"; and {len(planar) - limit} more"
    return text or "none"


def choose_faces(shapes, choices):
    """Face indices (from_cad's order) of a user's choices, in order, without repeats.

    Parameters
    ----------
    shapes : list of TopoDS_Shape
    choices : list of str or int
        Each an index (``3``, ``"3"``), ``"largest"`` (the planar face of largest area), or a
        CadQuery selector string applied to the part's faces (``">Z"``, ``"<X"``, ``"%PLANE and >Y"``).

    Raises
    ------
    CADError
        An index out of range, a selector CadQuery cannot parse, or one that selects no face.
    """
    faces = occ.collect_faces(shapes)
    out = []
    for choice in choices:
        for k in _choose(faces, choice):
            if k not in out:
                out.append(k)
    return out


def _choose(faces, choice):
    text = str(choice).strip()
    try:
        k = int(text)
    except ValueError:
        k = None
    if k is not None:
        if not 0 <= k < len(faces):
            raise CADError(f"face index {k} out of range: the part has {len(faces)} faces (0 to {len(faces) - 1})")
        return [k]
    if text.lower() == "largest":
        rows = [_row(i, f) for i, f in enumerate(faces)]
        planar = [r for r in rows if r.normal is not None]
        if not planar:
            raise CADError("--face largest: the part has no planar face")
        return [max(planar, key=lambda r: r.area).index]
    return _select(faces, text)


def _select(faces, selector):
    """Indices of the faces CadQuery's selector string picks among ``faces``."""
    try:
        import cadquery as cq
    except ImportError as exc:
        raise CADError(f"a face selector ({selector!r}) needs cadquery ({exc})") from exc
    shapes = [cq.Shape.cast(f) for f in faces]
    try:
        picked = cq.selectors.StringSyntaxSelector(selector).filter(shapes)
    except Exception as exc:  # pyparsing's ParseException and ValueErrors of the selector classes
        where = f" at character {exc.loc + 1}" if isinstance(getattr(exc, "loc", None), int) else ""
        raise CADError(f"--face {selector!r} is neither a face index, 'largest', nor a CadQuery "
                       f"selector string (CadQuery cannot parse it{where})") from exc
    out = []
    for p in picked:
        hits = [k for k, f in enumerate(faces) if f.IsSame(p.wrapped)]
        out.extend(k for k in hits if k not in out)
    if not out:
        raise CADError(f"the selector {selector!r} selects no face of the part")
    return out
