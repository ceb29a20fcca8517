"""Study: macroscopic cohesion against the maximal microscopic attraction |f_min|.

``python -m studies.cohesion_vs_adhesion [--quick] [--out DIR] [--workers N] [--scheduler ADDRESS]
[--fresh]`` (options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

The original study's key finding: the macroscopic cohesion tau_c follows the maximal
microscopic attraction f_min. Here kc (0 ... 8e8 N/m at k1 = 1e8, k2 = 2e8 N/m) and f0
(2 ... 10 nN) are varied; for each law one yield locus at sigma_pre = 3 kPa on the periodic
shear cell (as in ``studies.yield_locus``: every preshear, then every shear point, in parallel
through :class:`studies.runner.Runner`, stored in ``OUT/runs`` for a rerun) gives tau_c (the
locus' cohesion) with its interval, and the fitted line tau_c = a + b |f_min| is reported with
its interval.

|f_min| at consolidation. A contact loaded to the force F_N and unloaded attracts at most
|f_min| = (1 + kappa) f0 + kappa F_N (constant-k2 law, kappa = kc (k2 - k1)/(k1 (k2 + kc))).
The typical contact force at sigma_pre follows from inverting the 2D Love-Weber average below:
F_N = pi sigma_pre d L_z / (phi Z).

Rumpf-type estimate in 2D. If every contact of a packing of area fraction phi and coordination
Z pulls with the force F, the Love-Weber mean stress (1/2) tr(sigma) = (1/(2 A L_z))
sum_c F |l_c| with N Z / 2 contacts of branch length d and N / A = 4 phi / (pi d^2) particles
per area gives the isotropic tensile strength

    sigma_t = phi Z F / (pi d L_z),

the 2D counterpart of Rumpf's (1 - eps)/eps F / d^2. On a Mohr-Coulomb locus the cohesion is
c = sigma_t tan(phi_lin), so the estimate is tau_c,Rumpf = tan(phi_lin) phi Z |f_min| /
(pi d L_z), drawn beside the DEM points (phi, Z of the presheared packing).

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
from homogenize.yield_locus import evaluate
from micro.cli import integer, one_line, run
from micro.contact import LudingParameters, groups
from micro.dem.vtk import export
from studies.pipeline.runs import cell_of, preshear_spec, yield_runs
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)

SIGMA_PRE = 3e3
K1, K2 = 1e8, 2e8
FRACTIONS = (0.2, 0.4, 0.6, 0.8)


def laws(quick: bool):
    """(kc, f0) pairs: a kc sweep at f0 = 5 nN and an f0 sweep at kc = 2e8 N/m."""
    kcs = (0.0, 2e8, 8e8) if quick else (0.0, 1e8, 2e8, 4e8, 8e8)
    f0s = (2e-9, 10e-9) if quick else (2e-9, 10e-9, 20e-9)
    return [(kc, 5e-9) for kc in kcs] + [(2e8, f0) for f0 in f0s]


def law_spec(kc, f0, *, particles, inertial, seed):
    """The preshear of the law (kc, f0) on the periodic cell at sigma_pre: Luding's law with
    k1, k2 and e = 0.5, Coulomb mu = 0.5 with k_t = 2/7 k1
    (:func:`studies.pipeline.runs.model_of`)."""
    return preshear_spec(k1=K1, k2=K2, kc=kc, f0=f0, mu=0.5, particles=particles, seed=seed,
                         inertial=inertial, sigma_pre=SIGMA_PRE)


def main(argv=None):
    arguments = parser("python -m studies.cohesion_vs_adhesion", __doc__.splitlines()[0],
                       "results/cohesion_vs_adhesion")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="packing seed (every law)")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(argv)
    particles = by_mode(options, 200, 100)
    inertial = by_mode(options, 1e-3, 1e-2)
    start = time.perf_counter()
    chosen = laws(options.quick)
    specs = [law_spec(kc, f0, particles=particles, inertial=inertial, seed=options.seed)
             for kc, f0 in chosen]
    with Runner.from_options(options, store=options.out / "runs", progress="DEM runs") as runner:
        tests = yield_runs(runner, specs, FRACTIONS, by_mode(options, 0.3, 0.2))
    rows, failures = [], []
    for (kc, f0), spec, test, index in zip(chosen, specs, tests, range(len(tests))):
        # a failed run or a rejected locus is a result: reported, and left out of the fit
        why = next((r["failed"] for r in (test.pre, *test.points) if "failed" in r), None)
        try:
            # only the linearised locus (c, phi_lin) is used here, not the steady-state circle,
            # so a preshear point above the fitted locus is accepted (its case is recorded)
            locus = None if why else evaluate(test.preshear, test.shear_points,
                                              above_tolerance=np.inf)
        except ValueError as error:
            why = f"locus rejected: {one_line(error)}"
        if why:
            failures.append({"kc": kc, "f0": f0, "why": why})
            print(f"kc = {kc:.1e} N/m, f0 = {f0:.1e} N: no locus ({why})")
            continue
        cell = cell_of(spec.params)
        record = test.record
        late = record["strain"] >= 0.5 * record["strain"][-1]
        coordination = float(record["coordination"][late].mean())
        height = float(record["height"][-1])
        packing = cell.scene.particles
        width = float(cell.scene.box.length[0])
        phi = float(np.pi * np.sum(packing.radius**2)) / (width * height)
        d, lz = packing.mean_diameter, packing.thickness
        params = LudingParameters(k1=K1, k2=K2, kc=kc, f0=f0)
        preload = groups.mean_contact_force(SIGMA_PRE, d, lz, phi, coordination)
        f_min = groups.pull_off(params, preload, constant_k2=True)
        rumpf = np.tan(np.radians(locus.phi_lin)) * phi * coordination * f_min / (
            np.pi * d * lz)
        rows.append({"kc": kc, "f0": f0, "kappa": params.kappa, "f_min": f_min,
                     "contact_force": preload, "area_fraction": phi,
                     "coordination": coordination, "cohesion": locus.cohesion,
                     "cohesion_interval": locus.cohesion_interval,
                     "phi_lin": locus.phi_lin, "rumpf_cohesion": float(rumpf),
                     "case": locus.case,
                     "shear_points": test.shear_points, "preshear": test.preshear,
                     "yield_test_index": index})
        print(f"kc = {kc:.1e} N/m, f0 = {f0:.1e} N: |f_min| = {f_min:.3g} N, "
              f"tau_c = {locus.cohesion:.0f} Pa (Rumpf {rumpf:.0f} Pa)")
    out = output_folder(options.out)   # the runs are in OUT/runs; the results only now
    if len(rows) < 3:
        relation = {"why": f"{len(rows)} of {len(chosen)} laws gave a locus; the line needs 3",
                    "points": len(rows)}
        write_json(out / "cohesion_vs_adhesion.json", {
            "rows": rows, "failures": failures, "relation": relation,
            "wall_seconds": time.perf_counter() - start, "particles": particles,
            "inertial_number": inertial,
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
    strongest = max(range(len(rows)), key=lambda k: rows[k]["f_min"])
    engine = tests[rows[strongest]["yield_test_index"]].preshear_engine()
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
                                                   "particles": particles,
                                                   "inertial_number": inertial,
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
