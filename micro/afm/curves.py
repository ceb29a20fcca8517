"""Force-distance curves: from approach/retract data to k1, k2, the pull-off force, kc and f0.

A curve is one approach (loading) and one retract (unloading) segment of one contact, each a
force F [N] (repulsion positive) against either the overlap delta [m] or the piezo position z
[m] of a cantilever with spring constant k_cant [N/m]. For piezo data the tip is where the
cantilever balances the contact, z - z0 = delta + F / k_cant (z0 the piezo position at which
the tip touches), so every branch F = k delta + c of the law is a line in z too, of slope
k' = k k_cant / (k + k_cant) (contact and cantilever in series): the lines are fitted against z,
which carries no noise, and k = k' k_cant / (k_cant - k'). The contact stiffness is only
resolved if k_cant is not much softer than it (k' -> k_cant).

What each curve gives (Luding's law with constant adhesion, docs/physics.md section 3; the
estimators, their equations and their measured accuracy: docs/afm.md, "Force curves"):

* baseline and contact (piezo data, :func:`contact_point`): the force level off the surface
  and the point where the approach leaves it (a threshold of 5 standard deviations, refined by a
  change-point fit); forces are taken relative to the baseline;
* k1 and the preload F_N: a line over the last 80 % of the loading branch; F_N is its value at
  the turning point, not the largest (noisy) force, which is biased upwards;
* k2: a line over the unloading branch, the points chosen by position (never by the noisy
  force), 10 % of the branch left out next to the minimum;
* kc and the pull-off: the adhesive branch F = -kc delta - f0 is fitted as a line; the pull-off
  is the force where it meets the unloading line. A cantilever softer than kc cannot follow the
  adhesive branch: the tip snaps off the end of the unloading line, kc is not sampled (NaN) and
  the pull-off is the unloading line at the jump;
* the standard uncertainties of all four and their covariance, by first-order propagation of
  the line fits (the noise estimated from their residuals).

Several curves at different preloads give (preload, pull-off) pairs with uncertainties in both
for :func:`fit_pull_off`, which yields f0 and kappa; :func:`analyse_force_curves` adds kc with
an interval that includes the uncertainty of k1 and k2. :func:`synthetic_force_curve` makes
curves of the law, in piezo mode by the quasi-static equilibrium of tip and cantilever, with the
snap-in and the snap-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from micro.afm.data import PullOffData
from micro.afm.fit import PullOffFit, fit_pull_off
from micro.contact.closed_form import overlap_at_preload
from micro.contact.parameters import LudingParameters
from micro.contact.path import normal_force_path
from micro.validation import InputError, ParameterError, finite_array, positive


class ForceCurveError(InputError):
    """A force-distance curve from which a quantity cannot be extracted (says which)."""


@dataclass(frozen=True)
class ForceCurve:
    """One approach/retract cycle. ``*_position`` is the overlap [m] or, with
    ``cantilever_stiffness`` [N/m] given, the piezo position [m]; forces in N."""

    approach_position: np.ndarray
    approach_force: np.ndarray
    retract_position: np.ndarray
    retract_force: np.ndarray
    cantilever_stiffness: float | None = None

    def __post_init__(self):
        for name in ("approach_position", "approach_force", "retract_position",
                     "retract_force"):
            object.__setattr__(self, name, finite_array(name, getattr(self, name),
                                                        min_length=5))
        for segment in ("approach", "retract"):
            if getattr(self, f"{segment}_position").size != getattr(self, f"{segment}_force").size:
                raise ParameterError(f"{segment}_force", "array of different length",
                                     f"as long as {segment}_position")
        if self.cantilever_stiffness is not None:
            positive("cantilever_stiffness", self.cantilever_stiffness)

    def overlaps(self):
        """(approach overlap, retract overlap) [m], converting piezo positions if needed:
        delta = (z - z0) - (F - b) / k_cant with the contact position z0 and the baseline b of
        :func:`contact_point`. The noise of F enters delta as -noise / k_cant, which is why the
        analysis fits against z instead."""
        if self.cantilever_stiffness is None:
            return self.approach_position, self.retract_position
        contact = contact_point(self)
        k = self.cantilever_stiffness
        approach = (self.approach_position - contact.position) - (
            self.approach_force - contact.baseline) / k
        retract = (self.retract_position - contact.position) - (
            self.retract_force - contact.baseline) / k
        return approach, retract


CONTACT_THRESHOLD = 5.0  # contact: the force leaves the baseline by more than this many sigma
BASELINE_FRACTION = 0.1  # first guess of the baseline: this leading fraction of the approach
LOADING_WINDOW = 0.8  # the loading line is fitted over this last fraction of the loading branch
BRANCH_MARGIN = 0.1  # fraction of a branch's extent left out next to a kink
BRANCH_T = 5.0  # |t| of the slope difference above which an adhesive branch is resolved


@dataclass(frozen=True)
class ContactPoint:
    """Baseline and contact of a curve's approach (docs/afm.md, "Contact point").

    ``baseline`` [N]: the force level off the surface (subtracted from every force before the
    analysis; 0 for overlap data); ``baseline_noise`` [N]: its scatter per point;
    ``baseline_stderr`` [N]: the standard error of the level; ``index``: first approach point in
    contact; ``position`` [m]: the contact (delta = 0), midway between the last point off and
    the first point on the surface (0 for overlap data)."""

    baseline: float
    baseline_noise: float
    baseline_stderr: float
    index: int
    position: float


@dataclass(frozen=True)
class _Line:
    """Least-squares line y = value + slope (x - centre) over n points; sxx = sum (x - centre)^2."""

    centre: float
    value: float
    slope: float
    sxx: float
    n: int
    sse: float

    def at(self, x):
        return self.value + self.slope * (x - self.centre)

    def slope_variance(self, noise_variance):
        return noise_variance / self.sxx


def _line(x, y, what) -> _Line:
    if x.size < 3:
        raise ForceCurveError(f"too few points ({x.size}) to fit the {what}; record the curve "
                              f"more densely")
    centre = float(x.mean())
    dx = x - centre
    sxx = float(dx @ dx)
    if not sxx > 0:
        raise ForceCurveError(f"the points of the {what} share one position; no slope")
    value = float(y.mean())
    slope = float(dx @ (y - value) / sxx)
    residual = y - value - slope * dx
    return _Line(centre, value, slope, sxx, int(x.size), float(residual @ residual))


def _curved(x, y):
    """Whether a quadratic term is resolved in y(x): |t| of its coefficient > BRANCH_T, and
    its effect above round-off (1e-9 of the largest |y|)."""
    u = (x - x.mean()) / (0.5 * np.ptp(x))
    design = np.column_stack([np.ones_like(u), u, u * u])
    coefficients, _, rank, _ = np.linalg.lstsq(design, y, rcond=None)
    if rank < 3 or x.size < 4:
        return False
    residual = y - design @ coefficients
    variance = residual @ residual / (x.size - 3)
    stderr = np.sqrt(variance * np.linalg.inv(design.T @ design)[2, 2])
    return bool(abs(coefficients[2]) > max(BRANCH_T * stderr, 1e-9 * np.max(np.abs(y))))


def _change_point(x, y, low, high):
    """The index c in [low, high] that minimises the squared residuals of y = constant for
    i < c plus a straight line for i >= c (both least squares, c >= 1, n - c >= 3)."""
    n = y.size
    xs = (x - x.mean()) / (x.std() or 1.0)
    ys = (y - y.mean()) / (y.std() or 1.0)
    count = np.arange(n + 1.0)
    s1 = np.concatenate([[0.0], np.cumsum(ys)])
    s2 = np.concatenate([[0.0], np.cumsum(ys * ys)])
    constant = s2 - s1 * s1 / np.maximum(count, 1.0)

    def tail(values):
        return np.concatenate([np.cumsum(values[::-1])[::-1], [0.0]])

    m = np.maximum(n - count, 1.0)
    tx, ty = tail(xs), tail(ys)
    vxx = tail(xs * xs) - tx * tx / m
    vxy = tail(xs * ys) - tx * ty / m
    vyy = tail(ys * ys) - ty * ty / m
    line = vyy - vxy * vxy / np.where(vxx > 0, vxx, np.inf)
    candidates = np.arange(max(low, 1), min(high, n - 3) + 1)
    if candidates.size == 0:
        raise ForceCurveError("too few points around the contact to locate it; record more "
                              "points off the surface")
    return int(candidates[np.argmin(constant[candidates] + line[candidates])])


def _tolerance(sigma, force):
    """The contact threshold k sigma, with a floor for noise-free data."""
    return CONTACT_THRESHOLD * sigma + 1e-12 * float(np.max(np.abs(force)))


def contact_point(curve: ForceCurve) -> ContactPoint:
    """Baseline and contact point of the approach (docs/afm.md, "Contact point").

    Overlap data: the contact is delta = 0 and the baseline 0. Piezo data: (1) the baseline
    b0 +- s0 from the first 10 % of the approach; (2) the contact lies at or before the first
    point from which on the force stays more than 5 s0 from b0; (3) refined by the change
    point c minimising the squared residuals of "constant for i < c, a line for i >= c" over
    the points up to 10 % of the approach past that first point; (4) the baseline is the mean of the c points before contact, its noise their standard
    deviation."""
    x, force = curve.approach_position, curve.approach_force
    if curve.cantilever_stiffness is None:
        inside = np.flatnonzero(x > 0)
        if inside.size == 0:
            raise ForceCurveError("approach segment never touches (no overlap > 0)")
        return ContactPoint(0.0, 0.0, 0.0, int(inside[0]), 0.0)
    n = force.size
    first = max(5, int(BASELINE_FRACTION * n))
    if n < first + 3:
        raise ForceCurveError(f"too few approach points ({n}) for a baseline and a contact")
    level, noise = float(force[:first].mean()), float(force[:first].std(ddof=1))
    peak = int(np.argmax(force))
    inside = np.abs(force[:peak + 1] - level) <= _tolerance(noise, force)
    departure = int(np.flatnonzero(inside)[-1]) + 1 if inside.any() else 0
    if inside[peak]:
        raise ForceCurveError("approach segment never leaves its baseline: no contact found "
                              f"(force within {CONTACT_THRESHOLD:g} sigma of the baseline)")
    if departure < first:
        raise ForceCurveError(f"the approach must start off the surface: its force leaves the "
                              f"baseline within the first {first} points (the baseline's "
                              f"first guess)")
    if departure >= n - 2:
        raise ForceCurveError("too few approach points in contact (fewer than 3); record the "
                              "curve further into contact")
    # the line part: the start of the loading branch only (it may kink further in)
    end = min(n, departure + first)
    index = _change_point(x[:end], force[:end], 2, departure)
    off = force[:index]
    noise = float(off.std(ddof=1)) if off.size > 1 else 0.0
    return ContactPoint(float(off.mean()), noise, noise / np.sqrt(off.size), index,
                        float(0.5 * (x[index - 1] + x[index])))


def _contact_stiffness(slope, k_cant):
    """Contact stiffness from the slope of F against position: the slope itself for overlap
    data, 1 / (1/slope - 1/k_cant) for piezo data (contact and cantilever in series)."""
    if k_cant is None:
        return slope
    return slope * k_cant / (k_cant - slope)


def _contact_stiffness_derivative(slope, k_cant):
    """d(contact stiffness)/d(slope): 1, or (k_cant / (k_cant - slope))^2 for piezo data."""
    return 1.0 if k_cant is None else (k_cant / (k_cant - slope)) ** 2


@dataclass(frozen=True)
class CurveAnalysis:
    """Quantities of one curve (docs/afm.md, "Force curves").

    k1, k2, kc [N/m] (kc NaN after a snap-off: the adhesive branch is not sampled); preload
    [N] (the loading line at the turning point) and pull_off [N] (where the unloading line
    meets the adhesive branch, or the unloading line at the snap-off), with their standard
    uncertainties preload_sigma, pull_off_sigma [N] from the line fits; pull_off_raw [N] the
    raw extreme -min F; f0 [N] from the force at the contact point; baseline_stderr [N] the
    standard error of the subtracted baseline, which shifts preload and pull-off of this curve
    together (0 for overlap data); noise [N] the force scatter per point about the fitted
    lines; snap_off whether the tip jumped off the end of the unloading line; contact the
    baseline and contact point; covariance the 4 x 4 covariance of (k1, k2, preload,
    pull_off) [SI], the baseline's included (it correlates preload and pull-off)."""

    k1: float
    k2: float
    kc: float
    preload: float
    pull_off: float
    pull_off_raw: float
    f0: float
    preload_sigma: float
    pull_off_sigma: float
    baseline_stderr: float
    noise: float
    snap_off: bool
    contact: ContactPoint
    covariance: np.ndarray = field(repr=False, compare=False)  # of (k1, k2, preload, pull_off)


