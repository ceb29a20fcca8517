"""Study: calibrate the micro parameters (f0, mu) of the contact law to a target yield locus.

``python -m studies.calibration [--quick] [--out DIR] [--workers N] [--scheduler ADDRESS]
[--budget N] [--target-phi DEG] [--target-cohesion PA] [--kc N/M] [--mu-start MU]
[--tolerance Z] [--seed S] [--particles N] [--preparations P] [--kappa-s K] [--fresh]``
(options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

The inverse of the micro -> macro chain (docs/results.md section 9): given a target yield locus at the
consolidation stress sigma_pre = 3 kPa (default: the experimental TiO2 locus of the original
study, phi_i = 26 deg, tau_c = 3.09 kPa), find micro parameters of Luding's law (k1 = 1e8,
k2 = 2e8 N/m as in Table 1) and Coulomb friction that reproduce it, within a stated budget of
yield loci, and report how close they get.

Physics, and what a yield locus can identify. The macroscopic cohesion follows the maximal
microscopic attraction of a contact consolidated at the contacts' consolidation force F_N
(``studies.cohesion_vs_adhesion``)::

    |f_min| = (1 + kappa) f0 + kappa F_N,    kappa = kc (k2 - k1) / (k1 (k2 + kc)),

with F_N the measured mean consolidation force of the presheared packings (the largest load
each contact carried, :func:`studies.pipeline.runs.packing_measures`), reported per evaluation.

and the friction angle mostly follows the Coulomb friction mu. A yield locus (c, phi_lin) at one
sigma_pre therefore identifies |f_min| and mu, but **not kc and f0 separately**: every (f0, kc)
on the line f0(kc) = (|f_min| - kappa(kc) F_N) / (1 + kappa(kc)) gives the same attraction at
consolidation (to first order; a different kc changes the attraction of the contacts loaded
above or below F_N, a second-order effect the loci of these small cells cannot resolve, see
the pipeline's conjugate sets). So kc is fixed (``--kc``, default the Table 1 value 8e8 N/m;
take it from an AFM fit, ``studies.afm_fit``, where one exists), the search calibrates f0 and
mu, and the report gives |f_min| of the best law and the (f0, kc) line that keeps it.

Search method (:func:`studies.calibration.search.search`, DEM-free and unit-tested on an
analytic response). Unknowns x = (f0, mu) within f0 in [0, 400] nN, mu in [0.05, 1.5];
responses y = (cohesion, phi_lin).

1. Start: f0 from a linear cohesion law measured with the earlier single-record protocol on
   200-disc cells, |f_min| = (tau_c* - 96 Pa) / 2.0e10 Pa/N, with the Love-Weber mean force
   F_N = pi sigma_pre d L_z / (phi Z) of presheared cells (phi = 0.77, Z = 3.25), and the
   Table 1 friction mu = 0.5 (``--mu-start``): a start and a prior, which the evaluations
   replace.
2. Surrogate: an affine model y = a + J x fitted to all evaluations so far by Bayesian linear
   regression, each evaluation weighted by its own DEM standard errors (those of the locus' t
   intervals), with a physics prior on J (dc/df0 = 2.0e10 (1 + kappa) Pa/N, dphi/dmu =
   15 deg, the cross terms 0; prior standard deviation the size of each row's largest entry) and a flat
   prior on a. One evaluation gives the prior's Newton step, two a secant (Broyden-like)
   update, more a least-squares Jacobian that averages the DEM noise instead of
   differentiating it (a design-based Jacobian, not finite differences of noisy loci).
3. Step: the Gauss-Newton step of the surrogate, solved as a box-constrained linear least
   squares problem (``scipy.optimize.lsq_linear``) in units of the DEM scatter, inside a trust
   region around the best evaluation so far (f0 +- max(50 %, 20 nN), mu +- 0.3, halved after a
   failed evaluation) and the bounds; an unreachable target thus gives the surrogate's
   closest point on the boundary instead of a wild step.
4. Stop: as soon as an evaluation's locus holds the target inside its own 95 % intervals of
   cohesion and phi_lin ("within the DEM scatter", distance <= ``--tolerance`` = 1), when the
   step would land within 0.5 nN and 0.005 of an evaluated point (stalled: with the same
   packing seeds the DEM is deterministic, so a repeat would return the same locus), or at the
   budget (``--budget``; default 8 loci, quick 4).

Distance to the target in units of the DEM interval: for each of cohesion and phi_lin the miss
(value - target) over the evaluation's interval half-width on the target's side, z_c and z_phi;
the distance is max(|z_c|, |z_phi|), so <= 1 means the target locus is inside both 95 %
intervals. The best evaluation is the one of smallest distance. Beware that a noisier locus has
wider intervals and looks closer: the plain misses in Pa and deg are reported beside it.

Each evaluation is one yield locus by the replicated shear test of ``studies.yield_locus``
(docs/physics.md section 8, its protocol :data:`studies.yield_locus.PROTOCOL`): P packings
(default eight of 400 discs, ``--particles``, ``--preparations``; seeds S, S + 1, ... for every
evaluation: common random numbers, the differences between evaluations are free of
packing-to-packing scatter) presheared at sigma_pre to a critical state (tau and height, up to
8 strain), two snapshots of each, and from every snapshot the shear points at 0.2, 0.4, 0.6,
0.8 sigma_pre, the control at sigma_pre and the continued preshear that reads tau_pre; I =
1e-2, kappa_s = 1e3 (``--kappa-s``; the regime study reads the kc = 2e8 cohesion a third
lower at 1e4, docs/results.md section 7). The runs go through :class:`studies.runner.Runner`
(``--workers``, ``--scheduler``); the full locus is
:func:`studies.pipeline.runs.evaluate_replicated` (hierarchical bootstrap intervals, flags)
where it is a valid Mohr-Coulomb locus; the search reads c and phi_lin with intervals over the
packings (:func:`studies.calibration.analysis.packing_line`: one line per packing, Student-t
over the packings, any sign of c and phi). Every finished run (a failed one too, with its
reason) is stored in ``OUT/runs`` (keyed by every input; ``--fresh`` deletes them first), and
the search is deterministic given the stored results, so a rerun resumes where it stopped and
repeats the same path. ``--quick``: three 64-disc packings of one snapshot with the shorter
critical-state test, budget 4 (a chain check; its loci are far noisier).

Reach. On a Jenike locus the preshear point ends the locus, so the target needs a steady
preshear stress tau_pre >= tau_c* + sigma_pre tan(phi*) (4.55 kPa for the TiO2 target, i.e.
tau_pre / sigma_pre >= 1.52); the table gives tau_pre of every evaluation, so a target out of reach
of the 2D model shows as tau_pre staying below it.

Writes ``calibration.json`` (every evaluation: parameters, |f_min|, phi_lin and cohesion with
their intervals, misses, wall time, the full locus; the best; the stop reason; the surrogate;
the (f0, kc) line), ``calibration.md`` (the table), ``calibration.png`` (the path in (f0, mu)
with the surrogate's target lines, the loci against the target locus, the (f0, kc) line) and
``calibration_locus.json`` (the best evaluation's locus, :func:`homogenize.yield_locus.save_json`
format where valid). The last printed line is a JSON object with the headline numbers.
"""

