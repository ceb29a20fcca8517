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
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from macro.consistency import check_consistency, locus_from_mapping, write_report  # noqa: E402
from macro.io import write_json, write_vtk  # noqa: E402
from macro.materials import MohrCoulomb  # noqa: E402
from macro.shear_cell import SplitBox, run_shear_cell  # noqa: E402


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m studies.macro_check", description=__doc__.splitlines()[0])
    ap.add_argument("--locus", type=Path, help="yield-locus result JSON file")
    ap.add_argument("--c", type=float, help="cohesion [Pa]")
    ap.add_argument("--phi", type=float, help="friction angle [deg]")
    ap.add_argument("--psi", type=float, help="dilatancy angle [deg] (default: phi, associated)")
    ap.add_argument("--sigma", type=float, help="normal stress on the lid [Pa]")
    ap.add_argument("--E", type=float, default=None, help="Young's modulus [Pa] (default 1000 (sigma + c))")
    ap.add_argument("--nu", type=float, default=0.3, help="Poisson's ratio (default 0.3)")
    ap.add_argument("--ny", type=int, default=None, help="elements over the box height (default 8, quick 4)")
    ap.add_argument("--steps", type=int, default=None, help="shear steps (default 30, quick 15)")
    ap.add_argument("--tolerance", type=float, default=0.05,
                    help="relative tolerance on the DEM tau when the locus gives no interval (default 0.05)")
    ap.add_argument("--fem-tolerance", type=float, default=None,
                    help="FEM discretisation allowance (default 0.03 at ny >= 8, 0.05 below)")
    ap.add_argument("--quick", action="store_true", help="coarse mesh, few steps")
    ap.add_argument("--out", type=Path, default=Path("results/macro_check"), help="output folder")
    return ap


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


def _run_parameters(args, box, n_steps) -> dict:
    psi = args.phi if args.psi is None else args.psi
    E = args.E if args.E is not None else 1000.0 * max(args.sigma + args.c, 1e-300)
    material = MohrCoulomb(args.c, args.phi, psi, E, args.nu)
    run = run_shear_cell(material, args.sigma, box, n_steps=n_steps, keep_solver=True)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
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


def _run_locus(args, box, n_steps) -> dict:
    locus = locus_from_mapping(json.loads(args.locus.read_text()))
    fem_tol = args.fem_tolerance if args.fem_tolerance is not None else (0.03 if box.ny >= 8 else 0.05)
    report = check_consistency(locus, E=args.E, nu=args.nu, box=box, n_steps=n_steps,
                               rel_tolerance=args.tolerance, fem_tolerance=fem_tol, keep_solvers=True)
    p = report.parameters
    print(f"locus c_h = {p.c_h:g} Pa, phi_h = {p.phi_h:g} deg -> Mohr-Coulomb c = {p.c:.6g} Pa, "
          f"phi = {p.phi:.6g} deg, psi = {p.psi:.6g} deg ({p.interpretation})")
    print(f"tolerance: {report.tolerance_source}, plus FEM allowance {fem_tol:g} (box ny = {box.ny})")
    files = write_report(report, args.out)
    for k, (pt, run) in enumerate(zip(report.points, report.runs)):
        print(f"sigma = {pt.sigma:.6g} Pa: limit shear stress tau_limit = {pt.tau_fem:.6g} Pa, DEM {pt.tau_dem:.6g} Pa "
              f"[{pt.tau_low:.6g}, {pt.tau_high:.6g}], deviation {pt.deviation:+.4g} Pa "
              f"({100 * pt.deviation / pt.tau_dem:+.2f} %), margin {pt.margin:+.4g} Pa, band y = {pt.band_centre:.3g} "
              f"(gap {box.gap_y:g}) -> {'pass' if pt.passed else 'FAIL'}")
        files[f"vtk_{k}"] = write_vtk(args.out / f"macro_check_point{k}.vtu", run.solver)
    print(f"consistency: {'PASS' if report.passed else 'FAIL'}")
    return {"tau_limit": [pt.tau_fem for pt in report.points], "passed": report.passed,
            "sigma": [pt.sigma for pt in report.points], "tau_dem": [pt.tau_dem for pt in report.points],
            "files": {k: str(v) for k, v in files.items()}}


def main(argv=None) -> dict:
    args = _parser().parse_args(argv)
    params = [args.c, args.phi, args.sigma]
    if args.locus is None and any(v is None for v in params):
        _parser().error("give --locus FILE, or --c, --phi and --sigma (and optionally --psi)")
    if args.locus is not None and any(v is not None for v in params):
        _parser().error("--locus and --c/--phi/--sigma are exclusive")
    ny = args.ny or (4 if args.quick else 8)
    n_steps = args.steps or (15 if args.quick else 30)
    box = SplitBox(3.0, 1.0, ny)
    result = _run_locus(args, box, n_steps) if args.locus is not None else _run_parameters(args, box, n_steps)
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main(sys.argv[1:])
