"""studies.shear_porosity and studies.shear_band, --quick, in-process: every file opens and the
numbers are physical (porosities as prepared, stress ratios, lid servo, band near the gap).

Both quick runs are seeded and the serial kernel is deterministic, so the measured values
quoted in the comments are what these runs give (about 22 s and 12 s of one core after numba
compilation: 250 discs at three porosities, 400 discs for the band).
"""

import json

import h5py
import matplotlib.image
import meshio
import numpy as np
import pytest

from micro.cli import run
from studies import shear_band
from studies.shear_porosity.analysis import BEHAVIOURS, behaviour
from studies.shear_porosity.cli import main as shear_porosity_main
from studies.shear_porosity.preparation import PSI_STATES, SIGMA, TARGETS


@pytest.fixture(scope="module")
def porosity_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("shear_porosity")
    return out, shear_porosity_main(["--quick", "--out", str(out)])


@pytest.fixture(scope="module")
def band_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("shear_band")
    return out, shear_band.main(["--quick", "--out", str(out)])


def test_porosity_files_open(porosity_run):
    out, rows = porosity_run
    saved = json.loads((out / "shear_porosity.json").read_text())
    assert len(saved["rows"]) == len(TARGETS) == 3
    assert saved["rows"][0]["scaling"]["kappa_s"] == pytest.approx(1e3)
    for name in ("tau", "volume", "network", "seeds"):
        path = out / f"shear_porosity_{name}.png"
        assert path.stat().st_size > 30_000
        assert matplotlib.image.imread(path).shape[0] > 400
    with h5py.File(out / "shear_porosity.h5") as handle:
        for target in TARGETS:
            group = handle[f"cohesive_kc8e8/eps_{target:.2f}/seed_1"]
            n = group["tau"].shape[0]
            assert n > 50 and group["volumetric_strain"].shape == (n,)
            assert group["sigma_split"].shape == (n,)
            assert group.attrs["behaviour"] in BEHAVIOURS
    mesh = meshio.read(out / "shear_porosity_cohesive_kc8e8_eps0.18_particles.vtu")
    assert mesh.points.shape[0] == 250 and "velocity" in mesh.point_data
    contacts = meshio.read(out / "shear_porosity_cohesive_kc8e8_eps0.18_contacts.vtu")
    assert contacts.cell_data["normal_force"][0].size > 250   # a connected network, Z > 2


def test_results_json_per_law_and_state(porosity_run):
    """results.json holds, per law and state, the keys of the study's docstring; with the one
    seed of the quick mode the intervals are null and the behaviour says so. The critical
    state of the kc = 8e8 N/m law (200 periodic discs, I = 1e-2) is reached, far looser than
    every Jenike state (measured eps_cs = 0.347 +- 0.007, psi = -0.19 to -0.15)."""
    out, _ = porosity_run
    saved = json.loads((out / "results.json").read_text())
    assert saved["seeds"] == [1] and saved["quick"]
    law = saved["laws"]["cohesive_kc8e8"]
    critical = law["critical_state"]
    assert critical["reached"] and 0.25 < critical["eps_cs"] < 0.45
    low, high = critical["eps_cs_ci"]
    assert low < critical["eps_cs"] < high
    assert set(law["states"]) == {f"{t:.2f}" for t in TARGETS}
    keys = {"porosity_interior", "porosity_cell", "psi", "eps_cs", "lid_stress_target",
            "lid_stress_mean", "lid_stress_error", "split_sigma_slab", "split_sigma_walls",
            "tau_peak", "tau_residual", "peak_ratio", "peak_ratio_ci", "volumetric_strain",
            "volumetric_strain_ci", "behaviour", "seeds", "particles"}
    for key, state in law["states"].items():
        assert keys <= set(state), keys - set(state)
        assert state["psi"] == pytest.approx(state["porosity_interior"] - critical["eps_cs"])
        assert state["psi"] < 0.0                       # denser than critical
        assert state["peak_ratio"] == pytest.approx(state["tau_peak"] / state["tau_residual"])
        assert state["peak_ratio_ci"] == [None, None]
        assert state["behaviour"] == "unresolved (one seed)"
        assert state["particles"] == 250 and state["seeds"] == [1]
        assert abs(state["lid_stress_error"]) < 0.02


