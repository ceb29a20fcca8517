"""The DEM scene: a frozen, validated description of one run (SI units throughout).

A :class:`Scene` names the particles, the contact model, the effects switched on, the box and
its boundaries (periodic axes, optional Lees-Edwards shear), the walls and the time step. It
validates itself on construction (:class:`micro.validation.ParameterError` names the offending
parameter, its value and the allowed range) and can audit its own effects
(:meth:`Scene.audit`).

Conventions (docs/physics.md sections 1 and 2): 2D discs of out-of-plane thickness ``thickness`` (L_z, default
the mean diameter), mass m_i = rho_i pi r_i^2 L_z (one density for all or one per particle),
moment of inertia I = m r^2 / 2; positions have shape (n, dim) so that 3D spheres use the same
layout (only dim = 2 kernels exist so far). Compression is positive; the contact normal n points
from j to i. :class:`ParticleGroup` makes particles kinematic: frozen (at rest) or driven (a
prescribed constant velocity and spin), e.g. the glued discs of a rough wall.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from micro.contact import groups
from micro.contact.conventions import Conventions
from micro.contact.normal import normal_law
from micro.contact.parameters import ContactModel, FrictionParameters, RollingParameters
from micro.contact.slots import Slots
from micro.contact.timestep import DEFAULT_STEPS_PER_CONTACT, check_time_step, critical_time_step
from micro.dem import mixing
from micro.dem.layout import LAW_SIZE, Law
from micro.validation import (ParameterError, finite, finite_array, in_range, non_negative,
                              positive)

TIO2_DENSITY = 4000.0  # kg/m^3
DEFAULT_DIAMETER = 3e-6  # m
DEFAULT_SPREAD = 0.5e-6  # m
#: two discs whose centres are closer than this fraction of the smaller radius coincide: their
#: contact has no normal (the kernel divides by the distance), so a Scene refuses them
COINCIDENT_FRACTION = 1e-6
#: relative overlap delta / (r_i + r_j) above which :meth:`Scene.audit` warns. Quasi-static DEM
#: wants overlaps of about 1 % of d (kappa_s ~ 1e2 - 1e3); beyond 10 % the linear contact law
#: (a small-strain law) and the Verlet skin (0.1 d) no longer describe the contact
DEEP_OVERLAP = 0.1


class AuditWarning(UserWarning):
    """An effect that is off but would matter, or on but negligible; or a packing that
    overlaps too deeply for the contact law."""


def _close_pairs(position: np.ndarray, box: "Box", reach: float):
    """Pairs i < j whose centres are at most ``reach`` [m] apart (minimum image on the periodic
    axes of ``box``, no Lees-Edwards offset) and their centre distances [m], sorted by (i, j).

    A k-d tree (O(N log N)); a periodic axis is a torus of the box length, a bounded axis a
    torus long enough (span + 2 reach) that no pair meets across it."""
    from scipy.spatial import cKDTree
    x = np.array(position, dtype=float)
    size = np.empty(2)
    for axis in range(2):
        if box.periodic[axis]:
            size[axis] = box.length[axis]
            x[:, axis] = np.mod(x[:, axis] - box.lower[axis], size[axis])
            x[x[:, axis] >= size[axis], axis] = 0.0     # mod of a tiny negative gives L
        else:
            x[:, axis] -= x[:, axis].min()
            size[axis] = (float(x[:, axis].max()) + 2.0 * reach) * (1.0 + 1e-9)
    pairs = cKDTree(x, boxsize=size).query_pairs(reach, output_type="ndarray")
    i, j = np.sort(pairs.reshape(-1, 2), axis=1).T
    order = np.lexsort((j, i))
    i, j = i[order], j[order]
    sep = x[i] - x[j]
    for axis in range(2):
        if box.periodic[axis]:
            sep[:, axis] -= size[axis] * np.round(sep[:, axis] / size[axis])
    return i, j, np.hypot(sep[:, 0], sep[:, 1])


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Effects:
    """Which physical effects the kernels compute. A switched-off effect costs nothing.

    gravity    : body force m g (off: no gravity term)
    adhesion   : f0 and kc of the normal law (off: f0 = kc = 0 in the kernel)
    plasticity : k2 > k1 hysteresis (off: k2 = k1, no delta_max history array)
    friction   : Cundall-Strack tangential spring (off: no tangential history array)
    rolling    : rolling resistance (off: no rolling history array); needs rotation
    rotation   : angular velocity and torque integration (off: no angular arrays)
    damping    : normal/tangential/rolling dashpots (off: no dashpot, restitution 1)
    """

    gravity: bool = False
    adhesion: bool = True
    plasticity: bool = True
    friction: bool = True
    rolling: bool = False
    rotation: bool = True
    damping: bool = True

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (bool, np.bool_)):
                raise ParameterError(f.name, value, "True or False")
            object.__setattr__(self, f.name, bool(value))
        if self.rolling and not self.rotation:
            raise ParameterError("rolling", True, "False when rotation is off (rolling resistance "
                                 "acts on angular velocities)")

    @property
    def key(self) -> str:
        on = [f.name for f in dataclasses.fields(self) if getattr(self, f.name)]
        return "+".join(on) if on else "none"

    @classmethod
    def all_off(cls) -> "Effects":
        return cls(False, False, False, False, False, False, False)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SizeDistribution:
    """Particle diameters [m].

    ``kind="uniform"`` (default): uniform on [mean - spread, mean + spread], i.e. 3 +- 0.5 um.
    ``kind="normal"``: normal with standard deviation ``spread`` truncated at +- 2 spread
    (resampled, not clipped).
    """

    mean: float = DEFAULT_DIAMETER
    spread: float = DEFAULT_SPREAD
    kind: str = "uniform"

    def __post_init__(self):
        mean = positive("mean", self.mean)
        spread = non_negative("spread", self.spread)
        if self.kind not in ("uniform", "normal"):
            raise ParameterError("kind", self.kind, "'uniform' or 'normal'")
        limit = spread if self.kind == "uniform" else 2.0 * spread
        if limit >= mean:
            raise ParameterError("spread", spread, f"small enough that all diameters are > 0 "
                                 f"(< {mean / (1 if self.kind == 'uniform' else 2):g} m)")

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` diameters [m]."""
        if self.kind == "uniform":
            return rng.uniform(self.mean - self.spread, self.mean + self.spread, n)
        out = rng.normal(self.mean, self.spread, n)
        bad = np.abs(out - self.mean) > 2.0 * self.spread
        while bad.any():
            out[bad] = rng.normal(self.mean, self.spread, int(bad.sum()))
            bad = np.abs(out - self.mean) > 2.0 * self.spread
        return out


