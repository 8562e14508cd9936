"""A matplotlib picture of a mesh: triangles shaded by minimum angle, input curves, lopped balls,
and a histogram of the minimum angles.

Uses ``matplotlib.figure.Figure`` directly (not ``pyplot``), so it never needs a display and
never touches pyplot's global state; show the figure in a notebook by returning it.
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError
from . import groups as _groups
from .pyvista import cell_quality


def _curve_lines(mesh):
    """Polylines of the input curves: the exact curves of ``mesh.prcc``, else the marked edges."""
    prcc = getattr(mesh, "prcc", None)
    curves = getattr(prcc, "curves", None)
    if curves and all(hasattr(c, "polyline") for c in curves):
        return [np.asarray(c.polyline(), np.float64)[:, :2] for c in curves]
    edges = np.asarray(mesh.edges, np.int64).reshape(-1, 2)
    return list(np.asarray(mesh.points, np.float64)[edges])


def plot(mesh, *, screenshot=None, show_curves=True, show_balls=True, histogram=True, ax=None):
    """Draw ``mesh`` with matplotlib; optionally save a PNG.

    Parameters
    ----------
    mesh : Mesh
    screenshot : str or path-like, optional
        Save the figure there (format from the extension, e.g. ``.png``).
    show_curves : bool
        Draw the input curves over the triangles (``mesh.prcc.curves[i].polyline()`` when the
        mesh has its PRCC, else the marked edges).
    show_balls : bool
        Outline the protective balls: circles of radius ``ball_radius`` about ``points[lopped]``.
    histogram : bool
        Add a panel with the histogram of the triangles' minimum angles (the requested
        ``mesh.min_angle`` marked).
    ax : matplotlib Axes or (Axes, Axes), optional
        Draw the mesh into this axes (and the histogram into the second one when a pair is
        given); by default a new figure is made.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from cad_cornerlop.result import Mesh
    >>> m = Mesh(np.array([[0., 0], [1, 0], [0, 1]]), np.array([[0, 1, 2]]), np.array([0]))
    >>> fig = plot(m)
    >>> len(fig.axes)  # mesh, its colour bar, histogram
    3
    """
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle
    from matplotlib.tri import Triangulation

    _groups.check_mesh(mesh)
    hax = None
    if ax is None:
        fig = Figure(figsize=(11, 5) if histogram else (7.5, 5), layout="constrained")
        if histogram:
            ax, hax = fig.subplots(1, 2, width_ratios=[3, 1.2])
        else:
            ax = fig.subplots()
    else:
        if isinstance(ax, (tuple, list)):
            ax, hax = ax
        fig = ax.figure
    if getattr(mesh, "order", 1) == 2:  # a second-order mesh is drawn by its vertex triangles
        mesh = mesh.vertex_mesh()
    pts = np.asarray(mesh.points, np.float64)
    tri = np.asarray(mesh.triangles, np.int64).reshape(-1, 3)
    min_angle, _ = cell_quality(mesh)
    if len(tri):
        shade = ax.tripcolor(Triangulation(pts[:, 0], pts[:, 1], tri), facecolors=min_angle,
                             cmap="viridis", vmin=0.0, vmax=60.0, edgecolors="k", linewidth=0.25)
        fig.colorbar(shade, ax=ax, label="minimum angle (degrees)", shrink=0.85)
    if show_curves:
        ax.add_collection(LineCollection(_curve_lines(mesh), colors="crimson", linewidths=1.4))
    lopped = np.asarray(mesh.lopped, np.int64)
    radius = np.asarray(mesh.ball_radius, np.float64)
    if show_balls and len(lopped):
        balls = [Circle(pts[v], r) for v, r in zip(lopped, radius)]
        ax.add_collection(PatchCollection(balls, facecolor="none", edgecolor="darkorange",
                                          linewidth=1.2, linestyle="--"))
        ax.plot(pts[lopped, 0], pts[lopped, 1], "o", color="darkorange", ms=3)
    ax.set_aspect("equal")
    ax.autoscale_view()
    worst = f"{min_angle.min():.1f}" if len(tri) else "-"
    ax.set_title(f"{len(tri)} triangles, {len(pts)} points, smallest angle {worst}\N{DEGREE SIGN}")
    if histogram and hax is not None:
        hax.hist(min_angle, bins=np.arange(0.0, 62.0, 2.0), color="steelblue", edgecolor="white")
        if mesh.min_angle:
            hax.axvline(mesh.min_angle, color="crimson", linestyle="--",
                        label=f"\N{GREEK SMALL LETTER KAPPA} = {mesh.min_angle:.1f}\N{DEGREE SIGN}")
            hax.legend(loc="upper left")
        hax.set_xlabel("minimum angle of triangle (degrees)")
        hax.set_ylabel("triangles")
    if screenshot is not None:
        try:
            fig.savefig(screenshot, dpi=150)
        except OSError as exc:
            raise FormatError(f"cannot write {str(screenshot)!r}: {exc.strerror or exc}") from exc
    return fig
