"""Honest scaling: the numbers of docs/physics.md section 7 and the force-level invariance."""

import math

import numpy as np
import pytest

from micro.contact import pull_off_force, table1_preset
from micro.scenes.scaling import (inertial_number, scale_for_shear, shear_rate_for,
                                  stiffness_number)
from micro.validation import ParameterError

TIO2 = dict(sigma=3e3, diameter=3e-6, density=4000.0)


def test_tio2_scaling_record():
    model = table1_preset("cohesive_kc8e8")
    scaled, record = scale_for_shear(model, **TIO2, kappa_s=1e4, inertial=1e-3)
    physical = 1e8 / (3e3 * 3e-6)
    assert record.kappa_s_physical == pytest.approx(physical, rel=1e-14, abs=0)
    assert record.stiffness_factor == pytest.approx(1e4 / physical, rel=1e-14, abs=0)
    assert stiffness_number(scaled.normal.k1, 3e3, 3e-6) == pytest.approx(1e4, rel=1e-12, abs=0)
    rate = 1e-3 / (3e-6 * math.sqrt(4000 / 3e3))
    assert record.shear_rate == pytest.approx(rate, rel=1e-14, abs=0)
    assert inertial_number(record.shear_rate, 3e-6, 4000, 3e3) == pytest.approx(1e-3, rel=1e-14)
    # the quasi-static DEM shears ~290 1/s; over a 10 d band that is 8.7e-3 m/s = 520 mm/min,
    # some hundred times the laboratory's 1-4 mm/min: reported, not hidden
    assert record.lab_velocity_mm_per_min == pytest.approx(rate * 30e-6 * 6e4, rel=1e-12)
    # 50 steps per contact, sqrt(1e4) / (pi 1e-3): 1.6 million steps per unit strain instead of
    # 1.7e9 unscaled
    assert record.steps_per_unit_strain == pytest.approx(50 * 100 / (math.pi * 1e-3), rel=1e-12)


def test_scaling_keeps_the_pull_off_curve_at_force_level():
    model = table1_preset("cohesive_kc8e8")
    scaled, _ = scale_for_shear(model, **TIO2, kappa_s=1e3)
    preload = np.geomspace(1e-10, 1e-6, 30)
    np.testing.assert_allclose(pull_off_force(scaled.normal, preload),
                               pull_off_force(model.normal, preload), rtol=1e-12)
    assert scaled.friction.k_t / scaled.normal.k1 == pytest.approx(2 / 7, rel=1e-14)
    assert scaled.normal.stiffness_scale == pytest.approx(1e3 / (1e8 / 9e-3), rel=1e-12)


@pytest.mark.parametrize("change, name", [
    (dict(kappa_s=1e12), "kappa_s"),      # stiffer than the physical contact
    (dict(kappa_s=1.0), "kappa_s"),
    (dict(inertial=0.0), "inertial_number"),
    (dict(sigma=-1.0), "sigma"),
])
def test_scaling_rejects_bad_targets(change, name):
    with pytest.raises(ParameterError) as info:
        scale_for_shear(table1_preset("hooke"), **{**TIO2, **change})
    assert info.value.name == name
    with pytest.raises(ParameterError):
        shear_rate_for(-1e-3, 3e-6, 4000, 3e3)
