"""Study: Jenike-cell shear of packings at three porosities (the original study's Figure 4).

``python -m studies.shear_porosity [--quick] [--out DIR] [--particles N] [--travel T]
[--inertial I] [--laws NAME ...] [--friction MU] [--states {absolute,psi}] [--seeds K]
[--seed S] [--workers N] [--scheduler ADDRESS]`` (options, ranges and exit statuses: ``--help``
and ``docs/cli.md``; ``--presets`` is an alias of ``--laws``)

Three packings, 2D porosity eps = 0.16, 0.18, 0.20, are consolidated in the 2D Jenike cell
(:mod:`micro.scenes.jenike`) under the lid stress sigma_N = 3 kPa and sheared at that lid stress
with the Table 1 laws named by ``--laws`` (default "cohesive_kc8e8" and "hooke", i.e.
Hooke + f0; ``--quick``: "cohesive_kc8e8" only), f0 = 5 nN, mu = 0.5 (``--friction``). Stiffnesses are scaled
to kappa_s = k1 / (sigma L_z) = 1e3 and the drive set by the inertial number I (docs/physics.md
section 7; the scaling record and the dimensionless groups are written). Defaults: 600 discs (cell about
42 d wide, 14 d high), I = 1e-3, 4 d of travel; ``--quick``: 250 discs (27 d x 9 d),
I = 2e-3, 2 d. SI units; the disc thickness L_z is the mean diameter d.

Preparation (the rule of :mod:`micro.scenes.preparation`, moved into the walled cell:
:mod:`micro.scenes.jenike_preparation`). The cell
is filled at the area fraction 0.74, below jamming, with overlaps relaxed to below 1e-3 d, and
consolidated by the lid servo at sigma under a *temporary* law: friction coefficient mu_prep,
adhesion and plasticity off (elastic k1 loading, no contact history), lid approach speed
1e-3 d / t_c. mu_prep is searched on the grid MU_GRID (small mu_prep gives dense, large
mu_prep loose packings) and refined once by linear interpolation between the grid neighbours
that bracket a target it misses by more than POROSITY_TOLERANCE (both in
:mod:`studies.shear_porosity.preparation`); the closest trial is taken. Then the real law is
switched on with a fresh contact history (delta_max = 0, so the first step records the current
overlap: every contact is virgin-loaded by its consolidation force at 3 kPa) and the packing
relaxed at sigma. The temporary law does not depend on the preset (all three share k1 = 1e8 N/m
and k_t = 2/7 k1), so every preset shears the same consolidated packing. Why not fill at the
target: a fill at eps <= 0.18 (area fraction >= 0.82) is jammed in the walled cell and keeps
overlaps of about 5e-3 d, which at kappa_s = 1e3 are contact forces of 6-8 times the 3 kPa
contact force sigma d L_z (median; 28 times at most); the plastic law stores them in delta_max
and its pull-off force (1 + kappa) f0 + kappa k1 delta_max (kappa = 0.8 for kc = 8e8 N/m) grows
with them, so such a packing is preconsolidated at about 20 kPa by its own fill. That was behind
the earlier draft's tau of up to 22 kPa at 3.4 kPa.

States (``--states``). ``absolute`` (the default): the original's interior porosities 0.16,
0.18, 0.20 for every law, one preparation per seed shared by the laws (results.json keys
"0.16", ...). ``psi``: the state parameters psi = eps - eps_cs = -0.02, 0, +0.02 (PSI_STATES)
of each law's own critical-state porosity eps_cs at 3 kPa (measured first, below), so every law
gets its own targets eps_cs + psi and its own preparation (keys "psi-0.02", "psi+0.00",
"psi+0.02"; each entry gives ``psi_target`` and the reached ``psi``). A target looser than the
non-adhesive temporary law reaches (its loosest trial, mu_prep = 1, by more than the
tolerance) is prepared by the adhesive route of :mod:`studies.shear_porosity.preparation`: the
cell filled at 0.55 and split at the consolidated mid-height, the law's own adhesion and
plasticity on during the consolidation, mu_prep on (0, 0.3, 1, 2); then the same switch to the
real law with a fresh history. In this mode every trial is read after that switch (the packing
that is sheared). A state that no trial reaches within the tolerance is run at
the closest trial and reported with the psi it has (``target_met`` false per run). A law whose
critical state is not reached has no psi targets: results.json says so (no states), not a
crash. The kc = 8e8 N/m law's eps_cs (0.39 on 2,000 periodic discs) lies beyond any
consolidation: from the fill at 0.55 with its own cohesion the lid makes 0.286 (600 discs,
mu_prep 0.5 and 1), so its psi states are all dense of critical (``--quick`` shows it).

Seeds (``results.json``): each state (law, target porosity) is run from ``--seeds``
packings (seeds S, S + 1, ...; default 3, quick 1), each prepared by its own mu_prep search
(one task per seed, or per seed and law with ``psi``, on ``--workers`` processes or a
dask.distributed ``--scheduler``);
:mod:`studies.shear_porosity.ensemble` pools them: per law and state the means over the seeds
of porosity_interior, porosity_cell, lid_stress_mean and lid_stress_error (relative to
lid_stress_target), split_sigma_slab and split_sigma_walls, tau_peak (the mean tau over a
fixed early window of the travel), tau_residual (over the last quarter), their peak_ratio and
the volumetric strain at the end, with Student-t intervals over the seeds (``*_ci``), and the
behaviour named from the intervals (the ensemble module's rules). Each law's critical-state
porosity eps_cs at 3 kPa is measured on the periodic cell
(:mod:`studies.shear_porosity.critical`: 2,000 discs, quick 200) and every state's
psi = porosity_interior - eps_cs is reported (negative: denser than critical). The per-run
names below (one seed each) stay in ``shear_porosity.json``.

Porosity: the target is the interior porosity eps_int = 1 - A_solid / A_window of the window
2 d inside the bottom, the lid and both side walls (discs counted by centre along x, their
exact area between the window's lines along y, :func:`homogenize.shear_band.porosity_profile`);
the disc layers at the walls are looser, so the whole-cell porosity
eps_cell = 1 - sum(pi r^2) / (W h) (W the cell width, h the lid height) is larger (by
0.014-0.018 at 600 discs, 0.02-0.03 at 250); both are reported. eps = 0.16 lies below the frictionless random
packing in the periodic cell (about 0.166); in the walled cell frictionless consolidation gives
eps_int = 0.163 (600 discs) and 0.153 (250), so the target is met within the tolerance or the
densest trial is reported.

Shear: the upper ring is driven at v = gamma_dot h_s (``geometry.drive_velocity``) for the
travel ``--travel``, about a tenth of the cell width (a Jenike cell shears by a few per cent of
its bore; a travel of a quarter of the width leaves the lower ring's corner under the upper
ring's rim without normal load, where cohesive discs open voids). Readings
(:func:`micro.scenes.jenike_shear.split_plane_record`): the cell's tau = F_s / (W L_z) and
sigma_lid = F_N / (W L_z) (:func:`micro.scenes.jenike.jenike_measurements`), the stresses on
the split plane tau_split = -sum F_x / (W L_z) and sigma_split = sum F_y / (W L_z) over the
walls that touch discs above it (upper side walls, lid, lower rim; F the force of the discs on a
wall), the same stresses inside the packing from the Love-Weber stress of a slab 1 d thick
across the gap (tau_slab, sigma_slab: :mod:`studies.shear_porosity.slab`; the JSON's
``split_sigma_slab`` and ``split_sigma_walls`` are the means of sigma_slab and sigma_split over
the shear, ``slab_over_lid`` the slab's over the lid's), the bottom's normal stress and the
volumetric strain from the lid height,
eps_v = (h - h_0) / h_0 (dilation positive; W is constant, so this is the exact change of the
cell volume).

Two features of the cell make tau / sigma_lid misleading, hence the split-plane stresses:

* the upper ring's side walls are kinematic in y (in ASTM D6128 the ring floats): the dilating
  packing slides up along the pushing wall. The ring walls are smooth
  (:func:`micro.scenes.jenike.jenike_cell`'s default wall law), so they carry no vertical force;
  with the particles' law on them (as before the wall laws) their friction and adhesion drag
  the packing down and the split plane carried more than the lid stress (kc = 8e8 N/m, 600
  discs, last quarter of the travel: sigma_split 3.8-4.9 kPa against 3.1-3.2 kPa on the lid;
  with the smooth walls, 250 discs: sigma_split = sigma_lid, docs/results.md section 6).
  tau_split / sigma_split is the mobilised friction of the packing itself;
* F_s includes the upper rim, which drags the lower-ring discs under it (below the split
  plane); tau_split leaves it out.

The lid servo has an integral term (the Jenike cell's default,
:func:`micro.scenes.jenike.jenike_cell`), so it does not lag a dilating packing; its relaxation
time is 1 t_c. The mean sigma_lid over the shear is reported against 3 kPa: -1.5 to +0.2 % in
the default run, -0.7 to +0.2 % quick (the proportional servo lagged by k_wall tau v_dil:
+6 to +12 % for kc = 8e8 N/m, +1 to +8 % for Hooke at I = 1e-3, +17 to +24 % at the quick
I = 2e-3).

Behaviour names (stated rules, applied to the mobilised friction tau_split / sigma_split, since
the normal stress on the plane is not constant; the curve is smoothed by a trailing mean over
0.5 d of travel; "end" is the last quarter of the travel):

* stress part: "peak then softening" if the smoothed maximum is >= (1 + PEAK_EXCESS) times the
  mean at the end and lies before the end window; else "hardening" if the end mean is >=
  (1 + HARDENING_EXCESS) times the mean over the second quarter; else "steady flow";
* volume part: "with dilatancy" if mean eps_v(end) > +VOLUME_THRESHOLD, "with compaction" if
  < -VOLUME_THRESHOLD, else "at constant volume".

The shear zone is located from the time-averaged x velocity profile over the last
``WINDOW_DIAMETERS`` of travel (at most half the travel; erf fit, :mod:`homogenize.shear_band`;
the full analysis is :mod:`studies.shear_band`) and drawn on the force network; it counts as
resolved ("band_resolved") if the fitted centre lies inside the cell and h_0.9 is below the
lid height (else the shear was spread over the whole cell in that window and the erf fit only
says so).

Findings (default run; numbers in the JSON and the README). The kc = 8e8 N/m law (granular Bond
number |f_pull| / (sigma d L_z) = 1.1) dilates at every porosity, by 8-14 % of the cell height
over 4 d, still dilating at the end; its critical-state porosity at 3 kPa is 0.392 [0.365,
0.419] (2,000 periodic discs), so every state lies 0.19-0.23 dense of critical and the dilation
is the law's, not the cell's (Hooke + f0: eps_cs = 0.209, psi -0.05 to -0.01, also dilating).
Over three seeds (``results.json``) only Hooke + f0 at 0.16 has a resolved peak (peak ratio
1.53 [1.07, 1.99]); the kc = 8e8 law's peaks are not resolved by three seeds. By the per-run
names of seed 1 the dense packings (eps_int = 0.162, 0.175) peak and soften and the loose one
(0.199) hardens; the original's compaction of the loose packing is not reproduced with this
law. The Hooke law (Bo = 0.19) peaks, dilates by 2-6 % and then flows at nearly constant
volume, at tau_split / sigma_split = 0.39-0.41 (the kc = 8e8 N/m law: 0.96-1.12, cohesion
included; its linearised yield locus from the periodic cell, c = 1.58 kPa and phi_lin = 20.7
deg in :mod:`studies.yield_locus`, gives 0.90 at 3 kPa). The slab across the gap carries the
lid's normal stress to +0.1 to +1.2 %. In cells of 250-600 discs tau fluctuates by +-30 % over
0.5 d and one seed is one sample: re-chunking the last 2 d of a run (bit-level changes) moved
tau at the end by up to 5 %; the names are noise-limited. Calibration (``--friction``): with mu
= 0.1 the Hooke + f0 law's critical porosity at 3 kPa is the original's 0.18 (eps_cs = 0.180);
then 0.16 dilates (+2.2 %), 0.18 shears at constant volume (+0.4 %) and 0.20 compacts (-1.2 %),
each with an interval over three seeds that says so, as the original's Figure 4 does; its peak
and hardening are not resolved by three seeds (docs/results.md section 5). States relative to
the critical state (``--states psi --laws hooke --particles 2000 --travel 15 --seeds 4``, the
preparation before trials were read after the switch): the dense state (psi = -0.020) peaks at
1.26 [1.17, 1.36] times its residual and dilates by +1.5 [0.9, 2.1] %; the near-critical one
(psi = -0.008) has no resolved peak and dilates by +0.5 %; the loose one was not reached by
that preparation (docs/results.md section 5).

Writes ``results.json`` (per law and state, above), ``shear_porosity_tau.png`` (tau,
mobilised friction, normal stresses; first seed), ``shear_porosity_volume.png``,
``shear_porosity_network.png`` (the sheared packings of the first law and seed with their
contact-force networks and shear zones), ``shear_porosity_seeds.png`` (tau and eps_v against
the travel per state, the seeds' mean and range), ``shear_porosity.h5`` (shear records, groups
``<law>/eps_<target>/seed_<seed>``), ``shear_porosity.json`` (every run, scaling,
dimensionless groups, preparation trials) and the first seed's sheared packings as VTK
(``shear_porosity_<law>_eps<target>_*.vtu``); the last printed line is a JSON headline.
"""

