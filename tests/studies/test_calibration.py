"""studies.calibration: the search on an analytic response (fast, no DEM), the physics helpers,
and the --quick CLI run with its resume from the stored loci."""

import json
import math

import matplotlib.image
import numpy as np
import pytest
from scipy import stats

from micro.contact import LudingParameters, pull_off_force
from micro.validation import ParameterError
from studies.calibration.analysis import line_locus, packing_line
from studies.calibration.cli import main as calibration_main
from studies.calibration.physics import (COHESION_INTERCEPT, COHESION_SLOPE, K1, K2,
                                         degenerate_line, f_min_of, prior_jacobian, start_point,
                                         typical_contact_force)
from studies.calibration.search import (BOUNDS, Observation, Problem, distance, misses, search,
                                        surrogate_solution)

T95 = stats.t.ppf(0.975, 2)          # the locus' t quantile: four shear points, 2 dof
TARGET = (3090.0, 26.0)              # the TiO2 locus: cohesion [Pa], phi_lin [deg]


def truth(x):
    """A mildly non-linear (cohesion, phi_lin) response to (f0 [N], mu), coupled both ways and
    unlike the search's prior (dc/df0 = 3e10 + 3e17 f0 Pa/N against the prior 3.6e10, dphi/dmu
    = 26 deg against 15)."""
    f0, mu = x
    return np.array([150.0 + 3.0e10 * f0 + 1.5e17 * f0**2 + 900.0 * (mu - 0.5),
                     8.0 + 26.0 * mu - 4.0e7 * f0])


def noisy(seed, se=(40.0, 0.5)):
    """The analytic response with Gaussian noise and 95 % intervals t se, as a DEM locus
    reports them; counts its calls."""
    rng = np.random.default_rng(seed)
    calls = []

    def response(x):
        calls.append(x)
        y = truth(x) + rng.normal(0.0, se)
        half = T95 * np.asarray(se)
        return Observation(tuple(x), tuple(y), tuple(y - half), tuple(y + half), tuple(se))
    return response, calls


def known_solution():
    """(f0, mu) with truth = TARGET (Newton on the noise-free response)."""
    x = np.array([6e-8, 0.8])
    for _ in range(30):
        h = np.array([1e-12, 1e-6])
        jac = np.column_stack([(truth(x + np.eye(2)[i] * h[i]) - truth(x)) / h[i]
                               for i in range(2)])
        x = x - np.linalg.solve(jac, truth(x) - np.array(TARGET))
    return x, jac


@pytest.mark.parametrize("seed", range(12))
def test_search_recovers_known_parameters_within_the_scatter_and_budget(seed):
    x_true, jac = known_solution()
    se = np.array([40.0, 0.5])
    problem = Problem(target=TARGET, prior_jacobian=prior_jacobian(8e8))
    response, calls = noisy(seed, tuple(se))
    budget = 6
    result = search(response, start_point(TARGET[0], 8e8, 0.5), problem, budget,
                    progress=lambda line: None)
    assert result.stop == "converged" and len(calls) == len(result.history) <= budget
    best = result.history[result.best]
    # stated tolerance: the best locus holds the target inside its 95 % intervals ...
    assert distance(best, TARGET) <= problem.tolerance
    # ... so the noise-free response there is within two interval half-widths (the interval
    # plus at most one more half-width of noise) ...
    half = T95 * se
    assert np.all(np.abs(truth(best.x) - TARGET) <= 2 * half)
    # ... and the parameters within the image of that box under the inverse Jacobian
    # (about 13 nN in f0 and 0.25 in mu here): the known parameters are recovered
    bound = np.abs(np.linalg.inv(jac)) @ (2 * half)
    assert np.all(np.abs(np.asarray(best.x) - x_true) <= bound)
    # the final surrogate uses every evaluation and has learned the friction sensitivity
    # (26 deg per unit mu) away from its prior of 15 deg, when it had more than one locus
    assert result.surrogate.used == len(result.history)
    if len(result.history) > 2:
        assert abs(result.surrogate.jacobian[1][1] - 26.0) < abs(15.0 - 26.0)
    # its own estimate of the target's parameters lies within the same bound
    estimate, predicted = surrogate_solution(result.history, problem)
    assert np.all(np.abs(np.asarray(estimate) - x_true) <= bound)
    assert np.allclose(predicted, TARGET, atol=1e-6) or result.surrogate.used == 1


def test_search_without_noise_converges_tightly():
    x_true, _ = known_solution()
    problem = Problem(target=TARGET, prior_jacobian=prior_jacobian(8e8),
                      tolerance=0.1)
    se = (10.0, 0.1)

    def exact(x):
        y = truth(x)
        return Observation(tuple(x), tuple(y), tuple(y - T95 * np.array(se)),
                           tuple(y + T95 * np.array(se)), se)
    result = search(exact, start_point(TARGET[0], 8e8, 0.5), problem, 10,
                    progress=lambda line: None)
    assert result.stop == "converged" and len(result.history) <= 10
    best = np.asarray(result.history[result.best].x)
    # 0.1 intervals of (25 Pa, 0.25 deg): within about 1 nN and 0.01 of the known parameters
    assert abs(best[0] - x_true[0]) < 1e-9 and abs(best[1] - x_true[1]) < 1e-2


