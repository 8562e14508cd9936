"""``mesh()``: source -> PRCC -> refinement -> Mesh. Orchestration only."""

from __future__ import annotations

import math
import os

import numpy as np

from ._gc import paused
from .errors import CADError, InputError
from .options import Options, fallback_options, resolve


def to_prcc(source, *, faces=None, read_timeout=None):
    """The PRCC of ``source`` and, for CAD input, the CAD information (plane, edges, faces).

    The one dispatch from an input to its PRCC: :func:`mesh` (so :func:`~cad_cornerlop.mesh_many`'s
    workers too) and the ``cornerlop`` command call it (``cli.load`` adds reading the file, with its
    ``.py`` scripts, and its messages).

    Parameters
    ----------
    source : PRCC, shapely geometry, path, or CAD object
        A :class:`~cad_cornerlop.prcc.PRCC`, a shapely ``Polygon`` / ``MultiPolygon``, the path
        of a Triangle ``.poly`` file or of a CAD file (STEP, BREP, DXF, SVG), or a CadQuery /
        build123d / OCC object (sketch, face, wire, workplane, compound).
    faces : list of str or int, optional
        CAD input only: the faces to mesh (default all), indices, ``"largest"`` or CadQuery
        selector strings (:func:`cad_cornerlop.cad.faces.choose_faces`).
    read_timeout : float, optional
        Seconds OCC may take to read a CAD file.
    """
    from .prcc import PRCC

    if isinstance(source, PRCC) or (type(source).__module__ or "").startswith("shapely"):
        if faces:
            raise InputError("faces applies to CAD input, not to a PRCC or shapely geometry")
        return (source if isinstance(source, PRCC) else PRCC.from_shapely(source)), None
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if path.lower().endswith(".poly"):
            if faces:
                raise InputError("faces applies to CAD input, not to a .poly file")
            return PRCC.from_poly(path), None
        from .cad import read_cad_file

        source = read_cad_file(path, timeout=read_timeout)
    from .cad import _shapes, from_cad
    from .cad import faces as cad_faces

    try:
        if faces:
            return from_cad(source, faces=cad_faces.choose_faces(_shapes(source), faces))
        return from_cad(source)
    except CADError:
        raise
    except TypeError as exc:  # pragma: no cover - from_cad raises CADError for unknown types
        raise InputError(f"cannot mesh an object of type {type(source).__name__}") from exc


def mesh(source, options=None, *, boundaries=None, regions=None, progress=None, **overrides):
    """Quality triangular mesh of a face, a sketch or a curve complex, by corner lopping.

    Parameters
    ----------
    source : PRCC, shapely geometry, path of a .poly / .step / .brep file, or CAD object
        What to mesh (see :func:`to_prcc`).
    options : None, str, Options or dict
        None: the default preset (``"quality"``); a preset name (``"quality"``, ``"proven"``:
        Algorithm 1 as analysed, ``"lean"``: fewest points); an :class:`Options`; or a dict of
        its fields. See :class:`Options` for every field.
    boundaries, regions : dict, optional
        Named physical groups: name to CAD edges / faces (selector results, objects) or ids.
        Resolved and checked before meshing.
    progress : callable, optional
        ``progress(points, estimate)``, called every ~2% of the estimated point count.
    **overrides
        :class:`Options` fields on top of ``options`` (``max_area=0.01``, ``min_angle=30``,
        ``size=...``, ``order=2``, ...); an unknown name is an :class:`InputError` that lists
        the valid ones.

    Returns
    -------
    Mesh
        With :attr:`Mesh.options` the options it was made with, and :attr:`Mesh.fallback` the
        reason when the preset's refinement could not finish and its fallback preset made it.

    Examples
    --------
    >>> import shapely
    >>> import cad_cornerlop as cl
    >>> m = cl.mesh(shapely.box(0, 0, 2, 1), max_area=0.05)
    >>> bool(m.angles().min() >= m.min_angle) and m.verify().ok
    True
    >>> round(cl.mesh(shapely.box(0, 0, 2, 1), "proven").min_angle, 4)  # kappa of Algorithm 1
    20.7048
    """
    opts = resolve(options, overrides)
    with paused():
        return _mesh(source, opts, boundaries, regions, progress)


