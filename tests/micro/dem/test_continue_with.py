"""Engine.continue_with: one way to continue a run under a changed scene (SI units)."""

import dataclasses

import numpy as np
import pytest

from dem_helpers import lid_cell, sheared_packing
from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.layout import BoxEntry
from micro.dem.scene import Effects, LeesEdwards
from micro.dem.state import State
from micro.validation import ParameterError

MODEL = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=100.0, f0=2e-8, restitution=0.5),
                     FrictionParameters(mu_s=0.5, k_t=2.0 / 7.0 * 100.0, restitution=0.5))


def assert_same_state(a: State, b: State):
    one, two = a.arrays(), b.arrays()
    assert sorted(one) == sorted(two)
    for name in one:
        assert np.array_equal(one[name], two[name]), name
    assert np.array_equal(a.wall_servo, b.wall_servo)


def with_stress(scene, stress):
    walls = list(scene.walls)
    walls[1] = dataclasses.replace(walls[1], servo=dataclasses.replace(walls[1].servo,
                                                                       stress=stress))
    return scene.replace(walls=tuple(walls))


def test_keep_is_the_old_path_bit_identically_for_a_new_servo_target():
    engine = Engine(lid_cell(40, model=MODEL, stress=5.0))
    engine.advance(400)
    scene = with_stress(engine.scene, 2.0)
    new = engine.continue_with(scene)
    old = Engine(scene, threads=engine.threads,
                 state=State.from_arrays(scene, engine.state.arrays()))
    assert_same_state(new.state, old.state)
    new.advance(600)
    old.advance(600)
    assert_same_state(new.state, old.state)
    assert new.state.servo_target[1] == old.state.servo_target[1] > 0.0
    assert new.state.step == 1000 and new.scene is scene


def test_keep_is_the_old_path_bit_identically_for_a_new_shear_rate():
    engine = Engine(sheared_packing(40))
    engine.advance(300)
    le = engine.scene.lees_edwards
    scene = engine.scene.replace(lees_edwards=LeesEdwards(0.5 * le.shear_rate))
    new = engine.continue_with(scene)
    state = State.from_arrays(scene, engine.state.arrays())
    state.box[BoxEntry.LE_VELOCITY] = 0.5 * le.shear_rate * state.box[BoxEntry.L_Y]
    old = Engine(scene, state=state)
    new.advance(500)
    old.advance(500)
    assert_same_state(new.state, old.state)
    assert new.state.lees_edwards_velocity == 0.5 * le.shear_rate * new.state.box_length[1]


def test_continuing_under_the_same_scene_is_the_straight_run():
    engine = Engine(lid_cell(40, model=MODEL, stress=5.0))
    engine.advance(300)
    copy = engine.continue_with(engine.scene)
    engine.advance(700)
    copy.advance(700)
    assert_same_state(engine.state, copy.state)


def test_reset_clears_the_plastic_history_and_keeps_the_rest():
    engine = Engine(lid_cell(40, model=MODEL, stress=5.0))
    engine.advance(2000)
    s = engine.state
    assert np.any(s.delta_max > 0.0) and np.any(s.wall_delta_max > 0.0)
    before = s.arrays()
    fresh = engine.continue_with(engine.scene, history="reset")
    f = fresh.state
    assert np.all(f.delta_max == 0.0) and f.delta_max.shape == s.delta_max.shape
    assert np.all(f.wall_delta_max == 0.0) and f.wall_delta_max.shape == s.wall_delta_max.shape
    for name in ("position", "velocity", "omega", "pair_i", "pair_j", "spring", "wall_i",
                 "wall_spring", "wall_offset", "box", "scalars", "counters"):
        assert np.array_equal(getattr(f, name), before[name]), name
    # the source engine keeps its history
    assert np.array_equal(s.delta_max, before["delta_max"])


def test_reset_gives_a_plastic_law_a_history_after_a_run_without_plasticity():
    """The temporary-law pattern: consolidate without plasticity (no delta_max array, another
    dt), continue under the real law from virgin loading with the real law's dt."""
    real = lid_cell(40, model=MODEL, stress=5.0)
    temporary = real.replace(effects=dataclasses.replace(real.effects, plasticity=False))
    engine = Engine(temporary)
    engine.advance(500)
    assert engine.state.delta_max is None
    with pytest.raises(ParameterError, match="lacks delta_max"):
        engine.continue_with(real)          # "keep" has no plastic history to carry
    fresh = engine.continue_with(real, history="reset")
    assert np.all(fresh.state.delta_max == 0.0)
    assert fresh.state.delta_max.shape == fresh.state.pair_i.shape
    assert fresh.state.dt == real.dt != temporary.dt
    fresh.advance(200)
    assert np.any(fresh.state.delta_max > 0.0)


def test_continue_with_checks_its_arguments():
    engine = Engine(lid_cell(40, model=MODEL, stress=5.0))
    with pytest.raises(ParameterError, match="history"):
        engine.continue_with(engine.scene, history="fresh")
    with pytest.raises(ParameterError, match="scene"):
        engine.continue_with("not a scene")
    with pytest.raises(ParameterError, match="40 particles"):
        engine.continue_with(lid_cell(30, model=MODEL, stress=5.0))
    with pytest.raises(ParameterError, match="threads"):
        Engine.from_arrays(engine.scene, engine.state.arrays(), threads=0)


def test_named_views_read_the_packed_arrays():
    engine = Engine(sheared_packing(40, effects=Effects(rotation=True)))
    engine.advance(200)
    s = engine.state
    assert np.array_equal(s.box_origin, s.box[[BoxEntry.LO_X, BoxEntry.LO_Y]])
    assert np.array_equal(s.box_length, s.box[[BoxEntry.L_X, BoxEntry.L_Y]])
    assert s.lees_edwards_offset == s.box[BoxEntry.LE_OFFSET] > 0.0
    assert s.dt == engine.scene.dt
    with pytest.raises(ValueError):
        s.box_length[1] = 1.0               # read-only views
    lid = Engine(lid_cell(40, model=MODEL, stress=5.0)).state
    assert list(lid.servo_active) == [False, True]
    lid.set_servo_target(1, 3.0)
    assert lid.servo_target[1] == 3.0
    lid.release_servo(1)
    assert not lid.servo_active[1]
