"""The predictive cross-scale check as two steps any study composes (docs/cross_scale.md):
:func:`dem_runs` (the periodic replicated shear test and the DEM biaxial boxes of one contact
law, through a :class:`studies.runner.Runner`) and :func:`evaluate_check` (the continuum
parameters from them, the FEM predictions, the verdicts, figures and VTK). Used by
``python -m studies.cross_scale`` and by the pipeline's continuum step."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import matplotlib.pyplot as plt
import numpy as np

from macro.biaxial import BiaxialSpecimen, run_biaxial
from macro.io import write_vtk
from macro.materials import MohrCoulomb, compression_strength
from studies.cross_scale.analysis import (curve_dilatancy, mean_interval, moduli,
                                          parameter_estimates, peak_stress, replicate_interval,
                                          verdict, window_stress)
from studies.cross_scale.jenike import WINDOW_DIAMETERS, jenike_predictions, jenike_spec
from studies.cross_scale.runs import biaxial_spec
from studies.pipeline.runs import (FAILURE_WINDOW, critical_preshear_spec, evaluate_replicated,
                                   replicated_runs)

#: the confining stresses of the DEM boxes, as fractions of sigma_pre (0: unconfined)
CONFINEMENT = (0.0, 0.2, 0.5, 1.0)
#: the shear points of the periodic test, as fractions of sigma_pre
FRACTIONS = (0.2, 0.4, 0.6, 0.8)
#: the DEM boxes' aspect (height / width), the FEM specimen's too
ASPECT = 2.0


@dataclass(frozen=True)
class CheckSettings:
    """Sizes and conditions of one check: the periodic cell's discs, packings and snapshots
    per packing, its inertial number; the boxes' discs, seeds per confining stress, inertial
    number, platens ("rough": the particles' law, FEM no slip; "smooth": frictionless,
    non-adhesive, FEM free slip), fill (None: the periodic cell's critical-state area
    fraction) and consolidation ("sigma_1": isotropically at the steady-state major principal
    stress of the shear test's Mohr circle, the consolidation stress of its unconfined yield
    strength sigma_c, as a uniaxial tester consolidates; "sigma_pre": at the preshear normal
    stress); ``confinement``: the boxes' sigma_3 as fractions of sigma_pre; the FEM's
    elements over the specimen height; the first seed; sigma_pre [Pa]; ``critical``: settings
    of the critical-state test (the quick modes' shorter one); the steps of every shear curve
    (``curve``: overrides of :data:`studies.pipeline.runs.CURVE_SETTINGS`), the failure window
    of the points and of psi, and whether tau_pre is read from references (the continued
    preshear, :func:`micro.scenes.replicated_test.continued_preshear`); the DEM Jenike cells
    (:mod:`studies.cross_scale.jenike`; 0: none): seeds, discs, sigma_sh as fractions of
    sigma_pre, preshear and shear travel [d], at the periodic test's inertial number, with the
    curves' unload speed and rest."""

    particles: int
    box_particles: int
    preparations: int
    snapshots: int
    boxes: int
    fem_ny: int
    inertial: float = 1e-2
    box_inertial: float = 1e-3
    kappa_s: float = 1e3
    platens: str = "rough"
    box_fill: float | None = None
    box_consolidation: str = "sigma_1"
    confinement: tuple = CONFINEMENT
    seed: int = 1
    sigma_pre: float = 3e3
    critical: dict = field(default_factory=dict)
    curve: dict = field(default_factory=dict)
    failure_window: tuple = FAILURE_WINDOW
    references: bool = False
    jenike_cells: int = 0
    jenike_particles: int = 1000
    jenike_fractions: tuple = (0.4, 0.8)
    jenike_preshear_travel: float = 15.0
    jenike_shear_travel: float = 3.0

    def to_dict(self) -> dict:
        return {**asdict(self), "fractions": FRACTIONS,
                "aspect": ASPECT, "failure_window": list(self.failure_window)}


def consolidation_stress(test, settings: CheckSettings) -> float:
    """The boxes' isotropic consolidation stress [Pa]: sigma_pre, or the shear test's
    steady-state sigma_1 (:func:`homogenize.yield_locus.evaluate` of the test; without a
    locus, sigma_pre + tau_pre: the sigma_1 of the circle through the preshear point centred
    at sigma_pre, a lower bound of the steady-state circle's when its centre lies at or
    beyond sigma_pre)."""
    if settings.box_consolidation == "sigma_pre":
        return float(test.sigma_pre)
    locus, _ = evaluate_replicated(test)
    return float(locus.sigma_1) if locus is not None else float(test.sigma_pre + test.tau_pre)


def preparation_specs(law: dict, settings: CheckSettings) -> list:
    """The ``critical_preshear`` specs of the periodic replicated test of ``law`` (k1, k2, kc,
    f0, mu, restitution and optionally phi_f): ``settings.preparations`` packings, seeds
    ``settings.seed``, ``settings.seed + 1``, ..."""
    return [critical_preshear_spec(**law, particles=settings.particles,
                                   seed=settings.seed + k, inertial=settings.inertial,
                                   kappa_s=settings.kappa_s, sigma_pre=settings.sigma_pre,
                                   snapshots=settings.snapshots, **settings.critical)
            for k in range(settings.preparations)]


def periodic_runs(runner, laws: list, settings: CheckSettings) -> list:
    """The periodic replicated tests (:class:`studies.pipeline.runs.ReplicatedRuns`) of
    ``laws`` (dicts of :func:`preparation_specs`) with the check's curve steps, failure window
    and references, all through ``runner`` in one map."""
    return replicated_runs(runner, [preparation_specs(law, settings) for law in laws],
                           FRACTIONS, failure_window=settings.failure_window,
                           references=settings.references, **settings.curve)


def dem_runs(runner, law: dict, settings: CheckSettings, runs=None):
    """The DEM of the check for the contact ``law`` (k1, k2, kc, f0, mu, restitution and
    optionally phi_f): the periodic replicated test (:class:`studies.pipeline.runs.
    ReplicatedRuns`; ``runs`` if given, that test already run by :func:`periodic_runs` with
    these settings) and, if it has a test, the boxes {sigma_3: [results]} (else None)."""
    if runs is None:
        (runs,) = periodic_runs(runner, [law], settings)
    if runs.test is None:
        return runs, None
    fill = settings.box_fill or runs.packing()["area_fraction"]
    consolidation = consolidation_stress(runs.test, settings)
    sigmas = [f * settings.sigma_pre for f in settings.confinement]
    boxes = [biaxial_spec(**law, particles=settings.box_particles, seed=settings.seed + k,
                          inertial=settings.box_inertial, kappa_s=settings.kappa_s,
                          consolidation=consolidation, sigma_3=s3, area_fraction=fill,
                          platen_friction=0.0 if settings.platens == "smooth" else None)
             for s3 in sigmas for k in range(settings.boxes)]
    done = runner.map(boxes)
    b = settings.boxes
    return runs, {s3: done[i * b:(i + 1) * b] for i, s3 in enumerate(sigmas)}


def jenike_runs(runner, law: dict, settings: CheckSettings) -> list:
    """The DEM Jenike cells of the check (``settings.jenike_cells`` seeds; none: [])."""
    specs = [jenike_spec(**law, particles=settings.jenike_particles, seed=settings.seed + k,
                         inertial=settings.inertial, kappa_s=settings.kappa_s,
                         sigma_pre=settings.sigma_pre, fractions=settings.jenike_fractions,
                         preshear_travel=settings.jenike_preshear_travel,
                         shear_travel=settings.jenike_shear_travel,
                         **{key: value for key, value in settings.curve.items()
                            if key in ("relax_contacts", "unload_speed")})
             for k in range(settings.jenike_cells)]
    return runner.map(specs) if specs else []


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
    """(E, nu, source) of the FEM at sigma_3: the probes at that sigma_3, else at the lowest
    positive one with a reading (an unconfined box's probe reads no continuum); without any,
    E = 1000 max(sigma_3, c) and nu = 0.3, stated as assumed (a limit stress of the
    elastic-perfectly plastic model does not depend on them)."""
    table = parameters["elastic"]
    measured = [k for k in sorted(table, key=float) if table[k]["E"] is not None]
    key = f"{s3:g}" if f"{s3:g}" in measured else (measured[0] if measured else None)
    if key is None:
        return 1e3 * max(s3, parameters["c"], 1.0), 0.3, "assumed (no probe read a continuum)"
    return table[key]["E"], table[key]["nu"], f"probes at sigma_3 = {key} Pa"


def predictions_of(parameters, estimates, boxes, ny, platens, out):
    """One prediction per sigma_3 (module docstring, step 4) and the FEM runs."""
    predictions, fem_runs = [], {}
    c, phi, psi = parameters["c"], parameters["phi"], parameters["psi_used"]
    perturb = parameters["perturb_cohesion"]
    for s3, results in boxes.items():
        good = [r for r in results if "failed" not in r]
        if len(good) < 2:
            predictions.append({"test": "biaxial", "sigma_3": s3,
                                "quantity": "unconfined strength sigma_c" if s3 == 0
                                else "peak sigma_1",
                                "failed": f"{len(good)} of {len(results)} DEM boxes ran"})
            continue
        dem, dem_ci = mean_interval([peak_stress(r["sigma_1"]) for r in good])
        window, window_ci = mean_interval([window_stress(r["axial_strain"],
                                                         r["volumetric_strain"], r["sigma_1"],
                                                         FAILURE_WINDOW) for r in good])
        E, nu, elastic_source = elastic_for(parameters, s3)
        material = MohrCoulomb(c, phi, psi, E, nu)
        # the FEM at the confinement the DEM boxes had: their side walls' mean stress over
        # the compression (an "unconfined" box's walls, aiming at 0, touch it at about 2 % of
        # sigma_pre on average)
        measured = float(np.mean([np.mean(r["sigma_3"]) for r in good]))
        fem = run_biaxial(material, measured, BiaxialSpecimen(1.0, ASPECT, ny, platens),
                          keep_solver=True)
        coarse = run_biaxial(material, measured, BiaxialSpecimen(1.0, ASPECT, max(2, ny // 2),
                                                                 platens))
        smooth = run_biaxial(material, measured, BiaxialSpecimen(1.0, ASPECT, ny, "smooth"))
        ratio = fem.sigma_1_peak / smooth.sigma_1_peak
        units = estimates.per_unit
        closed = material.compression_strength(measured)
        fem_ci = replicate_interval(fem.sigma_1_peak, ratio * compression_strength(
            measured, perturb * units["c"], units["phi"]))
        # the specimen's mesh error, estimated by the change from ny / 2 to ny
        allowance = abs(fem.sigma_1_peak - coarse.sigma_1_peak)
        difference, passed, tolerance = verdict(dem, dem_ci, fem.sigma_1_peak, fem_ci,
                                                allowance)
        fem_runs[s3] = fem
        write_vtk(out / f"fem_biaxial_{s3:.0f}.vtu", fem.solver)
        predictions.append({
            "test": "biaxial", "sigma_3": s3, "sigma_3_measured": measured,
            "quantity": "unconfined strength sigma_c" if s3 == 0 else "peak sigma_1",
            "dem": dem, "dem_ci": dem_ci, "dem_values": [peak_stress(r["sigma_1"]) for r in good],
            "dem_window": window, "dem_window_ci": window_ci,
            "fem": fem.sigma_1_peak, "fem_ci": fem_ci, "fem_smooth": smooth.sigma_1_peak,
            "closed_form": float(closed), "fem_coarse": coarse.sigma_1_peak,
            "mesh_allowance": allowance, "fem_to_smooth": ratio,
            "fem_completed": bool(fem.completed and smooth.completed),
            "E": E, "nu": nu, "elastic_source": elastic_source,
            "relative_difference": difference, "tolerance": tolerance,
            "passed": bool(passed and fem.completed)})
    return predictions, fem_runs


def plot_predictions(predictions, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rows = [p for p in predictions if "dem" in p and p["test"] == "biaxial"]
    s3 = np.array([p["sigma_3"] for p in rows])
    shift_scale = max(float(s3.max()), 1.0) if s3.size else 1.0
    for key, colour, label, shift in (("dem", "C0", "DEM boxes (mean, 95 %)", -0.01),
                                      ("fem", "C3", "FEM prediction (95 %)", 0.01)):
        value = np.array([p[key] for p in rows])
        ci = [p[f"{key}_ci"] or [p[key], p[key]] for p in rows]
        err = np.array([[v - lo for v, (lo, _) in zip(value, ci)],
                        [hi - v for v, (_, hi) in zip(value, ci)]])
        ax.errorbar(s3 + shift * shift_scale, value, yerr=err, fmt="o", color=colour, capsize=3,
                    label=label)
    if rows:
        ax.plot(s3, [p["closed_form"] for p in rows], "k:", label="closed form (smooth platens)")
    _save(fig, ax, "confining stress sigma_3 [Pa]", "peak sigma_1 [Pa]", path)


def plot_curves(boxes, fem_runs, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for k, (s3, results) in enumerate(boxes.items()):
        for j, r in enumerate(r for r in results if "failed" not in r):
            ax.plot(r["axial_strain"], r["sigma_1"], color=f"C{k}", lw=0.7, alpha=0.6,
                    label=f"DEM, sigma_3 = {s3:.0f} Pa" if j == 0 else None)
        if s3 in fem_runs:
            run = fem_runs[s3]
            ax.plot(run.axial_strain, run.sigma_1, color=f"C{k}", lw=2, ls="--")
    ax.plot([], [], "k--", lw=2, label="FEM")
    _save(fig, ax, "axial strain [-]", "sigma_1 [Pa]", path)


def plot_jenike(results, fem_runs, path):
    """tau and the lid's rise against the ring travel at each sigma_sh: every DEM cell thin,
    the FEM split box dashed; the reading window shaded."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    good = [r for r in results if "failed" not in r]
    for k, fraction in enumerate(sorted(fem_runs, key=float)):
        for j, r in enumerate(good):
            point, d = r["points"][fraction], r["diameter"]
            u = np.asarray(point["travel"]) / d
            axes[0].plot(u, point["tau"], color=f"C{k}", lw=0.7, alpha=0.6,
                         label=f"DEM, sigma_sh = {fraction} sigma_pre" if j == 0 else None)
            axes[1].plot(u, (np.asarray(point["lid_height"]) - point["start_lid_height"]) / d,
                         color=f"C{k}", lw=0.7, alpha=0.6)
        fem, d = fem_runs[fraction], good[0]["diameter"]
        axes[0].plot(fem.displacement / d, fem.tau, color=f"C{k}", lw=2, ls="--")
        axes[1].plot(fem.displacement / d, fem.lid_rise / d, color=f"C{k}", lw=2, ls="--")
    for axis in axes:
        axis.axvspan(*WINDOW_DIAMETERS, color="0.9")
    axes[0].plot([], [], "k--", lw=2, label="FEM")
    axes[1].set_xlabel("ring travel u / d [-]")
    axes[1].set_ylabel("lid rise / d [-]")
    _save(fig, axes[0], "ring travel u / d [-]", "tau [Pa]", path)


def _save(fig, ax, xlabel, ylabel, path):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)




def evaluate_check(runs, boxes, settings: CheckSettings, out, *, perturb: float = 1.0,
                   jenike=()) -> dict:
    """The check's results (docs/cross_scale.md section 4: ``parameters``, ``predictions``,
    ``passed``, ``why_not``, ``shear_test``, ``biaxial``, with ``jenike`` runs also
    ``jenike``), writing ``predictions.png``, ``curves.png``, ``fem_biaxial_<sigma_3>.vtu``
    (and ``jenike.png``) into ``out``. No test, or a locus without a Mohr-Coulomb reading, is
    a result: no predictions, ``passed`` false and why."""
    payload = {"settings": settings.to_dict(), "passed": False, "predictions": [],
               "parameters": None, "why_not": runs.failed}
    if runs.test is None:
        return payload
    locus, rejected = evaluate_replicated(runs.test)
    test = runs.test
    shear = test.points
    psi_values = [curve_dilatancy(runs.curves[t], settings.failure_window)
                  .reshape(point.values.shape)
                  for t, point in enumerate(shear)]
    estimates = parameter_estimates([p.sigma for p in shear], [p.values for p in shear],
                                    psi_values)
    parameters = parameters_of(estimates, boxes, perturb)
    payload["parameters"] = parameters
    payload["shear_test"] = {
        "sigma_pre": test.sigma_pre, "tau_pre": test.tau_pre, "flags": list(test.flags),
        "points": [{"sigma": p.sigma, "tau": p.tau, "tau_ci": list(p.tau_interval),
                    "psi": float(np.mean(v)), "psi_values": v.ravel().tolist()}
                   for p, v in zip(shear, psi_values)],
        "locus": None if locus is None else {
            "phi_lin": locus.phi_lin, "cohesion": locus.cohesion, "sigma_c": locus.sigma_c,
            "sigma_1": locus.sigma_1, "sigma_2": locus.sigma_2,
            "sigma_c_ci": list(locus.sigma_c_interval) if locus.sigma_c_interval else None},
        "locus_rejected": rejected, "area_fraction": runs.packing()["area_fraction"],
        "box_consolidation_stress": consolidation_stress(test, settings),
        "dimensionless_groups": runs.good[0]["dimensionless_groups"]}
    payload["biaxial"] = {f"{s3:g}": [
        {"failed": r["failed"]} if "failed" in r else
        {"peak_sigma_1": peak_stress(r["sigma_1"]), "area_fraction": r["area_fraction"],
         "mean_sigma_3": float(np.mean(r["sigma_3"])),
         "consolidation_steps": r["consolidation_steps"],
         "dimensionless_groups": r["dimensionless_groups"]} for r in results]
        for s3, results in boxes.items()}
    if parameters["c"] is None:
        payload["why_not"] = (f"the locus c_h = {parameters['c_h']:.4g} Pa, phi_h = "
                              f"{parameters['phi_h']:.4g} deg has no Mohr-Coulomb reading")
        return payload
    predictions, fem_runs = predictions_of(parameters, estimates, boxes, settings.fem_ny,
                                           settings.platens, out)
    if jenike:
        sigma_sh = settings.sigma_pre * min(settings.jenike_fractions)
        more, jenike_fem = jenike_predictions(parameters, estimates, jenike, settings.fem_ny,
                                              elastic_for(parameters, sigma_sh))
        # a diagnostic next to the constant-psi prediction: the periodic test's own psi at
        # the same sigma_sh (its points lie at the same fractions of sigma_pre)
        local = {round(p["sigma"] / test.sigma_pre, 1): p["psi"]
                 for p in payload["shear_test"]["points"]}
        for row in more:
            psi_here = local.get(round(row["sigma_sh_fraction"], 1))
            if row["quantity"] == "lid rise rate" and "dem" in row and psi_here is not None:
                rate = float(np.tan(np.radians(psi_here)))
                row.update(periodic_psi_at_sigma=psi_here, tan_periodic_psi_at_sigma=rate,
                           periodic_psi_inside_dem_ci=bool(
                               row["dem_ci"][0] <= rate <= row["dem_ci"][1]))
        predictions = predictions + more
        payload["jenike"] = [{"failed": r["failed"]} if "failed" in r else
                             {"width": r["width"], "diameter": r["diameter"],
                              "dimensionless_groups": r["dimensionless_groups"],
                              "reverse_travel": {f: p["reverse_travel"]
                                                 for f, p in r["points"].items()}}
                             for r in jenike]
        if jenike_fem:
            plot_jenike(jenike, jenike_fem, out / "jenike.png")
    payload["predictions"] = predictions
    payload["passed"] = bool(predictions) and all(p.get("passed", False) for p in predictions)
    plot_predictions(predictions, out / "predictions.png")
    plot_curves(boxes, fem_runs, out / "curves.png")
    payload["why_not"] = None
    return payload


def summary_lines(payload) -> list[str]:
    """One line per prediction: DEM and FEM with intervals, the difference, holds or fails."""
    lines = []
    for p in payload["predictions"]:
        if p["test"] == "jenike":
            where = f"Jenike, sigma_sh = {p['sigma_sh_fraction']:g} sigma_pre, {p['quantity']}"
            lines.append(f"{where}: no prediction ({p['failed']})" if "failed" in p else
                         f"{where}: DEM {p['dem']:.4g} {_ci(p['dem_ci'], '.3g')}, FEM "
                         f"{p['fem']:.4g} {_ci(p['fem_ci'], '.3g')}, "
                         f"{'holds' if p['passed'] else 'fails'}")
        elif "failed" in p:
            lines.append(f"sigma_3 = {p['sigma_3']:6.0f} Pa: no prediction ({p['failed']})")
        else:
            lines.append(f"sigma_3 = {p['sigma_3']:6.0f} Pa: DEM {p['dem']:8.0f} Pa "
                         f"{_ci(p['dem_ci'])}, FEM {p['fem']:8.0f} Pa {_ci(p['fem_ci'])}, "
                         f"{100 * p['relative_difference']:+.0f} % (accepted +-"
                         f"{100 * p['tolerance']:.0f} %), {'holds' if p['passed'] else 'fails'}")
    return lines


def _ci(ci, form=".0f"):
    return "[-]" if ci is None else f"[{ci[0]:{form}}, {ci[1]:{form}}]"
