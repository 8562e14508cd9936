"""CAD sketches (CadQuery, build123d, raw OCC shapes) to a PRCC of exact curves.

Nothing here imports a CAD library at import time: an object is recognised by the module of its
type, and :mod:`cad_cornerlop.cad.occ` (the only OCP import) is loaded on first use.
"""

from dataclasses import dataclass, field

import numpy as np

from .._gc import paused
from ..errors import CADError
from . import build123d as _b3d
from ._numbers import plain
from . import cadquery as _cq

__all__ = ["CadInfo", "from_cad", "read_cad_file", "to_brep_bytes", "from_brep_bytes"]


@dataclass
class CadInfo:
    """Where the PRCC of :func:`from_cad` came from.

    Attributes
    ----------
    plane : tuple of three (3,) float64 arrays
        ``(origin, xdir, ydir)`` of the sketch plane; 2D point ``(x, y)`` is
        ``origin + x * xdir + y * ydir`` in 3D, and ``xdir x ydir`` is the first face's normal.
    edges : list of TopoDS_Edge
        The unique OCC edges; ``edges[i]`` is source id ``i`` of the PRCC curves.
    faces : list of TopoDS_Face
        The OCC faces; ``faces[r]`` is region ``r`` (with several faces, their images after OCC's
        General Fuse, which splits edges at T-junctions so touching faces share edges).
    tol : float
        Absolute tolerance used for coplanarity and for matching selected edges geometrically.
    checks : list of occ.FaceCheck
        Per face, OCC's area and boundary length and the complex's, which agreed (see
        :func:`cad_cornerlop.cad.occ.check_against_occ`; :meth:`Mesh.verify` compares the mesh's
        region areas with OCC's too).
    """

    plane: tuple
    edges: list
    faces: list
    tol: float = 0.0
    checks: list = field(default_factory=list, repr=False)
    _alias: list = field(default_factory=list, repr=False)
    _face_alias: list = field(default_factory=list, repr=False)
    _index: object = field(default=None, repr=False)

    def edge_ids(self, objs):
        """Source ids of CAD edges (a selection such as ``sketch.edges(">X")``, a ShapeList, an Edge,
        or a list of those), in order, without repeats; an input edge split at a T-junction gives
        the ids of all its pieces.

        Raises
        ------
        CADError
            If one of the edges is not an edge of the sketch.
        """
        from . import occ

        if self._index is None:
            self._index = occ.EdgeIndex(self._alias, self.tol)
        return self._ids(objs, "edge", self._index)

    def face_ids(self, objs):
        """Region ids of CAD faces (a selection, a ShapeList, a Face, or a list of those).

        Raises
        ------
        CADError
            If one of the faces is not a face of the sketch.
        """
        from . import occ

        return self._ids(objs, "face", lambda s: occ.match_faces(s, self.faces, occ.REL_TOL, self._face_alias))

    def _ids(self, objs, what, match):
        out, seen = [], set()
        items = _items(objs)
        if not items:
            raise CADError(f"the {type(objs).__name__} selection holds no {what}s")
        for label, shapes in items:
            ids = match(shapes)
            if not ids:
                raise CADError(f"{label} holds no {what}s")
            if -1 in ids:
                raise CADError(f"{label} is not a{'n' if what == 'edge' else ''} {what} of the sketch")
            for i in ids:  # a set, not a scan of out per id (quadratic: 6,400 holes took 0.3 s)
                if i not in seen:
                    seen.add(i)
                    out.append(i)
        return out


