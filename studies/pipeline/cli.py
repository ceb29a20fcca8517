"""From AFM pull-off data to a verified yield locus, in one command.

``python -m studies.pipeline [--quick] [--afm FILE] [--out DIR] [--workers N]
[--scheduler ADDRESS] [--fresh]`` (also the console script ``cohesive-pipeline``).

1. **AFM fit** of the pull-off data (the shipped synthetic TiO2 sample by default, or a CSV with
   units, :mod:`micro.afm.io`) to f0 and kc of Luding's law (k1, k2 given) with 95 % intervals
   and the covariance (:func:`micro.afm.fit.fit_pull_off`).
2. **Parameter sets** that carry the fit's uncertainty (:mod:`studies.pipeline.uncertainty`):
   the central (f0, kc), the two sets at the ends of the 95 % interval of the pull-off force at
   the typical contact force and, in the default mode, two conjugate sets of unchanged pull-off.
3. **DEM**: per set a periodic simple-shear cell (the wall-free reference of the Jenike cell;
   200 discs, kappa_s = 1e3, I = 1e-3) is presheared at sigma_pre = 3 kPa to steady state, then
   sheared to failure at 0.2-0.8 sigma_pre (:mod:`micro.scenes.yield_test`). All preshears, then
   all shear points, run in parallel through a process pool or a dask.distributed cluster. The
   same packing seed for every set (common random numbers) keeps the differences between sets
   free of packing-to-packing scatter. Every finished run is stored in ``runs/``
   (:class:`studies.runner.Runner`): an interrupted pipeline rerun with the same options reuses
   them.
4. **Homogenization**: yield locus per set (:func:`homogenize.yield_locus.evaluate`: phi_lin,
   cohesion, sigma_c, sigma_1, ffc with the DEM-scatter intervals), the band of the loci, the
   coarse-grained fields of the central presheared cell (Gaussian w = d/2 on a d/4 grid, at
   least the kernel's support, 5 w, inside the periodic box, whose images the kernel does not
   wrap).
5. **Continuum prediction** (:mod:`studies.cross_scale.check`, docs/cross_scale.md): the
   central law's replicated shear test on the periodic cell (four packings) gives c, phi (Davis'
   reading with the measured dilatancy psi) with intervals over the packings; the Mohr-Coulomb
   FEM biaxial (:mod:`macro.biaxial`) then predicts the peak sigma_1 of DEM biaxial boxes of the
   same law, which it never saw, at sigma_3 = 0 - 1 sigma_pre; each prediction holds or not
   against the boxes' mean and interval. (The split box's consistency check is
   ``python -m studies.macro_check``: it returns the locus it is handed.)
6. **Report** in ``--out`` (default ``results/pipeline``): ``report.md`` and the self-contained
   ``report.html``, ``results.json``, ``pipeline.h5`` (AFM data, fit, shear records, points,
   loci), the VTK fields (``fields.vti``, ``cell_*.vtu``, ``fem_biaxial_*.vtu``) and the PNG
   figures. The last printed line is a JSON object with the headline numbers.

``--quick`` (under 2 minutes on 2 cores): 100 discs at I = 1e-2, three shear points, the three
central/low/high sets, a coarse FEM mesh: a faster but noisier locus (see the report's note).

The report says whether the adhesion uncertainty is resolved at all: a paired t-test of the
shear stresses of the low and high sets at the same normal stresses.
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
from homogenize.yield_locus import evaluate
from micro.afm.fit import fit_pull_off
from micro.afm.io import ImplausibleDataWarning, read_pull_off_csv
from micro.cli import integer, one_line, real, run
from micro.afm.sample import load_sample, sample_path
from micro.dem.arrays import contact_arrays
from micro.dem.engine import Engine
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.dem.vtk import export
from studies.cross_scale.check import CheckSettings, dem_runs as check_runs, evaluate_check
from studies.afm_fit import add_afm_options, bond_number, check_afm_options, plot as afm_figure
from studies.pipeline import report
from studies.pipeline.runs import QUICK_CRITICAL, preshear_spec, yield_runs
from studies.pipeline.uncertainty import (NOMINAL_AREA_FRACTION, NOMINAL_COORDINATION,
                                          parameter_sets, typical_contact_force)
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            plain, write_json)

SIGMA_PRE = 3e3      # Pa
DIAMETER = 3e-6      # m, mean disc diameter of the cells (and their thickness L_z)


@dataclass(frozen=True)
class Mode:
    """Sizes of one pipeline mode."""

    name: str
    particles: int
    inertial: float
    fractions: tuple
    failure_strain: float
    conjugate: bool
    bootstrap: int
    check: CheckSettings
    note: str


MODES = {
    "default": Mode("default", 200, 1e-3, (0.2, 0.4, 0.6, 0.8), 0.3, True, 2000,
                    CheckSettings(particles=400, box_particles=400, preparations=4,
                                  snapshots=2, boxes=4, fem_ny=8),
                    "200 discs per cell at I = 1e-3, four shear points, five parameter sets; "
                    "the continuum prediction on 400-disc cells and boxes."),
    "quick": Mode("quick", 100, 1e-2, (0.2, 0.4, 0.6, 0.8), 0.2, False, 500,
                  CheckSettings(particles=64, box_particles=64, preparations=3, snapshots=1,
                                boxes=3, fem_ny=4, critical=QUICK_CRITICAL,
                                confinement=(0.0, 0.5, 1.0)),
                  "Quick mode gives up accuracy for time: 100 discs per cell at I = 1e-2 (ten "
                  "times the default rate, at the edge of the quasi-static regime), a shorter "
                  "failure strain (0.2), no conjugate sets, a continuum prediction from three "
                  "64-disc cells and three 64-disc boxes at each of sigma_3 = 0, 0.5, 1 "
                  "sigma_pre (a chain check: "
                  "their sizes bias it and its intervals are wide, docs/cross_scale.md) on a "
                  "coarse FEM mesh (ny = 4). Its locus scatters more than the default one; use the default "
                  "for numbers."),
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
                           help="discs per cell (default: the mode's, 200; quick 100)")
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


def _locus(chain):
    """(locus dict, None) or (None, why not) for one chain."""
    pre = chain["preshear"]
    if not _ok(pre):
        return None, f"preshear failed: {pre['failed']}"
    shear_points = [(p["sigma"], p["tau"]) for p in chain["points"] if _ok(p)]
    if len(shear_points) < 2:
        return None, (f"{len(shear_points)} of {len(chain['points'])} shear points finished; "
                      f"a locus needs 2")
    tau_pre = pre["steady"]["tau"]
    try:
        return evaluate((pre["sigma_pre"], tau_pre), shear_points,
                        above_tolerance=0.1 * tau_pre).to_dict(), None
    except ValueError as error:          # homogenize's checks: the locus is rejected
        return None, f"locus rejected: {one_line(error)}"


def _paired(chains, first, second):
    """Shear stresses of the sets ``first`` and ``second`` at the same target normal stresses
    (points that finished in both)."""
    by_role = {c["set"]["role"]: {p["target_sigma"]: p for p in c["points"] if _ok(p)}
               for c in chains if _ok(c["preshear"])}
    if first not in by_role or second not in by_role:
        return np.empty(0), np.empty(0)
    common = sorted(set(by_role[first]) & set(by_role[second]))
    return (np.array([by_role[first][s]["tau"] for s in common]),
            np.array([by_role[second][s]["tau"] for s in common]))


def _band(chains, sigma_pre):
    """Envelope of the loci, and whether the adhesion uncertainty is resolved: the shear
    stresses of the high and low sets at the same target normal stresses, compared by a paired
    t-test (:func:`scipy.stats.ttest_rel`; resolved if p < 0.05). The pairs are the
    best-determined comparison: the cohesion itself is an extrapolation to sigma = 0 that
    trades off against phi_lin. With conjugate sets also their largest mean shear-stress
    deviation from the central set (same pull-off: the DEM noise seen directly).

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
    high, low = _paired(chains, "high", "low")
    if high.size >= 2:
        pairs = high - low
        test = stats.ttest_rel(high, low)
        p_value = float(test.pvalue) if math.isfinite(test.pvalue) else 1.0
        band["adhesion_effect"] = {
            "difference": float(pairs.mean()), "pairs": int(pairs.size),
            "standard_error": float(pairs.std(ddof=1) / math.sqrt(pairs.size)),
            "p_value": p_value, "resolved": bool(p_value < 0.05)}
    else:
        band["adhesion_effect"] = {"why": f"{high.size} shear point(s) finished in both the "
                                          f"high and the low set; the paired test needs 2"}
    conjugates = []
    for role in ("conjugate+", "conjugate-"):
        tau, central = _paired(chains, role, "central")
        if tau.size:
            conjugates.append(float(np.mean(tau - central)))
    band["conjugate_deviation"] = max(map(abs, conjugates)) if conjugates else None
    return band


