"""The DEM normal force equals normal_force_path on the same overlap history; stick-slip."""


import numpy as np
import pytest

from micro.contact import (ContactModel, FrictionParameters, LudingParameters,
                           normal_force_path)
from micro.dem.engine import Engine
from micro.dem.scene import Box, Effects, Particles, Scene, Wall

R = 1.5e-6


@pytest.mark.parametrize("phi_f", [None, 0.05])
def test_dem_normal_force_equals_path(phi_f):
    params = LudingParameters(k1=1e8, k2=5e8, kc=3e8, f0=1e-8, phi_f=phi_f)
    scene = Scene(Particles(np.array([[0.0, 0.0], [2 * R + 1e-7, 0.0]]), np.full(2, R)),
                  ContactModel(params), Box((-1e-5, -1e-5), (1e-5, 1e-5), (False, False)),
                  effects=Effects(adhesion=True, plasticity=True, friction=False,
                                  rotation=False, damping=False))
    engine = Engine(scene)
    s = engine.state
    # load, unload into the adhesive branch, reload past the old maximum, separate, recontact
    star = params.plastic_flow_limit(R) if phi_f else 1.0
    peak = min(0.04 * R, 0.9 * star) if phi_f else 0.04 * R
    path = np.concatenate([np.linspace(0, peak, 40), np.linspace(peak, 0.2 * peak, 30),
                           np.linspace(0.2 * peak, 1.5 * peak, 40),
                           np.linspace(1.5 * peak, -0.1 * peak, 40),
                           np.linspace(-0.1 * peak, 0.5 * peak, 20)])
    if phi_f:
        path = np.concatenate([path, np.linspace(0.5 * peak, 1.2 * star, 30),
                               np.linspace(1.2 * star, 0.8 * star, 10)])
    forces, deltas = [], []
    for delta in path:
        s.position[1] = (2 * R - delta, 0.0)
        s.position[0] = (0.0, 0.0)
        s.velocity[:] = 0.0
        s.force[:] = 0.0
        engine.advance(1, observe=True)
        s.position[0] = (0.0, 0.0)
        rec = engine.record[0]
        forces.append(rec[0] if rec[3] >= 0 else 0.0)
        deltas.append(rec[4] if rec[3] >= 0 else min(delta, 0.0))
    reference = normal_force_path(params, np.array(deltas), a12=R)
    # same jitted functions on the same overlaps: equal to round-off. The DEM computes
    # a12 = 2 r r / (r + r), which can differ from R by an ulp, so near a zero crossing of f_n
    # the comparison is absolute: 1e-12 of the largest force.
    np.testing.assert_allclose(forces, reference, rtol=1e-12,
                               atol=1e-12 * np.abs(reference).max())


def _disc_on_wall(v0, rotation, mu=0.3, g=1e5):
    # a disc resting on a wall (normal +y) at its static overlap m g / k1, launched with v0
    k1 = 1e3
    particles = Particles(np.array([[0.0, 0.0]]), np.array([R]),
                          velocity=np.array([[v0, 0.0]]))
    m = float(particles.mass[0])
    delta = m * g / k1
    particles = Particles(np.array([[0.0, R - delta]]), np.array([R]),
                          velocity=np.array([[v0, 0.0]]))
    model = ContactModel(LudingParameters(k1=k1, k2=k1, kc=0.0, restitution=0.3),
                         FrictionParameters(mu_s=mu, k_t=0.4 * k1, restitution=0.3))
    scene = Scene(particles, model, Box((-1e-3, -1e-5), (1e-3, 1e-5), (True, False)),
                  effects=Effects(gravity=True, adhesion=False, plasticity=True,   # k2 = k1
                                  friction=True, rotation=rotation, damping=True),
                  walls=(Wall((0.0, 1.0), 0.0),), gravity=(0.0, -g))
    return Engine(scene), m


@pytest.mark.parametrize("rotation", [False, True])
def test_disc_sliding_on_wall_stick_slip(rotation):
    # sliding: dv/dt = -mu g. Without rotation the disc stops at t* = v0 / (mu g); with
    # rotation (I = m r^2 / 2) friction spins it up until rolling without slip at
    # t* = v0 / (3 mu g) with v = 2 v0 / 3 (then it rolls on).
    v0, mu, g = 0.05, 0.3, 1e5
    engine, m = _disc_on_wall(v0, rotation, mu, g)
    t_star = v0 / (mu * g) / (3.0 if rotation else 1.0)
    steps = int(1.5 * t_star / engine.scene.dt)
    times, speeds = [], []
    for _ in range(150):
        engine.advance(max(1, steps // 150))
        times.append(engine.state.time)
        speeds.append(engine.state.velocity[0, 0])
    times, speeds = np.array(times), np.array(speeds)
    sliding = times < 0.9 * t_star
    # the sliding deceleration is mu g: compare the velocity on the sliding stretch within 2 %
    # of v0 (the tangential spring loads within a few contact times, << t*)
    np.testing.assert_allclose(speeds[sliding], v0 - mu * g * times[sliding], atol=0.02 * v0)
    final = speeds[times > 1.2 * t_star]
    expected = 2 * v0 / 3 if rotation else 0.0
    np.testing.assert_allclose(final, expected, atol=0.02 * v0)
    if rotation:
        omega = engine.state.omega[0, 0]
        assert omega * R == pytest.approx(-final[-1], rel=0.03)   # rolling: v = -omega r
