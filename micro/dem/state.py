"""The mutable simulation state: every array the kernels read or write (SI units).

Arrays that belong to a switched-off effect are ``None`` (no memory, no work):

===================  ==================  ===========================================
array                shape               present when
===================  ==================  ===========================================
position, velocity   (n, 2) m, m/s       always
force                (n, 2) N            always (F^n, needed by the first half kick)
mobility             (n,) -              always: 1 free, 0 in a frozen / driven group
                                         (from the scene, not checkpointed)
ptype                (n,) int64          more than one contact law by type (from the
                                         scene's particles.types, not checkpointed)
law                  (T T, 16)           always: the law vector of each type pair (T = 1:
                                         one row; micro.dem.mixing)
wall_law             (W T, 16)           the law of each wall with each type
omega, torque        (n, 1) rad/s, N m   effects.rotation
angle                (n, 1) rad          effects.rotation (accumulated rotation)
pair_i, pair_j       (P,) int64          always (Verlet list, sorted by key i n + j)
delta_max            (P,) m              slots.history (a normal law with history,
                                         plasticity on)
spring               (P, 2) m            slots.tangential (tangential spring xi)
rolling_spring       (P, 2) m            slots.rolling
wall_*               per wall contact    walls present (same history rules)
wall_servo           (W, 22)             per wall: [servo active, F* N, dt/tau, v_max m/s,
                                         finite, s_lo m, s_hi m, ...] (columns 4-6: the
                                         current extent of a finite wall, finite = 1;
                                         all columns: micro.dem.layout.ServoColumn)
===================  ==================  ===========================================

``mobility`` comes from the scene's particle groups (:class:`micro.dem.scene.ParticleGroup`),
like the masses, so a resumed run rebuilds it from the scene JSON of its checkpoint; the group
members' prescribed velocities and spins are set from the scene too. Contacts between two
group members, or between a member and a wall, are left out of the neighbour lists.

``wall_extent`` is a view of ``wall_servo[:, 4:7]`` (the moving extent is state and is
checkpointed; the servo columns are rebuilt from the scene, so a scene with a new servo target
can continue a state).

The packed kernel arrays ``law``, ``box``, ``scalars`` and ``wall_servo`` are laid out in
:mod:`micro.dem.layout`; code outside :mod:`micro.dem` reads them through named views
(``dt``, ``box_origin``, ``box_length``, ``lees_edwards_offset``, ``lees_edwards_velocity``,
``servo_active``, ``servo_target``, ``servo_max_speed``, ``wall_ends``) and changes a servo with
:meth:`State.set_servo_target` / :meth:`State.release_servo`.

:meth:`State.arrays` / :meth:`State.from_arrays` give a flat dict for checkpoints; together with
the scene it is everything needed to continue a run bit-identically.
"""

from __future__ import annotations

import numpy as np

from micro.dem.layout import (HEIGHT_SERVO_SIZE, SERVO_SIZE, BoxEntry, HeightServo, Scalar,
                              ServoColumn)
from micro.dem.d2.neighbours import (build_pairs, build_wall_pairs, carry_history, match_keys)
from micro.dem.scene import Scene
from micro.validation import ParameterError

#: history arrays of particle pairs and of wall contacts, by the slot they belong to
#: (:class:`micro.contact.slots.Slots`)
PAIR_HISTORY = {"delta_max": "history", "spring": "tangential", "rolling_spring": "rolling"}
WALL_HISTORY = {"wall_delta_max": "history", "wall_spring": "tangential",
                "wall_rolling_spring": "rolling"}


