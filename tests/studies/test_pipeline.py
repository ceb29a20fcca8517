"""The pipeline end to end (quick mode on the shipped sample, three seeds), its resume, its
output folder, its run store and the parameter sets that carry the AFM uncertainty.

A DEM run is chaotic: another CPU or build gives another trajectory, so whether a seed's central
locus is accepted or its FEM check passes is a sample, not a property of the code. The seed
tests therefore assert what must hold for every trajectory - the command finishes with status 0,
writes a complete report, and reports every gap with its reason - and physical bounds on the
numbers that exist; bit-identical claims are made only for a resume on this machine."""

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
import pyvista

from micro.afm.fit import fit_pull_off, kc_from_kappa
from micro.afm.sample import load_sample
from micro.contact import LudingParameters, pull_off_force
from micro.validation import ParameterError
from studies.pipeline.cli import FIGURES, main
from studies.pipeline.uncertainty import parameter_sets, typical_contact_force
from studies.run_store import RunStore, RunStoreWarning, checksum, code_version, run_all

PNG = b"\x89PNG\r\n\x1a\n"
SEEDS = (1, 2, 3)
#: files of an earlier run planted in the seed-1 folder before it runs (the stale-file case)
STALE = {"fem_check.png": PNG + b"stale PASS", "fem_check.json": b'{"passed": true}',
         "fem_point7.vtu": b"stale", "fields.png": PNG + b"stale"}


