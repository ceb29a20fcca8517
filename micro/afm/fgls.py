"""Feasible generalised least squares of a straight line under force-dependent scatter, with a
parametric bootstrap-t for small-sample intervals. Vectorised over bootstrap replicates.

Model: y_i = a + b x_i + e_i, var(e_i) = c0 + c1 mu_i^2 (mu_i = a + b x_i): an absolute noise
floor plus a relative scatter, as in real AFM pull-off data. The variance coefficients are
fitted to the squared residuals (least squares, constrained to c0, c1 >= 0) and the weighted
line re-fitted, a fixed number of times. Standard errors are HC3 sandwich errors of the final
weighted fit (MacKinnon & White 1985), which stay honest when the estimated weights are off.
Intervals come from a parametric bootstrap-t: replicate data sets are drawn from the fitted
line and variance function, each is re-fitted by the same procedure, and the quantiles of the
studentised estimates (theta* - theta_hat) / se* replace Student's t (Efron & Tibshirani 1993,
ch. 12). With 12-40 points and 5-30 % relative scatter the plain t interval of such a fit covers
only 86-93 % instead of 95 % (measured, see micro/afm/bench.py); the bootstrap-t restores it.
"""

from __future__ import annotations

import numpy as np

ITERATIONS = 8


def _weighted_line(x, y, w):
    """Weighted least-squares line per replicate: x (n,), y (B, n), w (B, n) -> (B, 2)."""
    s = w.sum(axis=1)
    sx = (w * x).sum(axis=1)
    sxx = (w * x * x).sum(axis=1)
    sy = (w * y).sum(axis=1)
    sxy = (w * x * y).sum(axis=1)
    det = s * sxx - sx * sx
    slope = (s * sxy - sx * sy) / det
    intercept = (sy - slope * sx) / s
    return np.stack([intercept, slope], axis=1)


def _leverage(x, w):
    """Diagonal of the weighted hat matrix of a line, per replicate: (B, n)."""
    s = w.sum(axis=1, keepdims=True)
    mean = (w * x).sum(axis=1, keepdims=True) / s
    spread = (w * (x - mean) ** 2).sum(axis=1, keepdims=True)
    return np.minimum(w * (1.0 / s + (x - mean) ** 2 / spread), 1.0 - 1e-9)


def variance_coefficients(m, r2, omega):
    """c0 + c1 m fitted to r2 per replicate by weighted least squares with c0, c1 >= 0.

    ``omega`` = 1 / v_previous^2: a squared Gaussian residual has variance 2 sigma^4, so these
    weights make the variance regression efficient (unweighted, the few high-force points would
    dominate it). Active set on two unknowns: if one coefficient comes out negative it is set to
    zero and the other refitted alone."""
    s = omega.sum(axis=1)
    m_mean = (omega * m).sum(axis=1) / s
    r_mean = (omega * r2).sum(axis=1) / s
    dm = m - m_mean[:, None]
    c1 = (omega * dm * (r2 - r_mean[:, None])).sum(axis=1) / np.maximum(
        (omega * dm * dm).sum(axis=1), 1e-300)
    c0 = r_mean - c1 * m_mean
    slope_only = c0 < 0
    c1 = np.where(slope_only, (omega * m * r2).sum(axis=1)
                  / np.maximum((omega * m * m).sum(axis=1), 1e-300), c1)
    c0 = np.where(slope_only, 0.0, c0)
    floor_only = c1 < 0
    c0 = np.where(floor_only, r_mean, c0)
    c1 = np.where(floor_only, 0.0, c1)
    return c0, c1


def fgls_line(x, y):
    """FGLS line fit of every row of ``y`` (B, n) against ``x`` (n,).

    Returns ``(coefficients (B, 2) = (a, b), covariance (B, 2, 2) HC3, variance (B, n),
    variance_coefficients (B, 2) = (c0, c1), whitened residuals (B, n))``.
    """
    x = np.asarray(x, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    weights = np.ones_like(y)
    omega = np.ones_like(y)
    for _ in range(ITERATIONS):
        coefficients = _weighted_line(x, y, weights)
        mu = coefficients[:, :1] + coefficients[:, 1:] * x
        # squared residuals are shrunk by (1 - h_i) at high-leverage points: undo it
        corrected = (y - mu) ** 2 / (1.0 - _leverage(x, weights))
        c0, c1 = variance_coefficients(mu * mu, corrected, omega)
        variance = c0[:, None] + c1[:, None] * mu * mu
        floor = 1e-6 * np.maximum(((y - mu) ** 2).mean(axis=1), np.finfo(float).tiny)
        variance = np.maximum(variance, floor[:, None])
        weights = 1.0 / variance
        omega = weights * weights
    coefficients = _weighted_line(x, y, weights)
    mu = coefficients[:, :1] + coefficients[:, 1:] * x
    root = np.sqrt(weights)
    design = root[:, :, None] * np.stack([np.ones_like(x), x], axis=1)[None]
    whitened = root * (y - mu)
    bread = np.linalg.inv(np.einsum("bni,bnj->bij", design, design))
    leverage = np.einsum("bni,bij,bnj->bn", design, bread, design)
    meat = np.einsum("bni,bn,bnj->bij", design,
                     whitened**2 / np.maximum(1.0 - leverage, 1e-12) ** 2, design)
    covariance = bread @ meat @ bread
    return coefficients, covariance, variance, np.stack([c0, c1], axis=1), whitened


def tomas_parameters(coefficients, covariance):
    """(a, b) -> (f0, kappa) = (a / (1 + b), b) with delta-method standard errors."""
    a, b = coefficients[:, 0], coefficients[:, 1]
    f0 = a / (1.0 + b)
    gradient = np.stack([1.0 / (1.0 + b), -a / (1.0 + b) ** 2], axis=1)
    f0_var = np.einsum("bi,bij,bj->b", gradient, covariance, gradient)
    return np.stack([f0, b], axis=1), np.stack([np.sqrt(f0_var), np.sqrt(covariance[:, 1, 1])],
                                               axis=1), gradient


def bootstrap_t_intervals(x, y, confidence, replicates=2000, seed=0):
    """FGLS fit of (f0, kappa) with bootstrap-t intervals.

    Returns a dict with ``theta`` (f0, kappa), ``stderr``, ``covariance`` of (f0, kappa),
    ``intervals`` (2, 2), ``variance_coefficients`` (c0, c1) and ``whitened`` residuals.
    """
    coefficients, covariance, variance, variance_coefficients, whitened = fgls_line(x, y)
    theta, stderr, gradient = tomas_parameters(coefficients, covariance)
    rng = np.random.default_rng(seed)
    mu = coefficients[0, 0] + coefficients[0, 1] * np.asarray(x, float)
    samples = mu + np.sqrt(variance[0]) * rng.standard_normal((replicates, mu.size))
    boot_coefficients, boot_covariance, _, _, _ = fgls_line(x, samples)
    boot_theta, boot_stderr, _ = tomas_parameters(boot_coefficients, boot_covariance)
    studentised = (boot_theta - theta) / boot_stderr
    alpha = 1.0 - confidence
    low_q, high_q = np.quantile(studentised, [alpha / 2, 1 - alpha / 2], axis=0)
    intervals = np.stack([theta[0] - high_q * stderr[0], theta[0] - low_q * stderr[0]], axis=1)
    jacobian = np.array([gradient[0], [0.0, 1.0]])
    return {
        "theta": theta[0], "stderr": stderr[0],
        "covariance": jacobian @ covariance[0] @ jacobian.T,
        "intervals": intervals, "variance_coefficients": variance_coefficients[0],
        "whitened": whitened[0],
    }
