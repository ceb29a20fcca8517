"""Plane-strain biaxial test: closed-form strength and slopes (smooth platens), rough platens, input checks.

Material: c = 1000 Pa, E = 1e6 Pa, nu = 0.3, sigma_3 = 3000 Pa unless stated; ny = 4, default axial
strain (3 sigma_1_closed / E') in 30 steps.
"""
import json
import math

import meshio
import numpy as np
import pytest

import macro
from macro.biaxial import BiaxialSpecimen, default_axial_strain, run_biaxial
from macro.io import write_vtk
from macro.materials import MohrCoulomb

E, NU = 1e6, 0.3
E_PLANE = E / (1.0 - NU ** 2)
ASSOCIATED = MohrCoulomb(1000.0, 30.0, 30.0, E, NU)
SMOOTH4 = BiaxialSpecimen(ny=4)

CASES = {
    "associated": (ASSOCIATED, 3000.0),
    "psi=0": (MohrCoulomb(1000.0, 30.0, 0.0, E, NU), 3000.0),
    "tresca": (MohrCoulomb(1000.0, 0.0, 0.0, E, NU), 3000.0),
    "unconfined": (ASSOCIATED, 0.0),
}


@pytest.fixture(scope="module")
def smooth():
    return {k: run_biaxial(m, s3, SMOOTH4, keep_solver=(k == "associated")) for k, (m, s3) in CASES.items()}


def test_compression_strength_closed_form():
    s = np.array([0.0, 100.0, 3000.0])
    kp = 3.0                                   # (1 + sin 30) / (1 - sin 30)
    assert np.allclose(ASSOCIATED.compression_strength(s), s * kp + 2000.0 * math.sqrt(kp), rtol=1e-14)
    assert np.allclose(MohrCoulomb(1000.0, 0.0, 0.0, E, NU).compression_strength(s), s + 2000.0, rtol=1e-14)
    assert float(MohrCoulomb(0.0, 30.0, 0.0, E, NU).compression_strength(50.0)) == pytest.approx(150.0)