def _density(value, n: int):
    """``value`` as a density [kg/m^3]: a float > 0, or a read-only float array of n values
    > 0 (one per particle); ParameterError naming ``density`` (or ``density[i]``) otherwise."""
    try:
        rho = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("density", value, "a density > 0 [kg/m^3] or an array of n = "
                             f"{n} of them") from None
    if rho.ndim == 0:
        return positive("density", float(rho))
    if rho.ndim != 1 or rho.shape[0] != n:
        raise ParameterError("density", f"array of shape {rho.shape}",
                             f"a float or an array of length n = {n} (one per particle)")
    rho = np.array(finite_array("density", rho, ndim=1), dtype=float)
    if (rho <= 0).any():
        index = int(np.flatnonzero(rho <= 0)[0])
        raise ParameterError(f"density[{index}]", float(rho[index]), "> 0 [kg/m^3]")
    rho.setflags(write=False)
    return rho


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Particles:
    """Discs: positions (n, dim) [m], radii (n,) [m], density [kg/m^3], thickness L_z [m].

    ``density`` is one value rho for all discs (a float) or one per disc rho_i (an array of
    length n, kept read-only; e.g. tracer discs of another material, or a LAMMPS data file with
    several densities). ``thickness=None`` takes the mean diameter. Mass m_i = rho_i pi r_i^2
    L_z [kg]; moment of inertia I_i = m_i r_i^2 / 2 [kg m^2] (solid disc). Velocities [m/s]
    and angular velocities [rad/s] default to zero. ``types``: one integer type >= 0 per disc
    (kept read-only), which picks its contact law (:class:`Scene`, ``type_contacts``); None
    (default): every disc is of type 0.
    """

    position: np.ndarray
    radius: np.ndarray
    density: float | np.ndarray = TIO2_DENSITY
    thickness: float | None = None
    velocity: np.ndarray | None = None
    angular_velocity: np.ndarray | None = None
    types: np.ndarray | None = None

    def __post_init__(self):
        pos = finite_array("position", self.position, ndim=2, min_length=1)
        if pos.shape[1] != 2:
            raise ParameterError("position", f"array of shape {pos.shape}",
                                 "of shape (n, 2) (only 2D discs have kernels so far)")
        rad = finite_array("radius", self.radius, ndim=1)
        if rad.shape[0] != pos.shape[0]:
            raise ParameterError("radius", f"array of length {rad.shape[0]}",
                                 f"of length n = {pos.shape[0]} (one per position)")
        if (rad <= 0).any():
            index = int(np.flatnonzero(rad <= 0)[0])
            raise ParameterError(f"radius[{index}]", float(rad[index]), "> 0")
        density = _density(self.density, pos.shape[0])
        thickness = 2.0 * float(rad.mean()) if self.thickness is None else positive(
            "thickness", self.thickness)
        vel = np.zeros_like(pos) if self.velocity is None else finite_array(
            "velocity", self.velocity, ndim=2)
        if vel.shape != pos.shape:
            raise ParameterError("velocity", f"array of shape {vel.shape}", f"of shape {pos.shape}")
        omega = np.zeros((pos.shape[0], 1)) if self.angular_velocity is None else np.asarray(
            finite_array("angular_velocity", np.reshape(self.angular_velocity, -1), ndim=1)
        ).reshape(-1, 1)
        if omega.shape[0] != pos.shape[0]:
            raise ParameterError("angular_velocity", f"array of length {omega.shape[0]}",
                                 f"of length n = {pos.shape[0]}")
        for name, value in (("position", pos), ("radius", rad), ("velocity", vel),
                            ("angular_velocity", omega)):
            value = np.array(value, dtype=float)
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "density", density)
        object.__setattr__(self, "thickness", thickness)
        if self.types is not None:
            types = np.asarray(self.types)
            if types.shape != (pos.shape[0],) or not np.issubdtype(types.dtype, np.integer):
                raise ParameterError("types", f"array of shape {types.shape} ({types.dtype})",
                                     f"an integer array of length n = {pos.shape[0]} or None")
            if (types < 0).any():
                index = int(np.flatnonzero(types < 0)[0])
                raise ParameterError(f"types[{index}]", int(types[index]), ">= 0")
            types = np.array(types, dtype=np.int64)
            types.setflags(write=False)
            object.__setattr__(self, "types", types)

    @property
    def type_count(self) -> int:
        """1 + the largest type (1 without types)."""
        return 1 if self.types is None else int(self.types.max()) + 1

    @property
    def count(self) -> int:
        return self.position.shape[0]

    @property
    def dimension(self) -> int:
        return self.position.shape[1]

    @property
    def uniform_density(self) -> bool:
        """True when one density (a float) holds for all discs."""
        return isinstance(self.density, float)

    @property
    def mean_density(self) -> float:
        """The density of the whole packing [kg/m^3]: rho for one density, else the
        volume-weighted mean sum(rho_i r_i^2) / sum(r_i^2) (total mass over total volume)."""
        if self.uniform_density:
            return self.density
        return float(np.sum(self.density * self.radius**2) / np.sum(self.radius**2))

    @property
    def mass(self) -> np.ndarray:
        """m_i = rho_i pi r_i^2 L_z [kg]."""
        return self.density * math.pi * self.radius**2 * self.thickness

    @property
    def inertia(self) -> np.ndarray:
        """I = m r^2 / 2 [kg m^2]."""
        return 0.5 * self.mass * self.radius**2

    @property
    def mean_diameter(self) -> float:
        return 2.0 * float(self.radius.mean())


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Box:
    """The simulation box [lower, upper] [m] per axis and which axes are periodic.

    A non-periodic axis is bounded by walls (or open); the box there only sizes the cell list.
    """

    lower: tuple[float, float]
    upper: tuple[float, float]
    periodic: tuple[bool, bool] = (True, False)

    def __post_init__(self):
        lower = tuple(float(v) for v in finite_array("lower", self.lower, ndim=1))
        upper = tuple(float(v) for v in finite_array("upper", self.upper, ndim=1))
        if len(lower) != 2 or len(upper) != 2:
            raise ParameterError("lower/upper", (lower, upper), "pairs (x, y) for a 2D box")
        for axis in range(2):
            if not upper[axis] > lower[axis]:
                raise ParameterError(f"upper[{axis}]", upper[axis], f"> lower[{axis}] = "
                                     f"{lower[axis]:g}")
        periodic = tuple(bool(p) for p in self.periodic)
        if len(periodic) != 2:
            raise ParameterError("periodic", self.periodic, "a pair of bools")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "periodic", periodic)

    @property
    def length(self) -> np.ndarray:
        return np.subtract(self.upper, self.lower)

    @property
    def area(self) -> float:
        return float(np.prod(self.length))


@dataclass(frozen=True)
class Servo:
    """Stress control of a wall along its normal (a kinematic, stiffness-scaled servo).

    The wall moves with::

        v_n = (F* - F) / (k_wall tau),      tau = relaxation_contacts * t_c,

    clipped to |v_n| <= max_speed, where F* = stress * length * L_z is the target force [N],
    F the normal force the particles exert on the wall (compression positive), k_wall the sum
    of the current branch stiffnesses of the wall contacts [N/m] (a wall without contacts
    approaches at max_speed) and
    t_c = pi sqrt(m_eff / k_max) the contact time. Through its own contacts the wall closes the
    force error with time constant tau. Tuning rule: tau must be several contact times
    (default 10 t_c, i.e. a fraction dt / tau = 1 / (10 N_c) of the error per step), so the
    loop stays far below the contact resonance; then it is stable for any stiffness, including
    stiff cohesive packings (the packing behind the first layer only softens the response).
    A gain faster than t_c (e.g. 20 % of the error per step) drives a bang-bang oscillation of
    the wall against the inertia of the touching particles. The wall is kinematic: its mass
    plays no role (the rule is the overdamped limit of a massive wall).
    ``max_speed`` [m/s] (default 1e-3 d / t_c) bounds the approach speed.

    ``integral_gain`` g_i adds an integral term against a steady disturbance (a dilating
    packing the proportional servo lags behind by k_wall tau v_dil): per step
    I <- I + g_i (F* - F) (not while the speed limit caps v_n in the error's direction; while
    capped the other way it unwinds) and v_n = (F* - F + I) /
    (k_wall tau). With the per-step gain alpha = dt / tau the loop's poles solve
    lambda^2 - (2 - alpha) lambda + 1 - alpha + alpha g_i = 0: critically damped at
    g_i = alpha / 4, which ``integral_gain=None`` chooses; 0 (default) is proportional only.
    """

    stress: float
    relaxation_contacts: float = 10.0
    max_speed: float | None = None
    integral_gain: float | None = 0.0

    def __post_init__(self):
        non_negative("stress", self.stress)
        in_range("relaxation_contacts", self.relaxation_contacts, 1.0, 1e9)
        if self.max_speed is not None:
            positive("max_speed", self.max_speed)
        if self.integral_gain is not None:
            in_range("integral_gain", self.integral_gain, 0.0, 1.0)


