"""Horizontal plane vs failure plane (Davis 1968), against closed forms."""
import math

import numpy as np
import pytest

from homogenize import evaluate
from homogenize.shear_plane import davis_horizontal_strength, davis_true_strength, shear_zone_reading

C, PHI = 1000.0, 30.0


def locus(dilatancy=None):
    p = math.radians(PHI)
    pts = [(s, C + s * math.tan(p)) for s in (2000.0, 4000.0, 6000.0)]
    return evaluate((8000.0, C + 8000.0 * math.tan(p) - 800.0), pts, dilatancy_angle=dilatancy)


def rotated(s1, s2, alpha_deg):
    a = math.radians(alpha_deg)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return rot @ np.diag([s1, s2]) @ rot.T


def test_davis_limits_and_inverse():
    p = math.radians(PHI)
    assert davis_horizontal_strength(C, PHI, PHI) == pytest.approx((C, PHI), rel=1e-13)
    c0, phi0 = davis_horizontal_strength(C, PHI, 0.0)
    assert math.tan(math.radians(phi0)) == pytest.approx(math.sin(p), rel=1e-13)
    assert c0 == pytest.approx(C * math.cos(p), rel=1e-13)
    for psi in (-10.0, 0.0, 7.5, 20.0, 30.0):
        ch, ph = davis_horizontal_strength(C, PHI, psi)
        assert davis_true_strength(ch, ph, psi) == pytest.approx((C, PHI), rel=1e-12)


@pytest.mark.parametrize("psi", [0.0, 10.0])
def test_tangent_circle_read_on_zero_extension_plane(psi):
    """A circle tangent to the locus, horizontal normal at 45 + psi/2 from sigma_1: the plane is
    a zero-extension plane and its obliquity is Davis' value."""
    p = math.radians(PHI)
    s = 6000.0
    r = s * math.sin(p) + C * math.cos(p)
    alpha = 90.0 - (45.0 + psi / 2.0)           # sigma_1 axis from x, so normal (y) is at 45 + psi/2
    res = shear_zone_reading(rotated(s + r, s - r, alpha), locus(), dilatancy_angle=psi)
    assert res.reading == "zero-extension plane"
    assert res.normal_angle == pytest.approx(45.0 + psi / 2.0, abs=1e-10)
    assert res.locus_gap == pytest.approx(0.0, abs=1e-9 * s)
    assert res.horizontal_obliquity == pytest.approx(res.davis_obliquity, rel=1e-12)
    assert res.zero_extension_sigma_1 == pytest.approx(s + r, rel=1e-12)
    assert res.zero_extension_sigma_2 == pytest.approx(s - r, rel=1e-12)
    assert res.mobilised_phi == pytest.approx(PHI, rel=1e-12)
    assert (res.sigma_1, res.sigma_2, res.angle_sigma_1) == pytest.approx((s + r, s - r, alpha), rel=1e-12)


def test_tangent_circle_read_on_failure_plane():
    p = math.radians(PHI)
    s = 6000.0
    r = s * math.sin(p) + C * math.cos(p)
    res = shear_zone_reading(rotated(s + r, s - r, 45.0 - PHI / 2.0), locus(dilatancy=0.0))
    assert res.reading == "failure plane"
    assert res.horizontal_obliquity == pytest.approx(math.tan(p), rel=1e-12)
    assert (res.sigma_n, res.tau) == pytest.approx(res.tangency, rel=1e-12)
    assert res.mohr_sigma_1 == locus().sigma_1


def test_reading_rejects_bad_stress():
    with pytest.raises(ValueError, match=r"stress = .*shape \(2, 2\)"):
        shear_zone_reading(np.eye(3), locus())