def test_porosities_as_prepared(porosity_run):
    # interior porosity within 0.005 of 0.18 and 0.20 (measured 0.184, 0.199 with smooth ring
    # walls, three search rounds and the PI lid servo); 0.16 is met (0.163 with the proportional
    # lid) or, if no trial is within 0.005, the frictionless one is the closest and reported
    # (PI lid: 0.154 at mu_prep = 0, 0.152 and 0.166 at 0.021 and 0.042)
    _, rows = porosity_run
    reached = [row["consolidated"]["interior_porosity"] for row in rows]
    assert reached == sorted(reached) and reached[-1] - reached[0] > 0.02
    for row in rows:
        c = row["consolidated"]
        assert c["cell_porosity"] > c["interior_porosity"]   # looser disc layers at the walls
        if row["target_porosity"] > 0.16:
            assert row["target_met"]
        else:
            assert row["target_met"] or row["mu_prep"] == 0.0
        assert abs(c["sigma_lid"] / SIGMA - 1.0) < 0.02
        assert 0.4 < c["gap_over_height"] < 0.6


def test_shear_is_physical(porosity_run):
    _, rows = porosity_run
    for row in rows:
        end = row["end"]
        assert row["behaviour"] in BEHAVIOURS
        assert row["escaped"] == 0
        assert all(np.isfinite(value) for value in end.values())
        # smooth ring walls, PI lid: measured 0.77-0.87 (0.82-0.88 with the proportional lid,
        # 1.22-1.59 on the ring with sticky walls)
        assert 0.1 < end["tau_over_sigma_lid"] < 3.0
        assert 0.1 < end["friction_split"] < 3.0            # measured 0.77-0.87
        # the PI lid servo holds the dilating packing: mean lid stress -0.7 to +0.2 % off
        # 3 kPa (the proportional one lagged by +17.5 to +30 % at this I = 2e-3)
        assert abs(row["sigma_lid_mean_over_target"] - 1.0) < 0.02
        # the slab across the gap carries the lid's normal stress (the 2 % criterion; measured
        # 0.997-1.002 over the shear); the wall reading of the split plane as well
        assert row["slab_over_lid"] == pytest.approx(1.0, abs=0.02)
        assert row["split_sigma_slab"] == pytest.approx(row["split_sigma_walls"], rel=0.03)
        # the kc = 8e8 N/m law (Bo = 1.1) dilates at every porosity (measured +6.7 to +11.8 %)
        assert row["measures"]["volumetric_strain_end"] > 0.02
        assert row["behaviour"].endswith("with dilatancy")
        groups = row["dimensionless_groups"]
        assert groups["inertial_number"] == pytest.approx(2e-3, rel=1e-6)
        assert 1.0 < groups["bond_number"] < 1.3
        assert row["band_height"] > 2.0 * row["diameter"]
    # a resolved erf fit puts the shear zone at the split plane (measured -0.47, +0.84 and
    # -0.25 d from the gap, h_0.9 = 4.2-6.7 d, all three resolved with the smooth ring walls); a
    # shear spread over the cell is flagged (band_resolved False) and not held to this
    resolved = [row for row in rows if row["band_resolved"]]
    assert resolved
    for row in resolved:
        assert abs(row["band_centre"] - row["y_gap"]) < 3.0 * row["diameter"]


def test_behaviour_rules():
    d = 1.0
    u = np.linspace(0.01, 4.0, 400)
    peak = 1.0 + 0.6 * np.exp(-((u - 0.8) / 0.3) ** 2)
    assert behaviour(u, peak, 0.03 * u / 4, d)["name"] == \
        "peak then softening with dilatancy"
    assert behaviour(u, np.ones_like(u), 0.0 * u, d)["name"] == \
        "steady flow at constant volume"
    assert behaviour(u, 1.0 + 0.2 * u, -0.02 * u / 4, d)["name"] == \
        "hardening with compaction"


def test_band_files_and_numbers(band_run):
    out, result = band_run
    band, d = result["band"], result["diameter"]
    # measured with the smooth ring walls and the PI lid servo: y_c 1.69 +- 0.26 d below the
    # gap, h_sz = 10.2 +- 1.2 d in a cell 12.2 d high (proportional lid, about +20 % above its
    # target: 0.32 +- 0.14 d below, 9.4 +- 0.8 d; with the particles' law on the walls 4.6 +-
    # 0.3 d, 1.0 d below). The quick cell is too low for the zone to localise well: the bound
    # is the study's own "resolved" rule (the zone thinner than the cell)
    assert 0.0 < band["centre"] < band["lid_height_min"]
    assert abs(band["centre_over_gap_diameters"]) < 3.0
    assert 2.0 * d < band["height"] < band["lid_height_min"]
    assert 0.0 < band["height_stderr"] < band["height"]
    assert 0.0 < band["centre_stderr"] < 0.5 * d
    assert band["gamma"] == pytest.approx(band["shear_displacement"] / band["height"])
    assert 0.8 < band["jump_over_ring_velocity"] < 1.2    # measured 1.13 (0.96 P lid)
    assert result["escaped"] == 0
    with h5py.File(out / "shear_band.h5") as handle:
        velocity = handle["profile/velocity"][()]
        counts = handle["profile/counts"][()]
        assert np.all(np.isfinite(velocity[counts > 0]))
        # the top slabs move with the ring, the bottom ones far slower
        assert velocity[counts > 0][-1] > 3.0 * velocity[counts > 0][0]
        porosity = handle["profile/porosity"][()]
        assert np.all((porosity > 0.05) & (porosity < 0.6))
    assert matplotlib.image.imread(out / "shear_band.png").shape[0] > 400
    assert json.loads((out / "shear_band.json").read_text())["band"]["gamma"] > 0


