"""Study: the force-overlap diagram of the contact law (Figure 1 of the original study).

``python -m studies.contact_law [--quick] [--out DIR]`` (exit statuses: ``docs/cli.md``)

For each Table 1 preset (and, for illustration, the k2(delta_max) variant with a plastic flow
limit) one contact is driven through a loading-unloading-reloading cycle that visits every
branch: virgin loading to delta_1, unloading into the adhesive branch, reloading past delta_1
(virgin loading again) to delta_2, unloading to separation. Writes ``contact_law.png``,
``contact_law.json`` (the branches visited and the closed-form checks of delta_0, delta_min and
f_min per preset) and ``contact_law.h5`` (the paths). Forces in N, overlaps in m.
"""

from __future__ import annotations

import sys

import h5py
import matplotlib.pyplot as plt
import numpy as np

from micro.cli import run
from micro.contact import (BRANCH_NAMES, LudingParameters, force_free_overlap,
                           maximal_attraction, minimum_overlap, normal_force_path, table1_preset)
from studies.runner import by_mode, headline, output_folder, parser, write_json

A12 = 3e-6  # two 3 um particles [m]


def cycle(delta_1: float, delta_2: float, points: int) -> np.ndarray:
    """0 -> delta_1 -> 0.1 delta_1 -> delta_2 -> 0 (then one separated point)."""
    legs = [np.linspace(0.0, delta_1, points), np.linspace(delta_1, 0.1 * delta_1, points),
            np.linspace(0.1 * delta_1, delta_2, points), np.linspace(delta_2, 0.0, points)]
    return np.concatenate(legs + [[-0.05 * delta_1]])


def cases():
    """(label, parameters, delta_1, delta_2): forces of ~100-200 nN, as at a few kPa."""
    result = [(f"Table 1 sim {i + 1}: {name} (k1={p.k1:.0e}, k2={p.k2:.0e}, kc={p.kc:.0e})",
               p, 1e-15, 2e-15)
              for i, (name, p) in enumerate((name, table1_preset(name).normal)
                                            for name in ("hooke", "cohesive_kc2e8",
                                                         "cohesive_kc8e8"))]
    plastic = LudingParameters(k1=1e8, k2=5e8, kc=4e8, f0=5e-9, phi_f=2e-10)
    star = plastic.plastic_flow_limit(A12)
    result.append(("k2(delta_max) with plastic flow limit (k2_hat = 5 k1, phi_f = 2e-10)",
                   plastic, 0.5 * star, 1.6 * star))
    return result


def main(argv=None):
    options = parser("python -m studies.contact_law", __doc__.splitlines()[0],
                     "results/contact_law").parse_args(argv)
    out = output_folder(options.out)
    points = by_mode(options, 400, 100)
    figure, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    report = {}
    with h5py.File(out / "contact_law.h5", "w") as handle:
        for axis, (label, params, delta_1, delta_2) in zip(axes.ravel(), cases()):
            overlaps = cycle(delta_1, delta_2, points)
            state = normal_force_path(params, overlaps, A12, full_state=True)
            group = handle.create_group(label.split(":")[0].replace(" ", "_"))
            group["overlap"], group["force"], group["branch"] = overlaps, state.force, state.branch
            group.attrs["parameters"] = repr(params)
            contact = overlaps > 0
            for code in sorted(set(state.branch[contact].tolist())):
                mask = contact & (state.branch == code)
                axis.plot(overlaps[mask] * 1e15, state.force[mask] * 1e9, ".", ms=2.5,
                          label=BRANCH_NAMES[code])
            axis.plot(overlaps[contact] * 1e15, state.force[contact] * 1e9, "-", lw=0.6,
                      color="0.4")
            envelope = np.linspace(0, delta_2, 50)
            axis.plot(envelope * 1e15, (params.k1 * envelope - params.f0) * 1e9, "k--", lw=0.7,
                      label="$k_1\\delta - f_0$")
            adhesive = np.linspace(0, 1.5 * float(minimum_overlap(params, delta_2, A12)) or
                                   0.2 * delta_2, 20)
            axis.plot(adhesive * 1e15, (-params.kc * adhesive - params.f0) * 1e9, "k:", lw=0.7,
                      label="$-k_c\\delta - f_0$")
            axis.axhline(0, color="0.7", lw=0.5)
            axis.set_title(label, fontsize=8.5)
            axis.set_xlabel("overlap $\\delta$ [fm]")
            axis.set_ylabel("normal force $f_n$ [nN]")
            axis.legend(fontsize=6.5, loc="upper left")
            # closed-form checks at the first unloading from delta_1
            delta_0 = float(force_free_overlap(params, delta_1, A12))
            delta_min = float(minimum_overlap(params, delta_1, A12))
            # (Hooke: delta_min = 0, the contact ends there; probe just inside it)
            probe = delta_min if delta_min > 0 else 1e-12 * delta_1
            check = normal_force_path(params, np.array([delta_1, delta_0, probe]), A12,
                                      full_state=True)
            report[label] = {
                "branches_visited": sorted(BRANCH_NAMES[c] for c in
                                           set(state.branch[contact].tolist())),
                "delta_0": delta_0, "delta_min": delta_min,
                "f_min_closed_form": float(maximal_attraction(params, delta_1, A12)),
                "f_min_path": float(check.force[2]),
                "f_hys_at_delta_0_path": float(check.hysteretic_force[1]),
                "min_force_along_cycle": float(state.force.min()),
            }
    figure.suptitle("Luding's elasto-plastic adhesive contact law with constant adhesion $f_0$",
                    fontsize=11)
    figure.savefig(out / "contact_law.png", dpi=130)
    plt.close(figure)
    write_json(out / "contact_law.json", report)
    print(f"wrote {out}/contact_law.png, contact_law.json, contact_law.h5")
    headline({label.split(":")[0]: values["f_min_path"] for label, values in report.items()})
    return report


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.contact_law"))
