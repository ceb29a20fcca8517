"""The AFM fit: recovery of known parameters, interval coverage, bad input, curves, the sample."""

import math

import numpy as np
import pytest

from micro.afm import (AdhesionFitError, AFMDataError, ForceCurve, NoiseModel, PullOffData,
                       analyse_force_curve, analyse_force_curves, fit_pull_off, kc_from_kappa,
                       load_sample, parse_pull_off_csv, read_pull_off_csv,
                       synthetic_force_curve, synthetic_pull_off, write_pull_off_csv)
from micro.afm.sample import make_sample
from micro.contact import LudingParameters, pull_off_force
from micro.validation import ParameterError

TRUTH = LudingParameters(k1=1e8, k2=2e8, kc=8e8, f0=5e-9)  # kappa = 0.8
PRELOADS = np.geomspace(1e-8, 4e-7, 25)
A12 = 3e-6
PLASTIC = LudingParameters(k1=1e8, k2=5e8, kc=4e8, f0=5e-9, phi_f=1e-9)  # limit at 375 nN


def covered(interval, value):
    return interval[0] <= value <= interval[1]


def binomial_tolerance(replicates, level=0.95, sigmas=3.0):
    """3 binomial standard deviations of an empirical coverage (false alarm rate ~0.3 %)."""
    return sigmas * math.sqrt(level * (1 - level) / replicates)


@pytest.mark.parametrize("given", [True, False], ids=["given_sigma", "estimated_sigma"])
def test_fit_recovers_known_parameters_at_low_noise(given):
    data = synthetic_pull_off(TRUTH, PRELOADS, NoiseModel(0.02, 1e-11, 0.0), seed=1,
                              with_sigma=given)
    fit = fit_pull_off(data, None, TRUTH.k1, TRUTH.k2)
    # 2 % scatter on 25 points: standard errors of a few per mille to ~2 %; the estimates must
    # lie within 4 of them, and the errors themselves must be that small
    for name, truth in (("f0", TRUTH.f0), ("kappa", TRUTH.kappa), ("kc", TRUTH.kc)):
        estimate, stderr = getattr(fit, name), getattr(fit, f"{name}_stderr")
        assert abs(estimate - truth) <= 4 * stderr, name
        assert stderr <= 0.1 * truth, name
    assert fit.uncertainty == ("given" if given else "estimated")
    noise_free = synthetic_pull_off(TRUTH, PRELOADS, NoiseModel(0.0, 0.0, 0.0), seed=1)
    exact = fit_pull_off(noise_free.preload, noise_free.pull_off, TRUTH.k1, TRUTH.k2,
                         pull_off_sigma=np.full(25, 1e-10))
    assert exact.kc == pytest.approx(TRUTH.kc, rel=1e-8, abs=0)
    assert exact.f0 == pytest.approx(TRUTH.f0, rel=1e-8, abs=0)


@pytest.mark.filterwarnings("ignore:the pull-off data curve")  # fires in ~1 % by design
@pytest.mark.parametrize("given", [True, False], ids=["given_sigma", "estimated_sigma"])
def test_intervals_cover_the_truth_in_95_percent_of_replicates(given):
    """Heteroscedastic AFM-like noise: 15 % relative + 0.5 nN absolute on the pull-off, 3 % on
    the preload. Coverage of the 95 % intervals of f0 and kappa (hence kc, a monotone map) over
    300 seeded replicates must lie within 3 binomial standard deviations (3.8 points) of 95 %."""
    replicates = 300
    noise = NoiseModel(relative=0.15, absolute=5e-10, preload_relative=0.03)
    hits = np.zeros(3)
    for seed in range(replicates):
        data = synthetic_pull_off(TRUTH, PRELOADS, noise, seed=seed, with_sigma=given)
        fit = fit_pull_off(data, None, TRUTH.k1, TRUTH.k2, bootstrap_replicates=1000)
        hits += [covered(fit.f0_interval, TRUTH.f0), covered(fit.kappa_interval, TRUTH.kappa),
                 covered(fit.kc_interval, TRUTH.kc)]
    coverage = hits / replicates
    assert np.all(np.abs(coverage - 0.95) <= binomial_tolerance(replicates)), coverage
    assert coverage[1] == coverage[2]  # kc's interval is the image of kappa's


