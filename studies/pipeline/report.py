"""Figures and the report (Markdown, and HTML with the figures embedded) of the pipeline."""

from __future__ import annotations

import base64
import html
import math
import mimetypes
from pathlib import Path
from urllib.parse import unquote

import matplotlib.pyplot as plt
import numpy as np
from markdown_it import MarkdownIt

from homogenize.fabric import anisotropy
from micro.contact import LudingParameters, normal_force_path, overlap_at_preload
from micro.contact.closed_form import force_free_overlap, minimum_overlap

EXPERIMENT = {"phi": 26.0, "cohesion": 3090.0}    # TiO2 yield locus of the original study


def contact_law_figure(fit, sets, force, path) -> None:
    """Normal force against overlap of the fitted laws (central, low, high): loading to the
    typical contact force F_N, unloading to the pull-off and back to separation."""
    figure, axis = plt.subplots(figsize=(6, 4.2), constrained_layout=True)
    for k, s in enumerate(sets):
        law = LudingParameters(k1=fit.k1, k2=fit.k2, kc=s.kc, f0=s.f0, phi_f=fit.phi_f)
        top = float(overlap_at_preload(law, force, fit.a12))
        low = float(minimum_overlap(law, top, fit.a12))
        free = float(force_free_overlap(law, top, fit.a12)) if law.kc > 0 else low
        end = min(low, free) - 0.05 * top
        overlaps = np.concatenate([np.linspace(0, top, 80), np.linspace(top, end, 120)])
        f = normal_force_path(law, overlaps, fit.a12)
        axis.plot(overlaps * 1e9, f * 1e9, color=f"C{k}", lw=1.4 if s.role == "central" else 0.9,
                  label=f"{s.role}: f0 = {s.f0 * 1e9:.2f} nN, kc = {s.kc:.3g} N/m")
    axis.axhline(0, color="k", lw=0.5)
    axis.set_xlabel("overlap delta [nm]")
    axis.set_ylabel("normal force f_n [nN] (repulsion > 0)")
    axis.set_title(f"Fitted Luding law, loaded to F_N = {force * 1e9:.1f} nN", fontsize=10)
    axis.legend(fontsize=7)
    figure.savefig(path, dpi=120)
    plt.close(figure)


def shear_curves_figure(chains, tests, path) -> None:
    """Preshear tau against shear strain of every packing of every set (``tests``: their
    :class:`studies.pipeline.runs.ReplicatedRuns`), with the strain at which each reached its
    critical state."""
    figure, axis = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    for k, (chain, runs) in enumerate(zip(chains, tests)):
        for j, pre in enumerate(runs.good):
            steady = pre["steady"]
            strain, tau = np.asarray(steady["strain"]), np.asarray(steady["tau"]) / 1e3
            axis.plot(strain, tau, color=f"C{k}", lw=0.7,
                      label=chain["set"]["role"] if j == 0 else None)
            at = pre["critical"]["strain"]
            axis.plot(at, np.interp(at, strain, tau), "o", color=f"C{k}", ms=4)
    axis.set_xlabel("shear strain gamma")
    axis.set_ylabel("shear stress tau [kPa]")
    axis.set_title("Preshear of every packing to its critical state (dots: accepted)",
                   fontsize=10)
    if axis.get_legend_handles_labels()[0]:
        axis.legend(fontsize=8)
    figure.savefig(path, dpi=120)
    plt.close(figure)


def _circle(axis, centre, radius, **style):
    angle = np.linspace(0, np.pi, 100)
    axis.plot((centre + radius * np.cos(angle)) / 1e3, radius * np.sin(angle) / 1e3, **style)


