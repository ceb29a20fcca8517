"""Verification against closed forms: simple shear (Davis), Prandtl footing, split box -> simple shear.

Coarse meshes only; the refinement studies are in ``python -m macro.verify``.
"""
import math

import pytest

from macro.footing import bearing_capacity_factors, strip_footing
from macro.materials import MohrCoulomb
from macro.shear_cell import SplitBox, run_shear_cell
from macro.simple_shear import simple_shear


@pytest.mark.parametrize("c, phi, psi, nu", [
    (10.0, 30.0, 30.0, 0.3),    # associated: c + sigma tan(phi)
    (10.0, 30.0, 0.0, 0.3),     # c cos(phi) + sigma sin(phi)
    (10.0, 30.0, 10.0, 0.3),
    (0.0, 35.0, 0.0, 0.3),      # cohesionless
])
def test_simple_shear_matches_davis(c, phi, psi, nu):
    m = MohrCoulomb(c, phi, psi, 1e4, nu)
    r = simple_shear(m, 50.0, gamma_max=0.5, n_steps=25)
    assert r.completed
    # The field is homogeneous, so P2 is exact; the remaining error is the distance from the
    # asymptote after gamma = 0.5 (about 1e-10 measured) - 1e-6 is the required accuracy.
    assert abs(r.relative_error) < 1e-6
    assert r.tau_davis == pytest.approx(m.davis_shear_strength(50.0))


def test_bearing_capacity_factors():
    Nc, Nq = bearing_capacity_factors(0.0)
    assert Nc == pytest.approx(2 + math.pi, rel=1e-15)
    Nc30, Nq30 = bearing_capacity_factors(30.0)
    assert Nq30 == pytest.approx(18.401, rel=1e-4) and Nc30 == pytest.approx(30.140, rel=1e-4)
    # continuity at phi -> 0 of (Nq - 1) cot(phi)
    assert bearing_capacity_factors(1e-6)[0] == pytest.approx(2 + math.pi, rel=1e-6)


def test_prandtl_footing_within_a_few_percent_and_improving():
    m = MohrCoulomb(10.0, 0.0, 0.0, 1e5, 0.3)
    coarse = strip_footing(m, n=2)
    fine = strip_footing(m, n=4)
    assert coarse.completed and fine.completed
    # displacement FE over-estimates the collapse load (kinematic, converging from above);
    # measured +7.2 % (n = 2) and +3.8 % (n = 4), about halving per refinement (the footing edge
    # is singular): "a few percent" = 5 % at n = 4.
    assert 0.0 < fine.relative_error < 0.05
    assert fine.relative_error < 0.7 * coarse.relative_error
    assert fine.N_c_exact == pytest.approx(5.1416, abs=1e-4)


def test_split_box_converges_to_the_simple_shear_limit():
    m = MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3)
    runs = [run_shear_cell(m, 50.0, SplitBox(60.0, 20.0, ny), displacement=1.5, n_steps=30) for ny in (4, 8)]
    errors = [r.relative_error for r in runs]
    for r in runs:
        assert r.completed and r.loose_steps == 0
        assert r.equilibrium_error < 1e-6       # upper and lower rings carry opposite forces
        assert abs(r.plateau_drift) < 0.01      # the plateau is reached
    # from above and closer with refinement (measured +2.8 % at ny = 4, +1.2 % at ny = 8)
    assert 0.0 < errors[1] < errors[0] < 0.04
    assert errors[1] < 0.02
