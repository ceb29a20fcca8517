"""Verification tables of the macro solver: ``python -m macro.verify [--quick] [--out DIR]``.

Prints Markdown tables of error against mesh size with Newton statistics and wall
time for

1. homogeneous simple shear (periodic layer) against Davis' limit;
2. the Prandtl strip footing against N_c;
3. the split box against the simple-shear (Davis) limit;

and the assembly timing of the tangent matrix, vectorised einsum against
scikit-fem's generic BilinearForm, measured in the same process (same matrix,
checked to agree). With ``--out DIR`` the rows are also written to
``DIR/macro_verification.json``. Wall times depend on the machine and its load. Exit statuses:
``docs/cli.md``.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from micro.cli import CommandParser, run, writable_folder

from .assembly import Kinematics, stiffness_bilinear_form, vector_p2_basis
from .footing import strip_footing
from .io import write_json
from .materials import MohrCoulomb
from .mesh import rectangle
from .return_mapping import update
from .shear_cell import SplitBox, run_shear_cell
from .simple_shear import simple_shear

# Material of the verification runs (Pa): c = 10, E = 1e4, nu = 0.3; sigma = 50 Pa on the shear plane.
C, E, NU, SIGMA = 10.0, 1.0e4, 0.3, 50.0


def _table(headers, rows) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def simple_shear_table(quick: bool):
    cases = [("associated phi=psi=30", MohrCoulomb(C, 30, 30, E, NU)),
             ("psi=0, phi=30", MohrCoulomb(C, 30, 0, E, NU)),
             ("psi=10, phi=30", MohrCoulomb(C, 30, 10, E, NU)),
             ("Tresca phi=0", MohrCoulomb(C, 0, 0, E, NU)),
             ("c=0, phi=35, psi=0", MohrCoulomb(0.0, 35, 0, E, NU)),
             ("psi=0, phi=40", MohrCoulomb(C, 40, 0, E, NU)),
             ("nu=0.49, associated", MohrCoulomb(C, 30, 30, E, 0.49))]
    meshes = (1, 2) if quick else (1, 2, 4, 8)
    rows, data = [], []
    for name, mat in cases:
        for n in (meshes if name.startswith(("associated", "psi=0, phi=30")) else (2,)):
            r = simple_shear(mat, SIGMA, gamma_max=0.5, n_steps=25, nx=n, ny=n)
            p = r.paths[1]
            rows.append([name, f"{n}x{n}", r.ndofs, f"{r.tau_limit:.6f}", f"{r.tau_davis:.6f}",
                         f"{r.relative_error:.1e}", p.iterations, p.cutbacks, f"{r.wall_time:.2f}"])
            data.append({"case": name, "mesh": n, "ndofs": r.ndofs, "tau": r.tau_limit, "exact": r.tau_davis,
                         "relative_error": r.relative_error, "iterations": p.iterations,
                         "cutbacks": p.cutbacks, "wall_time": r.wall_time})
    head = ["case", "mesh", "dofs", "tau FE [Pa]", "tau Davis [Pa]", "rel. error", "Newton it.", "cut-backs",
            "wall [s]"]
    return _table(head, rows), data


def footing_table(quick: bool):
    rows, data = [], []
    for phi in (0.0, 20.0):
        mat = MohrCoulomb(C, phi, phi, 1.0e5, NU)
        for n in ((2, 4) if quick else (2, 4, 8)):
            r = strip_footing(mat, n=n)
            rows.append([f"phi = psi = {phi:g}", n, r.ndofs, f"{r.N_c:.4f}", f"{r.N_c_exact:.4f}",
                         f"{100 * r.relative_error:+.2f} %", r.iterations, r.cutbacks, r.loose_steps,
                         f"{r.wall_time:.1f}"])
            data.append({"phi": phi, "n": n, "ndofs": r.ndofs, "N_c": r.N_c, "exact": r.N_c_exact,
                         "relative_error": r.relative_error, "iterations": r.iterations, "cutbacks": r.cutbacks,
                         "loose_steps": r.loose_steps, "wall_time": r.wall_time, "completed": r.completed})
    head = ["case", "elements under b", "dofs", "N_c FE", "N_c exact", "error", "Newton it.", "cut-backs",
            "loose", "wall [s]"]
    return _table(head, rows), data


def split_box_table(quick: bool):
    rows, data = [], []
    cases = [("psi = phi = 30", 30.0, 30.0), ("psi = 10", 30.0, 10.0), ("psi = 0", 30.0, 0.0),
             ("phi = 40, psi = 0", 40.0, 0.0)]
    for name, phi, psi in cases:
        if quick and phi == 40.0:
            continue
        mat = MohrCoulomb(C, phi, psi, E, NU)
        nys = (4,) if quick else ((4, 8, 16) if psi == phi else (4, 8))
        for ny in nys:
            r = run_shear_cell(mat, SIGMA, SplitBox(60.0, 20.0, ny), displacement=1.5, n_steps=30)
            rows.append([name, ny, r.ndofs, f"{r.tau_limit:.3f}", f"{r.tau_peak:.3f}", f"{r.tau_davis:.3f}",
                         f"{100 * r.relative_error:+.2f} %", f"{100 * r.plateau_drift:+.2f} %",
                         f"{r.band.centre:.2f} / {r.band.width:.2f}", r.iterations, r.cutbacks, r.loose_steps,
                         f"{r.wall_time:.1f}"])
            data.append({"case": name, **r.summary()})
    head = ["case", "ny", "dofs", "tau end [Pa]", "tau peak", "Davis", "error (end)", "drift last 20 %",
            "band y / FWHM [m] (gap y = 10)", "Newton it.", "cut-backs", "loose", "wall [s]"]
    return _table(head, rows), data


def _best_time(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        tic = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - tic)
    return best


def assembly_table(quick: bool):
    rows, data = [], []
    mat = MohrCoulomb(C, 30.0, 0.0, E, NU)
    rng = np.random.default_rng(1)
    for ny in ((8, 16) if quick else (8, 16, 32)):
        basis = vector_p2_basis(rectangle(60.0, 20.0, 3 * ny, ny))
        kin = Kinematics(basis)
        nel, nqp = basis.dx.shape
        stress = np.zeros((4, nel, nqp))
        stress[:3] = SIGMA
        res = update(mat, stress, rng.normal(0.0, 5e-3, (3, nel, nqp)))   # a mixed elastic/plastic tangent
        C_t = res.tangent
        K1, K2 = kin.stiffness(C_t), stiffness_bilinear_form(basis, C_t)
        diff = abs(K1 - K2).max() / abs(K1).max()
        repeat = 3 if basis.N < 30000 else 1
        t_rm = _best_time(lambda: update(mat, stress, rng.normal(0.0, 5e-3, (3, nel, nqp))), repeat)
        t_f = _best_time(lambda: kin.internal_force(res.stress), repeat)
        t_einsum = _best_time(lambda: kin.stiffness(C_t), repeat)
        t_form = _best_time(lambda: stiffness_bilinear_form(basis, C_t), repeat)
        rows.append([basis.N, f"{nel} / {nel * nqp}", f"{t_rm:.4f}", f"{t_f:.4f}", f"{t_einsum:.4f}",
                     f"{t_form:.4f}", f"{t_form / t_einsum:.1f}", f"{diff:.1e}"])
        data.append({"ndofs": basis.N, "elements": nel, "qp": nel * nqp, "return_map": t_rm, "f_int": t_f,
                     "K_einsum": t_einsum, "K_bilinear_form": t_form, "ratio": t_form / t_einsum,
                     "max_rel_difference": diff})
    head = ["dofs", "elements / qp", "return map + tangent [s]", "f_int vectorised [s]", "K vectorised (matmul) + CSR [s]",
            "K skfem BilinearForm [s]", "ratio", "max |K1 - K2| / max |K|"]
    return _table(head, rows), data


def main(argv=None) -> dict:
    ap = CommandParser("python -m macro.verify", __doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse meshes only")
    ap.add_argument("--out", type=writable_folder, default=None,
                    help="folder for macro_verification.json (default: none, print the tables only)")
    args = ap.parse_args(argv)
    results = {}
    sections = [("1. Homogeneous simple shear vs Davis (periodic layer, sigma = 50 Pa, c = 10 Pa, E = 1e4 Pa, "
                 "nu = 0.3 unless stated; gamma = 0.5 in 25 steps)", "simple_shear", simple_shear_table),
                ("2. Prandtl strip footing (smooth, weightless, c = 10 Pa, E = 1e5 Pa, nu = 0.3; half model, "
                 "mesh graded towards the footing edge)", "footing", footing_table),
                ("3. Split box vs simple-shear limit (L = 60, H = 20, phi = 30 unless stated, c = 10 Pa, sigma = 50 Pa, "
                 "E = 1e4 Pa, delta = 1.5 in 30 steps, nx = 3 ny)", "split_box", split_box_table),
                ("4. Tangent assembly, one call, best of 3 (split-box meshes, P2, 3 qp per element)",
                 "assembly", assembly_table)]
    for title, key, fn in sections:
        tic = time.perf_counter()
        table, data = fn(args.quick)
        results[key] = data
        print(f"\n### {title}\n\n{table}\n\n(section wall time {time.perf_counter() - tic:.1f} s)", flush=True)
    if args.out:
        path = write_json(f"{args.out}/macro_verification.json", results)
        print(f"\nwritten: {path}")
    return results


if __name__ == "__main__":
    sys.exit(run(main, "python -m macro.verify"))
