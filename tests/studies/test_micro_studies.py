"""Smoke tests of the micro-scale studies: they run, their numbers are sane, files open."""

import json

import h5py
import matplotlib.image
import numpy as np
import pytest

from micro.afm.sample import TRUTH
from studies import afm_fit, contact_law


def last_json_line(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def assert_png(path, min_pixels=200):
    image = matplotlib.image.imread(path)
    assert image.shape[0] >= min_pixels and image.shape[1] >= min_pixels


def test_afm_fit_study(tmp_path, capsys):
    afm_fit.main(["--quick", "--out", str(tmp_path)])
    headline = last_json_line(capsys)
    # the shipped synthetic sample was made with f0 = 5 nN, kc = 8e8 N/m: its fit must cover it
    assert headline["f0_interval"][0] <= TRUTH.f0 <= headline["f0_interval"][1]
    assert headline["kc_interval"][0] <= TRUTH.kc <= headline["kc_interval"][1]
    assert 0 < headline["kappa"] < 1 and 0.1 < headline["bond_number"] < 10
    saved = json.loads((tmp_path / "afm_fit.json").read_text())
    assert saved["fit"]["points"] == 24 and saved["truth"]["kc"] == TRUTH.kc
    with h5py.File(tmp_path / "afm_fit.h5") as handle:
        assert handle["data/preload"].shape == (24,)
        assert np.all(handle["fit/band_low"][:] <= handle["fit/pull_off"][:])
    assert_png(tmp_path / "afm_fit.png")


def test_afm_fit_study_on_a_user_file_without_sigmas(tmp_path, capsys):
    csv = tmp_path / "mine.csv"
    loads = np.geomspace(10, 300, 10)
    csv.write_text("preload [nN],pull_off [nN]\n" + "".join(
        f"{x:.4f},{(1.8 * 5 + 0.8 * x) * (1 + 0.05 * np.sin(i)):.4f}\n"
        for i, x in enumerate(loads)))
    afm_fit.main(["--data", str(csv), "--out", str(tmp_path / "out"), "--quick"])
    headline = last_json_line(capsys)
    assert headline["kappa"] == pytest.approx(0.8, rel=0.1, abs=0)
    saved = json.loads((tmp_path / "out" / "afm_fit.json").read_text())
    assert saved["fit"]["uncertainty"] == "estimated" and "truth" not in saved


def test_contact_law_study(tmp_path, capsys):
    report = contact_law.main(["--quick", "--out", str(tmp_path)])
    last_json_line(capsys)
    assert len(report) == 4
    for values in report.values():
        assert values["f_min_path"] == pytest.approx(values["f_min_closed_form"], rel=1e-9, abs=0)
        assert abs(values["f_hys_at_delta_0_path"]) < 1e-12
    plastic = [v for k, v in report.items() if "plastic flow limit" in k][0]
    assert len(plastic["branches_visited"]) == 4
    assert_png(tmp_path / "contact_law.png")
    with h5py.File(tmp_path / "contact_law.h5") as handle:
        assert len(handle) == 4
