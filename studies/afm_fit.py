"""Study: fit AFM pull-off data to the adhesion parameters f0 and kc of the Luding law.

``python -m studies.afm_fit [--data FILE.csv] [--k1 K1 --k2 K2] [--out DIR]``
(options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

Defaults: the shipped synthetic TiO2-like sample (:mod:`micro.afm.sample`) with the Table 1
stiffnesses k1 = 1e8, k2 = 2e8 N/m. Writes ``afm_fit.png`` (data with error bars, the fitted
Tomas line and its 95 % confidence band, the implied kc and f0), ``afm_fit.json`` (the fit,
its intervals and diagnostics, the granular Bond number at the reference stress) and
``afm_fit.h5`` (data and fitted curve). The last printed line is a JSON object with f0, kc,
kappa and their intervals.
"""

from __future__ import annotations

import sys

import h5py
import matplotlib.pyplot as plt
import numpy as np

from micro.afm import PullOffData, fit_pull_off, load_sample, read_pull_off_csv
from micro.afm.sample import TRUTH, sample_path
from micro.cli import input_file, real, run
from micro.contact import groups
from studies.runner import by_mode, headline, output_folder, parser, write_json


def bond_number(fit, sigma: float, diameter: float, thickness: float) -> dict:
    """Granular Bond number Bo = |f_min| / (sigma d L_z) of the fitted law at the typical contact
    force sigma d L_z of a 2D packing under the normal stress sigma [Pa] (docs/physics.md
    section 2): :func:`micro.contact.groups.bond_number`, the definition the scene audit gives
    every DEM run too. ``f_min`` [N] < 0 is the maximal attraction there
    (:func:`micro.contact.groups.pull_off`, with the fit's a12 when it has phi_f)."""
    params = fit.contact_parameters()
    typical_force = groups.typical_contact_force(sigma, diameter, thickness)
    f_min = -float(groups.pull_off(params, typical_force, fit.a12))
    return {"sigma": sigma, "diameter": diameter, "thickness": thickness,
            "typical_contact_force": typical_force, "f_min": f_min,
            "bond_number": float(groups.bond_number(params, sigma, diameter, thickness,
                                                    fit.a12))}


def plot(fit, path, title):
    data = fit.data
    nano = 1e9
    figure, (axis, log_axis) = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True,
                                            gridspec_kw={"width_ratios": [1.4, 1]})
    axis.errorbar(data.preload * nano, data.pull_off * nano,
                  xerr=None if data.preload_sigma is None else data.preload_sigma * nano,
                  yerr=None if data.pull_off_sigma is None else data.pull_off_sigma * nano,
                  fmt="o", ms=4, capsize=2, color="0.2", label="AFM data")
    preload = np.linspace(0.0, 1.05 * data.preload.max(), 200)
    low, high = fit.band(preload)
    axis.fill_between(preload * nano, low * nano, high * nano, color="C0", alpha=0.25,
                      label=f"{fit.confidence:.0%} confidence band")
    axis.plot(preload * nano, fit.predict(preload) * nano, color="C0",
              label=r"fit $|f_{pull}| = (1+\kappa) f_0 + \kappa F_N$")
    text = (f"$f_0$ = {fit.f0 * nano:.2f} nN [{fit.f0_interval[0] * nano:.2f}, "
            f"{fit.f0_interval[1] * nano:.2f}]\n"
            f"$\\kappa$ = {fit.kappa:.3f} [{fit.kappa_interval[0]:.3f}, "
            f"{fit.kappa_interval[1]:.3f}]\n"
            f"$k_c$ = {fit.kc:.3g} N/m [{fit.kc_interval[0]:.3g}, {fit.kc_interval[1]:.3g}]\n"
            f"($k_1$ = {fit.k1:.3g}, $k_2$ = {fit.k2:.3g} N/m; uncertainties {fit.uncertainty})")
    axis.text(0.03, 0.97, text, transform=axis.transAxes, va="top", fontsize=8.5,
              bbox=dict(facecolor="white", alpha=0.8, edgecolor="0.8"))
    axis.set_xlabel("preload $F_N$ [nN]")
    axis.set_ylabel("pull-off force $|f_{pull}|$ [nN]")
    axis.set_title(title, fontsize=10)
    axis.legend(loc="lower right", fontsize=8)
    # log-log view: the intercept (1 + kappa) f0 shows at small preloads
    log_preload = np.geomspace(0.3 * data.preload.min(), 1.5 * data.preload.max(), 200)
    log_low, log_high = fit.band(log_preload)
    log_axis.errorbar(data.preload * nano, data.pull_off * nano,
                      yerr=None if data.pull_off_sigma is None else data.pull_off_sigma * nano,
                      fmt="o", ms=3, capsize=2, color="0.2")
    log_axis.fill_between(log_preload * nano, np.maximum(log_low, 1e-30) * nano,
                          log_high * nano, color="C0", alpha=0.25)
    log_axis.plot(log_preload * nano, fit.predict(log_preload) * nano, color="C0")
    log_axis.axhline((1 + fit.kappa) * fit.f0 * nano, color="C1", ls="--", lw=0.8,
                     label=r"$(1+\kappa) f_0$ (zero preload)")
    log_axis.set_xscale("log")
    log_axis.set_yscale("log")
    log_axis.set_xlabel("preload $F_N$ [nN]")
    log_axis.set_ylabel("pull-off force $|f_{pull}|$ [nN]")
    log_axis.set_title("log-log view", fontsize=10)
    log_axis.legend(loc="upper left", fontsize=8)
    figure.savefig(path, dpi=130)
    plt.close(figure)


