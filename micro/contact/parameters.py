"""Validated, frozen parameter objects for the contact sub-models.

The contact model is composed LAMMPS ``pair granular``-style from separate sub-models, each with
a null variant: the normal law (:class:`LudingParameters` or :class:`HookeParameters`, always
present, each carrying its constant adhesion f0 and its normal restitution), tangential friction
(:class:`FrictionParameters` or ``None``) and rolling resistance (:class:`RollingParameters` or
``None``), put together in :class:`ContactModel`. A combination is composed, never hand-named.
The kernels see it as five slots (normal, damping, adhesion, tangential, rolling;
:mod:`micro.contact.slots`). All values are SI: stiffnesses in N/m, forces in N, lengths in m.

Every normal law has the interface of :class:`NormalLaw`; the registry of laws is
:data:`micro.contact.normal.NORMAL_LAWS`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from micro.contact.conventions import Conventions
from micro.contact.luding import damping_ratio_from_restitution
from micro.validation import ParameterError, finite, in_range, non_negative, positive

#: I / (m r^2) for a solid disc (2D) and a solid sphere (3D)
INERTIA_FACTOR = {2: 0.5, 3: 0.4}


class NormalLaw(Protocol):
    """What every normal law offers (SI). ``model``: its name in the registry; ``has_history``:
    whether it can store delta_max (then only while plasticity is on)."""

    model: ClassVar[str]
    has_history: ClassVar[bool]
    f0: float
    restitution: float
    stiffness_scale: float

    @property
    def k1(self) -> float: ...            # loading stiffness [N/m] (scaling, k_t = 2/7 k1)
    @property
    def elastic_stiffness(self) -> float: ...   # un/reloading stiffness [N/m]
    @property
    def stiffest(self) -> float: ...      # largest branch stiffness [N/m] (time step)
    @property
    def plastic(self) -> bool: ...
    @property
    def adhesive(self) -> bool: ...
    @property
    def kappa(self) -> float: ...         # slope of pull-off against preload [-]
    @property
    def damping_ratio(self) -> float: ...

    def kernel_parameters(self) -> tuple[float, float, float, float]: ...
    def with_effects(self, *, adhesion: bool, plasticity: bool, damping: bool): ...
    def pull_off_force(self, preload, a12=None): ...
    def scaled(self, factor: float): ...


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
        built from the stiffness of the current branch, never from the adhesive force. At the
        default dt = t_c / 50 a collision gives e about 0.9 % low at e = 0.5 (1.5 % at 0.3;
        docs/physics.md section 6).
    stiffness_scale : float [-]
        The factor s by which :meth:`scaled` multiplied the stiffnesses of the physical law
        (1 for physical parameters). phi_f is then the physical plasticity depth divided by s, so
        the allowed range applies to phi_f * s: 0 < phi_f s <= 1.
    """

    model: ClassVar[str] = "luding"
    has_history: ClassVar[bool] = True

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
    def elastic_stiffness(self) -> float:
        """Un/reloading stiffness k2 [N/m] (k2 >= k1 by construction)."""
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

    def kernel_parameters(self) -> tuple[float, float, float, float]:
        """(k1, k2, kc, phi_f) as the normal slot takes them (phi_f = 0: constant k2)."""
        return self.k1, self.k2, self.kc, self.phi_f_code()

    def with_effects(self, *, adhesion: bool, plasticity: bool,
                     damping: bool) -> "LudingParameters":
        """The law as a kernel with these effects sees it: adhesion off sets f0 = kc = 0,
        plasticity off k2 = k1 (phi_f = None), damping off the restitution to 1; the other
        fields, ``stiffness_scale`` included, are kept."""
        return dataclasses.replace(
            self, k2=self.k2 if plasticity else self.k1,
            kc=self.kc if adhesion else 0.0, f0=self.f0 if adhesion else 0.0,
            phi_f=self.phi_f if (plasticity and self.plastic) else None,
            restitution=self.restitution if damping else 1.0)

    def pull_off_force(self, preload, a12=None):
        """|f_min| [N] after loading to ``preload`` [N] (:func:`micro.contact.closed_form.
        pull_off_force`, docs/physics.md section 4)."""
        from micro.contact.closed_form import pull_off_force
        return pull_off_force(self, preload, a12)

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
class HookeParameters:
    """The linear normal law f_hys = k delta with constant (DMT-like) adhesion f0 [N]:
    f_n = k delta - f0 + gamma_n d(delta)/dt, no history (docs/physics.md section 3).

    Parameters
    ----------
    k : float [N/m]
        Spring stiffness, > 0.
    f0 : float [N]
        Constant adhesion while in contact, >= 0; the pull-off force at every preload.
    restitution : float [-]
        Normal restitution of the dashpot gamma_n = 2 zeta sqrt(m_eff k), 0 < e <= 1 (at the
        default dt = t_c / 50 a collision gives e about 0.9 % low at e = 0.5; docs/physics.md
        section 6).
    stiffness_scale : float [-]
        The factor :meth:`scaled` multiplied k by (1 for the physical law).
    """

    model: ClassVar[str] = "hooke"
    has_history: ClassVar[bool] = False

    k: float
    f0: float = 0.0
    restitution: float = 1.0
    stiffness_scale: float = 1.0

    def __post_init__(self):
        positive("k", self.k)
        non_negative("f0", self.f0)
        in_range("restitution", self.restitution, 0.0, 1.0, low_open=True)
        positive("stiffness_scale", self.stiffness_scale)
        for field in dataclasses.fields(self):
            object.__setattr__(self, field.name, float(getattr(self, field.name)))

    @property
    def k1(self) -> float:
        """The loading stiffness k [N/m] (the interface every normal law has)."""
        return self.k

    @property
    def elastic_stiffness(self) -> float:
        return self.k

    @property
    def stiffest(self) -> float:
        return self.k

    plastic: ClassVar[bool] = False

    @property
    def adhesive(self) -> bool:
        return self.f0 > 0.0

    kappa: ClassVar[float] = 0.0

    @property
    def damping_ratio(self) -> float:
        return damping_ratio_from_restitution(self.restitution)

    def kernel_parameters(self) -> tuple[float, float, float, float]:
        """(k, 0, 0, 0) as the normal slot takes them."""
        return self.k, 0.0, 0.0, 0.0

    def with_effects(self, *, adhesion: bool, plasticity: bool,
                     damping: bool) -> "HookeParameters":
        """Adhesion off sets f0 = 0, damping off the restitution to 1; plasticity has nothing
        to switch."""
        return dataclasses.replace(self, f0=self.f0 if adhesion else 0.0,
                                   restitution=self.restitution if damping else 1.0)

    def pull_off_force(self, preload, a12=None):
        """|f_min| = f0 [N] at every preload F_N >= 0 [N] (scalar or array, as ``preload``)."""
        from micro.contact.closed_form import non_negative_preload
        load = non_negative_preload(preload)
        out = np.full(load.shape, self.f0)
        return float(out) if out.ndim == 0 else out

    def scaled(self, factor: float) -> "HookeParameters":
        """k times ``factor``; f0 and so the pull-off force unchanged (docs/physics.md
        section 7)."""
        factor = positive("factor", factor)
        return dataclasses.replace(self, k=self.k * factor,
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
        Tangential restitution (dashpot gamma_t = 2 zeta sqrt(m_eff k_t)), 0 < e <= 1 (the
        time step's first-order error on it: docs/physics.md section 6).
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
    no work in the kernel. ``conventions``: how the dashpots, the Coulomb limit and the lever
    arm are computed (:class:`micro.contact.conventions.Conventions`; default the toolkit's,
    ``Conventions.lammps(...)`` / ``.liggghts()`` the peers'). With ``per_unit_mass`` damping
    the dashpots come from its gamma_n, gamma_t, so the normal law's and the friction's
    restitutions must be 1.
    """

    normal: NormalLaw
    friction: FrictionParameters | None = None
    rolling: RollingParameters | None = None
    conventions: Conventions = Conventions()

    def __post_init__(self):
        from micro.contact.normal import NORMAL_LAWS
        if not isinstance(self.normal, tuple(NORMAL_LAWS.values())):
            names = ", ".join(cls.__name__ for cls in NORMAL_LAWS.values())
            raise ParameterError("normal", self.normal, f"an instance of one of {names}")
        if self.friction is not None and not isinstance(self.friction, FrictionParameters):
            raise ParameterError("friction", self.friction, "a FrictionParameters instance or None")
        if self.rolling is not None and not isinstance(self.rolling, RollingParameters):
            raise ParameterError("rolling", self.rolling, "a RollingParameters instance or None")
        if not isinstance(self.conventions, Conventions):
            raise ParameterError("conventions", self.conventions, "a Conventions instance")
        if self.conventions.damping == "per_unit_mass":
            for name, sub in (("normal", self.normal), ("friction", self.friction)):
                if sub is not None and sub.restitution != 1.0:
                    raise ParameterError(f"{name}.restitution", sub.restitution,
                                         "1 with per_unit_mass damping (the dashpot is "
                                         "conventions.gamma_n / gamma_t)")

    @property
    def key(self) -> str:
        """Derived name of the composition, e.g. ``luding+coulomb+rolling``."""
        parts = [self.normal.model]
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
        """Every stiffness times ``factor`` (phi_f divided by it); see LudingParameters.scaled.
        Dashpots per unit mass scale with sqrt(factor), so every damping ratio is kept."""
        conventions = self.conventions
        if conventions.damping == "per_unit_mass":
            # g m_eff = 2 zeta sqrt(m_eff k): the same damping ratio at k * factor
            root = math.sqrt(positive("factor", factor))
            conventions = dataclasses.replace(conventions, gamma_n=conventions.gamma_n * root,
                                              gamma_t=conventions.gamma_t * root)
        return ContactModel(
            normal=self.normal.scaled(factor),
            friction=None if self.friction is None else self.friction.scaled(factor),
            rolling=None if self.rolling is None else self.rolling.scaled(factor),
            conventions=conventions)
