"""Tangential (Cundall-Strack) friction and rolling resistance as scalar numba functions.

Luding (2008) sections 2.3-2.4. The DEM kernels do the vector algebra per component (so the
same functions serve 2D discs and 3D spheres); these functions hold the physics:

* tangential spring xi [m] (history, projected onto the current tangent plane each step),
  trial force f_t* = -k_t xi - gamma_t v_t [N];
* Coulomb limit on the repulsive part relative to the adhesive limit:
  |f_t| <= mu_s (f_hys + kc delta) (static), sliding at mu_d (f_hys + kc delta); friction
  survives in tensile contacts (the normal law supplies the bracket, its ``f_coulomb``);
* on sliding the spring is reset to match the sliding force: xi = -(f_t + gamma_t v_t) / k_t.

Rolling resistance has the same structure on the objective rolling displacement xi_r [m] with
k_r, gamma_r and the force limit mu_r (f_hys + kc delta); the torque is a12/2 times the rolling
force, so the torque limit is mu_r (f_hys + kc delta) a12 / 2 [N m].
"""

from __future__ import annotations

import math

import numba

jit = numba.njit(cache=True, inline="always")


@jit
def coulomb_limit(mu, base):
    """Coulomb force limit mu base [N] (zero if base < 0) on the normal law's Coulomb force
    ``base`` [N] (``f_coulomb`` of :mod:`micro.contact.normal`: f_hys + kc delta for Luding's law,
    k delta for the linear law)."""
    if base <= 0.0:
        return 0.0
    return mu * base


@jit
def sliding_scale(trial_squared, static_limit, dynamic_limit):
    """Scale factor for the trial tangential force and whether the contact slides, from the
    squared trial norm |f_t*|^2 [N^2] and the limits [N] (>= 0, :func:`coulomb_limit`).

    Sticking (|f_t*|^2 <= static limit^2): scale 1, decided without a square root (most
    contacts of a dense packing stick; the root's latency was the largest single cost of the
    tangential slot in the step kernel's profile). Sliding: scale = dynamic_limit / |f_t*|, so
    the force points along the trial force with magnitude mu_d (f_hys + kc delta).
    Returns ``(scale, sliding)``.
    """
    if trial_squared <= static_limit * static_limit:
        return 1.0, False
    trial_norm = math.sqrt(trial_squared)
    if trial_norm <= 0.0:
        return 0.0, True
    return dynamic_limit / trial_norm, True


@jit
def spring_after_slip(force_component, rate_component, stiffness, dashpot):
    """Spring elongation consistent with a capped force: xi = -(f + gamma v) / k [m]."""
    return -(force_component + dashpot * rate_component) / stiffness
