"""Smoke test of studies.cohesion_vs_adhesion --quick: tau_c grows with |f_min|, files open."""

import json

import h5py
import matplotlib.image
import meshio
import numpy as np
import pytest

from studies import cohesion_vs_adhesion


def test_cohesion_follows_the_maximal_attraction(tmp_path, capsys):
    rows, relation = cohesion_vs_adhesion.main(["--quick", "--out", str(tmp_path)])
    json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    f_min = np.array([r["f_min"] for r in rows])
    cohesion = np.array([r["cohesion"] for r in rows])
    # the key finding of the original study: cohesion rises with the maximal attraction. With
    # five laws on 100-disc cells (two packings of two snapshots each), demand a positive
    # slope whose 95 % interval excludes zero and a strong correlation (measured r = 0.99).
    # The study's |f_min| (micro.contact.pull_off_force: unloading from the overlap reached at
    # the preload to where the k2 line meets the adhesive branch) is checked against Tomas'
    # line written out here, (1 + kappa) f0 + kappa F_N with kappa = kc (k2 - k1) /
    # (k1 (k2 + kc)), the same physics by another route
    assert relation["slope_interval"][0] > 0 and relation["r"] > 0.8
    assert cohesion[np.argmax(f_min)] > cohesion[np.argmin(f_min)]
    k1, k2 = cohesion_vs_adhesion.K1, cohesion_vs_adhesion.K2
    for row in rows:
        kappa = row["kc"] * (k2 - k1) / (k1 * (k2 + row["kc"]))
        assert row["f_min"] == pytest.approx((1 + kappa) * row["f0"]
                                             + kappa * row["contact_force"], rel=1e-9)
        # presheared to the critical state: the kc = 8e8 law dilates to phi of about 0.69
        assert 0.6 < row["area_fraction"] < 0.9 and 2.0 < row["coordination"] < 5.0
        # the consolidation force (the largest load a contact carried) exceeds the mean
        # normal force it carries now (quick, measured: 4.6-7.4 times for kc > 0)
        if row["kc"] > 0:
            assert row["contact_force"] > 2.0 * row["mean_normal_force"] > 0.0
    with h5py.File(tmp_path / "cohesion_vs_adhesion.h5") as handle:
        assert handle["cohesion"].shape == (len(rows),)
    assert matplotlib.image.imread(tmp_path / "cohesion_vs_adhesion.png").shape[0] > 300
    assert meshio.read(tmp_path / "cohesion_vs_adhesion_strongest_particles.vtu").points.shape[0] == 100
