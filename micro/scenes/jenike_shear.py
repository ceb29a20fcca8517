"""Shearing the 2D Jenike cell (:mod:`micro.scenes.jenike`) with the readings beyond the cell
protocol's: the stresses on the split plane along the travel (:func:`split_plane_record`), the
particle motion averaged over the last stretch of travel (:func:`shear_with_window`,
:class:`MotionWindow`) and the containment check (:func:`escaped`). SI units (compression
positive); F_k is the force of the discs on wall k, W L_z the cell's cross-section.

Split plane: the walls that touch discs above the split plane y = y_gap are the upper side
walls, the lid and the lower ring's rim; in quasi-static balance the force the discs below the
plane exert on those above it is minus the sum of the forces on those walls, so

    tau_split = -sum F_x / (W L_z),    sigma_split = sum F_y / (W L_z)          [Pa]

(the upper rim pushes on lower-ring discs and is left out; the cell's own tau = F_s / (W L_z)
includes it). The bottom's normal stress is sigma_bottom = -F_y,bottom / (W L_z) [Pa].

Motion window: over a stretch of shear of duration T [s] each disc's mean velocity is
Delta x / T [m/s], its mean spin Delta theta / T [rad/s] and its position the mean of the
window's snapshots [m] (the slab profiles and the erf fit of the shear zone are
:mod:`homogenize.shear_band`'s, on these arrays).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from micro.scenes.jenike import JenikeGeometry, drive, jenike_measurements
from micro.validation import in_range, positive

WINDOW_SNAPSHOTS = 10             # snapshots of the motion window of :func:`shear_with_window`
#: the columns of :func:`split_plane_record`, in order
RECORD_COLUMNS = ("shear_displacement", "tau", "sigma_lid", "lid_height", "tau_split",
                  "sigma_split", "sigma_bottom", "step", "time")


@dataclass(frozen=True, eq=False)
class MotionWindow:
    """Particle motion averaged over a stretch of shear of duration T [s] (SI):
    positions (n, 2) the mean of the snapshot positions [m], velocities (n, 2) the mean
    velocity Delta x / T [m/s], spins (n,) the mean spin Delta theta / T [rad/s], snapshots
    (k, n, 2) positions [m], radii (n,) [m], lid_heights (k,) [m], duration T [s], travel
    [m] of the ring over the window and the shear displacement at its start [m]."""

    positions: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    snapshots: np.ndarray
    radii: np.ndarray
    lid_heights: np.ndarray
    duration: float
    travel: float
    start: float


def _join(records):
    return {key: np.concatenate([r[key] for r in records]) for key in records[0]}


def split_plane_record(engine, geometry: JenikeGeometry, travel: float,
                       samples_per_diameter: int = 50, reader=None) -> dict:
    """Drive the upper ring for a further ``travel`` [m] (:func:`micro.scenes.jenike.drive`,
    in chunks of max(1, int(d / (v dt) / samples_per_diameter)) steps, i.e. about
    ``samples_per_diameter`` readings per mean diameter d of travel) and read the cell after
    every chunk. Arrays [SI], keys RECORD_COLUMNS: shear_displacement u [m],
    tau = F_s / (W L_z), sigma_lid [Pa], lid_height [m], tau_split, sigma_split and
    sigma_bottom [Pa] (module docstring), step and time [s]. ``reader`` (a function of the
    engine returning a dict of floats) adds its keys as columns, read at every reading; with
    a reader the last step of each chunk is observed, so it may read the contact records
    (the trajectory is the same either way)."""
    positive("travel", travel)
    positive("samples_per_diameter", samples_per_diameter)
    chunk = max(1, int(geometry.diameter / (geometry.drive_velocity * engine.scene.dt)
                       / samples_per_diameter))
    above = list(geometry.upper_walls + (geometry.lid, geometry.lower_rim))
    area = geometry.area
    rows, extra = [], []
    for reading in drive(engine, geometry, travel, chunk, observe=reader is not None):
        force = engine.state.wall_force
        rows.append((reading.shear_displacement, reading.tau, reading.sigma_lid,
                     reading.lid_height, -force[above, 0].sum() / area,
                     force[above, 1].sum() / area, -force[geometry.bottom, 1] / area,
                     engine.state.step, engine.state.time))
        extra.append({} if reader is None else reader(engine))
    record = {name: np.array(column) for name, column in zip(RECORD_COLUMNS, zip(*rows))}
    record.update({key: np.array([row[key] for row in extra]) for key in extra[0]})
    return record


def shear_with_window(engine, geometry: JenikeGeometry, travel: float, window: float,
                      snapshots: int = WINDOW_SNAPSHOTS, reader=None):
    """Shear by ``travel`` [m]; the last ``window`` [m] of it (0 < window <= travel) in
    ``snapshots`` pieces, each ending at its cumulative target, whose particle motion is
    averaged (:class:`MotionWindow`). Returns (record, window) with the
    :func:`split_plane_record` over the whole travel (with its ``reader``)."""
    positive("travel", travel)
    in_range("window", window, 0.0, travel, low_open=True)
    snapshots = int(positive("snapshots", snapshots))
    records = []
    if travel > window:
        records.append(split_plane_record(engine, geometry, travel - window,
                                          reader=reader))
    s = engine.state
    first = np.array(s.position)
    angle = np.array(s.angle[:, 0])
    start_time = s.time
    start = jenike_measurements(engine, geometry).shear_displacement
    frames, lids = [first], [jenike_measurements(engine, geometry).lid_height]
    for k in range(1, snapshots + 1):
        # each piece ends at its cumulative target, so the overshoot of a reading's chunk
        # (at most 1 / 50 d) does not add up over the pieces
        remaining = start + k * window / snapshots \
            - jenike_measurements(engine, geometry).shear_displacement
        if remaining > 0.0:
            records.append(split_plane_record(engine, geometry, remaining, reader=reader))
        frames.append(np.array(s.position))
        lids.append(jenike_measurements(engine, geometry).lid_height)
    duration = s.time - start_time
    end = jenike_measurements(engine, geometry).shear_displacement
    motion = MotionWindow(positions=np.mean(frames, axis=0),
                          velocities=(frames[-1] - first) / duration,
                          spins=(s.angle[:, 0] - angle) / duration, snapshots=np.array(frames),
                          radii=np.array(s.radius), lid_heights=np.array(lids),
                          duration=float(duration), travel=float(end - start),
                          start=float(start))
    return _join(records), motion


def escaped(engine, geometry: JenikeGeometry) -> int:
    """The number of discs whose centre lies outside both rings [-] (containment check): a
    disc is inside the lower ring if y <= y_gap and 0 <= x <= W, inside the upper ring if
    y >= y_gap, u <= x <= W + u and y <= h (u the shear displacement, h the lid height; the
    x and lid bounds with a slack of 1e-9 W)."""
    s = engine.state
    reading = jenike_measurements(engine, geometry)
    u = reading.shear_displacement
    x, y = s.position.T
    slack = 1e-9 * geometry.width
    lower = (y <= geometry.y_gap) & (x >= -slack) & (x <= geometry.width + slack)
    upper = ((y >= geometry.y_gap) & (x >= u - slack) & (x <= geometry.width + u + slack)
             & (y <= reading.lid_height + slack))
    return int(np.sum(~(lower | upper)))
