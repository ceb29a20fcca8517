"""Smoke test of studies.cohesion_vs_adhesion --quick: tau_c grows with |f_min|, files open."""

import json

import h5py
import matplotlib.image
import meshio
import numpy as np
import pytest

from micro.contact import LudingParameters, pull_off_force
from studies import cohesion_vs_adhesion


def test_cohesion_follows_the_maximal_attraction(tmp_path, capsys):
    rows, relation = cohesion_vs_adhesion.main(["--quick", "--out", str(tmp_path)])
    json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    f_min = np.array([r["f_min"] for r in rows])
    cohesion = np.array([r["cohesion"] for r in rows])
    # the key finding of the original study: cohesion rises with the maximal attraction. With
    # five laws on 100-disc cells, demand a positive slope whose 95 % interval excludes zero
    # and a strong correlation; the study's |f_min| (Tomas' line, evaluated on kappa) is checked
    # against the independent closed form of the law: unloading from the overlap reached at
    # the preload to where the k2 line meets the adhesive branch (micro.contact.closed_form)
    assert relation["slope_interval"][0] > 0 and relation["r"] > 0.8
    assert cohesion[np.argmax(f_min)] > cohesion[np.argmin(f_min)]
    for row in rows:
        law = LudingParameters(k1=cohesion_vs_adhesion.K1, k2=cohesion_vs_adhesion.K2,
                               kc=row["kc"], f0=row["f0"])
        assert row["f_min"] == pytest.approx(float(pull_off_force(law, row["contact_force"])),
                                             rel=1e-12, abs=0.0)
        assert 0.7 < row["area_fraction"] < 0.9 and 2.0 < row["coordination"] < 5.0
    with h5py.File(tmp_path / "cohesion_vs_adhesion.h5") as handle:
        assert handle["cohesion"].shape == (len(rows),)
    assert matplotlib.image.imread(tmp_path / "cohesion_vs_adhesion.png").shape[0] > 300
    assert meshio.read(tmp_path / "cohesion_vs_adhesion_strongest_particles.vtu").points.shape[0] == 100
