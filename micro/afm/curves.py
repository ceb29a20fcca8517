"""Force-distance curves: from approach/retract data to k1, k2, the pull-off force, kc and f0.

A curve is one approach (loading) and one retract (unloading) segment of one contact, each a
force F [N] (repulsion positive) against either the overlap delta [m] or the piezo position z
[m] of a cantilever with spring constant k_cant [N/m]. For piezo data the overlap follows from
the cantilever deflection F / k_cant::

    delta = (z - z_contact) - (F - F_contact) / k_cant

where z_contact is the piezo position at the first approach point in contact (the snap-in,
where the force jumps from zero to -f0) and F_contact the force there. The contact stiffness
k1 is only resolved if k_cant is not much softer than k1: the overlap is the small difference of
two large displacements.

What each curve gives (Luding's law with constant adhesion, docs/physics.md section 3):

* k1: slope of the loading segment F = k1 delta - f0 (least-squares line over the contact part
  of the approach), with the intercept an estimate of -f0;
* preload F_N: the largest force;
* k2: slope of the unloading line F = k2 (delta - delta_0) - f0 fitted on the retract points
  between 90 % and 30 % of the way from the preload down to the minimum force;
* kc and the pull-off: the adhesive branch F = -kc delta - f0 (retract points past the minimum
  while in contact) is fitted as a line; the pull-off is the force where it meets the unloading
  line, which is less biased by noise than the raw minimum (also reported).

Several curves at different preloads give (preload, pull-off) pairs for :func:`fit_pull_off`,
which yields f0 and kc with uncertainties (:func:`analyse_force_curves`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
        """(approach overlap, retract overlap) [m], converting piezo positions if needed."""
        if self.cantilever_stiffness is None:
            return self.approach_position, self.retract_position
        contact = np.flatnonzero(self.approach_force != 0.0)
        if contact.size == 0:
            raise ForceCurveError("approach segment never touches (force zero throughout)")
        first = contact[0]
        z0 = self.approach_position[first]
        f_contact = self.approach_force[first]
        k = self.cantilever_stiffness
        # the first contact point has overlap ~0: put it at zero overlap
        approach = (self.approach_position - z0) - (self.approach_force - f_contact) / k
        retract = (self.retract_position - z0) - (self.retract_force - f_contact) / k
        return approach, retract


@dataclass(frozen=True)
class CurveAnalysis:
    """Quantities of one curve: k1, k2, kc [N/m]; preload, pull_off, pull_off_raw, f0 [N]."""

    k1: float
    k2: float
    kc: float
    preload: float
    pull_off: float
    pull_off_raw: float
    f0: float


def _line(x, y, what):
    if x.size < 3:
        raise ForceCurveError(f"too few points ({x.size}) to fit the {what}; record the curve "
                              f"more densely")
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope), float(intercept)


def analyse_force_curve(curve: ForceCurve) -> CurveAnalysis:
    """Extract k1, k2, kc, preload and pull-off from one curve (see the module doc)."""
    approach_delta, retract_delta = curve.overlaps()
    contact = approach_delta > 0
    k1, intercept = _line(approach_delta[contact], curve.approach_force[contact],
                          "loading line (k1)")
    force = curve.retract_force
    peak = int(np.argmax(force))
    preload = float(force[peak])
    in_contact = retract_delta > 0
    lowest = peak + int(np.argmin(np.where(in_contact[peak:], force[peak:], np.inf)))
    f_min = float(force[lowest])
    span = preload - f_min
    unloading = np.zeros(force.size, bool)
    unloading[peak:lowest] = True
    unloading &= (force <= preload - 0.1 * span) & (force >= f_min + 0.3 * span)
    k2, k2_intercept = _line(retract_delta[unloading], force[unloading], "unloading line (k2)")
    adhesive = np.zeros(force.size, bool)
    adhesive[lowest + 1:] = True
    adhesive &= in_contact
    slope, adhesive_intercept = _line(retract_delta[adhesive], force[adhesive],
                                      "adhesive branch (kc)")
    kc = -slope
    # meet of the unloading line and the adhesive branch
    meet = (adhesive_intercept - k2_intercept) / (k2 - slope)
    pull_off = -(k2 * meet + k2_intercept)
    return CurveAnalysis(k1=k1, k2=k2, kc=kc, preload=preload, pull_off=float(pull_off),
                         pull_off_raw=-f_min, f0=float(-0.5 * (intercept + adhesive_intercept)))


@dataclass(frozen=True)
class CurveSetAnalysis:
    """Several curves: mean k1, k2 with standard errors, per-curve results and the pull-off fit."""

    k1: float
    k1_stderr: float
    k2: float
    k2_stderr: float
    curves: tuple[CurveAnalysis, ...]
    pull_off_fit: PullOffFit


def analyse_force_curves(curves, **fit_options) -> CurveSetAnalysis:
    """Analyse each curve, average k1 and k2, and fit f0 and kc to (preload, pull-off).

    ``fit_options`` go to :func:`fit_pull_off` (e.g. ``confidence``); k1 and k2 are the means
    of the curves' slopes.
    """
    results = tuple(analyse_force_curve(curve) for curve in curves)
    if len(results) < 2:
        raise ParameterError("curves", f"{len(results)} curve(s)",
                             "at least 2 curves at different preloads")
    k1 = np.array([r.k1 for r in results])
    k2 = np.array([r.k2 for r in results])
    data = PullOffData(np.array([r.preload for r in results]),
                       np.array([r.pull_off for r in results]))
    fit = fit_pull_off(data, None, float(k1.mean()), float(k2.mean()), **fit_options)
    return CurveSetAnalysis(k1=float(k1.mean()), k1_stderr=float(k1.std(ddof=1) / np.sqrt(k1.size)),
                            k2=float(k2.mean()), k2_stderr=float(k2.std(ddof=1) / np.sqrt(k2.size)),
                            curves=results, pull_off_fit=fit)


def synthetic_force_curve(params: LudingParameters, preload: float, *, points: int = 400,
                          force_noise: float = 0.0, cantilever_stiffness: float | None = None,
                          a12: float | None = None, seed=None) -> ForceCurve:
    """A force-distance curve of the law up to ``preload`` [N] and back past separation.

    Gaussian force noise of standard deviation ``force_noise`` [N] is added while in contact.
    With ``cantilever_stiffness`` the positions are piezo positions z = delta + F / k_cant.
    """
    rng = np.random.default_rng(seed)
    delta_max = float(overlap_at_preload(params, positive("preload", preload), a12))
    approach = np.linspace(-0.2 * delta_max, delta_max, points)
    retract = np.linspace(delta_max, -0.2 * delta_max, points)
    forces = normal_force_path(params, np.concatenate([approach, retract]), a12)
    forces = forces + force_noise * rng.standard_normal(forces.size) * (forces != 0)
    positions = np.concatenate([approach, retract])
    if cantilever_stiffness is not None:
        positions = positions + forces / positive("cantilever_stiffness", cantilever_stiffness)
    return ForceCurve(positions[:points], forces[:points], positions[points:], forces[points:],
                      cantilever_stiffness)