from __future__ import annotations

import dataclasses
import time

from micro.cli import integer, real
from micro.contact.presets import TABLE1
from micro.dem.vtk import export
from studies.runner import (add_run_options, executor_for, headline, output_folder,
                            parser, write_json)
from micro.scenes.jenike_preparation import FILL_AREA_FRACTION, MIN_PARTICLES
from studies.shear_porosity.analysis import (BEHAVIOURS, HARDENING_EXCESS, PEAK_EXCESS,
                                             SMOOTHING, VOLUME_THRESHOLD, WALL_MARGIN)
from studies.shear_porosity.critical import (CRITICAL_PARTICLES, CRITICAL_PARTICLES_QUICK,
                                             critical_summary, law_critical_porosity)
from studies.shear_porosity.ensemble import (CONFIDENCE, PEAK_RESOLVED, PEAK_WINDOW,
                                             RESIDUAL_START, state_entry)
from studies.shear_porosity.figures import plot_network, plot_seed_bands, plot_stress, plot_volume
from studies.shear_porosity.preparation import (ADHESIVE_FILL, ADHESIVE_MU_GRID, KAPPA_S, MU,
                                                MU_GRID, POROSITY_TOLERANCE, PSI_STATES, SIGMA,
                                                TARGETS, prepare)
from studies.shear_porosity.report import markdown, state_name, write_records
from studies.shear_porosity.runs import run

