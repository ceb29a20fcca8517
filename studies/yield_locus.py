"""Study: yield loci of the three Table 1 contact laws (the original Figure 5 and Table 1).

``python -m studies.yield_locus [--quick] [--out DIR] [--particles N] [--inertial I]
[--workers N] [--scheduler ADDRESS] [--fresh]`` (options, ranges and exit statuses: ``--help``
and ``docs/cli.md``)

For each preset (Hooke + constant adhesion; cohesive kc = 2e8; cohesive kc = 8e8 N/m, all with
f0 = 5 nN, mu = 0.5) one yield locus at the consolidation stress sigma_pre = 3 kPa: a periodic
simple-shear cell (:mod:`micro.scenes.periodic_shear`; the wall-free reference of the Jenike
cell) is presheared to steady state and sheared to failure at 0.2, 0.4, 0.6 and 0.8 sigma_pre
(:mod:`micro.scenes.yield_test`; the runs of :mod:`studies.pipeline.runs`: the three
preshears, then the twelve points, in parallel through :class:`studies.runner.Runner`, each
stored in ``OUT/runs`` so that a rerun reuses them), and the locus evaluated by
:func:`homogenize.yield_locus.evaluate` (phi_lin, cohesion, sigma_c, sigma_1, ffc with t-based
95 % intervals from the scatter of the four points). Drawn with the steady-state Mohr circles
against the experimental TiO2 locus (phi_i = 26 deg, tau_c = 3.09 kPa) and the original
simulation's result for the kc = 8e8 preset (phi_i = 20 deg, tau_c = 1.13 kPa).

Conventions: 2D discs of thickness L_z = mean diameter (3 um); a stress is a force over
(length x L_z). The original paper divides by "d_z" without stating it, so absolute stresses
compare up to that convention. Stiffnesses are scaled to kappa_s = 1e3 and the rate set by the
inertial number (docs/physics.md section 7; both recorded). Writes ``yield_locus.png``,
``yield_locus.json`` (table + loci + scaling), ``yield_locus.h5`` (shear records) and
``yield_locus_<preset>_*.vtu`` (the presheared packing: particles and contact network).
"""

from __future__ import annotations

import sys
import time

import h5py
import matplotlib.pyplot as plt
import numpy as np

from homogenize.yield_locus import evaluate
from micro.cli import integer, one_line, real, run
from micro.contact.presets import DEFAULT_F0, TABLE1
from micro.dem.vtk import export
from studies.pipeline.runs import cell_of, preshear_spec, yield_runs
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)

PRESETS = ("hooke", "cohesive_kc2e8", "cohesive_kc8e8")
EXPERIMENT = {"phi": 26.0, "cohesion": 3090.0}
ORIGINAL_KC8E8 = {"phi": 20.0, "cohesion": 1130.0}
SIGMA_PRE = 3e3
FRACTIONS = (0.2, 0.4, 0.6, 0.8)


def preset_spec(name, *, particles, inertial, seed):
    """The preshear of the Table 1 preset ``name`` (f0 = 5 nN, mu = 0.5, e = 0.5: the law of
    :func:`micro.contact.table1_preset`) on the periodic cell at sigma_pre."""
    return preshear_spec(**TABLE1[name], f0=DEFAULT_F0, mu=0.5, particles=particles, seed=seed,
                         inertial=inertial, sigma_pre=SIGMA_PRE)


def _outcome(test, above):
    """(locus, None) or (None, why): a failed run or a rejected locus is a result, reported."""
    failed = next((run["failed"] for run in (test.pre, *test.points) if "failed" in run), None)
    if failed is not None:
        return None, failed
    try:
        # a preshear point above the fitted locus by up to `above` x tau_pre (the point-to-point
        # scatter of tau in cells of 100-200 discs) gets the stated fallback circle (case
        # recorded)
        return evaluate(test.preshear, test.shear_points,
                        above_tolerance=above * test.preshear[1]), None
    except ValueError as error:         # homogenize's checks: the locus is rejected
        return None, f"locus rejected: {one_line(error)}"


