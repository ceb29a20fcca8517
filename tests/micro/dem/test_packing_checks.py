"""Packing checks of a scene: coincident discs are a ParameterError before any kernel runs, a
deeply overlapping packing an AuditWarning (threshold DEEP_OVERLAP of r_i + r_j)."""

import warnings

import numpy as np
import pytest

from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.packing import random_packing
from micro.dem.scene import (COINCIDENT_FRACTION, DEEP_OVERLAP, AuditWarning, Box, Particles,
                             Scene)
from micro.scenes.jenike import jenike_cell
from micro.scenes.periodic_shear import periodic_shear_cell
from micro.validation import ParameterError

R = 1.5e-6  # m
D = 2 * R
MODEL = ContactModel(LudingParameters(k1=1e8, k2=2e8, kc=1e8, f0=1e-9),
                     FrictionParameters(0.5, 2e7))
OPEN = Box((-2e-5, -2e-5), (2e-5, 2e-5), (False, False))


def _scene(position, box=OPEN):
    position = np.asarray(position, dtype=float)
    return Scene(Particles(position, np.full(len(position), R)), MODEL, box)


def _lattice(spacing, n=6):
    """An n x n doubly periodic square lattice of discs of diameter D at ``spacing`` [m]."""
    g = (np.arange(n) + 0.5) * spacing
    position = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    return _scene(position, Box((0.0, 0.0), (n * spacing, n * spacing), (True, True)))


# ---- coincident discs ------------------------------------------------------------------------
@pytest.mark.parametrize("offset", [0.0, 1e-3 * COINCIDENT_FRACTION * R])
def test_coincident_discs_are_a_one_line_parameter_error(offset):
    position = [[0.0, 0.0], [4e-6, 0.0], [1e-6, 2e-6], [1e-6 + offset, 2e-6]]
    with pytest.raises(ParameterError) as info:
        _scene(position)
    message = str(info.value)
    assert info.value.name == "position[3]"
    assert "particles 2 and 3 coincide" in message and "position[2] = (1e-06, 2e-06)" in message
    assert "centre distance" in message and "\n" not in message and "np." not in message


def test_coincidence_uses_the_minimum_image():
    """x = 0 and x = L are the same point of a periodic axis."""
    box = Box((0.0, 0.0), (2e-5, 2e-5), (True, False))
    with pytest.raises(ParameterError, match="particles 0 and 1 coincide"):
        _scene([[0.0, 1e-5], [2e-5, 1e-5]], box)
    _scene([[0.0, 1e-5], [2e-5 - 2 * COINCIDENT_FRACTION * R, 1e-5]], box)   # just apart


def test_touching_discs_are_not_coincident():
    _scene([[0.0, 0.0], [10 * COINCIDENT_FRACTION * R, 0.0]])   # deep overlap, but a normal


def test_replace_is_checked_too():
    scene = _scene([[0.0, 0.0], [4e-6, 0.0]])
    with pytest.raises(ParameterError, match="particles 0 and 1 coincide"):
        scene.replace(particles=Particles(np.zeros((2, 2)), np.full(2, R)))


# ---- deep overlaps ---------------------------------------------------------------------------
def test_compressed_lattice_warns_about_deep_overlaps():
    """Spacing 0.7 d: the 2 nearest-neighbour bonds per disc overlap 0.3 of r_i + r_j (the
    diagonals at 0.99 d only 0.01), so 6 x 6 discs have 72 deep pairs."""
    scene = _lattice(0.7 * D)
    with pytest.warns(AuditWarning, match=r"72 particle pairs overlap .*0\.3 of r_i \+ r_j"):
        report = scene.audit(stress=1e3)
    assert report["deep_overlaps"] == 72
    assert report["max_relative_overlap"] == pytest.approx(0.3)


@pytest.mark.parametrize("relative,deep", [(DEEP_OVERLAP - 1e-3, 0), (DEEP_OVERLAP + 1e-3, 1)])
def test_deep_overlap_threshold_closed_form(relative, deep):
    """Two discs at distance 2 R (1 - x) overlap x (r_i + r_j)."""
    scene = _scene([[0.0, 0.0], [D * (1.0 - relative), 0.0]])
    report = scene.audit(stress=1e3, warn=False)
    assert report["max_relative_overlap"] == pytest.approx(relative)
    assert report["deep_overlaps"] == deep
    notes = [w for w in report["warnings"] if "overlap" in w]
    assert len(notes) == deep
    if deep:
        assert "1 particle pair overlaps" in notes[0] and "worst pair (0, 1)" in notes[0]
        assert f"{D * relative:.4g} m" in notes[0]


@pytest.mark.parametrize("build", [
    lambda: random_packing(64, 0.84, seed=3, max_overlap=0.01),
    lambda: periodic_shear_cell(MODEL, sigma=3e3).scene,
    lambda: jenike_cell(200, model=MODEL, sigma=3e3, area_fraction=0.74, seed=1).scene],
    ids=["random_packing", "periodic_shear_cell", "jenike_cell"])
def test_prepared_packings_have_no_deep_overlap(build):
    scene = build()
    if isinstance(scene, tuple):
        scene = Scene(scene[0], MODEL, scene[1])
    report = scene.audit(stress=1e3, warn=False)
    assert report["deep_overlaps"] == 0 and report["max_relative_overlap"] < 0.5 * DEEP_OVERLAP
    assert not any("overlap" in w for w in report["warnings"])


def test_touching_lattice_is_silent():
    with warnings.catch_warnings():
        warnings.simplefilter("error", AuditWarning)
        report = _lattice(D).audit(stress=1e3)
    assert report["deep_overlaps"] == 0 and report["max_relative_overlap"] == pytest.approx(0.0)
