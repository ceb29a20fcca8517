"""Shared plumbing of the study scripts: output folder, JSON and HDF5 writing, figures."""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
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


def add_executor_options(arguments: argparse.ArgumentParser) -> None:
    """``--workers N`` (process pool size) and ``--scheduler ADDRESS`` (dask.distributed)."""
    arguments.add_argument("--workers", type=int, default=2,
                           help="processes of the local pool (default: %(default)s)")
    arguments.add_argument("--scheduler", default=None,
                           help="address of a dask.distributed scheduler to run the DEM runs on")


def output_folder(path) -> Path:
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def plain(value):
    """``value`` with numpy arrays and scalars as lists and Python numbers (for JSON); NaN
    becomes None and an infinity the string "inf" / "-inf"."""
    if isinstance(value, dict):
        return {key: plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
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
    temporary.write_text(json.dumps(plain(payload), indent=2, allow_nan=False) + "\n")
    os.replace(temporary, path)
    return path


def headline(payload: dict) -> None:
    """Print the study's headline figures as the last line, a JSON object."""
    print(json.dumps(plain(payload), allow_nan=False))


@contextmanager
def executor_for(scheduler: str | None = None, workers: int = 2):
    """A ``concurrent.futures`` executor for a study's independent runs: a process pool of
    ``workers`` processes, or with ``scheduler`` (an address such as ``tcp://host:8786``) the
    executor of a ``dask.distributed`` client connected to that cluster (the workers need this
    package installed; see the README's section on sweeps)."""
    if scheduler:
        from distributed import Client
        client = Client(scheduler)
        try:
            yield client.get_executor()
        finally:
            client.close()
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            yield pool
