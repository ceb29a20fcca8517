"""Shared plumbing of the study scripts: options, output folder, JSON writing, executors.

Command-line conventions (one-line errors, exit status 2 for a user error, option types that
check ranges before any work starts) are those of :mod:`micro.cli` (``docs/cli.md``).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from micro.cli import CommandParser, integer, one_line, writable_folder  # noqa: E402
from micro.validation import ParameterError  # noqa: E402

#: the most processes ``--workers`` may ask for
MAX_WORKERS = 256
#: seconds to wait for a dask scheduler to answer before ``--scheduler`` is a user error
SCHEDULER_TIMEOUT = 10.0
_ADDRESS = re.compile(r"^(?:(tcp|tls|ucx|ws|wss)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


def parser(prog: str, description: str, default_out: str) -> CommandParser:
    """A :class:`micro.cli.CommandParser` named ``prog`` (the ``python -m`` command) with the
    common ``--out`` (a writable folder, checked without creating it) and ``--quick``."""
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


def add_executor_options(arguments: argparse.ArgumentParser) -> None:
    """``--workers N`` (process pool size) and ``--scheduler ADDRESS`` (dask.distributed)."""
    arguments.add_argument("--workers", type=integer(1, MAX_WORKERS), default=2,
                           help="processes of the local pool")
    arguments.add_argument("--scheduler", type=scheduler_address, default=None,
                           help="address [tcp://]host:port of a dask.distributed scheduler to "
                                "run the DEM runs on (default: a local process pool)")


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
    installed; see the README's section on sweeps). A scheduler that does not answer within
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
