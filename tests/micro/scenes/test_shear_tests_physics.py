"""Physics checks of the shear cells (docs/results.md section 4): the periodic cell's steady friction does not
depend on the rate, the periodic and the Jenike cell agree on it, and the Jenike cell survives
a strongly cohesive packing sheared far below its preshear stress.

Each tolerance comes from a measurement (numbers in the test docstrings; the exploration runs
used the same protocols on other seeds and sizes). The expensive runs are module fixtures
shared by the assertions; CPU times on one core after compilation (measured): periodic cell
~60 s, cohesionless Jenike cell ~9 s, cohesive Jenike cell ~18 s; the file ~95 s.

Notation: mu = tau / sigma, the steady effective friction of a packing of discs with contact
friction 0.5; I the inertial number; d the mean diameter.
"""

import math

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.dem.layout import ServoColumn
from micro.dem.scene import Effects
from micro.scenes.jenike import jenike_cell, jenike_measurements
from micro.scenes.periodic_shear import periodic_shear_cell, shear_record, with_normal_stress
from micro.scenes.scaling import inertial_number

SIGMA = 3e3                                  # Pa
HOOKE = table1_preset("hooke", f0=0.0)       # mu = 0.5, k = 1e8 N/m physical (scaled below)
COHESIONLESS = Effects(adhesion=False, plasticity=False, friction=True, rotation=True,
                       damping=True)

# ---- periodic cell: one packing, sheared to steady flow, then two rates from the same state --
# 1200 discs (about 35 x 35 d): in cells of 300-400 discs tau/sigma wanders by +-0.04 over
# 0.05-0.1 of strain (measured; the standard error of a 0.3-strain mean was 0.02-0.03), in
# 1200-1600 discs the wandering is several times smaller. Starting at the area fraction of steady
# flow (0.810-0.818 measured, the default 0.82 is denser and dilates over ~0.3 of strain) the
# transient of tau/sigma is over after ~0.07 of strain (measured).
PERIODIC = dict(particles=1200, area_fraction=0.815, seed=2)
PREP_STRAIN = 0.1      # at I = 1e-3, from the random packing to steady flow
FAST_STRAIN = 0.15     # measured at I = 1e-3 (9.6e4 steps per 0.1 strain)
SLOW_STRAIN = 0.1      # measured at I = 3e-4 (3.3 times the steps per strain)
SAMPLE_STRAIN = 0.002
BLOCK_STRAIN = 0.025   # block means: the block standard error is flat from 0.02 to 0.05 strain


def _shear_periodic(engine, strain):
    """Shear a Lees-Edwards engine by ``strain``; the record of shear_record (SI)."""
    rate = engine.scene.lees_edwards.shear_rate
    per_strain = 1.0 / (rate * engine.scene.dt)
    series = engine.run(int(round(strain * per_strain)),
                        sample_every=max(int(round(SAMPLE_STRAIN * per_strain)), 1))
    return shear_record(series, rate)


def steady_friction(record, strain):
    """Mean tau/sigma of a steady record of ``strain`` and its standard error from block means
    of BLOCK_STRAIN (the blocks are longer than the correlation of the samples)."""
    ratio = record["tau"] / record["sigma"]
    blocks = np.array([b.mean() for b in np.array_split(ratio,
                                                        int(round(strain / BLOCK_STRAIN)))])
    return float(blocks.mean()), float(blocks.std(ddof=1) / math.sqrt(blocks.size))


@pytest.fixture(scope="module")
def periodic_runs():
    cell = periodic_shear_cell(HOOKE, sigma=SIGMA, inertial=1e-3, effects=COHESIONLESS,
                               **PERIODIC)
    fast = Engine(cell.scene)
    _shear_periodic(fast, PREP_STRAIN)
    slow = with_normal_stress(fast, SIGMA, shear_rate=0.3 * cell.scaling.shear_rate)
    particles = cell.scene.particles
    rates = {name: inertial_number(engine.scene.lees_edwards.shear_rate,
                                   particles.mean_diameter, particles.density, SIGMA)
             for name, engine in (("fast", fast), ("slow", slow))}
    return {"fast": _shear_periodic(fast, FAST_STRAIN),
            "slow": _shear_periodic(slow, SLOW_STRAIN), "inertial": rates}


