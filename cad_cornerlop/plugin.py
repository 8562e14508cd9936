"""``import cad_cornerlop.plugin``: a ``.mesh(options=None, **overrides)`` method on CAD sketches.

CadQuery's documented way to extend ``Workplane`` (as cq_warehouse does) is to set a function
as an attribute of the class; this module does that, once, when it is imported, and nothing
is changed unless it is::

    import cadquery as cq
    import cad_cornerlop.plugin  # noqa: F401

    sketch = cq.Sketch().rect(4, 2).push([(1, 0)]).circle(0.4, mode="s")
    sketch.mesh("quality", max_area=0.01).write("plate.msh")

The method is :func:`cad_cornerlop.mesh` of the object: the same options, presets,
``boundaries``, ``regions`` and ``progress``. It goes on CadQuery's ``Sketch`` and
``Workplane`` and on build123d's ``Sketch``, ``Face`` and ``BuildSketch`` (whichever of the
two is installed).

build123d's shapes already have a ``mesh(tolerance, angular_tolerance=0.1)`` (OCC's
triangulation, which its STL and 3MF exporters call): there the method keeps that meaning
when called as before (a number first, or ``tolerance=``), and meshes with cad_cornerlop
otherwise (no argument, a preset name, an :class:`~cad_cornerlop.Options`, a dict, or
keyword options).
"""

from __future__ import annotations

import numbers

__all__ = ["install", "installed"]

#: (class, the attribute it had before, or None) for every class given a method
_INSTALLED: list = []


def _mesh(self, options=None, **overrides):
    """Mesh this sketch with cad_cornerlop: ``cad_cornerlop.mesh(self, options, **overrides)``."""
    from .api import mesh

    return mesh(self, options, **overrides)


def _mesh_builder(self, options=None, **overrides):
    """Mesh this builder's sketch with cad_cornerlop (``cad_cornerlop.mesh(self.sketch, ...)``)."""
    from .api import mesh

    return mesh(self.sketch, options, **overrides)


def _keeping(occ_mesh):
    """A ``mesh`` that is build123d's own (OCC triangulation) when called the old way."""

    def mesh(self, *args, **kwargs):
        if (args and isinstance(args[0], numbers.Real) and not isinstance(args[0], bool)) \
                or "tolerance" in kwargs or "angular_tolerance" in kwargs:
            return occ_mesh(self, *args, **kwargs)
        return _mesh(self, *args, **kwargs)

    mesh.__doc__ = (f"{_mesh.__doc__}\n\nCalled with a number first (or ``tolerance=``), "
                    f"build123d's own: {occ_mesh.__doc__ or ''}")
    mesh.__wrapped__ = occ_mesh
    return mesh


def install() -> list:
    """Give the CAD classes their ``.mesh`` (done on import; calling it again does nothing).
    Returns the classes changed."""
    if _INSTALLED:
        return [c for c, _ in _INSTALLED]
    targets = []
    try:
        import cadquery as cq
    except ImportError:
        pass
    else:
        targets += [(cq.Sketch, _mesh), (cq.Workplane, _mesh)]
    try:
        import build123d as bd
    except ImportError:
        pass
    else:
        targets += [(bd.Sketch, None), (bd.Face, None), (bd.BuildSketch, _mesh_builder)]
    for cls, fn in targets:
        before = cls.__dict__.get("mesh")
        own = getattr(cls, "mesh", None)
        if fn is None:
            fn = _keeping(own) if own is not None else _mesh
        setattr(cls, "mesh", fn)
        _INSTALLED.append((cls, before))
    return [c for c, _ in _INSTALLED]


def installed() -> list:
    """The classes that have the method."""
    return [c for c, _ in _INSTALLED]


install()
