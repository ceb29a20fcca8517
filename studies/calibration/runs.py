"""The DEM evaluations of :mod:`studies.calibration`: one yield locus per parameter set
(f0, mu) by the replicated shear test of :mod:`studies.yield_locus` (P packings presheared to a
critical state, K snapshots each, the shear points, the control and the continued preshear by
the yield-locus protocol; the runs of :mod:`studies.pipeline.runs` through a
:class:`studies.runner.Runner`, stored and reused), returned as plain data with the packings'
measured consolidation force and |f_min| at it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from micro.contact import LudingParameters
from studies.calibration.analysis import packing_line
from studies.calibration.physics import K1, K2, SIGMA_PRE, f_min_of
from studies.pipeline.runs import (QUICK_CRITICAL, critical_preshear_spec, evaluate_replicated,
                                   replicated_runs)
from studies.runner import Runner, package_version
from studies.yield_locus import FRACTIONS, PROTOCOL, protocol_arguments


@dataclass(frozen=True)
class Mode:
    """The replicated test of every evaluation of one mode: discs per cell, packings and
    snapshots per packing, inertial number, stiffness number, critical-state test settings
    (:data:`studies.pipeline.runs.REPLICATED_SETTINGS` overrides) and the budget in loci."""

    name: str
    particles: int
    preparations: int
    snapshots: int
    inertial: float
    kappa_s: float
    budget: int
    critical: dict = field(default_factory=dict)


#: default: the pipeline's 400-disc packings of two snapshots (I = 1e-2, kappa_s = 1e3) with
#: the yield-locus study's preshear budget of 8 strain, eight packings (four, the pipeline's,
#: left the TiO2 start locus' cohesion at +-65 %, three of them critical; eight at +-22 %,
#: docs/results.md section 9); quick: the pipeline's quick test (three 64-disc packings of
#: one snapshot, the shorter critical-state test), a chain check
MODES = {"default": Mode("default", 400, 8, 2, 1e-2, 1e3, 8, {"max_strain": 8.0}),
         "quick": Mode("quick", 64, 3, 1, 1e-2, 1e3, 4, dict(QUICK_CRITICAL))}


def evaluation_spec(f0: float, mu: float, *, kc: float, mode: Mode, seed: int,
                    particles: int | None = None, preparations: int | None = None,
                    kappa_s: float | None = None) -> dict:
    """Every input of one evaluation (recorded with its row; its runs are keyed by them);
    ``particles``, ``preparations``, ``kappa_s`` override the mode's."""
    return {"k1": K1, "k2": K2, "kc": float(kc), "f0": float(f0), "mu": float(mu),
            "restitution": 0.5, "particles": particles or mode.particles,
            "preparations": preparations or mode.preparations, "snapshots": mode.snapshots,
            "seed": int(seed), "inertial": mode.inertial,
            "kappa_s": float(kappa_s or mode.kappa_s), "sigma_pre": SIGMA_PRE,
            "fractions": list(FRACTIONS), "critical": dict(mode.critical),
            "protocol": {key: list(value) if isinstance(value, tuple) else value
                         for key, value in PROTOCOL.items()},
            "version": package_version()}


def preparation_specs(spec: dict) -> list:
    """The ``critical_preshear`` specs of the evaluation's packings (seeds seed, seed + 1,
    ...: the same packings for every evaluation, common random numbers)."""
    law = {key: spec[key] for key in ("k1", "k2", "kc", "f0", "mu", "restitution")}
    return [critical_preshear_spec(**law, particles=spec["particles"], seed=spec["seed"] + k,
                                   inertial=spec["inertial"], kappa_s=spec["kappa_s"],
                                   sigma_pre=spec["sigma_pre"], snapshots=spec["snapshots"],
                                   **spec["critical"])
            for k in range(spec["preparations"])]


def run_evaluation(spec: dict, runner: Runner) -> dict:
    """One yield locus of ``spec`` (its replicated test through ``runner``: stored runs
    reused), as plain data; a test without a packing in a critical state or with a diverged
    run is returned with its error. The seconds are those of the runs in their workers,
    summed."""
    [runs] = replicated_runs(runner, [preparation_specs(spec)], spec["fractions"],
                             **protocol_arguments(spec["protocol"]))
    if runs.test is None:
        return {"error": runs.failed, "wall_seconds": runs.seconds}
    test = runs.test
    packing = runs.packing()
    force = packing["mean_consolidation_force"]
    sigma = np.array([p.sigma for p in test.points])
    packing_tau = np.array([p.values.mean(axis=1) for p in test.points]).T
    locus, why = evaluate_replicated(test)
    return {"error": "", "preshear": [test.sigma_pre, test.tau_pre],
            "tau_pre_interval": list(test.tau_pre_interval),
            "steady_strain": float(np.mean([c.strain for c in test.critical])),
            "packings": int(packing_tau.shape[0]),
            "failed_preparations": [p["failed"] for p in runs.preparations if "failed" in p],
            "sigma": sigma, "tau": np.array([p.tau for p in test.points]),
            "packing_tau": packing_tau,
            "line": packing_line(sigma, packing_tau),
            "control": {"sigma": test.control.sigma, "tau": test.control.tau,
                        "tau_interval": list(test.control.tau_interval)},
            "flags": list(test.flags),
            "locus": locus.to_dict() if locus else None, "locus_note": why,
            "area_fraction": packing["area_fraction"], "coordination": packing["coordination"],
            "contact_force": force, "mean_normal_force": packing["mean_normal_force"],
            "kappa": LudingParameters(k1=spec["k1"], k2=spec["k2"], kc=spec["kc"],
                                      f0=spec["f0"], restitution=spec["restitution"]).kappa,
            "f_min": f_min_of(spec["f0"], spec["kc"], force),
            "wall_seconds": runs.seconds, "scaling": runs.good[0]["scaling"],
            "dimensionless_groups": runs.good[0]["dimensionless_groups"]}
