"""The immutable refinement parameters: quality criteria, size control and caps."""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field

import numpy as np

#: The minimum angle Pav & Walkington prove for straight input away from small input angles:
#: arcsin(1 / (2 sqrt 2)) ~ 20.705 degrees (Theorem 1 with eta = mu = 1, zeta = sqrt 2).
PROVEN_MIN_ANGLE = math.degrees(math.asin(1.0 / (2.0 * math.sqrt(2.0))))


#: Default chordal tolerance, relative to the model size (``Options.max_deflection``).
DEFLECTION_REL = 1e-3


@dataclass(frozen=True)
class Options:
    """Parameters of Algorithm 1 (CORNERLOP) and of the size control on top of it.

    Parameters
    ----------
    min_angle : float
        kappa, in degrees: triangles with a smaller angle are split (rule 13). Default
        :data:`PROVEN_MIN_ANGLE`; larger values (Triangle users ask for 30-34) usually work
        but are not covered by the proof and may end at ``max_points``.
    beta : float
        Splitting fraction in [1/2, 1): an encroached ball shrinks to ``beta * d(p)`` (rule 11).
    tau : float
        Bound on the total variation of every curve (Definition 4), at most pi/3; curves are
        pre-split until they meet it.
    max_area : float or None
        Global maximum triangle area.
    region_max_area : dict of int to float
        Maximum area per region id (face), on top of ``max_area``.
    size : callable or None
        ``size(x, y) -> h``, vectorised over arrays: the target edge length at (x, y).
        A triangle is split while its area exceeds that of an equilateral triangle of side h
        at its centroid.
    max_edge : dict of int to float
        Per input curve (PRCC curve index): maximum length of the mesh edges on it.
    max_points : int or None
        Cap on the number of mesh points; ``None`` picks one from the input (see
        :func:`default_max_points`). Hitting it raises :class:`~cad_cornerlop.RefinementError`.
    split : {"bisector", "angle"}
        Where an encroached subcurve is split: where the curve meets the perpendicular bisector
        of its chord (the choice that gives Assumption 1, Corollaries 1-2), or the angle-bisector
        heuristic of Section 6.
    offcenters : bool
        Insert Ungor's off-centres instead of circumcentres for bad triangles (fewer points; the
        off-centre lies on the circumcentre's side of the shortest edge inside the circumcircle).
    offcenter_angle : float or None
        The angle (degrees) the off-centre's new triangle on the shortest edge is built to
        have; ``None`` (the default) is ``min_angle``: Ungor's off-centre, just good enough,
        the fewest points. A larger value (42 with ``min_angle=34``, say) puts the off-centre
        nearer the shortest edge: a few more points, but far fewer triangles just above kappa,
        which is what :attr:`smooth` then has to lift (about half the work at 38 degrees).
        Outside the analysis when above ``min_angle``; Lemma 6 is still checked and
        ``max_points`` guards termination (values near 60 do not terminate).
    steiner : {"offcenter", "optimal"}
        The point rule 13 inserts for a bad triangle: the off-centre (or circumcentre, see
        ``offcenters``), or a locally optimal point: on the bisector of the shortest edge,
        between the nearest point the analysis admits (at B l from every vertex, B = 1 /
        (2 sin kappa)) and the circumcentre, the one whose new triangles are best (the farthest
        whose new triangles all meet kappa).
    lop_angle : float
        Corners where two curves meet at a tangent angle below this many degrees are lopped
        (steps 4-7). 90, the default, is Algorithm 1: every acute corner, and the termination
        proof covers any input. Lower values (60, say) lop fewer corners and give fewer points:
        for straight segments and kappa <= 20.7 deg, Ruppert's analysis still bounds the
        refinement at corners of 60 deg or more; for curves meeting between ``lop_angle`` and
        90 deg no proof applies, and ``max_points`` is the guard. Lemma 6 is checked by
        :meth:`~cad_cornerlop.Mesh.verify` either way.
    ball_arcs : bool
        Section 6's large-angle fix: protect every lopped ball with pseudo-input arcs on its
        boundary (pieces of at most 60 degrees, kept free of points like a curve; retired
        when the ball shrinks, their points staying). Fewer large angles next to small input
        angles, for some more points. Off by default (Algorithm 1 as analysed).
    max_deflection : float or None
        Chordal tolerance: the largest distance between a boundary edge and its curve (as OCC's
        and gmsh's meshers have). ``None`` (the default) is :data:`DEFLECTION_REL` times the
        model size (the diagonal of its bounding box), which keeps the area a curved face
        loses to its chords well under 1%; ``math.inf`` leaves the curves to tau and the
        quality rules alone. Enforced as a largest edge length on each curve piece, from the
        piece's largest curvature k: ``2 sqrt(2 delta / k - delta**2)``, the chord of a circle
        of radius 1/k whose sagitta is delta.
    coarsen : bool or int
        After refinement (before ``smooth``), remove the Steiner points the mesh does not need,
        then collapse pairs of free Steiner points joined by an edge into their midpoint. A
        change is kept only if the mesh stays exactly Delaunay and every new triangle meets
        kappa (below it only where step 13 leaves a triangle alone: circumcentre in a ball) and
        its area bound; a point inside a curve goes only if the merged subcurve is still a mesh
        edge with an empty closed diametral disk. Lemma 6 holds for the result. An int is the
        number of passes, with three sweeps of smoothing (and the repair by rules 11-13)
        between two passes; True means 3. Without a size bound 3 passes take 10-30% of the
        points off Triangle's examples; on a size-driven mesh of 776k triangles 1 pass takes
        12% of them for ~6x the refinement time. Off by default (Algorithm 1's output as is).
    """

    min_angle: float = PROVEN_MIN_ANGLE
    beta: float = 0.95
    tau: float = 0.5
    max_area: float | None = None
    region_max_area: dict = field(default_factory=dict)
    size: object = None
    max_edge: dict = field(default_factory=dict)
    max_points: int | None = None
    split: str = "bisector"
    offcenters: bool = True
    offcenter_angle: float | None = None
    steiner: str = "offcenter"
    lop_angle: float = 90.0
    ball_arcs: bool = False
    smooth: int = 0
    coarsen: bool | int = False
    max_deflection: float | None = None

    def __post_init__(self):
        from .errors import InputError

        if not (0.0 <= self.min_angle < 60.0):
            raise InputError(f"min_angle must be in [0, 60) degrees, got {self.min_angle}")
        if not (0.5 <= self.beta < 1.0):
            raise InputError(f"beta must be in [1/2, 1), got {self.beta}")
        if not (0.0 < self.tau <= math.pi / 3 + 1e-12):
            raise InputError(f"tau must be in (0, pi/3], got {self.tau}")
        if self.max_area is not None and not (self.max_area > 0 and math.isfinite(self.max_area)):
            raise InputError(f"max_area must be a positive finite number, got {self.max_area}")
        for r, a in self.region_max_area.items():
            if not (a > 0):
                raise InputError(f"region_max_area[{r}] must be positive, got {a}")
        for c, h in self.max_edge.items():
            if not (h > 0):
                raise InputError(f"max_edge[{c}] must be positive, got {h}")
        try:
            sweeps = None if isinstance(self.smooth, bool) else operator.index(self.smooth)
        except TypeError:
            sweeps = None
        if sweeps is None or not 0 <= sweeps <= 1000:
            raise InputError(f"smooth must be a number of sweeps in 0..1000, got {self.smooth!r}")
        object.__setattr__(self, "smooth", int(sweeps))
        if not (0.0 < self.lop_angle <= 90.0):
            raise InputError(f"lop_angle must be in (0, 90] degrees, got {self.lop_angle}")
        if self.split not in ("bisector", "angle"):
            raise InputError(f"split must be 'bisector' or 'angle', got {self.split!r}")
        if self.offcenter_angle is not None and not (0.0 < self.offcenter_angle < 60.0):
            raise InputError(f"offcenter_angle must be in (0, 60) degrees, got {self.offcenter_angle}")
        if self.steiner not in ("offcenter", "optimal"):
            raise InputError(f"steiner must be 'offcenter' or 'optimal', got {self.steiner!r}")
        try:
            on = self.coarsen is True or self.coarsen is np.True_
            passes = 3 if on else operator.index(self.coarsen)
        except TypeError:
            passes = None
        if passes is None or not 0 <= passes <= 20:
            raise InputError("coarsen must be True, False or a number of passes in 0..20, "
                             f"got {self.coarsen!r}")
        object.__setattr__(self, "coarsen", int(passes))
        if self.size is not None and not callable(self.size):
            raise InputError("size must be a callable size(x, y) -> h")
        if self.max_deflection is not None and not (
                isinstance(self.max_deflection, (int, float, np.floating, np.integer))
                and not isinstance(self.max_deflection, bool) and self.max_deflection > 0):
            raise InputError(f"max_deflection must be a positive length (or math.inf), got {self.max_deflection!r}")
        if self.max_points is not None and self.max_points < 3:
            raise InputError(f"max_points must be at least 3, got {self.max_points}")


def default_max_points(n_input: int, area: float, opts: Options) -> int:
    """A cap derived from the input: generous over what the size limits ask for."""
    base = 200_000 + 2_000 * n_input
    if opts.max_area is not None:
        base += int(8.0 * area / opts.max_area)
    if opts.region_max_area:
        base += int(8.0 * area / min(opts.region_max_area.values()))
    if opts.size is not None:
        base += 5_000_000
    return base
