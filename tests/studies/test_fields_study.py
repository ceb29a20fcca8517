"""Smoke test of studies.fields --quick: fields exist, are finite, and every file opens."""

import json

import h5py
import matplotlib.image
import numpy as np
import pyvista

from studies import fields


def test_fields_study_quick(tmp_path, capsys):
    result = fields.main(["--quick", "--out", str(tmp_path)])
    json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    plateau = [p["interior_sigma_xy"] for p in result["plateau"]]
    assert np.all(np.isfinite(plateau))
    # the sheared cell carries a shear stress of one sign in its interior (-sigma_xy > 0)
    assert all(-value > 0 for value in plateau)
    image = pyvista.read(tmp_path / "fields.vti")
    assert image.n_points == int(np.prod(result["grid_shape"]))
    with h5py.File(tmp_path / "fields.h5") as handle:
        assert len(handle.keys()) >= 1
    for name in ("fields.png", "fields_width.png"):
        assert matplotlib.image.imread(tmp_path / name).shape[0] > 200
