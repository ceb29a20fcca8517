"""Study: what accuracy costs in time (docs/results.md section 12).

``python -m studies.accuracy_cost [--quick] [--out DIR] [--scheduler ADDRESS] [--only SECTIONS]``
(options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

Six sweeps, each changing one setting around a base point and measuring one quantity against
the sweep's most accurate run (its reference row, error 0):

=====================  ========================================  =========================
sweep                  setting (full mode; quick mode)           quantity (error vs. ref)
=====================  ========================================  =========================
time step              dt = t_c / N_c, N_c = 10 ... 100          steady tau/sigma
particle count         N = 500 ... 8,000 at I = 1e-2             steady tau/sigma
                       (50 ... 200)
inertial number        I = 1e-2 ... 3e-4 (1e-2, 3e-3)            steady tau/sigma
stiffness number       kappa_s = 1e2 ... 1e5 at I = 3e-3         steady tau/sigma and the
                       (1e2, 1e3)                                steady-state cohesion c_ss
coarse-graining width  w = d/4 ... 2 d on one snapshot set       rms of the local shear
                                                                 stress against the cell's
                                                                 Love-Weber value
FEM mesh               SplitBox ny = 2 ... 32 (2 ... 8)          limit tau of the split box
=====================  ========================================  =========================

Base point: N = 400 discs, kappa_s = 1e3, I = 1e-3, N_c = 50, strain 0.4 transient + 1.0 window
in 8 blocks (quick: 100 discs, kappa_s = 1e2, I = 1e-2, 0.3 + 0.9 in 6 blocks). The particle and
stiffness sweeps run at a larger I (stated above) because at the base I their largest runs would
alone exceed the budget; the inertial sweep says what that costs in accuracy.

DEM runs: the periodic simple-shear cell (:func:`micro.scenes.periodic_shear.periodic_shear_cell`,
Table 1 law kc = 8e8 N/m with f0 = 5 nN, mu = 0.5, sigma = 3 kPa), sheared at constant sigma
for a transient strain (discarded) and then a measurement window split into B blocks. tau/sigma
is <tau> / <sigma> over the window (tau = -sigma_xy, sigma = sigma_yy of the whole cell); its
scatter is the standard error of the block values, std / sqrt(B), the larger of the estimates
from B blocks and from B/2 blocks of twice the length (the stress of a small cohesive cell
wanders over strains of 0.1-0.3, so neighbouring blocks are correlated and the B-block value
alone is too small); "drift" is the second half of the window against the first (a trend the
transient left). An error is the relative
difference to the reference's value; "noise" next to it is the combined standard error
sqrt(se^2 + se_ref^2) / |ref|: an error below about twice the noise is not resolved (flagged
"~" in the table). The steady-state cohesion (stiffness sweep): after the window at sigma the
cell continues at 0.3 sigma (shear rate scaled by sqrt(0.3) to keep I) for another transient
and window; the straight steady-state locus through the two points has the intercept
c_ss = tau_1 - sigma_1 (tau_1 - tau_2) / (sigma_1 - sigma_2) (block by block for its standard
error). c_ss is the cohesion of the critical-state locus, not the yield locus's (which needs the
preshear/shear protocol, :mod:`micro.scenes.yield_test`), and it is cheap enough to sweep.

The time step: the scene takes dt = t_c / N_c (``Scene.steps_per_contact``; t_c = pi sqrt(m_eff /
k_max) over the stiffest active branch, here the adhesive branch kc, and the lightest pair).
The Lees-Edwards height servo acts every ``control_interval`` steps with gain
control_interval dt / (0.2 t_c), stable below 2: with the default 5 steps it would be unstable
below N_c = 12.5, so the sweep keeps the control period in contact times fixed
(control_interval = 5 N_c / 50, i.e. the default at N_c = 50).

Wall time of a DEM row: the task's own time (packing, scene, every step and every measurement)
without the kernel's first call (compile or cache load, a one-off per process); CPU time of the
worker process too. The tasks run as independent, picklable module-level functions of plain
data (:func:`dem_task`, :func:`fem_task`; :func:`run_specs` makes their
:class:`studies.runner.RunSpec` s) through :meth:`studies.runner.Runner.map`, the FEM runs and then the DEM runs most expensive
first (:func:`run_cost`), on a process pool (``--workers``, default 2) or, with ``--scheduler
ADDRESS``, a ``dask.distributed`` cluster. Nothing is stored: every run is computed, since its
time is what the study measures. The DEM is deterministic for a seed, so both executors give
the same numbers (tested).

Coarse graining (:func:`homogenize.coarse_grain.coarse_grain`, Gaussian kernel cut at 3 w, grid
spacing d/4): on the snapshots that the base run of the time-step sweep takes at the end of its
last blocks, with the periodic images (Lees-Edwards shifted) added, so the fields are exact up
to the cell edges. The cell is homogeneous, so the exact local continuum shear stress is the
cell's Love-Weber value (the reference row); the error of width w is the rms deviation of the
local contact shear stress from it (the noise of a local reading), and the cell mean of the
field must equal it (a check, column "mean dev.").

FEM (:func:`macro.shear_cell.run_shear_cell`): a Mohr-Coulomb split box (L = 3, H = 1,
c = 1 kPa, phi = psi = 30 deg, E = 1000 (sigma + c), nu = 0.3, sigma = 3 kPa, 30 steps) at
ny = 2, 4, 8, 16, 32 elements over the height; the error is the limit tau against the finest
mesh (also against Davis' simple-shear value, which the box approaches from above).

Recommendation: per sweep the cheapest setting that, with every more accurate one, lies within
the sweep's tolerance of the reference at about 95 % confidence (|error| + 2 noise <=
tolerance: 2 % for N_c and the FEM mesh, 5 % for N, I and kappa_s, 10 % for c_ss); where the
noise alone exceeds the tolerance it says so instead of picking.

Writes ``accuracy_cost.md`` (tables and the recommendation), ``accuracy_cost.json`` (every row
and every run's record) and ``accuracy_cost.png`` (error against wall time per sweep, log-log).
Full mode is sized for about 30 min on two quiet cores (about 3e10 particle-steps, printed
first; the longest single run, kappa_s = 1e5 with its cohesion leg, is about half of one core's
share); ``--quick`` takes about a minute there. ``--only time_step,fem_mesh`` runs a subset of
the sections (``time_step, particles, inertial, stiffness, coarse_graining, fem_mesh``).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from micro.cli import input_file, one_line, run
from micro.validation import InputError
from studies.runner import (Runner, RunSpec, add_run_options, by_mode, headline, output_folder,
                            parser, write_json)

MODEL = "cohesive_kc8e8"
SIGMA = 3e3                     # Pa
COHESION_FRACTION = 0.3         # second normal stress of the steady-state locus, x sigma
DEFAULT_CONTROL_INTERVAL = 5    # LeesEdwards default at N_c = 50
STEPS_PER_STRAIN_1E3 = 2.73e5   # measured 1 / (gamma_dot dt) at kappa_s = 1e3, I = 1e-2, N_c = 50

BASE_QUICK = dict(particles=100, kappa_s=1e2, inertial=1e-2, steps_per_contact=50, seed=1,
                  transient=0.3, window=0.9, blocks=6, samples_per_block=20)
BASE_FULL = dict(particles=400, kappa_s=1e3, inertial=1e-3, steps_per_contact=50, seed=1,
                 transient=0.4, window=1.0, blocks=8, samples_per_block=25)

# (name, parameter, values, overrides of the base, cohesion leg); the most accurate value last
SWEEPS_QUICK = (
    ("time_step", "steps_per_contact", (10, 20, 50, 100), {}, False),
    ("particles", "particles", (50, 100, 200), {}, False),
    ("inertial", "inertial", (1e-2, 3e-3), {}, False),
    ("stiffness", "kappa_s", (1e2, 1e3), {}, True),
)
SWEEPS_FULL = (
    ("time_step", "steps_per_contact", (10, 20, 35, 50, 100), {}, False),
    ("particles", "particles", (500, 1000, 2000, 4000, 8000), {"inertial": 1e-2}, False),
    ("inertial", "inertial", (1e-2, 3e-3, 1e-3, 3e-4), {}, False),
    ("stiffness", "kappa_s", (1e2, 1e3, 1e4, 1e5), {"inertial": 3e-3}, True),
)
LABELS = {"time_step": ("N_c", "{:g}"), "particles": ("N", "{:,}"),
          "inertial": ("I", "{:.0e}"), "stiffness": ("kappa_s", "{:.0e}")}
CG_WIDTHS = {"quick": (0.25, 0.5, 1.0, 2.0), "full": (0.25, 0.5, 1.0, 2.0, 4.0)}
CG_TOLERANCE = 0.1              # rms noise of a local reading aimed at by the recommendation
CG_SNAPSHOTS = {"quick": 4, "full": 8}
FEM = dict(c=1000.0, phi=30.0, psi=30.0, sigma=SIGMA, nu=0.3, length=3.0, height=1.0,
           n_steps=30)
FEM_NY = {"quick": (2, 4, 8), "full": (2, 4, 8, 16, 32)}
RESOLVED = 2.0                  # an error counts as resolved above this many noise units
COSTS = {"wall": "wall_seconds", "cpu": "cpu_seconds"}   # --cost: the cost axis


# ----------------------------------------------------------------------------- DEM task
def _block_stats(tau_blocks, sigma_blocks):
    tau = np.concatenate(tau_blocks)
    sigma = np.concatenate(sigma_blocks)
    ratios = np.array([t.mean() / s.mean() for t, s in zip(tau_blocks, sigma_blocks)])
    # blocks of twice the length: neighbouring blocks are correlated when the stress wanders
    # over strains longer than a block; the larger of the two estimates is reported
    pairs = [(np.concatenate(tau_blocks[k:k + 2]), np.concatenate(sigma_blocks[k:k + 2]))
             for k in range(0, len(tau_blocks) - 1, 2)]
    doubled = np.array([t.mean() / s.mean() for t, s in pairs])
    se = ratios.std(ddof=1) / math.sqrt(ratios.size)
    se_doubled = doubled.std(ddof=1) / math.sqrt(doubled.size) if doubled.size > 1 else se
    return {"tau_over_sigma": float(tau.mean() / sigma.mean()),
            "tau_over_sigma_se": float(max(se, se_doubled)),
            "tau_over_sigma_se_blocks": [float(se), float(se_doubled)],
            "block_values": ratios.tolist(), "tau": float(tau.mean()),
            # second half of the window against the first: a trend left by the transient
            "drift": float((ratios[ratios.size // 2:].mean() - ratios[:ratios.size // 2].mean())
                           / ratios.mean()),
            "sigma": float(sigma.mean()),
            "tau_blocks": [float(t.mean()) for t in tau_blocks],
            "sigma_blocks": [float(s.mean()) for s in sigma_blocks]}


def _shear_leg(engine, transient, window, blocks, samples_per_block, snapshots=0):
    """Shear ``transient`` (discarded) then ``window`` in ``blocks`` blocks at the engine's
    servo stress; snapshots of the contacts at the end of the last ``snapshots`` blocks.
    Returns (statistics, snapshots, seconds spent on snapshots)."""
    from micro.dem.arrays import contact_arrays
    from micro.scenes.periodic_shear import shear_record
    scene = engine.scene
    rate = scene.lees_edwards.shear_rate
    per_strain = 1.0 / (rate * scene.dt)
    steps = max(int(round(transient * per_strain)), 1)
    engine.run(steps, sample_every=max(steps // 20, 1))
    block_steps = max(int(round(window / blocks * per_strain)), samples_per_block)
    every = max(block_steps // samples_per_block, 1)
    tau_blocks, sigma_blocks, frames, snap_seconds = [], [], [], 0.0
    for block in range(blocks):
        record = shear_record(engine.run(block_steps, sample_every=every), rate)
        tau_blocks.append(record["tau"])
        sigma_blocks.append(record["sigma"])
        if block >= blocks - snapshots:
            t0 = time.perf_counter()
            state = engine.state
            frames.append({"arrays": contact_arrays(engine), "origin": state.box_origin.copy(),
                           "length": state.box_length.copy(),
                           "le_offset": state.lees_edwards_offset,
                           "le_velocity": state.lees_edwards_velocity})
            snap_seconds += time.perf_counter() - t0
    stats = _block_stats(tau_blocks, sigma_blocks)
    stats["coordination"] = float(engine.coordination())
    stats["steps"] = steps + blocks * block_steps
    return stats, frames, snap_seconds


def dem_task(params: dict) -> dict:
    """One periodic shear run (module docstring) from plain data; picklable, for any executor.

    ``params``: particles, kappa_s, inertial, steps_per_contact, seed, transient, window,
    blocks, samples_per_block; optional cohesion (bool), snapshots (int), model, sigma.
    Returns plain data: the statistics, the cohesion leg, the run record and the timings."""
    from micro.contact import table1_preset
    from micro.dem.engine import Engine
    from micro.dem.scene import LeesEdwards
    from micro.scenes.periodic_shear import periodic_shear_cell, with_normal_stress

    start, cpu_start = time.perf_counter(), time.process_time()
    p = dict(params)
    sigma = float(p.get("sigma", SIGMA))
    cell = periodic_shear_cell(table1_preset(p.get("model", MODEL)), sigma=sigma,
                               particles=int(p["particles"]), seed=int(p["seed"]),
                               kappa_s=float(p["kappa_s"]), inertial=float(p["inertial"]))
    n_c = float(p["steps_per_contact"])
    le = cell.scene.lees_edwards
    interval = max(1, int(round(DEFAULT_CONTROL_INTERVAL * n_c / 50.0)))
    scene = cell.scene.replace(
        steps_per_contact=n_c,
        lees_edwards=LeesEdwards(le.shear_rate, normal_stress=sigma,
                                 relaxation_contacts=le.relaxation_contacts,
                                 control_interval=interval))
    engine = Engine(scene)
    stats, frames, snap_seconds = _shear_leg(engine, p["transient"], p["window"], p["blocks"],
                                            p["samples_per_block"], int(p.get("snapshots", 0)))
    groups = engine.dimensionless_groups(stress=sigma)
    first = engine.first_call_seconds or 0.0
    leg_seconds = time.perf_counter() - start - first - snap_seconds
    leg_cpu = time.process_time() - cpu_start - first - snap_seconds
    result = {"params": p, **stats, "dt": scene.dt, "steps_per_unit_strain":
              1.0 / (le.shear_rate * scene.dt), "control_interval": interval,
              "particle_steps": stats["steps"] * int(p["particles"]),
              "max_overlap_over_diameter": groups.get("max_overlap_over_diameter"),
              "scaling": cell.scaling.to_dict(), "first_call_seconds": first,
              "wall_seconds": leg_seconds, "cpu_seconds": leg_cpu, "snapshots": frames}
    if p.get("cohesion"):
        low = COHESION_FRACTION * sigma
        engine = with_normal_stress(engine, low, shear_rate=le.shear_rate
                                    * math.sqrt(COHESION_FRACTION))
        t0, c0 = time.perf_counter(), time.process_time()
        low_stats, _, _ = _shear_leg(engine, p["transient"], p["window"], p["blocks"],
                                     p["samples_per_block"])
        s1, t1 = np.array(stats["sigma_blocks"]), np.array(stats["tau_blocks"])
        s2, t2 = np.array(low_stats["sigma_blocks"]), np.array(low_stats["tau_blocks"])
        intercept = lambda sa, ta, sb, tb: ta - sa * (ta - tb) / (sa - sb)  # noqa: E731
        blocks = intercept(s1, t1, s2, t2)
        m = 2 * (blocks.size // 2)
        pair = lambda x: 0.5 * (x[0:m:2] + x[1:m:2])  # noqa: E731 (blocks twice as long)
        doubled = intercept(pair(s1), pair(t1), pair(s2), pair(t2))
        se = max(blocks.std(ddof=1) / math.sqrt(blocks.size),
                 doubled.std(ddof=1) / math.sqrt(doubled.size) if doubled.size > 1 else 0.0)
        result["cohesion"] = {
            "c_ss": float(intercept(stats["sigma"], stats["tau"], low_stats["sigma"],
                                    low_stats["tau"])),
            "c_ss_se": float(se),
            "tan_phi_ss": float((stats["tau"] - low_stats["tau"])
                                / (stats["sigma"] - low_stats["sigma"])),
            "low": low_stats, "sigma_low_target": low,
            "wall_seconds": leg_seconds + time.perf_counter() - t0,
            "cpu_seconds": leg_cpu + time.process_time() - c0}
    return result


def estimated_cost(params: dict) -> float:
    """Particle-steps of a DEM task (the estimate used to order and size the runs)."""
    per_strain = (STEPS_PER_STRAIN_1E3 * params["steps_per_contact"] / 50.0
                  * math.sqrt(params["kappa_s"] / 1e3) * 1e-2 / params["inertial"])
    legs = 2 if params.get("cohesion") else 1
    return legs * params["particles"] * per_strain * (params["transient"] + params["window"])


# ----------------------------------------------------------------------------- FEM task
def fem_task(params: dict) -> dict:
    """One FEM split-box run at ``params["ny"]`` (plain data in and out, picklable)."""
    from macro.materials import MohrCoulomb
    from macro.shear_cell import SplitBox, run_shear_cell
    p = {**FEM, **params}
    start, cpu_start = time.perf_counter(), time.process_time()
    material = MohrCoulomb(p["c"], p["phi"], p["psi"], 1000.0 * (p["sigma"] + p["c"]), p["nu"])
    run = run_shear_cell(material, p["sigma"], SplitBox(p["length"], p["height"], int(p["ny"])),
                         n_steps=int(p["n_steps"]))
    return {"params": p, **run.summary(), "wall_seconds": time.perf_counter() - start,
            "cpu_seconds": time.process_time() - cpu_start}


# ----------------------------------------------------------------------------- running
def run_specs(dem_params: list[dict], fem_params: list[dict] = ()) -> list[RunSpec]:
    """The runs of the study: the FEM runs (``fem_task``), then the DEM runs (``dem_task``)."""
    return ([RunSpec("fem", fem_task, p) for p in fem_params]
            + [RunSpec("dem", dem_task, p) for p in dem_params])


def run_cost(spec: RunSpec) -> float:
    """The submission order of :meth:`studies.runner.Runner.map`: the FEM runs first (they are
    short), then the DEM runs by :func:`estimated_cost`, most expensive first."""
    return math.inf if spec.kind == "fem" else estimated_cost(spec.params)


def _key(params: dict) -> tuple:
    return tuple(sorted((k, v) for k, v in params.items() if k not in ("cohesion", "snapshots")))


SECTIONS = ("time_step", "particles", "inertial", "stiffness", "coarse_graining", "fem_mesh")


def plan(mode: str, only=None) -> tuple[list[dict], dict]:
    """The DEM tasks (deduplicated across sweeps) and, per sweep, the task index of each value.

    ``only``: names of the sections to run (default all, :data:`SECTIONS`)."""
    base = BASE_QUICK if mode == "quick" else BASE_FULL
    sweeps = [s for s in (SWEEPS_QUICK if mode == "quick" else SWEEPS_FULL)
              if only is None or s[0] in only]
    tasks, index, layout = [], {}, {"_sweeps": sweeps}

    def add(params):
        key = _key(params)
        if key not in index:
            index[key] = len(tasks)
            tasks.append(dict(params))
        return index[key]

    for name, parameter, values, overrides, cohesion in sweeps:
        layout[name] = []
        for value in values:
            k = add({**base, **overrides, parameter: value})
            tasks[k]["cohesion"] = bool(tasks[k].get("cohesion")) or cohesion
            layout[name].append(k)
    layout["_cg_source"] = None
    if only is None or "coarse_graining" in only:
        # snapshots from the base run (or the first run of the first sweep without it)
        k = index.get(_key(base), layout[sweeps[0][0]][0] if sweeps else None)
        k = add(base) if k is None else k
        tasks[k]["snapshots"] = CG_SNAPSHOTS[mode]
        layout["_cg_source"] = k
    return tasks, layout


# ----------------------------------------------------------------------------- tables
def _relative(value, reference):
    return (value - reference) / abs(reference)


def dem_rows(name, parameter, values, results, quantity="tau_over_sigma"):
    """Rows of one DEM sweep: value, quantity, scatter, error, noise, times."""
    reference = results[-1]
    rows = []
    for value, r in zip(values, results):
        if quantity == "cohesion":
            c, ref = r["cohesion"], reference["cohesion"]
            q, se, q_ref, se_ref = c["c_ss"], c["c_ss_se"], ref["c_ss"], ref["c_ss_se"]
            wall, cpu = c["wall_seconds"], c["cpu_seconds"]
        else:
            q, se = r["tau_over_sigma"], r["tau_over_sigma_se"]
            q_ref, se_ref = reference["tau_over_sigma"], reference["tau_over_sigma_se"]
            wall, cpu = r["wall_seconds"], r["cpu_seconds"]
        is_ref = r is reference
        noise = (se_ref if is_ref else math.hypot(se, se_ref)) / abs(q_ref)
        error = 0.0 if is_ref else _relative(q, q_ref)
        rows.append({"sweep": name, "quantity": quantity, "parameter": parameter,
                     "value": value, "reference": is_ref, "value_measured": q,
                     "scatter": se, "error": error, "noise": noise,
                     "resolved": (not is_ref) and abs(error) > RESOLVED * noise,
                     "wall_seconds": wall, "cpu_seconds": cpu, "dt": r["dt"],
                     "steps_per_unit_strain": r["steps_per_unit_strain"],
                     "particle_steps": r["particle_steps"] * (2 if quantity == "cohesion" else 1),
                     "coordination": r["coordination"],
                     "drift": (r["cohesion"]["low"]["drift"] if quantity == "cohesion"
                               else r["drift"]),
                     "max_overlap_over_diameter": r["max_overlap_over_diameter"],
                     "particles": r["params"]["particles"],
                     "inertial": r["params"]["inertial"], "kappa_s": r["params"]["kappa_s"],
                     "steps_per_contact": r["params"]["steps_per_contact"]})
    return rows


def fem_rows(results):
    reference = results[-1]
    rows = []
    for r in results:
        is_ref = r is reference
        rows.append({"sweep": "fem_mesh", "quantity": "tau_limit", "parameter": "ny",
                     "value": r["params"]["ny"], "reference": is_ref,
                     "value_measured": r["tau_limit"], "scatter": 0.0,
                     "error": 0.0 if is_ref else _relative(r["tau_limit"],
                                                           reference["tau_limit"]),
                     "noise": 0.0, "resolved": not is_ref,
                     "error_vs_davis": r["relative_error"], "ndofs": r["ndofs"],
                     "plateau_drift": r["plateau_drift"], "iterations": r["iterations"],
                     "cutbacks": r["cutbacks"], "completed": r["completed"],
                     "wall_seconds": r["wall_seconds"], "cpu_seconds": r["cpu_seconds"]})
    return rows


# ----------------------------------------------------------------------------- coarse graining
def periodic_snapshot(frame: dict):
    """A :class:`homogenize.snapshot.Snapshot` of a Lees-Edwards cell with its periodic images
    (x images shifted by the cell width, y images by the height and the Lees-Edwards offset,
    moving with the image velocity), so that fields are exact up to the cell edges."""
    from homogenize.snapshot import Snapshot
    a = frame["arrays"]
    (lx, ly), offset, image_velocity = frame["length"], frame["le_offset"], frame["le_velocity"]
    offset = (offset + 0.5 * lx) % lx - 0.5 * lx
    n = a["positions"].shape[0]
    shifts = [(i, j) for j in (-1, 0, 1) for i in (-2, -1, 0, 1, 2)]
    pos, vel, contacts = [], [], []
    for k, (i, j) in enumerate(shifts):
        pos.append(a["positions"] + [i * lx + j * offset, j * ly])
        vel.append(a["velocities"] + [j * image_velocity, 0.0])
        contacts.append(a["contacts"] + k * n)
    reps = len(shifts)
    tile = lambda v: None if v is None else np.concatenate([v] * reps)  # noqa: E731
    return Snapshot(positions=np.vstack(pos), radii=tile(a["radii"]), masses=tile(a["masses"]),
                    velocities=np.vstack(vel), spins=tile(a["spins"]),
                    rotations=tile(a["rotations"]), contacts=np.vstack(contacts),
                    forces=tile(a["forces"]), branch=tile(a["branch"]),
                    thickness=a["thickness"], time=a["time"])


def cg_sweep(frames, widths) -> tuple[list[dict], dict]:
    """Coarse-graining rows (module docstring) on the snapshot dicts of one run."""
    from homogenize.coarse_grain import Gaussian, Grid, coarse_grain
    from homogenize.regions import Box as Region
    from homogenize.stress import contact_stress
    snaps = [periodic_snapshot(f) for f in frames]
    tiny = Grid(snaps[0].positions[0], (1e-9, 1e-9), (1, 1))
    coarse_grain(snaps[0], tiny, Gaussian(1e-7))   # compile or load the kernels untimed
    boxes = [(f["origin"], f["length"]) for f in frames]    # (x0, y0), (L_x, L_y) [m]
    d = 2.0 * float(np.mean(frames[0]["arrays"]["radii"]))
    shape = tuple(max(int(round(boxes[-1][1][a] / (0.25 * d))), 1) for a in range(2))
    grids = [Grid((lo[0], lo[1]), (size[0] / shape[0], size[1] / shape[1]), shape)
             for lo, size in boxes]
    cells = [Region((lo[0], lo[1]), (lo[0] + size[0], lo[1] + size[1])) for lo, size in boxes]
    t0 = time.perf_counter()
    exact = np.mean([-contact_stress(s, cell)[0, 1] for s, cell in zip(snaps, cells)])
    lw_seconds = time.perf_counter() - t0
    per_snapshot = np.array([-contact_stress(s, cell)[0, 1] for s, cell in zip(snaps, cells)])
    scatter = float(per_snapshot.std(ddof=1) / math.sqrt(len(snaps))) if len(snaps) > 1 else 0.0
    min_length = min(min(size[0], size[1]) for _, size in boxes)
    rows = []
    for factor in widths:
        width = factor * d
        if 6.0 * width > min_length:
            continue  # a kernel support (6 w across) wider than the cell averages the cell
        start = time.perf_counter()
        fields = [coarse_grain(s, g, Gaussian(width)) for s, g in zip(snaps, grids)]
        seconds = time.perf_counter() - start
        local = np.mean([-np.asarray(f.contact_stress)[..., 0, 1] for f in fields], axis=0)
        rows.append({"sweep": "coarse_graining", "quantity": "local shear stress",
                     "parameter": "w/d", "value": factor, "reference": False,
                     "value_measured": float(np.sqrt(np.mean(local**2))),
                     "error": float(np.sqrt(np.mean((local - exact)**2)) / abs(exact)),
                     "mean_deviation": float((local.mean() - exact) / abs(exact)),
                     "scatter": scatter, "noise": scatter / abs(exact), "resolved": True,
                     "nodes": int(np.prod(shape)), "wall_seconds": seconds,
                     "cpu_seconds": seconds})
    rows.append({"sweep": "coarse_graining", "quantity": "local shear stress",
                 "parameter": "w/d", "value": math.inf, "reference": True,
                 "value_measured": float(exact), "error": 0.0, "mean_deviation": 0.0,
                 "scatter": scatter, "noise": scatter / abs(exact), "resolved": False,
                 "nodes": 1, "wall_seconds": lw_seconds, "cpu_seconds": lw_seconds,
                 "snapshots": len(snaps)})
    info = {"snapshots": len(snaps), "grid_shape": shape, "spacing_over_d": 0.25,
            "cell_shear_stress": float(exact), "particles": int(frames[0]["arrays"]["radii"].size)}
    return rows, info


# ----------------------------------------------------------------------------- outputs
def _fmt_value(row):
    name = row["sweep"]
    if name in LABELS:
        return LABELS[name][1].format(row["value"])
    if name == "coarse_graining":
        return "Love-Weber (w -> inf)" if row["reference"] else f"{row['value']:g} d"
    return f"{row['value']:g}"


def _error_cell(row):
    if row["reference"]:
        return "0 (ref)"
    mark = "" if row["resolved"] else "~"
    return f"{mark}{100 * row['error']:+.2f} %"


def markdown_tables(rows_by_sweep, infos) -> str:
    out = []
    titles = {"time_step": "Time step dt = t_c / N_c: steady tau/sigma",
              "particles": "Particle count: steady tau/sigma",
              "inertial": "Inertial number: steady tau/sigma",
              "stiffness": "Stiffness number: steady tau/sigma",
              "stiffness_cohesion": "Stiffness number: steady-state cohesion c_ss [Pa] "
                                    "(two legs, sigma and 0.3 sigma)",
              "coarse_graining": "Coarse-graining width: local shear stress against the "
                                 "cell's Love-Weber value",
              "fem_mesh": "FEM mesh (split box, associated MC): limit tau"}
    for name, rows in rows_by_sweep.items():
        out.append(f"#### {titles.get(name, name)}\n")
        info = infos.get(name)
        if info:
            out.append(info + "\n")
        if name == "coarse_graining":
            out.append("| w | nodes | rms local / cell value | rms error | mean dev. | wall [s] |")
            out.append("|---|---|---|---|---|---|")
            for r in rows:
                local = "-" if r["reference"] else f"{r['value_measured']:.4g} Pa"
                error = "0 (ref)" if r["reference"] else f"{100 * r['error']:.1f} %"
                out.append(f"| {_fmt_value(r)} | {r['nodes']} | {local} | {error} | "
                           f"{r['mean_deviation']:+.1e} | {r['wall_seconds']:.3f} |")
        elif name == "fem_mesh":
            out.append("| ny | dofs | tau limit [Pa] | error vs finest | error vs Davis | "
                       "drift last 20 % | Newton it. | wall [s] |")
            out.append("|---|---|---|---|---|---|---|---|")
            for r in rows:
                out.append(f"| {r['value']} | {r['ndofs']} | {r['value_measured']:.2f} | "
                           f"{_error_cell(r)} | {100 * r['error_vs_davis']:+.2f} % | "
                           f"{100 * r['plateau_drift']:+.2f} % | {r['iterations']} | "
                           f"{r['wall_seconds']:.2f} |")
        else:
            label = LABELS[name.replace("_cohesion", "")][0]
            quantity = "c_ss [Pa]" if name.endswith("cohesion") else "tau/sigma"
            out.append(f"| {label} | dt [s] | steps / strain | {quantity} +- se | error | noise | "
                       f"drift | Z | max overlap / d | wall [s] | CPU [s] |")
            out.append("|---|---|---|---|---|---|---|---|---|---|---|")
            for r in rows:
                q = (f"{r['value_measured']:.0f} +- {r['scatter']:.0f}" if
                     name.endswith("cohesion") else
                     f"{r['value_measured']:.4f} +- {r['scatter']:.4f}")
                overlap = r["max_overlap_over_diameter"]
                overlap = "-" if overlap is None else f"{overlap:.2g}"
                out.append(f"| {_fmt_value(r)} | {r['dt']:.3g} | "
                           f"{r['steps_per_unit_strain']:.3g} | {q} | {_error_cell(r)} | "
                           f"{100 * r['noise']:.2f} % | {100 * r['drift']:+.0f} % | "
                           f"{r['coordination']:.2f} | {overlap} | "
                           f"{r['wall_seconds']:.1f} | {r['cpu_seconds']:.1f} |")
        out.append("")
    return "\n".join(out)


def cheapest_converged(rows, tolerance):
    """The cheapest row such that it and every more accurate row is within ``tolerance`` of
    the reference at about 95 % confidence (|error| + RESOLVED x noise <= tolerance); the
    reference itself when no other row qualifies."""
    best = rows[-1]
    for row in reversed(rows[:-1]):          # from the reference towards the cheap end
        if abs(row["error"]) + RESOLVED * row["noise"] > tolerance:
            break
        best = row
    return best


TOLERANCES = {"time_step": 0.02, "particles": 0.05, "inertial": 0.05, "stiffness": 0.05,
              "stiffness_cohesion": 0.1, "fem_mesh": 0.02}


def recommendation(rows_by_sweep, mode, cost="wall_seconds") -> tuple[str, dict]:
    """Per sweep the cheapest setting that is demonstrably within its tolerance (text, picks);
    ``cost``: the row key of the cost the savings are stated in."""
    picks, lines = {}, []
    for name, rows in rows_by_sweep.items():
        ref = next(r for r in rows if r["reference"])
        if name == "coarse_graining":
            others = [r for r in rows if not r["reference"]]
            if not others:
                continue
            snapshots = max(int(round(ref.get("snapshots", 1))), 1)
            at_d = min(others, key=lambda r: abs(r["value"] - 1.0))
            needed = math.ceil(snapshots * (at_d["error"] / CG_TOLERANCE) ** 2)
            ok = [r for r in others if r["error"] <= CG_TOLERANCE]
            pick = min(ok, key=lambda r: r["value"]) if ok else None
            picks[name] = None if pick is None else pick["value"]
            spent = max(r["wall_seconds"] for r in others)
            lines.append(
                f"- coarse graining: with {snapshots} snapshots the local shear stress reads "
                f"{100 * at_d['error']:.0f} % rms off the cell value at w = {at_d['value']:g} d "
                + (f"and within {100 * CG_TOLERANCE:g} % from w = {pick['value']:g} d; "
                   if pick else f"and no width tried reaches {100 * CG_TOLERANCE:g} %; ")
                + f"the noise falls with w and like 1 / sqrt(snapshots) (about {needed} snapshots "
                f"for {100 * CG_TOLERANCE:g} % at w = {at_d['value']:g} d). Coarse graining costs "
                f"at most {spent:.2f} s here, nothing against the DEM: choose w for the "
                "resolution needed (d/2 to d; studies.fields: interior means within 1 % up to "
                "w = d) and average snapshots for the noise.")
            continue
        tolerance = TOLERANCES.get(name, 0.05)
        pick = cheapest_converged(rows, tolerance)
        picks[name] = pick["value"]
        if pick is ref:
            bound = min(abs(r["error"]) + RESOLVED * r["noise"] for r in rows[:-1]) \
                if len(rows) > 1 else math.nan
            lines.append(f"- {name}: no cheaper setting is shown to be within "
                         f"{100 * tolerance:g} % of {_fmt_value(ref)} (smallest |error| + "
                         f"{RESOLVED:g} x noise: {100 * bound:.1f} %); "
                         + ("the noise is too large to decide: longer or larger runs are "
                            "needed." if min(r["noise"] for r in rows[:-1]) * RESOLVED
                            > tolerance else "keep the most accurate setting."))
            continue
        saving = ref[cost] / max(pick[cost], 1e-9)
        lines.append(f"- {name}: {_fmt_value(pick)} is the cheapest setting that is, with every "
                     f"more accurate one, within {100 * tolerance:g} % of {_fmt_value(ref)} at "
                     f"about 95 % confidence (error {_error_cell(pick)}, noise "
                     f"{100 * pick['noise']:.1f} %), {saving:.1f} x cheaper in "
                     f"{'CPU' if cost == 'cpu_seconds' else 'wall'} time.")
    text = "\n".join(lines)
    if mode == "quick":
        text += ("\n\n(quick mode: small, fast cells at kappa_s = 1e2, I = 1e-2 whose noise hides "
                 "most errors: a smoke test of the machinery, not the recommendation; that "
                 "needs the full mode.)")
    return text, picks


def plot(rows_by_sweep, path, cost="wall_seconds"):
    names = list(rows_by_sweep)
    columns = 3
    lines = math.ceil(len(names) / columns)
    figure, axes = plt.subplots(lines, columns, figsize=(4.3 * columns, 3.4 * lines),
                                constrained_layout=True, squeeze=False)
    for axis, name in zip(axes.ravel(), names):
        rows = rows_by_sweep[name]
        ref = next(r for r in rows if r["reference"])
        others = [r for r in rows if not r["reference"]]
        wall = np.array([max(r[cost], 1e-4) for r in others])
        error = np.array([max(abs(r["error"]), 1e-6) for r in others])
        noise = np.array([r["noise"] for r in others])
        resolved = np.array([r["resolved"] for r in others], dtype=bool)
        axis.plot(wall, error, "-", color="C0", lw=0.8)
        if resolved.any():
            axis.plot(wall[resolved], error[resolved], "o", color="C0", label="error")
        if (~resolved).any():
            axis.plot(wall[~resolved], error[~resolved], "o", mfc="none", color="C0",
                      label=f"error < {RESOLVED:g} x noise (not resolved)")
        if np.any(noise > 0) and name != "coarse_graining":   # CG: the error is the noise
            axis.plot(wall, RESOLVED * noise, "_", ms=14, color="C3",
                      label=f"{RESOLVED:g} x noise (combined se)")
        for w, e, r in zip(wall, error, others):
            axis.annotate(_fmt_value(r), (w, e), textcoords="offset points", xytext=(4, 4),
                          fontsize=7)
        axis.axvline(max(ref[cost], 1e-4), color="k", ls=":", lw=0.8)
        axis.annotate(f"ref {_fmt_value(ref)}", (max(ref[cost], 1e-4), 0.02),
                      xycoords=("data", "axes fraction"), fontsize=7, rotation=90)
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.xaxis.set_minor_formatter(NullFormatter())
        axis.set_xlabel(f"{'CPU' if cost == 'cpu_seconds' else 'wall'} time [s]")
        axis.set_ylabel(f"|relative error| of {rows[0]['quantity']}")
        axis.set_title(name.replace("_", " "), fontsize=9)
        axis.legend(fontsize=6, loc="best")
    for axis in axes.ravel()[len(names):]:
        axis.axis("off")
    figure.suptitle("Accuracy against cost (each sweep against its most accurate run)",
                    fontsize=10)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def _strip_snapshots(result):
    out = copy.copy(result)
    out.pop("snapshots", None)
    return out


def section_list(text: str) -> set[str]:
    """An argparse ``type``: a comma list of :data:`SECTIONS` (at least one)."""
    names = {name.strip() for name in text.split(",") if name.strip()}
    unknown = sorted(names - set(SECTIONS))
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be a comma list of sections of "
            f"{','.join(SECTIONS)}" + (f" (unknown: {', '.join(unknown)})" if unknown else ""))
    return names


def load_saved(path) -> dict:
    """The payload of a saved ``accuracy_cost.json`` (``--from-json``); an InputError naming the
    file if it cannot be read or is not such a payload."""
    try:
        saved = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"--from-json {path}: cannot be read ({one_line(error)})") from None
    except json.JSONDecodeError as error:
        raise InputError(f"--from-json {path}: not valid JSON (line {error.lineno}, column "
                         f"{error.colno}: {error.msg})") from None
    keys = ("mode", "model", "sigma", "executor", "wall_seconds", "sweeps")
    missing = [key for key in keys if not isinstance(saved, dict) or key not in saved]
    if missing or not isinstance(saved["sweeps"], dict) or not all(
            isinstance(rows, list) and rows for rows in saved["sweeps"].values()):
        raise InputError(f"--from-json {path}: not an accuracy_cost.json of this study ("
                         + (f"missing: {', '.join(missing)})" if missing else
                            "its sweeps must map each sweep name to a list of rows)"))
    for rows in saved["sweeps"].values():   # JSON wrote the reference width as "inf"
        for row in rows:
            if isinstance(row, dict) and row.get("value") == "inf":
                row["value"] = math.inf
    return saved


def _arguments(argv):
    arguments = parser("python -m studies.accuracy_cost", __doc__.splitlines()[0],
                       "results/accuracy_cost")
    add_run_options(arguments)
    arguments.add_argument("--only", type=section_list, default=None,
                           help="comma list of sections to run, of " + ",".join(SECTIONS)
                                + " (default: all)")
    arguments.add_argument("--cost", choices=sorted(COSTS), default="wall",
                           help="cost axis of the figure and the recommendation: wall or CPU "
                                "time [s] (default: wall; cpu on a shared machine)")
    arguments.add_argument("--from-json", type=input_file, default=None,
                           help="only redraw accuracy_cost.md and .png from this saved "
                                "accuracy_cost.json (default: none, run the study)")
    options = arguments.parse_args(argv)
    if options.from_json is not None and options.only is not None:
        arguments.error("arguments --from-json and --only are exclusive (a redraw shows the "
                        "sections of the saved file)")
    return options


def main(argv=None):
    options = _arguments(argv)
    if options.from_json is not None:
        saved = load_saved(options.from_json)
        text, _ = render(saved, output_folder(options.out), COSTS[options.cost])
        print(text)
        return {"rerendered": str(options.from_json)}
    mode = by_mode(options, "full", "quick")
    only = options.only
    start = time.perf_counter()
    tasks, layout = plan(mode, only)
    fem_params = [{"ny": ny} for ny in FEM_NY[mode]] if only is None or "fem_mesh" in only \
        else []
    budget = sum(estimated_cost(t) for t in tasks)
    print(f"{mode} mode: {len(tasks)} DEM runs, about {budget:.2e} particle-steps "
          f"(about {budget / 2e7 / 60:.0f} min on two cores at 10 M particle-steps/s), "
          f"{len(fem_params)} FEM runs", flush=True)
    with Runner.from_options(options, progress="runs") as runner:
        done = runner.map(run_specs(tasks, fem_params), cost=run_cost)
    fem, dem = done[:len(fem_params)], done[len(fem_params):]
    rows_by_sweep, infos = {}, {}
    base = BASE_QUICK if mode == "quick" else BASE_FULL
    for name, parameter, values, overrides, cohesion in layout["_sweeps"]:
        results = [dem[k] for k in layout[name]]
        rows_by_sweep[name] = dem_rows(name, parameter, values, results)
        fixed = {**base, **overrides}
        infos[name] = (f"Base: N = {fixed['particles']}, kappa_s = {fixed['kappa_s']:g}, "
                       f"I = {fixed['inertial']:g}, N_c = {fixed['steps_per_contact']:g}; "
                       f"strain {fixed['transient']:g} transient + {fixed['window']:g} in "
                       f"{fixed['blocks']} blocks; seed {fixed['seed']}. Noise: combined "
                       f"block standard error; ~: error below {RESOLVED:g} x noise (not "
                       "resolved); drift: second half of the window against the first.")
        if cohesion:
            rows_by_sweep[name + "_cohesion"] = dem_rows(name, parameter, values, results,
                                                         quantity="cohesion")
            infos[name + "_cohesion"] = infos[name] + " Wall time: both legs."
    cg_info = None
    if layout["_cg_source"] is not None:
        cg_rows, cg_info = cg_sweep(dem[layout["_cg_source"]]["snapshots"], CG_WIDTHS[mode])
        rows_by_sweep["coarse_graining"] = cg_rows
        infos["coarse_graining"] = (
            f"{cg_info['snapshots']} snapshots of the {cg_info['particles']}-disc base run, "
            f"Gaussian kernel (cut 3 w), grid {cg_info['grid_shape'][0]} x "
            f"{cg_info['grid_shape'][1]} (spacing d/4) with periodic images; cell value "
            f"-sigma_xy = {cg_info['cell_shear_stress']:.0f} Pa (contact part; kinetic part "
            f"~I^2); its scatter over the snapshots: {100 * cg_rows[-1]['noise']:.1f} %. The "
            "error is the noise of a local reading, not a bias; mean dev. = cell mean of the "
            "field against the cell value (a check of the images and the sum rule). Widths "
            "with 6 w > the cell are left out.")
    if fem:
        rows_by_sweep["fem_mesh"] = fem_rows(fem)
        infos["fem_mesh"] = (f"c = {FEM['c']:g} Pa, phi = psi = {FEM['phi']:g} deg, sigma = "
                             f"{FEM['sigma']:g} Pa, E = 1000 (sigma + c), nu = {FEM['nu']:g}, "
                             f"L x H = {FEM['length']:g} x {FEM['height']:g}, nx = 3 ny, "
                             f"{FEM['n_steps']} steps; deterministic (no scatter).")
    elapsed = time.perf_counter() - start
    executor_name = ("dask.distributed " + options.scheduler) if options.scheduler else \
        f"ProcessPoolExecutor({options.workers})"
    saved = {"mode": mode, "model": MODEL, "sigma": SIGMA, "executor": executor_name,
             "wall_seconds": elapsed, "estimated_particle_steps": budget,
             "sweeps": rows_by_sweep, "infos": infos,
             "runs": [_strip_snapshots(r) for r in dem], "fem_runs": fem,
             "coarse_graining": cg_info, "sections": sorted(only) if only else list(SECTIONS)}
    out = output_folder(options.out)   # only now: nothing is written if a run fails
    text, picks = render(saved, out, COSTS[options.cost])
    write_json(out / "accuracy_cost.json", saved)
    print(text)
    print(f"wall time {elapsed:.1f} s; wrote {out}/accuracy_cost.md, .json, .png")
    headline({"picks": picks, "wall_seconds": elapsed})
    return {"sweeps": rows_by_sweep, "picks": picks, "runs": dem, "wall_seconds": elapsed}


def render(saved: dict, out, cost="wall_seconds") -> tuple[str, dict]:
    """Write accuracy_cost.md and .png of a study result (``saved``, the JSON payload; its
    recommendation and picks are filled in); returns (Markdown text, picks)."""
    rows_by_sweep = saved["sweeps"]
    advice, picks = recommendation(rows_by_sweep, saved["mode"], cost)
    saved["recommendation"], saved["picks"], saved["cost"] = advice, picks, cost
    tables = markdown_tables(rows_by_sweep, saved.get("infos", {}))
    text = (f"# Accuracy against cost ({saved['mode']} mode)\n\n"
            f"Law {saved['model']} (f0 = 5 nN, mu = 0.5) at sigma = {saved['sigma']:g} Pa in the "
            f"periodic simple-shear cell; executor {saved['executor']}; study wall time "
            f"{saved['wall_seconds']:.0f} s; costs in {cost.split('_')[0]} time.\n\n"
            f"{tables}\n## Recommendation\n\n{advice}\n")
    (Path(out) / "accuracy_cost.md").write_text(text)
    plot(rows_by_sweep, Path(out) / "accuracy_cost.png", cost)
    return text, picks


def rerender(path, out, cost="wall_seconds") -> str:
    """Redraw the Markdown and the figure of a saved accuracy_cost.json (e.g. in CPU time)."""
    text, _ = render(load_saved(path), out, cost)
    return text


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.accuracy_cost"))
