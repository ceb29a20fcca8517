"""The cell protocol (micro.scenes.cell): the three shear cells satisfy it, the yield-test
protocol runs on any of them, and the periodic path gives the same numbers as before the
protocol existed.

Small, fast cells: 32-91 discs at kappa_s = 1e3 and I = 1e-2 (about 1e5 steps per unit strain);
the whole module takes a few seconds after compilation.
"""

import pickle

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.dem.scene import Effects, Scene
from micro.dem.state import State
from micro.scenes.biaxial import BOTTOM, LEFT, TOP, biaxial_box
from micro.scenes.cell import Cell, ShearRecord
from micro.scenes.jenike import jenike_cell
from micro.scenes.periodic_shear import (periodic_shear_cell, shear_record,
                                         with_normal_stress)
from micro.scenes.protocol import peak
from micro.scenes.yield_test import shear_point, yield_test
from micro.validation import ParameterError

SIGMA = 3e3  # Pa
COHESIONLESS = Effects(adhesion=False, plasticity=False, friction=True, rotation=True,
                       damping=True)


def periodic():
    return periodic_shear_cell(table1_preset("hooke", f0=0.0), sigma=SIGMA, particles=32,
                               seed=1, inertial=1e-2, effects=Effects(adhesion=False))


def jenike():
    # 91 discs: the fewest jenike_cell accepts at area fraction 0.74 (rings 3 d high)
    return jenike_cell(91, model=table1_preset("hooke"), sigma=SIGMA, area_fraction=0.74,
                       seed=1, inertial=1e-2, kappa_s=1e3, effects=COHESIONLESS)


def biaxial():
    return biaxial_box(table1_preset("hooke", f0=0.0), sigma_3=SIGMA, particles=32, seed=1,
                       inertial=1e-2, effects=Effects(adhesion=False))


CELLS = {"periodic": periodic, "jenike": jenike, "biaxial": biaxial}


@pytest.mark.parametrize("name", CELLS)
def test_each_cell_satisfies_the_protocol_and_shears_into_a_record(name):
    """Structural check (runtime_checkable Protocol) and a short shear after a consolidation:
    finite samples, strictly increasing strain, compressive sigma, positive height, and a mean
    tau of the drive's sign (the drive shears against the packing: tau > 0 on average; for the
    biaxial box tau = (sigma_1 - sigma_3) / 2 > 0 under axial compression)."""
    cell = CELLS[name]()
    assert isinstance(cell, Cell)
    assert cell.sigma == SIGMA and cell.scaling is not None
    engine = cell.consolidate(cell.engine(), 2_000)
    record = cell.shear(engine, 0.04, 20)
    assert isinstance(record, ShearRecord)
    assert 10 <= len(record) <= 60, len(record)
    for values in (record.strain, record.tau, record.sigma, record.height,
                   *record.extras.values()):
        assert values.shape[0] == len(record) and np.all(np.isfinite(values))
    assert np.all(np.diff(record.strain) > 0)
    assert record.strain[-1] - record.strain[0] == pytest.approx(0.04, rel=0.3)
    assert np.all(record.sigma > 0) and np.all(record.height > 0)
    assert record.tau.mean() > 0, record.tau
    # the same engine shears on along the same strain axis
    more = cell.shear(engine, 0.01, 5)
    assert more.strain[0] > record.strain[-1]
    joined = ShearRecord.concatenate([record, more])
    assert len(joined) == len(record) + len(more) and set(joined.extras) == set(record.extras)


@pytest.mark.parametrize("name", CELLS)
def test_a_cell_with_state_arrays_continues_and_travels_pickled(name):
    """engine(arrays) continues a state bit-identically, and a pickled cell (what a process
    pool sends a worker) is the same cell."""
    cell = CELLS[name]()
    engine = cell.consolidate(cell.engine(), 300)
    again = pickle.loads(pickle.dumps(cell)).engine(engine.state.arrays())
    engine.advance(200)
    again.advance(200)
    np.testing.assert_array_equal(engine.state.position, again.state.position)
    np.testing.assert_array_equal(engine.state.velocity, again.state.velocity)


def test_with_normal_stress_sets_the_target_of_each_cell():
    cell = periodic()
    assert cell.with_normal_stress(cell.engine(), 1e3).scene.lees_edwards.normal_stress == 1e3
    cell = jenike()
    lid = cell.geometry.lid
    low = cell.with_normal_stress(cell.engine(), 1e3)
    assert low.state.servo_target[lid] == pytest.approx(
        1e3 * cell.geometry.width * cell.geometry.thickness, rel=1e-12)
    box = biaxial()
    engine = box.consolidate(box.engine(), 300)
    box.shear(engine, 0.002, 2)                    # releases the top wall's servo
    low = box.with_normal_stress(engine, 1e3)
    assert not low.state.servo_active[TOP]        # the top wall stays strain driven
    height = -low.state.wall_offset[TOP] - low.state.wall_offset[BOTTOM]
    assert low.state.servo_target[LEFT] == pytest.approx(
        1e3 * height * box.scene.particles.thickness, rel=1e-12)


