"""CAD files (STEP, BREP, DXF, SVG) to one ``TopoDS_Shape``, read by OCC in a child process.

OCC's readers are not safe on bad input: one corrupted byte of a STEP file can crash the process
(a segmentation fault in the transfer), a BREP file can make the reader spin forever, and others
raise OCC exceptions. So this process never parses a CAD file:

1. here, cheap checks that cannot crash: the path is an existing, non-empty regular file with a
   known extension, and a STEP / BREP file begins as one must;
2. a child process (a fork of this one where that is available, else a fresh interpreter running
   :mod:`._read_child`) reads the file with OCC, refuses a STEP file whose entities fail OCC's
   load or transfer checks, writes the shape as BREP into a private temporary folder, reads that
   BREP back itself and reports its SHA-256 and sub-shape counts;
3. here again, only when the child reported success: the BREP's bytes must have the reported hash
   (the folder is ours alone, mode 0700), they are read with the reader the child just ran on the
   same bytes, and the sub-shape counts must match.

A child that dies (a signal), outlives ``timeout`` seconds (it is killed) or reports an OCC
exception becomes a :class:`~cad_cornerlop.errors.CADError` that names the file and what happened.
"""

import hashlib
import json
import math
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time

from ..errors import CADError
from . import _read_child

__all__ = ["read_cad_file", "READ_TIMEOUT", "READ_TIMEOUT_PER_MB", "EXTENSIONS"]

#: seconds a child may take to read a file before it is killed: this plus READ_TIMEOUT_PER_MB per
#: megabyte of the file (override per call)
READ_TIMEOUT = 60.0
READ_TIMEOUT_PER_MB = 30.0
#: the file types read, and what a file of each must begin with (None: not checked here)
EXTENSIONS = {".step": _read_child.STEP_MAGIC, ".stp": _read_child.STEP_MAGIC,
              ".brep": _read_child.BREP_MAGIC, ".dxf": None, ".svg": None}
#: how the child is started: "fork" (cheap, POSIX) or "spawn" (a fresh interpreter, anywhere)
START = "fork" if hasattr(os, "fork") and sys.platform.startswith("linux") else "spawn"


