"""Study: the continuum model, fitted on the periodic shear test, predicts DEM biaxial boxes
and DEM Jenike cells.

The Mohr-Coulomb continuum, its parameters measured on the periodic shear cell, forecasts
biaxial boxes and Jenike cells it never saw (docs/cross_scale.md).

``python -m studies.cross_scale [--quick] [--law kc2e8] [--particles N] [--box-particles N]
[--preparations P] [--snapshots K] [--boxes B] [--jenike-cells J] [--jenike-particles N]
[--jenike-preshear D] [--seed S] [--max-strain E] [--perturb-cohesion F]
[--protocol {yield_locus,earlier}] [--fem-ny N] [--workers N] [--scheduler ADDRESS] [--fresh]
--out DIR``

1. The replicated shear test of one Table 1 law on the periodic cell at sigma_pre = 3 kPa (the
   runs of :mod:`studies.yield_locus`, its protocol by default): the points, and the
   dilatancy angle of every curve over the failure window.
2. The continuum parameters (:mod:`studies.cross_scale.analysis`): c and phi by Davis'
   reading of the locus with the measured psi, bootstrap intervals; E and nu from the biaxial
   boxes' small-strain probes.
3. B DEM biaxial boxes (seeds S, S + 1, ...) per confining stress sigma_3 = 0, 0.2, 0.5 and 1.0
   sigma_pre (:mod:`studies.cross_scale.runs`), filled at the periodic cell's critical-state
   area fraction and consolidated at sigma_pre: the peak sigma_1 with its interval.
4. The FEM biaxial (:func:`macro.biaxial.run_biaxial`, the DEM boxes' platens) at each
   sigma_3 with the parameters: the predicted peak with its interval; a prediction holds or not
   by the rule of :mod:`studies.cross_scale.analysis`.
5. J DEM Jenike cells (:mod:`studies.cross_scale.jenike`): preshear at sigma_pre, then from
   the end state the periodic test's steps at 0.4 and 0.8 sigma_pre; the FEM split box of the
   same width, height and wall conditions predicts the shear stress at failure and the lid's
   rise rate (the dilatancy), each with its interval.

``--perturb-cohesion F`` multiplies the fitted c by F (every draw too): the check must fail at
F = 1.5, or it could not detect a biased cohesion. Every DEM run is stored in ``OUT/runs``
(resumable). Writes ``results.json`` (``parameters``, ``predictions``, ``passed``, the DEM
measurements, settings, dimensionless groups), ``predictions.png``, ``curves.png``,
``jenike.png`` and ``fem_biaxial_<sigma_3>.vtu`` (the FEM fields at each sigma_3). A locus the continuum cannot
carry (rejected, or c < 0) is a result: no predictions, ``passed`` false and why.
"""

from __future__ import annotations

import argparse
import time

from micro.cli import integer, real
from micro.contact.presets import DEFAULT_F0, TABLE1
from studies.cross_scale.check import (CheckSettings, dem_runs, evaluate_check, jenike_runs,
                                       summary_lines)
from studies.pipeline.runs import QUICK_CRITICAL, REPLICATED_SETTINGS
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder, parser,
                            write_json)
from studies.yield_locus import LAWS, PROTOCOL, SIGMA_PRE

