"""The 2D Jenike split cell: geometry, servo lid in steady shear, tau / sigma of a frictional
cohesionless packing, containment, bad input.

One small cell (200 discs, kappa_s = 1e3, I = 2e-3) is built once per module and sheared once
(about 5 s of kernel time on one core after compilation); the assertions share that run.
"""

import math
import warnings

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.dem.scene import AuditWarning, Effects, Scene
from micro.scenes.jenike import ASTM_HEIGHT_RATIO, jenike_cell, jenike_measurements, set_drive
from micro.validation import ParameterError

SIGMA = 3e3                      # Pa
MODEL = table1_preset("hooke")   # k1 = k2 = kc = 1e8 N/m physical, mu = 0.5 (scaled below)
COHESIONLESS = Effects(adhesion=False, plasticity=False, friction=True, rotation=True,
                       damping=True)
N = 200


def _cell(**changes):
    options = dict(model=MODEL, sigma=SIGMA, porosity=0.18, seed=2, inertial=2e-3,
                   kappa_s=1e3, effects=COHESIONLESS)
    options.update(changes)
    return jenike_cell(N, **options)


@pytest.fixture(scope="module")
def sheared():
    cell = _cell()
    engine = cell.consolidate(cell.engine(), 60_000)
    start = cell.reading(engine)
    record = cell.travel(engine, 6.0 * cell.diameter)
    return cell.scene, cell.geometry, engine, start, record


def test_scene_builds_and_validates():
    cell = _cell()
    scene, g = cell.scene, cell.geometry
    assert cell.sigma == SIGMA and cell.scaling is g.scaling
    d = g.diameter
    area = float(np.sum(np.pi * scene.particles.radius**2)) / 0.82
    assert math.isclose(g.width, math.sqrt(area / ASTM_HEIGHT_RATIO), rel_tol=1e-9)
    assert math.isclose(g.lower_height + g.upper_height, ASTM_HEIGHT_RATIO * g.width,
                        rel_tol=1e-9)
    assert g.lower_height == g.upper_height == g.y_gap
    assert len(scene.walls) == 8
    lid = scene.walls[g.lid]
    assert lid.servo is not None and lid.servo.stress == SIGMA and lid.length == g.width
    for k in g.upper_ring:
        assert scene.walls[k].velocity == (g.drive_velocity, 0.0)
    for k in g.lower_ring:
        assert scene.walls[k].velocity == (0.0, 0.0)
    # side walls end at the split plane: lower ones below it, upper ones above it
    left_low, left_up = scene.walls[g.lower_walls[0]], scene.walls[g.upper_walls[0]]
    assert left_low.extent[1] == pytest.approx(g.y_gap) == left_up.extent[0]
    # drive: v = gamma_dot h_s with h_s = min(10 d, H); I recorded in the scaling
    assert g.shear_zone_height == pytest.approx(min(10 * d, 2 * g.y_gap))
    assert g.drive_velocity == pytest.approx(g.scaling.shear_rate * g.shear_zone_height)
    assert g.scaling.inertial_number == pytest.approx(2e-3)
    assert g.scaling.kappa_s == pytest.approx(1e3)
    # particles inside the lower/upper rings, none overlapping a wall
    x, y = scene.particles.position.T
    r = scene.particles.radius
    assert np.all(x - r >= -1e-12 * d) and np.all(x + r <= g.width * (1 + 1e-12))
    assert np.all(y - r >= -1e-12 * d)
    again = Scene.from_json(scene.to_json())
    assert again.walls[g.upper_rim].extent == scene.walls[g.upper_rim].extent


def test_consolidation_reaches_sigma_with_the_ring_at_rest(sheared):
    # tolerance 3 %: after 60,000 steps (about 1,000 contact times) at rest the lid stress has
    # settled (measured 3,000-3,001 Pa, seeds 2-5); instantaneous readings of ~20 lid contacts
    scene, g, engine, start, record = sheared
    assert start.shear_displacement == 0.0
    assert abs(start.sigma_lid / SIGMA - 1.0) < 0.03


def test_servo_holds_the_lid_stress_in_steady_shear(sheared):
    # steady window u = 2-6 d (the first ~2 d are the dilatant transient). The PI lid servo
    # (the default): measured -0.07 % on this cell, -0.90, +0.82 and -0.69 % with seeds 3-5
    # (means over 1 d of travel -3.1 to +2.9 %); tolerance 2.5 %, three times the scatter of
    # the 4-d mean over those seeds (0.75 %). Proportional only it lagged: +5.6 % here, +4.2
    # and -0.1 % with seeds 3, 4
    scene, g, engine, start, record = sheared
    u = (record["shear_displacement"] - start.shear_displacement) / g.diameter
    steady = u >= 2.0
    assert steady.sum() > 100
    sigma = record["sigma_lid"][steady].mean()
    assert abs(sigma / SIGMA - 1.0) < 0.025


