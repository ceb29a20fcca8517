"""Verlet neighbour lists from a cell list, and carrying contact history across rebuilds.

A pair (i, j), i < j, is listed when its surface gap is below the skin:
|x_i - x_j| < r_i + r_j + skin (minimum image; Lees-Edwards aware). The list is rebuilt when
2 max|displacement since the rebuild| (+ the Lees-Edwards offset change) exceeds the skin, so no
contact can be missed in between. Pairs are sorted by the key i n + j; history arrays
(delta_max, tangential spring, rolling spring) are carried to the new list by matching keys
(a linear merge of two sorted key arrays), so no history is lost by a rebuild.

Wall lists hold (wall w, particle i) with key w n + i when n_w . x_i - offset_w - r_i < skin
(and, for a finite wall, its centre projection t . x_i lies within the extent widened by skin).

``box`` is the float array [lo_x, lo_y, L_x, L_y, periodic_x, periodic_y, le_offset,
le_velocity] [m, m, m, m, -, -, m, m/s] shared with the force kernels.
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: nogil: rebuilds of replicas in Python threads run concurrently (micro.dem.ensemble)
jit = numba.njit(cache=True, nogil=True)


@numba.njit(inline="always")
def image_lengths(box):
    """The box entries :func:`minimum_image_within` reads, as scalars: (L_x, L_y, le_offset,
    half_x, half_y) [m], with half_x = L_x / 2 along a periodic x axis and inf along a
    non-periodic one (its comparisons never fire; likewise y). A loop over pairs reads them once:
    testing the periodic flags and reloading the box entries per pair cost the step kernel's pair
    loop about a sixth of its time (measured: 37.5 -> 31.2 ns per listed pair, sheared 2,000-disc
    cell, the same results bit for bit)."""
    half_x = 0.5 * box[2] if box[4] != 0.0 else np.inf
    half_y = 0.5 * box[3] if box[5] != 0.0 else np.inf
    return box[2], box[3], box[6], half_x, half_y


@numba.njit(inline="always")
def minimum_image_within(xi, yi, xj, yj, length_x, length_y, offset, half_x, half_y):
    """:func:`minimum_image` with the box entries of :func:`image_lengths` given (the same
    arithmetic, so the same results bit for bit)."""
    dx = xi - xj
    dy = yi - yj
    k = 0.0
    if dy > half_y:
        dy -= length_y
        k = 1.0
        dx -= offset
    elif dy < -half_y:
        dy += length_y
        k = -1.0
        dx += offset
    if dx > half_x:
        dx -= length_x
        if dx > half_x:
            dx -= length_x
    elif dx < -half_x:
        dx += length_x
        if dx < -half_x:
            dx += length_x
    return dx, dy, k


@numba.njit(inline="always")
def minimum_image(xi, yi, xj, yj, box):
    """Separation (dx, dy) = x_i - image(x_j) [m] and the y image index k (the image of j is
    shifted by k L_y in y and by k le_offset in x, moving with k le_velocity in x).

    Positions are kept wrapped in the box, so |dy| < L_y and |dx - k offset| < 2 L_x: plain
    comparisons replace floor() on the hot path (same results)."""
    length_x, length_y, offset, half_x, half_y = image_lengths(box)
    return minimum_image_within(xi, yi, xj, yj, length_x, length_y, offset, half_x, half_y)


@jit
def _cell_index(value, lower, width, count, periodic):
    c = int(math.floor((value - lower) / width))
    if periodic:
        c %= count
    elif c < 0:
        c = 0
    elif c >= count:
        c = count - 1
    return c


@jit
def _insert_sorted(out_j, start, count, j):
    """Insert j into out_j[start:count] keeping it ascending (segments are short)."""
    k = count
    while k > start and out_j[k - 1] > j:
        out_j[k] = out_j[k - 1]
        k -= 1
    out_j[k] = j


@jit
def build_pairs_brute(position, radius, box, skin, out_i, out_j):
    """All pairs i < j with gap < skin by double loop (reference and small systems).

    Returns the number of pairs; if it exceeds the capacity len(out_i), nothing beyond the
    capacity is written and the full count is returned (the caller grows and retries)."""
    n = position.shape[0]
    cap = out_i.shape[0]
    count = 0
    for i in range(n):
        for j in range(i + 1, n):
            dx, dy, k = minimum_image(position[i, 0], position[i, 1], position[j, 0],
                                      position[j, 1], box)
            cut = radius[i] + radius[j] + skin
            if dx * dx + dy * dy < cut * cut:
                if count < cap:
                    out_i[count] = i
                    out_j[count] = j
                count += 1
    return count


@jit
def build_pairs_cells(position, radius, box, skin, out_i, out_j):
    """Pairs i < j with gap < skin from a cell list of cell width >= 2 r_max + skin.

    Needs >= 3 cells along each periodic axis (the caller falls back to brute force
    otherwise). Cells are filled by a counting sort; for each particle the 3 rows of cells
    around it are scanned, and in rows across the Lees-Edwards boundary the x range is shifted
    by the offset (up to 3 cells). Output sorted by (i, j). Same return convention as
    :func:`build_pairs_brute`."""
    n = position.shape[0]
    cap = out_i.shape[0]
    rmax = 0.0
    for i in range(n):
        if radius[i] > rmax:
            rmax = radius[i]
    rc = 2.0 * rmax + skin
    lox, loy, lx, ly = box[0], box[1], box[2], box[3]
    perx = box[4] != 0.0
    pery = box[5] != 0.0
    # non-periodic axes: extend the grid to the particles' bounding box
    if not perx:
        xmin = position[:, 0].min()
        xmax = position[:, 0].max()
        lox = xmin
        lx = max(xmax - xmin, rc)
    if not pery:
        ymin = position[:, 1].min()
        ymax = position[:, 1].max()
        loy = ymin
        ly = max(ymax - ymin, rc)
    ncx = max(1, int(lx / rc))
    ncy = max(1, int(ly / rc))
    wx = lx / ncx
    wy = ly / ncy
    cell = np.empty(n, dtype=np.int64)
    head = np.zeros(ncx * ncy + 1, dtype=np.int64)
    for i in range(n):
        cx = _cell_index(position[i, 0], lox, wx, ncx, perx)
        cy = _cell_index(position[i, 1], loy, wy, ncy, pery)
        cell[i] = cy * ncx + cx
        head[cell[i] + 1] += 1
    for c in range(ncx * ncy):
        head[c + 1] += head[c]
    fill = head[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    count = 0
    offset = box[6] if pery else 0.0
    for i in range(n):
        start = count
        xi = position[i, 0]
        yi = position[i, 1]
        cy = cell[i] // ncx
        for dyc in range(-1, 2):
            row = cy + dyc
            shift = 0.0
            if row < 0:
                if not pery:
                    continue
                row += ncy
                shift = offset       # j in the top row seen from below: image x_j - offset
            elif row >= ncy:
                if not pery:
                    continue
                row -= ncy
                shift = -offset      # j in the bottom row seen from above: image x_j + offset
            if ncy < 3 and dyc != 0 and (row == cy):
                continue
            xc = xi + shift
            lo_c = int(math.floor((xc - lox - rc) / wx))
            hi_c = int(math.floor((xc - lox + rc) / wx))
            if not perx:
                lo_c = max(lo_c, 0)
                hi_c = min(hi_c, ncx - 1)
            for cxx in range(lo_c, hi_c + 1):
                cx = cxx % ncx if perx else cxx
                c = row * ncx + cx
                for m in range(head[c], head[c + 1]):
                    j = members[m]
                    if j <= i:
                        continue
                    dx, dy, k = minimum_image(xi, yi, position[j, 0], position[j, 1], box)
                    cut = radius[i] + radius[j] + skin
                    if dx * dx + dy * dy < cut * cut:
                        if count < cap:
                            out_i[count] = i
                            _insert_sorted(out_j, start, count, j)
                        count += 1
    return count


def cells_usable(box: np.ndarray, radius: np.ndarray, skin: float) -> bool:
    """Cell lists need >= 3 cells along each periodic axis (else pairs repeat)."""
    rc = 2.0 * float(radius.max()) + skin
    for axis in (0, 1):
        if box[4 + axis] != 0.0 and int(box[2 + axis] / rc) < 3:
            return False
    return True


def build_pairs(position, radius, box, skin, capacity_hint=0):
    """Sorted pair arrays (i, j) [int64] of all pairs with gap < skin."""
    builder = build_pairs_cells if cells_usable(box, radius, skin) else build_pairs_brute
    capacity = max(int(capacity_hint), 4 * position.shape[0] + 16)
    while True:
        out_i = np.empty(capacity, dtype=np.int64)
        out_j = np.empty(capacity, dtype=np.int64)
        count = builder(position, radius, box, skin, out_i, out_j)
        if count <= capacity:
            return out_i[:count].copy(), out_j[:count].copy()
        capacity = int(count * 1.2) + 16


@numba.njit(inline="always")
def wall_listed(w, i, position, radius, wall_normal, wall_offset, wall_servo, skin):
    """True when particle i belongs in wall w's Verlet list: n . x - offset - r < skin and, for a
    finite wall (wall_servo[w, 4] != 0), s_lo - skin <= t . x <= s_hi + skin with
    t = (-n_y, n_x) (the kernel adds the tangential wall travel to the rebuild criterion)."""
    nx = wall_normal[w, 0]
    ny = wall_normal[w, 1]
    gap = nx * position[i, 0] + ny * position[i, 1] - wall_offset[w] - radius[i]
    if not gap < skin:
        return False
    if wall_servo[w, 4] != 0.0:
        s = -ny * position[i, 0] + nx * position[i, 1]
        if s < wall_servo[w, 5] - skin or s > wall_servo[w, 6] + skin:
            return False
    return True


@jit
def build_wall_pairs(position, radius, wall_normal, wall_offset, wall_servo, skin):
    """(wall, particle) lists (:func:`wall_listed`), sorted by key w n + i.

    ``wall_servo`` rows (W, 7): columns 4-6 = [finite, s_lo, s_hi] (the current extent)."""
    n = position.shape[0]
    nw = wall_normal.shape[0]
    count = 0
    for w in range(nw):
        for i in range(n):
            if wall_listed(w, i, position, radius, wall_normal, wall_offset, wall_servo, skin):
                count += 1
    ow = np.empty(count, dtype=np.int64)
    oi = np.empty(count, dtype=np.int64)
    k = 0
    for w in range(nw):
        for i in range(n):
            if wall_listed(w, i, position, radius, wall_normal, wall_offset, wall_servo, skin):
                ow[k] = w
                oi[k] = i
                k += 1
    return ow, oi


@jit
def match_keys(old_key, new_key):
    """For each new key, the index of the same key in ``old_key`` or -1 (both ascending)."""
    out = np.full(new_key.shape[0], -1, dtype=np.int64)
    a = 0
    n_old = old_key.shape[0]
    for b in range(new_key.shape[0]):
        while a < n_old and old_key[a] < new_key[b]:
            a += 1
        if a < n_old and old_key[a] == new_key[b]:
            out[b] = a
    return out


def carry_history(old, index):
    """New history array: rows of ``old`` at ``index`` (zero where index is -1); None stays None.
    """
    if old is None:
        return None
    new = np.zeros((index.shape[0],) + old.shape[1:], dtype=old.dtype)
    found = index >= 0
    new[found] = old[index[found]]
    return new