def test_full_model_with_plastic_flow_limit():
    preload = np.geomspace(1e-8, 1.1e-6, 25)  # across the plastic flow limit at 375 nN
    hits = np.zeros(2)
    replicates = 60
    for seed in range(replicates):
        data = synthetic_pull_off(PLASTIC, preload, NoiseModel(0.1, 5e-10), seed=seed,
                                  a12=A12, with_sigma=True)
        fit = fit_pull_off(data, None, PLASTIC.k1, PLASTIC.k2, phi_f=PLASTIC.phi_f, a12=A12)
        hits += [covered(fit.f0_interval, PLASTIC.f0), covered(fit.kc_interval, PLASTIC.kc)]
    assert fit.model == "luding-full"
    assert np.all(np.abs(hits / replicates - 0.95) <= binomial_tolerance(replicates)), hits
    # without uncertainties (FGLS + HC3 t intervals): the estimates lie within 4 standard errors
    unweighted = synthetic_pull_off(PLASTIC, preload, NoiseModel(0.1, 5e-10), seed=99, a12=A12)
    fit = fit_pull_off(unweighted, None, PLASTIC.k1, PLASTIC.k2, phi_f=PLASTIC.phi_f, a12=A12)
    assert fit.uncertainty == "estimated" and fit.noise_relative == pytest.approx(0.1, rel=0.5)
    assert abs(fit.kc - PLASTIC.kc) <= 4 * fit.kc_stderr
    assert abs(fit.f0 - PLASTIC.f0) <= 4 * fit.f0_stderr
    # noise free: exact recovery of both parameters
    exact_data = synthetic_pull_off(PLASTIC, preload, NoiseModel(0, 0), seed=0, a12=A12)
    exact = fit_pull_off(exact_data.preload, exact_data.pull_off, PLASTIC.k1, PLASTIC.k2,
                         pull_off_sigma=np.full(25, 1e-10), phi_f=PLASTIC.phi_f, a12=A12)
    assert exact.kc == pytest.approx(PLASTIC.kc, rel=1e-6, abs=0)
    assert exact.f0 == pytest.approx(PLASTIC.f0, rel=1e-6, abs=0)
    # the Tomas line is the wrong model for saturating data, and the fit says so
    with pytest.warns(UserWarning, match="curve away from Tomas' line"):
        fit_pull_off(exact_data.preload, exact_data.pull_off, PLASTIC.k1, 50 * PLASTIC.k1,
                     pull_off_sigma=0.01 * exact_data.pull_off)


def test_slope_without_finite_kc_explains_itself():
    steep = LudingParameters(k1=1e8, k2=5e8, kc=1e9, f0=5e-9)  # kappa = 2.67
    data = synthetic_pull_off(steep, PRELOADS, NoiseModel(0.01, 1e-11), seed=0, with_sigma=True)
    with pytest.raises(AdhesionFitError, match=r"no finite kc.*k2 - k1 > kappa k1"):
        fit_pull_off(data, None, 1e8, 2e8)
    falling = PullOffData(PRELOADS, 1e-7 - 0.1 * PRELOADS, None, np.full(25, 1e-9))
    with pytest.raises(AdhesionFitError, match="falls with the preload"):
        fit_pull_off(falling, None, 1e8, 2e8)
    assert kc_from_kappa(0.8, 1e8, 2e8) == pytest.approx(8e8)


def test_underestimated_sigma_is_flagged_and_scaled():
    data = synthetic_pull_off(TRUTH, PRELOADS, NoiseModel(0.15, 5e-10), seed=3)
    tiny = PullOffData(data.preload, data.pull_off, None, 0.02 * data.pull_off)
    with pytest.warns(UserWarning, match="underestimate the scatter"):
        fit = fit_pull_off(tiny, None, 1e8, 2e8)
    assert fit.covariance_scaled and fit.chi2_reduced > 5


def test_band_contains_the_fitted_line_and_widens_away_from_the_data():
    fit = fit_pull_off(load_sample(), None, 1e8, 2e8)
    preload = np.geomspace(1e-9, 2e-6, 50)
    low, high = fit.band(preload)
    mean = fit.predict(preload)
    assert np.all(low < mean) and np.all(mean < high)
    width = high - low
    assert width[-1] > width[25]  # extrapolating far above the largest preload


