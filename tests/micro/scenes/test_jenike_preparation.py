"""micro.scenes.jenike_preparation: the fill below jamming, the temporary law, the settling loop
and the whole-cell porosity (closed forms where there are any)."""

import dataclasses
import math

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.scenes.jenike_preparation import (FILL_AREA_FRACTION, FILL_OVERLAP, LID_SPEED,
                                             MIN_PARTICLES, SERVO_CONTACTS, cell_porosity,
                                             consolidation_cell, consolidation_scene, settle)
from micro.validation import ParameterError

SIGMA = 3e3                       # Pa


@pytest.fixture(scope="module")
def cell():
    return consolidation_cell(MIN_PARTICLES, model=table1_preset("hooke"), sigma=SIGMA, seed=3,
                              inertial=1e-2, name="jenike test")


def test_cell_porosity_of_a_square_lattice():
    # m x k discs of radius r on a square lattice of spacing 2 r fill W = 2 r m, h = 2 r k:
    # eps = 1 - pi / 4; the same discs under a lid twice as high: eps = 1 - pi / 8
    r, m, k = 1.5e-6, 6, 4
    geometry = type("Geometry", (), {"width": 2 * r * m})()
    radius = np.full(m * k, r)
    h = 2 * r * k
    assert float(cell_porosity(radius, geometry, h)) == pytest.approx(1 - math.pi / 4,
                                                                      rel=1e-12)
    eps = cell_porosity(radius, geometry, np.array([h, 2 * h]))
    assert eps == pytest.approx([1 - math.pi / 4, 1 - math.pi / 8], rel=1e-12)


def test_consolidation_cell_is_filled_below_jamming(cell):
    g, scene = cell.geometry, cell.scene
    s = Engine(scene).state
    # filled height H = 2 y_gap at the area fraction phi: sum(pi r^2) = phi W H
    solid = float(np.sum(np.pi * s.radius**2))
    assert solid / (g.width * 2 * g.y_gap) == pytest.approx(FILL_AREA_FRACTION, rel=1e-9)
    # relaxed fill: every pair overlap below FILL_OVERLAP d
    i, j = np.triu_indices(s.count, 1)
    gap = np.linalg.norm(s.position[i] - s.position[j], axis=1) - s.radius[i] - s.radius[j]
    assert -gap.min() < FILL_OVERLAP * g.diameter
    servo = scene.walls[g.lid].servo
    assert servo.stress == SIGMA == cell.sigma
    assert servo.relaxation_contacts == SERVO_CONTACTS
    assert servo.max_speed == pytest.approx(LID_SPEED * g.diameter / scene.collision_time)
    assert scene.name == "jenike test"
    assert g.scaling.kappa_s == pytest.approx(1e3)
    assert g.scaling.inertial_number == pytest.approx(1e-2)


def test_min_particles_is_the_fewest_the_cell_accepts():
    consolidation_cell(MIN_PARTICLES, model=table1_preset("hooke"), sigma=SIGMA)
    with pytest.raises(ParameterError, match=f">= {MIN_PARTICLES} "):
        consolidation_cell(MIN_PARTICLES - 1, model=table1_preset("hooke"), sigma=SIGMA)


def test_consolidation_scene_is_the_temporary_law(cell):
    scene = cell.scene
    temporary = consolidation_scene(scene, 0.3)
    friction = temporary.contact.friction
    assert friction.mu_s == friction.mu_d == 0.3
    assert not temporary.effects.adhesion and not temporary.effects.plasticity
    unchanged = ("friction", "rotation", "damping")
    assert all(getattr(temporary.effects, name) == getattr(scene.effects, name)
               for name in unchanged)
    assert temporary.contact.normal == scene.contact.normal
    assert temporary.walls == scene.walls
    assert np.array_equal(temporary.particles.position, scene.particles.position)
    # the scene itself keeps the real law
    assert scene.contact.friction.mu_s == table1_preset("hooke").friction.mu_s
    with pytest.raises(ParameterError, match="mu"):
        consolidation_scene(scene, -0.1)
    frictionless = scene.replace(contact=dataclasses.replace(scene.contact, friction=None),
                                 effects=dataclasses.replace(scene.effects, friction=False))
    with pytest.raises(ParameterError, match="friction"):
        consolidation_scene(frictionless, 0.1)