@dataclass(frozen=True)
class FloatingWalls:
    """Walls that move together along an axis as one massless body held by a force servo: the
    floating ring of a Jenike cell (ASTM D6128: the upper ring rests on the lower one and is
    lifted by the powder). Indices ``walls`` into the scene's walls; the first is the group's
    leader in the kernel's servo table.

    Every step the group moves along the unit ``axis`` e with::

        v_e = (F_e - load) / (k_e tau),   F_e = sum_m F_m . e,   tau = relaxation_contacts t_c,

    F_m the force of the particles on member m [N], ``load`` [N] the force pressing the body
    against -e (its weight; 0: massless, so the body carries no net force along e on average),
    k_e the stiffness of the members' contacts along e (the summed branch stiffness of a member
    whose normal is along e, the contact count times k_t of its law for one whose normal is
    across e, weighted by cos^2 and sin^2 of the angle) [N/m]; |v_e| <= ``max_speed`` [m/s]
    (default 1e-3 d / t_c); without contacts the body stays (load 0) or falls at max_speed.
    The travel along e from the start never goes below ``floor`` [m] (default 0: the body
    rests on its support and can only be lifted; None: unbounded), and never above
    ``ceiling`` [m] (default None: unbounded). ``sinks=False`` keeps the
    body from moving against e at all (it rises and holds): a finite wall has no end caps, so a
    member that sank back past discs that had moved under its raised end would catch them
    inside it (measured: a Jenike ring lifted 0.7 d by a dilating packing, sinking back, drove a
    disc to 95 m/s). The members' velocity components along e are the group's; their other
    components stay theirs (a drive). The travel is state (checkpointed); a member must not have
    a :class:`Servo` of its own.
    """

    walls: tuple
    axis: tuple[float, float] = (0.0, 1.0)
    load: float = 0.0
    relaxation_contacts: float = 2.0
    max_speed: float | None = None
    floor: float | None = 0.0
    sinks: bool = True
    ceiling: float | None = None

    def __post_init__(self):
        if not isinstance(self.sinks, bool):
            raise ParameterError("sinks", self.sinks, "True or False")
        index = np.asarray(self.walls)
        if (index.ndim != 1 or index.size == 0 or not np.issubdtype(index.dtype, np.integer)
                or index.dtype == np.bool_ or index.min() < 0
                or np.unique(index).size != index.size):
            raise ParameterError("walls", self.walls, "distinct wall indices >= 0, at least one")
        object.__setattr__(self, "walls", tuple(int(k) for k in index))
        e = finite_array("axis", self.axis, ndim=1)
        if e.shape != (2,) or not np.linalg.norm(e) > 0:
            raise ParameterError("axis", self.axis, "a non-zero 2-vector")
        object.__setattr__(self, "axis", tuple(float(c) for c in e / np.linalg.norm(e)))
        object.__setattr__(self, "load", non_negative("load", self.load))
        in_range("relaxation_contacts", self.relaxation_contacts, 1.0, 1e9)
        if self.max_speed is not None:
            positive("max_speed", self.max_speed)
        if self.floor is not None:
            object.__setattr__(self, "floor", finite("floor", self.floor))
        if self.ceiling is not None:
            low = -math.inf if self.floor is None else self.floor
            object.__setattr__(self, "ceiling", finite("ceiling", self.ceiling))
            if not self.ceiling > low:
                raise ParameterError("ceiling", self.ceiling, f"> floor = {low:g} m")


@dataclass(frozen=True)
class Wall:
    """A rigid infinite line {x : n . x = offset} [m]; particles live on the side n . x > offset.

    A wall is a particle of infinite mass and infinite radius: a wall contact uses the same
    contact law with a12 = 2 a_i (twice the reduced radius of a disc against a flat) and
    m_eff = m_i. ``velocity`` [m/s] is prescribed (tangential part: sliding; normal part: the
    wall moves); with a ``servo`` the normal part is set by stress control instead.
    ``length`` [m] is the wall length for stresses (default: the extent's length for a finite
    wall, else the box extent along the wall).

    ``extent`` = (t_lo, t_hi) [m] makes the wall a finite segment: the interval of the tangential
    coordinate s = t . x, t = (-n_y, n_x), that the wall occupies at time 0. It moves with the
    tangential wall velocity: s_lo(t) = t_lo + int (v_w . t) dt' (likewise s_hi). A particle
    touches the wall only while the projection of its centre lies inside the current extent,
    s_lo <= t . x_i <= s_hi; there are no end caps (a particle beyond an end does not touch the
    wall, even if its rim overlaps the end point). ``None`` (default) is the infinite line and
    costs nothing in the kernel.

    ``contact`` is the wall's own contact model (the wall law; default ``None``: the particles'
    law), with the scene's effects applied. It composes the particles' slots: the same normal law
    with its own parameters, its own adhesion and damping; a missing friction or rolling
    sub-model is a frictionless (mu = 0) one, so ``ContactModel(normal)`` with f0 = kc = 0 is a
    smooth, non-adhesive wall. Its stiffest branch may be at most twice the particles' (a wall
    contact's mass m_i is twice the lightest pair's m_eff, so the time step holds).

    ``span`` = (a, b): the wall's length is the current distance between the two parallel,
    opposing walls a and b (indices into the scene's walls), -(offset_a + offset_b); the servo
    target F* = stress * length * L_z and :meth:`micro.dem.engine.Engine.wall_stress` follow it
    as the box deforms (e.g. a biaxial box's side walls span the bottom and the top).
    """

    normal: tuple[float, float]
    offset: float
    velocity: tuple[float, float] = (0.0, 0.0)
    servo: Servo | None = None
    length: float | None = None
    extent: tuple[float, float] | None = None
    contact: ContactModel | None = None
    span: tuple[int, int] | None = None

    def __post_init__(self):
        n = finite_array("normal", self.normal, ndim=1)
        if n.shape != (2,) or not np.linalg.norm(n) > 0:
            raise ParameterError("normal", self.normal, "a non-zero 2-vector")
        n = n / np.linalg.norm(n)
        v = finite_array("velocity", self.velocity, ndim=1)
        if v.shape != (2,):
            raise ParameterError("velocity", self.velocity, "a 2-vector")
        object.__setattr__(self, "normal", tuple(float(c) for c in n))
        object.__setattr__(self, "velocity", tuple(float(c) for c in v))
        object.__setattr__(self, "offset", finite("offset", self.offset))
        if self.servo is not None and not isinstance(self.servo, Servo):
            raise ParameterError("servo", self.servo, "a Servo instance or None")
        if self.length is not None:
            positive("length", self.length)
        if self.contact is not None and not isinstance(self.contact, ContactModel):
            raise ParameterError("contact", self.contact, "a ContactModel or None")
        if self.span is not None:
            if (len(self.span) != 2 or not all(isinstance(k, (int, np.integer))
                                                for k in self.span) or min(self.span) < 0):
                raise ParameterError("span", self.span, "a pair of wall indices or None")
            object.__setattr__(self, "span", (int(self.span[0]), int(self.span[1])))
        if self.extent is not None:
            extent = finite_array("extent", self.extent, ndim=1)
            if extent.shape != (2,):
                raise ParameterError("extent", self.extent, "a pair (t_lo, t_hi) [m] or None")
            if not extent[0] < extent[1]:
                raise ParameterError("extent[0]", float(extent[0]),
                                     f"< extent[1] = {float(extent[1]):g} m")
            object.__setattr__(self, "extent", (float(extent[0]), float(extent[1])))
            if self.length is None:
                object.__setattr__(self, "length", float(extent[1] - extent[0]))

    @property
    def tangent(self) -> tuple[float, float]:
        """t = (-n_y, n_x): the tangential axis of the extent."""
        return (-self.normal[1], self.normal[0])


