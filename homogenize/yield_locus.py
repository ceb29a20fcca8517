"""Yield-locus evaluation of a Jenike / ring shear test (docs/physics.md section 9).

``evaluate(preshear, shear_points)`` with preshear = (sigma_pre, tau_pre) and
shear_points = [(sigma, tau), ...] in Pa (compression positive):

1. Linearised locus through the shear points (least squares; the preshear point
   is not part of the fit): tau = c + sigma tan(phi_lin).
2. Tensile strength sigma_t = c / tan(phi_lin), reported as a **positive** number:
   the locus meets tau = 0 at sigma = -sigma_t.
3. Unconfined yield strength sigma_c = 2 c cos(phi) / (1 - sin(phi)).
4. Major consolidation stress sigma_1 = s + r (and sigma_2 = s - r) of the
   steady-state Mohr circle through the preshear point tangent to the locus
   (``mohr.steady_state_circle``; the case used is the attribute ``case``).
5. Effective angle of internal friction sin(phi_e) = r / s of that circle.
6. ffc = sigma_1 / sigma_c and its Jenike/Schulze class (``flow_function.flowability``).

Confidence intervals (``confidence``, default 0.95):

* without replicates: t-based from the scatter of the shear points about the line.
  c +- t s_c; phi_lin from tan(phi) +- t s_b (mapped through atan); sigma_c, sigma_1
  and ffc by the delta method, g +- t sqrt(grad g^T Cov(c, b) grad g), with
  Cov from ordinary least squares (cov(c, b) = -mean(sigma) s_b^2) and gradients by
  central differences; t from Student's t with n - 2 degrees of freedom. With two
  points there is no scatter: the intervals are None.
* with ``replicates`` (one array of tau samples per shear point, and optionally
  ``preshear_replicates`` for tau_pre): percentile bootstrap. A 1-D array holds
  independent samples (e.g. time windows) and is resampled with replacement; a 2-D
  array (n_seeds, n_windows) is resampled in two levels, seeds first, then windows
  within each drawn seed. Each resample's point is the mean of the drawn samples;
  the whole evaluation is repeated per resample; resamples that give an invalid
  locus (phi <= 0, c < 0, unreachable preshear point) are dropped and counted in
  ``interval_method``. The point estimate always uses ``shear_points`` as given
  (pass the replicate means there).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields

import numpy as np

from ._checks import fail
from .flow_function import flow_function, flowability  # noqa: F401  (re-export)
from .linear_fit import line_fit
from .mohr import steady_state_circle, tangent_circle_arrays, unconfined_yield_strength
from .warren_spring import warren_spring  # noqa: F401  (re-export)

__all__ = ["YieldLocus", "evaluate", "save_json", "load_json", "flowability", "flow_function", "warren_spring"]

Interval = tuple[float, float] | None

#: |c| below C_ROUNDOFF * max(tau) is round-off of the least-squares fit and is taken as 0, and
#: so is a slope whose rise over the points' sigma range, |b| (max sigma - min sigma), is below it
#: (an exactly flat locus fits to b = +-1e-16 depending on the BLAS: the branch must not)
C_ROUNDOFF = 1e-9


@dataclass(frozen=True)
class YieldLocus:
    """Result of :func:`evaluate`. Angles in degrees, stresses in Pa, compression positive.

    Attributes
    ----------
    phi_lin, cohesion : linearised locus tau = cohesion + sigma tan(phi_lin)
    sigma_1, sigma_2 : principal stresses of the steady-state (preshear) circle
    sigma_c : unconfined yield strength; tensile_strength : c / tan(phi_lin), positive
    phi_e : effective angle of internal friction (None when the steady-state circle reaches
        into tension, sigma_2 <= 0: no effective locus through the origin touches it); ffc : sigma_1 / sigma_c; flowability : its class
    case : which root of the tangency condition was used: "below_locus" (preshear point below
        the locus, two tangent circles, the one whose tangency lies left of sigma_pre) or
        "on_locus" (double root, tangency at the preshear point); see ``mohr``
    preshear, shear_points : the input, as tuples
    dilatancy_angle : [deg] if given, else None
    mohr_centre, mohr_radius, tangency : the steady-state circle and its tangency point
    residual_std : standard deviation of the tau residuals about the line (None for 2 points)
    *_interval : (low, high) confidence intervals or None; confidence; interval_method
    """

    phi_lin: float
    cohesion: float
    sigma_1: float
    sigma_2: float
    sigma_c: float
    tensile_strength: float
    phi_e: float | None
    ffc: float
    flowability: str
    case: str
    preshear: tuple
    shear_points: tuple
    dilatancy_angle: float | None
    mohr_centre: float
    mohr_radius: float
    tangency: tuple
    residual_std: float | None
    cohesion_interval: Interval
    phi_lin_interval: Interval
    sigma_c_interval: Interval
    sigma_1_interval: Interval
    ffc_interval: Interval
    confidence: float
    interval_method: str

    def to_dict(self) -> dict:
        """Plain dict (JSON-serialisable; tuples become lists)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "YieldLocus":
        """Inverse of :meth:`to_dict` (lists back to tuples)."""
        names = {f.name for f in fields(cls)}
        missing = names - set(data)
        if missing:
            fail("data", f"dict without {sorted(missing)}", f"a dict with the keys {sorted(names)}")
        return cls(**{k: _tuples(data[k]) for k in names})