def _pipeline(out, seed):
    command = [sys.executable, "-m", "studies.pipeline", "--quick", "--out", str(out),
               "--seed", str(seed)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    return done


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    """The README's main command for seeds 1, 2, 3 (as subprocesses, the way a user runs it);
    the seed-1 folder holds stale files of an 'earlier run' first."""
    runs = {}
    for seed in SEEDS:
        out = tmp_path_factory.mktemp(f"pipeline_seed{seed}")
        if seed == 1:
            for name, data in STALE.items():
                (out / name).write_bytes(data)
        done = _pipeline(out, seed)
        results = json.loads((out / "results.json").read_text()) if done.returncode == 0 else None
        runs[seed] = (out, done, results)
    return runs


@pytest.mark.parametrize("seed", SEEDS)
def test_quick_pipeline_finishes_with_a_complete_report(seeds, seed):
    out, done, results = seeds[seed]
    assert done.returncode == 0, done.stderr[-3000:]
    headline = json.loads(done.stdout.strip().splitlines()[-1])
    assert headline["status"] == results["status"]
    assert (results["status"] == "complete") == (results["failures"] == [])
    assert headline["failures"] == [f"{f['stage']}: {f['what']}" for f in results["failures"]]
    text = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    produced = [name for name in FIGURES.values() if (out / name).exists()]
    for name in produced:
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 20_000, name
        assert f"]({name})" in text
    missing = set(FIGURES.values()) - set(produced)
    for name in missing:
        assert f"Missing figure: `{name}` was not produced" in text
    assert page.count("data:image/png;base64,") == len(produced)
    assert page.count("Missing figure") == len(missing)
    for chain in results["chains"]:       # every missing locus is a reported failure, with why
        if chain["locus"] is None:
            assert any(f["stage"] in ("yield locus", "DEM preshear") and f["what"] ==
                       chain["set"]["role"] for f in results["failures"])
            assert chain["error"] in text
    fem = results["fem"]
    if "skipped" in fem:
        assert "fem_check.png" in missing and fem["skipped"] in text
        assert any(f["stage"] == "FEM check" for f in results["failures"])
    else:
        assert "fem_check.png" in produced
        assert f"Consistency: **{'PASS' if fem['passed'] else 'FAIL'}**" in text
    assert "Quick mode gives up" in text


@pytest.mark.parametrize("seed", SEEDS)
def test_quick_pipeline_numbers_are_physical(seeds, seed):
    _, done, results = seeds[seed]
    assert done.returncode == 0, done.stderr[-3000:]
    fit = results["afm"]["fit"]
    assert 1e-9 < fit["f0"] < 20e-9 and 1e8 < fit["kc"] < 1e10
    assert len(results["chains"]) == 3
    low, high = (results["chains"][k]["set"]["pull_off"] for k in (1, 2))
    assert low < results["chains"][0]["set"]["pull_off"] < high
    for chain in results["chains"]:
        pre, locus = chain["preshear"], chain["locus"]
        if "failed" in pre:
            continue
        assert pre["sigma_pre"] == pytest.approx(3e3, rel=0.1)          # servo holds sigma_pre
        assert 0.1 < pre["steady"]["tau"] / pre["sigma_pre"] < 1.5
        groups = pre["dimensionless_groups"]
        assert groups["inertial_number"] == pytest.approx(1e-2, rel=0.1)
        assert groups["stiffness_number"] == pytest.approx(1e3, rel=0.1)
        assert 0.5 < groups["bond_number"] < 5
        if locus is not None:
            assert 0 < locus["phi_lin"] < 90 and locus["cohesion"] >= 0
            assert all(math.isfinite(locus[k]) for k in ("sigma_c", "sigma_1"))
            assert locus["sigma_1"] > pre["sigma_pre"]
    effect = results["band"]["adhesion_effect"]
    if "why" not in effect:
        tau = {c["set"]["role"]: {p["target_sigma"]: p["tau"] for p in c["points"]
                                  if "failed" not in p} for c in results["chains"]}
        common = sorted(set(tau["high"]) & set(tau["low"]))
        pairs = np.array([tau["high"][s] - tau["low"][s] for s in common])
        assert effect["difference"] == pytest.approx(pairs.mean(), rel=1e-12)
        t = effect["difference"] / effect["standard_error"]
        from scipy import stats
        assert effect["resolved"] == (abs(t) > stats.t.ppf(0.975, pairs.size - 1))
    fem = results["fem"]
    for point in fem["points"]:   # the FEM limit reproduces the locus (Davis, 5 % at ny = 4)
        assert point["tau_fem"] == pytest.approx(point["tau_locus"], rel=0.05)


def test_no_file_of_an_earlier_run_survives(seeds):
    out, done, results = seeds[1]
    assert done.returncode == 0, done.stderr[-3000:]
    for name, data in STALE.items():
        assert not (out / name).exists() or (out / name).read_bytes() != data, name
    assert not (out / "fem_point7.vtu").exists()
    assert set(results["files"]) <= {p.name for p in out.iterdir()} | {"runs/"}


def test_every_output_file_opens(seeds):
    out, done, results = seeds[2]
    assert done.returncode == 0, done.stderr[-3000:]
    with h5py.File(out / "pipeline.h5", "r") as handle:
        assert handle["afm/data/pull_off"].size > 10
        for chain in results["chains"]:
            group = handle[f"chains/{chain['set']['role']}"]
            if "failed" not in chain["preshear"]:
                done_points = [p for p in chain["points"] if "failed" not in p]
                assert group["shear_points"].shape == (len(done_points), 2)
    runs = sorted((out / "runs").glob("*.h5"))
    assert len(runs) == 3 + sum(len(c["points"]) for c in results["chains"])
    for name in results["files"]:
        if name.endswith((".vti", ".vtu")):
            assert pyvista.read(out / name).n_points > 0, name
        elif name.endswith(".h5"):
            with h5py.File(out / name, "r") as handle:
                assert len(handle.keys()) > 0


def _without_timings(results):
    out = json.loads(json.dumps(results, default=str))
    for key in ("wall_seconds", "dem_seconds", "runs"):
        out.pop(key)
    for chain in out["chains"]:
        chain["preshear"].pop("seconds", None)
    return out


def test_resume_reuses_finished_runs_and_gives_the_same_report(seeds):
    out, done, first = seeds[3]
    assert done.returncode == 0, done.stderr[-3000:]
    runs = sorted((out / "runs").glob("*.h5"))
    points = sorted((out / "runs").glob("point-*.h5"))
    removed = points[:4]            # an interrupted run: these shear points never finished
    for path in removed:
        path.unlink()
    again = main(["--quick", "--out", str(out), "--seed", "3"])
    assert again["runs"] == {"computed": len(removed), "reused": len(runs) - len(removed)}
    assert _without_timings(again) == _without_timings(first)


def test_killing_the_pipeline_leaves_no_worker(tmp_path):
    psutil = pytest.importorskip("psutil")
    command = [sys.executable, "-m", "studies.pipeline", "--quick", "--out",
               str(tmp_path / "out"), "--workers", "2"]
    parent = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              env=dict(os.environ, MPLBACKEND="Agg"))
    try:
        deadline = time.monotonic() + 120
        children = []
        while time.monotonic() < deadline and len(children) < 2:
            time.sleep(0.5)
            children = psutil.Process(parent.pid).children(recursive=True)
        assert len(children) >= 2, "the pool's workers never started"
        time.sleep(1.0)
        children = psutil.Process(parent.pid).children(recursive=True)
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        _, alive = psutil.wait_procs(children, timeout=15)
        alive = [c for c in alive if c.status() != psutil.STATUS_ZOMBIE]
        assert alive == [], f"workers alive after the parent was killed: {alive}"
    finally:
        if parent.poll() is None:
            parent.kill()


