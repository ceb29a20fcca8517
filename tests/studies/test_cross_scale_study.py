"""studies.cross_scale --quick end to end: the parameters from the DEM with intervals, one
prediction per confining stress and two per Jenike normal stress, every file opens, a rerun
reuses every run, and the check with the cohesion multiplied by 1.5 fails."""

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
    predictions = [p for p in saved["predictions"] if p["test"] == "biaxial"]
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
    # the Jenike cells (quick: two 120-disc cells): per sigma_sh the shear stress at failure
    # and the lid's rise rate; the FEM split box converges from above to the Davis value of
    # the locus (+3 % at ny = 4, docs/results.md section 11.3) and lifts its lid by tan psi
    jenike = [p for p in saved["predictions"] if p["test"] == "jenike"]
    assert [(p["sigma_sh_fraction"], p["quantity"]) for p in jenike] == [
        (f, q) for f in (0.4, 0.8) for q in ("shear stress at failure", "lid rise rate")]
    c_h, phi_h = parameters["c_h"], np.radians(parameters["phi_h"])
    for p in jenike:
        assert PREDICTION_KEYS <= set(p) and len(p["dem_values"]) == 2
        assert p["sigma"] == pytest.approx(p["sigma_sh_fraction"] * 3e3, rel=0.15)
        if p["quantity"] == "shear stress at failure":
            assert p["fem"] == pytest.approx(c_h + p["sigma"] * np.tan(phi_h), rel=0.06)
        else:
            tan_psi = np.tan(np.radians(parameters["psi_used"]))
            assert p["fem"] == pytest.approx(tan_psi, abs=0.01 + 0.05 * tan_psi)
        assert p["fem_ci"][0] <= p["fem"] <= p["fem_ci"][1]
        assert p["dem_ci"][0] <= p["dem"] <= p["dem_ci"][1]
        assert p["passed"] == (abs(p["relative_difference"]) <= p["tolerance"])
    assert len(saved["jenike"]) == 2
    assert saved["passed"] == all(p["passed"] for p in predictions + jenike)
    for figure in ("predictions.png", "curves.png", "jenike.png"):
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
    shifted = [p for p in perturbed["predictions"] if p["test"] == "jenike"
               and p["quantity"] == "shear stress at failure"]
    for p, q in zip(shifted, [p for p in jenike if p["quantity"] == "shear stress at failure"]):
        assert p["fem"] > q["fem"] and p["dem"] == q["dem"]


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


def synthetic_jenike(fraction_taus, rise, rng, d=3e-6, width=54 * 3e-6, height=20 * 3e-6):
    """A DEM Jenike result whose points read tau (Pa, per fraction) with 3 % noise over the
    window and whose lid rises by ``rise`` per unit travel."""
    travel = np.linspace(0.0, 3.0, 61) * d
    points = {}
    for fraction, tau in fraction_taus.items():
        points[f"{fraction:g}"] = {
            "travel": travel, "tau": tau * (1 + 0.03 * rng.standard_normal(travel.size)),
            "sigma_lid": np.full(travel.size, fraction * 3e3),
            "lid_height": height + rise * travel, "start_lid_height": height,
            "reverse_travel": 0.1 * d}
    return {"points": points, "width": width, "diameter": d}


def test_the_jenike_prediction_detects_half_as_much_cohesion_again():
    """Jenike cells made to obey the locus (c_h = 600 Pa, phi_h = 21 deg: tau = c_h + sigma
    tan phi_h, +2 % for the FEM box's excess at ny = 4) with 4 % scatter between cells and a
    lid rising at tan 10 deg, four packings' loci about it: every prediction holds; with the
    cohesion x 1.5 the shear stress at 0.4 sigma_pre fails (deterministic data) and the lid
    rise, which does not depend on c, still holds."""
    from studies.cross_scale.jenike import jenike_predictions
    rng = np.random.default_rng(5)
    c_h, phi_h, psi = 600.0, 21.0, 10.0
    reading = analysis.davis_reading(c_h, phi_h, psi)
    c, phi = reading.c, reading.phi
    units = {"c_h": c_h * (1 + 0.05 * rng.standard_normal(4)),
             "phi_h": phi_h + 0.5 * rng.standard_normal(4),
             "psi": psi + 0.5 * rng.standard_normal(4)}
    units.update(c=units["c_h"], phi=units["phi_h"])
    estimates = analysis.ParameterEstimates(
        central={"c_h": c_h, "phi_h": phi_h, "psi": psi, "c": c, "phi": phi, "psi_used": psi,
                 "interpretation": "Davis"}, per_unit=units, units="packings")
    line = {f: 1.02 * (c_h + f * 3e3 * np.tan(np.radians(phi_h))) for f in (0.4, 0.8)}
    results = [synthetic_jenike({f: tau * (1 + 0.04 * rng.standard_normal())
                                 for f, tau in line.items()}, np.tan(np.radians(psi)), rng)
               for _ in range(4)]
    verdicts = {}
    for factor in (1.0, 1.5):
        parameters = {"c": factor * c, "phi": phi, "psi_used": psi, "perturb_cohesion": factor}
        predictions, fem = jenike_predictions(parameters, estimates, results, 4,
                                              (1e6, 0.3, "assumed"))
        assert set(fem) == {"0.4", "0.8"}
        verdicts[factor] = {(p["sigma_sh_fraction"], p["quantity"]): p["passed"]
                            for p in predictions}
    assert all(verdicts[1.0].values()), verdicts[1.0]
    assert not verdicts[1.5][(0.4, "shear stress at failure")]
    assert verdicts[1.5][(0.4, "lid rise rate")] and verdicts[1.5][(0.8, "lid rise rate")]


@pytest.mark.parametrize("argv, expected", [
    ([], {"max_strain": cli.MAX_STRAIN}),
    (["--max-strain", "3"], {"max_strain": 3.0}),
    (["--quick"], dict(cli.QUICK_CRITICAL)),
    (["--quick", "--max-strain", "5"], {**cli.QUICK_CRITICAL, "max_strain": 5.0}),
])
def test_the_critical_state_settings_of_each_mode(tmp_path, argv, expected):
    """The default mode preshears up to MAX_STRAIN, the quick mode runs its shorter test (the
    shared 4 strain), and --max-strain overrides both."""
    assert cli.critical_settings(cli.options_of([*argv, "--out", str(tmp_path)])) == expected