@paused()
def from_cad(obj, *, plane=None, faces=None):
    """A PRCC of exact curves from a planar CAD sketch.

    Parameters
    ----------
    obj : CadQuery, build123d or OCC object, or a list of them
        ``cq.Sketch``, ``cq.Workplane``, ``cq.Face``/``Wire``/``Compound``; build123d ``Sketch``,
        ``Face``, ``BuildSketch``, ``Compound``, ``ShapeList``; an ``OCP.TopoDS.TopoDS_Shape``.
        Closed wires without faces become faces (nested wires holes).
    plane : optional
        The sketch plane: a ``cq.Plane``, a ``build123d.Plane`` or ``(origin, xdir, normal)``; by
        default the plane of the first face, oriented by its normal.
    faces : sequence of int or of face objects, optional
        Mesh only these faces (indices into the object's faces, or faces of it).

    Returns
    -------
    prcc : PRCC
        Regions = faces in order; curve sources = indices into ``info.edges``.
    info : CadInfo

    Raises
    ------
    CADError
        Unknown object type, non-planar or non-coplanar faces, overlapping faces, a curve end
        beyond its vertex's tolerance, or curves whose exact area or length of a face differs
        from OCC's (:func:`~cad_cornerlop.cad.occ.check_against_occ`).

    Examples
    --------
    >>> import cadquery as cq
    >>> prcc, info = from_cad(cq.Sketch().rect(2, 1))  # doctest: +SKIP
    >>> len(info.edges), len(info.faces)  # doctest: +SKIP
    (4, 1)
    """
    from ..prcc import PRCC, TOL_REL
    from . import occ

    all_faces = occ.collect_faces(_shapes(obj))
    chosen = _select_faces(all_faces, faces, occ)
    size = occ.model_size(chosen)
    tol = occ.REL_TOL * size
    frame = occ.sketch_frame(chosen[0]) if plane is None else _frame(plane)
    occ.check_coplanar(chosen, frame, tol)
    occ.check_overlap(chosen, occ.REL_TOL)
    fused, history = occ.fuse_faces(chosen)
    cx = occ.face_curves(fused, frame, size)
    alias = cx.alias + occ.history_alias(history, cx.alias)
    # Definition 1 first (a crossing is best named as one), then the complex against OCC
    prcc = PRCC(cx.points, cx.curves, cx.ends, cx.left, cx.right,
                region_names=[f"region{f}" for f in range(len(fused))], source=cx.source,
                tol=max(TOL_REL * size, 4.0 * cx.gap))
    lo, hi = cx.points.min(axis=0), cx.points.max(axis=0)
    checks = occ.check_against_occ(cx.curves, cx.left, cx.right, fused, 0.5 * (lo + hi), cx.gap)
    prcc.cad_areas = np.array([c.occ_area for c in checks])  # Mesh.verify() checks the mesh against them
    info = CadInfo(plane=tuple(frame), edges=cx.edges, faces=fused, tol=tol, checks=checks,
                   _alias=alias, _face_alias=[(f, k) for k, f in enumerate(chosen)])
    return prcc, info


def read_cad_file(path, *, timeout=None, check=True):
    """Read a ``.step``/``.stp``/``.brep``/``.dxf``/``.svg`` file to one ``TopoDS_Shape``.

    OCC reads the file in a child process (:mod:`cad_cornerlop.cad.files`): a corrupt file that
    crashes or hangs OCC's reader costs that process, not this one.

    Parameters
    ----------
    timeout : float, optional
        Seconds the reading may take (default: 60 plus 30 per megabyte of the file).
    check : bool
        Refuse a shape with an edge that OCC's checker calls invalid in its face (default).

    Raises
    ------
    CADError
        Missing, empty, corrupt or unreadable file, a directory, unknown extension, a reader that
        crashed or did not finish in time.
    """
    from . import files

    return files.read_cad_file(path, timeout=timeout, check=check)


def to_brep_bytes(obj) -> bytes:
    """The TopoDS shapes of a CAD object (what :func:`from_cad` reads) as binary BREP, to send
    to another process; :func:`from_brep_bytes` gives them back, and ``from_cad`` of those is
    ``from_cad(obj)``.

    Raises
    ------
    CADError
        Not a CAD object.
    """
    from . import occ

    return occ.shapes_to_bytes(_shapes(obj))