def _fields(chain, out):
    """Coarse-grained fields and particle/contact VTK of a presheared cell."""
    scene = Scene.from_json(chain["preshear"]["scene_json"])
    engine = Engine(scene, state=State.from_arrays(scene, chain["preshear"]["arrays"]))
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


def _write_hdf5(path, data, fit, chains):
    with h5py.File(path, "w") as handle:
        for name in ("preload", "pull_off", "preload_sigma", "pull_off_sigma"):
            if getattr(data, name) is not None:
                handle.create_dataset(f"afm/data/{name}", data=getattr(data, name)).attrs["unit"] = "N"
        for key in ("f0", "kc", "kappa", "k1", "k2"):
            handle["afm"].attrs[key] = getattr(fit, key)
        handle["afm/covariance"] = fit.covariance
        for chain in chains:
            group = handle.create_group(f"chains/{chain['set']['role']}")
            for key in ("f0", "kc", "pull_off"):
                group.attrs[key] = chain["set"][key]
            if not _ok(chain["preshear"]):
                group.attrs["failed"] = chain["preshear"]["failed"]
                continue
            for key, values in chain["preshear"]["record"].items():
                group[f"preshear/{key}"] = values
            done = [p for p in chain["points"] if _ok(p)]
            group["shear_points"] = np.array([(p["sigma"], p["tau"]) for p in done]).reshape(-1, 2)
            group["shear_points"].attrs["columns"] = "sigma [Pa], tau [Pa]"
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
        if not _ok(chain["preshear"]):
            out.append({"stage": "DEM preshear", "what": role, "why": chain["preshear"]["failed"]})
            continue
        for point in chain["points"]:
            if not _ok(point):
                out.append({"stage": "DEM shear point", "what": f"{role} at "
                            f"{point['target_sigma']:.0f} Pa", "why": point["failed"]})
        if chain["locus"] is None:
            out.append({"stage": "yield locus", "what": role, "why": chain["error"]})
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


