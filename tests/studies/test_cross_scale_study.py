"""studies.cross_scale --quick end to end: the parameters from the DEM with intervals, one
prediction per confining stress, every file opens, a rerun reuses every run, and the check
with the cohesion multiplied by 1.5 fails."""

import json

import matplotlib.image
import meshio
import pytest

from macro.materials import compression_strength
from studies.cross_scale import cli

PREDICTION_KEYS = {"test", "quantity", "dem", "dem_ci", "fem", "fem_ci",
                   "relative_difference", "passed"}


def run(tmp_path, capsys, *extra):
    payload = cli.main(["--quick", "--out", str(tmp_path), *extra])
    headline = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    saved = json.loads((tmp_path / "results.json").read_text())
    assert headline["passed"] == saved["passed"] == payload["passed"]
    return saved


def test_cross_scale_quick_predicts_and_the_perturbed_cohesion_fails(tmp_path, capsys):
    saved = run(tmp_path, capsys)
    assert saved["runs"]["reused"] == 0
    if saved["parameters"] is None or saved["parameters"]["c"] is None:
        # a chaotic run on another machine may give no locus: then it says why
        assert saved["why_not"] and saved["passed"] is False
        return
    parameters = saved["parameters"]
    for key in ("c", "phi", "psi", "c_h", "phi_h"):
        lo, hi = parameters[f"{key}_ci"]
        assert lo <= parameters[key] <= hi, key
    assert parameters["units"] == "packings" and parameters["n_units"] == 4
    # Davis' reading: sin(phi) = sin(phi_h) / cos(phi_h - psi) >= sin(phi_h)
    assert parameters["phi"] >= parameters["phi_h"] - 1e-9
    assert 0.0 <= parameters["psi_used"] <= parameters["phi_h"]
    elastic = parameters["elastic"]
    assert set(elastic) == {"600", "1500", "3000"}
    assert all(row["E"] > 0 and -1 < row["nu"] < 0.5 for row in elastic.values()
               if row["E"] is not None)
    predictions = saved["predictions"]
    assert [p["sigma_3"] for p in predictions] == [f * 3e3 for f in cli.CONFINEMENT]
    for p in predictions:
        assert PREDICTION_KEYS <= set(p)
        # the smooth-platen FEM is the closed form; the rough platens add to it
        assert p["fem_smooth"] == pytest.approx(p["closed_form"], rel=1e-6)
        assert p["closed_form"] == pytest.approx(
            compression_strength(p["sigma_3"], parameters["c"], parameters["phi"]), rel=1e-9)
        assert p["fem"] >= p["fem_smooth"] * (1 - 1e-9)
        assert p["fem_ci"][0] <= p["fem"] <= p["fem_ci"][1]
        assert p["dem_ci"][0] <= p["dem"] <= p["dem_ci"][1]
        assert p["relative_difference"] == pytest.approx((p["fem"] - p["dem"]) / p["dem"])
    assert saved["passed"] == all(p["passed"] for p in predictions)
    for figure in ("predictions.png", "curves.png"):
        assert matplotlib.image.imread(tmp_path / figure).shape[0] > 100
    mesh = meshio.read(tmp_path / "fem_biaxial_3000.vtu")
    assert mesh.points.shape[0] > 0

    perturbed = run(tmp_path, capsys, "--perturb-cohesion", "1.5")
    assert perturbed["runs"]["computed"] == 0          # the DEM runs are reused
    unconfined = perturbed["predictions"][0]
    assert unconfined["sigma_3"] == 0.0
    # sigma_c = 2 c sqrt(K_p): the unconfined prediction scales with c
    assert unconfined["closed_form"] == pytest.approx(1.5 * predictions[0]["closed_form"],
                                                      rel=1e-9)
    assert perturbed["parameters"]["c"] == pytest.approx(1.5 * parameters["c"], rel=1e-12)
    assert perturbed["passed"] is False
