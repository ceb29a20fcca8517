"""Structured triangle meshes and dof selection by position (vector P2 bases).

Lengths in m. Meshes are scikit-fem :class:`skfem.MeshTri` built with
``MeshTri.init_tensor`` (each rectangle cut into two triangles).
"""
from __future__ import annotations

import numpy as np
from skfem import Basis, MeshTri

__all__ = ["rectangle", "geometric", "dof_components", "select_dofs", "periodic_pairs", "facets_where"]


def geometric(length: float, n: int, ratio: float = 1.0) -> np.ndarray:
    """``n + 1`` coordinates on [0, length]; element sizes grow geometrically from 0 to ``length``.

    The last element is ``ratio`` times the first (``ratio = 1``: uniform).
    """
    if int(n) != n or n < 1:
        raise ValueError(f"number of elements n = {n!r} must be an integer >= 1")
    if not ratio > 0:
        raise ValueError(f"ratio = {ratio!r} must be > 0")
    q = ratio ** (1.0 / (n - 1)) if n > 1 else 1.0
    h = q ** np.arange(n)
    return length * np.concatenate([[0.0], np.cumsum(h) / h.sum()])


def rectangle(length: float, height: float, nx: int, ny: int, x=None, y=None) -> MeshTri:
    """Rectangle [0, length] x [0, height] with ``nx * ny * 2`` triangles (or given coordinates)."""
    if not (length > 0 and height > 0):
        raise ValueError(f"length = {length!r} m and height = {height!r} m must be > 0")
    x = np.linspace(0.0, length, nx + 1) if x is None else np.asarray(x, float)
    y = np.linspace(0.0, height, ny + 1) if y is None else np.asarray(y, float)
    return MeshTri.init_tensor(x, y)


def dof_components(basis: Basis) -> np.ndarray:
    """Displacement component (0 = x, 1 = y) of every dof of a vector P2 basis."""
    comp = -np.ones(basis.N, dtype=np.int64)
    for k in range(2):
        comp[basis.nodal_dofs[k]] = k
        if basis.facet_dofs.size:
            comp[basis.facet_dofs[k]] = k
    if np.any(comp < 0):
        raise ValueError("dof_components supports vector P1/P2 bases (nodal and facet dofs only)")
    return comp


def select_dofs(basis: Basis, where, component: int | None = None) -> np.ndarray:
    """Dofs whose location ``(x, y)`` satisfies ``where(x, y)`` (vectorised), of one component."""
    x, y = basis.doflocs
    mask = np.asarray(where(x, y), dtype=bool)
    if component is not None:
        mask &= dof_components(basis) == component
    return np.flatnonzero(mask)


def periodic_pairs(basis: Basis, length: float, tol: float = 1e-9):
    """``(slaves, masters)``: the dofs at ``x = length`` tied to the dofs at ``x = 0`` (same y, component)."""
    x, y = basis.doflocs
    comp = dof_components(basis)
    scale = tol * max(length, np.ptp(y))
    right = np.flatnonzero(np.abs(x - length) < scale)
    left = np.flatnonzero(np.abs(x) < scale)
    kr = np.lexsort((y[right], comp[right]))
    kl = np.lexsort((y[left], comp[left]))
    right, left = right[kr], left[kl]
    if right.size != left.size or np.any(np.abs(y[right] - y[left]) > scale) or np.any(comp[right] != comp[left]):
        raise ValueError("periodic_pairs: the dofs on x = 0 and x = length do not match")
    return right, left


def facets_where(mesh: MeshTri, where) -> np.ndarray:
    """Boundary facets whose midpoint satisfies ``where(x, y)``."""
    mid = mesh.p[:, mesh.facets].mean(axis=1)
    bnd = np.zeros(mesh.facets.shape[1], dtype=bool)
    bnd[mesh.boundary_facets()] = True
    return np.flatnonzero(bnd & np.asarray(where(mid[0], mid[1]), dtype=bool))