def analyse_force_curve(curve: ForceCurve) -> CurveAnalysis:
    """Extract k1, k2, kc, the preload and the pull-off, with uncertainties, from one curve.

    The lines are fitted to the force against the recorded position (overlap or piezo
    position: the latter carries no noise, so the fits are ordinary least squares with noise
    in the force only) over windows chosen by position, never by the noisy force (docs/afm.md,
    "Force curves"); piezo slopes are converted to contact stiffnesses by
    :func:`_contact_stiffness`. Forces are taken relative to the baseline."""
    k_cant = curve.cantilever_stiffness
    contact = contact_point(curve)
    x_a, x_r = curve.approach_position, curve.retract_position
    f_a = curve.approach_force - contact.baseline
    f_r = curve.retract_force - contact.baseline
    x_turn = float(x_a[-1])
    # loading line over the last LOADING_WINDOW of the loading branch, halved while it curves
    # (e.g. a kink at the plastic flow limit); the preload is its value at the turn
    fraction = LOADING_WINDOW
    while True:
        window = np.zeros(x_a.size, bool)
        window[contact.index:] = True
        window &= x_a >= contact.position + (1.0 - fraction) * (x_turn - contact.position)
        loading = _line(x_a[window], f_a[window], "loading line (k1)")
        if window.sum() < 20 or not _curved(x_a[window], f_a[window]):
            break
        fraction /= 2
    preload = loading.at(x_turn)
    # retract: the minimum, the separation, the unloading and adhesive branches
    if k_cant is None:
        lowest = int(np.argmin(np.where(x_r > 0, f_r, np.inf)))
        beyond = np.flatnonzero(x_r[lowest + 1:] <= 0)
        separation = lowest + 1 + int(beyond[0]) if beyond.size else x_r.size
        x_sep = 0.0
    else:
        lowest = int(np.argmin(f_r))
        after = np.flatnonzero(np.abs(f_r[lowest + 1:])
                               <= _tolerance(contact.baseline_noise, f_r))
        tail_start = lowest + 1
        n_tail = x_r.size - tail_start
        if after.size == 0 or after[0] > n_tail - 3:
            raise ForceCurveError("the retract never returns to the baseline: record it past "
                                  "the separation")
        first_in = int(after[0])  # the first point of the tail back on the baseline
        if first_in >= 3:  # an adhesive branch may follow: locate the separation by a fit
            reverse = _change_point(x_r[tail_start:][::-1], f_r[tail_start:][::-1],
                                    3, n_tail - first_in)
            separation = tail_start + n_tail - reverse
        else:
            separation = tail_start + first_in
        x_sep = float(0.5 * (x_r[separation - 1] + x_r[separation]))
    if not -f_r[lowest] > _tolerance(contact.baseline_noise, f_r):
        raise ForceCurveError("no adhesion resolved: the retract force never falls more than "
                              f"{CONTACT_THRESHOLD:g} sigma below the baseline")
    in_contact = np.zeros(x_r.size, bool)
    in_contact[:separation] = True

    def unloading_fit(x_end, margin):
        chosen = in_contact & (x_r >= x_end + margin * (x_turn - x_end)) & (x_r <= x_turn)
        return _line(x_r[chosen], f_r[chosen], "unloading line (k2)")

    x_low = float(x_r[lowest])
    unloading = unloading_fit(x_low, BRANCH_MARGIN)
    adhesive = None
    chosen = in_contact & (x_r <= x_low - BRANCH_MARGIN * (x_low - x_sep)) & (
        x_r >= x_sep + BRANCH_MARGIN * (x_low - x_sep))
    if chosen.sum() >= 3:
        candidate = _line(x_r[chosen], f_r[chosen], "adhesive branch (kc)")
        pooled = (unloading.sse + candidate.sse) / max(unloading.n + candidate.n - 4, 1)
        spread = np.sqrt(unloading.slope_variance(pooled) + candidate.slope_variance(pooled))
        if abs(candidate.slope - unloading.slope) > BRANCH_T * spread:
            adhesive = candidate
    if adhesive is not None:  # refit both branches about the meet of the lines
        for _ in range(2):
            x_meet = adhesive.centre + (unloading.at(adhesive.centre) - adhesive.value) / (
                adhesive.slope - unloading.slope)
            unloading = unloading_fit(x_meet, BRANCH_MARGIN)
            chosen = in_contact & (x_r <= x_meet - BRANCH_MARGIN * (x_meet - x_sep)) & (
                x_r >= x_sep + BRANCH_MARGIN * (x_meet - x_sep))
            adhesive = _line(x_r[chosen], f_r[chosen], "adhesive branch (kc)")
        lines = (loading, unloading, adhesive)
    else:  # snap-off: the unloading line runs to the jump out of contact
        if separation >= x_r.size:
            raise ForceCurveError("the retract never leaves contact: record it past the "
                                  "separation")
        last = separation - 1
        unloading = unloading_fit(float(x_r[last]), 0.0)
        lines = (loading, unloading)
    noise_variance = sum(line.sse for line in lines) / sum(line.n - 2 for line in lines)
    # first-order error propagation: sources are each line's value and slope about its
    # centre (uncorrelated, variances sigma^2/n and sigma^2/sxx), the baseline level and the
    # position of a snap-off within its sampling step (uniform: variance step^2/12)
    jacobian = np.zeros((4, 8))  # rows k1, k2, preload, pull-off
    jacobian[0, 1] = _contact_stiffness_derivative(loading.slope, k_cant)
    jacobian[1, 3] = _contact_stiffness_derivative(unloading.slope, k_cant)
    jacobian[2, :2] = 1.0, x_turn - loading.centre
    jacobian[2, 6], jacobian[3, 6] = -1.0, 1.0  # a baseline error e: F_N - e, |f_pull| + e
    sources = np.array([1.0 / loading.n, 1.0 / loading.sxx, 1.0 / unloading.n,
                        1.0 / unloading.sxx, 0.0, 0.0, 0.0, 0.0]) * noise_variance
    sources[6] = contact.baseline_stderr ** 2
    if adhesive is not None:
        meet_force, gradient = _meet(unloading, adhesive)
        jacobian[3, 2:6] = -gradient
        sources[4:6] = noise_variance / adhesive.n, noise_variance / adhesive.sxx
        kc = -_contact_stiffness(adhesive.slope, k_cant)
    else:
        # the jump lies anywhere between the last point in contact and the first off it
        x_jump = float(0.5 * (x_r[last] + x_r[separation]))
        meet_force = unloading.at(x_jump)
        jacobian[3, 2:4] = -1.0, -(x_jump - unloading.centre)
        jacobian[3, 7] = -unloading.slope
        sources[7] = float(x_r[last] - x_r[separation]) ** 2 / 12.0
        kc = float("nan")
    covariance = (jacobian * sources) @ jacobian.T
    k1 = _contact_stiffness(loading.slope, k_cant)
    k2 = _contact_stiffness(unloading.slope, k_cant)
    # f0 from the force at the contact point z0: the loading line there is -f0 / (1 + k1/k),
    # the adhesive branch -f0 / (1 - kc/k) (k = k_cant; overlap data: k infinite, z0 = 0).
    # Piezo data with both lines: the two conditions fix z0 and f0 (g(z0) = 0 below, slope
    # k1 + kc), which locates z0 within a sampling step better than the snap-in does.
    if k_cant is None:
        f0_estimates = [-loading.at(0.0)] + ([] if adhesive is None else [-adhesive.at(0.0)])
    elif adhesive is None:
        f0_estimates = [-loading.at(contact.position) * (1.0 + k1 / k_cant)]
    else:
        def g(z):
            return loading.at(z) * (1.0 + k1 / k_cant) - adhesive.at(z) * (1.0 - kc / k_cant)
        z0 = contact.position - g(contact.position) / (k1 + kc)
        f0_estimates = [-loading.at(z0) * (1.0 + k1 / k_cant)]
    return CurveAnalysis(
        k1=float(k1), k2=float(k2), kc=float(kc), preload=float(preload),
        pull_off=float(-meet_force), pull_off_raw=float(-f_r[lowest]),
        f0=float(np.mean(f0_estimates)),
        preload_sigma=float(np.sqrt(max(covariance[2, 2] - sources[6], 0.0))),
        pull_off_sigma=float(np.sqrt(max(covariance[3, 3] - sources[6], 0.0))),
        baseline_stderr=contact.baseline_stderr, noise=float(np.sqrt(noise_variance)),
        snap_off=adhesive is None, contact=contact, covariance=covariance)


