"""Frozen and driven particle groups (rough walls of glued discs, LAMMPS ``fix freeze`` /
LIGGGHTS ``fix move linear``) and per-particle density.

The scenes reuse kernel variants of the other DEM tests (no new compilation): the linear
spring without history, friction or rotation of test_conservation.py / test_collision.py
(gravity and damping act through their values), the frictional plastic law with rotation of
test_lees_edwards_stress.py, and the full sheared packing of test_runs.py."""

import math
from pathlib import Path

import numpy as np
import pytest

from dem_helpers import sheared_packing, two_discs
from micro.contact import ContactModel, LudingParameters
from micro.dem.d2.neighbours import minimum_image
from micro.dem.engine import Engine
from micro.dem.lammps import read_lammps_data, write_lammps_data
from micro.dem.scene import Box, Effects, ParticleGroup, Particles, Scene
from micro.validation import ParameterError
from test_lees_edwards_stress import stress_controlled_cell

R = 1.5e-6          # m
K = 100.0           # N/m
DATA = Path(__file__).parent / "data" / "eight_discs.data"


def _linear(restitution=0.3):
    return ContactModel(LudingParameters(k1=K, k2=K, kc=0.0, restitution=restitution))


def _effects(gravity=False):
    """The linear-spring variant (no history, friction or rotation); damping on."""
    return Effects(gravity=gravity, adhesion=False, plasticity=False, friction=False,
                   rolling=False, rotation=False, damping=True)


def _floor_scene(density):
    """A rough floor of 8 glued (overlapping: spacing 1.9 R) frozen discs, periodic in x, and
    4 free discs just above every other pocket, under a strong gravity (1e5 m/s^2, so they
    settle within a few thousand steps: at rest, |v| < 1e-12 m/s, by step 5000)."""
    s = 1.9 * R
    floor = np.column_stack([(np.arange(8) + 0.5) * s, np.zeros(8)])
    height = math.sqrt((2 * R) ** 2 - (0.5 * s) ** 2) + 0.02 * R
    free = np.column_stack([2 * s * np.arange(4) + s, np.full(4, height)])
    particles = Particles(np.vstack([floor, free]), np.full(12, R), density=density)
    box = Box((0.0, -2 * R), (8 * s, 10 * R), (True, False))
    return Scene(particles, _linear(), box, effects=_effects(gravity=True),
                 gravity=(0.0, -1e5), groups=(ParticleGroup("floor", tuple(range(8))),))


def _pusher_scene(groups=True):
    """A rough piston: a column of 6 glued driven discs (spacing 1.9 R, periodic in y) moving
    at 0.5 m/s in +x into 6 free discs; no gravity."""
    s = 1.9 * R
    piston = np.column_stack([np.zeros(6), (np.arange(6) + 0.5) * s])
    free = np.array([[2.3 * R, 0.5 * s], [2.3 * R, 2.5 * s], [2.3 * R, 4.5 * s],
                     [4.5 * R, 1.5 * s], [4.5 * R, 3.5 * s], [4.5 * R, 5.5 * s]])
    particles = Particles(np.vstack([piston, free]), np.full(12, R))
    box = Box((-2 * R, 0.0), (30 * R, 6 * s), (False, True))
    group = (ParticleGroup("piston", tuple(range(6)), velocity=(0.5, 0.0)),) if groups else ()
    return Scene(particles, _linear(), box, effects=_effects(), groups=group)


def _contact_force_on(engine, members):
    """The force on ``members`` summed from the per-contact record of the last observed step
    (f_n n + f_t on i, minus it on j, n from j to i by minimum image): independent of the
    kernel's force array."""
    s = engine.state
    member = np.zeros(s.count, dtype=bool)
    member[list(members)] = True
    total = np.zeros(2)
    for p, (i, j) in enumerate(zip(s.pair_i, s.pair_j)):
        f_n, ftx, fty = engine.record[p, :3]
        if f_n == 0.0 and ftx == 0.0 and fty == 0.0:
            continue
        dx, dy, _ = minimum_image(s.position[i, 0], s.position[i, 1], s.position[j, 0],
                                  s.position[j, 1], s.box)
        force = f_n * np.array([dx, dy]) / math.hypot(dx, dy) + np.array([ftx, fty])
        total += force * member[i] - force * member[j]
    return total


