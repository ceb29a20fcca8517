"""The report of :mod:`studies.accuracy_cost`: the Markdown tables of the sweeps, the
rendering of a study result (``accuracy_cost.md`` with the recommendation, and the figure), and
the reading of a saved ``accuracy_cost.json`` (``--from-json``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from micro.cli import one_line
from micro.validation import InputError
from studies.accuracy_cost.analysis import LABELS, error_cell, format_value, recommendation
from studies.accuracy_cost.figures import plot


def markdown_tables(rows_by_sweep, infos) -> str:
    out = []
    titles = {"time_step": "Time step dt = t_c / N_c: steady tau/sigma",
              "particles": "Particle count: steady tau/sigma",
              "inertial": "Inertial number: steady tau/sigma",
              "stiffness": "Stiffness number: steady tau/sigma",
              "stiffness_cohesion": "Stiffness number: steady-state cohesion c_ss [Pa] "
                                    "(two legs, sigma and 0.3 sigma)",
              "coarse_graining": "Coarse-graining width: local shear stress against the "
                                 "cell's Love-Weber value",
              "fem_mesh": "FEM mesh (split box, associated MC): limit tau"}
    for name, rows in rows_by_sweep.items():
        out.append(f"#### {titles.get(name, name)}\n")
        info = infos.get(name)
        if info:
            out.append(info + "\n")
        if name == "coarse_graining":
            out.append("| w | nodes | rms local / cell value | rms error | mean dev. | wall [s] |")
            out.append("|---|---|---|---|---|---|")
            for r in rows:
                local = "-" if r["reference"] else f"{r['value_measured']:.4g} Pa"
                error = "0 (ref)" if r["reference"] else f"{100 * r['error']:.1f} %"
                out.append(f"| {format_value(r)} | {r['nodes']} | {local} | {error} | "
                           f"{r['mean_deviation']:+.1e} | {r['wall_seconds']:.3f} |")
        elif name == "fem_mesh":
            out.append("| ny | dofs | tau limit [Pa] | error vs finest | error vs Davis | "
                       "drift last 20 % | Newton it. | wall [s] |")
            out.append("|---|---|---|---|---|---|---|---|")
            for r in rows:
                out.append(f"| {r['value']} | {r['ndofs']} | {r['value_measured']:.2f} | "
                           f"{error_cell(r)} | {100 * r['error_vs_davis']:+.2f} % | "
                           f"{100 * r['plateau_drift']:+.2f} % | {r['iterations']} | "
                           f"{r['wall_seconds']:.2f} |")
        else:
            label = LABELS[name.replace("_cohesion", "")][0]
            quantity = "c_ss [Pa]" if name.endswith("cohesion") else "tau/sigma"
            out.append(f"| {label} | dt [s] | steps / strain | {quantity} +- se | error | noise | "
                       f"drift | Z | max overlap / d | wall [s] | CPU [s] |")
            out.append("|---|---|---|---|---|---|---|---|---|---|---|")
            for r in rows:
                q = (f"{r['value_measured']:.0f} +- {r['scatter']:.0f}" if
                     name.endswith("cohesion") else
                     f"{r['value_measured']:.4f} +- {r['scatter']:.4f}")
                overlap = r["max_overlap_over_diameter"]
                overlap = "-" if overlap is None else f"{overlap:.2g}"
                out.append(f"| {format_value(r)} | {r['dt']:.3g} | "
                           f"{r['steps_per_unit_strain']:.3g} | {q} | {error_cell(r)} | "
                           f"{100 * r['noise']:.2f} % | {100 * r['drift']:+.0f} % | "
                           f"{r['coordination']:.2f} | {overlap} | "
                           f"{r['wall_seconds']:.1f} | {r['cpu_seconds']:.1f} |")
        out.append("")
    return "\n".join(out)


def load_saved(path) -> dict:
    """The payload of a saved ``accuracy_cost.json`` (``--from-json``); an InputError naming the
    file if it cannot be read or is not such a payload."""
    try:
        saved = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"--from-json {path}: cannot be read ({one_line(error)})") from None
    except json.JSONDecodeError as error:
        raise InputError(f"--from-json {path}: not valid JSON (line {error.lineno}, column "
                         f"{error.colno}: {error.msg})") from None
    keys = ("mode", "model", "sigma", "executor", "wall_seconds", "sweeps")
    missing = [key for key in keys if not isinstance(saved, dict) or key not in saved]
    if missing or not isinstance(saved["sweeps"], dict) or not all(
            isinstance(rows, list) and rows for rows in saved["sweeps"].values()):
        raise InputError(f"--from-json {path}: not an accuracy_cost.json of this study ("
                         + (f"missing: {', '.join(missing)})" if missing else
                            "its sweeps must map each sweep name to a list of rows)"))
    for rows in saved["sweeps"].values():   # JSON wrote the reference width as "inf"
        for row in rows:
            if isinstance(row, dict) and row.get("value") == "inf":
                row["value"] = math.inf
    return saved


def render(saved: dict, out, cost="wall_seconds") -> tuple[str, dict]:
    """Write accuracy_cost.md and .png of a study result (``saved``, the JSON payload; its
    recommendation and picks are filled in); returns (Markdown text, picks)."""
    rows_by_sweep = saved["sweeps"]
    advice, picks = recommendation(rows_by_sweep, saved["mode"], cost)
    saved["recommendation"], saved["picks"], saved["cost"] = advice, picks, cost
    tables = markdown_tables(rows_by_sweep, saved.get("infos", {}))
    text = (f"# Accuracy against cost ({saved['mode']} mode)\n\n"
            f"Law {saved['model']} (f0 = 5 nN, mu = 0.5) at sigma = {saved['sigma']:g} Pa in the "
            f"periodic simple-shear cell; executor {saved['executor']}; study wall time "
            f"{saved['wall_seconds']:.0f} s; costs in {cost.split('_')[0]} time.\n\n"
            f"{tables}\n## Recommendation\n\n{advice}\n")
    (Path(out) / "accuracy_cost.md").write_text(text)
    plot(rows_by_sweep, Path(out) / "accuracy_cost.png", cost)
    return text, picks
