"""Smoke test of studies.cohesion_vs_adhesion --quick: tau_c grows with |f_min|, files open."""

import json

import h5py
import matplotlib.image
import meshio
import numpy as np

from studies import cohesion_vs_adhesion


def test_cohesion_follows_the_maximal_attraction(tmp_path, capsys):
    rows, relation = cohesion_vs_adhesion.main(["--quick", "--out", str(tmp_path)])
    json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    f_min = np.array([r["f_min"] for r in rows])
    cohesion = np.array([r["cohesion"] for r in rows])
    # the key finding of the original study: cohesion rises with the maximal attraction. With
    # five laws on 100-disc cells, demand a positive slope whose 95 % interval excludes zero
    # and a strong correlation; the closed form of |f_min| is checked against the law itself
    assert relation["slope_interval"][0] > 0 and relation["r"] > 0.8
    assert cohesion[np.argmax(f_min)] > cohesion[np.argmin(f_min)]
    for row in rows:
        assert row["f_min"] == (1 + row["kappa"]) * row["f0"] + row["kappa"] * row["contact_force"]
        assert 0.7 < row["area_fraction"] < 0.9 and 2.0 < row["coordination"] < 5.0
    with h5py.File(tmp_path / "cohesion_vs_adhesion.h5") as handle:
        assert handle["cohesion"].shape == (len(rows),)
    assert matplotlib.image.imread(tmp_path / "cohesion_vs_adhesion.png").shape[0] > 300
    assert meshio.read(tmp_path / "cohesion_vs_adhesion_strongest_particles.vtu").points.shape[0] == 100
