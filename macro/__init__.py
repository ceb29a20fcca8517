"""Continuum check: plane-strain Mohr-Coulomb shear cell in scikit-fem (docs/macro.md).

Modules (one job each):

* :mod:`macro.materials` - :class:`MohrCoulomb` parameters, Davis' simple-shear limit;
* :mod:`macro.return_mapping` - principal-stress return map and consistent tangent;
* :mod:`macro.assembly` - P2 kinematics (the compression-positive strain), einsum assembly;
* :mod:`macro.solver` - incremental Newton with line search, cut-back and convergence record;
* :mod:`macro.mesh` - structured meshes and dof selection;
* :mod:`macro.simple_shear`, :mod:`macro.footing` - verification problems;
* :mod:`macro.shear_cell` - the split-box shear cell;
* :mod:`macro.biaxial` - the plane-strain biaxial (compression) test, smooth or rough platens;
* :mod:`macro.consistency` - the cross-scale check against a DEM yield locus;
* :mod:`macro.io` - VTK (meshio) and JSON output;
* ``python -m macro.verify`` - verification tables (error vs mesh size, wall time, assembly timing).

Compression positive, SI units, angles in degrees.
"""
from .materials import MohrCoulomb, davis_shear_strength
from .return_mapping import (APEX, EDGE_LEFT, EDGE_RIGHT, ELASTIC, MAIN_PLANE, ReturnMapResult, elastic_trial,
                             region_name, return_map, update, yield_function)
from .solver import NewtonSettings, PathResult, Solver, StepRecord
from .simple_shear import ShearLayer, SimpleShearResult, simple_shear
from .footing import FootingResult, bearing_capacity_factors, strip_footing
from .shear_cell import ShearBand, ShearCellResult, SplitBox, run_shear_cell
from .biaxial import BiaxialResult, BiaxialSpecimen, run_biaxial
from .consistency import (ConsistencyReport, ContinuumParameters, YieldLocusData, check_consistency,
                          continuum_parameters, locus_from_mapping, write_report)
from .io import write_json, write_vtk

__all__ = [
    "MohrCoulomb", "davis_shear_strength",
    "APEX", "EDGE_LEFT", "EDGE_RIGHT", "ELASTIC", "MAIN_PLANE", "ReturnMapResult", "elastic_trial",
    "region_name", "return_map", "update", "yield_function",
    "NewtonSettings", "PathResult", "Solver", "StepRecord",
    "ShearLayer", "SimpleShearResult", "simple_shear",
    "FootingResult", "bearing_capacity_factors", "strip_footing",
    "ShearBand", "ShearCellResult", "SplitBox", "run_shear_cell",
    "BiaxialResult", "BiaxialSpecimen", "run_biaxial",
    "ConsistencyReport", "ContinuumParameters", "YieldLocusData", "check_consistency",
    "continuum_parameters", "locus_from_mapping", "write_report",
    "write_json", "write_vtk",
]
