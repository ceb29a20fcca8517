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
data (:func:`studies.accuracy_cost.tasks.dem_task`, :func:`studies.accuracy_cost.tasks.fem_task`;
:func:`studies.accuracy_cost.sweeps.run_specs` makes their :class:`studies.runner.RunSpec` s)
through :meth:`studies.runner.Runner.map`, the FEM runs and then the DEM runs most expensive
first (:func:`studies.accuracy_cost.sweeps.run_cost`), on a process pool (``--workers``,
default 2) or, with ``--scheduler ADDRESS``, a ``dask.distributed`` cluster. Nothing is
stored: every run is computed, since its time is what the study measures. The DEM is
deterministic for a seed, so both executors give the same numbers (tested).

Coarse graining (:func:`homogenize.coarse_grain.coarse_grain`, Gaussian kernel cut at 3 w -
fields only, no gradients, for which docs/homogenize.md allows that cut - grid spacing d/4;
widths whose support, 6 w across, is wider than the cell are left out): on the snapshots that the base run of the time-step sweep takes at the end of its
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
import time

from micro.cli import input_file
from studies.accuracy_cost.analysis import RESOLVED, dem_rows, fem_rows
from studies.accuracy_cost.coarse_graining import cg_sweep
from studies.accuracy_cost.report import load_saved, render
from studies.accuracy_cost.sweeps import (BASE_FULL, BASE_QUICK, CG_WIDTHS, FEM_NY, SECTIONS,
                                          plan, run_cost, run_specs)
from studies.accuracy_cost.tasks import FEM, MODEL, SIGMA, estimated_cost
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)

COSTS = {"wall": "wall_seconds", "cpu": "cpu_seconds"}   # --cost: the cost axis


def _strip_snapshots(result):
    out = copy.copy(result)
    out.pop("snapshots", None)
    return out


def section_list(text: str) -> set[str]:
    """An argparse ``type``: a comma list of :data:`~studies.accuracy_cost.sweeps.SECTIONS`
    (at least one)."""
    names = {name.strip() for name in text.split(",") if name.strip()}
    unknown = sorted(names - set(SECTIONS))
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be a comma list of sections of "
            f"{','.join(SECTIONS)}" + (f" (unknown: {', '.join(unknown)})" if unknown else ""))
    return names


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
            f"Gaussian kernel (cut {cg_info['cut_over_width']:g} w), grid "
            f"{cg_info['grid_shape'][0]} x "
            f"{cg_info['grid_shape'][1]} (spacing d/4) with periodic images; cell value "
            f"-sigma_xy = {cg_info['cell_shear_stress']:.0f} Pa (contact part; kinetic part "
            f"~I^2); its scatter over the snapshots: {100 * cg_rows[-1]['noise']:.1f} %. The "
            "error is the noise of a local reading, not a bias; mean dev. = cell mean of the "
            "field against the cell value (a check of the images and the sum rule). Widths "
            f"with {2 * cg_info['cut_over_width']:g} w > the cell are left out.")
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
