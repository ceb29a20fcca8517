"""The engine: owns a :class:`~micro.dem.state.State`, drives the step kernel, measures.

>>> engine = Engine(scene)                 # validates, builds the neighbour lists
>>> engine.advance(1000)                   # 1000 velocity-Verlet steps
>>> engine.run(100_000, path="run.h5", sample_every=1000, checkpoint_every=20_000)
>>> Engine.resume("run.h5").run(...)       # continues bit-identically (one thread)

The step kernel runs many steps per call; it returns to Python only for a neighbour rebuild
(history carried by key, :meth:`State.rebuild`) or when a particle explodes. A NaN or a
particle moving more than ``scene.explode_fraction`` of its radius in one step raises
:class:`SimulationDiverged` with a diagnostic (which particle, which contact, which branch);
:meth:`run` then keeps the last good checkpoint in the run file.
"""

from __future__ import annotations

import math
import time as _time

import numba
import numpy as np

from micro.contact.luding import BRANCH_NAMES
from micro.contact.normal import normal_elastic
from micro.dem.kernels import CODE_DONE, CODE_EXPLODED, CODE_REBUILD, step_kernel
from micro.dem.layout import BoxEntry, HeightServo, Law, Scalar, ServoColumn
from micro.dem.d2.neighbours import minimum_image
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.validation import ParameterError


#: the ``history`` modes of :meth:`Engine.continue_with`
CONTINUE_HISTORY = ("keep", "reset")


class SimulationDiverged(RuntimeError):
    """The run blew up; ``diagnostic`` is a dict naming particle, contact and branch."""

    def __init__(self, message: str, diagnostic: dict):
        super().__init__(message)
        self.diagnostic = diagnostic


