"""A wall's own contact law and span: composition rules, and a smooth wall's physics."""

import dataclasses

import numpy as np
import pytest

from dem_helpers import R
from micro.contact import ContactModel, FrictionParameters, HookeParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.layout import Law
from micro.dem.scene import Box, Effects, Particles, Scene, Servo, Wall
from micro.validation import ParameterError

LAW = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=100.0, f0=2e-8, restitution=0.5),
                   FrictionParameters(mu_s=0.5, k_t=2 / 7 * 100.0, restitution=0.5))
BOX = Box((-2e-5, -2e-5), (2e-5, 2e-5), (False, False))


def disc_on_a_wall(wall_contact, speed=1e-3):
    """One disc resting on a floor (gravity down, at its equilibrium overlap m g / k1), sliding
    along it at ``speed`` [m/s]."""
    particles = Particles(np.array([[0.0, R]]), np.full(1, R))
    sink = float(particles.mass[0]) * 9.81 / LAW.normal.k1
    particles = Particles(np.array([[0.0, R - sink]]), np.full(1, R),
                          velocity=np.array([[speed, 0.0]]))
    return Scene(particles, LAW, BOX, effects=Effects(gravity=True),
                 walls=(Wall((0.0, 1.0), 0.0, contact=wall_contact),), gravity=(0.0, -9.81))


def test_a_smooth_wall_leaves_the_sliding_speed_alone():
    # mu = 0 and no adhesion at the wall: no tangential force, the disc slides at its speed
    # without spinning up; with the particles' law (mu = 0.5) friction brakes it and spins it
    smooth = ContactModel(LAW.normal.with_effects(adhesion=False, plasticity=True, damping=True))
    engine = Engine(disc_on_a_wall(smooth))
    engine.advance(4000)
    assert engine.state.velocity[0, 0] == 1e-3
    assert engine.state.omega[0, 0] == 0.0
    assert engine.wall_stress()[0, 1] == 0.0 and engine.wall_stress()[0, 0] > 0.0
    rough = Engine(disc_on_a_wall(None))
    rough.advance(4000)
    assert rough.state.velocity[0, 0] < 1e-3 and rough.state.omega[0, 0] != 0.0


@pytest.mark.parametrize("wall_contact, needs", [
    (ContactModel(HookeParameters(k=100.0)), "normal law"),
    (ContactModel(LudingParameters(k1=400.0, k2=800.0, kc=0.0)), "twice as stiff"),
])
def test_a_wall_law_outside_the_particles_slots_is_named(wall_contact, needs):
    with pytest.raises(ParameterError, match=needs) as info:
        disc_on_a_wall(wall_contact)
    assert info.value.name == "walls[0].contact"


def test_a_wall_adheres_with_its_own_f0_where_the_particles_have_none():
    # particles without constant adhesion, a sticky floor (f0 = 2e-8 N); plasticity off, so
    # k2 = k1 and the disc comes to rest at k1 delta - f0 = m g: delta = (m g + f0) / k1
    f0 = 2e-8
    no_f0 = ContactModel(dataclasses.replace(LAW.normal, f0=0.0), LAW.friction)
    sticky = ContactModel(LAW.normal)
    particles = Particles(np.array([[0.0, R]]), np.full(1, R))
    weight = float(particles.mass[0]) * 9.81
    scene = Scene(particles, no_f0, BOX, effects=Effects(gravity=True, plasticity=False),
                  walls=(Wall((0.0, 1.0), 0.0, contact=sticky),), gravity=(0.0, -9.81))
    assert scene.slots.adhesion == 0 and scene.wall_law_vectors()[0, Law.F0] == f0
    engine = Engine(scene)
    engine.advance(20_000)
    overlap = R - engine.state.position[0, 1]
    assert overlap == pytest.approx((weight + f0) / LAW.normal.k1, rel=1e-6)


def test_a_span_names_two_opposing_walls_and_sets_stresses_not_forces():
    particles = Particles(np.array([[0.0, 0.0]]), np.full(1, R))
    walls = [Wall((0.0, 1.0), -2 * R), Wall((0.0, -1.0), -2 * R),
             Wall((1.0, 0.0), -2 * R, servo=Servo(1e3), span=(0, 1))]
    scene = Scene(particles, LAW, BOX, walls=tuple(walls))
    assert scene.wall_length(2) == pytest.approx(4 * R)
    engine = Engine(scene)
    with pytest.raises(ParameterError, match="span"):
        engine.state.set_servo_target(2, 1e-9)
    engine.state.set_servo_stress(2, 2e3)
    assert engine.state.servo_target[2] == pytest.approx(2e3 * 4 * R * scene.particles.thickness)
    for bad in ((2, 1), (0, 0), (0, 2)):
        walls[2] = Wall((1.0, 0.0), -2 * R, servo=Servo(1e3), span=bad)
        with pytest.raises(ParameterError, match="span"):
            Scene(particles, LAW, BOX, walls=tuple(walls))