# ---- (a) frozen ------------------------------------------------------------------------------
def test_a_frozen_rough_floor_stays_put_and_carries_the_weight_of_the_free_discs():
    # gravity and contacts act on the floor discs; they must not move at all (positions and
    # velocities bit-identical to the start), while the free discs fall into the pockets and
    # come to rest. At rest the floor carries their weight: the force on the group is
    # sum_free m_i g (masses from per-particle densities), and minus the contact forces on
    # the free discs (Newton's third law).
    rho = np.concatenate([np.full(8, 4000.0), [2000.0, 4000.0, 6000.0, 8000.0]])
    scene = _floor_scene(rho)
    engine = Engine(scene)
    s = engine.state
    x0 = s.position.copy()
    engine.advance(6000)
    floor = np.arange(8)
    np.testing.assert_array_equal(s.position[floor], x0[floor])
    np.testing.assert_array_equal(s.velocity[floor], 0.0)
    assert np.all(x0[8:, 1] - s.position[8:, 1] > 0.01 * R), "the free discs fell"
    # glued floor discs overlap but no pair of two members is in the lists
    kinematic = s.mobility == 0.0
    assert not np.any(kinematic[s.pair_i] & kinematic[s.pair_j])
    assert np.count_nonzero(engine.record[:, 0]) == 8, "each free disc sits on two floor discs"
    weight = np.array([0.0, np.sum(s.mass[8:]) * scene.gravity[1]])
    force = engine.group_force("floor")
    np.testing.assert_allclose(force, weight, rtol=1e-6, atol=1e-6 * abs(weight[1]))
    np.testing.assert_allclose(force, -s.force[8:].sum(axis=0), rtol=1e-12,
                               atol=1e-12 * abs(weight[1]))
    np.testing.assert_allclose(force, _contact_force_on(engine, floor), rtol=1e-12,
                               atol=1e-12 * abs(weight[1]))


def test_a_disc_bounces_off_a_frozen_disc_with_the_restitution_of_a_wall():
    # a frozen disc is a body of infinite mass: the dashpot uses m_eff = m of the free disc,
    # so a head-on bounce has the restitution e of the law (with the free-pair
    # m_eff = m / 2 it would be 0.62 instead of 0.5); the frozen disc does not move
    scene = two_discs(LudingParameters(k1=1e8, k2=1e8, kc=0.0, restitution=0.5), speed=0.1)
    scene = scene.replace(groups=(ParticleGroup("target", (1,)),))
    engine = Engine(scene)
    x1 = engine.state.position[1].copy()
    v0 = engine.state.velocity[0, 0]
    assert v0 > 0 and engine.state.velocity[1, 0] == 0.0      # the group's velocity rules
    engine.advance(1000)
    s = engine.state
    assert abs(s.position[0, 0] - s.position[1, 0]) > 2 * R, "the discs separated"
    assert -s.velocity[0, 0] / v0 == pytest.approx(0.5, rel=1e-2)
    np.testing.assert_array_equal(s.position[1], x1)


