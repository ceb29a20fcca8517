"""Input checks shared by the homogenize modules.

Every error is a ``ValueError`` that names the parameter, the offending value
and the allowed range, so that a caller can fix the input without reading code.
"""
from __future__ import annotations

import re

import numpy as np

#: ``np.float64(2.5)`` / ``np.int64(3)`` as numpy >= 2 writes them inside f-strings
_NUMPY_REPR = re.compile(r"np\.(?:float|int|uint|bool_?)\d*\(([^()]*)\)")


def fail(name: str, value, allowed: str, why: str = "") -> None:
    """Raise ``ValueError("name = value: why; allowed: allowed")``."""
    value = _plain(value)
    reason = f": {why}" if why else ""
    message = f"{name} = {value!r}{reason}; allowed: {allowed}"
    raise ValueError(_NUMPY_REPR.sub(r"\1", message))


def _plain(value):
    """numpy scalars (and tuples of them) as plain Python numbers, for readable messages."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return tuple(_plain(v) for v in value)
    return value


def finite_array(name: str, value, *, ndim: int | None = None, shape: tuple | None = None,
                 dtype=float) -> np.ndarray:
    """Return ``value`` as a read-only array after checking finiteness and shape.

    ``shape`` may hold ``None`` for a free axis length.
    """
    arr = np.array(value, dtype=dtype, copy=True)
    if ndim is not None and arr.ndim != ndim:
        fail(name, f"array of shape {arr.shape}", f"an array with {ndim} dimension(s)")
    if shape is not None:
        if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = tuple("any" if s is None else s for s in shape)
            fail(name, f"array of shape {arr.shape}", f"shape {want}")
    if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        fail(name, f"non-finite entry at index {tuple(int(b) for b in bad)}", "finite numbers")
    arr.setflags(write=False)
    return arr


def positive(name: str, value, *, allow_zero: bool = False) -> float:
    """Return ``float(value)`` after checking that it is finite and > 0 (or >= 0)."""
    allowed = "a finite number >= 0" if allow_zero else "a finite number > 0"
    try:
        x = float(value)
    except (TypeError, ValueError):
        fail(name, value, allowed)
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        fail(name, value, allowed)
    return x
