"""Every command line of the project reports a user error as one line on stderr, with exit
status 2, before any work starts or any file is written (``docs/cli.md``).

The errors are raised while parsing (or while reading an input file, before the output folder
is made), so these tests run no DEM and no FEM: each takes milliseconds.
"""

import argparse
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from micro.cli import run
from micro.validation import ParameterError

ROOT = Path(__file__).resolve().parents[2]

#: every command: module -> whether it has --out
COMMANDS = {
    "studies.accuracy_cost": True, "studies.afm_fit": True, "studies.calibration": True,
    "studies.cohesion_vs_adhesion": True, "studies.contact_law": True,
    "studies.cross_scale": True,
    "studies.effect_cost": True, "studies.fields": True, "studies.macro_check": True,
    "studies.shear_band": True, "studies.shear_porosity": True, "studies.yield_locus": True,
    "studies.regime": True,
    "micro.bench": False, "micro.peer_physics": False, "micro.afm.bench": False, "micro.afm.sample": False,
    "macro.verify": True,
}
PARAMETERS = ["--c", "10", "--phi", "30", "--sigma", "50"]   # macro_check's parameter mode

# (module, argv, texts the one-line message must hold); "{tmp}" is the test's tmp_path
CASES = [
    # studies.afm_fit
    ("studies.afm_fit", ["--k1", "-1"],
     ["argument --k1: -1 is not allowed", "in (0, 1e+12] N/m"]),
    ("studies.afm_fit", ["--k2", "5e7"],
     ["argument --k2: 5e+07 is not allowed: must be > --k1 = 1e+08 N/m"]),
    ("studies.afm_fit", ["--data", "{tmp}/missing.csv"],
     ["argument --data:", "missing.csv", "does not exist"]),
    ("studies.afm_fit", ["--data", "{tmp}/bad.csv"], ["bad.csv", "header column 1"]),
    ("studies.afm_fit", ["--phi-f", "0.1"], ["--phi-f and --a12", "give both"]),
    ("studies.afm_fit", ["--phi-f", "2", "--a12", "1e-6"],
     ["argument --phi-f: 2 is not allowed", "in (0, 1]"]),
    ("studies.afm_fit", ["--sigma", "0"], ["argument --sigma: 0 is not allowed", "Pa"]),
    # studies.calibration
    ("studies.calibration", ["--target-phi", "90"],
     ["argument --target-phi: 90 is not allowed", "in (0, 90) deg"]),
    ("studies.calibration", ["--budget", "0"],
     ["argument --budget: 0 is not allowed", "an integer in [1, 100]"]),
    ("studies.calibration", ["--kc", "-1"], ["argument --kc: -1 is not allowed", "N/m"]),
    ("studies.calibration", ["--particles", "8"], ["argument --particles: 8 is not allowed"]),
    ("studies.calibration", ["--preparations", "0"],
     ["argument --preparations: 0 is not allowed"]),
    ("studies.calibration", ["--kappa-s", "1"], ["argument --kappa-s: 1 is not allowed"]),
    ("studies.calibration", ["--mu-start", "-0.5"],
     ["argument --mu-start: -0.5 is not allowed", "in [0.05, 1.5]"]),
    ("studies.calibration", ["--workers", "0"],
     ["argument --workers: 0 is not allowed", "an integer in [1, 256]"]),
    # studies.cross_scale
    ("studies.cross_scale", ["--law", "tresca"],
     ["argument --law: 'tresca' is not allowed", "hooke, kc2e8, kc8e8"]),
    ("studies.cross_scale", ["--perturb-cohesion", "0"],
     ["argument --perturb-cohesion: 0 is not allowed"]),
    ("studies.cross_scale", ["--fem-ny", "5"], ["argument --fem-ny: 5 is not allowed",
                                                "must be even"]),
    ("studies.cross_scale", ["--boxes", "1"], ["argument --boxes: 1 is not allowed"]),
    ("studies.cross_scale", ["--jenike-cells", "1"],
     ["argument --jenike-cells: 1 is not allowed", "0 or >= 2"]),
    ("studies.cross_scale", ["--jenike-particles", "50"],
     ["argument --jenike-particles: 50 is not allowed"]),
    ("studies.cross_scale", ["--jenike-preshear", "0"],
     ["argument --jenike-preshear: 0 is not allowed", "in (0, 200]"]),
    ("studies.cross_scale", ["--max-strain", "0.1"],
     ["argument --max-strain: 0.1 is not allowed", "in [0.5, 50]"]),
    # studies.cohesion_vs_adhesion
    ("studies.cohesion_vs_adhesion", ["--seed", "-1"],
     ["argument --seed: -1 is not allowed", "an integer >= 0"]),
    ("studies.cohesion_vs_adhesion", ["--workers", "0"], ["argument --workers:", "[1, 256]"]),
    ("studies.cohesion_vs_adhesion", ["--max-strain", "0.1"],
     ["argument --max-strain: 0.1 is not allowed"]),
    # studies.contact_law (only --out and --quick)
    ("studies.contact_law", ["--particles", "10"], ["unrecognized arguments: --particles"]),
    # studies.effect_cost
    ("studies.effect_cost", ["--particles", "0"],
     ["argument --particles: 0 is not allowed", "an integer in [101, 20000]"]),
    ("studies.effect_cost", ["--steps", "1.5"],
     ["argument --steps: '1.5' is not allowed", "an integer >= 1"]),
    ("studies.effect_cost", ["--repeat", "0"], ["argument --repeat:", "[1, 1000]"]),
    # studies.fields
    ("studies.fields", ["--seed", "x"], ["argument --seed: 'x' is not allowed", ">= 0"]),
    # studies.macro_check
    ("studies.macro_check", ["--c", "10", "--phi", "95", "--sigma", "50"],
     ["argument --phi: 95 is not allowed", "in [0, 90) deg"]),
    ("studies.macro_check", ["--locus", "{tmp}/missing.json"],
     ["argument --locus:", "missing.json", "does not exist"]),
    ("studies.macro_check", ["--locus", "{tmp}/bad.json"],
     ["--locus", "bad.json", "not valid JSON"]),
    ("studies.macro_check", ["--locus", "{tmp}/steep.json"],
     ["--locus", "steep.json", "phi_lin = 95.0 deg", "[0, 90)"]),
    ("studies.macro_check", ["--locus", "{tmp}/locus.json", "--c", "10"],
     ["--locus and --c/--phi/--psi/--sigma are exclusive"]),
    ("studies.macro_check", ["--c", "10"], ["give --locus FILE", "missing: --phi, --sigma"]),
    ("studies.macro_check", PARAMETERS + ["--psi", "40"],
     ["argument --psi: 40 is not allowed: must be <= --phi = 30 deg"]),
    ("studies.macro_check", PARAMETERS + ["--ny", "3"],
     ["argument --ny: 3 is not allowed", "even integer in [2, 128]"]),
    ("studies.macro_check", PARAMETERS + ["--nu", "0.5"],
     ["argument --nu: 0.5 is not allowed", "in (-1, 0.5)"]),
    ("studies.macro_check", PARAMETERS + ["--steps", "0"], ["argument --steps: 0"]),
    # studies.shear_band
    ("studies.shear_band", ["--particles", "0"],
     ["argument --particles: 0 is not allowed", "an integer in [91, 20000]"]),
    ("studies.shear_band", ["--travel", "1", "--window", "2"],
     ["argument --window: 2 is not allowed: must be <= --travel = 1 d"]),
    ("studies.shear_band", ["--mu-prep", "-0.5"],
     ["argument --mu-prep: -0.5 is not allowed", "in [0, 1]"]),
    # studies.shear_porosity
    ("studies.shear_porosity", ["--presets", "unknown"],
     ["argument --laws/--presets: invalid choice: 'unknown'", "hooke"]),
    ("studies.shear_porosity", ["--laws", "hooke", "hooke"],
     ["argument --laws: hooke hooke is not allowed", "different"]),
    ("studies.shear_porosity", ["--seeds", "0"],
     ["argument --seeds: 0 is not allowed", "an integer in [1, 20]"]),
    ("studies.shear_porosity", ["--friction", "3"],
     ["argument --friction: 3 is not allowed", "in [0, 2]"]),
    ("studies.shear_porosity", ["--inertial", "2"],
     ["argument --inertial: 2 is not allowed", "in (0, 0.01]"]),
    ("studies.shear_porosity", ["--travel", "-1"], ["argument --travel: -1 is not allowed"]),
    ("studies.shear_porosity", ["--states", "loose"],
     ["argument --states: invalid choice: 'loose'", "absolute", "psi"]),
    ("studies.shear_porosity", ["--workers", "0"], ["argument --workers: 0 is not allowed"]),
    # studies.yield_locus
    ("studies.yield_locus", ["--inertial", "2"],
     ["argument --inertial: 2 is not allowed", "in (0, 1)"]),
    ("studies.yield_locus", ["--steps-per-contact", "5"],
     ["argument --steps-per-contact: 5 is not allowed", "in [10, 500]"]),
    ("studies.yield_locus", ["--particles", "0"],
     ["argument --particles: 0 is not allowed", "an integer in [16, 20000]"]),
    ("studies.yield_locus", ["--laws", "hooke,kc9e9"],
     ["argument --laws: 'hooke,kc9e9' is not allowed", "hooke, kc2e8, kc8e8"]),
    ("studies.yield_locus", ["--preparations", "0"],
     ["argument --preparations: 0 is not allowed", "an integer in [1, 64]"]),
    ("studies.yield_locus", ["--kappa-s", "1"], ["argument --kappa-s: 1 is not allowed"]),
    ("studies.yield_locus", ["--failure-window", "0.2,0.1"],
     ["argument --failure-window: '0.2,0.1' is not allowed", "0 <= A < B"]),
    ("studies.yield_locus", ["--failure-window", "0.1,0.4"],
     ["argument --failure-window: 0.1,0.4 is not allowed", "failure strain 0.3"]),
    ("studies.yield_locus", ["--failure-strain", "0.15", "--failure-window", "0.1,0.3"],
     ["argument --failure-window: 0.1,0.3 is not allowed", "failure strain 0.15"]),
    ("studies.yield_locus", ["--rest", "0"], ["argument --rest: 0 is not allowed"]),
    ("studies.yield_locus", ["--unload-speed", "0"],
     ["argument --unload-speed: 0 is not allowed"]),
    ("studies.yield_locus", ["--tau-pre", "mean"], ["argument --tau-pre: invalid choice"]),
    ("studies.yield_locus", ["--scheduler", "nowhere"],
     ["argument --scheduler: 'nowhere' is not allowed", "host:port"]),
    # studies.accuracy_cost
    ("studies.accuracy_cost", ["--only", "time_step,typo"],
     ["argument --only: 'time_step,typo' is not allowed", "unknown: typo"]),
    ("studies.accuracy_cost", ["--cost", "gpu"], ["argument --cost: invalid choice: 'gpu'"]),
    ("studies.accuracy_cost", ["--from-json", "{tmp}/missing.json"],
     ["argument --from-json:", "does not exist"]),
    ("studies.accuracy_cost", ["--from-json", "{tmp}/bad.json"],
     ["--from-json", "bad.json", "not valid JSON"]),
    ("studies.accuracy_cost", ["--from-json", "{tmp}/locus.json"],
     ["--from-json", "locus.json", "not an accuracy_cost.json", "missing: mode"]),
    ("studies.accuracy_cost", ["--workers", "0"],
     ["argument --workers: 0 is not allowed: must be an integer in [1, 256]"]),
    # micro.bench
    ("micro.bench", ["--particles", "0"],
     ["argument --particles: 0 is not allowed", "an integer in [16, "]),
    ("micro.bench", ["--effects", "gravity,typo"],
     ["argument --effects: 'gravity,typo' is not allowed", "unknown: typo"]),
    ("micro.bench", ["--threads", "0"], ["argument --threads: 0 is not allowed"]),
    ("micro.bench", ["--phi", "0.99"], ["argument --phi: 0.99 is not allowed", "(0, 0.95]"]),
    # micro.peer_physics
    ("micro.peer_physics", ["--discard", "1", "--strain", "0.5"],
     ["argument --discard: 1 is not allowed: must be < --strain 0.5"]),
    ("micro.peer_physics", ["--inertial-number", "0.5"],
     ["argument --inertial-number: 0.5 is not allowed", "(0, 0.1]"]),
    ("micro.peer_physics", ["--samples", "5"], ["argument --samples: 5 is not allowed"]),
    # micro.afm.bench
    ("micro.afm.bench", ["--replicates", "0"],
     ["argument --replicates: 0 is not allowed", "an integer in [1, 100000]"]),
    ("micro.afm.bench", ["--points", "4"],
     ["argument --points: 4 is not allowed", "an integer in [5, 10000]"]),
    # micro.afm.sample (no options) and macro.verify
    ("micro.afm.sample", ["--out", "x"], ["unrecognized arguments: --out x"]),
    ("macro.verify", ["--ny", "4"], ["unrecognized arguments: --ny 4"]),
]


