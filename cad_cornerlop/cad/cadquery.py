"""CadQuery objects to TopoDS shapes (no CadQuery import: objects are recognised by duck typing).

``Sketch`` gives its faces (or, with a selection, the selected items), ``Workplane`` its stack
(``.vals()``), any ``Shape`` (Face, Wire, Edge, Compound, Solid) its ``.wrapped`` TopoDS shape.
"""

from ..errors import CADError


_GONE = object()


def _version():
    import sys

    return getattr(sys.modules.get("cadquery"), "__version__", "?")


def is_cadquery(obj):
    """Whether ``obj`` is a CadQuery object (checked on its type's module, without importing CadQuery)."""
    return type(obj).__module__.split(".")[0] == "cadquery"


def to_shapes(obj, *, selection=False):
    """TopoDS shapes of a CadQuery object (a Workplane's pending wires when it only holds wires).

    Parameters
    ----------
    obj : cadquery.Sketch, cadquery.Workplane, cadquery.Shape or cadquery.Plane-free sequence thereof
    selection : bool
        For a ``Sketch``: use its current selection (e.g. ``sketch.edges(">X")``) when it has one,
        instead of its faces.
    """
    name = type(obj).__name__
    if name == "Sketch":
        # CadQuery has no public accessor for a sketch's faces while it holds a selection
        # (vals() gives the selection, reset() changes the user's object): its attributes,
        # checked, so that a CadQuery that renames them gives an error, not a wrong face
        sel, faces, edges = (getattr(obj, a, _GONE) for a in ("_selection", "_faces", "_edges"))
        if _GONE in (sel, faces, edges):
            raise CADError("this CadQuery version's Sketch has no _selection / _faces / _edges "
                           f"(cadquery {_version()}): pass its faces instead, e.g. sketch.reset().vals()")
        if selection and sel is not None:
            items = list(sel)
        elif faces is not None and faces.Faces():
            items = [faces]
        elif edges:
            raise CADError("the cadquery Sketch has edges but no faces: call .assemble() to make faces")
        else:
            raise CADError("the cadquery Sketch is empty")
        return [_wrapped(v, "Sketch selection") for v in items]
    if name == "Workplane":
        vals = obj.vals()
        pending = [] if selection else list(getattr(obj.ctx, "pendingWires", []) or [])
        if pending and all(type(v).__name__ == "Wire" for v in vals):
            vals = pending  # rect().circle(): the stack holds the last wire only, pendingWires all
        if not vals:
            raise CADError("the cadquery Workplane holds no shapes")
        out = []
        for v in vals:
            out.extend(to_shapes(v, selection=selection) if is_cadquery(v) and type(v).__name__ == "Sketch" else [_wrapped(v, "Workplane")])
        return out
    return [_wrapped(obj, "object")]


def _wrapped(v, where):
    w = getattr(v, "wrapped", None)
    if w is None or type(w).__module__.split(".")[0] != "OCP":
        raise CADError(f"cadquery {where} item {type(v).__name__} is not a shape (a location or vector?)")
    return w


def plane_frame(plane):
    """``(origin, xdir, zdir)`` tuples of a ``cadquery.Plane``."""
    return tuple(plane.origin.toTuple()), tuple(plane.xDir.toTuple()), tuple(plane.zDir.toTuple())
