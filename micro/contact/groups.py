"""Derived contact-scale quantities and dimensionless groups: one owner for each (SI units).

Every other module calls these instead of re-deriving them (docs/physics.md sections 2 and 7). Pure
functions of floats (``pull_off`` and ``bond_number`` also take a
:class:`~micro.contact.parameters.LudingParameters`); each docstring states its equation.

======================  ==================================================  =====
quantity                equation                                            unit
======================  ==================================================  =====
collision_time          t_c = pi sqrt(m_eff / k)                            s
stiffness_number        kappa_s = k1 / (sigma L_z)                          -
inertial_number         I = gamma_dot d sqrt(rho / sigma)                   -
shear_rate_for          gamma_dot = I / (d sqrt(rho / sigma))               1/s
typical_contact_force   F = sigma d L_z (the contact-force scale)           N
mean_contact_force      F_N = pi sigma d L_z / (phi Z) (mean per contact)   N
pull_off                |f_min|(F_N) = kc delta_min + f0                    N
bond_number             Bo = |f_min|(F) / F,  F = sigma d L_z               -
======================  ==================================================  =====

Two contact forces, and why both. ``typical_contact_force`` F = sigma d L_z is the *scale* of
a contact force at the stress sigma: the reference of the dimensionless groups (Bond number,
gravity ratio m g / F of the scene audit), where only the order of magnitude matters and a
packing-free convention keeps numbers comparable between packings. ``mean_contact_force``
F_N = pi sigma d L_z / (phi Z) is the *actual mean normal force per contact* of a 2D packing
of area fraction phi and coordination Z (the 2D Love-Weber average inverted,
``studies.cohesion_vs_adhesion``): the consolidation force a contact really sees, used where
its value enters a physical prediction (the pull-off at consolidation that the macroscopic
cohesion follows). The two nominal packings of the studies are stated here once:
``NOMINAL_AREA_FRACTION``, ``NOMINAL_COORDINATION`` (0.82, 4: a dense nominal packing, the
pipeline's choice, which only picks a direction there) and ``PRESHEARED_AREA_FRACTION``,
``PRESHEARED_COORDINATION`` (0.77, 3.25: measured in the presheared 200-disc periodic cells of
``studies.cohesion_vs_adhesion``, used by ``studies.calibration`` to invert its cohesion law).
"""

from __future__ import annotations

import math

from micro.contact.closed_form import tomas_pull_off
from micro.contact.parameters import NormalLaw
from micro.validation import in_range, non_negative, positive

#: nominal area fraction phi and coordination Z of :func:`mean_contact_force` (the pipeline's
#: parameter-set construction, ``studies.pipeline.uncertainty``)
NOMINAL_AREA_FRACTION = 0.82
NOMINAL_COORDINATION = 4.0
#: phi and Z measured in the presheared 200-disc periodic cells of
#: ``studies.cohesion_vs_adhesion`` (``studies.calibration``'s nominal F_N)
PRESHEARED_AREA_FRACTION = 0.77
PRESHEARED_COORDINATION = 3.25


def collision_time(effective_mass: float, stiffness: float) -> float:
    """t_c = pi sqrt(m_eff / k) [s]: the half period of an undamped contact of effective mass
    m_eff [kg] and stiffness k [N/m] (the time-step rule and the servo time constants use the
    stiffest active branch and the lightest pair)."""
    return math.pi * math.sqrt(positive("effective_mass", effective_mass)
                               / positive("stiffness", stiffness))


def stiffness_number(k1: float, sigma: float, thickness: float) -> float:
    """kappa_s = k1 / (sigma L_z) [-] of a 2D packing: loading stiffness k1 [N/m], stress
    sigma [Pa] > 0, out-of-plane thickness L_z [m]; the typical overlap over the diameter is
    about 1 / kappa_s."""
    return positive("k1", k1) / (positive("sigma", sigma) * positive("thickness", thickness))


def inertial_number(shear_rate: float, diameter: float, density: float, sigma: float) -> float:
    """I = gamma_dot d sqrt(rho / sigma) [-]: shear rate gamma_dot [1/s] >= 0 (0: at rest,
    I = 0), diameter d [m], particle density rho [kg/m^3], stress sigma [Pa] > 0. Inverse:
    :func:`shear_rate_for`."""
    return non_negative("shear_rate", shear_rate) * positive("diameter", diameter) * math.sqrt(
        positive("density", density) / positive("sigma", sigma))


