"""The periodic simple-shear cell and the shear-test protocol on it (small, fast cells).

Cells of 100 discs at kappa_s = 1e3 and I = 1e-2 (5e4 steps per unit strain) keep each test to
a few seconds; the quasi-static checks that need I <= 1e-3 say so."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.dem.scene import AuditWarning, Effects
from micro.scenes.periodic_shear import periodic_shear_cell, shear_record
from micro.scenes.protocol import steady_state
from micro.scenes.yield_test import yield_test
from micro.validation import ParameterError

SIGMA = 3e3  # Pa


def steady_friction(cell, strain=0.6):
    """Mean tau/sigma over the second half of a run of ``strain`` and its standard error from
    10 block means (blocks of 0.03 strain are longer than the correlation of the samples)."""
    engine = Engine(cell.scene)
    steps = int(strain / (cell.scene.lees_edwards.shear_rate * cell.scene.dt))
    series = engine.run(steps, sample_every=steps // 120)
    record = shear_record(series, cell.scene.lees_edwards.shear_rate)
    late = record["strain"] >= 0.5 * strain
    ratio = record["tau"][late] / record["sigma"][late]
    blocks = np.array([block.mean() for block in np.array_split(ratio, 10)])
    return blocks.mean(), blocks.std(ddof=1) / np.sqrt(blocks.size), record


def test_frictionless_cohesionless_discs_have_small_friction_and_adhesion_raises_it():
    """Frictionless, cohesionless discs carry a steady tau/sigma of about 0.1 from geometry alone
    (e.g. Peyneau & Roux 2008: 0.10 for frictionless spheres in the quasi-static limit; 2D discs
    are similar); at I = 1e-2 with 100 discs we accept 0.04-0.2, well below the frictional value
    (~0.3 for mu = 0.5). Switching on adhesion with a granular Bond number of about 5 raises tau
    at the same sigma by more than 3 standard errors of the two steady means."""
    frictionless = periodic_shear_cell(table1_preset("hooke", f0=0.0), sigma=SIGMA,
                                       particles=100, seed=4, inertial=1e-2,
                                       effects=Effects(adhesion=False, friction=False,
                                                       rotation=False))
    mu_frictionless, error_frictionless, _ = steady_friction(frictionless)
    assert 0.04 < mu_frictionless < 0.2, mu_frictionless
    # f0 = 1.5e-7 N against a typical contact force sigma d L_z = 2.7e-8 N (Bo ~ 5.5)
    adhesive = periodic_shear_cell(table1_preset("hooke", f0=1.5e-7), sigma=SIGMA, particles=100,
                                   seed=4, inertial=1e-2,
                                   effects=Effects(adhesion=True, friction=False,
                                                   rotation=False, plasticity=False))
    mu_adhesive, error_adhesive, record = steady_friction(adhesive)
    scatter = np.hypot(error_frictionless, error_adhesive)
    assert mu_adhesive - mu_frictionless > 3 * scatter, (mu_adhesive, mu_frictionless, scatter)
    assert np.all(np.isfinite(record["tau"]))


def test_yield_test_protocol_gives_a_locus_below_the_preshear():
    cell = periodic_shear_cell(table1_preset("hooke", f0=0.0), sigma=SIGMA, particles=100,
                               seed=1, inertial=1e-2, effects=Effects(adhesion=False))
    result = yield_test(cell, [1e3, 2e3], executor=ThreadPoolExecutor(2))
    sigma_pre, tau_pre = result.preshear
    # the height servo holds sigma_pre within 10 % over the steady window of 100 discs
    assert sigma_pre == pytest.approx(SIGMA, rel=0.1)
    assert 0.15 < tau_pre / sigma_pre < 0.6  # frictional discs, mu = 0.5
    sigmas = np.array([p.sigma for p in result.points])
    taus = np.array([p.tau for p in result.points])
    np.testing.assert_allclose(sigmas, [1e3, 2e3], rtol=0.1)
    assert np.all(np.diff(taus) > 0) and np.all(taus < tau_pre)
    # cohesionless: the line through the points passes near the origin (|c| < 0.3 tau_pre)
    slope, intercept = np.polyfit(sigmas, taus, 1)
    assert abs(intercept) < 0.3 * tau_pre and 0.1 < slope < 0.8
    assert steady_state(result.preshear_record["strain"], result.preshear_record["tau"],
                        window=0.2, tolerance=0.03).reached
    assert result.scaling["kappa_s"] == 1e3


def test_strong_cohesion_far_below_the_preshear_stays_stable():
    """Hard case: the kc = 8e8 N/m preset with f0 = 50 nN (Bond number ~2), sheared at a tenth
    of the preshear stress: no explosion, the servo holds the low stress."""
    cell = periodic_shear_cell(table1_preset("cohesive_kc8e8", f0=5e-8), sigma=SIGMA,
                               particles=100, seed=2, inertial=1e-2)
    result = yield_test(cell, [300.0], executor=ThreadPoolExecutor(1), failure_strain=0.2)
    point = result.points[0]
    assert np.isfinite(point.tau) and point.tau > 0
    # cohesion: tau stays well above the cohesionless tau/sigma ~ 0.3 at this low stress
    assert point.tau > point.sigma
    assert point.sigma == pytest.approx(300.0, rel=0.25)


@pytest.mark.parametrize("kwargs, name", [
    (dict(sigma=-1.0), "sigma"),
    (dict(particles=4), "particles"),
    (dict(area_fraction=0.99), "area_fraction"),
])
def test_cell_rejects_bad_input(kwargs, name):
    options = dict(sigma=SIGMA, particles=64)
    options.update(kwargs)
    with pytest.raises(ParameterError) as info:
        periodic_shear_cell(table1_preset("hooke"), **options)
    assert info.value.name == name


def test_the_time_step_follows_steps_per_contact():
    """dt = t_c / N_c: the cell of N_c = 20 steps 2.5 times as far as the default N_c = 50
    (and says that it is coarser than the stable-step rule)."""
    default = periodic_shear_cell(table1_preset("hooke"), sigma=SIGMA, particles=64)
    with pytest.warns(AuditWarning, match="steps_per_contact = 20"):
        coarse = periodic_shear_cell(table1_preset("hooke"), sigma=SIGMA, particles=64,
                                     steps_per_contact=20)
    assert coarse.scene.dt == pytest.approx(2.5 * default.scene.dt, rel=1e-12)
    with pytest.raises(ParameterError, match="steps_per_contact"):
        periodic_shear_cell(table1_preset("hooke"), sigma=SIGMA, particles=64,
                            steps_per_contact=0.0)


def test_shear_points_must_lie_below_the_preshear_stress():
    cell = periodic_shear_cell(table1_preset("hooke"), sigma=SIGMA, particles=64)
    with pytest.raises(ParameterError, match="< sigma_pre"):
        yield_test(cell, [4e3])

