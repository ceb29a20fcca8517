"""Shear band: erf fit of the velocity profile, excess rotation and porosity profiles, gamma.

Velocity profile across the band (coordinate y, flow velocity u):

    u(y) = u_0 + (U / 2) [1 + erf((y - y_c) / W)]                     [m/s]

fitted by ``scipy.optimize.curve_fit``: centre y_c [m], width W [m], jump U,
offset u_0. The layer over which u changes by a fraction f of U is
h_f = 2 W erfinv(f) thick (``ShearBand.height``). The same fit applies to a
displacement profile (then U is the shear displacement across the band).

Shear distortion (shear displacement over band height): gamma = Delta_x / h.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit
from scipy.special import erf, erfinv
from scipy.stats import binned_statistic

from ._checks import fail, finite_array, positive


def erf_profile(y, centre, width, jump, offset=0.0):
    """u(y) = offset + jump/2 [1 + erf((y - centre)/width)]."""
    return offset + 0.5 * jump * (1.0 + erf((np.asarray(y) - centre) / width))


@dataclass(frozen=True)
class ShearBand:
    """Result of :func:`fit_shear_band` (units of y and u; standard errors from the fit covariance)."""

    centre: float
    width: float
    jump: float
    offset: float
    centre_stderr: float
    width_stderr: float
    jump_stderr: float
    offset_stderr: float

    def height(self, fraction: float = 0.9) -> float:
        """Thickness h_f = 2 W erfinv(f) of the layer holding ``fraction`` of the jump [m]."""
        if not 0 < fraction < 1:
            fail("fraction", fraction, "0 < fraction < 1")
        return float(2.0 * self.width * erfinv(fraction))

    def profile(self, y) -> np.ndarray:
        """The fitted u(y)."""
        return erf_profile(y, self.centre, self.width, self.jump, self.offset)

    def gradient(self, y) -> np.ndarray:
        """du/dy of the fit: U / (W sqrt(pi)) exp(-((y - y_c)/W)^2) [1/s for a velocity profile]."""
        z = (np.asarray(y) - self.centre) / self.width
        return self.jump / (self.width * np.sqrt(np.pi)) * np.exp(-z * z)


def fit_shear_band(y, u, p0=None, sigma=None) -> ShearBand:
    """Fit the erf profile to (y, u) samples (module docstring).

    Parameters
    ----------
    y : (n,) positions across the band [m]; u : (n,) velocities [m/s] (or displacements [m])
    p0 : optional initial (centre, width, jump, offset); default from the data: offset and
        jump from the end values, centre where u crosses the mid value, width a tenth of the range
    sigma : optional (n,) standard deviations of u (weights for curve_fit)
    """
    y = finite_array("y", y, ndim=1)
    u = finite_array("u", u, shape=y.shape)
    if y.size < 5:
        fail("y", f"{y.size} samples", "at least 5 samples for a 4-parameter fit")
    order = np.argsort(y)
    ys, us = y[order], u[order]
    if p0 is None:
        k = max(1, ys.size // 10)
        lo, hi = us[:k].mean(), us[-k:].mean()
        mid = 0.5 * (lo + hi)
        crossing = np.argmin(np.abs(us - mid))
        p0 = (ys[crossing], 0.1 * (ys[-1] - ys[0]), hi - lo, lo)
    popt, pcov = curve_fit(erf_profile, ys, us, p0=p0, sigma=None if sigma is None else np.asarray(sigma)[order],
                           absolute_sigma=sigma is not None, maxfev=20000)
    err = np.sqrt(np.diag(pcov))
    c, w, j, o = popt
    if w < 0:  # erf is odd: (w, U) and (-w, -U) give the same profile up to the offset
        w, j, o = -w, -j, o + j
    return ShearBand(centre=float(c), width=float(w), jump=float(j), offset=float(o),
                     centre_stderr=float(err[0]), width_stderr=float(err[1]),
                     jump_stderr=float(err[2]), offset_stderr=float(err[3]))


def velocity_profile(positions, velocities, edges, axis: int = 1, flow_axis: int = 0):
    """Mean flow velocity of the particles in slabs across ``axis``.

    Returns (bin centres [m], mean velocity [m/s], particle counts); NaN in empty bins.
    """
    x = finite_array("positions", positions, ndim=2)
    v = finite_array("velocities", velocities, shape=x.shape)
    e = finite_array("edges", edges, ndim=1)
    mean, _, _ = binned_statistic(x[:, axis], v[:, flow_axis], "mean", bins=e)
    count, _, _ = binned_statistic(x[:, axis], None, "count", bins=e)
    return 0.5 * (e[1:] + e[:-1]), mean, count


@dataclass(frozen=True, eq=False)
class RotationProfile:
    """Spin, half vorticity and excess rotation per slab (arrays over bins) [rad/s]."""

    centres: np.ndarray
    spin: np.ndarray
    half_vorticity: np.ndarray
    excess: np.ndarray
    counts: np.ndarray


def _levi_civita(a, b, k):
    return float(np.linalg.det(np.eye(3)[[a, b, k]]))


def excess_rotation_profile(positions, velocities, spins, edges, axis: int = 1, flow_axis: int = 0,
                            band: ShearBand | None = None) -> RotationProfile:
    """Excess rotation omega - Omega/2 binned across the band.

    With y the coordinate along ``axis`` and u the velocity along ``flow_axis``,
    the vorticity component about the third axis k is Omega = eps_{k,axis,flow} du/dy
    (2D, axis=1, flow_axis=0: Omega = -du_x/dy). du/dy comes from ``band.gradient`` when a
    fitted band is given, else from numpy.gradient of the binned mean velocity.
    2D spins: (n,) z components; 3D: (n, 3), component k is used.
    """
    x = finite_array("positions", positions, ndim=2)
    d = x.shape[1]
    if axis == flow_axis or not (0 <= axis < d and 0 <= flow_axis < d):
        fail("axis, flow_axis", (axis, flow_axis), f"two different axes in 0..{d - 1}")
    k = 3 - axis - flow_axis
    w = np.asarray(spins, dtype=float)
    w = w if w.ndim == 1 else w[:, k]
    centres, vmean, counts = velocity_profile(x, velocities, edges, axis, flow_axis)
    spin, _, _ = binned_statistic(x[:, axis], w, "mean", bins=np.asarray(edges, dtype=float))
    dudy = band.gradient(centres) if band is not None else np.gradient(vmean, centres)
    half = 0.5 * _levi_civita(k, axis, flow_axis) * dudy
    return RotationProfile(centres=centres, spin=spin, half_vorticity=half, excess=spin - half,
                           counts=counts)


def porosity_profile(positions, radii, edges, cross_section: float, axis: int = 1):
    """Porosity of slabs between consecutive ``edges`` along ``axis``, exact particle pieces.

    eps_k = 1 - (solid measure in slab k) / (cross_section * slab thickness), with the exact
    area of a disc between two lines (2D: F(z) = z sqrt(r^2 - z^2) + r^2 asin(z/r)) or the
    exact volume of a sphere between two planes (3D: F(z) = pi (r^2 z - z^3/3)).

    Parameters
    ----------
    cross_section : lateral size of the slabs: length [m] (2D) or area [m^2] (3D). Particles
        are assumed to lie laterally inside it (e.g. periodic in the flow direction).
    """
    x = finite_array("positions", positions, ndim=2)
    r = finite_array("radii", radii, shape=(x.shape[0],))
    e = finite_array("edges", edges, ndim=1)
    if e.size < 2 or np.any(np.diff(e) <= 0):
        fail("edges", e, "at least two strictly increasing values")
    a = positive("cross_section", cross_section)
    z = np.clip(e[None, :] - x[:, axis, None], -r[:, None], r[:, None])
    rr = r[:, None]
    if x.shape[1] == 2:
        prim = z * np.sqrt(np.maximum(rr**2 - z**2, 0.0)) + rr**2 * np.arcsin(z / rr)
    else:
        prim = np.pi * (rr**2 * z - z**3 / 3.0)
    solid = np.diff(prim, axis=1).sum(axis=0)
    return 0.5 * (e[1:] + e[:-1]), 1.0 - solid / (a * np.diff(e))


def shear_distortion(shear_displacement: float, band_height: float) -> float:
    """gamma = Delta_x / h [-]: shear displacement across the band over its height."""
    dx = float(shear_displacement)
    if not np.isfinite(dx):
        fail("shear_displacement", shear_displacement, "a finite number [m]")
    return dx / positive("band_height", band_height)
