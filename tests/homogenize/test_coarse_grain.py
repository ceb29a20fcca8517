"""Coarse-graining: kernel normalisation, line integrals, sum rules, brute force, export.

Tolerance notes (h = grid spacing):
* Kernel normalisation and line integrals are closed forms, checked against scipy quadrature
  (quad tolerances 1e-13): 1e-10.
* Grid sums approximate the domain integral by the trapezoid rule (the field vanishes on the
  grid edges). Lucy is smooth (C^2 at the cutoff): observed errors 1e-8 (2D, h = c/30) and
  1e-6 (3D, h = c/8); tolerances 1e-6 / 1e-5. The default Gaussian (cut 5 w) jumps by
  e^-12.5 = 4e-6 of its peak at r = 5w, and its support reaches 1 w past the grid edge for the
  outermost particles (tail mass beyond 4 w: e^-8 = 3e-4, for a few particles only): observed
  6.5e-6 (mass 4.5e-6); tolerance 5e-5. (With cut 3 the jump is e^-4.5 = 1.1 %: observed 6e-6
  here, worst case ~ jump * perimeter * h/2 ~ 2e-3.)
* A lattice is uniform only on average: the CG value at a point aliases the lattice period
  through the kernel's Fourier transform at 2 pi/d. Lucy (c = 6d) shows 5e-5, the Gaussian
  (w = 2d) cut at 3 w 1.4e-3 (its cut decays slowly in Fourier space), at the default 5 w
  6.2e-7; tolerances 2e-4, 3e-3 and 1e-5. The average over one lattice period is exact up to
  the grid sum: observed 4e-5 (cut 3), 2e-8 (cut 5), < 1e-8 (Lucy); tolerances 2e-4, 2e-7, 1e-7.
* Gradients (test_stress_divergence_converges_in_a_static_packing): see that test.
"""
import math

import h5py
import numpy as np
import pytest
import pyvista as pv
from scipy import integrate

from homogenize import (Box, Gaussian, Grid, Lucy, Snapshot, coarse_grain, contact_stress, kernel_value,
                        line_integral, read_hdf5, write_hdf5, write_vtk)

D = 1e-3
KERNELS = [Gaussian(D), Gaussian(0.7 * D, cut=2.5), Lucy(3 * D)]


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: repr(k))
@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_normalised_radial_quadrature(kernel, dim):
    shell = (lambda r: 2 * math.pi * r) if dim == 2 else (lambda r: 4 * math.pi * r * r)
    val, err = integrate.quad(lambda r: kernel_value(kernel, r, dim) * shell(r), 0.0, kernel.cutoff,
                              epsabs=0, epsrel=1e-13, limit=200)
    assert val == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("kernel", [Gaussian(D), Lucy(3 * D)], ids=["gauss", "lucy"])
def test_kernel_normalised_cartesian_2d(kernel):
    R = kernel.cutoff
    val, err = integrate.dblquad(lambda y, x: float(kernel_value(kernel, math.hypot(x, y), 2)),
                                 -R, R, lambda x: -math.sqrt(max(R * R - x * x, 0.0)),
                                 lambda x: math.sqrt(max(R * R - x * x, 0.0)), epsabs=1e-13, epsrel=1e-12)
    assert val == pytest.approx(1.0, abs=1e-10)


def _brute_line(kernel, a, b, g, dim):
    """int_0^1 phi(|a + s (b - a) - g|) ds by scipy.quad, split where the segment crosses the support."""
    d = b - a
    p = a - g
    A, B, C = d @ d, 2 * p @ d, p @ p - kernel.cutoff**2
    disc = B * B - 4 * A * C
    breaks = []
    if disc > 0:
        breaks = [s for s in ((-B - math.sqrt(disc)) / (2 * A), (-B + math.sqrt(disc)) / (2 * A)) if 0 < s < 1]
    f = lambda s: float(kernel_value(kernel, np.linalg.norm(p + s * d), dim))  # noqa: E731
    edges = [0.0, *sorted(breaks), 1.0]
    return sum(integrate.quad(f, lo, hi, epsabs=1e-15, epsrel=1e-13, limit=200)[0] for lo, hi in zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: repr(k))
