"""Bad AFM input is an error of one line that names the file, line, column and value (or a
named warning when the data are only implausible), before any linear algebra."""

import warnings

import numpy as np
import pytest

import micro.afm.fit as fit_module
from micro.afm import PullOffData, fit_pull_off
from micro.afm.data import MAX_FORCE, MAX_PLAUSIBLE_FORCE, MIN_PLAUSIBLE_FORCE
from micro.afm.io import (AFMDataError, ImplausibleDataWarning, parse_pull_off_csv,
                          plausibility_warnings, read_pull_off_csv)
from micro.afm.sample import sample_path
from micro.contact import LudingParameters, pull_off_force
from micro.validation import InputError, ParameterError

HEADER = "preload [nN],pull_off [nN]\n"
GOOD = HEADER + "10,20\n20,30\n30,40\n"
PRELOADS = np.geomspace(1e-8, 4e-7, 8)


def write(tmp_path, content, name="data.csv"):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return path


def error_of(error_class, call, *args):
    """The message of ``error_class`` raised by ``call(*args)``, checked to be one line."""
    with pytest.raises(error_class) as info:
        call(*args)
    assert type(info.value) is error_class
    assert isinstance(info.value, InputError)
    message = str(info.value)
    assert "\n" not in message
    return message


def messages_of(call, *args):
    """The ImplausibleDataWarning messages of ``call(*args)``, each checked to be one line."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call(*args)
    messages = [str(w.message) for w in caught if w.category is ImplausibleDataWarning]
    assert all("\n" not in message for message in messages)
    return messages


def test_byte_order_mark_is_accepted(tmp_path):
    plain = read_pull_off_csv(write(tmp_path, GOOD, "plain.csv"))
    for data in (read_pull_off_csv(write(tmp_path, "\ufeff" + GOOD, "bom.csv")),
                 parse_pull_off_csv("\ufeff" + GOOD)):
        np.testing.assert_array_equal(data.preload, plain.preload)
        np.testing.assert_array_equal(data.pull_off, plain.pull_off)


def test_duplicated_column_names_both_positions(tmp_path):
    path = write(tmp_path, "preload [nN],pull_off [nN],preload [uN]\n10,20,1\n")
    message = error_of(AFMDataError, read_pull_off_csv, path)
    assert message.startswith(str(path))
    assert "column 'preload' appears twice in the header (columns 1 and 3)" in message


@pytest.mark.parametrize("content, offset, fragment", [
    (b"\x89PNG\r\n\x1a\n", 0, "(0x89) is not UTF-8 text"),
    (HEADER.encode() + b"10,20\n\xff\xfe", len(HEADER) + 6, "(0xff) is not UTF-8 text"),
    (b"\xef\xbb\xbf" + HEADER.encode() + b"\xc3", 3 + len(HEADER), "(0xc3) is not UTF-8 text"),
    (b"PK\x03\x04\x14\x00\x06\x00", 5, "is a NUL (0x00)"),
], ids=["png", "invalid_byte", "invalid_byte_after_bom", "nul_byte_xlsx"])
def test_binary_file_names_the_byte_offset(tmp_path, content, offset, fragment):
    path = write(tmp_path, content)
    message = error_of(AFMDataError, read_pull_off_csv, path)
    assert message.startswith(f"{path}: byte {offset} ") and fragment in message
    assert "binary file" in message


def test_missing_file_and_directory_name_the_path(tmp_path):
    missing = tmp_path / "nowhere.csv"
    assert error_of(AFMDataError, read_pull_off_csv, missing) == f"{missing}: no such file"
    assert error_of(AFMDataError, read_pull_off_csv, tmp_path) == \
        f"{tmp_path}: is a directory, not a CSV file"


@pytest.mark.parametrize("cell, unit, expected", [
    ("1e300", "nN", "column 'pull_off' = 1e300 nN (1e+291 N) is out of range: forces must be "
                    "from 0 to 1 N = 1e+09 nN"),
    ("2", "N", "column 'pull_off' = 2 N is out of range: forces must be from 0 to 1 N "
               "(an AFM force above 1 N is no pull-off measurement)"),
])
def test_force_above_one_newton_is_an_error(tmp_path, cell, unit, expected):
    path = write(tmp_path, f"preload [{unit}],pull_off [{unit}]\n1e-8,2e-8\n1e-8,{cell}\n")
    message = error_of(AFMDataError, read_pull_off_csv, path)
    assert message.startswith(f"{path}, line 3: ") and expected in message


@pytest.mark.parametrize("cell", ["inf", "-inf", "nan", "1e400"])
def test_non_finite_value_is_an_error(tmp_path, cell):
    path = write(tmp_path, HEADER + f"10,20\n{cell},30\n")
    message = error_of(AFMDataError, read_pull_off_csv, path)
    assert message == (f"{path}, line 3: column 'preload' is {cell!r}; finite numbers only, "
                       f"from 0 to 1 N = 1e+09 nN")


def test_header_in_nN_over_values_in_N_warns(tmp_path):
    path = write(tmp_path, HEADER + "10,5e-9\n20,6e-9\n30,7e-9\n", "pull.csv")
    with pytest.warns(ImplausibleDataWarning,
                      match=r"column 'pull_off' \[nN\]: 3 of 3 pull-off forces are below 1e-12 "
                            r"N \(smallest 5e-18 N = 5e-09 nN\)"):
        read_pull_off_csv(path)
    path = write(tmp_path, HEADER + "1e-8,5e-9\n2e-8,6e-9\n3e-8,7e-9\n")
    messages = messages_of(read_pull_off_csv, path)
    assert len(messages) == 2 and all(message.startswith(f"{path}: ") for message in messages)
    assert "column 'preload' [nN]: 3 of 3 non-zero preloads are below" in messages[1]


def test_header_in_N_over_values_in_nN_warns():
    messages = messages_of(parse_pull_off_csv, "preload [N],pull_off [N]\n10e-3,2e-3\n20e-3,"
                                                "3e-3\n30e-3,4e-3\n", "data.csv")
    assert messages[0].startswith("data.csv: column 'pull_off' [N]: 3 of 3 pull-off forces are "
                                  "above 0.001 N (largest 0.004 N = 0.004 N)")


def test_all_zero_pull_offs_warn():
    with pytest.warns(ImplausibleDataWarning,
                      match=r"^data.csv: column 'pull_off' \[nN\]: all 3 pull-off forces are 0"):
        parse_pull_off_csv(HEADER + "10,0\n20,0\n30,0\n", "data.csv")


def test_equal_pull_offs_and_equal_or_zero_preloads_warn():
    assert messages_of(parse_pull_off_csv, HEADER + "10,20\n20,20\n30,20\n", "d.csv") == [
        "d.csv: column 'pull_off' [nN]: all 3 pull-off forces are equal (20 nN): a copied value?"]
    with pytest.warns(ImplausibleDataWarning, match=r"all 3 preloads are equal \(10 nN\): the "
                                                    r"slope kappa .* is not identified"):
        parse_pull_off_csv(HEADER + "10,20\n10,30\n10,40\n", "d.csv")
    with pytest.warns(ImplausibleDataWarning, match=r"all 3 preloads are 0: the slope kappa"):
        parse_pull_off_csv(HEADER + "0,20\n0,30\n0,40\n", "d.csv")


def test_zero_preloads_among_others_do_not_warn():
    assert messages_of(parse_pull_off_csv, HEADER + "0,20\n0,21\n30,40\n") == []


def test_plausibility_warnings_returns_the_messages():
    data = PullOffData(np.array([0.0, 1e-8]), np.array([2e-3, 2e-3]))
    messages = plausibility_warnings(data, "api", {"pull_off": "mN"})
    assert messages == [
        "api: column 'pull_off' [mN]: 2 of 2 pull-off forces are above 0.001 N (largest 0.002 N "
        "= 2 mN); AFM forces lie in [1e-12, 0.001] N: is the unit in the header right?",
        "api: column 'pull_off' [mN]: all 2 pull-off forces are equal (2 mN): a copied value?"]
    assert (MIN_PLAUSIBLE_FORCE, MAX_PLAUSIBLE_FORCE, MAX_FORCE) == (1e-12, 1e-3, 1.0)


def test_shipped_sample_reads_without_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        data = read_pull_off_csv(sample_path())
    assert plausibility_warnings(data) == []


@pytest.fixture
def no_scipy(monkeypatch):
    """Make every solver of the fit fail loudly: checks must come before them."""
    def refuse(*args, **kwargs):
        raise AssertionError("reached the solver")
    monkeypatch.setattr(fit_module.optimize, "least_squares", refuse)
    monkeypatch.setattr(fit_module, "bootstrap_t_intervals", refuse)
    monkeypatch.setattr(fit_module.np, "polyfit", refuse)


@pytest.mark.parametrize("bad, allowed", [
    (1e300, "pull_off[2] must be <= 1 N (an AFM force above 1 N is no pull-off measurement)"),
    (5.0, "pull_off[2] must be <= 1 N"),
    (np.inf, "pull_off[2] must be a finite real number"),
    (np.nan, "pull_off[2] must be a finite real number"),
])
def test_fit_refuses_huge_or_non_finite_forces_before_scipy(no_scipy, bad, allowed):
    pull_off = 5e-9 + 0.8 * PRELOADS
    pull_off[2] = bad
    message = error_of(ParameterError, fit_pull_off, PRELOADS, pull_off, 1e8, 2e8)
    assert message.startswith(f"pull_off[2] = {float(bad)!r} is not allowed")
    assert allowed in message
    # a PullOffData whose array was changed in place after it was checked
    data = PullOffData(PRELOADS, 5e-9 + 0.8 * PRELOADS)
    data.pull_off[2] = bad
    assert error_of(ParameterError, fit_pull_off, data, None, 1e8, 2e8) == message


def test_fit_refuses_a_huge_uncertainty_before_scipy(no_scipy):
    sigma = np.full(PRELOADS.size, 1e-9)
    sigma[0] = 1e300
    with pytest.raises(ParameterError) as info:
        fit_pull_off(PRELOADS, 5e-9 + 0.8 * PRELOADS, 1e8, 2e8, pull_off_sigma=sigma)
    assert str(info.value) == ("pull_off_sigma[0] = 1e+300 is not allowed: pull_off_sigma[0] "
                               "must be <= 1 N (an AFM force above 1 N is no pull-off "
                               "measurement)")


LAW = LudingParameters(k1=1e8, k2=2e8, kc=8e8, f0=5e-9)


@pytest.mark.parametrize("preload, name", [
    (-1e-7, "preload"),
    (np.array([1e-8, 0.0, -1e-7]), "preload[2]"),
    (np.array([[1e-8, 0.0], [-1e-7, 1e-8]]), "preload[1, 0]"),
])
def test_pull_off_force_refuses_negative_preload(preload, name):
    message = error_of(ParameterError, pull_off_force, LAW, preload)
    assert message == (f"{name} = -1e-07 is not allowed: {name} must be >= 0 (a preload F_N is "
                       f"a compressive force magnitude in N)")
    # zero and positive preloads keep Tomas' line
    good = np.array([0.0, 1e-7])
    np.testing.assert_allclose(pull_off_force(LAW, good),
                               (1 + LAW.kappa) * LAW.f0 + LAW.kappa * good, rtol=1e-12)
