"""numba kernels of the coarse-graining sums (Weinhart et al. 2012, Granular Matter 14:289).

Kept apart from the Python API (``coarse_grain.py``): plain arrays in, plain
arrays out, no validation. Every kernel is a module-level ``@njit(cache=True)``
function; the kernel kind is a runtime integer (GAUSSIAN or LUCY), which costs
nothing measurable (docs/dem.md, "Numba notes").

Geometry: grids are always 3-D here (a 2D grid has nz = 1, z = 0, hz = 1) and
positions are padded to three components, so one code path serves 2D and 3D.

Kernels (r = |x|, dimension-dependent normalisation ``norm`` from the caller):

* Gaussian, cut at R = cut * w:  phi = norm exp(-r^2 / (2 w^2)) for r < R
* Lucy, cutoff c:                phi = norm (1 + 3q)(1 - q)^3, q = r / c < 1

Line integral along a segment (the contact term): with u the coordinate along
the segment measured from the foot of the perpendicular from the grid point,
t the perpendicular distance, L the segment length and [u0, u1] the segment
clipped to the kernel support |u| <= sqrt(R^2 - t^2),

    psi = (1/L) int_{u0}^{u1} phi(sqrt(t^2 + u^2)) du

in closed form:
* Gaussian: norm exp(-t^2/(2w^2)) w sqrt(pi/2) [erf(u1/(sqrt2 w)) - erf(u0/(sqrt2 w))] / L
* Lucy: (1 + 3q)(1 - q)^3 = 1 - 6q^2 + 8q^3 - 3q^4, q^2 = (t^2 + u^2)/c^2, each term
  integrated exactly; int (t^2+u^2)^(3/2) du = u (2u^2 + 5t^2) sqrt(t^2+u^2)/8
  + 3 t^4 asinh(u/t) / 8.
Both are exact for the cut kernel up to floating point (erf/asinh to ~1e-16).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

GAUSSIAN = 0
LUCY = 1

_SQRT2 = math.sqrt(2.0)
_SQRT_HALF_PI = math.sqrt(0.5 * math.pi)


@njit(cache=True)
def point_value(kind, r2, width, cutoff, norm):
    """phi at squared distance r2 [1/m^d]."""
    if r2 >= cutoff * cutoff:
        return 0.0
    if kind == GAUSSIAN:
        return norm * math.exp(-0.5 * r2 / (width * width))
    q = math.sqrt(r2) / cutoff
    return norm * (1.0 + 3.0 * q) * (1.0 - q) ** 3


@njit(cache=True)
def _lucy_primitive(u, t2, cutoff):
    """Antiderivative in u of 1 - 6q^2 + 8q^3 - 3q^4, q^2 = (t2 + u^2)/c^2."""
    c2 = cutoff * cutoff
    u2 = u * u
    i2 = (t2 * u + u2 * u / 3.0) / c2
    i4 = (t2 * t2 * u + 2.0 * t2 * u2 * u / 3.0 + u2 * u2 * u / 5.0) / (c2 * c2)
    i3 = u * (2.0 * u2 + 5.0 * t2) * math.sqrt(t2 + u2) / 8.0
    if t2 > 0.0:
        i3 += 0.375 * t2 * t2 * math.asinh(u / math.sqrt(t2))
    i3 /= c2 * cutoff
    return u - 6.0 * i2 + 8.0 * i3 - 3.0 * i4


@njit(cache=True)
def line_value(kind, t2, u0, u1, width, cutoff, norm):
    """int_{u0}^{u1} phi(sqrt(t2 + u^2)) du over the part inside the support [1/m^(d-1)]."""
    c2 = cutoff * cutoff
    if t2 >= c2:
        return 0.0
    h = math.sqrt(c2 - t2)
    a = max(u0, -h)
    b = min(u1, h)
    if b <= a:
        return 0.0
    if kind == GAUSSIAN:
        s = _SQRT2 * width
        return (norm * math.exp(-0.5 * t2 / (width * width)) * width * _SQRT_HALF_PI
                * (math.erf(b / s) - math.erf(a / s)))
    return norm * (_lucy_primitive(b, t2, cutoff) - _lucy_primitive(a, t2, cutoff))


@njit(cache=True)
def segment_value(kind, ax, ay, az, bx, by, bz, gx, gy, gz, width, cutoff, norm):
    """psi = int_0^1 phi(|a + s (b - a) - g|) ds for the segment a -> b and grid point g."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    px, py, pz = ax - gx, ay - gy, az - gz
    if length <= 1e-12 * cutoff:
        return point_value(kind, px * px + py * py + pz * pz, width, cutoff, norm)
    ex, ey, ez = dx / length, dy / length, dz / length
    u0 = px * ex + py * ey + pz * ez
    qx, qy, qz = px - u0 * ex, py - u0 * ey, pz - u0 * ez
    t2 = qx * qx + qy * qy + qz * qz
    return line_value(kind, t2, u0, u0 + length, width, cutoff, norm) / length


