"""micro.contact.groups: closed-form values of every derived quantity, and that every call
site (scene, state, engine's t_c, Jenike cell, scaling, bench, studies) uses it."""

import dataclasses
import math

import numpy as np
import pytest

from micro.contact import LudingParameters, groups, table1_preset, timestep
from micro.contact.presets import with_friction
from micro.dem.scene import Box, Effects, Particles, Scene, Servo, Wall, kernel_contact_model
from micro.validation import ParameterError

EPS = np.finfo(float).eps
#: k1 = 1, k2 = 2, kc = 2, f0 = 1 (SI): kappa = kc (k2 - k1) / (k1 (k2 + kc)) = 2 / 4 = 0.5
LAW = LudingParameters(k1=1.0, k2=2.0, kc=2.0, f0=1.0)


# ---- closed forms ----------------------------------------------------------------------------
def test_collision_time():
    # pi sqrt(2 / 8) = pi / 2
    assert groups.collision_time(2.0, 8.0) == pytest.approx(math.pi / 2, rel=EPS)
    assert groups.collision_time(1.0, math.pi**2) == pytest.approx(1.0, rel=2 * EPS)
    assert timestep.collision_time(1e-13, 8e8) == groups.collision_time(1e-13, 8e8)
    for bad in ((0.0, 1.0), (1.0, -1.0)):
        with pytest.raises(ParameterError):
            groups.collision_time(*bad)


def test_stiffness_number():
    assert groups.stiffness_number(9.0, 3.0, 1.0) == 3.0          # 9 / (3 * 1)
    # Table 1: 1e8 / (3e3 * 3e-6) = 1.11e10
    assert groups.stiffness_number(1e8, 3e3, 3e-6) == pytest.approx(1e8 / 9e-3, rel=EPS)
    with pytest.raises(ParameterError):
        groups.stiffness_number(1e8, 0.0, 3e-6)


def test_inertial_number_and_its_inverse():
    # I = 2 * 3 * sqrt(4 / 1) = 12, and back
    assert groups.inertial_number(2.0, 3.0, 4.0, 1.0) == 12.0
    assert groups.shear_rate_for(12.0, 3.0, 4.0, 1.0) == 2.0
    assert groups.inertial_number(0.0, 3.0, 4.0, 1.0) == 0.0      # at rest
    # the TiO2 numbers: gamma_dot = 1e-3 / (3e-6 sqrt(4000 / 3000)) = 288.7 1/s
    rate = groups.shear_rate_for(1e-3, 3e-6, 4000.0, 3e3)
    assert rate == pytest.approx(1e-3 / (3e-6 * math.sqrt(4000 / 3e3)), rel=EPS)
    assert groups.inertial_number(rate, 3e-6, 4000.0, 3e3) == 1e-3
    # round trip to rounding (two operations each way: at most 2 ulp)
    for inertial in np.geomspace(1e-6, 0.5, 25):
        for d, rho, sigma in ((3e-6, 4000.0, 3e3), (2.5e-6, 2500.0, 300.0)):
            back = groups.inertial_number(groups.shear_rate_for(inertial, d, rho, sigma), d,
                                          rho, sigma)
            assert back == pytest.approx(inertial, rel=2 * EPS, abs=0)
    with pytest.raises(ParameterError):
        groups.inertial_number(-1.0, 3e-6, 4000.0, 3e3)
    with pytest.raises(ParameterError):
        groups.shear_rate_for(0.0, 3e-6, 4000.0, 3e3)


def test_the_two_contact_forces():
    assert groups.typical_contact_force(2.0, 3.0, 5.0) == 30.0     # sigma d L_z
    assert groups.typical_contact_force(0.0, 3.0, 5.0) == 0.0      # no stress, no force
    assert groups.typical_contact_force(3e3, 3e-6, 3e-6) == pytest.approx(2.7e-8, rel=EPS)
    # pi sigma d L_z / (phi Z) = pi 30 / (0.5 * 4) = 15 pi
    assert groups.mean_contact_force(2.0, 3.0, 5.0, 0.5, 4.0) == pytest.approx(15 * math.pi,
                                                                                rel=EPS)
    # the nominal packings, stated once
    assert (groups.NOMINAL_AREA_FRACTION, groups.NOMINAL_COORDINATION) == (0.82, 4.0)
    assert (groups.PRESHEARED_AREA_FRACTION, groups.PRESHEARED_COORDINATION) == (0.77, 3.25)
    assert groups.mean_contact_force(3e3, 3e-6, 3e-6) == pytest.approx(
        math.pi * 2.7e-8 / (0.82 * 4), rel=2 * EPS)
    for bad in (dict(area_fraction=0.0), dict(area_fraction=1.2), dict(coordination=0.0)):
        with pytest.raises(ParameterError):
            groups.mean_contact_force(3e3, 3e-6, 3e-6, **bad)
    with pytest.raises(ParameterError):
        groups.typical_contact_force(-1.0, 3e-6, 3e-6)


