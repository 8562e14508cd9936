"""The piecewise regular curve complex (PRCC, Definition 1 of Pav & Walkington).

- :mod:`.complex`: the :class:`PRCC` class (points, curves, sides, regions; its constructors
  and queries), :class:`PackedPRCC` (the arrays the refinement kernel takes) and :func:`lfs0`;
- :mod:`.validate`: Definition 1 checked on polylines of the exact curves, then on the curves;
- :mod:`.broadphase`: the uniform grid of boxes the validation's broad phase runs on;
- :mod:`.regions`: the faces of the curve arrangement and which region each one is.
"""

from .complex import PRCC, TOL_REL, PackedPRCC, lfs0

__all__ = ["PRCC", "PackedPRCC", "TOL_REL", "lfs0"]
