"""Validation of the contact parameter objects, the time-step rule, the scaling and friction."""

import math

import numpy as np
import pytest

from micro.contact import (ContactModel, FrictionParameters, LudingParameters,
                           RollingParameters, TimeStepError, check_time_step, critical_time_step,
                           pull_off_force, table1_preset)
from micro.contact.friction import coulomb_limit, sliding_scale, spring_after_slip
from micro.contact.luding import damping_ratio_from_restitution
from micro.validation import ParameterError

GOOD = dict(k1=1e8, k2=2e8, kc=8e8, f0=5e-9)


@pytest.mark.parametrize("change, name, fragment", [
    (dict(k1=0.0), "k1", "> 0"),
    (dict(k1=-1e8), "k1", "> 0"),
    (dict(k1=math.nan), "k1", "finite"),
    (dict(k2=5e7), "k2", ">= k1"),
    (dict(k2=math.inf), "k2", "finite"),
    (dict(k2=1e8, phi_f=0.05), "k2", "> k1"),
    (dict(kc=-1.0), "kc", ">= 0"),
    (dict(f0=-1e-9), "f0", ">= 0"),
    (dict(f0="strong"), "f0", "finite"),
    (dict(phi_f=0.0), "phi_f", "(0, 1]"),
    (dict(phi_f=1.5), "phi_f", "(0, 1]"),
    (dict(restitution=0.0), "restitution", "(0, 1]"),
    (dict(restitution=1.2), "restitution", "(0, 1]"),
])
def test_luding_parameters_reject_invalid(change, name, fragment):
    with pytest.raises(ParameterError) as info:
        LudingParameters(**{**GOOD, **change})
    assert info.value.name == name
    assert name in str(info.value) and fragment in str(info.value)


@pytest.mark.parametrize("factory, name", [
    (lambda: FrictionParameters(mu_s=-0.1, k_t=1e7), "mu_s"),
    (lambda: FrictionParameters(mu_s=0.5, k_t=0.0), "k_t"),
    (lambda: FrictionParameters(mu_s=0.5, k_t=1e7, mu_d=0.6), "mu_d"),
    (lambda: FrictionParameters(mu_s=0.5, k_t=1e7, restitution=0.0), "restitution"),
    (lambda: RollingParameters(mu_r=-1.0, k_r=1e7), "mu_r"),
    (lambda: RollingParameters(mu_r=0.1, k_r=-1.0), "k_r"),
    (lambda: ContactModel(normal="luding"), "normal"),
    (lambda: ContactModel(normal=LudingParameters(**GOOD), friction=0.5), "friction"),
])
def test_sub_models_reject_invalid(factory, name):
    with pytest.raises(ParameterError) as info:
        factory()
    assert info.value.name == name


def test_parameters_are_frozen():
    params = LudingParameters(**GOOD)
    with pytest.raises(AttributeError):
        params.k1 = 2.0


def test_table1_presets():
    hooke = table1_preset("hooke").normal
    assert (hooke.k1, hooke.k2, hooke.kc) == (1e8, 1e8, 1e8) and not hooke.plastic
    assert hooke.kappa == 0.0
    strong = table1_preset("cohesive_kc8e8").normal
    assert (strong.k1, strong.k2, strong.kc) == (1e8, 2e8, 8e8)
    assert strong.kappa == pytest.approx(0.8)
    assert table1_preset("cohesive_kc2e8").normal.kappa == pytest.approx(2e8 * 1e8 / (1e8 * 4e8))
    with pytest.raises(ValueError, match="preset"):
        table1_preset("hertz")


def test_time_step_rule_and_error():
    model = ContactModel(LudingParameters(**GOOD), FrictionParameters(mu_s=0.5, k_t=2e7))
    m_eff = 0.5 * 4000 * math.pi * (1.5e-6) ** 2 * 3e-6
    # k_max is kc = 8e8 here (k_t (1 + 2) = 6e7 for a rotating disc is softer)
    assert model.stiffest() == 8e8
    t_c = math.pi * math.sqrt(m_eff / 8e8)
    assert critical_time_step(model, m_eff) == pytest.approx(t_c / 50, rel=1e-14, abs=0)
    assert check_time_step(t_c / 60, model, m_eff) == t_c / 60
    with pytest.raises(TimeStepError, match="dt = .* t_c / N_c"):
        check_time_step(t_c / 40, model, m_eff)
    assert check_time_step(t_c / 40, model, m_eff, force=True) == t_c / 40
    # a stiff tangential spring on a rotating disc dominates through the reduced mass
    stiff = ContactModel(LudingParameters(1e8, 1e8, 0.0), FrictionParameters(0.5, k_t=1e8))
    assert stiff.stiffest(dimension=2) == pytest.approx(3e8)
    assert stiff.stiffest(dimension=3) == pytest.approx(3.5e8)
    assert stiff.stiffest(rotation=False) == 1e8


def test_stiffness_scaling_preserves_pull_off_against_preload():
    params = LudingParameters(k1=1e8, k2=5e8, kc=3e8, f0=5e-9, phi_f=0.05)
    a12 = 3e-6
    scaled = params.scaled(1e-4)
    star = params.plastic_flow_limit(a12)
    preload = np.linspace(0, 3, 40) * params.k1 * star
    np.testing.assert_allclose(pull_off_force(scaled, preload, a12),
                               pull_off_force(params, preload, a12), rtol=1e-12)
    assert scaled.kappa == pytest.approx(params.kappa, rel=1e-14, abs=0)
    assert scaled.plastic_flow_limit(a12) == pytest.approx(1e4 * star, rel=1e-12, abs=0)


def test_restitution_to_damping_ratio():
    assert damping_ratio_from_restitution(1.0) == 0.0
    zeta = damping_ratio_from_restitution(0.5)
    # inverse relation of the linear spring-dashpot: e = exp(-pi zeta / sqrt(1 - zeta^2))
    assert math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) == pytest.approx(0.5, rel=1e-14, abs=0)


def test_coulomb_limit_survives_tension_and_sliding_scale():
    # a tensile contact (f_hys < 0) still has friction while f_hys + kc delta > 0
    assert coulomb_limit(0.5, -1e-8 + 8e8 * 1e-16) == pytest.approx(0.5 * (-1e-8 + 8e-8), rel=1e-14, abs=0)
    assert coulomb_limit(0.5, -1e-7 + 8e8 * 1e-16) == 0.0
    # sliding_scale takes the squared trial norm: |f_t*| = 1 sticks below the limit 2
    assert sliding_scale(1.0, 2.0, 1.5) == (1.0, False)
    assert sliding_scale(4.0, 2.0, 1.5) == (1.0, False)      # |f_t*| = 2: on the limit, sticks
    scale, sliding = sliding_scale(16.0, 2.0, 1.5)           # |f_t*| = 4 slides
    assert sliding and scale * 4.0 == pytest.approx(1.5)
    # spring reset reproduces the capped force: -k xi - gamma v = f
    xi = spring_after_slip(-1.5, 0.2, 10.0, 0.5)
    assert -10.0 * xi - 0.5 * 0.2 == pytest.approx(-1.5)
