"""The figures of :mod:`studies.shear_porosity`: tau, the mobilised friction and the normal
stresses against the travel, the volumetric strain, and the sheared packings with their
contact-force networks and shear zones (:func:`draw_packing`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.patches import Circle

from homogenize.shear_band import ShearBand
from micro.dem.arrays import contact_arrays
from micro.scenes.jenike import JenikeGeometry, jenike_measurements
from studies.shear_porosity.analysis import SMOOTHING, smoothed
from studies.shear_porosity.preparation import SIGMA


def _style(result, presets):
    return f"C{result['state_index']}", ("-", "--", ":")[presets.index(result["preset"])]


def _state(result) -> str:
    """The run's state for a label: the target porosity, or psi and its target."""
    key, target = result["state"], result["target_porosity"]
    return f"target {target:.2f}" if not key.startswith("psi") else f"{key}: {target:.3f}"


def _label(result):
    c = result["consolidated"]
    return (f"{result['preset']}, eps_int = {c['interior_porosity']:.3f} "
            f"({_state(result)}): {result['behaviour']}")


def plot_stress(results, presets, path):
    """tau (the cell's reading), the mobilised friction on the split plane and the normal
    stresses (lid, split plane) against u / d; curves smoothed over SMOOTHING d."""
    figure, axes = plt.subplots(1, 3, figsize=(16, 4.8), constrained_layout=True)
    for r in results:
        colour, line = _style(r, presets)
        rec, d = r["_record"], r["diameter"]
        u = rec["displacement"]

        def mean(key):
            return smoothed(u, rec[key], SMOOTHING * d)
        axes[0].plot(u / d, rec["tau"] / 1e3, color=colour, lw=0.3, alpha=0.35, ls=line)
        axes[0].plot(u / d, mean("tau") / 1e3, color=colour, lw=1.6, ls=line, label=_label(r))
        axes[1].plot(u / d, mean("friction_split"), color=colour, lw=1.6, ls=line)
        axes[2].plot(u / d, mean("sigma_lid") / 1e3, color=colour, lw=1.0, ls=line)
        axes[2].plot(u / d, mean("sigma_split") / 1e3, color=colour, lw=2.2, ls=line)
        axes[2].plot(u / d, mean("sigma_slab") / 1e3, color=colour, lw=0.8, ls=line,
                     marker=".", markevery=0.05, ms=3)
    axes[2].axhline(SIGMA / 1e3, color="k", lw=0.8)
    axes[0].set_ylabel("shear stress tau = F_s / (W L_z) [kPa]")
    axes[0].set_title(f"Jenike cell, lid at sigma_N = {SIGMA / 1e3:g} kPa (thin: raw; thick: "
                      f"mean over {SMOOTHING:g} d)", fontsize=9)
    axes[0].legend(fontsize=6.5, loc="lower right")
    axes[1].set_ylabel("tau_split / sigma_split [-]")
    axes[1].set_title("mobilised friction on the split plane (named behaviour)", fontsize=9)
    axes[2].set_ylabel("normal stress [kPa]")
    axes[2].set_title("thin: lid; thick: split plane (walls); dots: slab across the gap; "
                      "black: 3 kPa", fontsize=8)
    for axis in axes:
        axis.set_xlabel("shear displacement u / d")
    figure.savefig(path, dpi=120)
    plt.close(figure)


def plot_volume(results, presets, path):
    figure, axis = plt.subplots(figsize=(7.5, 4.6), constrained_layout=True)
    for r in results:
        colour, line = _style(r, presets)
        rec = r["_record"]
        axis.plot(rec["displacement"] / r["diameter"], 100 * rec["volumetric_strain"],
                  color=colour, ls=line, lw=1.4, label=_label(r))
    axis.axhline(0.0, color="k", lw=0.6)
    axis.set_xlabel("shear displacement u / d")
    axis.set_ylabel("volumetric strain (h - h_0) / h_0 [%] (dilation > 0)")
    axis.set_title("Volumetric strain from the lid height", fontsize=9)
    axis.legend(fontsize=6.5)
    figure.savefig(path, dpi=130)
    plt.close(figure)


