"""Shear band: erf fit, porosity and excess-rotation profiles, shear distortion."""
import math

import numpy as np
import pytest
from scipy.special import erfinv

from homogenize import (erf_profile, excess_rotation_profile, fit_shear_band, porosity_profile,
                        shear_distortion, velocity_profile)

D = 1e-3


@pytest.mark.parametrize("seed", [0, 1])
def test_erf_fit_recovers_centre_and_width_with_noise(seed):
    """200 samples over 40 d, band centre 20 d, width 3 d, noise 2 % of the jump. The fit's standard
    errors are then ~0.01 W (centre) and ~0.02 W (width), and were checked to be calibrated
    (z-scores over 200 seeds: std 1.0, max 3.0). Tolerance: 4 standard errors, and absolute
    bounds 0.05 W (centre) and 0.1 W (width), both about 5 standard errors."""
    U, yc, W = 0.1, 20 * D, 3 * D
    y = np.linspace(0.0, 40 * D, 200)
    rng = np.random.default_rng(seed)
    u = erf_profile(y, yc, W, U) + 0.02 * U * rng.standard_normal(y.size)
    band = fit_shear_band(y, u)
    assert abs(band.centre - yc) < 4 * band.centre_stderr
    assert abs(band.width - W) < 4 * band.width_stderr
    assert abs(band.centre - yc) < 0.05 * W
    assert abs(band.width - W) < 0.1 * W
    assert band.jump == pytest.approx(U, rel=0.02)
    assert band.centre_stderr < 0.02 * W and band.width_stderr < 0.04 * W


def test_erf_fit_decreasing_profile_and_height():
    y = np.linspace(-10 * D, 10 * D, 101)
    u = erf_profile(y, 1.5 * D, 2 * D, -0.3, 0.3)                       # exact, falling profile
    band = fit_shear_band(y, u)
    assert (band.centre, band.width, band.jump, band.offset) == pytest.approx((1.5 * D, 2 * D, -0.3, 0.3), rel=1e-7)
    assert band.height(0.9) == pytest.approx(2 * 2 * D * erfinv(0.9), rel=1e-7)
    # a layer of thickness h_f around the centre holds the fraction f of the jump
    h = band.height(0.8)
    assert (band.profile(band.centre + h / 2) - band.profile(band.centre - h / 2)) / band.jump == pytest.approx(0.8, rel=1e-7)


def test_porosity_profile_square_lattices(lattice):
    """Touching discs on a square lattice: 1 - pi/4 in any slab of height d inside the packing;
    spheres on a simple cubic lattice: 1 - pi/6 (exact slab pieces)."""
    snap = lattice("square", n=10, d=D)
    edges = np.arange(2.3, 7.4, 1.0) * D                                   # slabs not aligned with rows
    _, eps = porosity_profile(snap.positions, snap.radii, edges, cross_section=10 * D)
    np.testing.assert_allclose(eps, 1 - math.pi / 4, rtol=1e-12)
    snap3 = lattice("square", n=5, d=D, dim=3)
    _, eps3 = porosity_profile(snap3.positions, snap3.radii, np.array([1.2, 2.2, 3.2]) * D,
                               cross_section=25 * D * D, axis=2)
    np.testing.assert_allclose(eps3, 1 - math.pi / 6, rtol=1e-12)
    # total: the whole packing in one slab (edges off the disc edges, where the piece area
    # dA/dz = 2 sqrt(r^2 - z^2) has a square-root singularity that amplifies round-off in z)
    _, eps_all = porosity_profile(snap.positions, snap.radii, [-0.6 * D, 9.6 * D], cross_section=10 * D)
    assert eps_all[0] == pytest.approx(1 - 100 * math.pi * (D / 2) ** 2 / (10 * D * 10.2 * D), rel=1e-12)


def test_excess_rotation_profile_linear_shear():
    """u_x = gd y: Omega = -gd. Spins equal to half the vorticity give zero excess rotation."""
    rng = np.random.default_rng(2)
    pos = np.c_[rng.uniform(0, 20 * D, 4000), rng.uniform(0, 20 * D, 4000)]
    gd = 50.0
    vel = np.c_[gd * pos[:, 1], np.zeros(len(pos))]
    edges = np.linspace(0, 20 * D, 11)
    prof = excess_rotation_profile(pos, vel, np.full(len(pos), -gd / 2), edges)
    # binned means of a linear field are linear in the bin means of y, not the bin centres:
    # the gradient over unequal bin means deviates by the sampling scatter (~2 % here)
    np.testing.assert_allclose(prof.half_vorticity, -gd / 2, rtol=0.05)
    np.testing.assert_allclose(prof.excess, 0.0, atol=0.05 * gd / 2)
    still = excess_rotation_profile(pos, vel, np.zeros(len(pos)), edges)
    np.testing.assert_allclose(still.excess, gd / 2, rtol=0.05)
    # with an analytic band gradient: the erf profile's du/dy, exact
    y = np.linspace(0, 20 * D, 50)
    band = fit_shear_band(y, erf_profile(y, 10 * D, 3 * D, 0.2))
    prof_band = excess_rotation_profile(pos, vel, np.zeros(len(pos)), edges, band=band)
    c = prof_band.centres
    np.testing.assert_allclose(prof_band.half_vorticity,
                               -0.5 * 0.2 / (3 * D * math.sqrt(math.pi)) * np.exp(-((c - 10 * D) / (3 * D)) ** 2), rtol=1e-6)
    centres, v, counts = velocity_profile(pos, vel, edges)
    assert counts.sum() == len(pos)


def test_shear_distortion():
    assert shear_distortion(2.0 * D, 4.0 * D) == pytest.approx(0.5, rel=1e-15)
    with pytest.raises(ValueError, match=r"band_height = 0.0.*> 0"):
        shear_distortion(1.0, 0.0)
    with pytest.raises(ValueError, match=r"fraction = 1.0.*0 < fraction < 1"):
        fit_shear_band(np.linspace(0, 1, 20), erf_profile(np.linspace(0, 1, 20), 0.5, 0.1, 1.0)).height(1.0)
