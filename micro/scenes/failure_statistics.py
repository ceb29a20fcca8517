"""Failure stress of a shear point from an ensemble of replicate shear curves
(docs/physics.md section 8, "Failure stress from an ensemble").

A single DEM shear-to-failure record scatters by 20-35 % per sample; the maximum of a smoothed
single record (:func:`micro.scenes.protocol.peak`) is biased upwards by the noise (the maximum
of noise is positive), and averaging such maxima over replicates keeps the bias. Two estimators
from R replicate curves on a common strain grid (strain from the start of shearing at the
point's sigma) avoid that:

* ``window_failure``: the mean of tau over a strain window [a, b] **fixed in advance** (not
  chosen from the data), per replicate, then over replicates. Linear in the data, so unbiased
  for its target, the window mean of the expected curve; its standard error is the standard
  deviation of the replicate values over sqrt(R) (replicates are independent; samples within a
  record are not, so the within-record scatter is never used).
* ``ensemble_peak``: the maximum of the ensemble-mean curve (trailing moving average over
  ``smoothing`` of strain), with the bootstrap bias correction theta = 2 theta_hat -
  mean(theta*_b) over B resamples of the replicates, and the bootstrap standard error. The
  maximum is a non-linear statistic: the correction removes the leading (1/R) bias term only.

``estimator_bias`` measures both, and the single-record rule, on synthetic records of a known
curve with correlated noise; ``python -m micro.scenes.failure_statistics`` prints that table
(the numbers are in docs/physics.md section 8).
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass

import numpy as np

from micro.validation import ParameterError, finite_array, positive


@dataclass(frozen=True)
class FailureEstimate:
    """A failure stress [Pa] from replicate curves: the estimate, its standard error, the
    strain it refers to (window centre or peak strain), the method, the number of replicates
    and the per-replicate values (window means; None for the ensemble peak)."""

    tau: float
    standard_error: float
    strain: float
    method: str
    replicates: int
    per_replicate: np.ndarray | None = None


def _curves(strain, curves):
    strain = finite_array("strain", strain, ndim=1)
    curves = finite_array("curves", np.atleast_2d(curves), ndim=2)
    if curves.shape[1] != strain.size:
        raise ParameterError("curves", f"array of shape {curves.shape}",
                             f"(replicates, {strain.size}) on the strain grid")
    if np.any(np.diff(strain) <= 0):
        raise ParameterError("strain", "a non-increasing grid", "strictly increasing strains")
    return strain, curves


def window_failure(strain, curves, window) -> FailureEstimate:
    """Mean tau over the strain ``window`` = (a, b), fixed in advance (module docstring)."""
    strain, curves = _curves(strain, curves)
    a, b = (float(v) for v in window)
    if not b > a:
        raise ParameterError("window", window, "(a, b) with b > a")
    inside = (strain >= a) & (strain <= b)
    if inside.sum() < 1:
        raise ParameterError("window", window,
                             f"a window holding samples of the grid [{strain[0]:g}, "
                             f"{strain[-1]:g}]")
    values = curves[:, inside].mean(axis=1)
    r = values.size
    error = float(values.std(ddof=1) / math.sqrt(r)) if r > 1 else math.nan
    return FailureEstimate(float(values.mean()), error, 0.5 * (a + b), "window", r, values)


def _smoothed_peak(strain, mean_curve, smoothing):
    first = np.searchsorted(strain, strain - smoothing, side="left")
    cumulative = np.concatenate([[0.0], np.cumsum(mean_curve)])
    index = np.arange(strain.size)
    smoothed = (cumulative[index + 1] - cumulative[first]) / (index + 1 - first)
    top = int(np.argmax(smoothed))
    return float(smoothed[top]), float(strain[top])


def ensemble_peak(strain, curves, *, smoothing: float = 0.03, bootstrap: int = 1000,
                  seed: int = 0) -> FailureEstimate:
    """Bias-corrected maximum of the smoothed ensemble-mean curve (module docstring)."""
    strain, curves = _curves(strain, curves)
    positive("smoothing", smoothing)
    r = curves.shape[0]
    peak, at = _smoothed_peak(strain, curves.mean(axis=0), smoothing)
    if r < 2:
        return FailureEstimate(peak, math.nan, at, "ensemble peak", r)
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, r, size=(int(bootstrap), r))
    resampled = np.array([_smoothed_peak(strain, curves[d].mean(axis=0), smoothing)[0]
                          for d in draws])
    return FailureEstimate(float(2.0 * peak - resampled.mean()), float(resampled.std(ddof=1)),
                           at, "ensemble peak (bootstrap bias-corrected)", r)


def synthetic_curves(replicates: int, *, noise: float = 0.3, correlation: float = 0.03,
                     samples: int = 150, strain_end: float = 0.3, seed: int = 0):
    """R synthetic shear-to-failure records: tau(gamma) / tau_peak = a rise to a peak of 1 at
    gamma = 0.05 and a softening to 0.85 (a smooth known curve), plus AR(1) noise of relative
    standard deviation ``noise`` with correlation strain ``correlation``. Returns (strain,
    curves, truth) with ``truth(a, b)`` the window mean of the noise-free curve and
    ``truth.peak`` = 1."""
    strain = np.linspace(strain_end / samples, strain_end, samples)

    def curve(g):
        rise = 1.0 - np.exp(-g / 0.012)
        return rise * (0.85 + 0.15 * np.exp(-((g - 0.05) / 0.08) ** 2))

    rng = np.random.default_rng(seed)
    phi = math.exp(-(strain[1] - strain[0]) / correlation)
    noise_field = np.empty((replicates, samples))
    noise_field[:, 0] = rng.standard_normal(replicates)
    for k in range(1, samples):
        noise_field[:, k] = phi * noise_field[:, k - 1] + math.sqrt(1 - phi * phi) * \
            rng.standard_normal(replicates)
    curves = curve(strain)[None, :] * (1.0 + noise * noise_field)
    fine = np.linspace(0.0, strain_end, 200001)

    def truth(a, b):
        inside = (fine >= a) & (fine <= b)
        return float(curve(fine[inside]).mean())

    truth.peak = float(curve(fine).max())
    return strain, curves, truth


def estimator_bias(*, trials: int = 200, replicates: int = 8, noise: float = 0.3,
                   window=(0.03, 0.09), smoothing: float = 0.03, bootstrap: int = 200,
                   seed: int = 0) -> list[dict]:
    """Relative bias (estimate / target - 1, mean over ``trials`` synthetic ensembles of
    ``replicates`` records) and its standard error for: the single-record smoothed maximum
    averaged over replicates (:func:`micro.scenes.protocol.peak` with the smallest drop, i.e.
    always the maximum), the raw ensemble-mean maximum, its bootstrap-corrected value (target:
    the peak, 1) and the window mean (target: the window mean of the curve)."""
    from micro.scenes.protocol import peak
    rows = {"single-record maximum, averaged": [], "ensemble-mean maximum": [],
            "ensemble peak, bias-corrected": [], f"window mean {window}": []}
    for trial in range(int(trials)):
        strain, curves, truth = synthetic_curves(replicates, noise=noise, seed=seed + trial)
        single = np.mean([peak(strain, c, smoothing=smoothing, drop=1e-12).tau
                          for c in curves])
        raw, _ = _smoothed_peak(strain, curves.mean(axis=0), smoothing)
        corrected = ensemble_peak(strain, curves, smoothing=smoothing, bootstrap=bootstrap,
                                  seed=trial).tau
        windowed = window_failure(strain, curves, window).tau
        values = (single / truth.peak, raw / truth.peak, corrected / truth.peak,
                  windowed / truth(*window))
        for key, value in zip(rows, values):
            rows[key].append(value - 1.0)
    return [{"estimator": key, "relative_bias": float(np.mean(v)),
             "standard_error": float(np.std(v, ddof=1) / math.sqrt(len(v))),
             "relative_spread": float(np.std(v, ddof=1))} for key, v in rows.items()]


def main(argv=None):
    from micro.cli import CommandParser, integer, real
    parser = CommandParser("python -m micro.scenes.failure_statistics", __doc__)
    parser.add_argument("--trials", type=integer(2, 100000), default=200,
                        help="synthetic ensembles per estimator")
    parser.add_argument("--replicates", type=integer(2, 1000), default=8,
                        help="records per ensemble")
    parser.add_argument("--noise", type=real(0, 5, low_open=True), default=0.3,
                        help="relative noise of one sample (AR(1), correlation strain 0.03)")
    options = parser.parse_args(argv)
    rows = estimator_bias(trials=options.trials, replicates=options.replicates,
                          noise=options.noise)
    print(f"failure-stress estimators: {options.trials} synthetic ensembles of "
          f"{options.replicates} records, noise {options.noise:.0%}")
    print("| estimator | relative bias | standard error | spread of one ensemble |")
    print("|---|---|---|---|")
    for row in rows:
        print(f"| {row['estimator']} | {row['relative_bias']:+.4f} | "
              f"{row['standard_error']:.4f} | {row['relative_spread']:.4f} |")
    print(json.dumps({"trials": options.trials, "replicates": options.replicates,
                      "noise": options.noise, "rows": rows}))


if __name__ == "__main__":
    from micro.cli import run
    sys.exit(run(main, "python -m micro.scenes.failure_statistics"))
