"""Smoke test of studies.yield_locus --quick: the loci are physical and every file opens."""

import json

import h5py
import matplotlib.image
import meshio
import numpy as np

from studies import yield_locus


def test_yield_locus_study_quick(tmp_path, capsys):
    rows = yield_locus.main(["--quick", "--out", str(tmp_path)])
    headline = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(headline) == set(yield_locus.PRESETS)
    by_name = {row["preset"]: row for row in rows}
    for row in rows:
        assert 5.0 < row["phi_lin"] < 60.0 and np.isfinite(row["cohesion"])
        assert row["sigma_1"] > row["preshear"][0]  # the major principal stress exceeds sigma_pre
    # load-dependent adhesion: the kc = 8e8 N/m law is far more cohesive than Hooke + f0
    assert by_name["cohesive_kc8e8"]["cohesion"] > by_name["hooke"]["cohesion"] + 300.0
    saved = json.loads((tmp_path / "yield_locus.json").read_text())
    assert saved["thickness_convention"] == "L_z = mean diameter" and len(saved["rows"]) == 3
    with h5py.File(tmp_path / "yield_locus.h5") as handle:
        assert set(handle) == set(yield_locus.PRESETS)
        assert handle["hooke/shear_points"].shape == (4, 2)
    image = matplotlib.image.imread(tmp_path / "yield_locus.png")
    assert image.shape[0] > 300 and image.shape[1] > 300
    mesh = meshio.read(tmp_path / "yield_locus_hooke_particles.vtu")
    assert mesh.points.shape[0] == 100
