"""The noise-aware statistics of the shear-test protocol, on synthetic records with a known
truth: integrated autocorrelation time against the AR(1) closed form, the critical-state trend
test (accepts stationary records, rejects drifting ones, where the old point-value rule accepts
them), and the failure-stress estimators (the window mean is unbiased, the single-record
maximum is not)."""

import math

import numpy as np
import pytest

from micro.scenes.failure_statistics import (ensemble_peak, estimator_bias, synthetic_curves,
                                             window_failure)
from micro.scenes.protocol import critical_state, steady_state
from micro.scenes.series_statistics import block_means, integrated_autocorrelation_time, trend
from micro.validation import ParameterError


def ar1(n, phi, rng):
    """A stationary AR(1) series of unit variance."""
    x = np.empty(n)
    x[0] = rng.standard_normal()
    kick = math.sqrt(1.0 - phi * phi)
    for k in range(1, n):
        x[k] = phi * x[k - 1] + kick * rng.standard_normal()
    return x


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9])
def test_integrated_autocorrelation_time_matches_the_ar1_closed_form(phi):
    # tau_int = (1 + phi) / (2 (1 - phi)) for AR(1); the mean over 10 series of 5,000 samples
    # has a few percent of scatter (Sokal's window estimator)
    rng = np.random.default_rng(4)
    estimate = np.mean([integrated_autocorrelation_time(ar1(5000, phi, rng)) for _ in range(10)])
    assert estimate == pytest.approx((1 + phi) / (2 * (1 - phi)), rel=0.1)


def test_block_means_align_to_the_end_and_the_trend_covers_the_true_slope():
    assert list(block_means(np.arange(7.0), 3)) == [2.0, 5.0]     # sample 0 dropped
    rng = np.random.default_rng(5)
    x = np.linspace(0.0, 1.0, 600)
    covered = 0
    for _ in range(200):
        y = 3.0 + 0.4 * x + 0.5 * ar1(600, 0.8, rng)
        line = trend(x, y)
        covered += abs(line.slope - 0.4) <= line.t * line.slope_error
    # nominal 95 %; measured 0.90-0.94 with 4 tau_int blocks (docs: slightly liberal)
    assert 0.86 <= covered / 200 <= 0.99


def records(drift, count, seed, height_growth=0.0):
    """Preshear-like records over strain 1.0 (1,000 samples): tau = 2 kPa x (1 + drift x
    (strain - 0.5) / 0.5) with 30 % AR(1) noise (correlation strain 0.01), the height growing
    by height_growth per unit strain with 0.5 % noise."""
    rng = np.random.default_rng(seed)
    strain = np.linspace(0.001, 1.0, 1000)
    out = []
    for _ in range(count):
        tau = 2e3 * (1 + drift * (strain - 0.5) / 0.5) * (1 + 0.3 * ar1(1000, math.exp(-0.1),
                                                                          rng))
        height = 1e-5 * (1 + height_growth * strain) * (1 + 0.005 * ar1(1000, 0.9, rng))
        out.append((strain, tau, height))
    return out


def test_critical_state_accepts_stationary_records():
    accepted = [critical_state(*r).reached for r in records(0.0, 100, seed=1)]
    # two series at 95 % each and liberal blocks: measured 0.83-0.88 accepted
    assert 0.75 <= np.mean(accepted) <= 0.97


def test_critical_state_rejects_a_growing_volume_the_old_rule_accepts():
    # the measured case: tau looks steady, the height still grows 3 % per 0.05 strain
    cases = records(0.0, 50, seed=2, height_growth=0.6)
    assert not any(critical_state(*r).reached for r in cases)
    old = [steady_state(s, t, window=0.2, tolerance=0.03).reached for s, t, _ in cases]
    assert np.mean(old) > 0.9          # the point-value rule sees no drift in tau


def test_critical_state_rejects_a_strong_drift_of_tau_and_reports_its_resolution():
    # tau from 2 to 4 kPa over the last 0.5 strain (+67 % of the window mean): one record at
    # 30 % noise shows it in most cases (measured: 16 % of 50 records accepted; the test's power
    # on tau alone is what D says, the height is the sharper criterion)
    result = [critical_state(s, t) for s, t, _ in records(1.0, 50, seed=3)]
    assert np.mean([r.reached for r in result]) < 0.3
    stationary = critical_state(*records(0.0, 1, seed=7)[0])
    assert 0.2 < stationary.tau_drift_bound < 1.0        # D ~ 0.5 at 30 % noise (docstring)
    assert stationary.tau_error > 0 and stationary.blocks >= 6
    strict = critical_state(*records(0.0, 1, seed=7)[0], tolerance=0.05)
    assert not strict.reached and "bound" in strict.reason
    short = critical_state(*(a[:200] for a in records(0.0, 1, seed=7)[0]))
    assert not short.reached and "sheared" in short.reason


def test_the_window_mean_is_unbiased_and_the_single_record_maximum_is_not():
    rows = {row["estimator"].split(" (")[0]: row
            for row in estimator_bias(trials=60, replicates=8, bootstrap=60)}
    window = rows["window mean"]
    assert abs(window["relative_bias"]) < 3 * window["standard_error"] + 0.005
    single = rows["single-record maximum, averaged"]
    assert single["relative_bias"] > 0.15        # measured +0.27 at 30 % noise
    raw, corrected = rows["ensemble-mean maximum"], rows["ensemble peak, bias-corrected"]
    assert corrected["relative_bias"] < raw["relative_bias"]


def test_failure_estimates_and_their_errors():
    strain, curves, truth = synthetic_curves(12, seed=11)
    window = window_failure(strain, curves, (0.03, 0.09))
    assert window.replicates == 12 and window.per_replicate.shape == (12,)
    assert window.standard_error == pytest.approx(window.per_replicate.std(ddof=1) / math.sqrt(12))
    assert abs(window.tau - truth(0.03, 0.09)) < 4 * window.standard_error
    peak = ensemble_peak(strain, curves, bootstrap=200)
    assert abs(peak.tau - truth.peak) < 4 * peak.standard_error
    with pytest.raises(ParameterError, match="window"):
        window_failure(strain, curves, (0.5, 0.6))
    with pytest.raises(ParameterError, match="curves"):
        window_failure(strain, curves[:, :-1], (0.03, 0.09))