def add_afm_options(arguments, data_option: str) -> None:
    """The AFM data file (option ``data_option``) and the assumed k1, k2 of the fit."""
    arguments.add_argument(data_option, type=input_file, default=None,
                           help="pull-off CSV file with units in the header, see docs/afm.md "
                                "(default: the shipped synthetic TiO2 sample)")
    arguments.add_argument("--k1", type=real(0, 1e12, low_open=True, unit="N/m"), default=1e8,
                           help="loading stiffness k1 [N/m] (default: %(default)g, Table 1)")
    arguments.add_argument("--k2", type=real(0, 1e12, low_open=True, unit="N/m"), default=2e8,
                           help="un/reloading stiffness k2 [N/m], > k1 "
                                "(default: %(default)g, Table 1)")


def check_afm_options(arguments, options) -> None:
    """Cross-option check of :func:`add_afm_options` (one-line argparse error)."""
    if not options.k2 > options.k1:
        arguments.error(f"argument --k2: {options.k2:g} is not allowed: must be > --k1 = "
                        f"{options.k1:g} N/m (load-dependent adhesion needs k2 > k1)")


def _arguments(argv):
    arguments = parser("python -m studies.afm_fit", __doc__.splitlines()[0], "results/afm_fit")
    add_afm_options(arguments, "--data")
    arguments.add_argument("--phi-f", type=real(0, 1, low_open=True), default=None,
                           help="plasticity depth phi_f [-]: fit the full non-linear model "
                                "(needs --a12; default: none, the linear Tomas model)")
    arguments.add_argument("--a12", type=real(0, 1e-3, low_open=True, unit="m"), default=None,
                           help="reduced radius 2 a1 a2/(a1+a2) [m] of the non-linear model "
                                "(default: none; only with --phi-f)")
    arguments.add_argument("--ignore-sigma", action="store_true",
                           help="ignore the uncertainty columns (estimate the noise model)")
    arguments.add_argument("--sigma", type=real(0, 1e9, low_open=True, unit="Pa"), default=3e3,
                           help="reference normal stress for the Bond number [Pa] "
                                "(default: %(default)g)")
    arguments.add_argument("--diameter", type=real(0, 1e-2, low_open=True, unit="m"),
                           default=3e-6, help="particle diameter d [m], also the thickness "
                                              "L_z (default: %(default)g)")
    options = arguments.parse_args(argv)
    check_afm_options(arguments, options)
    if (options.phi_f is None) != (options.a12 is None):
        arguments.error("arguments --phi-f and --a12: give both (the non-linear model) or "
                        "neither (the linear model)")
    return options


def main(argv=None):
    options = _arguments(argv)
    data = load_sample() if options.data is None else read_pull_off_csv(options.data)
    source = str(sample_path()) if options.data is None else str(options.data)
    if options.ignore_sigma:
        data = PullOffData(data.preload, data.pull_off)
    fit = fit_pull_off(data, None, options.k1, options.k2, phi_f=options.phi_f, a12=options.a12,
                       bootstrap_replicates=by_mode(options, 2000, 500))
    out = output_folder(options.out)   # only now: the data were read and the fit worked
    result = {"source": source, "fit": fit.to_dict(),
              "bond": bond_number(fit, options.sigma, options.diameter, options.diameter)}
    if options.data is None:
        result["truth"] = {"f0": TRUTH.f0, "kc": TRUTH.kc, "kappa": TRUTH.kappa,
                           "note": "the shipped sample is synthetic; these made it"}
    write_json(out / "afm_fit.json", result)
    with h5py.File(out / "afm_fit.h5", "w") as handle:
        for name in ("preload", "pull_off", "preload_sigma", "pull_off_sigma"):
            if getattr(data, name) is not None:
                handle.create_dataset(f"data/{name}", data=getattr(data, name)).attrs["unit"] = "N"
        grid = np.linspace(0, data.preload.max(), 100)
        handle["fit/preload"] = grid
        handle["fit/pull_off"] = fit.predict(grid)
        low, high = fit.band(grid)
        handle["fit/band_low"], handle["fit/band_high"] = low, high
        for key in ("f0", "kc", "kappa", "f0_stderr", "kc_stderr", "kappa_stderr"):
            handle["fit"].attrs[key] = getattr(fit, key)
    plot(fit, out / "afm_fit.png", f"AFM pull-off fit: {source.split('/')[-1]}")
    print(f"f0    = {fit.f0:.4g} N   [{fit.f0_interval[0]:.4g}, {fit.f0_interval[1]:.4g}]")
    print(f"kappa = {fit.kappa:.4g}     [{fit.kappa_interval[0]:.4g}, "
          f"{fit.kappa_interval[1]:.4g}]")
    print(f"kc    = {fit.kc:.4g} N/m [{fit.kc_interval[0]:.4g}, {fit.kc_interval[1]:.4g}]")
    print(f"granular Bond number at {options.sigma:g} Pa: {result['bond']['bond_number']:.3g}")
    print(f"wrote {out}/afm_fit.png, afm_fit.json, afm_fit.h5")
    headline({"f0": fit.f0, "kc": fit.kc, "kappa": fit.kappa, "f0_interval": fit.f0_interval,
              "kc_interval": fit.kc_interval, "kappa_interval": fit.kappa_interval,
              "bond_number": result["bond"]["bond_number"]})
    return result


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.afm_fit"))