@dataclass(frozen=True)
class LeesEdwards:
    """Lees-Edwards shear of the periodic cell: images across y move with +- shear_rate L_y
    in x [1/s]; needs both axes periodic.

    With ``normal_stress`` [Pa] the cell height is stress controlled (the wall-free simple-shear
    test at constant sigma_yy), inside the step kernel (:func:`micro.dem.d2.kernels.
    height_control`; no return to Python): every ``control_interval`` steps the cell is strained
    affinely in y by::

        d(eps_yy) = (e + I) / M * (control_interval dt / tau),   e = sigma_yy - sigma*,
        I <- I + g_i e,
        M = Z phi k2 / (pi L_z),     tau = relaxation_contacts * t_c,

    (compression positive: too high a stress expands the cell), where M estimates the
    packing's affine modulus from the coordination number Z, the area fraction phi and the
    un/reloading stiffness k2 [N/m], and t_c is the contact time. Tuning rule: an affine strain
    acts on every contact at once (no wave has to cross the packing, unlike a wall servo), so
    the loop is a discrete first-order filter with gain g = control_interval dt / tau per
    control step, stable for g < 2; the non-affine relaxation after each affine step only
    lowers the effective gain, so the default g = 0.5 (tau = 0.2 t_c, a control every 5 steps
    at t_c / 50) stays stable unless M is underestimated fourfold. Proportional control alone
    (``integral_gain`` g_i = 0) lags behind shear dilatancy by about (M / sigma) tan(psi)
    gamma_dot tau relative to sigma. The integral term I [Pa] removes that steady lag: with
    e_{k+1} = e_k - g (e_k + I_k) + d and I_{k+1} = I_k + g_i e_k the poles solve
    lambda^2 - (2 - g) lambda + 1 - g + g g_i = 0, stable for 0 < g_i < 1 at g = 0.5 and
    critically damped (a double pole 1 - g/2) at g_i = g / 4, which ``integral_gain=None``
    chooses (0.125 at the default g); it is not integrated while the move is capped in the
    error's direction (anti-windup; capped the other way it unwinds). The default
    ``integral_gain=0`` keeps proportional control, the controller the shear-test
    preparation and protocol were tuned and measured with (docs/dem.md).
    Measured (200 discs, kc = 8e8 law, strain 0.1-0.3 after a 3 kPa preshear, 300 Pa target):
    mean sigma_yy / sigma* = 1.000 +- 0.001 at I = 1e-2 and 0.997 +- 0.001 at I = 1e-3 with
    g_i = g/4, against 1.07 +- 0.04 and 1.023 +- 0.006 proportional only. The affine move per
    control step is capped at 0.01 mean diameters. Positions move affinely (velocities keep their
    fluctuations); the Lees-Edwards velocity follows the new height.

    ``offset`` [m]: the initial x shift of the image row above the cell (wrapped into
    [0, L_x)); a packing taken from a sheared run of another code (its triclinic tilt xy,
    :func:`micro.dem.lammps.read_lammps_data`) starts without spurious overlaps across the
    boundary.
    """

    shear_rate: float
    normal_stress: float | None = None
    relaxation_contacts: float = 0.2
    control_interval: int = 5
    integral_gain: float | None = 0.0
    offset: float = 0.0

    def __post_init__(self):
        finite("shear_rate", self.shear_rate)
        finite("offset", self.offset)
        if self.integral_gain is not None:
            in_range("integral_gain", self.integral_gain, 0.0, 1.0)
        if self.normal_stress is not None:
            non_negative("normal_stress", self.normal_stress)
        in_range("relaxation_contacts", self.relaxation_contacts, 0.01, 1e9)
        if not isinstance(self.control_interval, (int, np.integer)) or self.control_interval < 1:
            raise ParameterError("control_interval", self.control_interval, "an int >= 1")


# ---------------------------------------------------------------------------------------------
#: the kinds of :class:`ParticleGroup`
GROUP_KINDS = ("frozen", "driven")


@dataclass(frozen=True)
class ParticleGroup:
    """Kinematic particles: a named set of discs whose motion is prescribed, not integrated.

    Every member moves with the constant ``velocity`` (v_x, v_y) [m/s] and spins with the
    constant ``angular_velocity`` omega [rad/s] (each member about its own centre), whatever
    the forces on it: x_i(t) = x_i(0) + v t, omega_i(t) = omega. A group with v = 0 and
    omega = 0 is ``frozen`` (LAMMPS ``fix freeze``; a fixed rough wall of glued discs), any
    other is ``driven`` (LIGGGHTS / LAMMPS ``fix move linear``: a rough wall sliding rigidly).
    The group's velocity and spin replace the members' initial ones from
    :class:`Particles`.

    What the engine does with a member (docs/dem.md, "Particle groups"):

    * integrator: no acceleration (no contact force, gravity or damping term): the half kick
      is v <- v + (dt/2) mobility_i (F_i / m_i + g) with mobility_i = 0 (1 for free particles);
    * contacts with free particles: computed with the same law; the member acts as a body of
      infinite mass, so the dashpots use m_eff = m_j of the free partner j (as a wall);
    * contacts between two members (of the same or different groups) and between a member
      and a wall are not computed (two kinematic bodies: their force would move nothing);
    * the Lees-Edwards height servo does not move members affinely, and a member crossing a
      Lees-Edwards boundary keeps its velocity (its position is wrapped as an image);
    * the contact force the free particles exert on the group is
      :meth:`micro.dem.engine.Engine.group_force` (the drag on a rough wall); these contacts
      are contacts in the box and count in :meth:`~micro.dem.engine.Engine.stress`.

    ``indices``: the members (particle indices, each once); a particle belongs to at most one
    group (:class:`Scene` checks the indices against the particles). Part of the scene, so its
    JSON, hence every checkpoint, carries the groups.
    """

    name: str
    indices: tuple
    velocity: tuple[float, float] = (0.0, 0.0)
    angular_velocity: float = 0.0

    def __post_init__(self):
        if not isinstance(self.name, str) or not re.fullmatch(r"[A-Za-z0-9_-]+", self.name):
            raise ParameterError("name", self.name, "a non-empty string of letters, digits, '_' "
                                 "and '-' (it names the group's columns in the time series)")
        index = np.asarray(self.indices)
        if index.ndim != 1 or index.size == 0 or not (
                np.issubdtype(index.dtype, np.integer) and not index.dtype == np.bool_):
            raise ParameterError("indices", self.indices,
                                 "a non-empty sequence of particle indices (ints)")
        if (index < 0).any():
            k = int(np.flatnonzero(index < 0)[0])
            raise ParameterError(f"indices[{k}]", int(index[k]), ">= 0 (a particle index)")
        unique, counts = np.unique(index, return_counts=True)
        if (counts > 1).any():
            twice = int(unique[counts > 1][0])
            raise ParameterError("indices", f"particle {twice} listed {int(counts.max())} times",
                                 "each particle once")
        v = finite_array("velocity", self.velocity, ndim=1)
        if v.shape != (2,):
            raise ParameterError("velocity", self.velocity, "a 2-vector (v_x, v_y) [m/s]")
        object.__setattr__(self, "indices", tuple(int(i) for i in index))
        object.__setattr__(self, "velocity", tuple(float(c) for c in v))
        object.__setattr__(self, "angular_velocity",
                           finite("angular_velocity", self.angular_velocity))

    @property
    def kind(self) -> str:
        """"frozen" (v = 0 and omega = 0) or "driven"."""
        moving = self.velocity != (0.0, 0.0) or self.angular_velocity != 0.0
        return "driven" if moving else "frozen"

    @property
    def count(self) -> int:
        return len(self.indices)