def run_presets(runner, *, particles, inertial, seed, failure_strain, above):
    """{preset: (cell, runs, locus or None, why not or None)}: every preset's preshear, then all
    shear points, through ``runner``."""
    specs = [preset_spec(name, particles=particles, inertial=inertial, seed=seed)
             for name in PRESETS]
    results = {}
    for name, spec, test in zip(PRESETS, specs, yield_runs(runner, specs, FRACTIONS,
                                                          failure_strain)):
        results[name] = (cell_of(spec.params), test, *_outcome(test, above))
    return results


def plot(results, path):
    figure, axis = plt.subplots(figsize=(7.5, 5.2), constrained_layout=True)
    sigma = np.linspace(0, 1.6 * SIGMA_PRE, 100)
    axis.plot(sigma, EXPERIMENT["cohesion"] + sigma * np.tan(np.radians(EXPERIMENT["phi"])),
              "k-", lw=1.5, label="experiment TiO2 (phi_i = 26 deg, tau_c = 3.09 kPa)")
    axis.plot(sigma, ORIGINAL_KC8E8["cohesion"]
              + sigma * np.tan(np.radians(ORIGINAL_KC8E8["phi"])), "k--", lw=1,
              label="original simulation, kc = 8e8 (20 deg, 1.13 kPa)")
    angles = np.linspace(0, np.pi, 100)
    for index, (name, (cell, test, locus, _)) in enumerate(results.items()):
        color = f"C{index}"
        if locus is None:
            continue
        points = np.array(test.shear_points)
        axis.plot(points[:, 0], points[:, 1], "o", color=color)
        axis.plot(*test.preshear, "s", color=color, mfc="none", ms=8)
        axis.plot(sigma, locus.cohesion + sigma * np.tan(np.radians(locus.phi_lin)), "-",
                  color=color, lw=1,
                  label=f"{name}: phi_lin = {locus.phi_lin:.1f} deg, c = {locus.cohesion:.0f} Pa")
        axis.plot(locus.mohr_centre + locus.mohr_radius * np.cos(angles),
                  locus.mohr_radius * np.sin(angles), ":", color=color, lw=1)
    axis.set_xlim(0, 1.7 * SIGMA_PRE)
    axis.set_ylim(0, 1.9 * SIGMA_PRE)
    axis.set_aspect("equal", adjustable="box")  # Mohr circles drawn round
    axis.set_xlabel("normal stress sigma [Pa]")
    axis.set_ylabel("shear stress tau [Pa]")
    axis.set_title("Yield loci at sigma_pre = 3 kPa (squares: preshear; dotted: Mohr circles)",
                   fontsize=9)
    axis.legend(fontsize=7, loc="upper left")
    figure.savefig(path, dpi=130)
    plt.close(figure)


def table_rows(results):
    rows = []
    for name, (cell, test, locus, why) in results.items():
        if locus is None:
            rows.append({"preset": name, "failed": why})
            continue
        rows.append({
            "preset": name, "phi_lin": locus.phi_lin, "phi_lin_interval": locus.phi_lin_interval,
            "cohesion": locus.cohesion, "cohesion_interval": locus.cohesion_interval,
            "sigma_c": locus.sigma_c, "sigma_c_interval": locus.sigma_c_interval,
            "sigma_1": locus.sigma_1, "sigma_1_interval": locus.sigma_1_interval,
            "ffc": locus.ffc, "ffc_interval": locus.ffc_interval,
            "flowability": locus.flowability, "phi_e": locus.phi_e, "case": locus.case,
            "preshear": test.preshear, "shear_points": test.shear_points,
            "failure_kinds": [p["kind"] for p in test.points],
            "wall_seconds": test.preshear_seconds + test.points_seconds,
            "scaling": test.pre["scaling"],
            "dimensionless_groups": {k: v for k, v in cell.scene.audit(
                stress=SIGMA_PRE, warn=False).items() if k != "warnings"}})
    return rows


def _interval(value):
    return "-" if value is None else f"[{value[0]:.3g}, {value[1]:.3g}]"


