"""Yield locus against independent calculations (docs/physics.md section 9).

Tolerances: a locus built from exact points is recovered to round-off. The least-squares
line and the quadratic for the circle centre each lose a few digits to cancellation
(sums of O(1e4) Pa values, B^2 - AC), so "round-off" is taken as a relative 1e-10.
"""
import json
import math

import numpy as np
import pytest
from scipy import stats

from homogenize import mohr
from homogenize.yield_locus import (YieldLocus, evaluate, flow_function, flowability, load_json,
                                    save_json, warren_spring)
from homogenize.warren_spring import warren_spring_tau

RTOL = 1e-10


def known_locus(c, phi_deg, centre, theta_deg, sigmas=(0.2, 0.4, 0.6, 0.8)):
    """A circle (centre, r) tangent to tau = c + sigma tan(phi), a point P on it at the Mohr
    angle theta (from the sigma_1 point), and shear points on the line at fractions of sigma_P."""
    p = math.radians(phi_deg)
    r = centre * math.sin(p) + c * math.cos(p)
    t = math.radians(theta_deg)
    P = (centre + r * math.cos(t), r * math.sin(t))
    pts = [(f * P[0], c + f * P[0] * math.tan(p)) for f in sigmas]
    return r, P, pts


def distance_to_line(s, c, phi_deg):
    # line tau = c + sigma tan(phi) as a sigma + b tau + k = 0, a = tan(phi), b = -1, k = c
    a = math.tan(math.radians(phi_deg))
    return abs(a * s + c) / math.hypot(a, 1.0)


@pytest.mark.parametrize("c, phi, centre, theta", [
    (1000.0, 30.0, 8000.0, 60.0),     # theta < 90 + phi: P right of the tangency
    (1130.0, 20.0, 5000.0, 100.0),
    (3090.0, 26.0, 20000.0, 30.0),
    (0.0, 35.0, 4000.0, 90.0),        # cohesionless: sigma_c = 0, ffc infinite
])
def test_recovers_known_locus(c, phi, centre, theta):
    r, P, pts = known_locus(c, phi, centre, theta)
    loc = evaluate(P, pts)
    p = math.radians(phi)
    assert loc.case == mohr.CASE_BELOW
    assert loc.cohesion == pytest.approx(c, rel=RTOL, abs=RTOL * P[0])
    assert loc.phi_lin == pytest.approx(phi, rel=RTOL)
    assert loc.mohr_centre == pytest.approx(centre, rel=RTOL)
    assert loc.mohr_radius == pytest.approx(r, rel=RTOL)
    assert loc.sigma_1 == pytest.approx(centre + r, rel=RTOL)
    assert loc.sigma_2 == pytest.approx(centre - r, rel=RTOL)
    sigma_c = 2 * c * math.tan(math.pi / 4 + p / 2)  # independent form of 2c cos/(1 - sin)
    assert loc.sigma_c == pytest.approx(sigma_c, rel=RTOL, abs=RTOL * P[0])
    assert loc.tensile_strength == pytest.approx(c / math.tan(p), rel=RTOL, abs=RTOL * P[0])
    assert loc.phi_e == pytest.approx(math.degrees(math.asin(r / centre)), rel=RTOL)
    if c > 0:
        assert loc.ffc == pytest.approx((centre + r) / sigma_c, rel=RTOL)
    else:
        assert loc.ffc == math.inf and loc.flowability == "free flowing"
    # the circle is tangent (distance centre-to-line = radius) and passes through P
    assert distance_to_line(loc.mohr_centre, loc.cohesion, loc.phi_lin) == pytest.approx(loc.mohr_radius, rel=RTOL)
    assert math.hypot(P[0] - loc.mohr_centre, P[1]) == pytest.approx(loc.mohr_radius, rel=RTOL)
    # tangency point on the line, at or left of sigma_pre
    st, tt = loc.tangency
    assert tt == pytest.approx(c + st * math.tan(p), rel=RTOL, abs=RTOL * P[0])
    assert st <= P[0]


def test_preshear_left_of_known_tangency_takes_the_other_root():
    """P on a known tangent circle but left of its tangency (theta > 90 + phi): that circle is the
    larger root; the rule (tangency at or left of sigma_pre) takes the smaller one."""
    c, phi, centre = 1000.0, 30.0, 8000.0
    r, P, pts = known_locus(c, phi, centre, 150.0, sigmas=(0.2, 0.5, 0.8))
    loc = evaluate(P, pts)
    p = math.radians(phi)
    roots = np.sort(np.roots([math.cos(p) ** 2, -2 * (P[0] + c * math.sin(p) * math.cos(p)),
                              P[0] ** 2 + P[1] ** 2 - c**2 * math.cos(p) ** 2]).real)
    assert roots[1] == pytest.approx(centre, rel=RTOL)        # the constructing circle
    assert loc.mohr_centre == pytest.approx(roots[0], rel=RTOL)
    assert loc.case == mohr.CASE_BELOW
    assert loc.tangency[0] <= P[0]
    assert centre - r * math.sin(p) > P[0]                     # the rejected root: tangency right of P
    assert distance_to_line(loc.mohr_centre, c, phi) == pytest.approx(loc.mohr_radius, rel=RTOL)
    assert math.hypot(P[0] - loc.mohr_centre, P[1]) == pytest.approx(loc.mohr_radius, rel=RTOL)


