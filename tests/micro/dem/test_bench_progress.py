"""The benchmark command line (tiny run) and the progress display."""

import json

from dem_helpers import sheared_packing
from micro import bench
from micro.dem.engine import Engine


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
