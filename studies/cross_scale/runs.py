"""The DEM biaxial tests the continuum predicts, as stored runs (:class:`studies.runner.RunSpec`).

``biaxial_run(spec)``: one biaxial box (:mod:`micro.scenes.biaxial`: smooth servo side walls,
rough platens) of Luding's law with Coulomb friction, filled at ``area_fraction`` (the
periodic cell's critical-state area fraction: the packing starts in the state the shear test
measured) with every effect of the law on, consolidated isotropically at sigma_pre (the shear
test's preshear stress) until the box is at rest, unloaded isotropically to sigma_3 (0: the side
walls follow the packing without pushing, an unconfined test) and held still. Then a
quasi-static **small-strain probe**: the box at rest is read (:func:`wall_reading`, sigma_1,
sigma_3 and area averaged over the last of the hold), compressed by ``probe_strain`` at the
test's rate, held still until at rest again and read again; the two readings give the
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


def biaxial_spec(*, k1, k2, kc, f0, mu, particles, seed, inertial, sigma_pre, sigma_3,
                 area_fraction, restitution=0.5, kappa_s=1e3, probe_strain=2e-4,
                 axial_strain=0.06, samples=60) -> RunSpec:
    """The spec of one biaxial test (module docstring); stresses in Pa."""
    return RunSpec("biaxial", biaxial_run, dict(
        k1=k1, k2=k2, kc=kc, f0=f0, mu=mu, restitution=restitution, particles=particles,
        seed=seed, inertial=inertial, kappa_s=kappa_s, sigma_pre=float(sigma_pre),
        sigma_3=float(sigma_3), area_fraction=float(area_fraction),
        probe_strain=probe_strain, axial_strain=axial_strain, samples=samples))


def _box_area(state) -> float:
    return float((-state.wall_offset[TOP] - state.wall_offset[BOTTOM])
                 * (-state.wall_offset[RIGHT] - state.wall_offset[LEFT]))


def _at_rest(box, engine, sigma) -> tuple[bool, int]:
    """Hold ``engine`` in chunks until the box is at rest (module constants); (reached,
    steps)."""
    chunk = int(CONSOLIDATION_CONTACTS * engine.scene.steps_per_contact)
    area = _box_area(engine.state)
    for k in range(1, MAX_CHUNKS + 1):
        box.consolidate(engine, chunk)
        now = _box_area(engine.state)
        stress = np.abs(engine.wall_stress()[[TOP, LEFT, RIGHT], 0])
        settled = abs(now - area) <= AREA_TOLERANCE * now
        held = np.all(np.abs(stress - sigma) <= STRESS_TOLERANCE * max(sigma, 1e-300)) \
            if sigma > 0 else True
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


def biaxial_run(spec: dict) -> dict:
    box = biaxial_box(model_of(spec), sigma_3=spec["sigma_pre"], particles=spec["particles"],
                      seed=spec["seed"], kappa_s=spec["kappa_s"], inertial=spec["inertial"],
                      area_fraction=spec["area_fraction"])
    try:
        engine = box.engine()
        consolidated, steps = _at_rest(box, engine, spec["sigma_pre"])
        if not consolidated:
            return {"failed": f"the box was not at rest at sigma_pre after {steps} steps",
                    "cause": "consolidation"}
        engine = box.with_normal_stress(engine, spec["sigma_3"])
        unloaded, more = _at_rest(box, engine, spec["sigma_3"])
        if not unloaded:
            return {"failed": f"the box was not at rest at sigma_3 after {more} steps",
                    "cause": "consolidation"}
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
    groups = engine.dimensionless_groups(stress=max(spec["sigma_pre"], 1e-300))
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