def _tuples(x):
    return tuple(_tuples(v) for v in x) if isinstance(x, list | tuple) else x


def save_json(locus: YieldLocus, path) -> str:
    """Write ``locus.to_dict()`` as JSON (infinite ffc is written as Infinity)."""
    with open(path, "w", encoding="utf-8") as f:
        json.dump(locus.to_dict(), f, indent=2)
    return str(path)


def load_json(path) -> YieldLocus:
    """Read a YieldLocus written by :func:`save_json`."""
    with open(path, encoding="utf-8") as f:
        return YieldLocus.from_dict(json.load(f))


# ----------------------------------------------------------------------------- validation
def _check_preshear(preshear):
    try:
        sp, tp = (float(x) for x in preshear)
    except (TypeError, ValueError):
        fail("preshear", preshear, "a pair (sigma_pre, tau_pre) of numbers in Pa")
    for name, val in (("sigma_pre", sp), ("tau_pre", tp)):
        if not np.isfinite(val):
            fail(f"preshear {name}", val, "a finite number [Pa]")
        if val <= 0:
            fail(f"preshear {name}", val, "> 0 Pa (compression positive; steady flow needs tau_pre > 0)")
    return sp, tp


def _check_points(points, sigma_pre):
    try:
        pts = np.array(points, dtype=float)
    except (TypeError, ValueError):
        fail("shear_points", points, "a sequence of (sigma, tau) pairs in Pa")
    if pts.ndim != 2 or pts.shape[1] != 2:
        fail("shear_points", f"array of shape {pts.shape}", "shape (n, 2): pairs (sigma, tau) in Pa")
    if pts.shape[0] < 2:
        fail("shear_points", f"{pts.shape[0]} point(s)", "at least 2 shear points for a line")
    for k, (s, t) in enumerate(pts):
        if not (np.isfinite(s) and np.isfinite(t)):
            fail(f"shear_points[{k}]", (s, t), "finite numbers [Pa]")
        if s < 0 or t < 0:
            fail(f"shear_points[{k}]", (s, t), "sigma >= 0 and tau >= 0 Pa (compression positive)")
        if s > sigma_pre:
            fail(f"shear_points[{k}] sigma", s, f"0 <= sigma <= sigma_pre = {sigma_pre!r} Pa",
                 "shear to failure runs at a normal stress below the preshear stress")
    if np.unique(pts[:, 0]).size < 2:
        fail("shear_points", f"all at sigma = {pts[0, 0]!r} Pa", "at least two different normal stresses")
    return pts


