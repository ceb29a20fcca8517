"""The Lees-Edwards height servo inside the kernel: the same arithmetic as the Python loop it
replaced, every control step, serial and parallel, and a resume that is bit-identical."""

import dataclasses

import numpy as np
import pytest

from micro.dem.engine import Engine
from micro.dem.layout import BoxEntry, Scalar
from micro.dem.scene import LeesEdwards
from test_lees_edwards_stress import stress_controlled_cell


def python_controlled(scene, steps, threads=1):
    """The height control as the engine ran it in Python before it moved into the kernel, kept
    here as the reference: advance to each multiple of the control interval (observing that
    step), then strain the cell affinely by d(eps_yy) = (sigma_yy - sigma*) / M g, capped at
    0.01 d / L_y, with M = max(Z, 1) phi k2 / (pi L_z) and g = k dt / (tau_c t_c)."""
    le = scene.lees_edwards
    engine = Engine(scene.replace(lees_edwards=LeesEdwards(le.shear_rate)), threads=threads)
    s = engine.state
    while s.step < steps:
        boundary = s.step + le.control_interval - s.step % le.control_interval
        engine.advance(min(boundary, steps) - s.step, observe=True)
        if s.step != boundary:
            break
        sigma_yy = float(engine.stress()[1, 1])
        area = s.box[BoxEntry.L_X] * s.box[BoxEntry.L_Y]
        phi = float(np.pi * np.sum(s.radius**2)) / area
        stiffness = max(scene.contact.normal.k2, scene.contact.normal.k1)
        thickness = scene.particles.thickness
        modulus = max(engine.coordination(), 1.0) * phi * stiffness / (np.pi * thickness)
        gain = le.control_interval * scene.dt / (le.relaxation_contacts * scene.collision_time)
        strain = (sigma_yy - le.normal_stress) / modulus * gain
        cap = 0.01 * scene.particles.mean_diameter / s.box[BoxEntry.L_Y]
        strain = float(np.clip(strain, -cap, cap))
        lower = s.box[BoxEntry.LO_Y]
        moved = lower + (s.position[:, 1] - lower) * (1.0 + strain)
        s.displacement[:, 1] += moved - s.position[:, 1]
        s.position[:, 1] = moved
        s.box[BoxEntry.L_Y] *= 1.0 + strain
        s.box[BoxEntry.LE_VELOCITY] = le.shear_rate * s.box[BoxEntry.L_Y]
    return engine


@pytest.mark.parametrize("threads", [1, 2])
def test_kernel_height_control_equals_the_python_loop(threads):
    # proportional control (integral gain 0) does the Python loop's arithmetic in the same
    # order: the trajectories agree bit for bit over 2,003 steps (400 controls, several
    # neighbour rebuilds, and a run that ends between two controls)
    base = stress_controlled_cell(n=60, seed=23)
    scene = base.replace(lees_edwards=dataclasses.replace(base.lees_edwards, integral_gain=0.0))
    kernel = Engine(scene, threads=threads)
    kernel.advance(2003)
    reference = python_controlled(scene, 2003, threads=threads)
    assert kernel.state.rebuilds > 1
    assert kernel.state.box_length[1] != scene.box.length[1]     # the height moved
    np.testing.assert_array_equal(kernel.state.position, reference.state.position)
    np.testing.assert_array_equal(kernel.state.velocity, reference.state.velocity)
    np.testing.assert_array_equal(kernel.state.box, reference.state.box)


def test_integral_control_resumes_bit_identically(tmp_path):
    # the integral term is state (scalars[HEIGHT_INTEGRAL]), written in every checkpoint
    base = stress_controlled_cell(n=40, seed=22)
    scene = base.replace(lees_edwards=dataclasses.replace(base.lees_edwards, integral_gain=None))
    straight = Engine(scene)
    straight.run(330, sample_every=30)
    assert straight.state.scalars[Scalar.HEIGHT_INTEGRAL] != 0.0
    first = Engine(scene)
    path = tmp_path / "run.h5"
    first.run(150, path=path, sample_every=30, checkpoint_every=150)
    resumed, series = Engine.resume(path)
    resumed.run(180, path=path, sample_every=30, series=series)
    np.testing.assert_array_equal(resumed.state.position, straight.state.position)
    np.testing.assert_array_equal(resumed.state.scalars, straight.state.scalars)


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["hooke", "cohesive_kc8e8"])
@pytest.mark.parametrize("fraction", [1.0, 0.1])
def test_integral_control_holds_the_target_in_steady_shear(preset, fraction):
    """200 discs presheared at 3 kPa (strain 0.4, I = 1e-2), then sheared at fraction * 3 kPa:
    the mean sigma_yy over strain 0.1-0.3 is within 1 % of the target. Measured with the
    default g_i = g/4 (kc = 8e8, 300 Pa, seed 1): 1.0004 +- 0.0014 (block standard error; sample
    sd 0.02), against 1.07 +- 0.04 (sd 0.2) with proportional control only (the default)."""
    from micro.contact.presets import table1_preset
    from micro.scenes.periodic_shear import ShearCell, periodic_shear_cell
    plain = periodic_shear_cell(table1_preset(preset), sigma=3e3, particles=200, seed=1,
                                inertial=1e-2)
    le = dataclasses.replace(plain.scene.lees_edwards, integral_gain=None)   # g_i = g / 4
    cell = ShearCell.from_scene(plain.scene.replace(lees_edwards=le), plain.scaling)
    engine = cell.engine()
    cell.shear(engine, 0.4, 40)
    target = 3e3 * fraction
    low = cell.with_normal_stress(engine, target)
    record = cell.shear(low, 0.3, 150)
    sigma = np.asarray(record.sigma)[50:] / target
    assert np.isfinite(sigma).all()
    assert sigma.mean() == pytest.approx(1.0, abs=0.01), sigma.mean()
