"""Packing preparation to a target porosity, and what dense and loose packings do in shear."""

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.scene import Effects
from micro.scenes.periodic_shear import shear_record
from micro.scenes.periodic_shear import with_normal_stress
from micro.scenes.preparation import porosity_of, prepare_packing, search_mu_prep
from micro.scenes.protocol import peak
from micro.validation import ParameterError

SIGMA = 3e3
OPTIONS = dict(sigma=SIGMA, particles=100, seed=1, inertial=1e-2,
               effects=Effects(adhesion=False), tolerance=0.006)


def prepared(porosity):
    return prepare_packing(table1_preset("hooke", f0=0.0), porosity=porosity, **OPTIONS)


def sheared(packing, strain=0.4):
    rate = packing.cell.scene.lees_edwards.shear_rate
    engine = with_normal_stress(packing.engine, SIGMA, rate)
    steps = int(strain / (rate * engine.scene.dt))
    return shear_record(engine.run(steps, sample_every=steps // 100), rate)


def test_dense_packing_peaks_and_dilates_loose_packing_compacts():
    """Thresholds: 100 discs fluctuate by ~0.3 % in height and ~10 % in tau per sample, so a
    dilation or compaction of more than 0.5 % over a strain of 0.4, and a peak more than 15 %
    above the mean tau of the last 20 % of the strain, are unambiguous."""
    dense = prepared(0.17)
    loose = prepared(0.21)
    assert abs(dense.porosity - 0.17) <= 0.006 and abs(loose.porosity - 0.21) <= 0.006
    assert dense.coordination > loose.coordination  # denser packings have more contacts
    dense_record, loose_record = sheared(dense), sheared(loose)
    dense_change = dense_record["height"][-1] / dense_record["height"][0] - 1
    loose_change = loose_record["height"][-1] / loose_record["height"][0] - 1
    assert dense_change > 0.005, dense_change
    assert loose_change < -0.005, loose_change
    failure = peak(dense_record["strain"], dense_record["tau"], smoothing=0.03)
    late = dense_record["strain"] >= 0.8 * dense_record["strain"][-1]
    assert failure.kind == "peak"
    assert failure.tau > 1.15 * dense_record["tau"][late].mean()


def test_preparation_is_reproducible_and_reports_what_it_reached():
    first, second = prepared(0.20), prepared(0.20)
    assert first.porosity == second.porosity and first.mu_prep == second.mu_prep
    assert abs(first.porosity - 0.20) <= 0.006
    assert first.porosity == pytest.approx(porosity_of(first.engine), rel=1e-14, abs=0)
    # the real contact law is back after the preparation
    assert first.engine.scene.contact.friction.mu_s == pytest.approx(
        table1_preset("hooke").friction.mu_s)
    assert len(first.trials) >= 11 and np.isfinite(first.coordination)


def test_unreachable_porosity_is_a_clear_error():
    with pytest.raises(ParameterError, match=r"reachable range \[0\.1\d+, 0\.2\d+\]"):
        prepared(0.10)
    with pytest.raises(ParameterError) as info:
        prepare_packing(table1_preset("hooke"), porosity=0.7, **OPTIONS)
    assert info.value.name == "porosity"


def test_each_search_round_interpolates_once_more_between_the_closest_brackets():
    """A porosity that rises like mu^(1/4) (steep near 0): the first interpolation between the
    bracketing grid points 0 and 0.1 overshoots 0.17 (eps(0.0444) = 0.1784); the second round
    interpolates between 0 and that trial and comes closer (0.1758); a met target adds none."""
    def reached(mu):
        return 0.16 + 0.04 * mu ** 0.25

    grid = (0.0, 0.1, 0.3, 1.0)
    one = search_mu_prep(reached, grid, (0.17, 0.2), 0.001)
    two = search_mu_prep(reached, grid, (0.17, 0.2), 0.001, rounds=2)
    assert [mu for mu, _ in one[:4]] == list(grid) and len(one) == 5 and len(two) == 6
    assert two[:5] == one
    w = (0.17 - 0.16) / (reached(0.1) - 0.16)
    assert one[4][0] == pytest.approx(0.1 * w, rel=1e-12)
    first, second = abs(one[4][1] - 0.17), abs(two[5][1] - 0.17)
    assert second < first
    assert 0.0 < two[5][0] < one[4][0]