@pytest.mark.slow
def test_periodic_steady_friction_does_not_depend_on_the_rate(periodic_runs):
    """Steady tau/sigma of cohesionless mu = 0.5 discs at I = 1e-3 and I = 3e-4 agree.

    Both rates continue the same steadily flowing packing (1200 discs, 0.1 strain at I = 1e-3);
    mu is the mean over 0.15 (I = 1e-3) and 0.1 (I = 3e-4) of strain, its standard error from
    block means of 0.025 strain. Measured on this cell (seed 2): 0.282 +- 0.016 and
    0.288 +- 0.009; the same protocol on seed 3: 0.288 +- 0.013 and 0.296 +- 0.015; on seed 1
    (other starts) 0.297 +- 0.009 / 0.277 +- 0.003 (default area fraction 0.82, 0.15 strain of
    preparation) and 0.266 +- 0.013 / 0.292 +- 0.010 (area fraction 0.80). The differences
    (-0.006, -0.008, +0.020, -0.026) change sign, are 0.3-2.2 combined standard errors and
    scatter by 0.019 between runs: the absolute bound 0.06 is 3 times that scatter (the mu(I)
    law predicts ~0.002 between these rates, far below the resolution). Each standard error is
    below 0.03 (measured 0.003-0.016, the target 0.02 met in all runs). Both values lie in the
    quasi-static range of 2D discs with mu = 0.5 (0.25-0.3 in the literature; measured here
    0.266-0.297 over all runs, also 0.261 +- 0.011 over 1.3 strain of 400 discs and
    0.277 +- 0.004 over 0.35 strain of 1600 discs), asserted as 0.23-0.35. The servo holds
    sigma_yy to 0.03 % on average (measured 3000.0-3000.9 Pa), asserted to 1 %."""
    fast, slow = periodic_runs["fast"], periodic_runs["slow"]
    assert periodic_runs["inertial"]["fast"] == pytest.approx(1e-3, rel=0.01)
    assert periodic_runs["inertial"]["slow"] == pytest.approx(3e-4, rel=0.01)
    mu_fast, error_fast = steady_friction(fast, FAST_STRAIN)
    mu_slow, error_slow = steady_friction(slow, SLOW_STRAIN)
    combined = math.hypot(error_fast, error_slow)
    message = (mu_fast, error_fast, mu_slow, error_slow)
    assert 0.0 < error_fast < 0.03 and 0.0 < error_slow < 0.03, message
    assert abs(mu_fast - mu_slow) < 3.0 * combined, message
    assert abs(mu_fast - mu_slow) < 0.06, message
    for mu in (mu_fast, mu_slow):
        assert 0.23 < mu < 0.35, message
    for record in (fast, slow):
        assert np.all(np.isfinite(record["tau"]))
        assert record["sigma"].mean() == pytest.approx(SIGMA, rel=0.01)


# ---- Jenike cell, cohesionless: the same material as the periodic cell ----------------------
JENIKE_N = 200
JENIKE_TRAVEL = 6.0   # d; the first 2 d are the dilatant transient (peak)


@pytest.fixture(scope="module")
def jenike_cohesionless():
    cell = jenike_cell(JENIKE_N, model=HOOKE, sigma=SIGMA, porosity=0.18, seed=2,
                       inertial=1e-3, kappa_s=1e3, effects=COHESIONLESS)
    engine = cell.consolidate(cell.engine(), 60_000)
    start = cell.reading(engine)
    record = cell.travel(engine, JENIKE_TRAVEL * cell.diameter)
    return cell.geometry, start, record


