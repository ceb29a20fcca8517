"""DEM engine: a numba discrete-element core that simulates only the effects a scene calls for.

Modules: :mod:`scene` (frozen, validated scene and effects), :mod:`state` (arrays),
:mod:`neighbours` (cell/Verlet lists, history carried by key), :mod:`pair_law` (one contact),
:mod:`kernels` (the step kernel), :mod:`integrate` (velocity Verlet), :mod:`walls` (wall and
servo rules), :mod:`engine` (Engine, run, resume), :mod:`io` (HDF5 run file), :mod:`vtk`,
:mod:`progress`, :mod:`packing` (initial packings). See docs/dem.md.
"""

from micro.dem.engine import Engine, SimulationDiverged, resume
from micro.dem.packing import random_packing
from micro.dem.scene import (AuditWarning, Box, Effects, FloatingWalls, LeesEdwards,
                             ParticleGroup, Particles, Scene, Servo, SizeDistribution, Wall)

__all__ = ["AuditWarning", "Box", "Effects", "Engine", "FloatingWalls", "LeesEdwards",
           "ParticleGroup", "Particles", "Scene", "Servo", "SimulationDiverged",
           "SizeDistribution", "Wall", "random_packing", "resume"]