def test_pull_off():
    # delta_max = (F + f0) / k1 = 3, delta_min = (k2 - k1) / (k2 + kc) 3 = 0.75,
    # |f_min| = kc delta_min + f0 = 2.5 = (1 + kappa) f0 + kappa F = 1.5 + 1
    assert LAW.kappa == 0.5
    assert groups.pull_off(LAW, 2.0) == pytest.approx(2.5, rel=EPS)
    assert groups.pull_off(LAW, 2.0, constant_k2=True) == 2.5
    np.testing.assert_allclose(groups.pull_off(LAW, [0.0, 2.0]), [1.5, 2.5], rtol=EPS)
    np.testing.assert_array_equal(groups.pull_off(LAW, [0.0, 2.0], constant_k2=True),
                                  [1.5, 2.5])
    # phi_f = 0.5, a12 = 2: delta* = k2 / (k2 - k1) phi_f a12 = 2; at F = 10 (delta_max = 11)
    # saturated: f0 + kc k2 phi_f a12 / (k2 + kc) = 1 + 2 * 2 * 0.5 * 2 / 4 = 2; the constant-k2
    # line ignores phi_f: 1.5 + 0.5 * 10 = 6.5
    plastic = dataclasses.replace(LAW, phi_f=0.5)
    assert groups.pull_off(plastic, 10.0, 2.0) == pytest.approx(2.0, rel=EPS)
    assert groups.pull_off(plastic, 10.0, constant_k2=True) == 6.5
    with pytest.raises(ParameterError):
        groups.pull_off(plastic, 10.0)                # phi_f needs a12
    for constant_k2 in (False, True):
        with pytest.raises(ParameterError):
            groups.pull_off(LAW, -1.0, constant_k2=constant_k2)
    # delegates to the closed form
    from micro.contact import pull_off_force
    preload = np.geomspace(1e-10, 1e-6, 9)
    law = table1_preset("cohesive_kc8e8").normal
    np.testing.assert_array_equal(groups.pull_off(law, preload), pull_off_force(law, preload))


def test_bond_number():
    # F = sigma d L_z = 2 * 1 * 1 = 2: Bo = 2.5 / 2
    assert groups.bond_number(LAW, 2.0, 1.0, 1.0) == pytest.approx(1.25, rel=EPS)
    assert groups.bond_number(LAW, 2.0, 1.0, 1.0, constant_k2=True) == 1.25
    with pytest.raises(ParameterError):
        groups.bond_number(LAW, 0.0, 1.0, 1.0)


# ---- the call sites use it -------------------------------------------------------------------
def _scene(model, effects=Effects(), walls=(), box=None):
    rng = np.random.default_rng(4)
    position = np.column_stack([np.arange(6) * 4e-6 + 2e-6, 3e-6 + rng.uniform(0, 1e-7, 6)])
    particles = Particles(position, rng.uniform(1.2e-6, 1.6e-6, 6))
    box = box or Box((0.0, 0.0), (24e-6, 12e-6), (True, False))
    return Scene(particles, model, box, effects=effects, walls=walls)


def test_scene_audit_uses_the_groups():
    scene = _scene(table1_preset("cohesive_kc8e8"))
    audit = scene.audit(stress=3e3, shear_rate=250.0, warn=False)
    p, n = scene.particles, scene.contact.normal
    d, lz = p.mean_diameter, p.thickness
    assert audit["typical_contact_force"] == groups.typical_contact_force(3e3, d, lz)
    bond = groups.bond_number(n, 3e3, d, lz, constant_k2=True)
    assert audit["bond_number"] == audit["adhesion_ratio"] == bond
    assert audit["stiffness_number"] == groups.stiffness_number(n.k1, 3e3, lz)
    assert audit["inertial_number"] == groups.inertial_number(250.0, d, p.density, 3e3)
    at_rest = scene.audit(stress=0.0, warn=False)
    assert math.isnan(at_rest["bond_number"]) and at_rest["stiffness_number"] == math.inf


def test_scene_collision_time_and_time_step():
    scene = _scene(table1_preset("cohesive_kc8e8"))
    t_c = groups.collision_time(scene.min_effective_mass, scene.kernel_contact.stiffest(2, True))
    assert scene.collision_time == t_c
    assert scene.critical_time_step == t_c / scene.steps_per_contact
    assert scene.dt == scene.critical_time_step


