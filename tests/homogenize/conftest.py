"""Small hand-checkable packings for the homogenize tests."""
import numpy as np
import pytest

from homogenize import Snapshot


def lattice_snapshot(kind="square", n=12, d=1e-3, force=2e-3, thickness=None, dim=2, velocities=None,
                     spins=None):
    """Touching equal particles of diameter d on a square / hexagonal / simple cubic lattice.

    Every nearest-neighbour pair is a contact with a repulsive normal force ``force`` [N]
    (force on i from j along x_i - x_j: compression).
    """
    if kind == "square":
        g = np.stack(np.meshgrid(*(np.arange(n),) * dim, indexing="ij"), -1).reshape(-1, dim)
        pos = g * d
    elif kind == "hex":
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        pos = np.c_[(i + 0.5 * j).ravel(), (j * np.sqrt(3) / 2).ravel()] * d
    else:
        raise ValueError(kind)
    diff = pos[:, None, :] - pos[None, :, :]
    dist = np.linalg.norm(diff, axis=-1)
    i, j = np.nonzero(np.triu(np.abs(dist - d) < 1e-9 * d))
    contacts = np.c_[j, i]  # (i, j) with either order is fine
    branch = pos[contacts[:, 0]] - pos[contacts[:, 1]]
    forces = force * branch / np.linalg.norm(branch, axis=1)[:, None]
    r = np.full(len(pos), d / 2)
    if dim == 2:
        lz = d if thickness is None else thickness
        masses = 2500.0 * np.pi * r**2 * lz
    else:
        lz = None
        masses = 2500.0 * 4 / 3 * np.pi * r**3
    return Snapshot(positions=pos, radii=r, masses=masses, contacts=contacts, forces=forces,
                    velocities=velocities, spins=spins, thickness=lz)


@pytest.fixture
def lattice():
    return lattice_snapshot