def _meet(first: _Line, second: _Line):
    """Force F_m where two fitted lines y = a_i + b_i (x - c_i) meet, and its gradient with
    respect to (a1, b1, a2, b2): x_m = (a2 - a1 + b1 c1 - b2 c2) / (b1 - b2),
    F_m = a1 + b1 (x_m - c1); dF_m/da1 = -b2/d, dF_m/db1 = -(x_m - c1) b2/d, dF_m/da2 = b1/d,
    dF_m/db2 = b1 (x_m - c2)/d with d = b1 - b2."""
    a1, b1, c1 = first.value, first.slope, first.centre
    a2, b2, c2 = second.value, second.slope, second.centre
    d = b1 - b2
    x = (a2 - a1 + b1 * c1 - b2 * c2) / d
    force = a1 + b1 * (x - c1)
    return float(force), np.array([-b2 / d, -(x - c1) * b2 / d, b1 / d, b1 * (x - c2) / d])


@dataclass(frozen=True)
class CurveSetAnalysis:
    """Several curves: mean k1, k2 [N/m] with standard errors, kc [N/m] with its standard error
    and interval including the uncertainty of k1 and k2 (quote these; ``pull_off_fit``'s kc
    treats k1, k2 as exact), the per-curve results and the pull-off fit (f0, kappa, ...)."""

    k1: float
    k1_stderr: float
    k2: float
    k2_stderr: float
    kc: float
    kc_stderr: float
    kc_interval: tuple[float, float]
    curves: tuple[CurveAnalysis, ...]
    pull_off_fit: PullOffFit