def _files(tmp_path: Path) -> None:
    (tmp_path / "bad.csv").write_text("load,force\n1,2\n")
    (tmp_path / "bad.json").write_text('{"cohesion": 1,')
    (tmp_path / "steep.json").write_text(json.dumps(
        {"cohesion": 10.0, "phi_lin": 95.0, "shear_points": [[100.0, 60.0]]}))
    (tmp_path / "locus.json").write_text(json.dumps(
        {"cohesion": 10.0, "phi_lin": 25.0, "shear_points": [[100.0, 60.0]]}))


def _main_module(module_name: str):
    """The module that holds the ``main`` of ``python -m module_name``: the module itself, or
    the ``cli`` module of a package (``studies.calibration`` -> ``studies.calibration.cli``, which
    its ``__main__`` runs)."""
    module = importlib.import_module(module_name)
    return importlib.import_module(f"{module_name}.cli") if hasattr(module, "__path__") else module


def _call(module_name: str, argv: list, tmp_path: Path, capsys):
    module = _main_module(module_name)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if COMMANDS[module_name] and "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    status = run(module.main, f"python -m {module_name}", argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err.strip()


@pytest.mark.parametrize("module_name, argv, texts", CASES,
                         ids=[f"{m}:{' '.join(a)}" for m, a, _ in CASES])