def height_servo(scene: Scene) -> np.ndarray:
    """The kernel's height-servo array of ``scene`` (layout :class:`micro.dem.layout.
    HeightServo`; all zeros without a stress-controlled Lees-Edwards cell). The gain is
    g = control_interval dt / (relaxation_contacts t_c); the stiffness the normal law's elastic
    (un/reloading) stiffness; the cap 0.01 mean diameters."""
    out = np.zeros(HEIGHT_SERVO_SIZE)
    le = scene.lees_edwards
    if le is None or le.normal_stress is None:
        return out
    p = scene.particles
    out[HeightServo.ACTIVE] = 1.0
    out[HeightServo.TARGET] = le.normal_stress
    out[HeightServo.INTERVAL] = le.control_interval
    out[HeightServo.GAIN] = le.control_interval * scene.dt / (le.relaxation_contacts
                                                               * scene.collision_time)
    # integral_gain None: the critically damped g / 4 (the LeesEdwards docstring)
    out[HeightServo.STIFFNESS] = scene.kernel_contact.normal.elastic_stiffness
    out[HeightServo.THICKNESS] = p.thickness
    out[HeightServo.DISC_AREA] = float(np.pi * np.sum(p.radius**2))
    out[HeightServo.CAP] = 0.01 * p.mean_diameter
    out[HeightServo.SHEAR_RATE] = le.shear_rate
    out[HeightServo.INTEGRAL_GAIN] = (0.25 * out[HeightServo.GAIN] if le.integral_gain is None
                                      else le.integral_gain)
    return out


def _read_only(view: np.ndarray) -> np.ndarray:
    """``view`` with writing switched off (the array it views stays writable)."""
    view.flags.writeable = False
    return view


