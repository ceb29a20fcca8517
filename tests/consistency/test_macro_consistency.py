"""Cross-scale consistency: DEM-like yield-locus data against the FEM Mohr-Coulomb split box.

The locus objects are built here (duck typing, the attribute names of
``homogenize.yield_locus.evaluate``); macro never imports homogenize.
"""
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from macro.consistency import check_consistency, continuum_parameters, write_report
from macro.materials import davis_shear_strength
from macro.shear_cell import SplitBox

# Coarse box for the tests: the FEM limit is +2.8 % to +3.5 % above the exact continuum value at
# ny = 4 (python -m macro.verify), so the stated FEM allowance is 5 %.
BOX = SplitBox(3.0, 1.0, 4)
FEM_TOL = 0.05


@dataclass
class Locus:
    cohesion: float
    phi_lin: float
    shear_points: list
    dilatancy_angle: float | None = None
    tau_interval: list | None = None


@pytest.mark.parametrize("c_h, phi_h, psi", [(1000.0, 25.0, 0.0), (1000.0, 25.0, 10.0), (500.0, 35.0, 5.0),
                                             (0.0, 30.0, 0.0), (800.0, 20.0, 20.0)])
def test_davis_inversion_reproduces_the_horizontal_plane_locus(c_h, phi_h, psi):
    p = continuum_parameters(c_h, phi_h, psi)
    sigma = np.linspace(0.0, 5000.0, 11)
    tau = davis_shear_strength(sigma, p.c, p.phi, p.psi)
    # closed-form inversion: exact up to round-off
    assert np.allclose(tau, c_h + sigma * math.tan(math.radians(phi_h)), rtol=1e-12, atol=1e-9)
    assert p.phi >= phi_h and p.psi <= p.phi


def test_without_dilatancy_the_flow_is_associated():
    p = continuum_parameters(1000.0, 25.0, None)
    assert (p.c, p.phi, p.psi) == (1000.0, 25.0, 25.0)
    assert "associated" in p.interpretation


@pytest.mark.parametrize("args, words", [((1000.0, 25.0, 40.0), "dilatancy_angle = 40.0"),
                                         ((-5.0, 25.0, None), "cohesion = -5.0"),
                                         ((100.0, 95.0, None), "phi_lin = 95.0"),
                                         ((100.0, 0.0, 5.0), "psi = 0")])
def test_bad_locus_parameters(args, words):
    with pytest.raises(ValueError, match=words):
        continuum_parameters(*args)


def _mc_points(c_h, phi_h, sigmas, rng, noise=0.01):
    tau = [c_h + s * math.tan(math.radians(phi_h)) for s in sigmas]
    return [(s, t * (1 + noise * rng.uniform(-1, 1))) for s, t in zip(sigmas, tau)]


def test_passes_when_the_data_follow_mohr_coulomb(tmp_path):
    rng = np.random.default_rng(4)
    pts = _mc_points(1000.0, 25.0, [1000.0, 2000.0, 3000.0], rng)
    ci = [(t * 0.96, t * 1.04) for _, t in pts]        # a DEM 95 % interval of +-4 %
    report = check_consistency(Locus(1000.0, 25.0, pts, tau_interval=ci), box=BOX, n_steps=15,
                               fem_tolerance=FEM_TOL)
    assert report.passed
    assert "tau_interval" in report.tolerance_source
    for p in report.points:
        assert p.passed and p.margin > 0 and p.band_at_gap and p.completed
        assert abs(p.deviation) / p.tau_dem < 0.05
    files = write_report(report, tmp_path)
    data = json.loads(files["json"].read_text())
    assert data["passed"] is True and len(data["tau_limit"]) == 3
    assert files["png"].stat().st_size > 10_000


def test_passes_with_a_measured_dilatancy_and_a_stated_tolerance():
    rng = np.random.default_rng(5)
    pts = _mc_points(1000.0, 25.0, [1500.0, 3000.0], rng)
    report = check_consistency(Locus(1000.0, 25.0, pts, dilatancy_angle=10.0), box=BOX, n_steps=15,
                               rel_tolerance=0.03, fem_tolerance=FEM_TOL)
    assert report.parameters.psi == 10.0 and report.parameters.phi > 25.0    # Davis: phi > phi_h
    assert "relative tolerance 0.03" in report.tolerance_source
    assert report.passed, [(p.deviation, p.margin) for p in report.points]


def test_fails_when_the_data_do_not_follow_mohr_coulomb():
    # a strongly curved locus tau = k sqrt(sigma), linearised by least squares as a DEM fit would be
    sigmas = np.array([250.0, 1000.0, 2500.0, 5000.0])
    taus = 40.0 * np.sqrt(sigmas)
    slope, intercept = np.polyfit(sigmas, taus, 1)
    locus = Locus(float(intercept), math.degrees(math.atan(slope)), list(zip(sigmas, taus)),
                  tau_interval=[(0.98 * t, 1.02 * t) for t in taus])
    report = check_consistency(locus, box=BOX, n_steps=15, fem_tolerance=FEM_TOL)
    assert not report.passed
    failed = [p for p in report.points if not p.passed]
    assert failed and all(p.margin < 0 for p in failed)
    # the FEM still reproduces its own (linear) continuum: the failure is the data, not the solver
    for p in report.points:
        assert abs(p.fem_discretisation_error) < FEM_TOL
        assert p.band_at_gap
