"""The continuum parameters from DEM measurements, and the predictions against the DEM
(docs/cross_scale.md).

**Parameters.** From the periodic-cell replicated shear test: the points' failure stresses
(P packings x K snapshots per point) and, per curve, the dilatancy angle over the same failure
window (:func:`homogenize.dilatancy.simple_shear_dilatancy`: tan psi = d ln h / d gamma). The
line through the points gives (c_h, phi_h) on the horizontal plane; Davis' reading, chosen by
the measured psi (docs/physics.md section 10), gives the Mohr-Coulomb c and phi
(:func:`macro.consistency.continuum_parameters`, psi clipped to [0, phi_h]: a compacting
failure (psi < 0) is read as psi = 0, one at psi >= phi_h as associated flow). Intervals:
the packings are the independent replicates (every point and psi of one packing share its
state, so they are estimated together): each packing's own locus, psi, c and phi
(:func:`parameter_estimates`), and about the central estimate the Student-t interval of the
packings' spread, t_{0.975, P-1} s / sqrt(P) (:func:`replicate_interval`). A percentile
bootstrap over 2-3 packings would be far too narrow (2 packings: 3 distinct draws; measured
in the quick study: FEM interval +-8 % against the t interval's +-60 %). E and nu come from
the biaxial boxes' quasi-static small-strain probes
(:func:`homogenize.dilatancy.plane_strain_moduli`), mean over the seeds per sigma_3 > 0; an
elastic-perfectly plastic model's limit stresses do not depend on them.

**Predictions.** For each confining stress sigma_3 of the DEM boxes the FEM biaxial
(:func:`macro.biaxial.run_biaxial`, the DEM box's aspect and platens) gives the peak
sigma_1; its interval is the t interval of the packings' closed forms
sigma_3 K_p + 2 c sqrt(K_p) (the smooth-platen FEM reproduces it, tests/macro) times the
ratio of the FEM to the smooth one at the central parameters. The DEM value is the mean over
the seeds of each box's peak sigma_1 (the record smoothed by a running mean of
:data:`PEAK_SMOOTHING` samples, so that one noisy sample does not make the peak) with a
Student-t 95 % interval. A prediction holds when

    |fem - dem| <= sqrt(h_fem^2 + h_dem^2) + a,

h the half-widths of the two intervals on the side facing the other value and a the FEM's
discretisation allowance: the change of the rough-platen peak from ny / 2 to ny elements
(the rough specimen converges from above, about halving its excess per refinement,
docs/macro.md "Biaxial test").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from homogenize.dilatancy import plane_strain_moduli, simple_shear_dilatancy
from macro.consistency import continuum_parameters


#: running-mean width (samples) of a DEM box's sigma_1 record before its peak is read
PEAK_SMOOTHING = 3


def curve_dilatancy(curves, window) -> np.ndarray:
    """psi [deg] of each :class:`micro.scenes.replicated_test.ShearCurve` over the failure
    ``window`` (strains a, b)."""
    a, b = window
    out = []
    for curve in curves:
        inside = (curve.strain >= a) & (curve.strain <= b)
        out.append(simple_shear_dilatancy(curve.strain[inside], curve.height[inside]))
    return np.array(out)


def davis_reading(c_h: float, phi_h: float, psi: float):
    """Mohr-Coulomb parameters of the horizontal-plane locus (c_h [Pa], phi_h [deg]) read with
    the measured psi [deg] clipped to [0, phi_h] (module docstring); None for a locus the
    continuum cannot carry (c_h < 0 or phi_h outside [0, 90))."""
    if not (c_h >= 0 and 0 <= phi_h < 90):
        return None
    return continuum_parameters(c_h, phi_h, min(max(psi, 0.0), phi_h))


def mohr_coulomb_of(c_h, phi_h, psi):
    """Davis' inversion (:func:`macro.consistency.continuum_parameters`) as algebra,
    vectorised and defined for any sign of c_h: sin(phi) = sin(phi_h) / cos(phi_h - psi),
    c = c_h tan(phi) / tan(phi_h), psi clipped to [0, phi_h] (module docstring); (c [Pa], phi
    [deg])."""
    phi_h = np.asarray(phi_h, float)
    psi = np.clip(psi, 0.0, np.maximum(phi_h, 0.0))
    sine = np.sin(np.radians(phi_h)) / np.cos(np.radians(phi_h - psi))
    phi = np.degrees(np.arcsin(np.clip(sine, -1.0, 1.0)))
    ratio = np.where(phi_h > 0, np.tan(np.radians(phi)) / np.tan(np.radians(
        np.where(phi_h > 0, phi_h, 1.0))), 1.0)
    return np.asarray(c_h) * ratio, phi


@dataclass(frozen=True)
class ParameterEstimates:
    """The central estimate (from the points' means over every curve) and the per-unit
    estimates of (c_h, phi_h, psi, c, phi): one unit per packing (its snapshots averaged; the
    packings are the independent replicates), per snapshot when there is one packing
    (correlated: intervals too narrow, ``units`` says which)."""

    central: dict
    per_unit: dict
    units: str


def _fit(sigma, tau):
    slope, intercept = np.polyfit(sigma, tau, 1)
    return float(intercept), math.degrees(math.atan(slope))


def parameter_estimates(sigma, tau_values, psi_values) -> ParameterEstimates:
    """(c_h, phi_h) of the line through the points and the mean psi, centrally and per unit
    (:class:`ParameterEstimates`). ``sigma``: the points' normal stresses [Pa];
    ``tau_values`` and ``psi_values``: per point a (P, K) array of the curves' failure
    stresses [Pa] and dilatancy angles [deg]."""
    tau = np.stack([np.asarray(v, float) for v in tau_values])      # (points, P, K)
    psi = np.stack([np.asarray(v, float) for v in psi_values])
    c_h, phi_h = _fit(sigma, tau.mean(axis=(1, 2)))
    psi_mean = float(psi.mean())
    reading = davis_reading(c_h, phi_h, psi_mean)
    central = {"c_h": c_h, "phi_h": phi_h, "psi": psi_mean,
               "c": None if reading is None else reading.c,
               "phi": None if reading is None else reading.phi,
               "psi_used": None if reading is None else reading.psi,
               "interpretation": None if reading is None else reading.interpretation}
    packings = tau.shape[1] >= 2
    unit_tau = tau.mean(axis=2) if packings else tau[:, 0, :]
    unit_psi = psi.mean(axis=(0, 2)) if packings else psi[:, 0, :].mean(axis=0)
    fits = np.array([_fit(sigma, unit_tau[:, u]) for u in range(unit_tau.shape[1])])
    c, phi = mohr_coulomb_of(fits[:, 0], fits[:, 1], unit_psi)
    per_unit = {"c_h": fits[:, 0], "phi_h": fits[:, 1], "psi": unit_psi, "c": c, "phi": phi}
    return ParameterEstimates(central, per_unit,
                              "packings" if packings else "snapshots of one packing")


def replicate_interval(central: float, values) -> list[float] | None:
    """central +- t_{0.975, n-1} s / sqrt(n), s the standard deviation of the n unit
    estimates ``values`` (None for n < 2)."""
    values = np.asarray(values, float)
    if values.size < 2:
        return None
    half = stats.t.ppf(0.975, values.size - 1) * values.std(ddof=1) / math.sqrt(values.size)
    return [float(central - half), float(central + half)]


def peak_stress(sigma_1) -> float:
    """The peak of a DEM box's sigma_1 record [Pa] after a running mean of
    :data:`PEAK_SMOOTHING` samples."""
    kernel = np.ones(PEAK_SMOOTHING) / PEAK_SMOOTHING
    return float(np.convolve(np.asarray(sigma_1, float), kernel, mode="valid").max())


def window_stress(axial_strain, volumetric_strain, sigma_1, window) -> float:
    """The mean sigma_1 [Pa] of a DEM box over the window (a, b) of the maximum shear strain
    gamma = eps_1 - eps_3 = 2 eps_1 - eps_v (compression positive): the estimator of the
    shear test's failure stress (a window mean over its shear strain, not a peak) applied to
    the box, a diagnostic next to the peak."""
    gamma = 2.0 * np.asarray(axial_strain) - np.asarray(volumetric_strain)
    inside = (gamma >= window[0]) & (gamma <= window[1])
    return float(np.asarray(sigma_1)[inside].mean()) if inside.any() else math.nan


def mean_interval(values) -> tuple[float, list[float] | None]:
    """Mean and Student-t 95 % interval of replicates (None for one)."""
    values = np.asarray(values, float)
    mean = float(values.mean())
    return mean, replicate_interval(mean, values)


def moduli(results) -> dict:
    """E [Pa] and nu [-] from the small-strain probes of ``results`` (biaxial runs at one
    sigma_3): mean and interval over the boxes whose probe gives a continuum; ``failed`` counts
    the others (e.g. an unconfined box, whose side walls do not follow the packing)."""
    values, failed = [], 0
    for result in results:
        probe = result["probe"]
        try:
            m = plane_strain_moduli(probe["axial_strain"], probe["volumetric_strain"],
                                    probe["sigma_1"])
        except ValueError:
            failed += 1
            continue
        values.append((m.E, m.nu))
    if not values:
        return {"E": None, "nu": None, "E_ci": None, "nu_ci": None, "failed": failed}
    E, E_ci = mean_interval([v[0] for v in values])
    nu, nu_ci = mean_interval([v[1] for v in values])
    return {"E": E, "E_ci": E_ci, "nu": nu, "nu_ci": nu_ci, "failed": failed}


def verdict(dem: float, dem_ci, fem: float, fem_ci, allowance: float = 0.0
            ) -> tuple[float, bool, float]:
    """(relative difference (fem - dem) / dem, passed, tolerance) by the rule of the module
    docstring; the tolerance is the accepted |fem - dem| over dem (a check whose tolerance is
    of the order of the value itself cannot tell a good prediction from a bad one); a missing
    interval counts as zero width."""
    def half(ci, value, towards):
        if ci is None:
            return 0.0
        return (ci[1] - value) if towards > value else (value - ci[0])

    spread = math.hypot(half(dem_ci, dem, fem), half(fem_ci, fem, dem))
    passed = abs(fem - dem) <= spread + allowance
    relative = (lambda x: x / abs(dem) if dem else math.inf)
    return relative(fem - dem), bool(passed), relative(spread + allowance)
