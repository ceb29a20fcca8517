"""micro.scenes.critical_state: the critical-state porosity is the law's, reached from a dense
and from a loose start; no critical state within the strain allowed is a result; bad options
name themselves.

Cell: 200 Hooke discs (mu = 0.5, no adhesion), 3 kPa, I = 1e-2, kappa_s = 1e3, the PI height
servo; packings prepared at porosity 0.165 (mu_prep = 0) and 0.205 (mu_prep = 1). About 10 s per
run after compilation."""

import math

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.scene import Effects
from micro.scenes.critical_state import periodic_porosity, critical_state_porosity
from micro.scenes.periodic_shear import with_normal_stress
from micro.scenes.preparation import prepare_packing
from micro.validation import ParameterError

SIGMA = 3e3                                  # Pa
HOOKE = table1_preset("hooke", f0=0.0)
DENSE, LOOSE = 0.165, 0.205


def _start(target, seed=1):
    packing = prepare_packing(HOOKE, sigma=SIGMA, porosity=target, particles=200, seed=seed,
                              inertial=1e-2, effects=Effects(adhesion=False),
                              integral_gain=None, tolerance=0.01)
    return packing.cell, with_normal_stress(packing.engine, SIGMA,
                                            shear_rate=packing.cell.shear_rate)


@pytest.fixture(scope="module")
def dense_start():
    return _start(DENSE)


@pytest.fixture(scope="module")
def starts():
    return {target: critical_state_porosity(*_start(target)) for target in (DENSE, LOOSE)}


def test_dense_and_loose_starts_reach_the_same_porosity(starts):
    """Measured (seeds 1-4, both starts; seed 1 is this test's): dense 0.163 -> 0.1913 +-
    0.0010, 0.160 -> 0.1943, 0.168 -> 0.1919, 0.159 -> 0.1907; loose 0.204 -> 0.1898 +- 0.0006,
    0.197 -> 0.1910, 0.201 -> 0.1929, 0.201 -> 0.1898 (block standard errors 0.0006-0.0017).
    Over the eight runs eps_cs = 0.1915 with a standard deviation of 0.0015, so the difference
    of two runs has one of 0.0022: held to three of them, 0.007 (dense minus loose measured
    +0.0015, +0.0033, -0.0010, +0.0009). The starts lie 0.03-0.045 apart and move to the same
    value: the dense one dilates (+0.024 to +0.034), the loose one compacts (-0.006 to
    -0.014)."""
    dense, loose = starts[DENSE], starts[LOOSE]
    assert dense.reached and loose.reached, (dense.detection.reason, loose.detection.reason)
    assert loose.start_porosity - dense.start_porosity > 0.03
    assert dense.porosity > dense.start_porosity + 0.015
    assert loose.porosity < loose.start_porosity
    assert abs(dense.porosity - loose.porosity) < 0.007
    for result in (dense, loose):
        low, high = result.interval
        assert low < result.porosity < high
        assert 0.0 < result.porosity_error < high - low
        assert result.blocks >= 3 and 1.0 <= result.detected_strain <= 6.0
        record = result.record
        assert np.all(np.diff(record.strain) > 0)
        assert record.strain[-1] - record.strain[0] >= result.detected_strain + 3.0 - 0.05
        # eps_cs is the mean over the stretch after the detection (block means drop at most
        # one block's worth of samples at its start)
        strain, porosity = record.strain - record.strain[0], record.extras["porosity"]
        after = strain > result.detected_strain
        assert abs(porosity[after].mean() - result.porosity) < 2.0 * result.porosity_error


def test_cell_porosity_is_the_preparations():
    """periodic_porosity(engine, L_y) is eps = 1 - sum(pi r^2) / (L_x L_y), as the preparation's
    porosity_of computes it; for a height array it is that of each height."""
    from micro.scenes.preparation import porosity_of
    _, engine = _start(LOOSE)
    length_x, length_y = engine.state.box_length
    assert periodic_porosity(engine, length_y) == pytest.approx(porosity_of(engine), rel=1e-14)
    solid = 1.0 - porosity_of(engine)
    np.testing.assert_allclose(periodic_porosity(engine, [length_y, 2.0 * length_y]),
                               [1.0 - solid, 1.0 - solid / 2.0], rtol=1e-14)


def test_no_critical_state_within_the_strain_allowed_is_a_result():
    """A shear shorter than the detection's minimum strain cannot find a critical state: the
    result says so (reached False, the detection's reason), with NaN porosity, no error."""
    cell, engine = _start(DENSE)
    result = critical_state_porosity(cell, engine, max_strain=0.3)
    assert not result.reached
    assert "sheared" in result.detection.reason
    assert math.isnan(result.porosity) and math.isnan(result.porosity_error)
    assert result.detected_strain == pytest.approx(0.3, abs=0.02)
    assert result.record.extras["porosity"].shape == result.record.strain.shape


@pytest.mark.parametrize("option, value", [("max_strain", 0.0), ("measure_strain", -1.0),
                                           ("chunk_strain", 0.0), ("confidence", 1.0),
                                           ("samples_per_chunk", 0)])
