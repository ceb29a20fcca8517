"""The DEM evaluations of :mod:`studies.calibration`: one yield locus per parameter set
(f0, mu) on the periodic shear cell, its preshear and then its shear points through a
:class:`studies.runner.Runner` (the runs of :mod:`studies.pipeline.runs`, stored and reused),
returned as plain data with the packing's typical contact force and |f_min|.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from micro.contact import LudingParameters
from studies.calibration.physics import K1, K2, SIGMA_PRE, f_min_of, typical_contact_force
from studies.pipeline.runs import cell_of, preshear_spec, yield_runs
from studies.runner import Runner, package_version

FRACTIONS = (0.2, 0.4, 0.6, 0.8)                  # shear points, x sigma_pre


@dataclass(frozen=True)
class Mode:
    name: str
    particles: int
    inertial: float
    failure_strain: float
    budget: int


MODES = {"default": Mode("default", 200, 1e-3, 0.3, 8),
         "quick": Mode("quick", 100, 1e-2, 0.2, 4)}


def evaluation_spec(f0: float, mu: float, *, kc: float, mode: Mode, seed: int) -> dict:
    """Every input of one evaluation (recorded with its row; its runs are keyed by them)."""
    return {"k1": K1, "k2": K2, "kc": float(kc), "f0": float(f0), "mu": float(mu),
            "restitution": 0.5, "particles": mode.particles, "seed": int(seed),
            "inertial": mode.inertial, "kappa_s": 1e3, "sigma_pre": SIGMA_PRE,
            "fractions": list(FRACTIONS), "failure_strain": mode.failure_strain,
            "max_strain": 2.0, "samples": 150, "smoothing": 0.03, "drop": 0.03,
            "version": package_version()}


def _preshear_of(spec: dict):
    return preshear_spec(k1=spec["k1"], k2=spec["k2"], kc=spec["kc"], f0=spec["f0"],
                         mu=spec["mu"], restitution=spec["restitution"],
                         particles=spec["particles"], seed=spec["seed"],
                         inertial=spec["inertial"], kappa_s=spec["kappa_s"],
                         sigma_pre=spec["sigma_pre"], max_strain=spec["max_strain"])


def run_evaluation(spec: dict, runner: Runner) -> dict:
    """One yield locus of ``spec`` (its preshear, then its shear points, through ``runner``:
    stored runs reused), as plain data; a preshear without steady state or a diverged run is
    returned with its error. The seconds are those of the runs in their workers (the points
    summed)."""
    pre_spec = _preshear_of(spec)
    [test] = yield_runs(runner, [pre_spec], spec["fractions"], spec["failure_strain"],
                        samples=spec["samples"], smoothing=spec["smoothing"], drop=spec["drop"])
    seconds = test.preshear_seconds + test.points_seconds
    failed = next((run["failed"] for run in (test.pre, *test.points) if "failed" in run), None)
    if failed is not None:
        return {"error": failed, "wall_seconds": seconds}
    record = test.record
    late = record["strain"] >= 0.5 * record["strain"][-1]
    coordination = float(record["coordination"][late].mean())
    cell = cell_of(pre_spec.params)
    packing = cell.scene.particles
    area_fraction = float(np.pi * np.sum(packing.radius**2)) / (
        float(cell.scene.box.length[0]) * float(record["height"][-1]))
    force = typical_contact_force(area_fraction, coordination, packing.mean_diameter,
                                  packing.thickness, spec["sigma_pre"])
    points = test.points
    return {"error": "", "preshear": list(test.preshear), "steady_strain": test.steady_strain,
            "sigma": np.array([p["sigma"] for p in points]),
            "tau": np.array([p["tau"] for p in points]),
            "target_sigma": np.array([p["target_sigma"] for p in points]),
            "failure_strain_at": np.array([p["strain"] for p in points]),
            "kind": [p["kind"] for p in points], "area_fraction": area_fraction,
            "coordination": coordination, "contact_force": force,
            "kappa": LudingParameters(k1=spec["k1"], k2=spec["k2"], kc=spec["kc"], f0=spec["f0"],
                                      restitution=spec["restitution"]).kappa,
            "f_min": f_min_of(spec["f0"], spec["kc"], force),
            "preshear_seconds": test.preshear_seconds, "points_seconds": test.points_seconds,
            "wall_seconds": seconds, "scaling": test.pre["scaling"]}
