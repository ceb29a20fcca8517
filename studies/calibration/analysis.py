"""The analysis of :mod:`studies.calibration`'s evaluations: the least-squares line of the
shear points with its t intervals (for any sign of c and phi, which the search needs), the
search's :class:`~studies.calibration.search.Observation` of an evaluation, and the full yield
locus (:func:`homogenize.yield_locus.evaluate`) where it is a valid Mohr-Coulomb locus.
"""

from __future__ import annotations

import math

import numpy as np

from homogenize.linear_fit import line_fit
from homogenize.yield_locus import evaluate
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


def observation_of(x, result: dict) -> tuple[Observation, dict | None]:
    """The search's view of a stored evaluation, and the line locus (None if it failed)."""
    if result.get("error"):
        return Observation(tuple(x)), None
    line = line_locus(result["sigma"], result["tau"])
    keys = ("cohesion", "phi_lin")
    return Observation(tuple(x), y=tuple(line[k] for k in keys),
                       low=tuple(line[f"{k}_interval"][0] for k in keys),
                       high=tuple(line[f"{k}_interval"][1] for k in keys),
                       se=tuple(line[f"{k}_se"] for k in keys)), line


def full_locus(result: dict):
    """:func:`homogenize.yield_locus.evaluate` of the evaluation (the linearised locus only is
    used, so a preshear point above it is accepted), or (None, why) where it is no valid
    Mohr-Coulomb locus."""
    points = list(zip(result["sigma"].tolist(), result["tau"].tolist()))
    try:
        return evaluate(tuple(result["preshear"]), points, above_tolerance=np.inf), None
    except ValueError as error:
        return None, str(error)