def yield_locus_figure(chains, band, sigma_pre, path) -> None:
    """Yield loci of all chains with the band, the DEM points and the central Mohr circles."""
    figure, axis = plt.subplots(figsize=(7.2, 5), constrained_layout=True)
    sigma = np.asarray(band["sigma"])
    if "low" in band:
        axis.fill_between(sigma / 1e3, np.asarray(band["low"]) / 1e3,
                          np.asarray(band["high"]) / 1e3, color="C0", alpha=0.2,
                          label=f"envelope of the parameter sets' loci ({band['loci']} of "
                                f"{band['of']})")
    for k, chain in enumerate(chains):      # the shear points of rejected loci, as open marks
        if chain.get("locus") is None and chain["test"].get("points"):
            done = np.array([(p["sigma"], p["tau"]) for p in chain["test"]["points"]]) / 1e3
            if done.size:
                axis.plot(done[:, 0], done[:, 1], "o", mfc="none", color=f"C{k}", ms=5,
                          label=f"{chain['set']['role']}: points (no locus)")
    for k, chain in enumerate(chains):
        locus = chain.get("locus")
        if locus is None:
            continue
        tau = locus["cohesion"] + sigma * math.tan(math.radians(locus["phi_lin"]))
        axis.plot(sigma / 1e3, tau / 1e3, color=f"C{k}", lw=1.5 if k == 0 else 0.8,
                  label=f"{chain['set']['role']}: phi_lin = {locus['phi_lin']:.1f} deg, "
                        f"c = {locus['cohesion']:.0f} Pa")
        points = np.array(locus["shear_points"])
        axis.plot(points[:, 0] / 1e3, points[:, 1] / 1e3, "o", color=f"C{k}", ms=4)
        axis.plot(locus["preshear"][0] / 1e3, locus["preshear"][1] / 1e3, "s", color=f"C{k}")
        if k == 0:
            _circle(axis, locus["mohr_centre"], locus["mohr_radius"], color="k", lw=0.8,
                    label=f"steady-state circle, sigma_1 = {locus['sigma_1']:.0f} Pa")
            _circle(axis, 0.5 * locus["sigma_c"], 0.5 * locus["sigma_c"], color="k", ls="--",
                    lw=0.8, label=f"unconfined circle, sigma_c = {locus['sigma_c']:.0f} Pa")
    tau_exp = EXPERIMENT["cohesion"] + sigma * math.tan(math.radians(EXPERIMENT["phi"]))
    axis.plot(sigma / 1e3, tau_exp / 1e3, "k:", label="TiO2 experiment (phi_i = 26 deg, "
                                                     "tau_c = 3.09 kPa)")
    axis.set_xlim(0, 1.7 * sigma_pre / 1e3)
    axis.set_ylim(0, None)
    axis.set_xlabel("normal stress sigma [kPa]")
    axis.set_ylabel("shear stress tau [kPa]")
    axis.set_title("Yield locus at sigma_pre = {:.1f} kPa".format(sigma_pre / 1e3), fontsize=10)
    axis.legend(fontsize=7, loc="upper left")
    figure.savefig(path, dpi=120)
    plt.close(figure)


def field_maps_figure(fields, path) -> None:
    """Solid fraction, sigma_yy, shear stress and fabric anisotropy of the presheared cell."""
    grid = fields.grid
    extent = [grid.origin[0], grid.origin[0] + grid.spacing[0] * (grid.shape[0] - 1),
              grid.origin[1], grid.origin[1] + grid.spacing[1] * (grid.shape[1] - 1)]
    stress = np.asarray(fields.stress)
    fabric = np.asarray(fields.fabric)
    aniso = np.full(grid.shape, np.nan)
    for index in np.ndindex(*grid.shape):
        if np.all(np.isfinite(fabric[index])) and np.trace(fabric[index]) > 0:
            aniso[index] = anisotropy(fabric[index]).magnitude
    maps = {"solid fraction": np.asarray(fields.solid_fraction),
            "sigma_yy [Pa]": stress[..., 1, 1], "shear stress -sigma_xy [Pa]": -stress[..., 0, 1],
            "fabric anisotropy": aniso}
    figure, axes = plt.subplots(1, 4, figsize=(14, 3.6), constrained_layout=True)
    for axis, (title, values) in zip(axes, maps.items()):
        image = axis.imshow(np.asarray(values).T, origin="lower",
                            extent=[e * 1e6 for e in extent], aspect="equal")
        axis.set_title(title, fontsize=9)
        axis.set_xlabel("x [um]")
        axis.set_ylabel("y [um]")
        figure.colorbar(image, ax=axis, shrink=0.8)
    figure.suptitle("Coarse-grained fields of the presheared periodic cell (central law)",
                    fontsize=10)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def _value(x, digits=3):
    if x is None:
        return "n/a"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(v, digits) for v in x) + "]"
    if isinstance(x, str):
        return x
    return f"{x:.{digits}g}"


