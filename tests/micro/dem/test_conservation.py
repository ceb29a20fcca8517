"""Energy, momentum and angular momentum conservation."""

import numpy as np

from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import Box, Effects, Particles, Scene


def _gas(n, phi, seed, effects, model, periodic=(True, True)):
    particles, box = random_packing(n, phi, seed=seed, max_overlap=0.0, sweeps=500)  # no overlap
    rng = np.random.default_rng(seed)
    vel = rng.normal(0.0, 2.0, (n, 2))  # a few diameters per 1e5 steps
    vel -= vel.mean(axis=0)
    omega = rng.normal(0.0, 1e6, n) if effects.rotation else None
    particles = Particles(particles.position, particles.radius, velocity=vel,
                          angular_velocity=omega)
    if not all(periodic):
        box = Box(box.lower, box.upper, periodic)
    return Scene(particles, model, box, effects=effects)


def test_energy_drift_compressed_ring():
    # No damping, friction, plasticity or adhesion. A ring of 6 discs closed by the periodic x
    # axis, each contact compressed by 1 % of R, with small random velocities that never open a
    # contact: velocity Verlet is symplectic, so the energy error stays bounded (O((omega dt)^2)
    # oscillation) and must not drift: the mean total energy of the first and last 10 % of 1e5
    # steps differ by < 1e-6 relative (requirement).
    r = 1.5e-6
    n = 6
    lx = n * (2 * r - 0.01 * r)
    pos = np.column_stack([(np.arange(n) + 0.5) * lx / n, np.zeros(n)])
    rng = np.random.default_rng(4)
    vel = np.zeros((n, 2))
    vel[:, 0] = rng.normal(0.0, 1e-4, n)
    vel[:, 0] -= vel[:, 0].mean()
    # (no transverse velocity: a compressed 2D chain would buckle and open its contacts)
    scene = Scene(Particles(pos, np.full(n, r), velocity=vel),
                  ContactModel(LudingParameters(k1=100.0, k2=100.0, kc=0.0)),
                  Box((0.0, -5e-6), (lx, 5e-6), (True, False)), effects=Effects.all_off())
    engine = Engine(scene)
    energies = []
    for _ in range(1000):
        engine.advance(100, observe=True)
        assert engine.observables[5] == n, "every contact stays closed"
        energies.append(engine.state.kinetic_energy() + engine.observables[4])
    energies = np.array(energies)
    first, last = energies[:100].mean(), energies[-100:].mean()
    assert abs(last - first) / first < 1e-6
    assert np.abs(engine.state.momentum()).max() < 1e-12 * np.sum(
        scene.particles.mass * np.abs(vel).sum(1))


def test_momentum_and_bounded_energy_elastic_gas():
    # Elastic gas of 12 discs with ~2000 collisions in 1e5 steps: pair forces cancel exactly, so
    # the total momentum stays at round-off (1e-12 of sum |m v|). Energy: each contact onset is a
    # kink of the force (stiffness jumps from 0 to k), which velocity Verlet integrates with an
    # O(dt^2)-sized random error per collision; at t_c / 50 the measured change is ~1e-3 over
    # 1e5 steps (4e-6 at t_c / 800), so here only boundedness (< 1e-2) is asserted.
    model = ContactModel(LudingParameters(k1=100.0, k2=100.0, kc=0.0))
    scene = _gas(12, 0.5, 1, Effects.all_off(), model)
    engine = Engine(scene)
    p0 = engine.state.momentum()
    energies = []
    momenta = []
    for _ in range(1000):
        engine.advance(100, observe=True)
        energies.append(engine.state.kinetic_energy() + engine.observables[4])
        momenta.append(engine.state.momentum())
    energies = np.array(energies)
    assert engine.state.rebuilds > 100
    assert np.abs(energies - energies[0]).max() / energies[0] < 1e-2
    scale = np.sum(scene.particles.mass[:, None] * np.abs(scene.particles.velocity))
    assert np.abs(np.array(momenta) - p0).max() / scale < 1e-12


def test_angular_momentum_with_friction_and_rotation():
    # Free (non-periodic) cluster with friction, rolling off, rotation on: torques about a common
    # contact point, kick-drift-kick -> L_z conserved to round-off (1e-12 of sum |L_i|).
    model = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=0.0, restitution=0.5),
                         FrictionParameters(mu_s=0.5, k_t=30.0, restitution=0.5))
    effects = Effects(adhesion=False, plasticity=True, friction=True, rotation=True,
                      damping=True)
    scene = _gas(12, 0.6, 2, effects, model, periodic=(False, False))
    engine = Engine(scene)
    s = engine.state
    centre = (s.mass[:, None] * s.position).sum(0) / s.mass.sum()
    l0 = s.angular_momentum(centre)
    p0 = s.momentum()
    scale = float(np.sum(np.abs(s.mass * ((s.position[:, 0] - centre[0]) * s.velocity[:, 1]
                                       - (s.position[:, 1] - centre[1]) * s.velocity[:, 0])))
                  + np.sum(np.abs(s.omega[:, 0] / s.inv_inertia)))
    sliding = 0
    for _ in range(50):
        engine.advance(200)
        sliding += int(np.count_nonzero(engine.record[:, 1]))
    assert sliding > 0, "friction must have acted"
    assert abs(s.angular_momentum(centre) - l0) / scale < 1e-12
    assert np.abs(s.momentum() - p0).max() / np.sum(s.mass * np.abs(s.velocity).sum(1)) < 1e-12
