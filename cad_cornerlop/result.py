"""The :class:`Mesh` result: arrays, markers, and what the refinement guarantees."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Mesh:
    """A triangular mesh of a curve complex, with its boundary markers and regions.

    Attributes
    ----------
    points : (N, 2) float64
        Vertex coordinates. The first ``n_input`` are the input points of the PRCC (after tau
        pre-splitting), in PRCC order.
    triangles : (M, 3) or (M, 6) int64
        Counter-clockwise vertex ids of the triangles inside the domain; a second-order mesh
        (``order=2``, :meth:`elevate`) adds the midpoint nodes of the edges 0-1, 1-2, 2-0
        (gmsh's node order), numbered after all the vertices.
    regions : (M,) int64
        Region (face) index of each triangle, ``0 .. len(region_names) - 1``.
    edges : (E, 2) or (E, 3) int64
        The mesh edges that lie on input curves (boundaries and interfaces), each oriented
        along its curve's parameter (the files orient them by the domain instead: see
        :func:`cad_cornerlop.io.groups.domain_left`); second order: the midpoint node last,
        on the exact curve.
    edge_curve : (E,) int64
        Index of the input curve (PRCC curve before tau pre-splitting) each edge lies on.
    edge_param : (E, 2) float64 or None
        Curve parameters of each edge's two end points (the vertices are ``curve.point`` of them).
    curve_source : (C,) int64
        For each input curve, the id of the input / CAD edge it came from (the default 1D
        physical group is ``curve_source + 1``).
    region_names : list of str
        One name per region (the default 2D physical group of region ``r`` is ``r + 1``).
    boundary_groups : dict of str to (k,) int64
        User-named 1D groups: name to the ``curve_source`` ids they contain.
    region_groups : dict of str to (k,) int64
        User-named 2D groups: name to the region ids they contain.
    lopped : (K,) int64
        Vertex ids of the input points that were corner-lopped (acute corners).
    ball_radius : (K,) float64
        Final protective-ball radius d(p) of each lopped point.
    n_input : int
        Number of input points (they come first in ``points``).
    min_angle : float
        The requested minimum angle kappa, in degrees.
    completed : bool
        False when refinement stopped at the point cap (``RefinementError`` carries such a mesh).
    plane : tuple of three (3,) arrays or None
        ``(origin, xdir, ydir)`` of the sketch plane, to place the mesh back in 3D.
    prcc : PRCC or None
        The curve complex the mesh was made from (exact curves, used by :meth:`verify`).
    stats : dict
        Counts of the points each rule added (``ball_splits``, ``curve_splits``,
        ``steiner_triangle``), of the Steiner points rejected for encroaching a subcurve
        (``rejected``) and of the times a bad triangle was left alone because its point lay in a
        ball (``skipped_in_ball``; a triangle re-queued in a later round counts again); with
        ``coarsen``, the points taken out (``coarsened``), of them by edge collapse
        (``collapsed``).
    options : Options or None
        The options the mesh was made with (after a fallback, the fallback's).
    fallback : str or None
        None, or why the requested preset's refinement could not finish and which preset made
        the mesh instead (``"proven: ..."``).
    """

    points: np.ndarray
    triangles: np.ndarray
    regions: np.ndarray
    edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    edge_curve: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    edge_param: np.ndarray | None = None
    curve_source: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    region_names: list = field(default_factory=list)
    boundary_groups: dict = field(default_factory=dict)
    region_groups: dict = field(default_factory=dict)
    lopped: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    ball_radius: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float64))
    n_input: int = 0
    min_angle: float = 0.0
    completed: bool = True
    plane: tuple | None = None
    prcc: object = None
    stats: dict = field(default_factory=dict)
    options: object = None
    fallback: str | None = None

    def __repr__(self) -> str:
        tri = np.asarray(self.triangles)
        if len(tri):
            a = self.angles().min()
            angle = f"min angle {a:.2f} deg (kappa {self.min_angle:.2f})"
        else:
            angle = "no triangles"
        state = "completed" if self.completed else "stopped at the point cap"
        extra = f", fell back to {self.fallback.split(':')[0]!r}" if self.fallback else ""
        return (f"<Mesh: {self.n_points} points, {self.n_triangles} triangles, "
                f"{len(self.region_names)} region{'s' * (len(self.region_names) != 1)}, order "
                f"{self.order}, {angle}, {state}{extra}>")

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)

    @property
    def order(self) -> int:
        """1 for 3-node triangles, 2 for 6-node ones."""
        tri = np.asarray(self.triangles)
        return 2 if tri.ndim == 2 and tri.shape[1] == 6 else 1

    def vertex_mesh(self) -> "Mesh":
        """The first-order mesh of the vertices (``self`` when already first order): the
        midpoint nodes, numbered after the vertices, are dropped."""
        if self.order == 1:
            return self
        from dataclasses import replace

        from .high_order import n_vertices

        return replace(self, points=self.points[:n_vertices(self)], triangles=self.triangles[:, :3].copy(),
                       edges=self.edges[:, :2].copy())

    def elevate(self, order: int = 2) -> "Mesh":
        """The second-order mesh: 6-node triangles, curve-edge midpoints on the exact curves,
        curved triangles with a doubtful Jacobian straightened and counted
        (``stats["straightened"]``); see :func:`cad_cornerlop.high_order.elevate`."""
        from .high_order import elevate

        return elevate(self, order)

    def angles(self) -> np.ndarray:
        """Interior angles of every (vertex) triangle, ``(M, 3)`` in degrees (angle at each vertex)."""
        from .measures import angles

        return angles(self.points[np.asarray(self.triangles)[:, :3]])

    def quality(self):
        """Angles, radius-edge ratios and the triangles below kappa with the ball explaining each
        (Lemma 6(2)); see :func:`cad_cornerlop.verify.quality`."""
        from .verify import quality

        return quality(self.vertex_mesh())

    def verify(self, *, raise_on_error=True):
        """Check Lemma 6 and the mesh invariants with exact predicates; see :func:`cad_cornerlop.verify.verify`.

        A second-order mesh: its :meth:`vertex_mesh`, then the midpoints (on the chords, or on
        the exact curves at the arc-length midpoint) and the Jacobians
        (:func:`cad_cornerlop.high_order.check`)."""
        from .verify import _finish, verify

        if self.order == 1:
            return verify(self, raise_on_error=raise_on_error)
        from .high_order import check

        rep = verify(self.vertex_mesh(), raise_on_error=False)
        check(self, rep)
        return _finish(rep, raise_on_error)

    # -- output, implemented in cad_cornerlop.io ------------------------------------------
    def write(self, path, **options):
        """Write the mesh to ``path``; the format follows the extension (see :func:`cad_cornerlop.io.write`)."""
        from .io import write

        return write(self, path, **options)

    def to_pyvista(self, **options):
        """The mesh as a pyvista ``UnstructuredGrid`` (see :func:`cad_cornerlop.io.pyvista.to_pyvista`)."""
        from .io.pyvista import to_pyvista

        return to_pyvista(self, **options)

    def to_ngsolve(self):
        """The mesh as an ``ngsolve.Mesh``, first or second order, names and outward normals
        as in the files (see :func:`cad_cornerlop.io.ngsolve.to_ngsolve`)."""
        from .io.ngsolve import to_ngsolve

        return to_ngsolve(self)

    def plot(self, **options):
        """A picture of the mesh (see :func:`cad_cornerlop.io.plot.plot`)."""
        from .io.plot import plot

        return plot(self, **options)
