"""Velocity Verlet (kick-drift-kick) for translation and rotation, and periodic wrapping.

One step of length dt [s]::

    v^{n+1/2} = v^n + dt/2 (F^n / m + g)          omega^{n+1/2} = omega^n + dt/2 T^n / I
    x^{n+1}   = x^n + dt v^{n+1/2}                 theta^{n+1}   = theta^n + dt omega^{n+1/2}
    F^{n+1}, T^{n+1} from x^{n+1}, v^{n+1/2}, omega^{n+1/2}   (velocity-dependent forces use
                                                              the half-step velocities)
    v^{n+1}   = v^{n+1/2} + dt/2 (F^{n+1} / m + g)  omega^{n+1} = omega^{n+1/2} + dt/2 T^{n+1}/I

Every acceleration is multiplied by the particle's mobility mu_i (1 free, 0 a member of a frozen
or driven group, :class:`micro.dem.scene.ParticleGroup`): a group member keeps its prescribed
velocity and spin and drifts with them. mu_i = 1 leaves the arithmetic bit-identical
((dt/2) * 1.0 is dt/2, 1.0 * a is a).

The kick-drift-kick form conserves linear and angular momentum exactly (up to round-off) for
pair forces that obey action = reaction with torques taken about a common contact point, and
it is symplectic for conservative forces (bounded energy error, no drift).

These functions are called by the step kernel (:mod:`micro.dem.kernels`), compiled once per
signature; they work on index ranges so that the parallel kernel can give each thread its own
range (one call per range, so a call costs nothing measurable).
"""

from __future__ import annotations

import math

import numba

range_kernel = numba.njit(nogil=True)


@range_kernel
def kick_range(lo, hi, half_dt, velocity, force, inv_mass, mobility, gravity, omega, torque,
               inv_inertia):
    """Half kick of particles lo..hi-1: v += dt/2 mu (F/m + g), omega += dt/2 mu T / I with
    the mobility mu (1 free, 0 frozen or driven).

    ``gravity`` is always a 2-vector [m/s^2], zero when the effect is off (one compiled
    variant for both: docs/dem.md, "Conventions and rules"; F/m + 0 is F/m exactly);
    ``omega`` None: no rotation."""
    gx = gravity[0]
    gy = gravity[1]
    for i in range(lo, hi):
        h = half_dt * mobility[i]
        velocity[i, 0] += h * (force[i, 0] * inv_mass[i] + gx)
        velocity[i, 1] += h * (force[i, 1] * inv_mass[i] + gy)
    if omega is not None:
        for i in range(lo, hi):
            omega[i, 0] += half_dt * mobility[i] * torque[i, 0] * inv_inertia[i]


@range_kernel
def drift_range(lo, hi, dt, position, velocity, displacement, omega, angle, radius,
                explode_fraction):
    """Drift x += dt v (and theta += dt omega) for lo..hi-1; accumulate the displacement since
    the last rebuild. Returns (max |displacement|^2 [m^2], index of a particle that moved more
    than explode_fraction of its radius in this step or showed NaN, else -1)."""
    max_disp2 = 0.0
    bad = -1
    for i in range(lo, hi):
        sx = dt * velocity[i, 0]
        sy = dt * velocity[i, 1]
        step2 = sx * sx + sy * sy
        lim = explode_fraction * radius[i]
        if not (step2 <= lim * lim):      # also catches NaN
            bad = i
        position[i, 0] += sx
        position[i, 1] += sy
        displacement[i, 0] += sx
        displacement[i, 1] += sy
        d2 = displacement[i, 0] * displacement[i, 0] + displacement[i, 1] * displacement[i, 1]
        if d2 > max_disp2:
            max_disp2 = d2
    if omega is not None:
        for i in range(lo, hi):
            angle[i, 0] += dt * omega[i, 0]
    return max_disp2, bad


@range_kernel
def wrap_range(lo, hi, position, velocity, mobility, box):
    """Put particles back into the periodic box; crossing the Lees-Edwards boundary upwards
    shifts x by -offset and v_x by -mu le_velocity (and the reverse downwards): a group member
    (mobility mu = 0) keeps its prescribed velocity."""
    lox, loy, lx, ly = box[0], box[1], box[2], box[3]
    for i in range(lo, hi):
        if box[5] != 0.0:
            y = position[i, 1]
            if y >= loy + ly:
                position[i, 1] = y - ly
                position[i, 0] -= box[6]
                velocity[i, 0] -= box[7] * mobility[i]
            elif y < loy:
                position[i, 1] = y + ly
                position[i, 0] += box[6]
                velocity[i, 0] += box[7] * mobility[i]
        if box[4] != 0.0:
            x = position[i, 0]
            if x >= lox + lx or x < lox:
                position[i, 0] = x - lx * math.floor((x - lox) / lx)


@range_kernel
def kick_kick_drift_range(lo, hi, half_dt, dt, position, velocity, force, inv_mass, mobility,
                          gravity, omega, torque, inv_inertia, angle, displacement, radius,
                          explode_fraction, box):
    """The second half kick of one step fused with the first half kick, drift and wrap of the
    next (one pass over the particles instead of three), then F = T = 0 for the next force
    evaluation. Same arithmetic, in the same order, as kick_range twice + drift_range +
    wrap_range, so the results are bit-identical to the unfused sequence.
    Returns (max |displacement|^2, exploding particle or -1)."""
    max_disp2 = 0.0
    bad = -1
    gx = gravity[0]
    gy = gravity[1]
    for i in range(lo, hi):
        h = half_dt * mobility[i]
        for a in range(2):
            acc = force[i, a] * inv_mass[i] + (gx if a == 0 else gy)
            v = velocity[i, a] + h * acc
            velocity[i, a] = v + h * acc
            force[i, a] = 0.0
        sx = dt * velocity[i, 0]
        sy = dt * velocity[i, 1]
        step2 = sx * sx + sy * sy
        lim = explode_fraction * radius[i]
        if not (step2 <= lim * lim):
            bad = i
        position[i, 0] += sx
        position[i, 1] += sy
        displacement[i, 0] += sx
        displacement[i, 1] += sy
        d2 = displacement[i, 0] * displacement[i, 0] + displacement[i, 1] * displacement[i, 1]
        if d2 > max_disp2:
            max_disp2 = d2
        if omega is not None:
            w = omega[i, 0] + half_dt * mobility[i] * torque[i, 0] * inv_inertia[i]
            w = w + half_dt * mobility[i] * torque[i, 0] * inv_inertia[i]
            omega[i, 0] = w
            torque[i, 0] = 0.0
            angle[i, 0] += dt * w
    wrap_range(lo, hi, position, velocity, mobility, box)
    return max_disp2, bad
