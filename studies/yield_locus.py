"""Study: yield loci of the Table 1 contact laws as a measurement (the original Figure 5 and
Table 1), by the replicated shear test.

``python -m studies.yield_locus [--quick] [--laws hooke,kc2e8,kc8e8] [--particles N]
[--inertial I] [--preparations P] [--snapshots K] [--kappa-s K] [--seed S] [--max-strain E]
[--steps-per-contact N_c]
[--failure-strain E] [--failure-window A,B] [--rest T] [--unload-speed F]
[--tau-pre {continuation,record}] [--workers N] [--scheduler ADDRESS] [--fresh] --out DIR``
(options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

For each law (Hooke + constant adhesion; cohesive kc = 2e8; cohesive kc = 8e8 N/m, all with
f0 = 5 nN, mu = 0.5, e = 0.5) one yield locus at the consolidation stress sigma_pre = 3 kPa on
the periodic simple-shear cell (:mod:`micro.scenes.periodic_shear`), by the replicated shear
test of docs/physics.md section 8 (:mod:`micro.scenes.replicated_test`): P independent
packings (seeds S, S + 1, ...) presheared to a critical state (tau and height), K snapshots of
each 0.2 strain apart, and from every snapshot the same steps at 0.2, 0.4, 0.6 and 0.8
sigma_pre and at the control sigma_sh = sigma_pre: unload tau (reversing at a tenth of the
shear rate), reduce sigma, rest 10 contact times, shear 0.3; the failure stress is the window
mean over strain 0.15-0.3, and tau_pre the same window mean of the preshear continued from
every snapshot (:data:`PROTOCOL`: chosen by the control, docs/results.md section 7; the
earlier protocol - unload at the shear rate, 100 contact times of rest, shear 0.15, window
0.03-0.12, tau_pre the steady record's mean - is ``--unload-speed 1 --rest 100
--failure-strain 0.15 --failure-window 0.03,0.12 --tau-pre record``, the other studies'
default). ``results.json`` also gives every locus read over the early window 0.03-0.12 of the
same curves (``early_window``). Every preparation and every curve
is one stored run (:func:`studies.pipeline.runs.replicated_runs` through
:class:`studies.runner.Runner`, kept in ``OUT/runs``, so a rerun or an interrupted study
reuses them). The locus is :func:`homogenize.yield_locus.evaluate` of the points with the
(packings, snapshots) values as replicates and ``common_seeds`` (the joint hierarchical
bootstrap: docs/homogenize.md "Bootstrap intervals"); with one packing the snapshots are
resampled alone and a flag says the intervals are too narrow.

A preshear point up to 3 combined standard errors above the line gets the fallback circle
(``case``); the replicated test flags it beyond 2 either side; further above, the locus is
rejected and the row says why (a result, not a crash), as for a run that diverged or reached
no critical state.

Conventions: 2D discs of thickness L_z = mean diameter (3 um); a stress is a force over
(length x L_z). The original paper divides by "d_z" without stating it, so absolute stresses
compare up to that convention: compare tau_c / sigma_pre and phi. Stiffnesses are scaled to
kappa_s and the rate set by the inertial number (docs/physics.md section 7; both recorded).
The default mode runs the regime the regime study chose (:mod:`studies.regime`,
docs/results.md section 7): kappa_s = 1e4 (:data:`KAPPA_S`), I = 1e-2, N_c = 50, 2,000 discs,
six packings (:data:`PREPARATIONS`) presheared up to 8 strain (:data:`MAX_STRAIN`).

Writes ``results.json`` (per law: the keys of :func:`law_result`), ``yield_locus.png`` (loci
with intervals and Mohr circles against the original's lines), ``shear_curves.png`` (the
ensemble-mean curves per sigma with their standard errors), ``yield_locus.h5`` (the curves
and the steady records) and ``yield_locus_<law>_*.vtu`` (the first snapshot of the first
packing: particles and contact network).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import h5py
import matplotlib.pyplot as plt
import numpy as np

from micro.cli import integer, real, run
from micro.contact.presets import DEFAULT_F0, TABLE1
from micro.contact.timestep import DEFAULT_STEPS_PER_CONTACT
from micro.dem.engine import Engine
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.dem.vtk import export
from micro.scenes.replicated_test import assemble
from studies.pipeline.runs import (CURVE_SETTINGS, QUICK_CRITICAL, REPLICATED_SETTINGS,
                                   critical_preshear_spec, evaluate_replicated,
                                   replicated_runs, steady_preshear)
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)

#: the laws by their short names (``--laws``) and their Table 1 presets
LAWS = {"hooke": "hooke", "kc2e8": "cohesive_kc2e8", "kc8e8": "cohesive_kc8e8"}
EXPERIMENT = {"phi": 26.0, "cohesion": 3090.0}
ORIGINAL_KC8E8 = {"phi": 20.0, "cohesion": 1130.0}
SIGMA_PRE = 3e3
FRACTIONS = (0.2, 0.4, 0.6, 0.8)
#: the regime of the default mode, chosen by the regime study (docs/results.md section 7): the
#: kc = 2e8 locus at kappa_s = 1e3 reads its cohesion 4.2 combined standard errors above the
#: kappa_s = 1e4 value, which 3e4 reproduces; I = 1e-2, N_c = 50 and N = 2,000 hold against
#: 3e-3, 20 and 4,000. ``--quick`` keeps kappa_s = 1e3 (a chain check, 2.5x cheaper)
KAPPA_S = 1e4
#: the default mode's preshear budget in strain: within 4, six of the twelve cohesive packings
#: of the six-packing run were still drifting; all reached a critical state by 7.4
MAX_STRAIN = 8.0
#: the default mode's packings per law: three left the kc = 2e8 cohesion at -29 / +41 %
PREPARATIONS = 6
#: this study's protocol (module docstring): the control on eight stored kc = 2e8 critical
#: states (2,000 discs, I = 1e-2) read tau / tau_pre(record) = 1.046 +- 0.015 on the continued
#: preshear over 0.15-0.3, 1.050 +- 0.022 after an unload at 0.1 of the shear rate and a rest
#: of 10 t_c, 1.086 +- 0.012 after the unload at the shear rate (docs/results.md section 7)
PROTOCOL = {"failure_strain": 0.3, "failure_window": (0.15, 0.3), "relax_contacts": 10.0,
            "unload_speed": 0.1, "tau_pre": "continuation"}
#: the early window every locus is also read over (the earlier protocol's)
EARLY_WINDOW = (0.03, 0.12)


def protocol_arguments(protocol: dict = PROTOCOL) -> dict:
    """The keyword arguments of :func:`studies.pipeline.runs.replicated_runs` for ``protocol``
    (default :data:`PROTOCOL`, the one every locus study shares): the curve steps
    (failure strain, rest in contact times, unload speed as a fraction of the shear rate), the
    failure window and ``references`` (tau_pre read on the continued preshears)."""
    return {"failure_window": tuple(protocol["failure_window"]),
            "references": protocol["tau_pre"] == "continuation",
            **{key: protocol[key] for key in ("failure_strain", "relax_contacts",
                                              "unload_speed")}}


def law_list(text: str) -> list[str]:
    """An argparse ``type``: a comma-separated list of law names from :data:`LAWS`."""
    names = [name.strip() for name in text.split(",") if name.strip()]
    bad = [name for name in names if name not in LAWS]
    if not names or bad:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be a comma-separated list of {', '.join(LAWS)}")
    return list(dict.fromkeys(names))


def strain_window(text: str) -> tuple[float, float]:
    """An argparse ``type``: ``A,B``, two strains with 0 <= A < B."""
    try:
        a, b = (float(part) for part in text.split(","))
    except ValueError:
        a = b = float("nan")
    if not 0.0 <= a < b:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be two strains A,B with 0 <= A < B, e.g. 0.15,0.3")
    return (a, b)


def preparation_specs(law, *, particles, inertial, kappa_s, preparations, snapshots, seed,
                      **critical):
    """The ``critical_preshear`` specs of one law's packings (seeds seed, seed + 1, ...);
    ``critical``: settings of the critical-state test (the quick mode's
    :data:`studies.pipeline.runs.QUICK_CRITICAL`)."""
    return [critical_preshear_spec(**TABLE1[LAWS[law]], f0=DEFAULT_F0, mu=0.5,
                                   particles=particles, seed=seed + k, inertial=inertial,
                                   kappa_s=kappa_s, sigma_pre=SIGMA_PRE, snapshots=snapshots,
                                   **critical)
            for k in range(preparations)]


def _ci(interval):
    return None if interval is None else [float(interval[0]), float(interval[1])]


def law_result(runs, locus, why, *, particles, inertial, kappa_s):
    """The ``results.json`` entry of one law: its settings, the replicated test (tau_pre, the
    control, the points with intervals and n, flags, the strain at which the critical state was
    accepted) and the locus (phi_lin, cohesion, sigma_c, sigma_1, ffc with intervals), or
    ``failed`` with why; stresses in Pa, angles in degrees."""
    out = {"particles": particles, "inertial_number": inertial, "kappa_s": kappa_s,
           "preparations": len(runs.good),
           "failed_preparations": [p["failed"] for p in runs.preparations if "failed" in p],
           "wall_seconds": runs.seconds}
    test = runs.test
    if test is None:
        return {**out, "failed": runs.failed}
    groups = runs.good[0]["dimensionless_groups"]
    out.update({
        "replicates_per_point": test.control.n, "sigma_pre": test.sigma_pre,
        "tau_pre": test.tau_pre, "tau_pre_ci": _ci(test.tau_pre_interval),
        "tau_pre_statistic": test.tau_pre_statistic, "tau_pre_record": test.tau_pre_record,
        "control": {"sigma": test.control.sigma, "tau": test.control.tau,
                    "tau_ci": _ci(test.control.tau_interval),
                    "excess": None if test.control_excess is None else
                    {"mean": test.control_excess[0], "ci": list(test.control_excess[1:])}},
        "points": [{"sigma": p.sigma, "tau": p.tau, "tau_ci": _ci(p.tau_interval), "n": p.n}
                   for p in test.points],
        "flags": list(test.flags),
        "preshear_offset_standard_errors": test.preshear_offset,
        "steady_strain": float(np.mean([c.strain for c in test.critical])),
        "steady_strains": [c.strain for c in test.critical],
        "dimensionless_groups": groups, "scaling": runs.good[0]["scaling"],
        **runs.packing()})
    if locus is None:
        return {**out, "failed": why}
    out.update({
        "phi_lin": locus.phi_lin, "phi_lin_ci": _ci(locus.phi_lin_interval),
        "cohesion": locus.cohesion, "cohesion_ci": _ci(locus.cohesion_interval),
        "sigma_c": locus.sigma_c, "sigma_c_ci": _ci(locus.sigma_c_interval),
        "sigma_1": locus.sigma_1, "sigma_1_ci": _ci(locus.sigma_1_interval),
        "ffc": locus.ffc, "ffc_ci": _ci(locus.ffc_interval), "phi_e": locus.phi_e,
        "mohr_centre": locus.mohr_centre, "mohr_radius": locus.mohr_radius,
        "flowability": locus.flowability, "cohesion_status": locus.cohesion_status,
        "case": locus.case, "interval_method": locus.interval_method,
        "cohesion_over_sigma_pre": locus.cohesion / test.sigma_pre})
    return out


def early_reading(runs) -> dict:
    """The test of ``runs`` read over :data:`EARLY_WINDOW` instead (the same curves and, with
    references, the same continued preshears): tau_pre, the control, the points and the locus
    (or why none), stresses in Pa, angles in degrees."""
    test = runs.test
    early = assemble([steady_preshear(p) for p in runs.good], runs.curves,
                     [p.target_sigma for p in (*test.points, test.control)],
                     failure_window=EARLY_WINDOW, references=runs.references)
    locus, why = evaluate_replicated(early)
    out = {"window": list(EARLY_WINDOW), "tau_pre": early.tau_pre,
           "tau_pre_ci": _ci(early.tau_pre_interval),
           "control": {"tau": early.control.tau, "tau_ci": _ci(early.control.tau_interval)},
           "points": [{"sigma": p.sigma, "tau": p.tau, "tau_ci": _ci(p.tau_interval)}
                      for p in early.points], "flags": list(early.flags)}
    if locus is None:
        return {**out, "failed": why}
    return {**out, "phi_lin": locus.phi_lin, "phi_lin_ci": _ci(locus.phi_lin_interval),
            "cohesion": locus.cohesion, "cohesion_ci": _ci(locus.cohesion_interval)}


def plot_loci(results, tests, path):
    figure, axis = plt.subplots(figsize=(7.5, 5.2), constrained_layout=True)
    sigma = np.linspace(0, 1.6 * SIGMA_PRE, 100)
    for line, style, label in ((EXPERIMENT, "k-", "experiment TiO2 (26 deg, 3.09 kPa)"),
                               (ORIGINAL_KC8E8, "k--", "original simulation, kc = 8e8 "
                                                        "(20 deg, 1.13 kPa)")):
        axis.plot(sigma, line["cohesion"] + sigma * math.tan(math.radians(line["phi"])), style,
                  lw=1, label=label)
    angles = np.linspace(0, np.pi, 100)
    for index, (name, row) in enumerate(results.items()):
        test, color = tests.get(name), f"C{index}"
        if test is None:
            continue
        for point in (*test.points, test.control):
            lo, hi = point.tau_interval
            axis.errorbar(point.sigma, point.tau, yerr=[[point.tau - lo], [hi - point.tau]]
                          if math.isfinite(lo) else None, fmt="s" if point.control else "o",
                          color=color, mfc="none" if point.control else color, ms=6, capsize=2)
        if "phi_lin" not in row:
            axis.plot(test.sigma_pre, test.tau_pre, "*", color=color, ms=10,
                      label=f"{name}: no locus ({row['failed'].split(':')[0]})")
            continue
        axis.plot(test.sigma_pre, test.tau_pre, "*", color=color, ms=10)
        axis.plot(sigma, row["cohesion"] + sigma * math.tan(math.radians(row["phi_lin"])), "-",
                  color=color, lw=1, label=f"{name}: phi_lin = {row['phi_lin']:.1f} deg, "
                                           f"c = {row['cohesion']:.0f} Pa")
        axis.plot(row["mohr_centre"] + row["mohr_radius"] * np.cos(angles),
                  row["mohr_radius"] * np.sin(angles), ":", color=color, lw=1)
    axis.set_xlim(0, 1.7 * SIGMA_PRE)
    axis.set_ylim(0, 1.9 * SIGMA_PRE)
    axis.set_aspect("equal", adjustable="box")  # Mohr circles drawn round
    axis.set_xlabel("normal stress sigma [Pa]")
    axis.set_ylabel("shear stress tau [Pa]")
    axis.set_title("Replicated yield loci at sigma_pre = 3 kPa (star: preshear; open square: "
                   "control; bars: 95 %; dotted: Mohr circles)", fontsize=8)
    axis.legend(fontsize=7, loc="upper left")
    figure.savefig(path, dpi=130)
    plt.close(figure)


def plot_curves(tests, path):
    figure, axes = plt.subplots(1, max(len(tests), 1), figsize=(4.2 * max(len(tests), 1), 3.6),
                                constrained_layout=True, squeeze=False)
    for axis, (name, test) in zip(axes[0], tests.items()):
        for index, (target, (grid, curves)) in enumerate(sorted(test.curves.items())):
            mean = curves.mean(axis=0) / test.tau_pre
            error = (curves.std(axis=0, ddof=1) / math.sqrt(len(curves)) / test.tau_pre
                     if len(curves) > 1 else np.zeros_like(mean))
            axis.plot(grid, mean, color=f"C{index}", lw=1,
                      label=f"sigma_sh = {target / SIGMA_PRE:.1f} sigma_pre (n = {len(curves)})")
            axis.fill_between(grid, mean - error, mean + error, color=f"C{index}", alpha=0.2)
        axis.axhline(1.0, color="k", lw=0.5)
        axis.set_title(name, fontsize=9)
        axis.set_xlabel("shear strain after the start at sigma_sh [-]")
        axis.set_ylabel("ensemble-mean tau / tau_pre [-]")
        axis.legend(fontsize=6)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def _interval_text(value):
    return "-" if value is None else f"[{value[0]:.3g}, {value[1]:.3g}]"


def markdown(results):
    lines = ["| law | tau_pre [Pa] | control [Pa] | phi_lin [deg] | cohesion [Pa] | "
             "sigma_c [Pa] | sigma_1 [Pa] | ffc | flags |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        if "tau_pre" not in r:
            lines.append(f"| {name} | no locus: {r['failed']} | | | | | | | |")
            continue
        head = (f"| {name} | {r['tau_pre']:.0f} {_interval_text(r['tau_pre_ci'])} "
                f"| {r['control']['tau']:.0f} {_interval_text(r['control']['tau_ci'])} ")
        if "phi_lin" not in r:
            lines.append(head + f"| no locus: {r['failed']} | | | | | {len(r['flags'])} |")
            continue
        lines.append(head +
                     f"| {r['phi_lin']:.1f} {_interval_text(r['phi_lin_ci'])} "
                     f"| {r['cohesion']:.0f} {_interval_text(r['cohesion_ci'])} "
                     f"| {r['sigma_c']:.0f} {_interval_text(r['sigma_c_ci'])} "
                     f"| {r['sigma_1']:.0f} {_interval_text(r['sigma_1_ci'])} "
                     f"| {r['ffc']:.2f} {_interval_text(r['ffc_ci'])} | {len(r['flags'])} |")
    return "\n".join(lines)


def write_records(path, runs_by_law):
    with h5py.File(path, "w") as handle:
        for name, runs in runs_by_law.items():
            group = handle.create_group(name)
            if runs.test is None:
                group.attrs["failed"] = runs.failed
                continue
            for k, preparation in enumerate(runs.good):
                for key, values in preparation["steady"].items():
                    group[f"preparation_{k}/steady/{key}"] = values
            for target, (grid, curves) in runs.test.curves.items():
                curve = group.create_group(f"curves/sigma_{target:.0f}")
                curve["strain"], curve["tau"] = grid, curves
                curve.attrs["sigma_target"] = target
            group.attrs["scene"] = runs.good[0]["scene_json"]


def options_of(argv=None):
    """The parsed command line (``argv``; default ``sys.argv[1:]``), the failure window checked
    against the failure strain."""
    arguments = parser("python -m studies.yield_locus", __doc__.splitlines()[0],
                       "results/yield_locus")
    arguments.add_argument("--laws", type=law_list, default=list(LAWS),
                           help=f"comma-separated laws of {', '.join(LAWS)} (default: all)")
    arguments.add_argument("--particles", type=integer(16, 20000), default=None,
                           help="discs per periodic cell, >= 16 (default: 2000; quick 100)")
    arguments.add_argument("--inertial", type=real(0, 1, low_open=True, high_open=True),
                           default=None, help="inertial number I [-] of the shear (default "
                                              "and quick: 1e-2)")
    arguments.add_argument("--preparations", type=integer(1, 64), default=None,
                           help=f"independent packings per law (default: {PREPARATIONS}; "
                                "quick 2)")
    arguments.add_argument("--snapshots", type=integer(1, 32), default=None,
                           help="snapshots of each steady preshear, 0.2 strain apart "
                                "(default: 4; quick 2)")
    arguments.add_argument("--kappa-s", type=real(10, 1e7), default=None,
                           help="stiffness number kappa_s [-] the stiffnesses are scaled to "
                                f"(default: {KAPPA_S:g}; quick 1e3)")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="seed of the first packing (the others: seed + 1, ...)")
    arguments.add_argument("--steps-per-contact", type=real(10, 500),
                           default=DEFAULT_STEPS_PER_CONTACT,
                           help="N_c of the time step dt = t_c / N_c, in [10, 500] (default: "
                                "%(default)g; below it with a warning: a regime study of the "
                                "step)")
    arguments.add_argument("--max-strain", type=real(0.5, 50), default=None,
                           help="most preshear strain to reach a critical state (default: "
                                f"{MAX_STRAIN:g}; quick "
                                f"{REPLICATED_SETTINGS['max_strain']:g})")
    arguments.add_argument("--failure-strain", type=real(0, 2, low_open=True),
                           default=PROTOCOL["failure_strain"],
                           help="shear strain of every curve at sigma_sh (default: "
                                "%(default)g)")
    arguments.add_argument("--failure-window", type=strain_window,
                           default=PROTOCOL["failure_window"],
                           help="A,B: the strain window of the failure stress, 0 <= A < B <= "
                                "the failure strain (default: "
                                f"{PROTOCOL['failure_window'][0]:g},"
                                f"{PROTOCOL['failure_window'][1]:g})")
    arguments.add_argument("--rest", type=real(1, 1e4), default=PROTOCOL["relax_contacts"],
                           help="contact times of rest at sigma_sh before the shear (default: "
                                "%(default)g)")
    arguments.add_argument("--unload-speed", type=real(0, 1, low_open=True),
                           default=PROTOCOL["unload_speed"],
                           help="the reverse rate of the unload, as a fraction of the shear "
                                "rate, 0 < F <= 1 (default: %(default)g)")
    arguments.add_argument("--tau-pre", choices=("continuation", "record"),
                           default=PROTOCOL["tau_pre"],
                           help="tau_pre as the window mean of the preshear continued from "
                                "every snapshot, or as the steady record's mean (default: "
                                "%(default)s)")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(argv)
    window = options.failure_window
    if not window[1] <= options.failure_strain:
        arguments.error(f"argument --failure-window: {window[0]:g},{window[1]:g} is not "
                        f"allowed: must end at or before the failure strain "
                        f"{options.failure_strain:g}")
    return options


def mode_settings(options) -> tuple[dict, dict]:
    """The packings' settings of ``options`` (:func:`preparation_specs`' keywords) and the
    critical-state test's: each option's value, else its default-mode value (the regime of
    :data:`KAPPA_S`, :data:`PREPARATIONS`, :data:`MAX_STRAIN`) or its quick-mode value."""
    settings = dict(
        particles=options.particles if options.particles is not None else
        by_mode(options, 2000, 100),
        inertial=options.inertial if options.inertial is not None else 1e-2,
        preparations=options.preparations if options.preparations is not None else
        by_mode(options, PREPARATIONS, 2),
        snapshots=options.snapshots if options.snapshots is not None else by_mode(options, 4, 2),
        kappa_s=options.kappa_s if options.kappa_s is not None else
        by_mode(options, KAPPA_S, 1e3), seed=options.seed)
    critical = dict(QUICK_CRITICAL) if options.quick else {"max_strain": MAX_STRAIN}
    if options.max_strain is not None:
        critical["max_strain"] = options.max_strain
    if options.steps_per_contact != DEFAULT_STEPS_PER_CONTACT:
        critical["steps_per_contact"] = options.steps_per_contact
    return settings, critical


def main(argv=None):
    options = options_of(argv)
    failure_strain, window = options.failure_strain, options.failure_window
    settings, critical = mode_settings(options)
    start = time.perf_counter()
    curve = {"failure_strain": failure_strain, "relax_contacts": options.rest,
             "unload_speed": options.unload_speed}
    references = options.tau_pre == "continuation"
    loci = [preparation_specs(law, **settings, **critical) for law in options.laws]
    with Runner.from_options(options, store=options.out / "runs", progress="DEM runs") as runner:
        runs_by_law = dict(zip(options.laws, replicated_runs(
            runner, loci, FRACTIONS, failure_window=window, references=references, **curve)))
    results, tests = {}, {}
    for name, runs in runs_by_law.items():
        locus, why = evaluate_replicated(runs.test) if runs.test is not None else \
            (None, runs.failed)
        if runs.test is not None:
            tests[name] = runs.test
        results[name] = law_result(runs, locus, why, particles=settings["particles"],
                                   inertial=settings["inertial"], kappa_s=settings["kappa_s"])
        results[name]["steps_per_contact"] = options.steps_per_contact
        if runs.test is not None and tuple(window) != EARLY_WINDOW and \
                failure_strain >= EARLY_WINDOW[1]:
            results[name]["early_window"] = early_reading(runs)
        print(f"{name}: phi_lin = {locus.phi_lin:.1f} deg, c = {locus.cohesion:.0f} Pa, "
              f"{len(results[name]['flags'])} flags" if locus else f"{name}: no locus ({why})")
    out = output_folder(options.out)    # the runs are in OUT/runs; the results only now
    plot_loci(results, tests, out / "yield_locus.png")
    plot_curves(tests, out / "shear_curves.png")
    write_records(out / "yield_locus.h5", runs_by_law)
    for name, runs in runs_by_law.items():
        if runs.good:
            scene = Scene.from_json(runs.good[0]["scene_json"])
            engine = Engine(scene, state=State.from_arrays(scene, runs.good[0]["snapshots"]["0"]))
            engine.advance(1, observe=True)
            export(engine, out, stem=f"yield_locus_{name}")
    table = markdown(results)
    elapsed = time.perf_counter() - start
    write_json(out / "results.json", {
        **results, "settings": {**settings, "sigma_pre": SIGMA_PRE, "fractions": FRACTIONS,
                                "quick": options.quick,
                                "thickness_convention": "L_z = mean diameter"},
        "protocol": {**REPLICATED_SETTINGS, **CURVE_SETTINGS, **critical, **curve,
                     "failure_window": window, "tau_pre": options.tau_pre},
        "markdown": table, "wall_seconds": elapsed,
        "runs": {"computed": runner.computed, "reused": runner.reused}})
    print(table)
    print(f"wall time {elapsed:.1f} s; wrote {out}/results.json, yield_locus.png, "
          f"shear_curves.png, yield_locus.h5, .vtu")
    headline({name: ({"failed": r["failed"]} if "failed" in r else
                     {"phi_lin": r["phi_lin"], "cohesion": r["cohesion"], "ffc": r["ffc"],
                      "flags": len(r["flags"])}) for name, r in results.items()})
    return results


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.yield_locus"))
