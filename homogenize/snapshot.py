"""One DEM snapshot as plain arrays: the only input the homogenize package reads.

Any DEM code (this toolkit's engine, LAMMPS/LIGGGHTS dumps, MercuryDPM output)
can fill a :class:`Snapshot`; nothing here imports the engine.

Conventions (docs/physics.md section 1): SI units; contact ``c = (i, j)`` carries the
force **on i from j**, ``forces[c]``, and the branch vector
``branch[c] = x_i - x_j`` (from j to i, along the contact normal n); a wall
contact of particle i carries the force on i from the wall and the vector
``wall_branch = x_i - x_contact``. With these, a repulsive contact gives
``f (x) l`` with a positive normal part: compression positive.
2D particles are discs of out-of-plane thickness ``thickness`` = L_z.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._checks import fail, finite_array, positive


def _optional(name, value, shape):
    return None if value is None else finite_array(name, value, shape=shape)


@dataclass(frozen=True, eq=False)
class Snapshot:
    """Particles and contacts at one instant.

    Parameters
    ----------
    positions : (n, d) array [m], d = 2 or 3
    radii : (n,) array [m], > 0
    masses : (n,) array [kg], > 0 (2D: m = rho pi r^2 L_z)
    velocities : (n, d) array [m/s], optional (None: at rest)
    spins : (n,) array in 2D (z component) or (n, 3) in 3D [rad/s], optional (None: zero)
    contacts : (m, 2) int array of particle index pairs (i, j)
    forces : (m, d) array [N], force on i from j
    branch : (m, d) array [m], x_i - x_j; None computes it from ``positions``
        (give it explicitly for periodic contacts: minimum image)
    wall_particles : (k,) int array, particle of each wall contact
    wall_forces : (k, d) array [N], force on the particle from the wall
    wall_branch : (k, d) array [m], particle centre minus contact point
    rotations : (n,) array in 2D or (n, 3) in 3D [rad], accumulated rotation, optional
    inertia : (n,) array [kg m^2], optional (None: solid disc m r^2/2 in 2D,
        solid sphere 2 m r^2/5 in 3D)
    thickness : float [m], L_z; required in 2D, must be None in 3D
    time : float [s]
    """

    positions: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    velocities: np.ndarray | None = None
    spins: np.ndarray | None = None
    contacts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    forces: np.ndarray | None = None
    branch: np.ndarray | None = None
    wall_particles: np.ndarray | None = None
    wall_forces: np.ndarray | None = None
    wall_branch: np.ndarray | None = None
    rotations: np.ndarray | None = None
    inertia: np.ndarray | None = None
    thickness: float | None = None
    time: float = 0.0

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        pos = finite_array("positions", self.positions, ndim=2)
        n, d = pos.shape
        if d not in (2, 3):
            fail("positions", f"array of shape {pos.shape}", "shape (n, 2) or (n, 3)")
        set_("positions", pos)
        radii = finite_array("radii", self.radii, shape=(n,))
        if np.any(radii <= 0):
            fail("radii", f"minimum {radii.min()!r}", "> 0")
        set_("radii", radii)
        masses = finite_array("masses", self.masses, shape=(n,))
        if np.any(masses <= 0):
            fail("masses", f"minimum {masses.min()!r}", "> 0")
        set_("masses", masses)
        vel = finite_array("velocities", np.zeros((n, d)) if self.velocities is None else self.velocities,
                           shape=(n, d))
        set_("velocities", vel)
        spin_shape = (n,) if d == 2 else (n, 3)
        set_("spins", finite_array("spins", np.zeros(spin_shape) if self.spins is None else self.spins,
                                   shape=spin_shape))
        set_("rotations", _optional("rotations", self.rotations, spin_shape))
        if self.inertia is None:
            inertia = (0.5 if d == 2 else 0.4) * masses * radii**2
        else:
            inertia = self.inertia
        inertia = finite_array("inertia", inertia, shape=(n,))
        if np.any(inertia <= 0):
            fail("inertia", f"minimum {inertia.min()!r}", "> 0")
        set_("inertia", inertia)

        contacts = finite_array("contacts", np.reshape(self.contacts, (-1, 2)), shape=(None, 2),
                                dtype=np.int64)
        m = contacts.shape[0]
        if m and (contacts.min() < 0 or contacts.max() >= n):
            fail("contacts", f"indices from {contacts.min()} to {contacts.max()}", f"0 <= index < {n}")
        if m and np.any(contacts[:, 0] == contacts[:, 1]):
            fail("contacts", f"pair {tuple(contacts[contacts[:, 0] == contacts[:, 1]][0])}",
                 "i != j", "a particle cannot touch itself")
        set_("contacts", contacts)
        if self.forces is None and m:
            fail("forces", None, f"array of shape ({m}, {d})", "contacts are given")
        set_("forces", finite_array("forces", np.zeros((0, d)) if self.forces is None else self.forces,
                                    shape=(m, d)))
        branch = pos[contacts[:, 0]] - pos[contacts[:, 1]] if self.branch is None else self.branch
        set_("branch", finite_array("branch", branch, shape=(m, d)))

        wp = np.zeros(0, dtype=np.int64) if self.wall_particles is None else self.wall_particles
        wp = finite_array("wall_particles", wp, ndim=1, dtype=np.int64)
        k = wp.shape[0]
        if k and (wp.min() < 0 or wp.max() >= n):
            fail("wall_particles", f"indices from {wp.min()} to {wp.max()}", f"0 <= index < {n}")
        set_("wall_particles", wp)
        for name in ("wall_forces", "wall_branch"):
            val = getattr(self, name)
            if val is None and k:
                fail(name, None, f"array of shape ({k}, {d})", "wall_particles are given")
            set_(name, finite_array(name, np.zeros((0, d)) if val is None else val, shape=(k, d)))

        if d == 2:
            set_("thickness", positive("thickness", self.thickness))
        elif self.thickness is not None:
            fail("thickness", self.thickness, "None for a 3D snapshot")
        set_("time", float(self.time))

    # ------------------------------------------------------------------ derived
    @property
    def dim(self) -> int:
        """Spatial dimension, 2 or 3."""
        return self.positions.shape[1]

    @property
    def n_particles(self) -> int:
        return self.positions.shape[0]

    @property
    def n_contacts(self) -> int:
        return self.contacts.shape[0]

    def particle_volumes(self) -> np.ndarray:
        """Particle volumes [m^3]: pi r^2 L_z (2D discs) or 4/3 pi r^3 (3D spheres)."""
        if self.dim == 2:
            return np.pi * self.radii**2 * self.thickness
        return 4.0 / 3.0 * np.pi * self.radii**3

    def normals(self) -> np.ndarray:
        """Unit contact normals n = l / |l| (from j to i), shape (m, d)."""
        return _unit(self.branch, "branch")

    def wall_normals(self) -> np.ndarray:
        """Unit wall-contact normals (from the contact point to the particle centre)."""
        return _unit(self.wall_branch, "wall_branch")

    def contact_counts(self, include_walls: bool = True) -> np.ndarray:
        """Number of contacts of each particle, shape (n,)."""
        counts = np.bincount(self.contacts.ravel(), minlength=self.n_particles).astype(float)
        if include_walls:
            counts += np.bincount(self.wall_particles, minlength=self.n_particles)
        return counts

    def fabric_sums(self, include_walls: bool = True) -> np.ndarray:
        """Per-particle sum over its contacts of n (x) n, shape (n, d, d)."""
        d = self.dim
        out = np.zeros((self.n_particles, d, d))
        nn = np.einsum("ci,cj->cij", *(2 * (self.normals(),)))
        np.add.at(out, self.contacts[:, 0], nn)
        np.add.at(out, self.contacts[:, 1], nn)
        if include_walls and self.wall_particles.size:
            wn = self.wall_normals()
            np.add.at(out, self.wall_particles, np.einsum("ci,cj->cij", wn, wn))
        return out

    def volume_factor(self) -> float:
        """L_z in 2D (a 2D 'volume' is area * L_z), 1 in 3D."""
        return self.thickness if self.dim == 2 else 1.0


def _unit(vectors: np.ndarray, name: str) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1)
    if np.any(length <= 0):
        fail(name, f"zero-length vector at index {int(np.argmin(length))}", "non-zero vectors",
             "a contact normal needs a direction")
    return vectors / length[:, None]
