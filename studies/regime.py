"""Study: the regime of the yield-locus measurement - how the cohesion c and the friction angle
phi_lin of one law move when one setting of the replicated shear test changes, against their
combined standard error, and what each setting costs (the accuracy-cost table of the
measurement).

``python -m studies.regime --base DIR --variants DIR [DIR ...] [--law NAME] --out DIR``
(options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

Each DIR is the output folder of one ``python -m studies.yield_locus`` run (its
``results.json``) with one setting changed against the base (a changed protocol step, e.g.
``--max-strain``, is listed among the changes too): the
inertial number I (``--inertial``), the time step's N_c (``--steps-per-contact``), the
stiffness number kappa_s (``--kappa-s``) or the cell size N (``--particles``). For the law
``--law`` (default kc2e8) and every variant this study reads:

* the settings that differ from the base (particles, inertial_number, kappa_s,
  steps_per_contact);
* the cost: the law's summed run time (``wall_seconds`` of results.json, the seconds of its
  preparations and curves, one core each) per packing with a critical state, and its ratio to
  the base's (a locus costs in proportion to its packings, which may differ);
* phi_lin and c with their 95 % intervals (the joint bootstrap over the packings of
  ``studies.yield_locus``) and their differences against the base;
* the combined standard error se = sqrt(se_base^2 + se_variant^2), each se the half width of
  the 95 % interval over z_0.975 = 1.96 (a skewed bootstrap interval is read by its half
  width), and z = difference / se; a variant **holds** if |z| <= HOLD_ERRORS (2) for both
  c and phi_lin. The variants' packings are other trajectories than the base's (another
  regime, the same seeds), so the two estimates are treated as independent.

The cheapest variant that changes a setting and holds (by its cost per packing) is named; if
none is cheaper than the base, the base is the cheapest regime that holds (``cheapest``). A
variant that changes nothing is a repeat (its z shows the scatter between runs), never a
regime. A variant without a locus (no
critical state, a rejected locus) is listed with why, not used. Writes ``regime.json`` and
``regime.md`` (the table) in ``--out``; the last printed line is a JSON headline.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path


from micro.cli import CommandParser, run, writable_folder
from micro.contact.timestep import DEFAULT_STEPS_PER_CONTACT
from micro.validation import ParameterError
from studies.runner import headline, output_folder, write_json

#: the largest |difference| / combined standard error at which a variant holds
HOLD_ERRORS = 2.0
#: z_0.975: a 95 % interval's half width over the standard error
Z95 = 1.959963984540054
#: the settings a variant may change (results.json keys of one law)
SETTINGS = ("particles", "inertial_number", "kappa_s", "steps_per_contact")


def law_entry(folder: Path, law: str) -> dict:
    """The results.json entry of ``law`` in the ``studies.yield_locus`` output ``folder``; a
    missing or unreadable file, or a law not in it, is a ParameterError naming the folder."""
    path = Path(folder) / "results.json"
    try:
        results = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise ParameterError("--base/--variants", str(folder),
                             f"a studies.yield_locus output folder with a readable "
                             f"results.json ({type(error).__name__})") from None
    laws = sorted(name for name, value in results.items()
                  if isinstance(value, dict) and "particles" in value)
    if law not in laws:
        raise ParameterError("--law", law, f"one of the laws of {path}: "
                             f"{', '.join(laws) or 'none'}")
    entry = dict(results[law])
    # a results.json written before ``--steps-per-contact`` existed ran at the default N_c
    entry.setdefault("steps_per_contact", float(DEFAULT_STEPS_PER_CONTACT))
    entry["protocol"] = results.get("protocol", {})
    return entry


def standard_error(interval) -> float:
    """The standard error read from a 95 % interval [lo, hi]: (hi - lo) / (2 z_0.975); NaN
    without an interval."""
    if interval is None or any(v is None or not math.isfinite(v) for v in interval):
        return math.nan
    return (float(interval[1]) - float(interval[0])) / (2.0 * Z95)


def cost_per_packing(entry: dict) -> float:
    """The law's summed run time [core-s] per packing with a critical state."""
    return entry["wall_seconds"] / max(int(entry.get("preparations") or 0), 1)


