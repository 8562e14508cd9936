"""Refinement benchmarks against Triangle and gmsh, same run, as ratios.

``python -m cad_cornerlop.bench refine [--quick] [--only counts,square,gmsh,scaling]``

- counts: points at the same minimum angle (20.7 and 30 degrees, no size limit) on straight
  inputs, ours (Algorithm 1, coarsen, lop_angle=60, optimal points, all three) / Triangle's
  (-q and -D; Triangle uses off-centres, so does the proven preset that these rows use);
- square: a unit square with a 256-gon hole at max_area 1e-6 (~1.4M triangles), time ratio;
- gmsh: a CAD plate with arcs at ~1M triangles, ours (the proven preset, the default "quality"
  preset, proven with min_angle=33, the best-angle settings, one coarsening pass) vs gmsh's
  Frontal-Delaunay (algorithm 6), time per triangle
  and the minimum angle of each;
- scaling: time from 1e4 to 1e6 triangles (ours and Triangle's) on the square with the hole.

Times are the best of ``--repeat`` runs after a warm-up (compilation excluded).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time

import numpy as np

from ..io.poly import from_triangle
from ..measures import angles, smallest_angle_below
from ..verify import encroached_edges, explain

PROVEN = math.degrees(math.asin(1 / (2 * math.sqrt(2))))


def _best(f, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def _min_angle(points, tri):
    return float(angles(np.asarray(points, float)[tri][:, :, :2]).min())


def square_with_polygon_hole(n=256):
    ang = np.linspace(0, 2 * np.pi, n + 1)[:-1]
    hole = np.c_[0.5 + 0.25 * np.cos(ang), 0.5 + 0.25 * np.sin(ang)]
    verts = np.r_[[(0, 0), (1, 0), (1, 1), (0, 1)], hole]
    segs = np.r_[[(0, 1), (1, 2), (2, 3), (3, 0)], [(4 + i, 4 + (i + 1) % n) for i in range(n)]]
    return dict(vertices=verts, segments=segs, holes=np.array([(0.5, 0.5)]))


def _straight_inputs():
    import triangle

    out = {"square_256gon_hole": square_with_polygon_hole()}
    for name in ("A", "face", "la", "double_hex"):
        try:
            out[f"triangle:{name}.poly"] = triangle.get_data(name)
        except Exception:  # pragma: no cover - a data file missing from this triangle build
            pass
    t = math.radians(5.0)
    out["wedge_5deg"] = dict(vertices=np.array([(0, 0), (1, 0), (math.cos(t), math.sin(t))]),
                             segments=np.array([(0, 1), (1, 2), (2, 0)]))
    return out


#: The configurations the count benchmark runs: name -> mesh options on top of the "proven"
#: preset (a "preset" key: on top of that preset instead).
COUNT_CONFIGS = {
    "ours": {},  # Algorithm 1 as analysed
    "coarsen": dict(coarsen=True),
    "lop60": dict(lop_angle=60.0),
    "optimal": dict(steiner="optimal"),
    "lean": dict(lop_angle=60.0, steiner="optimal", coarsen=True),
    "quality": dict(preset="quality"),  # the default preset (kappa 30, ODT) at the row's angle
}


def _count_options(kw, kappa):
    from ..options import Options

    kw = dict(kw)
    return Options.preset(kw.pop("preset", "proven"), min_angle=kappa, **kw)


def _below(points, tri, kappa):
    """Triangles with an angle below kappa (the invariant checker's test)."""
    return int(smallest_angle_below(np.asarray(points, float)[tri][:, :, :2], kappa).sum())


def encroached_count(r):
    """Subsegments of a Triangle output with a vertex in their closed diametral disk (the
    invariant checker's test): where its output falls short of Lemma 6(1)."""
    q, _ = encroached_edges(np.asarray(r["vertices"], float), np.asarray(r["segments"], np.int64))
    return int(np.unique(q).size)


def unexplained_count(r, prcc, kappa):
    """Triangles of a Triangle output below kappa that Lemma 6(2) does not explain even with
    the largest balls Algorithm 1 starts with: not within 2 d_0(p) of an acute input corner p,
    d_0(p) = (sqrt 2 - 1) lfs_0(p) (the invariant checker's test, :func:`~..verify.explain`)."""
    from types import SimpleNamespace

    from ..refine.driver import initial_ball_radius

    v, t = np.asarray(r["vertices"], float), np.asarray(r["triangles"], np.int64)
    below = np.flatnonzero(smallest_angle_below(v[t], kappa))
    pts = np.asarray(prcc.points, float)
    corners = np.flatnonzero(prcc.acute_corners(90.0))
    if not len(below) or not len(corners):
        return len(below)
    probe = SimpleNamespace(points=np.vstack([v, pts[corners]]), triangles=t,
                            lopped=len(v) + np.arange(len(corners)),
                            ball_radius=initial_ball_radius(pts, corners))
    return int((explain(probe, below) < 0).sum())


def bench_counts(repeat):
    """Points at the same minimum angle: ours (Algorithm 1; with coarsening; lop_angle=60;
    optimal points; all three: "lean") against Triangle (-q: constrained, not conforming) and
    Triangle -D (conforming Delaunay, diametral circles). ``below``: triangles under the angle in
    Triangle's meshes (ours: only within 2 d(p) of a lopped corner, Lemma 6(2)); ``enc``:
    Triangle's subsegments with a vertex in their closed diametral disk (ours: none, Lemma
    6(1)); ``unexpl-D``: Triangle -D's triangles below the angle outside 2 d_0(p) of every acute
    corner. Triangle tests encroachment on the domain's side only, so -D leaves segments next to
    holes encroached from inside the hole. A row where enc and unexpl-D are 0 for Triangle -D is
    one where its mesh has our guarantees; the summary counts on how many of those we have no
    more points."""
    import triangle

    from ..options import Options
    from ..refine.driver import refine

    names = list(COUNT_CONFIGS)
    print("\n== point counts at the same minimum angle (no size limit) ==")
    print(f"{'input':26s} {'angle':>5s} " + " ".join(f"{n:>7s}" for n in names)
          + f" {'Tri':>6s} {'Tri-D':>6s}  below Tri/Tri-D  enc Tri/Tri-D  unexpl-D")
    logs = {(n, peer): [] for n in names for peer in ("Tri", "Tri-D")}
    same = {n: [] for n in names}  # rows where Triangle -D meets the guarantees: n <= Tri-D?
    for name, d in _straight_inputs().items():
        prcc = from_triangle(d)
        tin = {k: d[k] for k in ("vertices", "segments", "holes") if k in d and len(d[k])}
        for q in (PROVEN, 30.0):
            counts = {n: refine(prcc, _count_options(kw, q)).n_points for n, kw in COUNT_CONFIGS.items()}
            r = triangle.triangulate(tin, f"pq{q:.4f}")
            rd = triangle.triangulate(tin, f"pDq{q:.4f}")
            nt, nd = len(r["vertices"]), len(rd["vertices"])
            bd = _below(rd["vertices"], rd["triangles"], q)
            ed = encroached_count(rd)
            ud = unexplained_count(rd, prcc, q)
            if ud == 0 and ed == 0:  # Triangle -D's mesh has the guarantees ours has
                for n in names:
                    same[n].append(counts[n] <= nd)
            for n in names:
                logs[(n, "Tri")].append(math.log(counts[n] / nt))
                logs[(n, "Tri-D")].append(math.log(counts[n] / nd))
            print(f"{name:26s} {q:5.1f} " + " ".join(f"{counts[n]:7d}" for n in names)
                  + f" {nt:6d} {nd:6d}  {_below(r['vertices'], r['triangles'], q):9d}/"
                  f"{bd:<5d}{encroached_count(r):7d}/{ed:<5d}{ud:8d}")
    print("geometric means of the ratios:")
    for n in names:
        print(f"  {n:8s} /Triangle {math.exp(np.mean(logs[(n, 'Tri')])):.3f}   "
              f"/Triangle -D {math.exp(np.mean(logs[(n, 'Tri-D')])):.3f}   "
              f"<= Triangle -D on {sum(same[n])} of the {len(same[n])} rows where its mesh has "
              f"our guarantees   {COUNT_CONFIGS[n] or 'Algorithm 1'}")


def bench_arcs(repeat):
    """Section 6's pseudo-input arcs: largest angle next to lopped balls, and the point cost."""
    from .. import demo
    from ..options import Options
    from ..refine.driver import refine

    print("\n== pseudo-input ball arcs (Section 6): largest angle within 2 d(p) of a lopped point ==")
    cases = {"Figure 4 tangency": demo.tangent_curves()}
    for name, d in _straight_inputs().items():
        if name in ("triangle:A.poly", "triangle:la.poly", "wedge_5deg"):
            cases[name] = from_triangle(d)
    print(f"{'input':20s} {'points':>7s} {'with arcs':>9s} {'max angle':>9s} {'with arcs':>9s}")
    for name, prcc in cases.items():
        m0 = refine(prcc, Options.preset("proven"))
        m1 = refine(prcc, Options.preset("proven", ball_arcs=True))
        print(f"{name:20s} {m0.n_points:7d} {m1.n_points:9d} {max_angle_near_balls(m0):9.2f} "
              f"{max_angle_near_balls(m1):9.2f}")


def max_angle_near_balls(m):
    """Largest angle (degrees) of the triangles lying within 2 d(p) of a lopped point p (nan if
    there are none): where Section 6's arcs are meant to help."""
    p = m.points[m.triangles]
    near = np.zeros(len(p), bool)
    for q, r in zip(m.lopped, m.ball_radius):
        near |= np.linalg.norm(p - m.points[q], axis=2).max(1) <= 2.0 * r * (1 + 1e-9)
    ang = []
    for i in range(3):
        u, w = p[:, (i + 1) % 3] - p[:, i], p[:, (i + 2) % 3] - p[:, i]
        ang.append(np.degrees(np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]),
                                         (u * w).sum(1))))
    return float(np.max(ang, axis=0)[near].max()) if near.any() else float("nan")


