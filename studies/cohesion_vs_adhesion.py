"""Study: macroscopic cohesion against the maximal microscopic attraction |f_min|.

``python -m studies.cohesion_vs_adhesion [--quick] [--particles N] [--preparations P]
[--snapshots K] [--max-strain E] [--seed S] [--workers N] [--scheduler ADDRESS] [--fresh]
--out DIR`` (options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

The original study's key finding: the macroscopic cohesion tau_c follows the maximal
microscopic attraction f_min. Here kc (0 ... 8e8 N/m at k1 = 1e8, k2 = 2e8 N/m) and f0
(2 ... 20 nN) are varied; for each law one yield locus at sigma_pre = 3 kPa on the periodic
shear cell by the replicated shear test with the protocol of ``studies.yield_locus``
(:data:`studies.yield_locus.PROTOCOL`: P packings presheared to a critical state within
8 strain, K snapshots each, points at 0.2-0.8 sigma_pre and the control, each after an unload
at 0.1 of the shear rate and a rest of 10 t_c, sheared 0.3 and read over the window 0.15-0.3, tau_pre read by the
same window on the continued preshears; every preparation and curve a stored run in
``OUT/runs``; the locus with the joint bootstrap over the
packings, :func:`studies.pipeline.runs.evaluate_replicated`; default three 2,000-disc
packings of four snapshots, I = 1e-2, kappa_s = 1e3, :data:`KAPPA_S`) gives tau_c (the locus'
cohesion) with its interval, and the fitted line tau_c = a + b |f_min| is reported with its
interval (weighted least squares would need symmetric errors; the line is the ordinary fit, its
interval from the scatter of the laws about it).

|f_min| at consolidation: :func:`micro.contact.pull_off_force` of the law at the **measured**
mean consolidation force F_N of the presheared packings: the largest load each contact has
carried, k1 delta_max - f0 from its history maximum overlap, averaged over the contacts and
snapshots (:func:`studies.pipeline.runs.packing_measures`; for kc = 0 the law has no history
and the pull-off is f0 whatever F_N). The pull-off of a contact is set by the largest overlap
it reached, not by the force it carries now: in the presheared packings the consolidation
force is 2.5-7 times the mean normal force (quick: 1.85e-7 against 4.0e-8 N for kc = 2e8), and
the cohesion follows |f_min| at the consolidation force (quick, five laws: r = 0.968) better
than at the mean normal force (r = 0.85; both reported per law). A contact loaded to F_N and
unloaded attracts at most |f_min| = (1 + kappa) f0 + kappa F_N (constant-k2 law, kappa =
kc (k2 - k1)/(k1 (k2 + kc))). The 2D Love-Weber estimate F_N = pi sigma_pre d L_z / (phi Z)
(:func:`micro.contact.groups.mean_contact_force`) is reported next to it.

Rumpf-type estimate in 2D. If every contact of a packing of area fraction phi and coordination
Z pulls with the force F, the Love-Weber mean stress (1/2) tr(sigma) = (1/(2 A L_z))
sum_c F |l_c| with N Z / 2 contacts of branch length d and N / A = 4 phi / (pi d^2) particles
per area gives the isotropic tensile strength

    sigma_t = phi Z F / (pi d L_z),

the 2D counterpart of Rumpf's (1 - eps)/eps F / d^2. On a Mohr-Coulomb locus the cohesion is
c = sigma_t tan(phi_lin), so the estimate is tau_c,Rumpf = tan(phi_lin) phi Z |f_min| /
(pi d L_z), drawn beside the DEM points (phi, Z of the presheared packings).

Writes ``cohesion_vs_adhesion.png``, ``.json``, ``.h5`` and the presheared packing of the most
adhesive law as VTK (``cohesion_vs_adhesion_strongest_*.vtu``); the last line is a JSON object with
the fitted slope and intercept.
"""

from __future__ import annotations

import sys
import time

import h5py
import matplotlib.pyplot as plt
import numpy as np

from homogenize.linear_fit import line_fit
from micro.cli import integer, real, run
from micro.contact import LudingParameters, groups, pull_off_force
from micro.dem.engine import Engine
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.dem.vtk import export
from studies.pipeline.runs import (QUICK_CRITICAL, REPLICATED_SETTINGS, critical_preshear_spec,
                                   evaluate_replicated, replicated_runs)
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)
from studies.yield_locus import MAX_STRAIN, protocol_arguments

SIGMA_PRE = 3e3
K1, K2 = 1e8, 2e8
#: the stiffness number of every law's cells: the studies' 1e3, not the yield-locus default's
#: 1e4 (at 1e4 the kc = 2e8 cohesion is a third lower, docs/results.md section 7; the eight
#: laws at 1e4 cost 2.5 times as much)
KAPPA_S = 1e3
FRACTIONS = (0.2, 0.4, 0.6, 0.8)


