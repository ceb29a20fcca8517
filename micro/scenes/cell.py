"""The cell protocol: what a shear cell offers the shear-test protocol.

Three cells implement :class:`Cell` (structurally: no base class, ``isinstance(cell, Cell)``
holds for each):

* :class:`micro.scenes.periodic_shear.ShearCell`: the doubly periodic Lees-Edwards cell under a
  height servo;
* :class:`micro.scenes.jenike.JenikeCell`: the 2D Jenike split cell (servo lid, driven upper
  ring);
* :class:`micro.scenes.biaxial.BiaxialBox`: four walls, servo side walls at the confining stress,
  strain-driven top wall.

Each cell is a frozen dataclass of plain, picklable data (its :class:`~micro.dem.scene.Scene`
and records), so a cell and the state arrays of an engine (:meth:`State.arrays
<micro.dem.state.State.arrays>`) are everything a worker process needs to continue a run
(:func:`micro.scenes.yield_test.shear_point`). The engines are not part of the cell: every
method takes the engine it works on and returns the engine to go on with, which may be the same
object advanced in place or a new one continuing its state (:meth:`Engine.continue_with
<micro.dem.engine.Engine.continue_with>`); always go on with the returned one.

What a :class:`ShearRecord` holds, per cell (compression positive, SI):

* periodic: strain gamma = gamma_dot t (t counted from the engine's first shear sample),
  tau = -sigma_xy, sigma = sigma_yy (the particle stress), height = the box height L_y;
* Jenike: strain = ring displacement u / shear-zone height h_s (u counted from the ring's start
  position), tau = F_s / (W L_z) with F_s the drive force on the upper ring, sigma = the lid
  stress F_N / (W L_z), height = the lid height;
* biaxial: strain = the axial strain 1 - H / H_0 (H_0 the box height at the engine's first
  shear), tau = (sigma_1 - sigma_3) / 2, sigma = (sigma_1 + sigma_3) / 2 (sigma_1 on the top
  wall, sigma_3 on the side walls), height = the box height H between bottom and top wall.

The biaxial pair (sigma, tau) is the top of the Mohr circle (its centre and radius), not the
stress on a plane: the yield-test protocol runs on the box, but its points are not a Jenike
yield locus.

Optional beyond the protocol: ``unload(engine) -> (engine, reverse strain)`` unloads the shear
stress before the normal stress is reduced (:meth:`micro.scenes.periodic_shear.ShearCell.unload`);
the replicated shear test (:mod:`micro.scenes.replicated_test`) uses it where a cell has it and
flags its absence.

Strain is cumulative along one engine: successive :meth:`Cell.shear` calls on the same engine
continue the same strain axis, so their records concatenate (:meth:`ShearRecord.concatenate`);
where a cell's strain has no absolute zero in the state (periodic, biaxial) it counts from the
first shear of that engine object (:func:`strain_origin`). Use strain differences.
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from micro.validation import ParameterError

if TYPE_CHECKING:
    from micro.dem.engine import Engine
    from micro.dem.scene import Scene
    from micro.scenes.scaling import Scaling

#: the columns of a record, in the order of :meth:`ShearRecord.as_dict`
COLUMNS = ("strain", "sigma", "tau", "height")


@dataclass(frozen=True, eq=False)
class ShearRecord:
    """A sampled stretch of shear (compression positive): per sample the strain [-], the shear
    stress tau [Pa], the normal stress sigma [Pa] and the height [m] (their meaning per cell:
    the module docstring), as 1-D float arrays of one length; ``extras``: further arrays of the
    same length that the cell reads (e.g. the periodic cell's coordination number, the Jenike
    cell's forces and ring displacement, the biaxial sigma_1, sigma_3)."""

    strain: np.ndarray
    tau: np.ndarray
    sigma: np.ndarray
    height: np.ndarray
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        size = None
        for name in COLUMNS:
            value = np.asarray(getattr(self, name))
            if value.ndim != 1:
                raise ParameterError(name, f"array of shape {value.shape}", "a 1-D array")
            if size is not None and value.size != size:
                raise ParameterError(name, f"{value.size} samples", f"{size} (as strain)")
            size = value.size
            object.__setattr__(self, name, value)
        extras = {key: np.asarray(value) for key, value in dict(self.extras).items()}
        for key, value in extras.items():
            if value.shape[:1] != (size,):
                raise ParameterError(f"extras[{key!r}]", f"array of shape {value.shape}",
                                     f"{size} samples (as strain)")
        object.__setattr__(self, "extras", extras)

    def __len__(self) -> int:
        return int(self.strain.size)

    def as_dict(self) -> dict:
        """strain, sigma, tau, height, then the extras, as one dict of arrays."""
        return {**{name: getattr(self, name) for name in COLUMNS}, **self.extras}

    @classmethod
    def concatenate(cls, records) -> "ShearRecord":
        """The records of successive shears of one engine, joined in order (the strains
        continue one axis; the extras are those of the first record)."""
        records = list(records)
        if not records:
            raise ParameterError("records", records, "at least one ShearRecord")
        first = records[0]
        return cls(*(np.concatenate([getattr(r, name) for r in records])
                     for name in ("strain", "tau", "sigma", "height")),
                   extras={key: np.concatenate([r.extras[key] for r in records])
                           for key in first.extras})


@runtime_checkable
class Cell(Protocol):
    """A shear cell (module docstring): its scene, scaling record and target normal stress, and
    the four steps the shear-test protocol is made of.

    ``scene``: the :class:`~micro.dem.scene.Scene` a fresh engine starts from.
    ``scaling``: the :class:`~micro.scenes.scaling.Scaling` record of the scene (None for a cell
    rebuilt from a scene alone).
    ``sigma``: the target normal stress [Pa] the cell was built for (periodic: sigma_yy of the
    height servo; Jenike: the lid stress; biaxial: the confining stress sigma_3).
    """

    @property
    def scene(self) -> "Scene": ...

    @property
    def scaling(self) -> "Scaling | None": ...

    @property
    def sigma(self) -> float: ...

    def engine(self, state_arrays: dict | None = None, *, threads: int = 1) -> "Engine":
        """A fresh engine of :attr:`scene`, or one continuing the plain-data ``state_arrays``
        (:meth:`State.arrays <micro.dem.state.State.arrays>` of an engine of this cell)."""

    def with_normal_stress(self, engine: "Engine", sigma: float) -> "Engine":
        """An engine that continues ``engine`` (same state, clock and history) with the normal
        stress control aiming at ``sigma`` [Pa] from now on."""

    def consolidate(self, engine: "Engine", steps: int) -> "Engine":
        """Hold the cell still (no shear drive) for ``steps`` time steps while the normal
        stress control brings it to its current target; returns the engine to shear on."""

    def shear(self, engine: "Engine", strain: float, samples: int) -> ShearRecord:
        """Advance ``engine`` by a further shear ``strain`` [-] at the cell's drive rate, read
        about ``samples`` times; ``engine`` is advanced in place."""


_ORIGINS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_ORIGINS_LOCK = threading.Lock()


def strain_origin(engine: "Engine", value):
    """The zero of a cell's strain on ``engine``: ``value`` (the quantity the cell counts its
    strain from, e.g. the time of the first sample) at the first call for this engine object,
    the value stored then at every later call. Kept while the engine lives (a weak reference);
    a new engine, e.g. from :meth:`Cell.consolidate`, starts a new axis."""
    with _ORIGINS_LOCK:
        return _ORIGINS.setdefault(engine, value)