class State:
    """All per-particle, per-pair and per-wall arrays plus the scalar clocks of a run."""

    SCALARS = ("time", "dt", "le_shift", "skin", "explode_fraction", "height_integral")

    def __init__(self, scene: Scene):
        self.scene = scene
        p = scene.particles
        eff = scene.effects
        n = p.count
        self.position = np.array(p.position, dtype=float)
        self.velocity = np.array(p.velocity, dtype=float)
        self.force = np.zeros((n, 2))
        self.radius = np.array(p.radius, dtype=float)
        self.mass = p.mass.astype(float)
        self.inv_mass = 1.0 / self.mass
        # 1 free, 0 kinematic (a group member): always an array, so scenes with and without
        # groups share one kernel variant (x * 1.0 is x exactly: free particles bit-identical)
        self.mobility = scene.mobility
        self._kinematic = (self.mobility == 0.0) if scene.groups else None
        self.displacement = np.zeros((n, 2))
        if eff.rotation:
            self.omega = np.array(p.angular_velocity, dtype=float).reshape(n, 1)
            self.torque = np.zeros((n, 1))
            self.angle = np.zeros((n, 1))
            self.inv_inertia = 1.0 / p.inertia
        else:
            self.omega = self.torque = self.angle = self.inv_inertia = None
        box = scene.box
        le = scene.lees_edwards
        ly = float(box.length[1])
        offset = 0.0 if le is None else float(np.mod(le.offset, box.length[0]))
        self.box = np.array([box.lower[0], box.lower[1], box.length[0], box.length[1],
                             float(box.periodic[0]), float(box.periodic[1]), offset,
                             0.0 if le is None else le.shear_rate * ly])
        self.scalars = np.array([0.0, scene.dt, 0.0, scene.skin, scene.explode_fraction, 0.0])
        self.height_servo = height_servo(scene)
        self.counters = np.zeros(1, dtype=np.int64)
        # (T T, LAW_SIZE) laws by type pair; the types (n,) only with more than one law (None:
        # the one-type kernel variant reads row 0)
        self.law = scene.law_table()
        self.ptype = (None if scene.type_count == 1
                      else np.array(scene.particles.types if scene.particles.types is not None
                                    else np.zeros(n, dtype=np.int64), dtype=np.int64))
        # always a vector (zero when gravity is off): one kernel variant for both
        self.gravity = np.array(scene.gravity, dtype=float) if eff.gravity else np.zeros(2)
        walls = scene.walls
        nw = len(walls)
        self.wall_normal = np.array([w.normal for w in walls], dtype=float).reshape(nw, 2)
        self.wall_offset = np.array([w.offset for w in walls], dtype=float)
        self.wall_velocity = np.array([w.velocity for w in walls], dtype=float).reshape(nw, 2)
        self.wall_law = scene.wall_law_vectors()
        self.wall_servo = np.zeros((nw, SERVO_SIZE))
        self.wall_servo[:, [ServoColumn.SPAN_A, ServoColumn.SPAN_B, ServoColumn.GROUP]] = -1.0
        for k, w in enumerate(walls):
            if w.extent is not None:
                self.wall_servo[k, 4:7] = (1.0, w.extent[0], w.extent[1])
            if w.span is not None:
                self.wall_servo[k, [ServoColumn.SPAN_A, ServoColumn.SPAN_B]] = w.span
        for k, w in enumerate(walls):
            if w.servo is not None:
                t_c = scene.collision_time
                vmax = w.servo.max_speed or 1e-3 * p.mean_diameter / t_c
                alpha = scene.dt / (w.servo.relaxation_contacts * t_c)   # = dt / tau
                target = w.servo.stress * scene.wall_length(k) * p.thickness
                self.wall_servo[k, :4] = (1.0, target, alpha, vmax)
                self.wall_servo[k, ServoColumn.STRESS] = w.servo.stress * p.thickness
                self.wall_servo[k, ServoColumn.INTEGRAL_GAIN] = (
                    0.25 * alpha if w.servo.integral_gain is None else w.servo.integral_gain)
        for group in scene.floating:
            # the first member leads: the group's axis, load, gain, speed limit, floor, travel
            leader = group.walls[0]
            t_c = scene.collision_time
            self.wall_servo[list(group.walls), ServoColumn.GROUP] = leader
            self.wall_servo[leader, ServoColumn.GROUP_DIR_X:ServoColumn.GROUP_CEILING + 1] = (
                group.axis[0], group.axis[1], group.load,
                scene.dt / (group.relaxation_contacts * t_c),
                group.max_speed or 1e-3 * p.mean_diameter / t_c,
                -np.inf if group.floor is None else group.floor, 0.0,
                0.0 if group.sinks else 1.0, np.inf if group.ceiling is None else group.ceiling)
        self.wall_force = np.zeros((nw, 2))
        self.wall_obs = np.zeros((nw, 4))
        self.wall_disp = np.zeros(nw)
        self.pair_i = np.zeros(0, dtype=np.int64)
        self.pair_j = np.zeros(0, dtype=np.int64)
        slots = scene.slots
        self.delta_max = np.zeros(0) if slots.history else None
        self.spring = np.zeros((0, 2)) if slots.tangential else None
        self.rolling_spring = np.zeros((0, 2)) if slots.rolling else None
        self.wall_w = np.zeros(0, dtype=np.int64)
        self.wall_i = np.zeros(0, dtype=np.int64)
        self.wall_delta_max = np.zeros(0) if slots.history else None
        self.wall_spring = np.zeros((0, 2)) if slots.tangential else None
        self.wall_rolling_spring = np.zeros((0, 2)) if slots.rolling else None
        self.rebuilds = 0
        self.wrap()
        self.impose_groups()
        self.rebuild()

    # ---- neighbour lists ------------------------------------------------------------------
    @property
    def count(self) -> int:
        return self.position.shape[0]

    def wrap(self):
        """Put positions into the periodic box (initial positions may lie outside); a position
        moved by k heights across a Lees-Edwards boundary moves by -k offsets in x (and its
        velocity by -k image velocities), as the image it is."""
        b = self.box
        if b[5]:
            lo, length = b[1], b[3]
            k = np.floor((self.position[:, 1] - lo) / length)
            self.position[:, 1] = lo + np.mod(self.position[:, 1] - lo, length)
            crossed = k != 0.0
            self.position[crossed, 0] -= k[crossed] * b[BoxEntry.LE_OFFSET]
            # a group member keeps its prescribed velocity (mobility 0)
            self.velocity[crossed, 0] -= (k[crossed] * b[BoxEntry.LE_VELOCITY]
                                          * self.mobility[crossed])
        if b[4]:
            lo, length = b[0], b[2]
            self.position[:, 0] = lo + np.mod(self.position[:, 0] - lo, length)

    def impose_groups(self) -> None:
        """Set each group member's velocity and spin to its group's prescribed ones
        (:class:`micro.dem.scene.ParticleGroup`)."""
        for group in self.scene.groups:
            index = np.array(group.indices, dtype=np.int64)
            self.velocity[index] = group.velocity
            if self.omega is not None:
                self.omega[index, 0] = group.angular_velocity

    def drop_kinematic_contacts(self) -> None:
        """Remove from the current lists (with their history) the pairs of two group members
        and the wall contacts of group members: no force acts between kinematic bodies."""
        if self._kinematic is None:
            return
        keep = ~(self._kinematic[self.pair_i] & self._kinematic[self.pair_j])
        if not keep.all():
            self.pair_i, self.pair_j = self.pair_i[keep], self.pair_j[keep]
            for name in PAIR_HISTORY:
                if getattr(self, name) is not None:
                    setattr(self, name, getattr(self, name)[keep])
        keep = ~self._kinematic[self.wall_i]
        if not keep.all():
            self.wall_w, self.wall_i = self.wall_w[keep], self.wall_i[keep]
            for name in WALL_HISTORY:
                if getattr(self, name) is not None:
                    setattr(self, name, getattr(self, name)[keep])

    def rebuild(self):
        """New Verlet lists; history carried over by key (i n + j, w n + i); displacement and
        wall/Lees-Edwards shifts since the rebuild reset. Pairs of two group members and wall
        contacts of group members are left out."""
        n = self.count
        old_key = self.pair_i * n + self.pair_j
        pi, pj = build_pairs(self.position, self.radius, self.box, self.scalars[3],
                             capacity_hint=int(1.2 * self.pair_i.shape[0]))
        if self._kinematic is not None:
            keep = ~(self._kinematic[pi] & self._kinematic[pj])
            pi, pj = pi[keep], pj[keep]
        index = match_keys(old_key, pi * n + pj)
        for name in PAIR_HISTORY:
            setattr(self, name, carry_history(getattr(self, name), index))
        self.pair_i, self.pair_j = pi, pj
        if self.wall_normal.shape[0]:
            old_key = self.wall_w * n + self.wall_i
            ww, wi = build_wall_pairs(self.position, self.radius, self.wall_normal,
                                      self.wall_offset, self.wall_servo, self.scalars[3])
            if self._kinematic is not None:
                keep = ~self._kinematic[wi]
                ww, wi = ww[keep], wi[keep]
            index = match_keys(old_key, ww * n + wi)
            for name in WALL_HISTORY:
                setattr(self, name, carry_history(getattr(self, name), index))
            self.wall_w, self.wall_i = ww, wi
        self.displacement[:] = 0.0
        self.wall_disp[:] = 0.0
        self.scalars[2] = 0.0
        self.rebuilds += 1

    # ---- checkpoint -----------------------------------------------------------------------
    ARRAYS = ("position", "velocity", "force", "displacement", "omega", "torque", "angle",
              "pair_i", "pair_j", "delta_max", "spring", "rolling_spring", "wall_w", "wall_i",
              "wall_delta_max", "wall_spring", "wall_rolling_spring", "wall_offset",
              "wall_velocity", "wall_force", "wall_obs", "wall_disp", "wall_extent",
              "wall_servo_integral", "wall_group_travel", "box", "scalars", "counters")
    #: arrays a checkpoint may lack (written since finite walls / the servos' integral terms /
    #: floating wall groups exist; the scene's initial extent, a zero integral and a zero
    #: travel are exact for older files)
    OPTIONAL_ARRAYS = ("wall_extent", "wall_servo_integral", "wall_group_travel")

    @property
    def wall_group_travel(self) -> np.ndarray:
        """The travel [m] of each floating wall group along its axis, in its leader's row
        (0 elsewhere; :class:`micro.dem.scene.FloatingWalls`): a view of ``wall_servo``."""
        return self.wall_servo[:, ServoColumn.GROUP_TRAVEL]

    @wall_group_travel.setter
    def wall_group_travel(self, value) -> None:
        self.wall_servo[:, ServoColumn.GROUP_TRAVEL] = value

    @property
    def wall_servo_integral(self) -> np.ndarray:
        """The integral term I [N] of each wall servo: a view of ``wall_servo``."""
        return self.wall_servo[:, ServoColumn.INTEGRAL]

    @wall_servo_integral.setter
    def wall_servo_integral(self, value) -> None:
        self.wall_servo[:, ServoColumn.INTEGRAL] = value

    @property
    def wall_extent(self) -> np.ndarray:
        """[finite, s_lo, s_hi] per wall [-, m, m]: a view of ``wall_servo[:, 4:7]``."""
        return self.wall_servo[:, 4:7]

    @wall_extent.setter
    def wall_extent(self, value) -> None:
        self.wall_servo[:, 4:7] = value

    def arrays(self) -> dict:
        """Every state array that is not None (copies)."""
        out = {name: np.array(getattr(self, name)) for name in self.ARRAYS
               if getattr(self, name) is not None}
        out["rebuilds"] = np.array([self.rebuilds])
        return out

    @classmethod
    def from_arrays(cls, scene: Scene, arrays: dict) -> "State":
        state = cls(scene)
        for name in cls.ARRAYS:
            if getattr(state, name) is None or (name in cls.OPTIONAL_ARRAYS
                                                 and name not in arrays):
                continue
            value = np.array(arrays[name])
            if name == "scalars" and value.size < state.scalars.size:
                # a checkpoint written before the in-kernel height integral: it starts at 0
                value = np.concatenate([value, state.scalars[value.size:]])
            setattr(state, name, value.astype(getattr(state, name).dtype))
        state.rebuilds = int(np.asarray(arrays.get("rebuilds", [0]))[0])
        # the groups are the scene's: prescribed velocities and spins, no kinematic contacts
        # (a no-op when the arrays come from a run of the same scene)
        state.impose_groups()
        state.drop_kinematic_contacts()
        for wall in np.flatnonzero(state.wall_servo[:, ServoColumn.SPAN_A] >= 0):
            # a spanning wall's target follows the walls' current, not their initial, offsets
            state.wall_servo[wall, ServoColumn.TARGET] = (
                state.wall_servo[wall, ServoColumn.STRESS] * state.wall_length(wall))
        return state

    @property
    def step(self) -> int:
        return int(self.counters[0])

    @property
    def time(self) -> float:
        return float(self.scalars[0])

    # ---- named views of the packed kernel arrays (layouts: micro.dem.layout) ---------------
    @property
    def dt(self) -> float:
        """The time step of the run [s] (``scalars[Scalar.DT]``)."""
        return float(self.scalars[Scalar.DT])

    @property
    def box_origin(self) -> np.ndarray:
        """Lower corner (x, y) of the box [m]: a read-only view of ``box``."""
        return _read_only(self.box[BoxEntry.LO_X:BoxEntry.LO_Y + 1])

    @property
    def box_length(self) -> np.ndarray:
        """Current box lengths (L_x, L_y) [m] (the Lees-Edwards height control rescales L_y):
        a read-only view of ``box``."""
        return _read_only(self.box[BoxEntry.L_X:BoxEntry.L_Y + 1])

    @property
    def lees_edwards_offset(self) -> float:
        """Current x shift of the upper periodic image, in [0, L_x) [m] (0 without
        Lees-Edwards)."""
        return float(self.box[BoxEntry.LE_OFFSET])

    @property
    def lees_edwards_velocity(self) -> float:
        """x velocity of the upper periodic image, gamma_dot L_y [m/s] (0 without
        Lees-Edwards)."""
        return float(self.box[BoxEntry.LE_VELOCITY])

    @property
    def servo_active(self) -> np.ndarray:
        """Per wall: True while the wall is stress-controlled (read-only copy)."""
        return self.wall_servo[:, ServoColumn.ACTIVE] != 0.0

    @property
    def servo_target(self) -> np.ndarray:
        """Per wall: the servo target force F* = sigma L L_z [N] (0 for a wall without servo):
        a read-only view of ``wall_servo``; set it with :meth:`set_servo_target`."""
        return _read_only(self.wall_servo[:, ServoColumn.TARGET])

    @property
    def servo_max_speed(self) -> np.ndarray:
        """Per wall: the servo's speed limit [m/s] (0 for a wall without servo): a read-only
        view of ``wall_servo``."""
        return _read_only(self.wall_servo[:, ServoColumn.MAX_SPEED])

    @property
    def wall_ends(self) -> np.ndarray:
        """Per wall: the current extent [s_lo, s_hi] of a finite wall along t = (-n_y, n_x)
        [m] (zeros for an infinite wall): a read-only view of ``wall_servo``."""
        return _read_only(self.wall_servo[:, ServoColumn.S_LO:ServoColumn.S_HI + 1])

    def set_servo_target(self, wall: int, force: float) -> None:
        """Aim the servo of ``wall`` at the force ``force`` [N] from the next step on (a wall
        with a ``span`` follows a stress instead: :meth:`set_servo_stress`)."""
        if self.wall_servo[wall, ServoColumn.SPAN_A] >= 0:
            raise ParameterError("wall", wall, "a wall without a span (a spanning wall's "
                                 "target force follows its length: State.set_servo_stress)")
        self.wall_servo[wall, ServoColumn.TARGET] = force

    def set_servo_stress(self, wall: int, sigma: float) -> None:
        """Aim the servo of ``wall`` at the stress ``sigma`` [Pa] from the next step on:
        F* = sigma L L_z with the wall's current length L (a spanning wall's follows the box in
        the kernel)."""
        thickness = self.scene.particles.thickness
        self.wall_servo[wall, ServoColumn.STRESS] = sigma * thickness
        self.wall_servo[wall, ServoColumn.TARGET] = sigma * self.wall_length(wall) * thickness

    def wall_length(self, wall: int) -> float:
        """The current length [m] of ``wall``: the distance between the two walls it spans, or
        its scene length."""
        a, b = (int(v) for v in self.wall_servo[wall, [ServoColumn.SPAN_A, ServoColumn.SPAN_B]])
        if a >= 0:
            return float(-(self.wall_offset[a] + self.wall_offset[b]))
        return self.scene.wall_length(wall)

    def release_servo(self, wall: int) -> None:
        """Switch the servo of ``wall`` off: from the next step on it keeps its current velocity
        (or whatever ``wall_velocity`` is set to)."""
        self.wall_servo[wall, ServoColumn.ACTIVE] = 0.0

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy [J] (velocities as stored: under
        Lees-Edwards these include the affine shear flow)."""
        e = 0.5 * float(np.sum(self.mass[:, None] * self.velocity**2))
        if self.omega is not None:
            e += 0.5 * float(np.sum(self.omega[:, 0]**2 / self.inv_inertia))
        return e

    def momentum(self) -> np.ndarray:
        return (self.mass[:, None] * self.velocity).sum(axis=0)

    def angular_momentum(self, origin=(0.0, 0.0)) -> float:
        """L_z = sum m (x - o) x v + I omega [kg m^2 / s] (meaningless across periodic images)."""
        r = self.position - np.asarray(origin)
        lz = float(np.sum(self.mass * (r[:, 0] * self.velocity[:, 1]
                                       - r[:, 1] * self.velocity[:, 0])))
        if self.omega is not None:
            lz += float(np.sum(self.omega[:, 0] / self.inv_inertia))
        return lz
