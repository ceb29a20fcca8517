"""Study: the continuum model, fitted on the periodic shear test, predicts DEM biaxial boxes.

The Mohr-Coulomb continuum, its parameters measured on the periodic shear cell, forecasts
biaxial boxes it never saw (docs/cross_scale.md).

``python -m studies.cross_scale [--quick] [--law kc2e8] [--particles N] [--box-particles N]
[--preparations P] [--snapshots K] [--boxes B] [--seed S] [--perturb-cohesion F] [--fem-ny N]
[--workers N] [--scheduler ADDRESS] [--fresh] --out DIR``

1. The replicated shear test of one Table 1 law on the periodic cell at sigma_pre = 3 kPa (the
   runs of :mod:`studies.yield_locus`): the points, and the dilatancy angle of every curve over
   the failure window.
2. The continuum parameters (:mod:`studies.cross_scale.analysis`): c and phi by Davis'
   reading of the locus with the measured psi, bootstrap intervals; E and nu from the biaxial
   boxes' small-strain probes.
3. B DEM biaxial boxes (seeds S, S + 1, ...) per confining stress sigma_3 = 0, 0.2, 0.5 and 1.0
   sigma_pre (:mod:`studies.cross_scale.runs`), filled at the periodic cell's critical-state
   area fraction and consolidated at sigma_pre: the peak sigma_1 with its interval.
4. The FEM biaxial (:func:`macro.biaxial.run_biaxial`, rough platens as the DEM's) at each
   sigma_3 with the parameters: the predicted peak with its interval; a prediction holds or not
   by the rule of :mod:`studies.cross_scale.analysis`.

``--perturb-cohesion F`` multiplies the fitted c by F (every draw too): the check must fail at
F = 1.5, or it could not detect a biased cohesion. Every DEM run is stored in ``OUT/runs``
(resumable). Writes ``results.json`` (``parameters``, ``predictions``, ``passed``, the DEM
measurements, settings, dimensionless groups), ``predictions.png``, ``curves.png`` and
``fem_biaxial_<sigma_3>.vtu`` (the FEM fields at each sigma_3). A locus the continuum cannot
carry (rejected, or c < 0) is a result: no predictions, ``passed`` false and why.
"""

from __future__ import annotations

import argparse
import time

import matplotlib.pyplot as plt
import numpy as np

from macro.biaxial import BiaxialSpecimen, run_biaxial
from macro.io import write_vtk
from macro.materials import MohrCoulomb, compression_strength
from micro.cli import integer, real
from micro.contact.presets import DEFAULT_F0, TABLE1
from studies.cross_scale.analysis import (curve_dilatancy, mean_interval, moduli,
                                          parameter_estimates, peak_stress,
                                          replicate_interval, verdict)
from studies.cross_scale.runs import biaxial_spec
from studies.pipeline.runs import (FAILURE_WINDOW, QUICK_CRITICAL, evaluate_replicated,
                                   replicated_runs)
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)
from studies.yield_locus import FRACTIONS, LAWS, SIGMA_PRE, preparation_specs

#: the confining stresses of the DEM boxes, as fractions of sigma_pre (0: unconfined)
CONFINEMENT = (0.0, 0.2, 0.5, 1.0)
#: the DEM boxes' aspect (height / width), the FEM specimen's too
ASPECT = 2.0
BOX_INERTIAL = 1e-3


def law_choice(text: str) -> str:
    """An argparse ``type``: one law name of :data:`studies.yield_locus.LAWS`."""
    if text not in LAWS:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be one of {', '.join(LAWS)}")
    return text


