"""Quick modes of studies.accuracy_cost and studies.effect_cost: every file opens, every row is
finite, the references are exact, physics checks that can fail, and a dask.distributed
executor gives the same numbers as the process pool."""

import json
import math
from concurrent.futures import ProcessPoolExecutor

import matplotlib.image
import numpy as np
import pytest

from studies import effect_cost
from studies.accuracy_cost.cli import main as accuracy_cost_main
from studies.accuracy_cost.sweeps import BASE_QUICK, run_cost, run_specs
from studies.runner import Runner

pytestmark = pytest.mark.slow


def test_accuracy_cost_quick(tmp_path, capsys):
    result = accuracy_cost_main(["--quick", "--out", str(tmp_path)])
    json.loads(capsys.readouterr().out.strip().splitlines()[-1])   # the headline
    saved = json.loads((tmp_path / "accuracy_cost.json").read_text())
    assert saved["mode"] == "quick" and set(saved["sweeps"]) == set(result["sweeps"])
    png = tmp_path / "accuracy_cost.png"
    assert png.stat().st_size > 20_000 and matplotlib.image.imread(png).shape[0] > 300
    text = (tmp_path / "accuracy_cost.md").read_text()
    assert "## Recommendation" in text and "0 (ref)" in text
    sweeps = result["sweeps"]
    assert {"time_step", "particles", "inertial", "stiffness", "stiffness_cohesion",
            "coarse_graining", "fem_mesh"} <= set(sweeps)
    for name, rows in sweeps.items():
        assert len(rows) >= 2, name
        references = [r for r in rows if r["reference"]]
        assert len(references) == 1 and references[0]["error"] == 0.0, name
        assert rows[-1]["reference"], name   # the most accurate setting is listed last
        for r in rows:
            assert math.isfinite(r["error"]) and math.isfinite(r["wall_seconds"]), (name, r)
            assert r["wall_seconds"] > 0 and math.isfinite(r["noise"]) and r["noise"] >= 0
    for name in ("time_step", "particles", "inertial", "stiffness"):
        for r in sweeps[name]:
            # a cohesive packing at 3 kPa: a plausible steady friction, with a scatter
            assert 0.2 < r["value_measured"] < 1.5 and r["scatter"] > 0, (name, r)
    # time step: dt = t_c / N_c exactly, so dt N_c is the same for every row
    dt_nc = [r["dt"] * r["steps_per_contact"] for r in sweeps["time_step"]]
    assert np.allclose(dt_nc, dt_nc[0], rtol=1e-12)
    # FEM: the split box converges from above towards Davis' simple-shear value, and the
    # error against the finest mesh falls with every refinement
    fem = sweeps["fem_mesh"]
    errors = [abs(r["error"]) for r in fem]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    davis = [r["error_vs_davis"] for r in fem]
    assert all(e > 0 for e in davis) and all(a > b for a, b in zip(davis, davis[1:])), davis
    assert all(r["completed"] for r in fem)
    # coarse graining with periodic images: the cell mean of the field is the Love-Weber
    # stress (sum rule), and the local noise falls with the width
    cg = [r for r in sweeps["coarse_graining"] if not r["reference"]]
    assert len(cg) >= 3
    assert all(abs(r["mean_deviation"]) < 1e-3 for r in cg), [r["mean_deviation"] for r in cg]
    rms = [r["error"] for r in cg]
    assert all(a > b for a, b in zip(rms, rms[1:])), rms


def _tiny_sweep():
    base = dict(BASE_QUICK, particles=32, transient=0.05, window=0.12, blocks=4,
                samples_per_block=5)
    return [dict(base, steps_per_contact=20), dict(base, steps_per_contact=50, cohesion=True)]


def _numbers(result):
    out = [result["tau_over_sigma"], result["tau_over_sigma_se"], result["tau"],
           result["sigma"], result["dt"], float(result["steps"])] + result["block_values"]
    if "cohesion" in result:
        out += [result["cohesion"]["c_ss"], result["cohesion"]["c_ss_se"]]
    return np.array(out)


def test_dask_executor_matches_process_pool():
    distributed = pytest.importorskip("distributed")
    specs = run_specs(_tiny_sweep())
    with ProcessPoolExecutor(max_workers=2) as pool:
        local = Runner(executor=pool).map(specs, cost=run_cost)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = Runner(executor=client.get_executor()).map(specs, cost=run_cost)
    for a, b in zip(local, remote):
        assert a["params"] == b["params"]
        np.testing.assert_allclose(_numbers(b), _numbers(a), rtol=1e-12, atol=0.0)
    # the two settings really differ (so equality is not trivial)
    assert local[0]["dt"] != local[1]["dt"]


def test_effect_cost_quick(tmp_path, capsys):
    result = effect_cost.main(["--quick", "--out", str(tmp_path), "--steps", "500"])
    json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    saved = json.loads((tmp_path / "effect_cost.json").read_text())
    assert len(saved["rows"]) == len(effect_cost.variants())
    assert "| default |" in (tmp_path / "effect_cost.md").read_text()
    rows = {r["variant"]: r for r in result["rows"]}
    assert rows["default"]["ratio_per_step"] == 1.0 and rows["default"]["cpu_ratio_per_step"] == 1.0
    for r in result["rows"]:
        assert math.isfinite(r["ratio_per_step"]) and r["ratio_per_step"] > 0
        assert math.isfinite(r["ratio_per_strain"]) and r["seconds_per_step"] > 0
    # without adhesion the stiffest branch is k2 = 2e8 instead of kc = 8e8 N/m: dt doubles
    assert rows["adhesion off"]["dt"] / rows["default"]["dt"] == pytest.approx(2.0, rel=1e-9)
    # the audit at d = 3 um, 3 kPa: gravity negligible, adhesion comparable to contact forces
    audit = result["audit"]
    assert audit["gravity_ratio"] < 1e-4 and 0.3 < audit["bond_number"] < 5.0
    assert any("adhesion is off" in w for w in rows["adhesion off"]["audit_verdict"])
    assert any("gravity is on but negligible" in w for w in rows["gravity on"]["audit_verdict"])
