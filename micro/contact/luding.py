"""Luding's elasto-plastic adhesive normal contact law as numba-compilable scalar functions.

Luding (2008), Granular Matter 10:235, "Cohesive, frictional powders: contact models for
tension", with a constant adhesion f0 applied on all branches (docs/physics.md section 3). These are the
functions the DEM kernels call; :func:`micro.contact.path.normal_force_path` is the public
reference built on them, so the DEM and the reference give the same numbers by construction.

Notation (SI): overlap ``delta`` [m] (> 0 in contact), history maximum ``delta_max`` [m],
loading stiffness ``k1`` [N/m], maximal un/reloading stiffness ``k2_hat`` [N/m], cohesive
stiffness ``kc`` [N/m], constant adhesion ``f0`` [N], plastic flow limit ``delta_max_star`` [m]
(``inf`` for the constant-k2 model)::

    k2(delta_max) = k1 + (k2_hat - k1) delta_max / delta_max_star    (delta_max < delta_max_star)
                  = k2_hat                                             (otherwise)
    delta_0       = (1 - k1 / k2) delta_max
    f_hys = k1 delta               virgin loading      (delta >= delta_max)
          = k2 (delta - delta_0)   un/reloading        (k1 delta > k2 (delta - delta_0) > -kc delta)
          = -kc delta              adhesive branch     (-kc delta >= k2 (delta - delta_0))
          = k2_hat (delta - phi_f a12)  plastic limit line (delta >= delta_max_star; elastic)
    f_n = f_hys - f0 + gamma_n d(delta)/dt

Compression (repulsion) is positive. Branch codes are small ints so that a kernel can report
which branch a contact was on when something went wrong.
"""

from __future__ import annotations

import math

import numba
import numpy as np

BRANCH_NONE = -1
BRANCH_LOADING = 0
BRANCH_RELOADING = 1
BRANCH_ADHESIVE = 2
BRANCH_LIMIT = 3
BRANCH_NAMES = {
    BRANCH_NONE: "no contact",
    BRANCH_LOADING: "virgin loading (k1)",
    BRANCH_RELOADING: "un/reloading (k2)",
    BRANCH_ADHESIVE: "adhesive limit branch (-kc delta)",
    BRANCH_LIMIT: "plastic limit line (k2_hat, delta >= delta_max_star)",
}

jit = numba.njit(cache=True, inline="always")


@jit
def plastic_flow_limit(k1, k2_hat, phi_f, a12):
    """delta_max_star = k2_hat / (k2_hat - k1) * phi_f * a12 [m].

    ``phi_f <= 0`` encodes the constant-k2 model (no plastic flow limit) and returns ``inf``;
    ``a12 = 2 a1 a2 / (a1 + a2)`` [m] is twice the reduced radius.
    """
    if phi_f <= 0.0 or k2_hat <= k1:
        return np.inf
    return k2_hat / (k2_hat - k1) * phi_f * a12


@jit
def unloading_stiffness(delta_max, k1, k2_hat, delta_max_star):
    """k2(delta_max) [N/m]: k1 + (k2_hat - k1) delta_max / delta_max_star, capped at k2_hat.

    An infinite delta_max_star is the constant-k2 model: k2 = k2_hat for every delta_max."""
    if delta_max >= delta_max_star or math.isinf(delta_max_star):
        return k2_hat
    return k1 + (k2_hat - k1) * delta_max / delta_max_star


@jit
def adhesive_reset(delta, k1, k2_hat, kc, delta_max_star):
    """The delta_max that puts the k2(delta_max) line through (delta, -kc delta) [m].

    Constant k2:  delta_max = (k2 + kc) / (k2 - k1) delta.
    k2(delta_max): if that value is >= delta_max_star it stands (k2 = k2_hat there); otherwise
    delta_max is the positive root of
    delta_max^2 - delta delta_max - (k1 + kc) delta delta_max_star / (k2_hat - k1) = 0.
    """
    constant = (k2_hat + kc) / (k2_hat - k1) * delta
    if constant >= delta_max_star or math.isinf(delta_max_star):
        return constant
    q = (k1 + kc) * delta * delta_max_star / (k2_hat - k1)
    return 0.5 * (delta + math.sqrt(delta * delta + 4.0 * q))


