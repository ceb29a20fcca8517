"""Field output as VTK (meshio) and JSON helpers.

Displacements are written at the mesh vertices (the P2 vertex dofs), quadrature
values as area averages per triangle. Stresses are compression positive [Pa].
"""
from __future__ import annotations

import json
from pathlib import Path

import meshio
import numpy as np

from .solver import Solver

__all__ = ["write_vtk", "write_json"]


def write_vtk(path, solver: Solver, cell_data: dict | None = None) -> Path:
    """Write the current fields of ``solver`` to a VTK unstructured-grid file (``.vtu``).

    Point data: ``displacement`` (3 components, z = 0) [m]. Cell data: ``stress_xx``,
    ``stress_yy``, ``stress_zz``, ``stress_xy`` [Pa] (compression positive),
    ``plastic_shear_strain`` [-], ``plastic`` (1 where any quadrature point of the
    last step was plastic) and anything in ``cell_data`` (one value per triangle).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    basis, kin, st = solver.basis, solver.kin, solver.state
    mesh = basis.mesh
    u = solver.u[basis.nodal_dofs]                       # (2, nverts)
    disp = np.vstack([u, np.zeros(u.shape[1])]).T
    points = np.vstack([mesh.p, np.zeros(mesh.p.shape[1])]).T
    stress = kin.cell_average(st.stress)
    data = {
        "stress_xx": stress[0], "stress_yy": stress[1], "stress_zz": stress[2], "stress_xy": stress[3],
        "plastic_shear_strain": kin.cell_average(st.plastic_shear),
        "plastic": (st.region != 0).any(axis=1).astype(np.int32),
    }
    for k, v in (cell_data or {}).items():
        data[k] = np.asarray(v)
    meshio.write(path, meshio.Mesh(points, [("triangle", mesh.t.T)], point_data={"displacement": disp},
                                   cell_data={k: [np.asarray(v)] for k, v in data.items()}))
    return path


def _plain(obj):
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    return obj


def write_json(path, data: dict) -> Path:
    """Write ``data`` (numpy values converted; non-finite floats as null) to a JSON file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_plain(data), indent=2))
    return path