def read_cad_file(path, *, timeout=None, check=True):
    """Read a ``.step``/``.stp``/``.brep``/``.dxf``/``.svg`` file to one ``TopoDS_Shape``.

    Parameters
    ----------
    path : str or os.PathLike
    timeout : float, optional
        Seconds the reading may take (default :data:`READ_TIMEOUT` plus :data:`READ_TIMEOUT_PER_MB`
        per megabyte); ``math.inf``: no limit.
    check : bool
        Refuse a shape with an edge that OCC's checker (``BRepCheck``, in its face) calls invalid:
        a curve on the face that leaves the edge's curve, a vertex off its curve, a bad range.
        ``False`` lets such shapes through (at your risk: the mesh follows the 3D curves).

    Raises
    ------
    CADError
        Missing, empty, unreadable or corrupt file, a directory, an unknown extension, a reader
        that crashed or ran out of time: always naming the file.

    Examples
    --------
    >>> read_cad_file("missing.step")
    Traceback (most recent call last):
    ...
    cad_cornerlop.errors.CADError: CAD file 'missing.step' does not exist
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    kind = ext[1:].upper()
    size = _check_path(path, ext)
    if timeout is None:
        timeout = READ_TIMEOUT + READ_TIMEOUT_PER_MB * size / 1e6
    if not timeout > 0:
        raise CADError(f"timeout must be a positive number of seconds, got {timeout!r}")
    if ext in (".dxf", ".svg"):
        try:
            import build123d  # noqa: F401 - the importers; loaded here so a forked child has them
        except ImportError as exc:
            raise CADError(f"reading {kind} file {path!r} needs build123d ({exc})") from exc
    try:
        folder = tempfile.mkdtemp(prefix="cornerlop-read-")  # mode 0700: ours alone
    except OSError as exc:
        raise CADError(f"reading {path!r} needs a temporary folder: {exc}") from exc
    try:
        result = _run_child(path, ext, folder, timeout, check)
        if not result["ok"]:
            raise CADError(f"cannot read {kind} file {path!r}: {result['error']}")
        return _read_back(path, folder, result)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _check_path(path, ext):
    """What can be told without parsing: the file's size in bytes, or CADError."""
    if ext not in EXTENSIONS:
        raise CADError(f"unknown CAD file extension {ext!r} of {path!r} (expected "
                       f"{', '.join(EXTENSIONS)})")
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise CADError(f"CAD file {path!r} does not exist") from None
    except OSError as exc:
        raise CADError(f"cannot read CAD file {path!r}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise CADError(f"CAD file {path!r} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise CADError(f"CAD file {path!r} is not a regular file")
    if st.st_size == 0:
        raise CADError(f"CAD file {path!r} is empty")
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError as exc:
        raise CADError(f"cannot read CAD file {path!r}: {exc.strerror}") from None
    magic = EXTENSIONS[ext]
    if magic is not None and magic not in head.lstrip(b"\xef\xbb\xbf \t\r\n")[:256]:
        raise CADError(f"cannot read {ext[1:].upper()} file {path!r}: it does not begin with "
                       f"{magic.decode()!r}, as every {ext[1:].upper()} file does")
    return st.st_size


def _run_child(path, ext, folder, timeout, check):
    """Run the reader in a child; its result dict, or CADError if it died or ran out of time."""
    kind = ext[1:].upper()
    limit = None if timeout == math.inf else timeout
    cpu = None if limit is None else limit + 10.0  # a backstop if this process dies
    start = _fork if START == "fork" else _spawn
    t0 = time.monotonic()
    died = start(path, ext, folder, limit, cpu, check)
    if died == "timeout":
        raise CADError(f"cannot read {kind} file {path!r}: OCC's reader did not finish in "
                       f"{timeout:g} s (killed; the file is corrupt, or allow more time: timeout=, --read-timeout)")
    try:
        with open(os.path.join(folder, _read_child.RESULT)) as f:
            return json.load(f)
    except (OSError, ValueError):
        pass
    what = died or "exited without a result"
    raise CADError(f"cannot read {kind} file {path!r}: OCC's reader crashed ({what}) after "
                   f"{time.monotonic() - t0:.1f} s; the file is corrupt or not supported{_log_tail(folder)}")


def _fork(path, ext, folder, timeout, cpu, check):
    """Read in a forked child; None when it exited, else 'timeout' or the signal that killed it."""
    try:
        pid = os.fork()
    except OSError as exc:
        raise CADError(f"cannot start a process to read {path!r}: {exc}") from exc
    if pid == 0:  # pragma: no cover - the child (coverage cannot follow it)
        _read_child.child(path, ext, folder, cpu, check)
    deadline = None if timeout is None else time.monotonic() + timeout
    pause = 0.0005
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                pid = None
                return _signal_name(status)
            if deadline is not None and time.monotonic() > deadline:
                return "timeout"
            time.sleep(pause)
            pause = min(2 * pause, 0.05)
    finally:
        if pid is not None:  # timed out, or interrupted: the child goes with us
            _kill(pid)


def _spawn(path, ext, folder, timeout, cpu, check):
    """Read in a fresh interpreter that runs :mod:`._read_child` by path (no package import)."""
    code = ("import importlib.util as u, sys; s = u.spec_from_file_location('_cornerlop_read_child', "
            f"{_read_child.__file__!r}); m = u.module_from_spec(s); s.loader.exec_module(m); "
            "m.main(sys.argv[1:])")
    argv = [sys.executable, "-c", code, path, ext, folder, "none" if cpu is None else repr(cpu),
            "1" if check else "0"]
    try:
        proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    except OSError as exc:
        raise CADError(f"cannot start a process to read {path!r}: {exc}") from exc
    try:
        status = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return None if status >= 0 else _signal_name(-status, raw=True)


def _kill(pid):
    import signal

    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass


def _signal_name(status, raw=False):
    """'signal 11 (SIGSEGV)' for a child killed by a signal, None for one that exited."""
    import signal

    if not raw:
        if not os.WIFSIGNALED(status):
            return None
        status = os.WTERMSIG(status)
    try:
        return f"signal {status} ({signal.Signals(status).name})"
    except ValueError:
        return f"signal {status}"


def _log_tail(folder):
    """The last line OCC printed, for the message (OCC's reader prints its errors to stdout)."""
    try:
        with open(os.path.join(folder, _read_child.LOG), "rb") as f:
            lines = [ln for ln in f.read()[-4000:].decode("utf-8", "replace").splitlines()
                     if ln.strip() and not ln.startswith(("Fatal Python", "Current thread", "  File"))]
    except OSError:
        return ""
    import re

    last = re.sub(r"\x1b\[[0-9;]*m", "", lines[-1]).strip(" *") if lines else ""
    return f"; OCC's last message: {last}" if last else ""


def _read_back(path, folder, result):
    """The shape from the BREP the child validated: same bytes, same reader, same counts."""
    brep = os.path.join(folder, _read_child.BREP)
    with open(brep, "rb") as f:
        data = f.read()
    if hashlib.sha256(data).hexdigest() != result["sha256"]:
        raise CADError(f"reading {path!r}: the child's BREP file changed before it was read back")
    try:
        shape = _read_child.read_brep(brep)
        counts = _read_child._counts(shape)
    except Exception as exc:  # the child read these very bytes: this should not happen
        raise CADError(f"reading {path!r}: the validated BREP did not read back ({exc})") from exc
    if counts != result["counts"]:
        raise CADError(f"reading {path!r}: the shape read back has {counts}, the child read "
                       f"{result['counts']}")
    return shape
