"""Validated, frozen parameter objects for the contact sub-models.

The contact model is composed LAMMPS ``pair granular``-style from separate sub-models, each with
a null variant: the normal law (:class:`LudingParameters`, always present), tangential friction
(:class:`FrictionParameters` or ``None``) and rolling resistance (:class:`RollingParameters` or
``None``), put together in :class:`ContactModel`. A combination is composed, never hand-named.
All values are SI: stiffnesses in N/m, forces in N, lengths in m.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from micro.contact.luding import damping_ratio_from_restitution
from micro.validation import ParameterError, finite, in_range, non_negative, positive

#: I / (m r^2) for a solid disc (2D) and a solid sphere (3D)
INERTIA_FACTOR = {2: 0.5, 3: 0.4}


@dataclass(frozen=True)
class LudingParameters:
    """Luding's elasto-plastic adhesive normal law with constant adhesion.

    Parameters
    ----------
    k1 : float [N/m]
        Loading (plastic) stiffness, > 0.
    k2 : float [N/m]
        Un/reloading stiffness, >= k1 (constant-k2 model). With ``phi_f`` given it is the maximal
        un/reloading stiffness k2_hat and must be > k1.
    kc : float [N/m]
        Cohesive stiffness of the adhesive limit branch -kc delta, >= 0.
    f0 : float [N]
        Constant adhesion acting while in contact (the force is f_hys - f0), >= 0.
    phi_f : float or None [-]
        Plasticity depth: the plastic flow limit is delta_max_star = k2/(k2 - k1) phi_f a12.
        ``None`` gives the constant-k2 model of the original Jenike simulations. 0 < phi_f <= 1.
    restitution : float [-]
        Normal restitution coefficient e of the linear dashpot, 0 < e <= 1 (1: no dashpot). The
        dashpot gamma_n = 2 zeta sqrt(m_eff k_branch), zeta = -ln e / sqrt(pi^2 + ln^2 e), is
        built from the stiffness of the current branch, never from the adhesive force.
    stiffness_scale : float [-]
        The factor s by which :meth:`scaled` multiplied the stiffnesses of the physical law
        (1 for physical parameters). phi_f is then the physical plasticity depth divided by s, so
        the allowed range applies to phi_f * s: 0 < phi_f s <= 1.
    """

    k1: float
    k2: float
    kc: float
    f0: float = 0.0
    phi_f: float | None = None
    restitution: float = 1.0
    stiffness_scale: float = 1.0

    def __post_init__(self):
        k1 = positive("k1", self.k1)
        scale = positive("stiffness_scale", self.stiffness_scale)
        k2 = finite("k2", self.k2)
        if self.phi_f is not None:
            if not k2 > k1:
                raise ParameterError("k2", self.k2,
                                     f"> k1 = {k1:g} when phi_f is given (k2 is then k2_hat)")
            if scale == 1.0:
                in_range("phi_f", self.phi_f, 0.0, 1.0, low_open=True)
            elif not 0.0 < finite("phi_f", self.phi_f) * scale <= 1.0:
                raise ParameterError("phi_f", self.phi_f,
                                     f"in (0, {1.0 / scale:g}] (physical phi_f = phi_f * "
                                     f"stiffness_scale = phi_f * {scale:g} in (0, 1])")
        elif not k2 >= k1:
            raise ParameterError("k2", self.k2, f">= k1 = {k1:g}")
        non_negative("kc", self.kc)
        non_negative("f0", self.f0)
        in_range("restitution", self.restitution, 0.0, 1.0, low_open=True)
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if value is not None:
                object.__setattr__(self, field.name, float(value))

    # ---- derived quantities -------------------------------------------------------------
    @property
    def k2_hat(self) -> float:
        """Maximal un/reloading stiffness [N/m] (equals k2)."""
        return self.k2

    @property
    def plastic(self) -> bool:
        """True when un/reloading is stiffer than loading (k2 > k1): plastic flattening."""
        return self.k2 > self.k1

    @property
    def adhesive(self) -> bool:
        """True when the contact attracts (f0 > 0 or kc > 0)."""
        return self.f0 > 0.0 or self.kc > 0.0

    @property
    def damping_ratio(self) -> float:
        """zeta from the restitution coefficient [-]."""
        return damping_ratio_from_restitution(self.restitution)

    @property
    def kappa(self) -> float:
        """Tomas' elastic-plastic consolidation coefficient kc (k2 - k1) / (k1 (k2 + kc)) [-].

        Slope of the pull-off force against preload for the constant-k2 law (below the plastic
        flow limit when phi_f is given it holds at vanishing preload only)."""
        if self.kc == 0.0:
            return 0.0
        return self.kc * (self.k2 - self.k1) / (self.k1 * (self.k2 + self.kc))

    def phi_f_code(self) -> float:
        """phi_f as the kernels take it: 0 for the constant-k2 model."""
        return 0.0 if self.phi_f is None else self.phi_f

    def plastic_flow_limit(self, a12: float) -> float:
        """delta_max_star = k2/(k2 - k1) phi_f a12 [m]; inf for the constant-k2 model."""
        if self.phi_f is None:
            return math.inf
        return self.k2 / (self.k2 - self.k1) * self.phi_f * positive("a12", a12)

    @property
    def stiffest(self) -> float:
        """Largest stiffness of any branch [N/m] (for the time step)."""
        return max(self.k1, self.k2, self.kc)

    def scaled(self, factor: float) -> "LudingParameters":
        """All stiffnesses times ``factor`` and phi_f divided by it (docs/physics.md section 7).

        kappa and f0 are unchanged, so the pull-off force against preload is preserved exactly;
        only overlaps change, by 1/factor, and the plastic flow limit stays at the same force.
        """
        factor = positive("factor", factor)
        return dataclasses.replace(
            self, k1=self.k1 * factor, k2=self.k2 * factor, kc=self.kc * factor,
            phi_f=None if self.phi_f is None else self.phi_f / factor,
            stiffness_scale=self.stiffness_scale * factor)


@dataclass(frozen=True)
class FrictionParameters:
    """Cundall-Strack tangential spring with Coulomb limit.

    Parameters
    ----------
    mu_s : float [-]
        Static friction coefficient, >= 0: stick while |f_t| <= mu_s (f_hys + kc delta).
    k_t : float [N/m]
        Tangential spring stiffness, > 0.
    mu_d : float or None [-]
        Dynamic (sliding) coefficient, 0 <= mu_d <= mu_s; defaults to mu_s.
    restitution : float [-]
        Tangential restitution (dashpot gamma_t = 2 zeta sqrt(m_eff k_t)), 0 < e <= 1.
    """

    mu_s: float
    k_t: float
    mu_d: float | None = None
    restitution: float = 1.0

    def __post_init__(self):
        mu_s = non_negative("mu_s", self.mu_s)
        positive("k_t", self.k_t)
        if self.mu_d is None:
            object.__setattr__(self, "mu_d", mu_s)
        else:
            in_range("mu_d", self.mu_d, 0.0, mu_s)
        in_range("restitution", self.restitution, 0.0, 1.0, low_open=True)
        for name in ("mu_s", "k_t", "mu_d", "restitution"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def damping_ratio(self) -> float:
        return damping_ratio_from_restitution(self.restitution)

    def scaled(self, factor: float) -> "FrictionParameters":
        return dataclasses.replace(self, k_t=self.k_t * positive("factor", factor))


@dataclass(frozen=True)
class RollingParameters:
    """Rolling resistance: spring k_r on the objective rolling displacement, limit mu_r.

    Parameters
    ----------
    mu_r : float [-]
        Rolling friction coefficient, >= 0: |f_r| <= mu_r (f_hys + kc delta), torque a12/2 f_r.
    k_r : float [N/m]
        Rolling spring stiffness, > 0.
    restitution : float [-]
        Rolling restitution (dashpot gamma_r = 2 zeta sqrt(m_eff k_r)), 0 < e <= 1.
    """

    mu_r: float
    k_r: float
    restitution: float = 1.0

    def __post_init__(self):
        non_negative("mu_r", self.mu_r)
        positive("k_r", self.k_r)
        in_range("restitution", self.restitution, 0.0, 1.0, low_open=True)
        for name in ("mu_r", "k_r", "restitution"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def damping_ratio(self) -> float:
        return damping_ratio_from_restitution(self.restitution)

    def scaled(self, factor: float) -> "RollingParameters":
        return dataclasses.replace(self, k_r=self.k_r * positive("factor", factor))


@dataclass(frozen=True)
class ContactModel:
    """A contact model composed of a normal law and optional friction and rolling sub-models.

    ``friction=None`` / ``rolling=None`` are the null variants: no tangential or rolling history,
    no work in the kernel.
    """

    normal: LudingParameters
    friction: FrictionParameters | None = None
    rolling: RollingParameters | None = None

    def __post_init__(self):
        if not isinstance(self.normal, LudingParameters):
            raise ParameterError("normal", self.normal, "a LudingParameters instance")
        if self.friction is not None and not isinstance(self.friction, FrictionParameters):
            raise ParameterError("friction", self.friction, "a FrictionParameters instance or None")
        if self.rolling is not None and not isinstance(self.rolling, RollingParameters):
            raise ParameterError("rolling", self.rolling, "a RollingParameters instance or None")

    @property
    def key(self) -> str:
        """Derived name of the composition, e.g. ``luding+coulomb+rolling``."""
        parts = ["luding"]
        if self.friction is not None:
            parts.append("coulomb")
        if self.rolling is not None:
            parts.append("rolling")
        return "+".join(parts)

    def stiffest(self, dimension: int = 2, rotation: bool = True) -> float:
        """Largest effective stiffness of any active branch [N/m] for the time-step rule.

        A tangential (rolling) spring acting on a rotating particle oscillates against a reduced
        mass m_eff / (1 + 1/(I/(m r^2))) (a third of m_eff for solid discs), which counts here as
        a stiffness k_t (1 + m r^2 / I).
        """
        if dimension not in INERTIA_FACTOR:
            raise ParameterError("dimension", dimension, "2 or 3")
        rotation_factor = 1.0 + 1.0 / INERTIA_FACTOR[dimension] if rotation else 1.0
        candidates = [self.normal.stiffest]
        if self.friction is not None:
            candidates.append(self.friction.k_t * rotation_factor)
        if self.rolling is not None and rotation:
            candidates.append(self.rolling.k_r * rotation_factor)
        return max(candidates)

    def scaled(self, factor: float) -> "ContactModel":
        """Every stiffness times ``factor`` (phi_f divided by it); see LudingParameters.scaled."""
        return ContactModel(
            normal=self.normal.scaled(factor),
            friction=None if self.friction is None else self.friction.scaled(factor),
            rolling=None if self.rolling is None else self.rolling.scaled(factor))