def options_of(argv):
    arguments = parser("python -m studies.cross_scale", __doc__.splitlines()[0],
                       "results/cross_scale")
    arguments.add_argument("--law", type=law_choice, default="kc2e8",
                           help=f"the Table 1 law, one of {', '.join(LAWS)} (default kc2e8)")
    arguments.add_argument("--particles", type=integer(16, 20000), default=None,
                           help="discs of the periodic cell (default 2000; quick 100)")
    arguments.add_argument("--box-particles", type=integer(16, 20000), default=None,
                           help="discs of a biaxial box (default 1000; quick 100)")
    arguments.add_argument("--preparations", type=integer(1, 64), default=None,
                           help="periodic packings (default and quick 4: the t interval over P - 1 = 3 degrees of "
                                "freedom; 2 packings give t = 12.7 and a check that cannot fail)")
    arguments.add_argument("--snapshots", type=integer(1, 32), default=None,
                           help="snapshots per periodic packing (default 4; quick 2)")
    arguments.add_argument("--boxes", type=integer(2, 64), default=None,
                           help="biaxial boxes (seeds) per confining stress (default and quick 4)")
    arguments.add_argument("--seed", type=integer(0), default=1, help="the first seed")
    arguments.add_argument("--perturb-cohesion", type=real(0, 100, low_open=True), default=1.0,
                           help="multiply the fitted cohesion by F (default 1: none)")
    arguments.add_argument("--fem-ny", type=integer(2, 64), default=None,
                           help="FEM elements over the specimen height, even (default 8; quick 4)")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(argv)
    if options.fem_ny is not None and options.fem_ny % 2:
        arguments.error(f"argument --fem-ny: {options.fem_ny} is not allowed: must be even")
    return options


def dem_biaxial(runner, options, settings, area_fraction):
    """The DEM boxes: {sigma_3: [results]} (failed ones kept)."""
    law = TABLE1[LAWS[options.law]]
    sigmas = [f * SIGMA_PRE for f in CONFINEMENT]
    specs = [biaxial_spec(**law, f0=DEFAULT_F0, mu=0.5, particles=settings["box_particles"],
                          seed=options.seed + k, inertial=BOX_INERTIAL, sigma_pre=SIGMA_PRE,
                          sigma_3=s3, area_fraction=area_fraction)
             for s3 in sigmas for k in range(settings["boxes"])]
    done = runner.map(specs)
    b = settings["boxes"]
    return {s3: done[i * b:(i + 1) * b] for i, s3 in enumerate(sigmas)}


def parameters_of(estimates, boxes, perturb):
    """The ``parameters`` record: c_h, phi_h, psi, c, phi (central and 95 % interval over the
    packings), the reading, and E, nu per sigma_3 > 0."""
    central, units = estimates.central, estimates.per_unit
    out = {"units": estimates.units, "n_units": int(units["c"].size),
           "psi_used": central["psi_used"], "reading": central["interpretation"],
           "perturb_cohesion": perturb}
    for key in ("c_h", "phi_h", "psi", "c", "phi"):
        value = central[key]
        scale = perturb if key == "c" else 1.0
        out[key] = None if value is None else scale * value
        out[f"{key}_ci"] = None if value is None else \
            replicate_interval(scale * value, scale * units[key])
    out["elastic"] = {f"{s3:g}": moduli([r for r in results if "failed" not in r])
                      for s3, results in boxes.items() if s3 > 0}
    return out


def elastic_for(parameters, s3):
    """E, nu of the FEM at sigma_3: the probes at that sigma_3, else at the lowest positive
    one (an unconfined box's probe reads no continuum)."""
    table = parameters["elastic"]
    keys = sorted(table, key=float)
    key = f"{s3:g}" if f"{s3:g}" in table and table[f"{s3:g}"]["E"] is not None else \
        next(k for k in keys if table[k]["E"] is not None)
    return table[key]["E"], table[key]["nu"]


