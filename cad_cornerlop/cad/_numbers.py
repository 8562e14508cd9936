"""Numbers in messages as a user reads them: ``0.5``, ``(0, 0, 1)``; never ``np.float64(0.5)``,
``array([...])`` or ``-0``."""

import numpy as np


def num(x, digits=6):
    """A plain number: ``num(np.float64(0.5)) == "0.5"``, ``num(-0.0) == "0"``."""
    text = f"{float(x):.{digits}g}"
    return "0" if text in ("-0", "0") else text


def vector(v, digits=6):
    """``(0, 0, 1)``: a vector (any sequence of numbers) in plain numbers."""
    return "(" + ", ".join(num(c, digits) for c in v) + ")"


def plain(obj, digits=6):
    """Any value for a message: numbers and (nested) sequences or arrays of them in plain numbers,
    anything else as its ``repr`` (``plain((np.zeros(3), [1, 0, 0])) == "((0, 0, 0), (1, 0, 0))"``)."""
    if isinstance(obj, (bool, np.bool_)):
        return str(bool(obj))
    if isinstance(obj, (int, float, np.integer, np.floating)):
        return num(obj, digits) if isinstance(obj, (float, np.floating)) else str(int(obj))
    if isinstance(obj, (list, tuple, np.ndarray)):
        return "(" + ", ".join(plain(v, digits) for v in obj) + ")"
    return repr(obj)
