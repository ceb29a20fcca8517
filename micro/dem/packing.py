"""Initial packings: random polydisperse discs at a target area fraction in a periodic box.

Positions are drawn uniformly, then overlaps are removed geometrically (each overlapping pair
is pushed apart along its normal by a fraction of the overlap, Jacobi-style, lists rebuilt
every few sweeps) until the largest overlap is below ``max_overlap`` times the mean diameter.
At area fractions above jamming (about 0.82-0.84 for this polydispersity) a residual overlap
remains; the DEM run relaxes it.

The overlap removal is public for the scenes that build on a packing: :func:`push_apart` (one
sweep) and :func:`fit_into_cell` (a packing moved into a walled rectangle, as the Jenike cell
and the biaxial box do).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from micro.dem.d2.neighbours import build_pairs, minimum_image
from micro.dem.scene import Box, Particles, SizeDistribution, TIO2_DENSITY
from micro.validation import in_range, positive


@numba.njit(cache=True)
def push_apart(position, radius, pair_i, pair_j, box, fraction):
    """One Jacobi sweep of geometric overlap removal, in place.

    Every overlapping pair (i, j) of the candidate list ``pair_i``, ``pair_j`` (e.g. from
    :func:`micro.dem.d2.neighbours.build_pairs`) is pushed apart along its normal by ``fraction``
    of its overlap delta = r_i + r_j - |x_i - x_j| [m], half to each disc; the shifts of all pairs
    are summed first and applied together. Distances use the minimum image of ``box`` (the
    packed box vector of :mod:`micro.dem.layout`), and positions are wrapped back into the box
    along its periodic directions. ``position`` (n, 2) [m] is changed; ``radius`` (n,) [m].
    Returns the largest overlap [m] found before the sweep (0 when none overlaps)."""
    shift = np.zeros_like(position)
    worst = 0.0
    for p in range(pair_i.shape[0]):
        i = pair_i[p]
        j = pair_j[p]
        dx, dy, k = minimum_image(position[i, 0], position[i, 1], position[j, 0],
                                  position[j, 1], box)
        dist = math.sqrt(dx * dx + dy * dy) + 1e-300
        delta = radius[i] + radius[j] - dist
        if delta > 0.0:
            if delta > worst:
                worst = delta
            s = 0.5 * fraction * delta / dist
            shift[i, 0] += s * dx
            shift[i, 1] += s * dy
            shift[j, 0] -= s * dx
            shift[j, 1] -= s * dy
    for i in range(position.shape[0]):
        position[i, 0] += shift[i, 0]
        position[i, 1] += shift[i, 1]
        for a in range(2):
            if box[4 + a] != 0.0:
                position[i, a] = box[a] + (position[i, a] - box[a]) % box[2 + a]
    return worst


def fit_into_cell(position, radius, width: float, height: float, tolerance: float,
                  sweeps: int = 3000) -> float:
    """Move discs into a walled rectangle and relax their overlaps, in place.

    Each sweep clips the centres to r <= x <= width - r and r <= y <= height - r ([m]) and pushes
    overlapping pairs apart (:func:`push_apart`, fraction 0.8; candidate pairs rebuilt every 10
    sweeps with a skin of 0.3 mean diameters, no periodic directions), until the largest pair
    overlap is below ``tolerance`` [m] or ``sweeps`` run out; the centres are clipped once more
    at the end. ``position`` (n, 2) [m] is changed; ``radius`` (n,) [m]. Returns the largest pair
    overlap [m] of the last sweep (the walled cells, :mod:`micro.scenes.jenike` and
    :mod:`micro.scenes.biaxial`, move a periodic :func:`random_packing` into their walls with
    it)."""
    box = np.array([0.0, 0.0, width, height, 0.0, 0.0, 0.0, 0.0])
    skin = 0.3 * 2.0 * float(radius.mean())
    worst = math.inf
    for sweep in range(sweeps):
        np.clip(position[:, 0], radius, width - radius, out=position[:, 0])
        np.clip(position[:, 1], radius, height - radius, out=position[:, 1])
        if sweep % 10 == 0:
            pi, pj = build_pairs(position, radius, box, skin)
        worst = push_apart(position, radius, pi, pj, box, 0.8)
        if worst < tolerance:
            break
    np.clip(position[:, 0], radius, width - radius, out=position[:, 0])
    np.clip(position[:, 1], radius, height - radius, out=position[:, 1])
    return worst


def random_packing(n: int, area_fraction: float = 0.84, *,
                   sizes: SizeDistribution = SizeDistribution(), aspect: float = 1.0,
                   seed: int = 0, max_overlap: float = 0.01, sweeps: int = 2000,
                   density: float = TIO2_DENSITY):
    """(Particles, Box) for ``n`` discs in a doubly periodic box of width/height ``aspect``.

    The box area follows from the area fraction: A = sum(pi r^2) / phi.
    """
    n = int(positive("n", n))
    phi = in_range("area_fraction", area_fraction, 0.0, 0.95, low_open=True)
    rng = np.random.default_rng(seed)
    radius = 0.5 * sizes.sample(n, rng)
    area = float(np.sum(np.pi * radius**2)) / phi
    ly = math.sqrt(area / aspect)
    lx = area / ly
    position = rng.uniform(0.0, 1.0, (n, 2)) * np.array([lx, ly])
    box = np.array([0.0, 0.0, lx, ly, 1.0, 1.0, 0.0, 0.0])
    skin = 0.3 * sizes.mean
    d = sizes.mean
    for sweep in range(sweeps):
        if sweep % 10 == 0:
            pi, pj = build_pairs(position, radius, box, skin)
        worst = push_apart(position, radius, pi, pj, box, 0.8)
        if worst < max_overlap * d:
            break
    # spatial order (rows of cells one diameter high, alternating direction): neighbours in
    # space are neighbours in memory, which keeps the pair loop in cache for large n
    ncx = max(1, int(lx / d))
    row = np.floor(position[:, 1] / d).astype(np.int64)
    col = np.floor(position[:, 0] / d * 1.0).astype(np.int64)
    col = np.where(row % 2 == 0, col, ncx - 1 - col)
    order = np.lexsort((position[:, 0] * np.where(row % 2 == 0, 1, -1), col, row))
    particles = Particles(position[order], radius[order], density=density)
    return particles, Box((0.0, 0.0), (lx, ly), (True, True))
