"""Benchmark of the pull-off fit: accuracy and interval coverage against the noise level.

``python -m micro.afm.bench [--replicates 200] [--points 25]`` (exit statuses: ``docs/cli.md``)

For each relative noise level (with a 0.5 nN absolute floor and 3 % preload scatter, the noise
model of :mod:`micro.afm.data`) and each uncertainty mode (per-point sigmas given / estimated
from the data), fits seeded synthetic data of the Table 1, simulation 3 law (f0 = 5 nN,
kappa = 0.8, kc = 8e8 N/m) and prints a Markdown table: root-mean-square relative error of f0
and kc, median relative standard error, the empirical coverage of the 95 % intervals and the
wall time per fit. kc = kappa k1 k2 / (k2 - k1 - kappa k1) has a heavy upper tail as kappa
nears (k2 - k1)/k1 = 1, so its rms error is dominated by a few samples; the median absolute
error and the (asymmetric) intervals describe it better. The last line is a JSON object with the same figures.
"""

from __future__ import annotations

import json
import sys
import time
import warnings

import numpy as np

from micro.afm.data import NoiseModel, synthetic_pull_off
from micro.afm.fit import AdhesionFitError, fit_pull_off
from micro.cli import CommandParser, integer
from micro.cli import run as run_command
from micro.contact.parameters import LudingParameters

TRUTH = LudingParameters(k1=1e8, k2=2e8, kc=8e8, f0=5e-9)
LEVELS = (0.02, 0.05, 0.1, 0.2, 0.3)
#: fewest points of a data set: 2 line parameters + the 2-parameter noise model + 1
MIN_POINTS = 5


def run(replicates: int, points: int, levels=LEVELS):
    preload = np.geomspace(1e-8, 4e-7, points)
    rows = []
    for given in (True, False):
        for level in levels:
            noise = NoiseModel(relative=level, absolute=5e-10, preload_relative=0.03)
            f0_error, kc_error, f0_se, kc_se, hits, failures = [], [], [], [], np.zeros(3), 0
            start = time.perf_counter()
            for seed in range(replicates):
                data = synthetic_pull_off(TRUTH, preload, noise, seed=seed, with_sigma=given)
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        fit = fit_pull_off(data, None, TRUTH.k1, TRUTH.k2)
                except AdhesionFitError:
                    failures += 1  # slope beyond (k2 - k1)/k1: no finite kc for that sample
                    continue
                f0_error.append(fit.f0 / TRUTH.f0 - 1)
                kc_error.append(fit.kc / TRUTH.kc - 1)
                f0_se.append(fit.f0_stderr / fit.f0)
                kc_se.append(fit.kc_stderr / fit.kc)
                hits += [fit.f0_interval[0] <= TRUTH.f0 <= fit.f0_interval[1],
                         fit.kappa_interval[0] <= TRUTH.kappa <= fit.kappa_interval[1],
                         fit.kc_interval[0] <= TRUTH.kc <= fit.kc_interval[1]]
            elapsed = time.perf_counter() - start
            done = replicates - failures
            rows.append({
                "uncertainty": "given" if given else "estimated", "relative_noise": level,
                "f0_rms_error": float(np.sqrt(np.mean(np.square(f0_error)))),
                "kc_rms_error": float(np.sqrt(np.mean(np.square(kc_error)))),
                "kc_median_abs_error": float(np.median(np.abs(kc_error))),
                "f0_median_stderr": float(np.median(f0_se)),
                "kc_median_stderr": float(np.median(kc_se)),
                "f0_coverage": hits[0] / done, "kappa_coverage": hits[1] / done,
                "kc_coverage": hits[2] / done, "no_finite_kc": failures,
                "ms_per_fit": 1e3 * elapsed / replicates})
    return rows


def main(argv=None):
    parser = CommandParser("python -m micro.afm.bench", __doc__.splitlines()[0])
    parser.add_argument("--replicates", type=integer(1, 100000), default=200,
                        help="seeded synthetic data sets per noise level and uncertainty mode")
    parser.add_argument("--points", type=integer(MIN_POINTS, 10000), default=25,
                        help=f"preloads per data set, >= {MIN_POINTS} (the fit without given "
                             "uncertainties also estimates the noise model)")
    options = parser.parse_args(argv)
    rows = run(options.replicates, options.points)
    print(f"pull-off fit, {options.points} points, {options.replicates} replicates per row, "
          f"truth f0 = 5 nN, kc = 8e8 N/m (kappa = 0.8)\n")
    print("| sigmas | rel. noise | f0 rms err | kc rms err | kc median abs err | f0 med. se "
          "| kc med. se | cover f0 | cover kappa/kc | no finite kc | ms/fit |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['uncertainty']} | {r['relative_noise']:.0%} | {r['f0_rms_error']:.1%} "
              f"| {r['kc_rms_error']:.1%} | {r['kc_median_abs_error']:.1%} "
              f"| {r['f0_median_stderr']:.1%} "
              f"| {r['kc_median_stderr']:.1%} | {r['f0_coverage']:.3f} "
              f"| {r['kappa_coverage']:.3f} | {r['no_finite_kc']} | {r['ms_per_fit']:.1f} |")
    print(json.dumps({"replicates": options.replicates, "points": options.points, "rows": rows}))


if __name__ == "__main__":
    sys.exit(run_command(main, "python -m micro.afm.bench"))
