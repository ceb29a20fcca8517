"""The stress-controlled Lees-Edwards cell: holds sigma_yy in steady shear, resumes exactly."""

import numpy as np

from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import Effects, LeesEdwards, Scene

K1 = 100.0  # N/m
THICKNESS = 3e-6  # m (the packing's mean diameter)
TARGET = K1 / (1e3 * THICKNESS)  # sigma for kappa_s = 1e3: 3.3e4 Pa


def stress_controlled_cell(n=100, seed=21, rate=None):
    particles, box = random_packing(n, 0.84, seed=seed, max_overlap=0.002)
    model = ContactModel(LudingParameters(k1=K1, k2=2 * K1, kc=0.0, restitution=0.5),
                         FrictionParameters(mu_s=0.5, k_t=2 / 7 * K1, restitution=0.5))
    # I = gamma_dot d sqrt(rho / sigma) = 1e-3 (quasi-static)
    rate = rate or 1e-3 / (3e-6 * np.sqrt(4000.0 / TARGET))
    return Scene(particles, model, box, effects=Effects(adhesion=False),
                 lees_edwards=LeesEdwards(rate, normal_stress=TARGET))


def test_servo_holds_the_normal_stress_in_steady_shear():
    scene = stress_controlled_cell()
    engine = Engine(scene)
    steps_per_strain = 1.0 / (scene.lees_edwards.shear_rate * scene.dt)
    series = engine.run(int(0.3 * steps_per_strain), sample_every=2000)
    sigma = np.array([row["stress_yy"] for row in series])
    tau = np.array([row["stress_xy"] for row in series])
    height = np.array([row["box_height"] for row in series])
    steady = slice(len(series) // 3, None)  # strain 0.1-0.3
    # the proportional control lags behind shear dilatancy by a few percent at I = 1e-3 (the
    # rule's docstring); 100 discs fluctuate by ~5 % per sample: the mean over the ~130 samples
    # of strain 0.1-0.3 must hold the target within 5 %, every sample within 50 %
    assert abs(sigma[steady].mean() / TARGET - 1) < 0.05, sigma[steady].mean() / TARGET
    assert np.all(np.abs(sigma[steady] / TARGET - 1) < 0.5)
    assert np.all(np.isfinite(sigma)) and np.all(height > 0)
    # the cell really sheared: a frictional packing carries tau / sigma of order 0.2-0.5
    ratio = -tau[steady].mean() / sigma[steady].mean()
    assert 0.1 < abs(ratio) < 0.8, ratio
    assert height.std() > 0  # the height moved


def test_stress_controlled_run_resumes_bit_identically(tmp_path):
    scene = stress_controlled_cell(n=40, seed=22)
    straight = Engine(scene)
    straight.run(330, sample_every=30)
    first = Engine(scene)
    path = tmp_path / "run.h5"
    first.run(150, path=path, sample_every=30, checkpoint_every=150)
    resumed, series = Engine.resume(path)
    resumed.run(180, path=path, sample_every=30, series=series)
    np.testing.assert_array_equal(resumed.state.position, straight.state.position)
    np.testing.assert_array_equal(resumed.state.box, straight.state.box)


def test_stress_control_parameters_are_validated():
    import pytest
    from micro.validation import ParameterError
    for kwargs, name in [(dict(normal_stress=-1.0), "normal_stress"),
                         (dict(normal_stress=1e3, relaxation_contacts=0.001), "relaxation_contacts"),
                         (dict(normal_stress=1e3, control_interval=0), "control_interval")]:
        with pytest.raises(ParameterError) as info:
            LeesEdwards(1e3, **kwargs)
        assert info.value.name == name