# ---- (b) driven ------------------------------------------------------------------------------
def test_a_driven_piston_moves_at_its_velocity_and_pushes_the_free_discs():
    # position = x0 + v t to round-off (1e-12 of the travel), velocity exactly v, whatever
    # the contacts; the free discs are pushed forward. Newton's third law two ways: at every
    # tenth step with contacts the force on the piston equals the sum over the contact
    # records (minus the force it exerts on the free discs), and over the run the momentum
    # the free discs gain equals minus the impulse on the piston (velocity Verlet:
    # dp = dt sum_k (F^k + F^{k+1}) / 2 with F^0 = 0, no contact at the start)
    scene = _pusher_scene()
    engine = Engine(scene)
    s = engine.state
    x0 = s.position.copy()
    p0 = (s.mass[6:, None] * s.velocity[6:]).sum(axis=0)
    piston = np.arange(6)
    dt = scene.dt
    impulse = np.zeros(2)
    checked, resisting = 0, 0.0
    for step in range(10_000):
        observe = step % 10 == 9
        engine.advance(1, observe=observe)
        force = engine.group_force("piston")
        impulse += dt * force
        if observe and np.any(force != 0.0):
            checked += 1
            resisting += force[0]
            np.testing.assert_allclose(force, _contact_force_on(engine, piston), rtol=1e-12,
                                       atol=1e-12 * np.abs(force).max())
    impulse -= 0.5 * dt * force
    travel = 0.5 * s.time
    assert travel > 4 * R
    np.testing.assert_allclose(s.position[piston, 0], x0[piston, 0] + travel, rtol=0,
                               atol=1e-12 * travel)
    np.testing.assert_array_equal(s.position[piston, 1], x0[piston, 1])
    np.testing.assert_array_equal(s.velocity[piston], np.tile([0.5, 0.0], (6, 1)))
    assert checked >= 5 and resisting < 0.0, "the free discs resisted the piston"
    assert np.all(s.position[6:, 0] > x0[6:, 0] + R), "every free disc was pushed"
    assert np.all(s.position[6:, 0] > s.position[0, 0] + 1.5 * R), "none went through"
    gained = (s.mass[6:, None] * s.velocity[6:]).sum(axis=0) - p0
    assert gained[0] > 0.0
    np.testing.assert_allclose(gained, -impulse, rtol=1e-9, atol=1e-9 * abs(gained[0]))


def test_continue_with_a_scene_that_freezes_particles_stops_them():
    # a scene continued under new groups: the members take the groups' velocities and the
    # contacts between members leave the lists
    moving = Engine(_pusher_scene(groups=False))
    moving.advance(300)
    frozen = moving.continue_with(moving.scene.replace(
        groups=(ParticleGroup("piston", tuple(range(6))),)))
    s = frozen.state
    assert np.any(moving.state.velocity[:6] != 0.0)
    np.testing.assert_array_equal(s.velocity[:6], 0.0)
    assert not np.any((s.pair_i < 6) & (s.pair_j < 6))
    x = s.position[:6].copy()
    frozen.advance(300)
    np.testing.assert_array_equal(s.position[:6], x)


# ---- (c) checkpoints -------------------------------------------------------------------------
def test_a_resumed_run_restores_the_groups_and_continues_bit_identically(tmp_path):
    # a frozen and a spinning driven group in the sheared Lees-Edwards packing of
    # test_runs.py: the checkpoint's scene JSON carries the groups, so the resumed engine
    # rebuilds mobility and prescribed motion, and its trajectory is bit-identical to the
    # uninterrupted run (positions, velocities, spins, contact history, group force series)
    groups = (ParticleGroup("rough", (0, 1, 2)),
              ParticleGroup("belt", (5, 6), velocity=(0.01, -0.005), angular_velocity=1e4))
    scene = sheared_packing(40, shear_rate=1e5, dt=2e-10, seed=11, groups=groups)
    straight = Engine(scene)
    reference = straight.run(600, sample_every=50)
    path = tmp_path / "run.h5"
    Engine(scene).run(300, path=path, sample_every=50, checkpoint_every=100)
    resumed, series = Engine.resume(path)
    assert resumed.scene.groups == groups
    assert [g.kind for g in resumed.scene.groups] == ["frozen", "driven"]
    np.testing.assert_array_equal(resumed.state.mobility, straight.state.mobility)
    resumed.run(300, path=path, sample_every=50, series=series)
    for name in ("position", "velocity", "omega", "angle", "delta_max", "spring",
                 "rolling_spring"):
        np.testing.assert_array_equal(getattr(resumed.state, name),
                                      getattr(straight.state, name))
    assert [row["group_belt_force_x"] for row in series] == \
        [row["group_belt_force_x"] for row in reference]
    s = resumed.state
    np.testing.assert_array_equal(s.velocity[[5, 6]], [[0.01, -0.005], [0.01, -0.005]])
    np.testing.assert_array_equal(s.omega[[5, 6], 0], 1e4)
    np.testing.assert_allclose(s.angle[[5, 6], 0], 1e4 * s.time, rtol=1e-12)
    np.testing.assert_array_equal(s.velocity[:3], 0.0)
    np.testing.assert_array_equal(s.position[:3], Engine(scene).state.position[:3])
    assert np.any(series[-1]["group_rough_force_x"] != 0.0)


