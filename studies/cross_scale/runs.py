"""The DEM biaxial tests the continuum predicts, as stored runs (:class:`studies.runner.RunSpec`).

``biaxial_run(spec)``: one biaxial box (:mod:`micro.scenes.biaxial`: smooth servo side walls,
rough platens unless ``platen_friction`` = 0) of Luding's law with Coulomb friction, filled at
``area_fraction`` (the periodic cell's critical-state area fraction: the packing starts in the
state the shear test measured) with every effect of the law on, consolidated isotropically at
the stress ``consolidation`` (the check's choice: the steady-state major principal stress
sigma_1 of the shear test, or its sigma_pre) until the box is at rest, unloaded isotropically
to sigma_3 (0: the side walls follow the packing without pushing, an unconfined test) and held
still. Both rests run under proportional servos: with the box's PI servos a 1,000-disc box
unloaded to 600 Pa came to no rest in 1.2 million steps in two of four seeds (one held its
side walls at 3-18 Pa for 12,000 contact times, the other's sigma_1 swung +-10 % with a period
of 8,000), while the proportional servos of the same box settle to 600 Pa on every wall within
5 chunks of 400 contact times. The compression has the PI servos back (against the lag behind
the lateral dilation, :mod:`micro.scenes.biaxial`).

Then a quasi-static **small-strain probe**: the box at rest is read (:func:`wall_reading`,
sigma_1, sigma_3 and area averaged over the last of the hold), compressed by ``probe_strain``
at the test's rate, held still until at rest again and read again; the two readings give the
plane-strain moduli (:func:`homogenize.dilatancy.plane_strain_moduli`; a probe at the shear
rate alone would read the inertia of the starting wall: at I = 1e-3 sigma_1 jumps by a third
of sigma_3 within 5e-5 strain on 100 discs, then falls). Then the compression to
``axial_strain`` in all. The result holds the axial and volumetric strain, sigma_1 and sigma_3
from the walls and the interior, the probe's readings (``probe``: axial strain, volumetric
strain, sigma_1, sigma_3 before and after), the area fraction before the compression, the
consolidation's steps and the dimensionless groups. A diverged run is a result
(``{"failed": why, "cause": "diverged"}``), as is a box that does not come to rest
(``"cause": "consolidation"``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from micro.dem.engine import SimulationDiverged
from micro.scenes.biaxial import BOTTOM, LEFT, RIGHT, TOP, biaxial_box
from studies.pipeline.runs import model_of
from studies.runner import RunSpec

#: the consolidation is at rest when the box area changes by less than this over a chunk of
#: CONSOLIDATION_CONTACTS contact times and every servo is within STRESS_TOLERANCE of its target
AREA_TOLERANCE = 2e-4
STRESS_TOLERANCE = 0.02
CONSOLIDATION_CONTACTS = 400.0
MAX_CHUNKS = 60


def biaxial_spec(*, k1, k2, kc, f0, mu, particles, seed, inertial, consolidation, sigma_3,
                 area_fraction, restitution=0.5, kappa_s=1e3, probe_strain=2e-4,
                 axial_strain=0.06, samples=60, platen_friction=None, **extra) -> RunSpec:
    """The spec of one biaxial test (module docstring); stresses in Pa; ``platen_friction``
    of :func:`micro.scenes.biaxial.biaxial_box` (None: rough platens, the particles' law; 0:
    smooth); ``extra``: e.g. ``phi_f`` of a fitted law (:func:`studies.pipeline.runs.model_of`)."""
    return RunSpec("biaxial", biaxial_run, dict(
        k1=k1, k2=k2, kc=kc, f0=f0, mu=mu, restitution=restitution, particles=particles,
        seed=seed, inertial=inertial, kappa_s=kappa_s, consolidation=float(consolidation),
        sigma_3=float(sigma_3), area_fraction=float(area_fraction),
        probe_strain=probe_strain, axial_strain=axial_strain, samples=samples,
        **({} if platen_friction is None else {"platen_friction": float(platen_friction)}),
        **extra))


def _box_area(state) -> float:
    return float((-state.wall_offset[TOP] - state.wall_offset[BOTTOM])
                 * (-state.wall_offset[RIGHT] - state.wall_offset[LEFT]))


def _at_rest(box, engine, sigma) -> tuple[bool, int]:
    """Hold ``engine`` in chunks of :data:`CONSOLIDATION_CONTACTS` contact times until the box
    is at rest: the box area (read as :func:`wall_reading` averages it) changes by less than
    :data:`AREA_TOLERANCE` from one chunk to the next and the mean sigma_1 and sigma_3 of the
    chunk are within :data:`STRESS_TOLERANCE` of ``sigma`` [Pa] (not checked at sigma = 0);
    (reached, steps)."""
    chunk = int(CONSOLIDATION_CONTACTS * engine.scene.steps_per_contact)
    area = _box_area(engine.state)
    for k in range(1, MAX_CHUNKS + 1):
        sigma_1, sigma_3, now = wall_reading(box, engine, chunk)
        settled = abs(now - area) <= AREA_TOLERANCE * now
        held = sigma <= 0 or max(abs(sigma_1 - sigma), abs(sigma_3 - sigma)) \
            <= STRESS_TOLERANCE * sigma
        if settled and held:
            return True, k * chunk
        area = now
    return False, MAX_CHUNKS * chunk


def wall_reading(box, engine, steps: int, pieces: int = 8) -> np.ndarray:
    """Hold ``engine`` for ``steps`` steps and read (sigma_1 on the top wall, sigma_3 the
    mean of the side walls [Pa], box area [m^2]) averaged over the last half of ``pieces``
    observations."""
    rows = []
    for _ in range(pieces):
        box.consolidate(engine, max(1, steps // pieces))
        stress = engine.wall_stress()[:, 0]
        rows.append((stress[TOP], 0.5 * (stress[LEFT] + stress[RIGHT]),
                     _box_area(engine.state)))
    return np.mean(rows[pieces // 2:], axis=0)


def with_integral_gain(engine, gain):
    """A new engine continuing ``engine`` with every wall servo's integral gain set to
    ``gain`` (0: proportional only; None: the critically damped PI of the box)."""
    scene = engine.scene
    walls = tuple(w if w.servo is None else
                  dataclasses.replace(w, servo=dataclasses.replace(w.servo, integral_gain=gain))
                  for w in scene.walls)
    return engine.continue_with(scene.replace(walls=walls))


def biaxial_run(spec: dict) -> dict:
    box = biaxial_box(model_of(spec), sigma_3=spec["consolidation"], particles=spec["particles"],
                      seed=spec["seed"], kappa_s=spec["kappa_s"], inertial=spec["inertial"],
                      area_fraction=spec["area_fraction"],
                      platen_friction=spec.get("platen_friction"))
    try:
        # the rests under proportional servos, the compression under the PI ones (module
        # docstring)
        engine = with_integral_gain(box.engine(), 0.0)
        consolidated, steps = _at_rest(box, engine, spec["consolidation"])
        if not consolidated:
            return {"failed": f"the box was not at rest at the consolidation stress after "
                              f"{steps} steps",
                    "cause": "consolidation"}
        engine = box.with_normal_stress(engine, spec["sigma_3"])
        unloaded, more = _at_rest(box, engine, spec["sigma_3"])
        if not unloaded:
            return {"failed": f"the box was not at rest at sigma_3 after {more} steps",
                    "cause": "consolidation"}
        engine = with_integral_gain(engine, None)
        state = engine.state
        area_fraction = float(np.pi * np.sum(state.radius ** 2) / _box_area(state))
        hold = int(CONSOLIDATION_CONTACTS * engine.scene.steps_per_contact)
        before = wall_reading(box, engine, hold)
        height = -state.wall_offset[TOP] - state.wall_offset[BOTTOM]
        box.shear(engine, spec["probe_strain"], 4)
        after = wall_reading(box, engine, 2 * hold)
        probed = 1.0 - (-state.wall_offset[TOP] - state.wall_offset[BOTTOM]) / height
        record = box.shear(engine, spec["axial_strain"] - spec["probe_strain"],
                           spec["samples"])
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged at sigma_3 = {spec['sigma_3']:.0f} Pa: {error}",
                "cause": "diverged"}
    engine.advance(1, observe=True)
    groups = engine.dimensionless_groups(stress=max(spec["consolidation"], 1e-300))
    return {"axial_strain": record.strain, "height": record.height,
            **{key: np.asarray(value) for key, value in record.extras.items()},
            "probe": {"axial_strain": np.array([0.0, probed]),
                      "volumetric_strain": 1.0 - np.array([before[2], after[2]]) / before[2],
                      "sigma_1": np.array([before[0], after[0]]),
                      "sigma_3": np.array([before[1], after[1]])},
            "area_fraction": area_fraction,
            "consolidation_steps": steps + more, "scene_json": box.scene.to_json(),
            "arrays": engine.state.arrays(), "scaling": box.scaling.to_dict(),
            "dimensionless_groups": {k: float(v) for k, v in groups.items()}}