def test_preshear_on_locus_double_root():
    c, phi = 500.0, 25.0
    p = math.radians(phi)
    P = (6000.0, c + 6000.0 * math.tan(p))
    pts = [(s, c + s * math.tan(p)) for s in (1000.0, 2500.0, 4000.0)]
    loc = evaluate(P, pts)
    assert loc.case == mohr.CASE_ON
    assert loc.sigma_1 == pytest.approx(P[0] + P[1] * (1 + math.sin(p)) / math.cos(p), rel=RTOL)
    assert loc.tangency[0] == pytest.approx(P[0], rel=RTOL)
    assert loc.tangency[1] == pytest.approx(P[1], rel=RTOL)


def test_design_example_root_choice():
    """docs/physics.md section 9 example: c = 1, phi = 30, P = (10, 6.47). The circle through P has
    sigma_T = 8.26 < 10 (chosen) and 11.74 > 10 (rejected); the source quotes 18.28 / 25.19 for
    sigma_1, which our exact roots (checked with numpy.roots) give as 18.2595 / 25.2046."""
    pts = [(s, 1 + s / math.sqrt(3)) for s in (2.0, 5.0, 8.0)]
    loc = evaluate((10.0, 6.47), pts)
    p = math.radians(30)
    roots = np.sort(np.roots([math.cos(p) ** 2, -2 * (10 + math.sin(p) * math.cos(p)),
                              100 + 6.47**2 - math.cos(p) ** 2]).real)
    assert loc.mohr_centre == pytest.approx(roots[0], rel=RTOL)
    assert loc.sigma_1 == pytest.approx(18.2595, abs=1e-4)


@pytest.mark.parametrize("ffc, name", [
    (0.0, "not flowing"), (0.99, "not flowing"), (1.0, "very cohesive"), (1.99, "very cohesive"),
    (2.0, "cohesive"), (3.99, "cohesive"), (4.0, "easy flowing"), (9.99, "easy flowing"),
    (10.0, "free flowing"), (250.0, "free flowing"), (math.inf, "free flowing"),
])
def test_flowability_classes(ffc, name):
    assert flowability(ffc) == name


def test_flowability_from_evaluate_matches_ffc():
    r, P, pts = known_locus(3000.0, 30.0, 15000.0, 60.0)
    loc = evaluate(P, pts)
    assert loc.ffc == pytest.approx(loc.sigma_1 / loc.sigma_c, rel=1e-15)
    assert 2 < loc.ffc < 4   # (15000 + r) / sigma_c = 2.415 for this circle
    assert loc.flowability == flowability(loc.ffc) == "cohesive"


def test_t_intervals_match_textbook_ols():
    rng = np.random.default_rng(7)
    c, b = 800.0, math.tan(math.radians(28))
    sig = np.array([1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0])
    tau = c + b * sig + 40.0 * rng.standard_normal(sig.size)
    loc = evaluate((8000.0, c + b * 8000.0 - 600.0), list(zip(sig, tau)))
    X = np.c_[np.ones_like(sig), sig]
    beta, rss, *_ = np.linalg.lstsq(X, tau, rcond=None)
    cov = rss[0] / (sig.size - 2) * np.linalg.inv(X.T @ X)
    t = stats.t.ppf(0.975, sig.size - 2)
    lo, hi = loc.cohesion_interval
    assert loc.cohesion == pytest.approx(beta[0], rel=1e-10)
    assert (lo, hi) == pytest.approx((beta[0] - t * math.sqrt(cov[0, 0]), beta[0] + t * math.sqrt(cov[0, 0])), rel=1e-9)
    phi_lo, phi_hi = loc.phi_lin_interval
    assert math.tan(math.radians(phi_hi)) == pytest.approx(beta[1] + t * math.sqrt(cov[1, 1]), rel=1e-9)
    # delta method for sigma_c = 2 c (b + sqrt(1 + b^2)) with analytic gradient; the code uses
    # central differences (relative step 1e-6, truncation ~1e-12), so 1e-6 is generous
    bb, cc = beta[1], beta[0]
    g = np.array([2 * (bb + math.sqrt(1 + bb * bb)), 2 * cc * (1 + bb / math.sqrt(1 + bb * bb))])
    half = t * math.sqrt(g @ cov @ g)
    assert np.subtract(*loc.sigma_c_interval[::-1]) / 2 == pytest.approx(half, rel=1e-6)
    assert loc.sigma_1_interval[0] < loc.sigma_1 < loc.sigma_1_interval[1]
    assert loc.ffc_interval[0] < loc.ffc < loc.ffc_interval[1]


