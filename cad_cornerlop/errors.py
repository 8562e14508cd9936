"""The project's exceptions: every one is a ``ValueError`` that names the problem and where."""


def fmt_point(p):
    """A location ``(x, y)`` as the error messages write it (6 significant digits).

    >>> fmt_point((0.1, 2.0 / 3.0))
    '(0.1, 0.666667)'
    """
    return f"({p[0]:.6g}, {p[1]:.6g})"


class CornerlopError(ValueError):
    """Base class of every error cad_cornerlop raises on bad input."""


class InputError(CornerlopError):
    """Malformed numeric input: wrong shape, non-finite values, too few or collinear points."""


class GeometryError(CornerlopError):
    """An invalid curve complex (PRCC).

    Attributes
    ----------
    curves : tuple of int
        Indices of the offending curves (may be empty).
    location : tuple of float or None
        A point ``(x, y)`` where the problem is, when there is one.
    """

    def __init__(self, message, curves=(), location=None):
        super().__init__(message)
        self.curves = tuple(int(c) for c in curves)
        self.location = None if location is None else (float(location[0]), float(location[1]))


class RefinementError(CornerlopError):
    """Refinement stopped before it finished (the point cap was hit)."""

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


class CADError(CornerlopError):
    """A CAD object that cannot be meshed (not planar, unknown type, unreadable file)."""


class FormatError(CornerlopError):
    """A file that cannot be written or read (unknown extension, malformed content)."""


class BundleWarning(RuntimeWarning):
    """The kernels compiled into the wheel (``cad_cornerlop/_kernels``) cannot be used here, for
    the reason the message gives: those kernels compile on first use instead, as in a source
    checkout. Shown once per process, and only when a kernel does compile."""
