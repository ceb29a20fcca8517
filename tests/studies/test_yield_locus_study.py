"""studies.yield_locus --quick: the replicated loci, results.json per law, every file opens,
a rerun reuses every stored run, and a rejected locus is reported, not raised."""

import json

import h5py
import matplotlib.image
import meshio
import pytest

from studies import yield_locus

#: the keys of a law's results.json entry that every successful locus has
LOCUS_KEYS = {"particles", "preparations", "replicates_per_point", "sigma_pre", "tau_pre",
              "tau_pre_ci", "control", "points", "phi_lin", "phi_lin_ci", "cohesion",
              "cohesion_ci", "sigma_c", "sigma_1", "ffc", "flags", "steady_strain",
              "inertial_number", "kappa_s"}


def test_yield_locus_study_quick(tmp_path, capsys):
    # two of the three laws (the CI time): the least and the most cohesive
    laws = {"hooke", "kc8e8"}
    results = yield_locus.main(["--quick", "--laws", "hooke,kc8e8", "--out", str(tmp_path)])
    headline = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(headline) == laws == set(results)
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["settings"]["particles"] == 100 and saved["runs"]["reused"] == 0
    protocol = saved["protocol"]
    assert protocol["failure_window"] == [0.15, 0.3] and protocol["unload_speed"] == 0.1
    assert protocol["relax_contacts"] == 10.0 and protocol["tau_pre"] == "continuation"
    # a DEM run is chaotic: on another machine a locus may be rejected - then it says why
    good = {name: row for name, row in saved.items() if name in laws and "failed" not in row}
    assert all(saved[name]["failed"] for name in laws - set(good))
    for name, row in good.items():
        assert LOCUS_KEYS <= set(row), LOCUS_KEYS - set(row)
        assert row["preparations"] == 2 and row["replicates_per_point"] == 4
        assert [p["n"] for p in row["points"]] == [4] * len(yield_locus.FRACTIONS)
        assert row["sigma_pre"] == pytest.approx(3e3, rel=0.05)
        assert row["steady_strain"] >= 0.6          # the quick critical-state minimum strain
        lo, hi = row["cohesion_ci"]
        assert lo <= row["cohesion"] <= hi
        assert row["sigma_1"] > row["sigma_pre"]    # the major principal stress exceeds it
        # the points' measured sigma follow their targets: the PI height servo holds them
        # over the failure window (measured: within 2.0 %, the largest at 600 Pa, where the
        # window starts 0.03 strain after the rest at sigma_sh); the locus uses the measured
        # sigma
        for fraction, point in zip(yield_locus.FRACTIONS, row["points"]):
            assert point["sigma"] == pytest.approx(fraction * 3e3, rel=0.04)
        assert row["control"]["sigma"] == pytest.approx(3e3, rel=0.02)
        # the study's protocol: tau_pre by the points' statistic on the continued preshear,
        # the paired excess of the control, the early window read from the same curves
        assert row["tau_pre_statistic"] == "continuation" and row["tau_pre_record"] > 0
        excess = row["control"]["excess"]
        assert excess["ci"][0] <= excess["mean"] <= excess["ci"][1]
        assert excess["mean"] == pytest.approx(row["control"]["tau"] - row["tau_pre"],
                                               abs=1e-6 * row["tau_pre"])
        assert row["early_window"]["window"] == [0.03, 0.12]
        assert len(row["early_window"]["points"]) == len(yield_locus.FRACTIONS)
        assert set(row["dimensionless_groups"]) >= {"inertial_number", "stiffness_number"}
    # load-dependent adhesion: the kc = 8e8 N/m law is far more cohesive than Hooke + f0
    # (quick, measured: 46 and 1375 Pa)
    if {"kc8e8", "hooke"} <= set(good):
        assert good["kc8e8"]["cohesion"] > good["hooke"]["cohesion"] + 300.0
    with h5py.File(tmp_path / "yield_locus.h5") as handle:
        assert set(handle) == laws
        curves = handle["hooke/curves"]
        assert len(curves) == len(yield_locus.FRACTIONS) + 1
        first = curves[sorted(curves)[0]]
        assert first["tau"].shape == (4, first["strain"].size)
    for figure in ("yield_locus.png", "shear_curves.png"):
        image = matplotlib.image.imread(tmp_path / figure)
        assert image.shape[0] > 300 and image.shape[1] > 300
    mesh = meshio.read(tmp_path / "yield_locus_hooke_particles.vtu")
    assert mesh.points.shape[0] == 100
    # a rerun reuses every stored run and gives the same numbers
    again = yield_locus.main(["--quick", "--laws", "hooke", "--out", str(tmp_path)])
    resaved = json.loads((tmp_path / "results.json").read_text())
    assert resaved["runs"]["computed"] == 0 and resaved["runs"]["reused"] > 0
    assert set(again) == {"hooke"}
    if "hooke" in good:
        assert again["hooke"]["cohesion"] == pytest.approx(good["hooke"]["cohesion"], rel=1e-12)


