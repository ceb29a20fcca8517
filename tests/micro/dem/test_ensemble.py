"""The ensemble engine: replicas advanced together on threads give the numbers of the same
replicas run one by one (bit for bit), resume bit-identically, and a replica that diverges is
reported by index while the others finish."""

import numpy as np
import pytest

from dem_helpers import lid_cell, sheared_packing
from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.ensemble import Ensemble
from micro.validation import ParameterError

STATE = ("position", "velocity", "omega", "delta_max", "spring", "wall_offset", "box")
COHESIVE = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=100.0, f0=1e-9,
                                         restitution=0.5), FrictionParameters(0.5, 30.0))


def scenes():
    """Replicas of different kinds, seeds and targets: two sheared packings, a servo lid."""
    return [sheared_packing(64, seed=3), sheared_packing(64, seed=4, shear_rate=2e3),
            lid_cell(40, model=COHESIVE, stress=10.0)]


def assert_same_state(a: Engine, b: Engine):
    for name in STATE:
        x, y = getattr(a.state, name), getattr(b.state, name)
        if x is None:
            assert y is None
            continue
        np.testing.assert_array_equal(x, y, err_msg=name)
    assert a.state.step == b.state.step and a.state.rebuilds == b.state.rebuilds


def test_an_ensemble_call_equals_the_replicas_run_one_by_one():
    alone = [Engine(scene) for scene in scenes()]
    series_alone = [engine.run(800, sample_every=100) for engine in alone]
    ensemble = Ensemble([Engine(scene) for scene in scenes()], threads=2)
    outcome = ensemble.run(800, sample_every=100)
    assert outcome.diverged == {} and outcome.finished == [0, 1, 2]
    for single, replica, rows_alone, rows in zip(alone, ensemble.engines, series_alone,
                                                 outcome.series):
        assert_same_state(single, replica)
        assert rows == rows_alone          # every sample row, every value, bit for bit
    assert 0.0 <= ensemble.python_fraction < 1.0
    assert all(engine.state.rebuilds > 0 for engine in ensemble.engines)   # rebuilds crossed


def test_an_ensemble_resumes_bit_identically(tmp_path):
    straight = Ensemble([Engine(scene) for scene in scenes()], threads=2)
    straight.run(600, sample_every=50)
    paths = [tmp_path / f"replica{k}.h5" for k in range(3)]
    first = Ensemble([Engine(scene) for scene in scenes()], threads=2)
    first.run(300, paths, sample_every=50, checkpoint_every=100)
    resumed, series = Ensemble.resume(paths, threads=2)
    assert [engine.state.step for engine in resumed.engines] == [300, 300, 300]
    resumed.run(300, paths, sample_every=50, checkpoint_every=100, series=series)
    for a, b in zip(straight.engines, resumed.engines):
        assert_same_state(a, b)
    assert all(len(rows) == 12 for rows in series)


def test_a_diverging_replica_is_reported_by_index_while_the_others_finish(tmp_path):
    good = scenes()
    blowing = sheared_packing(40, shear_rate=1e5, seed=12)
    bad = blowing.replace(dt=30 * blowing.critical_time_step, force_dt=True)
    ensemble = Ensemble([Engine(good[0]), Engine(bad), Engine(good[2])], threads=2)
    paths = [tmp_path / f"r{k}.h5" for k in range(3)]
    outcome = ensemble.run(3000, paths, sample_every=100, checkpoint_every=500)
    assert list(outcome.diverged) == [1] and outcome.finished == [0, 2]
    diagnostic = outcome.diverged[1]
    assert diagnostic["particle"] >= 0 and "diverged" in diagnostic["message"]
    assert diagnostic["worst_contact"] is not None
    for index, scene in ((0, good[0]), (2, good[2])):      # the others: as if run alone
        alone = Engine(scene)
        alone.run(3000, sample_every=100)
        assert_same_state(alone, ensemble.engines[index])
    stopped = ensemble.engines[1].state.step
    again = ensemble.advance(100)            # a later call leaves the diverged replica alone
    assert again == {} and ensemble.engines[1].state.step == stopped
    assert ensemble.engines[0].state.step == 3100


def test_bad_ensemble_input_names_the_option():
    engine = Engine(sheared_packing(64, seed=3))
    with pytest.raises(ParameterError, match="engines"):
        Ensemble([])
    with pytest.raises(ParameterError, match="distinct"):
        Ensemble([engine, engine])
    with pytest.raises(ParameterError, match="threads"):
        Ensemble([engine], threads=0)
    with pytest.raises(ParameterError, match="paths"):
        Ensemble([engine]).run(10, ["a.h5", "b.h5"])
