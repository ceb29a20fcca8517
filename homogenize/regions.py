"""Averaging regions and the rule for what of a particle or contact they hold.

Two kinds of region:

* :class:`Box` - an axis-aligned rectangle (2D) or box (3D).
* :class:`ParticleSet` - a boolean mask of particles plus the area (2D) or
  volume (3D) they are taken to fill.

Rules (used by every region average in this package):

* **Particles** (kinetic stress, fabric, coordination, spin) belong to a region
  when their centre lies inside the box (``lower <= x <= upper`` on every
  axis), or when their mask entry is True.
* **Contacts in the stress** are weighted by the fraction of the branch vector
  inside the region. For a box this is the exact length fraction of the
  segment from x_j to x_i inside the box; for a particle set each member
  particle carries its half of the branch, weight (in_i + in_j) / 2. A wall
  contact's segment runs from the contact point to the particle centre: the
  box fraction of that segment, or in_i for a particle set.
  With this rule the contact stresses of adjacent boxes add up to the
  stress of their union.
* **Volume** V = measure * L_z in 2D (a 2D "volume" is area times thickness),
  V = measure in 3D. A box that reaches past the material (a slab across a walled
  cell, drawn wider than the cell so that every contact of the slab is inside)
  takes the material's measure instead of its own (``Box(..., filled_measure=A)``):
  the stress is the force per area of material, not of box.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import fail, finite_array, positive
from .snapshot import Snapshot


@dataclass(frozen=True)
class Box:
    """Axis-aligned box ``lower <= x <= upper`` [m], 2D or 3D; ``filled_measure`` [m^2 in 2D,
    m^3 in 3D], if given, is the measure of the material inside the box (module docstring:
    a box wider than a walled cell), at most the box's own; None: the box's own."""

    lower: tuple
    upper: tuple
    filled_measure: float | None = None

    def __post_init__(self):
        lo = finite_array("lower", self.lower, ndim=1)
        hi = finite_array("upper", self.upper, shape=lo.shape)
        if lo.size not in (2, 3):
            fail("lower", tuple(lo), "2 or 3 coordinates")
        if np.any(hi <= lo):
            fail("upper", tuple(hi), f"each coordinate > lower = {tuple(lo)}")
        object.__setattr__(self, "lower", tuple(float(x) for x in lo))
        object.__setattr__(self, "upper", tuple(float(x) for x in hi))
        if self.filled_measure is not None:
            filled = positive("filled_measure", self.filled_measure)
            if filled > np.prod(hi - lo):
                fail("filled_measure", filled, f"<= the box's measure {np.prod(hi - lo):g}")
            object.__setattr__(self, "filled_measure", filled)

    @property
    def dim(self) -> int:
        return len(self.lower)

    @property
    def measure(self) -> float:
        """Area [m^2] in 2D, volume [m^3] in 3D (of the material, if ``filled_measure``)."""
        if self.filled_measure is not None:
            return self.filled_measure
        return float(np.prod(np.subtract(self.upper, self.lower)))

    def contains(self, points: np.ndarray) -> np.ndarray:
        """True for each point (rows of ``points``) inside the closed box."""
        p = np.asarray(points, dtype=float)
        return np.all((p >= self.lower) & (p <= self.upper), axis=-1)

    def segment_fraction(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Fraction of each segment start -> end inside the box (Liang-Barsky clip).

        A zero-length segment counts 1 when its point is inside, else 0.
        """
        a = np.atleast_2d(np.asarray(start, dtype=float))
        b = np.atleast_2d(np.asarray(end, dtype=float))
        d = b - a
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_lo = (lo - a) / d
            t_hi = (hi - a) / d
        t_enter = np.where(d != 0, np.minimum(t_lo, t_hi), -np.inf)
        t_leave = np.where(d != 0, np.maximum(t_lo, t_hi), np.inf)
        parallel_outside = (d == 0) & ((a < lo) | (a > hi))
        t0 = np.maximum(0.0, t_enter.max(axis=1))
        t1 = np.minimum(1.0, t_leave.min(axis=1))
        frac = np.clip(t1 - t0, 0.0, 1.0)
        frac[np.any(parallel_outside, axis=1)] = 0.0
        point = np.all(d == 0, axis=1)
        frac[point] = self.contains(a[point]).astype(float)
        return frac


@dataclass(frozen=True, eq=False)
class ParticleSet:
    """A region given as a particle mask.

    Parameters
    ----------
    mask : (n,) bool array, True for member particles
    measure : float, area [m^2] (2D) or volume [m^3] (3D) the members fill
        (for example their Voronoi cells, or solid volume / (1 - porosity))
    """

    mask: np.ndarray
    measure: float

    def __post_init__(self):
        mask = np.array(self.mask, dtype=bool)
        if mask.ndim != 1:
            fail("mask", f"array of shape {mask.shape}", "a 1-D boolean array")
        mask.setflags(write=False)
        object.__setattr__(self, "mask", mask)
        object.__setattr__(self, "measure", positive("measure", self.measure))


Region = Box | ParticleSet | None


def _check_region(region, snap: Snapshot):
    if isinstance(region, Box) and region.dim != snap.dim:
        fail("region", region, f"a {snap.dim}D box (the snapshot is {snap.dim}D)")
    if isinstance(region, ParticleSet) and region.mask.shape[0] != snap.n_particles:
        fail("region.mask", f"length {region.mask.shape[0]}", f"length {snap.n_particles}")
    if region is not None and not isinstance(region, (Box, ParticleSet)):
        fail("region", region, "a Box, a ParticleSet or None (all particles)")


def particle_mask(region: Region, snap: Snapshot) -> np.ndarray:
    """Particles that belong to ``region`` (centre inside a box, or mask); None: all."""
    _check_region(region, snap)
    if region is None:
        return np.ones(snap.n_particles, dtype=bool)
    if isinstance(region, Box):
        return region.contains(snap.positions)
    return np.asarray(region.mask)


def contact_weights(region: Box | ParticleSet, snap: Snapshot) -> tuple[np.ndarray, np.ndarray]:
    """Weights of the particle contacts and of the wall contacts in a region stress.

    Returns
    -------
    (w_contacts (m,), w_walls (k,)) : branch fractions inside the region (see module docstring)
    """
    _check_region(region, snap)
    i, j = snap.contacts[:, 0], snap.contacts[:, 1]
    k = snap.wall_particles
    if isinstance(region, Box):
        xi = snap.positions[i]
        wc = region.segment_fraction(xi - snap.branch, xi)
        xk = snap.positions[k]
        ww = region.segment_fraction(xk - snap.wall_branch, xk)
        return wc, ww
    mask = np.asarray(region.mask, dtype=float)
    return 0.5 * (mask[i] + mask[j]), mask[k]


def region_volume(region: Box | ParticleSet, snap: Snapshot) -> float:
    """V [m^3]: measure * L_z in 2D, measure in 3D."""
    _check_region(region, snap)
    return region.measure * snap.volume_factor()