def test_two_points_have_no_intervals():
    loc = evaluate((5000.0, 3000.0), [(1000.0, 1200.0), (3000.0, 2300.0)])
    assert loc.cohesion_interval is None and loc.ffc_interval is None
    assert loc.residual_std is None


def test_bootstrap_interval_width_matches_theory():
    """Replicates z_k * s + tau_k with a fixed standardised z (mean 0, population std 1): each
    point's mean has the standard error s / sqrt(m - 1) (ddof 1), so the OLS intercept's is
    se0 = s / sqrt(m - 1) sqrt(1/n + mean^2/Sxx). The studentised half-width is se0 times the
    mean of |T*| quantiles, about 1.96-2.0 for 4 x 40 samples; against 1.96 se0 the Monte-Carlo
    error of the 2.5/97.5 % quantiles with B = 4000 (about 3 %) sets the tolerance 10 %."""
    c, b = 800.0, math.tan(math.radians(28))
    sig = np.array([1000.0, 2500.0, 4000.0, 5500.0])
    tau = c + b * sig
    m = 40
    z = np.random.default_rng(3).standard_normal(m)
    z = (z - z.mean()) / z.std()
    s = 30.0
    reps = [t + s * z for t in tau]
    loc = evaluate((8000.0, c + b * 8000.0 - 500.0), list(zip(sig, tau)), replicates=reps,
                   n_bootstrap=4000, seed=11)
    sxx = ((sig - sig.mean()) ** 2).sum()
    sd_c = s / math.sqrt(m - 1) * math.sqrt(1 / sig.size + sig.mean() ** 2 / sxx)
    lo, hi = loc.cohesion_interval
    assert (hi - lo) / 2 == pytest.approx(1.96 * sd_c, rel=0.10)
    assert lo < loc.cohesion < hi
    assert "one-level" in loc.interval_method and "B = 4000" in loc.interval_method


def test_bootstrap_two_level_and_degenerate():
    """Samples identical within each point: every resample gives the point estimate exactly."""
    r, P, pts = known_locus(1000.0, 30.0, 8000.0, 60.0)
    reps = [np.full((3, 5), t) for _, t in pts]
    loc = evaluate(P, pts, replicates=reps, preshear_replicates=np.full(6, P[1]), n_bootstrap=200)
    assert "two-level" in loc.interval_method
    for name in ("cohesion", "phi_lin", "sigma_c", "sigma_1", "ffc"):
        lo, hi = getattr(loc, f"{name}_interval")
        assert lo == pytest.approx(getattr(loc, name), rel=1e-9)
        assert hi == pytest.approx(getattr(loc, name), rel=1e-9)


def test_json_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    r, P, pts = known_locus(1000.0, 30.0, 8000.0, 60.0, sigmas=(0.2, 0.4, 0.6, 0.8, 0.9))
    noisy = [(s, t + 20 * rng.standard_normal()) for s, t in pts]
    loc = evaluate(P, noisy, dilatancy_angle=5.0)
    path = save_json(loc, tmp_path / "locus.json")
    back = load_json(path)
    assert isinstance(back, YieldLocus)
    assert back == loc
    assert YieldLocus.from_dict(loc.to_dict()) == loc


def test_warren_spring_n1_is_the_linear_locus():
    C, T = 900.0, 1500.0
    sig = np.linspace(0.0, 8000.0, 9)
    assert warren_spring_tau(sig, C, T, 1.0) == pytest.approx(C + sig * C / T, rel=1e-15)
    pts = [(s, C + s * C / T) for s in (500.0, 2000.0, 3500.0, 5000.0)]
    ws = warren_spring(pts)
    lin = evaluate((6000.0, C + 6000.0 * C / T - 200.0), pts)
    # exact data: the fit stops at the least-squares optimum (residual ~0); 1e-6 covers the
    # trust-region termination of a 3-parameter fit with tolerances 1e-14
    assert ws.shear_index == pytest.approx(1.0, rel=1e-6)
    assert ws.cohesion == pytest.approx(lin.cohesion, rel=1e-6)
    assert ws.tensile_strength == pytest.approx(lin.tensile_strength, rel=1e-6)


def test_warren_spring_recovers_curved_locus():
    C, T, n = 700.0, 900.0, 1.5
    sig = np.array([300.0, 1200.0, 2500.0, 4000.0, 6000.0])
    pts = list(zip(sig, warren_spring_tau(sig, C, T, n)))
    ws = warren_spring(pts)
    assert (ws.cohesion, ws.tensile_strength, ws.shear_index) == pytest.approx((C, T, n), rel=1e-6)


def test_flow_function_from_loci():
    """Loci with sigma_c = sigma_1 / 3 exactly: the line has ffc 3, intercept 0."""
    loci = []
    for s_pre in (3000.0, 6000.0, 12000.0):
        r, P, pts = known_locus(0.05 * s_pre, 30.0, s_pre, 60.0)
        loci.append(evaluate(P, pts))
    ff = flow_function(loci)
    np.testing.assert_allclose(ff.ffc_points, [lc.ffc for lc in loci], rtol=1e-14)
    # sigma_c and sigma_1 both scale with s_pre here, so ffc is the same at every locus
    assert ff.ffc == pytest.approx(loci[0].ffc, rel=1e-9)
    assert ff.intercept == pytest.approx(0.0, abs=1e-9 * ff.sigma_c.max())
    assert ff.flowability == flowability(ff.ffc)
    assert ff.ffc_at(5000.0) == pytest.approx(ff.ffc, rel=1e-9)