@pytest.mark.slow
def test_jenike_and_periodic_cells_agree_on_the_steady_friction(jenike_cohesionless,
                                                               periodic_runs):
    """Jenike tau/sigma_lid (mean tau over u = 2-6 d divided by the mean lid stress there) of the
    same cohesionless mu = 0.5 material at 3 kPa and I = 1e-3 against the periodic cell's steady
    mu at I = 1e-3.

    Measured: the split cell reads higher. With the smooth ring walls (the default since the
    wall laws): Jenike 0.430 (this cell, seed 2), 0.347 and 0.316 (seeds 3, 4; 200 discs),
    ratios 1.11-1.52 to the periodic mean (this pair 0.430 / 0.282 = 1.52). With the particles'
    law (mu = 0.5) on the ring walls, before: 0.406, 0.341, 0.391 (block standard errors
    0.03-0.04 over 0.5 d of travel) and 0.362 for 800 discs (W = 46 d), ratios 1.20-1.44;
    the periodic cell gives 0.266-0.297 (mean 0.284 over four runs). So wall friction on the
    rings does not explain it (as the wall forces had said: the side walls' vertical friction
    added 2.5 % to the normal force on the split plane). What is left (not separated here): the
    band forced between two rigid rings, the rims at the split, and a band still dilating (lid
    rising by ~0.2 % of H per d of travel after 2 d in the 800-disc cell). The tolerance is the
    ratio 1.32 +- 3 x its scatter 0.12 measured with the walls before (Jenike and periodic
    scatter combined), i.e. 1.0-1.7, which also covers the smooth-wall ratios: the split cell
    reads at least the wall-free value and less than 1.7 times it. The 25 % agreement one might
    hope for does not hold in cells of this size."""
    geometry, start, record = jenike_cohesionless
    u = (record["shear_displacement"] - start.shear_displacement) / geometry.diameter
    steady = u >= 2.0
    assert steady.sum() > 100
    mu_jenike = record["tau"][steady].mean() / record["sigma_lid"][steady].mean()
    mu_periodic, _ = steady_friction(periodic_runs["fast"], FAST_STRAIN)
    assert 1.0 < mu_jenike / mu_periodic < 1.7, (mu_jenike, mu_periodic)


# ---- Jenike cell, hard case: strong cohesion, sheared at a tenth of the preshear stress -----

def largest_overlaps(engine):
    """Largest disc-disc and disc-wall overlap [m] of the current state (from the Verlet lists;
    a finite wall counts only where the disc centre projects into its current extent)."""
    s = engine.state
    gap = s.position[s.pair_i] - s.position[s.pair_j]
    pair = np.max(s.radius[s.pair_i] + s.radius[s.pair_j] - np.hypot(gap[:, 0], gap[:, 1]),
                  initial=0.0)
    normal, x = s.wall_normal[s.wall_w], s.position[s.wall_i]
    distance = np.sum(normal * x, axis=1) - s.wall_offset[s.wall_w]
    along = -normal[:, 1] * x[:, 0] + normal[:, 0] * x[:, 1]
    extent = s.wall_extent[s.wall_w]
    inside = (extent[:, 0] == 0.0) | ((along >= extent[:, 1]) & (along <= extent[:, 2]))
    wall = np.max(np.where(inside, s.radius[s.wall_i] - distance, 0.0), initial=0.0)
    return float(pair), float(wall)


def test_with_normal_stress_continues_the_jenike_run_and_sets_the_new_target():
    """JenikeCell.with_normal_stress is exact: at the same stress it continues bit-identically;
    a new stress lands in the lid servo's target force F* = sigma W L_z."""
    cell = jenike_cell(JENIKE_N, model=HOOKE, sigma=SIGMA, porosity=0.18, seed=2,
                       inertial=2e-3, effects=COHESIONLESS)
    scene, geometry = cell.scene, cell.geometry
    engine = cell.engine()
    engine.advance(300)
    same = cell.with_normal_stress(engine, SIGMA)
    low = cell.with_normal_stress(engine, 300.0)
    engine.advance(500)
    same.advance(500)
    assert np.array_equal(engine.state.position, same.state.position)
    assert np.array_equal(engine.state.wall_offset, same.state.wall_offset)
    target = low.state.servo_target[geometry.lid]
    assert target == pytest.approx(300.0 * geometry.width * geometry.thickness, rel=1e-12)
    assert low.state.step == 300 and low.scene.dt == scene.dt


