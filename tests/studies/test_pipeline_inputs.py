"""A careless user of the main command: every bad option or input file ends in one line on
stderr that names the option or the file, its value and the allowed range, exit status 2, and
nothing written in ``--out`` (docs/cli.md). The checks run before any DEM work."""

import os
import re
import subprocess
import sys

import pytest

from micro.cli import run
from studies.pipeline import report
from studies.pipeline.cli import _arguments, _fit, main

PROG = "python -m studies.pipeline"
HEADER = "preload [nN],pull_off [nN]\n"
GOOD_ROWS = "".join(f"{10.0 * k},{5.0 + 2.0 * k}\n" for k in range(1, 9))


def _csv(tmp_path, text, name="data.csv", mode="w"):
    path = tmp_path / name
    if mode == "wb":
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return str(path)


CASES = {
    "workers 0": (lambda t: ["--workers", "0"], ["--workers", "0", "[1, 256]"]),
    "workers text": (lambda t: ["--workers", "two"], ["--workers", "'two'", "integer"]),
    "negative mu": (lambda t: ["--mu", "-0.5"], ["--mu", "-0.5", "[0, 10]"]),
    "particles 0": (lambda t: ["--particles", "0"], ["--particles", "0", "[16, 20000]"]),
    "negative seed": (lambda t: ["--seed", "-1"], ["--seed", "-1"]),
    "k1 not finite": (lambda t: ["--k1", "nan"], ["--k1", "nan", "N/m"]),
    "k2 below k1": (lambda t: ["--k1", "2e8", "--k2", "1e8"], ["--k2", "1e+08", "> --k1"]),
    "bad scheduler": (lambda t: ["--scheduler", "not an address"],
                      ["--scheduler", "host:port"]),
    "missing afm file": (lambda t: ["--afm", str(t / "nope.csv")], ["--afm", "nope.csv",
                                                                    "does not exist"]),
    "afm is a folder": (lambda t: ["--afm", str(t)], ["--afm", "not a file"]),
    "out under a file": (lambda t: ["--out", _csv(t, "x", "plain.txt") + "/out"],
                         ["--out", "plain.txt", "not a folder"]),
    "duplicated column": (lambda t: ["--afm", _csv(t, "preload [nN],pull_off [nN],"
                                                      "pull_off [nN]\n1,2,3\n")],
                          ["data.csv", "pull_off"]),
    "binary file": (lambda t: ["--afm", _csv(t, b"\x89PNG\r\n\x1a\n\xff\xfe\x00", mode="wb")],
                    ["data.csv"]),
    "huge value": (lambda t: ["--afm", _csv(t, HEADER + "10,1e300\n" + GOOD_ROWS)],
                   ["data.csv", "pull_off", "1 N"]),
    "not a number": (lambda t: ["--afm", _csv(t, HEADER + "10,five\n" + GOOD_ROWS)],
                     ["data.csv", "line 2", "pull_off", "'five'"]),
    "no unit": (lambda t: ["--afm", _csv(t, "preload,pull_off\n1,2\n")], ["data.csv",
                                                                          "name [unit]"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_gives_one_line_exit_2_and_writes_nothing(tmp_path, capsys, case):
    make, expected = CASES[case]
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    argv = make(inputs)
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    status = run(main, PROG, ["--quick"] + argv)
    captured = capsys.readouterr()
    message = captured.err.strip()
    assert status == 2, captured
    assert len(message.splitlines()) == 1, message
    assert message.startswith(f"{PROG}: error:")
    assert "Traceback" not in message and "np.float64" not in message
    for text in expected:
        assert text in message, (text, message)
    assert not (tmp_path / "out").exists()
    assert captured.out == ""


def test_the_command_line_gives_the_same_one_line(tmp_path):
    """The real ``python -m`` process: status 2, one line, no traceback, nothing written."""
    done = subprocess.run([sys.executable, "-m", "studies.pipeline", "--quick", "--workers", "0",
                           "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=120, env=dict(os.environ, MPLBACKEND="Agg"))
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"{PROG}: error: argument --workers: 0 is not allowed: must be an integer in [1, 256] "
        f"(see {PROG} --help)"]
    assert not (tmp_path / "out").exists()


def test_an_unreachable_scheduler_is_a_user_error(tmp_path, capsys):
    status = run(main, PROG, ["--quick", "--scheduler", "tcp://127.0.0.1:9",
                              "--out", str(tmp_path / "out")])
    message = capsys.readouterr().err.strip()
    assert status == 2 and len(message.splitlines()) == 1
    assert "--scheduler = 'tcp://127.0.0.1:9'" in message and "dask.distributed" in message
    assert not (tmp_path / "out").exists()


def test_implausible_data_are_fitted_and_named_in_the_report(tmp_path, capsys):
    """A header in nN over values written in N (5e-18 N pull-offs): the fit runs (the pull-off
    slope is dimensionless, so it fits at any scale), the warning reaches stderr and the
    report's Outcome section."""
    rows = "".join(f"{1e-8 * k:.3g},{5e-9 + 2e-10 * k:.3g}\n" for k in range(1, 9))
    options = _arguments(["--quick", "--afm", _csv(tmp_path, HEADER + rows)])
    _, _, fit, notes = _fit(options)
    assert fit.f0 < 1e-15                       # fitted, in the units the file claims
    assert notes and all("data.csv" in note and "pull_off" in note for note in notes[:1])
    assert any("below 1e-12 N" in note for note in notes)
    err = capsys.readouterr().err
    assert all(note in err for note in notes)
    section = "\n".join(report._outcome({"failures": [], "data_warnings": notes}))
    assert "Warnings on the input data" in section and notes[0] in section
    _, _, _, clean = _fit(_arguments(["--quick"]))            # the shipped sample: none
    assert clean == []


def test_help_names_the_command_and_every_default(capsys):
    assert run(main, PROG, ["--help"]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"usage: {PROG}")
    entries = {" ".join(e.split()).split(" ")[0]: " ".join(e.split())
               for e in re.split(r"\n  (?=-)", text.split("options:")[1])}
    for option, default in (("--workers", "2"), ("--mu", "0.5"), ("--k1", "1e+08"),
                            ("--out", "results/pipeline"), ("--seed", "1")):
        assert f"(default: {default}" in entries[option], entries[option]
    for option in ("--afm", "--particles", "--scheduler"):     # None defaults are explained
        assert "default:" in entries[option] and "None" not in entries[option]


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux /proc (a folder no "
                                                           "one may write, not even root)")
def test_a_folder_that_cannot_be_written_is_named(capsys):
    status = run(main, PROG, ["--quick", "--out", "/proc/cohesive_out"])
    message = capsys.readouterr().err.strip()
    assert status == 2 and len(message.splitlines()) == 1
    assert "--out" in message and "'/proc' is not writable" in message
    assert not os.path.exists("/proc/cohesive_out")
