"""Walls and boundaries: the rules in one place (the arithmetic is inlined in the kernels).

* A wall is a rigid infinite line {x : n . x = offset} (2D; a plane in 3D) with unit normal n
  pointing into the particles. It is treated as a particle of infinite mass and infinite
  radius: the same contact law (:func:`micro.dem.d2.pair_law.contact_law`) with
  a12 = 2 a_i (twice the reduced radius of a disc against a flat), m_eff = m_i, overlap
  delta = a_i - (n . x_i - offset), contact normal n, wall velocity v_w in the relative
  velocity (tangential part: a sliding wall; normal part: a moving wall), no wall rotation.
  Kernel: :func:`micro.dem.d2.kernels.wall_forces`.
* A moving wall advances its offset by (v_w . n) dt per step; wall contacts are kept in their
  own Verlet list (key w n + i), rebuilt when max|displacement| + wall travel > skin.
* A finite wall (``Wall(..., extent=(t_lo, t_hi))``) occupies the interval t_lo <= t . x <= t_hi
  of the tangential coordinate, t = (-n_y, n_x), at time 0; the interval moves with the
  tangential wall velocity (v_w . t) dt per step. A particle touches it only while the
  projection of its centre t . x_i lies inside the current interval; there are no end caps
  (beyond an end: no contact, even if the disc overlaps the end point). Its Verlet list is cut
  to the interval widened by the skin, and the tangential travel counts as wall travel for the
  rebuild. The current interval is ``State.wall_extent`` (checkpointed). :func:`segment`
  builds a finite wall from two end points.
* Stress control (:class:`micro.dem.scene.Servo`): v_n = (F* - F) / (k_wall tau) with
  tau = relaxation_contacts * t_c (default 10 contact times), k_wall the summed branch
  stiffness of the wall's contacts, clipped to max_speed; a wall without contacts approaches at
  max_speed. Kernel: :func:`micro.dem.d2.kernels.servo_update`.
* Periodic axes: minimum image (:func:`micro.dem.d2.neighbours.minimum_image`); Lees-Edwards shear
  of a doubly periodic cell: images across y are shifted by +-offset(t) = +-gamma_dot L_y t in
  x and move with +-gamma_dot L_y (:func:`micro.dem.d2.integrate.wrap_range`).

This module offers the Python-side wall builder :func:`segment` (a finite wall).
"""

from __future__ import annotations

import numpy as np

from micro.dem.scene import Servo, Wall
from micro.validation import ParameterError


def segment(normal, start, end, *, velocity=(0.0, 0.0), servo: Servo | None = None,
            length: float | None = None, contact=None) -> Wall:
    """A finite wall through the points ``start`` and ``end`` [m] with unit normal ``normal``
    (pointing into the particles; it must be perpendicular to end - start) and the wall law
    ``contact`` (None: the particles' law; :class:`micro.dem.scene.Wall`).

    offset = n . start, extent = sorted(t . start, t . end) with t = (-n_y, n_x)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    a = np.asarray(start, dtype=float)
    b = np.asarray(end, dtype=float)
    chord = float(np.linalg.norm(b - a))
    if not chord > 0 or abs(float(n @ (b - a))) > 1e-9 * chord:
        raise ParameterError("end", tuple(b), f"a point != start on the line n . x = "
                             f"{float(n @ a):g} m (n = {tuple(n)})")
    t = np.array([-n[1], n[0]])
    lo, hi = sorted((float(t @ a), float(t @ b)))
    return Wall(tuple(n), float(n @ a), velocity=tuple(velocity), servo=servo, length=length,
                extent=(lo, hi), contact=contact)
