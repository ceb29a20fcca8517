"""The periodic simple-shear cell: the wall-free reference of the shear test.

A doubly periodic Lees-Edwards cell under normal-stress control (``LeesEdwards(rate,
normal_stress=sigma)``, see :mod:`micro.dem.scene`), the calibration cell of the established
DEM codes. Built from a physical contact model and honest scaling
(:func:`micro.scenes.scaling.scale_for_shear`): stiffnesses scaled to the target stiffness
number kappa_s, the shear rate from the target inertial number I; the scaling record travels
with the cell. Measured on the cell: sigma = sigma_yy and tau = -sigma_xy (compression
positive; the cell shears with velocity +x at the top, so the particles carry a negative
sigma_xy in this sign convention), the shear strain gamma = gamma_dot t.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from micro.contact.parameters import ContactModel
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import Effects, LeesEdwards, Scene
from micro.scenes.scaling import Scaling, scale_for_shear
from micro.validation import ParameterError, in_range, positive


@dataclass(frozen=True)
class ShearCell:
    """A built periodic shear cell: the scene and its scaling record."""

    scene: Scene
    scaling: Scaling
    sigma: float


def periodic_shear_cell(model: ContactModel, *, sigma: float, particles: int = 200,
                        area_fraction: float = 0.82, seed: int = 0, kappa_s: float = 1e3,
                        inertial: float = 1e-3, effects: Effects = Effects(),
                        max_overlap: float = 1e-3) -> ShearCell:
    """A Lees-Edwards cell of ``particles`` discs (d = 3 +- 0.5 um, TiO2 density) at the
    normal stress ``sigma`` [Pa], sheared at the inertial number ``inertial``.

    ``model`` holds the physical stiffnesses; it is scaled to ``kappa_s``. The initial random
    packing (area fraction ``area_fraction``, overlaps below ``max_overlap`` d) is brought to
    sigma by the height servo while it shears.
    """
    if not isinstance(model, ContactModel):
        raise ParameterError("model", model, "a ContactModel")
    positive("sigma", sigma)
    if int(particles) < 16:
        raise ParameterError("particles", particles, ">= 16 (a periodic cell of 4 x 4 discs)")
    in_range("area_fraction", area_fraction, 0.3, 0.9)
    packing, box = random_packing(int(particles), area_fraction, seed=seed,
                                  max_overlap=max_overlap)
    scaled, record = scale_for_shear(model, sigma=sigma, diameter=packing.mean_diameter,
                                     density=packing.density, thickness=packing.thickness,
                                     kappa_s=kappa_s, inertial=inertial)
    scene = Scene(packing, scaled, box, effects=effects,
                  lees_edwards=LeesEdwards(record.shear_rate, normal_stress=sigma),
                  name=f"periodic-shear sigma={sigma:g}Pa")
    return ShearCell(scene, record, float(sigma))


def with_normal_stress(engine: Engine, sigma: float, shear_rate: float | None = None,
                       contact: ContactModel | None = None) -> Engine:
    """A new engine that continues ``engine``'s state with the height servo aiming at
    ``sigma`` [Pa], the shear rate ``shear_rate`` [1/s] (default: unchanged; 0 holds the cell
    still while the servo relaxes it to sigma) and optionally another contact model with the
    same sub-models (e.g. a temporary friction coefficient); same history, same clock, same dt."""
    scene = engine.scene
    le = scene.lees_edwards
    if le is None:
        raise ParameterError("engine", engine, "an engine of a Lees-Edwards cell")
    rate = le.shear_rate if shear_rate is None else float(shear_rate)
    servo = LeesEdwards(rate, normal_stress=positive("sigma", sigma),
                        relaxation_contacts=le.relaxation_contacts,
                        control_interval=le.control_interval)
    new_scene = scene.replace(contact=contact or scene.contact, dt=scene.dt, lees_edwards=servo)
    return engine.continue_with(new_scene)   # the image velocity follows the new rate


def shear_record(series: list[dict], shear_rate: float) -> dict:
    """Strain gamma = gamma_dot t, sigma = sigma_yy and tau = -sigma_xy [Pa] of a time series."""
    time = np.array([row["time"] for row in series])
    return {"strain": shear_rate * (time - time[0]),
            "sigma": np.array([row["stress_yy"] for row in series]),
            "tau": -np.array([row["stress_xy"] for row in series]),
            "height": np.array([row["box_height"] for row in series]),
            "coordination": np.array([row["coordination"] for row in series])}
