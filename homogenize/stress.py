"""Love-Weber stress averaged over a region, and principal stresses.

    sigma = (1/V) [ sum_c w_c f_c (x) l_c  +  sum_p m_p v'_p (x) v'_p ]     [Pa]

compression positive (see ``conventions``): f_c is the force on i from j [N],
l_c = x_i - x_j [m], w_c the fraction of the branch inside the region and V
the region volume (2D: area * L_z). Wall contacts add w f_wall (x) (x_i - x_contact).
The kinetic part sums the particles whose centre is in the region, with
v' = v - mean velocity.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import fail, finite_array
from .regions import Box, ParticleSet, contact_weights, particle_mask, region_volume
from .snapshot import Snapshot


@dataclass(frozen=True, eq=False)
class StressAverage:
    """Region-averaged stress tensors [Pa], compression positive.

    Attributes
    ----------
    contact, kinetic, total : (d, d) arrays; total = contact + kinetic
    volume : float [m^3], averaging volume V
    """

    contact: np.ndarray
    kinetic: np.ndarray
    total: np.ndarray
    volume: float

    def principal(self) -> "PrincipalStresses":
        """Principal stresses of the total stress."""
        return principal_stresses(self.total)


def contact_stress(snap: Snapshot, region: Box | ParticleSet) -> np.ndarray:
    """Contact part (1/V) sum_c w_c f_c (x) l_c [Pa], shape (d, d), compression positive."""
    wc, ww = contact_weights(region, snap)
    s = np.einsum("c,ci,cj->ij", wc, snap.forces, snap.branch)
    s += np.einsum("c,ci,cj->ij", ww, snap.wall_forces, snap.wall_branch)
    return s / region_volume(region, snap)


def kinetic_stress(snap: Snapshot, region: Box | ParticleSet, mean_velocity=None) -> np.ndarray:
    """Kinetic part (1/V) sum_p m_p v'_p (x) v'_p [Pa], shape (d, d).

    Parameters
    ----------
    mean_velocity : None, (d,) or (n, d) array [m/s]
        The mean flow subtracted from each velocity: None uses the mass-weighted
        mean velocity of the particles in the region; a (n, d) array gives the
        local mean flow at each particle (for example a fitted shear profile).
    """
    inside = particle_mask(region, snap)
    m = snap.masses[inside]
    v = snap.velocities[inside]
    if mean_velocity is None:
        mean = (m @ v) / m.sum() if m.size else np.zeros(snap.dim)
    else:
        mean = np.asarray(mean_velocity, dtype=float)
        if mean.shape == (snap.n_particles, snap.dim):
            mean = mean[inside]
        elif mean.shape != (snap.dim,):
            fail("mean_velocity", f"array of shape {mean.shape}",
                 f"None, shape ({snap.dim},) or ({snap.n_particles}, {snap.dim})")
    dv = v - mean
    return np.einsum("p,pi,pj->ij", m, dv, dv) / region_volume(region, snap)


def love_weber_stress(snap: Snapshot, region: Box | ParticleSet, mean_velocity=None) -> StressAverage:
    """Love-Weber contact + kinetic stress averaged over ``region`` (module docstring)."""
    c = contact_stress(snap, region)
    k = kinetic_stress(snap, region, mean_velocity)
    return StressAverage(contact=c, kinetic=k, total=c + k, volume=region_volume(region, snap))


@dataclass(frozen=True, eq=False)
class PrincipalStresses:
    """Principal values and axes of the symmetric part of a stress tensor.

    Attributes
    ----------
    values : (d,) array [Pa], descending (values[0] = sigma_1, the major stress)
    directions : (d, d) array, column k is the unit axis of values[k]
    angle : float [deg], 2D only: angle of the sigma_1 axis from the x axis,
        counter-clockwise, in (-90, 90]; None in 3D
    asymmetry : float [Pa], norm of the antisymmetric part (0 for a static packing)
    """

    values: np.ndarray
    directions: np.ndarray
    angle: float | None
    asymmetry: float

    @property
    def sigma_1(self) -> float:
        return float(self.values[0])

    @property
    def sigma_2(self) -> float:
        """Minor principal stress in 2D, intermediate in 3D."""
        return float(self.values[1])


def principal_stresses(stress) -> PrincipalStresses:
    """Eigen-decomposition (numpy.linalg.eigh) of the symmetric part of ``stress``.

    2D angle: theta = 0.5 atan2(2 s_xy, s_xx - s_yy), the axis of sigma_1.
    """
    s = finite_array("stress", stress, ndim=2)
    if s.shape not in ((2, 2), (3, 3)):
        fail("stress", f"array of shape {s.shape}", "shape (2, 2) or (3, 3)")
    sym = 0.5 * (s + s.T)
    vals, vecs = np.linalg.eigh(sym)
    order = np.argsort(vals)[::-1]
    vals, vecs = vals[order], vecs[:, order]
    angle = None
    if s.shape == (2, 2):
        angle = float(np.degrees(0.5 * np.arctan2(2 * sym[0, 1], sym[0, 0] - sym[1, 1])))
        if angle <= -90.0:
            angle += 180.0
    return PrincipalStresses(values=vals, directions=vecs, angle=angle,
                             asymmetry=float(np.linalg.norm(0.5 * (s - s.T))))
