"""Small scenes shared by the DEM tests (SI units; tiny systems so the suite stays fast)."""

from __future__ import annotations

import numpy as np

from micro.contact import ContactModel, FrictionParameters, LudingParameters, RollingParameters
from micro.dem.packing import random_packing
from micro.dem.scene import Box, Effects, LeesEdwards, Particles, Scene, Servo, Wall

R = 1.5e-6  # m


def two_discs(normal: LudingParameters, speed: float, *, friction=None, effects=None,
              steps_per_contact=200):
    """Two equal discs approaching head-on along x with relative speed ``speed`` [m/s]."""
    pos = np.array([[-R - 1e-13, 0.0], [R + 1e-13, 0.0]])  # just apart
    vel = np.array([[0.5 * speed, 0.0], [-0.5 * speed, 0.0]])
    particles = Particles(pos, np.full(2, R), velocity=vel)
    effects = effects or Effects(adhesion=False, friction=friction is not None, rotation=False,
                                 damping=normal.restitution < 1.0)
    return Scene(particles, ContactModel(normal, friction), Box((-2e-5, -2e-5), (2e-5, 2e-5),
                                                                (False, False)),
                 effects=effects, steps_per_contact=steps_per_contact)


def sheared_packing(n=64, phi=0.84, *, model=None, effects=Effects(), shear_rate=1e3, seed=3,
                    max_overlap=0.01, **kwargs):
    """A small doubly periodic Lees-Edwards packing."""
    particles, box = random_packing(n, phi, seed=seed, max_overlap=max_overlap)
    model = model or ContactModel(
        LudingParameters(k1=100.0, k2=200.0, kc=100.0, f0=2e-8, restitution=0.5),
        FrictionParameters(mu_s=0.5, k_t=2.0 / 7.0 * 100.0, restitution=0.5),
        RollingParameters(mu_r=0.1, k_r=20.0, restitution=0.5))
    return Scene(particles, model, box, effects=effects,
                 lees_edwards=LeesEdwards(shear_rate), **kwargs)


def lid_cell(n=60, *, model, stress, effects=Effects(), seed=5, relaxation=10.0, phi=0.8,
             gravity=(0.0, 0.0), max_overlap=0.01):
    """Discs between a fixed bottom wall and a servo lid, periodic in x."""
    particles, box = random_packing(n, phi, seed=seed, aspect=1.0, max_overlap=max_overlap)
    lx, ly = box.length
    # walls just outside the packing: bottom at y = -r_max, lid at y = ly + r_max
    rmax = float(particles.radius.max())
    box = Box((0.0, -2 * rmax), (lx, ly + 2 * rmax), (True, False))
    # the bottom wall touches the lowest particle and the lid the highest
    top = float(np.max(particles.position[:, 1] + particles.radius))
    bottom = float(np.min(particles.position[:, 1] - particles.radius))
    walls = (Wall((0.0, 1.0), bottom),
             Wall((0.0, -1.0), -top, servo=Servo(stress, relaxation_contacts=relaxation)))
    return Scene(particles, model, box, effects=effects, walls=walls, gravity=gravity)
