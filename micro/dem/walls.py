"""Walls and boundaries: the rules in one place (the arithmetic is inlined in the kernels).

* A wall is a rigid infinite line {x : n . x = offset} (2D; a plane in 3D) with unit normal n
  pointing into the particles. It is treated as a particle of infinite mass and infinite
  radius: the same contact law (:func:`micro.dem.pair_law.contact_law`) with
  a12 = 2 a_i (twice the reduced radius of a disc against a flat), m_eff = m_i, overlap
  delta = a_i - (n . x_i - offset), contact normal n, wall velocity v_w in the relative
  velocity (tangential part: a sliding wall; normal part: a moving wall), no wall rotation.
  Kernel: :func:`micro.dem.kernels.wall_forces`.
* A moving wall advances its offset by (v_w . n) dt per step; wall contacts are kept in their
  own Verlet list (key w n + i), rebuilt when max|displacement| + wall travel > skin.
* Stress control (:class:`micro.dem.scene.Servo`): v_n = (F* - F) / (k_wall tau) with
  tau = relaxation_contacts * t_c (default 10 contact times), k_wall the summed branch
  stiffness of the wall's contacts, clipped to max_speed; a wall without contacts approaches at
  max_speed. Kernel: :func:`micro.dem.kernels.servo_update`.
* Periodic axes: minimum image (:func:`micro.dem.neighbours.minimum_image`); Lees-Edwards shear
  of a doubly periodic cell: images across y are shifted by +-offset(t) = +-gamma_dot L_y t in
  x and move with +-gamma_dot L_y (:func:`micro.dem.integrate.wrap_range`).

This module offers the Python-side helpers for building common wall sets.
"""

from __future__ import annotations

import numpy as np

from micro.dem.scene import Servo, Wall


def shear_cell_walls(bottom: float, top: float, *, lid_stress: float | None = None,
                     bottom_velocity=(0.0, 0.0), top_velocity=(0.0, 0.0)) -> tuple:
    """A bottom wall at y = ``bottom`` (normal +y) and a lid at y = ``top`` (normal -y) [m];
    with ``lid_stress`` [Pa] the lid is stress-controlled. Velocities [m/s] are prescribed
    (tangential parts shear the cell)."""
    lid = Wall((0.0, -1.0), -float(top), velocity=tuple(top_velocity),
               servo=None if lid_stress is None else Servo(lid_stress))
    return (Wall((0.0, 1.0), float(bottom), velocity=tuple(bottom_velocity)), lid)


def wall_position(wall_normal: np.ndarray, wall_offset: np.ndarray) -> np.ndarray:
    """A point on each wall line, offset * n [m] (rows)."""
    return wall_normal * wall_offset[:, None]
