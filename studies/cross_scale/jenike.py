"""The DEM Jenike shear test the continuum predicts (docs/cross_scale.md section 6), as stored
runs (:class:`studies.runner.RunSpec`), and its FEM prediction.

``jenike_run(spec)``: one 2D Jenike cell (:mod:`micro.scenes.jenike`: smooth side walls of
their own frictionless, non-adhesive law, rough lid and base with the particles' law, the
upper ring fixed vertically, the PI lid servo) of Luding's law with Coulomb friction:

1. filled below jamming and consolidated under the real law, adhesion on, at sigma_pre
   (:func:`micro.scenes.jenike_preparation.consolidation_cell` and ``settle``: the loose fill
   of the law's own consolidation, not a packing of a chosen porosity);
2. the lid servo set to the shear's (relaxation SHEAR_SERVO_CONTACTS t_c, speed limit
   SHEAR_LID_SPEED d / t_c: the consolidation's 1e-3 d / t_c is about the lid speed a
   dilating band asks for at I = 1e-2), then presheared by ``preshear_travel`` d at
   sigma_pre (the travel is stated, not tested for a critical state: the cell has no
   periodic steady state to detect on, its band forms and moves);
3. from the end state, for each sigma_sh = ``fractions`` x sigma_pre, the steps of the
   periodic test it is compared with (its ``relax_contacts`` and ``unload_speed``, defaults
   those of :data:`studies.pipeline.runs.CURVE_SETTINGS`): the shear stress unloaded by
   driving the ring back at ``unload_speed`` times the drive speed until tau <= 5 % of its
   start (:meth:`micro.scenes.jenike.JenikeCell.unload`), the lid aimed at sigma_sh,
   ``relax_contacts`` contact times with the ring at rest, then ``shear_travel`` d of shear.

The result holds per point the ring travel u [m] from the start of the shear, tau, sigma_lid
[Pa] and the lid height [m], the reverse travel of the unload, the geometry (W, the lid height
before the shear) and the dimensionless groups. A diverged run is a result (``failed``).

**Readings** (fixed in advance): the failure stress is the mean tau over the travel window
WINDOW_DIAMETERS = 1-3 d of the shear at sigma_sh (the band of the cell is 5-8 d high,
docs/results.md section 5, so the window spans band strains of about 0.15-0.6), sigma the
mean lid stress over it; the **lid rise rate** dh/du [-] is the least-squares slope of the lid
height against u over the same window (the dilatancy of the band: tan psi of a band in simple
shear). Both per seed, then mean and Student-t interval over the seeds.

**Prediction** (:func:`jenike_predictions`): :func:`macro.shear_cell.run_shear_cell` with
Mohr-Coulomb (c, phi, psi) from the periodic test's Davis reading and the elastic constants of
the check, in a split box W wide and as high as the DEM packing, smooth side walls (u_x
prescribed, u_y free: the DEM cell's frictionless ring walls), the lid and base rough, the lid
under the measured mean lid stress, sheared to the end of the DEM's reading window (or the
FEM's plateau, if later); the prediction is the box's limit tau and its lid rise rate over
the last 20 % of the displacement (tan psi in the flow limit, the test of
``tests/macro/test_macro_shear_cell.py``). Intervals: the packings' closed forms (the Davis
value c_h + sigma tan phi_h and tan psi per packing) scaled by the FEM's ratio to the central
closed form; the mesh allowance is the change from ny / 2 to ny elements. The rule of the
verdict is the biaxial one (:func:`studies.cross_scale.analysis.verdict`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from macro.materials import MohrCoulomb
from macro.shear_cell import SplitBox, default_displacement, run_shear_cell
from micro.dem.engine import SimulationDiverged
from micro.scenes.jenike import JenikeCell
from micro.scenes.jenike_preparation import LID_SPEED, consolidation_cell, settle
from studies.cross_scale.analysis import mean_interval, replicate_interval, verdict
from studies.pipeline.runs import CURVE_SETTINGS, model_of
from studies.runner import RunSpec

#: the lid servo during the shear: relaxation [t_c] and speed limit [d / t_c] (jenike_cell's)
SHEAR_SERVO_CONTACTS = 2.0
SHEAR_LID_SPEED = 1e-2
#: the travel window [d] of the readings, from the start of the shear at sigma_sh
WINDOW_DIAMETERS = (1.0, 3.0)
#: the unload stops when tau <= this fraction of its start, or after UNLOAD_MAX_TRAVEL d
UNLOAD_FRACTION = 0.05
UNLOAD_MAX_TRAVEL = 1.0
#: readings per mean diameter of travel
SAMPLES_PER_DIAMETER = 20


def jenike_spec(*, k1, k2, kc, f0, mu, particles, seed, inertial, sigma_pre, fractions,
                preshear_travel, shear_travel, restitution=0.5, kappa_s=1e3,
                relax_contacts=CURVE_SETTINGS["relax_contacts"],
                unload_speed=CURVE_SETTINGS["unload_speed"], **extra) -> RunSpec:
    """The spec of one Jenike test (module docstring); stresses in Pa, travels in mean
    diameters, the rest in contact times, the unload's drive speed as a fraction of the
    drive's; ``extra``: e.g. ``phi_f`` of a fitted law (:func:`studies.pipeline.runs.model_of`)."""
    if shear_travel < WINDOW_DIAMETERS[1]:
        raise ValueError(f"shear_travel = {shear_travel!r} d must reach the end of the reading "
                         f"window, {WINDOW_DIAMETERS[1]:g} d")
    return RunSpec("jenike", jenike_run, dict(
        k1=k1, k2=k2, kc=kc, f0=f0, mu=mu, restitution=restitution, particles=particles,
        seed=seed, inertial=inertial, kappa_s=kappa_s, sigma_pre=float(sigma_pre),
        fractions=[float(f) for f in fractions], preshear_travel=float(preshear_travel),
        shear_travel=float(shear_travel), rest_contacts=float(relax_contacts),
        **({} if unload_speed == 1.0 else {"unload_speed": float(unload_speed)}), **extra))


