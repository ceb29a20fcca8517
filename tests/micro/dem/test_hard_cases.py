"""Stiff, cohesive and badly initialised scenes stay stable: no NaN, bounded kinetic energy,
no particle escaping."""

import numpy as np
import pytest

from dem_helpers import lid_cell, sheared_packing
from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import Effects, LeesEdwards, Scene


def _stable(engine, steps, chunks=10):
    s = engine.state
    lo = np.array(engine.scene.box.lower) - 5 * s.radius.max()
    hi = np.array(engine.scene.box.upper) + 5 * s.radius.max()
    energies = []
    for _ in range(chunks):
        engine.advance(steps // chunks)
        assert np.isfinite(s.position).all() and np.isfinite(s.velocity).all()
        assert (s.position >= lo).all() and (s.position <= hi).all(), "a particle escaped"
        energies.append(s.kinetic_energy())
    return np.array(energies)


def _model(k1, k2, kc, f0=5e-9, mu=0.5):
    return ContactModel(LudingParameters(k1=k1, k2=k2, kc=kc, f0=f0, restitution=0.5),
                        FrictionParameters(mu_s=mu, k_t=2 / 7 * k1, restitution=0.5))


@pytest.mark.parametrize("k1,k2,kc", [(1e8, 2e8, 8e8),      # Table 1 sim 3: kc = 4 k2
                                      (1e8, 1e9, 2e8)])     # k2 / k1 = 10
def test_stiff_cohesive_shear_stays_bounded(k1, k2, kc):
    scene = sheared_packing(50, model=_model(k1, k2, kc), shear_rate=1e6, seed=21)
    engine = Engine(scene)
    energies = _stable(engine, 3000)
    # kinetic energy bounded by the initial elastic energy of the overlapping packing
    engine.advance(1, observe=True)
    assert energies.max() < 10 * max(engine.observables[4], energies[0])


def test_one_micron_particles_si():
    particles, box = random_packing(40, 0.82, seed=22,
                                    sizes=__import__("micro.dem.scene", fromlist=["x"])
                                    .SizeDistribution(1e-6, 0.1e-6))
    scene = Scene(particles, _model(1e8, 2e8, 2e8), box, lees_edwards=LeesEdwards(1e6))
    assert scene.dt < 1e-12
    _stable(Engine(scene), 2000)


def test_large_initial_overlaps_relax():
    # 10 % overlaps at phi = 0.86 relax with damping instead of exploding
    particles, box = random_packing(50, 0.86, seed=23, max_overlap=0.1, sweeps=3)
    model = _model(100.0, 100.0, 0.0, f0=0.0)
    scene = Scene(particles, model, box, effects=Effects(adhesion=False))
    engine = Engine(scene)
    engine.advance(1, observe=True)
    e0 = engine.observables[4]
    _stable(engine, 4000)
    engine.advance(1, observe=True)
    assert engine.observables[4] < e0   # elastic energy released, not amplified


def test_near_zero_stress_strong_adhesion_lid():
    # adhesion 100x the confining contact force: the lid servo must not pull the packing apart
    model = _model(100.0, 200.0, 200.0, f0=1e-6)
    scene = lid_cell(40, model=model, stress=1.0, seed=24)
    engine = Engine(scene)
    _stable(engine, 4000)


def test_lid_servo_on_stiff_packing_is_stable():
    # k1 = 1e8 N/m (Table 1) with adhesion: the target force (3 kPa -> 1.6e-7 N) is tiny
    # against the contact forces, so the lid contacts swing between adhesive pull and push.
    # The stiffness-scaled servo (tau = 10 t_c) must stay calm: no NaN, no escape, lid speed
    # within its cap, lid displacement below 1 % of a diameter (a bang-bang servo with a gain
    # faster than t_c moved it by 100 nm in the same time, see walls docs).
    model = _model(1e8, 2e8, 2e8)
    scene = lid_cell(40, model=model, stress=3e3, seed=25, phi=0.83)
    engine = Engine(scene)
    lid0 = -engine.state.wall_offset[1]
    _stable(engine, 12000, chunks=6)
    s = engine.state
    assert abs(s.wall_velocity[1, 1]) <= s.servo_max_speed[1] * (1 + 1e-12)
    assert abs(-s.wall_offset[1] - lid0) < 0.01 * scene.particles.mean_diameter


def test_lid_servo_reaches_target_stress():
    # soft, cohesionless contacts (kappa_s = k1 / (sigma L_z) ~ 1e4): the lid stress settles
    # at the target. The packing behind the lid is softer than the lid contacts alone, so the
    # approach is slower than tau = 10 t_c (about 94 % after 6e4 steps in a trial run): the
    # mean of the last 10 samples after 8e4 steps must lie within 10 %.
    model = ContactModel(LudingParameters(k1=100.0, k2=100.0, kc=0.0, restitution=0.3),
                         FrictionParameters(mu_s=0.3, k_t=30.0, restitution=0.3))
    target = 3e3
    scene = lid_cell(40, model=model, stress=target, seed=26, phi=0.86, max_overlap=0.01,
                     effects=Effects(adhesion=False))
    engine = Engine(scene)
    readings = []
    for _ in range(80):
        engine.advance(1000, observe=True)
        readings.append(engine.wall_stress()[1, 0])
    assert abs(np.mean(readings[-10:]) - target) < 0.1 * target
