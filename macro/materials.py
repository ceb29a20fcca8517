r"""Plane-strain elastic-perfectly plastic Mohr-Coulomb material.

Convention (docs/physics.md section 1): compression positive for stresses and strains.
Principal stresses are sorted :math:`\sigma_1 \ge \sigma_2 \ge \sigma_3`
(:math:`\sigma_1` the major compressive stress). The yield function and the
plastic potential are

.. math::

    f = (\sigma_1 - \sigma_3) - (\sigma_1 + \sigma_3)\sin\phi - 2c\cos\phi \le 0,

    g = (\sigma_1 - \sigma_3) - (\sigma_1 + \sigma_3)\sin\psi,

which is :math:`\tau = c + \sigma\tan\phi` on the critical plane, with the apex
at :math:`\sigma_1 = \sigma_2 = \sigma_3 = -c\cot\phi` (tension). The optional
tension cut-off (Rankine) bounds the minor principal stress:
:math:`\sigma_3 \ge -\sigma_t`.

Angles are given in degrees in the API, stresses and moduli in Pa.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MohrCoulomb", "compression_strength", "davis_shear_strength"]


def _check_finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} must be a finite number")
    return value


@dataclass(frozen=True)
class MohrCoulomb:
    r"""Elastic-perfectly plastic Mohr-Coulomb parameters (validated on construction).

    Parameters
    ----------
    c : float
        Cohesion [Pa], ``c >= 0``.
    phi : float
        Angle of internal friction [deg], ``0 <= phi < 90``.
    psi : float
        Dilatancy angle [deg], ``0 <= psi <= phi`` (``psi = phi``: associated flow).
    E : float
        Young's modulus [Pa], ``E > 0``.
    nu : float
        Poisson's ratio [-], ``-1 < nu < 0.5``.
    tension_cutoff : float or None
        Tensile strength :math:`\sigma_t` [Pa] of a Rankine cut-off
        :math:`\sigma_3 \ge -\sigma_t`; ``None`` for no cut-off. Allowed range
        ``0 <= sigma_t <= c cot(phi)`` (beyond the apex it would be inactive).

    Raises
    ------
    ValueError
        Naming the parameter, its value and the allowed range.
    """

    c: float
    phi: float
    psi: float
    E: float
    nu: float
    tension_cutoff: float | None = None

    def __post_init__(self) -> None:
        c = _check_finite("c", self.c)
        phi = _check_finite("phi", self.phi)
        psi = _check_finite("psi", self.psi)
        E = _check_finite("E", self.E)
        nu = _check_finite("nu", self.nu)
        if c < 0.0:
            raise ValueError(f"cohesion c = {c!r} Pa is outside the allowed range c >= 0")
        if not 0.0 <= phi < 90.0:
            raise ValueError(f"friction angle phi = {phi!r} deg is outside the allowed range [0, 90)")
        if not 0.0 <= psi <= phi:
            raise ValueError(
                f"dilatancy angle psi = {psi!r} deg is outside the allowed range 0 <= psi <= phi = {phi!r} deg")
        if not E > 0.0:
            raise ValueError(f"Young's modulus E = {E!r} Pa is outside the allowed range E > 0")
        if not -1.0 < nu < 0.5:
            raise ValueError(f"Poisson's ratio nu = {nu!r} is outside the allowed range (-1, 0.5)")
        if c == 0.0 and phi == 0.0:
            raise ValueError("c = 0 Pa together with phi = 0 deg gives a material without shear strength; "
                             "the allowed range needs c > 0 or phi > 0")
        if self.tension_cutoff is not None:
            t = _check_finite("tension_cutoff", self.tension_cutoff)
            upper = self.apex_tension
            if not 0.0 <= t <= upper:
                raise ValueError(f"tension_cutoff = {t!r} Pa is outside the allowed range "
                                 f"0 <= sigma_t <= c cot(phi) = {upper!r} Pa")
        for name, value in (("c", c), ("phi", phi), ("psi", psi), ("E", E), ("nu", nu)):
            object.__setattr__(self, name, value)

    # --- elastic constants -------------------------------------------------
    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def bulk_modulus(self) -> float:
        """K = E / (3 (1 - 2 nu)) [Pa] (3-D bulk modulus)."""
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    @property
    def lame_lambda(self) -> float:
        """lambda = E nu / ((1 + nu)(1 - 2 nu)) [Pa]."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    def elastic_matrix(self) -> np.ndarray:
        r"""Plane-strain elastic matrix :math:`D_e` (3x3) for Voigt strain
        :math:`(\varepsilon_{xx}, \varepsilon_{yy}, \gamma_{xy})` [Pa]."""
        lam, G = self.lame_lambda, self.shear_modulus
        return np.array([[lam + 2 * G, lam, 0.0], [lam, lam + 2 * G, 0.0], [0.0, 0.0, G]])

    def principal_elastic_matrix(self) -> np.ndarray:
        r""":math:`D_p = \lambda\,\mathbf{1}\mathbf{1}^T + 2G\,I` (3x3) in principal space [Pa]."""
        return self.lame_lambda * np.ones((3, 3)) + 2.0 * self.shear_modulus * np.eye(3)

    # --- strength ----------------------------------------------------------
    @property
    def sin_phi(self) -> float:
        return math.sin(math.radians(self.phi))

    @property
    def sin_psi(self) -> float:
        return math.sin(math.radians(self.psi))

    @property
    def cos_phi(self) -> float:
        return math.cos(math.radians(self.phi))

    @property
    def apex_tension(self) -> float:
        r"""Isotropic tensile strength :math:`c\cot\phi` [Pa] (``inf`` for phi = 0)."""
        if self.phi == 0.0:
            return math.inf
        return self.c / math.tan(math.radians(self.phi))

    def davis_shear_strength(self, sigma):
        """Limit shear stress on a zero-extension plane at normal stress ``sigma`` [Pa].

        See :func:`davis_shear_strength`.
        """
        return davis_shear_strength(sigma, self.c, self.phi, self.psi)

    def compression_strength(self, sigma_3):
        r"""Plane-strain compression strength :math:`\sigma_1` [Pa] at the confining stress ``sigma_3`` [Pa].

        .. math::

            \sigma_1 = \sigma_3 K_p + 2c\sqrt{K_p},\qquad K_p = \frac{1 + \sin\phi}{1 - \sin\phi},

        the Mohr-Coulomb criterion :math:`f = 0` solved for :math:`\sigma_1` with
        :math:`\sigma_3` the minor principal stress. It is the limit of a homogeneous
        plane-strain biaxial test (smooth platens) for any :math:`\psi \le \phi`: at steady
        flow the out-of-plane plastic strain rate vanishes, so the out-of-plane stress is the
        intermediate one. ``phi = 0`` gives Tresca's :math:`\sigma_3 + 2c`.

        Parameters
        ----------
        sigma_3 : float or array_like
            Confining (minor principal) stress [Pa], compression positive.

        Returns
        -------
        float or ndarray
            Major principal stress at failure [Pa].
        """
        return compression_strength(sigma_3, self.c, self.phi)