def test_user_error_is_one_line_before_any_work(tmp_path, capsys, module_name, argv, texts):
    _files(tmp_path)
    status, out, error = _call(module_name, argv, tmp_path, capsys)
    assert status == 2
    assert len(error.splitlines()) == 1, error
    assert error.startswith(f"python -m {module_name}: error: ")
    for text in texts:
        assert text in error, (text, error)
    assert "Traceback" not in error and out == ""   # nothing ran, nothing printed
    assert not (tmp_path / "out").exists()          # nothing written


@pytest.mark.parametrize("module_name", [m for m, has_out in COMMANDS.items() if has_out])
def test_out_under_a_regular_file(tmp_path, capsys, module_name):
    (tmp_path / "file").write_text("not a folder")
    argv = PARAMETERS if module_name == "studies.macro_check" else []
    status, _, error = _call(module_name, argv + ["--out", str(tmp_path / "file" / "out")],
                             tmp_path, capsys)
    assert status == 2 and len(error.splitlines()) == 1
    assert "argument --out:" in error and "is a file, not a folder" in error
    assert (tmp_path / "file").read_text() == "not a folder"


@pytest.mark.parametrize("module_name", sorted(COMMANDS))
def test_help_names_the_command_and_the_defaults(capsys, module_name):
    module = _main_module(module_name)
    assert run(module.main, f"python -m {module_name}", ["--help"]) == 0
    text = capsys.readouterr().out
    assert f"usage: python -m {module_name} " in text and "--debug" in text
    if module_name != "micro.afm.sample":   # the only command without options
        assert "(default: " in text