@pytest.mark.parametrize("dim", [2, 3])
def test_line_integral_against_quadrature(kernel, dim):
    rng = np.random.default_rng(5 + dim)
    for _ in range(12):
        a = rng.uniform(-2 * D, 2 * D, dim)
        b = a + rng.normal(size=dim) * D
        g = rng.uniform(-2 * D, 2 * D, (3, dim))
        closed = line_integral(kernel, a, b, g)
        brute = np.array([_brute_line(kernel, a, b, gi, dim) for gi in g])
        scale = float(kernel_value(kernel, 0.0, dim))
        np.testing.assert_allclose(closed, brute, rtol=1e-10, atol=1e-10 * scale)
    # a grid point on the segment itself (t = 0) and a degenerate zero-length segment
    a = np.zeros(dim)
    b = np.r_[1.5 * D, np.zeros(dim - 1)]
    on = np.r_[0.4 * D, np.zeros(dim - 1)]
    assert line_integral(kernel, a, b, on[None])[0] == pytest.approx(_brute_line(kernel, a, b, on, dim), rel=1e-10)
    assert line_integral(kernel, a, a, on[None])[0] == pytest.approx(float(kernel_value(kernel, 0.4 * D, dim)), rel=1e-14)


def random_snapshot(dim=2, n=50, seed=1, lo=4e-3, hi=8e-3):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(lo, hi, (n, dim))
    pairs = np.array([(i, j) for i in range(n) for j in range(i) if np.linalg.norm(pos[i] - pos[j]) < 1.5 * D])
    walls = {}
    if dim == 2:
        walls = dict(wall_particles=[0, 1], wall_forces=[[0.0, 1.0], [1.0, 0.3]], wall_branch=[[0, D / 2], [D / 2, 0]],
                     thickness=D)
    return Snapshot(positions=pos, radii=np.full(n, D / 2), masses=rng.uniform(1, 2, n) * 1e-6,
                    velocities=rng.normal(size=(n, dim)), spins=rng.normal(size=n if dim == 2 else (n, 3)),
                    contacts=pairs, forces=rng.normal(size=(len(pairs), dim)), **walls)


def love_weber_total(snap):
    return (np.einsum("ci,cj->ij", snap.forces, snap.branch)
            + np.einsum("ci,cj->ij", snap.wall_forces, snap.wall_branch))


@pytest.mark.parametrize("kernel, tol", [(Gaussian(D), 5e-5), (Lucy(3 * D), 1e-6)], ids=["gauss", "lucy"])
def test_sum_rules_2d(kernel, tol):
    snap = random_snapshot()
    grid = Grid.from_bounds((0.0, 0.0), (12e-3, 12e-3), D / 10)      # kernels fully inside
    f = coarse_grain(snap, grid, kernel)
    lz = snap.thickness
    assert grid.integrate(f.density) * lz == pytest.approx(snap.masses.sum(), rel=tol)
    total = grid.integrate(f.contact_stress) * lz                    # int sigma dV = sum f (x) l
    np.testing.assert_allclose(total, love_weber_total(snap), rtol=0, atol=tol * np.abs(love_weber_total(snap)).max())
    np.testing.assert_allclose(grid.integrate(f.momentum) * lz, snap.masses @ snap.velocities,
                               atol=tol * np.abs(snap.masses[:, None] * snap.velocities).sum())


def test_sum_rules_3d():
    snap = random_snapshot(dim=3, n=10, seed=2, lo=3e-3, hi=5e-3)
    grid = Grid.from_bounds((0.0,) * 3, (8e-3,) * 3, D / 4)
    f = coarse_grain(snap, grid, Lucy(2 * D))
    assert grid.integrate(f.density) == pytest.approx(snap.masses.sum(), rel=1e-5)
    ref = love_weber_total(snap)
    np.testing.assert_allclose(grid.integrate(f.contact_stress), ref, atol=1e-5 * np.abs(ref).max())


