"""Horizontal plane versus failure plane: reading a shear cell with the full stress tensor.

A Jenike / ring shear cell measures sigma and tau on the horizontal plane only.
The classical evaluation (``yield_locus``) takes that plane as the failure plane
(the tangency point of the Mohr circle). In steady plane-strain shear of a
coaxial material the horizontal plane is a zero-extension plane instead; Davis
(1968): on it, at failure,

    tau / (sigma + c cot(phi)) = sin(phi) cos(psi) / (1 - sin(phi) sin(psi))

i.e. reduced parameters tan(phi*) = sin(phi) cos(psi) / (1 - sin(phi) sin(psi)),
c* = c cos(phi) cos(psi) / (1 - sin(phi) sin(psi)) (psi = phi: the failure plane;
psi = 0: tau = c cos(phi) + sigma sin(phi), the top of the Mohr circle).

Mohr-circle angles: a plane whose normal makes the angle theta with the sigma_1
axis carries sigma_n = s + r cos(2 theta), tau = r sin(2 theta). The failure plane
has theta_f = 45 + phi/2 deg, a zero-extension plane (coaxial flow, dilatancy psi)
theta_0 = 45 + psi/2 deg.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import fail, finite_array
from .mohr import locus_gap


def _angles(phi, psi):
    for name, val in (("phi", phi), ("psi", psi)):
        if not (np.isfinite(val) and -90 < val < 90):
            fail(name, val, "-90 < angle < 90 deg")
    if not phi > 0:
        fail("phi", phi, "0 < phi < 90 deg")
    return np.radians(phi), np.radians(psi)


def davis_horizontal_strength(cohesion: float, phi: float, psi: float) -> tuple[float, float]:
    """(c*, phi*) [Pa, deg]: the strength measured on a zero-extension plane (Davis 1968)."""
    p, q = _angles(phi, psi)
    den = 1.0 - np.sin(p) * np.sin(q)
    tan_star = np.sin(p) * np.cos(q) / den
    return float(cohesion * np.cos(p) * np.cos(q) / den), float(np.degrees(np.arctan(tan_star)))


def davis_true_strength(cohesion_h: float, phi_h: float, psi: float) -> tuple[float, float]:
    """Inverse of :func:`davis_horizontal_strength`: (c, phi) from (c*, phi*) and psi.

    sin(phi) = tan(phi*) / (cos(psi) + tan(phi*) sin(psi)), c = c* (1 - sin phi sin psi) / (cos phi cos psi).
    """
    ph, q = _angles(phi_h, psi)
    sin_phi = np.tan(ph) / (np.cos(q) + np.tan(ph) * np.sin(q))
    if not 0 < sin_phi < 1:
        fail("phi_h", phi_h, f"a value giving 0 < sin(phi) < 1 for psi = {psi} deg (here {sin_phi!r})")
    p = np.arcsin(sin_phi)
    c = cohesion_h * (1.0 - sin_phi * np.sin(q)) / (np.cos(p) * np.cos(q))
    return float(c), float(np.degrees(p))


@dataclass(frozen=True)
class PlaneReading:
    """Both readings of a shear zone (stresses in Pa, angles in deg, compression positive).

    From the tensor: sigma_1, sigma_2, angle_sigma_1 (sigma_1 axis from x, (-90, 90]),
    sigma_n and tau on the plane (``normal_axis``), normal_angle (plane normal to sigma_1 axis,
    0..90), mohr_centre, mohr_radius, locus_gap (distance centre-to-locus minus radius: 0 tangent,
    > 0 inside the locus, < 0 cutting it), tangency (the point of the tensor's circle nearest the
    locus, where they touch when the gap is 0), mobilised_phi (sin = r / (s + c cot phi)),
    horizontal_obliquity tau / (sigma_n + c cot phi).

    Predictions: failure_normal_angle 45 + phi/2 and zero_extension_normal_angle 45 + psi/2,
    with the obliquities tan(phi) (failure plane) and Davis' sin(phi) cos(psi)/(1 - sin phi sin psi).
    reading: the plane whose predicted normal angle is closer to normal_angle
    ("failure plane" or "zero-extension plane").

    Mohr-construction values: mohr_sigma_1, mohr_sigma_2 (``YieldLocus``, plane read as the
    failure plane) and zero_extension_sigma_1, zero_extension_sigma_2 (the measured plane
    traction read as a zero-extension plane: s = sigma_n + tau tan(psi), r = tau / cos(psi)).
    """

    sigma_1: float
    sigma_2: float
    angle_sigma_1: float
    sigma_n: float
    tau: float
    normal_angle: float
    mohr_centre: float
    mohr_radius: float
    locus_gap: float
    tangency: tuple
    mobilised_phi: float
    horizontal_obliquity: float
    dilatancy_angle: float
    failure_normal_angle: float
    zero_extension_normal_angle: float
    failure_obliquity: float
    davis_obliquity: float
    reading: str
    mohr_sigma_1: float
    mohr_sigma_2: float
    zero_extension_sigma_1: float
    zero_extension_sigma_2: float


def shear_zone_reading(stress, locus, dilatancy_angle: float | None = None,
                       normal_axis: int = 1) -> PlaneReading:
    """Compare the homogenized stress of the shear zone with the yield-locus construction.

    Parameters
    ----------
    stress : (2, 2) array [Pa], compression positive (e.g. a Love-Weber or CG average over
        the shear zone); its symmetric part is used
    locus : a ``YieldLocus`` (uses cohesion, phi_lin, sigma_1, sigma_2, dilatancy_angle)
    dilatancy_angle : psi [deg]; default ``locus.dilatancy_angle``, else 0 (critical state)
    normal_axis : axis of the measured plane's normal (1: the horizontal plane y = const)
    """
    s = finite_array("stress", stress, shape=(2, 2))
    if normal_axis not in (0, 1):
        fail("normal_axis", normal_axis, "0 or 1")
    sym = 0.5 * (s + s.T)
    psi = dilatancy_angle if dilatancy_angle is not None else locus.dilatancy_angle
    psi = 0.0 if psi is None else float(psi)
    c, phi = float(locus.cohesion), float(locus.phi_lin)
    p, q = _angles(phi, psi)

    vals, vecs = np.linalg.eigh(sym)
    s1, s2 = float(vals[1]), float(vals[0])
    axis1 = vecs[:, 1]
    angle = float(np.degrees(np.arctan2(axis1[1], axis1[0])))
    angle = (angle + 90.0) % 180.0 - 90.0
    if angle == -90.0:
        angle = 90.0
    normal = np.eye(2)[normal_axis]
    tangent = np.eye(2)[1 - normal_axis]
    sig_n = float(normal @ sym @ normal)
    tau = float(abs(tangent @ sym @ normal))
    normal_angle = float(np.degrees(np.arccos(min(1.0, abs(float(axis1 @ normal))))))
    centre, radius = 0.5 * (s1 + s2), 0.5 * (s1 - s2)
    cot = 1.0 / np.tan(p)
    fail_angle = 45.0 + phi / 2.0
    zero_angle = 45.0 + psi / 2.0
    reading = ("failure plane" if abs(normal_angle - fail_angle) <= abs(normal_angle - zero_angle)
               else "zero-extension plane")
    return PlaneReading(
        sigma_1=s1, sigma_2=s2, angle_sigma_1=angle, sigma_n=sig_n, tau=tau, normal_angle=normal_angle,
        mohr_centre=centre, mohr_radius=radius, locus_gap=float(locus_gap(centre, radius, c, phi)),
        tangency=(centre - radius * float(np.sin(p)), radius * float(np.cos(p))),
        mobilised_phi=float(np.degrees(np.arcsin(min(1.0, radius / (centre + c * cot))))),
        horizontal_obliquity=tau / (sig_n + c * cot), dilatancy_angle=psi,
        failure_normal_angle=fail_angle, zero_extension_normal_angle=zero_angle,
        failure_obliquity=float(np.tan(p)),
        davis_obliquity=float(np.sin(p) * np.cos(q) / (1.0 - np.sin(p) * np.sin(q))),
        reading=reading, mohr_sigma_1=float(locus.sigma_1), mohr_sigma_2=float(locus.sigma_2),
        zero_extension_sigma_1=sig_n + tau * float(np.tan(q)) + tau / float(np.cos(q)),
        zero_extension_sigma_2=sig_n + tau * float(np.tan(q)) - tau / float(np.cos(q)),
    )