def test_the_adhesive_variant_keeps_the_laws_cohesion(cell):
    """``adhesive=True``: only the friction is the temporary one; adhesion, plasticity and
    every contact parameter stay the scene's."""
    scene = cell.scene
    adhesive = consolidation_scene(scene, 2.0, adhesive=True)
    assert adhesive.contact.friction.mu_s == adhesive.contact.friction.mu_d == 2.0
    assert adhesive.effects == scene.effects
    assert adhesive.contact.normal == scene.contact.normal
    with pytest.raises(ParameterError, match="adhesive"):
        consolidation_scene(scene, 2.0, adhesive=1)


def test_a_loose_fill_is_split_at_the_consolidated_mid_height():
    """The loose fill of the adhesive route: filled at 0.55 and split at 0.5 phi / phi_c
    (phi_c = 0.77: the split lies at mid-height of the packing the lid will make); the fill
    below FILL_AREA_FRACTION only."""
    split = 0.5 * 0.55 / 0.77
    loose = consolidation_cell(400, model=table1_preset("hooke"), sigma=SIGMA, seed=3,
                               inertial=1e-2, fill_area_fraction=0.55, split_fraction=split)
    g = loose.geometry
    height = g.lower_height + g.upper_height
    assert g.y_gap == pytest.approx(split * height, rel=1e-12)
    solid = float(np.sum(np.pi * loose.scene.particles.radius**2))
    assert solid / (g.width * height) == pytest.approx(0.55, rel=1e-6)
    with pytest.raises(ParameterError, match="fill_area_fraction"):
        consolidation_cell(400, model=table1_preset("hooke"), sigma=SIGMA,
                           fill_area_fraction=0.8)


def test_settle_stops_by_its_rule(cell):
    engine = Engine(consolidation_scene(cell.scene, 0.0))
    # fewer steps allowed than one chunk: nothing runs, the reading is the current one
    reading = settle(engine, cell, chunk=100, max_steps=99)
    assert engine.state.step == 0 and reading == cell.reading(engine)
    # tolerances nothing can miss: one chunk, then stop
    reading = settle(engine, cell, 1e9, stress_tolerance=1e9, chunk=100)
    assert engine.state.step == 100 and reading == cell.reading(engine)
    # tolerances nothing can meet: runs to max_steps
    reading = settle(engine, cell, 1e-30, stress_tolerance=1e-30, chunk=100, max_steps=300)
    assert engine.state.step == 400 and reading == cell.reading(engine)
    with pytest.raises(ParameterError, match="chunk"):
        settle(engine, cell, chunk=0)


def test_settle_consolidates_to_the_lid_stress(cell):
    # the study's stopping rule (lid still to 2e-4 d per chunk, sigma_lid within 2 %)
    engine = Engine(consolidation_scene(cell.scene, 0.0))
    reading = settle(engine, cell, chunk=5_000)
    assert abs(reading.sigma_lid / SIGMA - 1.0) < 0.02
    assert engine.state.step < 400_000
    assert reading.shear_displacement == 0.0       # the ring stays at rest
    # then the real law with a fresh history continues it (delta_max = 0 everywhere)
    real = engine.continue_with(cell.scene, history="reset")
    assert real.state.step == engine.state.step
    assert np.array_equal(real.state.position, engine.state.position)
    assert real.state.dt == pytest.approx(cell.scene.dt)


def test_the_unload_reverses_the_drive_until_the_shear_force_is_gone():
    """JenikeCell.unload (the cell protocol's unload): after 2 d of shear of a settled
    120-disc kc = 2e8 cell the reversed drive brings tau to 5 % of its start or below within
    the 1 d limit, and leaves the ring at rest; a speed outside (0, 1] is refused."""
    cell = consolidation_cell(120, model=table1_preset("cohesive_kc2e8"), sigma=3e3, seed=1,
                              inertial=1e-2)
    engine = cell.engine()
    settle(engine, cell)
    cell.travel(engine, 2.0 * cell.diameter, samples_per_diameter=10)
    start = cell.reading(engine).tau
    assert start > 0
    engine, strain = cell.unload(engine)
    reverse = strain * cell.shear_zone_height
    assert 0.0 < reverse <= 1.0 * cell.diameter + cell.diameter / 20
    assert cell.reading(engine).tau <= 0.05 * start
    for k in cell.geometry.upper_ring:
        assert engine.state.wall_velocity[k, 0] == 0.0
    with pytest.raises(ParameterError, match="speed"):
        cell.unload(engine, speed=1.5)
