"""VTK export for ParaView (meshio, XML VTU files).

* particles: points with point data radius [m], velocity [m/s], spin [rad/s], rotation [rad]
  (accumulated angle), stress [Pa] (per-particle Love-Weber stress sum_c f (x) l / 2 over the
  particle's contacts divided by its own volume pi r^2 L_z, compression positive; 2x2 as 4
  components xx, xy, yx, yy);
* contacts: lines between contacting centres (minimum image: a contact across a periodic
  boundary is drawn from i to the image of j) with cell data normal_force [N],
  tangential_force [N] (signed along t = (-n_y, n_x)), overlap [m], branch;
* walls: line segments across the box with cell data force [N].
Call after an observed step (``engine.advance(k, observe=True)``) so the contact record is
current.
"""

from __future__ import annotations

import os

import meshio
import numpy as np

from micro.dem.d2.neighbours import minimum_image


def particle_stress(engine) -> np.ndarray:
    """Per-particle stress (n, 2, 2) [Pa] from the last observed step (see module docstring)."""
    s = engine.state
    rec = engine.record
    n = s.count
    out = np.zeros((n, 2, 2))
    if rec.shape[0] != s.pair_i.shape[0]:
        return out
    for p in np.flatnonzero(rec[:, 3] >= 0):
        i, j = int(s.pair_i[p]), int(s.pair_j[p])
        dx, dy, _ = minimum_image(s.position[i, 0], s.position[i, 1], s.position[j, 0],
                                  s.position[j, 1], s.box)
        dist = np.hypot(dx, dy)
        nvec = np.array([dx, dy]) / dist
        f = rec[p, 0] * nvec + rec[p, 1:3]
        contrib = 0.5 * np.outer(f, [dx, dy])
        out[i] += contrib
        out[j] += contrib
    volume = np.pi * s.radius**2 * engine.scene.particles.thickness
    return out / volume[:, None, None]


def write_particles(engine, path) -> str:
    s = engine.state
    pts = np.column_stack([s.position, np.zeros(s.count)])
    data = {"radius": s.radius.copy(),
            "velocity": np.column_stack([s.velocity, np.zeros(s.count)]),
            "stress": particle_stress(engine).reshape(s.count, 4)}
    if s.omega is not None:
        data["spin"] = s.omega[:, 0].copy()
        data["rotation"] = s.angle[:, 0].copy()
    mesh = meshio.Mesh(pts, [("vertex", np.arange(s.count).reshape(-1, 1))], point_data=data)
    mesh.write(os.fspath(path))
    return os.fspath(path)


def write_contacts(engine, path) -> str:
    s = engine.state
    rec = engine.record
    active = np.flatnonzero(rec[:, 3] >= 0) if rec.shape[0] == s.pair_i.shape[0] else []
    points = []
    fn, ft, ov, br = [], [], [], []
    for p in active:
        i, j = int(s.pair_i[p]), int(s.pair_j[p])
        dx, dy, _ = minimum_image(s.position[i, 0], s.position[i, 1], s.position[j, 0],
                                  s.position[j, 1], s.box)
        points.append([s.position[i, 0], s.position[i, 1], 0.0])
        points.append([s.position[i, 0] - dx, s.position[i, 1] - dy, 0.0])
        nvec = np.array([dx, dy]) / np.hypot(dx, dy)
        fn.append(rec[p, 0])
        ft.append(rec[p, 1] * -nvec[1] + rec[p, 2] * nvec[0])
        ov.append(rec[p, 4])
        br.append(int(rec[p, 3]))
    points = np.array(points, dtype=float).reshape(-1, 3)
    lines = np.arange(points.shape[0]).reshape(-1, 2)
    mesh = meshio.Mesh(points, [("line", lines)],
                       cell_data={"normal_force": [np.array(fn, dtype=float)],
                                  "tangential_force": [np.array(ft, dtype=float)],
                                  "overlap": [np.array(ov, dtype=float)],
                                  "branch": [np.array(br, dtype=np.int32)]})
    mesh.write(os.fspath(path))
    return os.fspath(path)


def write_walls(engine, path) -> str:
    s = engine.state
    box = engine.scene.box
    points, forces = [], []
    for k in range(s.wall_normal.shape[0]):
        n = s.wall_normal[k]
        t = np.array([-n[1], n[0]])
        origin = n * s.wall_offset[k]
        centre = np.array(box.lower) + 0.5 * box.length
        mid = origin + t * (t @ (centre - origin))
        half = 0.5 * engine.scene.wall_length(k)
        points += [[*(mid - half * t), 0.0], [*(mid + half * t), 0.0]]
        forces.append([*s.wall_force[k], 0.0])
    points = np.array(points, dtype=float).reshape(-1, 3)
    mesh = meshio.Mesh(points, [("line", np.arange(points.shape[0]).reshape(-1, 2))],
                       cell_data={"force": [np.array(forces, dtype=float).reshape(-1, 3)]})
    mesh.write(os.fspath(path))
    return os.fspath(path)


def export(engine, directory, stem="dem") -> dict:
    """Write ``<stem>_particles.vtu``, ``<stem>_contacts.vtu`` and (if any) ``<stem>_walls.vtu``."""
    os.makedirs(directory, exist_ok=True)
    out = {"particles": write_particles(engine, os.path.join(directory, f"{stem}_particles.vtu")),
           "contacts": write_contacts(engine, os.path.join(directory, f"{stem}_contacts.vtu"))}
    if engine.state.wall_normal.shape[0]:
        out["walls"] = write_walls(engine, os.path.join(directory, f"{stem}_walls.vtu"))
    return out