class Engine:
    """Run a :class:`Scene`.

    Parameters
    ----------
    scene : Scene
    threads : int
        1: the serial, deterministic kernel. > 1: the parallel kernel (numba prange with
        per-thread force buffers; deterministic for a fixed thread count).
    state : State, optional
        Continue from this state (checkpoint) instead of the scene's initial condition.
    """

    def __init__(self, scene: Scene, threads: int = 1, state: State | None = None):
        if not isinstance(scene, Scene):
            raise ParameterError("scene", scene, "a Scene instance")
        if not isinstance(threads, (int, np.integer)) or threads < 1:
            raise ParameterError("threads", threads, "an int >= 1")
        if threads > numba.config.NUMBA_NUM_THREADS:
            raise ParameterError("threads", threads,
                                 f"<= {numba.config.NUMBA_NUM_THREADS} (numba's thread count)")
        self.scene = scene
        self.threads = int(threads)
        self.state = State(scene) if state is None else state
        self._kernel = step_kernel(scene.slots, self.threads > 1, scene.particles.dimension)
        n = self.state.count
        nt = self.threads
        self._fbuf = np.zeros((nt, n, 2))
        self._tbuf = np.zeros((nt, n, 1)) if self.state.omega is not None else None
        self._obuf = np.zeros((nt, 8))
        self.observables = np.zeros(8)
        self.record = np.zeros((0, 8))
        self.wall_record = np.zeros((0, 8))
        self.kernel_seconds = 0.0
        self.first_call_seconds = None

    # ---- stepping -------------------------------------------------------------------------
    def advance(self, steps: int, observe: bool = True) -> None:
        """Advance ``steps`` time steps. With ``observe`` the last step fills
        :attr:`observables`, :attr:`record` (per pair) and :attr:`wall_record`.

        A stress-controlled Lees-Edwards cell controls its height inside the kernel, every
        ``control_interval`` steps counted from step 0 (so a resumed run controls at the same
        steps; :func:`micro.dem.d2.kernels.height_control`)."""
        s = self.state
        remaining = int(steps)
        phase = 0
        if self.threads > 1:
            numba.set_num_threads(self.threads)
        while remaining > 0:
            if observe and self.record.shape[0] != s.pair_i.shape[0]:
                self.record = np.zeros((s.pair_i.shape[0], 8))
            if observe and self.wall_record.shape[0] != s.wall_i.shape[0]:
                self.wall_record = np.zeros((s.wall_i.shape[0], 8))
            code, done, bad = self._call_kernel(s, phase, remaining, observe)
            remaining -= done
            if code == CODE_DONE:
                break
            if code == CODE_REBUILD:
                s.rebuild()
                phase = 1
                continue
            if code == CODE_EXPLODED:
                diagnostic = self.diagnose(int(bad))
                raise SimulationDiverged(diagnostic["message"], diagnostic)
        if not np.isfinite(s.velocity).all() or not np.isfinite(s.position).all():
            bad = int(np.flatnonzero(~np.isfinite(s.velocity).all(axis=1)
                                     | ~np.isfinite(s.position).all(axis=1))[0])
            diagnostic = self.diagnose(bad)
            raise SimulationDiverged(diagnostic["message"], diagnostic)

    def _call_kernel(self, s: State, phase: int, steps: int, observe: bool):
        """One call of the step kernel on the state ``s``; (code, steps done, particle)."""
        t0 = _time.perf_counter()
        out = self._kernel(
            phase, steps, observe, self.threads, s.position, s.velocity, s.force,
            s.radius, s.mass, s.inv_mass, s.mobility, s.omega, s.torque, s.inv_inertia, s.angle,
            s.displacement, s.pair_i, s.pair_j, s.delta_max, s.spring, s.rolling_spring,
            s.wall_w, s.wall_i, s.wall_delta_max, s.wall_spring, s.wall_rolling_spring,
            s.wall_normal, s.wall_offset, s.wall_velocity, s.wall_servo, s.wall_force,
            s.wall_obs, s.wall_disp, s.law, s.wall_law, s.ptype, s.box, s.height_servo,
            s.scalars, s.counters, s.gravity,
            self._fbuf, self._tbuf, self._obuf, self.observables, self.record,
            self.wall_record)
        elapsed = _time.perf_counter() - t0
        if self.first_call_seconds is None:
            self.first_call_seconds = elapsed
        else:
            self.kernel_seconds += elapsed
        return out

    def setup_forces(self) -> None:
        """The forces F and torques T of the current state under the scene's law, without
        stepping (LAMMPS computes them in the ``setup`` of every run): one force evaluation on
        a copy of the state with dt = 0 (no motion, no history increment, servos idle); the
        forces and torques go into the state, the observables and records into the engine,
        so :meth:`stress` and :attr:`record` then describe this state.

        The first half kick of velocity Verlet uses the state's force array. A fresh engine's
        is zero (F^0 = 0: its first step moves the particles by their velocities only), and a
        state carried from another run (:meth:`from_arrays`, :meth:`continue_with`) brings the
        forces of its old law; call this before the first step to start from the scene's
        law's forces, as LAMMPS does (docs/dem.md, "The first step")."""
        s = self.state
        probe = State.from_arrays(self.scene, s.arrays())
        probe.scalars[Scalar.DT] = 0.0
        probe.height_servo[HeightServo.ACTIVE] = 0.0
        probe.wall_servo[:, ServoColumn.ACTIVE] = 0.0      # (a servo divides by dt)
        if self.record.shape[0] != probe.pair_i.shape[0]:
            self.record = np.zeros((probe.pair_i.shape[0], 8))
        if self.wall_record.shape[0] != probe.wall_i.shape[0]:
            self.wall_record = np.zeros((probe.wall_i.shape[0], 8))
        self._call_kernel(probe, 1, 1, True)      # phase 1: forces first, no drift
        s.force[:] = probe.force
        if s.torque is not None:
            s.torque[:] = probe.torque

    # ---- diagnostics ----------------------------------------------------------------------
    def contacts_of(self, particle: int) -> list[dict]:
        """The current contacts of ``particle``: partner, overlap [m], branch (from the stored
        history), hysteretic force [N] (the scene's normal law, :mod:`micro.contact.normal`)."""
        s = self.state
        slots = self.scene.slots
        types = self.scene.type_count
        out = []
        for p in np.flatnonzero((s.pair_i == particle) | (s.pair_j == particle)):
            i, j = int(s.pair_i[p]), int(s.pair_j[p])
            row = 0 if s.ptype is None else int(s.ptype[i] * types + s.ptype[j])
            normal = s.law[row, [Law.NORMAL_0, Law.NORMAL_1, Law.NORMAL_2, Law.NORMAL_3]]
            dx, dy, _ = minimum_image(s.position[i, 0], s.position[i, 1], s.position[j, 0],
                                      s.position[j, 1], s.box)
            delta = s.radius[i] + s.radius[j] - math.hypot(dx, dy)
            if not delta > 0:
                if not math.isfinite(delta):
                    out.append({"pair": (i, j), "overlap": delta, "branch": "undefined (NaN)",
                                "force": math.nan})
                continue
            a12 = 2 * s.radius[i] * s.radius[j] / (s.radius[i] + s.radius[j])
            dmax = float(s.delta_max[p]) if s.delta_max is not None else 0.0
            f, _, branch, _, _ = normal_elastic(slots.normal, delta, dmax, *normal, a12,
                                                slots.history)
            out.append({"pair": (i, j), "overlap": float(delta),
                        "overlap_over_radius": float(delta / min(s.radius[i], s.radius[j])),
                        "branch": BRANCH_NAMES[int(branch)], "force": float(f)})
        return out

    def diagnose(self, particle: int) -> dict:
        """What went wrong at ``particle``: its state and its worst contact."""
        s = self.state
        contacts = self.contacts_of(particle)
        worst = max(contacts, key=lambda c: abs(c["overlap"]) if math.isfinite(c["overlap"])
                    else math.inf, default=None)
        speed = float(np.hypot(*s.velocity[particle]))
        msg = (f"simulation diverged at step {s.step} (t = {s.time:.6g} s): particle "
               f"{particle} speed {speed:.4g} m/s (dt = {s.scalars[1]:.3g} s, radius "
               f"{s.radius[particle]:.3g} m)")
        if worst is not None:
            msg += (f"; worst contact {worst['pair']} overlap {worst['overlap']:.4g} m on "
                    f"branch '{worst['branch']}'")
        return {"message": msg, "particle": particle, "step": s.step, "time": s.time,
                "speed": speed, "contacts": contacts, "worst_contact": worst}

    # ---- measurements ---------------------------------------------------------------------
    def stress(self) -> np.ndarray:
        """Contact stress tensor of the box (Love-Weber, compression positive) [Pa]:
        sigma_ab = sum_c f_a l_b / (A L_z) from the last observed step (kinetic part not
        included). The sum runs over every computed contact: those between a free particle and
        a member of a frozen or driven group count like any other (the group's discs are in
        the box); pairs of two group members are not computed and do not count."""
        area = (self.state.box[2] * self.state.box[3] if all(self.scene.box.periodic)
                else self.packing_area())
        return self.observables[:4].reshape(2, 2) / (area * self.scene.particles.thickness)

    def packing_area(self) -> float:
        """Area [m^2] of the box region between the walls (non-periodic axes) or of the box."""
        s = self.state
        length = self.scene.box.length.copy()
        for axis in (0, 1):
            if not self.scene.box.periodic[axis]:
                pos = [s.wall_offset[k] * s.wall_normal[k, axis]
                       for k in range(s.wall_normal.shape[0]) if abs(s.wall_normal[k, axis]) > 0.5]
                if len(pos) >= 2:
                    length[axis] = max(pos) - min(pos)
                else:
                    length[axis] = (s.position[:, axis].max() - s.position[:, axis].min()
                                    + 2 * s.radius.max())
        return float(np.prod(length))

    def group_force(self, name: str) -> np.ndarray:
        """(F_x, F_y) [N]: the sum of the contact forces on the members of the group ``name``
        (:class:`micro.dem.scene.ParticleGroup`) at the last step, i.e. the force the free
        particles exert on it (the drag on a rough wall; minus the force it exerts on them).
        Gravity is not included (it acts on no group member); contacts between members are
        not computed. Zero before the first step of a fresh engine."""
        index = np.array(self.scene.group(name).indices, dtype=np.int64)
        return self.state.force[index].sum(axis=0)

    def wall_stress(self) -> np.ndarray:
        """Normal and tangential stress on each wall [Pa] (normal: compression positive), over
        the wall's current length (:meth:`State.wall_length`: a spanning wall's follows the
        walls it spans)."""
        s = self.state
        out = np.zeros((s.wall_normal.shape[0], 2))
        lz = self.scene.particles.thickness
        for k in range(out.shape[0]):
            n = s.wall_normal[k]
            t = np.array([-n[1], n[0]])
            length = s.wall_length(k)
            out[k, 0] = -(s.wall_force[k] @ n) / (length * lz)
            out[k, 1] = (s.wall_force[k] @ t) / (length * lz)
        return out

    def coordination(self) -> float:
        """Mean number of contacts per particle from the last observed step (pairs count twice,
        wall contacts once)."""
        return (2.0 * self.observables[5] + self.observables[6]) / self.state.count

    def dimensionless_groups(self, stress: float | None = None) -> dict:
        """I, kappa_s, Bo, gravity Bond number and the largest overlap over diameter."""
        if stress is None:
            sig = self.stress()
            stress = float(0.5 * (sig[0, 0] + sig[1, 1]))
            ws = self.wall_stress()
            if ws.size:
                stress = float(np.abs(ws[:, 0]).max())
        groups = self.scene.audit(stress=max(stress, 1e-300), warn=False)
        rec = self.record
        if rec.shape[0]:
            groups["max_overlap_over_diameter"] = float(rec[:, 4].max()) / \
                self.scene.particles.mean_diameter
        groups.pop("warnings")
        return groups

    def sample(self) -> dict:
        """One row of the time series (call after an observed :meth:`advance`)."""
        s = self.state
        sig = self.stress()
        row = {"step": s.step, "time": s.time, "kinetic_energy": s.kinetic_energy(),
               "elastic_energy": float(self.observables[4]),
               "coordination": self.coordination(), "stress_xx": sig[0, 0],
               "stress_xy": sig[0, 1], "stress_yx": sig[1, 0], "stress_yy": sig[1, 1],
               "le_offset": float(s.box[6]), "box_height": float(s.box[3]),
               "rebuilds": s.rebuilds}
        ws = self.wall_stress()
        for k in range(s.wall_normal.shape[0]):
            row[f"wall{k}_offset"] = float(s.wall_offset[k])
            row[f"wall{k}_force_x"] = float(s.wall_force[k, 0])
            row[f"wall{k}_force_y"] = float(s.wall_force[k, 1])
            row[f"wall{k}_normal_stress"] = float(ws[k, 0])
            row[f"wall{k}_shear_stress"] = float(ws[k, 1])
        for group in self.scene.groups:
            force = self.group_force(group.name)
            row[f"group_{group.name}_force_x"] = float(force[0])
            row[f"group_{group.name}_force_y"] = float(force[1])
        return row

    # ---- runs with files ------------------------------------------------------------------
    def run(self, steps: int, path=None, *, sample_every: int = 100,
            checkpoint_every: int | None = None, snapshot_every: int | None = None,
            progress: bool = False, series: list | None = None) -> list[dict]:
        """Advance ``steps`` steps, sampling every ``sample_every``; with ``path`` write the HDF5
        run file (scene, provenance, series, snapshots, checkpoint every ``checkpoint_every``
        steps, atomically). Returns the time series (list of dict rows)."""
        from micro.dem.io import RunFile
        from micro.dem.progress import Progress
        if steps < 0:
            raise ParameterError("steps", steps, ">= 0")
        if sample_every < 1:
            raise ParameterError("sample_every", sample_every, ">= 1")
        series = [] if series is None else series
        writer = RunFile(path, self.scene) if path is not None else None
        if writer is not None and self.state.step == 0 and not writer.exists():
            writer.write_checkpoint(self, series)
        bar = Progress(steps, self.scene.dt, enabled=progress)
        end = self.state.step + steps
        try:
            while self.state.step < end:
                step = self.state.step
                chunk = min(sample_every - step % sample_every, end - step)
                if checkpoint_every:
                    chunk = min(chunk, checkpoint_every - step % checkpoint_every)
                if snapshot_every:
                    chunk = min(chunk, snapshot_every - step % snapshot_every)
                self.advance(chunk, observe=True)
                step = self.state.step
                if step % sample_every == 0 or step == end:
                    row = self.sample()
                    series.append(row)
                    bar.update(chunk, row)
                else:
                    bar.update(chunk, None)
                if writer is not None:
                    if snapshot_every and step % snapshot_every == 0:
                        writer.add_snapshot(self)
                    if (checkpoint_every and step % checkpoint_every == 0) or step == end:
                        writer.write_checkpoint(self, series)
        except SimulationDiverged as error:
            if writer is not None:
                writer.write_failure(error.diagnostic)
            raise
        finally:
            bar.close()
        return series

    @classmethod
    def resume(cls, path, threads: int = 1) -> tuple["Engine", list]:
        """Engine and time series from the last checkpoint of a run file."""
        from micro.dem.io import read_checkpoint
        scene, arrays, series = read_checkpoint(path)
        return cls(scene, threads=threads, state=State.from_arrays(scene, arrays)), series

    # ---- continuing under a changed scene -------------------------------------------------
    def continue_with(self, scene: Scene, history: str = "keep") -> "Engine":
        """A new engine on ``scene`` (same particles and walls, e.g. another servo target,
        shear rate or contact law) that carries this engine's current state; same thread
        count; this engine is left as it is. Rules in :meth:`from_arrays`; the integral term
        of the Lees-Edwards height control (of a wall servo) starts afresh when its target
        changes."""
        if not isinstance(scene, Scene):
            raise ParameterError("scene", scene, "a Scene instance")
        arrays = self.state.arrays()
        old, new = self.scene.lees_edwards, scene.lees_edwards
        if (old and old.normal_stress) != (new and new.normal_stress):
            arrays["scalars"][Scalar.HEIGHT_INTEGRAL] = 0.0
        for k, (before, after) in enumerate(zip(self.scene.walls, scene.walls)):
            if (before.servo and before.servo.stress) != (after.servo and after.servo.stress):
                arrays["wall_servo_integral"][k] = 0.0     # a wall servo's new target
        return Engine.from_arrays(scene, arrays, history=history, threads=self.threads)

    @classmethod
    def from_arrays(cls, scene: Scene, arrays: dict, *, history: str = "keep",
                    threads: int = 1) -> "Engine":
        """An engine on ``scene`` continuing the state ``arrays`` (:meth:`State.arrays`, e.g.
        of a run under another scene).

        Carried from ``arrays``: positions, velocities, spins, forces, neighbour lists and
        contact history, wall positions, velocities and extents, the box (current height and
        Lees-Edwards offset), the clock and step, skin and explode fraction. From ``scene``:
        the contact law, the servo table (so a new servo target takes effect), the time step,
        the Lees-Edwards image velocity (its shear rate times the current height; 0
        without Lees-Edwards) and the particle groups (the members' prescribed velocities and
        spins are set; contacts between members, and of members with walls, are dropped).

        ``history``: "keep" continues the contacts as they are; "reset" sets the plastic
        memory delta_max of every pair and wall contact to 0 (virgin loading from here, e.g.
        after a temporary law without plasticity); contact lists, tangential and rolling
        springs are kept."""
        if history not in CONTINUE_HISTORY:
            raise ParameterError("history", history,
                                 " or ".join(repr(mode) for mode in CONTINUE_HISTORY))
        if not isinstance(scene, Scene):
            raise ParameterError("scene", scene, "a Scene instance")
        count = np.asarray(arrays["position"]).shape[0]
        if count != scene.particles.count:
            raise ParameterError("scene", scene, f"a scene of the state's {count} particles "
                                 f"(it has {scene.particles.count})")
        arrays = dict(arrays)
        if history == "reset":
            arrays["delta_max"] = np.zeros(np.asarray(arrays["pair_i"]).shape[0])
            arrays["wall_delta_max"] = np.zeros(np.asarray(arrays["wall_i"]).shape[0])
        try:
            state = State.from_arrays(scene, arrays)
        except KeyError as missing:
            raise ParameterError("scene.effects", scene.effects,
                                 f"effects whose arrays the state carries (it lacks "
                                 f"{missing.args[0]}; history='reset' starts delta_max afresh)"
                                 ) from None
        state.scalars[Scalar.DT] = scene.dt
        le = scene.lees_edwards
        state.box[BoxEntry.LE_VELOCITY] = (0.0 if le is None
                                           else le.shear_rate * state.box[BoxEntry.L_Y])
        return cls(scene, threads=threads, state=state)


def resume(path, threads: int = 1):
    """Shortcut for :meth:`Engine.resume`."""
    return Engine.resume(path, threads=threads)
