"""Parameter validation shared by every layer: errors that name the parameter, its value and the
allowed range.

Every public parameter object validates itself on construction with these helpers, so that a bad
input fails early with a message such as ``k2 = 5e7 is not allowed: k2 must be >= k1 = 1e8``
instead of producing a silent NaN deep inside a kernel.
"""

from __future__ import annotations

import math

import numpy as np


class InputError(ValueError):
    """An input that a user gave (a parameter, an option, a data file) and that cannot be used;
    the message says which input, its value and what is allowed. Every command-line tool of the
    project prints it as one line and exits with status 2 (:mod:`micro.cli`). Subclass of
    ValueError."""


def plain_repr(value) -> str:
    """``repr`` of ``value`` with numpy scalars shown as Python numbers (``3000.0``, not
    ``np.float64(3000.0)``), also inside tuples and lists."""
    if isinstance(value, np.generic):
        return repr(value.item())
    if isinstance(value, tuple):
        inner = ", ".join(plain_repr(item) for item in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    if isinstance(value, list):
        return "[" + ", ".join(plain_repr(item) for item in value) + "]"
    return repr(value)


class ParameterError(InputError):
    """A parameter outside its allowed range. Subclass of :class:`InputError`."""

    def __init__(self, name: str, value, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} = {plain_repr(value)} is not allowed: {name} must be {allowed}")


def finite(name: str, value) -> float:
    """Return ``value`` as float, raising ParameterError unless it is a finite real number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite real number") from None
    if not math.isfinite(number):
        raise ParameterError(name, value, "a finite real number")
    return number


def positive(name: str, value) -> float:
    number = finite(name, value)
    if number <= 0.0:
        raise ParameterError(name, value, "> 0")
    return number


def non_negative(name: str, value) -> float:
    number = finite(name, value)
    if number < 0.0:
        raise ParameterError(name, value, ">= 0")
    return number


def in_range(name: str, value, low: float, high: float, *, low_open=False, high_open=False) -> float:
    """Check ``low <= value <= high`` (each end optionally open)."""
    number = finite(name, value)
    too_low = number <= low if low_open else number < low
    too_high = number >= high if high_open else number > high
    if too_low or too_high:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        raise ParameterError(name, value, f"in {left}{low:g}, {high:g}{right}")
    return number


def finite_array(name: str, values, *, ndim: int = 1, min_length: int = 0) -> np.ndarray:
    """Return a float array, raising ParameterError on NaN/inf, wrong rank or too few entries."""
    array = np.asarray(values, dtype=float)
    if array.ndim != ndim:
        raise ParameterError(name, f"array of shape {array.shape}", f"a {ndim}-D array")
    if array.shape[0] < min_length if ndim else False:
        raise ParameterError(name, f"array of length {array.shape[0]}",
                             f"an array with at least {min_length} entries")
    bad = ~np.isfinite(array)
    if bad.any():
        index = int(np.flatnonzero(bad.ravel())[0])
        raise ParameterError(f"{name}[{index}]", float(array.ravel()[index]), "a finite real number")
    return array