def test_protocol_options_reach_the_runs(tmp_path):
    """--failure-strain, --failure-window, --rest, --unload-speed and --tau-pre change the
    curves (and are recorded)."""
    yield_locus.main(["--quick", "--laws", "hooke", "--failure-strain", "0.25",
                      "--failure-window", "0.1,0.25", "--rest", "100", "--unload-speed", "1",
                      "--tau-pre", "record", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "results.json").read_text())
    protocol = saved["protocol"]
    assert protocol["failure_strain"] == 0.25 and protocol["relax_contacts"] == 100.0
    assert protocol["failure_window"] == [0.1, 0.25] and protocol["unload_speed"] == 1.0
    assert protocol["tau_pre"] == "record"
    row = saved["hooke"]
    if "tau_pre" in row:
        assert row["tau_pre_statistic"] == "record" and row["control"]["excess"] is None
        assert row["tau_pre"] == pytest.approx(row["tau_pre_record"])
    with h5py.File(tmp_path / "yield_locus.h5") as handle:
        for curve in handle["hooke/curves"].values():
            assert curve["strain"][-1] == pytest.approx(0.25, abs=0.01)


def test_a_failed_run_or_a_rejected_locus_is_reported_not_raised():
    """A physical outcome is a result: a law whose preparations all failed gets its reason; a
    flat locus (phi_lin = 0, rejected by homogenize) gets the rejection as its row."""
    from studies.pipeline.runs import ReplicatedRuns
    failed = ReplicatedRuns(preparations=[{"failed": "no critical state: ...",
                                           "cause": "max_strain"}], test=None,
                            failed="every preparation failed: no critical state: ...",
                            seconds=1.0)
    row = yield_locus.law_result(failed, None, failed.failed, particles=100, inertial=1e-2,
                                 kappa_s=1e3)
    assert row["failed"].startswith("every preparation failed") and row["preparations"] == 0
    assert "| hooke | no locus: every preparation failed" in yield_locus.markdown(
        {"hooke": row})


def test_laws_option_is_checked():
    assert yield_locus.law_list("kc8e8, hooke") == ["kc8e8", "hooke"]
    with pytest.raises(Exception, match="hooke, kc2e8, kc8e8"):
        yield_locus.law_list("hooke,kc9e9")


@pytest.mark.parametrize("argv, expected, critical", [
    ([], {"particles": 2000, "preparations": yield_locus.PREPARATIONS,
          "kappa_s": yield_locus.KAPPA_S}, {"max_strain": yield_locus.MAX_STRAIN}),
    (["--quick"], {"particles": 100, "preparations": 2, "kappa_s": 1e3},
     dict(yield_locus.QUICK_CRITICAL)),
    (["--kappa-s", "3e3", "--preparations", "3", "--max-strain", "4"],
     {"particles": 2000, "preparations": 3, "kappa_s": 3e3}, {"max_strain": 4.0}),
    (["--quick", "--kappa-s", "1e4", "--steps-per-contact", "20"],
     {"particles": 100, "kappa_s": 1e4},
     {**yield_locus.QUICK_CRITICAL, "steps_per_contact": 20.0}),
])
def test_the_settings_of_each_mode(tmp_path, argv, expected, critical):
    """The default mode runs the regime chosen by the regime study (kappa_s = 1e4, six packings,
    up to 8 strain of preshear), the quick mode its chain check (kappa_s = 1e3, two packings,
    the shorter critical-state test), and every option overrides both."""
    settings, got = yield_locus.mode_settings(
        yield_locus.options_of([*argv, "--out", str(tmp_path)]))
    assert {key: settings[key] for key in expected} == expected
    assert settings["inertial"] == 1e-2 and got == critical
