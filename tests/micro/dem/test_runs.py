"""Run files: checkpoint/resume equality, NaN guard, provenance."""

import json

import h5py
import numpy as np
import pytest

from dem_helpers import sheared_packing
from micro.dem.engine import Engine, SimulationDiverged
from micro.dem.io import read_series


def test_checkpoint_resume_is_bit_identical(tmp_path):
    scene = sheared_packing(40, shear_rate=1e5, dt=2e-10, seed=11)
    straight = Engine(scene)
    straight.run(600, sample_every=50)
    path = tmp_path / "run.h5"
    first = Engine(scene)
    first.run(300, path=path, sample_every=50, checkpoint_every=100, snapshot_every=150)
    resumed, series = Engine.resume(path)
    assert resumed.state.step == 300 and len(series) == 6
    resumed.run(300, path=path, sample_every=50, checkpoint_every=100, series=series)
    for name in ("position", "velocity", "omega", "delta_max", "spring"):
        np.testing.assert_array_equal(getattr(resumed.state, name),
                                      getattr(straight.state, name))
    data = read_series(path)
    assert data["step"][-1] == 600 and len(data["step"]) == 12
    with h5py.File(path) as f:
        prov = json.loads(f.attrs["provenance"])
        assert prov["numba_version"] and prov["dt"] == scene.dt
        assert "plasticity" in prov["effects"]
        assert len(f["snapshots"]) == 2
        groups = json.loads(f.attrs["dimensionless_groups"])
        for key in ("inertial_number", "stiffness_number", "bond_number",
                    "gravity_bond_number", "max_overlap_over_diameter"):
            assert key in groups


def test_nan_guard_keeps_checkpoint(tmp_path):
    # dt forced 30x above the stable limit: the run must stop with a diagnostic, and the file
    # keep the last good checkpoint
    scene = sheared_packing(40, shear_rate=1e5, seed=12)
    bad = scene.replace(dt=30 * scene.critical_time_step, force_dt=True)
    path = tmp_path / "bad.h5"
    engine = Engine(bad)
    with pytest.raises(SimulationDiverged) as info:
        engine.run(20000, path=path, sample_every=10, checkpoint_every=10)
    diag = info.value.diagnostic
    assert diag["particle"] >= 0 and "branch" in info.value.args[0]
    assert diag["worst_contact"] is not None
    with h5py.File(path) as f:
        assert "failure" in f.attrs
        good = f["checkpoint"]["position"][()]
        assert np.isfinite(good).all()
        assert f["checkpoint"].attrs["step"] < diag["step"] + 1
    resumed, _ = Engine.resume(path)
    assert np.isfinite(resumed.state.velocity).all()


def test_vtk_export(tmp_path):
    import meshio

    from dem_helpers import lid_cell
    from micro.contact import ContactModel, FrictionParameters, LudingParameters
    from micro.dem.vtk import export, particle_stress
    model = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=100.0, f0=1e-9,
                                          restitution=0.5), FrictionParameters(0.5, 30.0))
    engine = Engine(lid_cell(30, model=model, stress=10.0))
    engine.advance(50, observe=True)
    files = export(engine, tmp_path)
    particles = meshio.read(files["particles"])
    assert particles.points.shape == (30, 3)
    for key in ("radius", "velocity", "spin", "rotation", "stress"):
        assert key in particles.point_data
    contacts = meshio.read(files["contacts"])
    n_contacts = int(engine.observables[5])
    assert contacts.cells[0].data.shape == (n_contacts, 2)
    assert "normal_force" in contacts.cell_data
    assert meshio.read(files["walls"]).cells[0].data.shape == (2, 2)
    # sum rule: volume-weighted particle stresses add up to the pair part of the box stress
    lz = engine.scene.particles.thickness
    vol = np.pi * engine.state.radius**2 * lz
    total = (particle_stress(engine) * vol[:, None, None]).sum(0)
    pair_part = engine.observables[:4].reshape(2, 2)
    # observables also hold the wall contacts; compare with their share removed
    wall = np.zeros((2, 2))
    rec = engine.wall_record
    s = engine.state
    for q in np.flatnonzero(rec[:, 3] >= 0):
        n = s.wall_normal[s.wall_w[q]]
        gap = s.radius[s.wall_i[q]] - rec[q, 4]
        f = rec[q, 0] * n + rec[q, 1:3]
        wall += np.outer(f, n * gap)
    np.testing.assert_allclose(total, pair_part - wall, rtol=1e-9,
                               atol=1e-9 * np.abs(pair_part).max())