def shear_servo(cell: JenikeCell, engine):
    """(cell, engine) with the lid servo of the shear (module docstring, step 2), continuing
    ``engine``'s state."""
    lid = cell.scene.walls[cell.geometry.lid]
    servo = dataclasses.replace(lid.servo, relaxation_contacts=SHEAR_SERVO_CONTACTS,
                                max_speed=lid.servo.max_speed * SHEAR_LID_SPEED / LID_SPEED)
    walls = list(cell.scene.walls)
    walls[cell.geometry.lid] = dataclasses.replace(lid, servo=servo)
    scene = cell.scene.replace(walls=tuple(walls))
    return JenikeCell(scene, cell.geometry), engine.continue_with(scene)


def jenike_run(spec: dict) -> dict:
    built = consolidation_cell(spec["particles"], model=model_of(spec), sigma=spec["sigma_pre"],
                               seed=spec["seed"], inertial=spec["inertial"],
                               kappa_s=spec["kappa_s"], name="jenike cross-scale")
    d = built.diameter
    try:
        engine = built.engine()
        settled = settle(engine, built)
        cell, engine = shear_servo(built, engine)
        preshear = cell.travel(engine, spec["preshear_travel"] * d,
                               samples_per_diameter=SAMPLES_PER_DIAMETER)
        arrays = engine.state.arrays()
        points = {}
        for fraction in spec["fractions"]:
            point, reverse = cell.unload(cell.engine(arrays), fraction=UNLOAD_FRACTION,
                                         max_travel=UNLOAD_MAX_TRAVEL,
                                         speed=spec.get("unload_speed", 1.0),
                                         samples_per_diameter=SAMPLES_PER_DIAMETER)
            point = cell.with_normal_stress(point, fraction * spec["sigma_pre"])
            cell.consolidate(point, int(spec["rest_contacts"] * point.scene.steps_per_contact))
            start = cell.reading(point)
            record = cell.travel(point, spec["shear_travel"] * d,
                                 samples_per_diameter=SAMPLES_PER_DIAMETER)
            points[f"{fraction:g}"] = {
                "travel": record["shear_displacement"] - start.shear_displacement,
                "tau": record["tau"], "sigma_lid": record["sigma_lid"],
                "lid_height": record["lid_height"],
                "reverse_travel": reverse * cell.geometry.shear_zone_height,
                "start_lid_height": start.lid_height}
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged in the Jenike cell: {error}", "cause": "diverged"}
    groups = engine.scene.audit(stress=spec["sigma_pre"],
                                shear_rate=cell.geometry.scaling.shear_rate, warn=False)
    return {"points": points, "width": cell.geometry.width, "diameter": d,
            "shear_zone_height": cell.geometry.shear_zone_height,
            "settled_lid_height": settled.lid_height,
            "preshear": {"travel": preshear["shear_displacement"], "tau": preshear["tau"],
                         "sigma_lid": preshear["sigma_lid"],
                         "lid_height": preshear["lid_height"]},
            "dimensionless_groups": {k: float(v) for k, v in groups.items()
                                     if k != "warnings"}}