MAX_INERTIAL = 1e-2               # the largest inertial number of the options (quasi-static)


def add_cell_options(arguments, *, particles: str, travel: str) -> None:
    """The options of the Jenike-cell studies (this one and :mod:`studies.shear_band`):
    ``--particles``, ``--travel``, ``--inertial`` and ``--seed``; ``particles`` and ``travel``
    say their defaults (e.g. ``"600; quick 250"``)."""
    arguments.add_argument("--particles", type=integer(MIN_PARTICLES, 20000), default=None,
                           help=f"discs in the cell, >= {MIN_PARTICLES} (each ring at least 3 d "
                                f"high) (default: {particles})")
    arguments.add_argument("--travel", type=real(0, 100, low_open=True, unit="d"), default=None,
                           help="shear displacement of the ring in mean diameters d [-] "
                                f"(default: {travel})")
    arguments.add_argument("--inertial", type=real(0, MAX_INERTIAL, low_open=True),
                           default=None,
                           help="inertial number I [-] of the shear, quasi-static "
                                f"(<= {MAX_INERTIAL:g}) (default: 1e-3; quick 2e-3)")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="packing seed")


def seed_runs(seed: int, states: dict, particles: int, inertial: float, travel: float,
              friction: float, kind: str) -> tuple[list[dict], dict]:
    """The runs of one packing seed for the laws and states ``states`` ({law: law_states}):
    the preparation (one for every law with ``kind`` "absolute", each law's own with "psi"),
    then each state's run. Returns (runs, {"seed" or "seed/law": trials}); one task of the
    study's executor."""
    if kind == "absolute":
        trials, chosen = prepare(particles, seed, inertial)
        preparations = {str(seed): trials}
        chosen = {preset: chosen for preset in states}
    else:
        chosen, preparations = {}, {}
        for preset, targets in states.items():
            trials, chosen[preset] = prepare(particles, seed, inertial,
                                             [t for _, t, _ in targets], preset=preset,
                                             mu=friction)
            preparations[f"{seed}/{preset}"] = trials
    runs = []
    for preset, targets in states.items():
        for index, (key, target, _) in enumerate(targets):
            trial, arrays = chosen[preset][target]
            r = run(preset, target, trial, arrays, particles=particles, seed=seed,
                    inertial=inertial, travel=travel, mu=friction)
            r.update(state=key, state_index=index)
            runs.append(r)
            print(f"{preset} {key} (eps {target:.3f}) seed {seed}: eps_int "
                  f"{r['consolidated']['interior_porosity']:.3f}, sigma_lid "
                  f"{r['sigma_lid_mean']:.0f} Pa, sigma_split {r['end']['sigma_split']:.0f} "
                  f"Pa (slab {r['end']['sigma_slab']:.0f}), tau end {r['end']['tau']:.0f} "
                  f"Pa, eps_v end {100 * r['measures']['volumetric_strain_end']:+.1f} %: "
                  f"{r['behaviour']} ({r['seconds']:.0f} s)", flush=True)
    return runs, preparations


