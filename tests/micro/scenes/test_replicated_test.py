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