from __future__ import annotations

import math
import time

import numpy as np

from homogenize.yield_locus import YieldLocus, save_json
from micro.cli import integer, real
from micro.validation import ParameterError
from studies.calibration.analysis import observation_of
from studies.calibration.figures import plot
from studies.calibration.physics import (K1, K2, KC_TABLE1, SIGMA_PRE, degenerate_line, kappa_of,
                                         prior_jacobian, start_point)
from studies.calibration.report import markdown
from studies.calibration.runs import MODES, evaluation_spec, run_evaluation
from studies.calibration.search import (BOUNDS, Problem, distance, misses, search,
                                        surrogate_solution)
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)

EXPERIMENT = {"phi": 26.0, "cohesion": 3090.0}    # TiO2 locus of the original study


def _arguments(argv):
    arguments = parser("python -m studies.calibration", __doc__.splitlines()[0],
                       "results/calibration")
    arguments.add_argument("--target-phi", type=real(0, 90, low_open=True, high_open=True,
                                                     unit="deg"),
                           default=EXPERIMENT["phi"],
                           help="target phi_lin [deg] (default: TiO2, %(default)g)")
    arguments.add_argument("--target-cohesion", type=real(0, 1e7, unit="Pa"),
                           default=EXPERIMENT["cohesion"],
                           help="target cohesion [Pa] (default: TiO2, %(default)g)")
    arguments.add_argument("--kc", type=real(0, 1e12, unit="N/m"), default=KC_TABLE1,
                           help="fixed cohesive stiffness kc [N/m], e.g. an AFM fit's "
                                "(default: Table 1, %(default)g)")
    arguments.add_argument("--mu-start", type=real(*BOUNDS[1]), default=0.5,
                           help="Coulomb friction mu [-] of the first evaluation, within the "
                                "search bounds (default: %(default)g)")
    arguments.add_argument("--budget", type=integer(1, 100), default=None,
                           help="most yield loci (default: 8; quick 4)")
    arguments.add_argument("--tolerance", type=real(0, 100, low_open=True), default=1.0,
                           help="stop at this distance [DEM 95 %% intervals] (default: 1)")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="seed of the first packing of every locus (the others: seed + "
                                "1, ...; the same packings for all loci)")
    arguments.add_argument("--particles", type=integer(16, 20000), default=None,
                           help="discs per periodic cell (default: "
                                f"{MODES['default'].particles}; quick {MODES['quick'].particles})")
    arguments.add_argument("--preparations", type=integer(1, 64), default=None,
                           help="independent packings per locus (default: "
                                f"{MODES['default'].preparations}; quick "
                                f"{MODES['quick'].preparations})")
    arguments.add_argument("--kappa-s", type=real(10, 1e7), default=None,
                           help="stiffness number kappa_s [-] the stiffnesses are scaled to "
                                f"(default and quick: {MODES['default'].kappa_s:g})")
    add_run_options(arguments, store=True)
    return arguments.parse_args(argv)


