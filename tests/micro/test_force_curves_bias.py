"""Force-distance curves: the snap-off of soft cantilevers in the generator (against the closed
forms of the equilibrium), and the curve analysis without bias and with honest intervals
(preload and contact point from fits; docs/afm.md, "Force curves")."""

import math

import numpy as np
import pytest

from micro.afm import ForceCurve, ForceCurveError, analyse_force_curves, synthetic_force_curve
from micro.afm.curves import analyse_force_curve, contact_point
from micro.contact import LudingParameters, normal_force_path, pull_off_force

TRUTH = LudingParameters(k1=1e8, k2=2e8, kc=8e8, f0=5e-9)  # kappa = 0.8
LOADS = np.geomspace(2e-8, 4e-7, 12)
REPLICATES = 60


def snap_off_closed_form(params, preload, k_cant):
    """(z_jump, F_min): the tip leaves the unloading line where it meets -kc delta - f0,
    delta_min = (k2 - k1)/(k2 + kc) delta_max, F_min = -kc delta_min - f0, at the piezo
    position z_jump = delta_min + F_min / k_cant (docs/afm.md, "Synthetic curves")."""
    delta_max = (preload + params.f0) / params.k1
    delta_min = (params.k2 - params.k1) / (params.k2 + params.kc) * delta_max
    force = -params.kc * delta_min - params.f0
    return delta_min + force / k_cant, force


@pytest.mark.parametrize("k_cant", [1e8, 5e8])
def test_soft_cantilever_snaps_off_at_the_end_of_the_unloading_line(k_cant):
    """k_cant < kc: the adhesive branch is unstable; the retract must be monotone in z and the
    force jump from F_min to 0 between the two samples around z_jump (closed form)."""
    preload = 2e-7
    curve = synthetic_force_curve(TRUTH, preload, points=400, cantilever_stiffness=k_cant)
    z, force = curve.retract_position, curve.retract_force
    assert np.all(np.diff(z) < 0) and np.all(np.diff(curve.approach_position) > 0)
    # every point is an equilibrium of the law: F = law(delta) along delta = z - F / k_cant
    delta = np.concatenate([curve.approach_position, z]) - np.concatenate(
        [curve.approach_force, force]) / k_cant
    law = normal_force_path(TRUTH, delta)
    np.testing.assert_allclose(np.concatenate([curve.approach_force, force]), law,
                               rtol=0, atol=1e-12 * preload)
    z_jump, f_min = snap_off_closed_form(TRUTH, preload, k_cant)
    last = int(np.flatnonzero(force != 0)[-1])
    assert z[last] >= z_jump > z[last + 1]
    assert np.all(force[last + 1:] == 0)
    # the last point in contact lies on the unloading line within one step of the jump
    k2_piezo = TRUTH.k2 * k_cant / (TRUTH.k2 + k_cant)
    step = z[0] - z[1]
    assert f_min <= force[last] <= f_min + k2_piezo * step
    # no point on the adhesive branch: every contact overlap >= delta_min
    delta_min = (TRUTH.k2 - TRUTH.k1) / (TRUTH.k2 + TRUTH.kc) * (preload + TRUTH.f0) / TRUTH.k1
    in_contact = delta[curve.approach_force.size:][: last + 1]
    assert in_contact.min() >= delta_min * (1 - 1e-12)


def test_stiff_cantilever_follows_the_adhesive_branch_and_snaps_in_at_contact():
    """k_cant > kc: the adhesive branch is stable and sampled down to delta -> 0; on the
    approach the tip jumps in at z = 0 to delta = f0 / (k_cant + k1) (docs/afm.md)."""
    k_cant, preload = 1e10, 2e-7
    curve = synthetic_force_curve(TRUTH, preload, points=400, cantilever_stiffness=k_cant)
    z, force = curve.retract_position, curve.retract_force
    assert np.all(np.diff(z) < 0)
    delta = z - force / k_cant
    delta_min = (TRUTH.k2 - TRUTH.k1) / (TRUTH.k2 + TRUTH.kc) * (preload + TRUTH.f0) / TRUTH.k1
    adhesive = (force != 0) & (delta < delta_min)
    assert adhesive.sum() > 10
    np.testing.assert_allclose(force[adhesive], -TRUTH.kc * delta[adhesive] - TRUTH.f0,
                               rtol=1e-10)
    za, fa = curve.approach_position, curve.approach_force
    first = int(np.flatnonzero(fa != 0)[0])
    assert za[first - 1] <= 0 < za[first]
    snapped = (za[first] + TRUTH.f0 / k_cant) / (1 + TRUTH.k1 / k_cant)
    assert za[first] - fa[first] / k_cant == pytest.approx(snapped, rel=1e-9)


