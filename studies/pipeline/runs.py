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

The replicated shear test (:mod:`micro.scenes.replicated_test`) as stored runs:

* ``critical_preshear_run(spec)``: one preparation (the cell of ``spec``'s seed) presheared to
  a critical state, with its snapshots
  (:func:`micro.scenes.replicated_test.preshear_to_critical_state`);
* ``curve_run(spec, checkpoint)``: one shear curve from one snapshot at one sigma_sh
  (:func:`micro.scenes.replicated_test.shear_curve`).

:func:`replicated_runs` maps the preparations of every locus, then all their curves, through a
runner and assembles each locus's :class:`ReplicatedRuns`.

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

import math
from dataclasses import asdict, dataclass

import numpy as np

from homogenize.yield_locus import evaluate
from micro.cli import one_line
from micro.contact import LudingParameters
from micro.contact.presets import with_friction
from micro.contact.timestep import DEFAULT_STEPS_PER_CONTACT
from micro.dem.arrays import contact_arrays
from micro.dem.engine import Engine, SimulationDiverged
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.scenes.periodic_shear import ShearCell, periodic_shear_cell
from micro.scenes.protocol import CriticalState
from micro.scenes.replicated_test import (ReplicatedTest, ShearCurve, SteadyPreshear, assemble,
                                          check_targets, continued_preshear,
                                          preshear_to_critical_state, shear_curve)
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
    """The periodic cell of a spec; ``integral_gain`` of the height servo if the spec has one
    (the replicated test's: None, the PI servo), else proportional control; the time step's
    ``steps_per_contact`` N_c if the spec has one, else the default 50."""
    return periodic_shear_cell(model_of(spec), sigma=spec["sigma_pre"],
                               particles=spec["particles"], seed=spec["seed"],
                               kappa_s=spec["kappa_s"], inertial=spec["inertial"],
                               integral_gain=spec.get("integral_gain", 0.0),
                               steps_per_contact=spec.get("steps_per_contact",
                                                          DEFAULT_STEPS_PER_CONTACT))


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



# ------------------------------------------------------------------ the replicated shear test
#: the replicated test's settings of every study (docs/physics.md section 8, "The replicated
#: shear test"): snapshots 0.2 strain apart, a 1.0 strain critical-state window after at least
#: 1.0 strain with 5 blocks, the PI height servo (integral gain None: g / 4), 100 contact times
#: of rest at sigma_sh, 0.15 strain of shear and the failure window 0.03-0.12 fixed in advance
REPLICATED_SETTINGS = {"snapshot_spacing": 0.2, "max_strain": 4.0, "critical_window": 1.0,
                       "min_strain": 1.0, "min_blocks": 5, "integral_gain": None}
#: the quick mode's shorter critical-state test (a 0.6 strain window after at least 0.6 with 3
#: blocks: a chain check in small cells, not a measurement)
QUICK_CRITICAL = {"critical_window": 0.6, "min_strain": 0.6, "min_blocks": 3}
CURVE_SETTINGS = {"failure_strain": 0.15, "samples": 60, "relax_contacts": 100.0,
                  "unload_speed": 1.0}
FAILURE_WINDOW = (0.03, 0.12)


def critical_preshear_spec(*, k1, k2, kc, f0, mu, particles, seed, inertial, sigma_pre,
                           snapshots, restitution=0.5, kappa_s=1e3, **settings) -> RunSpec:
    """The spec of one preparation of a replicated test (``settings`` override
    :data:`REPLICATED_SETTINGS`)."""
    return RunSpec("critical_preshear", critical_preshear_run, dict(
        k1=k1, k2=k2, kc=kc, f0=f0, mu=mu, restitution=restitution, particles=particles,
        seed=seed, inertial=inertial, kappa_s=kappa_s, sigma_pre=sigma_pre,
        snapshots=snapshots, **{**REPLICATED_SETTINGS, **settings}))


def critical_preshear_run(spec: dict) -> dict:
    cell = cell_of(spec)
    try:
        steady = preshear_to_critical_state(
            cell, snapshots=spec["snapshots"], snapshot_spacing=spec["snapshot_spacing"],
            max_strain=spec["max_strain"], critical_window=spec["critical_window"],
            min_strain=spec["min_strain"], min_blocks=spec["min_blocks"])
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged during the preshear: {error}", "cause": "diverged"}
    except ParameterError as error:     # no critical state within max_strain (a result)
        if error.name != "max_strain":
            raise
        return {"failed": f"no critical state: {error}", "cause": "max_strain"}
    sigma_pre = float(steady.sigma.mean())
    packings = [packing_measures(cell.engine(arrays)) for arrays in steady.snapshots]
    probe = cell.engine(steady.snapshots[0])
    probe.advance(1, observe=True)
    groups = probe.dimensionless_groups(stress=sigma_pre)
    return {"scene_json": cell.scene.to_json(), "critical": asdict(steady.critical),
            "snapshots": {str(k): arrays for k, arrays in enumerate(steady.snapshots)},
            "steady": {"strain": steady.strain, "tau": steady.tau, "sigma": steady.sigma},
            "packing": {key: np.array([m[key] for m in packings]) for key in packings[0]},
            "sigma_pre": sigma_pre, "scaling": cell.scaling.to_dict(),
            "dimensionless_groups": {k: float(v) for k, v in groups.items()}}


def packing_measures(engine: Engine) -> dict:
    """The packing of a periodic cell's state after one observed step (forces in N, repulsion
    positive, over the particle contacts): the mean normal contact force (adhesive contacts
    with their sign), the mean of the compressive ones, the mean **consolidation force** (the
    largest load each contact has carried, k1 delta_max - f0 on the loading branch of a law
    with a history maximum delta_max, clipped at 0; for a law without history the compressive
    force now), the coordination number Z [-] and the area fraction
    phi = sum pi r^2 / (L_x L_y) [-]."""
    engine.advance(1, observe=True)
    arrays = contact_arrays(engine)
    branch = arrays["branch"]
    normal_force = np.einsum("ij,ij->i", arrays["forces"], branch) / np.linalg.norm(branch,
                                                                                     axis=1)
    compressive = np.maximum(normal_force, 0.0)
    state, law = engine.state, engine.scene.contact.normal
    if state.delta_max is not None and normal_force.size:
        active = np.flatnonzero(engine.record[:, 3] >= 0)
        consolidation = np.maximum(law.k1 * state.delta_max[active] - law.f0, 0.0)
    else:
        consolidation = compressive
    width, height = state.box_length

    def mean(values):
        return float(values.mean()) if values.size else 0.0

    return {"mean_normal_force": mean(normal_force), "mean_compressive_force": mean(compressive),
            "mean_consolidation_force": mean(consolidation),
            "coordination": float(engine.coordination()),
            "area_fraction": float(np.pi * np.sum(state.radius ** 2) / (width * height))}


def curve_spec(preshear: RunSpec, snapshot: int, sigma: float, **settings) -> RunSpec:
    """The spec of one shear curve at ``sigma`` [Pa] from snapshot ``snapshot`` of the
    preparation ``preshear`` (``settings`` override :data:`CURVE_SETTINGS`; ``reference=True``:
    the continued preshear of :func:`micro.scenes.replicated_test.continued_preshear`, its
    ``failure_strain`` and ``samples`` only)."""
    return RunSpec("curve", curve_run, {"preshear": preshear.key, "snapshot": snapshot,
                                        "sigma": float(sigma), **CURVE_SETTINGS, **settings})


def curve_run(spec: dict, checkpoint: dict) -> dict:
    cell = ShearCell.from_scene(Scene.from_json(checkpoint["scene_json"]))
    try:
        if spec.get("reference"):
            curve = continued_preshear(cell, checkpoint["arrays"],
                                       failure_strain=spec["failure_strain"],
                                       samples=spec["samples"])
        else:
            curve = shear_curve(cell, checkpoint["arrays"], spec["sigma"],
                                failure_strain=spec["failure_strain"], samples=spec["samples"],
                                relax_contacts=spec["relax_contacts"],
                                unload_speed=spec["unload_speed"])
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged at sigma_sh = {spec['sigma']:.0f} Pa: {error}",
                "cause": "diverged"}
    return {"strain": curve.strain, "tau": curve.tau, "sigma": curve.sigma,
            "height": curve.height, "reversed_strain": curve.reversed_strain}


