"""homogenize.linear_fit: least-squares line with Student-t intervals."""

import math

import numpy as np
import pytest
from scipy import stats

from homogenize.linear_fit import line_fit, prediction_half_width

T_975_1 = 12.706204736174698  # t_{0.975, 1}


def test_three_points_by_hand():
    # x = 0, 1, 2; y = 0, 2, 1: xbar = ybar = 1, Sxx = 2, Sxy = 1 -> b = 1/2, a = 1/2;
    # residuals -1/2, 1, -1/2 -> RSS = 3/2, s_res = sqrt(3/2) (1 dof);
    # se_b = s_res / sqrt(Sxx) = sqrt(3/4), se_a = se_b sqrt(sum x^2 / n) = sqrt(5/4)
    fit = line_fit([0.0, 1.0, 2.0], [0.0, 2.0, 1.0])
    assert fit.slope == pytest.approx(0.5) and fit.intercept == pytest.approx(0.5)
    assert fit.residual_std == pytest.approx(math.sqrt(1.5))
    assert fit.slope_stderr == pytest.approx(math.sqrt(0.75))
    assert fit.intercept_stderr == pytest.approx(math.sqrt(1.25))
    assert fit.t == pytest.approx(T_975_1)
    assert fit.slope_interval == pytest.approx((0.5 - T_975_1 * math.sqrt(0.75),
                                                0.5 + T_975_1 * math.sqrt(0.75)))
    assert fit.intercept_interval == pytest.approx((0.5 - T_975_1 * math.sqrt(1.25),
                                                    0.5 + T_975_1 * math.sqrt(1.25)))
    # h = t s_res sqrt(1 + 1/n + (x0 - xbar)^2 / Sxx): x0 = 1 -> t sqrt(2); x0 = 3 -> t sqrt(5)
    low, high = fit.prediction_interval(np.array([1.0, 3.0]))
    assert high - low == pytest.approx(2 * T_975_1 * np.sqrt([2.0, 5.0]))
    assert (low + high) / 2 == pytest.approx([1.0, 2.0])


@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_matches_scipy_linregress(confidence):
    rng = np.random.default_rng(7)
    x = rng.uniform(0.5e3, 5e3, 9)
    y = 300.0 + 0.7 * x + rng.normal(0.0, 40.0, x.size)
    fit, ref = line_fit(x, y, confidence), stats.linregress(x, y)
    t = stats.t.ppf((1 + confidence) / 2, x.size - 2)
    assert fit.slope == ref.slope and fit.intercept == ref.intercept
    assert fit.slope_stderr == ref.stderr and fit.intercept_stderr == ref.intercept_stderr
    assert fit.rvalue == ref.rvalue and fit.t == pytest.approx(t, rel=1e-14)
    assert fit.slope_interval == pytest.approx((ref.slope - t * ref.stderr,
                                                ref.slope + t * ref.stderr), rel=1e-12)
    assert fit.intercept_interval == pytest.approx(
        (ref.intercept - t * ref.intercept_stderr, ref.intercept + t * ref.intercept_stderr),
        rel=1e-12)
    residual = y - ref.intercept - ref.slope * x
    s_res = math.sqrt(residual @ residual / (x.size - 2))
    assert fit.residual_std == pytest.approx(s_res, rel=1e-12)
    # se_b = s_res / sqrt(Sxx) ties the residual std to linregress's standard error
    assert fit.slope_stderr == pytest.approx(s_res / math.sqrt(np.sum((x - x.mean())**2)),
                                             rel=1e-10)
    x0 = 6e3
    half = t * s_res * math.sqrt(1 + 1 / x.size + (x0 - x.mean())**2 / np.sum((x - x.mean())**2))
    assert prediction_half_width(x0, x, s_res, confidence) == pytest.approx(half, rel=1e-12)
    low, high = fit.prediction_interval(x0)
    assert (high - low) / 2 == pytest.approx(half, rel=1e-10)
