"""studies.runner: the RunSpec key (stable, order-independent, follows the code), the run store
(checksums, code hash, distrust), Runner.map (order kept, most expensive first, stored runs
reused, errors) and the options. Threads or a fake executor stand in for the process pool
except in one test; nothing here runs a DEM."""

import hashlib
import importlib.util
import json
import math
import subprocess
import sys
from argparse import Namespace
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from pathlib import Path

import h5py
import numpy as np
import pytest

import studies.runner as runner_module
from micro.validation import ParameterError
from studies.runner import (RunSpec, RunStore, RunStoreWarning, Runner, add_run_options, by_mode,
                            checksum, code_version, parser, plain)

ROOT = Path(__file__).resolve().parents[2]


def _square(spec):
    return {"value": spec["x"] ** 2, "curve": np.arange(3.0) * spec["x"]}


def _cube(spec):
    return {"value": spec["x"] ** 3}


def _fails_at_three(spec):
    if spec["x"] == 3:
        raise RuntimeError("x = 3 fails")
    return {"value": spec["x"]}


class _Recording(Executor):
    """Runs each submission at once, in this thread, and records the order of the x's."""

    def __init__(self):
        self.order = []

    def submit(self, fn, /, *args, **kwargs):
        self.order.append(args[1]["x"])      # args = (run function, params)
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as error:          # as a real executor: the error is the future's
            future.set_exception(error)
        return future


# ----------------------------------------------------------------------------- RunSpec
def test_runspec_key_is_the_store_key_of_its_kind_params_and_code():
    spec = RunSpec("square", _square, {"x": 2.0, "sizes": (1, 2)})
    code = code_version(_square)
    assert spec.code == code and len(code) == 16
    # the key scheme of the store files (unchanged, so stored runs of the same code are found)
    text = json.dumps(["square", {"sizes": [1, 2], "x": 2.0}, code], sort_keys=True,
                      separators=(",", ":"))
    assert spec.key == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert spec.key == RunStore.key("square", {"x": 2.0, "sizes": [1, 2]}, code)
    assert RunStore.key("point", {"seed": 1, "sigma": 3e3}, "code-a") == "845182bc9767263a"
    assert spec.params == {"x": 2.0, "sizes": [1, 2]}      # plain data, JSON-read
    with pytest.raises(AttributeError):
        spec.kind = "other"                                  # frozen


def test_runspec_is_hashable_and_independent_of_the_key_order():
    a = RunSpec("square", _square, {"x": 1.0, "seed": 3})
    b = RunSpec("square", _square, {"seed": 3, "x": 1.0})
    assert a == b and hash(a) == hash(b) and a.key == b.key and len({a, b}) == 1
    assert a != RunSpec("cube", _square, {"x": 1.0, "seed": 3})
    assert a != RunSpec("square", _cube, {"x": 1.0, "seed": 3})
    assert a.key != RunSpec("square", _square, {"x": 1.0, "seed": 4}).key
    assert a.key != RunSpec("cube", _square, {"x": 1.0, "seed": 3}).key