def markdown(rows):
    lines = ["| preset | phi_lin [deg] | cohesion [Pa] | sigma_c [Pa] | sigma_1 [Pa] | ffc | class |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        if "failed" in r:
            lines.append(f"| {r['preset']} | no locus: {r['failed']} | | | | | |")
            continue
        lines.append(
            f"| {r['preset']} | {r['phi_lin']:.1f} {_interval(r['phi_lin_interval'])} "
            f"| {r['cohesion']:.0f} {_interval(r['cohesion_interval'])} "
            f"| {r['sigma_c']:.0f} {_interval(r['sigma_c_interval'])} "
            f"| {r['sigma_1']:.0f} {_interval(r['sigma_1_interval'])} "
            f"| {r['ffc']:.2f} {_interval(r['ffc_interval'])} | {r['flowability']} |")
    return "\n".join(lines)


def main(argv=None):
    arguments = parser("python -m studies.yield_locus", __doc__.splitlines()[0],
                       "results/yield_locus")
    arguments.add_argument("--particles", type=integer(16, 20000), default=None,
                           help="discs per periodic cell, >= 16 (4 x 4) (default: 200; "
                                "quick 100)")
    arguments.add_argument("--inertial", type=real(0, 1, low_open=True, high_open=True),
                           default=None,
                           help="inertial number I [-] of the shear (default: 1e-3; quick 1e-2)")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="packing seed (every preset)")
    arguments.add_argument("--above-tolerance", type=real(0, 1), default=0.1,
                           help="how far a preshear point may lie above the fitted locus, as a "
                                "fraction of tau_pre [-] (default: %(default)g)")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(argv)
    particles = options.particles if options.particles is not None else \
        by_mode(options, 200, 100)
    inertial = options.inertial if options.inertial is not None else \
        by_mode(options, 1e-3, 1e-2)
    failure_strain = by_mode(options, 0.3, 0.2)
    start = time.perf_counter()
    with Runner.from_options(options, store=options.out / "runs", progress="DEM runs") as runner:
        results = run_presets(runner, particles=particles, inertial=inertial, seed=options.seed,
                              failure_strain=failure_strain, above=options.above_tolerance)
    for name, (_, _, locus, why) in results.items():
        print(f"{name}: {locus.phi_lin:.1f} deg, c = {locus.cohesion:.0f} Pa" if locus else
              f"{name}: no locus ({why})")
    rows = table_rows(results)
    table = markdown(rows)
    out = output_folder(options.out)   # the runs are in OUT/runs; the results only now
    plot(results, out / "yield_locus.png")
    with h5py.File(out / "yield_locus.h5", "w") as handle:
        for name, (cell, test, locus, why) in results.items():
            group = handle.create_group(name)
            if "failed" in test.pre:
                group.attrs["failed"] = test.pre["failed"]
                continue
            if why:
                group.attrs["failed"] = why
            for key, values in test.record.items():
                group[f"preshear/{key}"] = values
            group["shear_points"] = np.array([(p["sigma"], p["tau"]) for p in test.points
                                              if "failed" not in p]).reshape(-1, 2)
            group.attrs["scene"] = cell.scene.to_json()
    for name, (cell, test, locus, _) in results.items():
        if "failed" in test.pre:
            continue
        engine = test.preshear_engine()
        engine.advance(1, observe=True)
        export(engine, out, stem=f"yield_locus_{name}")
    elapsed = time.perf_counter() - start
    write_json(out / "yield_locus.json", {
        "rows": rows, "markdown": table, "particles": particles, "inertial_number": inertial,
        "sigma_pre": SIGMA_PRE, "thickness_convention": "L_z = mean diameter",
        "wall_seconds": elapsed, "quick": options.quick,
        "runs": {"computed": runner.computed, "reused": runner.reused}})
    print(table)
    print(f"wall time {elapsed:.1f} s; wrote {out}/yield_locus.png, .json, .h5, .vtu")
    headline({r["preset"]: ({"failed": r["failed"]} if "failed" in r else
                            {"phi_lin": r["phi_lin"], "cohesion": r["cohesion"], "ffc": r["ffc"]})
              for r in rows})
    return rows


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.yield_locus"))