def analyse_force_curves(curves, **fit_options) -> CurveSetAnalysis:
    """Analyse each curve, average k1 and k2, and fit f0 and kc to (preload, pull-off).

    The (preload, pull-off) pairs go to :func:`fit_pull_off` with their uncertainties from the
    curve fits (errors in both variables). A baseline error b shifts a curve's preload by -b
    and its pull-off by +b, i.e. its residual from Tomas' line by (1 + kappa) b: it is added to
    the pull-off uncertainty as (1 + kappa0) baseline_stderr, kappa0 the slope of an ordinary
    line fit. kc's interval combines the pull-off fit's kappa interval with the standard errors
    of k1 and k2 in the compliance 1/kc (docs/afm.md, "From curves to f0 and kc").
    ``fit_options`` go to :func:`fit_pull_off` (e.g. ``confidence``); k1 and k2 are the means
    of the curves' slopes.
    """
    results = tuple(analyse_force_curve(curve) for curve in curves)
    if len(results) < 3:
        raise ParameterError("curves", f"{len(results)} curve(s)",
                             "at least 3 curves at different preloads")
    k1 = np.array([r.k1 for r in results])
    k2 = np.array([r.k2 for r in results])
    preload = np.array([r.preload for r in results])
    pull_off = np.array([r.pull_off for r in results])
    kappa0 = max(float(np.polyfit(preload, pull_off, 1)[0]), 0.0) if np.ptp(preload) > 0 else 0.0
    floor = 1e-12 * float(np.max(np.abs(pull_off)))  # noise-free curves: round-off only
    preload_sigma = np.maximum([r.preload_sigma for r in results], floor)
    pull_off_sigma = np.maximum(np.hypot([r.pull_off_sigma for r in results],
                                         (1.0 + kappa0) * np.array([r.baseline_stderr
                                                                    for r in results])), floor)
    data = PullOffData(preload, pull_off, preload_sigma, pull_off_sigma)
    fit = fit_pull_off(data, None, float(k1.mean()), float(k2.mean()), **fit_options)
    k1_stderr = float(k1.std(ddof=1) / np.sqrt(k1.size))
    k2_stderr = float(k2.std(ddof=1) / np.sqrt(k2.size))
    kc_stderr, kc_interval = _kc_uncertainty(fit, results, preload_sigma, pull_off_sigma)
    return CurveSetAnalysis(k1=float(k1.mean()), k1_stderr=k1_stderr, k2=float(k2.mean()),
                            k2_stderr=k2_stderr, kc=fit.kc, kc_stderr=kc_stderr,
                            kc_interval=kc_interval, curves=results, pull_off_fit=fit)