GOOD_P = (10000.0, 6000.0)
GOOD_PTS = [(2000.0, 2500.0), (5000.0, 4300.0), (8000.0, 6000.0)]


@pytest.mark.parametrize("preshear, points, kwargs, match", [
    (GOOD_P, [(2000.0, 2500.0)], {}, r"shear_points = '1 point\(s\)'.*at least 2"),
    (GOOD_P, [], {}, r"shear_points.*shape \(n, 2\)"),
    (GOOD_P, [(2000.0, 2500.0), (12000.0, 9000.0)], {}, r"shear_points\[1\] sigma = 12000.0.*sigma_pre = 10000.0"),
    (GOOD_P, [(-100.0, 2500.0), (5000.0, 4300.0)], {}, r"shear_points\[0\].*sigma >= 0 and tau >= 0"),
    (GOOD_P, [(2000.0, -1.0), (5000.0, 4300.0)], {}, r"shear_points\[0\].*sigma >= 0 and tau >= 0"),
    (GOOD_P, [(2000.0, float("nan")), (5000.0, 4300.0)], {}, r"shear_points\[0\].*finite"),
    (GOOD_P, [(2000.0, float("inf")), (5000.0, 4300.0)], {}, r"shear_points\[0\].*finite"),
    ((-5.0, 6000.0), GOOD_PTS, {}, r"preshear sigma_pre = -5.0.*> 0"),
    ((10000.0, 0.0), GOOD_PTS, {}, r"preshear tau_pre = 0.0.*> 0"),
    ((float("nan"), 6000.0), GOOD_PTS, {}, r"preshear sigma_pre = nan.*finite"),
    ((10000.0,), GOOD_PTS, {}, r"preshear.*pair"),
    (GOOD_P, [(2000.0, 2500.0), (2000.0, 2600.0)], {}, r"shear_points.*two different normal stresses"),
    (GOOD_P, [(2000.0, 5000.0), (5000.0, 4000.0)], {}, r"phi_lin = -18.4.*0 < phi_lin < 90"),
    (GOOD_P, [(2000.0, 3000.0), (5000.0, 3000.0)], {}, r"phi_lin = \S+ deg.*0 < phi_lin < 90"),
    (GOOD_P, [(2000.0, 500.0), (5000.0, 3500.0)], {}, r"cohesion c = -1500.*c >= 0"),
    ((10000.0, 7500.0), GOOD_PTS, {}, r"preshear = \(10000.0, 7500.0\) Pa lies above the linearised yield locus"),
    # c = 2000 Pa, phi = 20 deg, P = (1000, 1500) Pa: circle centre -84 Pa, radius 1851 Pa
    ((1000.0, 1500.0), [(200.0, 2000.0 + 200.0 * math.tan(math.radians(20))),
                        (800.0, 2000.0 + 800.0 * math.tan(math.radians(20)))], {},
     r"preshear = \(1000.0, 1500.0\).*centre in compression.*centre = -8"),
    (GOOD_P, GOOD_PTS, {"dilatancy_angle": 45.0}, r"dilatancy_angle = 45.0.*psi <= phi_lin"),
    (GOOD_P, GOOD_PTS, {"confidence": 1.5}, r"confidence = 1.5.*0 < confidence < 1"),
    (GOOD_P, GOOD_PTS, {"replicates": [[1.0, 2.0]]}, r"replicates.*one array of tau samples per shear point \(3\)"),
    (GOOD_P, GOOD_PTS, {"replicates": [[1.0], [1.0, 2.0], [1.0, 2.0]]}, r"replicates\[0\].*>= 2 samples"),
    (GOOD_P, GOOD_PTS, {"replicates": [[1.0, -2.0]] * 3}, r"replicates\[0\].*tau >= 0"),
    (GOOD_P, GOOD_PTS, {"preshear_replicates": [1.0, 2.0]}, r"preshear_replicates.*without replicates"),
])
def test_invalid_input_gives_clear_error(preshear, points, kwargs, match):
    with pytest.raises(ValueError, match=match):
        evaluate(preshear, points, **kwargs)


@pytest.mark.parametrize("func, args, match", [
    (warren_spring, ([(1.0, 2.0), (2.0, 3.0)],), r"shear_points = '2 point\(s\)'.*at least 3"),
    (warren_spring, ([(1.0, 2.0), (2.0, 3.0), (-3.0, 4.0)],), r"shear_points\[2\].*sigma >= 0"),
    (flow_function, ([],), r"loci.*at least 2"),
    (flowability, (-1.0,), r"ffc = -1.0.*>= 0"),
])
def test_other_invalid_inputs(func, args, match):
    with pytest.raises(ValueError, match=match):
        func(*args)


