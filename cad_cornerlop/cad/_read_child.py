"""What the child process of :func:`cad_cornerlop.cad.files.read_cad_file` runs: read one CAD file
with OCC, check it, and write it as a BREP file for the parent.

A corrupt file can crash OCC's readers (a segmentation fault in STEP's transfer), make them spin
forever (BREP) or raise OCC exceptions; so they run here, in a process of their own that the parent
can lose. This module imports only the standard library and OCP (build123d for DXF/SVG), never
cad_cornerlop, so that a freshly started interpreter can run it by path (:func:`main`); a forked
child calls :func:`read_to_brep` directly.

What the child hands back (``result.json`` in the work folder, written last and atomically):
``{"ok": true, "sha256": ..., "counts": {...}}`` when ``shape.brep`` holds the shape, read back
here by the same reader the parent will use and found equal in its sub-shape counts; or
``{"ok": false, "error": "..."}``: a refusal the parent turns into a ``CADError``. No result means
the child died.
"""

import hashlib
import json
import math
import os
import sys

RESULT = "result.json"
BREP = "shape.brep"
LOG = "occ.log"

# what a STEP / BREP file begins with (after blanks and a byte-order mark)
STEP_MAGIC = b"ISO-10303-21;"
BREP_MAGIC = b"CASCADE Topology V"

_KINDS = ("solids", "shells", "faces", "wires", "edges", "vertices")


class Refused(Exception):
    """The file is readable by nobody: the message says why (no 'internal error' wording)."""


def read_to_brep(path, ext, folder, check_edges=True):
    """Read ``path`` (extension ``ext``), check the shape, write ``folder/shape.brep``; the result dict."""
    shape = _read(path, ext)
    counts = _check(shape, check_edges)
    out = os.path.join(folder, BREP)
    from OCP.BRepTools import BRepTools

    if not BRepTools.Write_s(shape, out):
        raise Refused("could not write the shape as BREP (disk full?)")
    back = read_brep(out)  # exactly what the parent will do with these bytes
    if _counts(back) != counts:
        raise Refused("the shape did not survive a BREP round trip: "
                      f"{counts} written, {_counts(back)} read back")
    with open(out, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    return {"ok": True, "sha256": digest, "counts": counts}


def read_brep(path):
    """A BREP file to a TopoDS_Shape (raises Refused)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    shape = TopoDS_Shape()
    if not BRepTools.Read_s(shape, path, BRep_Builder()):
        raise Refused("OCC's BREP reader failed on it")
    return shape


def _read(path, ext):
    if ext in (".step", ".stp"):
        return _read_step(path)
    if ext == ".brep":
        return read_brep(path)
    return _read_build123d(path, ext)


def _read_step(path):
    """STEP via STEPControl_Reader, refusing a file whose load or transfer reports a fail: an
    entity with a broken reference or a malformed parameter is left out of the shape (a face, or a
    hole of one, silently missing), and such files are also the ones whose transfer crashes."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader

    reader = STEPControl_Reader()
    status = reader.ReadFile(path)
    if status != IFSelect_RetDone:
        raise Refused(f"OCC's STEP reader failed on it ({status.name})")
    _refuse_fails(reader, reader.WS().ModelCheckList(False), "malformed entities")
    if reader.NbRootsForTransfer() == 0:
        raise Refused("it holds no shape (no root entity to transfer)")
    reader.TransferRoots()
    _refuse_fails(reader, reader.WS().TransferReader().LastCheckList(), "entities that did not transfer to shapes")
    if reader.NbShapes() == 0:
        raise Refused("it holds no shape (nothing transferred)")
    return reader.OneShape()


def _refuse_fails(reader, checks, what):
    """Raise Refused naming the first entities whose check list holds a fail."""
    from OCP.Interface import Interface_CheckStatus

    if not checks.Complies(Interface_CheckStatus.Interface_CheckFail):
        return
    model, found = reader.StepModel(), []
    checks.Start()
    while checks.More():
        c = checks.Value()
        for i in range(1, c.NbFails() + 1):
            found.append((_label(model, checks.Number()), c.CFail(i, True)))
        checks.Next()
    shown = "; ".join(f"{lab}: {text}" for lab, text in found[:3])
    more = f" (and {len(found) - 3} more)" if len(found) > 3 else ""
    n = len(found)
    raise Refused(f"{what} ({n} problem{'s' * (n != 1)} found by OCC's checks): {shown}{more}")


def _label(model, number):
    """'entity 816 (StepGeom_Line)': its rank in the file (the file's own #labels are not kept)."""
    try:
        return f"entity {number} ({model.Value(number).DynamicType().Name()})"
    except Exception:  # a label is only for the message
        return f"entity {number}"


def _read_build123d(path, ext):
    import build123d as bd  # the DXF and SVG importers live in build123d

    try:
        objs = bd.import_dxf(path) if ext == ".dxf" else bd.import_svg(path)
    except Exception as exc:  # ezdxf, svgpathtools and OCC raise many kinds
        raise Refused(f"{type(exc).__name__}: {exc}") from exc
    objs = objs if isinstance(objs, (list, tuple, bd.ShapeList)) else [objs]
    if not objs:
        raise Refused("it holds no shape")
    return bd.Compound(list(objs)).wrapped


def _counts(shape):
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID, TopAbs_VERTEX, TopAbs_WIRE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    out = {}
    for name, kind in zip(_KINDS, (TopAbs_SOLID, TopAbs_SHELL, TopAbs_FACE, TopAbs_WIRE, TopAbs_EDGE, TopAbs_VERTEX)):
        m = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shape, kind, m)
        out[name] = m.Size()
    return out


