r"""Dilatancy angle and small-strain moduli from measured deformations (docs/homogenize.md,
"Dilatancy and small-strain moduli").

Compression positive for stresses and strains (docs/physics.md section 1); angles in degrees.

**Dilatancy angle** of a plane deformation rate with principal rates
:math:`\dot\varepsilon_1 \ge \dot\varepsilon_3` (compression positive):

.. math::

    \sin\psi = -\frac{\dot\varepsilon_1 + \dot\varepsilon_3}{\dot\varepsilon_1 - \dot\varepsilon_3}
             = -\frac{\dot\varepsilon_v}{\dot\gamma},

the volumetric rate over the maximum shear rate (psi > 0: the material dilates). Two
special cases of a measurement:

* simple shear at constant length (the periodic shear cell: the horizontal plane does not
  extend), shear strain gamma and height h: :math:`\tan\psi = \mathrm{d}\ln h / \mathrm{d}\gamma`
  (:func:`simple_shear_dilatancy`);
* plane-strain compression (the biaxial box), axial strain eps_1 and volumetric strain eps_v:
  :math:`\sin\psi = -\mathrm{d}\varepsilon_v / (2\,\mathrm{d}\varepsilon_1 - \mathrm{d}\varepsilon_v)`
  (:func:`compression_dilatancy`).

**Small-strain moduli** of a plane-strain compression at constant sigma_3
(:func:`plane_strain_moduli`): the in-plane response is that of a 2-D elastic medium,
:math:`\Delta\sigma_1 = E'\Delta\varepsilon_1`, :math:`\Delta\varepsilon_3 = -\nu'\Delta\varepsilon_1`,
with the plane-strain moduli of the 3-D continuum :math:`E' = E/(1-\nu^2)`,
:math:`\nu' = \nu/(1-\nu)`; so :math:`\nu = \nu'/(1+\nu')`, :math:`E = E'(1-\nu^2)`, and
:math:`\nu' = 1 - \Delta\varepsilon_v/\Delta\varepsilon_1`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import fail, finite_array

__all__ = ["dilatancy_angle", "affine_velocity_gradient", "simple_shear_dilatancy",
           "compression_dilatancy", "PlaneStrainModuli", "plane_strain_moduli"]


def dilatancy_angle(strain_rate) -> float:
    """psi [deg] of a 2 x 2 strain-rate tensor [1/s] (compression positive; only its
    symmetric part counts): sin(psi) = -(d1 + d3) / (d1 - d3) of its principal rates
    d1 >= d3. A tensor without shear (d1 = d3) has no dilatancy angle: ValueError."""
    rate = finite_array("strain_rate", strain_rate, shape=(2, 2))
    d = np.linalg.eigvalsh(0.5 * (rate + rate.T))
    shear = d[1] - d[0]
    if not shear > 1e-12 * max(np.abs(d).max(), 1e-300):
        fail("strain_rate", f"principal rates {d[0]:.3g}, {d[1]:.3g}",
             "a tensor with distinct principal rates (shear)")
    return math.degrees(math.asin(float(np.clip(-(d[0] + d[1]) / shear, -1.0, 1.0))))


def affine_velocity_gradient(positions, velocities) -> np.ndarray:
    """The velocity gradient L_ab = d v_a / d x_b [1/s] of the affine field v = v_0 + L x that
    fits the particles' ``velocities`` [m/s] at ``positions`` [m] best (least squares,
    :func:`numpy.linalg.lstsq`); (n, 2) arrays, n >= 3 not on one line. The strain rate,
    compression positive, is -(L + L^T) / 2."""
    x = finite_array("positions", positions, ndim=2)
    v = finite_array("velocities", velocities, shape=x.shape)
    if x.shape[1] != 2 or x.shape[0] < 3:
        fail("positions", x.shape, "(n, 2) with n >= 3")
    design = np.column_stack([np.ones(len(x)), x])
    coefficients, _, rank, _ = np.linalg.lstsq(design, v, rcond=None)
    if rank < 3:
        fail("positions", "collinear", "at least three points not on one line")
    return coefficients[1:].T


def _slope(x, y) -> float:
    return float(np.polyfit(x, y, 1)[0])


def simple_shear_dilatancy(shear_strain, height) -> float:
    """psi [deg] of simple shear at constant length: tan(psi) = d ln(h) / d gamma, the slope
    of a least-squares line through ln(h) against gamma (shear strain [-], height [m], >= 2
    samples)."""
    gamma = finite_array("shear_strain", shear_strain, ndim=1)
    h = finite_array("height", height, shape=gamma.shape)
    if gamma.size < 2 or np.ptp(gamma) <= 0 or np.any(h <= 0):
        fail("shear_strain", gamma.size, ">= 2 distinct strains with positive heights")
    return math.degrees(math.atan(_slope(gamma, np.log(h))))


def compression_dilatancy(axial_strain, volumetric_strain) -> float:
    """psi [deg] of plane-strain compression: sin(psi) = -r / (2 - r), r = d eps_v / d eps_1
    the slope of a least-squares line through the volumetric against the axial strain
    (compression positive, >= 2 samples)."""
    axial = finite_array("axial_strain", axial_strain, ndim=1)
    volumetric = finite_array("volumetric_strain", volumetric_strain, shape=axial.shape)
    if axial.size < 2 or np.ptp(axial) <= 0:
        fail("axial_strain", axial.size, ">= 2 distinct strains")
    r = _slope(axial, volumetric)
    return math.degrees(math.asin(float(np.clip(-r / (2.0 - r), -1.0, 1.0))))


@dataclass(frozen=True)
class PlaneStrainModuli:
    """Moduli of a plane-strain compression: the measured plane-strain E' [Pa] and nu' [-]
    and the 3-D continuum's E [Pa] and nu [-] they correspond to (module docstring)."""

    E_plane: float
    nu_plane: float
    E: float
    nu: float


def plane_strain_moduli(axial_strain, volumetric_strain, sigma_1) -> PlaneStrainModuli:
    """E' = d sigma_1 / d eps_1 and nu' = 1 - d eps_v / d eps_1 (least-squares slopes over
    the given samples of a compression at constant sigma_3; strains [-], sigma_1 [Pa],
    compression positive), and E, nu of the continuum. ValueError when nu' lies outside
    (-0.5, 1), the range of a stable isotropic continuum (-1 < nu < 0.5), or E' <= 0."""
    axial = finite_array("axial_strain", axial_strain, ndim=1)
    volumetric = finite_array("volumetric_strain", volumetric_strain, shape=axial.shape)
    stress = finite_array("sigma_1", sigma_1, shape=axial.shape)
    if axial.size < 2 or np.ptp(axial) <= 0:
        fail("axial_strain", axial.size, ">= 2 distinct strains")
    e_plane = _slope(axial, stress)
    nu_plane = 1.0 - _slope(axial, volumetric)
    if not e_plane > 0:
        fail("sigma_1", e_plane, "rising with the axial strain (E' > 0)",
             "the small-strain slope d sigma_1 / d eps_1")
    if not -0.5 < nu_plane < 1.0:
        fail("volumetric_strain", nu_plane, "nu' = 1 - d eps_v / d eps_1 in (-0.5, 1)",
             "(-1 < nu < 0.5)")
    nu = nu_plane / (1.0 + nu_plane)
    return PlaneStrainModuli(e_plane, nu_plane, e_plane * (1.0 - nu * nu), nu)