@pytest.mark.parametrize("argv, name", [
    (["--presets", "granite"], "--laws/--presets"),
    (["--laws", "hooke", "hooke"], "--laws"),
    (["--seeds", "0"], "--seeds"),
    (["--travel", "-1"], "--travel"),
    (["--inertial", "0.5"], "--inertial"),
    (["--particles", "90"], "--particles"),
])
def test_bad_porosity_options(tmp_path, capsys, argv, name):
    # checked while parsing: status 2, one line naming the option, nothing written
    status = run(shear_porosity_main, "python -m studies.shear_porosity",
                 argv + ["--quick", "--out", str(tmp_path / "out")])
    error = capsys.readouterr().err.strip()
    assert status == 2 and len(error.splitlines()) == 1 and f"argument {name}:" in error
    assert not (tmp_path / "out").exists()


def test_bad_band_window(tmp_path, capsys):
    status = run(shear_band.main, "python -m studies.shear_band",
                 ["--quick", "--travel", "1", "--window", "2", "--out", str(tmp_path / "out")])
    error = capsys.readouterr().err.strip()
    assert status == 2 and "argument --window: 2 is not allowed: must be <= --travel = 1" in error
    assert not (tmp_path / "out").exists()


def test_friction_option_reaches_the_law():
    """--friction sets mu_s = mu_d of the real law (the calibration option), not the
    preparation's temporary mu_prep; the default is Table 1's 0.5."""
    from studies.shear_porosity.preparation import MU, study_cell
    assert MU == 0.5
    for mu in (0.1, MU):
        friction = study_cell("hooke", 91, 1, 1e-2, mu=mu).scene.contact.friction
        assert friction.mu_s == mu and friction.mu_d == mu


@pytest.fixture(scope="module")
def psi_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("shear_porosity_psi")
    rows = shear_porosity_main(["--quick", "--states", "psi", "--laws", "hooke", "--out",
                                str(out)])
    return out, rows


def test_psi_states_are_set_by_the_critical_state(psi_run):
    """``--states psi``: the targets are eps_cs + psi (psi = -0.02, 0, +0.02) of the law's own
    critical state; the loose target lies beyond the non-adhesive temporary law (its loosest
    trial, mu_prep = 1, reached 0.199 on these 250 discs) and is prepared by the adhesive route.
    Measured (seed 1): eps_cs = 0.2098 (200 periodic discs), reached psi -0.018, +0.007, +0.013.
    Asserted: the targets, the keys, the order of the reached porosities, the dense state dense
    of critical and the loose one loose of it, its trial adhesive."""
    out, rows = psi_run
    saved = json.loads((out / "results.json").read_text())
    assert saved["state_definition"] == "psi"
    law = saved["laws"]["hooke"]
    eps_cs = law["critical_state"]["eps_cs"]
    assert set(law["states"]) == {f"psi{psi:+.2f}" for psi in PSI_STATES}
    for psi in PSI_STATES:
        state = law["states"][f"psi{psi:+.2f}"]
        assert state["psi_target"] == psi
        assert state["target_porosity"] == pytest.approx(eps_cs + psi, abs=1e-4)
        assert state["psi"] == pytest.approx(state["porosity_interior"] - eps_cs)
    reached = [law["states"][f"psi{psi:+.2f}"]["porosity_interior"] for psi in PSI_STATES]
    assert reached == sorted(reached)
    assert law["states"]["psi-0.02"]["psi"] < 0.0 < law["states"]["psi+0.02"]["psi"]
    loose = next(row for row in rows if row["state"] == "psi+0.02")
    saved_rows = json.loads((out / "shear_porosity.json").read_text())
    trials = saved_rows["preparation"]["trials"]["1/hooke"]
    chosen = next(t for t in trials if t["mu_prep"] == loose["mu_prep"] and t["adhesive"])
    assert chosen["fill_area_fraction"] < 0.74
    with h5py.File(out / "shear_porosity.h5") as handle:
        assert set(handle["hooke"]) == {f"psi{psi:+.2f}" for psi in PSI_STATES}