def law_states(kind: str, critical) -> list[tuple[str, float, float | None]]:
    """The states (results.json key, target interior porosity, target psi or None) of one law:
    the original's porosities TARGETS ("absolute") or eps_cs + psi for psi in PSI_STATES ("psi";
    none when the law reached no critical state: eps_cs is then unknown, a result the JSON
    reports)."""
    if kind == "absolute":
        return [(f"{target:.2f}", target, None) for target in TARGETS]
    if not critical.reached:
        return []
    return [(f"psi{psi:+.2f}", round(critical.porosity + psi, 4), psi) for psi in PSI_STATES]


def main(argv=None):
    arguments = parser("python -m studies.shear_porosity", __doc__.splitlines()[0],
                       "results/shear_porosity")
    add_cell_options(arguments, particles="600; quick 250", travel="4; quick 2")
    arguments.add_argument("--laws", "--presets", dest="presets", nargs="+",
                           choices=sorted(TABLE1), default=None, metavar="LAW",
                           help="one to three different Table 1 laws, of "
                                f"{', '.join(sorted(TABLE1))} (default: cohesive_kc8e8 hooke; "
                                "quick cohesive_kc8e8)")
    arguments.add_argument("--friction", type=real(0, 2), default=MU,
                           help="contact friction coefficient mu_s = mu_d of the laws, in "
                                f"[0, 2] (default: Table 1's {MU:g}; the calibration option: "
                                "the mu whose critical-state porosity is the original's)")
    arguments.add_argument("--states", choices=("absolute", "psi"), default="absolute",
                           help="the packings: the original's interior porosities "
                                f"{', '.join(f'{t:g}' for t in TARGETS)} (absolute, the "
                                "default) or the state parameters psi = eps - eps_cs "
                                f"{', '.join(f'{p:+g}' for p in PSI_STATES)} of each law's "
                                "critical state (psi)")
    arguments.add_argument("--seeds", type=integer(1, 20), default=None,
                           help="packing seeds per state, --seed, --seed + 1, ... (default 3; "
                                "quick 1)")
    add_run_options(arguments)
    options = arguments.parse_args(argv)
    if options.presets is not None and (len(set(options.presets)) != len(options.presets)
                                        or len(options.presets) > 3):
        arguments.error(f"argument --laws: {' '.join(options.presets)} is not allowed: "
                        "must be one to three different Table 1 names")
    quick = options.quick
    particles = options.particles if options.particles is not None else (250 if quick else 600)
    travel = options.travel if options.travel is not None else (2.0 if quick else 4.0)
    inertial = options.inertial if options.inertial is not None else (2e-3 if quick else 1e-3)
    presets = tuple(options.presets or (["cohesive_kc8e8"] if quick
                                        else ["cohesive_kc8e8", "hooke"]))
    seeds = list(range(options.seed, options.seed + (options.seeds or (1 if quick else 3))))
    start = time.perf_counter()
    critical_particles = CRITICAL_PARTICLES_QUICK if quick else CRITICAL_PARTICLES
    with executor_for(options.scheduler, options.workers) as executor:
        futures = {preset: executor.submit(law_critical_porosity, preset, critical_particles,
                                           options.seed, options.friction)
                   for preset in presets}
        critical = {preset: future.result() for preset, future in futures.items()}
        for preset, c in critical.items():
            print(f"{preset}: critical-state porosity {c.porosity:.4f} +- "
                  f"{c.porosity_error:.4f} ({critical_particles} discs, detected at strain "
                  f"{c.detected_strain:.2f}"
                  f"{'' if c.reached else ': not reached, ' + c.detection.reason})", flush=True)
        critical_seconds = time.perf_counter() - start
        states = {preset: law_states(options.states, critical[preset]) for preset in presets}
        # one task per seed (absolute: one preparation for every law) or per seed and law (psi:
        # each law's own targets)
        groups = ([tuple(presets)] if options.states == "absolute"
                  else [(preset,) for preset in presets if states[preset]])
        futures = [executor.submit(seed_runs, seed, {p: states[p] for p in group}, particles,
                                   inertial, travel, options.friction, options.states)
                   for seed in seeds for group in groups]
        results, preparations = [], {}
        for future in futures:
            runs, trials = future.result()
            results += runs
            preparations.update(trials)
    laws = {preset: {
        "critical_state": critical_summary(critical[preset], critical_particles),
        "states": {key: {"state": key, "psi_target": psi, **state_entry(
            [r for r in results if r["preset"] == preset and r["state"] == key],
            target, SIGMA, critical[preset])} for key, target, psi in states[preset]}}
        for preset in presets}
    out = output_folder(options.out)   # only now: nothing is written if a run fails
    common = {"particles": particles, "travel_diameters": travel, "inertial_number": inertial,
              "sigma_N": SIGMA, "kappa_s": KAPPA_S, "presets": list(presets), "quick": quick,
              "seeds": seeds, "friction": options.friction, "state_definition": options.states}
    rules = {"peak_window_diameters": list(PEAK_WINDOW),
             "residual_start_fraction_of_travel": RESIDUAL_START,
             "peak_resolved": PEAK_RESOLVED, "volume_threshold": VOLUME_THRESHOLD,
             "confidence": CONFIDENCE, "interval": "Student t over the seeds, n - 1 dof",
             "psi": "porosity_interior - eps_cs (periodic cell, bulk)"}
    if not results:                    # a physical outcome: no eps_cs, so no psi targets
        note = (f"no state sheared: no law reached a critical state ({', '.join(presets)}), "
                "so no psi state has a target")
        write_json(out / "results.json", {**common, "laws": laws, "rules": rules,
                                          "note": note,
                                          "wall_seconds": time.perf_counter() - start})
        print(f"{note}; wrote {out}/results.json")
        headline({preset: {"eps_cs_reached": False} for preset in presets})
        return []
    first = [r for r in results if r["seed"] == seeds[0]]
    plot_stress(first, presets, out / "shear_porosity_tau.png")
    plot_volume(first, presets, out / "shear_porosity_volume.png")
    plot_network([r for r in first if r["preset"] == first[0]["preset"]],
                 out / "shear_porosity_network.png")
    plot_seed_bands(results, presets, out / "shear_porosity_seeds.png")
    write_records(results, out / "shear_porosity.h5")
    vtk = {}
    for r in first:
        stem = f"shear_porosity_{r['preset']}_{state_name(r).replace('eps_', 'eps')}"
        vtk[stem] = export(r["_engine"], out, stem=stem)
    table = markdown(results)
    elapsed = time.perf_counter() - start
    rows = [{k: v for k, v in r.items() if not k.startswith("_")} for r in results]
    write_json(out / "results.json", {**common, "laws": laws, "rules": rules,
                                      "wall_seconds": elapsed})
    write_json(out / "shear_porosity.json", {
        **common, "rows": rows, "markdown": table, "seed": options.seed,
        "preparation": {"fill_area_fraction": FILL_AREA_FRACTION, "mu_grid": list(MU_GRID),
                        "tolerance": POROSITY_TOLERANCE, "wall_margin_diameters": WALL_MARGIN,
                        "adhesive_fill_area_fraction": ADHESIVE_FILL,
                        "adhesive_mu_grid": list(ADHESIVE_MU_GRID),
                        "trials": {key: [dataclasses.asdict(t) for t in trials]
                                   for key, trials in preparations.items()}},
        "rules": {"curve": "tau_split / sigma_split", "smoothing_diameters": SMOOTHING,
                  "peak_excess": PEAK_EXCESS, "hardening_excess": HARDENING_EXCESS,
                  "volume_threshold": VOLUME_THRESHOLD, "behaviours": list(BEHAVIOURS)},
        "vtk": vtk, "thickness_convention": "L_z = mean diameter", "wall_seconds": elapsed,
        "critical_seconds": critical_seconds, "cpu_seconds": time.process_time()})
    print(table)
    print(f"wall time {elapsed:.1f} s (critical states {critical_seconds:.1f} s; CPU "
          f"{time.process_time():.1f} s); wrote {out}/results.json, shear_porosity_tau.png, "
          "_volume.png, _network.png, _seeds.png, .h5, .json, .vtu")
    headline({f"{preset}@{key}": {
        "psi": entry["psi"], "peak_ratio": entry["peak_ratio"],
        "volumetric_strain": entry["volumetric_strain"], "behaviour": entry["behaviour"]}
        for preset, law in laws.items() for key, entry in law["states"].items()})
    return rows