def test_shear_record_checks_its_columns():
    ShearRecord(np.arange(3.0), np.ones(3), np.ones(3), np.ones(3), {"x": np.zeros(3)})
    with pytest.raises(ParameterError, match="tau"):
        ShearRecord(np.arange(3.0), np.ones(2), np.ones(3), np.ones(3))
    with pytest.raises(ParameterError, match="extras"):
        ShearRecord(np.arange(3.0), np.ones(3), np.ones(3), np.ones(3), {"x": np.zeros(2)})
    record = ShearRecord(np.arange(2.0), np.ones(2), np.ones(2), np.ones(2), {"z": np.ones(2)})
    assert list(record.as_dict()) == ["strain", "sigma", "tau", "height", "z"]


def test_the_yield_test_protocol_runs_on_a_jenike_cell():
    """What it shows: the preshear / relax / shear-to-failure sequence needs nothing but the
    protocol. On the walled cell (91 cohesionless discs, I = 1e-2, strain = ring displacement
    over the shear-zone height) the preshear reaches a steady state (loose tolerance 10 % for so
    small a cell), the lid servo relaxes the packing to each sigma_sh with the ring at rest, and
    each point fails at a finite tau > 0 below 1.5 tau_pre with its measured lid stress near the
    target (within 30 %; measured -12 % and +7 % with the smooth ring walls and the PI lid
    servo, -23 % and -19 % proportional only, -14 % and -16 % with the particles' law on the
    walls: single points of a 91-disc cell). The points are the same run serially, on two
    replica threads (``workers=2``), or from a pickled cell and the state arrays (a process
    pool's worker)."""
    cell = jenike()
    options = dict(max_strain=1.5, window=0.2, tolerance=0.1, failure_strain=0.2, samples=60)
    result = yield_test(cell, [1e3, 2e3], **options)
    sigma_pre, tau_pre = result.preshear
    assert sigma_pre > 0 and tau_pre > 0 and result.steady_strain <= 1.5
    assert result.scaling["inertial_number"] == pytest.approx(1e-2)
    for point in result.points:
        assert point.kind in ("peak", "plateau")
        assert 0.0 < point.tau < 1.5 * tau_pre
        assert point.sigma == pytest.approx(point.target_sigma, rel=0.3)
        assert 0.0 <= point.strain <= 0.2
    threaded = yield_test(cell, [1e3, 2e3], workers=2, **options)
    assert threaded.points == result.points
    arrays = result.preshear_checkpoint[1]
    worker = shear_point(pickle.loads(pickle.dumps(cell)), arrays, 1e3, 0.2, 60, 0.03, 0.03)
    assert worker == result.points[0]


# ---- the protocol repeats the old engine-call sequence (same machine, same build) -------
def test_protocol_steps_repeat_the_steps_of_before():
    """Portable bit-identity: the protocol's steps against the engine calls the periodic path
    made before it (chunks of engine.run joined into one shear_record; a shear point continued
    from scene JSON + arrays at rate 0, relaxed, continued at the rate and run)."""
    cell = periodic()
    rate, dt = cell.scene.lees_edwards.shear_rate, cell.scene.dt
    steps = max(int(round(0.01 / (rate * dt))), 10)
    old, series = Engine(cell.scene), []
    for _ in range(3):
        series += old.run(steps, sample_every=max(steps // 10, 1))
    before = shear_record(series, rate)
    engine = cell.engine()
    now = ShearRecord.concatenate([cell.shear(engine, 0.01, 10) for _ in range(3)])
    for key, values in now.as_dict().items():
        np.testing.assert_array_equal(values, before[key], err_msg=key)
    arrays = engine.state.arrays()

    scene = Scene.from_json(cell.scene.to_json())
    start = Engine(scene, state=State.from_arrays(scene, arrays))
    still = with_normal_stress(start, 1e3, shear_rate=0.0)
    still.advance(int(100.0 * scene.steps_per_contact))
    run = with_normal_stress(still, 1e3, shear_rate=rate)
    steps = max(int(round(0.05 / (rate * dt))), 50)
    record = shear_record(run.run(steps, sample_every=max(steps // 50, 1)), rate)
    failure = peak(record["strain"], record["tau"], smoothing=0.03, drop=0.03)
    point = shear_point(cell, arrays, 1e3, 0.05, 50, 0.03, 0.03)
    assert (point.tau, point.strain, point.kind) == (failure.tau, failure.strain, failure.kind)
    window = record["strain"] >= min(failure.strain, record["strain"][-1]) - 0.03
    assert point.sigma == float(record["sigma"][window].mean())


def test_a_still_engine_cannot_shear():
    cell = periodic()
    still = with_normal_stress(cell.engine(), SIGMA, shear_rate=0.0)
    with pytest.raises(ParameterError, match="shearing engine"):
        cell.shear(still, 0.01, 5)