@jit
def hysteretic_force(delta, delta_max, k1, k2_hat, kc, delta_max_star):
    """Hysteretic part f_hys [N] for an overlap ``delta`` > 0 and stored history ``delta_max``.

    Returns ``(f_hys, new_delta_max, branch)``. The new delta_max is the updated history: the
    overlap itself on virgin loading, delta_max_star on the plastic limit line, the exact reset
    of :func:`adhesive_reset` on the adhesive branch, unchanged on un/reloading.
    """
    if delta >= delta_max_star:
        # elastic on the limit line f = k2_hat (delta - phi_f a12); delta_0 frozen at phi_f a12
        delta_0 = (1.0 - k1 / k2_hat) * delta_max_star
        return k2_hat * (delta - delta_0), delta_max_star, BRANCH_LIMIT
    if delta >= delta_max:
        return k1 * delta, delta, BRANCH_LOADING
    k2 = unloading_stiffness(delta_max, k1, k2_hat, delta_max_star)
    f_elastic = k2 * (delta - (1.0 - k1 / k2) * delta_max)
    if f_elastic > -kc * delta:
        return f_elastic, delta_max, BRANCH_RELOADING
    return -kc * delta, adhesive_reset(delta, k1, k2_hat, kc, delta_max_star), BRANCH_ADHESIVE


@jit
def branch_stiffness(branch, delta_max, k1, k2_hat, delta_max_star):
    """Stiffness [N/m] that sets the dashpot on a branch: k1 on virgin loading, k2(delta_max) on
    un/reloading, on the adhesive branch (whose slope -kc is no restoring spring) and on the limit
    line. Damping is never built from a force that includes adhesion (docs/physics.md section 5)."""
    if branch == BRANCH_LOADING:
        return k1
    return unloading_stiffness(delta_max, k1, k2_hat, delta_max_star)


@jit
def dashpot_coefficient(damping_ratio, effective_mass, stiffness):
    """gamma_n = 2 zeta sqrt(m_eff k) [kg/s] for damping ratio zeta and branch stiffness k."""
    return 2.0 * damping_ratio * math.sqrt(effective_mass * stiffness)


@jit
def kernel_normal(delta, delta_max, k1, k2_hat, kc, phi_f, a12, history):
    """The normal slot's interface (:mod:`micro.contact.normal`) for this law, ``delta`` > 0.

    Parameters are the law vector's normal entries (k1, k2_hat, kc [N/m], phi_f [-], 0 for the
    constant-k2 model) and ``a12`` [m]; ``history`` (a compile-time constant) is False when no
    delta_max is stored (plasticity off: k2 = k1 and every contact is on virgin loading).
    Returns ``(f_hys, new_delta_max, branch, k_branch, f_coulomb)``: the hysteretic force [N],
    the updated history [m], the branch code, the branch stiffness that sets the dashpot [N/m]
    and the force the Coulomb limits act on, f_hys + kc delta [N] (docs/physics.md section 5).
    """
    if history:
        star = plastic_flow_limit(k1, k2_hat, phi_f, a12)
    else:
        star = np.inf
        delta_max = 0.0
    f_hys, new_delta_max, branch = hysteretic_force(delta, delta_max, k1, k2_hat, kc, star)
    k_branch = branch_stiffness(branch, new_delta_max, k1, k2_hat, star)
    return f_hys, new_delta_max, branch, k_branch, f_hys + kc * delta


def damping_ratio_from_restitution(restitution: float) -> float:
    """zeta = -ln(e) / sqrt(pi^2 + ln(e)^2) for a linear spring-dashpot with restitution e.

    e = 1 gives zeta = 0 (no dashpot). e must lie in (0, 1] (checked by the parameter objects).
    """
    if restitution >= 1.0:
        return 0.0
    log_e = math.log(restitution)
    return -log_e / math.sqrt(math.pi**2 + log_e**2)
