"""The independent DEM runs of a yield locus, as module-level functions of plain specs: the
pipeline's, and those of every study that measures loci on the periodic shear cell
(``studies.yield_locus``, ``studies.cohesion_vs_adhesion``, ``studies.calibration``).

A spec (:class:`studies.runner.RunSpec`) holds everything a run depends on, so that the run
store can key it and any executor's worker can run it:

* ``preshear_run(spec)``: a periodic Lees-Edwards cell (:mod:`micro.scenes.periodic_shear`) of
  Luding's law (k1, k2, kc, f0, optional phi_f, restitution e) with Coulomb friction mu
  (k_t = 2/7 k1, :func:`micro.contact.presets.with_friction`) presheared at sigma_pre to steady
  state (:func:`micro.scenes.yield_test.presheared`); returns the checkpoint, the shear record,
  the steady-state detection, sigma_pre, the scaling record and the dimensionless groups.
* ``point_run(spec, checkpoint)``: one shear point from that checkpoint at sigma_sh
  (:func:`micro.scenes.yield_test.shear_point`).

:func:`yield_runs` maps a list of preshears, then the shear points of every one that reached a
steady state, through a :class:`studies.runner.Runner`, and gives each locus's runs as a
:class:`YieldRuns`.

A physical outcome that ends a run early - the DEM diverged, or the preshear reached no steady
state within ``max_strain`` - is a result, not an error: the run returns ``{"failed": why,
"cause": "diverged" | "max_strain"}`` (stored like any result, so a resumed study reports the
same). Every study reports it (the pipeline, the calibration, the Table 1 loci and the
cohesion against adhesion), none raises it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from micro.contact import LudingParameters
from micro.contact.presets import with_friction
from micro.dem.engine import Engine, SimulationDiverged
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.scenes.periodic_shear import ShearCell, periodic_shear_cell
from micro.scenes.yield_test import presheared, shear_point
from micro.validation import ParameterError
from studies.runner import Runner, RunSpec

#: the shear-point settings of every study (samples of the failure record, peak smoothing and
#: the drop that makes a peak; :func:`micro.scenes.yield_test.shear_point`)
POINT_SETTINGS = {"samples": 150, "smoothing": 0.03, "drop": 0.03}


def model_of(spec: dict):
    law = LudingParameters(k1=spec["k1"], k2=spec["k2"], kc=spec["kc"], f0=spec["f0"],
                           phi_f=spec.get("phi_f"), restitution=spec["restitution"])
    return with_friction(law, mu=spec["mu"])


def cell_of(spec: dict):
    return periodic_shear_cell(model_of(spec), sigma=spec["sigma_pre"],
                               particles=spec["particles"], seed=spec["seed"],
                               kappa_s=spec["kappa_s"], inertial=spec["inertial"])


def warm_up(spec: dict) -> None:
    """Compile (or load from the numba cache) the kernel of ``spec``'s scene in this process,
    so that parallel workers load it from the cache instead of compiling it each."""
    Engine(cell_of(spec).scene).advance(1)


def preshear_run(spec: dict) -> dict:
    cell = cell_of(spec)
    try:
        pre = presheared(cell, max_strain=spec["max_strain"])
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged during the preshear: {error}", "cause": "diverged"}
    except ParameterError as error:     # no steady state within max_strain (a physical outcome)
        if error.name != "max_strain":
            raise
        return {"failed": f"no steady state: {error}", "cause": "max_strain"}
    scene = Scene.from_json(pre.scene_json)
    probe = Engine(scene, state=State.from_arrays(scene, pre.arrays))
    probe.advance(1, observe=True)
    groups = probe.dimensionless_groups(stress=pre.sigma_pre)
    return {"scene_json": pre.scene_json, "arrays": pre.arrays,
            "record": {k: np.asarray(v) for k, v in pre.record.items()},
            "steady": asdict(pre.steady), "sigma_pre": pre.sigma_pre, "seconds": pre.seconds,
            "scaling": cell.scaling.to_dict(),
            "dimensionless_groups": {k: float(v) for k, v in groups.items()}}


def point_run(spec: dict, checkpoint: dict) -> dict:
    try:
        cell = ShearCell.from_scene(Scene.from_json(checkpoint["scene_json"]))
        point = shear_point(cell, checkpoint["arrays"], spec["sigma"],
                            spec["failure_strain"], spec["samples"], spec["smoothing"],
                            spec["drop"])
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged at sigma_sh = {spec['sigma']:.0f} Pa: {error}",
                "cause": "diverged", "target_sigma": float(spec["sigma"])}
    return asdict(point)


def preshear_spec(*, k1, k2, kc, f0, mu, particles, seed, inertial, sigma_pre,
                  restitution=0.5, kappa_s=1e3, max_strain=2.0, **extra) -> RunSpec:
    """The spec of one preshear (``extra``: e.g. ``phi_f``, which the pipeline's fitted law
    has)."""
    return RunSpec("preshear", preshear_run, dict(
        k1=k1, k2=k2, kc=kc, f0=f0, mu=mu, restitution=restitution, particles=particles,
        seed=seed, inertial=inertial, kappa_s=kappa_s, sigma_pre=sigma_pre,
        max_strain=max_strain, **extra))


def point_spec(preshear: RunSpec, sigma: float, failure_strain: float, **settings) -> RunSpec:
    """The spec of one shear point at ``sigma`` [Pa] from ``preshear`` (named by its key);
    ``settings`` override :data:`POINT_SETTINGS`."""
    return RunSpec("point", point_run, {"preshear": preshear.key, "sigma": sigma,
                                        "failure_strain": failure_strain,
                                        **POINT_SETTINGS, **settings})


@dataclass(frozen=True)
class YieldRuns:
    """The stored runs of one yield test: the preshear result, its shear-point results (empty
    after a failed preshear) and the seconds they took in their workers (the points summed)."""

    pre: dict
    points: list
    preshear_seconds: float
    points_seconds: float

    @property
    def ok(self) -> bool:
        return "failed" not in self.pre and all("failed" not in p for p in self.points)

    @property
    def preshear(self) -> tuple[float, float]:
        """(sigma_pre, tau_pre) [Pa]."""
        return (self.pre["sigma_pre"], self.pre["steady"]["tau"])

    @property
    def steady_strain(self) -> float:
        return self.pre["steady"]["strain"]

    @property
    def shear_points(self) -> list[tuple[float, float]]:
        return [(p["sigma"], p["tau"]) for p in self.points]

    @property
    def record(self) -> dict:
        return self.pre["record"]

    def preshear_engine(self) -> Engine:
        """An engine at the preshear end state (for export or further runs)."""
        scene = Scene.from_json(self.pre["scene_json"])
        return Engine(scene, state=State.from_arrays(scene, self.pre["arrays"]))


def yield_runs(runner: Runner, preshears: list[RunSpec], fractions, failure_strain: float,
               **settings) -> list[YieldRuns]:
    """All ``preshears``, then the shear points at ``fractions`` x sigma_pre of every one that
    reached a steady state (``settings``: of :func:`point_spec`), through ``runner`` (the
    kernel compiled here first if any preshear is to be computed); one :class:`YieldRuns` per
    preshear, in order."""
    runner.expect(len(preshears) * (1 + len(fractions)))
    pres = runner.map(preshears, prepare=lambda: warm_up(preshears[0].params))
    specs, arguments, owner = [], [], []
    for k, (spec, pre) in enumerate(zip(preshears, pres)):
        if "failed" in pre:
            runner.skip(len(fractions))
            continue
        checkpoint = {"scene_json": pre["scene_json"], "arrays": pre["arrays"]}
        for fraction in fractions:
            point = point_spec(spec, fraction * spec.params["sigma_pre"], failure_strain,
                               **settings)
            specs.append(point)
            arguments.append((point.params, checkpoint))
            owner.append(k)
    done = runner.map(specs, arguments)
    out = []
    for k, (spec, pre) in enumerate(zip(preshears, pres)):
        mine = [j for j, o in enumerate(owner) if o == k]
        out.append(YieldRuns(pre=pre, points=[done[j] for j in mine],
                             preshear_seconds=pre.get("seconds", runner.seconds(spec)),
                             points_seconds=float(sum(runner.seconds(specs[j]) for j in mine))))
    return out

