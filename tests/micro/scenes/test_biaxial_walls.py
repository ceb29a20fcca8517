"""The biaxial box's walls and readings: smooth side walls, servo targets that follow the box in
the kernel (sigma_3 held without lag and independently of the sampling), wall stresses over the
current wall lengths, and the interior Love-Weber stress against the walls.

Hooke discs (f0 = 0, adhesion off), 200 discs, sigma_3 = 3 kPa, consolidated for 60,000 steps
and compressed by an axial strain of 0.06, readings over strain > 0.02. Measured over seeds 1-3
(before these changes in brackets): sigma_3 mean +0.05 / 0.00 / -0.09 % (+7.5 / +8.3 / +7.8 %),
single readings within -3.8 / +4.2 %; side walls' tangential stress 0 (-0.9 to +1.3 kPa); top
and bottom platen 6884 / 6767, 6622 / 6571, 6559 / 6587 Pa; interior (1 d inset) sigma_1 over the
top wall's 0.97, 1.07, 0.91 and sin(phi) interior 0.36 / 0.39 / 0.34 against the walls' 0.43 /
0.37 / 0.40."""

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.scene import Effects
from micro.scenes.biaxial import BOTTOM, LEFT, RIGHT, TOP, biaxial_box

SIGMA_3 = 3e3


@pytest.fixture(scope="module")
def compressed():
    box = biaxial_box(table1_preset("hooke", f0=0.0), sigma_3=SIGMA_3, particles=200, seed=1,
                      effects=Effects(adhesion=False))
    engine = box.consolidate(box.engine(), 60_000)
    start = engine.state.arrays()
    record = box.shear(engine, 0.06, 100)
    return box, engine, record, start


def test_smooth_side_walls_carry_no_tangential_load(compressed):
    box, engine, record, _ = compressed
    stress = engine.wall_stress()
    assert stress[LEFT, 1] == 0.0 and stress[RIGHT, 1] == 0.0
    assert np.all(engine.state.wall_force[[LEFT, RIGHT], 1] == 0.0)
    # the platens keep the particles' friction: the top one carries a shear stress
    assert engine.wall_record[:, 1:3].any()


def test_sigma_3_is_held_within_one_percent(compressed):
    _, _, record, _ = compressed
    late = record.strain > 0.02
    sigma_3 = record.extras["sigma_3"][late]
    assert sigma_3.mean() == pytest.approx(SIGMA_3, rel=0.01)    # measured +0.05 %
    assert np.all(np.abs(sigma_3 / SIGMA_3 - 1.0) < 0.1)          # measured within 3.8 %


def test_the_run_does_not_depend_on_how_it_is_sampled(compressed):
    # the targets follow the box in the kernel: two samplings of the same compression give the
    # same trajectory bit for bit (the readings only observe)
    box, _, _, start = compressed
    a, b = box.engine(start), box.engine(start)
    box.shear(a, 0.01, 7)
    box.shear(b, 0.01, 10)
    steps = max(a.state.step, b.state.step)
    for engine in (a, b):
        engine.advance(steps - engine.state.step)
    np.testing.assert_array_equal(a.state.position, b.state.position)
    np.testing.assert_array_equal(a.state.wall_offset, b.state.wall_offset)


def test_wall_stresses_use_the_current_wall_lengths(compressed):
    box, engine, _, _ = compressed
    s = engine.state
    lz = box.scene.particles.thickness
    height = -s.wall_offset[TOP] - s.wall_offset[BOTTOM]
    width = -s.wall_offset[RIGHT] - s.wall_offset[LEFT]
    assert height < box.scene.wall_length(LEFT)          # the box was compressed
    stress = engine.wall_stress()
    assert stress[LEFT, 0] == pytest.approx(-s.wall_force[LEFT, 0] / (height * lz), rel=1e-12)
    assert stress[TOP, 0] == pytest.approx(s.wall_force[TOP, 1] / (width * lz), rel=1e-12)


def test_interior_and_wall_stresses_agree(compressed):
    box, engine, record, _ = compressed
    late = record.strain > 0.02
    x = record.extras
    # vertical balance through smooth side walls: the platens carry the same load (means over
    # the run; measured 0.2-1.7 % apart at the last step over seeds 1-3)
    engine_now = engine.wall_stress()
    assert engine_now[BOTTOM, 0] == pytest.approx(engine_now[TOP, 0], rel=0.05)
    # the Love-Weber stress of the whole box, wall contacts included, is the walls' (statics)
    sums = []
    for _ in range(10):
        engine.advance(500, observe=True)
        sums.append((engine.stress()[1, 1], engine.wall_stress()[TOP, 0]))
    whole, top = np.mean(sums, axis=0)
    assert whole == pytest.approx(top, rel=0.01)                   # measured 0.05 %
    # the interior (1 d inset) reads the same stress state within its spatial scatter: the
    # ratio to the top wall was 0.97, 1.07, 0.91 over seeds 1-3 (sd 0.08), sigma_3 +3 to +14 %
    ratio = x["sigma_1_interior"][late].mean() / x["sigma_1"][late].mean()
    assert ratio == pytest.approx(1.0, abs=0.2), ratio
    assert x["sigma_3_interior"][late].mean() == pytest.approx(SIGMA_3, rel=0.25)
