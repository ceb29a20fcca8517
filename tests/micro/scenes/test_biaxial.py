"""The biaxial box: confining stress held, a dense frictional packing peaks and dilates."""

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.scene import Effects
from micro.scenes.biaxial import biaxial_box
from micro.validation import ParameterError


def test_dense_frictional_box_holds_sigma_3_and_dilates():
    box = biaxial_box(table1_preset("hooke", f0=0.0), sigma_3=3e3, particles=200, seed=1,
                      effects=Effects(adhesion=False))
    engine = box.consolidate(box.engine(), 60_000)   # isotropic, at sigma_3
    record = box.shear(engine, 0.06, 100)
    result = record.extras
    late = record.strain > 0.02
    # the side servos lag the lateral dilation by +7.5 % at the defaults (docstring): 10 %
    assert result["sigma_3"][late].mean() == pytest.approx(3e3, rel=0.1)
    # frictional discs (mu = 0.5) mobilise sin(phi) of about 0.4-0.6 at the peak
    assert 0.3 < result["sin_phi"].max() < 0.75
    assert result["volumetric_strain"][-1] < -0.005  # dilation (compression positive)
    assert np.all(np.isfinite(result["sigma_1"]))
    # the record's (sigma, tau): centre and radius of the Mohr circle
    np.testing.assert_array_equal(record.tau, 0.5 * (result["sigma_1"] - result["sigma_3"]))
    np.testing.assert_array_equal(record.sigma, 0.5 * (result["sigma_1"] + result["sigma_3"]))


@pytest.mark.parametrize("kwargs, name", [(dict(sigma_3=-1.0), "sigma_3"),
                                          (dict(aspect=10.0), "aspect"),
                                          (dict(particles=4), "particles")])
def test_biaxial_box_rejects_bad_input(kwargs, name):
    options = dict(sigma_3=3e3, particles=64)
    options.update(kwargs)
    with pytest.raises(ParameterError) as info:
        biaxial_box(table1_preset("hooke"), **options)
    assert info.value.name == name