def _outcome(results: dict) -> list[str]:
    """The report's first section: whether the chain ran through, and every gap and why."""
    lines = ["## Outcome", ""]
    if not results["failures"]:
        lines += ["Every stage ran: all DEM runs finished, every parameter set gave a yield "
                  "locus, the continuum prediction held.", ""]
    else:
        lines += ["The chain ran to the end; these stages left gaps (physical outcomes, "
                  "reported, not errors):", "", "| stage | what | why |", "|---|---|---|"]
        lines += [f"| {f['stage']} | {f['what']} | {f['why']} |" for f in results["failures"]]
        lines.append("")
    if results["data_warnings"]:
        lines += ["Warnings on the input data:", ""]
        lines += [f"* {w}" for w in results["data_warnings"]]
        lines.append("")
    return lines


def _adhesion_effect(band: dict) -> str:
    effect = band["adhesion_effect"]
    if "why" in effect:
        return f"Effect of the adhesion uncertainty: not tested ({effect['why']})."
    verdict = ("resolved: the adhesion uncertainty moves the locus by more than the DEM scatter"
               if effect["resolved"] else
               "not resolved: with these packings the DEM scatter of a locus exceeds what the "
               "adhesion uncertainty changes, so the envelope below is DEM scatter, not an "
               "adhesion band (larger cells or more packings would resolve it: the scatter "
               "falls about like one over the square root of the particle count)")
    return (f"Effect of the adhesion uncertainty: the shear points of the high set lie "
            f"{effect['difference']:.0f} +- {effect['standard_error']:.0f} Pa above those of "
            f"the low set at the same normal stresses (mean and standard error over "
            f"{effect['pairs']} packings of each packing's mean difference; the same seed is "
            f"the same initial packing in every set; paired t-test p = "
            f"{effect['p_value']:.2g}): **{verdict}**.")


def _envelope(band: dict) -> str:
    if "cohesion_range" not in band:
        return "Envelope of the loci: none (no parameter set gave a locus)."
    return (f"Envelope of the {band['loci']} loci (of {band['of']} sets): cohesion "
            f"{band['cohesion_range'][0]:.0f} - {band['cohesion_range'][1]:.0f} Pa, sigma_c "
            f"{band['sigma_c_range'][0]:.0f} - {band['sigma_c_range'][1]:.0f} Pa, ffc "
            f"{_value(band['ffc_range'])}.")