def laws(quick: bool):
    """(kc, f0) pairs: a kc sweep at f0 = 5 nN and an f0 sweep at kc = 2e8 N/m."""
    kcs = (0.0, 2e8, 8e8) if quick else (0.0, 1e8, 2e8, 4e8, 8e8)
    f0s = (2e-9, 10e-9) if quick else (2e-9, 10e-9, 20e-9)
    return [(kc, 5e-9) for kc in kcs] + [(2e8, f0) for f0 in f0s]


def law_specs(kc, f0, *, particles, inertial, preparations, snapshots, seed, **critical):
    """The preparations (seeds seed, seed + 1, ...) of the law (kc, f0) on the periodic cell at
    sigma_pre: Luding's law with k1, k2 and e = 0.5, Coulomb mu = 0.5 with k_t = 2/7 k1
    (:func:`studies.pipeline.runs.model_of`)."""
    return [critical_preshear_spec(k1=K1, k2=K2, kc=kc, f0=f0, mu=0.5, particles=particles,
                                   seed=seed + k, inertial=inertial, kappa_s=KAPPA_S,
                                   sigma_pre=SIGMA_PRE, snapshots=snapshots, **critical)
            for k in range(preparations)]


def law_row(kc, f0, runs, locus):
    """One law's row: |f_min| at the measured mean contact force, the packing, the locus."""
    packing = runs.packing()
    scene = Scene.from_json(runs.good[0]["scene_json"])
    d, lz = scene.particles.mean_diameter, scene.particles.thickness
    params = LudingParameters(k1=K1, k2=K2, kc=kc, f0=f0)
    preload = packing["mean_consolidation_force"]
    f_min = float(pull_off_force(params, preload))
    phi, coordination = packing["area_fraction"], packing["coordination"]
    rumpf = np.tan(np.radians(locus.phi_lin)) * phi * coordination * f_min / (np.pi * d * lz)
    test = runs.test
    return {"kc": kc, "f0": f0, "kappa": params.kappa, "f_min": f_min,
            "contact_force": preload, "mean_normal_force": packing["mean_normal_force"],
            "f_min_at_mean_normal_force": float(pull_off_force(
                params, max(packing["mean_normal_force"], 0.0))),
            "love_weber_contact_force": groups.mean_contact_force(SIGMA_PRE, d, lz, phi,
                                                                  coordination),
            "area_fraction": phi, "coordination": coordination, "cohesion": locus.cohesion,
            "cohesion_interval": locus.cohesion_interval, "phi_lin": locus.phi_lin,
            "phi_lin_interval": locus.phi_lin_interval, "rumpf_cohesion": float(rumpf),
            "case": locus.case, "flags": list(test.flags), "preparations": len(runs.good),
            "shear_points": test.shear_points, "preshear": (test.sigma_pre, test.tau_pre),
            "control": (test.control.sigma, test.control.tau)}