def test_bad_options_name_themselves(dense_start, option, value):
    cell, engine = dense_start          # checked before any step: the state is not advanced
    with pytest.raises(ParameterError, match=option):
        critical_state_porosity(cell, engine, **{option: value})


# ---- the estimator on synthetic records (no DEM): a cell whose shear returns AR(1) noise ----
class SyntheticCell:
    """A stand-in for a periodic cell: each shear chunk returns 50 samples per 0.1 strain of
    tau = 1 kPa and a height h = h_0 (1 + a n) with AR(1) noise n of correlation ``rho`` per
    sample (unit variance), optionally drifting by ``drift`` per unit strain; the engine holds
    only what periodic_porosity reads (radii and box length)."""

    def __init__(self, rho, amplitude=0.01, drift=0.0, seed=0):
        self.rho, self.amplitude, self.drift = rho, amplitude, drift
        self.random = np.random.default_rng(seed)
        self.noise = 0.0
        self.strain = 0.0

    def shear(self, engine, strain, samples):
        from micro.scenes.cell import ShearRecord
        steps = int(round(samples * strain / 0.1))
        values = np.empty(steps)
        for k in range(steps):
            self.noise = self.rho * self.noise + math.sqrt(1 - self.rho**2) * \
                self.random.standard_normal()
            values[k] = self.noise
        grid = self.strain + strain * np.arange(1, steps + 1) / steps
        self.strain = grid[-1]
        height = HEIGHT * (1.0 + self.amplitude * values + self.drift * grid)
        tau = 1e3 * (1.0 + 0.05 * self.random.standard_normal(steps))
        return ShearRecord(grid, tau, np.full(steps, SIGMA), height)


HEIGHT = 1.0                                   # m (synthetic)


def _synthetic_engine():
    from types import SimpleNamespace
    # solid area 0.8 m^2 in a cell 1 m wide: eps = 0.2 at h = 1 m
    return SimpleNamespace(state=SimpleNamespace(radius=np.array([math.sqrt(0.8 / math.pi)]),
                                                 box_length=np.array([1.0, HEIGHT])))


def test_the_estimator_covers_the_true_porosity_on_stationary_records():
    """Stationary records (height noise 1 %, correlation 0.95 per sample, i.e. tau_int about
    20 samples): the critical state is found, and the nominal 95 % interval of eps_cs covers
    the true mean porosity, E[1 - 0.8 / h] = 0.2 - 0.8 a^2 (second order in the noise a), in
    175 of 200 seeded records (87.5 %, measured): block means of 4 tau_int still correlate and
    Sokal's tau_int is biased low on 1,500 samples, so the standard error is about a tenth too
    small (the same records' plain means with blocks of 4, 6 and 10 tau_int cover 90, 92 and
    93 %). Asserted: coverage 80-97 % (the binomial scatter of 200 records is 2.3 %); an
    error that ignored the correlation (sd / sqrt(n)) would cover about a quarter (1.96 /
    sqrt(2 tau_int) = 0.31 of its standard errors)."""
    truth = 1.0 - 0.8 * (1.0 + 0.01**2)       # E[1/(1 + a n)] = 1 + a^2 to second order
    covered, reached = 0, 0
    for seed in range(200):
        result = critical_state_porosity(SyntheticCell(0.95, seed=seed), _synthetic_engine(),
                                         max_strain=4.0)
        if result.reached:
            reached += 1
            low, high = result.interval
            covered += low <= truth <= high
    assert reached >= 180
    assert 0.80 <= covered / reached <= 0.97, (covered, reached)


def test_a_drifting_height_is_no_critical_state():
    """A height growing by 5 % per unit strain (dilation that never stops) is not a critical
    state within 4 strain: reached False, no porosity."""
    result = critical_state_porosity(SyntheticCell(0.5, drift=0.05, seed=1),
                                     _synthetic_engine(), max_strain=4.0)
    assert not result.reached and "height" in result.detection.reason
    assert math.isnan(result.porosity)


def test_a_slowly_decorrelating_record_is_extended_then_noted():
    """Height noise correlated over about 2,000 samples (4 strain; seed 1 of the synthetic
    cell, numpy's portable generator): the stretch is extended to MEASURE_EXTENSION x 3
    strain and still holds fewer than 3 independent blocks, so the result is the plain mean
    with a note and no error, instead of an exception (seed 2 ends with 3 blocks: a note and an
    error)."""
    from micro.scenes.critical_state import MEASURE_EXTENSION
    for seed, blocks in ((1, 0), (2, 3)):
        result = critical_state_porosity(SyntheticCell(0.9995, amplitude=1e-4, seed=seed),
                                         _synthetic_engine(), max_strain=4.0)
        assert result.reached and result.note and result.blocks == blocks
        strain = result.record.strain
        assert strain[-1] - strain[0] == pytest.approx(result.detected_strain
                                                       + MEASURE_EXTENSION * 3.0, abs=0.05)
        assert 0.19 < result.porosity < 0.21
        assert math.isnan(result.porosity_error) == (blocks == 0)