def _kc_uncertainty(fit: PullOffFit, results, preload_sigma, pull_off_sigma):
    """kc's standard error and interval (docs/afm.md, "From curves to f0 and kc").

    First-order propagation into the compliance psi = 1/kc = (1/kappa)(1/k1 - 1/k2) - 1/k2 of
    every curve's covariance C_j of (k1_j, k2_j, F_N,j, |f_pull|_j): k1, k2 are the means of
    the curves' values and kappa the weighted slope of the pull-off line, whose sensitivity to
    the point j is dkappa/dy_j = w_j (x_j - xbar)/Sxx, dkappa/dx_j = w_j (r_j - kappa (x_j -
    xbar))/Sxx (weights w_j = 1/(sigma_y^2 + kappa^2 sigma_x^2), r_j the residual). var(psi) =
    sum_j g_j^T C_j g_j with g_j = (psi_k1/N, psi_k2/N, psi_kappa dkappa/dx_j, psi_kappa
    dkappa/dy_j); it keeps the correlations within a curve (k2 and the pull-off come from the
    same unloading line). Normal quantiles (the variances come from hundreds of points per
    line), scaled by the reduced chi-square where the pull-off fit scaled its covariance;
    kc in [1/(psi + z se), 1/(psi - z se)], the upper end infinite if psi <= z se."""
    k1, k2, kappa = fit.k1, fit.k2, fit.kappa
    if fit.model != "tomas-line" or not kappa > 0:  # the full model: k1, k2 taken as exact
        return fit.kc_stderr, fit.kc_interval
    x = np.array([r.preload for r in results])
    y = np.array([r.pull_off for r in results])
    weight = 1.0 / (np.asarray(pull_off_sigma) ** 2 + kappa**2 * np.asarray(preload_sigma) ** 2)
    x_mean = weight @ x / weight.sum()
    y_mean = weight @ y / weight.sum()
    sxx = weight @ (x - x_mean) ** 2
    residual = y - y_mean - kappa * (x - x_mean)
    dkappa_dy = weight * (x - x_mean) / sxx
    dkappa_dx = weight * (residual - kappa * (x - x_mean)) / sxx
    psi = (1.0 / kappa) * (1.0 / k1 - 1.0 / k2) - 1.0 / k2
    psi_kappa = -(1.0 / k1 - 1.0 / k2) / kappa**2
    psi_k1 = -1.0 / (kappa * k1**2)
    psi_k2 = (1.0 + 1.0 / kappa) / k2**2
    count = len(results)
    variance = 0.0
    for j, result in enumerate(results):
        g = np.array([psi_k1 / count, psi_k2 / count, psi_kappa * dkappa_dx[j],
                      psi_kappa * dkappa_dy[j]])
        variance += g @ result.covariance @ g
    if fit.covariance_scaled:
        variance *= fit.chi2_reduced
    spread = math.sqrt(variance)
    z = float(stats.norm.ppf(0.5 + fit.confidence / 2))
    interval = (1.0 / (psi + z * spread), 1.0 / (psi - z * spread) if psi > z * spread
                else math.inf)
    return fit.kc**2 * spread, interval


