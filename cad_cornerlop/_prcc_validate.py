"""Transitional: the two names ``cad/occ.py`` imports from the module that is now
:mod:`cad_cornerlop.prcc.validate`.  Delete this file once ``cad/occ.py`` (being edited
elsewhere when the package moved, issue 17) imports ``from ..prcc.validate`` itself."""

from .prcc.validate import closest_to_point, endpoints

__all__ = ["closest_to_point", "endpoints"]
