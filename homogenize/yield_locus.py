"""Yield-locus evaluation of a Jenike / ring shear test (docs/physics.md section 9,
docs/homogenize.md "Yield locus").

``evaluate(preshear, shear_points)`` with preshear = (sigma_pre, tau_pre) and
shear_points = [(sigma, tau), ...] in Pa (compression positive):

1. Linearised locus through the shear points (least squares; the preshear point
   is not part of the fit): tau = c + sigma tan(phi_lin). c is reported with its sign.
2. Tensile strength sigma_t = c / tan(phi_lin) [Pa]: the locus meets tau = 0 at
   sigma = -sigma_t (positive for c > 0; negative, i.e. no tensile strength, for c < 0).
3. Unconfined yield strength sigma_c = max(0, 2 c cos(phi) / (1 - sin(phi))) [Pa]: the major
   principal stress of the circle through the origin tangent to the locus; for c <= 0 no such
   circle lies in compression and sigma_c = 0 (the powder has no unconfined strength).
4. Major consolidation stress sigma_1 = s + r (and sigma_2 = s - r) of the
   steady-state Mohr circle through the preshear point tangent to the locus
   (``mohr.steady_state_circle``; the case used is the attribute ``case``).
5. Effective angle of internal friction sin(phi_e) = r / s of that circle.
6. ffc = sigma_1 / sigma_c [-] (ffc = inf for sigma_c = 0) and its Jenike/Schulze class
   (``flow_function.flowability``; inf is "free flowing").
7. ``cohesion_status``: "cohesive" (c > 0 and its interval, if any, above 0), "cohesion not
   resolved" (c > 0 but its interval reaches 0: sigma_c's interval then starts at 0 and ffc's
   ends at inf) or "cohesionless" (c <= 0: sigma_c = 0, ffc = inf).

Confidence intervals (``confidence``, default 0.95). sigma_c and ffc are interval-mapped from
two smooth quantities, the signed sigma_c* = 2 c cos(phi) / (1 - sin(phi)) and
g = sigma_c* / sigma_1 = 1 / ffc, which pass through 0 with c: sigma_c in [max(0, lo*),
max(0, hi*)] and ffc in [1 / hi_g, 1 / lo_g] with 1 / x = inf for x <= 0 (both maps are
monotone, so the coverage carries over). Whenever c's interval reaches 0, sigma_c's interval
starts at 0 and ffc's ends at inf.

* without replicates: t-based from the scatter of the shear points about the line.
  c +- t s_c; phi_lin from tan(phi) +- t s_b (mapped through atan); sigma_c*, sigma_1 and
  g by the delta method, q +- t sqrt(grad q^T Cov(c, b) grad q), with
  Cov from ordinary least squares (cov(c, b) = -mean(sigma) s_b^2) and gradients by
  central differences; t from Student's t with n - 2 degrees of freedom. With two
  points there is no scatter: the intervals are None.
* with ``replicates`` (one array of tau samples per shear point, and optionally
  ``preshear_replicates`` for tau_pre): studentised bootstrap (bootstrap-t; docs/homogenize.md
  "Bootstrap intervals"). A 1-D array holds independent samples (e.g. time windows) and is
  resampled with replacement; a 2-D array (n_seeds, n_windows) is resampled in two levels,
  seeds first, then windows within each drawn seed (one seed: its windows as a 1-D array).
  Each resample's point is the mean of the drawn samples, with the squared standard error
  v = s^2 / m of that mean (s the standard deviation, ddof 1, of the m drawn samples; for a
  2-D array of the drawn seeds' means, m = n_seeds). Every quantity q (c, tan(phi_lin),
  sigma_c*, sigma_1, g) is a smooth function of the point means (and tau_pre); its standard
  error is the delta method se(q) = sqrt(sum_k (dq/dtau_k)^2 v_k) (central differences).
  With q0, se0 at the replicate means and q*_b, se*_b at resample b, the pivots
  T*_b = (q*_b - q0) / se*_b give the interval [q0 - T*_(1 - alpha/2) se0,
  q0 - T*_(alpha/2) se0] (T*_p the p-quantile, alpha = 1 - confidence); phi_lin's ends are
  atan of tan(phi_lin)'s. Unlike the percentile interval, which is too narrow for few samples
  per point (its resampled means have (m - 1)/m of the variance and it ignores that s is
  estimated), the pivot carries the scatter of s; the coverage measured against a known truth
  (0.95 for c, phi_lin, sigma_c and ffc, about 0.935 for sigma_1 at 5-20 samples per point)
  is in docs/homogenize.md. Resamples without a steady-state circle (preshear point above the
  resampled locus beyond ``above_tolerance``, centre in tension) or with phi_lin outside
  (0, 90) deg are dropped from sigma_c, sigma_1 and ffc and counted in ``interval_method``;
  c and phi_lin use every resample. The point estimate always uses ``shear_points`` as given
  (pass the replicate means there).
* with ``common_seeds``: the rows of every point's 2-D array are the same seeds (e.g. the
  points of one yield test sheared from the same packings; ``preshear_replicates`` then holds
  one tau_pre per seed). A packing's offset moves all its points together (a common-mode
  error that shifts c and is invisible in the scatter about the line). The seeds are drawn
  once per resample for every point and for tau_pre (then windows within each drawn seed, per
  point), and se(q) = sqrt(grad q^T Cov grad q) with Cov the covariance of the point means
  over the drawn seeds (cov of the seed means / n_seeds), so the correlation between points
  enters both the resampled statistics and the pivots. Coverage against a known truth with a
  seed offset as large as the window scatter: docs/homogenize.md "Bootstrap intervals".

Still invalid (``ValueError``): phi_lin outside (0, 90) deg; a negative c with no interval
(two shear points without replicates: nothing tells it from 0) or with an interval entirely
below 0 (the points are not on a linear locus with tau >= 0); a preshear point above the locus
by more than ``above_tolerance``; a steady-state circle centred in tension; bad input arrays.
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

#: values of ``YieldLocus.cohesion_status`` (module docstring, item 7)
COHESIVE = "cohesive"
COHESION_NOT_RESOLVED = "cohesion not resolved"
COHESIONLESS = "cohesionless"

#: |c| below C_ROUNDOFF * max(tau) is round-off of the least-squares fit and is taken as 0, and
#: so is a slope whose rise over the points' sigma range, |b| (max sigma - min sigma), is below it
#: (an exactly flat locus fits to b = +-1e-16 depending on the BLAS: the branch must not)
C_ROUNDOFF = 1e-9


@dataclass(frozen=True)
class YieldLocus:
    """Result of :func:`evaluate`. Angles in degrees, stresses in Pa, compression positive.

    Attributes
    ----------
    phi_lin, cohesion : linearised locus tau = cohesion + sigma tan(phi_lin); cohesion signed
    sigma_1, sigma_2 : principal stresses of the steady-state (preshear) circle
    sigma_c : unconfined yield strength, >= 0 (0 for cohesion <= 0)
    tensile_strength : c / tan(phi_lin), signed (positive for c > 0)
    phi_e : effective angle of internal friction (None when the steady-state circle reaches
        into tension, sigma_2 <= 0: no effective locus through the origin touches it)
    ffc : sigma_1 / sigma_c (inf for sigma_c = 0); flowability : its class
    cohesion_status : COHESIVE, COHESION_NOT_RESOLVED or COHESIONLESS (module docstring)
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
    cohesion_status: str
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