def test_preshear_slightly_above_the_locus_takes_the_stated_fallback():
    """Scatter can put the preshear point just above the fitted locus: within twice the line's
    standard error at sigma_pre the circle tangent at P to the parallel-shifted locus is used
    (case above_locus_fallback); further above, the error says no circle can reach P."""
    c, phi = 1000.0, 30.0
    b = math.tan(math.radians(phi))
    sig = np.array([1500.0, 3000.0, 4500.0, 6000.0])
    tau = c + b * sig + np.array([40.0, -60.0, 55.0, -35.0])  # scatter about the line
    fit_b, fit_c = np.polyfit(sig, tau, 1)
    sp = 8000.0
    line = fit_c + fit_b * sp
    margin = 2 * np.sqrt(np.sum((tau - fit_c - fit_b * sig) ** 2) / 2) * np.sqrt(
        1 / 4 + (sp - sig.mean()) ** 2 / np.sum((sig - sig.mean()) ** 2))
    loc = evaluate((sp, line + 0.5 * margin), list(zip(sig, tau)))
    assert loc.case == mohr.CASE_ABOVE
    phi_fit = math.degrees(math.atan(fit_b))
    tp = line + 0.5 * margin
    assert loc.mohr_centre == pytest.approx(sp + tp * fit_b, rel=RTOL, abs=0)
    assert loc.mohr_radius == pytest.approx(tp / math.cos(math.radians(phi_fit)), rel=RTOL, abs=0)
    with pytest.raises(ValueError, match="lies above the linearised yield locus"):
        evaluate((sp, line + 1.5 * margin), list(zip(sig, tau)))
    # an explicit tolerance overrides the default
    assert evaluate((sp, line + 1.5 * margin), list(zip(sig, tau)),
                    above_tolerance=2 * margin).case == mohr.CASE_ABOVE


COVERAGE_LOCUS = dict(c=1130.0, phi=20.0, sig=(800.0, 1500.0, 2200.0, 2900.0, 3600.0), sp=4500.0,
                      below=400.0, scatter=150.0)


def bootstrap_coverage(windows, draws, preshear_replicates=False, n_bootstrap=500, first_seed=0):
    """Fraction of seeded synthetic data sets whose bootstrap intervals (confidence 0.95) hold
    the true c, phi_lin, sigma_c, sigma_1 and ffc. Truth: the locus ``COVERAGE_LOCUS`` (c, phi)
    and its preshear point (sp, c + sp tan(phi) - below); data: per shear point (and, if asked,
    for tau_pre) ``windows`` independent normal tau samples of std ``scatter``."""
    L = COVERAGE_LOCUS
    b = math.tan(math.radians(L["phi"]))
    sig = np.array(L["sig"])
    tp = L["c"] + b * L["sp"] - L["below"]
    truth = evaluate((L["sp"], tp), [(s, L["c"] + b * s) for s in sig])
    names = ("cohesion", "phi_lin", "sigma_c", "sigma_1", "ffc")
    hits = np.zeros(len(names))
    for seed in range(first_seed, first_seed + draws):
        rng = np.random.default_rng(seed)
        samples = [L["c"] + b * s + L["scatter"] * rng.standard_normal(windows) for s in sig]
        kwargs, tau_pre = {}, tp
        if preshear_replicates:
            kwargs["preshear_replicates"] = tp + L["scatter"] * rng.standard_normal(windows)
            tau_pre = float(kwargs["preshear_replicates"].mean())
        loc = evaluate((L["sp"], tau_pre), [(s, float(x.mean())) for s, x in zip(sig, samples)],
                       replicates=samples, n_bootstrap=n_bootstrap, seed=seed, **kwargs)
        hits += [getattr(loc, f"{n}_interval")[0] <= getattr(truth, n) <= getattr(loc, f"{n}_interval")[1]
                 for n in names]
    return dict(zip(names, hits / draws))


def _within(coverage, expected, draws):
    """coverage within 3 binomial standard deviations of ``expected``."""
    return abs(coverage - expected) <= 3 * math.sqrt(expected * (1 - expected) / draws)


def test_bootstrap_intervals_cover_the_truth():
    """Studentised bootstrap, 5 samples per shear point (the hardest case of the docs table),
    600 seeded data sets (seeds 10000-10599), B = 500. Measured on four other sets of 1000
    data sets (seeds 0-999, 30000-, 40000-, 50000-; B = 500): c 0.952-0.960, phi_lin
    0.948-0.959, sigma_c 0.944-0.960, ffc 0.940-0.956, sigma_1 0.927-0.941 (pooled 0.935); the
    percentile bootstrap it replaced gave c 0.901, sigma_1 0.873 on seeds 0-999 and c 0.883,
    sigma_1 0.895 on this test's seeds. So c, phi_lin, sigma_c and ffc must lie within 3
    binomial standard deviations (2.7 points at 600 draws) of 0.95, and sigma_1 within 3 of
    its documented 0.935 (docs/homogenize.md, "Bootstrap intervals"): the bands [0.923, 0.977]
    for c and [0.905, 0.965] for sigma_1 reject the percentile's values."""
    draws = 600
    cov = bootstrap_coverage(windows=5, draws=draws, first_seed=10_000)
    for name in ("cohesion", "phi_lin", "sigma_c", "ffc"):
        assert _within(cov[name], 0.95, draws), cov
    assert _within(cov["sigma_1"], 0.935, draws), cov


