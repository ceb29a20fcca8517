"""Verification of Luding's normal law against its closed forms (docs/physics.md sections 3 and 4)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from micro.contact import (LudingParameters, force_free_overlap, maximal_attraction,
                           minimum_overlap, normal_force_path, pull_off_force)
from micro.contact.luding import (BRANCH_ADHESIVE, BRANCH_LIMIT, BRANCH_LOADING,
                                  BRANCH_RELOADING, dashpot_coefficient, hysteretic_force,
                                  kernel_normal, unloading_stiffness)

A12 = 3e-6  # m, two 3 um discs
CONSTANT = LudingParameters(k1=1e8, k2=2e8, kc=8e8, f0=5e-9)
VARIABLE = LudingParameters(k1=1e3, k2=5e3, kc=1e3, f0=5e-6, phi_f=0.05)
# round-off: forces are O(k delta); relative 1e-12 is a few hundred ulps
RTOL = 1e-12


def cycle(delta_max, n=400):
    """Load to delta_max, unload to separation, reload to 1.3 delta_max, unload again."""
    up = np.linspace(0.0, delta_max, n)
    down = np.linspace(delta_max, 0.0, n)[1:]
    up2 = np.linspace(0.0, 1.3 * delta_max, n)[1:]
    return np.concatenate([up, down, up2, 1.3 * down])


def assert_continuous(params, overlaps, a12=None):
    """|f[i+1] - f[i]| <= k_max |delta[i+1] - delta[i]| wherever the contact persists.

    The law is piecewise linear with slopes k1, k2(delta_max) <= k2_hat and -kc, so a jump larger
    than the largest slope times the step (plus round-off) is a discontinuity."""
    state = normal_force_path(params, overlaps, a12, full_state=True)
    in_contact = (overlaps[:-1] > 0) & (overlaps[1:] > 0)
    slope_bound = max(params.k1, params.k2, params.kc)
    jump = np.abs(np.diff(state.force))[in_contact]
    step = np.abs(np.diff(overlaps))[in_contact]
    scale = np.abs(state.force).max()
    assert np.all(jump <= slope_bound * step * (1 + 1e-9) + 1e-12 * scale)
    return state


def test_every_branch_visited_and_continuous_constant_k2():
    delta_max = 5e-15
    overlaps = cycle(delta_max)
    state = assert_continuous(CONSTANT, overlaps)
    assert {BRANCH_LOADING, BRANCH_RELOADING, BRANCH_ADHESIVE} <= set(state.branch.tolist())


def test_every_branch_visited_and_continuous_variable_k2():
    star = VARIABLE.plastic_flow_limit(A12)
    overlaps = np.concatenate([cycle(0.5 * star), np.linspace(0, 1.5 * star, 300),
                               np.linspace(1.5 * star, 0.0, 600)[1:]])
    state = assert_continuous(VARIABLE, overlaps, A12)
    assert set(state.branch[overlaps > 0].tolist()) == {
        BRANCH_LOADING, BRANCH_RELOADING, BRANCH_ADHESIVE, BRANCH_LIMIT}


@pytest.mark.parametrize("params", [CONSTANT, VARIABLE], ids=["constant_k2", "variable_k2"])
@pytest.mark.parametrize("fraction", [0.2, 0.7, 1.0, 2.0])
def test_force_free_and_minimum_overlap_closed_forms(params, fraction):
    star = params.plastic_flow_limit(A12)
    delta_max = fraction * (star if math.isfinite(star) else 1e-14)
    k2 = float(unloading_stiffness.py_func(min(delta_max, star), params.k1, params.k2, star))
    delta_0 = float(force_free_overlap(params, delta_max, A12))
    delta_min = float(minimum_overlap(params, delta_max, A12))
    capped = min(delta_max, star)
    assert delta_0 == pytest.approx((1 - params.k1 / k2) * capped, rel=RTOL, abs=0)
    assert delta_min == pytest.approx((k2 - params.k1) / (k2 + params.kc) * capped, rel=RTOL, abs=0)
    # the path: load to delta_max, unload to delta_0 (force-free) and then to delta_min
    state = normal_force_path(params, np.array([delta_max, delta_0, delta_min]), A12,
                              full_state=True)
    assert abs(state.hysteretic_force[1]) <= RTOL * params.k1 * capped
    assert state.force[2] == pytest.approx(-params.kc * delta_min - params.f0, rel=RTOL, abs=0)
    assert state.force[2] == pytest.approx(float(maximal_attraction(params, delta_max, A12)),
                                           rel=RTOL, abs=0)


def test_pull_off_constant_k2_is_tomas_line():
    preload = np.geomspace(1e-9, 1e-6, 20)
    kappa = CONSTANT.kappa
    expected = (1 + kappa) * CONSTANT.f0 + kappa * preload
    assert kappa == pytest.approx(8e8 * 1e8 / (1e8 * 1e9), rel=RTOL, abs=0)
    np.testing.assert_allclose(pull_off_force(CONSTANT, preload), expected, rtol=RTOL)
    # the path reaches exactly this minimum when it passes delta_min
    for load in preload[::5]:
        delta_max = (load + CONSTANT.f0) / CONSTANT.k1
        delta_min = float(minimum_overlap(CONSTANT, delta_max))
        path = np.array([delta_max, 0.5 * (delta_max + delta_min), delta_min, 0.5 * delta_min])
        force = normal_force_path(CONSTANT, path)
        assert force[0] == pytest.approx(load, rel=RTOL, abs=0)
        assert -force.min() == pytest.approx((1 + kappa) * CONSTANT.f0 + kappa * load, rel=RTOL, abs=0)


def test_pull_off_saturates_past_plastic_flow_limit():
    # the worked example of docs/physics.md section 4 (a reduced radius of 0.5 um: a12 = 1 um)
    params = LudingParameters(k1=1e3, k2=5e3, kc=1e3, f0=5e-6, phi_f=0.05)
    a12 = 1e-6
    star = params.plastic_flow_limit(a12)
    saturated = params.f0 + params.kc * params.k2 * params.phi_f * a12 / (params.k2 + params.kc)
    preload_star = params.k1 * star - params.f0
    for load in [1.01 * preload_star, 3 * preload_star]:
        assert float(pull_off_force(params, load, a12)) == pytest.approx(saturated, rel=RTOL, abs=0)
        delta_max = float((load + params.f0) / params.k2 + params.phi_f * a12)
        delta_min = params.k2 * params.phi_f * a12 / (params.k2 + params.kc)
        force = normal_force_path(params, np.linspace(0, delta_max, 200).tolist()
                                  + [delta_min], a12)
        assert force[-2] == pytest.approx(load, rel=1e-9, abs=0)
        assert -force[-1] == pytest.approx(saturated, rel=RTOL, abs=0)
    # below the limit the pull-off grows with the preload, non-linearly
    low = pull_off_force(params, np.array([0.1, 0.3, 0.5]) * preload_star, a12)
    assert np.all(np.diff(low) > 0) and np.all(low < saturated)


def test_saturated_value_from_physics_sources():
    """docs/physics.md section 4: k1 = 1e3, k2_hat = 5e3, kc = 1e3 N/m, reduced radius 0.5 um,
    phi_f = 0.05, f0 = 5 uN saturate at 4.667e-5 N (a12 here is twice the reduced radius)."""
    params = LudingParameters(k1=1e3, k2=5e3, kc=1e3, f0=5e-6, phi_f=0.05)
    assert float(pull_off_force(params, 1.0, 1e-6)) == pytest.approx(4.667e-5, rel=1e-3, abs=0)


def test_exact_adhesive_reset_solves_the_quadratic():
    params = VARIABLE
    star = params.plastic_flow_limit(A12)
    delta_max = 0.6 * star
    delta_min = float(minimum_overlap(params, delta_max, A12))
    target = 0.4 * delta_min  # move on along the adhesive branch
    state = normal_force_path(params, np.array([delta_max, delta_min * 0.999, target]), A12,
                              full_state=True)
    assert state.branch[2] == BRANCH_ADHESIVE
    reset = state.delta_max[2]
    # the k2(reset) line through (target, -kc target): the quadratic's residual vanishes
    residual = reset**2 - target * reset - (params.k1 + params.kc) * target * star / (
        params.k2 - params.k1)
    assert abs(residual) <= 1e-12 * reset**2
    k2 = params.k1 + (params.k2 - params.k1) * reset / star
    assert k2 * (target - (1 - params.k1 / k2) * reset) == pytest.approx(
        -params.kc * target, rel=1e-10, abs=0)
    # the constant-k2 formula (MercuryDPM, Yade, LIGGGHTS) would be wrong here
    constant_formula = (params.k2 + params.kc) / (params.k2 - params.k1) * target
    assert abs(constant_formula - reset) > 0.1 * reset
    # reloading from there follows the new line continuously
    reload = np.linspace(target, delta_max, 300)
    assert_continuous(params, np.concatenate([[delta_max, delta_min * 0.999], reload]), A12)


def test_constant_k2_reset_formula():
    target = 1e-16
    state = normal_force_path(CONSTANT, np.array([5e-15, 4e-16, target]), full_state=True)
    assert state.branch[2] == BRANCH_ADHESIVE
    assert state.delta_max[2] == pytest.approx((2e8 + 8e8) / (2e8 - 1e8) * target, rel=RTOL, abs=0)


@given(st.lists(st.floats(-1e-15, 2e-14), min_size=2, max_size=60))
@settings(max_examples=100, deadline=None)
def test_hooke_limit_is_linear_elastic_minus_f0(path):
    params = LudingParameters(k1=1e8, k2=1e8, kc=1e8, f0=2e-9)
    overlaps = np.array(path)
    force = normal_force_path(params, overlaps)
    expected = np.where(overlaps > 0, 1e8 * overlaps - 2e-9, 0.0)
    np.testing.assert_allclose(force, expected, rtol=RTOL, atol=1e-30)


@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=80),
       st.sampled_from([CONSTANT, VARIABLE]))
@settings(max_examples=150, deadline=None)
def test_force_stays_inside_the_envelope_on_any_path(fractions, params):
    """-kc delta <= f_hys <= k1 delta below the plastic limit, for any history."""
    star = params.plastic_flow_limit(A12)
    scale = star if math.isfinite(star) else 1e-14
    overlaps = 0.9 * scale * np.array(fractions)
    state = normal_force_path(params, overlaps, A12, full_state=True)
    contact = overlaps > 0
    f = state.hysteretic_force[contact]
    d = overlaps[contact]
    tolerance = 1e-12 * params.k2 * scale
    assert np.all(f <= params.k1 * d + tolerance)
    assert np.all(f >= -params.kc * d - tolerance)
    assert np.all(state.delta_max[contact] >= d - 1e-12 * scale)


def test_separation_clears_history():
    force = normal_force_path(CONSTANT, np.array([5e-15, 0.0, 1e-15]))
    # a fresh contact starts on the loading branch again
    assert force[2] == pytest.approx(1e8 * 1e-15 - 5e-9, rel=RTOL, abs=0)


def test_dashpot_uses_branch_stiffness():
    # the normal slot returns the branch stiffness the damping slot builds its dashpot on:
    # k1 on virgin loading, k2 on un/reloading (never a force that includes adhesion)
    m_eff = 1e-13
    zeta = 0.3
    delta = 1e-15
    f_hys, _, branch, k_branch, _ = kernel_normal.py_func(delta, 0.0, 1e8, 2e8, 0.0, 0.0, 1.0,
                                                          True)
    assert branch == BRANCH_LOADING and k_branch == 1e8
    assert dashpot_coefficient(zeta, m_eff, k_branch) * 1e-3 == pytest.approx(
        2 * zeta * math.sqrt(m_eff * 1e8) * 1e-3, rel=RTOL, abs=0)
    f_hys, _, branch, k_branch, _ = kernel_normal.py_func(1.5 * delta, 2e-15, 1e8, 2e8, 0.0, 0.0,
                                                          1.0, True)
    assert branch == BRANCH_RELOADING and k_branch == 2e8
    assert dashpot_coefficient(zeta, m_eff, k_branch) == pytest.approx(
        2 * zeta * math.sqrt(m_eff * 2e8), rel=RTOL, abs=0)


def test_jitted_and_python_laws_agree():
    for args in [(1e-15, 0.0), (1e-15, 2e-15), (1e-16, 5e-15), (3e-15, 1e-15)]:
        jitted = hysteretic_force(*args, 1e8, 2e8, 8e8, np.inf)
        python = hysteretic_force.py_func(*args, 1e8, 2e8, 8e8, np.inf)
        assert jitted == python
