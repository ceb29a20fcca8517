"""The independent DEM runs of the pipeline, as module-level functions of plain specs.

A spec (JSON-serialisable dict) holds everything a run depends on, so that
:class:`studies.run_store.RunStore` can key it and any executor's worker can run it:

* ``preshear_run(spec)``: a periodic Lees-Edwards cell (:mod:`micro.scenes.periodic_shear`) of
  the fitted law (k1, k2 from the AFM fit's assumption, kc and f0 of one parameter set,
  Coulomb friction mu with k_t = 2/7 k1, restitution e) presheared at sigma_pre to steady state
  (:func:`micro.scenes.yield_test.presheared`); returns the checkpoint, the shear record, the
  steady-state detection, sigma_pre, the scaling record and the dimensionless groups.
* ``point_run(spec, checkpoint)``: one shear point from that checkpoint at sigma_sh
  (:func:`micro.scenes.yield_test.shear_point`).

A physical outcome that ends a run early - the DEM diverged, or the preshear reached no steady
state within ``max_strain`` - is a result, not an error: the run returns ``{"failed": why}``
(stored like any result, so a resumed pipeline reports the same), and the pipeline reports it.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from micro.contact import LudingParameters
from micro.contact.presets import with_friction
from micro.dem.engine import Engine, SimulationDiverged
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.scenes.periodic_shear import periodic_shear_cell
from micro.scenes.yield_test import presheared, shear_point
from micro.validation import ParameterError


def model_of(spec: dict):
    law = LudingParameters(k1=spec["k1"], k2=spec["k2"], kc=spec["kc"], f0=spec["f0"],
                           phi_f=spec.get("phi_f"), restitution=spec["restitution"])
    return with_friction(law, mu=spec["mu"])


def cell_of(spec: dict):
    return periodic_shear_cell(model_of(spec), sigma=spec["sigma_pre"],
                               particles=spec["particles"], seed=spec["seed"],
                               kappa_s=spec["kappa_s"], inertial=spec["inertial"])


def warm_up(spec: dict) -> None:
    """Compile (or load from the numba cache) the kernel of ``spec``'s scene in this process,
    so that parallel workers load it from the cache instead of compiling it each."""
    Engine(cell_of(spec).scene).advance(1)


def preshear_run(spec: dict) -> dict:
    cell = cell_of(spec)
    try:
        pre = presheared(cell, max_strain=spec["max_strain"])
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged during the preshear: {error}"}
    except ParameterError as error:     # no steady state within max_strain (a physical outcome)
        if error.name != "max_strain":
            raise
        return {"failed": f"no steady state: {error}"}
    scene = Scene.from_json(pre.scene_json)
    probe = Engine(scene, state=State.from_arrays(scene, pre.arrays))
    probe.advance(1, observe=True)
    groups = probe.dimensionless_groups(stress=pre.sigma_pre)
    return {"scene_json": pre.scene_json, "arrays": pre.arrays,
            "record": {k: np.asarray(v) for k, v in pre.record.items()},
            "steady": asdict(pre.steady), "sigma_pre": pre.sigma_pre, "seconds": pre.seconds,
            "scaling": cell.scaling.to_dict(),
            "dimensionless_groups": {k: float(v) for k, v in groups.items()}}


def point_run(spec: dict, checkpoint: dict) -> dict:
    try:
        point = shear_point(checkpoint["scene_json"], checkpoint["arrays"], spec["sigma"],
                            spec["failure_strain"], spec["samples"], spec["smoothing"],
                            spec["drop"])
    except SimulationDiverged as error:
        return {"failed": f"the DEM diverged at sigma_sh = {spec['sigma']:.0f} Pa: {error}",
                "target_sigma": float(spec["sigma"])}
    return asdict(point)
