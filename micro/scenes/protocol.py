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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from micro.validation import ParameterError, finite_array, positive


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