def from_brep_bytes(data):
    """The list of TopoDS shapes :func:`to_brep_bytes` wrote."""
    from . import occ

    return occ.shapes_from_bytes(data)


def is_cad(obj) -> bool:
    """Whether ``obj`` is a CadQuery, build123d or OCP object (or a non-empty list of them),
    judged by its type's module, without importing any CAD library."""
    if _cq.is_cadquery(obj) or _b3d.is_build123d(obj) or type(obj).__module__.split(".")[0] == "OCP":
        return True
    return isinstance(obj, (list, tuple)) and len(obj) > 0 and all(is_cad(v) for v in obj)


# ---------------------------------------------------------------------------------------------


def _shapes(obj, selection=False):
    """TopoDS shapes of any supported object (or list of objects)."""
    if _cq.is_cadquery(obj):
        return _cq.to_shapes(obj, selection=selection)
    if _b3d.is_build123d(obj):
        return _b3d.to_shapes(obj)
    if type(obj).__module__.split(".")[0] == "OCP":
        if not hasattr(obj, "ShapeType"):
            raise CADError(f"OCP object {type(obj).__name__} is not a TopoDS shape")
        return [obj]
    if isinstance(obj, (list, tuple)):
        out = []
        for v in obj:
            out.extend(_shapes(v, selection))
        return out
    raise CADError(f"cannot read a sketch from a {type(obj).__module__}.{type(obj).__name__} object "
                   "(expected CadQuery, build123d or OCC shapes)")


def _items(objs):
    """``(label, shapes)`` for each selected item (items of lists, selections and ShapeLists)."""
    if _cq.is_cadquery(objs) and type(objs).__name__ in ("Sketch", "Workplane"):
        shapes = _cq.to_shapes(objs, selection=True)
        return [(f"selected item {k} ({type(objs).__name__})", [s]) for k, s in enumerate(shapes)]
    if isinstance(objs, (list, tuple)):
        return [(f"item {k} ({type(v).__name__})", _shapes(v, True)) for k, v in enumerate(objs)]
    return [(f"{type(objs).__name__} object", _shapes(objs, True))]


def _select_faces(all_faces, faces, occ):
    if faces is None:
        return all_faces
    chosen = []
    for k, f in enumerate(faces):
        if isinstance(f, (int, np.integer)):
            if not 0 <= f < len(all_faces):
                raise CADError(f"face index {f} out of range: the object has {len(all_faces)} faces")
            chosen.append(all_faces[int(f)])
            continue
        ids = occ.match_faces(_shapes(f), all_faces, occ.REL_TOL)
        if not ids or -1 in ids:
            raise CADError(f"faces[{k}] ({type(f).__name__}) is not a face of the object")
        chosen.extend(all_faces[i] for i in ids)
    if not chosen:
        raise CADError("faces= selects no face")
    return chosen


def _frame(plane):
    """``(origin, xdir, ydir)`` from a cq/build123d Plane or ``(origin, xdir, normal)``."""
    if _cq.is_cadquery(plane):
        o, x, n = _cq.plane_frame(plane)
    elif _b3d.is_build123d(plane):
        o, x, n = _b3d.plane_frame(plane)
    else:
        try:
            o, x, n = (np.asarray(a, dtype=np.float64).reshape(3) for a in plane)
        except (TypeError, ValueError) as exc:
            raise CADError(f"plane must be a cq.Plane, a build123d Plane or (origin, xdir, normal), got {plain(plane)}") from exc
    o, x, n = (np.asarray(a, dtype=np.float64) for a in (o, x, n))
    nn = np.linalg.norm(n)
    x = x - np.dot(x, n) / nn**2 * n
    if nn == 0 or np.linalg.norm(x) == 0:
        raise CADError(f"plane has a zero normal or an x direction along its normal: {plain(plane)}")
    n, x = n / nn, x / np.linalg.norm(x)
    return o, x, np.cross(n, x)
