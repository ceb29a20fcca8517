"""Mohr-Coulomb parameters: validation and the closed-form strengths."""
import math

import numpy as np
import pytest

from macro.materials import MohrCoulomb, davis_shear_strength

GOOD = dict(c=10.0, phi=30.0, psi=10.0, E=1e4, nu=0.3)


@pytest.mark.parametrize("name, value, words", [
    ("c", -1.0, ["cohesion", "-1.0", "c >= 0"]),
    ("phi", -5.0, ["phi", "-5.0", "[0, 90)"]),
    ("phi", 90.0, ["phi", "90.0", "[0, 90)"]),
    ("psi", -1.0, ["psi", "-1.0", "0 <= psi <= phi"]),
    ("psi", 35.0, ["psi", "35.0", "0 <= psi <= phi"]),
    ("E", 0.0, ["E", "0.0", "E > 0"]),
    ("E", -3.0, ["E", "-3.0", "E > 0"]),
    ("nu", 0.5, ["nu", "0.5", "(-1, 0.5)"]),
    ("nu", -1.0, ["nu", "-1.0", "(-1, 0.5)"]),
    ("c", float("nan"), ["c", "nan", "finite"]),
    ("E", float("inf"), ["E", "inf", "finite"]),
    ("tension_cutoff", -1.0, ["tension_cutoff", "-1.0", "0 <= sigma_t <= c cot(phi)"]),
    ("tension_cutoff", 100.0, ["tension_cutoff", "100.0", "c cot(phi)"]),
])
def test_invalid_parameter_names_value_and_range(name, value, words):
    kw = dict(GOOD, **{name: value})
    with pytest.raises(ValueError) as err:
        MohrCoulomb(**kw)
    for w in words:
        assert w in str(err.value)


def test_no_strength_is_rejected():
    with pytest.raises(ValueError, match="c > 0 or phi > 0"):
        MohrCoulomb(0.0, 0.0, 0.0, 1e4, 0.3)


def test_valid_material_is_frozen_and_derived_constants():
    m = MohrCoulomb(**GOOD)
    with pytest.raises(Exception):
        m.c = 3.0
    assert m.shear_modulus == pytest.approx(1e4 / 2.6)
    assert m.lame_lambda + 2 * m.shear_modulus / 3 == pytest.approx(m.bulk_modulus)
    assert m.apex_tension == pytest.approx(10.0 / math.tan(math.radians(30.0)))
    assert math.isinf(MohrCoulomb(10.0, 0.0, 0.0, 1e4, 0.3).apex_tension)


def test_davis_special_cases():
    # exact identities of the closed form; 1e-12 is round-off
    s = np.array([0.0, 10.0, 50.0])
    assert np.allclose(davis_shear_strength(s, 10, 30, 30), 10 + s * math.tan(math.radians(30)), rtol=1e-12)
    assert np.allclose(davis_shear_strength(s, 10, 30, 0),
                       10 * math.cos(math.radians(30)) + s * math.sin(math.radians(30)), rtol=1e-12)
    assert np.allclose(davis_shear_strength(s, 10, 0, 0), 10.0, rtol=1e-12)