def compare(base: dict, variant: dict) -> dict:
    """One row of the table: ``variant`` against ``base`` (two results.json law entries)."""
    changed = {key: [base.get(key), variant.get(key)] for key in SETTINGS
               if base.get(key) != variant.get(key)}
    protocols = base["protocol"], variant["protocol"]
    if all(protocols):                  # (older results.json files do not record it)
        changed.update({f"protocol {key}": [protocols[0].get(key), protocols[1].get(key)]
                        for key in sorted(set(protocols[0]) | set(protocols[1]))
                        if key not in SETTINGS
                        and protocols[0].get(key) != protocols[1].get(key)})
    row = {"changed": changed, "wall_seconds": variant["wall_seconds"],
           "cost_per_packing": cost_per_packing(variant),
           "cost_ratio": cost_per_packing(variant) / cost_per_packing(base),
           "preparations": variant.get("preparations")}
    if "phi_lin" not in variant:
        return {**row, "holds": False, "failed": variant.get("failed", "no locus")}
    for key in ("phi_lin", "cohesion"):
        difference = variant[key] - base[key]
        se = math.hypot(standard_error(base[f"{key}_ci"]), standard_error(variant[f"{key}_ci"]))
        row[key] = {"value": variant[key], "ci": variant[f"{key}_ci"], "difference": difference,
                    "combined_standard_error": se, "z": difference / se if se > 0 else math.nan}
    row["holds"] = all(abs(row[key]["z"]) <= HOLD_ERRORS for key in ("phi_lin", "cohesion"))
    return row


def markdown(law: str, base: dict, rows: list[dict], names: list[str]) -> str:
    lines = [f"| {law}: run | changed | cost per packing [core-s] (x base) | packings | phi_lin [deg] "
             "| d phi_lin / se | c [Pa] | d c / se | holds |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines.append(f"| base | - | {cost_per_packing(base):.0f} (1.00) | {base.get('preparations')} "
                 f"| {base['phi_lin']:.1f} | - | {base['cohesion']:.0f} | - | - |")
    for name, row in zip(names, rows):
        changed = ", ".join(f"{key} {a} -> {b}" for key, (a, b) in row["changed"].items())
        head = (f"| {name} | {changed or 'nothing (a repeat)'} | {row['cost_per_packing']:.0f} "
                f"({row['cost_ratio']:.2f}) | {row['preparations']} ")
        if "failed" in row:
            lines.append(head + f"| no locus: {row['failed']} | | | | no |")
            continue
        phi, c = row["phi_lin"], row["cohesion"]
        lines.append(head + f"| {phi['value']:.1f} | {phi['z']:+.2f} | {c['value']:.0f} "
                     f"| {c['z']:+.2f} | {'yes' if row['holds'] else 'no'} |")
    return "\n".join(lines)


def main(argv=None):
    arguments = CommandParser("python -m studies.regime", __doc__.splitlines()[0])
    arguments.add_argument("--out", type=writable_folder, default=Path("results/regime"),
                           help="output folder")
    arguments.add_argument("--base", type=Path, required=True,
                           help="the studies.yield_locus output folder of the base regime")
    arguments.add_argument("--variants", type=Path, nargs="+", required=True,
                           help="studies.yield_locus output folders, each with one setting "
                                "changed against the base")
    arguments.add_argument("--law", default="kc2e8",
                           help="the law compared (a key of the results.json files; default: "
                                "%(default)s)")
    options = arguments.parse_args(argv)
    base = law_entry(options.base, options.law)
    if "phi_lin" not in base:
        raise ParameterError("--base", str(options.base),
                             f"a folder whose {options.law} has a locus (it has none: "
                             f"{base.get('failed', 'no locus')})")
    variants = [law_entry(folder, options.law) for folder in options.variants]
    rows = [compare(base, variant) for variant in variants]
    names = [folder.name for folder in options.variants]
    holding = [(row["cost_per_packing"], name) for name, row in zip(names, rows)
               if row["holds"] and row["changed"]]
    cheaper = [item for item in holding if item[0] < cost_per_packing(base)]
    cheapest = min(cheaper)[1] if cheaper else "base"
    table = markdown(options.law, base, rows, names)
    out = output_folder(options.out, ("regime.json", "regime.md"))
    write_json(out / "regime.json", {
        "law": options.law, "base": str(options.base), "hold_errors": HOLD_ERRORS,
        "base_entry": {key: base.get(key) for key in
                       (*SETTINGS, "wall_seconds", "preparations", "phi_lin", "phi_lin_ci",
                        "cohesion", "cohesion_ci")},
        "variants": {name: row for name, row in zip(names, rows)}, "cheapest": cheapest})
    (out / "regime.md").write_text(table + "\n")
    print(table)
    print(f"cheapest regime that holds: {cheapest}; wrote {out}/regime.json, regime.md")
    headline({"cheapest": cheapest, "holds": {name: row["holds"]
                                              for name, row in zip(names, rows)}})
    return rows


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.regime"))