BOX_INERTIAL = 1e-3
#: the default mode's most preshear strain: at the shared default of 4, two of four 2,000-disc
#: packings of kc = 2e8 were still drifting (docs/cross_scale.md section 5)
MAX_STRAIN = 8.0
#: the files a run writes into ``--out`` (deleted first; ``runs/`` is kept)
OWNED = ("results.json", "predictions.png", "curves.png", "fem_biaxial_*.vtu", "jenike.png")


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
                           help="periodic packings (default and quick 4: the t interval over "
                                "P - 1 = 3 degrees of freedom; 2 packings give t = 12.7 and a "
                                "check that cannot fail)")
    arguments.add_argument("--snapshots", type=integer(1, 32), default=None,
                           help="snapshots per periodic packing (default 4; quick 2)")
    arguments.add_argument("--boxes", type=integer(2, 64), default=None,
                           help="biaxial boxes (seeds) per confining stress (default and quick 4)")
    arguments.add_argument("--seed", type=integer(0), default=1, help="the first seed")
    arguments.add_argument("--max-strain", type=real(0.5, 50), default=None,
                           help="most preshear strain for a periodic packing to reach a "
                                f"critical state (default {MAX_STRAIN:g}; quick "
                                f"{REPLICATED_SETTINGS['max_strain']:g})")
    arguments.add_argument("--perturb-cohesion", type=real(0, 100, low_open=True), default=1.0,
                           help="multiply the fitted cohesion by F (default 1: none)")
    arguments.add_argument("--platens", choices=("rough", "smooth"), default="rough",
                           help="the DEM boxes' and the FEM specimen's platens: rough (the "
                                "particles' law; FEM no slip) or smooth (frictionless, "
                                "non-adhesive; FEM free slip) (default: %(default)s)")
    arguments.add_argument("--box-inertial", type=real(0, 1, low_open=True, high_open=True),
                           default=BOX_INERTIAL,
                           help="inertial number of the boxes' compression (default: "
                                "%(default)g)")
    arguments.add_argument("--box-fill", type=real(0.3, 0.9), default=None,
                           help="area fraction of the boxes' fill (default: the periodic "
                                "cell's measured critical-state area fraction)")
    arguments.add_argument("--box-consolidation", choices=("sigma_1", "sigma_pre"),
                           default="sigma_1",
                           help="the boxes' isotropic consolidation stress: the shear test's "
                                "steady-state major principal stress sigma_1 (as a uniaxial "
                                "tester consolidates for sigma_c) or its sigma_pre (default: "
                                "%(default)s)")
    arguments.add_argument("--jenike-cells", type=integer(0, 64), default=None,
                           help="DEM Jenike cells (seeds) whose shear stress and lid rise at "
                                "0.4 and 0.8 sigma_pre the FEM split box predicts; 0: none, "
                                "else >= 2 (default 4; quick 2)")
    arguments.add_argument("--jenike-particles", type=integer(91, 20000), default=None,
                           help="discs of a Jenike cell, >= 91 (default 1000; quick 120)")
    arguments.add_argument("--jenike-preshear", type=real(0, 200, low_open=True), default=None,
                           help="ring travel of a Jenike cell's preshear at sigma_pre in mean "
                                "diameters, in (0, 200] (default 15; quick 4)")
    arguments.add_argument("--protocol", choices=("yield_locus", "earlier"),
                           default="yield_locus",
                           help="the steps of the periodic test's curves: those of "
                                "studies.yield_locus (unload at 0.1 x the shear rate, rest "
                                "10 t_c, window 0.15-0.3, tau_pre from the continued preshear) "
                                "or the earlier ones the pipeline uses (unload at the shear "
                                "rate, rest 100 t_c, window 0.03-0.12) (default: %(default)s)")
    arguments.add_argument("--fem-ny", type=integer(2, 64), default=None,
                           help="FEM elements over the specimen height, even (default 8; quick 4)")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(argv)
    if options.fem_ny is not None and options.fem_ny % 2:
        arguments.error(f"argument --fem-ny: {options.fem_ny} is not allowed: must be even")
    if options.jenike_cells == 1:
        arguments.error("argument --jenike-cells: 1 is not allowed: must be 0 or >= 2 (an "
                        "interval needs two cells)")
    return options


def protocol_settings(name: str) -> dict:
    """The :class:`CheckSettings` fields of ``--protocol`` ``name``: {} for "earlier" (the
    pipeline's steps, :data:`studies.pipeline.runs.CURVE_SETTINGS`), else the curve steps,
    failure window and references of :data:`studies.yield_locus.PROTOCOL`."""
    if name == "earlier":
        return {}
    return {"curve": {key: PROTOCOL[key] for key in ("failure_strain", "relax_contacts",
                                                     "unload_speed")},
            "failure_window": tuple(PROTOCOL["failure_window"]),
            "references": PROTOCOL["tau_pre"] == "continuation"}


def critical_settings(options) -> dict:
    """The critical-state test's settings of ``options``: the quick mode's shorter test, the
    default mode's :data:`MAX_STRAIN`, ``--max-strain`` over both."""
    critical = dict(QUICK_CRITICAL) if options.quick else {"max_strain": MAX_STRAIN}
    if options.max_strain is not None:
        critical["max_strain"] = options.max_strain
    return critical


def main(argv=None):
    options = options_of(argv)
    start = time.perf_counter()
    settings = CheckSettings(
        particles=options.particles or by_mode(options, 2000, 100),
        box_particles=options.box_particles or by_mode(options, 1000, 100),
        preparations=options.preparations or 4, snapshots=options.snapshots or
        by_mode(options, 4, 2), boxes=options.boxes or 4,
        fem_ny=options.fem_ny or by_mode(options, 8, 4), box_inertial=options.box_inertial,
        platens=options.platens, box_fill=options.box_fill,
        box_consolidation=options.box_consolidation, seed=options.seed,
        sigma_pre=SIGMA_PRE, critical=critical_settings(options),
        jenike_cells=by_mode(options, 4, 2) if options.jenike_cells is None
        else options.jenike_cells,
        jenike_particles=options.jenike_particles or by_mode(options, 1000, 120),
        jenike_preshear_travel=options.jenike_preshear or by_mode(options, 15.0, 4.0),
        **protocol_settings(options.protocol))
    law = {**TABLE1[LAWS[options.law]], "f0": DEFAULT_F0, "mu": 0.5, "restitution": 0.5}
    with Runner.from_options(options, store=options.out / "runs",
                             progress="DEM runs") as runner:
        runs, boxes = dem_runs(runner, law, settings)
        jenike = jenike_runs(runner, law, settings)
    out = output_folder(options.out, OWNED)
    payload = evaluate_check(runs, boxes, settings, out, perturb=options.perturb_cohesion,
                             jenike=jenike)
    payload["settings"].update(law=options.law, quick=options.quick, protocol=options.protocol)
    payload["wall_seconds"] = time.perf_counter() - start
    payload["runs"] = {"computed": runner.computed, "reused": runner.reused}
    write_json(out / "results.json", payload)
    for line in summary_lines(payload):
        print(line)
    print(f"wall time {payload['wall_seconds']:.1f} s; wrote {out}/results.json")
    headline({"passed": payload["passed"], "why_not": payload["why_not"],
              "c": payload["parameters"] and payload["parameters"]["c"],
              "phi": payload["parameters"] and payload["parameters"]["phi"]})
    return payload
