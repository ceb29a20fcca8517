"""A folder of finished runs, keyed by what made them, so an interrupted sweep resumes.

Every independent run of a study (a preshear, a shear point) is described by a ``spec``: a
JSON-serialisable dict of everything its result depends on (contact parameters, particle count,
seed, inertial number, ...), and by ``code``: a hash of the source code that computes it
(:func:`code_version`: the run function's module and the ``micro`` and ``homogenize`` packages),
so that a result is never reused after the code that made it changed. Its key is the first 16
hex digits of the SHA-256 of the canonical JSON of ``(kind, spec, code)``. A finished result is
written to ``<folder>/<kind>-<key>.h5`` under a temporary name and renamed (atomic on POSIX), so
a crash or an interrupt leaves complete files only, and a rerun reuses every run that finished.

Each file carries the SHA-256 of its data (:func:`checksum`, over every dataset's dtype, shape
and bytes and every attribute's canonical JSON). A file that cannot be read, whose spec or code
differs from the one asked for, or whose data no longer match their checksum (edited, truncated,
written by another version) is not used: :meth:`RunStore.load` warns with a
:class:`RunStoreWarning` that names the file and why, and the run is computed again.

Results are dicts of plain data: numpy arrays, nested dicts of arrays (one HDF5 group each),
and JSON-serialisable values (attributes).

:func:`run_all` maps a module-level function over specs through any ``concurrent.futures``
executor (a process pool, or a ``dask.distributed`` client's executor), saving each result as it
completes, with one progress bar (:func:`progress_bar`) over the runs of a study.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import io
import json
import os
import sys
import warnings
from concurrent.futures import Executor, as_completed
from importlib import metadata
from pathlib import Path
from typing import Callable

import h5py
import numpy as np
from tqdm import tqdm

from studies.common import plain

#: packages whose source is part of every run's code hash (the run function's module is added)
CODE_PACKAGES = ("micro", "homogenize")


class RunStoreWarning(UserWarning):
    """A stored run that is not used (unreadable, other spec or code, checksum mismatch); the
    message names the file. The run is computed again."""


def package_version() -> str:
    try:
        return metadata.version("cohesive-powder-toolkit")
    except metadata.PackageNotFoundError:
        return "0.1.0 (not installed)"


@functools.lru_cache(maxsize=None)
def _source_digest(module_file: str) -> str:
    root = Path(__file__).resolve().parent.parent
    files = sorted({Path(module_file).resolve()}
                   | {f.resolve() for package in CODE_PACKAGES for f in (root / package).rglob("*.py")})
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(root) if path.is_relative_to(root) else path.name).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def code_version(function: Callable) -> str:
    """A hash (16 hex digits) of the source that computes ``function``'s runs: its module's file
    and every ``.py`` file of :data:`CODE_PACKAGES`. Any edit there changes it."""
    return _source_digest(inspect.getsourcefile(function))


def _feed(digest, value) -> None:
    if isinstance(value, dict):
        for name in sorted(value):
            digest.update(f"<{name}>".encode())
            _feed(digest, value[name])
    elif isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        digest.update(f"{array.dtype.str}{array.shape}".encode())
        digest.update(array.tobytes())
    else:
        digest.update(json.dumps(plain(value), sort_keys=True, allow_nan=False).encode())


def checksum(result: dict) -> str:
    """SHA-256 (hex) of a result as stored: every array's dtype, shape and bytes, every other
    value's canonical JSON, names in sorted order."""
    digest = hashlib.sha256()
    _feed(digest, result)
    return digest.hexdigest()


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
    def key(kind: str, spec: dict, code: str = "") -> str:
        text = json.dumps([kind, spec, code], sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def path(self, kind: str, spec: dict, code: str = "") -> Path:
        return self.folder / f"{kind}-{self.key(kind, spec, code)}.h5"

    def load(self, kind: str, spec: dict, code: str = "") -> dict | None:
        """The stored result for ``(kind, spec, code)``, or None if there is none or the file
        cannot be trusted (then with a :class:`RunStoreWarning` naming the file)."""
        path = self.path(kind, spec, code)
        if not path.exists():
            return None
        try:
            with h5py.File(path, "r") as handle:
                stored = json.loads(handle.attrs["spec"])
                stored_code = str(handle.attrs.get("code", ""))
                stored_sum = str(handle.attrs.get("checksum", ""))
                result = _read(handle["result"])
        except (OSError, KeyError, ValueError, TypeError) as error:
            return self._distrust(path, f"cannot be read ({type(error).__name__}: {error})")
        if stored != json.loads(json.dumps(spec)):
            return self._distrust(path, f"holds a run of another spec ({stored})")
        if stored_code != code:
            return self._distrust(path, f"was computed by other code ({stored_code or 'unknown'}"
                                        f", now {code})")
        if stored_sum != checksum(result):
            return self._distrust(path, "its data do not match their checksum (edited or "
                                        "damaged)")
        return result

    @staticmethod
    def _distrust(path: Path, why: str) -> None:
        warnings.warn(RunStoreWarning(f"stored run {path} {why}: computing it again"),
                      stacklevel=3)
        return None

    def save(self, kind: str, spec: dict, result: dict, code: str = "") -> Path:
        path = self.path(kind, spec, code)
        temporary = path.with_suffix(".h5.tmp")
        with h5py.File(temporary, "w") as handle:
            handle.attrs["spec"] = json.dumps(spec, sort_keys=True)
            handle.attrs["kind"] = kind
            handle.attrs["code"] = code
            _write(handle.create_group("result"), result)
            handle.attrs["checksum"] = checksum(_read(handle["result"]))
        os.replace(temporary, path)
        return path


class _Lines(io.TextIOBase):
    """A stream for tqdm when stdout is no terminal: each refresh of the bar becomes one line,
    flushed at once (a log file shows progress while the study runs, not at its end)."""

    def write(self, text: str) -> int:
        line = text.replace("\r", "").strip()
        if line:
            sys.stdout.write(line + "\n")
            sys.stdout.flush()
        return len(text)


def progress_bar(total: int, description: str) -> tqdm:
    """One tqdm bar over ``total`` runs (completed/total, elapsed, ETA): redrawn in place on a
    terminal, one flushed line per completed run otherwise."""
    if sys.stdout.isatty():
        return tqdm(total=total, desc=description, unit="run", file=sys.stdout)
    return tqdm(total=total, desc=description, unit="run", file=_Lines(), mininterval=0,
                miniters=1, ascii=True, ncols=80)


def run_all(function: Callable[..., dict], kind: str, specs: list[dict], store: RunStore,
            executor: Executor, arguments: list[tuple] | None = None,
            progress: tqdm | None = None) -> list[dict]:
    """``[function(*arguments[k]) for k, spec in enumerate(specs)]`` (arguments default to
    ``(spec,)``), each result from ``store`` if it is there (keyed with
    ``code_version(function)``), else computed through ``executor`` and saved as soon as it
    completes; every result is returned as read back from its file, so a fresh and a resumed
    run give the same values (order kept). ``progress`` is a bar to advance by one per run
    (stored or computed); without one, none is shown."""
    code = code_version(function)
    arguments = arguments or [(spec,) for spec in specs]
    results: list[dict | None] = [store.load(kind, spec, code) for spec in specs]
    reused = sum(r is not None for r in results)
    store.reused += reused
    if progress is not None and reused:
        progress.update(reused)
    futures = {executor.submit(function, *arguments[k]): k for k in range(len(specs))
               if results[k] is None}
    for future in as_completed(futures):
        k = futures[future]
        store.save(kind, specs[k], future.result(), code)
        results[k] = store.load(kind, specs[k], code)
        store.computed += 1
        if progress is not None:
            progress.update(1)
    return results