def compression_strength(sigma_3, c, phi):
    r"""The plane-strain compression strength of :meth:`MohrCoulomb.compression_strength`,
    :math:`\sigma_1 = \sigma_3 K_p + 2c\sqrt{K_p}` [Pa], vectorised over ``sigma_3`` [Pa],
    ``c`` [Pa] and ``phi`` [deg] (no range checks: c < 0 of a replicate's fit is algebra)."""
    sine = np.sin(np.radians(np.asarray(phi, dtype=float)))
    kp = (1.0 + sine) / (1.0 - sine)
    return np.asarray(sigma_3, dtype=float) * kp + 2.0 * np.asarray(c, dtype=float) * np.sqrt(kp)


def davis_shear_strength(sigma, c: float, phi: float, psi: float):
    r"""Davis (1968) limit shear stress on a zero-extension plane (simple shear).

    .. math::

        \tau = (\sigma + c\cot\phi)\,\frac{\sin\phi\cos\psi}{1 - \sin\phi\sin\psi}

    which is :math:`c + \sigma\tan\phi` for :math:`\psi = \phi`,
    :math:`c\cos\phi + \sigma\sin\phi` for :math:`\psi = 0` and :math:`c` for
    :math:`\phi = 0` (Tresca). Written without :math:`\cot\phi` so that
    :math:`\phi = 0` is exact.

    Parameters
    ----------
    sigma : float or array_like
        Normal stress on the horizontal plane [Pa], compression positive.
    c : float
        Cohesion [Pa].
    phi, psi : float
        Friction and dilatancy angles [deg].

    Returns
    -------
    float or ndarray
        Limit shear stress [Pa].
    """
    sphi, cphi = math.sin(math.radians(phi)), math.cos(math.radians(phi))
    spsi, cpsi = math.sin(math.radians(psi)), math.cos(math.radians(psi))
    return (np.asarray(sigma, dtype=float) * sphi + c * cphi) * cpsi / (1.0 - sphi * spsi)