def test_runspec_key_is_the_same_in_another_process():
    spec = RunSpec("point", plain, {"sigma": 600.0, "seed": 1, "drop": 0.03})
    code = ("from studies.runner import RunSpec, plain; "
            "print(RunSpec('point', plain, {'drop': 0.03, 'seed': 1, 'sigma': 600.0}).key)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == spec.key


def test_runspec_key_changes_with_the_code(tmp_path):
    module = tmp_path / "run_module.py"
    module.write_text("def f(spec):\n    return {'value': 1.0}\n")
    loader = importlib.util.spec_from_file_location("run_module", module)
    loaded = importlib.util.module_from_spec(loader)
    loader.loader.exec_module(loaded)
    spec = RunSpec("f", loaded.f, {"x": 1.0})
    first = spec.key
    assert spec.key == first                                   # stable while the code is
    module.write_text("def f(spec):\n    return {'value': 2.0}\n")
    runner_module._source_digest.cache_clear()
    try:
        assert spec.key != first and spec.code != code_version(_square)
    finally:
        runner_module._source_digest.cache_clear()


def test_code_version_follows_the_source(tmp_path, monkeypatch):
    module = tmp_path / "runner.py"
    module.write_text("def f(spec):\n    return {'value': 1.0}\n")
    function = type("F", (), {})()   # any object inspect maps to the file
    monkeypatch.setattr(runner_module.inspect, "getsourcefile", lambda _: str(module))
    first = code_version(function)
    module.write_text("def f(spec):\n    return {'value': 2.0}\n")
    runner_module._source_digest.cache_clear()
    assert code_version(function) != first
    runner_module._source_digest.cache_clear()


def test_runspec_refuses_what_cannot_be_a_key():
    with pytest.raises(TypeError, match="JSON-serialisable"):
        RunSpec("square", _square, {"x": object()})
    with pytest.raises(ValueError, match="kind"):
        RunSpec("two words", _square, {"x": 1.0})
    with pytest.raises(TypeError, match="not a function"):
        RunSpec("square", "not callable", {"x": 1.0})


# ----------------------------------------------------------------------------- run store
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
    assert path.name == "point-845182bc9767263a.h5"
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


# ----------------------------------------------------------------------------- Runner.map
def test_map_keeps_order_counts_and_recomputes_after_a_checksum_mismatch(tmp_path):
    store = RunStore(tmp_path)
    specs = [RunSpec("square", _square, {"x": float(x)}) for x in range(5)]
    with ThreadPoolExecutor(2) as pool:
        runner = Runner(store=store, executor=pool)
        first = runner.map(specs)
        again = runner.map(specs)
        path = store.path("square", specs[2].params, code_version(_square))
        assert path == tmp_path / f"square-{specs[2].key}.h5"
        with h5py.File(path, "r+") as handle:
            handle["result"].attrs["value"] = "5.0"
        with pytest.warns(RunStoreWarning, match=path.name):
            third = runner.map(specs)
    assert [r["value"] for r in first] == [r["value"] for r in again] == [0, 1, 4, 9, 16]
    assert [r["value"] for r in third] == [0, 1, 4, 9, 16]
    assert all(isinstance(r["curve"], np.ndarray) for r in first + again + third)
    assert (runner.computed, runner.reused) == (6, 9)


def test_map_submits_the_most_expensive_first_and_returns_in_order():
    specs = [RunSpec("square", _square, {"x": float(x)}) for x in (1, 4, 2, 4, 3)]
    pool = _Recording()
    results = Runner(executor=pool).map(specs, cost=lambda spec: spec.params["x"])
    assert pool.order == [4.0, 4.0, 3.0, 2.0, 1.0]          # equal costs keep their order
    assert [r["value"] for r in results] == [1, 16, 4, 16, 9]
    pool = _Recording()
    Runner(executor=pool).map(specs)                          # no cost: in order
    assert pool.order == [1.0, 4.0, 2.0, 4.0, 3.0]
    pool = _Recording()                                       # FEM first, as accuracy_cost does
    mixed = [RunSpec("fem", _cube, {"x": 9.0})] + specs[:2]
    Runner(executor=pool).map(mixed, cost=lambda s: math.inf if s.kind == "fem" else s.params["x"])
    assert pool.order == [9.0, 4.0, 1.0]


def test_map_reuses_stored_runs_prepares_only_when_needed_and_times_them(tmp_path):
    specs = [RunSpec("square", _square, {"x": float(x)}) for x in range(3)]
    calls = []
    pool = _Recording()
    runner = Runner(store=RunStore(tmp_path), executor=pool)
    first = runner.map(specs, prepare=lambda: calls.append("prepare"))
    assert calls == ["prepare"] and pool.order == [0.0, 1.0, 2.0]
    seconds = [runner.seconds(spec) for spec in specs]
    assert all(s >= 0 and math.isfinite(s) for s in seconds)
    later = Runner(store=RunStore(tmp_path), executor=_Recording())   # a rerun of the study
    again = later.map(specs, prepare=lambda: calls.append("again"))
    assert calls == ["prepare"] and later.executor.order == []         # nothing to compute
    assert (later.computed, later.reused) == (0, 3)
    assert [later.seconds(spec) for spec in specs] == seconds           # read from the files
    for a, b in zip(first, again):
        assert a["value"] == b["value"] and np.array_equal(a["curve"], b["curve"])
    more = specs + [RunSpec("square", _square, {"x": 7.0})]
    later.map(more)
    assert later.executor.order == [7.0] and (later.computed, later.reused) == (1, 6)
    assert math.isnan(later.seconds(RunSpec("square", _square, {"x": 8.0})))
    # without a store every map computes every run
    bare = Runner(executor=_Recording())
    bare.map(specs)
    bare.map(specs)
    assert bare.executor.order == [0.0, 1.0, 2.0] * 2 and (bare.computed, bare.reused) == (6, 0)


def test_map_raises_a_run_error_and_keeps_the_runs_saved_before(tmp_path):
    specs = [RunSpec("value", _fails_at_three, {"x": x}) for x in range(5)]
    runner = Runner(store=RunStore(tmp_path), executor=_Recording())
    with pytest.raises(RuntimeError, match="x = 3 fails"):
        runner.map(specs)
    # the runs that finished are saved (here all but x = 3), so a rerun computes only it
    assert runner.computed == 4 and len(list(tmp_path.glob("value-*.h5"))) == 4
    with pytest.raises(ValueError, match="argument tuples"):
        runner.map(specs, arguments=[(spec.params,) for spec in specs[:2]])
    with pytest.raises(RuntimeError, match="executor"):
        Runner().map(specs)


def test_runner_starts_a_process_pool_and_a_store_and_fresh_empties_it(tmp_path):
    folder = tmp_path / "out" / "runs"
    specs = [RunSpec("echo", plain, {"x": float(x), "y": [1, 2]}) for x in range(3)]
    options = Namespace(workers=2, scheduler=None, fresh=False)
    with Runner.from_options(options, store=folder, progress=None) as runner:
        first = runner.map(specs)
        assert runner.store.folder == folder
    assert runner.executor is None and runner.store is None            # given back on exit
    assert first == [{"x": float(x), "y": [1, 2]} for x in range(3)]
    assert len(list(folder.glob("echo-*.h5"))) == 3
    with Runner.from_options(options, store=folder) as runner:
        assert runner.map(specs) == first and runner.reused == 3
    options.fresh = True
    with Runner.from_options(options, store=folder) as runner:
        assert runner.map(specs[:1]) == first[:1] and runner.computed == 1
    assert len(list(folder.glob("echo-*.h5"))) == 1


def test_progress_bar_counts_every_run_of_the_study(capsys):
    runner = Runner(executor=_Recording(), progress="runs")
    runner.expect(5)
    runner.map([RunSpec("square", _square, {"x": float(x)}) for x in range(2)])
    assert (runner.bar.n, runner.bar.total) == (2, 5)
    runner.skip(1)
    runner.map([RunSpec("square", _square, {"x": float(x)}) for x in range(10, 14)])
    assert (runner.bar.n, runner.bar.total) == (7, 7)            # more than announced
    runner.__exit__(None, None, None)
    assert runner.bar is None and "7/7" in capsys.readouterr().out


# ----------------------------------------------------------------------------- options
def test_common_options_and_the_quick_switch(tmp_path):
    arguments = parser("python -m studies.example", "an example", "results/example")
    add_run_options(arguments, store=True)
    options = arguments.parse_args(["--quick", "--workers", "3", "--out", str(tmp_path)])
    assert (options.quick, options.workers, options.scheduler, options.fresh) == \
        (True, 3, None, False)
    assert options.out == tmp_path and options.debug is False
    assert by_mode(options, 200, 100) == 100
    assert by_mode(Namespace(quick=False), "full", "quick") == "full"
    without = parser("python -m studies.example", "an example", "results/example")
    add_run_options(without)
    assert not hasattr(without.parse_args([]), "fresh")


def test_fresh_that_cannot_delete_is_a_user_error(tmp_path, monkeypatch):
    folder = tmp_path / "runs"
    folder.mkdir()

    def refuse(path):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(runner_module.shutil, "rmtree", refuse)
    with pytest.raises(ParameterError, match="--fresh"):
        Runner(store=folder, executor=_Recording(), fresh=True).__enter__()