# ---------------------------------------------------------------------------------------------
def kernel_contact_model(contact: ContactModel, effects: Effects) -> ContactModel:
    """``contact`` as the kernels see it after applying ``effects``: the normal law's
    ``with_effects`` (adhesion off: f0 = 0 and Luding's kc = 0; plasticity off: k2 = k1;
    damping off: restitution 1), every restitution 1 when damping is off, friction / rolling off
    drop that sub-model (as does a missing one). The other fields, ``stiffness_scale`` included,
    are kept (``dataclasses.replace``). Its slots (:class:`micro.contact.slots.Slots`) are what
    the kernel is compiled for."""
    normal = contact.normal.with_effects(adhesion=effects.adhesion,
                                         plasticity=effects.plasticity, damping=effects.damping)
    friction = rolling = None
    if effects.friction and contact.friction is not None:
        friction = dataclasses.replace(
            contact.friction,
            restitution=contact.friction.restitution if effects.damping else 1.0)
    if effects.rolling and contact.rolling is not None:
        rolling = dataclasses.replace(
            contact.rolling, restitution=contact.rolling.restitution if effects.damping else 1.0)
    conventions = (contact.conventions if effects.damping
                   else contact.conventions.without_damping())
    return ContactModel(normal, friction, rolling, conventions)


def contact_from_dict(data: dict) -> ContactModel:
    """A :class:`ContactModel` from its :meth:`Scene.to_dict` form (the normal law named by
    ``model``; Luding when a file predates the key)."""
    normal = dict(data["normal"])
    return ContactModel(
        normal_law(normal.pop("model", "luding"))(**normal),
        None if data["friction"] is None else FrictionParameters(**data["friction"]),
        None if data["rolling"] is None else RollingParameters(**data["rolling"]),
        Conventions(**data.get("conventions", {})))   # a file before conventions: defaults


def law_vector(kernel_contact: ContactModel) -> np.ndarray:
    """Kernel parameters of a contact model as the kernel sees it: the normal law's four
    (Luding: k1, k2, kc, phi_f, phi_f = 0 for constant k2), f0, zeta_n, k_t, mu_s, mu_d, zeta_t,
    k_r, mu_r, zeta_r (SI; zeros for absent sub-models) and the conventions' codes
    (:mod:`micro.contact.conventions`; with ``per_unit_mass`` damping the ZETA_N and ZETA_T
    entries hold g_n and g_t [1/s]), indexed by :class:`micro.dem.layout.Law`."""
    c = kernel_contact
    n = c.normal
    conventions = c.conventions
    per_mass = conventions.damping == "per_unit_mass"
    out = np.zeros(LAW_SIZE)
    out[[Law.NORMAL_0, Law.NORMAL_1, Law.NORMAL_2, Law.NORMAL_3]] = n.kernel_parameters()
    out[[Law.F0, Law.ZETA_N]] = (n.f0, conventions.gamma_n if per_mass else n.damping_ratio)
    if c.friction is not None:
        out[[Law.K_T, Law.MU_S, Law.MU_D, Law.ZETA_T]] = (
            c.friction.k_t, c.friction.mu_s, c.friction.mu_d,
            conventions.gamma_t if per_mass else c.friction.damping_ratio)
    if c.rolling is not None:
        out[[Law.K_R, Law.MU_R, Law.ZETA_R]] = (c.rolling.k_r, c.rolling.mu_r,
                                                c.rolling.damping_ratio)
    out[[Law.DAMPING, Law.FRICTION_LIMIT, Law.LEVER_ARM]] = (
        conventions.damping_code, conventions.friction_limit_code,
        conventions.lever_arm_fraction)
    return out


def _lightest_pair_mass(particles: Particles) -> float:
    """m_eff = m_1 m_2 / (m_1 + m_2) [kg] of the two lightest particles (one: its mass)."""
    m = np.sort(particles.mass)
    return float(m[0] * m[1] / (m[0] + m[1])) if m.size > 1 else float(m[0])


