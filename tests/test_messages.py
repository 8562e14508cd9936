"""Error messages print plain numbers: ``(0, 0, 1)``, never ``np.float64(1.0)`` or ``array([...])``."""

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

from cad_cornerlop import CADError  # noqa: E402
from cad_cornerlop.cad import from_cad  # noqa: E402
from cad_cornerlop.cad._numbers import plain  # noqa: E402


def test_plain():
    assert plain((np.zeros(3), [np.float64(1.5), np.int64(2), -0.0])) == "((0, 0, 0), (1.5, 2, 0))"
    assert plain(np.float64(1e-7)) == "1e-07" and plain("x") == "'x'"


@pytest.mark.parametrize("plane, needle", [
    ((np.zeros(3), np.array([0, 0, 1.0]), np.array([0, 0, 1.0])), "((0, 0, 0), (0, 0, 1), (0, 0, 1))"),
    ((np.zeros(3), "ab"), "((0, 0, 0), 'ab')"),
])
def test_plane_errors_print_plain_numbers(plane, needle):
    with pytest.raises(CADError) as e:
        from_cad(cq.Sketch().rect(1, 1), plane=plane)
    assert needle in str(e.value)
    assert "np." not in str(e.value) and "array(" not in str(e.value)


@pytest.mark.parametrize("build", [
    lambda: __import__("cad_cornerlop.curves", fromlist=["EllipseArc"]).EllipseArc(
        np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1e-13]), 0.0, 1.0),
    lambda: __import__("cad_cornerlop.curves", fromlist=["Line"]).Line(np.ones(2), np.ones(2)),
    lambda: __import__("cad_cornerlop.curves", fromlist=["CircleArc"]).CircleArc.from_frame(
        np.zeros(2), np.array([1.0, 0.0]), np.array([1.0, 1.0]), 0.0, 1.0),
    lambda: __import__("cad_cornerlop.prcc", fromlist=["PRCC"]).PRCC.from_curves([], points=np.array([[0.0, np.nan]])),
])
def test_curve_errors_print_plain_numbers(build):
    """Curves built from numpy arrays (as the CAD adapter builds them) name their numbers plainly."""
    from cad_cornerlop.errors import GeometryError, InputError

    with pytest.raises((GeometryError, InputError)) as e:
        build()
    assert "np." not in str(e.value) and "array(" not in str(e.value), str(e.value)