def synthetic_force_curve(params: LudingParameters, preload: float, *, points: int = 400,
                          force_noise: float = 0.0, cantilever_stiffness: float | None = None,
                          a12: float | None = None, noise_outside_contact: bool = False,
                          seed=None) -> ForceCurve:
    """A force-distance curve of the law up to ``preload`` [N] and back past separation.

    Without ``cantilever_stiffness`` the positions are overlaps: ``points`` overlaps from
    -0.2 delta_max to delta_max and back, the force the law's along that path.

    With ``cantilever_stiffness`` k_cant [N/m] the positions are piezo positions z [m], the
    controlled variable: ``points`` equally spaced values from z_low to z_max = delta_max +
    F_N / k_cant and back, and at each the tip sits where the cantilever and the contact are in
    quasi-static, stable equilibrium, z = delta + F(delta) / k_cant (docs/afm.md, "Synthetic
    curves"). Where that equilibrium is lost the tip jumps at constant z: in at the contact
    (z = 0, the snap-in) and, for k_cant < kc, out of contact at the end of the unloading line
    (the snap-off: the adhesive branch is unstable, d(F + k_cant delta)/d delta = k_cant - kc
    < 0), so the retract curve is monotone in z and the force jumps from -|f_pull| to 0.
    z_low = z_sep - 0.2 (z_max - z_sep), with z_sep the piezo position where the tip separates.

    Gaussian force noise of standard deviation ``force_noise`` [N] is added while in contact,
    or at every point with ``noise_outside_contact`` (as in measured curves, whose deflection
    signal is noisy off the surface too). Piezo positions carry no noise.
    """
    rng = np.random.default_rng(seed)
    delta_max = float(overlap_at_preload(params, positive("preload", preload), a12))
    if cantilever_stiffness is None:
        approach = np.linspace(-0.2 * delta_max, delta_max, points)
        retract = np.linspace(delta_max, -0.2 * delta_max, points)
        positions = np.concatenate([approach, retract])
        forces = normal_force_path(params, positions, a12)
    else:
        positions, forces = _piezo_equilibrium(params, delta_max, points, a12,
                                               positive("cantilever_stiffness",
                                                        cantilever_stiffness))
    mask = np.ones(forces.size, bool) if noise_outside_contact else forces != 0
    forces = forces + force_noise * rng.standard_normal(forces.size) * mask
    return ForceCurve(positions[:points], forces[:points], positions[points:], forces[points:],
                      cantilever_stiffness)