def test_unreachable_target_stops_at_the_bound_with_the_closest_locus():
    # phi_lin = 60 deg needs mu = 2.1 > 1.5 on this response: out of reach
    problem = Problem(target=(3090.0, 60.0), prior_jacobian=prior_jacobian(8e8))
    response, calls = noisy(0)
    result = search(response, start_point(3090.0, 8e8, 0.5), problem, 8,
                    progress=lambda line: None)
    assert result.stop in ("stalled", "budget") and len(calls) <= 8
    assert "mu" in result.at_bound
    distances = [distance(o, problem.target) for o in result.history]
    assert distances[result.best] == min(distances) < distances[0]
    assert result.history[result.best].x[1] > 1.3


def test_failed_evaluations_shrink_the_step_and_count_against_the_budget():
    response, _ = noisy(1)
    seen = []

    def flaky(x):
        seen.append(x)
        return Observation(tuple(x)) if len(seen) == 2 else response(x)
    problem = Problem(target=TARGET, prior_jacobian=prior_jacobian(8e8))
    result = search(flaky, start_point(TARGET[0], 8e8, 0.5), problem, 6,
                    progress=lambda line: None)
    assert not result.history[1].ok and len(result.history) <= 6
    assert result.history[result.best].ok
    # the step after the failure starts again from the only successful locus, the first,
    # with half the trust radius in mu (0.15 instead of 0.3)
    assert 0 < abs(result.history[2].x[1] - result.history[0].x[1]) <= 0.15 + 1e-12
    everything_failed = search(lambda x: Observation(tuple(x)), (5e-8, 0.5), problem,
                               4, progress=lambda line: None)
    assert everything_failed.stop == "failed" and len(everything_failed.history) == 1


def test_distance_is_in_units_of_the_interval_on_the_targets_side():
    observation = Observation((0.0, 0.5), y=(2000.0, 30.0), low=(1000.0, 20.0),
                              high=(4000.0, 35.0), se=(1.0, 1.0))
    z_c, z_phi = misses(observation, TARGET)
    assert z_c == pytest.approx((2000 - 3090) / 2000) and z_phi == pytest.approx(4 / 10)
    assert distance(observation, TARGET) == pytest.approx(1090 / 2000)
    assert distance(Observation((0.0, 0.5)), TARGET) == math.inf
    with pytest.raises(ParameterError):
        search(lambda x: observation, (0.0, 0.5), Problem(TARGET, ((1, 0), (0, 1))), 0)


def test_degenerate_line_keeps_the_pull_off_at_the_contact_force():
    force = typical_contact_force()
    f_min = f_min_of(60e-9, 8e8, force)
    law = LudingParameters(k1=K1, k2=K2, kc=8e8, f0=60e-9)
    assert f_min == pytest.approx(float(pull_off_force(law, force)), rel=1e-9)
    for row in degenerate_line(f_min, force, np.geomspace(1e7, 1e10, 7)):
        if row["f0"] >= 0:
            other = LudingParameters(k1=K1, k2=K2, kc=row["kc"], f0=row["f0"])
            assert float(pull_off_force(other, force)) == pytest.approx(f_min, rel=1e-9)
    # the start point inverts the linear cohesion law at the nominal force
    f0, mu = start_point(TARGET[0], 8e8, 0.5)
    assert COHESION_INTERCEPT + COHESION_SLOPE * f_min_of(f0, 8e8, force) \
        == pytest.approx(TARGET[0]) and mu == 0.5


def test_line_locus_matches_the_yield_locus_evaluation():
    from homogenize.yield_locus import evaluate
    sigma = np.array([600.0, 1200.0, 1800.0, 2400.0])
    tau = np.array([1500.0, 1790.0, 2150.0, 2380.0])
    line = line_locus(sigma, tau)
    locus = evaluate((3000.0, 2700.0), list(zip(sigma, tau)), above_tolerance=np.inf)
    assert line["cohesion"] == pytest.approx(locus.cohesion)
    assert line["phi_lin"] == pytest.approx(locus.phi_lin)
    assert np.allclose(line["cohesion_interval"], locus.cohesion_interval)
    assert np.allclose(line["phi_lin_interval"], locus.phi_lin_interval)


