"""The records and the table of :mod:`studies.shear_porosity`: the shear records in HDF5
(``shear_porosity.h5``) and the Markdown table of the results.
"""

from __future__ import annotations

import h5py

from studies.shear_porosity.preparation import SIGMA


def state_name(result) -> str:
    """The run's state in file and group names: ``eps_0.16`` (a target porosity) or
    ``psi-0.02`` (a state parameter)."""
    state = result["state"]
    return state if state.startswith("psi") else f"eps_{state}"


def write_records(results, path):
    with h5py.File(path, "w") as handle:
        handle.attrs["sigma_N"] = SIGMA
        handle.attrs["units"] = ("SI: m, Pa, s, m/s; volumetric_strain, porosity, friction: [-]; "
                                 "velocity_profile: time-averaged slab means over the window")
        for r in results:
            group = handle.create_group(f"{r['preset']}/{state_name(r)}/seed_{r['seed']}")
            for key, values in r["_record"].items():
                group[key] = values
            for key, values in r["_profile"].items():
                group[f"velocity_profile/{key}"] = values
            for key in ("mu_prep", "behaviour", "sigma_lid_mean", "band_centre",
                        "band_height", "y_gap", "diameter", "width"):
                group.attrs[key] = r[key]
            for key, value in r["consolidated"].items():
                group.attrs[f"consolidated_{key}"] = value
            group.attrs["scene"] = r["_engine"].scene.to_json()


def markdown(results) -> str:
    lines = ["| preset | state: target eps | seed | eps_int (eps_cell) reached | mu_prep | sigma_lid [Pa] "
             "| sigma_split walls / slab [Pa] | tau peak / end [Pa] | tau/sigma_lid "
             "| tau/sigma split | eps_v end [%] | behaviour | y_c - y_gap, h_0.9 [d] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        c, e = r["consolidated"], r["end"]
        lines.append(
            f"| {r['preset']} | {r['target_porosity']:.2f}"
            f"{'' if not r['state'].startswith('psi') else ' (' + r['state'] + ')'} | {r['seed']} "
            f"| {c['interior_porosity']:.3f} "
            f"({c['cell_porosity']:.3f}) | {r['mu_prep']:.3g} | {r['sigma_lid_mean']:.0f} "
            f"| {r['split_sigma_walls']:.0f} / {r['split_sigma_slab']:.0f} "
            f"| {r['tau_peak']:.0f} / {e['tau']:.0f} "
            f"| {e['tau_over_sigma_lid']:.2f} | {e['friction_split']:.2f} "
            f"| {100 * r['measures']['volumetric_strain_end']:+.1f} | {r['behaviour']} "
            f"| {(r['band_centre'] - r['y_gap']) / r['diameter']:+.1f}, "
            f"{r['band_height'] / r['diameter']:.1f}{'' if r['band_resolved'] else ' (spread)'} |")
    return "\n".join(lines)
