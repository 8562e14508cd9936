"""The matplotlib picture: written off-screen to a PNG, with the parts it promises."""

import struct
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

from cad_cornerlop.errors import FormatError
from test_io import square_with_hole

matplotlib.use("Agg")


@pytest.fixture
def mesh():
    return square_with_hole()


def png_size(path):
    """(width, height) from the PNG signature and IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.slow
def test_plot_writes_a_png(mesh, tmp_path):
    path = tmp_path / "mesh.png"
    fig = mesh.plot(screenshot=path)
    assert path.stat().st_size > 20_000  # a real picture, not an empty canvas
    w, h = png_size(path)
    dpi = 150
    assert (w, h) == tuple(round(x * dpi) for x in fig.get_size_inches())
    assert len(fig.axes) == 3  # mesh, colour bar, histogram


def test_plot_shades_triangles_by_min_angle(mesh):
    from matplotlib.collections import PolyCollection

    fig = mesh.plot(histogram=False, show_curves=False, show_balls=False)
    ax = fig.axes[0]
    shade = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(shade) == 1 and np.allclose(shade[0].get_array(), mesh.angles().min(1))


def test_histogram_counts_every_triangle(mesh):
    fig = mesh.plot()
    hist_ax = fig.axes[1]  # mesh and histogram come first, the colour bar after
    heights = [p.get_height() for p in hist_ax.patches]
    assert sum(heights) == mesh.n_triangles
    kappa = [line for line in hist_ax.lines if np.allclose(line.get_xdata(), mesh.min_angle)]
    assert len(kappa) == 1


def test_balls_and_curves_drawn(mesh):
    from matplotlib.collections import LineCollection, PatchCollection

    ax = mesh.plot(histogram=False).axes[0]
    balls = [c for c in ax.collections if isinstance(c, PatchCollection)]
    assert len(balls) == 1 and len(balls[0].get_paths()) == len(mesh.lopped)
    # the circles' extents: centre +- radius, in data coordinates
    ext = [p.get_extents() for p in balls[0].get_paths()]
    for box, v, r in zip(ext, mesh.lopped, mesh.ball_radius):
        assert np.allclose([box.x0, box.y0, box.x1, box.y1], [*(mesh.points[v] - r), *(mesh.points[v] + r)], atol=1e-9)
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert sum(len(c.get_segments()) for c in lines) == len(mesh.edges)


def test_curves_come_from_the_prcc_when_present(mesh):
    from matplotlib.collections import LineCollection

    arc = SimpleNamespace(polyline=lambda: np.column_stack([np.cos(np.linspace(0, 1, 9)), np.sin(np.linspace(0, 1, 9))]))
    mesh.prcc = SimpleNamespace(curves=[arc, arc])
    ax = mesh.plot(histogram=False, show_balls=False).axes[0]
    segs = [s for c in ax.collections if isinstance(c, LineCollection) for s in c.get_segments()]
    assert len(segs) == 2 and all(np.allclose(s, arc.polyline()) for s in segs)


def test_plot_into_given_axes(mesh):
    from matplotlib.figure import Figure

    fig = Figure()
    ax, hax = fig.subplots(1, 2)
    out = mesh.plot(ax=(ax, hax))
    assert out is fig and len(hax.patches) > 0 and len(ax.collections) >= 2


@pytest.mark.slow
def test_unwritable_screenshot(mesh, tmp_path):
    with pytest.raises(FormatError, match="cannot write"):
        mesh.plot(screenshot=tmp_path / "missing" / "m.png")
