"""``mesh()``: source -> PRCC -> refinement -> Mesh. Orchestration only."""

from __future__ import annotations

import os

import numpy as np

from .errors import CADError, InputError
from .options import Options, PROVEN_MIN_ANGLE


def to_prcc(source):
    """The PRCC of ``source`` and, for CAD input, the CAD information (plane, edges, faces).

    ``source`` may be a :class:`~cad_cornerlop.prcc.PRCC`, a shapely ``Polygon`` /
    ``MultiPolygon``, the path of a Triangle ``.poly`` file, or a CadQuery / build123d / OCC
    object (sketch, face, wire, workplane, compound).
    """
    from .prcc import PRCC

    if isinstance(source, PRCC):
        return source, None
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if path.lower().endswith(".poly"):
            return PRCC.from_poly(path), None
        from .cad import from_cad, read_cad_file

        return from_cad(read_cad_file(path))
    mod = type(source).__module__ or ""
    if mod.startswith("shapely"):
        return PRCC.from_shapely(source), None
    from .cad import from_cad

    try:
        return from_cad(source)
    except CADError:
        raise
    except TypeError as exc:  # pragma: no cover - from_cad raises CADError for unknown types
        raise InputError(f"cannot mesh an object of type {type(source).__name__}") from exc


def mesh(
    source,
    *,
    min_angle: float | None = None,
    max_area: float | None = None,
    size=None,
    beta: float = 0.95,
    tau: float = 0.5,
    max_points: int | None = None,
    split: str = "bisector",
    offcenters: bool = True,
    offcenter_angle: float | None = None,
    steiner: str = "offcenter",
    lop_angle: float = 90.0,
    ball_arcs: bool = False,
    smooth: int = 0,
    coarsen: bool | int = False,
    max_deflection: float | None = None,
    region_max_area: dict | None = None,
    max_edge: dict | None = None,
    boundaries: dict | None = None,
    regions: dict | None = None,
    progress=None,
    order: int = 1,
):
    """Quality triangular mesh of a face, a sketch or a curve complex, by corner lopping.

    Parameters
    ----------
    source : PRCC, shapely geometry, path of a .poly / .step / .brep file, or CAD object
        What to mesh (see :func:`to_prcc`).
    min_angle : float, optional
        kappa in degrees; default arcsin(1 / (2 sqrt 2)) ~ 20.7, the proven bound.
    max_area : float, optional
        Largest triangle area.
    size : callable, optional
        ``size(x, y) -> h`` vectorised target edge length, for graded meshes.
    beta, tau : float
        Ball shrink factor in [1/2, 1) and curve total-variation bound (rad), Algorithm 1.
    max_points : int, optional
        Point cap; past it :class:`~cad_cornerlop.RefinementError`.
    split : {"bisector", "angle"}
        Subcurve split point: perpendicular bisector of the chord, or Section 6's angle bisector.
    offcenters : bool
        Off-centres instead of circumcentres for bad triangles (fewer points).
    offcenter_angle : float, optional
        The angle the off-centre's new triangle aims at (default ``min_angle``); larger values
        (42 with ``min_angle=34``) give better triangles for ``smooth`` to finish.
    steiner : {"offcenter", "optimal"}
        "optimal": a locally optimal point on the shortest edge's bisector where one makes
        every new triangle meet kappa, else the off-centre (see :class:`Options`).
    lop_angle : float
        Lop corners whose curves meet below this angle (degrees). 90 is Algorithm 1 (every
        acute corner); 60 gives fewer points, with the proof only for straight segments
        (see :class:`Options`).
    ball_arcs : bool
        Section 6's large-angle fix: pseudo-input arcs around every lopped ball.
    smooth : int
        Sweeps of angle smoothing after the refinement (0: none); see :class:`Options`.
    coarsen : bool or int
        Remove the Steiner points the finished mesh does not need (kappa, the area bounds
        and Lemma 6 still hold); an int is the number of passes (True: 3), with smoothing
        between them; see :class:`Options`.
    max_deflection : float, optional
        Chordal tolerance: the largest distance of a boundary edge from its curve; default
        1e-3 of the model size (``math.inf``: none). See :class:`Options`.
    region_max_area : dict, optional
        Region id (face index) to its largest triangle area.
    max_edge : dict, optional
        Input curve index to the largest edge length on it.
    boundaries, regions : dict, optional
        Named physical groups: name to CAD edges / faces (selector results, objects) or ids.
    progress : callable, optional
        ``progress(points, estimate)``, called every ~2% of the estimated point count.
    order : {1, 2}
        2: six-node triangles and three-node edges, midpoints of curve edges on the exact
        curves (see :meth:`Mesh.elevate`).

    Returns
    -------
    Mesh

    Examples
    --------
    >>> import shapely
    >>> import cad_cornerlop as cl
    >>> m = cl.mesh(shapely.box(0, 0, 2, 1), max_area=0.05)
    >>> bool(m.angles().min() >= 20.7) and m.verify().ok
    True
    """
    if order not in (1, 2):
        raise InputError(f"order must be 1 or 2, not {order!r}")
    opts = Options(
        min_angle=PROVEN_MIN_ANGLE if min_angle is None else float(min_angle),
        beta=beta,
        tau=tau,
        max_area=max_area,
        region_max_area=dict(region_max_area or {}),
        size=size,
        max_edge=dict(max_edge or {}),
        max_points=max_points,
        split=split,
        offcenters=offcenters,
        offcenter_angle=None if offcenter_angle is None else float(offcenter_angle),
        steiner=steiner,
        lop_angle=float(lop_angle),
        ball_arcs=bool(ball_arcs),
        smooth=smooth,
        coarsen=coarsen,
        max_deflection=max_deflection,
    )
    prcc, info = to_prcc(source)
    from .refine import driver
    from .refine.driver import refine

    m = refine(prcc, opts, progress=progress)
    if info is not None:
        m.plane = info.plane
    for groups in (boundaries, regions):
        _refuse_shared_selections(groups or {})
    if boundaries:
        m.boundary_groups = {name: _ids(info, objs, "edge") for name, objs in boundaries.items()}
    if regions:
        m.region_groups = {name: _ids(info, objs, "face") for name, objs in regions.items()}
    _check_groups(m)
    if order == 2:
        m = m.elevate(2)
        if driver.CHECK_EVERY_MESH:
            m.verify()
    return m