def _dem_runs(options, mode, particles, fit, sets, runner):
    """All preshears, then all shear points of the sets that reached a steady state; returns
    (preshear results, shear-point results per set)."""
    base = {"k1": fit.k1, "k2": fit.k2, "phi_f": fit.phi_f, "mu": options.mu,
            "restitution": 0.5, "particles": particles, "seed": options.seed,
            "inertial": mode.inertial, "kappa_s": 1e3, "sigma_pre": SIGMA_PRE, "max_strain": 2.0}
    tests = yield_runs(runner, [preshear_spec(**base, f0=s.f0, kc=s.kc) for s in sets],
                       mode.fractions, mode.failure_strain)
    return [t.pre for t in tests], [t.points for t in tests]


def main(argv=None):
    options = _arguments(argv)
    mode = by_mode(options, MODES["default"], MODES["quick"])
    particles = options.particles or mode.particles
    start = time.perf_counter()
    data, source, fit, data_warnings = _fit(options)     # user errors end here, nothing written
    force = typical_contact_force(SIGMA_PRE, DIAMETER, DIAMETER)
    sets = parameter_sets(fit, force, conjugate=mode.conjugate)

    runner = Runner.from_options(options, store=options.out / "runs", progress="DEM runs")
    with runner:
        out = output_folder(options.out, OWNED)
        afm_figure(fit, out / "afm_fit.png", f"AFM pull-off fit: {Path(source).name}")
        report.contact_law_figure(fit, sets[:3], force, out / "contact_law.png")
        print(f"AFM fit: f0 = {fit.f0:.4g} N, kc = {fit.kc:.4g} N/m; {len(sets)} parameter sets",
              flush=True)
        pres, points = _dem_runs(options, mode, particles, fit, sets, runner)
        check = dataclasses.replace(mode.check, seed=options.seed, sigma_pre=SIGMA_PRE)
        law = {"k1": fit.k1, "k2": fit.k2, "kc": sets[0].kc, "f0": sets[0].f0,
               "phi_f": fit.phi_f, "mu": options.mu, "restitution": 0.5}
        prediction_runs, boxes = check_runs(runner, law, check)
    dem_seconds = time.perf_counter() - start

    chains = []
    for s, pre, chain_points in zip(sets, pres, points):
        chain = {"set": s.to_dict(), "preshear": pre, "points": chain_points}
        chain["locus"], chain["error"] = _locus(chain)
        chains.append(chain)
    band = _band(chains, SIGMA_PRE)
    field_error = None
    if _ok(chains[0]["preshear"]):
        _fields(chains[0], out)
    else:
        field_error = "the central preshear failed"
    continuum = evaluate_check(prediction_runs, boxes, check, out)
    failures = _failures(chains, continuum, field_error)

    report.shear_curves_figure(chains, out / "shear_curves.png")
    report.yield_locus_figure(chains, band, SIGMA_PRE, out / "yield_locus.png")
    _write_hdf5(out / "pipeline.h5", data, fit, chains)
    files = {"report.md": "this report", "report.html": "the same, self-contained",
             "results.json": "every number of the report",
             "pipeline.h5": "AFM data and fit, shear records, points and loci per set",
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
        "chains": [{"set": c["set"], "locus": c["locus"], "error": c["error"],
                    "points": c["points"],
                    "preshear": ({k: c["preshear"][k] for k in
                                  ("sigma_pre", "steady", "seconds", "dimensionless_groups")}
                                 if _ok(c["preshear"]) else c["preshear"])}
                   for c in chains],
        "band": {k: v for k, v in band.items() if k not in ("sigma", "low", "high")},
        "continuum": continuum, "scaling": _scaling(pres), "particles": particles,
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


def _scaling(pres):
    """The scaling record of the first preshear that ran (all sets share the cell)."""
    return next((pre["scaling"] for pre in pres if _ok(pre)), None)


def console() -> int:
    """Entry point of ``python -m studies.pipeline`` and the ``cohesive-pipeline`` console
    script: exit status 0 when the chain ran (whatever the physics said), 2 for a user error
    (one line on stderr), 1 for a bug (docs/cli.md)."""
    return run(main, "python -m studies.pipeline")


if __name__ == "__main__":
    sys.exit(console())
