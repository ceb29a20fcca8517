"""Study: the shear zone of the Jenike cell from the time-averaged velocity profile.

``python -m studies.shear_band [--quick] [--out DIR] [--particles N] [--travel T]
[--window W] [--inertial I] [--mu-prep M] [--seed S]`` (options, ranges and exit statuses:
``--help`` and ``docs/cli.md``)

The original study's Figure 3: where the shear zone forms and how high it is. A 2D Jenike cell
(:mod:`micro.scenes.jenike`; Table 1 law kc = 8e8 N/m, f0 = 5 nN, mu = 0.5, kappa_s = 1e3) is
prepared as in :mod:`studies.shear_porosity` (filled below jamming, consolidated by the lid at
sigma_N = 3 kPa under the temporary law with friction ``--mu-prep``, adhesion and plasticity
off, then the real law with a fresh contact history, relaxed at 3 kPa) and sheared by
``--travel`` d. Over the last ``--window`` d of travel the particle motion is averaged:
each disc's mean x velocity is v_i = Delta x_i / T (T the window's duration) and its height the
mean of the window's snapshots; the slab means over slabs d/2 high from the bottom to the lid
(:func:`homogenize.shear_band.velocity_profile`) are fitted by

    v(y) = v_0 + (U / 2) [1 + erf((y - y_c) / w)]                        [m/s]

(:func:`homogenize.shear_band.fit_shear_band`, standard errors from the fit covariance). The
shear-zone height is the layer that carries 90 % of the velocity jump, h_sz = 2 w erfinv(0.9)
= 2.33 w [m] (standard error 2.33 se(w)); the shear distortion is gamma = s / h_sz [-] with s the
ring's shear displacement since the start of shear [m]
(:func:`homogenize.shear_band.shear_distortion`), reported with its angle atan(gamma).
The centre y_c is compared with the ring gap y_gap (the split plane): (y_c - y_gap) / d with its
standard error. U / v (v the ring velocity) says how much of the ring's motion crosses the band.

Also drawn: the excess rotation omega - Omega / 2 per slab (time-averaged spin Delta theta / T
against half the vorticity Omega = -dv_x/dy of the fit; :func:`homogenize.shear_band.
excess_rotation_profile`) and the porosity per slab (exact disc areas between the slab lines
over the cell width W, averaged over the snapshots; :func:`homogenize.shear_band.
porosity_profile`), both over slabs 1 d high.

Defaults: 1000 discs (cell about 54 d wide, 19 d high), I = 1e-3, 5 d of travel, window 2 d;
``--quick``: 400 discs (34 d x 12 d), I = 2e-3, 2.5 d, window 1.25 d.

Findings (default run, smooth ring walls, the PI lid servo, mu_prep = 0.1, eps_int = 0.168):
the shear zone is centred 0.16 +- 0.07 d below the ring gap (y_c = 9.79 d, y_gap = 9.95 d),
h_sz = 7.7 +- 0.3 d (2.3e-5 m), gamma = 0.66 after s = 5.0 d, U / v = 0.96 (the whole ring
motion crosses the zone; the lower ring is at rest and the upper ring moves as a block); the
zone is dilated (slab porosity 0.26-0.40 in it against 0.18-0.25 outside) and its discs spin
with the shear (omega about Omega / 2: the excess rotation is small and noisy in slabs of
about 50 discs). With the proportional lid servo (mean lid stress about +10 % above 3 kPa)
the zone lay 0.32 +- 0.10 d above the gap, h_sz = 9.3 +- 0.4 d, gamma = 0.54; with the
particles' law on the ring walls (before the wall laws) 1.10 +- 0.12 d *below* the gap
(h_sz = 9.6 +- 0.5 d, gamma = 0.52): the pushing wall's friction dragged the dilating packing
down, which the smooth walls remove. In the 400-disc quick cell (12 d high) the zone is
10.2 +- 1.2 d high and 1.7 +- 0.3 d below the gap, nearly the whole cell (proportional lid:
9.4 +- 0.8 d, 0.32 +- 0.14 d below; particles' law on the walls: 4.6 +- 0.3 d, 1.0 +- 0.1 d
below).

Writes ``shear_band.png`` (profiles and fit), ``shear_band.json`` (band, gamma, porosity,
scaling record, dimensionless groups), ``shear_band.h5`` (profiles and the shear record); the
last printed line is a JSON headline.
"""

from __future__ import annotations

import math
import sys
import time

import h5py
import matplotlib.pyplot as plt
import numpy as np
from scipy.special import erfinv

from homogenize.shear_band import excess_rotation_profile, porosity_profile, shear_distortion
from micro.cli import real, run
from micro.dem.engine import Engine
from micro.scenes.jenike_preparation import cell_porosity, consolidation_scene, settle
from micro.scenes.jenike_shear import escaped, shear_with_window
from studies.runner import headline, output_folder, parser, write_json
from studies.shear_porosity.analysis import fit_band, interior_porosity, velocity_bins
from studies.shear_porosity.cli import add_cell_options
from studies.shear_porosity.preparation import SIGMA, study_cell

