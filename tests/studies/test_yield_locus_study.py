"""Smoke test of studies.yield_locus --quick: the loci are physical and every file opens."""

import json

import h5py
import matplotlib.image
import meshio
import numpy as np
import pytest

from studies import yield_locus


def test_yield_locus_study_quick(tmp_path, capsys):
    rows = yield_locus.main(["--quick", "--out", str(tmp_path)])
    headline = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(headline) == set(yield_locus.PRESETS)
    # a DEM run is chaotic: on another machine a locus may be rejected - then its row says why
    by_name = {row["preset"]: row for row in rows if "failed" not in row}
    assert all(row["failed"] for row in rows if "failed" in row)
    for row in by_name.values():
        assert 5.0 < row["phi_lin"] < 60.0 and np.isfinite(row["cohesion"])
        assert row["sigma_1"] > row["preshear"][0]  # the major principal stress exceeds sigma_pre
    # load-dependent adhesion: the kc = 8e8 N/m law is far more cohesive than Hooke + f0
    if {"cohesive_kc8e8", "hooke"} <= set(by_name):
        assert by_name["cohesive_kc8e8"]["cohesion"] > by_name["hooke"]["cohesion"] + 300.0
    saved = json.loads((tmp_path / "yield_locus.json").read_text())
    assert saved["thickness_convention"] == "L_z = mean diameter" and len(saved["rows"]) == 3
    with h5py.File(tmp_path / "yield_locus.h5") as handle:
        assert set(handle) == set(yield_locus.PRESETS)
        assert handle["hooke/shear_points"].shape[1] == 2
    image = matplotlib.image.imread(tmp_path / "yield_locus.png")
    assert image.shape[0] > 300 and image.shape[1] > 300
    mesh = meshio.read(tmp_path / "yield_locus_hooke_particles.vtu")
    assert mesh.points.shape[0] == 100


def test_a_failed_run_or_a_rejected_locus_is_reported_not_raised():
    """A physical outcome is a result: the study's row says why instead of the study crashing
    (the flat points give phi_lin = 0, which homogenize rejects)."""
    from studies.pipeline.runs import YieldRuns
    from studies.yield_locus import _outcome, markdown
    failed = YieldRuns(pre={"failed": "no steady state: ...", "cause": "max_strain"}, points=[],
                       preshear_seconds=1.0, points_seconds=0.0)
    assert _outcome(failed, 0.1) == (None, "no steady state: ...")
    pre = {"sigma_pre": 3e3, "steady": {"tau": 1.5e3, "strain": 0.4}}
    flat = YieldRuns(pre=pre, points=[{"sigma": s, "tau": 900.0} for s in (600.0, 1200.0)],
                     preshear_seconds=1.0, points_seconds=1.0)
    locus, why = _outcome(flat, 0.1)
    assert locus is None and why.startswith("locus rejected:") and "phi_lin" in why
    good = YieldRuns(pre=pre, points=[{"sigma": s, "tau": 300.0 + 0.4 * s}
                                      for s in (600.0, 1200.0, 1800.0)],
                     preshear_seconds=1.0, points_seconds=1.0)
    locus, why = _outcome(good, 0.1)
    assert why is None and locus.cohesion == pytest.approx(300.0)
    table = markdown([{"preset": "hooke", "failed": why or "locus rejected: x"}])
    assert "| hooke | no locus: locus rejected: x |" in table
