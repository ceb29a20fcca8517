"""Warren Spring yield locus (Farley & Valentin 1967/68), an alternative to the linear locus.

    (tau / C)^n = (sigma + T) / T      i.e.   tau = C ((sigma + T) / T)^(1/n)

C: cohesion [Pa], T: tensile strength [Pa] (positive; the locus meets tau = 0 at
sigma = -T), n: shear index [-], usually 1 <= n <= 2. n = 1 is the linear
(Mohr-Coulomb) locus tau = C + sigma C/T, tan(phi) = C / T.
Fitted by non-linear least squares on tau (scipy.optimize.curve_fit, trust-region
reflective, bounds C > 0, T > 0, 0.5 <= n <= 5), started from the linear fit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit
from scipy.stats import linregress

from ._checks import fail, finite_array

N_BOUNDS = (0.5, 5.0)


def warren_spring_tau(sigma, cohesion, tensile_strength, shear_index):
    """tau(sigma) = C ((sigma + T)/T)^(1/n) [Pa]."""
    return cohesion * ((np.asarray(sigma) + tensile_strength) / tensile_strength) ** (1.0 / shear_index)


@dataclass(frozen=True)
class WarrenSpring:
    """Fitted Warren Spring locus; standard errors from the fit covariance (None with 3 points)."""

    cohesion: float
    tensile_strength: float
    shear_index: float
    cohesion_stderr: float | None
    tensile_strength_stderr: float | None
    shear_index_stderr: float | None
    shear_points: tuple

    def tau(self, sigma):
        """tau on the fitted locus [Pa]."""
        return warren_spring_tau(sigma, self.cohesion, self.tensile_strength, self.shear_index)


def warren_spring(shear_points) -> WarrenSpring:
    """Fit the Warren Spring equation to shear points [(sigma, tau), ...] in Pa (>= 3 points)."""
    pts = finite_array("shear_points", shear_points, ndim=2)
    if pts.shape[1] != 2:
        fail("shear_points", f"array of shape {pts.shape}", "a sequence of (sigma, tau) pairs")
    if pts.shape[0] < 3:
        fail("shear_points", f"{pts.shape[0]} point(s)", "at least 3 for the 3-parameter Warren Spring fit")
    if np.any(pts < 0):
        k = int(np.argwhere(pts < 0)[0, 0])
        fail(f"shear_points[{k}]", tuple(pts[k]), "sigma >= 0 and tau >= 0 [Pa]")
    sig, tau = pts[:, 0], pts[:, 1]
    lin = linregress(sig, tau)
    if not (lin.slope > 0 and lin.intercept > 0):
        fail("shear_points", f"linear fit c = {lin.intercept!r} Pa, tan(phi) = {lin.slope!r}",
             "a cohesive locus (c > 0, tan(phi) > 0) to start the Warren Spring fit from")
    p0 = (lin.intercept, lin.intercept / lin.slope, 1.0)
    lower, upper = (0.0, 0.0, N_BOUNDS[0]), (np.inf, np.inf, N_BOUNDS[1])
    popt, pcov = curve_fit(warren_spring_tau, sig, tau, p0=p0, bounds=(lower, upper),
                           x_scale=np.abs(p0), xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=10000)
    if pts.shape[0] > 3 and np.all(np.isfinite(pcov)):
        err = [float(e) for e in np.sqrt(np.diag(pcov))]
    else:
        err = [None, None, None]
    return WarrenSpring(cohesion=float(popt[0]), tensile_strength=float(popt[1]), shear_index=float(popt[2]),
                        cohesion_stderr=err[0], tensile_strength_stderr=err[1], shear_index_stderr=err[2],
                        shear_points=tuple((float(a), float(b)) for a, b in pts))