@pytest.mark.slow
def test_bootstrap_intervals_cover_the_truth_with_preshear_replicates():
    """As above with 10 samples per point and the preshear tau resampled too, 800 data sets
    (seeds 20000-20799), B = 500. Measured on three other sets of 1000 (seeds 0-999 with
    B = 2000, 30000-, 40000- with B = 500): c 0.940-0.959, phi_lin 0.933-0.960, sigma_c
    0.944-0.957, ffc 0.943-0.962, sigma_1 0.929-0.938 (pooled 0.934); percentile on this test's
    seeds: c 0.915, sigma_1 0.909. Bands: 3 binomial standard deviations about 0.95, and about
    0.934 for sigma_1."""
    draws = 800
    cov = bootstrap_coverage(windows=10, draws=draws, preshear_replicates=True, first_seed=20_000)
    for name in ("cohesion", "phi_lin", "sigma_c", "ffc"):
        assert _within(cov[name], 0.95, draws), cov
    assert _within(cov["sigma_1"], 0.934, draws), cov


def common_seed_coverage(seeds, windows, offset, draws, first_seed, common=True,
                         n_bootstrap=500):
    """As :func:`bootstrap_coverage` for a yield test sheared from ``seeds`` packings: each
    packing offsets every one of its points and its tau_pre by the same normal u_p (std
    ``offset``), and adds ``windows`` samples of std ``scatter`` per point; tau_pre per packing
    is u_p plus the mean of ``windows`` samples. ``common``: evaluate with common_seeds and the
    per-packing tau_pre; else the independent two-level resampling without tau_pre replicates.
    Returns the coverage of the five quantities."""
    L = COVERAGE_LOCUS
    b = math.tan(math.radians(L["phi"]))
    sig = np.array(L["sig"])
    tp = L["c"] + b * L["sp"] - L["below"]
    truth = evaluate((L["sp"], tp), [(s, L["c"] + b * s) for s in sig])
    names = ("cohesion", "phi_lin", "sigma_c", "sigma_1", "ffc")
    hits = np.zeros(len(names))
    for seed in range(first_seed, first_seed + draws):
        rng = np.random.default_rng(seed)
        u = offset * rng.standard_normal(seeds)
        samples = [L["c"] + b * s + u[:, None] + L["scatter"] * rng.standard_normal(
            (seeds, windows)) for s in sig]
        pre = tp + u + L["scatter"] / math.sqrt(windows) * rng.standard_normal(seeds)
        kwargs = dict(preshear_replicates=pre, common_seeds=True) if common else {}
        loc = evaluate((L["sp"], float(pre.mean())),
                       [(s, float(x.mean())) for s, x in zip(sig, samples)],
                       replicates=samples, n_bootstrap=n_bootstrap, seed=seed, **kwargs)
        hits += [getattr(loc, f"{n}_interval")[0] <= getattr(truth, n)
                 <= getattr(loc, f"{n}_interval")[1] for n in names]
    return dict(zip(names, hits / draws))


def test_common_seed_bootstrap_covers_a_packing_offset_that_moves_all_points():
    """4 packings x 3 windows, a packing offset as large as the window scatter (150 Pa), 500
    data sets (seeds 60000-60299), B = 500. Measured on other sets of 1000 (seeds 0-999 and
    5000-5999; docs/homogenize.md "Bootstrap intervals"): c 0.941-0.942, phi_lin 0.939-0.949,
    sigma_c 0.938-0.954, sigma_1 0.942-0.943, ffc 0.940-0.949. Bands: 3 binomial standard
    deviations about 0.945. The independent resampling of the same data (each point's packings
    drawn on their own, tau_pre fixed) misses the common mode: sigma_1 0.70, sigma_c 0.82 on
    seeds 0-999 (200 here: below 0.85)."""
    draws = 300
    cov = common_seed_coverage(seeds=4, windows=3, offset=150.0, draws=draws, first_seed=60_000)
    for name, value in cov.items():
        assert _within(value, 0.945, draws), cov
    independent = common_seed_coverage(seeds=4, windows=3, offset=150.0, draws=200,
                                       first_seed=60_000, common=False)
    assert independent["sigma_1"] < 0.85 and independent["sigma_c"] < 0.9, independent