def test_the_height_servo_moves_free_particles_but_not_group_members():
    # the stress-controlled Lees-Edwards cell strains the free particles' y affinely; frozen
    # members stay exactly where they are
    base = stress_controlled_cell(n=40, seed=22)
    scene = base.replace(groups=(ParticleGroup("pinned", (0, 1, 2)),))
    engine = Engine(scene)
    s = engine.state
    x0 = s.position.copy()
    height = s.box_length[1]
    engine.advance(500)
    assert s.box_length[1] != height, "the servo moved the height"
    np.testing.assert_array_equal(s.position[:3], x0[:3])
    np.testing.assert_array_equal(s.velocity[:3], 0.0)
    np.testing.assert_array_equal(s.omega[:3], 0.0)
    assert np.all(s.position[3:, 1] != x0[3:, 1])


# ---- (e) per-particle density ----------------------------------------------------------------
def test_per_particle_density_gives_the_masses_and_survives_json():
    rho = np.array([1000.0, 2500.0, 4000.0, 9000.0])
    position = np.array([[0.0, 0.0], [4 * R, 0.0], [0.0, 4 * R], [4 * R, 4 * R]])
    radius = np.array([1.0, 1.2, 0.8, 1.1]) * R
    p = Particles(position, radius, density=rho)
    np.testing.assert_array_equal(p.density, rho)
    assert not p.uniform_density and not p.density.flags.writeable
    np.testing.assert_allclose(p.mass, rho * np.pi * radius**2 * p.thickness, rtol=1e-15)
    np.testing.assert_allclose(p.inertia, 0.5 * p.mass * radius**2, rtol=1e-15)
    assert p.mean_density == pytest.approx(np.sum(rho * radius**2) / np.sum(radius**2),
                                           rel=1e-15)
    scene = Scene(p, _linear(), Box((-5 * R, -5 * R), (10 * R, 10 * R), (False, False)),
                  effects=_effects())
    back = Scene.from_json(scene.to_json())
    np.testing.assert_array_equal(back.particles.density, rho)
    np.testing.assert_array_equal(Engine(back).state.mass, p.mass)
    one = Particles(position, radius, density=3000)
    assert one.uniform_density and one.density == 3000.0 and isinstance(one.density, float)
    assert Scene.from_json(scene.replace(particles=one).to_json()).particles.density == 3000.0


def test_a_collision_of_discs_of_different_densities_conserves_momentum():
    # rho 2000 and 8000 kg/m^3 (masses 1 : 4), damping on: the total momentum is conserved
    # to round-off and the relative velocity reverses with the law's restitution (the
    # dashpot's m_eff = m_1 m_2 / (m_1 + m_2) of the two masses)
    scene = two_discs(LudingParameters(k1=1e8, k2=1e8, kc=0.0, restitution=0.5), speed=0.1)
    p = scene.particles
    scene = scene.replace(particles=Particles(p.position, p.radius, density=[2000.0, 8000.0],
                                              velocity=p.velocity))
    engine = Engine(scene)
    s = engine.state
    assert s.mass[1] == pytest.approx(4 * s.mass[0], rel=1e-15)
    p0 = s.momentum()
    v_rel = s.velocity[0, 0] - s.velocity[1, 0]
    engine.advance(1000)
    assert abs(s.position[0, 0] - s.position[1, 0]) > 2 * R, "the discs separated"
    scale = float(np.sum(s.mass * np.abs(p.velocity[:, 0])))
    assert np.abs(s.momentum() - p0).max() < 1e-12 * scale
    assert -(s.velocity[0, 0] - s.velocity[1, 0]) / v_rel == pytest.approx(0.5, rel=1e-2)
    # 1D impact: v' = v_cm -+ e (m_other / M) v_rel: the light disc bounces back at -0.07 m/s,
    # the heavy one keeps its direction at -0.02 m/s
    m, total = s.mass, s.mass.sum()
    v_cm = p0[0] / total
    expected = [v_cm - 0.5 * m[1] / total * v_rel, v_cm + 0.5 * m[0] / total * v_rel]
    np.testing.assert_allclose(s.velocity[:, 0], expected, rtol=1e-2)


