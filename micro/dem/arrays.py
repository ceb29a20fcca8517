"""The engine's last observed step as plain arrays, in the layout ``homogenize`` reads.

The DEM does not import ``homogenize`` (layers depend downwards); this function only names
the arrays the way :class:`homogenize.snapshot.Snapshot` takes them, so a caller composes
``Snapshot(**contact_arrays(engine))``. Conventions: contact (i, j) carries the force on i
from j, f = f_n n + f_t with n the unit minimum-image vector from j to i, and the branch vector
x_i - x_j (minimum image); a wall contact carries the force on the particle from the wall and
the vector from the contact point to the particle centre, (n_w . x_i - offset) n_w.
Call after an observed step (``engine.advance(k, observe=True)``).
"""

from __future__ import annotations

import numpy as np

from micro.dem.d2.neighbours import minimum_image


def contact_arrays(engine) -> dict:
    """Positions, radii, masses, velocities, spins, rotations, contacts with forces and branch
    vectors, wall contacts, thickness [m] and time [s] of the last observed step (SI)."""
    s = engine.state
    rec = engine.record
    active = np.flatnonzero(rec[:, 3] >= 0) if rec.shape[0] == s.pair_i.shape[0] else \
        np.zeros(0, dtype=np.int64)
    contacts = np.column_stack([s.pair_i[active], s.pair_j[active]]).astype(np.int64)
    branch = np.zeros((active.size, 2))
    for k, p in enumerate(active):
        dx, dy, _ = minimum_image(s.position[s.pair_i[p], 0], s.position[s.pair_i[p], 1],
                                  s.position[s.pair_j[p], 0], s.position[s.pair_j[p], 1], s.box)
        branch[k] = dx, dy
    normal = branch / np.linalg.norm(branch, axis=1, keepdims=True) if active.size else branch
    forces = rec[active, 0:1] * normal + rec[active, 1:3]
    wrec = engine.wall_record
    wall_active = np.flatnonzero(wrec[:, 3] >= 0) if wrec.shape[0] == s.wall_i.shape[0] else \
        np.zeros(0, dtype=np.int64)
    wall_particles = s.wall_i[wall_active].astype(np.int64)
    wall_normals = s.wall_normal[s.wall_w[wall_active]]
    distance = np.einsum("ij,ij->i", wall_normals, s.position[wall_particles]) \
        - s.wall_offset[s.wall_w[wall_active]]
    return {
        "positions": s.position.copy(), "radii": s.radius.copy(), "masses": s.mass.copy(),
        "velocities": s.velocity.copy(),
        "spins": None if s.omega is None else s.omega[:, 0].copy(),
        "rotations": None if s.angle is None else s.angle[:, 0].copy(),
        "contacts": contacts, "forces": forces, "branch": branch,
        "wall_particles": wall_particles,
        "wall_forces": wrec[wall_active, 0:1] * wall_normals + wrec[wall_active, 1:3],
        "wall_branch": distance[:, None] * wall_normals,
        "thickness": engine.scene.particles.thickness, "time": s.time,
    }
