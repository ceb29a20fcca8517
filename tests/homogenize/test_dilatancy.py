"""Dilatancy angle and plane-strain moduli against closed forms on synthetic affine
deformations (homogenize.dilatancy)."""

import math

import numpy as np
import pytest

from homogenize.dilatancy import (affine_velocity_gradient, compression_dilatancy,
                                  dilatancy_angle, plane_strain_moduli,
                                  simple_shear_dilatancy)


def particles(n=200, seed=0):
    return np.random.default_rng(seed).uniform(-1e-5, 1e-5, (n, 2))


@pytest.mark.parametrize("psi", [0.0, 7.5, 20.0, -5.0])
def test_psi_of_a_synthetic_dilating_simple_shear(psi):
    """v_x = gamma_dot y, v_y = gamma_dot tan(psi) y: the height grows at tan(psi) per unit
    shear strain (compression positive: the volumetric rate is negative)."""
    gamma_dot = 300.0
    gradient = np.array([[0.0, gamma_dot], [0.0, gamma_dot * math.tan(math.radians(psi))]])
    x = particles()
    v = 1e-3 + x @ gradient.T                       # a drift does not matter
    fitted = affine_velocity_gradient(x, v)
    np.testing.assert_allclose(fitted, gradient, rtol=0, atol=1e-9 * gamma_dot)
    assert dilatancy_angle(-0.5 * (fitted + fitted.T)) == pytest.approx(psi, abs=1e-9)
    # the same deformation integrated: h(gamma) = h0 exp(tan(psi) gamma)
    gamma = np.linspace(0.0, 0.1, 11)
    height = 1e-4 * np.exp(math.tan(math.radians(psi)) * gamma)
    assert simple_shear_dilatancy(gamma, height) == pytest.approx(psi, abs=1e-9)


@pytest.mark.parametrize("psi", [0.0, 12.0, 30.0])
def test_psi_of_a_synthetic_plane_strain_compression(psi):
    """Principal rates d1 (axial, compression) and d3 with sin(psi) = -(d1 + d3)/(d1 - d3):
    d3 = -d1 (1 + s) / (1 - s); rotated by 30 deg the tensor gives the same psi."""
    s = math.sin(math.radians(psi))
    d1 = 1.0
    d3 = -d1 * (1 + s) / (1 - s)
    c, n = math.cos(math.radians(30)), math.sin(math.radians(30))
    rotation = np.array([[c, -n], [n, c]])
    rate = rotation @ np.diag([d3, d1]) @ rotation.T
    assert dilatancy_angle(rate) == pytest.approx(psi, abs=1e-9)
    axial = np.linspace(0.0, 0.01, 6)
    assert compression_dilatancy(axial, axial * (d1 + d3) / d1) == pytest.approx(psi, abs=1e-9)


def test_moduli_of_a_synthetic_elastic_compression():
    """A plane-strain elastic continuum (E, nu) at constant sigma_3: d sigma_1 = E' d eps_1,
    d eps_3 = -nu' d eps_1 (E' = E / (1 - nu^2), nu' = nu / (1 - nu)); E and nu come back."""
    E, nu = 2.0e7, 0.27
    e_plane, nu_plane = E / (1 - nu * nu), nu / (1 - nu)
    axial = np.linspace(0.0, 2e-4, 9)
    moduli = plane_strain_moduli(axial, axial * (1 - nu_plane), 3e3 + e_plane * axial)
    assert moduli.E == pytest.approx(E, rel=1e-9)
    assert moduli.nu == pytest.approx(nu, rel=1e-9)
    assert moduli.E_plane == pytest.approx(e_plane, rel=1e-9)


def test_bad_deformations_name_the_input():
    with pytest.raises(ValueError, match="strain_rate"):
        dilatancy_angle(np.eye(2))                   # isotropic: no shear, no psi
    with pytest.raises(ValueError, match="positions"):
        affine_velocity_gradient(np.zeros((5, 2)), np.zeros((5, 2)))
    axial = np.linspace(0.0, 1e-4, 5)
    with pytest.raises(ValueError, match="volumetric_strain"):
        plane_strain_moduli(axial, 3.0 * axial, 1e7 * axial)     # nu' = -2: no continuum
    with pytest.raises(ValueError, match="sigma_1"):
        plane_strain_moduli(axial, 0.5 * axial, -1e7 * axial)