def main(argv=None):
    arguments = parser("python -m studies.cohesion_vs_adhesion", __doc__.splitlines()[0],
                       "results/cohesion_vs_adhesion")
    arguments.add_argument("--particles", type=integer(16, 20000), default=None,
                           help="discs per periodic cell (default: 2000; quick 100)")
    arguments.add_argument("--preparations", type=integer(1, 64), default=None,
                           help="independent packings per law (default: 3; quick 2)")
    arguments.add_argument("--snapshots", type=integer(1, 32), default=None,
                           help="snapshots of each steady preshear, 0.2 strain apart "
                                "(default: 4; quick 2)")
    arguments.add_argument("--max-strain", type=real(0.5, 50), default=None,
                           help="most preshear strain to reach a critical state (default: "
                                f"{MAX_STRAIN:g}; quick {REPLICATED_SETTINGS['max_strain']:g})")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="seed of the first packing of every law")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(argv)
    particles = options.particles if options.particles is not None else \
        by_mode(options, 2000, 100)
    preparations = options.preparations if options.preparations is not None else \
        by_mode(options, 3, 2)
    snapshots = options.snapshots if options.snapshots is not None else by_mode(options, 4, 2)
    critical = dict(QUICK_CRITICAL) if options.quick else {"max_strain": MAX_STRAIN}
    if options.max_strain is not None:
        critical["max_strain"] = options.max_strain
    inertial = 1e-2
    start = time.perf_counter()
    chosen = laws(options.quick)
    loci = [law_specs(kc, f0, particles=particles, inertial=inertial,
                      preparations=preparations, snapshots=snapshots,
                      seed=options.seed, **critical)
            for kc, f0 in chosen]
    with Runner.from_options(options, store=options.out / "runs", progress="DEM runs") as runner:
        tests = replicated_runs(runner, loci, FRACTIONS, **protocol_arguments())
    rows, failures, strongest = [], [], None
    for (kc, f0), runs in zip(chosen, tests):
        # a failed run or a rejected locus is a result: reported, and left out of the fit;
        # only the linearised locus (c, phi_lin) is used here, not the steady-state circle, so
        # a preshear point above the fitted locus is accepted (its case and flags recorded)
        locus, why = (evaluate_replicated(runs.test, above_tolerance=np.inf)
                      if runs.test is not None else (None, runs.failed))
        if why:
            failures.append({"kc": kc, "f0": f0, "why": why})
            print(f"kc = {kc:.1e} N/m, f0 = {f0:.1e} N: no locus ({why})")
            continue
        rows.append(law_row(kc, f0, runs, locus))
        if strongest is None or rows[-1]["f_min"] > strongest[0]:
            strongest = (rows[-1]["f_min"], runs)
        print(f"kc = {kc:.1e} N/m, f0 = {f0:.1e} N: |f_min| = {rows[-1]['f_min']:.3g} N, "
              f"tau_c = {locus.cohesion:.0f} Pa (Rumpf {rows[-1]['rumpf_cohesion']:.0f} Pa)")
    settings = {"particles": particles, "preparations": preparations,
                "snapshots": snapshots, "inertial_number": inertial, "kappa_s": KAPPA_S,
                "sigma_pre": SIGMA_PRE, "critical": {**REPLICATED_SETTINGS, **critical}}
    out = output_folder(options.out)   # the runs are in OUT/runs; the results only now
    if len(rows) < 3:
        relation = {"why": f"{len(rows)} of {len(chosen)} laws gave a locus; the line needs 3",
                    "points": len(rows)}
        write_json(out / "cohesion_vs_adhesion.json", {
            "rows": rows, "failures": failures, "relation": relation,
            "wall_seconds": time.perf_counter() - start, "settings": settings,
            "runs": {"computed": runner.computed, "reused": runner.reused}})
        print(f"no relation: {relation['why']}")
        headline(relation)
        return rows, relation
    f_min = np.array([r["f_min"] for r in rows])
    cohesion = np.array([r["cohesion"] for r in rows])
    fit = line_fit(f_min, cohesion, confidence=0.95)
    relation = {"slope": fit.slope, "slope_interval": fit.slope_interval,
                "intercept": fit.intercept, "intercept_interval": fit.intercept_interval,
                "r": fit.rvalue, "points": len(rows)}
    figure, axis = plt.subplots(figsize=(6.4, 4.6), constrained_layout=True)
    errors = np.array([[r["cohesion"] - r["cohesion_interval"][0],
                        r["cohesion_interval"][1] - r["cohesion"]]
                       if r["cohesion_interval"] else [0, 0] for r in rows]).T
    axis.errorbar(f_min * 1e9, cohesion, yerr=errors, fmt="o", capsize=3, label="DEM loci")
    grid = np.linspace(0, 1.1 * f_min.max(), 50)
    axis.plot(grid * 1e9, fit.intercept + fit.slope * grid, "C0-",
              label=f"fit: tau_c = {fit.intercept:.0f} Pa + {fit.slope:.3g} Pa/N |f_min|")
    axis.plot(f_min * 1e9, [r["rumpf_cohesion"] for r in rows], "s", mfc="none", color="C1",
              label="2D Rumpf estimate tan(phi) phi Z |f_min| / (pi d L_z)")
    axis.set_xlabel("maximal microscopic attraction |f_min| at consolidation [nN]")
    axis.set_ylabel("macroscopic cohesion tau_c [Pa]")
    axis.set_title("Cohesion against adhesion (sigma_pre = 3 kPa)", fontsize=10)
    axis.legend(fontsize=7.5)
    figure.savefig(out / "cohesion_vs_adhesion.png", dpi=130)
    plt.close(figure)
    first = strongest[1].good[0]
    scene = Scene.from_json(first["scene_json"])
    engine = Engine(scene, state=State.from_arrays(scene, first["snapshots"]["0"]))
    engine.advance(1, observe=True)
    export(engine, out, stem="cohesion_vs_adhesion_strongest")
    with h5py.File(out / "cohesion_vs_adhesion.h5", "w") as handle:
        for key in ("kc", "f0", "f_min", "cohesion", "rumpf_cohesion", "coordination",
                    "area_fraction"):
            handle[key] = np.array([r[key] for r in rows])
    elapsed = time.perf_counter() - start
    write_json(out / "cohesion_vs_adhesion.json", {"rows": rows, "failures": failures,
                                                   "relation": relation,
                                                   "wall_seconds": elapsed,
                                                   "settings": settings,
                                                   "runs": {"computed": runner.computed,
                                                            "reused": runner.reused}})
    print(f"tau_c = ({fit.intercept:.0f} +- {fit.t * fit.intercept_stderr:.0f}) Pa + "
          f"({fit.slope:.3g} +- {fit.t * fit.slope_stderr:.2g}) Pa/N |f_min|, "
          f"r = {fit.rvalue:.3f}; "
          f"wall time {elapsed:.0f} s")
    headline(relation)
    return rows, relation


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.cohesion_vs_adhesion"))