def test_shear_stress_is_frictional(sheared):
    # mu = 0.5, cohesionless, rotation on: a 2D disc packing shears at an effective friction of
    # about 0.3-0.5 (measured 0.330 here, 0.378, 0.275 and 0.301 with seeds 3-5, smooth ring
    # walls, PI lid; 0.34-0.42 with the particles' law on them); the physical range 0.2-0.8 is
    # asserted. The lower ring carries the opposite x force (balance to 10 %, measured
    # 0.94-1.01: the
    # difference is the discs' inertia)
    scene, g, engine, start, record = sheared
    u = (record["shear_displacement"] - start.shear_displacement) / g.diameter
    steady = u >= 2.0
    tau = record["tau"][steady].mean()
    sigma = record["sigma_lid"][steady].mean()
    assert tau > 0
    assert 0.2 < tau / sigma < 0.8
    lower = record["lower_shear_force"][steady].mean() / g.area
    assert abs(lower / tau - 1.0) < 0.10


def test_nothing_escapes_and_no_nan(sheared):
    scene, g, engine, start, record = sheared
    s = engine.state
    assert np.isfinite(s.position).all() and np.isfinite(s.velocity).all()
    for key in ("tau", "sigma_lid", "lid_height"):
        assert np.isfinite(record[key]).all()
    reading = jenike_measurements(engine, g)
    u = reading.shear_displacement
    assert u >= 6.0 * g.diameter
    x, y = s.position.T
    lower = (y <= g.y_gap) & (x >= 0.0) & (x <= g.width)
    upper = (y >= g.y_gap) & (x >= u) & (x <= g.width + u) & (y <= reading.lid_height)
    assert np.all(lower | upper)
    # the lid stays near the filled height (dilatancy of a few per cent at most)
    assert 0.9 < reading.lid_height / (2.0 * g.y_gap) < 1.15


def test_the_walls_have_their_own_laws():
    """Default: smooth ring walls and rims (the particles' normal law without adhesion and
    friction), rough bottom and lid (the particles' law); a wall friction mu_w on request; the
    scene's JSON keeps the wall laws."""
    cohesive = table1_preset("cohesive_kc8e8")
    cell = _cell(model=cohesive, effects=Effects())
    scene, g = cell.scene, cell.geometry
    ring = g.lower_walls + g.upper_walls + (g.lower_rim, g.upper_rim)
    for k in ring:
        law = scene.walls[k].contact
        assert law.friction is None and law.normal.f0 == 0.0 and law.normal.kc == 0.0
        assert law.normal.k1 == scene.contact.normal.k1          # scaled with the particles
    for k in (g.bottom, g.lid):
        assert scene.walls[k].contact is None
    rough = _cell(model=cohesive, effects=Effects(), side_wall_friction=0.3, lid_friction=1.0)
    for k in ring:
        assert rough.scene.walls[k].contact.friction.mu_s == 0.3
    lid = rough.scene.walls[g.lid].contact
    assert lid.friction.mu_d == 1.0 and lid.normal.f0 == 0.0
    sticky = _cell(model=cohesive, effects=Effects(), side_wall_friction=None)
    assert all(sticky.scene.walls[k].contact is None for k in ring)
    again = Scene.from_json(scene.to_json())
    assert again.walls[g.upper_walls[0]].contact == scene.walls[g.upper_walls[0]].contact


def test_smooth_walls_transmit_no_tangential_force(sheared):
    """After the shear: the smooth side walls (normal +-x) carry x forces only and the rims
    (normal +-y) y forces only, exactly, while the rough lid carries a shear force and the
    side walls push (the test can fail: with the particles' law both would be non-zero)."""
    scene, g, engine, start, record = sheared
    engine.advance(1, observe=True)
    force = engine.state.wall_force
    for k in g.lower_walls + g.upper_walls:
        assert force[k, 1] == 0.0
    for k in (g.lower_rim, g.upper_rim):
        assert force[k, 0] == 0.0
    assert abs(force[g.upper_walls[0], 0]) + abs(force[g.upper_walls[1], 0]) > 0.0
    assert force[g.lid, 0] != 0.0


@pytest.fixture(scope="module")
def frictional_rings():
    """The module's cell with frictional ring walls (mu_w = 0.5), the upper ring fixed and
    floating: (geometry, {floating: (record, start reading, engine)}), 6 d of travel each."""
    out = {}
    for floating in (False, True):
        cell = _cell(side_wall_friction=0.5, floating_ring=floating)
        engine = cell.consolidate(cell.engine(), 60_000)
        start = cell.reading(engine)
        out[floating] = (cell.travel(engine, 6.0 * cell.diameter), start, engine)
    return cell.geometry, out