def steady_preshear(result: dict) -> SteadyPreshear:
    """The :class:`SteadyPreshear` of a stored ``critical_preshear_run`` result."""
    snapshots = result["snapshots"]
    return SteadyPreshear(critical=CriticalState(**result["critical"]),
                          snapshots=tuple(snapshots[str(k)] for k in range(len(snapshots))),
                          **{k: np.asarray(v) for k, v in result["steady"].items()})


@dataclass(frozen=True)
class ReplicatedRuns:
    """The stored runs of one replicated test: the preparations' results (failed ones
    included, as results), and either the assembled :class:`ReplicatedTest` or why there is
    none (``failed``); ``seconds``: the runs' worker seconds summed; ``curves``: per target
    (the shear sigmas, then the control) the :class:`ShearCurve` s of the good preparations,
    preparation by preparation, snapshot by snapshot (None without a test); ``references``: the
    continued preshears in the same order, if the test had them."""

    preparations: list
    test: ReplicatedTest | None
    failed: str | None
    seconds: float
    curves: list | None = None
    references: list | None = None

    @property
    def good(self) -> list:
        return [p for p in self.preparations if "failed" not in p]

    def packing(self) -> dict:
        """The good preparations' packing measures (:func:`packing_measures`: mean normal and
        consolidation force [N], coordination number, area fraction), averaged over the
        preparations and their snapshots."""
        return {key: float(np.mean([p["packing"][key] for p in self.good]))
                for key in self.good[0]["packing"]}