@pytest.mark.parametrize("k_cant", [None, 1e10, 1e8], ids=["overlap", "stiff", "soft"])
def test_noise_free_curve_is_analysed_exactly(k_cant):
    """Without noise every fitted line is exact: k1, k2, preload (and kc, pull-off with a
    sampled adhesive branch) to round-off. After a snap-off the pull-off is the unloading line
    at the middle of the jump's sampling step: within half a step times its slope."""
    preload = 2e-7
    curve = synthetic_force_curve(TRUTH, preload, points=450, cantilever_stiffness=k_cant)
    result = analyse_force_curve(curve)
    assert result.k1 == pytest.approx(TRUTH.k1, rel=1e-9, abs=0)
    assert result.k2 == pytest.approx(TRUTH.k2, rel=1e-9, abs=0)
    assert result.preload == pytest.approx(preload, rel=1e-9, abs=0)
    expected = float(pull_off_force(TRUTH, preload))
    if k_cant is not None and k_cant < TRUTH.kc:
        assert result.snap_off and math.isnan(result.kc)
        step = curve.retract_position[0] - curve.retract_position[1]
        slope = TRUTH.k2 * k_cant / (TRUTH.k2 + k_cant)
        assert abs(result.pull_off - expected) <= 0.5 * slope * step
        assert result.pull_off_sigma == pytest.approx(slope * step / math.sqrt(12), rel=1e-6)
    else:
        assert not result.snap_off
        assert result.kc == pytest.approx(TRUTH.kc, rel=1e-9, abs=0)
        assert result.pull_off == pytest.approx(expected, rel=1e-9, abs=0)
        assert result.f0 == pytest.approx(TRUTH.f0, rel=1e-6, abs=0)


def test_contact_point_and_baseline_with_noise_off_the_surface():
    """Piezo curve with noise everywhere (0.5 nN, a tenth of the snap-in force f0) and a
    30 nN baseline offset. The contact z = 0 lies between the last point off and the first on
    the surface: the estimate (their midpoint) must be within half a step of it (measured over
    seeds 0-39: 0.27 steps every time; with 1 nN, 0.73 at worst, and with 4 nN, where the
    snap-in drowns in the noise, up to 28 steps, which moves no preload, pull-off or slope).
    The baseline level must lie within 4 of its standard errors (measured: 3.0 at worst), its
    scatter within 30 % (84 points off the surface: a sample standard deviation scatters by
    7.8 %; measured 20 % at worst), and the fitted preload within 4 standard uncertainties
    (measured 3.1 at worst). The old rule (first non-zero force) took the first point."""
    preload, noise, offset = 2e-7, 5e-10, 3e-8
    for seed in range(20):
        clean = synthetic_force_curve(TRUTH, preload, points=500, force_noise=noise,
                                      cantilever_stiffness=1e10, noise_outside_contact=True,
                                      seed=seed)
        curve = ForceCurve(clean.approach_position, clean.approach_force + offset,
                           clean.retract_position, clean.retract_force + offset, 1e10)
        contact = contact_point(curve)
        step = curve.approach_position[1] - curve.approach_position[0]
        assert abs(contact.position) <= 0.5 * step
        assert abs(contact.baseline - offset) <= 4 * contact.baseline_stderr
        assert contact.baseline_noise == pytest.approx(noise, rel=0.3)
        result = analyse_force_curve(curve)
        assert abs(result.preload - preload) <= 4 * math.hypot(result.preload_sigma,
                                                                result.baseline_stderr)


@pytest.mark.parametrize("k_cant", [None, 1e10], ids=["overlap", "piezo"])
def test_kink_of_the_loading_branch_does_not_bias_the_preload(k_cant):
    """Past the plastic flow limit (375 nN here) the loading branch turns onto the limit line:
    the loading window is shortened until no quadratic term is resolved. Noise free the
    preload is then exact; with 1 % noise within 4 standard uncertainties over 20 seeds
    (measured: |z| <= 1.6, sd 0.73-0.74). A window over the kink put it 22 % low."""
    plastic = LudingParameters(k1=1e8, k2=5e8, kc=4e8, f0=5e-9, phi_f=1e-9)
    preload = 6e-7
    exact = analyse_force_curve(synthetic_force_curve(plastic, preload, points=400, a12=3e-6,
                                                      cantilever_stiffness=k_cant))
    assert exact.preload == pytest.approx(preload, rel=1e-9, abs=0)
    for seed in range(20):
        curve = synthetic_force_curve(plastic, preload, points=400, a12=3e-6,
                                      cantilever_stiffness=k_cant, force_noise=0.01 * preload,
                                      noise_outside_contact=True, seed=seed)
        result = analyse_force_curve(curve)
        sigma = math.hypot(result.preload_sigma, result.baseline_stderr)
        assert abs(result.preload - preload) <= 4 * sigma


