"""The pipeline end to end (quick mode on the shipped sample, seed 2: the README's main command
runs the default seed 1 before the tests), its resume, its output folder and the parameter sets
that carry the AFM uncertainty (its run store: test_runner.py).

A DEM run is chaotic: another CPU or build gives another trajectory, so whether a seed's central
locus is accepted or its continuum prediction holds is a sample, not a property of the code. The seed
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

PNG = b"\x89PNG\r\n\x1a\n"
SEEDS = (2,)
#: files of an earlier run planted in the seed's folder before it runs (the stale-file case)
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
    """The README's main command for each of SEEDS (as subprocesses, the way a user runs it);
    every folder holds stale files of an 'earlier run' first."""
    runs = {}
    for seed in SEEDS:
        out = tmp_path_factory.mktemp(f"pipeline_seed{seed}")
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
            assert any(f["stage"] in ("yield locus", "DEM replicated test") and f["what"] ==
                       chain["set"]["role"] for f in results["failures"])
            assert chain["error"] in text
        for seed in chain["failed_seeds"]:      # and so is every packing that failed
            assert any(f["stage"] == "DEM preshear" and f["what"] ==
                       f"{chain['set']['role']}, packing seed {seed}"
                       for f in results["failures"])
    continuum = results["continuum"]
    if not continuum["predictions"]:
        assert "predictions.png" in missing and continuum["why_not"] in text
        assert any(f["stage"] == "continuum prediction" for f in results["failures"])
    else:
        assert "predictions.png" in produced
        assert f"Prediction: **{'HOLDS' if continuum['passed'] else 'FAILS'}**" in text
        assert (not continuum["passed"]) == any(f["stage"] == "continuum prediction"
                                                for f in results["failures"])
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
        test, locus = chain["test"], chain["locus"]
        if "tau_pre" not in test:
            continue
        assert test["sigma_pre"] == pytest.approx(3e3, rel=0.1)          # servo holds sigma_pre
        assert 0.1 < test["tau_pre"] / test["sigma_pre"] < 1.5
        assert test["preparations"] == len(chain["seeds"])
        assert all(len(taus) == len(chain["seeds"]) for taus in chain["packing_tau"])
        for point, taus in zip(test["points"], chain["packing_tau"]):  # one snapshot each
            assert point["tau"] == pytest.approx(np.mean(taus), rel=1e-9)
        groups = test["dimensionless_groups"]
        assert groups["inertial_number"] == pytest.approx(1e-2, rel=0.1)
        assert groups["stiffness_number"] == pytest.approx(1e3, rel=0.1)
        assert 0.5 < groups["bond_number"] < 5
        if locus is not None:
            assert 0 < locus["phi_lin"] < 90 and locus["cohesion"] >= 0
            assert all(math.isfinite(locus[k]) for k in ("sigma_c", "sigma_1"))
            assert locus["sigma_1"] > test["sigma_pre"]
    effect = results["band"]["adhesion_effect"]
    if "why" not in effect:         # one pair per packing seed in both sets (common seeds)
        chain = {c["set"]["role"]: c for c in results["chains"]}
        high, low = chain["high"], chain["low"]
        common = sorted(set(high["seeds"]) & set(low["seeds"]))
        pairs = np.array([np.mean([h[high["seeds"].index(s)] - w[low["seeds"].index(s)]
                                   for h, w in zip(high["packing_tau"], low["packing_tau"])])
                          for s in common])
        assert effect["pairs"] == pairs.size
        assert effect["difference"] == pytest.approx(pairs.mean(), rel=1e-12)
        t = effect["difference"] / effect["standard_error"]
        from scipy import stats
        assert effect["resolved"] == (abs(t) > stats.t.ppf(0.975, pairs.size - 1))
    continuum = results["continuum"]
    for p in continuum["predictions"]:
        if "failed" in p:
            continue
        # the smooth FEM specimen is the closed form of the fitted c, phi; rough platens add
        # a few per cent (docs/macro.md "Biaxial test")
        assert p["fem_smooth"] == pytest.approx(p["closed_form"], rel=1e-6)
        assert p["fem_smooth"] <= p["fem"] <= 1.3 * p["fem_smooth"]
        assert p["dem_ci"][0] <= p["dem"] <= p["dem_ci"][1]
        assert p["dem"] > p["sigma_3_measured"]              # the box carries a deviator


def test_no_file_of_an_earlier_run_survives(seeds):
    out, done, results = seeds[SEEDS[0]]
    assert done.returncode == 0, done.stderr[-3000:]
    for name, data in STALE.items():
        assert not (out / name).exists() or (out / name).read_bytes() != data, name
    assert not (out / "fem_point7.vtu").exists()
    assert set(results["files"]) <= {p.name for p in out.iterdir()} | {"runs/"}


def test_every_output_file_opens(seeds):
    out, done, results = seeds[SEEDS[0]]
    assert done.returncode == 0, done.stderr[-3000:]
    with h5py.File(out / "pipeline.h5", "r") as handle:
        assert handle["afm/data/pull_off"].size > 10
        for chain in results["chains"]:
            group = handle[f"chains/{chain['set']['role']}"]
            assert len(group.get("preshear", {})) == len(chain["seeds"])
            if chain["packing_tau"]:
                points = len(chain["test"]["points"])
                assert group["shear_points"].shape == (points, 2)
                assert group["shear_point_values"].shape == (points, len(chain["seeds"]), 1)
    stored = {kind: len(list((out / "runs").glob(f"{kind}-*.h5")))
              for kind in ("preshear", "point", "critical_preshear", "curve", "biaxial")}
    assert stored["preshear"] == stored["point"] == 0
    # three packings per set (the central set's are the continuum prediction's); per packing
    # that reached a critical state four shear points, the control and the continued preshear;
    # the boxes
    assert stored["critical_preshear"] == 9
    good = sum(len(c["seeds"]) for c in results["chains"])
    assert stored["curve"] == 6 * good
    assert stored["biaxial"] in (0, 9)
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
        chain["test"].pop("wall_seconds", None)
    return out


def test_resume_reuses_finished_runs_and_gives_the_same_report(seeds):
    # the seed's folder, after test_every_output_file_opens has read it (the file runs in order)
    seed = SEEDS[0]
    out, done, first = seeds[seed]
    assert done.returncode == 0, done.stderr[-3000:]
    runs = sorted((out / "runs").glob("*.h5"))
    curves = sorted((out / "runs").glob("curve-*.h5"))
    removed = curves[:4]            # an interrupted run: these shear curves never finished
    for path in removed:
        path.unlink()
    again = main(["--quick", "--out", str(out), "--seed", str(seed)])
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