def shear_rate_for(inertial: float, diameter: float, density: float, sigma: float) -> float:
    """gamma_dot = I / (d sqrt(rho / sigma)) [1/s]: the shear rate that gives the inertial
    number I > 0 (inverse of :func:`inertial_number`; d [m], rho [kg/m^3], sigma [Pa])."""
    return positive("inertial_number", inertial) / (
        positive("diameter", diameter) * math.sqrt(positive("density", density)
                                                   / positive("sigma", sigma)))


def typical_contact_force(sigma: float, diameter: float, thickness: float) -> float:
    """F = sigma d L_z [N]: the contact-force scale at the stress sigma [Pa] >= 0 of discs of
    diameter d [m] and thickness L_z [m] (docs/physics.md section 2). The reference force of the
    dimensionless groups (:func:`bond_number`, the gravity ratio m g / F); for the actual mean
    force per contact see :func:`mean_contact_force` (module docstring: which is which)."""
    return non_negative("sigma", sigma) * positive("diameter", diameter) \
        * positive("thickness", thickness)


def mean_contact_force(sigma: float, diameter: float, thickness: float,
                       area_fraction: float = NOMINAL_AREA_FRACTION,
                       coordination: float = NOMINAL_COORDINATION) -> float:
    """F_N = pi sigma d L_z / (phi Z) [N]: the mean normal force per contact of a 2D packing of
    area fraction phi (0 < phi <= 1) and coordination number Z > 0 under the stress
    sigma [Pa] > 0 (the 2D Love-Weber average (1/2) tr(sigma) = phi Z F_N / (pi d L_z)
    inverted; d [m], L_z [m]). Defaults: the nominal packing ``NOMINAL_AREA_FRACTION``,
    ``NOMINAL_COORDINATION``; ``studies.calibration`` passes ``PRESHEARED_*``."""
    return math.pi * positive("sigma", sigma) * positive("diameter", diameter) \
        * positive("thickness", thickness) / (
            in_range("area_fraction", area_fraction, 0.0, 1.0, low_open=True)
            * positive("coordination", coordination))


def pull_off(params: NormalLaw, preload, a12=None, *, constant_k2: bool = False):
    """|f_min| [N] = kc delta_min + f0: the maximal attraction (the pull-off force) of a
    contact loaded to the preload F_N >= 0 [N] and unloaded (scalar or array).

    Default: the law's closed form, its ``pull_off_force`` (Luding:
    :func:`micro.contact.closed_form.pull_off_force`, with phi_f saturating past the plastic
    flow limit and needing the reduced radius a12 [m]; Hooke + f0: f0).
    ``constant_k2=True``: Tomas' line (1 + kappa) f0 + kappa F_N
    (:func:`micro.contact.closed_form.tomas_pull_off`), the constant-k2 law's pull-off, which
    ignores phi_f and so needs no a12: the scene audit uses it (each pair has its own a12), and
    the studies whose constant-k2 laws are parametrised by kappa (the line's inverse
    f0 = (|f_min| - kappa F_N) / (1 + kappa) in ``studies.calibration``). For phi_f = None the
    two are the same physics, evaluated in a different order (they may differ in the last
    digits).
    """
    if constant_k2:
        return tomas_pull_off(params, preload)
    return params.pull_off_force(preload, a12)


def bond_number(params: NormalLaw, sigma: float, diameter: float, thickness: float,
                a12=None, *, constant_k2: bool = False) -> float:
    """Granular Bond number Bo = |f_min|(F) / F [-] at the contact-force scale
    F = sigma d L_z (:func:`typical_contact_force`, sigma [Pa] > 0, d and L_z [m]): the pull-off
    (:func:`pull_off`, same ``a12`` and ``constant_k2``) of a contact consolidated at the
    typical force, over that force (docs/physics.md section 2). The one definition of the
    project: the scene audit (every DEM record's ``dimensionless_groups``, the pipeline report's DEM table)
    and the AFM fit's ``bond`` (``studies.afm_fit``, the pipeline's ``results.json``) both call
    this. Bo > 1: adhesion dominates the contact forces."""
    force = typical_contact_force(positive("sigma", sigma), diameter, thickness)
    return pull_off(params, force, a12, constant_k2=constant_k2) / force
