"""Parameter sets that carry the AFM fit's uncertainty into the DEM (first order).

The macroscopic cohesion follows the maximal microscopic attraction |f_min| of a contact
consolidated at the typical contact force (``studies.cohesion_vs_adhesion``), and |f_min| is
the pull-off force the AFM fit measures: |f_pull|(F_N; f0, kc) (:func:`micro.contact.pull_off_force`).
So the yield-locus band due to the adhesion uncertainty is bracketed by the two parameter sets
that move |f_pull| at the typical consolidation force

    F_N = pi sigma_pre d L_z / (phi Z)                                          [N]

(2D Love-Weber average inverted; phi = 0.82 and Z = 4 are nominal, they only pick the
direction) to the ends of its 95 % interval. With the fit's mean m and covariance C in the
coordinates the fit is linear in ((f0, kappa) [N, -] for the line model, where Gaussian is the
fit's own sampling distribution and kc = kappa k1 k2 / (k2 - k1 - kappa k1) follows; (f0, kc)
for the full model) the gradient g of |f_pull| at m (central differences), the
delta method gives s = sqrt(g^T C g) and the extreme sets

    x_low, x_high = m -+ z C g / s,      z = sqrt(chi2_1(0.95)) = 1.96,

where |f_pull| = |f_pull|(m) -+ z s to first order: the points of the 95 % confidence
ellipse of (f0, kc) with the smallest and largest pull-off. Optionally two more sets on the
same ellipse along the conjugate direction (g . q = 0, q^T C^-1 q = 1): they change f0 and kc
but not |f_pull| to first order, so their loci should equal the central one within the DEM
scatter - a check that the pull-off, not f0 or kc alone, carries the cohesion.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

from micro.afm.fit import kappa_limit, kc_from_kappa
from micro.contact import LudingParameters, groups
from micro.contact.groups import NOMINAL_AREA_FRACTION, NOMINAL_COORDINATION
from micro.validation import ParameterError, positive


@dataclass(frozen=True)
class ParameterSet:
    """One (f0 [N], kc [N/m]) of the chain; ``role`` central / low / high / conjugate+ /
    conjugate-; ``pull_off`` |f_pull| [N] at the typical contact force."""

    name: str
    role: str
    f0: float
    kc: float
    pull_off: float

    def to_dict(self) -> dict:
        return asdict(self)


def typical_contact_force(sigma: float, diameter: float, thickness: float,
                          area_fraction: float = NOMINAL_AREA_FRACTION,
                          coordination: float = NOMINAL_COORDINATION) -> float:
    """F_N = pi sigma d L_z / (phi Z) [N]: the mean force per contact
    (:func:`micro.contact.groups.mean_contact_force`; nominal phi = 0.82, Z = 4 there)."""
    return groups.mean_contact_force(sigma, diameter, thickness, area_fraction, coordination)


def _pull_off(k1, k2, f0, kc, force, phi_f, a12):
    law = LudingParameters(k1=k1, k2=k2, kc=kc, f0=f0, phi_f=phi_f)
    return float(groups.pull_off(law, force, a12))


def _fitted_coordinates(fit):
    """(mean, covariance, to_law) in the coordinates the fit is linear in: (f0, kappa) for the
    line model (kc = kc(kappa) is non-linear, and Gaussian there is the fit's own sampling
    distribution), (f0, kc) for the full non-linear model."""
    covariance = np.asarray(fit.covariance, dtype=float)
    if covariance.shape != (2, 2) or not np.all(np.isfinite(covariance)) \
            or np.linalg.eigvalsh(covariance).min() <= 0:
        raise ParameterError("fit.covariance", covariance.tolist(),
                             "a finite positive-definite 2 x 2 covariance of (f0, kc)")
    if fit.phi_f is not None:
        return np.array([fit.f0, fit.kc]), covariance, lambda x: (x[0], x[1])
    k1, k2 = fit.k1, fit.k2
    derivative = k1 * k2 * (k2 - k1) / (k2 - k1 - fit.kappa * k1) ** 2    # dkc / dkappa
    inverse = np.diag([1.0, 1.0 / derivative])

    def to_law(x):
        if not 0.0 <= x[1] < kappa_limit(k1, k2):
            raise ParameterError("kappa", float(x[1]),
                                 f"[0, {kappa_limit(k1, k2):.4g}) (a finite kc >= 0); the AFM "
                                 f"interval reaches values no data supports: measure more "
                                 f"pull-off points or lower the noise")
        return x[0], kc_from_kappa(float(x[1]), k1, k2)
    return np.array([fit.f0, fit.kappa]), inverse @ covariance @ inverse.T, to_law


def parameter_sets(fit, force: float, *, conjugate: bool = False) -> list[ParameterSet]:
    """The central set and the 95 % low/high pull-off sets of ``fit`` (a
    :class:`micro.afm.fit.PullOffFit`) at the contact force ``force`` [N]; with
    ``conjugate`` also the two sets of unchanged pull-off (module docstring). The construction
    runs in the coordinates the fit is linear in (``_fitted_coordinates``)."""
    force = positive("force", force)
    mean, covariance, to_law = _fitted_coordinates(fit)

    def pull(x):
        f0, kc = to_law(x)
        if f0 <= 0:
            raise ParameterError("f0", float(f0), "> 0: the AFM interval reaches values no "
                                 "data supports; measure more pull-off points or lower the noise")
        return _pull_off(fit.k1, fit.k2, f0, kc, force, fit.phi_f, fit.a12)

    steps = 1e-6 * np.abs(mean)
    gradient = np.array([(pull(mean + e) - pull(mean - e)) / (2 * e[k])
                         for k, e in enumerate(np.diag(steps))])
    spread = math.sqrt(float(gradient @ covariance @ gradient))
    z = math.sqrt(stats.chi2.ppf(0.95, 1))
    shift = z * covariance @ gradient / spread
    points = [("central", mean), ("low", mean - shift), ("high", mean + shift)]
    if conjugate:
        cholesky = np.linalg.cholesky(covariance)
        whitened = cholesky.T @ gradient
        across = cholesky @ (np.array([-whitened[1], whitened[0]]) / np.linalg.norm(whitened))
        points += [("conjugate+", mean + z * across), ("conjugate-", mean - z * across)]
    sets = []
    for role, x in points:
        pull_off = pull(x)
        f0, kc = to_law(x)
        sets.append(ParameterSet(name=role, role=role, f0=float(f0), kc=float(kc),
                                 pull_off=pull_off))
    return sets