def test_lammps_files_with_several_densities_read_per_particle(tmp_path):
    # the Atoms density column per atom: a file whose densities differ gives a density array
    # (disc convention: rho_i per area / L_z), written back per atom; the sphere convention
    # keeps each sphere's mass 4/3 pi r^3 rho for discs of several radii
    text = DATA.read_text()
    mixed = tmp_path / "rho.data"
    mixed.write_text(text.replace("1 1 3.0 4.0 2.0", "1 1 3.0 5.0 2.0"))
    uniform = read_lammps_data(DATA, units="micro").particles
    p = read_lammps_data(mixed, units="micro").particles
    assert uniform.uniform_density and not p.uniform_density
    assert p.density[0] == pytest.approx(5000.0, rel=1e-14)
    np.testing.assert_allclose(p.density[1:], 4000.0, rtol=1e-14)
    np.testing.assert_allclose(p.mass[1:], uniform.mass[1:], rtol=1e-14)
    assert p.mass[0] == pytest.approx(1.25 * uniform.mass[0], rel=1e-14)
    scene = Scene(p, _linear(), read_lammps_data(mixed, units="micro").box, effects=_effects())
    out = tmp_path / "out.data"
    write_lammps_data(out, scene)
    np.testing.assert_allclose(read_lammps_data(out, thickness=p.thickness).particles.mass,
                               p.mass, rtol=1e-14)
    sphere = read_lammps_data(DATA, units="micro", density="sphere").particles
    rho_volume = 4.0 * 1e-15 / 1e-18              # 4 pg/um^3 in kg/m^3
    np.testing.assert_allclose(sphere.mass, 4 / 3 * np.pi * sphere.radius**3 * rho_volume,
                               rtol=1e-14)


# ---- (f) bad input ---------------------------------------------------------------------------
def test_bad_groups_and_densities_name_the_field():
    with pytest.raises(ParameterError, match="indices"):
        ParticleGroup("wall", ())
    with pytest.raises(ParameterError, match=r"indices\[1\]"):
        ParticleGroup("wall", (0, -1))
    with pytest.raises(ParameterError, match="each particle once"):
        ParticleGroup("wall", (3, 3))
    with pytest.raises(ParameterError, match="indices"):
        ParticleGroup("wall", (0.5, 1.0))
    with pytest.raises(ParameterError, match="velocity"):
        ParticleGroup("wall", (0,), velocity=(1.0,))
    with pytest.raises(ParameterError, match="angular_velocity"):
        ParticleGroup("wall", (0,), angular_velocity=math.nan)
    with pytest.raises(ParameterError, match="name"):
        ParticleGroup("a/b", (0,))
    scene = _pusher_scene(groups=False)
    with pytest.raises(ParameterError, match=r"groups\[0\]\.indices.*< n = 12"):
        scene.replace(groups=(ParticleGroup("wall", (0, 12)),))
    with pytest.raises(ParameterError, match=r"groups\[1\]\.indices.*'first'"):
        scene.replace(groups=(ParticleGroup("first", (0, 1)), ParticleGroup("second", (1, 2))))
    with pytest.raises(ParameterError, match=r"groups\[1\]\.name"):
        scene.replace(groups=(ParticleGroup("wall", (0,)), ParticleGroup("wall", (1,))))
    with pytest.raises(ParameterError, match=r"groups\[0\]\.angular_velocity"):
        scene.replace(groups=(ParticleGroup("wall", (0,), angular_velocity=1.0),))
    with pytest.raises(ParameterError, match=r"groups\[0\]"):
        scene.replace(groups=((0, 1),))
    with pytest.raises(ParameterError, match="group"):
        Engine(_pusher_scene()).group_force("wall")
    position, radius = scene.particles.position, scene.particles.radius
    with pytest.raises(ParameterError, match="density"):
        Particles(position, radius, density=-1.0)
    with pytest.raises(ParameterError, match=r"density\[2\]"):
        Particles(position, radius, density=np.where(np.arange(12) == 2, -5.0, 4000.0))
    with pytest.raises(ParameterError, match="density.*length n = 12"):
        Particles(position, radius, density=np.full(11, 4000.0))
    with pytest.raises(ParameterError, match=r"density\[0\]"):
        Particles(position, radius, density=np.full(12, np.inf))
