"""Contact laws by particle type and their mixing rule (micro.dem.mixing).

Two types of linear discs (Luding's law with k2 = k1 and kc = 0, with friction and rotation:
the kernel variant of docs/dem.md's example) with different stiffness and restitution: the
head-on collision of unlike discs against the closed form of the mixed law (geometric means),
like discs and a disc on a wall against their own; a second type with the same law runs bit
for bit like one type; the types survive a checkpoint and a resume bit-identically.
"""

import math

import numpy as np
import pytest

from dem_helpers import R
from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.contact.parameters import HookeParameters
from micro.dem.engine import Engine
from micro.dem.layout import Law
from micro.dem.mixing import law_table, mixed_law_vector
from micro.dem.packing import random_packing
from micro.dem.scene import Box, Effects, LeesEdwards, Particles, Scene, Wall
from micro.validation import ParameterError

EFFECTS = Effects()                  # friction, rotation, plasticity, damping (the default)


def linear(k, e):
    """A linear spring-dashpot with friction (Luding's law, k2 = k1, kc = 0; k_t = 2/7 k)."""
    return ContactModel(LudingParameters(k1=k, k2=k, kc=0.0, restitution=e),
                        FrictionParameters(mu_s=0.5, k_t=2.0 / 7.0 * k))


SOFT = linear(1e8, 0.3)      # type 0
HARD = linear(4e8, 0.9)      # type 1
BOX = Box((-2e-5, -2e-5), (2e-5, 2e-5), (False, False))


def _expected_restitution(zeta):
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta ** 2))


def _collision(types, walls=(), position=None, velocity=None):
    """Two discs (types ``types``) approaching head-on at 0.1 m/s, or one disc falling on
    ``walls``; returns the restitution -v_after / v_before of the relative (or the disc's)
    normal velocity."""
    if position is None:
        position = np.array([[-R - 1e-13, 0.0], [R + 1e-13, 0.0]])
        velocity = np.array([[0.05, 0.0], [-0.05, 0.0]])
    particles = Particles(position, np.full(len(position), R), velocity=velocity,
                          types=np.array(types))
    scene = Scene(particles, SOFT, BOX, effects=EFFECTS, walls=walls, type_contacts=(HARD,),
                  steps_per_contact=200)
    engine = Engine(scene)
    v0 = velocity[:, 0].copy() if len(position) == 2 else velocity[0].copy()
    engine.advance(3000)
    v = engine.state.velocity
    if len(position) == 2:
        return -(v[0, 0] - v[1, 0]) / (v0[0] - v0[1])
    return -v[0, 1] / v0[1]


def test_the_mixing_rule_is_the_geometric_mean_and_keeps_the_codes():
    codes = [Law.DAMPING, Law.FRICTION_LIMIT, Law.LEVER_ARM]
    parameters = [k for k in range(16) if k not in codes]
    a = np.arange(1.0, 17.0)
    a[codes] = (2.0, 1.0, 0.5)        # the convention codes, shared by all types
    b = 4.0 * a
    b[codes] = a[codes]
    mixed = mixed_law_vector(a, b)
    np.testing.assert_allclose(mixed[parameters], 2.0 * a[parameters], rtol=1e-15)
    np.testing.assert_array_equal(mixed[codes], a[codes])
    table = law_table([a, b])
    np.testing.assert_array_equal(table[0], a)                  # like pairs: their own law
    np.testing.assert_array_equal(table[3], b)
    np.testing.assert_array_equal(table[1], table[2])           # symmetric
    same = np.full(16, 0.1)
    same[1] = 3e8
    np.testing.assert_array_equal(mixed_law_vector(same, same), same)   # exact, not sqrt(x x)


@pytest.mark.parametrize("types, zeta", [
    ((0, 0), "soft"), ((1, 1), "hard"), ((0, 1), "mixed")])
def test_pair_restitution_follows_the_law_of_the_pair(types, zeta):
    # linear spring-dashpot: e = exp(-pi zeta / sqrt(1 - zeta^2)) with the pair's zeta; the
    # unlike pair's law is the geometric mean, zeta = sqrt(zeta_0 zeta_1) (k = sqrt(k_0 k_1)
    # sets only the contact time); tolerance 1e-2: the dashpot's half-step lag at t_c / 200
    # (test_collision), the stiffest law's t_c
    zeta_0, zeta_1 = SOFT.normal.damping_ratio, HARD.normal.damping_ratio
    zetas = {"soft": zeta_0, "hard": zeta_1, "mixed": math.sqrt(zeta_0 * zeta_1)}
    expected = _expected_restitution(zetas[zeta])
    assert _collision(types) == pytest.approx(expected, rel=1e-2)
    assert abs(_expected_restitution(zetas["mixed"]) - _expected_restitution(
        zetas["soft"])) > 0.3