def _continuum_section(continuum: dict) -> list[str]:
    lines = ["## 4. Continuum prediction (FEM biaxial against DEM biaxial boxes)", ""]
    parameters = continuum["parameters"]
    if continuum["why_not"] and not continuum["predictions"]:
        return lines + [f"Not run: {continuum['why_not']}. Prediction: **not made**.", ""]

    def ci(values, digits=0):
        return "[-]" if values is None else f"[{values[0]:.{digits}f}, {values[1]:.{digits}f}]"

    lines += [f"From the central law's replicated shear test ({parameters['n_units']} "
              f"{parameters['units']}): c_h = {parameters['c_h']:.0f} {ci(parameters['c_h_ci'])} "
              f"Pa, phi_h = {parameters['phi_h']:.1f} {ci(parameters['phi_h_ci'], 1)} deg, "
              f"psi = {parameters['psi']:.1f} {ci(parameters['psi_ci'], 1)} deg at failure; "
              f"Mohr-Coulomb c = {parameters['c']:.0f} {ci(parameters['c_ci'])} Pa, phi = "
              f"{parameters['phi']:.1f} deg ({parameters['reading']}). The FEM biaxial "
              f"predicts the peak sigma_1 of DEM biaxial boxes of the same law that it never "
              f"saw (docs/cross_scale.md).", "",
              "| sigma_3 [Pa] | DEM peak sigma_1 [Pa] | FEM prediction [Pa] | FEM - DEM | "
              "accepted | holds |", "|---|---|---|---|---|---|"]
    for p in continuum["predictions"]:
        if "failed" in p:
            lines.append(f"| {p['sigma_3']:.0f} | no prediction: {p['failed']} | | | | |")
            continue
        lines.append(f"| {p['sigma_3']:.0f} | {p['dem']:.0f} {ci(p['dem_ci'])} | "
                     f"{p['fem']:.0f} {ci(p['fem_ci'])} | "
                     f"{100 * p['relative_difference']:+.0f} % | "
                     f"+-{100 * p['tolerance']:.0f} % | {'yes' if p['passed'] else 'no'} |")
    loose = [p for p in continuum["predictions"] if p.get("tolerance", 0.0) > 0.5]
    note = (f" {len(loose)} of the predictions accept a difference of more than half the DEM "
            f"value: too few or too small DEM boxes to tell a good prediction from a bad one "
            f"there." if loose else "")
    return lines + ["", f"Prediction: **{'HOLDS' if continuum['passed'] else 'FAILS'}**."
                    + note, ""]