FIT_ERRORS = [
    (dict(k1=-1.0), "k1"),
    (dict(k2=1e8), "k2"),
    (dict(confidence=1.5), "confidence"),
    (dict(phi_f=0.05), "a12"),
    (dict(phi_f=2.0, a12=A12), "phi_f"),
]


@pytest.mark.parametrize("change, name", FIT_ERRORS)
def test_fit_rejects_invalid_parameters(change, name):
    options = dict(k1=1e8, k2=2e8)
    options.update(change)
    k1, k2 = options.pop("k1"), options.pop("k2")
    with pytest.raises(ParameterError) as info:
        fit_pull_off(PRELOADS, pull_off_force(TRUTH, PRELOADS), k1, k2,
                     pull_off_sigma=np.full(25, 1e-9), **options)
    assert info.value.name == name


@pytest.mark.parametrize("preload, pull_off, sigma, name", [
    ([1e-8, 2e-8], [1e-8, 2e-8], [1e-9, 1e-9], "preload"),           # fewer points than needed
    ([1e-8, 2e-8, 3e-8, 4e-8], [1e-8] * 4, None, "preload"),         # too few to estimate noise
    ([1e-8, np.nan, 3e-8], [1e-8] * 3, None, "preload[1]"),
    ([1e-8, -2e-8, 3e-8], [1e-8] * 3, None, "preload[1]"),
    ([1e-8, 2e-8, 3e-8], [1e-8] * 2, None, "pull_off"),
    ([1e-8, 2e-8, 3e-8], [1e-8] * 3, [1e-9, 0.0, 1e-9], "pull_off_sigma[1]"),
])
def test_fit_rejects_malformed_data(preload, pull_off, sigma, name):
    with pytest.raises(ParameterError) as info:
        fit_pull_off(preload, pull_off, 1e8, 2e8, pull_off_sigma=sigma)
    assert info.value.name == name


GOOD_CSV = "# comment\npreload [nN],pull_off [nN]\n10,20\n20,30\n30,40\n"


@pytest.mark.parametrize("text, fragment", [
    ("preload [nN],adhesion [nN]\n1,2\n", "missing column 'pull_off'"),
    ("preload [nN],pull_off [kg]\n1,2\n", "unit 'kg'"),
    ("preload,pull_off\n1,2\n", "is not 'name [unit]'"),
    ("preload [nN],pull_off [nN]\n1,nan\n", "line 2: column 'pull_off' is 'nan'"),
    ("preload [nN],pull_off [nN]\n1,abc\n", "'abc' is not a number"),
    ("preload [nN],pull_off [nN]\n-1,2\n", "line 2: column 'preload' = -1 is negative"),
    ("preload [nN],pull_off [nN]\n1,2,3\n", "3 values for 2 columns"),
    ("preload [nN],pull_off [nN]\n", "no data rows"),
    ("# only comments\n", "no header"),
])
def test_csv_errors_name_the_problem(text, fragment):
    with pytest.raises(AFMDataError) as info:
        parse_pull_off_csv(text, "data.csv")
    assert "data.csv" in str(info.value) and fragment in str(info.value)


def test_csv_units_and_round_trip(tmp_path):
    data = parse_pull_off_csv(GOOD_CSV)
    np.testing.assert_allclose(data.preload, [1e-8, 2e-8, 3e-8], rtol=1e-15)
    micro = parse_pull_off_csv("preload [uN],pull_off [pN]\n1,2\n")
    assert micro.preload[0] == pytest.approx(1e-6, rel=1e-14, abs=0) and micro.pull_off[0] == pytest.approx(2e-12, rel=1e-14, abs=0)
    sample = make_sample()
    path = tmp_path / "sample.csv"
    write_pull_off_csv(path, sample, unit="nN", comments=["test"])
    again = read_pull_off_csv(path)
    for name in ("preload", "pull_off", "preload_sigma", "pull_off_sigma"):
        np.testing.assert_allclose(getattr(again, name), getattr(sample, name), rtol=1e-5)


