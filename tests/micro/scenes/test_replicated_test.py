"""The replicated shear test runs its whole chain on small periodic cells: a critical state
found on tau and height, snapshots, unloading before the normal stress is reduced, points and a
control from the same steps, flags instead of exceptions. Statistics asserted are ensemble
means with wide tolerances (100-disc cells scatter by about 30 %)."""

import math

import numpy as np
import pytest
from scipy import stats

from micro.contact import table1_preset
from micro.scenes.periodic_shear import periodic_shear_cell
from micro.scenes.replicated_test import replicated_yield_test
from micro.validation import ParameterError

SIGMA = 3e3


def cells(count):
    return [periodic_shear_cell(table1_preset("cohesive_kc8e8"), sigma=SIGMA, particles=100,
                                seed=seed, inertial=1e-2) for seed in range(count)]


def test_the_replicated_test_gives_points_a_control_and_flags():
    # one preparation, two snapshots, a shorter critical-state window than the default (1.0
    # strain, 5 blocks) to keep the test short
    result = replicated_yield_test(cells(1), [1000.0], snapshots=2, workers=2,
                                   critical_window=0.6, min_strain=0.6, min_blocks=3)
    assert all(state.reached and state.height_drift_bound is not None
               for state in result.critical)
    assert result.sigma_pre == pytest.approx(SIGMA, rel=0.05)
    assert result.tau_pre > 0 and result.tau_pre_error > 0
    (point,) = result.points
    control = result.control
    assert control.control and not point.control
    assert point.values.shape == (1, 2) and control.n == 2
    for p in (point, control):
        assert p.sigma == pytest.approx(p.target_sigma, rel=0.1)     # servo over the window
        lo, hi = p.tau_interval
        assert lo < p.tau < hi and p.tau_error > 0
    # unloading: every run reversed the shear, and the ensemble-mean tau at the restart is
    # far below tau_pre (measured 0.3 tau_pre; without unloading it starts at tau_pre)
    assert all(0.0 < strain <= 0.05 for strain in result.unload_strains)
    for grid, curves in result.curves.values():
        assert curves.shape == (2, grid.size)
        assert curves[:, 0].mean() < 0.6 * result.tau_pre
    assert isinstance(result.flags, tuple)
    assert not any("unloaded" in flag for flag in result.flags)
    assert any("one preparation" in flag for flag in result.flags)
    assert len(result.replicates()) == 1 and result.replicates()[0].shape == (1, 2)
    assert math.isfinite(point.tau) and point.tau < 1.5 * result.tau_pre


def test_bad_replicated_test_input_names_the_option():
    cell = cells(1)
    with pytest.raises(ParameterError, match="shear_sigmas"):
        replicated_yield_test(cell, [4e3])
    with pytest.raises(ParameterError, match="failure_window"):
        replicated_yield_test(cell, [1e3], failure_window=(0.1, 0.5))
    with pytest.raises(ParameterError, match="snapshots"):
        replicated_yield_test(cell, [1e3], snapshots=0)
    other = periodic_shear_cell(table1_preset("hooke"), sigma=2e3, particles=100, seed=0)
    with pytest.raises(ParameterError, match="cells"):
        replicated_yield_test(cell + [other], [1e3])


def test_the_control_point_returns_tau_pre_at_the_quick_scale():
    """The physical control: at sigma_sh = sigma_pre the same steps and statistic as the shear
    points must return tau_pre. Paired by packing (the packing's own strength cancels): the
    mean over 4 packings (Hooke + f0, 100 discs, 2 snapshots each) of control - tau_pre lies
    within the 99 % t interval of that mean (3 degrees of freedom). Measured on the packing
    sets 0-3, 4-7, ..., 16-19: mean differences +0.12, +0.01, +0.05, -0.05, +0.08 tau_pre,
    each inside its interval."""
    result = replicated_yield_test(
        [periodic_shear_cell(table1_preset("hooke"), sigma=SIGMA, particles=100, seed=seed,
                             inertial=1e-2) for seed in range(4)], [1500.0], snapshots=2,
        workers=2)
    difference = result.control.values.mean(axis=1) - np.array(result.tau_pre_values)
    half = stats.t.ppf(0.995, 3) * difference.std(ddof=1) / 2.0
    assert abs(difference.mean()) <= half, (difference, half)
    # the result's own 95 % interval of tau_pre and of the control are consistent with that
    assert result.tau_pre_interval[0] < result.tau_pre < result.tau_pre_interval[1]
    assert len(result.tau_pre_values) == 4


