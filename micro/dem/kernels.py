"""The step kernel of a given dimension (docs/dem.md, "Engine rooms").

Geometry, neighbour lists, integration and the per-contact vector algebra are
dimension-specific and live in a room per dimension (:mod:`micro.dem.d2`, discs); the contact
laws (:mod:`micro.contact`) and the homogenization are dimension-free. No 3D room exists yet:
asking for one is an error that says so.
"""

from __future__ import annotations

from micro.contact.slots import Slots
from micro.dem.d2 import kernels as _d2
from micro.validation import ParameterError

#: the kernel's return codes: done, neighbour rebuild needed, a particle exploded
CODE_DONE, CODE_REBUILD, CODE_EXPLODED = _d2.CODE_DONE, _d2.CODE_REBUILD, _d2.CODE_EXPLODED
#: engine rooms by dimension
ROOMS = {2: _d2}


def step_kernel(slots: Slots, parallel: bool = False, dimension: int = 2):
    """The step kernel of ``dimension`` (2: :func:`micro.dem.d2.kernels.step_kernel`) for the
    contact ``slots``, serial or parallel."""
    if dimension not in ROOMS:
        raise ParameterError("dimension", dimension,
                             f"one of {sorted(ROOMS)} (the engine rooms that exist; a 3D "
                             "room would be micro/dem/d3/)")
    return ROOMS[dimension].step_kernel(slots, parallel)
