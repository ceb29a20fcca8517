"""Protocol decisions on synthetic shear records with known answers."""

import numpy as np
import pytest

from micro.scenes.protocol import peak, steady_state
from micro.validation import ParameterError

STRAIN = np.linspace(0.0, 1.0, 2001)


def saturating(strain, tau_ss=1000.0, strain_scale=0.1):
    return tau_ss * (1 - np.exp(-strain / strain_scale))


def test_steady_state_of_an_exponential_approach():
    """tau = tau_ss (1 - exp(-g/g0)): over a window W ending at g the relative drift is about
    W/g0 exp(-g/g0) (slope x W / mean); with W = 0.1, g0 = 0.1 and tolerance 2 % that falls
    below 2 % near g = 0.1 ln(100 x ... ) ~ 0.38, and the half-difference criterion is of the
    same size. The detected strain must lie where both measures first drop below 2 %."""
    tau = saturating(STRAIN)
    state = steady_state(STRAIN, tau, window=0.1, tolerance=0.02)
    assert state.reached
    assert state.drift <= 0.02 and state.half_difference <= 0.02
    assert 0.3 < state.strain < 0.5
    assert state.tau == pytest.approx(1000.0, rel=0.03)
    # one sample earlier the criterion does not hold yet
    earlier = STRAIN <= state.strain - STRAIN[1] / 2
    assert not steady_state(STRAIN[earlier], tau[earlier], window=0.1, tolerance=0.02).reached


def test_steady_state_tolerates_noise_but_not_a_trend():
    rng = np.random.default_rng(0)
    noisy = 1000.0 + 5.0 * rng.standard_normal(STRAIN.size)  # 0.5 % noise
    assert steady_state(STRAIN, noisy, window=0.2).reached
    rising = 1000.0 * (1 + 0.5 * STRAIN)  # 10 % drift over a window of 0.2
    assert not steady_state(STRAIN, rising, window=0.2).reached


def test_peak_of_a_dense_packing():
    # rise to a peak of 1500 Pa at strain 0.1, then soften to 1000 Pa
    tau = 1000.0 + 500.0 * np.exp(-((STRAIN - 0.1) / 0.05) ** 2) * (STRAIN > 0.02) \
        + saturating(STRAIN, 1000.0, 0.02) - 1000.0
    failure = peak(STRAIN, tau, smoothing=0.01, drop=0.03)
    assert failure.kind == "peak"
    assert failure.strain == pytest.approx(0.1, abs=0.01)  # the trailing mean lags by <= 0.005
    assert failure.tau == pytest.approx(tau.max(), rel=0.01)


def test_loose_packing_without_peak_reports_the_plateau():
    tau = saturating(STRAIN, 800.0, 0.3)
    failure = peak(STRAIN, tau, smoothing=0.05)
    assert failure.kind == "plateau"
    assert failure.tau == pytest.approx(tau[STRAIN >= 0.95].mean(), rel=1e-12, abs=0)


@pytest.mark.parametrize("strain, tau, name", [
    ([0.0, 0.1, 0.2], [1.0, 2.0, 3.0], "strain"),
    ([0.0, 0.2, 0.1, 0.3], [1.0, 2.0, 3.0, 4.0], "strain"),
    ([0.0, 0.1, 0.2, 0.3], [1.0, 2.0, 3.0], "tau"),
    ([0.0, 0.1, 0.2, 0.3], [1.0, np.nan, 3.0, 4.0], "tau[1]"),
])
def test_bad_records_are_rejected(strain, tau, name):
    with pytest.raises(ParameterError) as info:
        steady_state(strain, tau)
    assert info.value.name == name
