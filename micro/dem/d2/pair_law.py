"""One contact, vector algebra around the scalar laws of :mod:`micro.contact` (2D).

Evaluation order (fixed), one slot after the other (:mod:`micro.contact.slots`): geometry ->
normal law (elastic part, :func:`micro.contact.normal.normal_elastic`) -> adhesion (-f0) ->
damping (the dashpot of the damping convention, :func:`micro.contact.conventions.dashpot`;
by default from the branch stiffness) -> tangential spring with Coulomb limit (on the base of
the friction-limit convention) -> rolling spring. The caller supplies the contact normal n (from j to i), the overlap delta [m], the
relative velocity of the contact points v_rel = v_i^c - v_j^c [m/s] (translation and rotation)
and the relative rolling velocity v_r = -a12/2 (omega_i - omega_j) t [m/s] with t = (-n_y, n_x).

``law`` is the law vector (:meth:`micro.dem.scene.Scene.law_vector`, indexed by
:class:`micro.dem.layout.Law`). ``normal`` is the normal slot's model id and ``history``,
``friction``, ``rolling`` whether those slots are on; all are compile-time constants at every
call site (frozen in the step kernel's closure, or ``array is not None``), so a switched-off
slot leaves no code behind. The adhesion and damping slots are one subtraction and one
multiply-add: they act through their parameters at run time (f0 = 0, zeta_n = 0 when
``none``), which keeps the number of compiled kernels down (docs/physics.md section 5).

Tangential (Cundall-Strack, :mod:`micro.contact.friction`)::

    xi <- xi - (xi . n) n + v_t dt,     f_t* = -k_t xi - gamma_t v_t,
    |f_t*| <= mu_s f_c: stick; else f_t = mu_d f_c f_t*/|f_t*| and xi = -(f_t + gamma_t v_t) / k_t,

with the normal law's Coulomb force f_c (f_hys + kc delta for Luding's law; |f_n| with the
``total_normal`` friction limit).
Rolling: the same on xi_r with k_r, gamma_r, mu_r; the torque on i is -a12/2 (n x f_r).
"""

from __future__ import annotations

import numba

from micro.contact.conventions import dashpot, friction_base
from micro.contact.friction import coulomb_limit, sliding_scale, spring_after_slip
from micro.contact.luding import dashpot_coefficient
from micro.contact.normal import normal_elastic
from micro.dem.layout import Law

inline = numba.njit(inline="always")


@inline
def contact_law(delta, nx, ny, rvx, rvy, vrx, vry, a12, m_eff, dmax, xix, xiy, xrx, xry, law,
                dt, normal, history, friction, rolling, source_version):
    """Forces of one contact. Returns
    (f_n, f_hys, new_dmax, branch, k_branch, f_tx, f_ty, xix, xiy, f_rx, f_ry, xrx, xry)."""
    f_hys, new_dmax, branch, k_branch, f_coulomb = normal_elastic(
        normal, delta, dmax, law[Law.NORMAL_0], law[Law.NORMAL_1], law[Law.NORMAL_2],
        law[Law.NORMAL_3], a12, history)
    f_n = f_hys - law[Law.F0]
    damping = law[Law.DAMPING]
    if law[Law.ZETA_N] > 0.0:
        delta_rate = -(rvx * nx + rvy * ny)
        f_n += dashpot(damping, law[Law.ZETA_N], m_eff, k_branch, law[Law.NORMAL_0]) * delta_rate
    base = friction_base(law[Law.FRICTION_LIMIT], f_coulomb, f_n)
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
        gamma_t = (dashpot(damping, law[Law.ZETA_T], m_eff, k_t, law[Law.NORMAL_0])
                   if law[Law.ZETA_T] > 0.0 else 0.0)
        ftx = -k_t * xix - gamma_t * vtx
        fty = -k_t * xiy - gamma_t * vty
        scale, sliding = sliding_scale(ftx * ftx + fty * fty,
                                       coulomb_limit(law[Law.MU_S], base),
                                       coulomb_limit(law[Law.MU_D], base))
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
        limit = coulomb_limit(law[Law.MU_R], base)
        scale, sliding = sliding_scale(frx * frx + fry * fry, limit, limit)
        if sliding:
            frx *= scale
            fry *= scale
            xrx = spring_after_slip(frx, vrx, k_r, gamma_r)
            xry = spring_after_slip(fry, vry, k_r, gamma_r)
    return (f_n, f_hys, new_dmax, branch, k_branch, ftx, fty, xix, xiy, frx, fry, xrx, xry)