@njit(cache=True)
def _index_range(lo, hi, origin, spacing, n):
    i0 = max(0, int(math.ceil((lo - origin) / spacing)))
    i1 = min(n - 1, int(math.floor((hi - origin) / spacing)))
    return i0, i1


@njit(cache=True)
def particle_sums(positions, values, origin, spacing, shape, kind, width, cutoff, norm):
    """out[i, j, k, q] = sum_p values[p, q] phi(g_ijk - x_p).

    positions (n, 3), values (n, nq), origin/spacing (3,), shape (3,) int.
    """
    nx, ny, nz = shape[0], shape[1], shape[2]
    nq = values.shape[1]
    out = np.zeros((nx, ny, nz, nq))
    c2 = cutoff * cutoff
    for p in range(positions.shape[0]):
        x, y, z = positions[p, 0], positions[p, 1], positions[p, 2]
        i0, i1 = _index_range(x - cutoff, x + cutoff, origin[0], spacing[0], nx)
        j0, j1 = _index_range(y - cutoff, y + cutoff, origin[1], spacing[1], ny)
        k0, k1 = _index_range(z - cutoff, z + cutoff, origin[2], spacing[2], nz)
        for i in range(i0, i1 + 1):
            dx = origin[0] + i * spacing[0] - x
            for j in range(j0, j1 + 1):
                dy = origin[1] + j * spacing[1] - y
                for k in range(k0, k1 + 1):
                    dz = origin[2] + k * spacing[2] - z
                    r2 = dx * dx + dy * dy + dz * dz
                    if r2 < c2:
                        phi = point_value(kind, r2, width, cutoff, norm)
                        for q in range(nq):
                            out[i, j, k, q] += phi * values[p, q]
    return out


@njit(cache=True)
def segment_sums(starts, ends, values, origin, spacing, shape, kind, width, cutoff, norm):
    """out[i, j, k, q] = sum_c values[c, q] psi_c(g_ijk), psi the line integral over start -> end."""
    nx, ny, nz = shape[0], shape[1], shape[2]
    nq = values.shape[1]
    out = np.zeros((nx, ny, nz, nq))
    for c in range(starts.shape[0]):
        ax, ay, az = starts[c, 0], starts[c, 1], starts[c, 2]
        bx, by, bz = ends[c, 0], ends[c, 1], ends[c, 2]
        i0, i1 = _index_range(min(ax, bx) - cutoff, max(ax, bx) + cutoff, origin[0], spacing[0], nx)
        j0, j1 = _index_range(min(ay, by) - cutoff, max(ay, by) + cutoff, origin[1], spacing[1], ny)
        k0, k1 = _index_range(min(az, bz) - cutoff, max(az, bz) + cutoff, origin[2], spacing[2], nz)
        for i in range(i0, i1 + 1):
            gx = origin[0] + i * spacing[0]
            for j in range(j0, j1 + 1):
                gy = origin[1] + j * spacing[1]
                for k in range(k0, k1 + 1):
                    gz = origin[2] + k * spacing[2]
                    psi = segment_value(kind, ax, ay, az, bx, by, bz, gx, gy, gz, width, cutoff, norm)
                    if psi != 0.0:
                        for q in range(nq):
                            out[i, j, k, q] += psi * values[c, q]
    return out


@njit(cache=True)
def segment_values_at(starts, ends, points, kind, width, cutoff, norm):
    """psi of each segment at each point, shape (n_segments, n_points) (tests and diagnostics)."""
    out = np.zeros((starts.shape[0], points.shape[0]))
    for c in range(starts.shape[0]):
        for g in range(points.shape[0]):
            out[c, g] = segment_value(kind, starts[c, 0], starts[c, 1], starts[c, 2],
                                      ends[c, 0], ends[c, 1], ends[c, 2],
                                      points[g, 0], points[g, 1], points[g, 2], width, cutoff, norm)
    return out


@njit(cache=True)
def point_values_at(r2, kind, width, cutoff, norm):
    """phi at an array of squared distances."""
    out = np.empty(r2.shape[0])
    for g in range(r2.shape[0]):
        out[g] = point_value(kind, r2[g], width, cutoff, norm)
    return out
