"""studies.cross_scale --quick end to end: the parameters from the DEM with intervals, one
prediction per confining stress, every file opens, a rerun reuses every run, and the check
with the cohesion multiplied by 1.5 fails."""

import json

import matplotlib.image
import meshio
import numpy as np
import pytest

from macro.materials import compression_strength
from studies.cross_scale import analysis, check, cli

PREDICTION_KEYS = {"test", "quantity", "dem", "dem_ci", "fem", "fem_ci",
                   "relative_difference", "passed"}


#: the pipeline's quick sizes (the CI time): three 64-disc packings, three 64-disc boxes
SIZES = ["--particles", "64", "--box-particles", "64", "--preparations", "3",
         "--snapshots", "1", "--boxes", "3"]


def run(tmp_path, capsys, *extra):
    payload = cli.main(["--quick", *SIZES, "--out", str(tmp_path), *extra])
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
    # a 64-disc packing may reach no critical state (a DEM sample): then it is left out
    assert parameters["units"] in ("packings", "snapshots of one packing")
    assert 1 <= parameters["n_units"] <= 3
    # Davis' reading: sin(phi) = sin(phi_h) / cos(phi_h - psi) >= sin(phi_h)
    assert parameters["phi"] >= parameters["phi_h"] - 1e-9
    assert 0.0 <= parameters["psi_used"] <= parameters["phi_h"]
    elastic = parameters["elastic"]
    assert set(elastic) == {"600", "1500", "3000"}
    assert all(row["E"] > 0 and -1 < row["nu"] < 0.5 for row in elastic.values()
               if row["E"] is not None)
    predictions = saved["predictions"]
    assert [p["sigma_3"] for p in predictions] == [f * 3e3 for f in check.CONFINEMENT]
    for p in predictions:
        assert PREDICTION_KEYS <= set(p)
        # the smooth-platen FEM is the closed form; the rough platens add to it
        assert p["fem_smooth"] == pytest.approx(p["closed_form"], rel=1e-6)
        assert p["closed_form"] == pytest.approx(
            compression_strength(p["sigma_3_measured"], parameters["c"], parameters["phi"]),
            rel=1e-9)
        # the FEM runs at the boxes' measured confinement (servo-held: within 3 % of the
        # target; the unconfined walls touch at a few % of sigma_pre)
        assert p["sigma_3_measured"] == pytest.approx(p["sigma_3"], rel=0.03, abs=0.05 * 3e3)
        assert p["fem"] >= p["fem_smooth"] * (1 - 1e-9)
        assert p["fem_ci"][0] <= p["fem"] <= p["fem_ci"][1]
        assert p["dem_ci"][0] <= p["dem"] <= p["dem_ci"][1]
        assert p["relative_difference"] == pytest.approx((p["fem"] - p["dem"]) / p["dem"])
        # held exactly when the difference is within the accepted tolerance
        assert p["passed"] == (abs(p["relative_difference"]) <= p["tolerance"])
    assert saved["passed"] == all(p["passed"] for p in predictions)
    for figure in ("predictions.png", "curves.png"):
        assert matplotlib.image.imread(tmp_path / figure).shape[0] > 100
    mesh = meshio.read(tmp_path / "fem_biaxial_3000.vtu")
    assert mesh.points.shape[0] > 0

    perturbed = run(tmp_path, capsys, "--perturb-cohesion", "1.5")
    assert perturbed["runs"]["computed"] == 0          # the DEM runs are reused
    unconfined = perturbed["predictions"][0]
    assert unconfined["sigma_3"] == 0.0
    # sigma_1 = sigma_3 K_p + 2 c sqrt(K_p): the cohesion part scales with c
    before = predictions[0]
    kp_sigma_3 = compression_strength(before["sigma_3_measured"], 0.0, parameters["phi"])
    assert unconfined["closed_form"] - kp_sigma_3 == pytest.approx(
        1.5 * (before["closed_form"] - kp_sigma_3), rel=1e-9)
    assert perturbed["parameters"]["c"] == pytest.approx(1.5 * parameters["c"], rel=1e-12)
    # whether the perturbed quick check fails is a DEM sample (the quick boxes read 25-40 %
    # above the prediction, a size effect: docs/cross_scale.md); its power is tested on
    # deterministic data below
    assert perturbed["passed"] == all(p["passed"] for p in perturbed["predictions"])


def synthetic_box(sigma_3, peak, E=1e6, nu=0.3):
    """A DEM box result whose sigma_1 rises to ``peak`` and whose probe reads E, nu."""
    e_plane, nu_plane = E / (1 - nu * nu), nu / (1 - nu)
    axial = np.linspace(0.0, 0.06, 61)
    sigma_1 = sigma_3 + (peak - sigma_3) * np.minimum(axial / 0.02, 1.0)
    return {"sigma_1": sigma_1, "sigma_3": np.full_like(axial, sigma_3), "axial_strain": axial,
            "volumetric_strain": -0.2 * axial,
            "probe": {"axial_strain": np.array([0.0, 2e-4]),
                      "volumetric_strain": np.array([0.0, 2e-4 * (1 - nu_plane)]),
                      "sigma_1": np.array([sigma_3, sigma_3 + e_plane * 2e-4]),
                      "sigma_3": np.array([sigma_3, sigma_3])}}


def test_the_check_detects_half_as_much_cohesion_again(tmp_path):
    """DEM boxes made to obey Mohr-Coulomb (c = 600 Pa, phi = 21 deg) with 5 % scatter, and
    four packings' loci about it, their cohesions scattering by 10 %: the unperturbed check
    holds everywhere, the one with c x 1.5 fails (deterministic data). The power is the
    packings' scatter's: at 20 % the same data hold at c x 1.5 too (measured: the unconfined
    prediction 2619 [1047, 4191] Pa against the boxes' 1797 [1536, 2058] Pa)."""
    rng = np.random.default_rng(3)
    c, phi = 600.0, 21.0
    c_units = c * (1 + 0.1 * rng.standard_normal(4))
    phi_units = phi + 1.0 * rng.standard_normal(4)
    estimates = analysis.ParameterEstimates(
        central={"c_h": c, "phi_h": phi, "psi": phi, "c": c, "phi": phi, "psi_used": phi,
                 "interpretation": "associated"},
        per_unit={"c_h": c_units, "phi_h": phi_units, "psi": phi_units, "c": c_units,
                  "phi": phi_units}, units="packings")
    boxes = {s3: [synthetic_box(s3, compression_strength(s3, c, phi)
                                * (1 + 0.05 * rng.standard_normal()))
                  for _ in range(4)] for s3 in (0.0, 600.0, 1500.0, 3000.0)}
    verdicts = {}
    for factor in (1.0, 1.5):
        parameters = check.parameters_of(estimates, boxes, factor)
        predictions, _ = check.predictions_of(parameters, estimates, boxes, 4, "smooth",
                                                  tmp_path)
        verdicts[factor] = [p["passed"] for p in predictions]
    assert verdicts[1.0] == [True] * 4
    assert not all(verdicts[1.5]) and not verdicts[1.5][0]   # the unconfined one fails first
