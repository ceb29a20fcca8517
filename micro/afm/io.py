"""Reading and writing AFM pull-off data as CSV with units in the header.

Format: UTF-8 text (a leading byte-order mark, as spreadsheet programs write, is accepted);
comment lines start with ``#`` (provenance); the first other line is the header, one
``name [unit]`` per column, each name once; then one row per measurement. Required columns:
``preload`` and ``pull_off``; optional: ``preload_sigma`` and ``pull_off_sigma``. Units: N, mN,
uN (or µN), nN, pN. Values are converted to N on reading.

Errors (:class:`AFMDataError`, one line naming the file, line, column and value): a missing or
unreadable file, a binary file (the byte offset of the first byte that is no UTF-8 text, or of
a NUL byte), a malformed or duplicated header column, a value that is not a finite number, a
negative magnitude, and any force above ``MAX_FORCE`` = 1 N in magnitude after unit
conversion (an AFM force above 1 N is no pull-off measurement; such values would overflow the
fit's linear algebra).

Warnings (:class:`ImplausibleDataWarning`, the data are read): pull-off forces or non-zero
preloads below ``MIN_PLAUSIBLE_FORCE`` = 1 pN (under any cantilever's thermal noise; typically
a header in nN over values written in N) or above ``MAX_PLAUSIBLE_FORCE`` = 1 mN (beyond AFM
cantilevers; values in nN under a header in N); all pull-offs zero or all equal; all preloads
zero or all equal (the slope kappa is then not identified). Preloads of exactly 0 are valid.
:func:`plausibility_warnings` returns these messages for any :class:`PullOffData`.
"""

from __future__ import annotations

import csv
import io
import math
import re
import warnings
from pathlib import Path

import numpy as np

from micro.afm.data import (MAX_FORCE, MAX_PLAUSIBLE_FORCE, MIN_PLAUSIBLE_FORCE,
                            ImplausibleDataWarning, PullOffData)
from micro.validation import InputError, ParameterError

FORCE_UNITS = {"N": 1.0, "mN": 1e-3, "uN": 1e-6, "µN": 1e-6, "μN": 1e-6, "nN": 1e-9, "pN": 1e-12}
REQUIRED = ("preload", "pull_off")
OPTIONAL = ("preload_sigma", "pull_off_sigma")
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\[\s*([^\]]+?)\s*\]\s*$")
_BOM = "\ufeff"
_BINARY_HINT = "a binary file (e.g. .xlsx), not CSV text; save the data as CSV"


class AFMDataError(InputError):
    """A malformed AFM data file (says which file, line and column)."""


def _parse_header(cells, source):
    """{name: (0-based index, unit)} of the header cells."""
    columns = {}
    for index, cell in enumerate(cells):
        match = _HEADER.match(cell)
        if match is None:
            raise AFMDataError(f"{source}: header column {index + 1} {cell!r} is not "
                               f"'name [unit]' (e.g. 'preload [nN]')")
        name, unit = match.groups()
        if unit not in FORCE_UNITS:
            raise AFMDataError(f"{source}: column {name!r} has unit {unit!r}; allowed units are "
                               f"{', '.join(FORCE_UNITS)}")
        if name in columns:
            raise AFMDataError(f"{source}: column {name!r} appears twice in the header (columns "
                               f"{columns[name][0] + 1} and {index + 1}); give each column once")
        columns[name] = (index, unit)
    missing = [name for name in REQUIRED if name not in columns]
    if missing:
        raise AFMDataError(f"{source}: missing column {missing[0]!r} (found "
                           f"{', '.join(columns) or 'none'}; required: {', '.join(REQUIRED)})")
    return columns