def test_psi_above_phi_from_macro_names_the_option():
    # the narrow conversion of macro's ValueError (the parser checks this case first)
    from studies.macro_check import _material
    options = argparse.Namespace(c=10.0, phi=30.0, psi=40.0, sigma=50.0, E=None, nu=0.3)
    with pytest.raises(ParameterError) as info:
        _material(options)
    assert info.value.name == "--psi" and "0 <= psi <= phi" in str(info.value)


@pytest.mark.parametrize("module_name, area_fraction", [
    ("studies.effect_cost", 0.82), ("micro.scenes.jenike_preparation", 0.74)])
def test_particle_minimum_is_the_jenike_cells(module_name, area_fraction):
    from micro.contact import table1_preset
    from micro.scenes.jenike import jenike_cell
    minimum = importlib.import_module(module_name).MIN_PARTICLES
    with pytest.raises(ParameterError) as info:
        jenike_cell(minimum - 1, model=table1_preset("hooke"), sigma=3e3,
                    area_fraction=area_fraction)
    assert f">= {minimum} " in str(info.value)


def _process(argv, tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", *argv], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("argv, text", [
    (["studies.afm_fit", "--k1", "-1", "--out", "out"],
     "python -m studies.afm_fit: error: argument --k1: -1 is not allowed"),
    (["studies.macro_check", "--c", "10", "--phi", "95", "--sigma", "50", "--out", "out"],
     "python -m studies.macro_check: error: argument --phi: 95 is not allowed"),
    (["micro.bench", "--particles", "0"],
     "python -m micro.bench: error: argument --particles: 0 is not allowed"),
    # the studies that are packages run through their __main__
    (["studies.shear_porosity", "--travel", "-1", "--out", "out"],
     "python -m studies.shear_porosity: error: argument --travel: -1 is not allowed"),
    (["studies.accuracy_cost", "--only", "typo", "--out", "out"],
     "python -m studies.accuracy_cost: error: argument --only: 'typo' is not allowed"),
    (["studies.calibration", "--budget", "0", "--out", "out"],
     "python -m studies.calibration: error: argument --budget: 0 is not allowed"),
])
def test_a_real_process_exits_2_with_one_line(tmp_path, argv, text):
    process = _process(argv, tmp_path)
    assert process.returncode == 2, process.stderr
    lines = process.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(text) and process.stdout == ""
    assert not (tmp_path / "out").exists()


def test_debug_shows_the_traceback_of_a_bad_input_file(tmp_path):
    (tmp_path / "bad.json").write_text("{")
    argv = ["studies.macro_check", "--locus", "bad.json", "--out", "out"]
    plain = _process(argv, tmp_path)
    assert plain.returncode == 2 and len(plain.stderr.strip().splitlines()) == 1
    assert "--locus bad.json: not valid JSON" in plain.stderr
    debug = _process(argv + ["--debug"], tmp_path)
    assert debug.returncode == 2 and "Traceback" in debug.stderr
    assert "InputError" in debug.stderr and not (tmp_path / "out").exists()