def bench_square(repeat, area=1e-6):
    import triangle

    from ..options import Options
    from ..refine.driver import refine

    d = square_with_polygon_hole()
    prcc = from_triangle(d)
    refine(prcc, Options.preset("proven", max_area=1e-3))  # warm (compilation)
    t_ours, m = _best(lambda: refine(prcc, Options.preset("proven", max_area=area)), repeat)
    t_tri, r = _best(lambda: triangle.triangulate(d, f"pq{PROVEN:.4f}a{area:.12f}"), repeat)
    print(f"\n== square with a 256-gon hole, max_area {area:g} ==")
    print(f"ours     {t_ours:7.3f} s  {m.n_triangles:9d} triangles  {m.n_points:8d} points  min angle {m.angles().min():.2f}")
    print(f"Triangle {t_tri:7.3f} s  {len(r['triangles']):9d} triangles  {len(r['vertices']):8d} points  "
          f"min angle {_min_angle(r['vertices'], r['triangles']):.2f}")
    print(f"time ratio ours / Triangle: {t_ours / t_tri:.3f}")
    return t_ours / t_tri


def bench_scaling(repeat):
    import triangle

    from ..options import Options
    from ..refine.driver import refine

    d = square_with_polygon_hole()
    prcc = from_triangle(d)
    area = 1 - math.pi * 0.25 ** 2
    refine(prcc, Options.preset("proven", max_area=1e-3))  # warm (compilation, cache loading)
    print("\n== scaling (square with 256-gon hole) ==")
    print(f"{'triangles':>10s} {'ours s':>8s} {'us/tri':>7s} {'Triangle s':>10s} {'ratio':>6s}")
    for n in (1e4, 1e5, 1e6):
        a = 2.0 * area / n
        reps = repeat if n > 1e5 else 3 * repeat
        t_ours, m = _best(lambda: refine(prcc, Options.preset("proven", max_area=a)), reps)
        t_tri, _ = _best(lambda: triangle.triangulate(d, f"pq{PROVEN:.4f}a{a:.12f}"), reps)
        print(f"{m.n_triangles:10d} {t_ours:8.3f} {1e6 * t_ours / m.n_triangles:7.3f} {t_tri:10.3f} {t_ours / t_tri:6.3f}")