PRESET = "cohesive_kc8e8"
FRACTION = 0.9                   # h_sz carries this fraction of the velocity jump
SLAB = 0.5                       # slab height of the velocity profile [d]
COARSE_SLAB = 1.0                # slab height of the rotation and porosity profiles [d]


def prepared(particles: int, seed: int, inertial: float, mu_prep: float):
    """The consolidated kc = 8e8 N/m packing (module docstring; the steps of
    :mod:`micro.scenes.jenike_preparation`): the temporary law settled, then the real law with
    a fresh contact history settled. Returns (engine, geometry, reading)."""
    cell = study_cell(PRESET, particles, seed, inertial)
    temporary = Engine(consolidation_scene(cell.scene, mu_prep))
    settle(temporary, cell)
    engine = temporary.continue_with(cell.scene, history="reset")
    return engine, cell.geometry, settle(engine, cell)


def analyse(geometry, motion, travel: float) -> dict:
    """Band fit, gamma (``travel`` [m]: the shear displacement since the start of shear) and
    the rotation and porosity profiles of a :class:`micro.scenes.jenike_shear.MotionWindow`."""
    d = geometry.diameter
    centres, velocity, counts, band = fit_band(geometry, motion, SLAB)
    edges = velocity_bins(geometry, motion, COARSE_SLAB)
    rotation = excess_rotation_profile(motion.positions, motion.velocities, motion.spins,
                                       edges, band=band)
    porosity = np.mean([porosity_profile(frame, motion.radii, edges, geometry.width)[1]
                        for frame in motion.snapshots], axis=0)
    height = band.height(FRACTION)
    factor = 2.0 * float(erfinv(FRACTION))            # h_sz / w
    gamma = shear_distortion(travel, height)
    return {"centres": centres, "velocity": velocity, "counts": counts, "band": band,
            "rotation": rotation, "porosity": porosity,
            "summary": {
                "centre": band.centre, "centre_stderr": band.centre_stderr,
                "width": band.width, "width_stderr": band.width_stderr,
                "jump": band.jump, "jump_stderr": band.jump_stderr, "offset": band.offset,
                "height": height, "height_stderr": factor * band.width_stderr,
                "height_diameters": height / d, "height_stderr_diameters":
                    factor * band.width_stderr / d,
                "centre_over_gap_diameters": (band.centre - geometry.y_gap) / d,
                "centre_stderr_diameters": band.centre_stderr / d,
                "y_gap": geometry.y_gap, "lid_height_min": float(motion.lid_heights.min()),
                "jump_over_ring_velocity": band.jump / geometry.drive_velocity,
                "shear_displacement": travel, "gamma": gamma,
                "gamma_angle_degrees": math.degrees(math.atan(gamma)),
                "window_travel": motion.travel, "window_duration": motion.duration}}


def plot(analysis, geometry, path):
    """Velocity profile with the fit and the band, excess rotation and porosity per slab."""
    d = geometry.diameter
    band, summary = analysis["band"], analysis["summary"]
    y = analysis["centres"] / d
    coarse = analysis["rotation"].centres / d
    fine = np.linspace(0.0, summary["lid_height_min"], 200)
    figure, axes = plt.subplots(1, 3, figsize=(12, 4.8), sharey=True, constrained_layout=True)
    v = geometry.drive_velocity
    axes[0].plot(analysis["velocity"] / v, y, "o", ms=3, label="slab mean (time-averaged)")
    axes[0].plot(band.profile(fine) / v, fine / d, "-", label="erf fit")
    axes[1].plot(analysis["rotation"].excess / (v / d), coarse, "s-", ms=3,
                 label="spin - vorticity / 2")
    axes[1].plot(analysis["rotation"].spin / (v / d), coarse, ".:", ms=3, label="spin")
    axes[2].plot(analysis["porosity"], coarse, "d-", ms=3)
    half = 0.5 * summary["height"] / d
    for axis in axes:
        axis.axhspan(summary["centre"] / d - half, summary["centre"] / d + half,
                     color="tab:orange", alpha=0.15, lw=0)
        axis.axhline(summary["centre"] / d, color="tab:orange", lw=1, ls="--")
        axis.axhline(geometry.y_gap / d, color="tab:blue", lw=1, ls=":")
    axes[0].set_xlabel("x velocity / ring velocity v [-]")
    axes[0].set_ylabel("height y / d (dotted: ring gap; orange: y_c +- h_sz / 2)")
    axes[0].set_title(f"y_c - y_gap = {summary['centre_over_gap_diameters']:+.2f} +- "
                      f"{summary['centre_stderr_diameters']:.2f} d, h_sz = "
                      f"{summary['height_diameters']:.1f} +- "
                      f"{summary['height_stderr_diameters']:.1f} d", fontsize=9)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].set_xlabel("rotation rate / (v / d) [-]")
    axes[1].set_title("excess rotation (time-averaged)", fontsize=9)
    axes[1].legend(fontsize=7)
    axes[2].set_xlabel("slab porosity [-]")
    axes[2].set_title(f"porosity; gamma = s / h_sz = {summary['gamma']:.2f} "
                      f"({summary['gamma_angle_degrees']:.0f} deg)", fontsize=9)
    figure.savefig(path, dpi=130)
    plt.close(figure)