def _refuse_shared_selections(groups):
    """CadQuery's ``Sketch.edges(sel)`` / ``Workplane.edges(sel)`` narrow the object's own
    selection and return the object itself, so ``{"a": s.edges("<X"), "b": s.edges(">X")}``
    hands the same object (holding only the last selection) to both groups."""
    seen = {}
    for name, objs in groups.items():
        if type(objs).__name__ in ("Sketch", "Workplane"):
            if id(objs) in seen:
                raise InputError(
                    f"groups {seen[id(objs)]!r} and {name!r} were given the same {type(objs).__name__} "
                    "object: its selection is the last one made; pass .vals() of each selection "
                    "(e.g. sketch.reset().edges('<X').vals())")
            seen[id(objs)] = name


def _ids(info, objs, kind) -> np.ndarray:
    """Ids of the CAD edges / faces (or plain ints) in ``objs``."""
    items = objs if isinstance(objs, (list, tuple, np.ndarray, range)) else [objs]
    if all(isinstance(o, (int, np.integer)) for o in items):
        return np.asarray(items, np.int64)
    if info is None:
        raise InputError(f"named {kind} groups need CAD input, or integer {kind} ids")
    ids = info.edge_ids(objs) if kind == "edge" else info.face_ids(objs)
    return np.asarray(ids, np.int64)


def _check_groups(m):
    n_src = int(m.curve_source.max()) + 1 if len(m.curve_source) else 0
    for name, ids in m.boundary_groups.items():
        bad = ids[(ids < 0) | (ids >= n_src)]
        if len(bad):
            raise InputError(f"boundary group {name!r} names edge {int(bad[0])}, not part of the input (edges 0..{n_src - 1})")
    n_reg = len(m.region_names)
    for name, ids in m.region_groups.items():
        bad = ids[(ids < 0) | (ids >= n_reg)]
        if len(bad):
            raise InputError(f"region group {name!r} names region {int(bad[0])}, not part of the input (regions 0..{n_reg - 1})")
