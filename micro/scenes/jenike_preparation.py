"""Preparation of a packing in the 2D Jenike cell (:mod:`micro.scenes.jenike`): the rule of
:mod:`micro.scenes.preparation` (a temporary preparation friction mu_prep sets the porosity),
moved into the walled cell. SI units; the disc thickness L_z is the mean diameter d.

1. Fill (:func:`consolidation_cell`): the cell is filled at the area fraction
   phi = FILL_AREA_FRACTION = 0.74, below jamming, with the fill overlaps relaxed to below
   FILL_OVERLAP = 1e-3 d. A denser fill (phi >= 0.82) is jammed in the walled cell and keeps
   overlaps of about 5e-3 d, which a plastic law stores in delta_max as a preload (the packing
   would behave as consolidated far above the lid stress). The lid servo has the relaxation
   time SERVO_CONTACTS = 1 t_c (the smallest :class:`micro.dem.scene.Servo` allows; the lid's
   force lag behind a dilating packing grows with it) and approaches at LID_SPEED = 1e-3 d / t_c
   (the overlaps of the lid's impact stay << d / kappa_s).
2. Consolidation under a temporary law (:func:`consolidation_scene`): friction
   mu_s = mu_d = mu_prep, adhesion and plasticity off (elastic k1 loading, no contact history),
   the time step re-derived for it; the lid consolidates the packing with the ring at rest
   until it settles (:func:`settle`). Small mu_prep gives dense, large mu_prep loose packings;
   the search for the mu_prep of a target porosity is
   :func:`micro.scenes.preparation.search_mu_prep` (any porosity measure). Its loosest
   packings (mu_prep = 1) stay denser than a cohesive law holds at rest; the adhesive variant
   (``consolidation_scene(..., adhesive=True)``: the law's own adhesion and plasticity, only
   the friction raised to mu_prep) lets the law's cohesion hold a looser structure (measured on
   600 discs at 3 kPa, Hooke + f0, fill 0.55: interior porosity 0.225 at mu_prep = 2 against
   0.214 at mu_prep = 1 without adhesion; it stays 0.225 after the switch to the real law with
   mu = 0.5, and collapses to 0.195 with mu = 0.1).
3. The real law with a fresh contact history: ``engine.continue_with(cell.scene,
   history="reset")`` (:meth:`micro.dem.engine.Engine.continue_with`; from stored state arrays
   :meth:`Engine.from_arrays <micro.dem.engine.Engine.from_arrays>` with ``history="reset"``)
   sets delta_max = 0 for every pair and wall contact, so the first step records the current
   overlap: every contact is virgin-loaded by its consolidation force. Then :func:`settle`
   again under the real law.

Porosity of the whole cell (:func:`cell_porosity`): eps_cell = 1 - sum(pi r_i^2) / (W h), W the
cell width, h the lid height.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from micro.contact.parameters import ContactModel
from micro.scenes.jenike import JenikeCell, JenikeGeometry, JenikeReading, jenike_cell
from micro.validation import ParameterError, in_range, positive

FILL_AREA_FRACTION = 0.74         # below jamming: no fill overlaps to remember
FILL_OVERLAP = 1e-3               # largest fill overlap [d]
LID_SPEED = 1e-3                  # lid approach speed [d / t_c]: impact overlaps << d / kappa_s
SERVO_CONTACTS = 1.0              # servo relaxation time [t_c] (the lag grows with it)
SETTLE_CHUNK = 10_000             # steps per consolidation chunk of :func:`settle`
SETTLE_MAX = 400_000              # steps at most per :func:`settle`
#: the fewest discs :func:`micro.scenes.jenike.jenike_cell` accepts at FILL_AREA_FRACTION (each
#: ring at least 3 mean diameters high)
MIN_PARTICLES = 91


def consolidation_cell(n_particles: int, *, model: ContactModel, sigma: float, seed: int = 0,
                       inertial: float = 1e-3, kappa_s: float | None = 1e3,
                       name: str = "jenike", fill_area_fraction: float = FILL_AREA_FRACTION,
                       **cell_options) -> JenikeCell:
    """The Jenike cell of ``n_particles`` discs under the lid stress ``sigma`` [Pa], filled for
    consolidation (module docstring, step 1): :func:`micro.scenes.jenike.jenike_cell` at the
    area fraction ``fill_area_fraction`` (default FILL_AREA_FRACTION; a looser fill, with
    ``split_fraction`` among ``cell_options``, for the adhesive preparation of loose states)
    with overlaps below FILL_OVERLAP d, the servo's relaxation time SERVO_CONTACTS t_c and
    approach speed LID_SPEED d / t_c. ``model``, ``seed``, ``inertial`` (the shear's inertial
    number I [-]), ``kappa_s`` (stiffness number k1 / (sigma L_z) [-] the model is scaled to)
    and ``name`` are jenike_cell's, as are ``cell_options`` (e.g. ``sizes``, ``density``,
    ``effects``, ``floating_ring``)."""
    fill = in_range("fill_area_fraction", fill_area_fraction, 0.5, FILL_AREA_FRACTION)
    return jenike_cell(n_particles, model=model, sigma=sigma,
                       area_fraction=fill, seed=seed, inertial=inertial,
                       kappa_s=kappa_s, relaxation_contacts=SERVO_CONTACTS,
                       lid_speed=LID_SPEED, max_overlap=FILL_OVERLAP, name=name,
                       **cell_options)


def consolidation_scene(scene, mu: float, *, adhesive: bool = False):
    """The scene under the temporary law of the consolidation (module docstring, step 2):
    friction coefficients mu_s = mu_d = ``mu`` [-], adhesion and plasticity off; walls, servo
    and particles as in ``scene``, the time step re-derived for the new law.
    ``adhesive=True`` keeps the scene's adhesion and plasticity (only the friction is the
    temporary one): a loose packing held open by its own cohesion, for states looser than the
    non-adhesive temporary law reaches (module docstring, step 2)."""
    contact = scene.contact
    if contact.friction is None:
        raise ParameterError("scene.contact.friction", None,
                             "FrictionParameters (the preparation varies the friction)")
    mu = in_range("mu", mu, 0.0, 10.0)
    if not isinstance(adhesive, bool):
        raise ParameterError("adhesive", adhesive, "True or False")
    friction = dataclasses.replace(contact.friction, mu_s=mu, mu_d=mu)
    effects = (scene.effects if adhesive
               else dataclasses.replace(scene.effects, adhesion=False, plasticity=False))
    return scene.replace(contact=dataclasses.replace(contact, friction=friction),
                         effects=effects)


def settle(engine, cell: JenikeCell, tolerance: float = 2e-4, *,
           stress_tolerance: float = 0.02, chunk: int = SETTLE_CHUNK,
           max_steps: int = SETTLE_MAX) -> JenikeReading:
    """Consolidate ``engine`` (:meth:`JenikeCell.consolidate <micro.scenes.jenike.JenikeCell.
    consolidate>`: ring at rest, lid servo on; the engine may run a temporary law,
    :func:`consolidation_scene`) in chunks of ``chunk`` steps until, over one chunk, the lid
    moved less than ``tolerance`` d, |Delta h| < tolerance d, and the lid stress is within
    ``stress_tolerance`` of the servo's target sigma* (the lid servo of ``engine.scene``),
    |sigma_lid / sigma* - 1| < stress_tolerance; at most ``max_steps`` steps. ``engine`` is
    advanced in place. Returns the last reading (:class:`~micro.scenes.jenike.JenikeReading`,
    SI)."""
    positive("tolerance", tolerance)
    positive("stress_tolerance", stress_tolerance)
    chunk = int(positive("chunk", chunk))
    d = cell.diameter
    target = engine.scene.walls[cell.geometry.lid].servo.stress
    reading = cell.reading(engine)
    for _ in range(int(max_steps) // chunk):
        before = reading.lid_height
        reading = cell.reading(cell.consolidate(engine, chunk))
        if (abs(reading.lid_height - before) < tolerance * d
                and abs(reading.sigma_lid / target - 1.0) < stress_tolerance):
            break
    return reading


def cell_porosity(radius, geometry: JenikeGeometry, lid_height) -> np.ndarray:
    """eps_cell = 1 - sum(pi r_i^2) / (W h) [-] of the whole cell (the discs' radii r_i [m],
    the cell width W [m]) for the lid height(s) h [m] (a scalar or an array of them)."""
    return 1.0 - float(np.sum(np.pi * np.asarray(radius)**2)) / (geometry.width
                                                              * np.asarray(lid_height))