def predictions_of(parameters, estimates, boxes, ny, out):
    """One prediction per sigma_3 (module docstring, step 4) and the FEM runs."""
    predictions, fem_runs = [], {}
    c, phi, psi = parameters["c"], parameters["phi"], parameters["psi_used"]
    perturb = parameters["perturb_cohesion"]
    for s3, results in boxes.items():
        good = [r for r in results if "failed" not in r]
        if len(good) < 2:
            predictions.append({"test": "biaxial", "sigma_3": s3, "quantity": "peak sigma_1",
                                "failed": f"{len(good)} of {len(results)} DEM boxes ran"})
            continue
        dem, dem_ci = mean_interval([peak_stress(r["sigma_1"]) for r in good])
        E, nu = elastic_for(parameters, s3)
        material = MohrCoulomb(c, phi, psi, E, nu)
        rough = run_biaxial(material, s3, BiaxialSpecimen(1.0, ASPECT, ny, "rough"),
                            keep_solver=True)
        coarse = run_biaxial(material, s3, BiaxialSpecimen(1.0, ASPECT, max(2, ny // 2),
                                                           "rough"))
        smooth = run_biaxial(material, s3, BiaxialSpecimen(1.0, ASPECT, ny, "smooth"))
        ratio = rough.sigma_1_peak / smooth.sigma_1_peak
        units = estimates.per_unit
        closed = material.compression_strength(s3)
        fem_ci = replicate_interval(rough.sigma_1_peak, ratio * compression_strength(
            s3, perturb * units["c"], units["phi"]))
        # the rough platens' mesh error, estimated by the change from ny / 2 to ny
        allowance = abs(rough.sigma_1_peak - coarse.sigma_1_peak)
        difference, passed = verdict(dem, dem_ci, rough.sigma_1_peak, fem_ci, allowance)
        fem_runs[s3] = rough
        write_vtk(out / f"fem_biaxial_{s3:.0f}.vtu", rough.solver)
        predictions.append({
            "test": "biaxial", "sigma_3": s3,
            "quantity": "unconfined strength sigma_c" if s3 == 0 else "peak sigma_1",
            "dem": dem, "dem_ci": dem_ci, "dem_values": [peak_stress(r["sigma_1"]) for r in good],
            "fem": rough.sigma_1_peak, "fem_ci": fem_ci, "fem_smooth": smooth.sigma_1_peak,
            "closed_form": float(closed), "fem_coarse": coarse.sigma_1_peak,
            "mesh_allowance": allowance, "rough_to_smooth": ratio, "fem_completed": bool(rough.completed and smooth.completed),
            "E": E, "nu": nu, "relative_difference": difference,
            "passed": bool(passed and rough.completed)})
    return predictions, fem_runs


def plot_predictions(predictions, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rows = [p for p in predictions if "dem" in p]
    s3 = np.array([p["sigma_3"] for p in rows])
    for key, colour, label, shift in (("dem", "C0", "DEM boxes (mean, 95 %)", -0.01),
                                      ("fem", "C3", "FEM prediction (95 %)", 0.01)):
        value = np.array([p[key] for p in rows])
        ci = [p[f"{key}_ci"] or [p[key], p[key]] for p in rows]
        err = np.array([[v - lo for v, (lo, _) in zip(value, ci)],
                        [hi - v for v, (_, hi) in zip(value, ci)]])
        ax.errorbar(s3 + shift * SIGMA_PRE, value, yerr=err, fmt="o", color=colour, capsize=3,
                    label=label)
    if rows:
        ax.plot(s3, [p["closed_form"] for p in rows], "k:", label="closed form (smooth platens)")
    ax.set_xlabel("confining stress sigma_3 [Pa]")
    ax.set_ylabel("peak sigma_1 [Pa]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_curves(boxes, fem_runs, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for k, (s3, results) in enumerate(boxes.items()):
        for j, r in enumerate(r for r in results if "failed" not in r):
            ax.plot(r["axial_strain"], r["sigma_1"], color=f"C{k}", lw=0.7, alpha=0.6,
                    label=f"DEM, sigma_3 = {s3:.0f} Pa" if j == 0 else None)
        if s3 in fem_runs:
            run = fem_runs[s3]
            ax.plot(run.axial_strain, run.sigma_1, color=f"C{k}", lw=2, ls="--")
    ax.plot([], [], "k--", lw=2, label="FEM (rough platens)")
    ax.set_xlabel("axial strain [-]")
    ax.set_ylabel("sigma_1 [Pa]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    options = options_of(argv)
    start = time.perf_counter()
    settings = {
        "law": options.law, "sigma_pre": SIGMA_PRE, "fractions": FRACTIONS,
        "particles": options.particles or by_mode(options, 2000, 100),
        "box_particles": options.box_particles or by_mode(options, 1000, 100),
        "preparations": options.preparations or 4,
        "snapshots": options.snapshots or by_mode(options, 4, 2),
        "boxes": options.boxes or 4,
        "fem_ny": options.fem_ny or by_mode(options, 8, 4),
        "confinement": CONFINEMENT, "aspect": ASPECT, "box_inertial_number": BOX_INERTIAL,
        "quick": options.quick, "seed": options.seed, "failure_window": FAILURE_WINDOW}
    critical = dict(QUICK_CRITICAL if options.quick else {})
    specs = preparation_specs(options.law, particles=settings["particles"], inertial=1e-2,
                              kappa_s=1e3, preparations=settings["preparations"],
                              snapshots=settings["snapshots"], seed=options.seed, **critical)
    with Runner.from_options(options, store=options.out / "runs",
                             progress="DEM runs") as runner:
        (runs,) = replicated_runs(runner, [specs], FRACTIONS)
        boxes = None
        if runs.test is not None:
            area_fraction = runs.packing()["area_fraction"]
            boxes = dem_biaxial(runner, options, settings, area_fraction)
    out = output_folder(options.out)
    payload = {"settings": settings, "passed": False, "predictions": [], "parameters": None}
    why = runs.failed
    if runs.test is not None:
        locus, rejected = evaluate_replicated(runs.test)
        test = runs.test
        shear = test.points
        psi_values = [curve_dilatancy(runs.curves[t], FAILURE_WINDOW)
                      .reshape(point.values.shape) for t, point in enumerate(shear)]
        estimates = parameter_estimates([p.sigma for p in shear], [p.values for p in shear],
                                        psi_values)
        parameters = parameters_of(estimates, boxes, options.perturb_cohesion)
        payload["parameters"] = parameters
        payload["shear_test"] = {
            "sigma_pre": test.sigma_pre, "tau_pre": test.tau_pre, "flags": list(test.flags),
            "points": [{"sigma": p.sigma, "tau": p.tau, "tau_ci": list(p.tau_interval),
                        "psi": float(np.mean(v)), "psi_values": v.ravel().tolist()}
                       for p, v in zip(shear, psi_values)],
            "locus": None if locus is None else {"phi_lin": locus.phi_lin,
                                                 "cohesion": locus.cohesion,
                                                 "sigma_c": locus.sigma_c,
                                                 "sigma_c_ci": list(locus.sigma_c_interval)
                                                 if locus.sigma_c_interval else None},
            "locus_rejected": rejected, "area_fraction": runs.packing()["area_fraction"],
            "dimensionless_groups": runs.good[0]["dimensionless_groups"]}
        payload["biaxial"] = {f"{s3:g}": [
            {"failed": r["failed"]} if "failed" in r else
            {"peak_sigma_1": peak_stress(r["sigma_1"]), "area_fraction": r["area_fraction"],
             "mean_sigma_3": float(np.mean(r["sigma_3"])),
             "consolidation_steps": r["consolidation_steps"],
             "dimensionless_groups": r["dimensionless_groups"]} for r in results]
            for s3, results in boxes.items()}
        if parameters["c"] is None:
            why = (f"the locus c_h = {parameters['c_h']:.4g} Pa, phi_h = "
                   f"{parameters['phi_h']:.4g} deg has no Mohr-Coulomb reading")
        else:
            predictions, fem_runs = predictions_of(parameters, estimates, boxes,
                                                   settings["fem_ny"], out)
            payload["predictions"] = predictions
            payload["passed"] = bool(predictions) and all(p.get("passed", False)
                                                          for p in predictions)
            plot_predictions(predictions, out / "predictions.png")
            plot_curves(boxes, fem_runs, out / "curves.png")
            why = None
    payload["why_not"] = why
    payload["wall_seconds"] = time.perf_counter() - start
    payload["runs"] = {"computed": runner.computed, "reused": runner.reused}
    write_json(out / "results.json", payload)
    for p in payload["predictions"]:
        if "dem" in p:
            print(f"sigma_3 = {p['sigma_3']:6.0f} Pa: DEM {p['dem']:8.0f} Pa "
                  f"{_ci(p['dem_ci'])}, FEM {p['fem']:8.0f} Pa {_ci(p['fem_ci'])}, "
                  f"{100 * p['relative_difference']:+.0f} %, "
                  f"{'holds' if p['passed'] else 'fails'}")
    print(f"wall time {payload['wall_seconds']:.1f} s; wrote {out}/results.json")
    headline({"passed": payload["passed"], "why_not": why,
              "c": payload["parameters"] and payload["parameters"]["c"],
              "phi": payload["parameters"] and payload["parameters"]["phi"]})
    return payload


def _ci(ci):
    return "[-]" if ci is None else f"[{ci[0]:.0f}, {ci[1]:.0f}]"