def test_common_seeds_need_the_same_seeds_at_every_point():
    points = [(1000.0, 900.0), (2000.0, 1300.0)]
    same = [np.full((3, 2), 900.0) + np.arange(6).reshape(3, 2),
            np.full((3, 2), 1300.0) + np.arange(6).reshape(3, 2)]
    with pytest.raises(ValueError, match="replicates"):
        evaluate((3000.0, 1800.0), points, replicates=[same[0], same[1][:2]], common_seeds=True)
    with pytest.raises(ValueError, match="preshear_replicates"):
        evaluate((3000.0, 1600.0), points, replicates=same, common_seeds=True,
                 preshear_replicates=[1800.0, 1790.0])
    locus = evaluate((3000.0, 1600.0), points, replicates=same, common_seeds=True,
                     preshear_replicates=[1600.0, 1590.0, 1610.0])
    assert "common seeds" in locus.interval_method
    # one window per seed is enough with common seeds (the seeds carry the scatter)
    single = [r[:, :1] for r in same]
    locus = evaluate((3000.0, 1600.0), points, replicates=single, common_seeds=True)
    assert locus.cohesion_interval[0] < locus.cohesion < locus.cohesion_interval[1]
    with pytest.raises(ValueError, match="replicates"):
        evaluate((3000.0, 1600.0), points, replicates=single)   # without: too few windows


def _ols(sig, tau):
    """Textbook OLS: intercept, slope, their covariance and the t factor (n - 2 dof)."""
    X = np.c_[np.ones_like(sig), sig]
    beta, rss, *_ = np.linalg.lstsq(X, tau, rcond=None)
    cov = rss[0] / (sig.size - 2) * np.linalg.inv(X.T @ X)
    return beta[0], beta[1], cov, stats.t.ppf(0.975, sig.size - 2)


def _sigma_1(c, b, P):
    """sigma_1 = s + r of the circle through P tangent to tau = c + b sigma: the smaller root s of
    the tangency quadratic (docs/physics.md section 9), with numpy.roots."""
    p = math.atan(b)
    s = np.sort(np.roots([math.cos(p) ** 2, -2 * (P[0] + c * math.sin(p) * math.cos(p)),
                          P[0] ** 2 + P[1] ** 2 - c**2 * math.cos(p) ** 2]).real)[0]
    return s + s * math.sin(p) + c * math.cos(p)


def test_cohesionless_locus_within_scatter_is_a_result():
    """A cohesionless locus (c = 0, phi = 30 deg) measured with scatter fits c = -45 Pa, its t
    interval reaching well past 0: a result, reported with its sign. sigma_c = 0 (no circle
    through the origin in compression), ffc = inf, "free flowing", status "cohesionless";
    sigma_c's interval is [0, max(0, upper end of the delta-method interval of the signed
    2 c (b + sqrt(1 + b^2)))], ffc's is [1 / (upper end of g = sigma_c* / sigma_1), inf]. The
    reference intervals are recomputed here with textbook OLS, analytic gradients for sigma_c*
    and numpy.roots for sigma_1 (central differences of step 1e-4 relative: truncation ~1e-8,
    so 1e-6 relative)."""
    b0 = math.tan(math.radians(30.0))
    sig = np.array([1000.0, 2000.0, 3000.0, 4000.0])
    tau = b0 * sig + np.array([-50.0, 20.0, 30.0, 10.0])
    P = (5000.0, b0 * 5000.0 - 500.0)
    loc = evaluate(P, list(zip(sig, tau)))
    c, b, cov, t = _ols(sig, tau)
    assert c < 0 and loc.cohesion == pytest.approx(c, rel=1e-10)
    lo, hi = c - t * math.sqrt(cov[0, 0]), c + t * math.sqrt(cov[0, 0])
    assert lo < 0 < hi and loc.cohesion_interval == pytest.approx((lo, hi), rel=1e-9)
    assert loc.sigma_c == 0.0 and loc.ffc == math.inf and loc.flowability == "free flowing"
    assert loc.cohesion_status == "cohesionless"
    assert loc.tensile_strength == pytest.approx(c / b, rel=1e-10) and loc.tensile_strength < 0
    assert loc.sigma_1 == pytest.approx(_sigma_1(c, b, P), rel=1e-10)
    k = b + math.sqrt(1 + b * b)
    grad = np.array([2 * k, 2 * c * (1 + b / math.sqrt(1 + b * b))])
    sc_hi = 2 * c * k + t * math.sqrt(grad @ cov @ grad)
    assert loc.sigma_c_interval == pytest.approx((0.0, max(0.0, sc_hi)), rel=1e-6)

    def g(cc, bb):
        return 2 * cc * (bb + math.sqrt(1 + bb * bb)) / _sigma_1(cc, bb, P)

    hc, hb = 1e-4 * abs(c), 1e-4 * b
    grad_g = np.array([(g(c + hc, b) - g(c - hc, b)) / (2 * hc), (g(c, b + hb) - g(c, b - hb)) / (2 * hb)])
    g_hi = g(c, b) + t * math.sqrt(grad_g @ cov @ grad_g)
    assert loc.ffc_interval[1] == math.inf
    assert loc.ffc_interval[0] == pytest.approx(1 / g_hi, rel=1e-6)


