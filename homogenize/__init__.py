"""Micro-to-macro averaging for DEM output given as plain arrays (no engine import).

Region averages (``stress``, ``fabric``, ``rotation``), coarse-grained fields on
grids (``coarse_grain`` with numba kernels in ``cg_kernels``; export in
``field_io``), shear-band analysis (``shear_band``) and the yield-locus
evaluation of a shear test (``yield_locus``, ``mohr``, ``warren_spring``,
``flow_function``, ``shear_plane``). SI units, compression positive
(``conventions``). See docs/homogenize.md.
"""
from .coarse_grain import CGFields, Gaussian, Grid, Lucy, coarse_grain, kernel_value, line_integral
from .fabric import Anisotropy, anisotropy, coordination_number, fabric_tensor
from .field_io import read_hdf5, to_pyvista, write_hdf5, write_vtk
from .flow_function import FlowFunction, flow_function, flowability
from .mohr import MohrCircle, steady_state_circle, unconfined_yield_strength
from .regions import Box, ParticleSet
from .rotation import accumulated_rotation, integrate_spins, mean_rotation, mean_spin
from .shear_band import (RotationProfile, ShearBand, erf_profile, excess_rotation_profile,
                         fit_shear_band, porosity_profile, shear_distortion, velocity_profile)
from .shear_plane import (PlaneReading, davis_horizontal_strength, davis_true_strength,
                          shear_zone_reading)
from .snapshot import Snapshot
from .stress import (PrincipalStresses, StressAverage, contact_stress, kinetic_stress,
                     love_weber_stress, principal_stresses)
from .warren_spring import WarrenSpring, warren_spring, warren_spring_tau
from .yield_locus import YieldLocus, evaluate, load_json, save_json

__all__ = [
    "Anisotropy", "Box", "CGFields", "FlowFunction", "Gaussian", "Grid", "Lucy", "MohrCircle",
    "ParticleSet", "PlaneReading", "PrincipalStresses", "RotationProfile", "ShearBand", "Snapshot",
    "StressAverage", "WarrenSpring", "YieldLocus",
    "accumulated_rotation", "anisotropy", "coarse_grain", "contact_stress", "coordination_number",
    "davis_horizontal_strength", "davis_true_strength", "erf_profile", "evaluate",
    "excess_rotation_profile", "fabric_tensor", "fit_shear_band", "flow_function", "flowability",
    "integrate_spins", "kernel_value", "kinetic_stress", "line_integral", "load_json",
    "love_weber_stress", "mean_rotation", "mean_spin", "porosity_profile", "principal_stresses",
    "read_hdf5", "save_json", "shear_distortion", "shear_zone_reading", "steady_state_circle",
    "to_pyvista", "unconfined_yield_strength", "velocity_profile", "warren_spring",
    "warren_spring_tau", "write_hdf5", "write_vtk",
]