def _mesh(source, opts, boundaries, regions, progress):
    prcc, info = to_prcc(source)
    for groups in (boundaries, regions):
        _refuse_shared_selections(groups or {})
    bgroups = {name: _ids(info, objs, "edge") for name, objs in (boundaries or {}).items()}
    rgroups = {name: _ids(info, objs, "face") for name, objs in (regions or {}).items()}
    _check_groups(prcc, bgroups, rgroups)
    opts = _resolve_max_edge(opts, prcc, info, bgroups)
    from .refine import driver

    m = _refine(prcc, opts, progress)
    if info is not None:
        m.plane = info.plane
    m.boundary_groups, m.region_groups = bgroups, rgroups
    if opts.order == 2:
        m = m.elevate(2)
        if driver.CHECK_EVERY_MESH:
            m.verify()
    return m


def _refine(prcc, opts, progress):
    """Refine with ``opts``; when that cannot finish and ``opts`` is a preset's with a
    fallback, once more with the fallback preset's quality rules (the size options kept)."""
    from .errors import RefinementError
    from .refine.driver import refine

    try:
        m = refine(prcc, opts, progress=progress)
    except RefinementError as exc:
        other = fallback_options(opts) if opts.preset_name is not None else None
        if other is None:
            raise
        try:
            m = refine(prcc, other, progress=progress)
        except RefinementError as again:
            raise RefinementError(f"{again} (this was the fallback to {opts.fallback!r}: the "
                                  f"{opts.preset_name!r} settings could not finish either: {exc})",
                                  again.result) from again
        m.fallback = f"{opts.fallback}: the {opts.preset_name!r} settings could not finish ({exc})"
        m.options = other
        return m
    m.options = opts
    return m


def _resolve_max_edge(opts, prcc, info, bgroups):
    """``max_edge`` by group name or CAD selection -> by PRCC curve index (all of a CAD
    edge's curves); curve indices are checked by the refinement."""
    me = opts.max_edge
    if isinstance(me, float) or (isinstance(me, dict) and all(isinstance(k, (int, np.integer)) for k in me)):
        return opts
    src = np.asarray(prcc.source, np.int64)
    out = {}

    def put(ids, h, what):
        curves = np.flatnonzero(np.isin(src, np.asarray(ids, np.int64)))
        if not len(curves):
            raise InputError(f"option max_edge: {what} has no curve in the input")
        for c in curves.tolist():
            out[c] = min(h, out.get(c, math.inf))

    pairs = me.items() if isinstance(me, dict) else me
    for key, h in pairs:
        if isinstance(key, (int, np.integer)) and isinstance(me, dict):
            out[int(key)] = min(float(h), out.get(int(key), math.inf))
        elif isinstance(key, str):
            if key not in bgroups:
                raise InputError(f"option max_edge names group {key!r}, which is not in boundaries "
                                 f"({', '.join(map(repr, bgroups)) or 'none given'})")
            put(bgroups[key], float(h), f"group {key!r}")
        else:
            put(_ids(info, key, "edge"), float(h), f"the selection {type(key).__name__}")
    return opts.replace(max_edge=out)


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


def _check_groups(prcc, bgroups, rgroups):
    n_src = int(np.max(prcc.source)) + 1 if len(prcc.source) else 0
    for name, ids in bgroups.items():
        bad = ids[(ids < 0) | (ids >= n_src)]
        if len(bad):
            raise InputError(f"boundary group {name!r} names edge {int(bad[0])}, not part of the input (edges 0..{n_src - 1})")
    n_reg = len(prcc.region_names)
    for name, ids in rgroups.items():
        bad = ids[(ids < 0) | (ids >= n_reg)]
        if len(bad):
            raise InputError(f"region group {name!r} names region {int(bad[0])}, not part of the input (regions 0..{n_reg - 1})")