def test_kernel_contact_is_built_once_and_keeps_stiffness_scale():
    model = with_friction(LudingParameters(1e8, 2e8, 4e8, 5e-9, phi_f=0.05, restitution=0.5))
    scaled = model.scaled(1e-3)                   # phi_f = 50 at stiffness_scale 1e-3
    scene = _scene(scaled)
    assert scene.kernel_contact is scene.kernel_contact
    assert scene.kernel_contact.normal == scaled.normal     # all effects on: nothing changes
    assert scene.kernel_contact.normal.stiffness_scale == 1e-3
    assert "_kernel_contact" not in scene.to_dict()
    off = scene.replace(effects=Effects(adhesion=False, plasticity=False, damping=False))
    kernel = off.kernel_contact
    assert (kernel.normal.k2, kernel.normal.kc, kernel.normal.f0, kernel.normal.phi_f) == (
        scaled.normal.k1, 0.0, 0.0, None)
    assert kernel.normal.restitution == kernel.friction.restitution == 1.0
    assert kernel.normal.stiffness_scale == 1e-3
    assert kernel == kernel_contact_model(scaled, off.effects)
    assert off.law_vector().tolist() != scene.law_vector().tolist()


def test_state_servo_uses_the_scene_collision_time():
    from micro.dem.layout import ServoColumn
    from micro.dem.state import State
    scene = _scene(table1_preset("cohesive_kc8e8").scaled(1e-3),
                   walls=(Wall((0.0, 1.0), 1e-6, servo=Servo(3e3)),))
    state = State(scene)
    t_c = scene.collision_time
    d = scene.particles.mean_diameter
    assert state.servo_max_speed[0] == 1e-3 * d / t_c
    assert state.wall_servo[0, ServoColumn.ALPHA] == scene.dt / (10.0 * t_c)   # dt / tau


def test_jenike_lid_speed_uses_the_scene_collision_time():
    from micro.scenes.jenike import jenike_cell
    cell = jenike_cell(120, model=table1_preset("cohesive_kc8e8"), sigma=3e3,
                       area_fraction=0.8, seed=1, lid_speed=0.01)
    scene, geometry = cell.scene, cell.geometry
    lid = scene.walls[geometry.lid]
    assert lid.servo.max_speed == 0.01 * geometry.diameter / scene.collision_time
    assert geometry.scaling.inertial_number == groups.inertial_number(
        geometry.scaling.shear_rate, geometry.diameter, scene.particles.density, 3e3)


def test_scaling_and_bench_use_the_groups():
    from micro import bench
    from micro.dem.packing import random_packing
    from micro.scenes import scaling
    assert scaling.inertial_number is groups.inertial_number
    assert scaling.shear_rate_for is groups.shear_rate_for
    assert scaling.stiffness_number is groups.stiffness_number
    particles, box = random_packing(40, 0.8, seed=0)
    scene = bench.make_scene(particles, box, Effects())
    assert scene.lees_edwards.shear_rate == groups.shear_rate_for(
        1e-3, particles.mean_diameter, particles.density, bench.STRESS)


class _Fit:
    """What studies.afm_fit.bond_number reads of a PullOffFit."""

    a12 = None

    def contact_parameters(self):
        return LudingParameters(k1=1e8, k2=2e8, kc=2e8, f0=5e-9)


def test_studies_use_the_groups():
    from studies import afm_fit
    from studies.calibration import physics as calibration
    from studies.pipeline import uncertainty
    # the pipeline's typical force is the mean force per contact at the nominal packing
    assert uncertainty.typical_contact_force(3e3, 3e-6, 3e-6) == groups.mean_contact_force(
        3e3, 3e-6, 3e-6)
    assert (uncertainty.NOMINAL_AREA_FRACTION, uncertainty.NOMINAL_COORDINATION) == (
        groups.NOMINAL_AREA_FRACTION, groups.NOMINAL_COORDINATION)
    # the calibration's at the presheared packing
    assert calibration.typical_contact_force() == groups.mean_contact_force(
        3e3, 3e-6, 3e-6, groups.PRESHEARED_AREA_FRACTION, groups.PRESHEARED_COORDINATION)
    force = calibration.typical_contact_force()
    law = LudingParameters(k1=calibration.K1, k2=calibration.K2, kc=8e8, f0=6e-8)
    assert calibration.f_min_of(6e-8, 8e8, force) == groups.pull_off(law, force,
                                                                     constant_k2=True)
    # the AFM fit's Bond number is the scene audit's definition
    bond = afm_fit.bond_number(_Fit(), 3e3, 3e-6, 3e-6)
    params = _Fit().contact_parameters()
    assert bond["bond_number"] == groups.bond_number(params, 3e3, 3e-6, 3e-6)
    assert bond["typical_contact_force"] == groups.typical_contact_force(3e3, 3e-6, 3e-6)
    assert bond["f_min"] == -groups.pull_off(params, bond["typical_contact_force"])
    scene = _scene(with_friction(params))
    audit = scene.audit(stress=3e3, warn=False)
    d, lz = scene.particles.mean_diameter, scene.particles.thickness
    assert audit["bond_number"] == pytest.approx(
        afm_fit.bond_number(_Fit(), 3e3, d, lz)["bond_number"], rel=4 * EPS)
