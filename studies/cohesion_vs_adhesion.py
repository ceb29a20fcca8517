"""Study: macroscopic cohesion against the maximal microscopic attraction |f_min|.

``python -m studies.cohesion_vs_adhesion [--quick] [--out DIR] [--workers N] [--scheduler ADDRESS]``
(options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

The original study's key finding: the macroscopic cohesion tau_c follows the maximal
microscopic attraction f_min. Here kc (0 ... 8e8 N/m at k1 = 1e8, k2 = 2e8 N/m) and f0
(2 ... 10 nN) are varied; for each law one yield locus at sigma_pre = 3 kPa on the periodic
shear cell (as in ``studies.yield_locus``) gives tau_c (the locus' cohesion) with its interval,
and the fitted line tau_c = a + b |f_min| is reported with its interval.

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
from scipy import stats

from homogenize.yield_locus import evaluate
from micro.cli import integer, run
from micro.contact import ContactModel, FrictionParameters, LudingParameters, groups
from micro.dem.vtk import export
from micro.scenes.periodic_shear import periodic_shear_cell
from micro.scenes.yield_test import yield_test
from studies.common import (add_executor_options, executor_for, headline, output_folder, parser,
                            write_json)

SIGMA_PRE = 3e3
K1, K2 = 1e8, 2e8


def laws(quick: bool):
    """(kc, f0) pairs: a kc sweep at f0 = 5 nN and an f0 sweep at kc = 2e8 N/m."""
    kcs = (0.0, 2e8, 8e8) if quick else (0.0, 1e8, 2e8, 4e8, 8e8)
    f0s = (2e-9, 10e-9) if quick else (2e-9, 10e-9, 20e-9)
    return [(kc, 5e-9) for kc in kcs] + [(2e8, f0) for f0 in f0s]


def model_for(kc, f0):
    return ContactModel(LudingParameters(k1=K1, k2=K2, kc=kc, f0=f0, restitution=0.5),
                        FrictionParameters(mu_s=0.5, k_t=2 / 7 * K1, restitution=0.5))


def main(argv=None):
    arguments = parser("python -m studies.cohesion_vs_adhesion", __doc__.splitlines()[0],
                       "results/cohesion_vs_adhesion")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="packing seed (every law)")
    add_executor_options(arguments)
    options = arguments.parse_args(argv)
    particles = 100 if options.quick else 200
    inertial = 1e-2 if options.quick else 1e-3
    start = time.perf_counter()
    rows, tests = [], []
    with executor_for(options.scheduler, options.workers) as executor:
        for kc, f0 in laws(options.quick):
            cell = periodic_shear_cell(model_for(kc, f0), sigma=SIGMA_PRE, particles=particles,
                                       seed=options.seed, inertial=inertial)
            test = yield_test(cell, [f * SIGMA_PRE for f in (0.2, 0.4, 0.6, 0.8)],
                              executor=executor, failure_strain=0.2 if options.quick else 0.3)
            # only the linearised locus (c, phi_lin) is used here, not the steady-state circle,
            # so a preshear point above the fitted locus is accepted (its case is recorded)
            locus = evaluate(test.preshear, test.shear_points, above_tolerance=np.inf)
            tests.append(test)
            record = test.preshear_record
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
                         "shear_points": test.shear_points, "preshear": test.preshear})
            print(f"kc = {kc:.1e} N/m, f0 = {f0:.1e} N: |f_min| = {f_min:.3g} N, "
                  f"tau_c = {locus.cohesion:.0f} Pa (Rumpf {rumpf:.0f} Pa)")
    out = output_folder(options.out)   # only now: nothing is written if a run fails
    f_min = np.array([r["f_min"] for r in rows])
    cohesion = np.array([r["cohesion"] for r in rows])
    fit = stats.linregress(f_min, cohesion)
    t = stats.t.ppf(0.975, len(rows) - 2)
    relation = {"slope": fit.slope, "slope_interval": (fit.slope - t * fit.stderr,
                                                       fit.slope + t * fit.stderr),
                "intercept": fit.intercept,
                "intercept_interval": (fit.intercept - t * fit.intercept_stderr,
                                       fit.intercept + t * fit.intercept_stderr),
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
    engine = tests[strongest].preshear_engine()
    engine.advance(1, observe=True)
    export(engine, out, stem="cohesion_vs_adhesion_strongest")
    with h5py.File(out / "cohesion_vs_adhesion.h5", "w") as handle:
        for key in ("kc", "f0", "f_min", "cohesion", "rumpf_cohesion", "coordination",
                    "area_fraction"):
            handle[key] = np.array([r[key] for r in rows])
    elapsed = time.perf_counter() - start
    write_json(out / "cohesion_vs_adhesion.json", {"rows": rows, "relation": relation,
                                                   "wall_seconds": elapsed,
                                                   "particles": particles,
                                                   "inertial_number": inertial})
    print(f"tau_c = ({fit.intercept:.0f} +- {t * fit.intercept_stderr:.0f}) Pa + "
          f"({fit.slope:.3g} +- {t * fit.stderr:.2g}) Pa/N |f_min|, r = {fit.rvalue:.3f}; "
          f"wall time {elapsed:.0f} s")
    headline(relation)
    return rows, relation


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.cohesion_vs_adhesion"))