def test_weak_cohesion_not_resolved_keeps_its_values():
    """c = 295 Pa fitted, interval (-136, 726) Pa: sigma_c and ffc are the formulas' values, the
    status says the cohesion is not resolved, sigma_c's interval starts at 0 and ffc's ends at
    inf."""
    b = math.tan(math.radians(30.0))
    sig = np.array([1000.0, 2000.0, 3000.0, 4000.0])
    tau = 300.0 + b * sig + np.array([60.0, -80.0, -30.0, 50.0])
    loc = evaluate((5000.0, 300.0 + b * 5000.0 - 500.0), list(zip(sig, tau)))
    assert loc.cohesion > 0 and loc.cohesion_interval[0] < 0
    assert loc.cohesion_status == "cohesion not resolved"
    p = math.radians(loc.phi_lin)
    assert loc.sigma_c == pytest.approx(2 * loc.cohesion * math.tan(math.pi / 4 + p / 2), rel=1e-12)
    assert loc.ffc == pytest.approx(loc.sigma_1 / loc.sigma_c, rel=1e-12)
    assert loc.sigma_c_interval[0] == 0.0 < loc.sigma_c < loc.sigma_c_interval[1]
    assert loc.ffc_interval[0] < loc.ffc < loc.ffc_interval[1] == math.inf


def test_cohesive_locus_status_and_finite_intervals():
    r, P, pts = known_locus(1000.0, 30.0, 8000.0, 60.0, sigmas=(0.2, 0.4, 0.6, 0.8, 0.9))
    noisy = [(s, t + x) for (s, t), x in zip(pts, (20.0, -30.0, 10.0, 25.0, -15.0))]
    loc = evaluate(P, noisy)
    assert loc.cohesion_interval[0] > 0 and loc.cohesion_status == "cohesive"
    assert 0 < loc.sigma_c_interval[0] < loc.sigma_c < loc.sigma_c_interval[1]
    assert 0 < loc.ffc_interval[0] < loc.ffc < loc.ffc_interval[1] < math.inf


def test_negative_cohesion_beyond_scatter_is_rejected():
    """c = -400 Pa with 5 Pa scatter: the t interval (-444, -357) Pa lies below 0, so the points
    are not on a linear locus with tau >= 0: ValueError, as for c < 0 from two points (no
    interval, in the table of invalid inputs)."""
    b = math.tan(math.radians(30.0))
    sig = np.array([1000.0, 2000.0, 3000.0, 4000.0])
    tau = -400.0 + b * sig + np.array([6.0, -8.0, -3.0, 5.0])
    with pytest.raises(ValueError, match=r"cohesion c = -400.*interval.*below 0 beyond its scatter"):
        evaluate((5000.0, b * 5000.0 - 900.0), list(zip(sig, tau)))


def test_bootstrap_of_a_cohesionless_locus_keeps_negative_resamples():
    """Replicates about a cohesionless locus: about half the resamples have c < 0; they are
    valid (none dropped), the interval of c straddles 0, sigma_c's starts at 0, ffc's ends at
    inf, and the result survives a JSON round trip (ffc = inf written as Infinity)."""
    b = math.tan(math.radians(30.0))
    sig = np.array([1000.0, 2000.0, 3000.0, 4000.0])
    rng = np.random.default_rng(4)
    samples = [b * s + 200.0 * rng.standard_normal(12) for s in sig]
    means = [float(x.mean()) for x in samples]
    loc = evaluate((5000.0, b * 5000.0 - 500.0), list(zip(sig, means)), replicates=samples,
                   n_bootstrap=1000, seed=1)
    assert loc.cohesion_interval[0] < 0 < loc.cohesion_interval[1]
    assert loc.sigma_c_interval[0] == 0.0 and loc.ffc_interval[1] == math.inf
    assert " 0 resamples without a valid steady-state circle" in loc.interval_method
    assert loc.cohesion_status in ("cohesionless", "cohesion not resolved")
    assert YieldLocus.from_dict(json.loads(json.dumps(loc.to_dict()))) == loc


def test_circle_reaching_into_tension_leaves_phi_e_undefined():
    """Strong cohesion at a low consolidation stress: the steady-state circle (centre > 0)
    reaches into tension (sigma_2 < 0). The locus, sigma_c, sigma_1 and ffc stand; phi_e (a
    line through the origin tangent to the circle) does not exist and is None."""
    c, phi = 1500.0, 25.0
    b = math.tan(math.radians(phi))
    pts = [(s, c + b * s) for s in (600.0, 1200.0, 1800.0, 2400.0)]
    loc = evaluate((3000.0, c + b * 3000.0 - 1000.0), pts)  # sigma_2 = -242 Pa
    assert loc.sigma_2 < 0 < loc.mohr_centre and loc.phi_e is None
    assert loc.sigma_1 == pytest.approx(loc.mohr_centre + loc.mohr_radius, rel=1e-12, abs=0)
    assert loc.ffc == pytest.approx(loc.sigma_1 / loc.sigma_c, rel=1e-12, abs=0)
    assert loc.sigma_1_interval is not None
