"""Least-squares line y = a + b x with Student-t intervals (one function for every linear locus
fit: :mod:`homogenize.yield_locus`, :mod:`studies.calibration`, :mod:`studies.cohesion_vs_adhesion`,
:mod:`studies.pipeline.cli`).

For n points (x_i, y_i), xbar and ybar the means, Sxx = sum (x_i - xbar)^2:

* ordinary least squares: b = sum (x_i - xbar)(y_i - ybar) / Sxx, a = ybar - b xbar
  (computed by :func:`scipy.stats.linregress`);
* residual standard deviation s_res = sqrt(RSS / (n - 2)), RSS = sum (y_i - a - b x_i)^2;
* standard errors se_b = s_res / sqrt(Sxx), se_a = se_b sqrt(sum x_i^2 / n)
  (linregress's ``stderr`` and ``intercept_stderr``);
* intervals at the two-sided confidence level conf: estimate -+ t se with
  t = t_{(1 + conf) / 2, n - 2}, the Student-t quantile with n - 2 degrees of freedom;
* prediction interval of a new y at x0: a + b x0 -+ h,
  h = t s_res sqrt(1 + 1/n + (x0 - xbar)^2 / Sxx) (:func:`prediction_half_width`).

Needs n >= 3 distinct-enough points for the intervals (n - 2 >= 1 degrees of freedom); with
n = 2 the standard errors are 0 and t is NaN (linregress's convention), so the intervals are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats


def t_quantile(confidence: float, n: int) -> float:
    """t_{(1 + conf) / 2, n - 2}: the two-sided Student-t factor of a line fit to n points."""
    return stats.t.ppf(0.5 + confidence / 2, n - 2)


def prediction_half_width(x0, x, residual_std: float, confidence: float = 0.95):
    """Half width h = t s_res sqrt(1 + 1/n + (x0 - xbar)^2 / Sxx) of the prediction interval of
    a new y at x0 (scalar or array) about a line fitted to the abscissae ``x`` with residual
    standard deviation ``residual_std`` (module doc)."""
    x = np.asarray(x, dtype=float)
    n = x.size
    spread = np.sum((x - x.mean())**2)
    t = t_quantile(confidence, n)
    return t * residual_std * np.sqrt(1 + 1 / n + (np.asarray(x0, dtype=float) - x.mean())**2
                                      / spread)


@dataclass(frozen=True)
class LineFit:
    """y = intercept + slope x fitted by least squares (module doc for the equations):
    estimates, standard errors, their t intervals at ``confidence``, the t factor, the
    residual standard deviation s_res, the correlation coefficient r and the abscissae x."""

    intercept: float
    slope: float
    intercept_stderr: float
    slope_stderr: float
    intercept_interval: tuple[float, float]
    slope_interval: tuple[float, float]
    t: float
    residual_std: float
    rvalue: float
    confidence: float
    x: np.ndarray

    def prediction_interval(self, x0):
        """(low, high) of a new y at x0 (scalar or array): a + b x0 -+ h (module doc)."""
        centre = self.intercept + self.slope * np.asarray(x0, dtype=float)
        half = prediction_half_width(x0, self.x, self.residual_std, self.confidence)
        return centre - half, centre + half


def line_fit(x, y, confidence: float = 0.95) -> LineFit:
    """Least-squares line y = a + b x with t intervals of a and b at ``confidence`` (module doc).

    ``x`` and ``y`` are sequences of n >= 2 numbers (n >= 3 for finite intervals).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    fit = stats.linregress(x, y)
    t = t_quantile(confidence, x.size)
    a, b = fit.intercept, fit.slope
    se_a, se_b = fit.intercept_stderr, fit.stderr
    residual = y - (a + b * x)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_res = float(np.sqrt(residual @ residual / (x.size - 2))) if x.size > 2 else float("nan")
    return LineFit(intercept=a, slope=b, intercept_stderr=se_a, slope_stderr=se_b,
                   intercept_interval=(a - t * se_a, a + t * se_a),
                   slope_interval=(b - t * se_b, b + t * se_b), t=t, residual_std=s_res,
                   rvalue=fit.rvalue, confidence=float(confidence), x=x)