def _force(cell: str, name: str, unit: str, where: str) -> float:
    """The value of one cell in N: finite, >= 0 and at most MAX_FORCE (AFMDataError)."""
    factor = FORCE_UNITS[unit]
    limit = f"0 to {MAX_FORCE:g} N" + ("" if unit == "N" else f" = {MAX_FORCE / factor:g} {unit}")
    try:
        value = float(cell)
    except ValueError:
        raise AFMDataError(f"{where}: column {name!r} value {cell!r} is not a number") from None
    if not math.isfinite(value):
        raise AFMDataError(f"{where}: column {name!r} is {cell!r}; finite numbers only, "
                           f"from {limit}")
    if value < 0:
        raise AFMDataError(f"{where}: column {name!r} = {cell} is negative; magnitudes must "
                           f"be >= 0")
    if value * factor > MAX_FORCE:
        si = "" if unit == "N" else f" ({value * factor:g} N)"
        raise AFMDataError(f"{where}: column {name!r} = {cell} {unit}{si} is out of range: "
                           f"forces must be from {limit} (an AFM force above 1 N is no "
                           f"pull-off measurement)")
    return value * factor


def _parse(text: str, source: str):
    """(PullOffData in N, {column: unit as stated in the header}) of CSV text."""
    if text.startswith(_BOM):
        text = text[len(_BOM):]
    if "\x00" in text:
        raise AFMDataError(f"{source}: character {text.index(chr(0))} is a NUL (0x00): "
                           f"{_BINARY_HINT}")
    lines = [(number, line) for number, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise AFMDataError(f"{source}: no header and no data")
    try:
        rows = list(csv.reader(io.StringIO("\n".join(line for _, line in lines))))
    except csv.Error as error:
        raise AFMDataError(f"{source}: not readable as CSV: {error}") from None
    columns = _parse_header(rows[0], source)
    values = {name: [] for name in columns}
    for (number, _), row in zip(lines[1:], rows[1:]):
        if len(row) != len(rows[0]):
            raise AFMDataError(f"{source}, line {number}: {len(row)} values for "
                               f"{len(rows[0])} columns")
        for name, (index, unit) in columns.items():
            values[name].append(_force(row[index].strip(), name, unit,
                                       f"{source}, line {number}"))
    if len(values["preload"]) == 0:
        raise AFMDataError(f"{source}: header but no data rows")
    arrays = {name: np.array(values[name]) for name in values}
    try:
        data = PullOffData(arrays["preload"], arrays["pull_off"],
                           arrays.get("preload_sigma"), arrays.get("pull_off_sigma"))
    except ParameterError as error:
        raise AFMDataError(f"{source}: {error}") from None
    return data, {name: unit for name, (_, unit) in columns.items()}


def _plausible_range_messages(label: str, what: str, values: np.ndarray, unit: str) -> list[str]:
    """Messages for the non-zero ``values`` [N] below MIN_ or above MAX_PLAUSIBLE_FORCE."""
    messages = []
    nonzero = values[values != 0]
    for mask, side, bound, extreme, word in (
            (nonzero < MIN_PLAUSIBLE_FORCE, "below", MIN_PLAUSIBLE_FORCE, np.min, "smallest"),
            (nonzero > MAX_PLAUSIBLE_FORCE, "above", MAX_PLAUSIBLE_FORCE, np.max, "largest")):
        if mask.any():
            value = float(extreme(nonzero[mask]))
            messages.append(
                f"{label}: {int(mask.sum())} of {values.size} {what} are {side} {bound:g} N "
                f"({word} {value:g} N = {value / FORCE_UNITS[unit]:g} {unit}); AFM forces lie "
                f"in [{MIN_PLAUSIBLE_FORCE:g}, {MAX_PLAUSIBLE_FORCE:g}] N: is the unit in the "
                f"header right?")
    return messages


def _constant_column_message(label: str, name: str, values: np.ndarray, unit: str):
    """The message for a column of equal (or all-zero) values, or None."""
    what = "pull-off forces" if name == "pull_off" else "preloads"
    if values.size < 2 or not np.all(values == values[0]):
        return None
    if name == "pull_off":
        consequence = "no adhesion measured" if values[0] == 0 else "a copied value?"
    else:
        consequence = "the slope kappa of the pull-off against the preload is not identified"
    if values[0] == 0:
        return f"{label}: all {values.size} {what} are 0: {consequence}"
    return (f"{label}: all {values.size} {what} are equal "
            f"({float(values[0]) / FORCE_UNITS[unit]:g} {unit}): {consequence}")


def plausibility_warnings(data: PullOffData, source: str = "<data>", units=None) -> list[str]:
    """One-line messages on what is implausible in ``data`` (empty when nothing is).

    Checked (bounds and reasons in the module doc): pull-off forces and non-zero preloads
    outside [MIN_PLAUSIBLE_FORCE, MAX_PLAUSIBLE_FORCE] = [1e-12, 1e-3] N; all pull-offs zero or
    all equal; all preloads zero or all equal (then kappa in |f_pull| = (1 + kappa) f0 +
    kappa F_N is not identified). Preloads of exactly 0 are valid (a measurement at zero load).

    Parameters
    ----------
    data : PullOffData
        Forces in N.
    source : str
        The file (or other origin) the messages name.
    units : mapping, optional
        Column name -> unit stated in the file's header (a key of FORCE_UNITS; default N): the
        messages name it and show the values in it.
    """
    units = dict(units or {})
    messages = []
    for name, what in (("pull_off", "pull-off forces"), ("preload", "non-zero preloads")):
        values, unit = getattr(data, name), units.get(name, "N")
        label = f"{source}: column {name!r} [{unit}]"
        messages += _plausible_range_messages(label, what, values, unit)
        constant = _constant_column_message(label, name, values, unit)
        if constant is not None:
            messages.append(constant)
    return messages


def _warn_implausible(data: PullOffData, source: str, units) -> None:
    for message in plausibility_warnings(data, source, units):
        warnings.warn(message, ImplausibleDataWarning, stacklevel=3)


def parse_pull_off_csv(text: str, source: str = "<text>") -> PullOffData:
    """Parse CSV text (see module doc) into :class:`PullOffData` in SI units.

    Raises AFMDataError on bad input; warns ImplausibleDataWarning on implausible data."""
    data, units = _parse(text, source)
    _warn_implausible(data, source, units)
    return data


def _read_text(path: Path) -> str:
    """The UTF-8 text of ``path`` (a leading BOM removed); AFMDataError for a missing,
    unreadable or binary file."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise AFMDataError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise AFMDataError(f"{path}: is a directory, not a CSV file") from None
    except OSError as error:
        raise AFMDataError(f"{path}: cannot be read: {error.strerror or error}") from None
    if b"\x00" in raw:
        raise AFMDataError(f"{path}: byte {raw.index(0)} is a NUL (0x00): {_BINARY_HINT}")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:  # utf-8-sig counts from after a BOM
        offset = error.start + (3 if raw.startswith(b"\xef\xbb\xbf") else 0)
        raise AFMDataError(f"{path}: byte {offset} (0x{raw[offset]:02x}) is not UTF-8 text: "
                           f"{_BINARY_HINT}") from None


def read_pull_off_csv(path) -> PullOffData:
    """Read a pull-off CSV file (see module doc): AFMDataError on bad input,
    ImplausibleDataWarning on implausible data."""
    path = Path(path)
    data, units = _parse(_read_text(path), str(path))
    _warn_implausible(data, str(path), units)
    return data


def write_pull_off_csv(path, data: PullOffData, *, unit: str = "nN", comments=()) -> None:
    """Write :class:`PullOffData` as CSV in ``unit`` with ``#`` comment lines first."""
    if unit not in FORCE_UNITS:
        raise ParameterError("unit", unit, f"one of {', '.join(FORCE_UNITS)}")
    factor = FORCE_UNITS[unit]
    names = [name for name in REQUIRED + OPTIONAL if getattr(data, name) is not None]
    with open(path, "w", encoding="utf-8", newline="") as handle:
        for line in comments:
            handle.write(f"# {line}\n")
        writer = csv.writer(handle)
        writer.writerow([f"{name} [{unit}]" for name in names])
        for row in zip(*(getattr(data, name) for name in names)):
            writer.writerow([f"{value / factor:.6g}" for value in row])
