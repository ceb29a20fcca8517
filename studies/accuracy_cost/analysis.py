"""The analysis of :mod:`studies.accuracy_cost`: the rows of each sweep (error of each setting
against the sweep's most accurate run, the noise of that error, whether it is resolved), the
labels of a row's setting and error, and the recommendation (per sweep the cheapest setting
within its tolerance at about 95 % confidence).
"""

from __future__ import annotations

import math

RESOLVED = 2.0                  # an error counts as resolved above this many noise units
CG_TOLERANCE = 0.1              # rms noise of a local reading aimed at by the recommendation
TOLERANCES = {"time_step": 0.02, "particles": 0.05, "inertial": 0.05, "stiffness": 0.05,
              "stiffness_cohesion": 0.1, "fem_mesh": 0.02}
LABELS = {"time_step": ("N_c", "{:g}"), "particles": ("N", "{:,}"),
          "inertial": ("I", "{:.0e}"), "stiffness": ("kappa_s", "{:.0e}")}


def _relative(value, reference):
    return (value - reference) / abs(reference)


def dem_rows(name, parameter, values, results, quantity="tau_over_sigma"):
    """Rows of one DEM sweep: value, quantity, scatter, error, noise, times."""
    reference = results[-1]
    rows = []
    for value, r in zip(values, results):
        if quantity == "cohesion":
            c, ref = r["cohesion"], reference["cohesion"]
            q, se, q_ref, se_ref = c["c_ss"], c["c_ss_se"], ref["c_ss"], ref["c_ss_se"]
            wall, cpu = c["wall_seconds"], c["cpu_seconds"]
        else:
            q, se = r["tau_over_sigma"], r["tau_over_sigma_se"]
            q_ref, se_ref = reference["tau_over_sigma"], reference["tau_over_sigma_se"]
            wall, cpu = r["wall_seconds"], r["cpu_seconds"]
        is_ref = r is reference
        noise = (se_ref if is_ref else math.hypot(se, se_ref)) / abs(q_ref)
        error = 0.0 if is_ref else _relative(q, q_ref)
        rows.append({"sweep": name, "quantity": quantity, "parameter": parameter,
                     "value": value, "reference": is_ref, "value_measured": q,
                     "scatter": se, "error": error, "noise": noise,
                     "resolved": (not is_ref) and abs(error) > RESOLVED * noise,
                     "wall_seconds": wall, "cpu_seconds": cpu, "dt": r["dt"],
                     "steps_per_unit_strain": r["steps_per_unit_strain"],
                     "particle_steps": r["particle_steps"] * (2 if quantity == "cohesion" else 1),
                     "coordination": r["coordination"],
                     "drift": (r["cohesion"]["low"]["drift"] if quantity == "cohesion"
                               else r["drift"]),
                     "max_overlap_over_diameter": r["max_overlap_over_diameter"],
                     "particles": r["params"]["particles"],
                     "inertial": r["params"]["inertial"], "kappa_s": r["params"]["kappa_s"],
                     "steps_per_contact": r["params"]["steps_per_contact"]})
    return rows


def fem_rows(results):
    reference = results[-1]
    rows = []
    for r in results:
        is_ref = r is reference
        rows.append({"sweep": "fem_mesh", "quantity": "tau_limit", "parameter": "ny",
                     "value": r["params"]["ny"], "reference": is_ref,
                     "value_measured": r["tau_limit"], "scatter": 0.0,
                     "error": 0.0 if is_ref else _relative(r["tau_limit"],
                                                           reference["tau_limit"]),
                     "noise": 0.0, "resolved": not is_ref,
                     "error_vs_davis": r["relative_error"], "ndofs": r["ndofs"],
                     "plateau_drift": r["plateau_drift"], "iterations": r["iterations"],
                     "cutbacks": r["cutbacks"], "completed": r["completed"],
                     "wall_seconds": r["wall_seconds"], "cpu_seconds": r["cpu_seconds"]})
    return rows


def format_value(row):
    name = row["sweep"]
    if name in LABELS:
        return LABELS[name][1].format(row["value"])
    if name == "coarse_graining":
        return "Love-Weber (w -> inf)" if row["reference"] else f"{row['value']:g} d"
    return f"{row['value']:g}"


