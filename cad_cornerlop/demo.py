"""Built-in sketches for ``cornerlop demo`` and the examples: no CAD library, no input file.

- :func:`plate_with_holes`: a filleted rectangle with two round holes and a slot (lines and
  circular arcs), the usual first CAD part;
- :func:`naca4`: a NACA 4-digit airfoil from its formula, as one cubic B-spline whose only
  corner is the sharp trailing edge, in a far-field box; :func:`graded_size` grades the mesh
  towards it; :func:`naca4_family` the codes of a sweep over camber and thickness;
- :func:`mock_airfoil`: the idea of Figure 1 of Pav & Walkington, a "mock air foil" of a
  circular nose and two cubic Beziers meeting at an acute trailing edge, with an elliptic flap;
- :func:`tangent_curves`: Figure 4's situation, five curves meeting at one point at zero
  tangent angle.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .curves import Bezier, CircleArc, EllipseArc, Line, Nurbs
from .errors import InputError
from .prcc import PRCC


def _polygon(corners):
    """Lines around a closed polygon, in order."""
    k = len(corners)
    return [Line(corners[i], corners[(i + 1) % k]) for i in range(k)]


def _circle(center, r):
    """A whole circle as one closed arc (the PRCC pre-splits it into three or more pieces)."""
    return [CircleArc(center, r, 0.0, 2.0 * math.pi)]


def _box(x0, y0, x1, y1):
    return _polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def plate_with_holes(width=4.0, height=2.0, fillet=0.3, hole=0.3, slot=(1.0, 0.4)):
    """A ``width`` x ``height`` plate centred at the origin: filleted corners, two round holes
    on the x axis and a horizontal slot (``(length, width)``) between them.

    Returns
    -------
    PRCC
        One region, ``"plate"``; its curves are lines and circular arcs (exact).

    Examples
    --------
    >>> c = plate_with_holes()
    >>> len(c.curves), c.region_names
    (14, ['plate'])
    >>> c.region_at([(0.0, 0.6), (0.0, 0.0), (-1.2, 0.0)]).tolist()   # plate, slot, hole
    [0, -1, -1]
    """
    w, h, r = 0.5 * width, 0.5 * height, float(fillet)
    if not (0 < r < min(w, h)):
        raise InputError(f"plate_with_holes: fillet must be in (0, {min(w, h)}), got {fillet}")
    outer = []
    # (corner centre of the fillet, start angle): walk the outline counter-clockwise
    for (cx, cy), a in (((w - r, -h + r), -0.5 * math.pi), ((w - r, h - r), 0.0),
                        ((-w + r, h - r), 0.5 * math.pi), ((-w + r, -h + r), math.pi)):
        outer.append(CircleArc((cx, cy), r, a, a + 0.5 * math.pi))
    outer = [outer[0], Line((w, -h + r), (w, h - r)), outer[1], Line((w - r, h), (-w + r, h)),
             outer[2], Line((-w, h - r), (-w, -h + r)), outer[3], Line((-w + r, -h), (w - r, -h))]
    xh = 0.3 * width
    length, sw = slot
    a, b = 0.5 * (length - sw), 0.5 * sw
    slot_loop = [Line((-a, -b), (a, -b)), CircleArc((a, 0.0), b, -0.5 * math.pi, 0.5 * math.pi),
                 Line((a, b), (-a, b)), CircleArc((-a, 0.0), b, 0.5 * math.pi, 1.5 * math.pi)]
    loops = [outer, _circle((-xh, 0.0), hole), _circle((xh, 0.0), hole), slot_loop]
    return PRCC.from_faces([loops], region_names=["plate"])


def naca4_points(code="2412", n=40):
    """Points of a NACA 4-digit airfoil of chord 1 (leading edge at the origin).

    The closed-trailing-edge thickness formula (last coefficient -0.1036), cosine spacing of
    ``n`` stations per side; the points run from the trailing edge ``(1, 0)`` over the upper
    surface to the leading edge and back under the lower surface, ``(2n - 1, 2)``.
    """
    code = str(code)
    if len(code) != 4 or not code.isdigit():
        raise InputError(f"naca4: code must be four digits like '2412', got {code!r}")
    if int(n) < 4:
        raise InputError(f"naca4: need n >= 4 stations per side, got {n}")
    m, p, t = int(code[0]) / 100.0, int(code[1]) / 10.0, int(code[2:]) / 100.0
    if t <= 0:
        raise InputError(f"naca4: thickness {code[2:]} must be positive")
    if m > 0 and not 0 < p < 1:
        raise InputError(f"naca4: cambered airfoil {code!r} needs a camber position digit 1-9")
    x = 0.5 * (1.0 - np.cos(np.linspace(0.0, math.pi, int(n))))
    yt = 5 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    if m > 0:
        fore = x < p
        yc = np.where(fore, m / p**2 * (2 * p * x - x**2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * x - x**2))
        dyc = np.where(fore, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
    else:
        yc = dyc = np.zeros_like(x)
    th = np.arctan(dyc)
    upper = np.column_stack([x - yt * np.sin(th), yc + yt * np.cos(th)])
    lower = np.column_stack([x + yt * np.sin(th), yc - yt * np.cos(th)])
    upper[-1] = lower[-1] = (1.0, 0.0)  # the sharp trailing edge, exactly
    return np.concatenate([upper[::-1], lower[1:]])


def naca4_curve(code="2412", n=40, cuts=(0.03, 0.5, 0.97)):
    """The airfoil as a closed cubic B-spline interpolating :func:`naca4_points`, in pieces.

    scipy's ``make_interp_spline`` (not-a-knot, chord-length parameter in [0, 1]) gives a
    clamped knot vector and the control points; the :class:`~cad_cornerlop.curves.Nurbs` built
    from them is that spline exactly. It starts and ends at the trailing edge, its only corner.

    The spline is returned cut at the parameters ``cuts`` (smooth points of the curve): input
    points close to the trailing edge keep its protective ball small (the ball's radius is
    (sqrt 2 - 1) times the distance to the nearest input point, Algorithm 1 step 6), so the
    mesh is graded there too. ``cuts=()`` gives the whole closed curve.
    """
    from scipy.interpolate import make_interp_spline

    pts = naca4_points(code, n)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    spl = make_interp_spline(s / s[-1], pts, k=3)
    t = np.concatenate([[0.0], np.sort(np.asarray(cuts, float)), [1.0]])
    if not (np.all(np.diff(t) > 0)):
        raise InputError(f"naca4_curve: cuts must be distinct parameters in (0, 1), got {cuts}")
    whole = Nurbs(spl.c, spl.t, 3)
    return [whole] if len(t) == 2 else [whole.sub(a, b) for a, b in zip(t[:-1], t[1:])]


def naca4(code="2412", n=40, box=(-2.0, -1.5, 3.0, 1.5), cuts=(0.03, 0.5, 0.97)):
    """A NACA 4-digit airfoil (chord 1, leading edge at the origin) in a far-field box.

    Parameters
    ----------
    code : str
        The four digits: max camber (% chord), its position (tenths), thickness (% chord).
    n : int
        Stations per side interpolated by the B-spline (:func:`naca4_curve`).
    box : (x0, y0, x1, y1)
        The far-field boundary.
    cuts : sequence of float
        Where the spline is cut into pieces (see :func:`naca4_curve`).

    Returns
    -------
    PRCC
        One region, ``"fluid"``: the box minus the airfoil. Curves: the four box sides, then
        the pieces of the airfoil spline.

    Examples
    --------
    >>> c = naca4("0012", n=12)
    >>> c.region_names, len(c.curves)
    (['fluid'], 8)
    >>> c.region_at([(0.5, 0.0), (0.5, 0.2)]).tolist()   # inside the airfoil, in the fluid
    [-1, 0]
    """
    x0, y0, x1, y1 = box
    if not (x0 < 0 and x1 > 1 and y0 < -0.5 and y1 > 0.5):
        raise InputError(f"naca4: the box {box} must contain the airfoil [0, 1] x [-0.5, 0.5]")
    return PRCC.from_faces([[_box(x0, y0, x1, y1), naca4_curve(code, n, cuts)]], region_names=["fluid"])


def naca4_family(cambers=range(0, 8), thicknesses=range(6, 31, 2), position=4) -> list:
    """The 4-digit codes of a sweep: every camber (% chord, at ``position`` tenths of the
    chord) with every thickness (% chord); a symmetric section is ``00tt``.

    Examples
    --------
    >>> codes = naca4_family()
    >>> len(codes), codes[0], codes[-1]
    (104, '0006', '7430')
    """
    return [f"{m}{position if m else 0}{t:02d}" for m in cambers for t in thicknesses]


def graded_size(h_near=0.02, h_far=0.4, grade=0.3, chord=((0.0, 0.0), (1.0, 0.0))):
    """A size function ``size(x, y)``: ``h_near`` on the chord segment, growing by ``grade``
    per unit distance, capped at ``h_far``.

    Examples
    --------
    >>> f = graded_size(0.02, 0.4, 0.3)
    >>> np.round(f(np.array([0.5, 0.5, 9.0]), np.array([0.0, 1.0, 0.0])), 6).tolist()
    [0.02, 0.32, 0.4]
    """
    a, b = np.asarray(chord[0], float), np.asarray(chord[1], float)
    if not (0 < h_near <= h_far) or grade < 0:
        raise InputError(f"graded_size: need 0 < h_near <= h_far and grade >= 0, got {h_near}, {h_far}, {grade}")
    # a partial of a module-level function, not a closure: it pickles (cl.mesh_many's workers)
    return functools.partial(_graded_size, a, b - a, h_near, h_far, grade)


def _graded_size(a, ab, h_near, h_far, grade, x, y):
    px, py = np.asarray(x, float) - a[0], np.asarray(y, float) - a[1]
    s = np.clip((px * ab[0] + py * ab[1]) / float(ab @ ab), 0.0, 1.0)
    d = np.hypot(px - s * ab[0], py - s * ab[1])
    return np.minimum(h_far, h_near + grade * d)


def mock_airfoil(box=(-1.0, -1.0, 2.5, 1.0)):
    """Figure 1's idea: a mock air foil of exact curves in a box.

    The main element: a circular nose (a half circle of radius 0.1 about ``(0.1, 0)``) and two
    cubic Beziers, tangent to it, meeting at an acute trailing edge ``(1, 0)``; behind and below
    it an elliptic flap (a whole ellipse, tilted 15 degrees down).

    Returns
    -------
    PRCC
        One region, ``"fluid"``.

    Examples
    --------
    >>> c = mock_airfoil()
    >>> c.region_at([(0.5, 0.0), (1.12, -0.08), (0.5, 0.5)]).tolist()
    [-1, -1, 0]
    """
    nose = CircleArc((0.1, 0.0), 0.1, 0.5 * math.pi, 1.5 * math.pi)
    upper = Bezier([(0.1, 0.1), (0.45, 0.1), (0.75, 0.06), (1.0, 0.0)])
    lower = Bezier([(0.1, -0.1), (0.45, -0.1), (0.75, -0.04), (1.0, 0.0)])
    c, s = math.cos(math.radians(-15)), math.sin(math.radians(-15))
    flap = EllipseArc((1.12, -0.08), (0.1 * c, 0.1 * s), (-0.02 * s, 0.02 * c), 0.0, 2.0 * math.pi)
    x0, y0, x1, y1 = box
    return PRCC.from_faces([[_box(x0, y0, x1, y1), [nose, upper, lower], [flap]]], region_names=["fluid"])


def tangent_curves():
    """Figure 4's situation: a line, two circles and two cubic Beziers meeting at the origin,
    all tangent to the x axis there (zero tangent angle), inside a box.

    The line runs along the x axis across the box; the circles (radii 0.3 and 0.6) sit on it
    from above, one inside the other; one cubic leaves the origin to the right between the line
    and the circles, the other to the left below the line.

    Examples
    --------
    >>> c = tangent_curves()
    >>> len(c.region_names) >= 5
    True
    """
    x0, y0, x1, y1 = -1.5, -1.0, 1.5, 1.5
    curves = _box(x0, y0, x1, y1)
    curves[1] = Line((x1, y0), (x1, 0.0))          # right side, cut where the line and cubic end
    curves += [Line((x1, 0.0), (x1, 0.6)), Line((x1, 0.6), (x1, y1))]
    curves[3] = Line((x0, y1), (x0, 0.0))          # left side, cut at the line and the cubic
    curves += [Line((x0, 0.0), (x0, -0.6)), Line((x0, -0.6), (x0, y0))]
    curves += [Line((x0, 0.0), (0.0, 0.0)), Line((0.0, 0.0), (x1, 0.0))]
    for r in (0.3, 0.6):  # each circle from the origin round and back: one closed arc
        curves.append(CircleArc((0.0, r), r, -0.5 * math.pi, 1.5 * math.pi))
    curves.append(Bezier([(0.0, 0.0), (0.5, 0.0), (1.0, 0.15), (x1, 0.6)]))
    curves.append(Bezier([(0.0, 0.0), (-0.5, 0.0), (-1.0, -0.15), (x0, -0.6)]))
    return PRCC.from_curves(curves)