def _check_slope(b, where="shear_points"):
    phi = float(np.degrees(np.arctan(b)))
    if not 0.0 < phi < 90.0:
        fail(where, f"a locus with phi_lin = {phi!r} deg", "0 < phi_lin < 90 deg",
             "tau must grow with sigma along the shear points")
    return phi


def _check_negative_cohesion(c, interval):
    """A fitted c < 0 stands when its interval reaches 0; else ``ValueError`` (module doc)."""
    if c >= 0:
        return
    if interval is None:
        fail("shear_points", f"a locus with cohesion c = {c!r} Pa", "c >= 0 Pa, or c < 0 with "
             "an interval that reaches 0 (>= 3 shear points, or replicates)",
             "two shear points without replicates leave no scatter to tell a negative "
             "intercept from 0")
    if interval[1] < 0:
        fail("shear_points", f"a locus with cohesion c = {c!r} Pa (interval {interval!r} Pa)",
             "c >= 0 Pa, or c < 0 with an interval that reaches 0",
             "the intercept is below 0 beyond its scatter: the shear points are not on a "
             "linear locus with tau >= 0 (try warren_spring for a curved locus)")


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
    """Vectorised smooth quantities of the module docstring (NaN where undefined):
    cohesion c and phi_lin [deg] for any slope; the signed sigma_c* = 2 c cos(phi)/(1 - sin(phi))
    [Pa] for 0 < phi_lin < 90 deg; sigma_1 [Pa] and g = sigma_c* / sigma_1 = 1/ffc [-] where,
    in addition, the steady-state circle exists with its centre in compression."""
    c, b = np.asarray(c, dtype=float), np.asarray(b, dtype=float)
    phi = np.degrees(np.arctan(b))
    slope_ok = (phi > 0) & (phi < 90)
    sc = np.where(slope_ok, unconfined_yield_strength(c, np.where(slope_ok, phi, 45.0)), np.nan)
    s, r, code = tangent_circle_arrays(sigma_pre, tau_pre, c, b, above_tolerance=above)
    ok = slope_ok & (code >= 0) & (s > 0)
    s1 = np.where(ok, s + r, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(ok, sc / s1, np.nan)
    return {"cohesion": np.broadcast_to(c, phi.shape) + 0.0, "phi_lin": phi, "sigma_c": sc,
            "sigma_1": s1, "ffc": g}


def _mapped(raw, cohesion_interval):
    """Intervals of the reported quantities from those of the smooth ones (module docstring):
    sigma_c from sigma_c* clipped at 0, ffc = 1/g (1/x = inf for x <= 0); when c's interval
    reaches 0, sigma_c's starts at 0 and ffc's ends at inf."""
    out = dict(raw)
    sc, g = raw["sigma_c"], raw["ffc"]
    reaches_zero = cohesion_interval is not None and cohesion_interval[0] <= 0
    if sc is not None:
        out["sigma_c"] = (0.0 if reaches_zero else max(0.0, sc[0]), max(0.0, sc[1]))
    if g is not None:
        inv = lambda x: 1.0 / x if x > 0 else float("inf")  # noqa: E731
        out["ffc"] = (inv(g[1]), float("inf") if reaches_zero else inv(g[0]))
    return out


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
    # central differences in c and b (every quantity is smooth through c = 0)
    hc = 1e-6 * max(abs(c), 1e-3 * sp * b)
    hb = 1e-6 * b
    cs = np.array([c + hc, c - hc, c, c])
    bs = np.array([b, b, b + hb, b - hb])
    vals = _values(sp, tp, cs, bs, above)
    base = _values(sp, tp, c, b, above)
    for key in ("sigma_c", "sigma_1", "ffc"):
        v = vals[key]
        with np.errstate(invalid="ignore"):
            grad = np.array([(v[0] - v[1]) / (2 * hc), (v[2] - v[3]) / (2 * hb)])
        if not np.all(np.isfinite(grad)):
            out[key] = None
            continue
        half = t * float(np.sqrt(grad @ cov @ grad))
        q = float(base[key])
        out[key] = (q - half, q + half)
    out = {k: (None if v is None else (float(v[0]), float(v[1]))) for k, v in out.items()}
    return _mapped(out, out["cohesion"]), s_res


def _check_replicates(name, samples, common_seeds=False):
    try:
        a = np.array(samples, dtype=float)
    except (TypeError, ValueError):
        fail(name, samples, "an array of tau samples in Pa")
    # with common seeds one window per seed is enough: the seeds carry the scatter
    windows = 1 if common_seeds and a.ndim == 2 and a.shape[0] >= 2 else 2
    if a.ndim not in (1, 2) or a.shape[-1] < windows or (a.ndim == 2 and a.shape[0] < 1):
        fail(name, f"array of shape {a.shape}",
             "1-D (>= 2 samples) or 2-D (n_seeds, n_windows >= 2) tau samples")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        fail(name, "samples with non-finite or negative values", "finite tau >= 0 Pa")
    return a


def _resample_moments(samples, n_boot, rng):
    """Resampled means and squared standard errors of the mean [Pa, Pa^2] of one point's
    samples, each shape (B,): 1-D m samples: mean and s*^2 / m (s* the drawn samples' standard
    deviation, ddof 1); 2-D (n_seeds >= 2, windows): two-level draw, mean of the drawn seeds'
    means and their variance (ddof 1) / n_seeds; 2-D with one seed: its windows as 1-D."""
    a = np.asarray(samples, dtype=float)
    if a.ndim == 2 and a.shape[0] == 1:
        a = a[0]
    if a.ndim == 1:
        drawn = a[rng.integers(0, a.size, size=(n_boot, a.size))]
        return drawn.mean(axis=1), drawn.var(axis=1, ddof=1) / a.size
    ns, nw = a.shape
    seeds = rng.integers(0, ns, size=(n_boot, ns))
    windows = rng.integers(0, nw, size=(n_boot, ns, nw))
    seed_means = a[seeds[:, :, None], windows].mean(axis=2)       # (B, ns)
    return seed_means.mean(axis=1), seed_means.var(axis=1, ddof=1) / ns


def _moments(samples):
    """(mean, squared standard error of the mean) of one point's samples, as resampled above."""
    a = np.asarray(samples, dtype=float)
    if a.ndim == 2:
        a = a[0] if a.shape[0] == 1 else a.mean(axis=1)
    return float(a.mean()), float(a.var(ddof=1) / a.size)


def _common_seed_moments(reps, pre, n_boot, rng):
    """Joint two-level resampling for replicates that share their seeds (rows): one draw of
    seeds per resample for every point (and for ``pre``, one value per seed), then windows
    within each drawn seed. Returns the resampled means (m, B) and the covariance of the mean
    vector (B, m, m) = cov(seed means) / n_seeds, and the same (m,), (m, m) at the data
    (m = points, + 1 with ``pre``)."""
    ns = reps[0].shape[0]
    seeds = rng.integers(0, ns, size=(n_boot, ns))
    rows, rows0 = [], []
    for a in reps:
        windows = rng.integers(0, a.shape[1], size=(n_boot, ns, a.shape[1]))
        rows.append(a[seeds[:, :, None], windows].mean(axis=2))     # (B, ns)
        rows0.append(a.mean(axis=1))
    if pre is not None:
        rows.append(pre[seeds])
        rows0.append(pre)
    drawn, data = np.stack(rows), np.stack(rows0)                   # (m, B, ns), (m, ns)
    centred = drawn - drawn.mean(axis=2, keepdims=True)
    cov = np.einsum("ibs,jbs->bij", centred, centred) / ((ns - 1) * ns)
    return drawn.mean(axis=2), cov, data.mean(axis=1), np.cov(data) / ns


def _studentized_intervals(sig, replicates, sp, tp, preshear_replicates, confidence, n_boot, seed,
                           above=0.0, common_seeds=False):
    n = sig.size
    if not isinstance(replicates, list | tuple) or len(replicates) != n:
        length = len(replicates) if hasattr(replicates, "__len__") else replicates
        fail("replicates", f"{length} entries", f"one array of tau samples per shear point ({n})")
    reps = [_check_replicates(f"replicates[{k}]", r, common_seeds)
            for k, r in enumerate(replicates)]
    rng = np.random.default_rng(seed)
    if common_seeds:
        if any(r.ndim != 2 or r.shape[0] != reps[0].shape[0] for r in reps) or \
                reps[0].shape[0] < 2:
            fail("replicates", [r.shape for r in reps],
                 "2-D arrays (n_seeds >= 2, n_windows) with the same seeds for every point "
                 "(common_seeds)")
        pre = None
        if preshear_replicates is not None:
            pre = np.asarray(preshear_replicates, dtype=float)
            if pre.shape != (reps[0].shape[0],) or not np.all(np.isfinite(pre)):
                fail("preshear_replicates", f"array of shape {pre.shape}",
                     f"one finite tau_pre per seed ({reps[0].shape[0]},) (common_seeds)")
        t_all, cov, t0_all, cov0 = _common_seed_moments(reps, pre, n_boot, rng)
        taus, means = t_all[:n], t0_all[:n]
        tps, tp0 = (t_all[n], float(t0_all[n])) if pre is not None else (np.full(n_boot, tp), tp)
    else:
        pre = (None if preshear_replicates is None
               else _check_replicates("preshear_replicates", preshear_replicates))
        drawn = [_resample_moments(r, n_boot, rng) for r in reps]
        taus = np.stack([d[0] for d in drawn])           # (n, B)
        var = [d[1] for d in drawn]
        mom = [_moments(r) for r in reps]
        means, var0 = np.array([m[0] for m in mom]), [m[1] for m in mom]
        if pre is not None:
            tps, vpre = _resample_moments(pre, n_boot, rng)
            tp0, vpre0 = _moments(pre)
            var, var0 = var + [vpre], var0 + [vpre0]
        else:
            tps, tp0 = np.full(n_boot, tp), tp
        cov = np.stack([np.diag(v) for v in np.stack(var, axis=1)])          # (B, m, m)
        cov0 = np.diag(var0)
    xm = sig - sig.mean()

    def statistic(t, tpre):
        b = xm @ (t - t.mean(axis=0)) / (xm @ xm)
        c = t.mean(axis=0) - b * sig.mean()
        out = _values(sp, tpre, c, b, above)
        out["phi_lin"] = b                      # studentised on tan(phi), mapped through atan
        return out

    def with_se(t, tpre, covariance):
        """Quantities and their delta-method standard errors, sqrt(grad q^T Cov grad q) with
        the covariance (B, m, m) of the point means (and tau_pre)."""
        q = statistic(t, tpre)
        h = 1e-6 * np.maximum(np.abs(t).max(axis=0), 1e-9 * sp)
        gradient = {key: [] for key in q}
        for k in range(n + (pre is not None)):
            up, dn = t.copy(), t.copy()
            pu, pd = tpre.copy(), tpre.copy()
            if k < n:
                up[k] += h
                dn[k] -= h
            else:
                pu, pd = tpre + h, tpre - h
            qu, qd = statistic(up, pu), statistic(dn, pd)
            for key in q:
                gradient[key].append((qu[key] - qd[key]) / (2 * h))
        se = {}
        for key, rows in gradient.items():
            g = np.stack(rows)                                            # (m, B)
            with np.errstate(invalid="ignore"):
                se[key] = np.sqrt(np.einsum("ib,bij,jb->b", g, covariance, g))
        return q, se

    q_star, se_star = with_se(taus, tps, cov)
    q0, se0 = with_se(means[:, None], np.array([tp0]), np.asarray(cov0)[None])
    alpha = 0.5 - confidence / 2
    out = {}
    for key in q_star:
        est, s0 = float(q0[key][0]), float(se0[key][0])
        with np.errstate(divide="ignore", invalid="ignore"):
            t_star = (q_star[key] - est) / se_star[key]
        t_star = t_star[~np.isnan(t_star)]
        if t_star.size < 2 or not np.isfinite(est):
            out[key] = None
            continue
        if s0 == 0:
            out[key] = (est, est)
            continue
        big = np.finfo(float).max   # a zero se* with q* != q0 (all draws alike): an extreme pivot
        lo_t, hi_t = np.quantile(np.clip(t_star, -big, big), [alpha, 1 - alpha])
        with np.errstate(over="ignore"):
            out[key] = (float(est - hi_t * s0), float(est - lo_t * s0))
    if out["phi_lin"] is not None:
        out["phi_lin"] = tuple(float(np.degrees(np.arctan(x))) for x in out["phi_lin"])
    failed = int(n_boot - np.isfinite(q_star["sigma_1"]).sum())
    shape = ("two-level, seeds drawn jointly for every point (common seeds)" if common_seeds
             else "two-level (seeds, windows)" if any(r.ndim == 2 for r in reps)
             else "one-level")
    method = (f"studentised bootstrap, {shape}, B = {n_boot}, seed = {seed}, "
              f"{failed} resamples without a valid steady-state circle dropped from sigma_c, "
              f"sigma_1, ffc")
    return _mapped(out, out["cohesion"]), method


def evaluate(preshear, shear_points, *, dilatancy_angle: float | None = None, replicates=None,
             preshear_replicates=None, common_seeds: bool = False, confidence: float = 0.95,
             n_bootstrap: int = 2000, seed: int = 0,
             above_tolerance: float | None = None) -> YieldLocus:
    """Evaluate one yield locus (module docstring for the equations and intervals).

    Parameters
    ----------
    preshear : (sigma_pre, tau_pre) [Pa], both > 0
    shear_points : [(sigma, tau), ...] [Pa], at least 2, 0 <= sigma <= sigma_pre, tau >= 0
    dilatancy_angle : optional psi [deg], -90 < psi <= phi_lin, stored on the result
        (used by ``shear_plane`` for the zero-extension reading)
    replicates : optional list (one per shear point) of tau samples [Pa] for bootstrap intervals
    preshear_replicates : optional tau_pre samples [Pa] (with ``common_seeds``: one per seed)
    common_seeds : the replicate arrays are (n_seeds >= 2, n_windows) with the same seeds
        (e.g. packings) for every point: resample the seeds jointly (module docstring)
    confidence : 0 < confidence < 1; n_bootstrap >= 100; seed : bootstrap RNG seed
    above_tolerance : how far [Pa] the preshear point may lie above the fitted locus and still
        get the stated fallback circle (case ``above_locus_fallback``, see ``mohr``); default:
        twice the standard error of the fitted line at sigma_pre (0 for two shear points)

    Returns
    -------
    YieldLocus; a fitted c <= 0 whose interval reaches 0 is a result (``cohesion_status``
    "cohesionless": sigma_c = 0, ffc = inf, flowability "free flowing"), not an error.

    Raises
    ------
    ValueError naming the parameter, value and allowed range (fewer than two shear
    points, sigma above sigma_pre, negative or non-finite stresses, phi_lin outside
    (0, 90) deg, a negative cohesion without an interval or with an interval entirely
    below 0, a preshear point above the locus by more than ``above_tolerance``, a preshear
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
    phi = _check_slope(b)
    if above_tolerance is None:
        above_tolerance = _prediction_margin(sig, tau, c, b, sp)
    elif not above_tolerance >= 0:  # inf allowed: accept any preshear point above the locus
        fail("above_tolerance", above_tolerance, ">= 0 Pa (inf accepts any)")
    above_tolerance = float(above_tolerance)
    if replicates is not None:
        if int(n_bootstrap) < 100:
            fail("n_bootstrap", n_bootstrap, ">= 100")
    elif preshear_replicates is not None:
        fail("preshear_replicates", "given without replicates", "pass replicates for the shear points too")
    intervals, s_res = _t_intervals(sig, tau, c, b, sp, tp, confidence, above_tolerance)
    method = ("t-based (Student t, n - 2 dof) for c and phi_lin; delta method for sigma_c* "
              "(hence sigma_c), sigma_1 and 1/ffc (hence ffc)"
              if pts.shape[0] >= 3 else "none: two shear points leave no scatter to estimate")
    if replicates is not None:
        intervals, method = _studentized_intervals(sig, replicates, sp, tp, preshear_replicates,
                                                   confidence, int(n_bootstrap), seed,
                                                   above_tolerance, common_seeds=common_seeds)
    _check_negative_cohesion(c, intervals["cohesion"])  # c < 0 stands if its interval reaches 0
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
    sigma_c = max(0.0, float(unconfined_yield_strength(c, phi)))
    ffc = circle.sigma_1 / sigma_c if sigma_c > 0 else float("inf")

    c_int = intervals["cohesion"]
    status = (COHESIONLESS if c <= 0 else
              COHESION_NOT_RESOLVED if c_int is not None and c_int[0] <= 0 else COHESIVE)

    return YieldLocus(
        phi_lin=phi, cohesion=c, sigma_1=float(circle.sigma_1), sigma_2=float(circle.sigma_2),
        sigma_c=sigma_c, tensile_strength=c / b, phi_e=(float(np.degrees(np.arcsin(circle.radius / circle.centre)))
               if circle.sigma_2 > 0 else None),
        ffc=float(ffc), flowability=flowability(ffc), cohesion_status=status, case=case,
        preshear=(sp, tp), shear_points=tuple((float(s), float(t)) for s, t in pts),
        dilatancy_angle=dilatancy_angle, mohr_centre=float(circle.centre), mohr_radius=float(circle.radius),
        tangency=tuple(float(x) for x in circle.tangency(phi)), residual_std=s_res,
        cohesion_interval=intervals["cohesion"], phi_lin_interval=intervals["phi_lin"],
        sigma_c_interval=intervals["sigma_c"], sigma_1_interval=intervals["sigma_1"],
        ffc_interval=intervals["ffc"], confidence=float(confidence), interval_method=method,
    )
