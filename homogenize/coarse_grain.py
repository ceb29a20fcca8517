"""Coarse-grained continuum fields on a grid (Weinhart et al. 2012, Granular Matter 14:289).

With a normalised kernel phi (int phi dV = 1) and, for each contact, its line
integral psi_c(r) = int_0^1 phi(r - x_i + s l_c) ds along the branch vector:

    rho(r)  = sum_p m_p phi(r - x_p)                                  [kg/m^3]
    j(r)    = sum_p m_p v_p phi(r - x_p),   V = j / rho               [kg/(m^2 s)], [m/s]
    sigma_k = sum_p m_p (v_p - V)(x)(v_p - V) phi = sum_p m v v phi - j (x) j / rho
    sigma_c = sum_c f_c (x) l_c psi_c + sum_w f_w (x) b_w psi_w        [Pa]

Weinhart et al. write sigma = -(sigma_k + sigma_c) (tension positive); the code
forms that expression and converts it once (``conventions``), so the stresses
returned are compression positive. In 2D the kernel is per area and the fields
per volume are divided by L_z (density, momentum, stresses, number density).

Also (number-weighted, n(r) = sum_p phi(r - x_p)):

    fabric F(r)       = sum_p phi sum_{c of p} n (x) n / n(r)     [-] (trace = Z(r))
    coordination Z(r) = sum_p phi Z_p / n(r)                      [-]
    solid fraction    = sum_p V_p phi                              [-]
    spin omega(r)     = sum_p I_p omega_p phi / sum_p I_p phi      [rad/s]
    vorticity         = curl V (2D: dVy/dx - dVx/dy)               [1/s]
    excess rotation   = omega - vorticity / 2                      [rad/s]

Time averaging over snapshots averages the linear sums (rho, j, sum m v v phi,
sigma_c, ...) with equal weights; V = <j>/<rho>, and the kinetic stress is the
fluctuation about that time-averaged V (it includes temporal fluctuations).
Vorticity uses numpy.gradient on the grid (central differences, error O(h^2) for a smooth
field; one-sided at the edges); axes with a single node are taken as homogeneous (zero
derivative). It converges with h only for a kernel without a jump: Lucy, or the Gaussian with
its default cut = 5 (``Gaussian``; docs/homogenize.md "Gradients of coarse-grained fields").
Fields are NaN where the kernel sums that divide them vanish.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import erf

from . import cg_kernels as K
from ._checks import fail, finite_array, positive
from .conventions import to_compression_positive
from .snapshot import Snapshot


# ----------------------------------------------------------------------------- kernels
@dataclass(frozen=True)
class Gaussian:
    """Gaussian kernel of per-component standard deviation ``width`` [m], cut at ``cut * width``.

    phi(r) = exp(-r^2 / (2 w^2)) / Z_d for r < R = cut * w, normalised on the cut domain:
    Z_2 = 2 pi w^2 (1 - exp(-R^2/(2w^2))),
    Z_3 = (2 pi w^2)^(3/2) [erf(R/(sqrt2 w)) - sqrt(2/pi) (R/w) exp(-R^2/(2w^2))].

    The cut makes phi jump by phi(R) = exp(-cut^2/2) / Z_d at r = R, so every CG field jumps
    where a particle or branch vector crosses a support sphere, and a finite-difference
    gradient of a field (vorticity, div sigma) stops converging with the grid spacing h at a
    floor ~ (cut/3) exp(-(cut^2 - 9)/2) x 1e-3 |sigma| / w (2D, measured; docs/homogenize.md
    "Gradients of coarse-grained fields"). The default cut = 5 puts that floor at ~5e-7
    |sigma| / w, below the O(h^2) central-difference error of any grid coarser than w/100,
    so gradients converge as h^2; cut = 3 (floor ~1e-3 |sigma| / w) is fine for the fields
    themselves but not for their gradients.
    """

    width: float
    cut: float = 5.0

    def __post_init__(self):
        object.__setattr__(self, "width", positive("width", self.width))
        object.__setattr__(self, "cut", positive("cut", self.cut))

    kind = K.GAUSSIAN
    name = "gaussian"

    @property
    def cutoff(self) -> float:
        """Support radius R [m]."""
        return self.cut * self.width

    def normalisation(self, dim: int) -> float:
        """1 / Z_d [1/m^d]."""
        w, a = self.width, self.cut
        if dim == 2:
            return 1.0 / (2 * math.pi * w**2 * (-math.expm1(-0.5 * a * a)))
        mass = erf(a / math.sqrt(2)) - math.sqrt(2 / math.pi) * a * math.exp(-0.5 * a * a)
        return 1.0 / ((2 * math.pi * w**2) ** 1.5 * mass)


@dataclass(frozen=True)
class Lucy:
    """Lucy kernel of cutoff ``cutoff`` = c [m]: phi = N_d (1 + 3q)(1 - q)^3, q = r/c <= 1.

    N_2 = 5 / (pi c^2), N_3 = 105 / (16 pi c^3). Its per-component standard
    deviation is about 0.30 c in 2D (Gaussian-equivalent width).
    """

    cutoff: float

    def __post_init__(self):
        object.__setattr__(self, "cutoff", positive("cutoff", self.cutoff))

    kind = K.LUCY
    name = "lucy"

    def std(self, dim: int) -> float:
        """Per-component standard deviation [m], sqrt(<r^2>/d).

        <r^2> = int r^2 phi dV = 5 c^2 / 28 (2D), c^2 / 4 (3D), so the std is
        c sqrt(5/56) = 0.299 c (2D) and c / sqrt(12) = 0.289 c (3D).
        """
        r2 = 5.0 / 28.0 if dim == 2 else 0.25
        return self.cutoff * math.sqrt(r2 / dim)

    def normalisation(self, dim: int) -> float:
        c = self.cutoff
        return 5.0 / (math.pi * c**2) if dim == 2 else 105.0 / (16.0 * math.pi * c**3)


Kernel = Gaussian | Lucy


def _kernel_args(kernel, dim):
    if not isinstance(kernel, (Gaussian, Lucy)):
        fail("kernel", kernel, "homogenize.Gaussian(width) or homogenize.Lucy(cutoff)")
    width = kernel.width if isinstance(kernel, Gaussian) else kernel.cutoff  # unused by Lucy
    return kernel.kind, float(width), float(kernel.cutoff), float(kernel.normalisation(dim))


def kernel_value(kernel: Kernel, r, dim: int) -> np.ndarray:
    """phi(|r|) [1/m^d] for distances ``r`` (any shape) in ``dim`` = 2 or 3 dimensions."""
    r = np.asarray(r, dtype=float)
    out = K.point_values_at((r * r).ravel(), *_kernel_args(kernel, dim))
    return out.reshape(r.shape)


def line_integral(kernel: Kernel, start, end, points) -> np.ndarray:
    """psi(g) = int_0^1 phi(start + s (end - start) - g) ds [1/m^d] at each point g.

    ``start``, ``end``: (d,) arrays; ``points``: (p, d). Closed form, see ``cg_kernels``.
    """
    a = np.atleast_2d(np.asarray(start, dtype=float))
    b = np.atleast_2d(np.asarray(end, dtype=float))
    g = np.atleast_2d(np.asarray(points, dtype=float))
    dim = g.shape[1]
    vals = K.segment_values_at(_pad(a), _pad(b), _pad(g), *_kernel_args(kernel, dim))
    return vals[0]


def _pad(x):
    x = np.asarray(x, dtype=float)
    if x.shape[1] == 3:
        return np.ascontiguousarray(x)
    return np.ascontiguousarray(np.hstack([x, np.zeros((x.shape[0], 1))]))


# ----------------------------------------------------------------------------- grid
@dataclass(frozen=True)
class Grid:
    """Regular grid of nodes origin + index * spacing (node-centred) in 2D or 3D.

    Parameters
    ----------
    origin : (d,) [m], position of node (0, 0[, 0])
    spacing : (d,) [m], > 0
    shape : (d,) int, number of nodes along each axis, >= 1
    """

    origin: tuple
    spacing: tuple
    shape: tuple

    def __post_init__(self):
        o = finite_array("origin", self.origin, ndim=1)
        if o.size not in (2, 3):
            fail("origin", tuple(o), "2 or 3 coordinates")
        h = finite_array("spacing", self.spacing, shape=o.shape)
        if np.any(h <= 0):
            fail("spacing", tuple(h), "each > 0")
        n = np.asarray(self.shape)
        if n.shape != o.shape or np.any(n < 1) or not np.issubdtype(n.dtype, np.integer):
            fail("shape", self.shape, f"{o.size} integers >= 1")
        object.__setattr__(self, "origin", tuple(float(x) for x in o))
        object.__setattr__(self, "spacing", tuple(float(x) for x in h))
        object.__setattr__(self, "shape", tuple(int(x) for x in n))

    @classmethod
    def from_bounds(cls, lower, upper, spacing) -> "Grid":
        """Nodes from ``lower`` to (at most) ``upper`` every ``spacing`` (scalar or per axis)."""
        lo = np.asarray(lower, dtype=float)
        hi = np.asarray(upper, dtype=float)
        h = np.broadcast_to(np.asarray(spacing, dtype=float), lo.shape)
        if np.any(h <= 0):
            fail("spacing", spacing, "> 0")
        n = np.floor((hi - lo) / h + 1e-9).astype(int) + 1
        return cls(tuple(lo), tuple(h), tuple(n))

    @property
    def dim(self) -> int:
        return len(self.origin)

    @property
    def axes(self) -> tuple:
        """Node coordinates along each axis, tuple of 1-D arrays [m]."""
        return tuple(o + h * np.arange(n) for o, h, n in zip(self.origin, self.spacing, self.shape))

    @property
    def cell_measure(self) -> float:
        """Area (2D) or volume (3D) per node [m^d]."""
        return float(np.prod(self.spacing))

    def points(self) -> np.ndarray:
        """All node coordinates, shape (*shape, d), index order 'ij'."""
        return np.stack(np.meshgrid(*self.axes, indexing="ij"), axis=-1)

    def integrate(self, field) -> np.ndarray:
        """Sum of ``field`` (shape (*shape, ...)) times the node measure [field * m^d].

        Equals the domain integral to the accuracy of the trapezoid rule when the
        field vanishes on the grid edges (a kernel fully inside the grid).
        """
        f = np.asarray(field)
        return f.reshape(int(np.prod(self.shape)), *f.shape[self.dim:]).sum(axis=0) * self.cell_measure

    def _padded(self):
        o, h, n = list(self.origin), list(self.spacing), list(self.shape)
        if self.dim == 2:
            o, h, n = o + [0.0], h + [1.0], n + [1]
        return np.array(o), np.array(h), np.array(n, dtype=np.int64)


# ----------------------------------------------------------------------------- fields
@dataclass(frozen=True, eq=False)
class CGFields:
    """Coarse-grained fields on ``grid`` (arrays of shape grid.shape + component shape).

    Attributes (units; d = dimension; 2D spin-like fields are scalars, 3D vectors)
    ----------
    density : [kg/m^3]; momentum (d,) [kg/(m^2 s)]; velocity (d,) [m/s]
    kinetic_stress, contact_stress, stress : (d, d) [Pa], compression positive
    number_density [1/m^3]; solid_fraction [-]; coordination [-]; fabric (d, d) [-]
    spin [rad/s]; vorticity [1/s]; excess_rotation = spin - vorticity/2 [rad/s]
    n_snapshots : number of snapshots averaged; kernel, grid, thickness (L_z or None)
    """

    grid: Grid
    kernel: object
    thickness: float | None
    n_snapshots: int
    density: np.ndarray
    momentum: np.ndarray
    velocity: np.ndarray
    kinetic_stress: np.ndarray
    contact_stress: np.ndarray
    stress: np.ndarray
    number_density: np.ndarray
    solid_fraction: np.ndarray
    coordination: np.ndarray
    fabric: np.ndarray
    spin: np.ndarray
    vorticity: np.ndarray
    excess_rotation: np.ndarray

    #: names of the field arrays, with their units (used by the exporters)
    UNITS = {
        "density": "kg/m^3", "momentum": "kg/(m^2 s)", "velocity": "m/s",
        "kinetic_stress": "Pa", "contact_stress": "Pa", "stress": "Pa",
        "number_density": "1/m^3", "solid_fraction": "1", "coordination": "1", "fabric": "1",
        "spin": "rad/s", "vorticity": "1/s", "excess_rotation": "rad/s",
    }

    def items(self):
        """(name, array) of every field."""
        return [(name, getattr(self, name)) for name in self.UNITS]


def _particle_table(snap: Snapshot) -> np.ndarray:
    d = snap.dim
    m, v = snap.masses, snap.velocities
    spin = snap.spins.reshape(snap.n_particles, -1)
    vol = snap.particle_volumes() / snap.volume_factor()  # area in 2D, volume in 3D
    cols = [m[:, None], m[:, None] * v, (m[:, None, None] * v[:, :, None] * v[:, None, :]).reshape(-1, d * d),
            np.ones((snap.n_particles, 1)), snap.contact_counts()[:, None],
            snap.fabric_sums().reshape(-1, d * d), vol[:, None], snap.inertia[:, None],
            snap.inertia[:, None] * spin]
    return np.ascontiguousarray(np.hstack(cols))


def _segment_table(snap: Snapshot):
    xi = snap.positions[snap.contacts[:, 0]]
    xk = snap.positions[snap.wall_particles]
    starts = np.vstack([xi, xk])
    ends = np.vstack([xi - snap.branch, xk - snap.wall_branch])
    fl = np.einsum("ci,cj->cij", snap.forces, snap.branch)
    fw = np.einsum("ci,cj->cij", snap.wall_forces, snap.wall_branch)
    vals = np.vstack([fl.reshape(-1, snap.dim**2), fw.reshape(-1, snap.dim**2)])
    return _pad(starts), _pad(ends), np.ascontiguousarray(vals)


def _raw_sums(snap: Snapshot, grid: Grid, kargs):
    origin, spacing, shape = grid._padded()
    psum = K.particle_sums(_pad(snap.positions), _particle_table(snap), origin, spacing, shape, *kargs)
    starts, ends, vals = _segment_table(snap)
    csum = K.segment_sums(starts, ends, vals, origin, spacing, shape, *kargs)
    return psum.reshape(*grid.shape, -1), csum.reshape(*grid.shape, -1)


def _divide(num, den):
    den = np.asarray(den)
    with np.errstate(divide="ignore", invalid="ignore"):
        expand = num.ndim - den.ndim
        d = den.reshape(den.shape + (1,) * expand)
        return np.where(d > 0, num / np.where(d > 0, d, 1.0), np.nan)


def _vorticity(velocity, grid: Grid):
    d = grid.dim

    def grad(f, axis):
        if grid.shape[axis] < 2:
            return np.zeros_like(f)
        return np.gradient(f, grid.spacing[axis], axis=axis)

    if d == 2:
        return grad(velocity[..., 1], 0) - grad(velocity[..., 0], 1)
    v = velocity
    return np.stack([grad(v[..., 2], 1) - grad(v[..., 1], 2),
                     grad(v[..., 0], 2) - grad(v[..., 2], 0),
                     grad(v[..., 1], 0) - grad(v[..., 0], 1)], axis=-1)


def coarse_grain(snapshots: Snapshot | Sequence[Snapshot], grid: Grid, kernel: Kernel) -> CGFields:
    """Coarse-grained (and, for several snapshots, time-averaged) fields on ``grid``.

    Parameters
    ----------
    snapshots : a Snapshot or a sequence of them (same dimension and thickness)
    grid : Grid of the same dimension
    kernel : Gaussian(width) or Lucy(cutoff)

    Returns
    -------
    CGFields (see the module docstring for the equations and units)
    """
    snaps = [snapshots] if isinstance(snapshots, Snapshot) else list(snapshots)
    if not snaps:
        fail("snapshots", snapshots, "at least one Snapshot")
    d = snaps[0].dim
    for s in snaps:
        if not isinstance(s, Snapshot):
            fail("snapshots", type(s).__name__, "Snapshot objects")
        if s.dim != d or s.thickness != snaps[0].thickness:
            fail("snapshots", f"dim {s.dim}, thickness {s.thickness}",
                 f"all snapshots with dim {d} and thickness {snaps[0].thickness}")
    if grid.dim != d:
        fail("grid", grid, f"a {d}D grid (the snapshots are {d}D)")
    kargs = _kernel_args(kernel, d)
    psum = csum = 0.0
    for s in snaps:
        p, c = _raw_sums(s, grid, kargs)
        psum, csum = psum + p, csum + c
    psum, csum = psum / len(snaps), csum / len(snaps)

    lz = snaps[0].volume_factor()  # per-area sums in 2D -> per volume
    shp = grid.shape
    col = np.cumsum([0, 1, d, d * d, 1, 1, d * d, 1, 1])
    mass = psum[..., 0] / lz
    mom = psum[..., col[1]:col[2]] / lz
    mvv = psum[..., col[2]:col[3]].reshape(*shp, d, d) / lz
    count = psum[..., col[3]]
    zsum = psum[..., col[4]]
    fsum = psum[..., col[5]:col[6]].reshape(*shp, d, d)
    solid = psum[..., col[6]]
    isum = psum[..., col[7]]
    ispin = psum[..., col[8]:]
    fl = csum.reshape(*shp, d, d) / lz

    velocity = _divide(mom, mass)
    jj = np.einsum("...i,...j->...ij", mom, mom)
    kinetic_w = -(mvv - _divide(jj, mass))      # Weinhart et al.: tension positive
    contact_w = -fl
    kinetic = to_compression_positive(kinetic_w)
    kinetic = np.where((mass > 0).reshape(*shp, 1, 1), kinetic, 0.0)  # no particles: no kinetic stress
    contact = to_compression_positive(contact_w)
    spin = _divide(ispin, isum)
    if d == 2:
        spin = spin[..., 0]
    vort = _vorticity(velocity, grid)
    return CGFields(
        grid=grid, kernel=kernel, thickness=snaps[0].thickness, n_snapshots=len(snaps),
        density=mass, momentum=mom, velocity=velocity,
        kinetic_stress=kinetic, contact_stress=contact, stress=contact + kinetic,
        number_density=count / lz, solid_fraction=solid,
        coordination=_divide(zsum, count), fabric=_divide(fsum, count),
        spin=spin, vorticity=vort, excess_rotation=spin - 0.5 * vort,
    )
