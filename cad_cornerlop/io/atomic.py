"""Atomic file writes: the new file is written beside the target, then renamed over it.

``os.replace`` is atomic on POSIX and Windows when both names are on one file system, which a
temporary name in the target's own directory guarantees. A crash, an exception or Ctrl-C while
writing leaves the old file (or no file) and removes the temporary one.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile

from ..errors import FormatError


def _fail(path, exc):
    return FormatError(f"cannot write {os.fspath(path)!r}: {exc.strerror or exc}")


@contextlib.contextmanager
def replacing(path):
    """Yield a temporary path beside ``path``; when the block ends without an exception, rename
    it to ``path``. One file only (see :func:`replacing_files` for writers that add companions)."""
    path = os.fspath(path)
    directory, base = os.path.split(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=".part", dir=directory)
        os.close(fd)
    except OSError as exc:
        raise _fail(path, exc) from exc
    try:
        yield tmp
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise _fail(path, exc) from exc
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


@contextlib.contextmanager
def replacing_files(path):
    """Yield a path with the same name as ``path`` in a fresh temporary directory beside it;
    afterwards move every file the writer made there (XDMF's ``.h5`` companion, found by the
    name it was given) into place, companions first and ``path`` last."""
    path = os.fspath(path)
    directory, base = os.path.split(os.path.abspath(path))
    try:
        tmpdir = tempfile.mkdtemp(prefix=f".{base}.", suffix=".part", dir=directory)
    except OSError as exc:
        raise _fail(path, exc) from exc
    try:
        yield os.path.join(tmpdir, base)
        made = sorted(os.listdir(tmpdir), key=lambda f: f == base)  # the main file last
        if base not in made:
            raise FormatError(f"cannot write {path!r}: the writer made no file")
        for f in made:
            try:
                os.replace(os.path.join(tmpdir, f), os.path.join(directory, f))
            except OSError as exc:
                raise _fail(os.path.join(directory, f), exc) from exc
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
