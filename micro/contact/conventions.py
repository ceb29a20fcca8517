"""Contact conventions: how the dashpots, the Coulomb limit and the lever arm are computed.

The same contact law is written differently by the field's codes (docs/interop.md,
"Conventions against the peers"). :class:`Conventions` names the choices, each with the
toolkit's default first:

=================  =================================================  =========================
convention         variants                                           matches
=================  =================================================  =========================
``damping``        ``restitution``: gamma_n = 2 zeta_n sqrt(m_eff      the toolkit (Luding 2008:
                   k_branch), gamma_t = 2 zeta_t sqrt(m_eff k_t),      the dashpot follows the
                   zeta from each sub-model's restitution              branch stiffness)
                   ``k1_based``: gamma_n = 2 zeta_n sqrt(m_eff k1) on  LIGGGHTS ``model hooke``
                   every branch, gamma_t = 2 zeta_t sqrt(m_eff k1)     and ``hooke/hysteresis``
                                                                       (gamma_t = gamma_n there:
                                                                       give zeta_t = zeta_n)
                   ``per_unit_mass``: gamma_n = g_n m_eff,             LAMMPS ``gran/hooke``,
                   gamma_t = g_t m_eff (g_n, g_t [1/s] given here;     ``gran/hooke/history``
                   the sub-models' restitutions must be 1)             (gamma_n, gamma_t)
``friction_limit`` ``hysteretic``: |f_t| <= mu (f_hys + kc delta)      the toolkit, Luding 2008
                   ``total_normal``: |f_t| <= mu |f_n|, f_n with the   LAMMPS (xmu |F_n|),
                   adhesion and the dashpot                            LIGGGHTS (xmu |F_n|)
``lever_arm``      ``contact_point``: a_i = r_i - delta / 2 (torque    the toolkit, LIGGGHTS
                   and contact-point velocity)                         (cri = r_i - delta/2)
                   ``radius``: a_i = r_i                               LAMMPS ``gran/*``
=================  =================================================  =========================

The rolling dashpot is 2 zeta_r sqrt(m_eff k_r) in every damping convention, and the rolling
limit takes the same base (f_hys + kc delta, or |f_n|) as the tangential one. A wall contact
follows its wall law's conventions (the particles' when the wall has no law of its own); its
lever arm is r_i - delta / 2 or r_i, the same rule.

The conventions act in the kernel through three entries of the law vector
(:class:`micro.dem.layout.Law`: DAMPING, FRICTION_LIMIT, LEVER_ARM), read at run time like the
adhesion and damping parameters, so they add no compiled kernel variant (docs/physics.md
section 5). The numba functions below are the kernel's physics of the two choices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba

from micro.validation import ParameterError, non_negative

#: damping conventions, in the order of their codes in the law vector (``Law.DAMPING``)
DAMPING_CONVENTIONS = ("restitution", "k1_based", "per_unit_mass")
#: friction-limit conventions (``Law.FRICTION_LIMIT``: 0, 1)
FRICTION_LIMITS = ("hysteretic", "total_normal")
#: lever-arm conventions and the fraction of the overlap they take off the radius
#: (``Law.LEVER_ARM``: a_i = r_i - fraction * delta)
LEVER_ARMS = {"contact_point": 0.5, "radius": 0.0}

DAMPING_K1_BASED = 1
DAMPING_PER_UNIT_MASS = 2

jit = numba.njit(cache=True, inline="always")


@dataclass(frozen=True)
class Conventions:
    """The contact conventions (module docstring); the defaults are the toolkit's.

    Parameters
    ----------
    damping : str
        ``restitution`` (default), ``k1_based`` or ``per_unit_mass``.
    gamma_n, gamma_t : float [1/s]
        Normal and tangential dashpots per unit effective mass, ``per_unit_mass`` only (LAMMPS
        ``gran/hooke/history``'s gamma_n and gamma_t: F = -gamma m_eff v); 0 otherwise.
    friction_limit : str
        ``hysteretic`` (default) or ``total_normal``.
    lever_arm : str
        ``contact_point`` (default) or ``radius``.
    """

    damping: str = "restitution"
    gamma_n: float = 0.0
    gamma_t: float = 0.0
    friction_limit: str = "hysteretic"
    lever_arm: str = "contact_point"

    def __post_init__(self):
        for name, allowed in (("damping", DAMPING_CONVENTIONS),
                              ("friction_limit", FRICTION_LIMITS), ("lever_arm", LEVER_ARMS)):
            if getattr(self, name) not in allowed:
                raise ParameterError(name, getattr(self, name), "one of " + ", ".join(allowed))
        for name in ("gamma_n", "gamma_t"):
            value = non_negative(name, getattr(self, name))
            if value > 0.0 and self.damping != "per_unit_mass":
                raise ParameterError(name, value, "0 unless damping = 'per_unit_mass' (the "
                                     "other conventions take the dashpot from a restitution)")
            object.__setattr__(self, name, float(value))

    @classmethod
    def lammps(cls, gamma_n: float = 0.0, gamma_t: float = 0.0) -> "Conventions":
        """LAMMPS ``gran/hooke/history``: dashpots per unit mass, Coulomb limit mu |F_n|,
        lever arm r_i."""
        return cls("per_unit_mass", gamma_n, gamma_t, "total_normal", "radius")

    @classmethod
    def liggghts(cls) -> "Conventions":
        """LIGGGHTS ``model hooke`` / ``hooke/hysteresis`` with ``tangential history``:
        dashpots from k1 and the restitution, Coulomb limit mu |F_n|, lever arm r_i - delta/2."""
        return cls("k1_based", friction_limit="total_normal", lever_arm="contact_point")

    @property
    def damping_code(self) -> int:
        return DAMPING_CONVENTIONS.index(self.damping)

    @property
    def friction_limit_code(self) -> int:
        return FRICTION_LIMITS.index(self.friction_limit)

    @property
    def lever_arm_fraction(self) -> float:
        return LEVER_ARMS[self.lever_arm]

    def without_damping(self) -> "Conventions":
        """The same conventions with g_n = g_t = 0 (the scene's damping effect off)."""
        return Conventions(self.damping, 0.0, 0.0, self.friction_limit, self.lever_arm)


@jit
def dashpot(convention, coefficient, effective_mass, stiffness, k1):
    """The dashpot gamma [kg/s] of one sub-model in the damping ``convention`` (code):
    restitution: 2 zeta sqrt(m_eff k) with the sub-model's stiffness k (the normal law's
    current branch, k_t, k_r); k1_based: 2 zeta sqrt(m_eff k1); per_unit_mass:
    g m_eff. ``coefficient`` is zeta [-] or g [1/s]; masses in kg, stiffnesses in N/m."""
    if convention == DAMPING_PER_UNIT_MASS:
        return coefficient * effective_mass
    if convention == DAMPING_K1_BASED:
        return 2.0 * coefficient * math.sqrt(effective_mass * k1)
    return 2.0 * coefficient * math.sqrt(effective_mass * stiffness)


@jit
def friction_base(limit, f_coulomb, f_n):
    """The force [N] the Coulomb limit multiplies: the normal law's f_coulomb (f_hys + kc delta
    for Luding's law; ``hysteretic``, code 0) or |f_n| with adhesion and dashpot
    (``total_normal``, code 1)."""
    if limit == 1.0:
        return abs(f_n)
    return f_coulomb
