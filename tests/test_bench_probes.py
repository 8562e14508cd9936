"""The count benchmark's probes of a peer's mesh: which of Triangle's subsegments have a vertex
in their closed diametral disk (Lemma 6(1)), and which of its triangles below kappa no initial
ball explains (Lemma 6(2) with d_0). They decide on which rows the benchmark compares point
counts between meshes with the same guarantees, so they are checked on hand-made cases whose
answer is known from the geometry, and on real Triangle output against our own meshes.
"""

import math

import numpy as np
import triangle

import cad_cornerlop as cl
from cad_cornerlop import Options
from cad_cornerlop.bench.refine import encroached_count, unexplained_count
from cad_cornerlop.io.poly import from_triangle
from cad_cornerlop.refine.driver import refine
from cad_cornerlop.verify import encroached_edges


def test_encroached_counts_closed_disks_and_ignores_the_end_points():
    # segment (0,0)-(2,0): disk of radius 1 about (1,0). Inside (1, 0.5), on the circle (1, 1),
    # outside (1, 1.2) and (3, 0).
    v = np.array([[0, 0], [2, 0], [1, 0.5], [1, 1.0], [1, 1.2], [3, 0]], float)
    for far, expect in ((2, 1), (3, 1), (4, 0), (5, 0)):
        keep = [0, 1, far]
        r = {"vertices": v[keep], "segments": np.array([[0, 1]])}
        assert encroached_count(r) == expect, far
    q, j = encroached_edges(v, np.array([[0, 1], [1, 5]]))
    assert sorted(zip(q.tolist(), j.tolist())) == [(0, 2), (0, 3)]


def test_unexplained_uses_twice_the_initial_ball_radius():
    # a 5 degree wedge of legs 1: the apex's lfs_0 is 1 (the nearest other input point), so a
    # triangle below kappa is explained within 2 (sqrt 2 - 1) = 0.828 of it, and not beyond
    a = math.radians(5.0)
    wedge = {"vertices": np.array([[0, 0], [1, 0], [math.cos(a), math.sin(a)]]),
             "segments": np.array([[0, 1], [1, 2], [2, 0]])}
    prcc = from_triangle(wedge)
    reach = 2.0 * (math.sqrt(2.0) - 1.0)
    # its far vertex (x1, x1 tan a) lies x1 / cos a from the apex
    skinny = lambda x0, x1: np.array([[x0, 0], [x1, 0], [x1, x1 * math.tan(a)]])  # noqa: E731
    for x1, expect in ((0.8, 0), (0.999 * reach * math.cos(a), 0), (1.001 * reach, 1)):
        v = skinny(0.6, x1)
        r = {"vertices": v, "triangles": np.array([[0, 1, 2]])}
        assert unexplained_count(r, prcc, cl.PROVEN_MIN_ANGLE) == expect, x1
    # a good triangle is never counted
    good = {"vertices": np.array([[2, 0], [3, 0], [2.5, 0.8]]), "triangles": np.array([[0, 1, 2]])}
    assert unexplained_count(good, prcc, 30.0) == 0


def test_triangle_leaves_encroached_subsegments_next_to_holes_where_ours_has_none():
    """face.poly: Triangle -D checks encroachment from the domain's side only, so the eyes'
    (holes') segments keep a vertex of the hole in their diametral disks. Our mesh of the same
    input, by the same probe, has none."""
    d = triangle.get_data("face")
    tin = {k: d[k] for k in ("vertices", "segments", "holes") if k in d}
    for kappa in (cl.PROVEN_MIN_ANGLE, 30.0):
        r = triangle.triangulate(tin, f"pDq{kappa:.4f}")
        assert encroached_count(r) > 0
        ours = refine(from_triangle(d), Options(min_angle=kappa, lop_angle=60.0, steiner="optimal",
                                             coarsen=True))
        q, _ = encroached_edges(ours.points, ours.edges)
        assert len(q) == 0
        ours_as_peer = {"vertices": ours.points, "triangles": ours.triangles}
        assert unexplained_count(ours_as_peer, from_triangle(d), kappa) == 0
