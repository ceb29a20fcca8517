"""A folder of finished runs, keyed by what made them, so an interrupted sweep resumes.

Every independent run of a study (a preshear, a shear point) is described by a ``spec``: a
JSON-serialisable dict of everything its result depends on (contact parameters, particle count,
seed, inertial number, ...; plus the package version). Its key is the first 16 hex digits of
the SHA-256 of the canonical JSON of ``(kind, spec)``. A finished result is written to
``<folder>/<kind>-<key>.h5`` under a temporary name and renamed (atomic on POSIX), so a crash
or an interrupt leaves complete files only, and a rerun reuses every run that finished.

Results are dicts of plain data: numpy arrays, nested dicts of arrays (one HDF5 group each),
and JSON-serialisable values (attributes). A file whose spec differs from the one asked for
(a key collision), or that cannot be read, is a clear error naming the file.

:func:`run_all` maps a module-level function over specs through any ``concurrent.futures``
executor (a process pool, or a ``dask.distributed`` client's executor), saving each result as it
completes.
"""

from __future__ import annotations

import hashlib
import json
import os
from concurrent.futures import Executor, as_completed
from importlib import metadata
from pathlib import Path
from typing import Callable

import h5py
import numpy as np

from micro.validation import ParameterError
from studies.common import plain


def package_version() -> str:
    try:
        return metadata.version("cohesive-powder-toolkit")
    except metadata.PackageNotFoundError:
        return "0.1.0 (not installed)"


def _write(group, result: dict) -> None:
    for name, value in result.items():
        if isinstance(value, dict):
            _write(group.create_group(name), value)
        elif isinstance(value, np.ndarray):
            group.create_dataset(name, data=value)
        elif isinstance(value, str):   # may exceed HDF5's 64 kB attribute limit (scene JSON)
            group.create_dataset(name, data=value, dtype=h5py.string_dtype())
        else:
            group.attrs[name] = json.dumps(plain(value), allow_nan=False)


def _read(group) -> dict:
    out = {name: json.loads(value) for name, value in group.attrs.items()}
    for name, item in group.items():
        if isinstance(item, h5py.Group):
            out[name] = _read(item)
        elif item.dtype.kind == "O":
            out[name] = item.asstr()[()]
        else:
            out[name] = np.array(item)
    return out


class RunStore:
    """Finished runs in ``folder`` (created if missing); ``reused`` and ``computed`` count the
    runs taken from the folder and the runs computed in this process."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.reused = 0
        self.computed = 0

    @staticmethod
    def key(kind: str, spec: dict) -> str:
        text = json.dumps([kind, spec], sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def path(self, kind: str, spec: dict) -> Path:
        return self.folder / f"{kind}-{self.key(kind, spec)}.h5"

    def load(self, kind: str, spec: dict) -> dict | None:
        """The stored result for ``(kind, spec)``, or None if there is none."""
        path = self.path(kind, spec)
        if not path.exists():
            return None
        try:
            with h5py.File(path, "r") as handle:
                stored = json.loads(handle.attrs["spec"])
                result = _read(handle["result"])
        except (OSError, KeyError, ValueError) as error:
            raise ParameterError("run file", str(path),
                                 f"a readable run file ({error}); delete it to recompute") from None
        if stored != json.loads(json.dumps(spec)):
            raise ParameterError("run file", str(path),
                                 f"a run of the spec asked for, not {stored}")
        return result

    def save(self, kind: str, spec: dict, result: dict) -> Path:
        path = self.path(kind, spec)
        temporary = path.with_suffix(".h5.tmp")
        with h5py.File(temporary, "w") as handle:
            handle.attrs["spec"] = json.dumps(spec, sort_keys=True)
            handle.attrs["kind"] = kind
            _write(handle.create_group("result"), result)
        os.replace(temporary, path)
        return path


def run_all(function: Callable[..., dict], kind: str, specs: list[dict], store: RunStore,
            executor: Executor, arguments: list[tuple] | None = None,
            progress: Callable[[str], None] = print) -> list[dict]:
    """``[function(*arguments[k]) for k, spec in enumerate(specs)]`` (arguments default to
    ``(spec,)``), each result from ``store`` if it is there, else computed through
    ``executor`` and saved as soon as it completes; every result is returned as read back from
    its file, so a fresh and a resumed run give the same values (order kept)."""
    arguments = arguments or [(spec,) for spec in specs]
    results: list[dict | None] = [store.load(kind, spec) for spec in specs]
    store.reused += sum(r is not None for r in results)
    futures = {executor.submit(function, *arguments[k]): k for k in range(len(specs))
               if results[k] is None}
    for future in as_completed(futures):
        k = futures[future]
        store.save(kind, specs[k], future.result())
        results[k] = store.load(kind, specs[k])
        store.computed += 1
        progress(f"{kind} {k + 1}/{len(specs)} done")
    return results
