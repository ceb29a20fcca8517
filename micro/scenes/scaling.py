"""Honest scaling of a shear-cell scene (docs/physics.md section 7).

With the real TiO2 parameters (d = 3 um, rho = 4000 kg/m^3, k up to 8e8 N/m, sigma = 3 kPa) a
quasi-static shear needs billions of time steps per unit strain: the number of steps per unit
strain is about N_c sqrt(kappa_s) / (pi I) with the stiffness number kappa_s = k1 / (sigma L_z)
and the inertial number I = gamma_dot d sqrt(rho / sigma). Quasi-static results are insensitive
to kappa_s once overlaps are small (kappa_s ~ 1e3-1e4) and to I once I <= 1e-3, so a scene
scales, explicitly and on record:

* stiffness: every stiffness (k1, k2_hat, kc, k_t, k_r) by one factor s = kappa_s,target /
  kappa_s,real. kappa = kc (k2 - k1)/(k1 (k2 + kc)) and f0 are unchanged, so the pull-off against
  preload (the adhesion physics at force level that the AFM fit measured) is preserved exactly;
  overlaps grow by 1/s and phi_f is divided by s to keep the plastic flow limit at the same force
  (``LudingParameters.scaled``);
* rate: the drive rate follows from the target inertial number, gamma_dot = I / (d sqrt(rho /
  sigma)). The density stays physical (it does not change the steps per unit strain); the
  equivalent laboratory rate is reported next to it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from micro.contact.groups import inertial_number, shear_rate_for, stiffness_number
from micro.contact.parameters import ContactModel
from micro.validation import in_range, positive

# kappa_s = k1 / (sigma L_z), I = gamma_dot d sqrt(rho / sigma) and its inverse are owned by
# micro.contact.groups; imported here for the scaling's callers
__all__ = ["Scaling", "inertial_number", "scale_for_shear", "shear_rate_for",
           "steps_per_unit_strain", "stiffness_number"]


def steps_per_unit_strain(kappa_s: float, inertial: float, steps_per_contact: float = 50.0,
                          shape_factor: float = 1.0) -> float:
    """N_c sqrt(kappa_s) / (pi I) time steps per unit shear strain (docs/physics.md section 7).

    ``shape_factor`` absorbs the O(1) factor sqrt(m/(rho d^2 L_z)) of the real disc mass."""
    return steps_per_contact * math.sqrt(kappa_s) / (math.pi * inertial) * shape_factor


@dataclass(frozen=True)
class Scaling:
    """The record of a scaled scene: what was scaled by how much, and what it gives.

    stiffness_factor s [-]; kappa_s_physical, kappa_s [-]; inertial_number I [-];
    shear_rate [1/s]; shear_band_height [m] (for the lab-rate equivalent);
    lab_velocity [m/s]: the wall velocity that gives the same shear rate over the band height;
    steps_per_unit_strain [-]: the estimate N_c sqrt(kappa_s) / (pi I) of docs/physics.md section 7; the
    real count 1 / (gamma_dot dt) of a disc packing at t_c / 50 is about 2.7 times larger
    (measured 1.36e5 against 5.0e4 at kappa_s = 1e3, I = 1e-2), because t_c uses the smallest
    effective mass and the stiffest branch.
    """

    stiffness_factor: float
    kappa_s_physical: float
    kappa_s: float
    inertial_number: float
    shear_rate: float
    shear_band_height: float
    lab_velocity: float
    steps_per_unit_strain: float

    @property
    def lab_velocity_mm_per_min(self) -> float:
        return self.lab_velocity * 6e4

    def to_dict(self) -> dict:
        result = asdict(self)
        result["lab_velocity_mm_per_min"] = self.lab_velocity_mm_per_min
        return result


def scale_for_shear(model: ContactModel, *, sigma: float, diameter: float, density: float,
                    thickness: float | None = None, kappa_s: float = 1e4,
                    inertial: float = 1e-3, band_height_diameters: float = 10.0,
                    steps_per_contact: float = 50.0) -> tuple[ContactModel, Scaling]:
    """Scale ``model`` to the target stiffness number and give the drive rate for ``inertial``.

    A target kappa_s above the physical one is not allowed (that would stiffen the contacts).
    Returns ``(scaled model, Scaling record)``.
    """
    thickness = diameter if thickness is None else thickness
    physical = stiffness_number(model.normal.k1, sigma, thickness)
    kappa_s = in_range("kappa_s", kappa_s, 10.0, physical)
    in_range("inertial_number", inertial, 0.0, 1.0, low_open=True)
    factor = kappa_s / physical
    rate = shear_rate_for(inertial, diameter, density, sigma)
    band = positive("band_height_diameters", band_height_diameters) * diameter
    return model.scaled(factor), Scaling(
        stiffness_factor=factor, kappa_s_physical=physical, kappa_s=kappa_s,
        inertial_number=inertial, shear_rate=rate, shear_band_height=band,
        lab_velocity=rate * band,
        steps_per_unit_strain=steps_per_unit_strain(kappa_s, inertial, steps_per_contact))