def test_curve_without_contact_is_an_error():
    z = np.linspace(-1e-15, 1e-15, 100)
    flat = np.random.default_rng(0).normal(0, 1e-10, 100)
    with pytest.raises(ForceCurveError, match="never leaves its baseline"):
        analyse_force_curve(ForceCurve(z, flat, z[::-1], flat, cantilever_stiffness=1e10))


SCENARIOS = {
    # name: (relative force noise, cantilever stiffness [N/m], noise off the surface)
    "overlap-2%": (0.02, None, False),
    "overlap-5%": (0.05, None, False),
    "piezo-stiff-2%-noise-off-surface": (0.02, 1e10, True),
    "piezo-soft-2%-noise-off-surface": (0.02, 1e8, True),
    "piezo-soft-5%-noise-off-surface": (0.05, 1e8, True),
}


def replicate(seed, noise, k_cant, outside):
    """12 curves at preloads 20-400 nN, force noise ``noise`` x preload. The number of points
    per curve is drawn in [450, 550]: it sets where the sampling grid falls relative to the
    snap-off, which real curves also draw afresh."""
    points = np.random.default_rng(seed).integers(450, 551, LOADS.size)
    curves = [synthetic_force_curve(TRUTH, load, points=int(n), force_noise=noise * load,
                                    cantilever_stiffness=k_cant, noise_outside_contact=outside,
                                    seed=1000 * seed + i)
              for i, (load, n) in enumerate(zip(LOADS, points))]
    return analyse_force_curves(curves)


@pytest.mark.filterwarnings("ignore:the given uncertainties underestimate")  # ~1 % by design
@pytest.mark.filterwarnings("ignore:the pull-off data curve")
@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_kc_and_f0_are_unbiased_and_their_intervals_cover(scenario):
    """60 seeded replicates of 12 curves per scenario.

    Coverage: the 95 % intervals of kc (and f0) must hold the truth in at least 52 of 60
    replicates, 3 binomial standard deviations (3 x 2.8 %) below 95 % (a calibrated interval
    fails this with probability 0.3 %). Width: the standardised errors
    z = (1/kc_true - 1/kc)/se(1/kc) (the interval is symmetric in 1/kc) must scatter with a
    standard deviation in [0.7, 1.3] (sd of a sample sd of 60 normals: 0.09; 3.3 of them), so
    too wide intervals fail too. Bias: the mean relative errors of kc and f0 must lie within 3
    standard errors of zero. Measured (seeds 1-60, the five cases): kc covered in 56-58 of 60,
    f0 in 57-59, z sd 0.95-1.12, mean errors of kc and f0 within 1.7 standard errors (table in
    docs/afm.md). With the largest force as preload kc was 7 % (2 % noise) and 22 % (5 %)
    low and covered in 72 % and 17 % of the replicates; with pull_off_fit's kc interval (k1, k2
    taken as exact) kc was covered in 50 (overlap, 2 %) and 38 (soft cantilever) of 60."""
    noise, k_cant, outside = SCENARIOS[scenario]
    kc_error, f0_error, z, kc_hits, f0_hits = [], [], [], 0, 0
    for seed in range(1, REPLICATES + 1):
        result = replicate(seed, noise, k_cant, outside)
        fit = result.pull_off_fit
        kc_error.append(result.kc / TRUTH.kc - 1)
        f0_error.append(fit.f0 / TRUTH.f0 - 1)
        z.append((1 / TRUTH.kc - 1 / result.kc) / (result.kc_stderr / result.kc**2))
        kc_hits += result.kc_interval[0] <= TRUTH.kc <= result.kc_interval[1]
        f0_hits += fit.f0_interval[0] <= TRUTH.f0 <= fit.f0_interval[1]
    floor = math.ceil(REPLICATES * (0.95 - 3 * math.sqrt(0.95 * 0.05 / REPLICATES)))
    assert floor == 52
    assert kc_hits >= floor, f"kc covered in {kc_hits}/{REPLICATES}"
    assert f0_hits >= floor, f"f0 covered in {f0_hits}/{REPLICATES}"
    assert 0.7 <= np.std(z, ddof=1) <= 1.3, f"z sd {np.std(z, ddof=1):.2f}"
    for name, errors in (("kc", np.array(kc_error)), ("f0", np.array(f0_error))):
        stderr = errors.std(ddof=1) / math.sqrt(errors.size)
        assert abs(errors.mean()) <= 3 * stderr, (name, errors.mean(), stderr)
    # and the intervals are informative, not merely wide: kc to a few per cent
    assert np.std(kc_error, ddof=1) < 0.1
