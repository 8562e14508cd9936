"""The meshing options: one immutable :class:`Options` object, its presets, and its checks.

Every option is a field of :class:`Options`, documented once, in the field's ``doc``; the class
docstring, :func:`cad_cornerlop.mesh`'s keyword overrides and the command line's flags
(``cornerlop mesh --help``) are all made from the fields, so a default or a help text lives in
one place. A preset is a named set of field values on top of the defaults:

- ``"quality"`` (the default): the triangles a finite-element user wants;
- ``"proven"``: Algorithm 1 as Pav & Walkington analyse it (kappa 20.7 deg, off-centres, every
  acute corner lopped), the settings the termination proof covers;
- ``"lean"``: the fewest points (corners lopped below 60 deg, locally optimal Steiner points,
  three coarsening passes).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import operator
from dataclasses import InitVar, dataclass, field

import numpy as np

#: The minimum angle Pav & Walkington prove for straight input away from small input angles:
#: arcsin(1 / (2 sqrt 2)) ~ 20.705 degrees (Theorem 1 with eta = mu = 1, zeta = sqrt 2).
PROVEN_MIN_ANGLE = math.degrees(math.asin(1.0 / (2.0 * math.sqrt(2.0))))

#: Default chordal tolerance, relative to the model size (``Options.max_deflection``).
DEFLECTION_REL = 1e-3

#: Default chordal tolerance on the curves of a face, relative to its area over its boundary
#: length (``Options.max_deflection``): a chord of sagitta s cuts at most 0.67 c s off its curve
#: (a circular arc's segment over c s: 2/3 when flat, 0.669 at the tau bound), so the chords of
#: a face take at most 0.67 x 0.0145 = 0.97% of its area. The model-size bound alone let a small
#: or thin face of a multi-face sketch lose up to 14% of its area (the stress test's slivers).
#: (1e-2 doubled the 80 x 80-hole plate's mesh, 256k to 496k triangles: its circles' tau chords,
#: 0.88% of the face, were split once more.)
FACE_DEFLECTION_REL = 0.0145

#: Bytes per mesh point at the peak: the arrays ``refine._state.allocate`` makes come to 440
#: per point of capacity (32 for the point, 2 x 168 for its two triangles: vertices,
#: neighbours, region, bound, queues and scratch; 72 for curve segments when there are as many
#: as points), the Mesh's copies to 80 more; the rest is room for temporaries.
BYTES_PER_POINT = 600

STEINER = ("circumcenter", "offcenter", "optimal")


def _opt(default, doc, *, flag=None, factory=None):
    """A field with its documentation and its command-line flag.

    ``flag`` is None (no flag) or a dict of :meth:`argparse.ArgumentParser.add_argument`
    keywords (``type``, ``metavar``, ``choices``, ``action``, ``nargs``, ``const``, and
    ``help`` if it should differ from the first sentence of ``doc``)."""
    meta = {"doc": doc, "flag": flag}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


def positive_number(text):
    """A command-line value: a positive finite number (argparse's ``type=``)."""
    import argparse

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return v


def _id_value(text):
    """``ID=VALUE`` (a region id and an area, a curve and a length) or ``VALUE``."""
    import argparse

    key, sep, val = text.rpartition("=")
    v = positive_number(val)
    if not sep:
        return v
    try:
        return (int(key), v)
    except ValueError:
        return (key, v)  # a boundary group name (max_edge)


def _constant_size(h, x, y):
    """A constant target edge length (module level: it pickles, for ``mesh_many``)."""
    return np.full(np.shape(x), h)


@dataclass(frozen=True)
class Options:
    min_angle: float = _opt(
        30.0,
        "kappa, in degrees: triangles with a smaller angle are split (rule 13). The proof "
        "covers up to arcsin(1/(2 sqrt 2)) ~ 20.7 deg (:data:`PROVEN_MIN_ANGLE`); larger values "
        "usually work but may end at ``max_points``, and the triangles next to lopped corners "
        "(small input angles) are exempt either way.",
        flag=dict(type=float, metavar="DEG", help="smallest angle kappa, degrees"))
    max_area: float | None = _opt(
        None, "Global maximum triangle area.", flag=dict(type=positive_number, metavar="A"))
    size: object = _opt(
        None,
        "Target edge length: a number, or a callable ``size(x, y) -> h`` vectorised over arrays. "
        "A triangle is split while its area exceeds that of an equilateral triangle of side h at "
        "its centroid. The values must be positive and finite, and of the shape of ``x``.",
        flag=dict(type=positive_number, metavar="H", help="constant target edge length"))
    region_max_area: dict = _opt(
        None, "Maximum area per region id (face index), on top of ``max_area``.",
        factory=dict, flag=dict(type=_id_value, metavar="ID=A", action="append",
                                help="largest triangle area in region ID (repeatable)"))
    max_edge: object = _opt(
        None,
        "Maximum length of the mesh edges on boundary curves: a number (every curve), a dict "
        "of PRCC curve index or boundary group name (see ``boundaries``) to a length, or a list "
        "of ``(selection, length)`` pairs where a selection is what ``boundaries`` takes (CAD "
        "edges, selector results, edge ids).",
        factory=dict, flag=dict(type=_id_value, metavar="[CURVE=]L", action="append",
                                help="largest edge length on the boundary curves, or on input "
                                     "curve CURVE (an index; repeatable)"))
    curve_size: float | None = _opt(
        0.8,
        "With a size bound (``max_area``, ``region_max_area``, ``size``): the mesh edges on "
        "every curve at most this many times the side of the equilateral triangle at the "
        "smallest bound next to the curve, as gmsh meshes its curves at the target size first "
        "(curves are split at parameter midpoints, so the edges end between half this and "
        "this). 0.8 rather than 1: on the CAD plate the P1 error per triangle is then 0.94-0.99 "
        "of gmsh's from 16k to 1.6M triangles instead of 0.975-1.10 (``python -m "
        "cad_cornerlop.bench quality``). None: curves are split only where encroached, by "
        "``max_edge`` and ``max_deflection``, which leaves boundary edges up to ~1.4 times that "
        "side.",
        flag=dict(type=positive_number, metavar="F", help="curve edges at most F times the side of the "
                  "equilateral triangle at the size bound"))
    max_deflection: float | None = _opt(
        None,
        "Chordal tolerance: the largest distance between a boundary edge and its curve (as OCC's "
        "and gmsh's meshers have). None is, on each curve, the smaller of "
        ":data:`DEFLECTION_REL` times the model size (its bounding-box diagonal) and "
        ":data:`FACE_DEFLECTION_REL` times the area over the boundary length of each face it "
        "bounds, which keeps the area every curved face loses to its chords under 1% (0.97%), "
        "a small or thin face of a large model too; ``math.inf`` leaves the curves to tau and "
        "the quality rules alone. Enforced "
        "as a largest edge length on each curve piece from its largest curvature k: "
        "``2 sqrt(2 delta / k - delta**2)``, the chord of a circle of radius 1/k whose sagitta "
        "is delta.",
        flag=dict(type=positive_number, metavar="D", help="largest distance of a boundary edge from its "
                  "curve (default 1e-3 of the model size, and "
                  "0.0145 of each face's area over its boundary length)"))
    steiner: str = _opt(
        "offcenter",
        "The point rule 13 inserts for a bad triangle: ``\"circumcenter\"``; ``\"offcenter\"``, "
        "Ungor's off-centre (fewer points: on the circumcentre's side of the shortest edge, "
        "inside the circumcircle); or ``\"optimal\"``, a locally optimal point on the bisector "
        "of the shortest edge, between the nearest point the analysis admits (at B l from "
        "every vertex, B = 1 / (2 sin kappa)) and the circumcentre, the farthest whose new "
        "triangles all meet kappa.",
        flag=dict(choices=STEINER))
    offcenter_angle: float | None = _opt(
        None,
        "The angle (degrees) the off-centre's new triangle on the shortest edge is built to "
        "have; None is ``min_angle``: Ungor's off-centre, just good enough, the fewest points. "
        "A larger value (42 with ``min_angle=34``) puts the off-centre nearer the shortest edge: "
        "a few more points, far fewer triangles just above kappa. Outside the analysis when "
        "above ``min_angle``; Lemma 6 is still checked and ``max_points`` guards termination.",
        flag=dict(type=float, metavar="DEG", help="the angle the off-centres aim at (default: "
                  "the min angle)"))
    smooth: int = _opt(
        0,
        "Sweeps of angle smoothing after the refinement (0: none): free Steiner points move to "
        "raise their smallest angle, the mesh is kept Delaunay, and rules 11-13 repair it.",
        flag=dict(type=int, metavar="N", help="sweeps of angle smoothing after the refinement"))
    odt: int = _opt(
        3,
        "Sweeps of size-evening smoothing after the refinement (and ``coarsen``, before "
        "``smooth``; 0: none): each Steiner point moves to the area-weighted mean of its star's "
        "circumcentres (Chen and Xu's optimal Delaunay triangulation step), each point inside a "
        "curve toward the midpoint of its neighbours on the curve, with Lawson flips after each "
        "move; a move is kept only under ``smooth``'s exact checks and if no star triangle "
        "falls below kappa. The triangles' sizes and shapes even out toward equilateral ones of "
        "one size: on the CAD plate the area variation halves and the P1 error per triangle "
        "drops by a fifth (``python -m cad_cornerlop.bench quality``).",
        flag=dict(type=int, metavar="N", help="sweeps of size-evening (ODT) smoothing after the "
                  "refinement"))
    coarsen: bool | int = _opt(
        False,
        "After refinement (before ``smooth``), remove the Steiner points the mesh does not need, "
        "then collapse pairs of free Steiner points joined by an edge into their midpoint. A "
        "change is kept only if the mesh stays exactly Delaunay and every new triangle meets "
        "kappa and its area bound; a point inside a curve goes only if the merged subcurve is "
        "still a mesh edge with an empty closed diametral disk. Lemma 6 holds for the result. "
        "An int is the number of passes, with three sweeps of smoothing between two passes; "
        "True means 3.",
        flag=dict(type=int, metavar="PASSES", nargs="?", const=3,
                  help="remove unneeded Steiner points (PASSES, default 3)"))
    lop_angle: float = _opt(
        90.0,
        "Corners where two curves meet at a tangent angle below this many degrees are lopped "
        "(steps 4-7). 90 is Algorithm 1: every acute corner, and the termination proof covers "
        "any input. Lower values (60) lop fewer corners and give fewer points: for straight "
        "segments and kappa <= 20.7 deg Ruppert's analysis still bounds the refinement at "
        "corners of 60 deg or more; for curves meeting between ``lop_angle`` and 90 deg no "
        "proof applies, and ``max_points`` is the guard.",
        flag=dict(type=float, metavar="DEG", help="lop the corners below this angle (90: every "
                  "acute corner, as the paper)"))
    ball_arcs: bool = _opt(
        False,
        "Section 6's large-angle fix: protect every lopped ball with pseudo-input arcs on its "
        "boundary (pieces of at most 60 degrees, kept free of points like a curve; retired when "
        "the ball shrinks, their points staying). Fewer large angles next to small input "
        "angles, for some more points.",
        flag=dict(action="store_true", help="protect lopped balls with pseudo-input arcs "
                  "(Section 6: fewer large angles)"))
    beta: float = _opt(
        0.95, "Splitting fraction in [1/2, 1): an encroached ball shrinks to ``beta * d(p)`` "
        "(rule 11).", flag=dict(type=float, metavar="B"))
    tau: float = _opt(
        0.5, "Bound on the total variation of every curve, radians (Definition 4), at most "
        "pi/3; curves are pre-split until they meet it.",
        flag=dict(type=float, metavar="T", help="curve total-variation bound, radians"))
    split: str = _opt(
        "bisector",
        "Where an encroached subcurve is split: where the curve meets the perpendicular "
        "bisector of its chord (``\"bisector\"``, the choice that gives Assumption 1), or "
        "Section 6's angle-bisector heuristic (``\"angle\"``).",
        flag=dict(choices=("bisector", "angle")))
    max_points: int | None = _opt(
        None,
        "Cap on the number of mesh points; None picks one from the input (see "
        ":func:`default_max_points`). Hitting it raises "
        ":class:`~cad_cornerlop.RefinementError`; a request whose estimated size exceeds the "
        "cap or this machine's memory is refused before anything is allocated.",
        flag=dict(type=int, metavar="N", help="point cap (default: from the input)"))
    order: int = _opt(
        1,
        "Element order: 1, three-node triangles; 2, six-node triangles and three-node edges "
        "with the curve-edge midpoints on the exact curves (see "
        ":meth:`~cad_cornerlop.Mesh.elevate`).",
        flag=dict(type=int, choices=(1, 2)))
    fallback: str | None = _opt(
        "proven",
        "A preset to mesh with instead when refinement with these options cannot finish (the "
        "point cap, or a split point with no room in floating point), keeping the size "
        "options; the mesh says so in :attr:`~cad_cornerlop.Mesh.fallback`. None: raise. Only a "
        "preset's own quality rules fall back (see :attr:`preset_name`): with rules of one's "
        "own (``min_angle=34``, say) refinement errors are raised.",
        flag=dict(metavar="PRESET", help="preset to mesh with when the preset's refinement "
                  "cannot finish (none: fail)"))
    offcenters: InitVar[bool | None] = None

    def __post_init__(self, offcenters):
        if offcenters is not None:  # the old spelling: offcenters=False means circumcentres
            if not isinstance(offcenters, (bool, np.bool_)):
                _bad("offcenters", offcenters, "True or False")
            if not offcenters:
                object.__setattr__(self, "steiner", "circumcenter")
        _validate(self)

    # ------------------------------------------------------------------------------------

    @classmethod
    def preset(cls, name: str = "quality", **overrides) -> "Options":
        """The options of preset ``name`` (see :data:`PRESETS`), with ``overrides`` on top."""
        return cls(**{**_preset_fields(name), **overrides})

    @classmethod
    def fields(cls) -> tuple:
        """The option names, in the order they are documented."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes) -> "Options":
        """A copy with ``changes``; an unknown name is an :class:`~cad_cornerlop.InputError`."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    @property
    def size_function(self):
        """``size`` as a function of (x, y), or None."""
        if self.size is None or callable(self.size):
            return self.size
        return functools.partial(_constant_size, float(self.size))

    @property
    def preset_name(self) -> str | None:
        """The preset whose quality rules (:data:`QUALITY_FIELDS`) these options have, or None
        for rules of one's own (``min_angle=34``, say). A fallback covers a preset's rules
        only: rules of one's own that cannot finish raise."""
        for name in PRESETS:
            base = _preset_fields(name)
            if all(_same(getattr(self, k), base[k]) for k in QUALITY_FIELDS):
                return name
        return None

    @property
    def uses_proven_settings(self) -> bool:
        """Whether the quality rules are those Algorithm 1's analysis covers (kappa at most
        20.7 deg, circumcentres or off-centres, every acute corner lopped, beta and tau in
        range; size bounds only add points)."""
        return (self.min_angle <= PROVEN_MIN_ANGLE + 1e-12 and self.lop_angle == 90.0
                and self.steiner in ("circumcenter", "offcenter")
                and (self.offcenter_angle is None or self.offcenter_angle <= self.min_angle)
                and self.split == "bisector")


#: Preset name to the fields it sets (the rest are the defaults above).
PRESETS = {
    # the field defaults above: kappa 30, three ODT sweeps, curve edges at 0.8 of the target
    # size (bench quality: P1 error x triangles 0.987 of gmsh's at 10k triangles on the CAD
    # plate, 0.958 at 30k, 0.944 at 100k, 0.982 at 1M; with curve_size 1: 0.975, 1.065, 1.102,
    # 1.027; 1.31 with the proven settings)
    "quality": {},
    "proven": {"min_angle": PROVEN_MIN_ANGLE, "steiner": "offcenter", "offcenter_angle": None,
               "smooth": 0, "odt": 0, "curve_size": None, "coarsen": 0, "lop_angle": 90.0,
               "ball_arcs": False, "split": "bisector", "fallback": None},
    "lean": {"min_angle": PROVEN_MIN_ANGLE, "steiner": "optimal", "offcenter_angle": None,
             "smooth": 0, "odt": 0, "curve_size": None, "coarsen": 3, "lop_angle": 60.0,
             "ball_arcs": False, "split": "bisector", "fallback": "proven"},
}

#: The preset ``mesh()`` uses when no options are given.
DEFAULT_PRESET = "quality"

#: The fields a preset's quality rules are made of: a fallback replaces these, keeping the size
#: options (max_area, size, max_edge, max_deflection, ...) and the point cap.
QUALITY_FIELDS = ("min_angle", "steiner", "offcenter_angle", "smooth", "odt", "curve_size",
                  "coarsen", "lop_angle", "ball_arcs", "split")


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= 1e-12 * max(1.0, abs(b))
    return a == b


def _preset_fields(name):
    from .errors import InputError

    if not isinstance(name, str) or name not in PRESETS:
        raise InputError(f"unknown preset {name!r}; the presets are {', '.join(map(repr, PRESETS))}")
    defaults = {f.name: (f.default_factory() if f.default_factory is not dataclasses.MISSING
                         else f.default) for f in dataclasses.fields(Options)}
    return {**defaults, **PRESETS[name]}


def resolve(options=None, overrides=None) -> Options:
    """``options`` (None: the default preset; a preset name; an :class:`Options`; a dict of
    fields) with ``overrides`` on top, as :func:`cad_cornerlop.mesh` takes them."""
    from .errors import InputError

    overrides = dict(overrides or {})
    _check_names(overrides)
    # the old call style: min_angle=None, region_max_area=None, max_edge=None meant the default
    for name in ("min_angle", "region_max_area", "max_edge", "smooth", "coarsen", "lop_angle",
                 "beta", "tau", "split", "steiner", "order", "ball_arcs"):
        if name in overrides and overrides[name] is None:
            del overrides[name]
    if options is None or isinstance(options, str):
        base = _preset_fields(DEFAULT_PRESET if options is None else options)
        return Options(**{**base, **overrides})
    if isinstance(options, Options):
        return dataclasses.replace(options, **overrides) if overrides else options
    if isinstance(options, dict):
        _check_names(options)
        base = _preset_fields(DEFAULT_PRESET)
        return Options(**{**base, **options, **overrides})
    raise InputError(f"options must be None, a preset name ({', '.join(map(repr, PRESETS))}), "
                     f"an Options or a dict, not {type(options).__name__}")


def fallback_options(opts: Options) -> Options | None:
    """The options to retry with when ``opts`` cannot finish: its fallback preset's quality
    rules with ``opts``'s size options, or None."""
    if opts.fallback is None:
        return None
    base = _preset_fields(opts.fallback)
    return dataclasses.replace(opts, **{k: base[k] for k in QUALITY_FIELDS}, fallback=None)


def _check_names(kw):
    from .errors import InputError

    names = set(Options.fields()) | {"offcenters"}
    unknown = sorted(set(kw) - names)
    if unknown:
        raise InputError(f"unknown option{'s' * (len(unknown) > 1)} {', '.join(map(repr, unknown))}; "
                         f"the options are {', '.join(Options.fields())}")


# ---------------------------------------------------------------------------------------------
# validation: every field, when the Options is made


def _bad(name, value, what):
    from .errors import InputError

    raise InputError(f"option {name}={value!r}: must be {what}")


def _is_real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def _real(o, name, lo, hi, what, *, lo_open=False, hi_open=True, none=False):
    v = getattr(o, name)
    if v is None and none:
        return
    if not _is_real(v) or math.isnan(v):
        _bad(name, v, f"a number, {what}")
    v = float(v)
    if (v < lo or (lo_open and v == lo)) or (v > hi or (hi_open and v == hi)):
        _bad(name, getattr(o, name), what)
    object.__setattr__(o, name, v)


def _count(o, name, lo, hi, what, *, none=False):
    v = getattr(o, name)
    if v is None and none:
        return
    try:
        n = None if isinstance(v, (bool, np.bool_)) else operator.index(v)
    except TypeError:
        n = None
    if n is None or not lo <= n <= hi:
        _bad(name, v, what)
    object.__setattr__(o, name, int(n))


def _area(name, v):
    if not _is_real(v) or not (math.isfinite(v) and v > 0):
        _bad(name, v, "a positive finite area")
    if v < np.finfo(float).tiny:
        _bad(name, v, "a normal positive number (subnormal areas cannot be meshed)")
    return float(v)


def _choice(o, name, choices):
    v = getattr(o, name)
    if not isinstance(v, str) or v not in choices:
        _bad(name, v, "one of " + ", ".join(map(repr, choices)))


def _validate(o: Options) -> None:
    _real(o, "min_angle", 0.0, 60.0, "in [0, 60) degrees")
    _real(o, "beta", 0.5, 1.0, "in [1/2, 1)")
    _real(o, "tau", 0.0, math.pi / 3 + 1e-12, "in (0, pi/3] radians", lo_open=True, hi_open=False)
    _real(o, "lop_angle", 0.0, 90.0, "in (0, 90] degrees", lo_open=True, hi_open=False)
    _real(o, "offcenter_angle", 0.0, 60.0, "in (0, 60) degrees (or None)", lo_open=True, none=True)
    if o.max_area is not None:
        object.__setattr__(o, "max_area", _area("max_area", o.max_area))
    if not isinstance(o.region_max_area, dict):
        pairs = o.region_max_area
        if isinstance(pairs, (list, tuple)) and all(isinstance(p, tuple) and len(p) == 2 for p in pairs):
            object.__setattr__(o, "region_max_area", dict(pairs))
        else:
            _bad("region_max_area", o.region_max_area, "a dict of region id to area")
    for r, a in o.region_max_area.items():
        if isinstance(r, (bool, np.bool_)) or not isinstance(r, (int, np.integer)) or r < 0:
            _bad("region_max_area", o.region_max_area, f"keyed by region ids (got key {r!r})")
        _area(f"region_max_area[{r}]", a)
    _validate_max_edge(o)
    if o.size is not None and not callable(o.size):
        if not _is_real(o.size) or not (math.isfinite(o.size) and o.size > 0):
            _bad("size", o.size, "a positive length or a callable size(x, y) -> h")
        object.__setattr__(o, "size", float(o.size))
    if o.max_deflection is not None and not (_is_real(o.max_deflection) and o.max_deflection > 0):
        _bad("max_deflection", o.max_deflection, "a positive length (or math.inf)")
    _count(o, "smooth", 0, 1000, "a number of sweeps in 0..1000")
    _count(o, "odt", 0, 1000, "a number of sweeps in 0..1000")
    _real(o, "curve_size", 0.1, 10.0, "in [0.1, 10] (or None)", hi_open=False, none=True)
    if o.coarsen is True or o.coarsen is np.True_:
        object.__setattr__(o, "coarsen", 3)
    elif o.coarsen is False or o.coarsen is np.False_:
        object.__setattr__(o, "coarsen", 0)
    _count(o, "coarsen", 0, 20, "True, False or a number of passes in 0..20")
    _count(o, "max_points", 3, 2**62, "a whole number of points, at least 3 (or None)", none=True)
    _count(o, "order", 1, 2, "1 or 2")
    _choice(o, "split", ("bisector", "angle"))
    _choice(o, "steiner", STEINER)
    if not isinstance(o.ball_arcs, (bool, np.bool_)):
        _bad("ball_arcs", o.ball_arcs, "True or False")
    object.__setattr__(o, "ball_arcs", bool(o.ball_arcs))
    if o.fallback is not None:
        _choice(o, "fallback", tuple(PRESETS))


def _validate_max_edge(o):
    me = o.max_edge
    if me is None:
        object.__setattr__(o, "max_edge", {})
        return
    if _is_real(me):
        if not (math.isfinite(me) and me > 0):
            _bad("max_edge", me, "a positive length")
        object.__setattr__(o, "max_edge", float(me))
        return
    if isinstance(me, (list, tuple)):
        if not all(isinstance(p, tuple) and len(p) == 2 for p in me):
            _bad("max_edge", me, "a number, a dict of curve index or group name to a length, "
                                 "or a list of (selection, length) pairs")
        items = [(k, v) for k, v in me]
        if all(isinstance(k, (int, np.integer, str)) for k, _ in items):
            object.__setattr__(o, "max_edge", dict(items))  # from the command line
        else:
            object.__setattr__(o, "max_edge", tuple(items))
        items = list(o.max_edge.items()) if isinstance(o.max_edge, dict) else items
    elif isinstance(me, dict):
        items = list(me.items())
    else:
        _bad("max_edge", me, "a number, a dict of curve index or group name to a length, "
                             "or a list of (selection, length) pairs")
    for k, v in items:
        if isinstance(k, (bool, np.bool_)) or (isinstance(k, (int, np.integer)) and k < 0):
            _bad("max_edge", me, f"keyed by curve indices or group names (got key {k!r})")
        if not _is_real(v) or not (math.isfinite(v) and v > 0):
            _bad(f"max_edge[{k!r}]" if not isinstance(k, (list, tuple)) else "max_edge", v,
                 "a positive length")


# ---------------------------------------------------------------------------------------------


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


def _doc() -> str:
    lines = [
        "The meshing options (immutable): the quality rules of Algorithm 1 (CORNERLOP), the size",
        "control on top of them, and the caps.",
        "",
        "``Options()`` is the default preset's options (:data:`DEFAULT_PRESET`), ",
        "``Options.preset(name, **overrides)`` a preset's (:data:`PRESETS`: ``\"quality\"``, ",
        "``\"proven\"``, ``\"lean\"``). Every field is checked when the object is made: a wrong",
        "type or range is an :class:`~cad_cornerlop.InputError` naming the field and the value.",
        "",
        "Parameters",
        "----------",
    ]
    import textwrap

    for f in dataclasses.fields(Options):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        lines.append(f"{f.name} : default {default!r}")
        lines.extend(textwrap.wrap(f.metadata["doc"], 88, initial_indent="    ",
                                   subsequent_indent="    "))
    lines += ["offcenters : bool, optional", "    The old spelling: ``offcenters=False`` is "
              "``steiner=\"circumcenter\"``."]
    return "\n".join(lines)


Options.__doc__ = _doc()