def test_fields_against_brute_force():
    """Every field at a few nodes, recomputed from its definition with numpy (compression positive)."""
    snap = random_snapshot(n=15, seed=3, lo=4e-3, hi=6e-3)
    kernel = Lucy(2.5 * D)
    grid = Grid((4.2e-3, 4.1e-3), (0.37e-3, 0.41e-3), (6, 5))
    f = coarse_grain(snap, grid, kernel)
    lz = snap.thickness
    pts = grid.points()
    for idx in [(0, 0), (2, 3), (5, 4), (3, 1)]:
        r = pts[idx]
        phi = kernel_value(kernel, np.linalg.norm(snap.positions - r, axis=1), 2)
        m, v = snap.masses, snap.velocities
        rho = (m * phi).sum()
        V = (m * phi) @ v / rho
        dv = v - V
        sig_k = np.einsum("p,pi,pj->ij", m * phi, dv, dv) / lz
        xi = snap.positions[snap.contacts[:, 0]]
        psi = np.array([line_integral(kernel, a, a - l, r[None])[0] for a, l in zip(xi, snap.branch)])
        xw = snap.positions[snap.wall_particles]
        psw = np.array([line_integral(kernel, a, a - l, r[None])[0] for a, l in zip(xw, snap.wall_branch)])
        sig_c = (np.einsum("c,ci,cj->ij", psi, snap.forces, snap.branch)
                 + np.einsum("c,ci,cj->ij", psw, snap.wall_forces, snap.wall_branch)) / lz
        z = snap.contact_counts()
        np.testing.assert_allclose(f.density[idx], rho / lz, rtol=1e-12)
        np.testing.assert_allclose(f.velocity[idx], V, rtol=1e-11)
        np.testing.assert_allclose(f.kinetic_stress[idx], sig_k, rtol=1e-9, atol=1e-12 * np.abs(sig_k).max())
        np.testing.assert_allclose(f.contact_stress[idx], sig_c, rtol=1e-11, atol=1e-12 * np.abs(sig_c).max())
        np.testing.assert_allclose(f.coordination[idx], (phi * z).sum() / phi.sum(), rtol=1e-12)
        fab = np.einsum("p,pij->ij", phi, snap.fabric_sums()) / phi.sum()
        np.testing.assert_allclose(f.fabric[idx], fab, rtol=1e-12, atol=1e-14)
        inertia = snap.inertia
        np.testing.assert_allclose(f.spin[idx], (inertia * phi) @ snap.spins / (inertia * phi).sum(), rtol=1e-11)
        np.testing.assert_allclose(f.solid_fraction[idx], (np.pi * snap.radii**2 * phi).sum(), rtol=1e-12)


@pytest.mark.parametrize("kernel, tol, ptol", [(Gaussian(2 * D, cut=3.0), 3e-3, 2e-4),
                                               (Gaussian(2 * D), 1e-5, 2e-7), (Lucy(6 * D), 2e-4, 1e-7)],
                         ids=["gauss-cut3", "gauss", "lucy"])
def test_uniform_lattice_stress_equals_love_weber(lattice, kernel, tol, ptol):
    snap = lattice("square", n=36, d=D, force=2e-3)
    lw = contact_stress(snap, Box((12.5 * D,) * 2, (22.5 * D,) * 2))     # = f / (d L_z) I exactly
    grid = Grid((13 * D, 13 * D), (D / 10, D / 10), (30, 30))            # three lattice periods
    f = coarse_grain(snap, grid, kernel)
    s = f.contact_stress
    np.testing.assert_allclose(s, np.broadcast_to(lw, s.shape), rtol=0, atol=tol * lw[0, 0])
    period = s[:10, :10].mean(axis=(0, 1))
    np.testing.assert_allclose(period, lw, rtol=0, atol=ptol * lw[0, 0])
    np.testing.assert_allclose(f.fabric, np.broadcast_to(2 * np.eye(2), f.fabric.shape), atol=1e-12)
    np.testing.assert_allclose(f.coordination, 4.0, rtol=1e-13)


