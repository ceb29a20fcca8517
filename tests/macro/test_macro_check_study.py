"""Smoke test of ``python -m studies.macro_check --quick`` (both modes)."""
import json
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import meshio
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(args, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "studies.macro_check", "--quick", "--out", str(tmp_path), *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert any("limit shear stress" in line for line in lines)
    return json.loads(lines[-1])


def _check_files(files):
    for key, path in files.items():
        path = Path(path)
        assert path.exists() and path.stat().st_size > 0, key
        if path.suffix == ".png":
            assert mpimg.imread(path).ndim == 3
        elif path.suffix == ".json":
            assert isinstance(json.loads(path.read_text()), dict)
        elif path.suffix == ".vtu":
            mesh = meshio.read(path)
            assert mesh.points.shape[0] > 0 and "plastic_shear_strain" in mesh.cell_data


def test_parameters_mode(tmp_path):
    out = _run(["--c", "10", "--phi", "30", "--psi", "30", "--sigma", "50"], tmp_path)
    # +2.8 % above c + sigma tan(phi) = 38.87 Pa on the quick ny = 4 box (verification tables)
    assert out["tau_limit"] == pytest.approx(38.8675, rel=0.05) and out["completed"]
    assert {Path(p).suffix for p in out["files"].values()} == {".png", ".json", ".vtu"}
    _check_files(out["files"])


def test_locus_mode(tmp_path):
    locus = {"cohesion": 1000.0, "phi_lin": 25.0, "dilatancy_angle": None,
             "shear_points": [[1000.0, 1466.3], [3000.0, 2398.9]], "tau_interval": [[1400, 1530], [2300, 2500]]}
    path = tmp_path / "locus.json"
    path.write_text(json.dumps({"yield_locus": locus}))
    out = _run(["--locus", str(path)], tmp_path / "out")
    assert out["passed"] is True and len(out["tau_limit"]) == 2
    _check_files(out["files"])
