"""Hard cases stay stable: converge or cut back, never NaN, never a silently wrong answer."""
import numpy as np
import pytest

from macro.materials import MohrCoulomb
from macro.return_mapping import APEX, ELASTIC
from macro.shear_cell import SplitBox, run_shear_cell
from macro.simple_shear import ShearLayer, simple_shear
from macro.solver import NewtonSettings

BOX = SplitBox(60.0, 20.0, 4)


def _assert_sane_box(r, material):
    assert r.completed
    assert np.all(np.isfinite(r.tau)) and np.isfinite(r.tau_limit)
    assert r.solver is None or np.all(np.isfinite(r.solver.u))
    assert r.equilibrium_error < 1e-2     # loose steps leave at most rtol_loose = 1e-3 imbalance


@pytest.mark.parametrize("phi", [0.0, 1e-4])
def test_tresca_limit(phi):
    m = MohrCoulomb(10.0, phi, 0.0, 1e4, 0.3)
    r = simple_shear(m, 50.0)
    assert r.completed and abs(r.relative_error) < 1e-6      # tau = c (+ sigma sin(phi))
    box = run_shear_cell(m, 50.0, BOX)
    _assert_sane_box(box, m)
    # mid-plane equilibrium bounds the box by c (up to the tiny phi); measured -2 % at ny = 4 with
    # the default displacement (the Tresca box approaches its plateau slowly)
    assert 0.95 * r.tau_davis < box.tau_limit < 1.01 * r.tau_davis


def test_cohesionless_unloading_to_the_apex():
    m = MohrCoulomb(0.0, 30.0, 30.0, 1e4, 0.3)
    layer = ShearLayer(m)
    assert layer.normal_stress(50.0, 1).completed
    assert layer.shear(0.2, 10).completed
    path = layer.normal_stress(0.0, 10)              # remove the normal stress while sheared
    assert path.completed
    st = layer.solver.state
    assert np.all(np.isfinite(st.stress))
    # c = 0: the apex is the stress-free state (within the return map's 1e-10 relative tolerance
    # a point there may report the adjacent main plane); every point is plastic, none NaN
    assert np.all(st.region != ELASTIC) and np.any(st.region == APEX) or np.abs(st.stress).max() < 1e-6
    assert np.abs(st.stress).max() < 1e-6 * 50.0
    assert abs(layer.shear_stress()) < 1e-6 * 50.0


def test_non_associated_psi0_phi40():
    m = MohrCoulomb(10.0, 40.0, 0.0, 1e4, 0.3)
    r = simple_shear(m, 50.0)
    assert r.completed and abs(r.relative_error) < 1e-6
    box = run_shear_cell(m, 50.0, BOX, displacement=1.5, n_steps=10)
    _assert_sane_box(box, m)
    # strongly non-associated: the coarse box is erratic (measured +7 % to +13 % depending on the
    # steps, see python -m macro.verify); finite, above the simple-shear limit, peak and drift reported
    assert box.tau_davis < box.tau_limit < 1.2 * box.tau_davis
    assert box.tau_peak >= box.tau_limit


@pytest.mark.parametrize("psi", [30.0, 0.0])
def test_nearly_incompressible(psi):
    m = MohrCoulomb(10.0, 30.0, psi, 1e4, 0.49)
    r = simple_shear(m, 50.0)
    assert r.completed and abs(r.relative_error) < 1e-6       # no locking of P2 triangles
    box = run_shear_cell(m, 50.0, BOX, displacement=1.5)
    _assert_sane_box(box, m)
    assert 0.0 < box.relative_error < 0.05                     # measured +3.6 %, as for nu = 0.3


def test_one_huge_load_step():
    m = MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3)
    r = simple_shear(m, 50.0, gamma_max=0.5, n_steps=1)
    assert r.completed
    # one step to gamma = 0.5 (100 times the yield strain): the only error is the step size,
    # measured -5e-4 in the prototype; 2e-3 bounds it
    assert abs(r.relative_error) < 2e-3
    many = run_shear_cell(m, 50.0, BOX, displacement=1.5, n_steps=30)
    one = run_shear_cell(m, 50.0, BOX, displacement=1.5, n_steps=1)
    _assert_sane_box(one, m)
    assert one.tau_limit == pytest.approx(many.tau_limit, rel=0.03)


@pytest.mark.parametrize("sigma", [0.0, 1e-3])
def test_normal_stress_near_zero_with_cohesion(sigma):
    m = MohrCoulomb(10.0, 30.0, 0.0, 1e4, 0.3)
    r = simple_shear(m, sigma)
    assert r.completed and abs(r.relative_error) < 1e-6        # tau = c cos(phi)
    box = run_shear_cell(MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3), sigma, BOX)
    _assert_sane_box(box, m)
    assert 0.0 < box.relative_error < 0.05


def test_load_control_past_the_limit_reports_the_limit():
    m = MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3)
    layer = ShearLayer(m, shear_control="traction",
                       settings=NewtonSettings(max_cutbacks=6, initial_stiffness=0, max_iterations=15))
    layer.normal_stress(50.0, 1)
    limit = m.davis_shear_strength(50.0)
    path = layer.shear_traction(1.5 * limit, 10)       # 50 % beyond the limit load
    assert not path.completed                          # reported, not raised
    assert path.cutbacks > 0 and path.loose_steps == 0
    assert np.all(np.isfinite(layer.solver.u))
    # the last equilibrium is the limit: cut-backs home in to 2^-6 of a step; measured 3e-8
    assert layer.tau_applied == pytest.approx(limit, rel=1e-5)
    assert layer.shear_stress() == pytest.approx(limit, rel=1e-5)


def test_displacement_control_far_past_the_limit():
    m = MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3)
    r = run_shear_cell(m, 50.0, BOX, displacement=8.0, n_steps=20)
    _assert_sane_box(r, m)
    assert abs(r.plateau_drift) < 0.01           # a plateau: the limit, not a crash
    assert 0.0 < r.relative_error < 0.05
