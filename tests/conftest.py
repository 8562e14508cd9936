"""Session set-up: headless plotting, and the invariant checker on every mesh the tests make."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

import pytest  # noqa: E402
# The hypothesis profile: the same examples on every run (CI's), or CORNERLOP_HYPOTHESIS=long
# for fresh random examples, twenty times as many (tests/hypothesis_profiles.py).
import hypothesis_profiles  # noqa: E402, F401

from cad_cornerlop.refine import driver  # noqa: E402

# Every Mesh that refinement returns during the tests goes through Mesh.verify() (exact
# Delaunay, conformity to the exact curves, orientation, Lemma 6) before the test sees it.
driver.CHECK_EVERY_MESH = True


@pytest.fixture(scope="session", autouse=True)
def _headless():
    try:
        import pyvista as pv

        pv.OFF_SCREEN = True
    except ImportError:  # pragma: no cover
        pass
    yield