def _check_locus(c, b, where="shear_points"):
    phi = float(np.degrees(np.arctan(b)))
    if not 0.0 < phi < 90.0:
        fail(where, f"a locus with phi_lin = {phi!r} deg", "0 < phi_lin < 90 deg",
             "tau must grow with sigma along the shear points")
    if c < 0:
        fail(where, f"a locus with cohesion c = {c!r} Pa", "c >= 0 Pa",
             "a negative intercept has no cohesive meaning (the shear points are cohesionless within "
             "their scatter, or not on a linear locus)")
    return phi


# ----------------------------------------------------------------------------- core
def _prediction_margin(sig, tau, c, b, sigma_pre):
    """2 x the standard error of the fitted line at sigma_pre [Pa] (0 with two points)."""
    n = sig.size
    if n < 3:
        return 0.0
    residual = tau - (c + b * sig)
    spread = np.sum((sig - sig.mean()) ** 2)
    s_res = np.sqrt(residual @ residual / (n - 2))
    return float(2.0 * s_res * np.sqrt(1.0 / n + (sigma_pre - sig.mean()) ** 2 / spread))


def _values(sigma_pre, tau_pre, c, b, above=0.0):
    """Vectorised derived quantities; NaN where the locus or the circle is invalid."""
    c, b = np.asarray(c, dtype=float), np.asarray(b, dtype=float)
    phi = np.degrees(np.arctan(b))
    ok = (phi > 0) & (phi < 90) & (c >= 0)
    sc = np.where(ok, unconfined_yield_strength(c, phi), np.nan)
    s, r, code = tangent_circle_arrays(sigma_pre, tau_pre, c, b, above_tolerance=above)
    ok &= (code >= 0) & (s > 0)
    s1 = np.where(ok, s + r, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ffc = np.where(ok, s1 / sc, np.nan)
    return {"cohesion": np.where(ok, c, np.nan), "phi_lin": np.where(ok, phi, np.nan),
            "sigma_c": sc, "sigma_1": s1, "ffc": ffc}


def _t_intervals(sig, tau, c, b, sp, tp, confidence, above=0.0):
    n = sig.size
    if n < 3:
        return {k: None for k in ("cohesion", "phi_lin", "sigma_c", "sigma_1", "ffc")}, None
    # standard errors and t factor of the least-squares line (homogenize.linear_fit); the
    # intervals are centred on, and s_res taken about, the reported locus (c, b): the polyfit
    # line with its round-off snapping
    fit = line_fit(sig, tau, confidence)
    resid = tau - (c + b * sig)
    s_res = float(np.sqrt(resid @ resid / (n - 2)))
    se_b, se_c = fit.slope_stderr, fit.intercept_stderr
    cov = np.array([[se_c**2, -sig.mean() * se_b**2], [-sig.mean() * se_b**2, se_b**2]])
    t = fit.t
    out = {"cohesion": (c - t * se_c, c + t * se_c),
           "phi_lin": tuple(float(np.degrees(np.arctan(x))) for x in (b - t * se_b, b + t * se_b))}
    hc = 1e-6 * max(abs(c), 1e-3 * sp * b)
    hb = 1e-6 * b
    c_lo = c - hc if c - hc >= 0 else c  # one-sided at c = 0 (c < 0 is not a valid locus)
    cs = np.array([c + hc, c_lo, c, c])
    bs = np.array([b, b, b + hb, b - hb])
    vals = _values(sp, tp, cs, bs, above)
    base = _values(sp, tp, c, b, above)
    for key in ("sigma_c", "sigma_1", "ffc"):
        v = vals[key]
        with np.errstate(invalid="ignore"):
            grad = np.array([(v[0] - v[1]) / (c + hc - c_lo), (v[2] - v[3]) / (2 * hb)])
        if not np.all(np.isfinite(grad)):
            out[key] = None
            continue
        half = t * float(np.sqrt(grad @ cov @ grad))
        g = float(base[key])
        out[key] = (g - half, g + half)
    out = {k: (None if v is None else (float(v[0]), float(v[1]))) for k, v in out.items()}
    return out, s_res


def _resample_means(samples, n_boot, rng):
    a = np.asarray(samples, dtype=float)
    if a.ndim == 1:
        idx = rng.integers(0, a.size, size=(n_boot, a.size))
        return a[idx].mean(axis=1)
    ns, nw = a.shape
    seeds = rng.integers(0, ns, size=(n_boot, ns))
    windows = rng.integers(0, nw, size=(n_boot, ns, nw))
    return a[seeds[:, :, None], windows].mean(axis=(1, 2))


def _check_replicates(name, samples):
    try:
        a = np.array(samples, dtype=float)
    except (TypeError, ValueError):
        fail(name, samples, "an array of tau samples in Pa")
    if a.ndim not in (1, 2) or a.shape[-1] < 2 or (a.ndim == 2 and a.shape[0] < 1):
        fail(name, f"array of shape {a.shape}",
             "1-D (>= 2 samples) or 2-D (n_seeds, n_windows >= 2) tau samples")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        fail(name, "samples with non-finite or negative values", "finite tau >= 0 Pa")
    return a


def _bootstrap_intervals(sig, replicates, sp, tp, preshear_replicates, confidence, n_boot, seed,
                         above=0.0):
    n = sig.size
    if not isinstance(replicates, list | tuple) or len(replicates) != n:
        length = len(replicates) if hasattr(replicates, "__len__") else replicates
        fail("replicates", f"{length} entries", f"one array of tau samples per shear point ({n})")
    reps = [_check_replicates(f"replicates[{k}]", r) for k, r in enumerate(replicates)]
    rng = np.random.default_rng(seed)
    taus = np.stack([_resample_means(r, n_boot, rng) for r in reps])  # (n, B)
    if preshear_replicates is not None:
        tps = _resample_means(_check_replicates("preshear_replicates", preshear_replicates), n_boot, rng)
    else:
        tps = np.full(n_boot, tp)
    xm = sig - sig.mean()
    b = xm @ (taus - taus.mean(axis=0)) / (xm @ xm)
    c = taus.mean(axis=0) - b * sig.mean()
    vals = _values(sp, tps, c, b, above)
    valid = np.isfinite(vals["sigma_1"])
    failed = int(n_boot - valid.sum())
    alpha = 100 * (1 - confidence) / 2
    out = {}
    for key, v in vals.items():
        out[key] = None if valid.sum() < 2 else tuple(float(x) for x in np.percentile(v[valid], [alpha, 100 - alpha]))
    shape = "two-level (seeds, windows)" if any(r.ndim == 2 for r in reps) else "one-level"
    method = (f"percentile bootstrap, {shape}, B = {n_boot}, seed = {seed}, "
              f"{failed} invalid resamples dropped")
    return out, method


def evaluate(preshear, shear_points, *, dilatancy_angle: float | None = None, replicates=None,
             preshear_replicates=None, confidence: float = 0.95, n_bootstrap: int = 2000,
             seed: int = 0, above_tolerance: float | None = None) -> YieldLocus:
    """Evaluate one yield locus (module docstring for the equations and intervals).

    Parameters
    ----------
    preshear : (sigma_pre, tau_pre) [Pa], both > 0
    shear_points : [(sigma, tau), ...] [Pa], at least 2, 0 <= sigma <= sigma_pre, tau >= 0
    dilatancy_angle : optional psi [deg], -90 < psi <= phi_lin, stored on the result
        (used by ``shear_plane`` for the zero-extension reading)
    replicates : optional list (one per shear point) of tau samples [Pa] for bootstrap intervals
    preshear_replicates : optional tau_pre samples [Pa]
    confidence : 0 < confidence < 1; n_bootstrap >= 100; seed : bootstrap RNG seed
    above_tolerance : how far [Pa] the preshear point may lie above the fitted locus and still
        get the stated fallback circle (case ``above_locus_fallback``, see ``mohr``); default:
        twice the standard error of the fitted line at sigma_pre (0 for two shear points)

    Returns
    -------
    YieldLocus

    Raises
    ------
    ValueError naming the parameter, value and allowed range (fewer than two shear
    points, sigma above sigma_pre, negative or non-finite stresses, phi_lin outside
    (0, 90) deg, negative cohesion, a preshear point above the locus by more than
    ``above_tolerance``, a preshear
    circle centred in tension, bad replicates).
    """
    sp, tp = _check_preshear(preshear)
    pts = _check_points(shear_points, sp)
    if not 0 < confidence < 1:
        fail("confidence", confidence, "0 < confidence < 1")
    sig, tau = pts[:, 0], pts[:, 1]
    b, c = np.polyfit(sig, tau, 1)
    b, c = float(b), float(c)
    if -C_ROUNDOFF * tau.max() <= c < 0:  # round-off of an exactly cohesionless locus
        c = 0.0
    if abs(b) * np.ptp(sig) <= C_ROUNDOFF * tau.max():  # round-off of an exactly flat locus
        b = 0.0
    phi = _check_locus(c, b)
    if above_tolerance is None:
        above_tolerance = _prediction_margin(sig, tau, c, b, sp)
    elif not above_tolerance >= 0:  # inf allowed: accept any preshear point above the locus
        fail("above_tolerance", above_tolerance, ">= 0 Pa (inf accepts any)")
    above_tolerance = float(above_tolerance)
    circle, case = steady_state_circle(sp, tp, c, phi, above_tolerance=above_tolerance)
    if circle.centre <= 0:
        fail("preshear", (sp, tp),
             f"a steady-state circle with its centre in compression (here centre = "
             f"{circle.centre!r} Pa, sigma_2 = {circle.sigma_2!r} Pa)",
             "the circle through the preshear point lies mostly in tension; the preshear stress "
             "is too low for this cohesion")
    # sigma_2 <= 0 (the circle reaches into tension, possible for strong cohesion at a low
    # consolidation stress): no effective yield locus through the origin touches it, so phi_e
    # is undefined (None); the other quantities stand
    if dilatancy_angle is not None:
        psi = float(dilatancy_angle)
        if not (np.isfinite(psi) and -90 < psi <= phi):
            fail("dilatancy_angle", dilatancy_angle, f"-90 < psi <= phi_lin = {phi!r} deg")
        dilatancy_angle = psi
    sigma_c = float(unconfined_yield_strength(c, phi))
    ffc = circle.sigma_1 / sigma_c if sigma_c > 0 else float("inf")

    intervals, s_res = _t_intervals(sig, tau, c, b, sp, tp, confidence, above_tolerance)
    method = ("t-based (Student t, n - 2 dof) for c and phi_lin; delta method for sigma_c, sigma_1, ffc"
              if pts.shape[0] >= 3 else "none: two shear points leave no scatter to estimate")
    if replicates is not None:
        if int(n_bootstrap) < 100:
            fail("n_bootstrap", n_bootstrap, ">= 100")
        intervals, method = _bootstrap_intervals(sig, replicates, sp, tp, preshear_replicates,
                                                 confidence, int(n_bootstrap), seed, above_tolerance)
    elif preshear_replicates is not None:
        fail("preshear_replicates", "given without replicates", "pass replicates for the shear points too")

    return YieldLocus(
        phi_lin=phi, cohesion=c, sigma_1=float(circle.sigma_1), sigma_2=float(circle.sigma_2),
        sigma_c=sigma_c, tensile_strength=c / b, phi_e=(float(np.degrees(np.arcsin(circle.radius / circle.centre)))
               if circle.sigma_2 > 0 else None),
        ffc=float(ffc), flowability=flowability(ffc), case=case,
        preshear=(sp, tp), shear_points=tuple((float(s), float(t)) for s, t in pts),
        dilatancy_angle=dilatancy_angle, mohr_centre=float(circle.centre), mohr_radius=float(circle.radius),
        tangency=tuple(float(x) for x in circle.tangency(phi)), residual_std=s_res,
        cohesion_interval=intervals["cohesion"], phi_lin_interval=intervals["phi_lin"],
        sigma_c_interval=intervals["sigma_c"], sigma_1_interval=intervals["sigma_1"],
        ffc_interval=intervals["ffc"], confidence=float(confidence), interval_method=method,
    )