COHESIVE_LOW = 0.1 * SIGMA        # Pa
PRESHEAR_TRAVEL = 3.0             # d at sigma_pre
LOW_TRAVEL = 3.0                  # d at sigma_pre / 10
#: the PI run's travel at sigma_pre / 10 [d] and where its steady window starts: the servo's
#: time-mean error is read over u = 2-5 d, after the dilation rate has settled
SERVO_TRAVEL = 5.0
SERVO_STEADY_FROM = 2.0


def _integral(engine, geometry):
    """(I [N], step) of the lid servo's integral term and the engine's step count."""
    return float(engine.state.wall_servo[geometry.lid, ServoColumn.INTEGRAL]), engine.state.step


def _time_mean_error(start, end, engine, geometry, stress):
    """The lid servo's time-mean force error over every step between two :func:`_integral`
    readings, relative to its target F* = ``stress`` W L_z then: the integral term adds
    g_i (F* - F) at each step
    (docs/dem.md; the speed limit held none of these runs in the error's direction, since
    the mean over every 10th step agreed with it to 1e-4), so mean(F* - F) / F* =
    (I_end - I_start) / (g_i N F*) exactly; the sampled readings only estimate it."""
    (i0, n0), (i1, n1) = start, end
    gain = engine.state.wall_servo[geometry.lid, ServoColumn.INTEGRAL_GAIN]
    return (i1 - i0) / (gain * (n1 - n0) * stress * geometry.area)


def _far_below(lid_integral_gain, low_travel):
    """kc = 8e8 N/m preset (f0 = 5 nN, all effects on), 200 discs at I = 2e-3: consolidated and
    presheared at 3 kPa, lid stress cut to 300 Pa, 20,000 steps (~400 t_c) at rest, sheared by
    ``low_travel`` d. I = 2e-3 as in test_jenike.py: cheaper and harder on the servo than 1e-3
    (its lag grows with the dilation rate). The servo's integral term is read after 1 d of
    preshear, at its end, after SERVO_STEADY_FROM d at 300 Pa and at the end
    (``integrals``)."""
    cell = jenike_cell(JENIKE_N, model=table1_preset("cohesive_kc8e8"), sigma=SIGMA,
                       porosity=0.18, seed=2, inertial=2e-3, kappa_s=1e3,
                       lid_integral_gain=lid_integral_gain)
    geometry = cell.geometry
    engine = cell.consolidate(cell.engine(), 60_000)
    first = cell.travel(engine, 1.0 * geometry.diameter)
    integrals = [_integral(engine, geometry)]
    rest = cell.travel(engine, (PRESHEAR_TRAVEL - 1.0) * geometry.diameter)
    pre = {key: np.concatenate([first[key], rest[key]]) for key in first}
    integrals.append(_integral(engine, geometry))
    pre_overlaps = largest_overlaps(engine)
    low = cell.consolidate(cell.with_normal_stress(engine, COHESIVE_LOW), 20_000)
    relaxed = cell.reading(low)
    records, overlaps = [], []
    for k in range(int(2 * low_travel)):
        records.append(cell.travel(low, 0.5 * geometry.diameter))
        overlaps.append(largest_overlaps(low))
        if k == int(2 * SERVO_STEADY_FROM) - 1:
            integrals.append(_integral(low, geometry))
    integrals.append(_integral(low, geometry))
    record = {key: np.concatenate([r[key] for r in records]) for key in records[0]}
    return {"geometry": geometry, "pre": pre, "pre_overlaps": pre_overlaps, "engine": low,
            "relaxed": relaxed, "record": record, "overlaps": np.array(overlaps),
            "integrals": integrals}


