"""The figure of :mod:`studies.calibration` (``calibration.png``): the search path in
(f0, mu) with the surrogate's target lines, the loci against the target locus, and the (f0, kc)
line of the best |f_min|.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from studies.calibration.physics import KC_TABLE1, SIGMA_PRE


def plot(rows, best, target, model, solution, line, kc, out):
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.8), constrained_layout=True)
    ok = [r for r in rows if r["ok"]]
    # 1. path in parameter space with the surrogate's target lines
    axis = axes[0]
    f0 = np.array([r["f0"] for r in rows]) * 1e9
    mu = np.array([r["mu"] for r in rows])
    axis.plot(f0, mu, "-", color="0.6", zorder=1)
    for r in rows:
        axis.annotate(str(r["index"]), (r["f0"] * 1e9, r["mu"]), textcoords="offset points",
                      xytext=(5, 4), fontsize=8)
    scatter = axis.scatter([r["f0"] * 1e9 for r in ok], [r["mu"] for r in ok],
                           c=[min(r["distance"], 10.0) for r in ok], cmap="viridis_r",
                           vmin=0, vmax=max(2.0, min(10.0, max(r["distance"] for r in ok))),
                           zorder=2, edgecolor="k")
    failed = [r for r in rows if not r["ok"]]
    if failed:
        axis.plot([r["f0"] * 1e9 for r in failed], [r["mu"] for r in failed], "rx",
                  label="failed")
    figure.colorbar(scatter, ax=axis, label="distance to target [DEM 95 % intervals]")
    axis.plot(best["f0"] * 1e9, best["mu"], "*", ms=16, mfc="none", mec="C3", label="best")
    span_f, span_mu = max(1.3 * f0.max(), 10.0), max(1.6, 1.1 * mu.max())
    if model is not None:
        grid_f, grid_mu = np.meshgrid(np.linspace(0.0, span_f, 121), np.linspace(0.0, span_mu, 121))
        jac, off = np.asarray(model.jacobian), np.asarray(model.offset)
        for i, (colour, label) in enumerate((("C0", "surrogate: cohesion = target"),
                                             ("C1", "surrogate: phi_lin = target"))):
            level = off[i] + jac[i, 0] * grid_f * 1e-9 + jac[i, 1] * grid_mu - target[i]
            if level.min() < 0 < level.max():
                axis.contour(grid_f, grid_mu, level, levels=[0.0], colors=colour,
                             linestyles="--")
            axis.plot([], [], "--", color=colour, label=label)
        axis.plot(solution[0] * 1e9, solution[1], "P", ms=10, color="C3", mfc="none",
                  label="surrogate's estimate")
    axis.set_xlim(0, span_f)
    axis.set_ylim(0, span_mu)
    axis.set_xlabel(f"f0 [nN] (kc = {kc:.3g} N/m)")
    axis.set_ylabel("Coulomb friction mu")
    axis.set_title("search path in (f0, mu)", fontsize=10)
    axis.legend(fontsize=7, loc="upper right")
    # 2. the loci against the target
    axis = axes[1]
    sigma = np.linspace(0.0, 1.15 * SIGMA_PRE, 50)
    axis.plot(sigma, target[0] + sigma * math.tan(math.radians(target[1])), "k--", lw=2,
              label=f"target: c = {target[0]:.0f} Pa, phi = {target[1]:.1f} deg")
    for r in ok:
        is_best = r["index"] == best["index"]
        axis.plot(sigma, r["cohesion"] + sigma * math.tan(math.radians(r["phi_lin"])),
                  color="C3" if is_best else "0.65", lw=2 if is_best else 1,
                  zorder=3 if is_best else 1,
                  label=f"best (#{r['index']})" if is_best else None)
        axis.annotate(str(r["index"]), (sigma[-1], r["cohesion"] + sigma[-1] * math.tan(
            math.radians(r["phi_lin"]))), fontsize=7, color="0.4")
    points = np.array(best["shear_points"])
    axis.plot(points[:, 0], points[:, 1], "o", color="C3", label="best: shear points")
    axis.plot(*best["preshear"], "s", color="C3", mfc="none", label="best: preshear point")
    axis.set_xlabel("normal stress sigma [Pa]")
    axis.set_ylabel("shear stress tau [Pa]")
    axis.set_title(f"yield loci at sigma_pre = {SIGMA_PRE / 1e3:g} kPa", fontsize=10)
    axis.legend(fontsize=7)
    axis.set_ylim(bottom=0)
    # 3. the (f0, kc) line of the best |f_min|
    axis = axes[2]
    kcs = np.array([r["kc"] for r in line])
    f0s = np.array([r["f0"] for r in line]) * 1e9
    axis.semilogx(kcs, np.where(f0s >= 0, f0s, np.nan), "C2-",
                  label=f"|f_min| = {best['f_min'] * 1e9:.0f} nN at F_N = "
                        f"{best['contact_force'] * 1e9:.0f} nN")
    axis.plot(kc, best["f0"] * 1e9, "*", ms=14, color="C3", label="calibrated (kc fixed)")
    axis.axvline(KC_TABLE1, color="0.6", ls=":", label="Table 1 kc = 8e8 N/m")
    axis.set_xlabel("kc [N/m]")
    axis.set_ylabel("f0 [nN] giving the same |f_min|")
    axis.set_title("what the locus cannot separate: the (f0, kc) line", fontsize=10)
    axis.legend(fontsize=7)
    figure.savefig(out / "calibration.png", dpi=120)
    plt.close(figure)