def test_shipped_sample_is_what_its_recipe_makes():
    shipped, remade = load_sample(), make_sample()
    for name in ("preload", "pull_off", "preload_sigma", "pull_off_sigma"):
        # the CSV keeps 6 significant digits
        np.testing.assert_allclose(getattr(shipped, name), getattr(remade, name), rtol=1e-5)


def test_force_curve_extracts_stiffnesses_and_pull_off():
    curve = synthetic_force_curve(TRUTH, 2e-7, points=600, force_noise=1e-9, seed=4)
    result = analyse_force_curve(curve)
    # 1 nN noise on a 200 nN curve of 600 points: slopes to about 1 %, forces to a few nN
    assert result.k1 == pytest.approx(TRUTH.k1, rel=0.02, abs=0)
    assert result.k2 == pytest.approx(TRUTH.k2, rel=0.02, abs=0)
    assert result.kc == pytest.approx(TRUTH.kc, rel=0.05, abs=0)
    expected = float(pull_off_force(TRUTH, 2e-7))
    assert result.pull_off == pytest.approx(expected, abs=3e-9)


@pytest.mark.parametrize("k_cant", [100.0, 5.0], ids=["stiff_cantilever", "soft_cantilever"])
def test_piezo_curve_converts_deflection_exactly(k_cant):
    """Noise free, the lines fitted against the piezo position z have slopes k k_cant /
    (k + k_cant) (contact and cantilever in series): converted back, k1 and k2 are exact. A
    cantilever stiffer than kc follows the adhesive branch (kc and the pull-off exact); a softer
    one snaps off the end of the unloading line (kc not sampled, NaN), and the pull-off is
    the unloading line in the middle of the sampling step of the jump: within half a step
    times its slope of the closed form. overlaps() puts delta = 0 within half a step of the
    snap-in (the midpoint of the step in which it happened)."""
    soft = LudingParameters(k1=10.0, k2=20.0, kc=40.0, f0=5e-9)
    curve = synthetic_force_curve(soft, 2e-7, cantilever_stiffness=k_cant)
    result = analyse_force_curve(curve)
    assert result.k1 == pytest.approx(10.0, rel=1e-9, abs=0)
    assert result.k2 == pytest.approx(20.0, rel=1e-9, abs=0)
    assert result.preload == pytest.approx(2e-7, rel=1e-9, abs=0)
    expected = float(pull_off_force(soft, 2e-7))
    step = curve.retract_position[0] - curve.retract_position[1]
    if k_cant > soft.kc:
        assert not result.snap_off
        assert result.kc == pytest.approx(40.0, rel=1e-9, abs=0)
        assert result.pull_off == pytest.approx(expected, rel=1e-9, abs=0)
    else:
        assert result.snap_off and math.isnan(result.kc)
        assert abs(result.pull_off - expected) <= 0.5 * step * 20.0 * k_cant / (20.0 + k_cant)
    approach, _ = curve.overlaps()
    true_approach = curve.approach_position - curve.approach_force / k_cant
    assert np.max(np.abs(approach - true_approach)) <= 0.5 * step
    with pytest.raises(ParameterError, match="cantilever_stiffness"):
        ForceCurve(curve.approach_position, curve.approach_force, curve.retract_position,
                   curve.retract_force, cantilever_stiffness=-1.0)


def test_curve_set_gives_f0_and_kc():
    curves = [synthetic_force_curve(TRUTH, load, points=500, force_noise=5e-10, seed=i)
              for i, load in enumerate(np.geomspace(2e-8, 4e-7, 12))]
    result = analyse_force_curves(curves)
    assert result.k1 == pytest.approx(TRUTH.k1, rel=0.01, abs=0)
    assert result.k2 == pytest.approx(TRUTH.k2, rel=0.01, abs=0)
    fit = result.pull_off_fit
    assert covered(result.kc_interval, TRUTH.kc) and covered(fit.f0_interval, TRUTH.f0)
    assert result.kc == fit.kc == pytest.approx(TRUTH.kc, rel=0.2, abs=0)
    # the preloads come from the loading lines, with their uncertainty passed to the fit
    np.testing.assert_allclose(fit.data.preload_sigma, [r.preload_sigma for r in result.curves])