@pytest.fixture(scope="module")
def cohesive_far_below():
    """The run of :func:`_far_below` with the Jenike cell's default lid servo (PI), SERVO_TRAVEL
    d at 300 Pa."""
    return _far_below(None, SERVO_TRAVEL)


@pytest.fixture(scope="module")
def cohesive_far_below_proportional():
    """The same run with the lid servo proportional only (``lid_integral_gain=0``)."""
    return _far_below(0.0, LOW_TRAVEL)


@pytest.mark.slow
def test_cohesive_jenike_far_below_the_preshear_does_not_explode(cohesive_far_below):
    """No explosion: finite state, every disc inside its ring and below the lid, the lid below
    twice the filled height H (the ring walls reach 2.5 H), overlaps bounded.

    Measured on this cell (seed 2, I = 2e-3, 3 d at 3 kPa, then 5 d at 300 Pa; smooth ring
    walls; the PI lid servo): lid at 1.26 H after the preshear, at most 1.68 H after 3 d at
    300 Pa and 1.79 H after 5 d (proportional servo, 3 d, whose lid runs 3 times the target
    there: 1.23 and 1.43 H). Largest
    overlaps 0.043 d (disc-disc) and 0.122 d (disc-wall) at the end of the preshear, at most
    0.050 and 0.108 d at 300 Pa (proportional: 0.033, 0.034, 0.054, 0.036 d). Large but bounded,
    and not an instability, nor the lid servo's doing: the largest disc-wall overlap sits on the
    driving upper-left ring wall (seeds 2-5, every 0.5 d of travel: 0.12, 0.045, 0.052, 0.088 d
    with the proportional servo, 0.123, 0.127, 0.072, 0.023 d with the PI servo), where the
    drive force of a material with tau ~ 2 sigma_pre goes through a ring only H / 2 = 4 d high
    and the plastic wall contact (the particles' normal law) flattens; at kappa_s = 1e3 such
    forces are a few per cent of d of elastic overlap (the periodic cell with the same law,
    stress and kappa_s has no such wall and stays at 1.0-1.4 % d). The bound 0.15 d is 1.2 times
    the largest value measured in any of these runs; an explosion shows as tens of per cent or
    NaN.

    Physics: cohesion raises tau/sigma at the low stress above its preshear value
    (tau = c + sigma tan phi): measured 1.34 at 3 kPa and 5.40 at 300 Pa here (proportional:
    1.21 and 3.25)."""
    c = cohesive_far_below
    g, engine, record = c["geometry"], c["engine"], c["record"]
    s = engine.state
    assert np.isfinite(s.position).all() and np.isfinite(s.velocity).all()
    assert np.isfinite(s.omega).all()
    for key in ("tau", "sigma_lid", "lid_height", "shear_displacement"):
        assert np.isfinite(record[key]).all()
    reading = jenike_measurements(engine, g)
    u = reading.shear_displacement
    x, y = s.position.T
    lower = (y <= g.y_gap) & (x >= 0.0) & (x <= g.width)
    upper = (y >= g.y_gap) & (x >= u) & (x <= g.width + u) & (y <= reading.lid_height)
    assert np.all(lower | upper)
    height = 2.0 * g.y_gap
    assert np.all(record["lid_height"] < 2.0 * height), record["lid_height"].max() / height
    largest = max(max(c["pre_overlaps"]), float(c["overlaps"].max()))
    assert largest < 0.15 * g.diameter, largest / g.diameter
    pre, travel = c["pre"], record["shear_displacement"] - c["relaxed"].shear_displacement
    late_pre = pre["shear_displacement"] >= (PRESHEAR_TRAVEL - 2.0) * g.diameter
    ratio_pre = pre["tau"][late_pre].mean() / pre["sigma_lid"][late_pre].mean()
    late = travel >= 1.0 * g.diameter
    ratio_low = record["tau"][late].mean() / record["sigma_lid"][late].mean()
    assert ratio_low > ratio_pre > 0.0, (ratio_low, ratio_pre)