def _plate():
    """A CAD plate with arcs: rectangle with filleted corners, circular holes and a slot."""
    import cadquery as cq

    return (cq.Sketch().rect(4.0, 2.0).vertices().fillet(0.3)
            .push([(-1.2, 0.4), (1.2, -0.4), (0.0, 0.5)]).circle(0.25, mode="s")
            .push([(0.0, -0.5)]).slot(1.0, 0.3, mode="s").reset())


def gmsh_plate(face, h, clock=time.process_time):
    """gmsh's Frontal-Delaunay mesh (algorithm 6, one thread) of a CadQuery face at edge length
    h: ``(points (n, 2), triangles (m, 3) counter-clockwise, seconds of mesh.generate by clock)``
    (``bench quality`` takes CPU time, this file's gmsh row wall-clock time as ``_best`` does)."""
    import gmsh

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "plate.brep")
        face.exportBrep(path)
        gmsh.initialize()
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.model.occ.importShapes(path)
            gmsh.model.occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
            gmsh.option.setNumber("Mesh.Algorithm", 6)
            gmsh.option.setNumber("General.NumThreads", 1)
            t = clock()
            gmsh.model.mesh.generate(2)
            seconds = clock() - t
            tags, coords, _ = gmsh.model.mesh.getNodes()
            types, _, nodes = gmsh.model.mesh.getElements(2)
        finally:
            gmsh.finalize()
    xyz = coords.reshape(-1, 3)
    index = np.empty(int(tags.max()) + 1, np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    tri = index[nodes[list(types).index(2)].astype(np.int64)].reshape(-1, 3)
    # the face may come back clockwise (its normal): scikit-fem wants counter-clockwise
    p = xyz[tri]
    cw = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
          - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])) < 0
    tri[cw] = tri[cw][:, ::-1]
    return xyz[:, :2].copy(), tri, seconds


