"""The seeds of one state (law, target porosity) of :mod:`studies.shear_porosity` pooled into
an entry of ``results.json``: means over the seeds with Student-t intervals (n - 1 degrees of
freedom, 95 %), the state parameter psi = eps_int - eps_cs against the law's critical-state
porosity, and the behaviour named from the intervals by stated rules. SI units.

Per seed (one run of :func:`studies.shear_porosity.runs.run`), with u the ring displacement:

* tau_peak: the mean of the cell's tau over the early window PEAK_WINDOW of the travel
  u = 0.5-1.5 d, where the single-seed default runs (600 discs, mu = 0.5, 4 d) peaked: 0.6-1.5 d
  for the dense and medium states (a window in diameters, not in fractions of the travel: the
  peak comes after a displacement set by the shear zone, whatever the travel; 0.5-1.5 d was
  a quarter of the 4 d travel when it was fixed, so those runs read the same),
  tau_residual: the mean over the last quarter of the travel; peak_ratio =
  tau_peak / tau_residual. Window means fixed in advance, not the maximum of a noisy record
  (which is biased high: docs/physics.md section 8, "A known bias"), so a state without a
  peak reads peak_ratio about 1;
* volumetric_strain: eps_v = (h - h_0) / h_0 averaged over the last quarter;
* lid_stress_mean and its relative error against the target, split_sigma_slab and
  split_sigma_walls (means over the shear), porosity_interior and porosity_cell.

Behaviour (rules, stated before the seeded runs; with one seed there is no interval and the
name is "unresolved (one seed)"):

* stress: "peak then softening" if peak_ratio >= 1 + PEAK_RESOLVED and its interval lies above
  1; "hardening" if the interval lies below 1; else "no resolved peak";
* volume: "with dilatancy" if the interval of eps_v lies above 0, "with compaction" if below,
  "at constant volume" if it holds 0 and |eps_v| < VOLUME_THRESHOLD, else "volume unresolved".
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from studies.shear_porosity.analysis import VOLUME_THRESHOLD

#: the early window of tau_peak, u / d (module docstring)
PEAK_WINDOW = (0.5, 1.5)
#: the residual window: the last quarter of the travel
RESIDUAL_START = 0.75
#: the smallest peak (tau_peak / tau_residual - 1) named a peak
PEAK_RESOLVED = 0.10
CONFIDENCE = 0.95


def seed_measures(run: dict) -> dict:
    """The per-seed measures of one run's result (module docstring)."""
    record = run["_record"]
    u = record["displacement"]
    d = run["diameter"]
    early = (u >= PEAK_WINDOW[0] * d) & (u <= PEAK_WINDOW[1] * d)
    late = u >= RESIDUAL_START * u[-1]
    tau_peak = float(record["tau"][early].mean())
    tau_residual = float(record["tau"][late].mean())
    return {"porosity_interior": run["consolidated"]["interior_porosity"],
            "porosity_cell": run["consolidated"]["cell_porosity"],
            "lid_stress_mean": run["sigma_lid_mean"],
            "lid_stress_error": run["sigma_lid_mean_over_target"] - 1.0,
            "split_sigma_slab": run["split_sigma_slab"],
            "split_sigma_walls": run["split_sigma_walls"],
            "tau_peak": tau_peak, "tau_residual": tau_residual,
            "peak_ratio": tau_peak / tau_residual,
            "volumetric_strain": float(record["volumetric_strain"][late].mean())}


def mean_interval(values, confidence: float = CONFIDENCE):
    """(mean, [low, high]) of ``values`` over the seeds: the Student-t interval with n - 1
    degrees of freedom; [NaN, NaN] for one value."""
    x = np.asarray(values, dtype=float)
    mean = float(x.mean())
    if x.size < 2:
        return mean, [math.nan, math.nan]
    half = float(stats.t.ppf(0.5 + 0.5 * confidence, x.size - 1) * x.std(ddof=1)
                 / math.sqrt(x.size))
    return mean, [mean - half, mean + half]


def behaviour(peak_ratio, peak_ci, strain, strain_ci, seeds: int) -> str:
    """The state's name by the rules of the module docstring."""
    if seeds < 2:
        return "unresolved (one seed)"
    if peak_ratio >= 1.0 + PEAK_RESOLVED and peak_ci[0] > 1.0:
        stress = "peak then softening"
    elif peak_ci[1] < 1.0:
        stress = "hardening"
    else:
        stress = "no resolved peak"
    if strain_ci[0] > 0.0:
        volume = "with dilatancy"
    elif strain_ci[1] < 0.0:
        volume = "with compaction"
    elif abs(strain) < VOLUME_THRESHOLD:
        volume = "at constant volume"
    else:
        volume = "volume unresolved"
    return f"{stress} {volume}"


def state_entry(runs: list[dict], target: float, sigma: float, critical) -> dict:
    """The results.json entry of one state from its seeds' runs; ``critical``: the law's
    critical-state porosity (a :class:`micro.scenes.critical_state.CriticalPorosity`, or None
    when not measured): psi = eps_int - eps_cs per seed, its mean and interval."""
    measures = [seed_measures(run) for run in runs]
    entry = {"target_porosity": target, "seeds": [run["seed"] for run in runs],
             "particles": runs[0]["particles"], "lid_stress_target": sigma}
    for key in measures[0]:
        mean, interval = mean_interval([m[key] for m in measures])
        entry[key] = mean
        if key in ("peak_ratio", "volumetric_strain", "porosity_interior", "tau_peak",
                   "tau_residual", "lid_stress_error"):
            entry[f"{key}_ci"] = interval
    eps_cs = critical.porosity if critical is not None and critical.reached else math.nan
    entry["eps_cs"] = eps_cs
    entry["eps_cs_ci"] = list(critical.interval) if critical is not None else [math.nan] * 2
    entry["psi"] = entry["porosity_interior"] - eps_cs
    entry["behaviour"] = behaviour(entry["peak_ratio"], entry["peak_ratio_ci"],
                                   entry["volumetric_strain"], entry["volumetric_strain_ci"],
                                   len(runs))
    entry["per_seed"] = measures
    return entry
