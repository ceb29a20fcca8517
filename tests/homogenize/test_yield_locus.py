"""Yield locus against independent calculations (docs/physics.md section 9).

Tolerances: a locus built from exact points is recovered to round-off. The least-squares
line and the quadratic for the circle centre each lose a few digits to cancellation
(sums of O(1e4) Pa values, B^2 - AC), so "round-off" is taken as a relative 1e-10.
"""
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
    """Replicates z_k * s + tau_k with a fixed standardised z (mean 0, population std 1): the
    bootstrap of each point's mean then has std s / sqrt(m) exactly, so the OLS intercept has
    std s/sqrt(m) sqrt(1/n + mean^2/Sxx). Percentile half-width vs 1.96 x that: Monte-Carlo
    error of the 2.5/97.5 percentiles with B = 4000 is about 3 %, so 10 % is the tolerance."""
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
    sd_c = s / math.sqrt(m) * math.sqrt(1 / sig.size + sig.mean() ** 2 / sxx)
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


def test_bootstrap_intervals_cover_the_truth_at_the_nominal_rate():
    """Synthetic noisy yield-locus data: 5 shear points, each the mean of 20 time windows with
    normal scatter of 150 Pa. Over 300 seeds the 95 % percentile-bootstrap intervals of c and
    phi_lin must cover the truth within 3 binomial standard deviations (3.8 points) of 95 %,
    less the known small-sample shrinkage of the bootstrap of a mean ((m - 1)/m in variance:
    0.5 points at m = 20), so the accepted band is [0.907, 0.988]."""
    c, phi = 1130.0, 20.0
    b = math.tan(math.radians(phi))
    sig = np.array([800.0, 1500.0, 2200.0, 2900.0, 3600.0])
    sp = 4500.0
    tp = c + b * sp - 400.0
    seeds, windows, scatter = 300, 20, 150.0
    hits = np.zeros(2)
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        samples = [c + b * s + scatter * rng.standard_normal(windows) for s in sig]
        points = [(s, float(x.mean())) for s, x in zip(sig, samples)]
        loc = evaluate((sp, tp), points, replicates=samples, n_bootstrap=400, seed=seed)
        hits += [loc.cohesion_interval[0] <= c <= loc.cohesion_interval[1],
                 loc.phi_lin_interval[0] <= phi <= loc.phi_lin_interval[1]]
    coverage = hits / seeds
    tolerance = 3 * math.sqrt(0.95 * 0.05 / seeds)
    assert np.all(coverage >= 0.95 - tolerance - 0.005) and np.all(coverage <= 0.95 + tolerance), coverage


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