def test_shear_flow_vorticity_excess_rotation_and_kinetic_stress(lattice):
    """u = (gd y, 0), spins w0: vorticity -gd, excess w0 + gd/2; the kinetic stress of the
    sub-kernel velocity spread is rho gd^2 s^2 with s = sqrt(5/56) c (Lucy 2D std).
    Lattice aliasing plus central differences: 2e-3 relative (observed 5e-4)."""
    base = lattice("square", n=24, d=D)
    gd, w0 = 100.0, 7.0
    vel = np.c_[gd * base.positions[:, 1], np.zeros(base.n_particles)]
    snap = Snapshot(positions=base.positions, radii=base.radii, masses=base.masses, velocities=vel,
                    spins=np.full(base.n_particles, w0), contacts=base.contacts, forces=base.forces,
                    thickness=base.thickness)
    kernel = Lucy(6 * D)
    grid = Grid.from_bounds((8 * D, 8 * D), (15 * D, 15 * D), D / 4)
    f = coarse_grain(snap, grid, kernel)
    np.testing.assert_allclose(f.vorticity, -gd, rtol=2e-3)
    np.testing.assert_allclose(f.spin, w0, rtol=1e-13)
    np.testing.assert_allclose(f.excess_rotation, w0 + gd / 2, rtol=2e-3)
    np.testing.assert_allclose(f.kinetic_stress[..., 0, 0], f.density * gd**2 * kernel.std(2) ** 2, rtol=2e-3)
    np.testing.assert_allclose(f.kinetic_stress[..., 1, 1], 0.0, atol=1e-12)


def test_time_average_and_uniform_motion():
    s1 = random_snapshot(seed=4)
    s2 = Snapshot(positions=s1.positions + 1e-4, radii=s1.radii, masses=s1.masses,
                  velocities=np.tile([0.2, -0.1], (s1.n_particles, 1)), contacts=s1.contacts, forces=2 * s1.forces,
                  thickness=s1.thickness)
    grid = Grid.from_bounds((3e-3, 3e-3), (9e-3, 9e-3), D / 4)
    k = Lucy(3 * D)
    a, b, avg = coarse_grain(s1, grid, k), coarse_grain(s2, grid, k), coarse_grain([s1, s2], grid, k)
    assert avg.n_snapshots == 2
    np.testing.assert_allclose(avg.density, 0.5 * (a.density + b.density), rtol=1e-13)
    np.testing.assert_allclose(avg.contact_stress, 0.5 * (a.contact_stress + b.contact_stress), rtol=1e-12, atol=1e-9)
    inside = b.density > 1e-3 * b.density.max()
    np.testing.assert_allclose(b.velocity[inside], np.broadcast_to([0.2, -0.1], b.velocity[inside].shape), rtol=1e-12)
    np.testing.assert_allclose(b.kinetic_stress[inside], 0.0, atol=1e-10 * (b.density.max() * 0.04))
    np.testing.assert_allclose(avg.velocity[inside], (a.momentum + b.momentum)[inside] / (a.density + b.density)[inside][:, None],
                               rtol=1e-12)


def test_export_vtk_and_hdf5(tmp_path):
    snap = random_snapshot(n=20, seed=6)
    grid = Grid((3e-3, 3.5e-3), (0.5e-3, 0.4e-3), (14, 12))
    f = coarse_grain(snap, grid, Gaussian(D))
    path = write_vtk(f, tmp_path / "cg")
    mesh = pv.read(path)
    assert isinstance(mesh, pv.ImageData) and mesh.dimensions == (14, 12, 1)
    # VTK point order is x fastest: point k = i + nx * j
    i, j = 5, 7
    k = i + 14 * j
    np.testing.assert_allclose(mesh.points[k][:2], grid.points()[i, j], rtol=1e-12)
    assert mesh.point_data["density"][k] == pytest.approx(f.density[i, j], rel=1e-12)
    np.testing.assert_allclose(mesh.point_data["stress"][k].reshape(3, 3)[:2, :2], f.stress[i, j], rtol=1e-12)
    np.testing.assert_allclose(mesh.point_data["velocity"][k][:2], f.velocity[i, j], rtol=1e-12)
    sym = 0.5 * (f.stress[i, j] + f.stress[i, j].T)     # random forces: asymmetric; principal of sym part
    assert mesh.point_data["sigma_1"][k] == pytest.approx(np.linalg.eigvalsh(sym).max(), rel=1e-10)

    h5 = write_hdf5(f, tmp_path / "cg.h5")
    back = read_hdf5(h5)
    for name, arr in f.items():
        np.testing.assert_array_equal(back[name], arr)
    assert back["attrs"]["kernel"] == "gaussian" and back["attrs"]["convention"].startswith("compression positive")
    with h5py.File(h5) as fh:
        assert fh["coarse_grained/stress"].attrs["units"] == "Pa"
        np.testing.assert_allclose(fh["coarse_grained"].attrs["spacing"], grid.spacing)


