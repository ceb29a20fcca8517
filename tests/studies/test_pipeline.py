"""The pipeline end to end (quick mode on the shipped sample), its resume, its run store and
the parameter sets that carry the AFM uncertainty."""

import dataclasses
import json
import math

import h5py
import numpy as np
import pytest
import pyvista

from micro.afm.fit import fit_pull_off, kc_from_kappa
from micro.afm.sample import load_sample
from micro.contact import LudingParameters, pull_off_force
from micro.validation import ParameterError
from studies.pipeline.cli import main
from studies.pipeline.uncertainty import parameter_sets, typical_contact_force
from studies.run_store import RunStore, run_all

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("pipeline")
    return out, main(["--quick", "--out", str(out)])


def test_quick_pipeline_numbers_are_physical(quick):
    _, results = quick
    fit = results["afm"]["fit"]
    assert 1e-9 < fit["f0"] < 20e-9 and 1e8 < fit["kc"] < 1e10
    assert len(results["chains"]) == 3
    for chain in results["chains"]:
        pre, locus = chain["preshear"], chain["locus"]
        assert pre["sigma_pre"] == pytest.approx(3e3, rel=0.1)          # servo holds sigma_pre
        assert 0.1 < pre["steady"]["tau"] / pre["sigma_pre"] < 1.5
        groups = pre["dimensionless_groups"]
        assert groups["inertial_number"] == pytest.approx(1e-2, rel=0.1)
        assert groups["stiffness_number"] == pytest.approx(1e3, rel=0.1)
        assert 0.5 < groups["bond_number"] < 5
        assert locus is not None, chain["error"]
        assert 0 <= locus["phi_lin"] < 60
        assert -3e3 < locus["cohesion"] < 6e3
        assert all(math.isfinite(locus[k]) for k in ("sigma_c", "sigma_1", "ffc"))
        assert locus["sigma_1"] > pre["sigma_pre"]
    low, high = (results["chains"][k]["set"]["pull_off"] for k in (1, 2))
    assert low < results["chains"][0]["set"]["pull_off"] < high
    effect = results["band"]["adhesion_effect"]
    assert math.isfinite(effect["difference"]) and effect["standard_error"] > 0
    tau = {c["set"]["role"]: np.array([p["tau"] for p in c["points"]]) for c in results["chains"]}
    assert effect["difference"] == pytest.approx(np.mean(tau["high"] - tau["low"]), rel=1e-12)
    t = effect["difference"] / effect["standard_error"]              # paired t, 3 dof
    assert effect["resolved"] == (abs(t) > 3.182)                     # t_0.975(3) = 3.182
    fem = results["fem"]
    assert len(fem["points"]) == 4
    for point in fem["points"]:   # the FEM limit reproduces the locus (Davis, 5 % at ny = 4)
        assert point["tau_fem"] == pytest.approx(point["tau_locus"], rel=0.05)


def test_every_output_file_opens(quick):
    out, results = quick
    saved = json.loads((out / "results.json").read_text())
    assert saved["chains"][0]["locus"]["phi_lin"] == pytest.approx(
        results["chains"][0]["locus"]["phi_lin"], rel=1e-12)
    for name in ("pipeline.h5", "fields.h5"):
        with h5py.File(out / name, "r") as handle:
            assert len(handle.keys()) > 0
    with h5py.File(out / "pipeline.h5", "r") as handle:
        assert handle["chains/central/shear_points"].shape == (4, 2)
        assert handle["afm/data/pull_off"].size > 10
    runs = sorted((out / "runs").glob("*.h5"))
    assert len(runs) == 15                                  # 3 preshears + 12 shear points
    fields = pyvista.read(out / "fields.vti")
    assert fields.n_points > 100 and "stress" in " ".join(fields.array_names)
    for name in ("cell_particles.vtu", "cell_contacts.vtu", "fem_point0.vtu"):
        mesh = pyvista.read(out / name)
        assert mesh.n_points > 0
    for name in ("afm_fit.png", "contact_law.png", "shear_curves.png", "yield_locus.png",
                 "fem_check.png", "fields.png"):
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 20_000, name
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 6
    assert "Quick mode gives up" in (out / "report.md").read_text()


def _without_timings(results):
    out = json.loads(json.dumps(results, default=str))
    for key in ("wall_seconds", "dem_seconds", "runs"):
        out.pop(key)
    return out


def test_resume_reuses_finished_runs_and_gives_the_same_report(quick):
    out, first = quick
    points = sorted((out / "runs").glob("point-*.h5"))
    for path in points[:4]:         # an interrupted run: four shear points never finished
        path.unlink()
    again = main(["--quick", "--out", str(out)])
    assert again["runs"] == {"computed": 4, "reused": 11}
    assert _without_timings(again) == _without_timings(first)


def test_run_store_rejects_a_corrupt_file_and_a_foreign_spec(tmp_path):
    store = RunStore(tmp_path)
    spec = {"seed": 1, "sigma": 3e3}
    store.save("point", spec, {"tau": 1.0, "curve": np.arange(3.0),
                               "nested": {"scene": "x" * 100_000}})
    back = store.load("point", spec)
    assert back["tau"] == 1.0 and back["nested"]["scene"] == "x" * 100_000
    assert np.array_equal(back["curve"], np.arange(3.0))
    assert store.load("point", {"seed": 2, "sigma": 3e3}) is None
    store.path("point", spec).write_bytes(b"not hdf5")
    with pytest.raises(ParameterError, match="run file"):
        store.load("point", spec)
    other = {"seed": 3}
    store.save("point", other, {"tau": 2.0})
    store.path("point", other).rename(store.path("point", spec))
    with pytest.raises(ParameterError, match="spec asked for"):
        store.load("point", spec)


def _square(spec):
    return {"value": spec["x"] ** 2}


def test_run_all_keeps_order_and_counts(tmp_path):
    from concurrent.futures import ThreadPoolExecutor
    store = RunStore(tmp_path)
    specs = [{"x": float(x)} for x in range(5)]
    with ThreadPoolExecutor(2) as pool:
        first = run_all(_square, "square", specs, store, pool, progress=lambda _: None)
        again = run_all(_square, "square", specs, store, pool, progress=lambda _: None)
    assert [r["value"] for r in first] == [r["value"] for r in again] == [0, 1, 4, 9, 16]
    assert (store.computed, store.reused) == (5, 5)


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
