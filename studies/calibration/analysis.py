"""The analysis of :mod:`studies.calibration`'s evaluations: the line of a replicated test's
shear points with intervals over its packings (for any sign of c and phi, which the search
needs), the least-squares line of one set of points with its t intervals, and the search's
:class:`~studies.calibration.search.Observation` of an evaluation. The full yield locus of an
evaluation is :func:`studies.pipeline.runs.evaluate_replicated`'s (in
:mod:`studies.calibration.runs`).
"""

from __future__ import annotations

import math

import numpy as np

from scipy import stats

from homogenize.linear_fit import line_fit
from studies.calibration.search import Observation


def line_locus(sigma, tau, confidence: float = 0.95) -> dict:
    """Least-squares line tau = c + sigma tan(phi_lin) with t intervals (as in
    :func:`homogenize.yield_locus.evaluate`) and standard errors, for any sign of c and phi."""
    sigma, tau = np.asarray(sigma, dtype=float), np.asarray(tau, dtype=float)
    fit = line_fit(sigma, tau, confidence)
    b, c = float(fit.slope), float(fit.intercept)
    se_b, se_c = float(fit.slope_stderr), float(fit.intercept_stderr)
    return {"cohesion": c, "phi_lin": math.degrees(math.atan(b)),
            "cohesion_interval": fit.intercept_interval,
            "phi_lin_interval": tuple(math.degrees(math.atan(v)) for v in fit.slope_interval),
            "cohesion_se": se_c, "phi_lin_se": math.degrees(se_b / (1.0 + b * b))}


def packing_line(sigma, packing_tau, confidence: float = 0.95) -> dict:
    """The line tau = c + sigma tan(phi_lin) of a replicated test, with Student-t intervals
    over its packings: per packing p the least-squares line through its failure stresses
    ``packing_tau[p]`` [Pa] (each its mean over the packing's snapshots) at the points' measured
    ``sigma`` [Pa], then c and b = tan(phi_lin) as the means over the P packings with the
    standard errors s / sqrt(P) and t_{P-1} intervals. The packing is the independent unit: the
    points of one packing share its state and move together, an error common to them that the
    scatter of four points about their line cannot show (docs/results.md section 9). The
    means equal the line through the points' means. With one packing: :func:`line_locus` of
    its points (t over the points, two degrees of freedom), ``per_packing`` False."""
    sigma = np.asarray(sigma, dtype=float)
    packing_tau = np.atleast_2d(np.asarray(packing_tau, dtype=float))
    if packing_tau.shape[0] < 2:
        return {**line_locus(sigma, packing_tau[0], confidence), "per_packing": False}
    slopes, intercepts = np.polyfit(sigma, packing_tau.T, 1)     # one line per packing
    n = slopes.size
    t = float(stats.t.ppf(0.5 + confidence / 2.0, n - 1))
    b, c = float(slopes.mean()), float(intercepts.mean())
    se_b = float(slopes.std(ddof=1)) / math.sqrt(n)
    se_c = float(intercepts.std(ddof=1)) / math.sqrt(n)
    return {"cohesion": c, "phi_lin": math.degrees(math.atan(b)),
            "cohesion_interval": (c - t * se_c, c + t * se_c),
            "phi_lin_interval": (math.degrees(math.atan(b - t * se_b)),
                                 math.degrees(math.atan(b + t * se_b))),
            "cohesion_se": se_c, "phi_lin_se": math.degrees(se_b / (1.0 + b * b)),
            "per_packing": True}


def observation_of(x, result: dict) -> tuple[Observation, dict | None]:
    """The search's view of a stored evaluation (its :func:`packing_line`), and that line
    (None if the evaluation failed)."""
    if result.get("error"):
        return Observation(tuple(x)), None
    line = result["line"]
    keys = ("cohesion", "phi_lin")
    return Observation(tuple(x), y=tuple(line[k] for k in keys),
                       low=tuple(line[f"{k}_interval"][0] for k in keys),
                       high=tuple(line[f"{k}_interval"][1] for k in keys),
                       se=tuple(line[f"{k}_se"] for k in keys)), line
