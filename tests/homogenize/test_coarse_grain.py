"""Coarse-graining: kernel normalisation, line integrals, sum rules, brute force, export.

Tolerance notes (h = grid spacing):
* Kernel normalisation and line integrals are closed forms, checked against scipy quadrature
  (quad tolerances 1e-13): 1e-10.
* Grid sums approximate the domain integral by the trapezoid rule (the field vanishes on the
  grid edges). Lucy is smooth (C^2 at the cutoff): observed errors 1e-8 (2D, h = c/30) and
  1e-6 (3D, h = c/8); tolerances 1e-6 / 1e-5. The cut Gaussian jumps by e^-4.5 = 1.1 % of its
  peak at r = 3w, so the grid sum errs by the lattice count of nodes across that circle:
  worst case ~ jump * perimeter * h/2 ~ 2e-3 at h = w/10, observed 2e-5 (errors of random sign);
  tolerance 2e-4.
* A lattice is uniform only on average: the CG value at a point aliases the lattice period
  through the kernel's Fourier transform at 2 pi/d. Lucy (c = 6d) shows 5e-5, the cut Gaussian
  (w = 2d) 1.4e-3 (its cut decays slowly in Fourier space); tolerances 2e-4 and 3e-3. The
  average over one lattice period is exact up to the grid sum (tolerances as above).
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


@pytest.mark.parametrize("kernel, tol", [(Gaussian(D), 2e-4), (Lucy(3 * D), 1e-6)], ids=["gauss", "lucy"])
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


@pytest.mark.parametrize("kernel, tol", [(Gaussian(2 * D), 3e-3), (Lucy(6 * D), 2e-4)], ids=["gauss", "lucy"])
def test_uniform_lattice_stress_equals_love_weber(lattice, kernel, tol):
    snap = lattice("square", n=36, d=D, force=2e-3)
    lw = contact_stress(snap, Box((12.5 * D,) * 2, (22.5 * D,) * 2))     # = f / (d L_z) I exactly
    grid = Grid((13 * D, 13 * D), (D / 10, D / 10), (30, 30))            # three lattice periods
    f = coarse_grain(snap, grid, kernel)
    s = f.contact_stress
    np.testing.assert_allclose(s, np.broadcast_to(lw, s.shape), rtol=0, atol=tol * lw[0, 0])
    period = s[:10, :10].mean(axis=(0, 1))
    ptol = 1e-7 if isinstance(kernel, Lucy) else 2e-4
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
