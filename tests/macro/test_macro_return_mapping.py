"""Return map: admissibility, consistent tangent against finite differences in every region."""
import numpy as np
import pytest

from macro.materials import MohrCoulomb
from macro.return_mapping import (APEX, EDGE_LEFT, EDGE_RIGHT, ELASTIC, MAIN_PLANE, elastic_trial, region_name,
                                  return_map, update, yield_function)

MATERIALS = {
    "associated": MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3),
    "psi0": MohrCoulomb(10.0, 30.0, 0.0, 1e4, 0.3),
    "psi10": MohrCoulomb(10.0, 30.0, 10.0, 1e4, 0.3),
    "tresca": MohrCoulomb(10.0, 0.0, 0.0, 1e4, 0.3),
    "cohesionless": MohrCoulomb(0.0, 35.0, 10.0, 1e4, 0.3),
    "phi45_nu049": MohrCoulomb(100.0, 45.0, 15.0, 1e4, 0.49),
    "cutoff": MohrCoulomb(10.0, 30.0, 10.0, 1e4, 0.3, tension_cutoff=5.0),
}
N = 4000


def _random_case(seed=0, n=N):
    rng = np.random.default_rng(seed)
    s0 = rng.normal(0.0, 20.0, (4, n))
    s0[:3] += 20.0
    de = rng.normal(0.0, 5e-3, (3, n))
    return s0, de


@pytest.mark.parametrize("key", list(MATERIALS))
def test_stress_after_return_is_admissible(key):
    m = MATERIALS[key]
    s0, de = _random_case(1)
    r = update(m, s0, de)
    scale = np.abs(elastic_trial(m, s0, de)).max(axis=0) + m.c
    assert r.unresolved == 0
    # plastic points lie on the surface, elastic ones inside; 1e-10 relative is the region tolerance
    f = yield_function(m, r.stress)
    assert np.all(f <= 1e-10 * scale)
    plastic = r.region != ELASTIC
    assert plastic.sum() > N // 4
    assert np.all(np.abs(f[plastic]) <= 1e-9 * scale[plastic])
    assert np.all(np.isfinite(r.tangent))


def _fd_tangent(m, s0, de, h=1e-7):
    """Central differences of the stress update with respect to the Voigt strain increment."""
    base = update(m, s0, de)
    C = np.zeros((3, 3, s0.shape[1]))
    same = np.ones(s0.shape[1], bool)
    for j in range(3):
        dp, dm = de.copy(), de.copy()
        dp[j] += h
        dm[j] -= h
        rp, rm = update(m, s0, dp), update(m, s0, dm)
        C[:, j] = (rp.stress[[0, 1, 3]] - rm.stress[[0, 1, 3]]) / (2 * h)
        same &= (rp.region == base.region) & (rm.region == base.region)
    return base, C, same


REGIONS = {
    "associated": [ELASTIC, MAIN_PLANE, EDGE_RIGHT, EDGE_LEFT, APEX],
    "psi0": [MAIN_PLANE, EDGE_RIGHT, EDGE_LEFT, APEX],
    "psi10": [MAIN_PLANE, EDGE_RIGHT, EDGE_LEFT, APEX],
    "tresca": [MAIN_PLANE, EDGE_RIGHT, EDGE_LEFT],
    "cohesionless": [MAIN_PLANE, EDGE_RIGHT, EDGE_LEFT, APEX],
    "phi45_nu049": [MAIN_PLANE, EDGE_RIGHT, EDGE_LEFT],
    "cutoff": [MAIN_PLANE, EDGE_RIGHT, EDGE_LEFT, 0b1000, 0b1001, 0b11000, 0b111000],
}


@pytest.mark.parametrize("key", list(MATERIALS))
def test_tangent_equals_finite_difference_in_every_region(key):
    m = MATERIALS[key]
    s0, de = _random_case(2)
    base, C_fd, same = _fd_tangent(m, s0, de)
    # Central differences with h = 1e-7 on strains of 5e-3 and stresses of ~100 Pa: round-off
    # ~ 1e-16 * 100 / 1e-7 = 1e-7 Pa against |De| ~ 1.3e4 Pa, the truncation error is nil for the
    # piecewise-linear return and O(h^2) for the eigenvector spin term; 1e-6 relative leaves room.
    # Points whose region changes under the +-h perturbation (on a region boundary) are skipped.
    De = np.abs(m.elastic_matrix()).max()
    err = np.abs(C_fd - base.tangent).max(axis=(0, 1)) / De
    for region in REGIONS[key]:
        pts = (base.region == region) & same
        assert pts.sum() >= 10, f"too few points in region {region_name(region)}"
        assert err[pts].max() < 1e-6, region_name(region)


def test_apex_stress_and_zero_tangent():
    m = MATERIALS["associated"]
    s0 = np.zeros((4, 3))
    de = np.array([[-0.05, -0.02, -0.04], [-0.05, -0.03, -0.06], [0.0, 0.001, -0.002]])   # strong extension
    r = update(m, s0, de)
    assert np.all(r.region == APEX)
    apex = -m.apex_tension     # tension: compression-positive stress is negative
    assert np.allclose(r.stress[:3], apex, rtol=1e-13)
    assert np.allclose(r.stress[3], 0.0, atol=1e-12 * m.apex_tension)
    assert np.allclose(r.tangent, 0.0, atol=1e-9 * m.E)


def test_elastic_steps_are_untouched():
    m = MATERIALS["psi10"]
    s0 = np.array([[100.0], [120.0], [110.0], [5.0]])            # well inside (compression)
    de = np.array([[1e-5], [-2e-5], [3e-5]])
    r = update(m, s0, de)
    assert r.region[0] == ELASTIC
    assert np.array_equal(r.stress, elastic_trial(m, s0, de))
    assert np.array_equal(r.tangent[:, :, 0], m.elastic_matrix())
    assert np.all(r.plastic_strain_increment == 0) and r.plastic_shear_increment[0] == 0


def test_compression_positive_convention():
    m = MATERIALS["associated"]
    # isotropic compression never yields (no cap); isotropic tension beyond c cot(phi) goes to the apex
    iso = np.array([[1e6], [1e6], [1e6], [0.0]])
    assert return_map(m, iso).region[0] == ELASTIC
    assert return_map(m, -iso).region[0] == APEX
    # biaxial compression beyond the strength: the major stress is the compressive one and the
    # returned circle touches the Coulomb line tau = c + sigma tan(phi)
    r = return_map(m, np.array([[400.0], [50.0], [150.0], [0.0]]))
    s1, s3 = r.stress[0, 0], r.stress[1, 0]
    assert s1 > s3 > 0
    centre, radius = 0.5 * (s1 + s3), 0.5 * (s1 - s3)
    assert radius == pytest.approx(centre * m.sin_phi + m.c * m.cos_phi, rel=1e-12)


def test_shapes_are_kept():
    m = MATERIALS["psi0"]
    s0, de = _random_case(3, 24)
    r = update(m, s0.reshape(4, 6, 4), de.reshape(3, 6, 4))
    assert r.stress.shape == (4, 6, 4) and r.tangent.shape == (3, 3, 6, 4) and r.region.shape == (6, 4)
    flat = update(m, s0, de)
    assert np.array_equal(r.stress.reshape(4, -1), flat.stress)
