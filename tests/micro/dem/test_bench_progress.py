"""The benchmark command line (tiny run) and the progress display."""

import json
import shutil

import pytest

from dem_helpers import sheared_packing
from micro import bench
from micro.dem.engine import Engine
from micro.dem.layout import HeightServo


def test_bench_last_line_is_json(capsys):
    bench.main(["--particles", "150", "--steps", "20", "--warmup", "5", "--repeat", "1"])
    last = capsys.readouterr().out.strip().splitlines()[-1]
    result = json.loads(last)
    for key in ("particle_steps_per_s", "contacts_per_particle", "particles", "steps",
                "threads"):
        assert key in result
    assert result["particles"] == 150 and result["steps"] == 20
    assert result["particle_steps_per_s"] > 0 and 2.0 < result["contacts_per_particle"] < 6.0


def test_progress_bar_and_quiet_mode(capsys):
    engine = Engine(sheared_packing(30, shear_rate=1e5, seed=31))
    engine.run(40, sample_every=20, progress=True)
    err = capsys.readouterr().err
    assert "40/40" in err and "steps/s" in err
    engine.run(40, sample_every=20, progress=False)
    assert capsys.readouterr().err == ""


def test_sheared_cohesive_replicas_report_the_ensemble_against_one_thread(capsys):
    bench.main(["--workload", "sheared-cohesive", "--particles", "64", "--steps", "20",
                "--warmup", "10", "--repeat", "1", "--replicas", "2", "--threads", "2"])
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["replicas"] == 2 and result["threads"] == 2 and result["particles"] == 64
    for key in ("one_thread_particle_steps_per_s", "speedup_vs_one_thread", "python_fraction",
                "contacts_per_particle"):
        assert result[key] > 0 or key == "python_fraction"
    assert 0.0 <= result["python_fraction"] < 1.0


def test_the_hooke_equivalent_continues_the_state_with_lammps_physics():
    engine = bench.sheared_cohesive_engine(64, seed=2)
    engine.advance(50)
    twin = bench.hooke_equivalent(engine)
    for name in ("position", "velocity", "omega", "spring", "box"):
        assert (getattr(twin.state, name) == getattr(engine.state, name)).all(), name
    assert twin.state.delta_max is None                       # no plasticity, no history
    assert twin.scene.effects == bench.PRESETS["lammps"] and twin.scene.dt == engine.scene.dt
    assert twin.scene.lees_edwards.normal_stress is None       # fixed volume, as in LAMMPS
    assert twin.state.height_servo[HeightServo.ACTIVE] == 0.0  # no height servo


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (apt-get install lammps) absent")
def test_lammps_runs_on_the_sheared_cohesive_state(capsys):
    bench.main(["--workload", "sheared-cohesive", "--particles", "200", "--steps", "50",
                "--warmup", "20", "--repeat", "1", "--lammps"])
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["lammps_particle_steps_per_s"] > 0 and result["ratio"] > 0
    assert result["equivalent_ratio"] > 0