def test_a_wall_without_its_own_law_uses_the_type_of_the_particle():
    # a type-1 disc falling (no gravity) on a bottom wall: the hard law's restitution, for a
    # wall contact m_eff = m
    wall = (Wall((0.0, 1.0), -R - 1e-13),)
    e = _collision((1,), walls=wall, position=np.array([[0.0, 0.0]]),
                   velocity=np.array([[0.0, -0.1]]))
    assert e == pytest.approx(_expected_restitution(HARD.normal.damping_ratio), rel=1e-2)


def _sheared(types=None, type_contacts=(), n=64):
    particles, box = random_packing(n, 0.84, seed=3, max_overlap=0.01)
    if types is not None:
        particles = Particles(particles.position, particles.radius, particles.density,
                              particles.thickness, types=types)
    return Scene(particles, linear(100.0, 0.5), box, effects=EFFECTS,
                 lees_edwards=LeesEdwards(1e3), type_contacts=type_contacts)


def test_a_second_type_with_the_same_law_runs_bit_for_bit_like_one_type():
    one = _sheared()
    two = _sheared(types=np.arange(64) % 2,
                   type_contacts=(linear(100.0, 0.5),))
    assert two.type_count == 2 and two.dt == one.dt
    a, b = Engine(one), Engine(two)
    assert a.state.ptype is None and b.state.ptype is not None
    a.advance(400)
    b.advance(400)
    assert a.state.pair_i.size > 0 and np.any(a.record[:, 0] != 0.0)
    np.testing.assert_array_equal(a.state.position, b.state.position)
    np.testing.assert_array_equal(a.stress(), b.stress())


def test_types_survive_a_checkpoint_and_the_resume_is_bit_identical(tmp_path):
    scene = _sheared(types=(np.arange(64) % 3 == 0).astype(int),
                     type_contacts=(linear(300.0, 0.8),))
    again = Scene.from_json(scene.to_json())
    np.testing.assert_array_equal(again.particles.types, scene.particles.types)
    assert again.type_contacts == scene.type_contacts
    np.testing.assert_array_equal(again.law_table(), scene.law_table())
    straight = Engine(scene)
    straight.run(400, sample_every=50)
    path = tmp_path / "run.h5"
    Engine(scene).run(200, path=path, sample_every=50, checkpoint_every=100)
    resumed, series = Engine.resume(path)
    resumed.run(200, path=path, sample_every=50, series=series)
    np.testing.assert_array_equal(resumed.state.position, straight.state.position)
    np.testing.assert_array_equal(resumed.state.velocity, straight.state.velocity)


def test_the_time_step_follows_the_stiffest_type():
    soft = _sheared()
    mixed = _sheared(types=np.arange(64) % 2,
                     type_contacts=(linear(400.0, 0.5),))
    assert mixed.dt == pytest.approx(soft.dt / 2.0, rel=1e-12)    # t_c ~ 1 / sqrt(k)


def test_bad_types_name_the_input():
    particles, box = random_packing(16, 0.8, seed=1)
    with pytest.raises(ParameterError, match="particles.types"):
        Scene(Particles(particles.position, particles.radius, types=np.full(16, 2)),
              SOFT, box, effects=EFFECTS, type_contacts=(HARD,))
    with pytest.raises(ParameterError, match=r"types\[3\]"):
        Particles(particles.position, particles.radius, types=np.array([0] * 3 + [-1] * 13))
    with pytest.raises(ParameterError, match="types"):
        Particles(particles.position, particles.radius, types=np.zeros(16))      # floats
    with pytest.raises(ParameterError, match=r"type_contacts\[0\]"):
        Scene(particles, SOFT, box, effects=EFFECTS,
              type_contacts=(ContactModel(HookeParameters(k=1e8), SOFT.friction),))
    with pytest.raises(ParameterError, match=r"type_contacts\[0\]"):
        Scene(particles, SOFT, box, effects=EFFECTS,
              type_contacts=(ContactModel(HARD.normal),))                   # no friction