def test_references_read_tau_pre_by_the_points_statistic():
    """With references (the preshear continued from every snapshot) tau_pre is their window
    mean, the steady record's mean is kept as tau_pre_record, and the paired excess of the
    control over them is that of the per-snapshot differences. Synthetic curves: the steady
    record at 1000 Pa, the continuations at 1100 + 10 k Pa (preparation p, snapshot k: 0-3),
    the control 50 Pa above its own continuation, the point at 600 Pa; exact values, no
    noise, so every number is a closed form."""
    from micro.scenes.protocol import CriticalState
    from micro.scenes.replicated_test import ShearCurve, SteadyPreshear, assemble
    strain = np.linspace(0.0, 0.3, 61)
    state = CriticalState(reached=True, reason="", strain=2.0, tau=1000.0, tau_error=1.0,
                          tau_drift=0.0, tau_drift_bound=0.1, height_drift=0.0,
                          height_drift_bound=0.1, blocks=5)
    steady = np.linspace(2.0, 3.0, 60)
    wiggle = np.where(np.arange(60) % 2, 1.0, -1.0)      # mean exactly 0
    preshears = [SteadyPreshear(state, ({}, {}, {}, {}), steady, 1000.0 + 20 * p + wiggle,
                                np.full(60, 3000.0)) for p in range(2)]

    def curve(tau, reversed_strain=0.02):
        return ShearCurve(strain, np.full(61, float(tau)), np.full(61, 3000.0),
                          reversed_strain=reversed_strain)

    reference = [1100.0 + 10.0 * k + 30.0 * p for p in range(2) for k in range(4)]
    points = [curve(600.0)] * 8
    controls = [curve(value + 50.0) for value in reference]
    references = [curve(value, 0.0) for value in reference]
    with_references = assemble(preshears, [points, controls], [1500.0, 3000.0],
                               failure_window=(0.15, 0.3), references=references)
    assert with_references.tau_pre_statistic == "continuation"
    assert with_references.tau_pre == pytest.approx(np.mean(reference))
    assert with_references.tau_pre_record == pytest.approx(1010.0)
    assert with_references.tau_pre_values == pytest.approx((1115.0, 1145.0))
    mean, low, high = with_references.control_excess
    assert mean == pytest.approx(50.0) and low == pytest.approx(50.0)
    assert high == pytest.approx(50.0)
    # the unpaired check cannot see 50 Pa (t with one degree of freedom over two
    # preparations 30 Pa apart), the paired one does
    assert not any("control point misses" in flag for flag in with_references.flags)
    assert any("paired references: excess +50" in flag for flag in with_references.flags)
    # without references: the record's mean, no excess, and the same points
    plain = assemble(preshears, [points, controls], [1500.0, 3000.0],
                     failure_window=(0.15, 0.3))
    assert plain.tau_pre_statistic == "record" and plain.control_excess is None
    assert plain.tau_pre == pytest.approx(1010.0) == plain.tau_pre_record
    assert plain.points[0].tau == with_references.points[0].tau == pytest.approx(600.0)
    with pytest.raises(ParameterError, match="curves"):
        assemble(preshears, [points, controls], [1500.0, 3000.0], references=references[:4])


def test_a_slower_unload_reverses_less_strain():
    """ShearCell.unload at a tenth of the shear rate: the shear stress falls to 5 % of its
    start with less reverse strain than at the shear rate (the rate part of tau reverses at
    once; measured on eight 2,000-disc kc = 2e8 critical states 0.010 against 0.030, here on
    four 100-disc kc = 8e8 cells sheared to strain 0.5 the mean reverse strain at speed 0.1
    is below that at speed 1); speed 1 is the default; a speed outside (0, 1] is refused."""
    fast, slow = [], []
    for cell in cells(4):
        engine = cell.engine()
        cell.shear(engine, 0.5, 10)
        arrays = engine.state.arrays()
        fast.append(cell.unload(cell.engine(arrays))[1])
        again = cell.unload(cell.engine(arrays), speed=1.0)[1]
        assert again == fast[-1]
        slow.append(cell.unload(cell.engine(arrays), speed=0.1)[1])
    assert all(0.0 < s <= 0.05 for s in fast + slow)
    assert np.mean(slow) < np.mean(fast)
    with pytest.raises(ParameterError, match="speed"):
        cell.unload(cell.engine(arrays), speed=0.0)