def replicated_runs(runner: Runner, loci: list[list[RunSpec]], shear_fractions, *,
                    failure_window=FAILURE_WINDOW, references: bool = False,
                    **settings) -> list[ReplicatedRuns]:
    """The replicated tests of ``loci`` (per locus its preparations' ``critical_preshear``
    specs, one sigma_pre): every preparation, then one curve per good preparation, snapshot
    and target (``shear_fractions`` x sigma_pre, then the control at sigma_pre, then with
    ``references`` the continued preshear that reads tau_pre by the points' statistic;
    ``settings`` of :func:`curve_spec`), all through ``runner``; a locus whose preparations
    all failed, or one of whose curves diverged, is reported in ``failed``. A failed
    preparation is left out of its locus (and its reason kept)."""
    flat = [spec for specs in loci for spec in specs]
    for specs in loci:
        if len({spec.params["sigma_pre"] for spec in specs}) != 1 or \
                len({spec.params["snapshots"] for spec in specs}) != 1:
            raise ParameterError("loci", [spec.params for spec in specs],
                                 "preparations of one sigma_pre and one snapshot count")
    groups = len(shear_fractions) + 1 + bool(references)
    per_prep = [spec.params["snapshots"] * groups for spec in flat]
    runner.expect(len(flat) + sum(per_prep))
    pres = runner.map(flat, prepare=lambda: warm_up(flat[0].params))
    specs, arguments, owner = [], [], []
    for k, (spec, pre) in enumerate(zip(flat, pres)):
        if "failed" in pre:
            runner.skip(per_prep[k])
            continue
        sigma_pre = spec.params["sigma_pre"]
        targets = check_targets([f * sigma_pre for f in shear_fractions], sigma_pre)
        for t, target in enumerate(targets + ([sigma_pre] if references else [])):
            for snapshot in range(spec.params["snapshots"]):
                specs.append(curve_spec(spec, snapshot, target, **settings)
                             if t < len(targets) else
                             curve_spec(spec, snapshot, target, reference=True,
                                        **{key: value for key, value in settings.items()
                                           if key in ("failure_strain", "samples")}))
                arguments.append((specs[-1].params,
                                  {"scene_json": pre["scene_json"],
                                   "arrays": pre["snapshots"][str(snapshot)]}))
                owner.append((k, t, snapshot))
    done = runner.map(specs, arguments)
    out, first = [], 0
    for specs_of_locus in loci:
        indices = range(first, first + len(specs_of_locus))
        first += len(specs_of_locus)
        preparations = [pres[k] for k in indices]
        good = [k for k in indices if "failed" not in pres[k]]
        mine = [j for j, o in enumerate(owner) if o[0] in good]
        seconds = float(sum(runner.seconds(flat[k]) for k in indices)
                        + sum(runner.seconds(specs[j]) for j in mine))
        failed = next((done[j]["failed"] for j in mine if "failed" in done[j]), None)
        if not good:
            failed = "every preparation failed: " + "; ".join(p["failed"] for p in preparations)
        if failed is not None:
            out.append(ReplicatedRuns(preparations, None, failed, seconds))
            continue
        sigma_pre = specs_of_locus[0].params["sigma_pre"]
        targets = check_targets([f * sigma_pre for f in shear_fractions], sigma_pre)
        curves = [[_curve(done[j]) for j in mine if owner[j][1] == t]
                  for t in range(len(targets) + bool(references))]
        test = assemble([steady_preshear(pres[k]) for k in good], curves[:len(targets)],
                        targets, failure_window=failure_window,
                        references=curves[len(targets)] if references else None,
                        seconds=seconds)
        out.append(ReplicatedRuns(preparations, test, None, seconds, curves[:len(targets)],
                                  curves[len(targets)] if references else None))
    return out