def test_the_floating_ring_carries_no_net_vertical_force_on_average(frictional_rings):
    """Steady window u >= 2 d. The dilating packing drags the fixed ring up through wall
    friction: mean ring force +3.7, +9.6, +4.8 and +5.8 % of the lid force (seeds 2-5, this
    cell, PI lid servo; +1.6 to +18.5 % with the proportional one). The floating ring rises
    instead, by 0.86-1.14 d (its limit is one largest diameter, 1.17 d), and carries +2.2,
    +0.95, +3.3 and +0.05 %: near the limit (seeds 2 and 4, lift 1.06 and 1.14 d) the ceiling
    holds part of it (proportional lid, which pressed the packing harder: +0.1 to +1.9 %, lift
    0.80-0.96 d; single readings scatter by 3-8 %). Asserted: |mean| < 4 % (1.2 times the
    largest measured) and below the fixed ring's; the lift never negative; every disc still
    inside the rings (the skirts close the lifted split)."""
    g, runs = frictional_rings
    means = {}
    for floating, (record, start, engine) in runs.items():
        u = (record["shear_displacement"] - start.shear_displacement) / g.diameter
        steady = u >= 2.0
        means[floating] = (record["ring_force"][steady].mean()
                           / record["normal_force"][steady].mean())
        lift = record["ring_lift"]
        if floating:
            assert lift.min() >= 0.0 and lift.max() > 0.1 * g.diameter
        else:
            assert np.all(lift == 0.0)
        reading = jenike_measurements(engine, g)
        x, y = engine.state.position.T
        lower = (y <= g.y_gap + reading.ring_lift) & (x >= 0.0) & (x <= g.width)
        shift = reading.shear_displacement
        upper = (y >= g.y_gap) & (x >= shift) & (x <= g.width + shift)
        assert np.all(lower | upper)
    assert abs(means[True]) < 0.04
    assert abs(means[True]) < means[False]


def test_set_drive_holds_and_moves_the_ring():
    cell = _cell()
    scene, g = cell.scene, cell.geometry
    engine = Engine(scene)
    set_drive(engine, g, 0.0)
    engine.advance(200)
    assert jenike_measurements(engine, g).shear_displacement == 0.0
    set_drive(engine, g, g.drive_velocity)
    engine.advance(100)
    expected = 100 * scene.dt * g.drive_velocity
    assert jenike_measurements(engine, g).shear_displacement == pytest.approx(expected)
    # the lid and the upper rim's extents moved with the ring (t = (1, 0) for normal -y)
    assert engine.state.wall_extent[g.lid, 1] == pytest.approx(expected, abs=1e-12 * g.width)


@pytest.mark.parametrize("changes, name", [
    (dict(sigma=-1.0), "sigma"),
    (dict(sigma=0.0), "sigma"),
    (dict(porosity=None), "porosity/area_fraction"),
    (dict(area_fraction=0.8), "porosity/area_fraction"),
    (dict(porosity=0.9), "porosity"),
    (dict(inertial=0.0), "inertial"),
    (dict(model="hooke"), "model"),
    (dict(side_wall_friction=-0.1), "side_wall_friction"),
    (dict(lid_friction=float("nan")), "lid_friction"),
    (dict(floating_ring=1), "floating_ring"),
    (dict(split_fraction=0.9), "split_fraction"),
])
def test_bad_input_names_the_parameter(changes, name):
    with pytest.raises(ParameterError) as info:
        _cell(**changes)
    assert info.value.name == name


def test_too_few_particles():
    with pytest.raises(ParameterError, match="n_particles") as info:
        jenike_cell(50, model=MODEL, sigma=SIGMA, porosity=0.18)
    assert "diameters" in info.value.allowed
    with pytest.raises(ParameterError, match="n_particles"):
        jenike_cell(200.5, model=MODEL, sigma=SIGMA, porosity=0.18)


def test_a_fill_that_leaves_a_preload_is_reported():
    """A dense fill (porosity 0.16 with 200 discs) cannot relax its overlaps below max_overlap;
    a plastic law would store them as a preload, so the cell says so. A fill below jamming
    (area fraction 0.74) relaxes them and stays silent."""
    with pytest.warns(AuditWarning, match="preload"):
        jenike_cell(N, model=MODEL, sigma=SIGMA, porosity=0.16, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", AuditWarning)
        jenike_cell(N, model=MODEL, sigma=SIGMA, area_fraction=0.74, seed=1)
