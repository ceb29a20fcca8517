"""Split-box shear cell: outputs, shear band at the ring gap, VTK output, input checks."""
import meshio
import numpy as np
import pytest

from macro.io import write_vtk
from macro.materials import MohrCoulomb
from macro.shear_cell import SplitBox, run_shear_cell, shear_band_from_profile


@pytest.fixture(scope="module")
def run():
    m = MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3)
    return run_shear_cell(m, 50.0, SplitBox(3.0, 1.0, 4), n_steps=20, keep_solver=True)


def test_force_displacement_and_limit(run):
    assert run.completed and run.displacement.size == run.tau.size >= 20
    assert np.all(np.diff(run.displacement) > 0)
    assert np.allclose(run.tau, run.shear_force / 3.0)
    assert run.tau_limit == run.tau[-1] and run.tau_peak >= run.tau_limit
    # the limit converges from above to the simple-shear value (+2.8 % measured at ny = 4)
    assert 0.0 < run.relative_error < 0.04
    s = run.summary()
    assert s["tau_limit"] == run.tau_limit and s["gap_y"] == 0.5


@pytest.mark.parametrize("psi", [0.0, 10.0, 30.0])
def test_the_lid_rises_by_tan_psi_per_unit_slip(psi):
    """At the limit the slip is plastic flow in a band at the gap, whose dilatancy lifts the
    lid by tan psi per unit of shear displacement (closed form of the kinematics). Measured at
    ny = 4 (L = 60, H = 20, phi = 30 deg): +0.0075 at psi = 0, 0.1818 against 0.1763 at 10 deg,
    0.591 against 0.577 at 30 deg: within 0.01 + 4 % of tan psi."""
    result = run_shear_cell(MohrCoulomb(10.0, 30.0, psi, 1e4, 0.3), 50.0, SplitBox(60, 20, 4))
    assert result.completed and result.lid_rise.shape == result.displacement.shape
    expected = np.tan(np.radians(psi))
    assert result.lid_rise_rate() == pytest.approx(expected, abs=0.01 + 0.04 * expected)
    # before the limit the box compresses elastically under sigma (no rise at delta = 0)
    assert abs(result.lid_rise[0]) < 0.05 * result.displacement[0] + 1e-12


def test_shear_band_sits_at_the_ring_gap(run):
    h = 1.0 / 4
    assert abs(run.band.centre - run.box.gap_y) <= h      # within one element row
    assert 0 < run.band.width <= 0.6
    assert run.band.peak > 0


def test_band_from_a_gaussian_profile():
    y = np.linspace(0.0, 1.0, 201)
    g = np.exp(-0.5 * ((y - 0.43) / 0.05) ** 2)
    band = shear_band_from_profile(y, g)
    # FWHM of a Gaussian = 2 sqrt(2 ln 2) s; linear interpolation on a 0.005 grid
    assert band.centre == pytest.approx(0.43, abs=1e-3)
    assert band.width == pytest.approx(2 * np.sqrt(2 * np.log(2)) * 0.05, rel=1e-2)


def test_vtk_output_opens(run, tmp_path):
    path = write_vtk(tmp_path / "box.vtu", run.solver)
    mesh = meshio.read(path)
    assert mesh.points.shape[0] == run.solver.basis.mesh.p.shape[1]
    assert "displacement" in mesh.point_data
    gp = mesh.cell_data["plastic_shear_strain"][0]
    assert gp.shape[0] == run.solver.basis.mesh.t.shape[1] and gp.max() > 0
    assert np.all(np.isfinite(mesh.cell_data["stress_xy"][0]))


@pytest.mark.parametrize("kw, words", [
    (dict(ny=3), "ny = 3"), (dict(ny=0), "ny = 0"), (dict(length=-1.0), "length = -1.0"),
    (dict(gap=2.0), "gap = 2.0"),
])
def test_bad_box(kw, words):
    with pytest.raises(ValueError, match=words):
        SplitBox(**kw)


def test_negative_normal_stress_is_rejected():
    with pytest.raises(ValueError, match="sigma = -1.0"):
        run_shear_cell(MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3), -1.0)