#: how far above the line through the points the preshear point may lie and still get the
#: fallback circle, in combined standard errors (:func:`evaluate_replicated`)
ABOVE_ERRORS = 3.0


def evaluate_replicated(test: ReplicatedTest, *, above_tolerance: float | None = None):
    """(locus, None) or (None, why not): :func:`homogenize.yield_locus.evaluate` of a
    replicated test, the points' (packings, snapshots) values as replicates, with
    ``common_seeds`` and the packings' tau_pre when there are >= 2 packings (docs/homogenize.md
    "Bootstrap intervals"). The preshear point may lie up to ``above_tolerance`` [Pa] above
    the line (default :data:`ABOVE_ERRORS` combined standard errors of the test) and get the
    fallback circle; a rejected locus is a result (why), not an error."""
    common = test.points[0].values.shape[0] >= 2
    # one packing of one snapshot: no replicates, the t intervals from the points' scatter
    replicates = test.replicates() if test.control.n >= 2 else None
    if above_tolerance is None:
        spread = test.preshear_spread
        above_tolerance = ABOVE_ERRORS * spread if spread else 0.0
    try:
        return evaluate((test.sigma_pre, test.tau_pre), test.shear_points,
                        replicates=replicates, common_seeds=common,
                        preshear_replicates=np.array(test.tau_pre_values) if common else None,
                        above_tolerance=above_tolerance), None
    except ValueError as error:         # homogenize's checks: the locus is rejected
        return None, f"locus rejected: {one_line(error)}"


def _curve(result: dict) -> ShearCurve:
    return ShearCurve(strain=np.asarray(result["strain"]), tau=np.asarray(result["tau"]),
                      sigma=np.asarray(result["sigma"]),
                      height=None if result.get("height") is None
                      else np.asarray(result["height"]),
                      reversed_strain=math.nan if result["reversed_strain"] is None
                      else float(result["reversed_strain"]))  # NaN is stored as null
