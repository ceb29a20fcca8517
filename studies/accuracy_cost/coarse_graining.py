"""The coarse-graining sweep of :mod:`studies.accuracy_cost`: the Gaussian fields of the
contact stress at several widths on the snapshots of one Lees-Edwards run, with its periodic
images added (:func:`periodic_snapshot`), against the cell's Love-Weber value (the study's
docstring, "Coarse graining"). It runs in the study's own process on the snapshots that the
base DEM run returned.
"""

from __future__ import annotations

import math
import time

import numpy as np

#: the Gaussian kernel's cut [widths] for the field sweep
FIELD_CUT = 3.0


def periodic_snapshot(frame: dict):
    """A :class:`homogenize.snapshot.Snapshot` of a Lees-Edwards cell with its periodic images
    (x images shifted by the cell width, y images by the height and the Lees-Edwards offset,
    moving with the image velocity), so that fields are exact up to the cell edges."""
    from homogenize.snapshot import Snapshot
    a = frame["arrays"]
    (lx, ly), offset, image_velocity = frame["length"], frame["le_offset"], frame["le_velocity"]
    offset = (offset + 0.5 * lx) % lx - 0.5 * lx
    n = a["positions"].shape[0]
    shifts = [(i, j) for j in (-1, 0, 1) for i in (-2, -1, 0, 1, 2)]
    pos, vel, contacts = [], [], []
    for k, (i, j) in enumerate(shifts):
        pos.append(a["positions"] + [i * lx + j * offset, j * ly])
        vel.append(a["velocities"] + [j * image_velocity, 0.0])
        contacts.append(a["contacts"] + k * n)
    reps = len(shifts)
    tile = lambda v: None if v is None else np.concatenate([v] * reps)  # noqa: E731
    return Snapshot(positions=np.vstack(pos), radii=tile(a["radii"]), masses=tile(a["masses"]),
                    velocities=np.vstack(vel), spins=tile(a["spins"]),
                    rotations=tile(a["rotations"]), contacts=np.vstack(contacts),
                    forces=tile(a["forces"]), branch=tile(a["branch"]),
                    thickness=a["thickness"], time=a["time"])


def cg_sweep(frames, widths) -> tuple[list[dict], dict]:
    """Coarse-graining rows (the study's docstring) on the snapshot dicts of one run."""
    from homogenize.coarse_grain import Gaussian, Grid, coarse_grain
    from homogenize.regions import Box as Region
    from homogenize.stress import contact_stress
    snaps = [periodic_snapshot(f) for f in frames]
    tiny = Grid(snaps[0].positions[0], (1e-9, 1e-9), (1, 1))
    coarse_grain(snaps[0], tiny, Gaussian(1e-7))   # compile or load the kernels untimed
    boxes = [(f["origin"], f["length"]) for f in frames]    # (x0, y0), (L_x, L_y) [m]
    d = 2.0 * float(np.mean(frames[0]["arrays"]["radii"]))
    shape = tuple(max(int(round(boxes[-1][1][a] / (0.25 * d))), 1) for a in range(2))
    grids = [Grid((lo[0], lo[1]), (size[0] / shape[0], size[1] / shape[1]), shape)
             for lo, size in boxes]
    cells = [Region((lo[0], lo[1]), (lo[0] + size[0], lo[1] + size[1])) for lo, size in boxes]
    t0 = time.perf_counter()
    exact = np.mean([-contact_stress(s, cell)[0, 1] for s, cell in zip(snaps, cells)])
    lw_seconds = time.perf_counter() - t0
    per_snapshot = np.array([-contact_stress(s, cell)[0, 1] for s, cell in zip(snaps, cells)])
    scatter = float(per_snapshot.std(ddof=1) / math.sqrt(len(snaps))) if len(snaps) > 1 else 0.0
    min_length = min(min(size[0], size[1]) for _, size in boxes)
    rows = []
    for factor in widths:
        width = factor * d
        # fields only, no gradients: the cut at 3 w suffices (docs/homogenize.md, "Gradients of
        # coarse-grained fields") and keeps the widths this study has always measured
        kernel = Gaussian(width, cut=FIELD_CUT)
        if 2.0 * kernel.cutoff > min_length:
            continue  # a support (2 kernel.cutoff = 6 w across) wider than the cell averages it
        start = time.perf_counter()
        fields = [coarse_grain(s, g, kernel) for s, g in zip(snaps, grids)]
        seconds = time.perf_counter() - start
        local = np.mean([-np.asarray(f.contact_stress)[..., 0, 1] for f in fields], axis=0)
        rows.append({"sweep": "coarse_graining", "quantity": "local shear stress",
                     "parameter": "w/d", "value": factor, "reference": False,
                     "value_measured": float(np.sqrt(np.mean(local**2))),
                     "error": float(np.sqrt(np.mean((local - exact)**2)) / abs(exact)),
                     "mean_deviation": float((local.mean() - exact) / abs(exact)),
                     "scatter": scatter, "noise": scatter / abs(exact), "resolved": True,
                     "nodes": int(np.prod(shape)), "wall_seconds": seconds,
                     "cpu_seconds": seconds})
    rows.append({"sweep": "coarse_graining", "quantity": "local shear stress",
                 "parameter": "w/d", "value": math.inf, "reference": True,
                 "value_measured": float(exact), "error": 0.0, "mean_deviation": 0.0,
                 "scatter": scatter, "noise": scatter / abs(exact), "resolved": False,
                 "nodes": 1, "wall_seconds": lw_seconds, "cpu_seconds": lw_seconds,
                 "snapshots": len(snaps)})
    info = {"snapshots": len(snaps), "grid_shape": shape, "spacing_over_d": 0.25,
            "cut_over_width": FIELD_CUT,
            "cell_shear_stress": float(exact), "particles": int(frames[0]["arrays"]["radii"].size)}
    return rows, info
