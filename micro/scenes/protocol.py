"""The shear-test protocol's decisions, as pure functions of measured time series
(ASTM D6128 / D6773 logic; docs/physics.md section 8).

Steady state (preshear): over the last ``window`` of shear strain, the shear stress tau has
reached steady state when both

* its relative drift is small: |slope of a least-squares line of tau against strain| x window
  / mean(tau) <= ``tolerance``, and
* the two halves of the window agree: |mean(second half) - mean(first half)| / mean(tau)
  <= ``tolerance``,

at the earliest strain at which this holds (strain measured from the start of shearing).

Peak (shear to failure at sigma_sh < sigma_pre): tau is smoothed by a moving average over
``smoothing`` of strain; the peak is the maximum of the smoothed curve if the curve falls by at
least ``drop`` (relative) after it, a "peak" failure; otherwise the stress has not peaked within
the record and the value reported is the mean over the last ``smoothing`` of strain, flagged as
a "plateau" failure (a loose, hardening packing has no peak: its yield is the plateau).

Critical state, noise-aware (:func:`critical_state`): a trend test on the last ``window`` of
strain of tau **and** of the cell height (volume), each from block means
(:mod:`micro.scenes.series_statistics`: blocks of 4 tau_int samples, tau_int the integrated
autocorrelation time), after at least ``min_strain`` of shear and with at least
``min_blocks`` blocks. With b the slope of the block means against strain, se(b) its standard
error and t the Student quantile (95 % two-sided, blocks - 2 dof), a series is steady when its
trend is not significant, |b| <= t se(b). The relative drift over the window is bounded by

    D = (|b| + t se(b)) window / |mean|,

reported for both series: the resolution of the test (a stationary record is accepted with
probability about 0.95 per series; a drift well below D may go unseen). With ``tolerance``
(``height_tolerance``) the test also demands D <= tolerance, an equivalence test that needs
enough independent blocks to show the drift is small (measured on synthetic records of 1,000
samples over 1.0 strain with 30 % AR(1) noise, correlation strain 0.01: D = 0.42 for tau over a
0.5 window, so an equivalence margin of a few percent needs the mean of many replicates, or the
height, whose noise is far smaller). Unlike :func:`steady_state`, whose drift and
half-difference are point values that noise alone brings under a tolerance by chance (on the
same records it accepts 98 % of those drifting by 20 % over the window), the trend test asks
whether the data show a drift.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from micro.scenes.series_statistics import trend
from micro.validation import ParameterError, finite_array, in_range, positive


def _series(strain, tau):
    strain = finite_array("strain", strain)
    tau = finite_array("tau", tau)
    if strain.size != tau.size:
        raise ParameterError("tau", f"array of length {tau.size}",
                             f"as long as strain ({strain.size})")
    if strain.size < 4:
        raise ParameterError("strain", f"{strain.size} samples", "at least 4 samples")
    if np.any(np.diff(strain) <= 0):
        raise ParameterError("strain", "a non-increasing record", "strictly increasing samples")
    return strain, tau


@dataclass(frozen=True)
class SteadyState:
    """Result of :func:`steady_state`: reached at ``strain`` with mean tau ``tau`` [Pa] over
    the window, its relative drift and half-difference; ``reached`` False if never."""

    reached: bool
    strain: float | None
    tau: float | None
    drift: float | None
    half_difference: float | None


def _window_measures(strain, tau, start, stop):
    s, t = strain[start:stop], tau[start:stop]
    mean = t.mean()
    if mean <= 0:
        return np.inf, np.inf, mean
    slope = np.polyfit(s, t, 1)[0]
    drift = abs(slope) * (s[-1] - s[0]) / mean
    half = s.size // 2
    difference = abs(t[half:].mean() - t[:half].mean()) / mean
    return drift, difference, mean


def steady_state(strain, tau, *, window: float = 0.1, tolerance: float = 0.02) -> SteadyState:
    """Earliest strain at which tau is steady over the preceding ``window`` (module doc)."""
    strain, tau = _series(strain, tau)
    window = positive("window", window)
    positive("tolerance", tolerance)
    for last in range(strain.size):
        if strain[last] - strain[0] < window:
            continue
        first = int(np.searchsorted(strain, strain[last] - window, side="left"))
        if last - first + 1 < 4:
            continue
        drift, difference, mean = _window_measures(strain, tau, first, last + 1)
        if drift <= tolerance and difference <= tolerance:
            return SteadyState(True, float(strain[last]), float(mean), float(drift),
                               float(difference))
    return SteadyState(False, None, None, None, None)


@dataclass(frozen=True)
class Failure:
    """Result of :func:`peak`: tau at failure [Pa], the strain there, and the kind
    ("peak" or "plateau")."""

    tau: float
    strain: float
    kind: str


def peak(strain, tau, *, smoothing: float = 0.02, drop: float = 0.03) -> Failure:
    """The failure shear stress of a shear-to-failure record (module doc for the rule)."""
    strain, tau = _series(strain, tau)
    smoothing = positive("smoothing", smoothing)
    positive("drop", drop)
    # trailing moving average over `smoothing` of strain
    first = np.searchsorted(strain, strain - smoothing, side="left")
    cumulative = np.concatenate([[0.0], np.cumsum(tau)])
    index = np.arange(strain.size)
    smoothed = (cumulative[index + 1] - cumulative[first]) / (index + 1 - first)
    top = int(np.argmax(smoothed))
    after = smoothed[top:]
    if smoothed[top] > 0 and after.min() <= (1 - drop) * smoothed[top]:
        return Failure(float(smoothed[top]), float(strain[top]), "peak")
    tail = strain >= strain[-1] - smoothing
    return Failure(float(tau[tail].mean()), float(strain[-1]), "plateau")


@dataclass(frozen=True)
class CriticalState:
    """Result of :func:`critical_state` for the last ``window`` of a record ending at
    ``strain``: ``reached``, why not (``reason``, empty when reached), the window mean of tau
    [Pa] and its standard error (block means), the relative drift of tau and its upper bound D
    over the window, the same for the height (None without a height record), and the number of
    blocks of tau."""

    reached: bool
    reason: str
    strain: float
    tau: float | None
    tau_error: float | None
    tau_drift: float | None
    tau_drift_bound: float | None
    height_drift: float | None
    height_drift_bound: float | None
    blocks: int


def _drift(strain, values, window, confidence):
    line = trend(strain, values, confidence=confidence)
    scale = window / abs(line.mean) if line.mean != 0 else np.inf
    return line, line.slope * scale, (abs(line.slope) + line.t * line.slope_error) * scale


def critical_state(strain, tau, height=None, *, window: float = 0.5, min_strain: float = 0.5,
                   tolerance: float | None = None, height_tolerance: float | None = None,
                   min_blocks: int = 6, confidence: float = 0.95) -> CriticalState:
    """Is the record (strain from the start of shearing, tau [Pa], optionally the cell height
    [m]) at a critical state over its last ``window`` of strain? (Module docstring.)"""
    strain, tau = _series(strain, tau)
    positive("window", window)
    in_range("min_strain", min_strain, 0.0, 1e6)
    for name, value in (("tolerance", tolerance), ("height_tolerance", height_tolerance)):
        if value is not None:
            positive(name, value)
    if height is not None:
        height = finite_array("height", height, ndim=1)
        if height.size != strain.size:
            raise ParameterError("height", f"array of length {height.size}",
                                 f"as long as strain ({strain.size})")
    end = float(strain[-1])
    sheared = end - float(strain[0])
    measured = dict(tau=None, tau_error=None, tau_drift=None, tau_drift_bound=None,
                    height_drift=None, height_drift_bound=None, blocks=0)

    def result(reason=""):
        return CriticalState(not reason, reason, end, **measured)

    if sheared < max(window, min_strain):
        return result(f"sheared {sheared:.3g} < {max(window, min_strain):g}")
    inside = strain >= end - window
    series = [("tau", tau, tolerance)] + ([] if height is None else
                                           [("height", height, height_tolerance)])
    reasons = []
    for name, values, limit in series:
        try:
            line, drift, bound = _drift(strain[inside], values[inside], window, confidence)
        except ParameterError:
            return result(f"fewer than 3 independent blocks of {name} in the window")
        measured[f"{name}_drift"], measured[f"{name}_drift_bound"] = drift, bound
        if name == "tau":
            measured.update(tau=line.mean, tau_error=line.mean_error, blocks=line.blocks)
        if line.blocks < min_blocks:
            reasons.append(f"{line.blocks} independent blocks of {name} < {min_blocks}")
        elif abs(line.slope) > line.t * line.slope_error:
            reasons.append(f"{name} drifts by {drift:+.3g} over the window (significant)")
        elif limit is not None and bound > limit:
            reasons.append(f"{name} drift bound {bound:.3g} > {limit:g}")
    return result("; ".join(reasons))
