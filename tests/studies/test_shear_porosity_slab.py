"""studies.shear_porosity.slab: the Love-Weber stress of the slab across the Jenike cell's
split plane, against the lid in static balance and as a reader of the split-plane record."""

import numpy as np
import pytest

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.scenes.jenike_preparation import (MIN_PARTICLES, consolidation_cell,
                                             consolidation_scene, settle)
from micro.scenes.jenike_shear import RECORD_COLUMNS, split_plane_record
from studies.shear_porosity.slab import slab_stresses

SIGMA = 3e3                       # Pa


@pytest.fixture(scope="module")
def settled():
    """A consolidated Hooke packing (ring at rest, lid servo at 3 kPa) and its state."""
    cell = consolidation_cell(MIN_PARTICLES, model=table1_preset("hooke"), sigma=SIGMA, seed=4,
                              inertial=1e-2)
    engine = Engine(consolidation_scene(cell.scene, 0.3))
    settle(engine, cell)
    engine = engine.continue_with(cell.scene, history="reset")
    settle(engine, cell)
    engine.advance(1, observe=True)
    return cell, engine.state.arrays()


def test_slab_carries_the_lid_force_in_static_balance(settled):
    """Smooth ring walls carry no vertical force, so in static balance every horizontal plane
    of the packing carries the lid force and the slab's mean sigma_yy is the lid stress at
    every slab height (measured within 1e-4 of it after settling; the residual is the
    packing's unbalanced force)."""
    cell, arrays = settled
    engine = cell.engine(arrays)
    engine.advance(1, observe=True)
    lid = cell.reading(engine).sigma_lid
    assert lid == pytest.approx(SIGMA, rel=0.02)
    for h in (0.25, 0.5, 1.0, 2.0):
        assert slab_stresses(engine, cell.geometry, h)["sigma_slab"] == pytest.approx(lid,
                                                                                    rel=1e-3)


def test_slab_as_a_reader_keeps_the_trajectory(settled):
    """With the slab as the record's reader every reading gets tau_slab and sigma_slab (read on
    the observed last step of each chunk); the trajectory is bit-identical to the unread one."""
    cell, arrays = settled
    g = cell.geometry
    runs = []
    for reader in (None, lambda e: slab_stresses(e, g)):
        engine = cell.engine(arrays)
        runs.append((split_plane_record(engine, g, 0.1 * g.diameter, reader=reader),
                     engine.state.position.copy()))
    (plain, end_plain), (read, end_read) = runs
    assert tuple(plain) == RECORD_COLUMNS
    assert tuple(read) == RECORD_COLUMNS + ("tau_slab", "sigma_slab")
    assert np.array_equal(end_plain, end_read)
    for key in RECORD_COLUMNS:
        assert np.array_equal(plain[key], read[key])
    assert np.all(np.isfinite(read["sigma_slab"])) and read["sigma_slab"].shape == read["tau"].shape
    # the same walls in x: the slab's normal stress sits with the lid's while the ring starts
    # (measured within 1 % over this 0.1 d of travel)
    assert np.mean(read["sigma_slab"]) == pytest.approx(np.mean(read["sigma_lid"]), rel=0.05)