def test_run_store_distrusts_a_corrupt_file_a_foreign_spec_and_edited_data(tmp_path):
    store = RunStore(tmp_path)
    spec = {"seed": 1, "sigma": 3e3}
    result = {"tau": 1.0, "curve": np.arange(3.0), "nested": {"scene": "x" * 100_000}}
    store.save("point", spec, result, "code-a")
    back = store.load("point", spec, "code-a")
    assert back["tau"] == 1.0 and back["nested"]["scene"] == "x" * 100_000
    assert np.array_equal(back["curve"], np.arange(3.0))
    assert checksum(back) == checksum(result)
    assert store.load("point", {"seed": 2, "sigma": 3e3}, "code-a") is None   # none stored
    path = store.path("point", spec, "code-a")
    with h5py.File(path, "r+") as handle:          # a value edited inside the run file
        handle["result/curve"][1] = 7.0
    with pytest.warns(RunStoreWarning, match=rf"{path.name}.*checksum"):
        assert store.load("point", spec, "code-a") is None
    with h5py.File(path, "r+") as handle:          # an attribute edited
        handle["result/curve"][1] = 1.0
        handle["result"].attrs["tau"] = "2.0"
    with pytest.warns(RunStoreWarning, match="checksum"):
        assert store.load("point", spec, "code-a") is None
    path.write_bytes(b"not hdf5")
    with pytest.warns(RunStoreWarning, match=rf"{path.name}.*cannot be read"):
        assert store.load("point", spec, "code-a") is None
    other = {"seed": 3}
    store.save("point", other, {"tau": 2.0}, "code-a")
    store.path("point", other, "code-a").rename(path)
    with pytest.warns(RunStoreWarning, match="another spec"):
        assert store.load("point", spec, "code-a") is None


def test_run_store_keys_runs_by_the_code_that_made_them(tmp_path):
    store = RunStore(tmp_path)
    spec = {"x": 1.0}
    store.save("square", spec, {"value": 1.0}, "old-code")
    assert store.path("square", spec, "old-code") != store.path("square", spec, "new-code")
    assert store.load("square", spec, "new-code") is None           # not reused after an edit
    store.path("square", spec, "old-code").rename(store.path("square", spec, "new-code"))
    with pytest.warns(RunStoreWarning, match="other code"):
        assert store.load("square", spec, "new-code") is None


def test_code_version_follows_the_source(tmp_path, monkeypatch):
    import studies.run_store as run_store
    module = tmp_path / "runner.py"
    module.write_text("def f(spec):\n    return {'value': 1.0}\n")
    function = type("F", (), {})()   # any object inspect maps to the file
    monkeypatch.setattr(run_store.inspect, "getsourcefile", lambda _: str(module))
    first = code_version(function)
    module.write_text("def f(spec):\n    return {'value': 2.0}\n")
    run_store._source_digest.cache_clear()
    assert code_version(function) != first
    run_store._source_digest.cache_clear()


