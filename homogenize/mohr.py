"""Mohr-circle geometry for a linear yield locus tau = c + sigma tan(phi) (compression positive).

A circle of centre s and radius r on the sigma axis touches the locus when

    r = s sin(phi) + c cos(phi)          (distance from (s, 0) to the line)

at the tangency point (sigma_T, tau_T) = (s - r sin(phi), r cos(phi)).

Steady-state (preshear) circle through P = (sigma_pre, tau_pre), tangent to the locus
(docs/physics.md section 9): s solves

    cos^2(phi) s^2 - 2 (sigma_pre + c sin(phi) cos(phi)) s + sigma_pre^2 + tau_pre^2 - c^2 cos^2(phi) = 0.

Cases (``CASE_*``):

* P strictly below the locus: two roots. For 0 <= tau_pre < c + sigma_pre tan(phi) the
  circle tangent at the point of the locus straight above P contains P, so one root's
  tangency lies left of sigma_pre (the smaller centre) and the other's right of it; the
  rule "tangency at or left of sigma_pre" takes the former (``CASE_BELOW``).
* P on the locus (within ``rtol`` of tau_line = c + sigma_pre tan(phi)): double root,
  tangency at P, s = sigma_pre + tau_pre tan(phi), r = tau_pre / cos(phi) (``CASE_ON``).
* P above the locus by at most ``above_tolerance`` (measurement scatter): the stated fallback
  (``CASE_ABOVE``) is the circle tangent at P to the locus shifted parallel through P,
  s = sigma_pre + tau_pre tan(phi), r = tau_pre / cos(phi) (the on-locus formula); it crosses
  the fitted locus by at most the tolerance, and the result says so through its case.
* P further above the locus: no circle through P touches the line without crossing it: error.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: P below the locus: two tangent circles, the one with tangency left of sigma_pre is used
CASE_BELOW = "below_locus"
#: P on the locus: double root, tangency at the preshear point
CASE_ON = "on_locus"
#: P above the locus within the tolerance: circle tangent at P to the parallel-shifted locus
CASE_ABOVE = "above_locus_fallback"
CASE_CODES = {0: CASE_BELOW, 1: CASE_ON, 2: CASE_ABOVE}


@dataclass(frozen=True)
class MohrCircle:
    """Mohr circle of centre ``centre`` and radius ``radius`` [Pa]."""

    centre: float
    radius: float

    @property
    def sigma_1(self) -> float:
        return self.centre + self.radius

    @property
    def sigma_2(self) -> float:
        return self.centre - self.radius

    def tangency(self, phi: float) -> tuple[float, float]:
        """(sigma_T, tau_T) [Pa] where a line of slope angle ``phi`` [deg] touches the circle."""
        p = np.radians(phi)
        return (self.centre - self.radius * np.sin(p), self.radius * np.cos(p))


def unconfined_yield_strength(cohesion, phi):
    """sigma_c = 2 c cos(phi) / (1 - sin(phi)) = 2 c tan(45 deg + phi/2) [Pa]; phi in deg."""
    p = np.radians(phi)
    return 2.0 * np.asarray(cohesion) * np.cos(p) / (1.0 - np.sin(p))


def locus_gap(centre, radius, cohesion, phi):
    """Distance from (centre, 0) to the locus minus the radius [Pa]: 0 tangent, > 0 inside."""
    p = np.radians(phi)
    return centre * np.sin(p) + cohesion * np.cos(p) - radius


def tangent_circle_arrays(sigma_pre, tau_pre, cohesion, tan_phi, rtol: float = 1e-9,
                          above_tolerance=0.0):
    """Vectorised steady-state circle (module docstring).

    Returns
    -------
    centre, radius : arrays [Pa], NaN where no tangent circle reaches P
    code : int array, 0 = below the locus, 1 = on the locus, 2 = above within
        ``above_tolerance`` [Pa] (fallback), -1 = above (unreachable)
    """
    sp, tp, c, b, above = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (
        sigma_pre, tau_pre, cohesion, tan_phi, above_tolerance)))
    cos = 1.0 / np.sqrt(1.0 + b * b)
    sin = b * cos
    tau_line = c + sp * b
    gap = tau_line - tp
    tol = rtol * np.abs(tau_line)
    code = np.where(gap > tol, 0, np.where(gap >= -tol, 1, np.where(gap >= -above, 2, -1)))
    B = sp + c * sin * cos
    C = sp * sp + tp * tp - (c * cos) ** 2
    disc = np.maximum(B * B - cos * cos * C, 0.0)
    root = np.sqrt(disc)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.where(B + root != 0, C / (B + root), (B - root) / cos**2)
        large = (B + root) / cos**2
    # literal rule: the root whose tangency sigma_T = s - r sin(phi) is at or left of sigma_pre
    sig_t = lambda s: s - (s * sin + c * cos) * sin  # noqa: E731
    left_small = sig_t(small) <= sp + tol
    s_below = np.where(left_small, small, np.where(sig_t(large) <= sp + tol, large, np.nan))
    s_on = sp + tp * b
    centre = np.where(code == 0, s_below, np.where(code >= 1, s_on, np.nan))
    # the fallback circle touches the locus shifted through P: radius tau_pre / cos(phi)
    radius = np.where(code == 2, tp / cos, centre * sin + c * cos)
    return centre, radius, code


def steady_state_circle(sigma_pre: float, tau_pre: float, cohesion: float, phi: float,
                        rtol: float = 1e-9, above_tolerance: float = 0.0
                        ) -> tuple[MohrCircle, str]:
    """Circle through the preshear point tangent to the locus, and the case that applied.

    Parameters
    ----------
    sigma_pre, tau_pre : preshear point [Pa]; cohesion c [Pa]; phi [deg]
    rtol : relative tolerance on tau for "P on the locus"
    above_tolerance : how far [Pa] P may lie above the locus and still get the fallback circle

    Raises
    ------
    ValueError when P lies above the locus by more than ``above_tolerance`` (no tangent circle
    can pass through it).
    """
    b = np.tan(np.radians(phi))
    s, r, code = (float(x) for x in tangent_circle_arrays(sigma_pre, tau_pre, cohesion, b, rtol,
                                                          above_tolerance))
    sigma_pre, tau_pre = float(sigma_pre), float(tau_pre)
    if code == -1:
        tau_line = float(cohesion + sigma_pre * b)
        raise ValueError(
            f"preshear = ({sigma_pre!r}, {tau_pre!r}) Pa lies above the linearised yield locus "
            f"(tau = {tau_line!r} Pa there): no Mohr circle through it can touch the locus without "
            f"crossing it; allowed: tau_pre <= c + sigma_pre tan(phi_lin) + tolerance = "
            f"{tau_line + above_tolerance!r} Pa (check the shear points or the preshear "
            f"measurement)")
    if not np.isfinite(s):  # cannot happen for tau_pre >= 0 (see module docstring)
        raise ValueError(f"preshear = ({sigma_pre!r}, {tau_pre!r}) Pa: no tangent circle has its "
                         f"tangency at or left of sigma_pre; allowed: 0 <= tau_pre")
    return MohrCircle(centre=s, radius=r), CASE_CODES[int(code)]
