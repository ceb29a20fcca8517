"""Love-Weber stress on hand-computed systems (compression positive)."""
import math

import numpy as np
import pytest

from homogenize import Box, ParticleSet, Snapshot, love_weber_stress, principal_stresses
from homogenize.stress import contact_stress, kinetic_stress

LZ = 2e-3


def two_discs(order=(1, 0)):
    """Discs of radius 1 mm at x = 0 and x = 1.9 mm (overlap 0.1 mm), normal force 0.5 N."""
    pos = np.array([[0.0, 0.0], [1.9e-3, 0.0]])
    i, j = order
    branch = pos[i] - pos[j]
    force = 0.5 * branch / np.linalg.norm(branch)          # on i from j, repulsive
    return Snapshot(positions=pos, radii=[1e-3, 1e-3], masses=[1e-5, 1e-5], contacts=[order],
                    forces=[force], thickness=LZ)


@pytest.mark.parametrize("order", [(1, 0), (0, 1)])
def test_two_discs_hand_computed(order):
    snap = two_discs(order)
    box = Box((-1e-3, -1e-3), (3e-3, 1e-3))                 # 4 mm x 2 mm, holds the whole branch
    res = love_weber_stress(snap, box)
    expected = 0.5 * 1.9e-3 / (4e-3 * 2e-3 * LZ)            # f |l| / (A L_z) = 59375 Pa
    np.testing.assert_allclose(res.contact, [[expected, 0.0], [0.0, 0.0]], rtol=1e-14, atol=1e-9)
    assert res.contact[0, 0] > 0                               # compression positive
    assert res.volume == pytest.approx(4e-3 * 2e-3 * LZ, rel=1e-15)
    half = contact_stress(snap, Box((-1e-3, -1e-3), (0.95e-3, 1e-3)))  # box cuts the branch in half
    assert half[0, 0] == pytest.approx(0.5 * expected * (4e-3 / 1.95e-3), rel=1e-12)


def test_square_lattice_isotropic(lattice):
    """Square lattice, spacing d, force f on every contact: sigma = f / (d L_z) I exactly
    (box edges between lattice lines: each contact line contributes its length inside)."""
    d, f = 1e-3, 2e-3
    snap = lattice("square", n=12, d=d, force=f)
    box = Box((2.5 * d, 3.3 * d), (8.5 * d, 9.3 * d))
    np.testing.assert_allclose(contact_stress(snap, box), f / (d * snap.thickness) * np.eye(2), rtol=1e-12, atol=1e-6)


def test_hex_lattice_particle_set(lattice):
    """Hexagonal lattice: per particle 3 contacts, sum f d n n = 3/2 f d I, cell area sqrt3/2 d^2:
    sigma = sqrt(3) f / (d L_z) I. The particle-set rule (half branch per member) makes it exact."""
    d, f = 1e-3, 2e-3
    snap = lattice("hex", n=12, d=d, force=f)
    centre = snap.positions.mean(axis=0)
    mask = np.linalg.norm(snap.positions - centre, axis=1) < 3.2 * d
    region = ParticleSet(mask, measure=mask.sum() * math.sqrt(3) / 2 * d**2)
    np.testing.assert_allclose(contact_stress(snap, region), math.sqrt(3) * f / (d * snap.thickness) * np.eye(2),
                               rtol=1e-12, atol=1e-6)


def test_simple_cubic_3d(lattice):
    d, f = 1e-3, 2e-3
    snap = lattice("square", n=7, d=d, force=f, dim=3)
    box = Box((1.5 * d,) * 3, (5.5 * d,) * 3)
    np.testing.assert_allclose(contact_stress(snap, box), f / d**2 * np.eye(3), rtol=1e-12, atol=1e-6)


def test_boxes_are_additive():
    """The branch-fraction rule: V1 sigma1 + V2 sigma2 = V sigma for two boxes sharing a face."""
    rng = np.random.default_rng(4)
    pos = rng.uniform(0, 1e-2, (40, 2))
    pairs = np.array([(i, j) for i in range(40) for j in range(i) if np.linalg.norm(pos[i] - pos[j]) < 3e-3])
    snap = Snapshot(positions=pos, radii=np.full(40, 1e-3), masses=np.full(40, 1e-6), contacts=pairs,
                    forces=rng.normal(size=(len(pairs), 2)), thickness=LZ)
    a, b, ab = Box((0, 0), (4e-3, 1e-2)), Box((4e-3, 0), (1e-2, 1e-2)), Box((0, 0), (1e-2, 1e-2))
    total = sum(contact_stress(snap, r) * r.measure for r in (a, b))
    np.testing.assert_allclose(total, contact_stress(snap, ab) * ab.measure, rtol=1e-12)