def point_readings(point: dict, diameter: float) -> dict:
    """The readings of one point (module docstring): tau, sigma [Pa] and the lid rise rate
    [-] over the WINDOW_DIAMETERS travel window."""
    u = np.asarray(point["travel"]) / diameter
    inside = (u >= WINDOW_DIAMETERS[0]) & (u <= WINDOW_DIAMETERS[1])
    slope = np.polyfit(u[inside] * diameter, np.asarray(point["lid_height"])[inside], 1)[0]
    return {"tau": float(np.mean(np.asarray(point["tau"])[inside])),
            "sigma": float(np.mean(np.asarray(point["sigma_lid"])[inside])),
            "lid_rise_rate": float(slope)}


def jenike_predictions(parameters, estimates, results, ny: int, elastic) -> tuple[list, dict]:
    """Per sigma_sh two predictions (shear stress at failure, lid rise rate) of the DEM
    Jenike runs ``results`` (module docstring) from the check's ``parameters`` (c, phi,
    psi_used; the per-packing units of ``estimates``) and ``elastic`` = (E, nu, source).
    Returns (predictions, {fraction: FEM result})."""
    good = [r for r in results if "failed" not in r]
    fractions = sorted({f for r in good for f in r["points"]}, key=float)
    predictions, fem_runs = [], {}
    c, phi, psi = parameters["c"], parameters["phi"], parameters["psi_used"]
    units = estimates.per_unit
    perturb = parameters["perturb_cohesion"]
    E, nu, source = elastic
    material = MohrCoulomb(c, phi, psi, E, nu)
    for fraction in fractions:
        readings = [point_readings(r["points"][fraction], r["diameter"]) for r in good]
        base = {"test": "jenike", "sigma_sh_fraction": float(fraction)}
        if len(readings) < 2:
            predictions.append({**base, "quantity": "shear stress at failure",
                                "failed": f"{len(readings)} of {len(results)} DEM cells ran"})
            continue
        sigma = float(np.mean([x["sigma"] for x in readings]))
        width = float(np.mean([r["width"] for r in good]))
        height = float(np.mean([r["points"][fraction]["start_lid_height"] for r in good]))
        # to the end of the DEM's reading window (or the FEM's plateau, if that is later)
        box = SplitBox(width, height, ny)
        travel = max(WINDOW_DIAMETERS[1] * float(np.mean([r["diameter"] for r in good])),
                     default_displacement(material, sigma, box))
        fem = run_shear_cell(material, sigma, box, displacement=travel)
        coarse = run_shear_cell(material, sigma, SplitBox(width, height, max(2, ny // 2)),
                                displacement=travel)
        fem_runs[fraction] = fem
        davis_units = (perturb * np.asarray(units["c_h"])
                       + sigma * np.tan(np.radians(np.asarray(units["phi_h"]))))
        psi_units = np.tan(np.radians(np.clip(np.asarray(units["psi"]), 0.0,
                                              np.asarray(units["phi_h"]))))
        rows = (("shear stress at failure", "tau", fem.tau_limit, coarse.tau_limit,
                 fem.tau_limit / fem.tau_davis * davis_units),
                ("lid rise rate", "lid_rise_rate", fem.lid_rise_rate(), coarse.lid_rise_rate(),
                 psi_units * (fem.lid_rise_rate() / math.tan(math.radians(psi))
                              if psi > 0 else 1.0)))
        for quantity, key, value, coarse_value, fem_units in rows:
            dem, dem_ci = mean_interval([x[key] for x in readings])
            allowance = abs(value - coarse_value)
            difference, passed, tolerance = verdict(dem, dem_ci, value,
                                                    replicate_interval(value, fem_units),
                                                    allowance)
            predictions.append({
                **base, "quantity": quantity, "sigma": sigma, "dem": dem, "dem_ci": dem_ci,
                "dem_values": [x[key] for x in readings], "fem": float(value),
                "fem_ci": replicate_interval(value, fem_units), "fem_coarse": float(coarse_value),
                "mesh_allowance": allowance, "fem_completed": bool(fem.completed),
                "E": E, "nu": nu, "elastic_source": source,
                "relative_difference": difference, "tolerance": tolerance,
                "passed": bool(passed and fem.completed)})
    return predictions, fem_runs