def _square(spec):
    return {"value": spec["x"] ** 2}


def test_run_all_keeps_order_counts_and_recomputes_after_a_checksum_mismatch(tmp_path):
    from concurrent.futures import ThreadPoolExecutor
    store = RunStore(tmp_path)
    specs = [{"x": float(x)} for x in range(5)]
    with ThreadPoolExecutor(2) as pool:
        first = run_all(_square, "square", specs, store, pool)
        again = run_all(_square, "square", specs, store, pool)
        path = store.path("square", specs[2], code_version(_square))
        with h5py.File(path, "r+") as handle:
            handle["result"].attrs["value"] = "5.0"
        with pytest.warns(RunStoreWarning, match=path.name):
            third = run_all(_square, "square", specs, store, pool)
    assert [r["value"] for r in first] == [r["value"] for r in again] == [0, 1, 4, 9, 16]
    assert [r["value"] for r in third] == [0, 1, 4, 9, 16]
    assert (store.computed, store.reused) == (6, 9)


def test_parameter_sets_bracket_the_pull_off_interval():
    """The low/high sets move |f_pull|(F_N) by -+ 1.96 s with s from Monte Carlo of the fit's
    covariance in (f0, kappa) (independent of the delta method; 20,000 draws: standard error of
    s about 0.5 %, the law is bilinear there, so 3 % covers both); the conjugate sets leave
    |f_pull| unchanged to first order: what is left is exactly the bilinear cross term."""
    fit = fit_pull_off(load_sample(), None, 1e8, 2e8, bootstrap_replicates=200)
    force = typical_contact_force(3e3, 3e-6, 3e-6)
    assert force == pytest.approx(math.pi * 3e3 * 9e-12 / 3.28, rel=1e-12)
    sets = parameter_sets(fit, force, conjugate=True)
    by_role = {s.role: s for s in sets}
    # the fit is linear in (f0, kappa): its Gaussian lives there (kc = kc(kappa) from the fit)
    dkc = 1e8 * 2e8 * 1e8 / (1e8 - fit.kappa * 1e8) ** 2
    back = np.diag([1.0, 1.0 / dkc])
    draws = np.random.default_rng(7).multivariate_normal(
        [fit.f0, fit.kappa], back @ fit.covariance @ back, 20_000)
    pulls = [float(pull_off_force(LudingParameters(k1=1e8, k2=2e8, kc=kc_from_kappa(k, 1e8, 2e8),
                                                   f0=f0), force))
             for f0, k in draws if f0 > 0 and 0 <= k < 0.99]
    spread = np.std(pulls)
    half = 0.5 * (by_role["high"].pull_off - by_role["low"].pull_off)
    assert half == pytest.approx(1.96 * spread, rel=0.03)
    central = by_role["central"]
    kappa = lambda kc: kc * (2e8 - 1e8) / (1e8 * (2e8 + kc))   # noqa: E731
    for role in ("conjugate+", "conjugate-"):
        # |f_pull| = (1 + kappa) f0 + kappa F is bilinear: with no first-order change the
        # whole difference is the cross term df0 dkappa
        s = by_role[role]
        cross = (s.f0 - central.f0) * (kappa(s.kc) - kappa(central.kc))
        assert s.pull_off - central.pull_off == pytest.approx(cross, rel=1e-3)


def test_parameter_sets_reject_an_interval_without_support():
    fit = fit_pull_off(load_sample(), None, 1e8, 2e8, bootstrap_replicates=200)
    wide = dataclasses.replace(fit, covariance=fit.covariance * 400.0)
    with pytest.raises(ParameterError, match="no data supports"):
        parameter_sets(wide, typical_contact_force(3e3, 3e-6, 3e-6))