def contact_time(particles: Particles, kernel_contact: ContactModel, rotation: bool) -> float:
    """t_c = pi sqrt(m_eff / k_max) [s] (:func:`micro.contact.groups.collision_time`) of the
    lightest pair of ``particles`` and the stiffest active branch k_max of ``kernel_contact``
    (a model with the effects applied, :func:`kernel_contact_model`; 2D, with the rotational
    factor when ``rotation``). :attr:`Scene.collision_time` without building a Scene."""
    return groups.collision_time(_lightest_pair_mass(particles),
                                 kernel_contact.stiffest(2, rotation))


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Scene:
    """One DEM run, validated on construction.

    Parameters
    ----------
    particles : Particles
    contact : ContactModel
        Normal law plus optional friction/rolling; must supply what ``effects`` switch on.
    box : Box
    effects : Effects
    walls : tuple of Wall
    lees_edwards : LeesEdwards or None
    gravity : (gx, gy) [m/s^2], used only when effects.gravity
    dt : float or None [s]
        None takes critical_time_step / 1 (t_c / steps_per_contact); a larger dt raises
        TimeStepError unless ``force_dt``.
    steps_per_contact : float
        N_c of the stable-step rule dt <= t_c / N_c (default 50); a smaller N_c (e.g. 44 to
        match a peer code) is allowed with an :class:`AuditWarning` and recorded in the run
        file's provenance.
    skin : float or None [m]
        Verlet skin; default 0.1 mean diameter.
    explode_fraction : float
        A particle moving more than this fraction of its radius in one step stops the run.
    name : str
    groups : tuple of ParticleGroup
        Frozen and driven particles (:class:`ParticleGroup`); unique names, each particle in
        at most one group. Default: none (every particle free).
    type_contacts : tuple of ContactModel
        The contact laws of particle types 1, 2, ... (``particles.types``); ``contact`` is
        type 0's. Each has the normal law model, the friction and rolling sub-models (present
        or not) and the conventions of ``contact``; the law between two types is mixed by
        the geometric mean of their parameters (:mod:`micro.dem.mixing`). Default: none (one
        law for all particles).
    floating : tuple of FloatingWalls
        Groups of walls that float as one body under a force servo along an axis
        (:class:`FloatingWalls`); each wall in at most one group, no member with a servo.
    """

    particles: Particles
    contact: ContactModel
    box: Box
    effects: Effects = field(default_factory=Effects)
    walls: tuple = ()
    lees_edwards: LeesEdwards | None = None
    gravity: tuple[float, float] = (0.0, -9.81)
    dt: float | None = None
    steps_per_contact: float = DEFAULT_STEPS_PER_CONTACT
    force_dt: bool = False
    skin: float | None = None
    explode_fraction: float = 0.2
    name: str = "scene"
    groups: tuple = ()
    type_contacts: tuple = ()
    floating: tuple = ()

    def __post_init__(self):
        if not isinstance(self.particles, Particles):
            raise ParameterError("particles", self.particles, "a Particles instance")
        if not isinstance(self.contact, ContactModel):
            raise ParameterError("contact", self.contact, "a ContactModel instance")
        if not isinstance(self.box, Box):
            raise ParameterError("box", self.box, "a Box instance")
        if not isinstance(self.effects, Effects):
            raise ParameterError("effects", self.effects, "an Effects instance")
        eff = self.effects
        if eff.friction and self.contact.friction is None:
            raise ParameterError("effects.friction", True,
                                 "False unless contact.friction (FrictionParameters) is given")
        if eff.rolling and self.contact.rolling is None:
            raise ParameterError("effects.rolling", True,
                                 "False unless contact.rolling (RollingParameters) is given")
        # not a field (to_dict, replace and eq see none); a replaced Scene rebuilds it
        object.__setattr__(self, "_kernel_contact", kernel_contact_model(self.contact, eff))
        self._check_types()
        walls = tuple(self.walls)
        for index, wall in enumerate(walls):
            if not isinstance(wall, Wall):
                raise ParameterError(f"walls[{index}]", wall, "a Wall instance")
            for axis in range(2):
                if self.box.periodic[axis] and abs(wall.normal[axis]) > 1e-12:
                    raise ParameterError(f"walls[{index}].normal", wall.normal,
                                         f"perpendicular to the periodic axis {axis}")
                if (wall.extent is not None and self.box.periodic[axis]
                        and abs(wall.tangent[axis]) > 1e-12):
                    raise ParameterError(f"walls[{index}].extent", wall.extent,
                                         f"None for a wall along the periodic axis {axis} "
                                         "(an extent is not wrapped)")
        object.__setattr__(self, "walls", walls)
        object.__setattr__(self, "_wall_contacts", tuple(
            self._wall_kernel_contact(index, wall) for index, wall in enumerate(walls)))
        if self.lees_edwards is not None:
            if not isinstance(self.lees_edwards, LeesEdwards):
                raise ParameterError("lees_edwards", self.lees_edwards, "a LeesEdwards or None")
            if not all(self.box.periodic):
                raise ParameterError("lees_edwards", self.lees_edwards,
                                     "None unless both box axes are periodic")
        g = finite_array("gravity", self.gravity, ndim=1)
        if g.shape != (2,):
            raise ParameterError("gravity", self.gravity, "a 2-vector [m/s^2]")
        object.__setattr__(self, "gravity", tuple(float(c) for c in g))
        object.__setattr__(self, "groups", self._checked_groups())
        object.__setattr__(self, "floating", self._checked_floating())
        positive("steps_per_contact", self.steps_per_contact)
        if self.steps_per_contact < DEFAULT_STEPS_PER_CONTACT:
            # an explicit, coarser step (e.g. a peer code's t_c / 44): allowed, said, recorded
            # (the run file's provenance holds steps_per_contact)
            warnings.warn(AuditWarning(
                f"steps_per_contact = {self.steps_per_contact:g} < {DEFAULT_STEPS_PER_CONTACT}: "
                f"dt = t_c / {self.steps_per_contact:g} is coarser than the stable-step rule "
                "(chosen explicitly; the restitution and energy errors grow, docs/physics.md "
                "section 6)"), stacklevel=3)
        in_range("explode_fraction", self.explode_fraction, 0.0, 1.0, low_open=True)
        d = self.particles.mean_diameter
        skin = 0.1 * d if self.skin is None else positive("skin", self.skin)
        object.__setattr__(self, "skin", float(skin))
        rc = 2.0 * float(self.particles.radius.max()) + skin
        for axis in range(2):
            if self.box.periodic[axis] and self.box.length[axis] < 2.0 * rc:
                raise ParameterError(f"box length[{axis}]", float(self.box.length[axis]),
                                     f">= 2 (d_max + skin) = {2 * rc:g} m on a periodic axis")
        self._check_coincident()
        limit = self.critical_time_step
        if self.dt is None:
            object.__setattr__(self, "dt", limit)
        else:
            check_time_step(self.dt, self.timestep_contact, self.min_effective_mass,
                            steps_per_contact=self.steps_per_contact,
                            rotation=eff.rotation, force=self.force_dt)
            object.__setattr__(self, "dt", float(self.dt))

    def _checked_floating(self) -> tuple:
        """The floating wall groups as a tuple; ParameterError for a non-group, an index beyond
        the walls, a wall in two groups or a member with a servo."""
        floating = tuple(self.floating)
        owner = {}
        for k, group in enumerate(floating):
            if not isinstance(group, FloatingWalls):
                raise ParameterError(f"floating[{k}]", group, "a FloatingWalls instance")
            for w in group.walls:
                if w >= len(self.walls):
                    raise ParameterError(f"floating[{k}].walls", w,
                                         f"wall indices < {len(self.walls)}")
                if w in owner:
                    raise ParameterError(f"floating[{k}].walls", w,
                                         f"walls of no other group (in floating[{owner[w]}])")
                if self.walls[w].servo is not None:
                    raise ParameterError(f"floating[{k}].walls", w,
                                         "walls without a Servo of their own")
                owner[w] = k
        return floating

    def _checked_groups(self) -> tuple:
        """The groups as a tuple; ParameterError for a non-group, a repeated name, an index
        beyond the particles, a particle in two groups, or a spin without rotation."""
        groups = tuple(self.groups)
        n = self.particles.count
        owner = np.full(n, -1, dtype=np.int64)
        names = {}
        for k, group in enumerate(groups):
            if not isinstance(group, ParticleGroup):
                raise ParameterError(f"groups[{k}]", group, "a ParticleGroup instance")
            if group.name in names:
                raise ParameterError(f"groups[{k}].name", group.name,
                                     f"a name no other group has (groups[{names[group.name]}] "
                                     "has it)")
            names[group.name] = k
            index = np.array(group.indices, dtype=np.int64)
            if index.max() >= n:
                raise ParameterError(f"groups[{k}].indices", int(index.max()),
                                     f"particle indices < n = {n}")
            taken = owner[index] >= 0
            if taken.any():
                i = int(index[taken][0])
                raise ParameterError(f"groups[{k}].indices", i,
                                     f"particles of no other group (particle {i} is in group "
                                     f"'{groups[owner[i]].name}')")
            owner[index] = k
            if group.angular_velocity != 0.0 and not self.effects.rotation:
                raise ParameterError(f"groups[{k}].angular_velocity", group.angular_velocity,
                                     "0 when effects.rotation is off (no spins are integrated)")
        return groups

    def group(self, name: str) -> ParticleGroup:
        """The group called ``name``."""
        for group in self.groups:
            if group.name == name:
                return group
        raise ParameterError("group", name, "the name of one of the scene's groups ("
                             + (", ".join(repr(g.name) for g in self.groups) or "none") + ")")

    @property
    def mobility(self) -> np.ndarray:
        """(n,) per particle: 1.0 for a free particle, 0.0 for a member of a group (frozen or
        driven): the factor of the accelerations in the integrator (:class:`ParticleGroup`)."""
        out = np.ones(self.particles.count)
        for group in self.groups:
            out[list(group.indices)] = 0.0
        return out

    def _check_types(self) -> None:
        """Validate ``type_contacts`` against ``contact`` and ``particles.types``; build the
        types' kernel laws and the slots (adhesion and damping on when any type has them)."""
        contact = self.contact
        laws = tuple(self.type_contacts)
        for k, law in enumerate(laws):
            name = f"type_contacts[{k}]"
            if not isinstance(law, ContactModel):
                raise ParameterError(name, law, "a ContactModel instance")
            if type(law.normal) is not type(contact.normal):
                raise ParameterError(name, law, f"the normal law of contact "
                                     f"({contact.normal.model}): one normal law for all types")
            if ((law.friction is None) != (contact.friction is None)
                    or (law.rolling is None) != (contact.rolling is None)):
                raise ParameterError(name, law, "friction and rolling sub-models where "
                                     "contact has them, and none where it has none")
            if law.conventions != contact.conventions:
                raise ParameterError(f"{name}.conventions", law.conventions,
                                     f"the conventions of contact ({contact.conventions})")
        object.__setattr__(self, "type_contacts", laws)
        kernel = (self._kernel_contact,) + tuple(
            kernel_contact_model(law, self.effects) for law in laws)
        object.__setattr__(self, "_type_kernel_contacts", kernel)
        if self.particles.type_count > len(kernel):
            raise ParameterError("particles.types", self.particles.type_count - 1,
                                 f"<= {len(kernel) - 1}: one law per type (contact and "
                                 f"{len(laws)} type_contacts)")
        slots = [Slots.of(law, self.effects.plasticity) for law in kernel]
        object.__setattr__(self, "_slots", dataclasses.replace(
            slots[0], damping=max(s.damping for s in slots),
            adhesion=max(s.adhesion for s in slots)))

    @property
    def type_count(self) -> int:
        """The number of contact laws by type, 1 + len(type_contacts)."""
        return 1 + len(self.type_contacts)

    def law_table(self) -> np.ndarray:
        """(T * T, LAW_SIZE), T = :attr:`type_count`: row a T + b is the law vector between
        types a and b (:func:`micro.dem.mixing.law_table`); one row for one type."""
        return mixing.law_table([law_vector(law) for law in self._type_kernel_contacts])

    @property
    def timestep_contact(self) -> ContactModel:
        """The types' kernel law with the stiffest active branch: the time-step rule's (a
        mixed law is never stiffer, :mod:`micro.dem.mixing`)."""
        rotation = self.effects.rotation
        return max(self._type_kernel_contacts, key=lambda law: law.stiffest(2, rotation))

    def _wall_kernel_contact(self, index: int, wall: Wall) -> ContactModel:
        """The wall law of ``wall`` as the kernel sees it: the effects applied, composed in
        the particles' slots (a missing friction or rolling sub-model becomes a frictionless
        one); ParameterError for another normal law or a too stiff one, or a bad span."""
        particles = self.kernel_contact
        name = f"walls[{index}].contact"
        if wall.span is not None:
            a, b = wall.span
            if max(a, b) >= len(self.walls) or a == b or index in (a, b):
                raise ParameterError(f"walls[{index}].span", wall.span,
                                     f"two other walls of the {len(self.walls)}")
            na, nb = np.array(self.walls[a].normal), np.array(self.walls[b].normal)
            if not (np.allclose(na, -nb, atol=1e-12)
                    and abs(float(na @ np.array(wall.normal))) < 1e-12):
                raise ParameterError(f"walls[{index}].span", wall.span,
                                     "two opposing walls perpendicular to this one")
        if wall.contact is None:
            return particles
        law = kernel_contact_model(wall.contact, self.effects)
        if type(law.normal) is not type(particles.normal):
            raise ParameterError(name, wall.contact,
                                 f"a wall law with the particles' normal law "
                                 f"({particles.normal.model})")
        # the effects already dropped a wall's friction / rolling where the particles have none
        # (Effects.friction and .rolling need the particles' sub-models); adhesion and damping
        # act through each wall's law vector
        theirs = self._slots
        friction, rolling = law.friction, law.rolling
        if theirs.tangential and friction is None:
            friction = FrictionParameters(mu_s=0.0, k_t=particles.friction.k_t)
        if theirs.rolling and rolling is None:
            rolling = RollingParameters(mu_r=0.0, k_r=particles.rolling.k_r)
        law = ContactModel(law.normal, friction, rolling, law.conventions)
        rotation = self.effects.rotation
        if law.stiffest(2, rotation) > 2.0 * particles.stiffest(2, rotation):
            raise ParameterError(name, wall.contact,
                                 "a wall law at most twice as stiff as the particles' "
                                 f"({2.0 * particles.stiffest(2, rotation):g} N/m)")
        return law

    def wall_law_vectors(self) -> np.ndarray:
        """(W T, LAW_SIZE), T = :attr:`type_count`: row w T + t is the law between wall w and
        a particle of type t (:meth:`law_vector` of the wall's own law, or of type t's law
        for a wall without one); (W, LAW_SIZE) for one type."""
        types = self.type_count
        out = np.zeros((len(self.walls) * types, LAW_SIZE))
        for k, (wall, law) in enumerate(zip(self.walls, self._wall_contacts)):
            for t in range(types):
                own = wall.contact is not None or t == 0
                out[k * types + t] = law_vector(law if own else self._type_kernel_contacts[t])
        return out

    def _check_coincident(self) -> None:
        """ParameterError for the first pair (i, j) whose centres are closer than
        COINCIDENT_FRACTION of the smaller radius (minimum image): every Engine and State is
        built from a Scene, so no kernel sees such a pair."""
        p = self.particles
        if p.count < 2:
            return
        rad = p.radius
        i, j, dist = _close_pairs(p.position, self.box, COINCIDENT_FRACTION * float(rad.max()))
        smaller = np.minimum(rad[i], rad[j])
        bad = np.flatnonzero(dist < COINCIDENT_FRACTION * smaller)
        if bad.size:
            k = int(bad[0])
            a, b = int(i[k]), int(j[k])
            at = [tuple(float(c) for c in p.position[m]) for m in (a, b)]   # plain floats
            raise ParameterError(
                f"position[{b}]", at[1],
                f"apart from position[{a}] = {at[0]} (particles {a} and {b} coincide: centre "
                f"distance {float(dist[k]):.6g} m "
                f"< {COINCIDENT_FRACTION:g} of the smaller radius {float(smaller[k]):.6g} m, so "
                f"their contact has no normal)")

    # ---- derived ----------------------------------------------------------------------------
    @property
    def min_effective_mass(self) -> float:
        """m_eff of the two lightest particles [kg] (a wall contact gives m_i, which is larger)."""
        return _lightest_pair_mass(self.particles)

    @property
    def kernel_contact(self) -> ContactModel:
        """The contact model as the kernel sees it after applying the effects
        (:func:`kernel_contact_model`, built once in ``__post_init__``)."""
        return self._kernel_contact

    @property
    def collision_time(self) -> float:
        """t_c = pi sqrt(m_eff / k_max) [s] of the lightest pair and the stiffest active branch
        (:func:`contact_time`): the time unit of the servos and of the time-step rule."""
        return contact_time(self.particles, self.timestep_contact, self.effects.rotation)

    @property
    def critical_time_step(self) -> float:
        """t_c / N_c over the stiffest active branch and the lightest pair [s]."""
        return critical_time_step(self.timestep_contact, self.min_effective_mass,
                                  steps_per_contact=self.steps_per_contact,
                                  rotation=self.effects.rotation)

    @property
    def slots(self) -> Slots:
        """The contact slots the kernel is compiled for (:class:`micro.contact.slots.Slots`,
        derived from :attr:`kernel_contact`)."""
        return self._slots

    def law_vector(self) -> np.ndarray:
        """Kernel parameters of the particles' law (:func:`law_vector`)."""
        return law_vector(self.kernel_contact)

    def wall_length(self, index: int) -> float:
        """The length [m] of wall ``index`` at time 0 (``span``: the distance between its two
        walls; else ``length``; else the box extent along the wall)."""
        wall = self.walls[index]
        if wall.span is not None:
            a, b = wall.span
            return -(self.walls[a].offset + self.walls[b].offset)
        if wall.length is not None:
            return wall.length
        tangent = np.array([-wall.normal[1], wall.normal[0]])
        return float(abs(tangent @ self.box.length))

    # ---- audit ------------------------------------------------------------------------------
    def typical_stress(self) -> float:
        """A typical confining stress [Pa]: the largest servo target, else 0."""
        stresses = [w.servo.stress for w in self.walls if w.servo is not None]
        return max(stresses) if stresses else 0.0

    def audit(self, stress: float | None = None, shear_rate: float | None = None,
              warn: bool = True) -> dict:
        """Dimensionless groups and effect warnings.

        Typical contact force F = sigma d L_z [N]. Reports gravity_ratio = m g / F, adhesion_ratio
        = |f_min| / F with f_min the maximal attraction after unloading from the typical force
        (constant-k2 formula |f_pull| = (1 + kappa) f0 + kappa F), granular Bond number
        Bo = |f_pull| / (sigma d L_z) (same number), gravity Bond number |f_pull| / (m g),
        stiffness number kappa_s = k1 / (sigma L_z) and inertial number
        I = gamma_dot d sqrt(rho / sigma) (each from :mod:`micro.contact.groups`; a given
        ``shear_rate`` must be >= 0). Returns a dict with the numbers and the list of
        warnings (also issued as :class:`AuditWarning` when ``warn``).

        The packing (the scene's particle positions, minimum image, no Lees-Edwards offset) is
        checked for deep overlaps: max_relative_overlap is the largest delta / (r_i + r_j) with
        delta = r_i + r_j - |x_i - x_j|, deep_overlaps the number of pairs above DEEP_OVERLAP
        (0.1), which warns. The sum of the radii (not the smaller radius) is the scale: it is
        the diameter of equal discs, in which the quasi-static rule "overlap ~ 1 % of d" is
        stated, it is symmetric in i and j, and it reaches 1 only at coincidence; the warning
        also gives the worst pair's overlap over its smaller radius.
        """
        p = self.particles
        sigma = self.typical_stress() if stress is None else non_negative("stress", stress)
        if shear_rate is None:
            shear_rate = abs(self.lees_edwards.shear_rate) if self.lees_edwards else 0.0
            for w in self.walls:
                tangential = abs(w.velocity[0] * w.normal[1] - w.velocity[1] * w.normal[0])
                if tangential > 0:
                    shear_rate = max(shear_rate, tangential / float(self.box.length.max()))
        d = p.mean_diameter
        m = float(p.mass.mean())
        g = math.hypot(*self.gravity)
        n = self.contact.normal
        force = groups.typical_contact_force(sigma, d, p.thickness)
        f_pull = groups.pull_off(n, force, constant_k2=True)
        bond = groups.bond_number(n, sigma, d, p.thickness, constant_k2=True) if force > 0 \
            else math.inf
        out = {"stress": sigma, "typical_contact_force": force,
               "gravity_ratio": m * g / force if force > 0 else math.inf,
               "adhesion_ratio": bond, "bond_number": bond,
               "gravity_bond_number": f_pull / (m * g) if g > 0 else math.inf,
               "stiffness_number": groups.stiffness_number(n.k1, sigma, p.thickness)
               if sigma > 0 else math.inf,
               "inertial_number": groups.inertial_number(shear_rate, d, p.mean_density, sigma)
               if sigma > 0 else math.inf,
               "dt": self.dt, "critical_time_step": self.critical_time_step}
        notes = []
        eff = self.effects
        if force <= 0.0:
            notes.append("no confining stress known (no servo wall): pass stress= [Pa] for the "
                         "force ratios")
            out["gravity_ratio"] = out["adhesion_ratio"] = out["bond_number"] = math.nan
        if not eff.gravity and out["gravity_ratio"] > 1e-2:
            notes.append(f"gravity is off but m g / (sigma d L_z) = {out['gravity_ratio']:.3g} "
                         "> 1e-2: gravity would matter")
        if eff.gravity and out["gravity_ratio"] < 1e-4:
            notes.append(f"gravity is on but negligible: m g / (sigma d L_z) = "
                         f"{out['gravity_ratio']:.3g} < 1e-4")
        if not eff.adhesion and n.adhesive and out["adhesion_ratio"] > 1e-2:
            notes.append(f"adhesion is off but |f_min| / (sigma d L_z) = "
                         f"{out['adhesion_ratio']:.3g} > 1e-2 with the model's f0, kc")
        if eff.adhesion and out["adhesion_ratio"] < 1e-3:
            notes.append(f"adhesion is on but negligible: |f_min| / (sigma d L_z) = "
                         f"{out['adhesion_ratio']:.3g} < 1e-3")
        if eff.plasticity and not n.plastic:
            notes.append("plasticity is on but k2 = k1: it has no effect")
        if eff.rotation and not (eff.friction or eff.rolling):
            notes.append("rotation is on but no friction or rolling makes a torque")
        if not eff.rotation and eff.friction:
            notes.append("rotation is off with friction on: particles cannot roll (frustrated "
                         "rotation changes the shear strength)")
        if out["inertial_number"] > 1e-2 and math.isfinite(out["inertial_number"]) and \
                out["inertial_number"] > 0:
            notes.append(f"inertial number I = {out['inertial_number']:.3g} > 1e-2: not "
                         "quasi-static")
        out.update(self._overlap_notes(notes))
        out["warnings"] = notes
        if warn:
            for note in notes:
                warnings.warn(note, AuditWarning, stacklevel=2)
        return out

    def _overlap_notes(self, notes: list) -> dict:
        """max_relative_overlap and deep_overlaps of the packing; a note when any pair's
        delta / (r_i + r_j) exceeds DEEP_OVERLAP (k-d tree, O(N log N))."""
        p = self.particles
        rad = p.radius
        i, j, dist = _close_pairs(p.position, self.box, 2.0 * float(rad.max()))
        sum_r = rad[i] + rad[j]
        delta = sum_r - dist
        relative = delta / sum_r
        deep = np.flatnonzero(relative > DEEP_OVERLAP)
        if deep.size:
            k = int(deep[np.argmax(relative[deep])])
            a, b = int(i[k]), int(j[k])
            notes.append(
                f"{deep.size} particle pair{'s' if deep.size > 1 else ''} overlap"
                f"{'' if deep.size > 1 else 's'} by more than {DEEP_OVERLAP:g} of r_i + r_j "
                f"(the linear contact law and the neighbour skin assume small overlaps, "
                f"~1 % of d): worst pair ({a}, {b}) overlaps {float(delta[k]):.4g} m = "
                f"{float(relative[k]):.3g} of r_i + r_j = "
                f"{float(delta[k] / min(rad[a], rad[b])):.3g} of the smaller radius")
        return {"max_relative_overlap": float(max(relative.max(), 0.0)) if relative.size
                else 0.0, "deep_overlaps": int(deep.size)}

    # ---- serialisation ----------------------------------------------------------------------
    def to_dict(self) -> dict:
        """A JSON-able description (arrays as lists; the normal law named by its ``model``)."""
        def conv(obj):
            if dataclasses.is_dataclass(obj):
                return {f.name: conv(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
            if isinstance(obj, np.ndarray):
                return obj.tolist()
            if isinstance(obj, (list, tuple)):
                return [conv(v) for v in obj]
            return obj
        out = conv(self)
        out["contact"]["normal"]["model"] = self.contact.normal.model
        for law, entry in zip(self.type_contacts, out["type_contacts"]):
            entry["normal"]["model"] = law.normal.model
        for wall, entry in zip(self.walls, out["walls"]):
            if wall.contact is not None:
                entry["contact"]["normal"]["model"] = wall.contact.normal.model
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> "Scene":
        data = json.loads(text)
        contact = contact_from_dict(data["contact"])
        p = data["particles"]
        density = p["density"]
        particles = Particles(np.array(p["position"]), np.array(p["radius"]),
                              np.array(density) if isinstance(density, list) else density,
                              p["thickness"], np.array(p["velocity"]),
                              np.array(p["angular_velocity"]),
                              None if p.get("types") is None else np.array(p["types"]))
        # a file written before particle groups has none
        groups = tuple(ParticleGroup(g["name"], tuple(g["indices"]), tuple(g["velocity"]),
                                     g["angular_velocity"]) for g in data.get("groups", ()))
        walls = tuple(Wall(tuple(w["normal"]), w["offset"], tuple(w["velocity"]),
                           None if w["servo"] is None else Servo(**w["servo"]), w["length"],
                           None if w.get("extent") is None else tuple(w["extent"]),
                           None if w.get("contact") is None else contact_from_dict(w["contact"]),
                           None if w.get("span") is None else tuple(w["span"]))
                      for w in data["walls"])
        b = data["box"]
        return cls(particles=particles, contact=contact,
                   box=Box(tuple(b["lower"]), tuple(b["upper"]), tuple(b["periodic"])),
                   effects=Effects(**data["effects"]), walls=walls,
                   lees_edwards=None if data["lees_edwards"] is None else LeesEdwards(
                       **data["lees_edwards"]),
                   gravity=tuple(data["gravity"]), dt=data["dt"],
                   steps_per_contact=data["steps_per_contact"], force_dt=True,
                   skin=data["skin"], explode_fraction=data["explode_fraction"],
                   name=data["name"], groups=groups,
                   type_contacts=tuple(contact_from_dict(c)
                                       for c in data.get("type_contacts", ())),
                   floating=tuple(FloatingWalls(tuple(f["walls"]), tuple(f["axis"]), f["load"],
                                                f["relaxation_contacts"], f["max_speed"],
                                                f["floor"], f.get("sinks", True),
                                                f.get("ceiling"))
                                  for f in data.get("floating", ())))

    def replace(self, **changes) -> "Scene":
        """A copy with some fields changed (re-validated); dt is re-derived unless given."""
        if "dt" not in changes and any(k in changes for k in ("contact", "effects", "particles",
                                                               "steps_per_contact")):
            changes["dt"] = None
        return dataclasses.replace(self, **changes)
