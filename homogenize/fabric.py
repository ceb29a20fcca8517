"""Contact fabric, coordination number and fabric anisotropy of a region.

    F = (1/N_p) sum_{p in region} sum_{c of p} n_c (x) n_c        [-]

(Satake/Oda second-order fabric per particle; trace F = Z, the mean
coordination number). A particle belongs to a region when its centre is in
the box or its mask entry is True; all its contacts count, including contacts
with particles outside, and its wall contacts unless ``include_walls=False``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import fail, finite_array
from .regions import Box, ParticleSet, particle_mask
from .snapshot import Snapshot


def fabric_tensor(snap: Snapshot, region: Box | ParticleSet | None = None,
                  include_walls: bool = True) -> np.ndarray:
    """Fabric tensor F (module docstring), shape (d, d); NaN when no particle is in the region."""
    inside = particle_mask(region, snap)
    if not inside.any():
        return np.full((snap.dim, snap.dim), np.nan)
    return snap.fabric_sums(include_walls)[inside].sum(axis=0) / inside.sum()


def coordination_number(snap: Snapshot, region: Box | ParticleSet | None = None,
                        include_walls: bool = True) -> float:
    """Mean number of contacts per particle of the region, Z = trace F [-]."""
    inside = particle_mask(region, snap)
    if not inside.any():
        return float("nan")
    return float(snap.contact_counts(include_walls)[inside].mean())


@dataclass(frozen=True, eq=False)
class Anisotropy:
    """Deviatoric strength and orientation of a fabric (or any symmetric) tensor.

    Attributes
    ----------
    magnitude : float [-], a = sqrt(d/(d-1) F':F') / tr F, 0 for isotropic, 1 for
        all contacts along one direction. In 2D a = (F_1 - F_2)/(F_1 + F_2); the
        Rothenburg-Bathurst coefficient of E(theta) = (1 + a_RB cos 2(theta - theta_a))/(2 pi)
        is a_RB = 2 a.
    direction : (d,) unit vector of the major principal axis
    angle : float [deg], 2D only: theta_a = 0.5 atan2(2 F_xy, F_xx - F_yy) in (-90, 90]; None in 3D
    """

    magnitude: float
    direction: np.ndarray
    angle: float | None

    @property
    def rothenburg_bathurst(self) -> float:
        """a_RB = 2 a (2D)."""
        return 2.0 * self.magnitude


def anisotropy(fabric) -> Anisotropy:
    """Anisotropy of a fabric tensor (see :class:`Anisotropy`)."""
    f = finite_array("fabric", fabric, ndim=2)
    d = f.shape[0]
    if f.shape not in ((2, 2), (3, 3)):
        fail("fabric", f"array of shape {f.shape}", "shape (2, 2) or (3, 3)")
    sym = 0.5 * (f + f.T)
    tr = np.trace(sym)
    if tr <= 0:
        fail("fabric", f"trace {tr!r}", "trace > 0 (at least one contact)")
    dev = sym - tr / d * np.eye(d)
    mag = float(np.sqrt(d / (d - 1) * np.sum(dev * dev)) / tr)
    vals, vecs = np.linalg.eigh(sym)
    direction = vecs[:, np.argmax(vals)]
    angle = None
    if d == 2:
        angle = float(np.degrees(0.5 * np.arctan2(2 * sym[0, 1], sym[0, 0] - sym[1, 1])))
        if angle <= -90.0:
            angle += 180.0
    return Anisotropy(magnitude=mag, direction=direction, angle=angle)