def test_wall_contact_term():
    """One disc pressed on a floor with 1 N: f (x) (x_i - x_c) = 1 N * r e_y e_y."""
    snap = Snapshot(positions=[[0.0, 1e-3]], radii=[1e-3], masses=[1e-6], wall_particles=[0],
                    wall_forces=[[0.0, 1.0]], wall_branch=[[0.0, 1e-3]], thickness=LZ)
    box = Box((-1e-3, 0.0), (1e-3, 2e-3))
    np.testing.assert_allclose(contact_stress(snap, box), [[0, 0], [0, 1e-3 / (4e-6 * LZ)]], rtol=1e-14)


def test_filled_measure_is_the_averaging_area():
    """A box drawn wider than the material (the slab across a walled cell) averages over the
    material's area: the two discs' stress in a 4 mm x 2 mm box whose material fills 3 mm x
    2 mm is 4/3 of the box's own average; the measure must fit in the box."""
    snap = two_discs()
    box = Box((-1e-3, -1e-3), (3e-3, 1e-3))
    filled = Box((-1e-3, -1e-3), (3e-3, 1e-3), filled_measure=6e-6)
    assert filled.measure == 6e-6 and box.measure == pytest.approx(8e-6, rel=1e-15)
    np.testing.assert_allclose(contact_stress(snap, filled), contact_stress(snap, box) * 4.0 / 3.0,
                               rtol=1e-14)
    with pytest.raises(ValueError, match=r"filled_measure = 9e-06.*<= the box's measure 8e-06"):
        Box((-1e-3, -1e-3), (3e-3, 1e-3), filled_measure=9e-6)
    with pytest.raises(ValueError, match=r"filled_measure = 0.*> 0"):
        Box((-1e-3, -1e-3), (3e-3, 1e-3), filled_measure=0.0)


def test_kinetic_stress_known_velocities():
    m, u, w = 2e-6, 0.3, 0.1
    pos = [[1e-3, 1e-3], [2e-3, 1e-3], [1e-3, 2e-3], [2e-3, 2e-3], [9e-3, 9e-3]]
    vel = np.array([[u, 0], [-u, 0], [0, w], [0, -w], [5.0, 5.0]])    # the last one is outside
    box = Box((0, 0), (3e-3, 3e-3))
    V = 9e-6 * LZ
    expected = np.diag([2 * m * u**2, 2 * m * w**2]) / V
    snap = Snapshot(positions=pos, radii=np.full(5, 4e-4), masses=np.full(5, m), velocities=vel, thickness=LZ)
    np.testing.assert_allclose(kinetic_stress(snap, box), expected, rtol=1e-13)
    drift = Snapshot(positions=pos, radii=np.full(5, 4e-4), masses=np.full(5, m), velocities=vel + [1.0, -2.0],
                     thickness=LZ)
    np.testing.assert_allclose(kinetic_stress(drift, box), expected, rtol=1e-12)   # mean flow removed
    local = np.tile([1.0, -2.0], (5, 1))
    np.testing.assert_allclose(kinetic_stress(drift, box, mean_velocity=local), expected, rtol=1e-12)
    np.testing.assert_allclose(kinetic_stress(snap, box, mean_velocity=[0.0, 0.0]), expected, rtol=1e-13)


def test_principal_stresses_of_rotated_tensor():
    a = math.radians(30.0)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    s = rot @ np.diag([3000.0, 1000.0]) @ rot.T
    res = principal_stresses(s)
    np.testing.assert_allclose(res.values, [3000.0, 1000.0], rtol=1e-14)
    assert res.angle == pytest.approx(30.0, abs=1e-12)
    assert abs(res.directions[:, 0] @ [math.cos(a), math.sin(a)]) == pytest.approx(1.0, rel=1e-14)
    assert res.asymmetry == pytest.approx(0.0, abs=1e-12)


def test_region_errors():
    snap = two_discs()
    with pytest.raises(ValueError, match=r"region = .*a 2D box"):
        contact_stress(snap, Box((0, 0, 0), (1, 1, 1)))
    with pytest.raises(ValueError, match=r"upper = \(0.0, 1.0\).*> lower"):
        Box((0.0, 0.0), (0.0, 1.0))
    with pytest.raises(ValueError, match=r"region.mask = 'length 3'.*length 2"):
        contact_stress(snap, ParticleSet([True, True, False], measure=1e-6))
    with pytest.raises(ValueError, match=r"thickness = None.*> 0"):
        Snapshot(positions=[[0.0, 0.0]], radii=[1.0], masses=[1.0])
    with pytest.raises(ValueError, match=r"contacts = .*0 <= index < 2"):
        Snapshot(positions=[[0.0, 0.0], [1.0, 0.0]], radii=[1.0, 1.0], masses=[1.0, 1.0], contacts=[(0, 2)],
                 forces=[[1.0, 0.0]], thickness=1.0)
