"""One run of :mod:`studies.shear_porosity`: a prepared packing under a preset's law, relaxed
and sheared (the split-plane record and the motion window of
:mod:`micro.scenes.jenike_shear`), with the erf fit of the window's velocity profile (the shear
zone, :func:`studies.shear_porosity.analysis.fit_band`), the containment check, its end means
and behaviour. :mod:`studies.shear_band` shears with the same library functions.
"""

from __future__ import annotations

import time

import numpy as np

from micro.scenes.jenike_preparation import cell_porosity
from micro.scenes.jenike_shear import escaped, shear_with_window
from studies.shear_porosity.slab import slab_stresses
from studies.shear_porosity.analysis import (SMOOTHING, behaviour, fit_band, interior_porosity,
                                             smoothed)
from studies.shear_porosity.preparation import (MU, POROSITY_TOLERANCE, SIGMA, Trial,
                                                real_law_engine)

WINDOW_DIAMETERS = 2.0            # travel over which the velocity profile is averaged [d]


# ---- one run ------------------------------------------------------------------------------
def _end_mean(u, values):
    return float(np.mean(np.asarray(values)[u >= 0.75 * u[-1]]))


def run(preset: str, target: float, trial: Trial, arrays: dict, *, particles: int, seed: int,
        inertial: float, travel: float, mu: float = MU) -> dict:
    """Relax the prepared packing under ``preset``'s law and shear it by ``travel`` d.
    Returns the results (means over the last quarter of the travel: "_end") and, under keys
    starting with "_", the record, engine, geometry and fitted band."""
    start = time.perf_counter()
    engine, geometry, reading = real_law_engine(preset, trial, arrays, particles, seed, inertial, mu)
    d = geometry.diameter
    s = engine.state
    h0 = reading.lid_height
    engine.advance(1, observe=True)
    consolidated = {"interior_porosity": interior_porosity(s.position, s.radius, geometry, h0),
                    "cell_porosity": float(cell_porosity(s.radius, geometry, h0)),
                    "lid_height": h0, "sigma_lid": reading.sigma_lid,
                    "coordination": engine.coordination(), "gap_over_height": geometry.y_gap / h0}
    record, motion = shear_with_window(engine, geometry, travel * d,
                                       min(WINDOW_DIAMETERS, 0.5 * travel) * d,
                                       reader=lambda e: slab_stresses(e, geometry))
    u = record["shear_displacement"] - reading.shear_displacement
    strain = (record["lid_height"] - h0) / h0
    record.update(displacement=u, volumetric_strain=strain,
                  cell_porosity=cell_porosity(s.radius, geometry, record["lid_height"]),
                  friction_split=record["tau_split"] / record["sigma_split"])
    centres, velocity, counts, band = fit_band(geometry, motion)
    engine.advance(1, observe=True)
    named = behaviour(u, record["friction_split"], strain, d)
    end = {key: _end_mean(u, record[key]) for key in
           ("tau", "sigma_lid", "tau_split", "sigma_split", "sigma_bottom", "friction_split",
            "cell_porosity", "tau_slab", "sigma_slab")}
    end["tau_over_sigma_lid"] = _end_mean(u, record["tau"] / record["sigma_lid"])
    return {
        "preset": preset, "target_porosity": target, "seed": seed, "particles": particles,
        "friction": mu,
        "mu_prep": trial.mu_prep,
        "target_met": abs(consolidated["interior_porosity"] - target) <= POROSITY_TOLERANCE,
        "consolidated": consolidated, "behaviour": named["name"], "measures": named,
        "end": end, "tau_peak": float(np.max(smoothed(u, record["tau"], SMOOTHING * d))),
        "sigma_lid_mean": float(record["sigma_lid"].mean()),
        "sigma_lid_mean_over_target": float(record["sigma_lid"].mean() / SIGMA),
        # the split plane's normal stress inside the packing and from the wall forces, and the
        # slab's against the lid's, means over the whole shear
        "split_sigma_slab": float(record["sigma_slab"].mean()),
        "split_sigma_walls": float(record["sigma_split"].mean()),
        "slab_over_lid": float(record["sigma_slab"].mean() / record["sigma_lid"].mean()),
        "band_centre": band.centre, "band_centre_stderr": band.centre_stderr,
        "band_height": band.height(0.9), "y_gap": geometry.y_gap,
        "band_resolved": bool(0.0 < band.centre < motion.lid_heights.min()
                              and band.height(0.9) < motion.lid_heights.min()),
        "escaped": escaped(engine, geometry), "travel": float(u[-1]), "diameter": d,
        "width": geometry.width, "steps": int(s.step), "seconds": time.perf_counter() - start,
        "scaling": geometry.scaling.to_dict(),
        "dimensionless_groups": {k: v for k, v in engine.scene.audit(
            stress=SIGMA, shear_rate=geometry.scaling.shear_rate, warn=False).items()
            if k != "warnings"},
        "_record": record, "_engine": engine, "_geometry": geometry, "_band": band,
        "_profile": {"centres": centres, "velocity": velocity, "counts": counts}}
