"""micro.scenes.jenike_shear and micro.scenes.jenike.drive: the split-plane record, the motion
window and the containment check, on a small fresh cell sheared a fraction of a diameter."""

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.scenes.jenike import drive, jenike_measurements
from micro.scenes.jenike_preparation import MIN_PARTICLES, consolidation_cell
from micro.scenes.jenike_shear import (RECORD_COLUMNS, MotionWindow, escaped, shear_with_window,
                                       split_plane_record)
from micro.validation import ParameterError

SIGMA = 3e3                       # Pa


@pytest.fixture(scope="module")
def cell():
    return consolidation_cell(MIN_PARTICLES, model=table1_preset("hooke"), sigma=SIGMA, seed=4,
                              inertial=1e-2)


def _chunk(cell, engine, per_diameter=50):
    g = cell.geometry
    return max(1, int(g.diameter / (g.drive_velocity * engine.scene.dt) / per_diameter))


def test_drive_yields_a_reading_per_chunk_until_the_travel(cell):
    g = cell.geometry
    engine = Engine(cell.scene)
    chunk = _chunk(cell, engine, 20)
    travel = 0.1 * g.diameter
    readings = []
    for reading in drive(engine, g, travel, chunk):
        # the engine stands at the reading when it is yielded
        assert reading == jenike_measurements(engine, g)
        readings.append(reading)
    u = np.array([r.shear_displacement for r in readings])
    assert engine.state.step == chunk * len(readings)
    assert u[-1] >= travel > u[-2] and np.all(np.diff(u) > 0)
    assert np.all(engine.state.wall_velocity[list(g.upper_ring), 0] == g.drive_velocity)


def test_split_plane_record_reads_the_walls_above_the_plane(cell):
    g = cell.geometry
    engine = Engine(cell.scene)
    travel = 0.1 * g.diameter
    record = split_plane_record(engine, g, travel, samples_per_diameter=100)
    assert tuple(record) == RECORD_COLUMNS
    n = record["step"].size
    assert all(values.shape == (n,) for values in record.values())
    # about samples_per_diameter readings per d of travel (chunk rounding adds a few)
    assert 10 <= n <= 12
    assert engine.state.step == record["step"][-1] and record["step"][0] == _chunk(
        cell, engine, 100)
    assert record["time"][-1] == pytest.approx(engine.state.time)
    u = record["shear_displacement"]
    assert u[-1] >= travel > u[-2]
    # the last row against the state: tau_split = -sum F_x / (W L_z) and sigma_split =
    # sum F_y / (W L_z) over the upper side walls, the lid and the lower rim
    force = engine.state.wall_force
    above = list(g.upper_walls) + [g.lid, g.lower_rim]
    assert record["tau_split"][-1] == pytest.approx(-force[above, 0].sum() / g.area, rel=1e-12)
    assert record["sigma_split"][-1] == pytest.approx(force[above, 1].sum() / g.area,
                                                      rel=1e-12)
    assert record["sigma_bottom"][-1] == pytest.approx(-force[g.bottom, 1] / g.area, rel=1e-12)
    last = jenike_measurements(engine, g)
    assert record["tau"][-1] == last.tau and record["lid_height"][-1] == last.lid_height
    with pytest.raises(ParameterError, match="travel"):
        split_plane_record(engine, g, 0.0)


def test_motion_window_averages_the_last_stretch(cell):
    g = cell.geometry
    engine = Engine(cell.scene)
    d = g.diameter
    start_time = engine.state.time
    record, motion = shear_with_window(engine, g, 0.3 * d, 0.2 * d, snapshots=4)
    assert isinstance(motion, MotionWindow)
    s = engine.state
    n = s.count
    assert motion.snapshots.shape == (5, n, 2) and motion.lid_heights.shape == (5,)
    assert np.array_equal(motion.snapshots[-1], s.position)
    assert np.array_equal(motion.positions, motion.snapshots.mean(axis=0))
    # mean velocity Delta x / T over the window, T its duration
    assert motion.velocities == pytest.approx((motion.snapshots[-1] - motion.snapshots[0])
                                              / motion.duration, rel=1e-12)
    assert 0.0 < motion.duration < s.time - start_time
    # each piece ends at its cumulative target: the window overshoots by one reading's chunk
    # (at most d / 50) in all, not one per piece
    assert 0.2 * d <= motion.travel <= (0.2 + 1.0 / 50) * d * (1 + 1e-9)
    end = jenike_measurements(engine, g).shear_displacement
    assert motion.start + motion.travel == pytest.approx(end)
    assert record["shear_displacement"][-1] == end >= 0.3 * d
    assert np.array_equal(motion.radii, s.radius)
    with pytest.raises(ParameterError, match="window"):
        shear_with_window(engine, g, 0.1 * d, 0.2 * d)


def test_escaped_counts_the_discs_outside_both_rings(cell):
    g = cell.geometry
    engine = Engine(cell.scene)
    assert escaped(engine, g) == 0               # the fill lies inside the lower + upper ring
    s = engine.state
    h = jenike_measurements(engine, g).lid_height
    d = g.diameter
    s.position[0] = (-0.5 * d, 0.5 * g.y_gap)          # left of the lower ring
    s.position[1] = (g.width + 0.5 * d, 1.2 * g.y_gap)  # right of the upper ring (u = 0)
    s.position[2] = (0.5 * g.width, h + 0.5 * d)        # above the lid
    s.position[3] = (0.5 * g.width, g.y_gap)            # on the split plane: inside
    assert escaped(engine, g) == 3
