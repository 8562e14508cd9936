"""Run the issue-13 corpus and write its status table (markdown): one row per case.

    PYTHONPATH=$PWD python tests/corpus_status.py [OUT.md [NOTES.md]]

Outcomes: ``ok`` (a "mesh" case meshed and passed tests/occ_check.py, or a "refuse" case refused
with a cad_cornerlop error), ``refused`` (a valid sketch refused with a cad_cornerlop error),
``WRONG`` (a mesh came back that disagrees with the OCC faces, or an invalid input was meshed),
``crashed`` (any other exception). The same runs as tests/test_cad_corpus.py, but with the
invariant checker off inside the refinement: each mesh is handed back as a user gets it, and the
table says whether ``Mesh.verify()`` sees what the OCC check sees.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from collections import Counter

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import cad_corpus  # noqa: E402
from occ_check import CheckFailed, check_mesh, face_area, occ_faces  # noqa: E402

import cad_cornerlop as cl  # noqa: E402
from cad_cornerlop.errors import CornerlopError  # noqa: E402
from cad_cornerlop.refine import driver  # noqa: E402

# Off: a wrong mesh is handed back as a user would get it; Mesh.verify() is run on it below.
driver.CHECK_EVERY_MESH = False
XY = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def run(c):
    """``(outcome, message, cpu seconds)`` of one case."""
    t0 = time.process_time()
    source = c.build()
    try:
        if c.expect == "mesh":
            faces = (c.truth or occ_faces)(source)
            area = sum(face_area(f) for f in faces)
            try:
                m = cl.mesh(source, max_area=area / c.n_tri, **c.options)
            except CornerlopError as exc:
                return "refused", f"{type(exc).__name__}: {exc}", time.process_time() - t0
            verified = m.verify(raise_on_error=False).ok
            try:
                check_mesh(faces, m, plane=XY)
            except CheckFailed as exc:
                how = "silently: Mesh.verify() ok" if verified else "Mesh.verify() fails"
                return "WRONG", f"{exc} ({how})", time.process_time() - t0
            if not verified:
                return "verify fails", "the OCC check passes, Mesh.verify() fails", time.process_time() - t0
            return "ok", "", time.process_time() - t0
        try:
            m = cl.mesh(source, max_area=0.05, **c.options)
        except CornerlopError as exc:
            msg = f"{type(exc).__name__}: {exc}"
            if not re.search(c.match, msg, re.IGNORECASE):
                return "refused, message does not name the problem", msg, time.process_time() - t0
            bad = re.search(r"np\.float|array\(", msg)
            return ("ok, np.float64 in message" if bad else "ok"), msg, time.process_time() - t0
        return "WRONG", f"meshed an invalid input: {m.n_triangles} triangles", time.process_time() - t0
    except Exception as exc:  # noqa: BLE001 - a crash is an outcome here
        return "crashed", f"{type(exc).__name__}: {exc}", time.process_time() - t0
    finally:
        if isinstance(source, str) and os.path.basename(source).startswith("cornerlop_corpus_"):
            os.remove(source)


def main(out, notes=None):
    rows, t_all = [], time.process_time()
    for c in cad_corpus.CASES:
        outcome, msg, cpu = run(c)
        rows.append((c, outcome, msg, cpu))
        print(f"{outcome:8s} {c.name:36s} {cpu:6.2f}s {msg[:150]}", flush=True)
    total = time.process_time() - t_all
    git = ["git", "-C", os.path.dirname(os.path.abspath(__file__))]
    head = subprocess.run(git + ["log", "-1", "--format=%h %s"], capture_output=True, text=True).stdout.strip()
    branch = subprocess.run(git + ["rev-parse", "--abbrev-ref", "HEAD"], capture_output=True,
                            text=True).stdout.strip() or "(not a git checkout)"
    count = Counter((c.expect, o) for c, o, _, _ in rows)
    n_mesh = sum(c.expect == "mesh" for c in cad_corpus.CASES)
    n_ref = len(cad_corpus.CASES) - n_mesh
    lines = [
        "# Issue 13 corpus status (tests/cad_corpus.py, checked by tests/occ_check.py)",
        "",
        f"Branch {branch} at `{head}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
        f"{len(rows)} cases ({n_mesh} valid sketches, {n_ref} invalid inputs); "
        f"{total:.1f} CPU s for the whole corpus (numba warm).",
        "",
        "| valid sketches | count |", "|---|---|",
        f"| meshed correctly | {count['mesh', 'ok']} |",
        f"| refused with a cad_cornerlop error | {count['mesh', 'refused']} |",
        f"| meshed WRONG (the OCC check fails) | {count['mesh', 'WRONG']} |",
        f"| of them silently (Mesh.verify() says ok) | "
        f"{sum(c.expect == 'mesh' and o == 'WRONG' and 'silently' in msg for c, o, msg, _ in rows)} |",
        f"| the OCC check passes, Mesh.verify() fails | {count['mesh', 'verify fails']} |",
        f"| crashed (foreign exception) | {count['mesh', 'crashed']} |",
        "",
        "| invalid inputs | count |", "|---|---|",
        f"| refused with a cad_cornerlop error | {count['refuse', 'ok']} |",
        f"| refused, but the message prints np.float64(...) (the test fails it) | "
        f"{count['refuse', 'ok, np.float64 in message']} |",
        f"| refused, but the message does not name the problem (the test fails it) | "
        f"{count['refuse', 'refused, message does not name the problem']} |",
        f"| meshed (WRONG) | {count['refuse', 'WRONG']} |",
        f"| crashed | {count['refuse', 'crashed']} |",
        "",
        "| case | expect | outcome | CPU s | message |", "|---|---|---|---|---|",
    ]
    for c, outcome, msg, cpu in rows:
        lines.append(f"| {c.name} | {c.expect} | {outcome} | {cpu:.2f} | {msg.replace('|', '/')} |")
    if notes and os.path.exists(notes):
        lines += ["", open(notes).read()]
    with open(out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(f"wrote {out}; {total:.1f} CPU s")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/work/corpus_status.md",
         sys.argv[2] if len(sys.argv) > 2 else None)
