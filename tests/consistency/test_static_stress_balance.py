"""Cross-layer check: the Love-Weber stress that homogenize computes from a static DEM packing
between two walls balances the forces the engine measures on the walls."""

import numpy as np
import pytest

from homogenize.regions import ParticleSet
from homogenize.snapshot import Snapshot
from homogenize.stress import love_weber_stress
from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.arrays import contact_arrays
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import Box, Effects, Scene, Servo, Wall

SIGMA = 3.3e4  # Pa: kappa_s = 1e3 for k1 = 100 N/m and L_z = 3 um


def static_packing():
    particles, box = random_packing(80, 0.8, seed=9, max_overlap=0.002)
    lx, ly = box.length
    rmax = float(particles.radius.max())
    top = float(np.max(particles.position[:, 1] + particles.radius))
    bottom = float(np.min(particles.position[:, 1] - particles.radius))
    model = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=50.0, f0=1e-8, restitution=0.3),
                         FrictionParameters(mu_s=0.5, k_t=2 / 7 * 100.0, restitution=0.3))
    walls = (Wall((0.0, 1.0), bottom), Wall((0.0, -1.0), -top, servo=Servo(SIGMA)))
    scene = Scene(particles, model, Box((0.0, bottom - 2 * rmax), (lx, top + 2 * rmax),
                                        (True, False)),
                  effects=Effects(gravity=False), walls=walls)
    engine = Engine(scene)
    engine.advance(180_000, observe=True)  # servo converges (max_speed), packing at rest
    return engine


def test_love_weber_stress_of_a_static_packing_balances_the_wall_forces():
    engine = static_packing()
    arrays = contact_arrays(engine)
    snapshot = Snapshot(**arrays)
    s = engine.state
    lx = float(s.box_length[0])
    height = float(-s.wall_offset[1] - s.wall_offset[0])  # lid at y = -offset, bottom at offset
    region = ParticleSet(np.ones(s.count, bool), lx * height)
    stress = love_weber_stress(snapshot, region).total
    walls = engine.wall_stress()  # normal stress on bottom and lid [Pa]
    # at rest (kinetic energy below 1e-9 of the elastic energy; measured 1e-11) the static
    # identity sigma V = -sum_w f_w (x) x_w holds to the residual inertia: 0.1 %
    assert s.kinetic_energy() < 1e-9 * engine.observables[4]
    assert stress[1, 1] == pytest.approx(walls[1, 0], rel=1e-3, abs=0)
    assert stress[1, 1] == pytest.approx(walls[0, 0], rel=1e-3, abs=0)
    assert walls[1, 0] == pytest.approx(SIGMA, rel=1e-3, abs=0)  # the servo reached its target
    # the engine's own Love-Weber sum (pairs and wall contacts) and homogenize's agree
    own = engine.stress() * engine.packing_area() / (lx * height)
    contact = love_weber_stress(snapshot, region).contact
    np.testing.assert_allclose(contact, own, rtol=1e-9, atol=1e-9 * abs(own).max())
