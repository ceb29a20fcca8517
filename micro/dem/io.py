"""The HDF5 run file: one file per run, rewritten atomically at every checkpoint.

Layout::

    /                attrs: scene (JSON), provenance (JSON: package and numba versions,
                     effects, dt, steps per contact time, threads),
                     dimensionless_groups (JSON: inertial number,
                     stiffness number, granular and gravity Bond numbers, largest overlap over
                     diameter, at the checkpoint), failure (JSON, only after a divergence)
    /series/<name>   1-D time series (step, time, energies, coordination, stresses, walls)
    /snapshots/<k>   position, velocity, radius, omega, angle, pair_i, pair_j, contact record
    /checkpoint      every State array + attrs step, time: enough to continue bit-identically

A checkpoint writes the whole file under a temporary name (``<path>.tmp``), copying the existing
snapshots, and then renames it over the old file with :func:`os.replace` (atomic on POSIX), so
a crash leaves either the old or the new complete file. After a divergence the file keeps the
last good checkpoint and gains a ``failure`` attribute with the diagnostic.
"""

from __future__ import annotations

import json
import os
from importlib import metadata

import h5py
import numba
import numpy as np

from micro.dem.scene import Scene


def provenance(engine) -> dict:
    try:
        version = metadata.version("cohesive-powder-toolkit")
    except metadata.PackageNotFoundError:
        version = "0.1.0 (not installed)"
    return {"package": "cohesive-powder-toolkit", "package_version": version,
            "numba_version": numba.__version__, "numpy_version": np.__version__,
            "effects": engine.scene.effects.key, "contact_model": engine.scene.contact.key,
            "dt": engine.scene.dt, "threads": engine.threads,
            "critical_time_step": engine.scene.critical_time_step,
            "steps_per_contact": engine.scene.steps_per_contact}


class RunFile:
    """Writer of one run file (see module docstring)."""

    def __init__(self, path, scene: Scene):
        self.path = os.fspath(path)
        self.scene = scene
        self.pending = []

    def exists(self) -> bool:
        return os.path.exists(self.path)

    def add_snapshot(self, engine) -> None:
        """Queue a snapshot of the current state (written with the next checkpoint)."""
        s = engine.state
        snap = {"position": s.position.copy(), "velocity": s.velocity.copy(),
                "radius": s.radius.copy(), "pair_i": s.pair_i.copy(), "pair_j": s.pair_j.copy(),
                "wall_offset": s.wall_offset.copy(), "wall_normal": s.wall_normal.copy()}
        if s.omega is not None:
            snap["omega"] = s.omega.copy()
            snap["angle"] = s.angle.copy()
        if engine.record.shape[0] == s.pair_i.shape[0]:
            snap["contact_record"] = engine.record.copy()
        snap["step"] = s.step
        snap["time"] = s.time
        self.pending.append(snap)

    def write_checkpoint(self, engine, series: list) -> None:
        tmp = self.path + ".tmp"
        with h5py.File(tmp, "w") as out:
            out.attrs["scene"] = self.scene.to_json()
            out.attrs["provenance"] = json.dumps(provenance(engine))
            # I, kappa_s, Bo, gravity Bond number, largest overlap: reported per run
            out.attrs["dimensionless_groups"] = json.dumps(
                {k: float(v) for k, v in engine.dimensionless_groups().items()})
            group = out.create_group("series")
            if series:
                for key in series[0]:
                    group.create_dataset(key, data=np.array([row[key] for row in series]))
            snaps = out.create_group("snapshots")
            if self.exists():
                with h5py.File(self.path, "r") as old:
                    if "snapshots" in old:
                        for name in old["snapshots"]:
                            old.copy(old["snapshots"][name], snaps, name=name)
            for snap in self.pending:
                g = snaps.create_group(f"{snap['step']:012d}")
                for key, value in snap.items():
                    if isinstance(value, np.ndarray):
                        g.create_dataset(key, data=value)
                    else:
                        g.attrs[key] = value
            self.pending = []
            ck = out.create_group("checkpoint")
            for name, value in engine.state.arrays().items():
                ck.create_dataset(name, data=value)
            ck.attrs["step"] = engine.state.step
            ck.attrs["time"] = engine.state.time
        os.replace(tmp, self.path)

    def write_failure(self, diagnostic: dict) -> None:
        if not self.exists():
            return
        with h5py.File(self.path, "a") as out:
            out.attrs["failure"] = json.dumps(diagnostic, default=str)


def read_checkpoint(path):
    """(scene, state arrays, series rows) from a run file."""
    with h5py.File(os.fspath(path), "r") as f:
        scene = Scene.from_json(f.attrs["scene"])
        arrays = {name: np.array(f["checkpoint"][name]) for name in f["checkpoint"]}
        keys = list(f["series"])
        columns = {k: np.array(f["series"][k]) for k in keys}
    count = len(next(iter(columns.values()))) if columns else 0
    series = [{k: columns[k][r].item() for k in keys} for r in range(count)]
    return scene, arrays, series


def read_series(path) -> dict:
    with h5py.File(os.fspath(path), "r") as f:
        return {k: np.array(f["series"][k]) for k in f["series"]}
