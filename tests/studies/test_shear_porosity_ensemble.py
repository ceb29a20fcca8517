"""studies.shear_porosity.ensemble: the per-seed window measures, the Student-t interval over
the seeds and the behaviour rules, on synthetic inputs with known answers."""

import math

import numpy as np
import pytest
from scipy import stats

from studies.shear_porosity.ensemble import (PEAK_RESOLVED, PEAK_WINDOW, behaviour,
                                             mean_interval, seed_measures, state_entry)


def _run(seed, peak, residual, strain_end, porosity=0.17, travel=4.0, diameter=1.0):
    """A run of ``travel`` d (discs of ``diameter`` m) whose tau is ``peak`` inside the peak
    window and ``residual`` elsewhere, and whose eps_v ramps linearly to 4/3 ``strain_end``
    (its mean over the last quarter is then 7/6 ``strain_end``)."""
    u = np.linspace(0.0, travel, int(100 * travel) + 1) * diameter
    tau = np.where((u >= PEAK_WINDOW[0] * diameter) & (u <= PEAK_WINDOW[1] * diameter), peak,
                   residual)
    record = {"displacement": u, "tau": tau,
              "volumetric_strain": strain_end * u / (0.75 * travel * diameter)}
    return {"_record": record, "seed": seed, "particles": 600, "diameter": diameter,
            "consolidated": {"interior_porosity": porosity, "cell_porosity": porosity + 0.015},
            "sigma_lid_mean": 3030.0, "sigma_lid_mean_over_target": 1.01,
            "split_sigma_slab": 3010.0, "split_sigma_walls": 3000.0}


def test_seed_measures_read_the_fixed_windows():
    m = seed_measures(_run(1, 1500.0, 1000.0, 0.03))
    assert m["tau_peak"] == 1500.0 and m["tau_residual"] == 1000.0
    assert m["peak_ratio"] == 1.5
    # mean of u / 3 over u in [3, 4]: 7/6
    assert m["volumetric_strain"] == pytest.approx(0.03 * 7.0 / 6.0, rel=1e-3)
    assert m["lid_stress_error"] == pytest.approx(0.01)


def test_peak_window_is_in_diameters():
    """The peak window is fixed in u / d, so a 15 d travel of 2.5 um discs reads the same
    early peak as a 4 d one (a window in fractions of the travel would read 1.9-5.6 d there)."""
    m = seed_measures(_run(1, 1500.0, 1000.0, 0.03, travel=15.0, diameter=2.5e-6))
    assert m["tau_peak"] == 1500.0 and m["tau_residual"] == 1000.0
    assert m["volumetric_strain"] == pytest.approx(0.03 * 7.0 / 6.0, rel=1e-3)


def test_mean_interval_is_the_student_t_interval():
    mean, (low, high) = mean_interval([1.0, 2.0, 3.0])
    half = stats.t.ppf(0.975, 2) * 1.0 / math.sqrt(3.0)
    assert mean == 2.0 and low == pytest.approx(2.0 - half) and high == pytest.approx(2.0 + half)
    one, interval = mean_interval([5.0])
    assert one == 5.0 and all(math.isnan(v) for v in interval)


@pytest.mark.parametrize("ratio, ratio_ci, strain, strain_ci, name", [
    (1.3, (1.1, 1.5), 0.05, (0.02, 0.08), "peak then softening with dilatancy"),
    (1.05, (1.01, 1.09), 0.05, (0.02, 0.08), "no resolved peak with dilatancy"),  # < 10 %
    (1.2, (0.9, 1.5), 0.002, (-0.01, 0.014), "no resolved peak at constant volume"),
    (0.8, (0.7, 0.9), -0.03, (-0.05, -0.01), "hardening with compaction"),
    (1.0, (0.9, 1.1), 0.015, (-0.01, 0.04), "no resolved peak volume unresolved"),
])
def test_behaviour_rules(ratio, ratio_ci, strain, strain_ci, name):
    assert behaviour(ratio, ratio_ci, strain, strain_ci, seeds=3) == name
    assert behaviour(ratio, ratio_ci, strain, strain_ci, seeds=1) == "unresolved (one seed)"


def test_state_entry_pools_the_seeds():
    """Three seeds peaking 1.4-1.6 x their residual and dilating: a resolved peak with
    dilatancy; psi = eps_int - eps_cs; the per-seed measures kept."""

    class Critical:
        reached, porosity, interval = True, 0.30, (0.29, 0.31)

    runs = [_run(s, 1000.0 * r, 1000.0, 0.03 + 0.01 * s, porosity=0.16 + 0.001 * s)
            for s, r in zip((1, 2, 3), (1.4, 1.5, 1.6))]
    entry = state_entry(runs, 0.16, 3e3, Critical())
    assert entry["peak_ratio"] == pytest.approx(1.5)
    half = stats.t.ppf(0.975, 2) * 0.1 / math.sqrt(3.0)      # sd of 1.4, 1.5, 1.6 is 0.1
    np.testing.assert_allclose(entry["peak_ratio_ci"], [1.5 - half, 1.5 + half], rtol=1e-9)
    assert entry["peak_ratio_ci"][0] > 1.0 and entry["peak_ratio"] >= 1.0 + PEAK_RESOLVED
    assert entry["behaviour"] == "peak then softening with dilatancy"
    assert entry["psi"] == pytest.approx(0.162 - 0.30)
    assert entry["eps_cs_ci"] == [0.29, 0.31]
    assert entry["seeds"] == [1, 2, 3] and len(entry["per_seed"]) == 3
    assert entry["lid_stress_target"] == 3e3
