"""Fitting AFM pull-off data to the adhesion parameters f0 and kc of the Luding law.

Model (docs/physics.md section 4). For the constant-k2 law the pull-off force against the preload is
Tomas' line::

    |f_pull| = (1 + kappa) f0 + kappa F_N,   kappa = kc (k2 - k1) / (k1 (k2 + kc))
    =>  kc = kappa k1 k2 / (k2 - k1 - kappa k1)        (finite only if k2 - k1 > kappa k1)

With phi_f given, k2 grows with delta_max and the pull-off saturates past the plastic flow limit;
then f0 and kc are fitted directly to the full non-linear closed form
(:func:`micro.contact.pull_off_force`).

Uncertainties
-------------
* Per-point uncertainties given (``pull_off_sigma``, optionally ``preload_sigma``): a weighted
  errors-in-variables fit (orthogonal distance regression: the true preloads are fitted as latent
  variables, residuals ``(y - g(x*))/sigma_y`` and ``(x - x*)/sigma_x``), solved with
  ``scipy.optimize.least_squares``. The covariance is ``(J^T J)^-1`` of the parameter block
  (absolute sigma); it is scaled by the reduced chi-square only when the chi-square test rejects
  the given uncertainties at the 1 % level (they then underestimate the scatter).
* No uncertainties given: the scatter of real AFM data grows with the force, so a constant-
  variance fit would give dishonest errors. The variance function
  ``sigma^2(mu) = s_abs^2 + (s_rel mu)^2`` (mu the fitted pull-off) is estimated from the squared
  residuals (non-negative least squares) and the weighted fit iterated to convergence (feasible
  generalised least squares, :mod:`micro.afm.fgls`); standard errors are HC3 sandwich errors.
  For the line the intervals come from a parametric bootstrap-t (plain t intervals of an FGLS
  fit cover only 86-93 % at 12-40 points); for the full model they are t intervals with the
  HC3 errors (measured: 91 % for f0 and 93 % for kc over 100 replicates of 25 points with
  10 % scatter, so slightly below nominal). Errors in the preload are then absorbed into the effective pull-off variance.
* Intervals otherwise: Student t with n - p degrees of freedom. The kc interval is the monotone
  map of the kappa interval (infinite upper end if it reaches the limit), kc's standard error
  the delta method.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats

from micro.afm.data import PullOffData
from micro.afm.fgls import variance_coefficients, bootstrap_t_intervals
from micro.contact.closed_form import pull_off_force, pull_off_force_unchecked
from micro.contact.parameters import LudingParameters
from micro.validation import InputError, ParameterError, finite, positive


class AdhesionFitError(InputError):
    """The data admit no physical (f0, kc) for the given k1, k2 (the message says why)."""


def kappa_limit(k1: float, k2: float) -> float:
    """The largest slope the constant-k2 law can produce, (k2 - k1) / k1 (kc -> infinity)."""
    return (k2 - k1) / k1


def kc_from_kappa(kappa: float, k1: float, k2: float) -> float:
    """kc = kappa k1 k2 / (k2 - k1 - kappa k1) [N/m]; AdhesionFitError when no finite kc exists."""
    limit = kappa_limit(k1, k2)
    if kappa >= limit:
        raise AdhesionFitError(
            f"slope kappa = {kappa:.4g} admits no finite kc: kc = kappa k1 k2 / (k2 - k1 - kappa "
            f"k1) needs k2 - k1 > kappa k1, i.e. kappa < (k2 - k1)/k1 = {limit:.4g} for k1 = "
            f"{k1:.4g} N/m, k2 = {k2:.4g} N/m. The pull-off grows faster with the preload than "
            f"this k2/k1 allows: a larger k2 (more plastic flattening) is needed.")
    if kappa < 0:
        raise AdhesionFitError(
            f"slope kappa = {kappa:.4g} < 0: the pull-off falls with the preload, which no kc >= 0 "
            f"supports (load-dependent adhesion needs kappa >= 0)")
    return kappa * k1 * k2 / (k2 - k1 - kappa * k1)


@dataclass(frozen=True)
class PullOffFit:
    """Result of :func:`fit_pull_off`. Forces in N, stiffnesses in N/m, intervals (low, high)."""

    f0: float
    kc: float
    kappa: float
    f0_stderr: float
    kc_stderr: float
    kappa_stderr: float
    f0_interval: tuple[float, float]
    kc_interval: tuple[float, float]
    kappa_interval: tuple[float, float]
    confidence: float
    k1: float
    k2: float
    phi_f: float | None
    a12: float | None
    model: str  # "tomas-line" or "luding-full"
    uncertainty: str  # "given" or "estimated"
    noise_relative: float | None
    noise_absolute: float | None
    chi2_reduced: float
    dof: int
    p_value: float
    covariance_scaled: bool
    linearity_p_value: float | None
    standardized_residuals: np.ndarray = field(repr=False)
    covariance: np.ndarray = field(repr=False)  # of (f0 [N], kc [N/m])
    data: PullOffData = field(repr=False)

    def contact_parameters(self, **kwargs) -> LudingParameters:
        """The fitted law as LudingParameters (extra keywords, e.g. restitution, passed on)."""
        return LudingParameters(k1=self.k1, k2=self.k2, kc=self.kc, f0=self.f0,
                                phi_f=self.phi_f, **kwargs)

    def predict(self, preload):
        """Fitted mean pull-off [N] at ``preload`` [N]."""
        return pull_off_force(self.contact_parameters(), np.asarray(preload, float), self.a12)

    def band(self, preload):
        """Pointwise confidence band (low, high) [N] of the fitted mean pull-off.

        Line model: var(a + b x) from the (f0, kappa) covariance by the delta method.
        """
        preload = np.asarray(preload, dtype=float)
        theta = np.array([self.f0, self.kc])
        cov = self.covariance
        step = 1e-6 * np.maximum(np.abs(theta), [1e-3 * max(self.f0, 1e-30), 1e-3 * self.k1])
        gradient = np.empty((2, preload.size))
        for index in range(2):
            up, down = theta.copy(), theta.copy()
            up[index] += step[index]
            down[index] = max(down[index] - step[index], 0.0)
            gradient[index] = (_pull_off(self, up, preload) - _pull_off(self, down, preload)) / (
                up[index] - down[index])
        stderr = np.sqrt(np.einsum("in,ij,jn->n", gradient, cov, gradient))
        t = stats.t.ppf(0.5 + self.confidence / 2, self.dof)
        mean = self.predict(preload)
        return mean - t * stderr, mean + t * stderr

    def to_dict(self) -> dict:
        """JSON-ready summary (SI units)."""
        keys = ["f0", "kc", "kappa", "f0_stderr", "kc_stderr", "kappa_stderr", "confidence",
                "k1", "k2", "phi_f", "a12", "model", "uncertainty", "noise_relative",
                "noise_absolute", "chi2_reduced", "dof", "p_value", "covariance_scaled",
                "linearity_p_value"]
        result = {key: getattr(self, key) for key in keys}
        for key in ("f0_interval", "kc_interval", "kappa_interval"):
            result[key] = [float(v) for v in getattr(self, key)]
        result["points"] = len(self.data)
        return result


def _pull_off(fit, theta, preload):
    params = LudingParameters(k1=fit.k1, k2=fit.k2, kc=theta[1], f0=theta[0], phi_f=fit.phi_f)
    return pull_off_force(params, preload, fit.a12)


def _sandwich_hc3(jac, residual):
    """Heteroscedasticity-consistent (HC3, MacKinnon & White 1985) covariance of a weighted fit.

    bread = (J^T J)^-1, meat = sum_i J_i J_i^T u_i^2 / (1 - h_i)^2 with whitened residuals u_i and
    leverages h_i = J_i bread J_i^T. It stays honest when the estimated weights are off."""
    bread = np.linalg.pinv(jac.T @ jac)
    leverage = np.einsum("ij,jk,ik->i", jac, bread, jac)
    weight = residual**2 / np.maximum(1.0 - leverage, 1e-12) ** 2
    meat = (jac * weight[:, None]).T @ jac
    return bread @ meat @ bread


def _least_squares(model, theta0, x, y, sigma_y, sigma_x, bounds, robust=False):
    """Weighted (and, with sigma_x, errors-in-variables) fit; returns theta, cov, chi2, dof."""
    p = len(theta0)
    n = x.size
    lower, upper = bounds
    if sigma_x is None:
        def residuals(theta):
            return (y - model(x, theta)) / sigma_y
        start, lo, hi = np.asarray(theta0, float), lower, upper
    else:
        def residuals(z):
            theta, latent = z[:p], z[p:]
            return np.concatenate([(y - model(latent, theta)) / sigma_y, (x - latent) / sigma_x])
        start = np.concatenate([theta0, x])
        lo = np.concatenate([lower, np.full(n, -np.inf)])
        hi = np.concatenate([upper, np.full(n, np.inf)])
    start = np.clip(start, lo, hi)
    solution = optimize.least_squares(residuals, start, bounds=(lo, hi), jac="3-point",
                                      method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12,
                                      gtol=1e-12, max_nfev=2000)
    jac = solution.jac
    covariance = np.linalg.pinv(jac.T @ jac)[:p, :p]
    if robust and sigma_x is None:
        covariance = _sandwich_hc3(jac, solution.fun)
    chi2 = float(np.sum(solution.fun[:n] ** 2) + (np.sum(solution.fun[n:] ** 2)
                                                   if sigma_x is not None else 0.0))
    return solution.x[:p], covariance, chi2, n - p, solution.fun[:n]


def _variance_function(mu, residual, previous):
    """sigma(mu) from s_abs^2 + s_rel^2 mu^2 fitted to squared residuals, weighted by
    1/previous^4 (see micro.afm.fgls); returns (sigma, (s_abs^2, s_rel^2))."""
    c0, c1 = variance_coefficients((mu * mu)[None], (residual * residual)[None],
                                    (previous ** -4.0)[None])
    variance = c0[0] + c1[0] * mu * mu
    floor = 1e-6 * max(np.mean(residual**2), np.finfo(float).tiny)
    return np.sqrt(np.maximum(variance, floor)), (float(c0[0]), float(c1[0]))


def fit_pull_off(preload, pull_off, k1: float, k2: float, *, pull_off_sigma=None,
                 preload_sigma=None, phi_f: float | None = None, a12: float | None = None,
                 confidence: float = 0.95, max_iterations: int = 50,
                 bootstrap_replicates: int = 2000, bootstrap_seed: int = 0) -> PullOffFit:
    """Fit f0 and kc (and kappa) to pull-off forces measured against preload.

    Parameters
    ----------
    preload, pull_off : array_like [N]
        Preload F_N and pull-off |f_pull| as positive magnitudes, or a PullOffData as
        ``preload`` (then ``pull_off`` may be None and its uncertainties are used). Finite
        and at most 1 N (``micro.afm.data.MAX_FORCE``; ParameterError otherwise).
    k1, k2 : float [N/m]
        Loading and (maximal) un/reloading stiffness, from force-distance curves or assumed;
        k2 > k1 (load-dependent adhesion needs plastic flattening).
    pull_off_sigma, preload_sigma : array_like [N], optional
        Standard uncertainties per point (see the module doc for what happens without them).
    phi_f, a12 : float, optional
        Plasticity depth [-] and 2 a1 a2/(a1 + a2) [m]: fit the full non-linear model.
    confidence : float
        Level of the intervals, in (0, 1).
    max_iterations : int
        FGLS iterations of the non-linear model without given uncertainties.
    bootstrap_replicates, bootstrap_seed : int
        Parametric bootstrap-t of the line model without given uncertainties (reproducible).
    """
    if isinstance(preload, PullOffData):
        data = preload
        # checked again before any linear algebra: its arrays can be changed in place
        PullOffData(data.preload, data.pull_off, data.preload_sigma, data.pull_off_sigma)
    else:
        data = PullOffData(preload, pull_off, preload_sigma, pull_off_sigma)
    k1 = positive("k1", k1)
    k2 = finite("k2", k2)
    if not k2 > k1:
        raise ParameterError("k2", k2, f"> k1 = {k1:g} (load-dependent adhesion needs k2 > k1)")
    if not 0 < finite("confidence", confidence) < 1:
        raise ParameterError("confidence", confidence, "in (0, 1)")
    if phi_f is not None:
        LudingParameters(k1=k1, k2=k2, kc=0.0, phi_f=phi_f)  # validates phi_f
        if a12 is None:
            raise ParameterError("a12", a12, "given (a positive length in m) when phi_f is given")
        positive("a12", a12)
    given = data.pull_off_sigma is not None
    parameters = 2
    needed = parameters + 1 if given else parameters + 3
    if len(data) < needed:
        raise ParameterError(
            "preload", f"{len(data)} points",
            f"at least {needed} points to fit {parameters} parameters"
            + ("" if given else " and estimate the noise model (s_abs, s_rel)"))

    # dimensionless working units: forces by a typical pull-off, kc by k1
    scale = float(np.median(data.pull_off)) or float(np.max(data.pull_off)) or 1.0
    x = data.preload / scale
    y = data.pull_off / scale
    sigma_x = None if data.preload_sigma is None else data.preload_sigma / scale

    if phi_f is None:
        def model(preload_nd, theta):  # theta = (f0, kappa)
            return (1 + theta[1]) * theta[0] + theta[1] * preload_nd
        bounds = (np.full(2, -np.inf), np.full(2, np.inf))
        slope, intercept = np.polyfit(x, y, 1)
        theta0 = np.array([intercept / (1 + slope), slope])
    else:
        def model(preload_nd, theta):  # theta = (f0, kc / k1)
            params = LudingParameters(k1=k1, k2=k2, kc=max(theta[1], 0.0) * k1,
                                      f0=max(theta[0], 0.0) * scale, phi_f=phi_f)
            # unchecked: the latent preloads of errors-in-variables may step below 0
            return pull_off_force_unchecked(params, preload_nd * scale, a12) / scale
        bounds = (np.zeros(2), np.full(2, np.inf))
        slope, intercept = np.polyfit(x[: max(3, len(x) // 2)], y[: max(3, len(x) // 2)], 1)
        kappa0 = float(np.clip(slope, 1e-3, 0.9 * kappa_limit(k1, k2)))
        theta0 = np.array([max(intercept / (1 + kappa0), 1e-3),
                           kc_from_kappa(kappa0, k1, k2) / k1])

    noise = (None, None)
    intervals = None  # bootstrap-t intervals of (f0, kappa) in working units, when used
    if given:
        sigma_y = data.pull_off_sigma / scale
        theta, cov, chi2, dof, _ = _least_squares(model, theta0, x, y, sigma_y, sigma_x, bounds)
        p_value = float(stats.chi2.sf(chi2, dof))
        scaled = p_value < 0.01
        if scaled:
            cov = cov * chi2 / dof
            warnings.warn(f"the given uncertainties underestimate the scatter (reduced "
                          f"chi-square {chi2 / dof:.3g}, p = {p_value:.2g}); the covariance is "
                          f"scaled by it", stacklevel=2)
    elif phi_f is None:
        line = bootstrap_t_intervals(x, y, confidence, replicates=bootstrap_replicates,
                                     seed=bootstrap_seed)
        theta, cov, intervals = line["theta"], line["covariance"], line["intervals"]
        c0, c1 = line["variance_coefficients"]
        sigma_y = np.sqrt(np.maximum(c0 + c1 * model(x, theta) ** 2, 1e-300))
        dof = x.size - parameters
        chi2 = float(np.sum(((y - model(x, theta)) / sigma_y) ** 2))
        p_value, scaled = float("nan"), True  # the variance model was fitted to the residuals
        noise = (math.sqrt(c1), math.sqrt(c0) * scale)
    else:
        theta, _, _, _, _ = _least_squares(model, theta0, x, y, np.ones_like(y), None, bounds)
        sigma_y = np.ones_like(y)
        for _ in range(max_iterations):
            residual = y - model(x, theta)
            sigma_y, coefficients = _variance_function(model(x, theta), residual, sigma_y)
            new_theta, cov, chi2, dof, _ = _least_squares(model, theta, x, y, sigma_y, None,
                                                          bounds, robust=True)
            converged = np.allclose(new_theta, theta, rtol=1e-10, atol=1e-12)
            theta = new_theta
            if converged:
                break
        p_value, scaled = float("nan"), True
        noise = (math.sqrt(coefficients[1]), math.sqrt(coefficients[0]) * scale)

    residual = (y - model(x, theta)) / sigma_y
    t = float(stats.t.ppf(0.5 + confidence / 2, dof))
    stderr = np.sqrt(np.diag(cov))
    if phi_f is None:
        f0, kappa = theta[0] * scale, float(theta[1])
        f0_stderr, kappa_stderr = stderr[0] * scale, float(stderr[1])
        kappa_interval = (kappa - t * kappa_stderr, kappa + t * kappa_stderr)
        if intervals is not None:
            kappa_interval = tuple(intervals[1])
        kc = kc_from_kappa(kappa, k1, k2)
        derivative = k1 * k2 * (k2 - k1) / (k2 - k1 - kappa * k1) ** 2
        kc_stderr = derivative * kappa_stderr
        limit = kappa_limit(k1, k2)
        low = kc_from_kappa(max(kappa_interval[0], 0.0), k1, k2)
        high = math.inf if kappa_interval[1] >= limit else kc_from_kappa(kappa_interval[1], k1, k2)
        kc_interval = (low, high)
        # covariance of (f0, kc) for the band, by the delta method
        jac = np.array([[scale, 0.0], [0.0, derivative]])
        cov_f0_kc = jac @ cov @ jac.T
        linearity = _linearity_p_value(x, y, sigma_y, absolute=given)
    else:
        f0, kc = theta[0] * scale, theta[1] * k1
        f0_stderr, kc_stderr = stderr[0] * scale, stderr[1] * k1
        kc_interval = (max(kc - t * kc_stderr, 0.0), kc + t * kc_stderr)
        kappa = kc * (k2 - k1) / (k1 * (k2 + kc))  # low-load slope
        dkappa = (k2 - k1) * k2 / (k1 * (k2 + kc) ** 2)
        kappa_stderr = dkappa * kc_stderr
        kappa_interval = tuple(c * (k2 - k1) / (k1 * (k2 + c)) for c in kc_interval)
        cov_f0_kc = np.diag([scale, k1]) @ cov @ np.diag([scale, k1])
        linearity = None
    f0_interval = (f0 - t * f0_stderr, f0 + t * f0_stderr)
    if intervals is not None:
        f0_interval = tuple(intervals[0] * scale)
    if linearity is not None and linearity < 0.01:
        warnings.warn(f"the pull-off data curve away from Tomas' line (quadratic term p = "
                      f"{linearity:.2g}); with plastic saturation, fit the full model (phi_f)",
                      stacklevel=2)
    return PullOffFit(
        f0=float(f0), kc=float(kc), kappa=float(kappa), f0_stderr=float(f0_stderr),
        kc_stderr=float(kc_stderr), kappa_stderr=float(kappa_stderr),
        f0_interval=tuple(map(float, f0_interval)), kc_interval=tuple(map(float, kc_interval)),
        kappa_interval=tuple(map(float, kappa_interval)), confidence=confidence, k1=k1, k2=k2,
        phi_f=phi_f, a12=a12, model="tomas-line" if phi_f is None else "luding-full",
        uncertainty="given" if given else "estimated", noise_relative=noise[0],
        noise_absolute=noise[1], chi2_reduced=chi2 / dof, dof=int(dof), p_value=p_value,
        covariance_scaled=bool(scaled), linearity_p_value=linearity,
        standardized_residuals=residual, covariance=cov_f0_kc, data=data)


def _linearity_p_value(x, y, sigma, absolute):
    """p-value of a quadratic term added to the weighted line (small: the data curve).

    With ``absolute`` (given uncertainties) the quadratic coefficient is tested against its
    error from the uncertainties alone (normal z test); otherwise against the residual scatter
    of the quadratic fit (Student t)."""
    if x.size < 4:
        return None
    design = np.column_stack([np.ones_like(x), x, x**2]) / sigma[:, None]
    coefficients, _, rank, _ = np.linalg.lstsq(design, y / sigma, rcond=None)
    if rank < 3:
        return None
    cov = np.linalg.inv(design.T @ design)
    if absolute:
        return float(2 * stats.norm.sf(abs(coefficients[2]) / math.sqrt(cov[2, 2])))
    residual = y / sigma - design @ coefficients
    dof = x.size - 3
    t_value = coefficients[2] / math.sqrt(cov[2, 2] * (residual @ residual) / dof)
    return float(2 * stats.t.sf(abs(t_value), dof))