def bench_gmsh(repeat, n_target=1_000_000):
    import cadquery as cq

    import cad_cornerlop as cl

    sk = _plate()
    face = cq.Workplane().placeSketch(sk).extrude(1).faces("<Z").val()
    area = face.Area()
    cl.mesh(sk, max_area=area / 200)  # warm
    a = 2.0 * area / n_target
    t_ours, m = _best(lambda: cl.mesh(sk, "proven", max_area=a), repeat)
    t_d, md = _best(lambda: cl.mesh(sk, max_area=a), repeat)  # the default preset, "quality"
    t_33, m33 = _best(lambda: cl.mesh(sk, "proven", max_area=a, min_angle=33.0), repeat)
    # quality settings: gmsh's uniform boundary (every curve edge at most h), kappa 34,
    # off-centres aimed at 42 degrees and 6 sweeps of smoothing
    h_q = math.sqrt(4.0 * a / math.sqrt(3.0))
    n_curves = len(cl.to_prcc(sk)[0].curves)
    t_q, mq = _best(lambda: cl.mesh(sk, "proven", max_area=a, min_angle=34.0, offcenter_angle=42.0, smooth=6,
                                    max_edge={c: h_q for c in range(n_curves)}), repeat)
    # fewer points for the same bounds: one coarsening pass (removals and edge collapses)
    t_c, mc = _best(lambda: cl.mesh(sk, "proven", max_area=a, coarsen=1), repeat)

    h = math.sqrt(4.0 * a / math.sqrt(3.0))  # equilateral triangles of area a
    xy, tri, t_gmsh = gmsh_plate(face, h, time.perf_counter)
    print(f"\n== CAD plate with arcs, ~{n_target:.0e} triangles ==")
    print(f"ours  {t_ours:7.3f} s  {m.n_triangles:9d} triangles  {1e6 * t_ours / m.n_triangles:6.3f} us/tri  "
          f"min angle {m.angles().min():.2f}  (proven: Algorithm 1)")
    print(f"ours  {t_d:7.3f} s  {md.n_triangles:9d} triangles  {1e6 * t_d / md.n_triangles:6.3f} us/tri  "
          f"min angle {md.angles().min():.2f}  (the default: quality)")
    print(f"ours  {t_33:7.3f} s  {m33.n_triangles:9d} triangles  {1e6 * t_33 / m33.n_triangles:6.3f} us/tri  "
          f"min angle {m33.angles().min():.2f}  (min_angle=33)")
    print(f"ours  {t_q:7.3f} s  {mq.n_triangles:9d} triangles  {1e6 * t_q / mq.n_triangles:6.3f} us/tri  "
          f"min angle {mq.angles().min():.2f}  (min_angle=34, offcenter_angle=42, max_edge=h, smooth=6)")
    print(f"ours  {t_c:7.3f} s  {mc.n_triangles:9d} triangles  {1e6 * t_c / mc.n_triangles:6.3f} us/tri  "
          f"min angle {mc.angles().min():.2f}  (coarsen=1: {1 - mc.n_triangles / m.n_triangles:.1%} fewer "
          f"triangles than proven, {t_c / t_ours:.1f}x its time)")
    print(f"gmsh  {t_gmsh:7.3f} s  {len(tri):9d} triangles  {1e6 * t_gmsh / len(tri):6.3f} us/tri  "
          f"min angle {_min_angle(xy, tri):.2f}")
    per = (t_gmsh / len(tri)) / (t_ours / m.n_triangles)
    per_d = (t_gmsh / len(tri)) / (t_d / md.n_triangles)
    per_q = (t_gmsh / len(tri)) / (t_q / mq.n_triangles)
    print(f"gmsh time per triangle / ours: {per:.1f}x (proven), {per_d:.1f}x (default), "
          f"{per_q:.1f}x (best-angle settings)")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m cad_cornerlop.bench refine", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default="counts,arcs,square,gmsh,scaling")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="smaller sizes (1e5 triangles)")
    ns = ap.parse_args(argv)
    which = set(ns.only.split(","))
    import platform

    print(f"cad_cornerlop refinement benchmark, {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
          f"{os.cpu_count()} cores, python {platform.python_version()}")
    if "counts" in which:
        bench_counts(ns.repeat)
    if "arcs" in which:
        bench_arcs(ns.repeat)
    if "square" in which:
        bench_square(ns.repeat, area=1e-5 if ns.quick else 1e-6)
    if "gmsh" in which:
        bench_gmsh(ns.repeat, n_target=100_000 if ns.quick else 1_000_000)  # ours best of repeat, gmsh once
    if "scaling" in which and not ns.quick:
        bench_scaling(1)
    return 0
