"""The one home of a study's plumbing: options, output folder, JSON, the run store, the
executor, the progress bar, and :class:`Runner`, which maps run functions over
:class:`RunSpec` s.

Command-line conventions (one-line errors, exit status 2 for a user error, option types that
check ranges before any work starts) are those of :mod:`micro.cli` (``docs/cli.md``).

**Options.** :func:`parser` gives a study ``--out`` (a writable folder, checked without
creating it), ``--quick`` and ``--debug``; :func:`add_run_options` adds ``--workers N`` and
``--scheduler ADDRESS`` and, for a study that stores its runs, ``--fresh``. :func:`by_mode` is
the one switch of a study's quick mode (``by_mode(options, default, quick)``).
:func:`output_folder` makes ``--out`` and deletes the files an earlier run of the study wrote.

**Runs.** An independent DEM or FEM run of a study is a module-level function of plain data
(so that it pickles to any executor's worker) described by a :class:`RunSpec`: its ``kind``
(``"preshear"``, ``"point"``, ...), the run function and a JSON-serialisable mapping of
everything its result depends on (contact parameters, particle count, seed, inertial
number, ...). A RunSpec is frozen and hashable (equal when kind, function and parameters are);
its :attr:`RunSpec.key` is its store key: the first 16 hex digits of the SHA-256 of the
canonical JSON of ``(kind, params, code)``, ``code`` the hash of the source that computes it
(:func:`code_version`: the run function's module and the ``micro`` and ``homogenize``
packages), so that a result is never reused after the code that made it changed.

**The run store** (:class:`RunStore`): a finished result is written to
``<folder>/<kind>-<key>.h5`` under a temporary name and renamed (atomic on POSIX), so a crash or
an interrupt leaves complete files only, and a rerun reuses every run that finished. Each file
carries the SHA-256 of its data (:func:`checksum`, over every dataset's dtype, shape and bytes
and every attribute's canonical JSON) and the seconds the run took in its worker. A file that
cannot be read, whose spec or code differs from the one asked for, or whose data no longer
match their checksum (edited, truncated, written by another version) is not used:
:meth:`RunStore.load` warns with a :class:`RunStoreWarning` that names the file and why, and
the run is computed again. Results are dicts of plain data: numpy arrays, nested dicts of
arrays (one HDF5 group each), and JSON-serialisable values (attributes).

**The executor** (:func:`executor_for`): a process pool whose workers end with the study's
process (:func:`exit_with_parent`), or with ``--scheduler`` the executor of a
``dask.distributed`` client.

**The runner** (:class:`Runner`) holds the store (optional), the executor and one progress bar
(:func:`progress_bar`) over all runs of a study; :meth:`Runner.map` maps the specs' run
functions through the executor: stored results reused, the rest submitted (most expensive
first when a ``cost`` is given), each saved as soon as it completes and returned as read back
from its file, so a fresh and a resumed study give the same values; order kept.

**JSON** (:func:`plain`, :func:`write_json`, :func:`headline`): numpy values as Python ones,
NaN as null and an infinity as the string ``"inf"`` / ``"-inf"``, so every file and the
headline are strict JSON.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import inspect
import io
import json
import math
import os
import re
import shutil
import signal
import sys
import threading
import time
import warnings
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")

import h5py  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from micro.cli import CommandParser, integer, one_line, writable_folder  # noqa: E402
from micro.validation import ParameterError  # noqa: E402

#: the most processes ``--workers`` may ask for
MAX_WORKERS = 256
#: seconds to wait for a dask scheduler to answer before ``--scheduler`` is a user error
SCHEDULER_TIMEOUT = 10.0
#: packages whose source is part of every run's code hash (the run function's module is added)
CODE_PACKAGES = ("micro", "homogenize")
_ADDRESS = re.compile(r"^(?:(tcp|tls|ucx|ws|wss)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


# ----------------------------------------------------------------------------- options
def parser(prog: str, description: str, default_out: str) -> CommandParser:
    """A :class:`micro.cli.CommandParser` named ``prog`` (the ``python -m`` command, with
    ``--debug``) with the common ``--out`` (a writable folder, checked without creating it) and
    ``--quick``."""
    result = CommandParser(prog, description)
    result.add_argument("--out", type=writable_folder, default=Path(default_out),
                        help="output folder")
    result.add_argument("--quick", action="store_true", help="a small, fast version")
    return result


def scheduler_address(text: str) -> str:
    """An argparse ``type``: a dask.distributed scheduler address, ``[tcp://]host:port``."""
    match = _ADDRESS.match(text.strip())
    if match is None or not 0 < int(match.group(3)) < 65536:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be a scheduler address [tcp://]host:port with a port "
            f"in [1, 65535], e.g. tcp://127.0.0.1:8786")
    return text.strip()


def add_run_options(arguments: argparse.ArgumentParser, *, store: bool = False) -> None:
    """``--workers N`` (process pool size) and ``--scheduler ADDRESS`` (dask.distributed); with
    ``store`` (a study that keeps its finished runs in ``OUT/runs``) also ``--fresh``."""
    arguments.add_argument("--workers", type=integer(1, MAX_WORKERS), default=2,
                           help="processes of the local pool")
    arguments.add_argument("--scheduler", type=scheduler_address, default=None,
                           help="address [tcp://]host:port of a dask.distributed scheduler to "
                                "run the DEM runs on (default: a local process pool)")
    if store:
        arguments.add_argument("--fresh", action="store_true",
                               help="delete the stored runs in OUT/runs first (no reuse)")


def by_mode(options, default, quick):
    """``quick`` when the study runs with ``--quick``, else ``default``: the one switch of a
    study's quick mode (a value, a mode name or a whole mode record)."""
    return quick if options.quick else default


def output_folder(path, owned: tuple[str, ...] = ()) -> Path:
    """Create the folder ``path`` and delete the files of an earlier run that match the glob
    patterns ``owned`` (the files this study writes), so that no file of an earlier run can be
    mistaken for one of this run; other files (and ``runs/``) are kept."""
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for pattern in owned:
            for stale in folder.glob(pattern):
                if stale.is_file():
                    stale.unlink()
    except OSError as error:
        raise ParameterError("--out", str(path), f"a writable folder ({one_line(error)})") from None
    return folder


# ----------------------------------------------------------------------------- JSON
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


# ----------------------------------------------------------------------------- code hash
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


# ----------------------------------------------------------------------------- run store
class RunStoreWarning(UserWarning):
    """A stored run that is not used (unreadable, other spec or code, checksum mismatch); the
    message names the file. The run is computed again."""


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
    """Finished runs in ``folder`` (created if missing), one file per ``(kind, spec, code)``."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)

    @staticmethod
    def key(kind: str, spec: dict, code: str = "") -> str:
        text = json.dumps([kind, spec, code], sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def path(self, kind: str, spec: dict, code: str = "") -> Path:
        return self.folder / f"{kind}-{self.key(kind, spec, code)}.h5"

    def load(self, kind: str, spec: dict, code: str = "") -> dict | None:
        """The stored result for ``(kind, spec, code)``, or None if there is none or the file
        cannot be trusted (then with a :class:`RunStoreWarning` naming the file)."""
        found = self._load(kind, spec, code)
        return None if found is None else found[0]

    def _load(self, kind: str, spec: dict, code: str = "") -> tuple[dict, float] | None:
        """(result, seconds the run took; NaN if not recorded) or None (as :meth:`load`)."""
        path = self.path(kind, spec, code)
        if not path.exists():
            return None
        try:
            with h5py.File(path, "r") as handle:
                stored = json.loads(handle.attrs["spec"])
                stored_code = str(handle.attrs.get("code", ""))
                stored_sum = str(handle.attrs.get("checksum", ""))
                seconds = float(handle.attrs.get("seconds", math.nan))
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
        return result, seconds

    @staticmethod
    def _distrust(path: Path, why: str) -> None:
        warnings.warn(RunStoreWarning(f"stored run {path} {why}: computing it again"),
                      stacklevel=4)
        return None

    def save(self, kind: str, spec: dict, result: dict, code: str = "",
             seconds: float | None = None) -> Path:
        """Write ``result`` (with the ``seconds`` its run took, if given) atomically."""
        path = self.path(kind, spec, code)
        temporary = path.with_suffix(".h5.tmp")
        with h5py.File(temporary, "w") as handle:
            handle.attrs["spec"] = json.dumps(spec, sort_keys=True)
            handle.attrs["kind"] = kind
            handle.attrs["code"] = code
            if seconds is not None:
                handle.attrs["seconds"] = float(seconds)
            _write(handle.create_group("result"), result)
            handle.attrs["checksum"] = checksum(_read(handle["result"]))
        os.replace(temporary, path)
        return path


# ----------------------------------------------------------------------------- run specs
@dataclass(frozen=True, init=False)
class RunSpec:
    """One independent run: ``kind`` (a word: the store file's prefix), ``run`` (a module-level
    function returning a dict of plain data) and ``params`` (a JSON-serialisable mapping of
    everything its result depends on). Frozen and hashable; two specs are equal when their
    kind, function and parameters (as canonical JSON, key order ignored) are."""

    kind: str
    run: Callable[..., dict]
    text: str   # the canonical JSON of the parameters (sorted keys)

    def __init__(self, kind: str, run: Callable[..., dict], params: Mapping):
        if not isinstance(kind, str) or not re.fullmatch(r"[A-Za-z0-9_.+]+", kind):
            raise ValueError(f"RunSpec kind = {kind!r} is not allowed: kind must be a word of "
                             f"letters, digits, '_', '.', '+' (the prefix of its file)")
        if not callable(run):
            raise TypeError(f"RunSpec {kind!r}: run = {run!r} is not a function")
        try:
            text = json.dumps(dict(params), sort_keys=True, separators=(",", ":"))
        except (TypeError, ValueError) as error:
            raise TypeError(f"RunSpec {kind!r}: params must be a JSON-serialisable mapping "
                            f"({error})") from None
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "run", run)
        object.__setattr__(self, "text", text)

    @property
    def params(self) -> dict:
        """The parameters as plain data (a fresh dict: JSON-read, so tuples are lists)."""
        return json.loads(self.text)

    @property
    def code(self) -> str:
        """:func:`code_version` of the run function."""
        return code_version(self.run)

    @property
    def key(self) -> str:
        """The store key: :meth:`RunStore.key` of (kind, params, code)."""
        return RunStore.key(self.kind, self.params, self.code)

    def __repr__(self) -> str:
        module = getattr(self.run, "__module__", "?")
        name = f"{module}.{getattr(self.run, '__qualname__', self.run)}"
        return f"RunSpec({self.kind!r}, {name}, {self.text})"


def _timed(function: Callable[..., dict], *arguments) -> tuple[dict, float]:
    """``(function(*arguments), seconds)``: what a worker runs for :meth:`Runner.map`."""
    start = time.perf_counter()
    result = function(*arguments)
    return result, time.perf_counter() - start


# ----------------------------------------------------------------------------- executor
def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def exit_with_parent(parent: int) -> None:
    """Process-pool initializer: the worker ends when its parent process ``parent`` does, so
    that killing a study (even with SIGKILL) leaves no worker behind. On Linux the kernel sends
    the worker SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon
    thread also polls the parent id once a second (it runs whenever the worker holds no GIL-bound
    kernel call)."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)   # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:          # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


@contextmanager
def executor_for(scheduler: str | None = None, workers: int = 2):
    """A ``concurrent.futures`` executor for a study's independent runs: a process pool of
    ``workers`` processes (which exit when this process dies, :func:`exit_with_parent`), or with
    ``scheduler`` (an address such as ``tcp://host:8786``) the executor of a
    ``dask.distributed`` client connected to that cluster (the workers need this package
    installed; see docs/sweeps.md). A scheduler that does not answer within
    ``SCHEDULER_TIMEOUT`` seconds is a :class:`ParameterError` naming ``--scheduler``."""
    if scheduler:
        from distributed import Client
        try:
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as error:
            raise ParameterError("--scheduler", scheduler,
                                 f"the address of a running dask.distributed scheduler (none "
                                 f"answered within {SCHEDULER_TIMEOUT:g} s: {one_line(error)})"
                                 ) from None
        try:
            yield client.get_executor()
        finally:
            client.close()
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=exit_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            yield pool


# ----------------------------------------------------------------------------- progress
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


# ----------------------------------------------------------------------------- runner
class Runner:
    """A study's runs: the store, the executor and one progress bar.

    ``store``: a :class:`RunStore`, or a folder (made when the runner is entered; emptied
    first with ``fresh``), or None (nothing stored, every run computed). ``executor``: any
    ``concurrent.futures`` executor to use (not shut down here); without one, entering the
    runner starts :func:`executor_for` ``(scheduler, workers)`` and leaving it shuts that
    down. ``progress``: the description of the progress bar over all runs of the study (None:
    no bar). Use it as a context manager::

        with Runner.from_options(options, store=options.out / "runs") as runner:
            results = runner.map([RunSpec("square", square, {"x": x}) for x in range(4)])

    ``computed`` and ``reused`` count the runs computed in this process and taken from the
    store.
    """

    def __init__(self, *, store: RunStore | str | Path | None = None,
                 executor: Executor | None = None, workers: int = 2,
                 scheduler: str | None = None, fresh: bool = False,
                 progress: str | None = None):
        self._store_folder = None if store is None or isinstance(store, RunStore) else Path(store)
        self.store = store if isinstance(store, RunStore) else None
        self.executor = executor
        self.workers, self.scheduler, self.fresh = workers, scheduler, fresh
        self.description = progress
        self.bar: tqdm | None = None
        self.computed = 0
        self.reused = 0
        self._seconds: dict[RunSpec, float] = {}
        self._stack: ExitStack | None = None

    @classmethod
    def from_options(cls, options, *, store=None, progress: str | None = "runs") -> "Runner":
        """A runner of the parsed common options (``--workers``, ``--scheduler``, ``--fresh``
        where the study has it); ``store`` as in the constructor."""
        return cls(store=store, workers=options.workers, scheduler=options.scheduler,
                   fresh=getattr(options, "fresh", False), progress=progress)

    # -- context
    def __enter__(self) -> "Runner":
        stack = ExitStack()
        try:
            if self.executor is None:
                self.executor = stack.enter_context(executor_for(self.scheduler, self.workers))
                stack.callback(setattr, self, "executor", None)
            if self._store_folder is not None and self.store is None:
                self.store = RunStore(self._open_store(self._store_folder, self.fresh))
                self.fresh = False              # emptied once, not on a second entry
                stack.callback(setattr, self, "store", None)
        except BaseException:
            stack.close()
            raise
        self._stack = stack
        return self

    def __exit__(self, *exc) -> bool:
        stack, self._stack = self._stack, None
        try:
            if self.bar is not None:
                self.bar.close()
        finally:
            self.bar = None
            if stack is not None:
                stack.close()               # the executor this runner started, shut down
        return False

    @staticmethod
    def _open_store(folder: Path, fresh: bool) -> Path:
        if fresh and folder.exists():
            try:
                shutil.rmtree(folder)
            except OSError as error:
                raise ParameterError("--fresh", str(folder),
                                     f"a folder of runs that can be deleted ({one_line(error)})"
                                     ) from None
        return output_folder(folder)

    # -- progress
    def expect(self, runs: int) -> None:
        """Announce ``runs`` more runs to come (counted from the runs done so far): the bar's
        total, so that its ETA means the whole study, not one :meth:`map`; a map over more
        runs than announced raises the total."""
        if self.description is None:
            return
        if self.bar is None:
            self.bar = progress_bar(runs, self.description)
        elif self.bar.n + runs > self.bar.total:
            self.bar.total = self.bar.n + runs
            self.bar.refresh()

    def skip(self, runs: int) -> None:
        """Advance the bar over ``runs`` announced runs that will not run (e.g. the shear points
        of a failed preshear)."""
        self._advance(runs)

    def _advance(self, runs: int) -> None:
        if self.bar is not None and runs:
            self.bar.update(runs)

    # -- running
    def seconds(self, spec: RunSpec) -> float:
        """The seconds ``spec``'s run took in its worker (from its file when it was reused;
        NaN when unknown: not run by :meth:`map`, or a file that did not record it)."""
        return self._seconds.get(spec, math.nan)

    def map(self, specs: Iterable[RunSpec], arguments: Sequence[tuple] | None = None, *,
            cost: Callable[[RunSpec], float] | None = None,
            prepare: Callable[[], None] | None = None) -> list[dict]:
        """``[spec.run(*arguments[k]) for k, spec in enumerate(specs)]`` (arguments default to
        ``(spec.params,)``), in the order of ``specs``: each result from the store if it is
        there (keyed by :attr:`RunSpec.key`), else computed through the executor and saved as
        soon as it completes, and returned as read back from its file (without a store: as
        returned). The runs to compute are submitted most expensive first when ``cost`` (of a
        spec) is given, else in order; ``prepare()`` is called here first if any run is to be
        computed (e.g. to compile a kernel once for every worker). An error of a run is raised
        here once the runs already running have finished (and been saved); the runs not yet
        started are cancelled."""
        specs = list(specs)
        if any(not isinstance(spec, RunSpec) for spec in specs):
            raise TypeError("Runner.map takes RunSpec objects")
        if arguments is None:
            arguments = [(spec.params,) for spec in specs]
        elif len(arguments) != len(specs):
            raise ValueError(f"Runner.map: {len(arguments)} argument tuples for {len(specs)} "
                             f"specs")
        if self.executor is None:
            raise RuntimeError("Runner.map needs an executor: enter the runner (with ...) or "
                               "give it one")
        if not specs:
            return []
        codes = [spec.code for spec in specs]
        self.expect(len(specs))
        results: list[dict | None] = [None] * len(specs)
        if self.store is not None:
            for k, spec in enumerate(specs):
                found = self.store._load(spec.kind, spec.params, codes[k])
                if found is not None:
                    results[k], self._seconds[spec] = found
        reused = sum(result is not None for result in results)
        self.reused += reused
        self._advance(reused)
        todo = [k for k in range(len(specs)) if results[k] is None]
        if todo and prepare is not None:
            prepare()
        if cost is not None:
            todo.sort(key=lambda k: -cost(specs[k]))      # stable: equal costs keep order
        futures, error = {}, None
        try:
            for k in todo:
                futures[self.executor.submit(_timed, specs[k].run, *arguments[k])] = k
            for future in as_completed(futures):
                if future.cancelled():
                    continue
                if future.exception() is not None:
                    if error is None:           # the first error: start nothing more
                        error = future.exception()
                        for other in futures:
                            other.cancel()
                    continue
                k = futures[future]
                result, seconds = future.result()
                spec = specs[k]
                if self.store is not None:
                    self.store.save(spec.kind, spec.params, result, codes[k], seconds)
                    result = self.store.load(spec.kind, spec.params, codes[k])
                results[k] = result
                self._seconds[spec] = seconds
                self.computed += 1
                self._advance(1)
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        if error is not None:
            raise error
        return results
