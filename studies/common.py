"""Shared plumbing of the study scripts: output folder, JSON and HDF5 writing, figures."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402


def parser(description: str, default_out: str) -> argparse.ArgumentParser:
    """An argument parser with the common ``--out`` and ``--quick`` options."""
    result = argparse.ArgumentParser(description=description)
    result.add_argument("--out", default=default_out, help="output folder (default: %(default)s)")
    result.add_argument("--quick", action="store_true", help="a small, fast version")
    return result


def output_folder(path) -> Path:
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _plain(value):
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return value if np.isfinite(value) else None if np.isnan(value) else str(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    return value


def write_json(path, payload: dict) -> Path:
    """Write ``payload`` as JSON atomically (temporary name, then rename); NaN -> null,
    infinities -> "inf" strings, so the file is strict JSON."""
    path = Path(path)
    temporary = path.with_suffix(path.suffix + ".tmp")
    temporary.write_text(json.dumps(_plain(payload), indent=2, allow_nan=False) + "\n")
    os.replace(temporary, path)
    return path


def headline(payload: dict) -> None:
    """Print the study's headline figures as the last line, a JSON object."""
    print(json.dumps(_plain(payload), allow_nan=False))