def markdown(results: dict, figures: dict, folder: Path) -> str:
    """The report as Markdown; ``figures`` maps a caption to a file name in ``folder``; a
    figure that is not there is named as missing."""
    fit = results["afm"]["fit"]
    lines = [f"# Pipeline report: {results['afm']['source_name']}", "",
             f"Mode: **{results['mode']}**. {results['mode_note']}", "",
             f"Status: **{results['status']}**. Wall time {results['wall_seconds']:.0f} s (DEM "
             f"runs computed: {results['runs']['computed']}, reused from `runs/`: "
             f"{results['runs']['reused']}).", ""]
    lines += _outcome(results)
    lines += ["## 1. AFM fit", "",
              f"f0 = {fit['f0'] * 1e9:.3g} nN {_value([v * 1e9 for v in fit['f0_interval']])}, "
              f"kc = {fit['kc']:.3g} N/m {_value(fit['kc_interval'])}, kappa = {fit['kappa']:.3g} "
              f"(95 % intervals; k1 = {fit['k1']:.3g}, k2 = {fit['k2']:.3g} N/m assumed; "
              f"uncertainty {fit['uncertainty']}).", "",
              "## 2. Parameter sets carried through", "",
              results["uncertainty"]["method"], "",
              "| set | f0 [nN] | kc [N/m] | pull-off at F_N [nN] | phi_lin [deg] | cohesion [Pa] "
              "| sigma_c [Pa] | sigma_1 [Pa] | ffc |", "|---|---|---|---|---|---|---|---|---|"]
    for chain in results["chains"]:
        s, locus = chain["set"], chain.get("locus")
        row = f"| {s['role']} | {s['f0'] * 1e9:.3g} | {s['kc']:.3g} | {s['pull_off'] * 1e9:.3g} |"
        if locus is None:
            row += f" no locus: {chain['error']} | | | | |"
        else:
            row += (f" {locus['phi_lin']:.1f} | {locus['cohesion']:.0f} "
                    f"{_value(locus['cohesion_interval'])} | {locus['sigma_c']:.0f} | "
                    f"{locus['sigma_1']:.0f} | {_value(locus['ffc'])} |")
        lines.append(row)
    band = results["band"]
    conjugate = ("" if band["conjugate_deviation"] is None else
                 f" The conjugate sets, whose pull-off equals the central one, deviate from its "
                 f"shear stresses by up to {band['conjugate_deviation']:.0f} Pa on average: the "
                 f"DEM noise seen directly.")
    lines += ["", _adhesion_effect(band) + conjugate + " " + _envelope(band), "",
              "## 3. DEM runs", "",
              "Per set a replicated shear test on the periodic cell (docs/physics.md section 8): "
              "packings presheared to a critical state, the shear points and a control at "
              "sigma_pre from snapshots of it; intervals 95 % over the packings.", "",
              "| set | packings | sigma_pre [Pa] | tau_pre [Pa] | control tau [Pa] | critical "
              "at strain | I | kappa_s | Bond number | worker time [s] | flags |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for chain in results["chains"]:
        t = chain["test"]
        packings = f"{t['preparations']} of {t['preparations'] + len(t['failed_preparations'])}"
        if "tau_pre" not in t:
            lines.append(f"| {chain['set']['role']} | {packings} | failed: {t['failed']} "
                         f"| | | | | | | | |")
            continue
        g = t["dimensionless_groups"]
        lines.append(f"| {chain['set']['role']} | {packings} | {t['sigma_pre']:.0f} | "
                     f"{t['tau_pre']:.0f} {_value(t['tau_pre_ci'], 4)} | "
                     f"{t['control']['tau']:.0f} {_value(t['control']['tau_ci'], 4)} | "
                     f"{_value(t['steady_strains'], 2)} | {g['inertial_number']:.2g} | "
                     f"{g['stiffness_number']:.3g} | {g['bond_number']:.3g} | "
                     f"{t['wall_seconds']:.0f} | {'; '.join(t['flags']) or 'none'} |")
    scaling = results["scaling"]
    if scaling is not None:
        lines += ["", f"Scaling (docs/dem.md, micro.scenes.scaling): stiffness scaled by "
                  f"{scaling['stiffness_factor']:.3g} to kappa_s = {scaling['kappa_s']:.3g} "
                  f"(physical {scaling['kappa_s_physical']:.3g}); lab-equivalent drive "
                  f"{scaling['lab_velocity_mm_per_min']:.3g} mm/min.", ""]
    lines += _continuum_section(results["continuum"])
    lines += ["## Figures", ""]
    for caption, name in figures.items():
        lines += [f"### {caption}", ""]
        lines += [f"![{caption}]({name})" if (Path(folder) / name).exists() else
                  f"Missing figure: `{name}` was not produced (see Outcome)."]
        lines.append("")
    lines += ["## Files", ""] + [f"* `{name}`: {what}" for name, what in results["files"].items()]
    return "\n".join(lines) + "\n"


def html_page(text: str, folder: Path) -> str:
    """A self-contained HTML page of the Markdown ``text``, rendered by markdown-it-py
    (CommonMark plus tables; raw HTML in the text is escaped, not passed through).

    Every image is embedded as a base64 data URI (``data:image/png;base64,...`` for PNG), so
    the page needs no other file; an image whose file is not in ``folder`` becomes the text
    "Missing figure: <code>NAME</code> was not produced." (a paragraph of its own when the
    image stood alone on its line, as the report's figures do)."""
    folder = Path(folder)
    parser = MarkdownIt("commonmark", {"html": False}).enable("table")

    def image(renderer, tokens, index, options, env):
        token = tokens[index]
        name = unquote(str(token.attrGet("src") or ""))
        path = folder / name
        if not name or "://" in name or not path.is_file():
            return f"Missing figure: <code>{html.escape(name)}</code> was not produced."
        mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        alt = renderer.renderInlineAsText(token.children or [], options, env)
        return (f'<img alt="{html.escape(alt)}" src="data:{mime};base64,{data}" '
                f'style="max-width:100%">')

    parser.add_render_rule("image", image)
    body = parser.render(text)
    style = ("body{font-family:sans-serif;max-width:60em;margin:auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #999;padding:2px 6px;font-size:90%}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Pipeline report</title>"
            f"<style>{style}</style></head><body>\n" + body + "</body></html>\n")
