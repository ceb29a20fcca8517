"""The linear (Hooke + f0) normal law in the DEM: closed forms and the Luding law it equals."""

import numpy as np
import pytest

from dem_helpers import R, sheared_packing, two_discs
from micro.contact import ContactModel, FrictionParameters, LudingParameters, RollingParameters
from micro.contact.parameters import HookeParameters
from micro.dem.engine import Engine
from micro.dem.scene import Box, Effects, Particles, Scene
from test_collision import _restitution

K = 100.0  # N/m (the soft test law of dem_helpers)


@pytest.mark.parametrize("e", [0.3, 0.7])
def test_hooke_restitution(e):
    # e = exp(-pi zeta / sqrt(1 - zeta^2)); dt = t_c / 200, the same first-order dashpot lag
    # as for Luding's law with k2 = k1 (test_collision): <= 5.6e-3, bounded by 1e-2
    scene = two_discs(HookeParameters(k=1e8, restitution=e), speed=0.1)
    assert scene.slots.key == "hooke+viscoelastic"
    assert _restitution(scene) == pytest.approx(e, rel=1e-2)


def test_an_adhering_pair_rests_at_the_force_free_overlap():
    # k delta - f0 = 0 at delta = f0 / k: two discs placed there, at rest, stay there
    f0 = 2e-8
    delta = f0 / K
    pos = np.array([[-R + 0.5 * delta, 0.0], [R - 0.5 * delta, 0.0]])
    scene = Scene(Particles(pos, np.full(2, R)), ContactModel(HookeParameters(k=K, f0=f0)),
                  Box((-2e-5, -2e-5), (2e-5, 2e-5), (False, False)),
                  effects=Effects(rotation=False, friction=False))
    engine = Engine(scene)
    engine.advance(2000)
    s = engine.state
    gap = 2 * R - abs(s.position[0, 0] - s.position[1, 0])
    assert gap == pytest.approx(delta, rel=1e-9)
    assert np.abs(s.velocity).max() < 1e-9 * delta / scene.dt


def test_hooke_runs_as_luding_with_k2_equal_k1_and_no_kc():
    # Every slot on (adhesion, damping, friction, rolling, rotation) in a sheared packing:
    # the Hooke path (no delta_max array) and the Luding path (k2 = k1, kc = 0, with history)
    # do the same arithmetic, so the trajectories agree bit for bit over 400 steps
    friction = FrictionParameters(mu_s=0.5, k_t=2.0 / 7.0 * K, restitution=0.5)
    rolling = RollingParameters(mu_r=0.1, k_r=20.0, restitution=0.5)
    effects = Effects(rolling=True)
    hooke = sheared_packing(model=ContactModel(HookeParameters(k=K, f0=2e-8, restitution=0.5),
                                               friction, rolling), effects=effects)
    luding = sheared_packing(model=ContactModel(
        LudingParameters(k1=K, k2=K, kc=0.0, f0=2e-8, restitution=0.5), friction, rolling),
        effects=effects)
    a, b = Engine(hooke), Engine(luding)
    a.advance(400)
    b.advance(400)
    assert a.state.delta_max is None and b.state.delta_max is not None
    assert a.state.pair_i.size > 0 and np.any(a.record[:, 0] != 0.0)
    np.testing.assert_array_equal(a.state.position, b.state.position)
    np.testing.assert_array_equal(a.state.omega, b.state.omega)
    np.testing.assert_array_equal(a.stress(), b.stress())


def test_scene_json_names_the_normal_law():
    scene = two_discs(HookeParameters(k=1e8, f0=1e-9, restitution=0.5), speed=0.1)
    back = Scene.from_json(scene.to_json())
    assert back.contact == scene.contact and back.slots == scene.slots