@pytest.mark.slow
def test_cohesive_jenike_lid_servo_stays_stable_far_below_the_preshear(cohesive_far_below):
    """The lid servo stays stable at a tenth of the preshear stress: the mean over each 1 d of
    travel stays compressive and below sigma_pre / 2 (measured 314, 310, 307, 292 and 343 Pa
    here; the proportional servo's 1,222, 906 and 892 Pa over its 3 d)."""
    c = cohesive_far_below
    g, record = c["geometry"], c["record"]
    travel = (record["shear_displacement"] - c["relaxed"].shear_displacement) / g.diameter
    for start in np.arange(0.0, SERVO_TRAVEL - 0.5, 1.0):
        window = (travel >= start) & (travel < start + 1.0)
        assert 0.0 < record["sigma_lid"][window].mean() < 0.5 * SIGMA, start


@pytest.mark.slow
def test_the_lid_servo_holds_the_preshear_and_a_tenth_of_it(cohesive_far_below):
    """The PI lid servo (the default) holds 3 kPa and 300 Pa within 1 % in steady shear of this
    dilating cohesive packing. Time means over every step (from the integral term,
    :func:`_time_mean_error`): 3 kPa over the last 2 d of the preshear, 300 Pa over u = 2-5 d
    (after 2 d at 300 Pa, when the dilation rate has settled). Measured, the lid's mean stress
    above the target (seeds 2-5, a script with this run's steps but 1 d chunks at 300 Pa): 3 kPa
    -0.12, -0.07, -0.03, +0.09 %; 300 Pa over u = 2-5 d -0.01, -0.36, -0.07, +0.28 % (-0.12 and
    +0.18 % in this test's run), against +1.02, -0.32, -0.01, +0.40 % over u = 1-3 d, where the
    integral still lags a dilation rate that changes (I = -6 to -14 F* there, the proportional
    servo's lag). So the bound 1 % is about three times the largest measured |error|. The
    sampled readings (50 per d) only estimate these means: over seeds 2-5 -0.3 to +0.4 % at
    3 kPa and -1.1 to +6.1 % at 300 Pa (u >= 1 d; the lid force of ~20 contacts swings by tens
    of per cent; +4.4 % here), held to 3 % and 10 %."""
    c = cohesive_far_below
    g, record, pre, (i1, i2, i3, i4) = c["geometry"], c["record"], c["pre"], c["integrals"]
    engine = c["engine"]
    assert abs(_time_mean_error(i1, i2, engine, g, SIGMA)) < 0.01
    assert abs(_time_mean_error(i3, i4, engine, g, COHESIVE_LOW)) < 0.01
    late_pre = pre["shear_displacement"] >= (PRESHEAR_TRAVEL - 2.0) * g.diameter
    assert pre["sigma_lid"][late_pre].mean() == pytest.approx(SIGMA, rel=0.03)
    travel = (record["shear_displacement"] - c["relaxed"].shear_displacement) / g.diameter
    assert record["sigma_lid"][travel >= 1.0].mean() == pytest.approx(COHESIVE_LOW, rel=0.10)


@pytest.mark.slow
def test_the_proportional_lid_servo_lags_the_dilating_packing(cohesive_far_below_proportional):
    """Why the integral term is the default: proportional only, the lid lags the dilating packing
    by k_wall tau v_dil, several times F* at a low target. Mean lid stress over seeds 2-5
    (readings, u = 1-3 d): +25 to +40 % at 3 kPa and 853-1,329 Pa at 300 Pa (+26.8 % and 910 Pa
    here), so at least +10 % and twice the target are asserted."""
    c = cohesive_far_below_proportional
    g, record, pre = c["geometry"], c["record"], c["pre"]
    late_pre = pre["shear_displacement"] >= (PRESHEAR_TRAVEL - 2.0) * g.diameter
    assert pre["sigma_lid"][late_pre].mean() > 1.1 * SIGMA
    travel = (record["shear_displacement"] - c["relaxed"].shear_displacement) / g.diameter
    assert record["sigma_lid"][travel >= 1.0].mean() > 2.0 * COHESIVE_LOW