def main(argv=None):
    options = _arguments(argv)
    mode = by_mode(options, MODES["default"], MODES["quick"])
    budget = mode.budget if options.budget is None else options.budget
    target = (float(options.target_cohesion), float(options.target_phi))
    kc = float(options.kc)
    problem = Problem(target=target, prior_jacobian=prior_jacobian(kc),
                      tolerance=options.tolerance)
    start_x = start_point(target[0], kc, options.mu_start)
    start = time.perf_counter()
    records = []

    with Runner.from_options(options, store=options.out / "runs", progress="DEM runs") as runner:
        out = output_folder(options.out)

        def response(x):
            spec = evaluation_spec(x[0], x[1], kc=kc, mode=mode, seed=options.seed,
                                   particles=options.particles,
                                   preparations=options.preparations, kappa_s=options.kappa_s)
            computed = runner.computed
            result = run_evaluation(spec, runner)
            observation, line = observation_of(x, result)
            records.append({"spec": spec, "result": result, "line": line,
                            "reused": runner.computed == computed})
            return observation

        outcome = search(response, start_x, problem, budget)
    wall = time.perf_counter() - start

    rows = []
    for k, (observation, record, note) in enumerate(zip(outcome.history, records,
                                                         outcome.notes)):
        result, spec = record["result"], record["spec"]
        row = {"index": k + 1, "f0": spec["f0"], "mu": spec["mu"], "kc": kc,
               "ok": observation.ok, "note": note, "reused": record["reused"],
               "wall_seconds": float(result["wall_seconds"]), "error": result.get("error", ""),
               "spec": spec}
        if observation.ok:
            row.update({**record["line"], "z": misses(observation, target),
                        "distance": distance(observation, target),
                        **{key: result[key] for key in (
                            "f_min", "contact_force", "mean_normal_force", "kappa",
                            "area_fraction", "coordination", "preshear", "tau_pre_interval",
                            "steady_strain", "packings", "failed_preparations", "control",
                            "flags", "locus", "locus_note", "scaling",
                            "dimensionless_groups")},
                        "shear_points": np.column_stack([result["sigma"], result["tau"]]),
                        "packing_tau": result["packing_tau"],
                        "points_over_preshear": float(np.max(result["tau"])
                                                      / result["preshear"][1])})
        rows.append(row)
    if not any(r["ok"] for r in rows):
        raise ParameterError("evaluations", [r["error"] for r in rows],
                             "at least one yield locus (every evaluation failed)")
    best = rows[outcome.best]
    line = degenerate_line(best["f_min"], best["contact_force"], np.geomspace(1e7, 1e10, 16))
    model = outcome.surrogate
    solution, predicted = surrogate_solution(outcome.history, problem)
    ok = [r for r in rows if r["ok"]]
    target_tau = target[0] + SIGMA_PRE * math.tan(math.radians(target[1]))
    ratios = [r["preshear"][1] / r["preshear"][0] for r in ok]
    reach = {"target_tau_at_pre": target_tau, "target_ratio": target_tau / SIGMA_PRE,
             "ratio_range": (min(ratios), max(ratios)),
             "points_over_preshear_range": (min(r["points_over_preshear"] for r in ok),
                                            max(r["points_over_preshear"] for r in ok)),
             "note": ("the preshear point ends a Jenike locus, so the target needs a steady "
                      "tau_pre of at least the target locus' tau at sigma_pre")}
    payload = {
        "mode": mode.name, "target": {"cohesion": target[0], "phi": target[1],
                                      "sigma_pre": SIGMA_PRE},
        "kc": kc, "k1": K1, "k2": K2, "kappa": kappa_of(kc),
        **{key: records[0]["spec"][key] for key in ("particles", "preparations", "snapshots",
                                                     "inertial", "kappa_s", "protocol",
                                                     "critical")},
        "seed": options.seed, "budget": budget,
        "tolerance": options.tolerance, "stop": outcome.stop, "at_bound": outcome.at_bound,
        "converged": outcome.stop == "converged", "start": {"f0": start_x[0], "mu": start_x[1]},
        "prior_jacobian": problem.prior_jacobian, "bounds": problem.bounds,
        "method": ("Gauss-Newton steps of a Bayesian affine surrogate of (cohesion, phi_lin) in "
                   "(f0, mu), fitted to every evaluation with a physics prior on its Jacobian, "
                   "box-constrained and trust-region limited around the best evaluation; stop "
                   "when the target lies inside an evaluation's 95 % intervals, at a stalled "
                   "step or at the budget (module docstring of studies.calibration)"),
        "physics": ("|f_min| = (1 + kappa) f0 + kappa F_N, kappa = kc (k2 - k1)/(k1 (k2 + kc)),"
                    " F_N = pi sigma_pre d L_z/(phi Z); the locus identifies |f_min| and mu, not"
                    " kc and f0 separately: kc is fixed"),
        "evaluations": rows, "best": best, "final_locus": best.get("locus"),
        "degenerate_line": line, "reach": reach,
        "surrogate": {"offset": model.offset, "jacobian": model.jacobian, "used": model.used,
                      "solution": {"f0": solution[0], "mu": solution[1],
                                   "predicted_cohesion": predicted[0],
                                   "predicted_phi_lin": predicted[1]}},
        "wall_seconds": wall, "computed": sum(not r["reused"] for r in rows),
        "reused": sum(r["reused"] for r in rows),
        "dem_seconds": sum(r["wall_seconds"] for r in rows),
    }
    write_json(out / "calibration.json", payload)
    if best["locus"] is not None:
        save_json(YieldLocus.from_dict(best["locus"]), out / "calibration_locus.json")
    else:  # no valid Mohr-Coulomb locus (c < 0 or phi_lin <= 0): the line and why
        write_json(out / "calibration_locus.json", {
            k: best[k] for k in ("cohesion", "phi_lin", "cohesion_interval", "phi_lin_interval",
                                 "preshear", "shear_points", "locus_note")})
    (out / "calibration.md").write_text(markdown(payload))
    plot(rows, best, target, model, solution, line, kc, out)
    print(f"best #{best['index']}: f0 = {best['f0'] * 1e9:.3g} nN, mu = {best['mu']:.3g}: "
          f"c = {best['cohesion']:.0f} Pa, phi_lin = {best['phi_lin']:.1f} deg, distance "
          f"{best['distance']:.2f}; stop: {outcome.stop} after {len(rows)} loci; wall time "
          f"{wall:.0f} s")
    headline({"best": {k: best[k] for k in ("index", "f0", "mu", "f_min", "cohesion",
                                             "phi_lin", "distance")},
              "evaluations": len(rows), "stop": outcome.stop, "budget": budget,
              "wall_seconds": wall})
    return payload