@pytest.mark.parametrize("case", list(CASES))
def test_smooth_platens_reproduce_the_closed_form(smooth, case):
    r = smooth[case]
    material, s3 = CASES[case]
    assert r.completed and r.loose_steps == 0 and r.cutbacks == 0
    assert r.sigma_1_closed == pytest.approx(float(material.compression_strength(s3)), rel=1e-15)
    # the field is homogeneous (linear u, exact in P2): measured |error| <= 9e-12, Tresca 5.4e-9
    # (peak; the Newton tolerance 1e-8), limit 8e-10
    assert abs(r.relative_error) < 1e-7
    assert r.sigma_1_limit == pytest.approx(r.sigma_1_closed, rel=1e-7)
    assert r.sigma_1_initial == pytest.approx(s3, rel=1e-9, abs=1e-9)   # stage 1 is the isotropic state
    assert r.axial_strain.size == r.sigma_1.size == r.volumetric_strain.size == 30
    assert r.axial_strain[-1] == pytest.approx(default_axial_strain(material, s3), rel=1e-12)
    # the default strain reaches the plateau within the first half of the path (measured <= 1/3)
    reached = np.abs(r.sigma_1 / r.sigma_1_closed - 1.0) < 1e-7
    assert reached[r.axial_strain.size // 2:].all()
    s = r.summary()
    json.dumps(s)
    assert s["sigma_1_peak"] == r.sigma_1_peak and s["platens"] == "smooth" and s["ny"] == 4


@pytest.mark.parametrize("case", ["associated", "unconfined", "tresca"])
def test_elastic_slope_is_the_plane_strain_modulus(smooth, case):
    r = smooth[case]
    # E' = E / (1 - nu^2) at constant sigma_3; measured relative deviation <= 3e-12
    slope = (r.sigma_1[0] - r.sigma_1_initial) / r.axial_strain[0]
    assert slope == pytest.approx(E_PLANE, rel=1e-9)
    assert np.diff(r.sigma_1[:2])[0] / np.diff(r.axial_strain[:2])[0] == pytest.approx(E_PLANE, rel=1e-9)


def test_small_poisson_ratio_slope_and_strength():
    # nu = 0.1: sigma_zz = nu (s1 + s3) < s3 at the closed form, the specimen first yields out of
    # plane (at 6234 Pa) and still ends at the closed form (measured 9e-12)
    m = MohrCoulomb(1000.0, 30.0, 30.0, E, 0.1)
    r = run_biaxial(m, 3000.0, SMOOTH4)
    assert r.completed
    assert (r.sigma_1[0] - 3000.0) / r.axial_strain[0] == pytest.approx(E / (1 - 0.01), rel=1e-9)
    # third step: elastic value 6739 Pa, measured 6713 Pa (plastic past 6234 Pa)
    assert r.sigma_1[2] < 3000.0 + 3 * (r.sigma_1[0] - 3000.0) - 10.0
    assert abs(r.relative_error) < 1e-7


@pytest.mark.parametrize("psi", [30.0, 10.0, 0.0])
def test_dilatancy_rate_at_the_plateau(psi, smooth):
    # steady flow: elastic rates vanish, d eps_v / d eps_1 = 1 - K_psi = -2 sin psi / (1 - sin psi)
    if psi == 30.0:
        r = smooth["associated"]
    elif psi == 0.0:
        r = smooth["psi=0"]
    else:
        r = run_biaxial(MohrCoulomb(1000.0, 30.0, psi, E, NU), 3000.0, SMOOTH4, n_steps=12)
    sp = math.sin(math.radians(psi))
    rate = np.diff(r.volumetric_strain[-3:]) / np.diff(r.axial_strain[-3:])
    assert np.allclose(rate, -2.0 * sp / (1.0 - sp), atol=1e-8)      # measured 2e-10


def test_homogeneous_field_and_intermediate_out_of_plane_stress(smooth, tmp_path):
    r = smooth["associated"]
    st = r.solver.state.stress
    assert np.allclose(st[0], 3000.0, rtol=1e-9)
    assert np.allclose(st[1], r.sigma_1_closed, rtol=1e-9)
    assert np.allclose(st[3], 0.0, atol=1e-6)
    assert np.all((st[2] > st[0]) & (st[2] < st[1]))                 # sigma_zz = nu (s1 + s3) here
    mesh = meshio.read(write_vtk(tmp_path / "biaxial.vtu", r.solver))
    assert mesh.cell_data["plastic"][0].min() == 1


def test_tresca_first_yields_out_of_plane(smooth):
    # sigma_zz = nu (s1 + s3) < s3 at yield: first yield at (2c + nu s3)/(1 - nu) = 4143 Pa, below the
    # plane-strain strength 5000 Pa; the elastic value at eps_1 = 1500 / E' would be 4500 Pa
    r = smooth["tresca"]
    k = int(np.argmin(np.abs(r.axial_strain * E_PLANE - 1500.0)))
    assert r.sigma_1[k] < 4500.0 - 50.0                              # measured 4375 Pa
    assert r.sigma_1_limit == pytest.approx(5000.0, rel=1e-7)


@pytest.mark.parametrize("case", ["associated", "psi=0"])
def test_rough_platens_are_stronger(smooth, case):
    material, s3 = CASES[case]
    r = run_biaxial(material, s3, BiaxialSpecimen(ny=4, platens="rough"))
    assert r.completed and r.loose_steps == 0
    # end restraint: measured excess over the closed form +12.2 % (associated), +6.5 % (psi = 0) at
    # ny = 4 (+5.6 %, +2.9 % at ny = 8), still rising by 0.6-0.9 % over the last 20 % of the path
    assert r.sigma_1_peak >= smooth[case].sigma_1_peak
    assert 0.0 < r.relative_error < 0.2
    # the platens hold the lateral contraction of stage 1: sigma_1 starts below sigma_3 (measured 2874.5 Pa)
    assert r.sigma_1_initial < s3


@pytest.mark.parametrize("kw, words", [
    (dict(ny=1), "ny = 1"), (dict(ny=2.5), "ny = 2.5"), (dict(width=0.0), "width = 0.0"),
    (dict(height=-2.0), "height = -2.0"), (dict(platens="sticky"), "platens = 'sticky'"),
])
def test_bad_specimen(kw, words):
    with pytest.raises(ValueError, match=words):
        BiaxialSpecimen(**kw)


@pytest.mark.parametrize("sigma_3, words", [
    (-1.0, r"sigma_3 = -1.0 Pa is outside the allowed range \[0, inf\)"), (math.nan, "sigma_3 = nan"),
    (math.inf, "sigma_3 = inf"),
])
def test_bad_confining_pressure(sigma_3, words):
    with pytest.raises(ValueError, match=words):
        run_biaxial(ASSOCIATED, sigma_3, SMOOTH4)


def test_unconfined_cohesionless_is_rejected():
    with pytest.raises(ValueError, match="sigma_3 = 0.0"):
        run_biaxial(MohrCoulomb(0.0, 30.0, 0.0, E, NU), 0.0, SMOOTH4)


@pytest.mark.parametrize("kw, words", [
    (dict(axial_strain=0.0), "axial_strain = 0.0"), (dict(axial_strain=-0.01), "axial_strain = -0.01"),
    (dict(axial_strain=math.nan), "axial_strain = nan"), (dict(n_steps=0), "n_steps = 0"),
])
def test_bad_path(kw, words):
    with pytest.raises(ValueError, match=words):
        run_biaxial(ASSOCIATED, 3000.0, SMOOTH4, **kw)


def test_exported():
    assert macro.run_biaxial is run_biaxial and macro.BiaxialSpecimen is BiaxialSpecimen
    assert "BiaxialResult" in macro.__all__
