"""Continuum check of a yield locus with the FEM split box (``python -m studies.macro_check``).

Two modes:

* ``--locus FILE``: a yield-locus result as JSON (keys ``cohesion`` [Pa], ``phi_lin`` [deg],
  ``shear_points`` [[sigma, tau], ...] [Pa], optionally ``dilatancy_angle`` [deg],
  ``tau_interval`` [[low, high], ...] [Pa] or ``tau_tolerance``; also accepted nested under
  ``"yield_locus"``). Runs :func:`macro.consistency.check_consistency` at every point and
  writes the consistency report (JSON + PNG: DEM points, fitted locus, FEM limits) and
  one VTK file per point.
* ``--c --phi --psi --sigma``: Mohr-Coulomb parameters (Pa, deg, deg) and the normal stress
  (Pa); runs one split box and writes the shear curve (PNG), a JSON summary and the fields (VTK).

Prints the limit shear stress on the shear plane; the last printed line is a JSON object
with ``tau_limit`` in Pa (a list in ``--locus`` mode). ``--quick`` uses a coarse mesh and
few steps (seconds); ``--out DIR`` is the output folder (default ``results/macro_check``).
Every option and the locus file are checked before any work starts (``--help``; exit statuses
in ``docs/cli.md``).
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from macro.consistency import (check_consistency, continuum_parameters,  # noqa: E402
                               locus_from_mapping, write_report)
from macro.io import write_json, write_vtk  # noqa: E402
from macro.materials import MohrCoulomb  # noqa: E402
from macro.shear_cell import SplitBox, run_shear_cell  # noqa: E402
from micro.cli import input_file, integer, one_line, real, run  # noqa: E402
from micro.validation import InputError, ParameterError  # noqa: E402
from studies.runner import by_mode, headline, output_folder, parser  # noqa: E402


def _mesh_lines(text: str) -> int:
    """An argparse ``type`` for ``--ny``: an even integer in [2, 128] (a mesh line at the gap)."""
    value = integer(2, 128)(text)
    if value % 2:
        raise argparse.ArgumentTypeError(f"{value} is not allowed: must be an even integer in "
                                         f"[2, 128] (a mesh line at the ring gap)")
    return value


def _parser() -> argparse.ArgumentParser:
    ap = parser("python -m studies.macro_check", __doc__.splitlines()[0], "results/macro_check")
    ap.add_argument("--locus", type=input_file, default=None,
                    help="yield-locus result JSON file (module docstring) (default: none, give "
                         "--c, --phi and --sigma instead)")
    ap.add_argument("--c", type=real(0, 1e9, unit="Pa"), default=None,
                    help="cohesion c [Pa] (parameter mode; default: none)")
    ap.add_argument("--phi", type=real(0, 90, high_open=True, unit="deg"), default=None,
                    help="friction angle phi [deg] (parameter mode; default: none)")
    ap.add_argument("--psi", type=real(0, 90, high_open=True, unit="deg"), default=None,
                    help="dilatancy angle psi [deg], <= phi (default: phi, associated flow)")
    ap.add_argument("--sigma", type=real(0, 1e9, unit="Pa"), default=None,
                    help="normal stress on the lid [Pa] (parameter mode; default: none)")
    ap.add_argument("--E", type=real(0, 1e15, low_open=True, unit="Pa"), default=None,
                    help="Young's modulus E [Pa] (default: 1000 (sigma + c), with the largest "
                         "sigma of the locus)")
    ap.add_argument("--nu", type=real(-1, 0.5, low_open=True, high_open=True), default=0.3,
                    help="Poisson's ratio nu [-] (default: %(default)g)")
    ap.add_argument("--ny", type=_mesh_lines, default=None,
                    help="elements over the box height, even (default: 8; quick 4)")
    ap.add_argument("--steps", type=integer(1, 10000), default=None,
                    help="shear steps (default: 30; quick 15)")
    ap.add_argument("--tolerance", type=real(0, 1, high_open=True), default=0.05,
                    help="relative tolerance [-] on the DEM tau when the locus gives no interval "
                         "(default: %(default)g)")
    ap.add_argument("--fem-tolerance", type=real(0, 1, high_open=True), default=None,
                    help="relative FEM discretisation allowance [-] (default: 0.03 at ny >= 8, "
                         "0.05 below)")
    return ap


def _option_of(message: str) -> str:
    """The option a :class:`macro.materials.MohrCoulomb` ValueError is about."""
    for key, option in (("together with phi", "--c"), ("cohesion", "--c"),
                        ("friction angle", "--phi"), ("dilatancy", "--psi"),
                        ("Young", "--E"), ("Poisson", "--nu")):
        if key in message:
            return option
    return "--c/--phi/--psi"


def _allowed(message: str) -> str:
    """The allowed range of a macro ValueError message ("... outside the allowed range X")."""
    match = re.search(r"allowed range (?:needs )?(.*)$", message)
    return match.group(1) if match else message


def _material(args) -> MohrCoulomb:
    """The Mohr-Coulomb material of --c/--phi/--psi/--E/--nu; a ParameterError naming the
    option where macro rejects it."""
    psi = args.phi if args.psi is None else args.psi
    E = args.E if args.E is not None else 1000.0 * max(args.sigma + args.c, 1e-300)
    values = {"--c": args.c, "--phi": args.phi, "--psi": psi, "--E": E, "--nu": args.nu}
    try:
        return MohrCoulomb(args.c, args.phi, psi, E, args.nu)
    except ValueError as error:
        option = _option_of(str(error))
        raise ParameterError(option, values.get(option, (args.c, args.phi, psi)),
                             _allowed(one_line(error))) from None


def _load_locus(path: Path, args):
    """Read, parse and check the --locus JSON file before any work: the locus data, the
    continuum parameters and the material; an InputError naming the file otherwise."""
    try:
        mapping = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"--locus {path}: cannot be read ({one_line(error)})") from None
    except json.JSONDecodeError as error:
        raise InputError(f"--locus {path}: not valid JSON (line {error.lineno}, column "
                         f"{error.colno}: {error.msg})") from None
    if not isinstance(mapping, dict):
        raise InputError(f"--locus {path}: must hold a JSON object with cohesion [Pa], phi_lin "
                         f"[deg] and shear_points [[sigma, tau], ...] [Pa]")
    try:
        locus = locus_from_mapping(mapping)
        params = continuum_parameters(locus.cohesion, locus.phi_lin, locus.dilatancy_angle)
        points = locus.shear_points
        if not points:
            raise ValueError("shear_points is empty: the check needs at least one (sigma, tau) "
                             "point")
        for k, point in enumerate(points):
            if len(point) != 2 or not all(math.isfinite(v) for v in point) or point[0] < 0:
                raise ValueError(f"shear_points[{k}] = {list(point)} must be a pair (sigma, tau) "
                                 f"of finite numbers with sigma >= 0 Pa")
        if locus.tau_interval is not None:
            if len(locus.tau_interval) != len(points):
                raise ValueError(f"tau_interval has {len(locus.tau_interval)} entries, "
                                 f"shear_points {len(points)}: one (low, high) per point")
            for k, (interval, (_, tau)) in enumerate(zip(locus.tau_interval, points)):
                if len(interval) != 2 or not interval[0] <= tau <= interval[1]:
                    raise ValueError(f"tau_interval[{k}] = {list(interval)} Pa must be "
                                     f"(low, high) around the point's tau = {tau:g} Pa")
        if locus.tau_tolerance is not None and not 0 <= locus.tau_tolerance < 1:
            raise ValueError(f"tau_tolerance = {locus.tau_tolerance!r} must be in [0, 1)")
        E = args.E if args.E is not None else \
            1000.0 * max(max(s for s, _ in points) + params.c, 1e-300)
        MohrCoulomb(params.c, params.phi, params.psi, E, args.nu)
    except (ValueError, TypeError, KeyError) as error:
        raise InputError(f"--locus {path}: {one_line(error)}") from None
    return locus


def _shear_curve_png(run, path: Path) -> None:
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    a1.plot(run.displacement, run.tau, "o-", ms=3, label="FEM split box F/L")
    a1.axhline(run.tau_davis, color="k", ls=":", label="simple-shear (Davis) limit")
    a1.set_xlabel("shear displacement [m]")
    a1.set_ylabel("tau [Pa]")
    a1.legend(fontsize=8)
    a2.plot(run.band.profile, run.band.y, "o-", ms=3)
    a2.axhline(run.box.gap_y, color="k", ls=":", label="ring gap")
    a2.axhline(run.band.centre, color="C3", ls="--", label="band centre")
    a2.set_xlabel("x-averaged plastic shear strain [-]")
    a2.set_ylabel("y [m]")
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _run_parameters(args, material, box, n_steps) -> dict:
    psi = material.psi
    run = run_shear_cell(material, args.sigma, box, n_steps=n_steps, keep_solver=True)
    out = output_folder(args.out)
    s = run.summary()
    print(f"Mohr-Coulomb c = {args.c:g} Pa, phi = {args.phi:g} deg, psi = {psi:g} deg; sigma = {args.sigma:g} Pa; "
          f"box ny = {box.ny} ({run.ndofs} dofs)")
    print(f"limit shear stress on the shear plane: tau_limit = {run.tau_limit:.6g} Pa "
          f"(peak {run.tau_peak:.6g} Pa, drift over the last 20 % {100 * run.plateau_drift:+.2f} %)")
    print(f"simple-shear (Davis) value {run.tau_davis:.6g} Pa, difference {100 * run.relative_error:+.2f} %; "
          f"band at y = {run.band.centre:.4g} m (gap {box.gap_y:.4g} m), width {run.band.width:.4g} m; "
          f"Newton {run.iterations} it., {run.cutbacks} cut-backs, {run.loose_steps} loose, {run.wall_time:.1f} s")
    files = {"json": out / "macro_check.json", "png": out / "macro_check_shear.png", "vtk": out / "macro_check.vtu"}
    records = [{"load_factor": r.load_factor, "step": r.step, "newton_iterations": r.iterations,
                "initial_stiffness_iterations": r.initial_stiffness_iterations, "status": r.status,
                "cutbacks_before": r.cutbacks, "residual_norms": r.residual_norms} for r in run.records]
    write_json(files["json"], {**s, "material": asdict(material), "displacement": run.displacement,
                               "tau": run.tau, "shear_force": run.shear_force, "convergence": records})
    _shear_curve_png(run, files["png"])
    write_vtk(files["vtk"], run.solver)
    return {"tau_limit": run.tau_limit, "tau_davis": run.tau_davis, "relative_error": run.relative_error,
            "band_centre": run.band.centre, "band_width": run.band.width, "completed": run.completed,
            "files": {k: str(v) for k, v in files.items()}}


def _run_locus(args, locus, box, n_steps) -> dict:
    fem_tol = args.fem_tolerance if args.fem_tolerance is not None else (0.03 if box.ny >= 8 else 0.05)
    report = check_consistency(locus, E=args.E, nu=args.nu, box=box, n_steps=n_steps,
                               rel_tolerance=args.tolerance, fem_tolerance=fem_tol, keep_solvers=True)
    p = report.parameters
    print(f"locus c_h = {p.c_h:g} Pa, phi_h = {p.phi_h:g} deg -> Mohr-Coulomb c = {p.c:.6g} Pa, "
          f"phi = {p.phi:.6g} deg, psi = {p.psi:.6g} deg ({p.interpretation})")
    print(f"tolerance: {report.tolerance_source}, plus FEM allowance {fem_tol:g} (box ny = {box.ny})")
    files = write_report(report, output_folder(args.out))
    for k, (pt, fem_run) in enumerate(zip(report.points, report.runs)):
        print(f"sigma = {pt.sigma:.6g} Pa: limit shear stress tau_limit = {pt.tau_fem:.6g} Pa, DEM {pt.tau_dem:.6g} Pa "
              f"[{pt.tau_low:.6g}, {pt.tau_high:.6g}], deviation {pt.deviation:+.4g} Pa "
              f"({100 * pt.deviation / pt.tau_dem:+.2f} %), margin {pt.margin:+.4g} Pa, band y = {pt.band_centre:.3g} "
              f"(gap {box.gap_y:g}) -> {'pass' if pt.passed else 'FAIL'}")
        files[f"vtk_{k}"] = write_vtk(args.out / f"macro_check_point{k}.vtu", fem_run.solver)
    print(f"consistency: {'PASS' if report.passed else 'FAIL'}")
    return {"tau_limit": [pt.tau_fem for pt in report.points], "passed": report.passed,
            "sigma": [pt.sigma for pt in report.points], "tau_dem": [pt.tau_dem for pt in report.points],
            "files": {k: str(v) for k, v in files.items()}}


def main(argv=None) -> dict:
    arguments = _parser()
    args = arguments.parse_args(argv)
    params = {"--c": args.c, "--phi": args.phi, "--sigma": args.sigma}
    if args.locus is None and any(v is None for v in params.values()):
        arguments.error("give --locus FILE, or --c, --phi and --sigma (and optionally --psi); "
                        "missing: " + ", ".join(k for k, v in params.items() if v is None))
    if args.locus is not None and any(v is not None for v in [*params.values(), args.psi]):
        arguments.error("arguments --locus and --c/--phi/--psi/--sigma are exclusive")
    if args.locus is None:
        if args.psi is not None and args.psi > args.phi:
            arguments.error(f"argument --psi: {args.psi:g} is not allowed: must be <= --phi = "
                            f"{args.phi:g} deg")
        if args.c == 0 and args.phi == 0:
            arguments.error("arguments --c and --phi: c = 0 Pa with phi = 0 deg is not allowed: "
                            "a material without shear strength (give --c > 0 or --phi > 0)")
        if args.c == 0 and args.sigma == 0:
            arguments.error("arguments --c and --sigma: c = 0 Pa with sigma = 0 Pa is not "
                            "allowed: zero shear strength (give --c > 0 or --sigma > 0)")
    ny = args.ny if args.ny is not None else by_mode(args, 8, 4)
    n_steps = args.steps if args.steps is not None else by_mode(args, 30, 15)
    box = SplitBox(3.0, 1.0, ny)
    # the locus file (or the material) is checked in full before any work starts
    if args.locus is not None:
        result = _run_locus(args, _load_locus(args.locus, args), box, n_steps)
    else:
        result = _run_parameters(args, _material(args), box, n_steps)
    headline(result)
    return result


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.macro_check"))
