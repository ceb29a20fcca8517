"""The physics of :mod:`studies.calibration`: the cohesive law's kappa, the typical contact
force of the presheared cells, the maximal attraction |f_min| of a contact consolidated at it,
the (f0, kc) line of equal |f_min| (what a yield locus cannot separate), the search's start
point from the linear cohesion law and the prior Jacobian of its surrogate.
"""

from __future__ import annotations

import numpy as np

from micro.contact import LudingParameters, groups
from micro.contact.presets import TABLE1
from studies.calibration.search import BOUNDS

SIGMA_PRE = 3e3                                   # Pa
K1, K2 = 1e8, 2e8                                 # N/m, Table 1 (cohesive laws)
KC_TABLE1 = TABLE1["cohesive_kc8e8"]["kc"]        # 8e8 N/m
# the linear cohesion law measured by studies.cohesion_vs_adhesion (200 discs, I = 1e-3)
COHESION_SLOPE = 2.0e10                           # Pa/N
COHESION_INTERCEPT = 96.0                         # Pa
NOMINAL_AREA_FRACTION = groups.PRESHEARED_AREA_FRACTION   # 0.77, presheared cells there
NOMINAL_COORDINATION = groups.PRESHEARED_COORDINATION     # 3.25
PRIOR_PHI_PER_MU = 15.0                           # deg per unit mu (prior of the surrogate)


def kappa_of(kc: float) -> float:
    return LudingParameters(k1=K1, k2=K2, kc=kc, f0=0.0).kappa


def typical_contact_force(area_fraction=NOMINAL_AREA_FRACTION,
                          coordination=NOMINAL_COORDINATION, diameter=3e-6, thickness=3e-6,
                          sigma=SIGMA_PRE) -> float:
    """F_N = pi sigma d L_z / (phi Z) [N], the mean force per contact
    (:func:`micro.contact.groups.mean_contact_force`; default phi, Z: the presheared cells)."""
    return groups.mean_contact_force(sigma, diameter, thickness, area_fraction, coordination)


def f_min_of(f0: float, kc: float, contact_force: float) -> float:
    """|f_min| = (1 + kappa) f0 + kappa F_N [N] (Tomas' line of the constant-k2 law,
    :func:`micro.contact.groups.pull_off`; :func:`degenerate_line` inverts it)."""
    law = LudingParameters(k1=K1, k2=K2, kc=kc, f0=f0)
    return groups.pull_off(law, contact_force, constant_k2=True)


def degenerate_line(f_min: float, contact_force: float, kcs) -> list[dict]:
    """The (kc, f0) pairs with the same |f_min| at F_N (f0 < 0: not reachable at that kc)."""
    rows = []
    for kc in kcs:
        kappa = kappa_of(float(kc))
        rows.append({"kc": float(kc), "kappa": kappa,
                     "f0": (f_min - kappa * contact_force) / (1.0 + kappa)})
    return rows


def start_point(target_cohesion: float, kc: float, mu_start: float) -> tuple[float, float]:
    """f0 from the linear cohesion law at the nominal F_N, and the friction guess."""
    f_min = max(target_cohesion - COHESION_INTERCEPT, 0.0) / COHESION_SLOPE
    kappa = kappa_of(kc)
    f0 = (f_min - kappa * typical_contact_force()) / (1.0 + kappa)
    return (float(np.clip(f0, *BOUNDS[0])), float(np.clip(mu_start, *BOUNDS[1])))


def prior_jacobian(kc: float) -> tuple:
    return ((COHESION_SLOPE * (1.0 + kappa_of(kc)), 0.0), (0.0, PRIOR_PHI_PER_MU))
