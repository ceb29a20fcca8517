"""Effect toggles: off == on with a zero coefficient (pairwise), and off leaves no state."""

import dataclasses

import numpy as np
import pytest

from dem_helpers import sheared_packing
from micro.contact import ContactModel, FrictionParameters, LudingParameters, RollingParameters
from micro.dem.engine import Engine
from micro.dem.layout import Law
from micro.dem.scene import Effects

BASE = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=100.0, f0=2e-8, restitution=0.5),
                    FrictionParameters(mu_s=0.5, k_t=30.0, restitution=0.5),
                    RollingParameters(mu_r=0.1, k_r=20.0, restitution=0.5))
ALL_ON = Effects(gravity=True, adhesion=True, plasticity=True, friction=True, rolling=True,
                 rotation=True, damping=True)


def _zeroed(model, effect):
    n, f, r = model.normal, model.friction, model.rolling
    if effect == "adhesion":
        n = dataclasses.replace(n, f0=0.0, kc=0.0)
    elif effect == "plasticity":
        n = dataclasses.replace(n, k2=n.k1)
    elif effect == "friction":
        f = dataclasses.replace(f, mu_s=0.0, mu_d=0.0)
    elif effect == "rolling":
        r = dataclasses.replace(r, mu_r=0.0)
    elif effect == "damping":
        n = dataclasses.replace(n, restitution=1.0)
        f = dataclasses.replace(f, restitution=1.0)
        r = dataclasses.replace(r, restitution=1.0)
    return ContactModel(n, f, r)


# pairs of effects switched off (or zeroed) together; rotation off implies rolling off and
# is compared with friction/rolling zero (nothing makes a torque then)
CASES = [("adhesion",), ("plasticity",), ("damping",), ("gravity",), ("rolling",),
         ("adhesion", "plasticity"), ("damping", "rolling"), ("gravity", "adhesion")]


def _run(effects, model, gravity, steps=400):
    scene = sheared_packing(40, model=model, effects=effects, shear_rate=1e5, gravity=gravity,
                            dt=2e-10, seed=7)
    engine = Engine(scene)
    engine.advance(steps)
    return engine


@pytest.mark.parametrize("effects_off", CASES)
def test_effect_off_equals_zero_coefficient(effects_off):
    off = dataclasses.replace(ALL_ON, **{e: False for e in effects_off})
    model = BASE
    gravity_on = (0.0, -9.81)
    gravity_zero = (0.0, 0.0) if "gravity" in effects_off else gravity_on
    for e in effects_off:
        if e != "gravity":
            model = _zeroed(model, e)
    a = _run(off, BASE, gravity_on)
    b = _run(ALL_ON, model, gravity_zero)
    # the zero-coefficient run adds exact zeros (or identical branches): bit-identical
    np.testing.assert_array_equal(a.state.position, b.state.position)
    np.testing.assert_array_equal(a.state.velocity, b.state.velocity)


def test_rotation_off_equals_no_torque():
    # friction with mu = 0 and no rolling makes no torque: rotation on == rotation off
    model = ContactModel(BASE.normal, _zeroed(BASE, "friction").friction, None)
    a = _run(Effects(rotation=False, friction=True, rolling=False, gravity=True), model,
             (0.0, -9.81))
    b = _run(Effects(rotation=True, friction=True, rolling=False, gravity=True), model,
             (0.0, -9.81))
    np.testing.assert_array_equal(a.state.position, b.state.position)
    np.testing.assert_array_equal(b.state.omega, 0.0)


def test_friction_off_equals_zero_friction():
    model = ContactModel(BASE.normal, _zeroed(BASE, "friction").friction, None)
    a = _run(Effects(rotation=False, friction=False, gravity=True), model, (0.0, -9.81))
    b = _run(Effects(rotation=False, friction=True, gravity=True), model, (0.0, -9.81))
    np.testing.assert_array_equal(a.state.position, b.state.position)


def test_effect_off_leaves_no_state_arrays():
    engine = _run(Effects.all_off(), BASE, (0.0, 0.0), steps=10)
    s = engine.state
    for name in ("delta_max", "spring", "rolling_spring", "omega", "torque", "angle",
                 "inv_inertia", "wall_delta_max", "wall_spring", "wall_rolling_spring"):
        assert getattr(s, name) is None, name
    assert np.all(s.gravity == 0.0)   # gravity off: a zero vector (docs/dem.md), no variant
    assert engine._tbuf is None
    off = [Law.NORMAL_2, Law.F0, Law.ZETA_N, Law.K_T, Law.MU_S, Law.MU_D, Law.ZETA_T, Law.K_R,
           Law.MU_R, Law.ZETA_R]
    assert s.law.shape[0] == 1 and s.ptype is None      # one law: one row, no types
    assert np.all(s.law[0, off] == 0.0)     # no adhesion (kc, f0), damping, friction, rolling
    assert s.law[0, Law.NORMAL_1] == s.law[0, Law.NORMAL_0]   # plasticity off: k2 = k1
    on = _run(ALL_ON, BASE, (0.0, -9.81), steps=10).state
    for name in ("delta_max", "spring", "rolling_spring", "omega", "torque", "angle"):
        assert getattr(on, name) is not None, name


def test_parallel_matches_serial():
    # per-thread buffers change only the summation order: equal to round-off after a short run
    # (chaotic divergence grows slowly over 200 steps; 1e-9 relative is far above 1e-16 but far
    # below any physical difference)
    scene = sheared_packing(80, shear_rate=1e5, dt=2e-10, seed=9)
    a = Engine(scene, threads=1)
    b = Engine(scene, threads=2)
    a.advance(200)
    b.advance(200)
    np.testing.assert_allclose(b.state.position, a.state.position, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(b.state.velocity, a.state.velocity, rtol=1e-6,
                               atol=1e-9 * np.abs(a.state.velocity).max())


def test_parallel_matches_serial_with_walls():
    # wall contacts go into thread 0's buffer in the parallel kernel: same physics
    from dem_helpers import lid_cell
    scene = lid_cell(40, model=BASE, stress=10.0, seed=13)
    a = Engine(scene, threads=1)
    b = Engine(scene, threads=2)
    a.advance(300)
    b.advance(300)
    np.testing.assert_allclose(b.state.position, a.state.position, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(b.state.wall_offset, a.state.wall_offset, rtol=1e-9)
