"""studies.regime on synthetic results.json files with known answers: the standard error from
a 95 % interval, the combined z of a difference, the holding rule, the cost per packing, the
cheapest regime and the one-line errors."""

import json
import math

import pytest

from micro.cli import run
from studies import regime

Z = regime.Z95


def _law(phi, phi_half, c, c_half, *, seconds=1000.0, packings=4, **settings):
    entry = {"particles": 2000, "inertial_number": 1e-2, "kappa_s": 1e3,
             "steps_per_contact": 50.0, "wall_seconds": seconds, "preparations": packings,
             "phi_lin": phi, "phi_lin_ci": [phi - phi_half, phi + phi_half],
             "cohesion": c, "cohesion_ci": [c - c_half, c + c_half]}
    entry.update(settings)
    return entry


def _folder(tmp_path, name, law, protocol=None):
    folder = tmp_path / name
    folder.mkdir()
    results = {"kc2e8": law, "wall_seconds": 1.0, "markdown": "x"}
    if protocol is not None:
        results["protocol"] = protocol
    (folder / "results.json").write_text(json.dumps(results))
    return folder


def test_standard_error_is_the_half_width_over_z():
    assert regime.standard_error([10.0, 10.0 + 2 * Z]) == pytest.approx(1.0)
    assert math.isnan(regime.standard_error(None))
    assert math.isnan(regime.standard_error([1.0, None]))


def test_compare_combines_the_standard_errors():
    """Base se 3 and variant se 4 in both quantities: combined 5; a difference of 9 is 1.8 se
    (holds), of 11 is 2.2 se (does not)."""
    base = _law(20.0, 3 * Z, 400.0, 3 * Z, protocol={})
    holds = regime.compare(base, _law(29.0, 4 * Z, 391.0, 4 * Z, inertial_number=3e-3,
                                      seconds=3000.0, packings=3, protocol={}))
    assert holds["phi_lin"]["combined_standard_error"] == pytest.approx(5.0)
    assert holds["phi_lin"]["z"] == pytest.approx(1.8)
    assert holds["cohesion"]["z"] == pytest.approx(-1.8)
    assert holds["holds"]
    assert holds["changed"] == {"inertial_number": [1e-2, 3e-3]}
    # cost per packing: 1000 / 4 against 3000 / 3
    assert holds["cost_ratio"] == pytest.approx(4.0)
    fails = regime.compare(base, _law(20.0, 4 * Z, 389.0, 4 * Z, protocol={}))
    assert fails["cohesion"]["z"] == pytest.approx(-2.2) and not fails["holds"]
    none = regime.compare(base, {"particles": 2000, "wall_seconds": 10.0, "preparations": 0,
                                 "failed": "no critical state", "protocol": {}})
    assert not none["holds"] and none["failed"] == "no critical state"


def test_the_study_names_the_cheapest_regime_that_holds(tmp_path, capsys):
    protocol = {"failure_strain": 0.3, "max_strain": 8.0}
    base = _folder(tmp_path, "base", _law(20.0, 3 * Z, 400.0, 3 * Z), protocol)
    coarse = _folder(tmp_path, "coarse_step",
                     _law(21.0, 3 * Z, 405.0, 3 * Z, steps_per_contact=20.0, seconds=400.0),
                     protocol)
    slow = _folder(tmp_path, "slow", _law(35.0, 3 * Z, 400.0, 3 * Z, inertial_number=1e-3,
                                          seconds=9000.0), protocol)
    repeat = _folder(tmp_path, "repeat", _law(20.5, 3 * Z, 405.0, 3 * Z, seconds=100.0),
                     protocol)
    other = _folder(tmp_path, "other_protocol", _law(20.0, 3 * Z, 400.0, 3 * Z),
                    {"failure_strain": 0.3, "max_strain": 4.0})
    out = tmp_path / "out"
    rows = regime.main(["--base", str(base), "--variants", str(coarse), str(slow),
                        str(repeat), str(other), "--out", str(out)])
    saved = json.loads((out / "regime.json").read_text())
    assert saved["cheapest"] == "coarse_step"      # the repeat is cheaper but no regime
    assert [row["holds"] for row in rows] == [True, False, True, True]
    assert saved["variants"]["other_protocol"]["changed"] == {"protocol max_strain": [8.0, 4.0]}
    table = (out / "regime.md").read_text()
    assert "steps_per_contact 50.0 -> 20.0" in table and "nothing (a repeat)" in table
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["cheapest"] == \
        "coarse_step"


def test_bad_folders_and_laws_are_one_line_errors(tmp_path, capsys):
    base = _folder(tmp_path, "base", _law(20.0, 1.0, 400.0, 10.0))
    code = run(regime.main, "python -m studies.regime",
               ["--base", str(base), "--variants", str(tmp_path / "missing"),
                "--out", str(tmp_path / "out")])
    message = capsys.readouterr().err
    assert code == 2 and "results.json" in message and len(message.strip().splitlines()) == 1
    code = run(regime.main, "python -m studies.regime",
               ["--base", str(base), "--variants", str(base), "--law", "hooke",
                "--out", str(tmp_path / "out")])
    message = capsys.readouterr().err
    assert code == 2 and "--law" in message and "kc2e8" in message
    assert not (tmp_path / "out").exists()          # nothing half-written
