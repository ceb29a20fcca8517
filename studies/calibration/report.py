"""The report of :mod:`studies.calibration` (``calibration.md``): the table of the
evaluations, the best one, the reach of the target, the resolution, the (f0, kc) line and the
surrogate's sensitivities.
"""

from __future__ import annotations

from studies.calibration.physics import SIGMA_PRE


def _fmt_interval(interval, spec="{:.0f}"):
    return "-" if interval is None else "[" + ", ".join(spec.format(v) for v in interval) + "]"


def markdown(payload) -> str:
    target, best = payload["target"], payload["best"]
    lines = [f"# Calibration to a target yield locus ({payload['mode']} mode)", "",
             f"Target at sigma_pre = {SIGMA_PRE:g} Pa: cohesion {target['cohesion']:.0f} Pa, "
             f"phi_lin {target['phi']:.1f} deg. kc fixed at {payload['kc']:.3g} N/m "
             f"(kappa = {payload['kappa']:.3f}); calibrated f0 and mu. "
             f"Each locus a replicated shear test of {payload['preparations']} packings of "
             f"{payload['particles']} discs ({payload['snapshots']} snapshots each), I = "
             f"{payload['inertial']:g}, kappa_s = {payload['kappa_s']:g}, first seed "
             f"{payload['seed']}; budget {payload['budget']} loci; stop: {payload['stop']}.", "",
             "| # | f0 [nN] | mu | \\|f_min\\| [nN] | phi_lin [deg] | cohesion [Pa] | tau_pre [Pa] "
             "| z_c | z_phi | distance | wall [s] | how chosen |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in payload["evaluations"]:
        if r["ok"]:
            lines.append(
                f"| {r['index']} | {r['f0'] * 1e9:.3g} | {r['mu']:.3g} | "
                f"{r['f_min'] * 1e9:.3g} | {r['phi_lin']:.1f} "
                f"{_fmt_interval(r['phi_lin_interval'], '{:.1f}')} | {r['cohesion']:.0f} "
                f"{_fmt_interval(r['cohesion_interval'])} | {r['preshear'][1]:.0f} | "
                f"{r['z'][0]:+.2f} | {r['z'][1]:+.2f} | {r['distance']:.2f} | "
                f"{r['wall_seconds']:.0f}{' (stored)' if r['reused'] else ''} | {r['note']} |")
        else:
            lines.append(f"| {r['index']} | {r['f0'] * 1e9:.3g} | {r['mu']:.3g} | - | failed | "
                         f"{r['error'][:60]} | - | - | - | - | {r['wall_seconds']:.0f} | "
                         f"{r['note']} |")
    reach = payload["reach"]
    resolution = (f"Student-t over its {best['packings']} packings" if best["per_packing"] else
                  "one packing: four shear points, two degrees of freedom")
    lines += ["", f"Best: #{best['index']}, f0 = {best['f0'] * 1e9:.3g} nN, mu = "
              f"{best['mu']:.3g}: cohesion {best['cohesion']:.0f} Pa "
              f"{_fmt_interval(best['cohesion_interval'])}, phi_lin {best['phi_lin']:.1f} deg "
              f"{_fmt_interval(best['phi_lin_interval'], '{:.1f}')} (95 %); misses "
              f"{best['cohesion'] - target['cohesion']:+.0f} Pa and "
              f"{best['phi_lin'] - target['phi']:+.1f} deg, distance {best['distance']:.2f} "
              f"DEM intervals. |f_min| = {best['f_min'] * 1e9:.3g} nN at the measured "
              f"consolidation force F_N = {best['contact_force'] * 1e9:.3g} nN. Its replicated "
              f"test: control {best['control']['tau']:.0f} Pa "
              f"{_fmt_interval(best['control']['tau_interval'])} against tau_pre "
              f"{best['preshear'][1]:.0f} Pa {_fmt_interval(best['tau_pre_interval'])}; "
              f"flags: {'; '.join(best['flags']) or 'none'}.", "",
              f"Reach: the target locus passes sigma_pre at tau = {reach['target_tau_at_pre']:.0f} "
              f"Pa (tau/sigma = {reach['target_ratio']:.2f}); the evaluations' steady preshear "
              f"tau_pre/sigma_pre ranged {reach['ratio_range'][0]:.2f}-"
              f"{reach['ratio_range'][1]:.2f}; the highest shear point over tau_pre ranged "
              f"{reach['points_over_preshear_range'][0]:.2f}-"
              f"{reach['points_over_preshear_range'][1]:.2f} (above 1: a shear point above the "
              f"preshear point, which a Jenike locus does not allow).", "",
              f"Resolution: the best locus' 95 % half-widths are "
              f"{(best['cohesion_interval'][1] - best['cohesion_interval'][0]) / 2:.0f} Pa and "
              f"{(best['phi_lin_interval'][1] - best['phi_lin_interval'][0]) / 2:.1f} deg "
              f"({resolution}): a match within them says no more than that.", "",
              "Degeneracy: the same |f_min| (so, to first order, the same locus) follows from "
              "every (f0, kc) on the line f0 = (|f_min| - kappa F_N) / (1 + kappa):", "",
              "| kc [N/m] | kappa | f0 [nN] |", "|---|---|---|"]
    for r in payload["degenerate_line"][::3]:
        lines.append(f"| {r['kc']:.3g} | {r['kappa']:.3f} | "
                     f"{r['f0'] * 1e9:.3g} |" if r["f0"] >= 0 else
                     f"| {r['kc']:.3g} | {r['kappa']:.3f} | (< 0: unreachable) |")
    jac, sol = payload["surrogate"]["jacobian"], payload["surrogate"]["solution"]
    lines += ["", f"Surrogate sensitivities (fitted to {payload['surrogate']['used']} loci): "
              f"dc/df0 = {jac[0][0] * 1e-9:.3g} Pa/nN (prior {payload['prior_jacobian'][0][0] * 1e-9:.3g}), "
              f"dc/dmu = {jac[0][1]:.3g} Pa, dphi/df0 = {jac[1][0] * 1e-9:.3g} deg/nN, "
              f"dphi/dmu = {jac[1][1]:.3g} deg (prior {payload['prior_jacobian'][1][1]:.3g}). "
              f"Its own estimate of the target's parameters (all loci averaged through the "
              f"affine model, not a DEM result): f0 = {sol['f0'] * 1e9:.3g} nN, mu = "
              f"{sol['mu']:.3g}, predicted cohesion {sol['predicted_cohesion']:.0f} Pa and "
              f"phi_lin {sol['predicted_phi_lin']:.1f} deg.", "",
              f"Wall time {payload['wall_seconds']:.0f} s in this run ({payload['computed']} "
              f"loci computed, {payload['reused']} reused from `runs/`); the loci took "
              f"{payload['dem_seconds']:.0f} s in all when they were computed.", ""]
    return "\n".join(lines)
