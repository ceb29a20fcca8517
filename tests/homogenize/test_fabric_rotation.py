"""Fabric of regular packings and region-averaged rotation."""
import math

import numpy as np
import pytest

from homogenize import (Box, Snapshot, accumulated_rotation, anisotropy, coordination_number, fabric_tensor,
                        integrate_spins, mean_rotation, mean_spin)


def chain(angle_deg, n=8, d=1e-3):
    e = np.array([math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))])
    pos = np.arange(n)[:, None] * d * e
    pairs = np.c_[np.arange(1, n), np.arange(n - 1)]
    return Snapshot(positions=pos, radii=np.full(n, d / 2), masses=np.full(n, 1e-6), contacts=pairs,
                    forces=np.tile(e, (n - 1, 1)), thickness=d)


def test_square_lattice_isotropic(lattice):
    snap = lattice("square", n=10)
    box = Box((1.5e-3, 1.5e-3), (7.5e-3, 7.5e-3))           # interior particles: 4 contacts each
    np.testing.assert_allclose(fabric_tensor(snap, box), 2 * np.eye(2), atol=1e-14)
    assert coordination_number(snap, box) == 4.0
    assert anisotropy(fabric_tensor(snap, box)).magnitude == pytest.approx(0.0, abs=1e-14)


def test_hex_lattice_isotropic(lattice):
    snap = lattice("hex", n=12)
    c = snap.positions.mean(axis=0)
    box = Box(tuple(c - 3e-3), tuple(c + 3e-3))
    np.testing.assert_allclose(fabric_tensor(snap, box), 3 * np.eye(2), atol=1e-13)
    assert coordination_number(snap, box) == 6.0
    assert anisotropy(fabric_tensor(snap, box)).magnitude == pytest.approx(0.0, abs=1e-13)


@pytest.mark.parametrize("angle", [0.0, 30.0, -60.0, 90.0])
def test_chain_has_anisotropy_one(angle):
    snap = chain(angle)
    inner = np.zeros(snap.n_particles, bool)
    inner[1:-1] = True                                        # skip the two end particles
    from homogenize import ParticleSet
    F = fabric_tensor(snap, ParticleSet(inner, measure=1e-6))
    e = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    np.testing.assert_allclose(F, 2 * np.outer(e, e), atol=1e-14)
    an = anisotropy(F)
    assert an.magnitude == pytest.approx(1.0, rel=1e-14)
    assert an.angle == pytest.approx(angle if angle > -90 else angle + 180, abs=1e-10)
    assert an.rothenburg_bathurst == pytest.approx(2.0, rel=1e-14)


def test_partial_anisotropy_and_3d(lattice):
    # two contacts along x, one along y: F ~ diag(2, 1): a = (2 - 1)/(2 + 1)
    assert anisotropy(np.diag([2.0, 1.0])).magnitude == pytest.approx(1 / 3, rel=1e-14)
    snap = lattice("square", n=6, dim=3)
    box = Box((1.5e-3,) * 3, (3.5e-3,) * 3)
    np.testing.assert_allclose(fabric_tensor(snap, box), 2 * np.eye(3), atol=1e-14)
    assert anisotropy(np.diag([1.0, 0.0, 0.0])).magnitude == pytest.approx(1.0, rel=1e-14)


def test_mean_spin_and_rotation():
    pos = [[0.0, 0.0], [1.0, 0.0], [5.0, 5.0]]
    snap = Snapshot(positions=pos, radii=[0.1, 0.2, 0.1], masses=[1.0, 1.0, 1.0], spins=[1.0, 4.0, 100.0],
                    rotations=[0.5, 1.5, 9.0], thickness=0.1)
    box = Box((-1.0, -1.0), (2.0, 1.0))
    assert mean_spin(snap, box) == pytest.approx(2.5, rel=1e-15)
    # inertia m r^2 / 2: weights 0.005 and 0.02
    assert mean_spin(snap, box, weighting="inertia") == pytest.approx((0.005 * 1 + 0.02 * 4) / 0.025, rel=1e-14)
    assert mean_rotation(snap, box) == pytest.approx(1.0, rel=1e-15)
    with pytest.raises(ValueError, match="weighting = 'mass'"):
        mean_spin(snap, box, weighting="mass")


def test_accumulated_rotation_linear_spin():
    """omega(t) = a + b t: trapezoid integration is exact, theta = a t + b t^2 / 2."""
    a, b = 2.0, 3.0
    times = np.linspace(0.0, 1.0, 11)
    snaps = [Snapshot(positions=[[0.0, 0.0]], radii=[1.0], masses=[1.0], spins=[a + b * t], thickness=1.0, time=t)
             for t in times]
    t, theta = accumulated_rotation(snaps)
    np.testing.assert_allclose(theta, a * times + 0.5 * b * times**2, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(integrate_spins(times, np.outer(a + b * times, [1.0, 2.0]))[:, 1],
                               2 * (a * times + 0.5 * b * times**2), rtol=1e-13, atol=1e-15)
