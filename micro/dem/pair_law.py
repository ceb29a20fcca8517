"""One contact, vector algebra around the scalar laws of :mod:`micro.contact` (2D).

Evaluation order (fixed): geometry -> normal force (Luding + adhesion, dashpot from the branch
stiffness) -> Coulomb limit -> tangential spring -> rolling spring. The caller supplies the
contact normal n (from j to i), the overlap delta [m], the relative velocity of the contact
points v_rel = v_i^c - v_j^c [m/s] (translation and rotation) and the relative rolling velocity
v_r = -a12/2 (omega_i - omega_j) t [m/s] with t = (-n_y, n_x).

``law`` holds k1, k2, kc, f0, phi_f, zeta_n, k_t, mu_s, mu_d, zeta_t, k_r, mu_r, zeta_r (SI,
see :meth:`micro.dem.scene.Scene.law_vector`; indexed by name, :class:`micro.dem.layout.Law`).
The flags ``plastic``, ``friction``, ``rolling`` are compile-time constants at every call site
(they come from ``array is not None``), so a switched-off effect leaves no code behind.

Tangential (Cundall-Strack, :mod:`micro.contact.friction`)::

    xi <- xi - (xi . n) n + v_t dt,     f_t* = -k_t xi - gamma_t v_t,
    |f_t*| <= mu_s (f_hys + kc delta): stick; else f_t = mu_d (f_hys + kc delta) f_t*/|f_t*| and
    xi = -(f_t + gamma_t v_t) / k_t.

Rolling: the same on xi_r with k_r, gamma_r, mu_r; the torque on i is -a12/2 (n x f_r).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from micro.contact.friction import coulomb_limit, sliding_scale, spring_after_slip
from micro.contact.luding import branch_stiffness, dashpot_coefficient, normal_force, \
    plastic_flow_limit
from micro.dem.layout import Law

inline = numba.njit(inline="always")


@inline
def contact_law(delta, nx, ny, rvx, rvy, vrx, vry, a12, m_eff, dmax, xix, xiy, xrx, xry, law,
                dt, plastic, friction, rolling, source_version):
    """Forces of one contact. Returns
    (f_n, f_hys, new_dmax, branch, k_branch, f_tx, f_ty, xix, xiy, f_rx, f_ry, xrx, xry)."""
    k1 = law[Law.K1]
    k2 = law[Law.K2]
    kc = law[Law.KC]
    if plastic:
        star = plastic_flow_limit(k1, k2, law[Law.PHI_F], a12)
    else:
        star = np.inf
        dmax = 0.0
    delta_rate = -(rvx * nx + rvy * ny)
    f_n, f_hys, new_dmax, branch = normal_force(delta, delta_rate, dmax, k1, k2, kc, law[Law.F0],
                                                star, law[Law.ZETA_N], m_eff)
    k_branch = branch_stiffness(branch, new_dmax, k1, k2, star)
    ftx = 0.0
    fty = 0.0
    if friction:
        k_t = law[Law.K_T]
        # project the spring on the current tangent line, then stretch it by v_t dt
        proj = xix * nx + xiy * ny
        xix -= proj * nx
        xiy -= proj * ny
        vn = rvx * nx + rvy * ny
        vtx = rvx - vn * nx
        vty = rvy - vn * ny
        xix += vtx * dt
        xiy += vty * dt
        gamma_t = (dashpot_coefficient(law[Law.ZETA_T], m_eff, k_t) if law[Law.ZETA_T] > 0.0
                   else 0.0)
        ftx = -k_t * xix - gamma_t * vtx
        fty = -k_t * xiy - gamma_t * vty
        trial = math.sqrt(ftx * ftx + fty * fty)
        scale, sliding = sliding_scale(trial, coulomb_limit(law[Law.MU_S], f_hys, kc, delta),
                                       coulomb_limit(law[Law.MU_D], f_hys, kc, delta))
        if sliding:
            ftx *= scale
            fty *= scale
            xix = spring_after_slip(ftx, vtx, k_t, gamma_t)
            xiy = spring_after_slip(fty, vty, k_t, gamma_t)
    frx = 0.0
    fry = 0.0
    if rolling:
        k_r = law[Law.K_R]
        proj = xrx * nx + xry * ny
        xrx -= proj * nx
        xry -= proj * ny
        xrx += vrx * dt
        xry += vry * dt
        gamma_r = (dashpot_coefficient(law[Law.ZETA_R], m_eff, k_r) if law[Law.ZETA_R] > 0.0
                   else 0.0)
        frx = -k_r * xrx - gamma_r * vrx
        fry = -k_r * xry - gamma_r * vry
        trial = math.sqrt(frx * frx + fry * fry)
        limit = coulomb_limit(law[Law.MU_R], f_hys, kc, delta)
        scale, sliding = sliding_scale(trial, limit, limit)
        if sliding:
            frx *= scale
            fry *= scale
            xrx = spring_after_slip(frx, vrx, k_r, gamma_r)
            xry = spring_after_slip(fry, vry, k_r, gamma_r)
    return (f_n, f_hys, new_dmax, branch, k_branch, ftx, fty, xix, xiy, frx, fry, xrx, xry)
