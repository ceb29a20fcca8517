"""The normal slot: the registry of normal laws, the linear (Hooke + f0) law against its closed
forms, and the slots a contact model is compiled for (docs/physics.md sections 3 and 5)."""

import numpy as np
import pytest

from micro.contact import groups, luding
from micro.contact.normal import NORMAL_LAWS, normal_law
from micro.contact.parameters import (ContactModel, FrictionParameters, HookeParameters,
                                      LudingParameters, RollingParameters)
from micro.contact.path import normal_force_path
from micro.contact.presets import table1_preset
from micro.contact.slots import Slots
from micro.dem.kernels import step_kernel
from micro.dem.scene import Effects, kernel_contact_model
from micro.validation import ParameterError

K = 1e8      # N/m
F0 = 5e-9    # N


def test_hooke_parameters_name_the_bad_value():
    for kwargs, name in ((dict(k=0.0), "k"), (dict(k=K, f0=-1e-9), "f0"),
                         (dict(k=K, restitution=0.0), "restitution")):
        with pytest.raises(ParameterError, match=name):
            HookeParameters(**kwargs)


def test_unknown_normal_law_is_named_with_the_allowed_ones():
    with pytest.raises(ParameterError, match="hertz.*hooke.*luding"):
        normal_law("hertz")
    with pytest.raises(ParameterError, match="LudingParameters, HookeParameters"):
        ContactModel(normal="not a law")
    assert set(NORMAL_LAWS) == {"luding", "hooke"}


def test_hooke_force_path_is_linear_with_constant_adhesion():
    # closed form: f_n = k delta - f0 in contact, on loading, unloading and reloading alike;
    # no history (delta_max stays 0), every contact on the loading branch; 0 when separated
    overlaps = np.concatenate([np.linspace(0, 3e-10, 40), np.linspace(3e-10, 1e-10, 30),
                               np.linspace(1e-10, 4e-10, 30), [-1e-12, 2e-10]])
    path = normal_force_path(HookeParameters(k=K, f0=F0), overlaps, full_state=True)
    contact = overlaps > 0
    np.testing.assert_allclose(path.force[contact], K * overlaps[contact] - F0, rtol=1e-15,
                               atol=0)
    assert np.all(path.force[~contact] == 0.0)
    assert np.all(path.delta_max == 0.0)
    assert np.all(path.branch[contact] == luding.BRANCH_LOADING)


def test_hooke_path_equals_luding_with_k2_equal_k1_and_no_kc():
    # two laws, two code paths, one physics: Luding's law with k2 = k1, kc = 0 is Hooke + f0
    overlaps = np.abs(np.sin(np.linspace(0, 9, 200))) * 3e-10
    hooke = normal_force_path(HookeParameters(k=K, f0=F0), overlaps)
    same = normal_force_path(LudingParameters(k1=K, k2=K, kc=0.0, f0=F0), overlaps)
    np.testing.assert_array_equal(hooke, same)


def test_hooke_pull_off_is_f0_at_every_preload():
    law = HookeParameters(k=K, f0=F0)
    preloads = np.array([0.0, 1e-9, 1e-7, 1e-5])
    np.testing.assert_array_equal(groups.pull_off(law, preloads), np.full(4, F0))
    np.testing.assert_array_equal(groups.pull_off(law, preloads, constant_k2=True),
                                  np.full(4, F0))
    sigma, d, thickness = 3e3, 3e-6, 3e-6
    assert groups.bond_number(law, sigma, d, thickness) == pytest.approx(
        F0 / (sigma * d * thickness), rel=1e-15)
    with pytest.raises(ParameterError, match="preload"):
        groups.pull_off(law, -1e-9)


def test_hooke_scaling_keeps_the_pull_off():
    scaled = HookeParameters(k=K, f0=F0, restitution=0.5).scaled(10.0)
    assert (scaled.k, scaled.f0, scaled.stiffness_scale, scaled.restitution) == (
        10 * K, F0, 10.0, 0.5)
    assert scaled.stiffest == scaled.k1 == scaled.elastic_stiffness == 10 * K


def test_luding_coulomb_force_survives_tension():
    # on the adhesive branch f_hys = -kc delta < 0, but the Coulomb limits act on
    # f_hys + kc delta = 0 there, and on k2 (delta - delta_0) + kc delta >= 0 just above it
    k1, k2, kc = 1e8, 2e8, 8e8
    delta = 1e-10
    f_hys, _, branch, k_branch, f_coulomb = luding.kernel_normal.py_func(
        delta, 1e-9, k1, k2, kc, 0.0, 1.5e-6, True)
    assert branch == luding.BRANCH_ADHESIVE and f_hys == pytest.approx(-kc * delta)
    assert f_coulomb == pytest.approx(f_hys + kc * delta, abs=1e-20)
    assert k_branch == k2


def test_slots_of_the_table1_preset_and_of_switched_off_effects():
    model = table1_preset("cohesive_kc8e8")
    slots = Slots.of(kernel_contact_model(model, Effects()), plasticity=True)
    assert slots.names == {"normal": "luding", "damping": "viscoelastic",
                           "adhesion": "constant", "tangential": "coulomb", "rolling": "none"}
    assert slots.history and slots.key == "luding(history)+viscoelastic+constant+coulomb"
    off = Effects.all_off()
    slots = Slots.of(kernel_contact_model(model, off), plasticity=off.plasticity)
    assert slots.key == "luding" and not slots.history
    hooke = ContactModel(HookeParameters(k=K, f0=F0),
                         FrictionParameters(mu_s=0.5, k_t=2 / 7 * K),
                         RollingParameters(mu_r=0.1, k_r=0.2 * K))
    slots = Slots.of(kernel_contact_model(hooke, Effects(rolling=True)), plasticity=True)
    assert slots.key == "hooke+constant+coulomb+spring" and not slots.history
    assert hooke.key == "hooke+coulomb+rolling"


def test_each_composition_has_its_own_kernel():
    a = Slots.of(table1_preset("hooke"))
    b = Slots.of(ContactModel(HookeParameters(k=K, f0=F0)))
    assert a != b
    assert step_kernel(a) is step_kernel(a)            # one kernel per composition, cached
    assert step_kernel(a) is not step_kernel(b)
    assert step_kernel(a) is not step_kernel(a, parallel=True)


def test_a_dimension_without_an_engine_room_is_named():
    # 2D discs have a room (micro/dem/d2); 3D has none yet, and says so in one line
    with pytest.raises(ParameterError, match=r"dimension = 3 .*one of \[2\].*d3"):
        step_kernel(Slots.of(table1_preset("hooke")), dimension=3)
