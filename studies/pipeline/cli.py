"""From AFM pull-off data to a verified yield locus, in one command.

``python -m studies.pipeline [--quick] [--afm FILE] [--out DIR] [--workers N]
[--scheduler ADDRESS] [--fresh]`` (also the console script ``cohesive-pipeline``).

1. **AFM fit** of the pull-off data (the shipped synthetic TiO2 sample by default, or a CSV with
   units, :mod:`micro.afm.io`) to f0 and kc of Luding's law (k1, k2 given) with 95 % intervals
   and the covariance (:func:`micro.afm.fit.fit_pull_off`).
2. **Parameter sets** that carry the fit's uncertainty (:mod:`studies.pipeline.uncertainty`):
   the central (f0, kc), the two sets at the ends of the 95 % interval of the pull-off force at
   the typical contact force and, in the default mode, two conjugate sets of unchanged pull-off.
3. **DEM**: per set a replicated shear test on the periodic simple-shear cell (the wall-free
   reference of the Jenike cell; :mod:`micro.scenes.replicated_test` with the yield-locus
   protocol of ``studies.yield_locus``, docs/physics.md section 8): four 400-disc packings
   (kappa_s = 1e3, I = 1e-2) presheared at sigma_pre = 3 kPa to a critical state (trend test
   on tau and volume), two snapshots of each, tau unloaded, then sheared at 0.2-0.8 sigma_pre
   and at the control sigma_pre; the failure stress the window mean over strain 0.15-0.3, tau_pre
   by the same statistic on the continued preshear. Every set uses the same packing seeds
   (common random numbers), so the differences between sets are free of packing-to-packing
   scatter. All runs go in parallel through a process pool or a dask.distributed cluster;
   every finished run is stored in ``runs/`` (:class:`studies.runner.Runner`): an interrupted
   pipeline rerun with the same options reuses them.
4. **Homogenization**: yield locus per set (:func:`studies.pipeline.runs.evaluate_replicated`:
   phi_lin, cohesion, sigma_c, sigma_1, ffc with bootstrap intervals over the packings), the
   band of the loci, the coarse-grained fields of the central set's first presheared packing
   (Gaussian w = d/2 on a d/4 grid, at least the kernel's support, 5 w, inside the periodic
   box, whose images the kernel does not wrap).
5. **Continuum prediction** (:mod:`studies.cross_scale.check`, docs/cross_scale.md): the
   central set's replicated test gives c, phi (Davis' reading with the measured dilatancy psi)
   with intervals over the packings; the Mohr-Coulomb FEM biaxial (:mod:`macro.biaxial`) then
   predicts the peak sigma_1 of DEM biaxial boxes of the same law, which it never saw, at
   sigma_3 = 0 - 1 sigma_pre; each prediction holds or not against the boxes' mean and
   interval. (The split box's consistency check is ``python -m studies.macro_check``: it
   returns the locus it is handed.)
6. **Report** in ``--out`` (default ``results/pipeline``): ``report.md`` and the self-contained
   ``report.html``, ``results.json``, ``pipeline.h5`` (AFM data, fit, shear records, points,
   loci), the VTK fields (``fields.vti``, ``cell_*.vtu``, ``fem_biaxial_*.vtu``) and the PNG
   figures. The last printed line is a JSON object with the headline numbers.

``--quick``: three sets, three 64-disc packings of one snapshot each with a shorter
critical-state test, a coarse FEM mesh: a chain check, not a measurement (see the report's
note).

The report says whether the adhesion uncertainty is resolved at all: a paired t-test, over the
packings, of the high and the low set's failure stresses at the same normal stresses.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
from scipy import stats

from homogenize.coarse_grain import Gaussian, Grid, coarse_grain
from homogenize.field_io import write_hdf5, write_vtk
from homogenize.snapshot import Snapshot
from micro.afm.fit import fit_pull_off
from micro.afm.io import ImplausibleDataWarning, read_pull_off_csv
from micro.cli import integer, one_line, real, run
from micro.afm.sample import load_sample, sample_path
from micro.dem.arrays import contact_arrays
from micro.dem.engine import Engine
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.dem.vtk import export
from studies.cross_scale.check import (CheckSettings, dem_runs as check_runs, evaluate_check,
                                       periodic_runs, preparation_specs)
from studies.cross_scale.cli import protocol_settings
from studies.afm_fit import add_afm_options, bond_number, check_afm_options, plot as afm_figure
from studies.pipeline import report
from studies.pipeline.runs import QUICK_CRITICAL, evaluate_replicated
from studies.pipeline.uncertainty import (NOMINAL_AREA_FRACTION, NOMINAL_COORDINATION,
                                          parameter_sets, typical_contact_force)
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            plain, write_json)
from studies.yield_locus import law_result

SIGMA_PRE = 3e3      # Pa
DIAMETER = 3e-6      # m, mean disc diameter of the cells (and their thickness L_z)


@dataclass(frozen=True)
class Mode:
    """Sizes of one pipeline mode: whether the conjugate sets run, the AFM fit's bootstrap
    replicates, the replicated shear test of every set and the continuum check (one
    :class:`studies.cross_scale.check.CheckSettings`: the central set's test is the check's)."""

    name: str
    conjugate: bool
    bootstrap: int
    check: CheckSettings
    note: str


#: the yield-locus protocol of every replicated test of the pipeline (docs/physics.md section
#: 8): the curve steps, the failure window and tau_pre from the continued preshears
PROTOCOL = protocol_settings("yield_locus")
MODES = {
    # 1,000-disc boxes: 400-disc boxes of the same specs read peaks 4-20 % higher and the
    # prediction missed them at one confinement (docs/results.md section 1)
    "default": Mode("default", True, 2000,
                    CheckSettings(particles=400, box_particles=1000, preparations=4,
                                  snapshots=2, boxes=4, fem_ny=8, **PROTOCOL),
                    "Five parameter sets, each a replicated shear test of four 400-disc "
                    "packings (two snapshots each) at I = 1e-2; the continuum prediction on "
                    "the central set's test and 1,000-disc boxes."),
    "quick": Mode("quick", False, 500,
                  CheckSettings(particles=64, box_particles=64, preparations=3, snapshots=1,
                                boxes=3, fem_ny=4, critical=QUICK_CRITICAL,
                                confinement=(0.0, 0.5, 1.0), **PROTOCOL),
                  "Quick mode gives up accuracy for time: three parameter sets (no conjugate "
                  "sets), each a replicated shear test of three 64-disc packings (one "
                  "snapshot each) with a shorter critical-state test, a continuum prediction "
                  "from the central set's test and three 64-disc boxes at each of sigma_3 = "
                  "0, 0.5, 1 sigma_pre (a chain check: "
                  "their sizes bias it and its intervals are wide, docs/cross_scale.md) on a "
                  "coarse FEM mesh (ny = 4). Its loci scatter more than the default ones; use "
                  "the default for numbers."),
}


#: the files a pipeline run writes into ``--out`` (cleared before each run; ``runs/`` is kept)
OWNED = ("report.md", "report.html", "results.json", "pipeline.h5", "fields.vti", "fields.h5",
         "*.png", "cell_*.vtu", "fem_biaxial_*.vtu", "fem_check.*", "fem_point*.vtu")
FIGURES = {"AFM fit": "afm_fit.png", "Fitted contact law": "contact_law.png",
           "Preshear curves": "shear_curves.png",
           "Yield locus with Mohr circles and the adhesion band": "yield_locus.png",
           "Continuum prediction of the DEM biaxial boxes": "predictions.png",
           "DEM boxes and FEM curves": "curves.png", "Field maps": "fields.png"}


def _arguments(argv):
    arguments = parser("python -m studies.pipeline", __doc__.splitlines()[0], "results/pipeline")
    add_afm_options(arguments, "--afm")
    arguments.add_argument("--mu", type=real(0, 10), default=0.5,
                           help="Coulomb friction coefficient mu [-]")
    arguments.add_argument("--seed", type=integer(0, 2**32 - 1), default=1,
                           help="packing seed (all parameter sets)")
    arguments.add_argument("--particles", type=integer(16, 20000), default=None,
                           help="discs per periodic cell of every replicated test (default: "
                                "the mode's, 400; quick 64)")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(argv)
    check_afm_options(arguments, options)
    return options


def _fit(options):
    """Read and fit the pull-off data; returns (data, source, fit, data warnings)."""
    source = str(sample_path()) if options.afm is None else str(options.afm)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ImplausibleDataWarning)
        data = load_sample() if options.afm is None else read_pull_off_csv(options.afm)
        fit = fit_pull_off(data, None, options.k1, options.k2,
                           bootstrap_replicates=by_mode(options, MODES["default"],
                                                        MODES["quick"]).bootstrap)
    notes = []
    for warning in caught:
        if issubclass(warning.category, ImplausibleDataWarning):
            notes.append(one_line(warning.message))
            print(f"warning: {notes[-1]}", file=sys.stderr)
        else:
            warnings.warn_explicit(warning.message, warning.category, warning.filename,
                                   warning.lineno)
    return data, source, fit, notes


def _ok(run: dict) -> bool:
    return "failed" not in run


def _chain(parameter_set, runs, specs, check):
    """One parameter set's chain: the set, its replicated test (:func:`studies.yield_locus.
    law_result`: tau_pre, the control and the points with intervals, flags, critical-state
    strains, the locus; or ``failed``), the locus (dict) or why none (``error``), the seeds of
    the packings that reached a critical state and, per shear point, each such packing's mean
    failure stress over its snapshots [Pa] (``packing_tau``: the pairs of the adhesion test)."""
    if runs.test is None:
        locus, why = None, runs.failed
    else:
        locus, why = evaluate_replicated(runs.test)
    seeds = [spec.params["seed"] for spec, pre in zip(specs, runs.preparations) if _ok(pre)]
    packing_tau = ([] if runs.test is None else
                   [[float(v) for v in point.values.mean(axis=1)] for point in runs.test.points])
    return {"set": parameter_set.to_dict(),
            "test": law_result(runs, locus, why, particles=check.particles,
                               inertial=check.inertial, kappa_s=check.kappa_s),
            "failed_seeds": [spec.params["seed"] for spec, pre in zip(specs, runs.preparations)
                             if not _ok(pre)],
            "locus": None if locus is None else locus.to_dict(), "error": why,
            "seeds": seeds, "packing_tau": packing_tau}


def _packing_differences(chains, first, second):
    """Per packing seed that reached a critical state in both sets ``first`` and ``second``:
    the mean over the shear points of tau(first) - tau(second) [Pa] (each tau the packing's
    mean over its snapshots; the same seed is the same initial packing, common random
    numbers)."""
    by_role = {c["set"]["role"]: c for c in chains if c["packing_tau"]}
    if first not in by_role or second not in by_role:
        return np.empty(0)
    a, b = by_role[first], by_role[second]
    common = sorted(set(a["seeds"]) & set(b["seeds"]))
    return np.array([np.mean([ta[a["seeds"].index(seed)] - tb[b["seeds"].index(seed)]
                              for ta, tb in zip(a["packing_tau"], b["packing_tau"])])
                     for seed in common])


def _band(chains, sigma_pre):
    """Envelope of the loci, and whether the adhesion uncertainty is resolved: per packing seed
    the mean difference of the high and the low set's failure stresses at the same normal
    stresses, one pair per packing (:func:`_packing_differences`), tested against zero by a
    paired t-test (:func:`scipy.stats.ttest_1samp`; resolved if p < 0.05; the points of one
    packing are correlated, so the packing is the unit). The pairs are the best-determined
    comparison: the cohesion itself is an extrapolation to sigma = 0 that trades off against
    phi_lin. With conjugate sets also their largest mean deviation from the central set (same
    pull-off: the DEM noise seen directly).

    Loci or pairs that are missing (a failed run, a rejected locus) are left out and said so:
    ``envelope`` is None without any locus, ``adhesion_effect`` holds ``why`` instead of a test
    with fewer than two pairs."""
    loci = [c["locus"] for c in chains if c["locus"] is not None]
    sigma = np.linspace(0.0, 1.7 * sigma_pre, 60)
    band = {"sigma": sigma, "loci": len(loci), "of": len(chains)}
    if loci:
        taus = np.array([lc["cohesion"] + sigma * math.tan(math.radians(lc["phi_lin"]))
                         for lc in loci])
        band.update(low=taus.min(axis=0), high=taus.max(axis=0),
                    cohesion_range=(min(lc["cohesion"] for lc in loci),
                                    max(lc["cohesion"] for lc in loci)),
                    sigma_c_range=(min(lc["sigma_c"] for lc in loci),
                                   max(lc["sigma_c"] for lc in loci)),
                    ffc_range=(min(lc["ffc"] for lc in loci), max(lc["ffc"] for lc in loci)))
    pairs = _packing_differences(chains, "high", "low")
    if pairs.size >= 2:
        test = stats.ttest_1samp(pairs, 0.0)
        p_value = float(test.pvalue) if math.isfinite(test.pvalue) else 1.0
        band["adhesion_effect"] = {
            "difference": float(pairs.mean()), "pairs": int(pairs.size),
            "standard_error": float(pairs.std(ddof=1) / math.sqrt(pairs.size)),
            "p_value": p_value, "resolved": bool(p_value < 0.05)}
    else:
        band["adhesion_effect"] = {"why": f"{pairs.size} packing(s) reached a critical state "
                                          f"in both the high and the low set; the paired "
                                          f"test needs 2"}
    conjugates = [float(np.mean(d)) for d in (_packing_differences(chains, role, "central")
                                              for role in ("conjugate+", "conjugate-"))
                  if d.size]
    band["conjugate_deviation"] = max(map(abs, conjugates)) if conjugates else None
    return band


def _fields(runs, out):
    """Coarse-grained fields and particle/contact VTK of a presheared cell: the first snapshot
    of the first packing of ``runs`` (a :class:`studies.pipeline.runs.ReplicatedRuns`) that
    reached a critical state."""
    first = runs.good[0]
    scene = Scene.from_json(first["scene_json"])
    engine = Engine(scene, state=State.from_arrays(scene, first["snapshots"]["0"]))
    engine.advance(1, observe=True)
    snapshot = Snapshot(**contact_arrays(engine))
    d = scene.particles.mean_diameter
    width = 0.5 * d
    kernel = Gaussian(width)
    (x0, y0), (lx, ly) = engine.state.box_origin, engine.state.box_length
    margin = kernel.cutoff      # the kernel's support (5 w) stays inside the box
    grid = Grid.from_bounds((x0 + margin, y0 + margin),
                            (x0 + lx - margin, y0 + ly - margin), 0.25 * d)
    fields = coarse_grain(snapshot, grid, kernel)
    write_vtk(fields, out / "fields.vti")
    write_hdf5(fields, out / "fields.h5")
    report.field_maps_figure(fields, out / "fields.png")
    export(engine, out, stem="cell")
    return fields


def _write_hdf5(path, data, fit, chains, tests):
    """AFM data and fit; per set (``chains/<role>``) its f0, kc, pull-off, each packing's
    steady preshear record (``preshear/seed_<s>``: strain, tau, sigma), the points (sigma,
    tau), their per-curve values (points, packings, snapshots), the control and the locus."""
    with h5py.File(path, "w") as handle:
        for name in ("preload", "pull_off", "preload_sigma", "pull_off_sigma"):
            if getattr(data, name) is not None:
                handle.create_dataset(f"afm/data/{name}", data=getattr(data, name)).attrs["unit"] = "N"
        for key in ("f0", "kc", "kappa", "k1", "k2"):
            handle["afm"].attrs[key] = getattr(fit, key)
        handle["afm/covariance"] = fit.covariance
        for chain, runs in zip(chains, tests):
            group = handle.create_group(f"chains/{chain['set']['role']}")
            for key in ("f0", "kc", "pull_off"):
                group.attrs[key] = chain["set"][key]
            for seed, pre in zip(chain["seeds"], runs.good):
                for key, values in pre["steady"].items():
                    group[f"preshear/seed_{seed}/{key}"] = values
            if runs.test is None:
                group.attrs["failed"] = runs.failed
                continue
            test = runs.test
            group["shear_points"] = np.array(test.shear_points).reshape(-1, 2)
            group["shear_points"].attrs["columns"] = "sigma [Pa], tau [Pa]"
            group["shear_point_values"] = np.array([p.values for p in test.points])
            group["shear_point_values"].attrs["axes"] = "point, packing, snapshot [Pa]"
            group.attrs["seeds"] = chain["seeds"]
            group.attrs["sigma_pre"], group.attrs["tau_pre"] = test.sigma_pre, test.tau_pre
            group.attrs["control"] = (test.control.sigma, test.control.tau)
            if chain["locus"] is not None:
                for key in ("phi_lin", "cohesion", "sigma_c", "sigma_1", "ffc"):
                    group.attrs[key] = chain["locus"][key]
            else:
                group.attrs["locus_error"] = chain["error"]


def _failures(chains, continuum, field_error):
    """Every physical outcome that left a gap in the report: (stage, what, why)."""
    out = []
    for chain in chains:
        role = chain["set"]["role"]
        for seed, why in zip(chain["failed_seeds"], chain["test"]["failed_preparations"]):
            out.append({"stage": "DEM preshear", "what": f"{role}, packing seed {seed}",
                        "why": why})
        if chain["locus"] is None:
            stage = "DEM replicated test" if not chain["packing_tau"] else "yield locus"
            out.append({"stage": stage, "what": role, "why": chain["error"]})
    if field_error:
        out.append({"stage": "fields", "what": "central cell", "why": field_error})
    if continuum["why_not"]:
        out.append({"stage": "continuum prediction", "what": "central law",
                    "why": continuum["why_not"]})
    elif not continuum["passed"]:
        bad = [f"{p['sigma_3']:.0f} Pa" for p in continuum["predictions"]
               if not p.get("passed", False)]
        out.append({"stage": "continuum prediction", "what": "central law",
                    "why": f"the FEM prediction misses the DEM boxes at sigma_3 = "
                           f"{', '.join(bad)}"})
    return out


def _law(fit, parameter_set, mu) -> dict:
    """The contact law of one parameter set (the fitted k1, k2, phi_f; the set's f0, kc)."""
    return {"k1": fit.k1, "k2": fit.k2, "kc": parameter_set.kc, "f0": parameter_set.f0,
            "phi_f": fit.phi_f, "mu": mu, "restitution": 0.5}


def main(argv=None):
    options = _arguments(argv)
    mode = by_mode(options, MODES["default"], MODES["quick"])
    start = time.perf_counter()
    data, source, fit, data_warnings = _fit(options)     # user errors end here, nothing written
    force = typical_contact_force(SIGMA_PRE, DIAMETER, DIAMETER)
    sets = parameter_sets(fit, force, conjugate=mode.conjugate)

    check = dataclasses.replace(mode.check, seed=options.seed, sigma_pre=SIGMA_PRE,
                                particles=options.particles or mode.check.particles)
    laws = [_law(fit, s, options.mu) for s in sets]
    runner = Runner.from_options(options, store=options.out / "runs", progress="DEM runs")
    with runner:
        out = output_folder(options.out, OWNED)
        afm_figure(fit, out / "afm_fit.png", f"AFM pull-off fit: {Path(source).name}")
        report.contact_law_figure(fit, sets[:3], force, out / "contact_law.png")
        print(f"AFM fit: f0 = {fit.f0:.4g} N, kc = {fit.kc:.4g} N/m; {len(sets)} parameter sets",
              flush=True)
        # every set's replicated test in one map, then the central law's boxes
        tests = periodic_runs(runner, laws, check)
        prediction_runs, boxes = check_runs(runner, laws[0], check, runs=tests[0])
    dem_seconds = time.perf_counter() - start

    chains = [_chain(s, runs, preparation_specs(law, check), check)
              for s, runs, law in zip(sets, tests, laws)]
    band = _band(chains, SIGMA_PRE)
    field_error = None
    if tests[0].good:
        _fields(tests[0], out)
    else:
        field_error = "no packing of the central set reached a critical state"
    continuum = evaluate_check(prediction_runs, boxes, check, out)
    failures = _failures(chains, continuum, field_error)

    report.shear_curves_figure(chains, tests, out / "shear_curves.png")
    report.yield_locus_figure(chains, band, SIGMA_PRE, out / "yield_locus.png")
    _write_hdf5(out / "pipeline.h5", data, fit, chains, tests)
    files = {"report.md": "this report", "report.html": "the same, self-contained",
             "results.json": "every number of the report",
             "pipeline.h5": "AFM data and fit, preshear records, points and loci per set",
             "fields.vti": "coarse-grained fields (VTK image data)",
             "fields.h5": "the same fields (HDF5)", "cell_particles.vtu": "presheared packing",
             "cell_contacts.vtu": "its contact network",
             "runs/": "the stored DEM runs (reused on a rerun)"}
    files.update({f"fem_biaxial_{p['sigma_3']:.0f}.vtu": "FEM fields of the biaxial "
                  f"prediction at sigma_3 = {p['sigma_3']:.0f} Pa"
                  for p in continuum["predictions"]})
    files = {name: what for name, what in files.items()
             if name.startswith("report.") or name == "results.json" or (out / name).exists()}
    central = chains[0]["locus"] or {}
    results = {
        "mode": mode.name, "mode_note": mode.note,
        "status": "complete" if not failures else "complete with failures",
        "failures": failures, "data_warnings": data_warnings,
        # Bo = |f_min|(sigma d L_z) / (sigma d L_z) of the fitted law at sigma_pre: the one
        # definition (micro.contact.groups.bond_number) the report's DEM table also shows, there
        # for each set's law at each run's measured stress and packing (the scene audit)
        "afm": {"source": source, "source_name": Path(source).name, "fit": fit.to_dict(),
                "bond": bond_number(fit, SIGMA_PRE, DIAMETER, DIAMETER)},
        "uncertainty": {"typical_contact_force": force, "method": (
            "Sets: the central fit and the two points of the fit's 95 % confidence ellipse "
            "whose pull-off force at the typical contact force F_N = pi sigma_pre d L_z / "
            f"(phi Z) (phi = {NOMINAL_AREA_FRACTION:g}, Z = {NOMINAL_COORDINATION:g}) is lowest "
            "and highest (delta method, z = 1.96)"
            + ("; plus two conjugate sets of unchanged pull-off." if mode.conjugate else ".")),
            "sets": [s.to_dict() for s in sets]},
        "chains": chains,
        "band": {k: v for k, v in band.items() if k not in ("sigma", "low", "high")},
        "continuum": continuum,
        "scaling": next((runs.good[0]["scaling"] for runs in tests if runs.good), None),
        "particles": check.particles, "protocol": check.to_dict(),
        "runs": {"computed": runner.computed, "reused": runner.reused},
        "dem_seconds": dem_seconds, "wall_seconds": time.perf_counter() - start,
        "files": files}
    text = report.markdown(results, FIGURES, out)
    (out / "report.md").write_text(text)
    (out / "report.html").write_text(report.html_page(text, out))
    write_json(out / "results.json", results)
    cohesion = band.get("cohesion_range")
    print(f"central locus: phi_lin = {central.get('phi_lin', math.nan):.1f} deg, cohesion = "
          f"{central.get('cohesion', math.nan):.0f} Pa; band "
          + (f"{cohesion[0]:.0f}-{cohesion[1]:.0f} Pa" if cohesion else "none")
          + f"; continuum prediction {'HOLDS' if continuum['passed'] else 'FAILS'}")
    for failure in failures:
        print(f"failed: {failure['stage']} ({failure['what']}): {failure['why']}")
    print(f"wall time {results['wall_seconds']:.1f} s; wrote {out}/report.html, report.md, "
          f"results.json")
    headline({"status": results["status"], "phi_lin": central.get("phi_lin"),
              "cohesion": central.get("cohesion"), "sigma_c": central.get("sigma_c"),
              "ffc": central.get("ffc"), "cohesion_band": cohesion,
              "continuum_passed": continuum["passed"], "failures": [f"{f['stage']}: {f['what']}"
                                                         for f in failures],
              "wall_seconds": results["wall_seconds"]})
    return plain(results)       # as written to results.json (an infinite ffc bound as "inf")


def console() -> int:
    """Entry point of ``python -m studies.pipeline`` and the ``cohesive-pipeline`` console
    script: exit status 0 when the chain ran (whatever the physics said), 2 for a user error
    (one line on stderr), 1 for a bug (docs/cli.md)."""
    return run(main, "python -m studies.pipeline")


if __name__ == "__main__":
    sys.exit(console())
