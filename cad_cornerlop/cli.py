"""The ``cornerlop`` command: ``mesh`` a file, mesh a built-in ``demo`` sketch, run the ``bench``.

::

    cornerlop mesh part.step -o part.msh --face 0 --min-angle 25 --plot part.png
    cornerlop info part.step                                # the faces: area, normal, holes, edges
    cornerlop mesh part.step --face ">Z"                    # a CadQuery selector, or --face largest
    cornerlop mesh sketch.py -o sketch.msh --size 0.1       # show_object(obj) or result = obj
    cornerlop mesh A.poly -o A.vtu --max-area 0.01
    cornerlop mesh a.step b.step sketches/*.py -o out/ --jobs 2   # out/a.msh, out/b.msh, ...
    cornerlop demo [--airfoil] [-o DIR]
    cornerlop compile                                       # every kernel, ahead of time
    cornerlop bench ...                                     # python -m cad_cornerlop.bench ...

Errors (missing file, unreadable or non-planar shape, bad option) are one line on stderr and a
non-zero exit status: 1 for input the mesher rejects, 2 for a bad command line; ``--debug``
prints the traceback instead. Ctrl-C at any moment (the imports included: this module imports
only the standard library and the package's ``batch.py`` and ``errors.py``, which import only the
standard library; everything else is imported inside :func:`main`) prints
``cornerlop: interrupted`` and exits with status 130, leaving no partly written output file.

The first run compiles the numba kernels (cached on disk after that): the command says so on
stderr while it happens, and the summary reports the compile time apart from the meshing time.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import signal
import sys
import threading
import time

from .batch import Deferred

#: input extensions and what reads them
CAD_EXTENSIONS = (".step", ".stp", ".brep", ".dxf", ".svg")
INPUT_EXTENSIONS = CAD_EXTENSIONS + (".poly", ".py")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block) and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _common(p):
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")


def _face_option(p, verb):
    p.add_argument("--face", action="append", metavar="FACE",
                   help=f"{verb} face FACE of a CAD input: an index (see 'cornerlop info'), 'largest' "
                        "(the largest planar face) or a CadQuery selector such as '>Z' (repeatable)")


def _read_option(p):
    from .options import positive_number

    p.add_argument("--read-timeout", type=positive_number, metavar="S",
                   help="seconds OCC may take to read a CAD file (default 60, plus 30 per MB)")


def _first_sentence(doc: str) -> str:
    head = doc.split(". ")[0].split(": ")[0]
    return head[:1].lower() + head[1:].rstrip(".")


def _option_flags(p):
    """``--preset`` and one flag per :class:`~cad_cornerlop.Options` field, made from the
    fields (their docs and flag specs): a default or a help text lives in options.py only.
    A flag not given is not set (the preset's value holds)."""
    from .options import DEFAULT_PRESET, PRESETS, Options, _preset_fields

    p.add_argument("--preset", choices=tuple(PRESETS), default=DEFAULT_PRESET,
                   help=f"the options to start from (default {DEFAULT_PRESET}; proven: Algorithm 1 "
                        "as analysed; lean: fewest points); the flags below change single fields")
    g = p.add_argument_group("meshing options (the defaults are the quality preset's; the "
                             "documentation of cad_cornerlop.Options has each in full)")
    base = _preset_fields(DEFAULT_PRESET)
    for f in dataclasses.fields(Options):
        spec = f.metadata.get("flag")
        if spec is None:
            continue
        kw = dict(spec)
        text = kw.pop("help", None) or _first_sentence(f.metadata["doc"])
        default = base[f.name]
        if default not in (None, {}, False) and kw.get("action") != "append":
            text += f" (default {round(default, 2) if isinstance(default, float) else default})"
        if kw.get("action") == "store_true":
            kw["action"] = argparse.BooleanOptionalAction
        if f.name == "fallback":
            kw["type"] = _preset_or_none
        g.add_argument("--" + f.name.replace("_", "-"), dest="opt_" + f.name,
                       default=argparse.SUPPRESS, help=text, **kw)


def _preset_or_none(text):
    from .options import PRESETS

    if text == "none":
        return None
    if text not in PRESETS:
        raise argparse.ArgumentTypeError(f"expected a preset ({', '.join(PRESETS)}) or none, got {text!r}")
    return text


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cornerlop`` (subcommands ``mesh``, ``info``, ``demo``, ``compile``, ``bench``)."""
    top = _Parser(prog="cornerlop", description="Quality triangular meshes of CAD sketches by "
                  "Ruppert's corner lopping (Pav & Walkington).")
    sub = top.add_subparsers(dest="command", metavar="{mesh,info,demo,compile,bench}", parser_class=_Parser)
    sub.required = True

    m = sub.add_parser("mesh", help="mesh a CAD/.poly/python file", description="Mesh INPUT: "
                       ".step/.stp/.brep (a face, or all faces: they must be coplanar), .dxf, .svg, "
                       "a Triangle .poly, or a python file that calls show_object(obj) or sets result.")
    m.add_argument("input", metavar="INPUT", nargs="+", help="one input, or several (a batch: "
                   "-o is then a folder, each written as NAME.msh)")
    m.add_argument("-o", "--output", metavar="OUTPUT", help="mesh file: .msh (default "
                   "INPUT's name with .msh), .vtu, .vtk, .xdmf, .mesh, .med, .obj; for a batch, "
                   "the folder (default .)")
    m.add_argument("--jobs", type=int, metavar="N", help="a batch on N worker processes "
                   "(default: one per core)")
    m.add_argument("--scheduler", metavar="ADDRESS", help="send the batch to a Dask scheduler "
                   "(e.g. tcp://host:8786; needs dask.distributed)")
    _option_flags(m)
    m.add_argument("--format", choices=("4.1", "2.2"), default=None, help="MSH version (default 4.1)")
    m.add_argument("--binary", action="store_true", help="binary MSH")
    faces = m.add_mutually_exclusive_group()
    _face_option(faces, "mesh")
    faces.add_argument("--all-faces", action="store_true", help="mesh all faces (the default)")
    m.add_argument("--plot", metavar="PICTURE", help="save a picture (.png, .pdf, .svg)")
    _read_option(m)
    _common(m)

    i = sub.add_parser("info", help="list the faces of a CAD file (to choose --face)",
                       description="List the faces of INPUT (.step/.stp/.brep/.dxf/.svg or a python "
                       "file): index, area (OCC's), plane normal, holes and edges by kind; with "
                       "--face, only the faces it selects.")
    i.add_argument("input", metavar="INPUT")
    _face_option(i, "list")
    _read_option(i)
    _common(i)

    d = sub.add_parser("demo", help="mesh a built-in sketch, write .msh and .png",
                       description="Mesh a built-in sketch (a plate with holes, or a NACA 2412 "
                       "airfoil in a far field) and write the mesh and a picture.")
    d.add_argument("--airfoil", action="store_true", help="the graded NACA 2412 airfoil")
    d.add_argument("-o", "--output-dir", metavar="DIR", default=".", help="where to write (default .)")
    _common(d)

    c = sub.add_parser("compile", help="compile every numba kernel now (for images, CI caches, "
                       "clusters)", description="Compile every numba kernel of the mesher ahead of "
                       "time into the on-disk cache (the package's __pycache__, or a per-user "
                       "cache directory when that is read-only; NUMBA_CACHE_DIR overrides both). "
                       "Later runs, in any process, then start warm.")
    _common(c)

    sub.add_parser("bench", help="benchmarks against Triangle and gmsh (python -m cad_cornerlop.bench)",
                   add_help=False)
    return top


# ---------------------------------------------------------------------------------------------
# reading the input


def _objects_of_script(path):
    """Run a python file with CadQuery's ``show_object`` convention; its shown objects, else
    its module-level ``result``."""
    import runpy

    from .errors import InputError

    shown = []

    def show_object(obj, name=None, options=None, **kwargs):
        shown.append(obj)

    def _ignore(*args, **kwargs):
        return None

    here = os.path.dirname(os.path.abspath(path))
    sys.path.insert(0, here)
    try:
        ns = runpy.run_path(path, init_globals={"show_object": show_object, "debug": _ignore,
                                                "log": _ignore}, run_name="__cornerlop__")
    except SystemExit as exc:
        raise InputError(f"{path}: the script exited (status {exc.code}) before defining a shape") from exc
    except Exception as exc:
        where = _script_line(exc, path)
        raise InputError(f"{path}{where}: the script failed: {type(exc).__name__}: {exc}") from exc
    finally:
        if sys.path and sys.path[0] == here:
            del sys.path[0]
    if shown:
        return shown[0] if len(shown) == 1 else shown
    if ns.get("result") is not None:
        return ns["result"]
    raise InputError(f"{path} defines no shape: call show_object(obj) or set result = obj")


def _script_line(exc, path):
    tb, line = exc.__traceback__, None
    while tb is not None:
        if os.path.abspath(tb.tb_frame.f_code.co_filename) == os.path.abspath(path):
            line = tb.tb_lineno
        tb = tb.tb_next
    return f" line {line}" if line else ""


def _check_input(path):
    from .errors import InputError

    ext = os.path.splitext(path)[1].lower()
    if ext not in INPUT_EXTENSIONS:
        raise InputError(f"{path}: unknown input type {ext or '(no extension)'!r}; expected "
                         f"{', '.join(INPUT_EXTENSIONS)}")
    if os.path.isdir(path):
        raise InputError(f"{path}: is a directory, not a file")
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    return ext


def load_cad(path, read_timeout=None):
    """The CAD object of a CAD or python input file."""
    from .cad import read_cad_file

    ext = os.path.splitext(path)[1].lower()
    return _objects_of_script(path) if ext == ".py" else read_cad_file(path, timeout=read_timeout)


def load(path, faces=None, read_timeout=None):
    """The PRCC of an input file and its CAD information (``None`` for ``.poly``).

    Parameters
    ----------
    path : str
        ``.step``/``.stp``/``.brep``/``.dxf``/``.svg``, ``.poly`` or ``.py``.
    faces : list of str or int, optional
        CAD faces to mesh (default all): indices, ``"largest"`` or CadQuery selector strings
        (see :func:`cad_cornerlop.cad.faces.choose_faces`).
    read_timeout : float, optional
        Seconds OCC may take to read a CAD file.

    Raises
    ------
    InputError, CADError, GeometryError, FormatError
    """
    from .api import to_prcc
    from .errors import CADError, InputError

    ext = _check_input(path)
    if ext == ".poly":
        if faces:
            raise InputError("--face applies to CAD input, not to a .poly file")
        return to_prcc(path)
    obj = load_cad(path, read_timeout)
    try:
        return to_prcc(obj, faces=faces)
    except CADError as exc:
        if faces:
            raise
        from .cad import _shapes
        from .cad import faces as cad_faces

        rows = cad_faces.face_table(_shapes(obj))
        if _planes(rows) > 1:  # a 3D part: say which faces there are and how to choose
            raise CADError(_choose_a_face(rows)) from exc
        raise


def _planes(rows):
    """How many distinct planes (or non-planar faces) the faces lie in, to tell a 3D part."""
    from .cad._numbers import num, vector

    return len({(vector(r.normal, 9), num(r.offset, 9)) if r.normal else ("curved", r.index) for r in rows})


def _where(rows):
    """'6 planes and 6 curved faces': where the faces lie."""
    curved = sum(r.normal is None for r in rows)
    planes = _planes(rows) - curved
    return f"{planes} plane{'s' * (planes != 1)}" + (f" and {curved} curved face{'s' * (curved != 1)}" if curved else "")


def _choose_a_face(rows):
    from .cad.faces import planar_summary

    return (f"a 3D part: its {len(rows)} faces are not one planar sketch (they lie in {_where(rows)}); "
            "pick one face with --face N, --face largest, or a CadQuery selector such as --face '>Z' "
            f"('cornerlop info' lists them all). Planar faces, largest first: {planar_summary(rows)}")


# ---------------------------------------------------------------------------------------------
# compilation and output files

COMPILING = "compiling the meshing kernels, first run only (cached on disk after) ..."


class _CompileWatch:
    """Tells the user, once, when numba starts compiling a kernel, and adds up the wall time of
    the compilations (the outermost ones: a kernel's compile includes its callees').

    The ``objmode`` blocks that call Python-evaluated curves back (``refine/_curves.py``) are
    not cached by numba and compile in every process that meets such a curve (about 0.1 s): on
    their own they are neither "first run only" nor compile time, and are left out."""

    def __init__(self, args):
        self.args = args
        self.seconds = 0.0
        self._depth = 0
        self._start = 0.0
        self._told = False
        self._skipped = []  # per open event: left out (an objmode block on its own)

    def on_start(self, event):
        from numba.core.dispatcher import LiftedCode

        skip = self._depth == 0 and isinstance(event.data.get("dispatcher"), LiftedCode)
        self._skipped.append(skip)
        if skip:
            return
        if self._depth == 0:
            self._start = time.perf_counter()
            if not self._told and not self.args.quiet:
                _status(self.args, "")
                sys.stderr.write(f"cornerlop: {COMPILING}\n")
                sys.stderr.flush()
                self._told = True
        self._depth += 1

    def on_end(self, event):
        if self._skipped.pop():
            return
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._start


@contextlib.contextmanager
def _watch_compilation(args):
    """A :class:`_CompileWatch` on numba's ``numba:compile`` event while the block runs."""
    from numba.core import event

    class Listener(_CompileWatch, event.Listener):
        pass

    watch = Listener(args)
    with event.install_listener("numba:compile", watch):
        yield watch


def _compiled(seconds) -> str:
    return f" (compiling {seconds:.2f} s, first run only)" if seconds > 0.005 else ""


class _Interrupts:
    """Ctrl-C, remembered: while active (in the main thread, where Python's own handler is in
    place), SIGINT sets :attr:`seen` before it raises ``KeyboardInterrupt``.

    A library may swallow that exception or turn it into another: numpy's import, interrupted
    while it loads ``datetime``, raises an ``ImportError``, and a run was seen to mesh its whole
    job and exit 0 after a SIGINT 0.2 s into the imports. :meth:`check` (before each output file
    is started, and when the command ends) raises the interrupt again, and :func:`main` reports
    any failure after a SIGINT as the interrupt it was."""

    current = None

    def __init__(self):
        self.seen = False
        self._old = None

    def __enter__(self):
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._old = signal.signal(signal.SIGINT, self._on_sigint)
        self._outer, _Interrupts.current = _Interrupts.current, self
        return self

    def _on_sigint(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        _Interrupts.current = self._outer
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False

    @classmethod
    def check(cls):
        """Raise ``KeyboardInterrupt`` if a SIGINT came while active (whatever became of it)."""
        if cls.current is not None and cls.current.seen:
            raise KeyboardInterrupt


class _Outputs:
    """Files being written: on any failure or Ctrl-C before :meth:`done`, the ones started are
    removed, so no partly written file is left behind (a file that existed before is gone too:
    it was being overwritten)."""

    def __init__(self):
        self._paths = []

    def __enter__(self):
        return self

    def start(self, path):
        _Interrupts.check()  # a Ctrl-C a library swallowed: no file is begun after it
        self._paths.append(os.path.abspath(path))

    def done(self):
        self._paths = []

    def __exit__(self, kind, exc, tb):
        for path in self._paths:
            try:
                os.remove(path)
            except OSError:
                pass
        return False


# ---------------------------------------------------------------------------------------------
# the subcommands


def _say(args, *lines):
    if not args.quiet:
        for line in lines:
            print(line, flush=True)


def _status(args, text):
    """A transient progress line, on a terminal only (so pipes and logs stay clean)."""
    if not args.quiet and sys.stderr.isatty():
        sys.stderr.write(f"\r\x1b[K{text}" if text else "\r\x1b[K")
        sys.stderr.flush()


def _progress(args, start):
    """The driver's progress callback: points inserted against its estimate, once the run has
    taken more than a second."""
    def report(points, estimate):
        elapsed = time.perf_counter() - start
        if elapsed > 1.0:
            _status(args, f"meshing: {points:,} of ~{estimate:,} points ({elapsed:.0f} s) ...")
    return report


def summary(m, seconds) -> str:
    """One line: points, triangles, angle range, lopped corners and time."""
    if len(m.triangles):
        a = m.angles()
        angles = f"angles {a.min():.2f}..{a.max():.2f} deg"
    else:
        angles = "no triangles"
    fell = f", fell back to the {m.fallback.split(':')[0]} preset" if m.fallback else ""
    return (f"{m.n_points} points, {m.n_triangles} triangles, {angles} (kappa {m.min_angle:.2f}), "
            f"{len(m.lopped)} lopped corners{fell}, {seconds:.2f} s")


def _mesh_options(args):
    """``(preset, overrides)`` from the command line: the flags given, as Options fields."""
    from .errors import InputError

    kw = {k[4:]: v for k, v in vars(args).items() if k.startswith("opt_")}
    me = kw.get("max_edge")
    if me is not None:
        bare = [v for v in me if not isinstance(v, tuple)]
        pairs = [v for v in me if isinstance(v, tuple)]
        if bare and pairs:
            raise InputError("--max-edge: give either one length for every curve, or CURVE=L pairs")
        kw["max_edge"] = min(bare) if bare else pairs
    ra = kw.get("region_max_area")
    if ra is not None:
        if not all(isinstance(v, tuple) and isinstance(v[0], int) for v in ra):
            raise InputError("--region-max-area takes ID=A: a region index and its largest area")
        kw["region_max_area"] = ra
    return args.preset, kw


def _write(m, out, args):
    from .errors import InputError

    if out.lower().endswith(".msh"):
        kw = {"binary": args.binary}
        if args.format:
            kw["version"] = args.format
        m.write(out, **kw)
    else:
        if args.format or args.binary:
            raise InputError(f"--format / --binary apply to .msh output, not to {out}")
        m.write(out)


def _check_outputs(out, picture):
    """Fail before meshing, not after, on an output the writers would refuse."""
    from .errors import FormatError
    from .io import SUPPORTED

    ext = os.path.splitext(out)[1].lower()
    if ext not in SUPPORTED:
        raise FormatError(f"-o {out}: unknown mesh file extension {ext or '(none)'!r}; "
                          f"supported: {', '.join(SUPPORTED)}")
    for path in (out, picture):
        if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise FormatError(f"cannot write {path}: directory {os.path.dirname(os.path.abspath(path))} does not exist")
    if picture:
        from matplotlib.figure import Figure

        kinds = Figure().canvas.get_supported_filetypes()
        if os.path.splitext(picture)[1].lower().lstrip(".") not in kinds:
            raise FormatError(f"--plot {picture}: unknown picture type; use one of "
                              f"{', '.join('.' + k for k in sorted(kinds))}")


def cmd_mesh(args) -> int:
    if len(args.input) > 1 or args.jobs is not None or args.scheduler is not None:
        return cmd_mesh_many(args)
    args.input = args.input[0]
    out = args.output or os.path.splitext(os.path.basename(args.input))[0] + ".msh"
    _check_outputs(out, args.plot)
    with _watch_compilation(args) as watch:
        return _mesh_file(args, out, watch)


def _mesh_file(args, out, watch) -> int:
    from .api import mesh
    from .errors import CornerlopError

    t0 = time.perf_counter()
    _status(args, f"reading {args.input} ...")
    try:
        prcc, info = load(args.input, faces=args.face, read_timeout=args.read_timeout)
    except CornerlopError as exc:
        _name_the_file(exc, args.input)
        raise
    t1 = time.perf_counter()
    c1 = watch.seconds
    _status(args, f"meshing {len(prcc.curves)} curves ...")
    preset, kw = _mesh_options(args)
    m = mesh(prcc, preset, progress=_progress(args, t1), **kw)
    if info is not None:
        m.plane = info.plane
    t2 = time.perf_counter()
    c2 = watch.seconds
    _status(args, "")
    written = [out] + ([args.plot] if args.plot else [])
    with _Outputs() as files:
        files.start(out)
        _write(m, out, args)
        if args.plot:
            files.start(args.plot)
            m.plot(screenshot=args.plot)
        files.done()
    _say(args, f"{summary(m, t2 - t1 - (c2 - c1))}{_compiled(c2 - c1)} (reading {t1 - t0 - c1:.2f} s"
         f"{', compiling ' + format(c1, '.2f') + ' s' if c1 > 0.005 else ''})",
         f"wrote {', '.join(written)}")
    return 0


def cmd_info(args) -> int:
    """Print the faces of a CAD input (index, area, normal, holes, edges by kind)."""
    from .cad import _shapes
    from .cad import faces as cad_faces
    from .errors import CornerlopError, InputError

    try:
        if _check_input(args.input) == ".poly":
            raise InputError("info lists the faces of CAD input; a .poly file has none")
        shapes = _shapes(load_cad(args.input, args.read_timeout))
        rows = cad_faces.face_table(shapes)
        if args.face:
            rows = [rows[k] for k in cad_faces.choose_faces(shapes, args.face)]
    except CornerlopError as exc:
        _name_the_file(exc, args.input)
        raise
    n = len(rows)
    print(f"{args.input}: {n} face{'s' * (n != 1)}{' selected' if args.face else ''}, in {_where(rows)}")
    for line in cad_faces.format_table(rows):
        print(line)
    return 0


def _name_the_file(exc, path):
    """The same error, its message starting with the file it is about."""
    text = str(exc)
    exc.args = (text if path in text else f"{path}: {text}",)


# ---------------------------------------------------------------------------------------------
# a batch: several inputs, on worker processes or a Dask cluster


class _InputFile(Deferred):
    """An input file, read on the worker (``mesh_many`` sends the path, not the shapes)."""

    def __init__(self, path, faces):
        self.path, self.faces = os.path.abspath(path), faces  # a worker's folder may differ

    def load(self):
        return load(self.path, faces=self.faces)


def _batch_outputs(args):
    """The output folder and one ``NAME.msh`` per input; refuses what a batch cannot do."""
    from .errors import InputError

    folder = args.output or "."
    if os.path.splitext(folder)[1].lower() in (".msh", ".vtu", ".vtk", ".xdmf", ".mesh", ".med", ".obj"):
        raise InputError(f"-o {folder}: a batch of {len(args.input)} inputs writes into a folder, "
                         "one NAME.msh per input; give a folder")
    if args.plot:
        raise InputError("--plot applies to one input, not to a batch")
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"--jobs must be at least 1, got {args.jobs}")
    if args.jobs is not None and args.scheduler is not None:
        raise InputError("--jobs and --scheduler exclude each other (the cluster has its workers)")
    outs, seen = [], {}
    for path in args.input:
        name = os.path.splitext(os.path.basename(path))[0]
        if name in seen:
            raise InputError(f"{seen[name]} and {path} would both be written to "
                             f"{os.path.join(folder, name + '.msh')}")
        seen[name] = path
        outs.append(os.path.join(folder, name + ".msh"))
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise InputError(f"-o {folder}: not a folder")
    os.makedirs(folder, exist_ok=True)
    return outs


def _scheduler(address):
    from .errors import InputError

    try:
        from distributed import Client
    except ImportError as exc:
        raise InputError(f"--scheduler needs dask.distributed ({exc}); pip install "
                         "'cad_cornerlop[dask]'") from exc
    try:
        return Client(address, timeout=30)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {address}: cannot reach the Dask scheduler ({exc})") from exc


def cmd_mesh_many(args) -> int:
    """Mesh every input on workers, write ``FOLDER/NAME.msh`` each, one line per input and a
    summary; exit status 1 if any input failed."""
    from .batch import mesh_many

    outs = _batch_outputs(args)
    faces = tuple(args.face) if args.face else None
    client = _scheduler(args.scheduler) if args.scheduler else None
    t0 = time.perf_counter()
    n_ok = n_tri = 0
    try:
        preset, kw = _mesh_options(args)
        results = mesh_many([_InputFile(p, faces) for p in args.input], preset, **kw,
                            executor=client, jobs=None if client else args.jobs,
                            progress=False if args.quiet else None)
        for path, out, m in zip(args.input, outs, results):
            if not isinstance(m, Exception):
                try:
                    _write(m, out, args)
                except Exception as exc:  # a file that cannot be written fails this input only
                    m = exc
            _status(args, "")
            if isinstance(m, Exception):
                sys.stderr.write(f"cornerlop: error: {path}: {_one_line(m)}\n")
                continue
            n_ok += 1
            n_tri += m.n_triangles
            _say(args, f"{path}: {summary(m, m.stats['seconds'])} -> {out}")
    finally:
        if client is not None:
            client.close()
    n = len(args.input)
    _say(args, f"meshed {n_ok} of {n} inputs ({n - n_ok} refused), {n_tri} triangles, "
               f"{time.perf_counter() - t0:.2f} s")
    return 0 if n_ok == n else 1


def cmd_demo(args) -> int:
    from . import demo
    from .api import mesh

    if not os.path.isdir(args.output_dir):
        from .errors import InputError

        raise InputError(f"--output-dir {args.output_dir!r} is not a directory")
    if args.airfoil:
        name, prcc, kw = "cornerlop_demo_airfoil", demo.naca4("2412"), {"size": demo.graded_size(0.015, 0.3, 0.25)}
    else:
        name, prcc, kw = "cornerlop_demo_plate", demo.plate_with_holes(), {"max_area": 0.02}
    with _watch_compilation(args) as watch:
        _status(args, "meshing ...")
        t0 = time.perf_counter()
        m = mesh(prcc, **kw)
        t1 = time.perf_counter()
    _status(args, "")
    msh = os.path.abspath(os.path.join(args.output_dir, name + ".msh"))
    png = os.path.abspath(os.path.join(args.output_dir, name + ".png"))
    with _Outputs() as files:
        files.start(msh)
        m.write(msh)
        files.start(png)
        m.plot(screenshot=png)
        files.done()
    _say(args, summary(m, t1 - t0 - watch.seconds) + _compiled(watch.seconds), f"wrote {msh}",
         f"wrote {png}")
    return 0


def cmd_compile(args) -> int:
    from .precompile import compile_all

    with _watch_compilation(args) as watch:
        t0 = time.perf_counter()
        report = compile_all()
        t1 = time.perf_counter()
    how = (f"compiled in {watch.seconds:.1f} s" if watch.seconds > 0.005
           else f"all were cached already ({t1 - t0:.1f} s)")
    _say(args, f"{report.n_kernels} kernels ready, {how}; cache: {', '.join(report.cache_dirs)}")
    return 0


def cmd_bench(argv) -> int:
    try:
        from .bench.__main__ import main as bench_main
    except ImportError as exc:
        from .errors import InputError

        raise InputError(f"the benchmarks are not available ({exc})") from exc
    rc = bench_main(list(argv))
    return int(rc or 0)


# ---------------------------------------------------------------------------------------------


def _one_line(exc) -> str:
    from .errors import CornerlopError

    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, CornerlopError):
        return text
    if isinstance(exc, OSError) and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or text}"
    if isinstance(exc, (ValueError, OSError)):
        return text
    return f"internal error: {type(exc).__name__}: {text} (run with --debug for the traceback)"


def main(argv=None) -> int:
    """Run ``cornerlop`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status.

    Examples
    --------
    >>> main(["mesh", "missing.step", "-o", "x.msh"])  # doctest: +SKIP
    cornerlop: error: missing.step: no such file
    1
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    with _Interrupts() as sigint:
        try:
            if argv and argv[0] == "bench":
                status = cmd_bench(argv[1:])
            else:
                args = build_parser().parse_args(argv)
                status = {"demo": cmd_demo, "info": cmd_info, "compile": cmd_compile}.get(args.command, cmd_mesh)(args)
            _Interrupts.check()
            return status
        except KeyboardInterrupt:
            sys.stderr.write("cornerlop: interrupted\n")
            return 130
        except SystemExit:
            if sigint.seen:
                sys.stderr.write("cornerlop: interrupted\n")
                return 130
            raise
        except Exception as exc:
            if sigint.seen:  # what a library made of the KeyboardInterrupt (an ImportError, ...)
                sys.stderr.write("cornerlop: interrupted\n")
                return 130
            if debug:
                raise
            sys.stderr.write(f"cornerlop: error: {_one_line(exc)}\n")
            return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
