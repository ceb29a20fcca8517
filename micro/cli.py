"""Command-line plumbing shared by every tool of the project (``python -m studies.*``,
``micro.bench``, ``micro.afm.bench``, ``macro.verify``): one-line errors and exit codes.

The rules (``docs/cli.md``):

* Exit status 0: the command ran, whatever the physics said (a rejected yield locus or a failed
  continuum check is a result, written to the report). 2: a user error - a bad option, a bad
  input file - reported as **one line** on stderr that names the option or the file, the value
  and the allowed range, before any work starts or any file is written. 1: a bug (traceback).
* A user error is an :class:`micro.validation.InputError` (``ParameterError``,
  ``AFMDataError``, ...) or an ``argparse`` error; ``--debug`` shows its traceback instead.
* Options are checked by the type functions below as argparse parses them, so a bad value never
  reaches the physics: ``integer(1, 64)`` for ``--workers``, ``real(0)`` for ``--mu``,
  ``writable_folder`` for ``--out`` (writable, checked without creating anything).
* ``--help`` names the ``python -m`` command as ``prog`` and prints every option's default.

This module imports only the standard library and :mod:`micro.validation`, so every layer may use
it without importing the engine.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
import traceback
from pathlib import Path
from typing import Callable

from micro.validation import InputError

EXIT_OK, EXIT_BUG, EXIT_USAGE = 0, 1, 2


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help that ends every option with its default, unless the help text already says it or
    there is none to say (``None``, a flag's ``False``)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" in text or action.default is None or action.default is False
                or action.default == argparse.SUPPRESS or action.option_strings == []):
            return text
        if isinstance(action.default, float):
            return text + " (default: %(default)g)"
        return text + " (default: %(default)s)"


class CommandParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (``prog: error: ...``, exit status 2) and
    that has ``--debug`` (tracebacks instead of one-line errors)."""

    def __init__(self, prog: str, description: str, **keywords):
        super().__init__(prog=prog, description=description, formatter_class=HelpFormatter,
                         **keywords)
        self.add_argument("--debug", action="store_true",
                          help="show the traceback of an error instead of its one-line message")

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {one_line(message)} (see {self.prog} "
                              f"--help)\n")


def one_line(message) -> str:
    """``message`` (any object) as a single line: newlines and runs of blanks become one blank."""
    return re.sub(r"\s+", " ", str(message)).strip()


def _number(value) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def _range_text(low, high, low_open=False, high_open=False) -> str:
    if high is None:
        return f"{'>' if low_open else '>='} {_number(low)}"
    if low is None:
        return f"{'<' if high_open else '<='} {_number(high)}"
    return (f"in {'(' if low_open else '['}{_number(low)}, {_number(high)}"
            f"{')' if high_open else ']'}")


def integer(low: int | None = None, high: int | None = None) -> Callable[[str], int]:
    """An argparse ``type``: an integer in ``[low, high]`` (either end may be None)."""

    def parse(text: str) -> int:
        allowed = f"an integer {_range_text(low, high)}" if (low, high) != (None, None) else \
            "an integer"
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be {allowed}") from None
        if (low is not None and value < low) or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{value} is not allowed: must be {allowed}")
        return value

    return parse


def real(low: float | None = None, high: float | None = None, *, low_open: bool = False,
         high_open: bool = False, unit: str = "") -> Callable[[str], float]:
    """An argparse ``type``: a finite real number in the given range (ends open or closed);
    ``unit`` is named in the message."""
    suffix = f" {unit}" if unit else ""

    def parse(text: str) -> float:
        limits = _range_text(low, high, low_open, high_open) if (low, high) != (None, None) \
            else ""
        allowed = f"a finite number {limits}".rstrip() + suffix
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be {allowed}") from None
        bad = (not math.isfinite(value)
               or (low is not None and (value <= low if low_open else value < low))
               or (high is not None and (value >= high if high_open else value > high)))
        if bad:
            raise argparse.ArgumentTypeError(f"{text} is not allowed: must be {allowed}")
        return value

    return parse


def input_file(text: str) -> Path:
    """An argparse ``type``: an existing, readable regular file."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text!r} does not exist: must be a readable file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} is not a file: must be a readable file")
    if not os.access(path, os.R_OK):
        raise argparse.ArgumentTypeError(f"{text!r} is not readable: must be a readable file")
    return path


def writable_folder(text: str) -> Path:
    """An argparse ``type``: a folder that is, or can be made, writable - checked without
    creating it (the nearest existing ancestor must be a writable folder), so that a bad
    ``--out`` leaves nothing behind."""
    path = Path(text)
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: {str(probe)!r} is a file, not a folder; must be a writable "
            f"folder")
    if not os.access(probe, os.W_OK | os.X_OK) or _read_only_mount(probe) or \
            not _can_create_in(probe):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: {str(probe)!r} is not writable; must be a writable folder")
    return path


def _can_create_in(folder: Path) -> bool:
    """True if a file can be created (and is at once removed) in ``folder``: the only test
    that also holds for root, special file systems and ACLs."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _read_only_mount(folder: Path) -> bool:
    """True if ``folder`` lies on a read-only file system (``os.access`` says yes to root)."""
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except (AttributeError, OSError):
        return False


def run(main: Callable[[list[str]], object], prog: str, argv: list[str] | None = None) -> int:
    """Run ``main(argv)`` as a command and return its exit status: 0 when it returns, 2 with a
    one-line message on stderr for an :class:`InputError` (or the traceback with ``--debug``),
    1 with the traceback for anything else (a bug), 130 on Ctrl-C; argparse's own exits (``--help``,
    a bad option) return their status, so that a test can call ``run`` in-process."""
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        main(argv)
    except SystemExit as exit_:
        return exit_.code if isinstance(exit_.code, int) else EXIT_BUG
    except InputError as error:
        if debug:
            traceback.print_exc()
        else:
            print(f"{prog}: error: {one_line(error)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    return EXIT_OK