def test_cg_input_errors():
    snap = random_snapshot(n=5)
    with pytest.raises(ValueError, match=r"grid = .*a 2D grid"):
        coarse_grain(snap, Grid((0, 0, 0), (1, 1, 1), (2, 2, 2)), Lucy(D))
    with pytest.raises(ValueError, match=r"kernel = .*Gaussian\(width\) or homogenize.Lucy"):
        coarse_grain(snap, Grid((0, 0), (1, 1), (2, 2)), "gauss")
    with pytest.raises(ValueError, match=r"width = -1.0.*> 0"):
        Gaussian(-1.0)
    with pytest.raises(ValueError, match=r"spacing = \(1.0, 0.0\).*each > 0"):
        Grid((0, 0), (1.0, 0.0), (2, 2))


def equilibrium_packing(n_side=21, d=D, seed=0):
    """A static packing built independently of the CG code: discs on a square lattice jittered by
    +-0.2 d, a contact between every pair closer than 1.25 d, random compressive forces
    f0 = 2 mN (l / d)(1 + 0.3 xi) along the branch vectors l, projected (least squares) onto
    the forces that balance every particle more than 3 d inside the packing. Returns the
    snapshot, the largest residual net force of those particles over the largest contact force,
    and their bounds [m]."""
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(n_side), np.arange(n_side), indexing="ij"), -1).reshape(-1, 2)
    pos = (g + rng.uniform(-0.2, 0.2, g.shape)) * d
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    i, j = np.nonzero(np.triu((dist < 1.25 * d) & (dist > 0)))
    branch = pos[i] - pos[j]
    f0 = 2e-3 * branch / d * (1 + 0.3 * rng.standard_normal((i.size, 1)))
    lo, hi = 3 * d, (n_side - 4) * d
    balanced = np.nonzero(np.all((pos > lo) & (pos < hi), axis=1))[0]
    row = {p: k for k, p in enumerate(balanced)}
    A = np.zeros((2 * balanced.size, 2 * i.size))     # net force on i from the contacts (i, j)
    for c, (a, b) in enumerate(zip(i, j)):
        for p, sign in ((a, 1.0), (b, -1.0)):
            if p in row:
                A[2 * row[p]:2 * row[p] + 2, 2 * c:2 * c + 2] += sign * np.eye(2)
    x0 = f0.ravel()
    y = np.linalg.lstsq(A @ A.T, A @ x0, rcond=None)[0]
    forces = (x0 - A.T @ y).reshape(-1, 2)
    residual = np.abs(A @ forces.ravel()).max() / np.abs(forces).max()
    r = np.full(len(pos), d / 2)
    snap = Snapshot(positions=pos, radii=r, masses=2500 * np.pi * r**2 * d, contacts=np.c_[i, j],
                    forces=forces, thickness=d)
    return snap, residual, (lo, hi)


