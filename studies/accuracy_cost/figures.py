"""The figure of :mod:`studies.accuracy_cost`: per sweep the error against the cost of each
setting, log-log, with the noise that an error must exceed to be resolved
(``accuracy_cost.png``).
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from studies.accuracy_cost.analysis import RESOLVED, format_value


def plot(rows_by_sweep, path, cost="wall_seconds"):
    names = list(rows_by_sweep)
    columns = 3
    lines = math.ceil(len(names) / columns)
    figure, axes = plt.subplots(lines, columns, figsize=(4.3 * columns, 3.4 * lines),
                                constrained_layout=True, squeeze=False)
    for axis, name in zip(axes.ravel(), names):
        rows = rows_by_sweep[name]
        ref = next(r for r in rows if r["reference"])
        others = [r for r in rows if not r["reference"]]
        wall = np.array([max(r[cost], 1e-4) for r in others])
        error = np.array([max(abs(r["error"]), 1e-6) for r in others])
        noise = np.array([r["noise"] for r in others])
        resolved = np.array([r["resolved"] for r in others], dtype=bool)
        axis.plot(wall, error, "-", color="C0", lw=0.8)
        if resolved.any():
            axis.plot(wall[resolved], error[resolved], "o", color="C0", label="error")
        if (~resolved).any():
            axis.plot(wall[~resolved], error[~resolved], "o", mfc="none", color="C0",
                      label=f"error < {RESOLVED:g} x noise (not resolved)")
        if np.any(noise > 0) and name != "coarse_graining":   # CG: the error is the noise
            axis.plot(wall, RESOLVED * noise, "_", ms=14, color="C3",
                      label=f"{RESOLVED:g} x noise (combined se)")
        for w, e, r in zip(wall, error, others):
            axis.annotate(format_value(r), (w, e), textcoords="offset points", xytext=(4, 4),
                          fontsize=7)
        axis.axvline(max(ref[cost], 1e-4), color="k", ls=":", lw=0.8)
        axis.annotate(f"ref {format_value(ref)}", (max(ref[cost], 1e-4), 0.02),
                      xycoords=("data", "axes fraction"), fontsize=7, rotation=90)
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.xaxis.set_minor_formatter(NullFormatter())
        axis.set_xlabel(f"{'CPU' if cost == 'cpu_seconds' else 'wall'} time [s]")
        axis.set_ylabel(f"|relative error| of {rows[0]['quantity']}")
        axis.set_title(name.replace("_", " "), fontsize=9)
        axis.legend(fontsize=6, loc="best")
    for axis in axes.ravel()[len(names):]:
        axis.axis("off")
    figure.suptitle("Accuracy against cost (each sweep against its most accurate run)",
                    fontsize=10)
    figure.savefig(path, dpi=110)
    plt.close(figure)
