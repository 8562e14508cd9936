"""build123d objects to TopoDS shapes (no build123d import: objects are recognised by duck typing).

``BuildSketch`` gives its placed ``.sketch``, ``BuildLine`` its ``.line``, ``BuildPart`` its ``.part``;
a ``ShapeList`` (e.g. ``sketch.edges().filter_by(Axis.Y)``) its items; any ``Shape`` (Sketch, Face,
Compound, Wire, Edge, ...) its ``.wrapped`` TopoDS shape.
"""

from ..errors import CADError

_BUILDERS = {"BuildSketch": "sketch", "BuildLine": "line", "BuildPart": "part"}


def is_build123d(obj):
    """Whether ``obj`` is a build123d object (checked on its type's module, without importing build123d)."""
    return type(obj).__module__.split(".")[0] == "build123d"


def to_shapes(obj):
    """TopoDS shapes of a build123d object (builder, ShapeList or Shape)."""
    name = type(obj).__name__
    if name in _BUILDERS:
        inner = getattr(obj, _BUILDERS[name])
        if inner is None:
            raise CADError(f"the build123d {name} is empty")
        return to_shapes(inner)
    if isinstance(obj, (list, tuple)):  # ShapeList is a list subclass
        out = []
        for v in obj:
            out.extend(to_shapes(v))
        return out
    try:
        w = getattr(obj, "wrapped", None)
    except AssertionError:  # build123d asserts on a null shape (Face(sketch) makes one, say)
        raise CADError(f"the build123d {name} is a null shape (it holds no geometry)") from None
    if w is None or type(w).__module__.split(".")[0] != "OCP":
        raise CADError(f"build123d {name} is not a shape")
    return [w]


def plane_frame(plane):
    """``(origin, xdir, zdir)`` tuples of a ``build123d.Plane``."""
    return tuple(plane.origin), tuple(plane.x_dir), tuple(plane.z_dir)