def error_cell(row):
    if row["reference"]:
        return "0 (ref)"
    mark = "" if row["resolved"] else "~"
    return f"{mark}{100 * row['error']:+.2f} %"


def cheapest_converged(rows, tolerance):
    """The cheapest row such that it and every more accurate row is within ``tolerance`` of
    the reference at about 95 % confidence (|error| + RESOLVED x noise <= tolerance); the
    reference itself when no other row qualifies."""
    best = rows[-1]
    for row in reversed(rows[:-1]):          # from the reference towards the cheap end
        if abs(row["error"]) + RESOLVED * row["noise"] > tolerance:
            break
        best = row
    return best


def recommendation(rows_by_sweep, mode, cost="wall_seconds") -> tuple[str, dict]:
    """Per sweep the cheapest setting that is demonstrably within its tolerance (text, picks);
    ``cost``: the row key of the cost the savings are stated in."""
    picks, lines = {}, []
    for name, rows in rows_by_sweep.items():
        ref = next(r for r in rows if r["reference"])
        if name == "coarse_graining":
            others = [r for r in rows if not r["reference"]]
            if not others:
                continue
            snapshots = max(int(round(ref.get("snapshots", 1))), 1)
            at_d = min(others, key=lambda r: abs(r["value"] - 1.0))
            needed = math.ceil(snapshots * (at_d["error"] / CG_TOLERANCE) ** 2)
            ok = [r for r in others if r["error"] <= CG_TOLERANCE]
            pick = min(ok, key=lambda r: r["value"]) if ok else None
            picks[name] = None if pick is None else pick["value"]
            spent = max(r["wall_seconds"] for r in others)
            lines.append(
                f"- coarse graining: with {snapshots} snapshots the local shear stress reads "
                f"{100 * at_d['error']:.0f} % rms off the cell value at w = {at_d['value']:g} d "
                + (f"and within {100 * CG_TOLERANCE:g} % from w = {pick['value']:g} d; "
                   if pick else f"and no width tried reaches {100 * CG_TOLERANCE:g} %; ")
                + f"the noise falls with w and like 1 / sqrt(snapshots) (about {needed} snapshots "
                f"for {100 * CG_TOLERANCE:g} % at w = {at_d['value']:g} d). Coarse graining costs "
                f"at most {spent:.2f} s here, nothing against the DEM: choose w for the "
                "resolution needed (d/2 to d; studies.fields: interior means within 1 % up to "
                "w = d) and average snapshots for the noise.")
            continue
        tolerance = TOLERANCES.get(name, 0.05)
        pick = cheapest_converged(rows, tolerance)
        picks[name] = pick["value"]
        if pick is ref:
            bound = min(abs(r["error"]) + RESOLVED * r["noise"] for r in rows[:-1]) \
                if len(rows) > 1 else math.nan
            lines.append(f"- {name}: no cheaper setting is shown to be within "
                         f"{100 * tolerance:g} % of {format_value(ref)} (smallest |error| + "
                         f"{RESOLVED:g} x noise: {100 * bound:.1f} %); "
                         + ("the noise is too large to decide: longer or larger runs are "
                            "needed." if min(r["noise"] for r in rows[:-1]) * RESOLVED
                            > tolerance else "keep the most accurate setting."))
            continue
        saving = ref[cost] / max(pick[cost], 1e-9)
        lines.append(f"- {name}: {format_value(pick)} is the cheapest setting that is, with every "
                     f"more accurate one, within {100 * tolerance:g} % of {format_value(ref)} at "
                     f"about 95 % confidence (error {error_cell(pick)}, noise "
                     f"{100 * pick['noise']:.1f} %), {saving:.1f} x cheaper in "
                     f"{'CPU' if cost == 'cpu_seconds' else 'wall'} time.")
    text = "\n".join(lines)
    if mode == "quick":
        text += ("\n\n(quick mode: small, fast cells at kappa_s = 1e2, I = 1e-2 whose noise hides "
                 "most errors: a smoke test of the machinery, not the recommendation; that "
                 "needs the full mode.)")
    return text, picks