_DENSE = 20  # dense overlap points per output point of the equilibrium search


def _piezo_equilibrium(params, delta_max, points, a12, k_cant):
    """Piezo positions and forces of the quasi-static approach and retract (see
    :func:`synthetic_force_curve`): returns (z, F), the approach then the retract.

    Along a dense overlap path the piezo position of equilibrium is z(delta) = delta +
    F(delta) / k_cant. Driving z up (approach), the tip sits at the first path point whose z
    reaches the target (the running maximum of z(delta)); driving it down (retract), at the
    first whose z falls to it (running minimum). Where z(delta) turns back (an unstable branch)
    the target is first reached past the turn: the jump. The overlap is interpolated between
    the two path points that bracket the target, the force re-evaluated by the law along the
    tip's (monotone) overlap history and z = delta + F / k_cant recomputed, so that positions
    and forces satisfy the equilibrium exactly."""
    dense = _DENSE * points
    down = np.linspace(delta_max, 0.0, dense)[:-1]  # in contact, delta_max to just above 0
    z_down = down + normal_force_path(params, down, a12) / k_cant
    z_max = float(z_down[0])
    z_sep = min(float(z_down.min()), 0.0)
    z_low = z_sep - 0.2 * (z_max - z_sep)
    target_up = np.linspace(z_low, z_max, points)
    target_down = target_up[::-1]
    path_up = np.linspace(z_low, delta_max, dense)
    path_down = path_up[::-1]
    delta_up = _first_passage(path_up, path_up + normal_force_path(params, path_up, a12)
                              / k_cant, target_up, rising=True)
    delta_down = _first_passage(path_down, path_down + normal_force_path(params, path_down, a12)
                                / k_cant, target_down, rising=False)
    delta = np.concatenate([delta_up, delta_down])
    force = normal_force_path(params, delta, a12)
    return delta + force / k_cant, force


def _first_passage(delta, z, target, rising):
    """Overlap at which the path (delta, z) first reaches each target z (see above)."""
    sign = 1.0 if rising else -1.0
    reach = np.maximum.accumulate(sign * z)
    index = np.clip(np.searchsorted(reach, sign * target, side="left"), 1, delta.size - 1)
    lo, hi = index - 1, index
    weight = (sign * target - sign * z[lo]) / (sign * z[hi] - sign * z[lo])
    result = delta[lo] + np.clip(weight, 0.0, 1.0) * (delta[hi] - delta[lo])
    result[sign * target <= reach[0]] = delta[0]
    return result