def draw_packing(axis, engine, geometry: JenikeGeometry, band: ShearBand | None = None,
                 title: str = ""):
    """Discs, contact normal forces as lines (width ~ |f_n|, black compressive, red tensile),
    the ring outlines and, if given, the shear zone y_c +- h_sz / 2 (h_sz = h_0.9 of the erf
    fit, clipped to the cell). Call after an observed step."""
    arrays = contact_arrays(engine)
    x, r = arrays["positions"], arrays["radii"]
    um = 1e6
    axis.add_collection(PatchCollection([Circle(p * um, q * um) for p, q in zip(x, r)],
                                        facecolor="0.88", edgecolor="0.6", lw=0.2))
    branch = arrays["branch"]
    if branch.shape[0]:
        unit = branch / np.linalg.norm(branch, axis=1, keepdims=True)
        normal = np.einsum("ij,ij->i", arrays["forces"], unit)
        i = arrays["contacts"][:, 0]
        lines = np.stack([x[i], x[i] - branch], axis=1) * um
        axis.add_collection(LineCollection(
            lines, linewidths=0.2 + 2.8 * np.abs(normal) / np.abs(normal).max(),
            colors=np.where(normal >= 0, "k", "tab:red")))
    reading = jenike_measurements(engine, geometry)
    u, h, w, g = reading.shear_displacement, reading.lid_height, geometry.width, geometry.y_gap
    axis.plot(np.array([0, 0, w, w]) * um, np.array([g, 0, 0, g]) * um, color="tab:blue", lw=1.5)
    axis.plot(np.array([u, u, w + u, w + u]) * um, np.array([g, h, h, g]) * um,
              color="tab:green", lw=1.5)
    if band is not None:
        half = 0.5 * band.height(0.9)
        low, high = max(band.centre - half, 0.0), min(band.centre + half, h)
        axis.fill_between([0.0, (w + u) * um], low * um, high * um, color="tab:orange",
                          alpha=0.2, lw=0)
        axis.plot([0.0, (w + u) * um], [band.centre * um] * 2, color="tab:orange", lw=1.0,
                  ls="--")
    axis.plot([0.0, (w + u) * um], [g * um] * 2, color="tab:blue", lw=0.6, ls=":")
    axis.set_aspect("equal")
    axis.set_xlim(-0.03 * w * um, (1.03 * w + u) * um)
    axis.set_ylim(-0.05 * h * um, 1.05 * h * um)
    axis.set_xlabel("x [um]")
    axis.set_ylabel("y [um]")
    axis.set_title(title, fontsize=8)


def plot_network(results, path):
    figure, axes = plt.subplots(len(results), 1, figsize=(9, 3.4 * len(results)),
                                constrained_layout=True, squeeze=False)
    for axis, r in zip(axes[:, 0], results):
        band, d = r["_band"], r["diameter"]
        draw_packing(axis, r["_engine"], r["_geometry"], band,
                     f"{r['preset']}, eps_int = {r['consolidated']['interior_porosity']:.3f}, "
                     f"after u = {r['travel'] / d:.1f} d. Shear zone (orange, erf fit of the "
                     f"velocity profile): y_c = {band.centre / d:.1f} d, h_0.9 = "
                     f"{band.height(0.9) / d:.1f} d"
                     f"{'' if r['band_resolved'] else ' (not resolved: spread over the cell)'}"
                     f"; ring gap (dotted) at {r['y_gap'] / d:.1f} d")
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_seed_bands(results, presets, path):
    """Per state (law, target porosity): tau (smoothed over SMOOTHING d) and eps_v against
    u / d, the mean over the seeds as a line and the range of the seeds as a band, on a common
    grid of the travel (each seed's record interpolated)."""
    figure, axes = plt.subplots(1, 2, figsize=(13, 4.6), constrained_layout=True)
    for preset in presets:
        for state in dict.fromkeys(r["state"] for r in results if r["preset"] == preset):
            runs = [r for r in results if r["preset"] == preset and r["state"] == state]
            colour, line = _style(runs[0], presets)
            d = runs[0]["diameter"]
            travel = min(r["_record"]["displacement"][-1] for r in runs)
            grid = np.linspace(0.0, travel, 200)
            for axis, key, scale in ((axes[0], "tau", 1e-3), (axes[1], "volumetric_strain", 100)):
                curves = []
                for r in runs:
                    u = r["_record"]["displacement"]
                    values = r["_record"][key]
                    if key == "tau":
                        values = smoothed(u, values, SMOOTHING * d)
                    curves.append(np.interp(grid, u, values) * scale)
                curves = np.array(curves)
                axis.fill_between(grid / d, curves.min(axis=0), curves.max(axis=0),
                                  color=colour, alpha=0.18, lw=0)
                axis.plot(grid / d, curves.mean(axis=0), color=colour, ls=line, lw=1.5,
                          label=f"{preset}, {_state(runs[0])} ({len(runs)} seeds)")
    axes[0].set_ylabel(f"tau = F_s / (W L_z) [kPa], mean over {SMOOTHING:g} d")
    axes[1].set_ylabel("volumetric strain eps_v [%]")
    axes[1].axhline(0.0, color="k", lw=0.6)
    axes[0].legend(fontsize=7)
    for axis in axes:
        axis.set_xlabel("shear displacement u / d")
        axis.set_title("line: mean over the seeds; band: their range", fontsize=9)
    figure.savefig(path, dpi=120)
    plt.close(figure)