def main(argv=None):
    arguments = parser("python -m studies.shear_band", __doc__.splitlines()[0],
                       "results/shear_band")
    add_cell_options(arguments, particles="1000; quick 400", travel="5; quick 2.5")
    arguments.add_argument("--window", type=real(0, 100, low_open=True, unit="d"), default=None,
                           help="travel at the end of the shear over which the motion is "
                                "averaged, in mean diameters d [-], <= --travel (default: 2; "
                                "quick 1.25)")
    arguments.add_argument("--mu-prep", type=real(0, 1), default=0.1,
                           help="Coulomb friction mu [-] of the preparation law "
                                "(default: %(default)g)")
    options = arguments.parse_args(argv)
    quick = options.quick
    travel = options.travel if options.travel is not None else (2.5 if quick else 5.0)
    window = options.window if options.window is not None else (1.25 if quick else 2.0)
    if window > travel:
        arguments.error(f"argument --window: {window:g} is not allowed: must be <= --travel = "
                        f"{travel:g} d (the window is the end of the travel)")
    particles = options.particles if options.particles is not None else (400 if quick else 1000)
    inertial = options.inertial if options.inertial is not None else (2e-3 if quick else 1e-3)
    mu_prep = options.mu_prep
    start = time.perf_counter()
    engine, geometry, reading = prepared(particles, options.seed, inertial, mu_prep)
    d = geometry.diameter
    s = engine.state
    porosity = {"interior": interior_porosity(s.position, s.radius, geometry,
                                              reading.lid_height),
                "cell": float(cell_porosity(s.radius, geometry, reading.lid_height))}
    record, motion = shear_with_window(engine, geometry, travel * d, window * d, 20)
    total = float(record["shear_displacement"][-1] - reading.shear_displacement)
    analysis = analyse(geometry, motion, total)
    summary = analysis["summary"]
    out = output_folder(options.out)   # only now: nothing is written if a run fails
    plot(analysis, geometry, out / "shear_band.png")
    with h5py.File(out / "shear_band.h5", "w") as handle:
        handle.attrs["units"] = "SI: m, m/s, rad/s, Pa; porosity [-]"
        profile = handle.create_group("profile")
        for key in ("centres", "velocity", "counts"):
            profile[key] = analysis[key]
        profile["coarse_centres"] = analysis["rotation"].centres
        profile["porosity"] = analysis["porosity"]
        profile["spin"] = analysis["rotation"].spin
        profile["excess_rotation"] = analysis["rotation"].excess
        for key, values in record.items():
            handle[f"shear/{key}"] = values
        for key, value in summary.items():
            handle.attrs[key] = value
        handle.attrs["scene"] = engine.scene.to_json()
    elapsed = time.perf_counter() - start
    result = {
        "preset": PRESET, "sigma_N": SIGMA, "particles": particles, "mu_prep": mu_prep,
        "porosity_consolidated": porosity, "sigma_lid_consolidated": reading.sigma_lid,
        "sigma_lid_mean_in_window": float(np.mean(record["sigma_lid"][
            record["shear_displacement"] >= motion.start])),
        "travel_diameters": travel, "window_diameters": window, "fraction": FRACTION,
        "slab_diameters": SLAB, "diameter": d, "width": geometry.width,
        "band": summary, "escaped": escaped(engine, geometry),
        "scaling": geometry.scaling.to_dict(),
        "dimensionless_groups": {k: v for k, v in engine.scene.audit(
            stress=SIGMA, shear_rate=geometry.scaling.shear_rate, warn=False).items()
            if k != "warnings"},
        "quick": quick, "seed": options.seed, "wall_seconds": elapsed,
        "cpu_seconds": time.process_time()}
    write_json(out / "shear_band.json", result)
    print(f"shear zone: y_c = {summary['centre'] / d:.2f} +- "
          f"{summary['centre_stderr_diameters']:.2f} d (gap at {geometry.y_gap / d:.2f} d), h_sz = {summary['height']:.3g} m = "
          f"{summary['height_diameters']:.2f} +- {summary['height_stderr_diameters']:.2f} d, "
          f"gamma = {summary['gamma']:.2f}, U / v = {summary['jump_over_ring_velocity']:.2f}; "
          f"eps_int = {porosity['interior']:.3f}; {elapsed:.1f} s")
    print(f"wrote {out}/shear_band.png, .json, .h5")
    headline({"centre_over_gap_diameters": summary["centre_over_gap_diameters"],
              "height_diameters": summary["height_diameters"], "gamma": summary["gamma"]})
    return result


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.shear_band"))