def test_packing_line_is_the_mean_of_the_packings_lines_with_t_intervals_over_them():
    """Closed form: packings whose points lie exactly on their own lines give c and tan(phi)
    as the means of those lines, the t_{P-1} intervals of their scatter, and the line through
    the points' means."""
    sigma = np.array([600.0, 1200.0, 1800.0, 2400.0])
    intercepts, slopes = np.array([400.0, 520.0, 455.0]), np.array([0.33, 0.36, 0.35])
    packing_tau = intercepts[:, None] + slopes[:, None] * sigma
    line = packing_line(sigma, packing_tau)
    t = stats.t.ppf(0.975, 2)
    se_c = intercepts.std(ddof=1) / math.sqrt(3)
    assert line["per_packing"] and line["cohesion"] == pytest.approx(intercepts.mean())
    assert line["cohesion_interval"] == pytest.approx((intercepts.mean() - t * se_c,
                                                       intercepts.mean() + t * se_c))
    assert line["phi_lin"] == pytest.approx(math.degrees(math.atan(slopes.mean())))
    assert math.tan(math.radians(line["phi_lin_interval"][1])) == pytest.approx(
        slopes.mean() + t * slopes.std(ddof=1) / math.sqrt(3))
    means = line_locus(sigma, packing_tau.mean(axis=0))
    assert line["cohesion"] == pytest.approx(means["cohesion"])
    assert line["phi_lin"] == pytest.approx(means["phi_lin"])
    # one packing: the t intervals of its four points
    assert packing_line(sigma, packing_tau[:1])["cohesion_interval"] == pytest.approx(
        line_locus(sigma, packing_tau[0])["cohesion_interval"])


def test_packing_line_covers_a_common_mode_error_that_the_points_scatter_hides():
    """Synthetic replicated tests: four packings whose points share a packing offset (sd 60 Pa,
    the common mode of one packing's state) besides their own noise (sd 30 Pa). The intervals
    over the packings cover the true cohesion at their nominal 95 % (exact for this design;
    4,000 tests, the binomial 99 % band 94.1-95.9 %; seeds 7, 8, 9 gave 94.6, 94.9, 95.6 %);
    the t intervals of the four points' means, blind to the common mode, cover 84-86 %."""
    rng = np.random.default_rng(7)
    sigma = np.array([600.0, 1200.0, 1800.0, 2400.0])
    truth_c, truth_b = 450.0, math.tan(math.radians(19.0))
    hits = {"packings": 0, "points": 0}
    for _ in range(4000):
        tau = (truth_c + truth_b * sigma + rng.normal(0.0, 60.0, (4, 1))
               + rng.normal(0.0, 30.0, (4, 4)))
        for name, line in (("packings", packing_line(sigma, tau)),
                           ("points", line_locus(sigma, tau.mean(axis=0)))):
            lo, hi = line["cohesion_interval"]
            hits[name] += lo <= truth_c <= hi
    assert 0.941 <= hits["packings"] / 4000 <= 0.959
    assert hits["points"] / 4000 < 0.90


def test_quick_calibration_cli_writes_every_file_and_resumes(tmp_path, capsys):
    # a tolerance below the quick locus' enormous intervals keeps the search going for the
    # whole budget of two loci (the start and one step)
    argv = ["--quick", "--out", str(tmp_path), "--budget", "2", "--tolerance", "0.05",
            "--workers", "2"]
    payload = calibration_main(argv)
    headline = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    saved = json.loads((tmp_path / "calibration.json").read_text())
    rows = saved["evaluations"]
    assert 1 <= len(rows) <= 2 == saved["budget"] and headline["evaluations"] == len(rows)
    for row in rows:
        assert row["ok"], row["error"]
        for key in ("f0", "mu", "f_min", "phi_lin", "cohesion", "distance", "wall_seconds"):
            assert math.isfinite(row[key]), key
        assert all(math.isfinite(v) for v in row["cohesion_interval"] + row["phi_lin_interval"])
        assert row["spec"]["particles"] == 64 and row["kc"] == 8e8
        assert row["spec"]["preparations"] == 3 and row["packings"] >= 1
        # the replicated test: tau_pre, its control and the points with their intervals
        lo, hi = row["control"]["tau_interval"]
        assert lo <= row["control"]["tau"] <= hi and row["contact_force"] > 0
        assert row["f_min"] == pytest.approx(
            f_min_of(row["f0"], row["kc"], row["contact_force"]), rel=1e-12)
    distances = [row["distance"] for row in rows]
    assert saved["best"]["distance"] == min(distances) <= distances[0]
    assert saved["stop"] in ("converged", "budget", "stalled")
    estimate = saved["surrogate"]["solution"]
    assert 0.0 <= estimate["f0"] <= BOUNDS[0][1] and \
        BOUNDS[1][0] <= estimate["mu"] <= BOUNDS[1][1]
    assert saved["computed"] == len(rows) and saved["reused"] == 0
    assert (tmp_path / "calibration.md").read_text().count("\n| ") >= len(rows) + 2
    assert json.loads((tmp_path / "calibration_locus.json").read_text())["cohesion"] \
        == pytest.approx(saved["best"]["cohesion"])
    assert matplotlib.image.imread(tmp_path / "calibration.png").shape[1] > 1000
    # a rerun takes every locus from runs/ and repeats the same path
    again = calibration_main(argv)
    assert again["computed"] == 0 and again["reused"] == len(rows)
    assert [(r["f0"], r["mu"], r["cohesion"]) for r in again["evaluations"]] == \
        [(r["f0"], r["mu"], r["cohesion"]) for r in payload["evaluations"]]
