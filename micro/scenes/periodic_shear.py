"""The periodic simple-shear cell: the wall-free reference of the shear test.

A doubly periodic Lees-Edwards cell under normal-stress control (``LeesEdwards(rate,
normal_stress=sigma)``, see :mod:`micro.dem.scene`), the calibration cell of the established
DEM codes. Built from a physical contact model and honest scaling
(:func:`micro.scenes.scaling.scale_for_shear`): stiffnesses scaled to the target stiffness
number kappa_s, the shear rate from the target inertial number I; the scaling record travels
with the cell. Measured on the cell: sigma = sigma_yy and tau = -sigma_xy (compression
positive; the cell shears with velocity +x at the top, so the particles carry a negative
sigma_xy in this sign convention), the shear strain gamma = gamma_dot t.

:class:`ShearCell` implements the cell protocol (:class:`micro.scenes.cell.Cell`): a fresh or
continued engine, a new normal-stress target (:func:`with_normal_stress`), consolidation with
the shear stopped (the height servo still on) and shear at the cell's rate, sampled into a
:class:`~micro.scenes.cell.ShearRecord`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from micro.contact.parameters import ContactModel
from micro.contact.timestep import DEFAULT_STEPS_PER_CONTACT
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import Effects, LeesEdwards, Scene
from micro.dem.state import State
from micro.scenes.cell import ShearRecord, strain_origin
from micro.scenes.scaling import Scaling, scale_for_shear
from micro.validation import ParameterError, in_range, positive


@dataclass(frozen=True)
class ShearCell:
    """A built periodic shear cell: the scene, its scaling record (None for a cell rebuilt
    from a scene alone, :meth:`from_scene`) and the target normal stress sigma [Pa].

    The cell protocol (:class:`micro.scenes.cell.Cell`), with the record of
    :meth:`shear`: strain gamma = gamma_dot (t - t_0) with t_0 the time of the engine's first
    shear sample, tau = -sigma_xy, sigma = sigma_yy [Pa], height = the box height L_y [m];
    extras: the coordination number."""

    scene: Scene
    scaling: Scaling | None
    sigma: float

    @classmethod
    def from_scene(cls, scene: Scene, scaling: Scaling | None = None) -> "ShearCell":
        """The cell of a periodic scene, e.g. a checkpoint's ``Scene.from_json(...)``; sigma is
        the target of its height servo."""
        le = scene.lees_edwards
        if le is None or le.normal_stress is None:
            raise ParameterError("scene", scene, "a stress-controlled Lees-Edwards scene")
        return cls(scene, scaling, float(le.normal_stress))

    @property
    def shear_rate(self) -> float:
        """gamma_dot [1/s] of the cell."""
        return self.scene.lees_edwards.shear_rate

    def engine(self, state_arrays: dict | None = None, *, threads: int = 1) -> Engine:
        """A fresh engine of the cell, or one continuing ``state_arrays`` under its scene."""
        if state_arrays is None:
            return Engine(self.scene, threads=threads)
        return Engine(self.scene, threads=threads,
                      state=State.from_arrays(self.scene, state_arrays))

    def with_normal_stress(self, engine: Engine, sigma: float) -> Engine:
        """:func:`with_normal_stress` at the engine's shear rate."""
        return with_normal_stress(engine, sigma)

    def consolidate(self, engine: Engine, steps: int) -> Engine:
        """Stop the shear (rate 0) for ``steps`` steps while the height servo relaxes the cell
        to its current target; returns an engine continuing that state at the cell's shear
        rate, ready for :meth:`shear`."""
        target = engine.scene.lees_edwards.normal_stress
        still = with_normal_stress(engine, target, shear_rate=0.0)
        still.advance(int(positive("steps", steps)))
        return with_normal_stress(still, target, shear_rate=self.shear_rate)

    def unload(self, engine: Engine, *, fraction: float = 0.05, max_strain: float = 0.05,
               chunk: float = 0.002, speed: float = 1.0) -> tuple[Engine, float]:
        """Unload the shear stress before the normal stress is reduced (as the Jenike and ring
        shear tests do): shear backwards at the rate -``speed`` gamma_dot (0 < speed <= 1),
        reading tau = -sigma_xy every ``chunk`` / gamma_dot seconds (``chunk`` speed of
        reverse strain), until tau <= ``fraction`` of its value at the start, at most
        ``max_strain`` of reverse strain; returns (an engine at the cell's forward rate
        continuing that state, the reverse strain it took). The height servo stays on at the
        engine's target. A slower reversal needs less reverse strain: 0.010 at speed 0.1
        against 0.030 at speed 1 on eight 2,000-disc kc = 2e8 critical states at I = 1e-2
        (docs/physics.md section 8)."""
        in_range("speed", speed, 0.0, 1.0, low_open=True)
        target = engine.scene.lees_edwards.normal_stress
        engine.advance(1, observe=True)
        start = float(-engine.stress()[0, 1])
        rate = speed * self.shear_rate
        back = with_normal_stress(engine, target, shear_rate=-rate)
        steps = max(int(round(chunk / (self.shear_rate * back.scene.dt))), 1)
        reversed_strain = 0.0
        while reversed_strain < max_strain:
            back.advance(steps, observe=True)
            reversed_strain += steps * rate * back.scene.dt
            if -back.stress()[0, 1] <= fraction * start:
                break
        return with_normal_stress(back, target, shear_rate=self.shear_rate), reversed_strain

    def shear(self, engine: Engine, strain: float, samples: int) -> ShearRecord:
        """Shear ``engine`` (at its rate, > 0) by a further ``strain``: max(round(strain /
        (gamma_dot dt)), samples) steps, sampled every 1 / samples of them."""
        positive("strain", strain)
        samples = int(positive("samples", samples))
        rate = engine.scene.lees_edwards.shear_rate
        if not rate > 0.0:
            raise ParameterError("engine", f"an engine at shear rate {rate!r} 1/s",
                                 "a shearing engine (consolidate returns one at the cell's rate)")
        steps = max(int(round(strain / (rate * engine.scene.dt))), samples)
        series = engine.run(steps, sample_every=max(steps // samples, 1))
        time = np.array([row["time"] for row in series])
        origin = strain_origin(engine, float(time[0]))
        return ShearRecord(strain=rate * (time - origin),
                           tau=-np.array([row["stress_xy"] for row in series]),
                           sigma=np.array([row["stress_yy"] for row in series]),
                           height=np.array([row["box_height"] for row in series]),
                           extras={"coordination": np.array([row["coordination"]
                                                             for row in series])})


def periodic_shear_cell(model: ContactModel, *, sigma: float, particles: int = 200,
                        area_fraction: float = 0.82, seed: int = 0, kappa_s: float = 1e3,
                        inertial: float = 1e-3, effects: Effects = Effects(),
                        max_overlap: float = 1e-3,
                        integral_gain: float | None = 0.0,
                        steps_per_contact: float = DEFAULT_STEPS_PER_CONTACT) -> ShearCell:
    """A Lees-Edwards cell of ``particles`` discs (d = 3 +- 0.5 um, TiO2 density) at the
    normal stress ``sigma`` [Pa], sheared at the inertial number ``inertial``.

    ``model`` holds the physical stiffnesses; it is scaled to ``kappa_s``. The initial random
    packing (area fraction ``area_fraction``, overlaps below ``max_overlap`` d) is brought to
    sigma by the height servo while it shears. ``integral_gain``: of the height servo
    (:class:`~micro.dem.scene.LeesEdwards`; 0 proportional only, None the critically damped
    PI servo, which holds sigma_yy within 1 % in steady shear). ``steps_per_contact``: N_c of
    the time step dt = t_c / N_c (:class:`~micro.dem.scene.Scene`; below the default 50 with
    an AuditWarning, for a regime study of the step).
    """
    if not isinstance(model, ContactModel):
        raise ParameterError("model", model, "a ContactModel")
    positive("sigma", sigma)
    if int(particles) < 16:
        raise ParameterError("particles", particles, ">= 16 (a periodic cell of 4 x 4 discs)")
    in_range("area_fraction", area_fraction, 0.3, 0.9)
    packing, box = random_packing(int(particles), area_fraction, seed=seed,
                                  max_overlap=max_overlap)
    scaled, record = scale_for_shear(model, sigma=sigma, diameter=packing.mean_diameter,
                                     density=packing.density, thickness=packing.thickness,
                                     kappa_s=kappa_s, inertial=inertial)
    scene = Scene(packing, scaled, box, effects=effects,
                  lees_edwards=LeesEdwards(record.shear_rate, normal_stress=sigma,
                                           integral_gain=integral_gain),
                  steps_per_contact=steps_per_contact,
                  name=f"periodic-shear sigma={sigma:g}Pa")
    return ShearCell(scene, record, float(sigma))


def with_normal_stress(engine: Engine, sigma: float, shear_rate: float | None = None,
                       contact: ContactModel | None = None) -> Engine:
    """A new engine that continues ``engine``'s state with the height servo aiming at
    ``sigma`` [Pa], the shear rate ``shear_rate`` [1/s] (default: unchanged; 0 holds the cell
    still while the servo relaxes it to sigma) and optionally another contact model with the
    same sub-models (e.g. a temporary friction coefficient); same history, same clock, same dt."""
    scene = engine.scene
    le = scene.lees_edwards
    if le is None:
        raise ParameterError("engine", engine, "an engine of a Lees-Edwards cell")
    rate = le.shear_rate if shear_rate is None else float(shear_rate)
    servo = dataclasses.replace(le, shear_rate=rate, normal_stress=positive("sigma", sigma))
    new_scene = scene.replace(contact=contact or scene.contact, dt=scene.dt, lees_edwards=servo)
    return engine.continue_with(new_scene)   # the image velocity follows the new rate


def shear_record(series: list[dict], shear_rate: float) -> dict:
    """Strain gamma = gamma_dot t, sigma = sigma_yy and tau = -sigma_xy [Pa] of a time series."""
    time = np.array([row["time"] for row in series])
    return {"strain": shear_rate * (time - time[0]),
            "sigma": np.array([row["stress_yy"] for row in series]),
            "tau": -np.array([row["stress_xy"] for row in series]),
            "height": np.array([row["box_height"] for row in series]),
            "coordination": np.array([row["coordination"] for row in series])}
