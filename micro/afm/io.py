"""Reading and writing AFM pull-off data as CSV with units in the header.

Format: comment lines start with ``#`` (provenance); the first other line is the header, one
``name [unit]`` per column; then one row per measurement. Required columns: ``preload`` and
``pull_off``; optional: ``preload_sigma`` and ``pull_off_sigma``. Units: N, mN, uN (or µN), nN,
pN. Values are converted to N on reading; magnitudes must be non-negative.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np

from micro.afm.data import PullOffData
from micro.validation import ParameterError

FORCE_UNITS = {"N": 1.0, "mN": 1e-3, "uN": 1e-6, "µN": 1e-6, "μN": 1e-6, "nN": 1e-9, "pN": 1e-12}
REQUIRED = ("preload", "pull_off")
OPTIONAL = ("preload_sigma", "pull_off_sigma")
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\[\s*([^\]]+?)\s*\]\s*$")


class AFMDataError(ValueError):
    """A malformed AFM data file (says which file, line and column)."""


def _parse_header(cells, source):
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
        columns[name] = (index, FORCE_UNITS[unit])
    missing = [name for name in REQUIRED if name not in columns]
    if missing:
        raise AFMDataError(f"{source}: missing column {missing[0]!r} (found "
                           f"{', '.join(columns) or 'none'}; required: {', '.join(REQUIRED)})")
    return columns


def parse_pull_off_csv(text: str, source: str = "<text>") -> PullOffData:
    """Parse CSV text (see module doc) into :class:`PullOffData` in SI units."""
    lines = [(number, line) for number, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise AFMDataError(f"{source}: no header and no data")
    rows = list(csv.reader(io.StringIO("\n".join(line for _, line in lines))))
    columns = _parse_header(rows[0], source)
    values = {name: [] for name in columns}
    for (number, _), row in zip(lines[1:], rows[1:]):
        if len(row) != len(rows[0]):
            raise AFMDataError(f"{source}, line {number}: {len(row)} values for "
                               f"{len(rows[0])} columns")
        for name, (index, factor) in columns.items():
            cell = row[index].strip()
            try:
                number_value = float(cell)
            except ValueError:
                raise AFMDataError(f"{source}, line {number}: column {name!r} value {cell!r} is "
                                   f"not a number") from None
            if not math.isfinite(number_value):
                raise AFMDataError(f"{source}, line {number}: column {name!r} is {cell!r}; "
                                   f"finite numbers only")
            if number_value < 0:
                raise AFMDataError(f"{source}, line {number}: column {name!r} = {cell} is "
                                   f"negative; magnitudes must be >= 0")
            values[name].append(number_value * factor)
    if len(values["preload"]) == 0:
        raise AFMDataError(f"{source}: header but no data rows")
    arrays = {name: np.array(values[name]) for name in values}
    try:
        return PullOffData(arrays["preload"], arrays["pull_off"],
                           arrays.get("preload_sigma"), arrays.get("pull_off_sigma"))
    except ParameterError as error:
        raise AFMDataError(f"{source}: {error}") from None


def read_pull_off_csv(path) -> PullOffData:
    """Read a pull-off CSV file (see module doc)."""
    path = Path(path)
    return parse_pull_off_csv(path.read_text(encoding="utf-8"), str(path))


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