def _divergence_rms(snap, kernel, width, h, centre):
    """rms over the interior nodes of |div sigma| [Pa/m] by central differences (numpy.gradient)
    on a 2 w x 2 w grid of spacing h, in units of max |sigma| / w."""
    grid = Grid.from_bounds(tuple(centre - width), tuple(centre + width), h)
    s = coarse_grain(snap, grid, kernel).contact_stress
    div = np.stack([np.gradient(s[..., a, 0], h, axis=0) + np.gradient(s[..., a, 1], h, axis=1)
                    for a in range(2)], axis=-1)[2:-2, 2:-2]
    return float(np.sqrt(np.mean(np.sum(div**2, axis=-1)))) / (np.abs(s).max() / width)


@pytest.mark.parametrize("kernel, converges", [(Gaussian(D), True), (Lucy(D / 0.299), True),
                                               (Gaussian(D, cut=3.0), False)],
                         ids=["gauss", "lucy", "gauss-cut3"])
def test_stress_divergence_converges_in_a_static_packing(kernel, converges):
    """div sigma = 0 where every particle within the kernel's reach is in force balance (exact
    for the CG contact stress with line integrals: div sigma = -sum_p F_p phi(r - x_p)). Its
    central-difference estimate must fall as h^2 for a kernel without a jump. Measured over
    packing seeds 0-4, rms |div sigma| w / max|sigma| at h = w/4, w/8, w/16 (errors 6e-4-2e-3,
    then 5e-5-9e-5 at w/16; order p = log2(e_h / e_h/2)): default Gaussian (cut 5 w)
    p = 1.83-2.14 (w/4 -> w/8), 1.94-2.07 (w/8 -> w/16); Lucy 1.83-2.12, 1.89-2.07. The
    Gaussian cut at 3 w stalls at 8e-4-2e-3 (p = -0.26 to 0.05 at the last halving): the
    kernel's jump at r = 3 w, which no grid resolves (docs/homogenize.md, "Gradients of
    coarse-grained fields"). Accepted: p > 1.5 at the first halving and 1.75 < p < 2.25 at the
    second, resp. p < 0.8 at the second."""
    snap, residual, (lo, hi) = equilibrium_packing()
    assert residual < 1e-12                          # the packing is static (to round-off)
    centre = np.array([10 * D, 10 * D])
    assert np.all(centre - D - kernel.cutoff > lo) and np.all(centre + D + kernel.cutoff < hi)
    errors = [_divergence_rms(snap, kernel, D, D / n, centre) for n in (4, 8, 16)]
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    if converges:
        assert order[0] > 1.5 and 1.75 < order[1] < 2.25, (errors, order)
    else:
        assert order[1] < 0.8, (errors, order)


def test_vorticity_converges_with_the_grid():
    """coarse_grain's own gradient: the vorticity of a shear flow u = (gd y, 0) plus random
    velocities on a jittered packing, on grids h = w/4, w/8, w/16 (common nodes): for central
    differences of a smooth field the differences between successive grids fall by 4.
    Measured (packing seeds 0-4, velocity seeds 3-7): ratios 3.79-4.04 for the default Gaussian;
    0.56-0.66 (no convergence: the differences grow) for the Gaussian cut at 3 w. Accepted: > 3,
    resp. < 1.5."""
    base, _, _ = equilibrium_packing()
    rng = np.random.default_rng(3)
    vel = np.c_[100.0 * base.positions[:, 1], np.zeros(base.n_particles)] + 0.02 * rng.standard_normal(
        (base.n_particles, 2))
    snap = Snapshot(positions=base.positions, radii=base.radii, masses=base.masses, velocities=vel,
                    contacts=base.contacts, forces=base.forces, thickness=base.thickness)
    for kernel, converges in ((Gaussian(D), True), (Gaussian(D, cut=3.0), False)):
        fields = [coarse_grain(snap, Grid.from_bounds((9 * D, 9 * D), (11 * D, 11 * D), D / n), kernel).vorticity
                  for n in (4, 8, 16)]
        diffs = [np.sqrt(np.mean((a - b[::2, ::2])[1:-1, 1:-1] ** 2)) for a, b in zip(fields[:-1], fields[1:])]
        ratio = diffs[0] / diffs[1]
        assert (ratio > 3.0) if converges else (ratio < 1.5), (kernel, diffs)