def _check(shape, edges=True):
    """Sub-shape counts of a non-empty shape whose vertices are finite and, with ``edges``, whose
    edges OCC's checker passes on every face (raises Refused)."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    if shape.IsNull():
        raise Refused("it holds no shape")
    counts = _counts(shape)
    if counts["edges"] == 0:
        raise Refused(f"it holds no edges ({counts})")
    ex = TopExp_Explorer(shape, TopAbs_VERTEX)
    while ex.More():
        p = BRep_Tool.Pnt_s(TopoDS.Vertex_s(ex.Current()))
        if not all(math.isfinite(v) and abs(v) < 1e100 for v in (p.X(), p.Y(), p.Z())):
            raise Refused(f"a vertex has a non-finite or absurd coordinate ({p.X()}, {p.Y()}, {p.Z()})")
        ex.Next()
    if edges:
        bad = _invalid_edges(shape)
        if bad:
            shown = "; ".join(f"face {f} edge {e}: {', '.join(st)}" for f, e, st in bad[:3])
            more = f" (and {len(bad) - 3} more)" if len(bad) > 3 else ""
            raise Refused(f"OCC's checker (BRepCheck) finds {len(bad)} invalid edge{'s' * (len(bad) != 1)} "
                          f"(their curves, curves on the face and vertices disagree): {shown}{more}")
    return counts


def _invalid_edges(shape):
    """``(face, edge, statuses)`` of every edge that fails BRepCheck in its face, its vertices
    included; face and edge are indices in TopExp_Explorer order.

    Only the checks of one edge in one face (curve on surface, same parameter, range, vertices on
    the curve): they take linear time, while BRepCheck_Analyzer's face checks (wire against wire)
    take minutes on a plate with a few thousand holes; the complex checks those itself.
    """
    from OCP.BRepCheck import BRepCheck_Edge, BRepCheck_Status, BRepCheck_Vertex
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    ok = BRepCheck_Status.BRepCheck_NoError

    def failed(check, context):
        check.InContext(context)
        return [s.name.replace("BRepCheck_", "") for s in check.StatusOnShape(context) if s != ok]

    bad = []
    fx, f = TopExp_Explorer(shape, TopAbs_FACE), 0
    while fx.More():
        face = fx.Current()
        ex, e = TopExp_Explorer(face, TopAbs_EDGE), 0
        while ex.More():
            edge = TopoDS.Edge_s(ex.Current())
            try:
                st = failed(BRepCheck_Edge(edge), face)
                vx = TopExp_Explorer(edge, TopAbs_VERTEX)
                while vx.More():
                    st += failed(BRepCheck_Vertex(TopoDS.Vertex_s(vx.Current())), edge)
                    vx.Next()
            except Exception as exc:  # the checker itself fails on some broken edges
                st = [f"the check raised {type(exc).__name__}"]
            if st:
                bad.append((f, e, list(dict.fromkeys(st))))
            e += 1
            ex.Next()
        f += 1
        fx.Next()
    return bad


def write_result(folder, result):
    """``folder/result.json``, atomically (a child killed while writing leaves no result)."""
    tmp = os.path.join(folder, RESULT + ".part")
    with open(tmp, "w") as f:
        json.dump(result, f)
    os.replace(tmp, os.path.join(folder, RESULT))


def child(path, ext, folder, cpu_seconds, check_edges=True):
    """The whole life of the child: OCC's messages to the log, limits, read, result. Never returns."""
    code = 0
    try:
        log = os.open(os.path.join(folder, LOG), os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        os.dup2(log, 1)
        os.dup2(log, 2)
        import faulthandler

        faulthandler.disable()  # a fault is the parent's to report (pytest's handler writes to a copy of fd 2)
        _limits(cpu_seconds)
        try:
            result = read_to_brep(path, ext, folder, check_edges)
        except Refused as exc:
            result = {"ok": False, "error": str(exc)}
        except Exception as exc:  # OCC's exceptions (Standard_OutOfRange, ...) arrive as these
            result = {"ok": False, "error": f"OCC raised {type(exc).__name__}: {exc}".rstrip(": ")}
        write_result(folder, result)
    except BaseException:  # noqa: BLE001 - nothing may escape a forked child
        code = 3
    finally:
        os._exit(code)


def _limits(cpu_seconds):
    """No core dumps; a CPU-time limit, so the child dies even if its parent is gone."""
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if cpu_seconds is not None:
        soft = max(1, int(math.ceil(cpu_seconds)))
        _, hard = resource.getrlimit(resource.RLIMIT_CPU)
        if hard == resource.RLIM_INFINITY or hard > soft:
            resource.setrlimit(resource.RLIMIT_CPU, (soft, hard))


def main(argv):
    """``main([PATH, EXT, FOLDER, CPU_SECONDS, CHECK_EDGES])`` (the spawned child)."""
    path, ext, folder, cpu, check = argv
    child(path, ext, folder, None if cpu == "none" else float(cpu), check == "1")


if __name__ == "__main__":  # pragma: no cover - run by files._spawn
    main(sys.argv[1:])
