"""The 2D numba step kernel (discs): pair forces, wall forces, velocity Verlet, servos; many
steps per call.

Built by :func:`step_kernel` (a factory, cached per (normal law, parallel)): the normal slot's
model id (:mod:`micro.contact.slots`) and the law source version from
:func:`micro.jit.law_source_version` are frozen in the closure and used in the body, so an edit
of the contact-law modules gives a new cache entry instead of a stale kernel. Only ints and
bools are frozen; the history arrays of a slot that is off are passed as ``None`` (numba
compiles one cached variant per None pattern), so a disabled effect has no array and no code.

Per step (the evaluation order is fixed): half kick, drift, wrap (periodic / Lees-Edwards),
rebuild check -> [return to Python for a rebuild] -> pair forces -> wall forces -> wall servos
and floating wall groups -> half kick -> height servo. The kernel returns ``(code,
steps_done, particle)`` with code 0 (done), 1 (neighbour rebuild needed: positions drifted,
forces not computed; call again with phase 1), 2 (a particle moved more than
explode_fraction of its radius in one step, or NaN).

Parallel variant (``threads > 1``): the pair list is cut into ``threads`` contiguous chunks,
each thread accumulates into its own force/torque buffer (race-free; deterministic for a given
thread count), then the buffers are summed per particle; particle loops are split likewise.
Wall contacts (few) are done serially.

Compilation units (docs/dem.md, "Compile time"): the per-contact physics (the contact law,
energies, records) is inlined into :func:`pair_forces` and :func:`wall_forces`, which loop over a
range of contacts; those two, the integration ranges (:mod:`micro.dem.d2.integrate`) and the
per-step servo helpers are separate jitted functions called by the step kernel, compiled once per
signature and linked into every variant (inlining them copied the pair loop into each branch and
each variant: a variant compiled 2.5x and the parallel one 3x slower, at the same speed). The
normal model id reaches :func:`pair_forces` and :func:`wall_forces` as a literal
(``numba.literally``), so each compiled copy holds one normal law's code only.

Array conventions: position, velocity, force (n, 2); mobility (n,) (1 free, 0 a frozen or driven
group member: no acceleration, no affine height move, infinite mass in the contact dashpots);
omega, torque, angle (n, 1) [rad/s, N m, rad]; pair_i, pair_j (P,) sorted by key i n + j;
dmax (P,) [m]; xi, xir (P, 2) [m];
box = [lo_x, lo_y, L_x, L_y, periodic_x, periodic_y, le_offset, le_velocity];
scalars = [time, dt, le_shift_since_rebuild, skin, explode_fraction]; counters = [step];
obs = [s_xx, s_xy, s_yx, s_yy (sum of f_a l_b, N m, compression positive), elastic energy [J],
contacts, 0, 0]; record (P, 8) per pair = [f_n, f_tx, f_ty, branch, delta, f_hys, f_rx, f_ry];
wall_obs (W, 4) = [normal force on wall (compression +) N, sum of branch stiffness N/m,
contacts, 0]; wrecord (Q, 8) like record; wall_servo (W, 22) = [servo active, F* N,
alpha = dt / tau, max_speed m/s, finite, s_lo m, s_hi m, ...] (columns 4-6: the current extent
of a finite wall, advanced by the tangential wall velocity in the kernel; the floating groups'
columns from 12, :class:`micro.dem.layout.ServoColumn`). The entries of law, box,
scalars and wall_servo are named in :mod:`micro.dem.layout`.
"""

from __future__ import annotations

import math
import os
from functools import cache

import numba
import numpy as np
from numba import prange

from micro.contact.luding import BRANCH_NONE
from micro.contact.slots import Slots
from micro.dem.d2.integrate import drift_range, kick_kick_drift_range, kick_range, wrap_range
from micro.dem.d2.neighbours import image_lengths, minimum_image_within
from micro.dem.d2.pair_law import contact_law
from micro.dem.layout import BoxEntry, HeightServo, Law, Scalar, ServoColumn
from micro.jit import LAW_MODULES, law_source_version

#: modules compiled into the step kernel: an edit of any of them must give a new cache entry
KERNEL_MODULES = LAW_MODULES + ("micro.dem.d2.neighbours", "micro.dem.d2.integrate",
                                "micro.dem.d2.pair_law", "micro.dem.layout")

# GNU OpenMP (numba's omp threading layer) spins a long time between parallel regions by
# default; on a shared or oversubscribed machine the spinning thread steals the core from the
# working one (measured here: 2 threads 18x slower than 1 with two other busy processes on 2
# cores). Passive waiting fixed that, but sleeping at every region made 2 threads slower than
# 1 for 2,000 discs (each step is only ~150 us); a short spin before sleeping
# (GOMP_SPINCOUNT=20000) gave both: 1.5x at 2,000 and 1.8x at 20,000 discs on an idle machine.
# Override either variable in the environment; they must be set before the OpenMP runtime
# starts (the first parallel kernel call).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
os.environ.setdefault("GOMP_SPINCOUNT", "20000")

inline = numba.njit(inline="always")

CODE_DONE = 0
CODE_REBUILD = 1
CODE_EXPLODED = 2

#: what a step observes: nothing, the sums of ``obs`` only (a height-control step), or the
#: sums and the per-contact records (the last step of an observed call)
OBSERVE_NONE = 0
OBSERVE_SUMS = 1
OBSERVE_ALL = 2


@inline
def contact_energy(f_hys, k_branch, law, friction, rolling, x0, x1, r0, r1):
    """Elastic energy of one contact [J]: f_hys^2 / (2 k_branch) + k_t |xi|^2 / 2
    (+ k_r |xi_r|^2 / 2), for the observables."""
    energy = 0.5 * f_hys * f_hys / k_branch
    if friction:
        energy += 0.5 * law[Law.K_T] * (x0 * x0 + x1 * x1)
    if rolling:
        energy += 0.5 * law[Law.K_R] * (r0 * r0 + r1 * r1)
    return energy


@inline
def record_contact(record, row, f_n, ftx, fty, branch, delta, f_hys, frx, fry):
    """One row of the per-contact record: f_n, f_t (x, y), branch, overlap, f_hys, f_r (x, y)."""
    record[row, 0] = f_n
    record[row, 1] = ftx
    record[row, 2] = fty
    record[row, 3] = branch
    record[row, 4] = delta
    record[row, 5] = f_hys
    record[row, 6] = frx
    record[row, 7] = fry


@numba.njit(nogil=True)
def pair_forces(p0, p1, position, velocity, radius, mass, mobility, omega, pair_i, pair_j, dmax,
                xi, xir, law, ptype, ntypes, box, dt, force, torque, obs, record, observe,
                normal, source_version):
    """Pair contacts p0..p1-1: forces (and torques) into ``force``/``torque``, history updated
    in place, history cleared for separated pairs.

    ``law`` (T T, LAW_SIZE) holds the law of each type pair, row t_i T + t_j with the types
    ``ptype`` (T = ``ntypes``); ``ptype`` None (one type) compiles to reading row 0 only.

    Effective mass m_eff = m_i m_j / (mu_j m_i + mu_i m_j) with the mobilities mu (1 free, 0 a
    group member: a body of infinite mass), i.e. m_i m_j / (m_i + m_j) for two free particles
    (bit-identical: 1.0 * m is m) and the free partner's mass against a group member (as
    against a wall); the lists hold no pair of two group members."""
    numba.literally(normal)
    plastic = dmax is not None
    friction = xi is not None
    rolling = xir is not None
    lw = law[0]
    lever = lw[Law.LEVER_ARM]     # lever arms a = r - lever delta (conventions: all types)
    length_x, length_y, offset, half_x, half_y = image_lengths(box)
    for p in range(p0, p1):
        i = np.uint64(pair_i[p])   # unsigned: no negative-index wraparound check
        j = np.uint64(pair_j[p])
        if ptype is not None:
            lw = law[ptype[i] * ntypes + ptype[j]]
        dx, dy, k = minimum_image_within(position[i, 0], position[i, 1], position[j, 0],
                                         position[j, 1], length_x, length_y, offset,
                                         half_x, half_y)
        r2 = dx * dx + dy * dy
        cut = radius[i] + radius[j]
        if r2 >= cut * cut:
            # separated: the contact ends and its history is cleared
            if plastic:
                dmax[p] = 0.0
            if friction:
                xi[p, 0] = 0.0
                xi[p, 1] = 0.0
            if rolling:
                xir[p, 0] = 0.0
                xir[p, 1] = 0.0
            if observe == OBSERVE_ALL:
                for c in range(8):
                    record[p, c] = 0.0
                record[p, 3] = BRANCH_NONE
            continue
        dist = math.sqrt(r2)
        inv = 1.0 / dist
        nx = dx * inv
        ny = dy * inv
        delta = cut - dist
        rvx = velocity[i, 0] - velocity[j, 0] - k * box[7]
        rvy = velocity[i, 1] - velocity[j, 1]
        ai = radius[i] - lever * delta
        aj = radius[j] - lever * delta
        a12 = 2.0 * radius[i] * radius[j] / cut
        m_eff = mass[i] * mass[j] / (mobility[j] * mass[i] + mobility[i] * mass[j])
        vrx = 0.0
        vry = 0.0
        if omega is not None:
            spin = ai * omega[i, 0] + aj * omega[j, 0]
            rvx += spin * ny      # - spin * t_x with t = (-n_y, n_x)
            rvy -= spin * nx
            if rolling:
                roll = -0.5 * a12 * (omega[i, 0] - omega[j, 0])
                vrx = -roll * ny
                vry = roll * nx
        d0 = dmax[p] if plastic else 0.0
        x0 = xi[p, 0] if friction else 0.0
        x1 = xi[p, 1] if friction else 0.0
        r0 = xir[p, 0] if rolling else 0.0
        r1 = xir[p, 1] if rolling else 0.0
        (f_n, f_hys, nd, branch, k_branch, ftx, fty, x0, x1, frx, fry, r0, r1) = contact_law(
            delta, nx, ny, rvx, rvy, vrx, vry, a12, m_eff, d0, x0, x1, r0, r1, lw, dt,
            normal, plastic, friction, rolling, source_version)
        if plastic:
            dmax[p] = nd
        if friction:
            xi[p, 0] = x0
            xi[p, 1] = x1
        if rolling:
            xir[p, 0] = r0
            xir[p, 1] = r1
        fx = f_n * nx + ftx
        fy = f_n * ny + fty
        force[i, 0] += fx
        force[i, 1] += fy
        force[j, 0] -= fx
        force[j, 1] -= fy
        if torque is not None:
            cross = nx * fty - ny * ftx
            torque[i, 0] -= ai * cross
            torque[j, 0] -= aj * cross
            if rolling:
                cr = 0.5 * a12 * (nx * fry - ny * frx)
                torque[i, 0] -= cr
                torque[j, 0] += cr
        if observe:
            obs[0] += fx * dx
            obs[1] += fx * dy
            obs[2] += fy * dx
            obs[3] += fy * dy
            obs[4] += contact_energy(f_hys, k_branch, lw, friction, rolling, x0, x1, r0, r1)
            obs[5] += 1.0
            if observe == OBSERVE_ALL:
                record_contact(record, p, f_n, ftx, fty, branch, delta, f_hys, frx, fry)


@numba.njit(nogil=True)
def wall_forces(position, velocity, radius, mass, omega, wall_w, wall_i, wdmax, wxi, wxir,
                wall_normal, wall_offset, wall_velocity, wall_servo, wall_law, ptype, ntypes, dt,
                force, torque, wall_force, wall_obs, obs, wrecord, observe, normal,
                source_version):
    """Wall contacts: a wall is a body of infinite mass and radius, so a12 = 2 r_i and
    m_eff = m_i; the contact normal is the wall normal (from the wall to the particle). The
    law of wall w with a particle of type t is row w T + t of ``wall_law`` (row w for one
    type, ``ptype`` None).

    A finite wall (wall_servo[w, 4] != 0) touches particle i only while
    s_lo <= t . x_i <= s_hi, t = (-n_y, n_x), with the current extent [s_lo, s_hi] =
    wall_servo[w, 5:7]; outside it the contact is treated as separated (history cleared)."""
    numba.literally(normal)
    plastic = wdmax is not None
    friction = wxi is not None
    rolling = wxir is not None
    for q in range(wall_i.shape[0]):
        w = wall_w[q]
        i = wall_i[q]
        lw = wall_law[w] if ptype is None else wall_law[w * ntypes + ptype[i]]
        nx = wall_normal[w, 0]
        ny = wall_normal[w, 1]
        gap = nx * position[i, 0] + ny * position[i, 1] - wall_offset[w]
        delta = radius[i] - gap
        if delta > 0.0 and wall_servo[w, 4] != 0.0:
            along = -ny * position[i, 0] + nx * position[i, 1]
            if along < wall_servo[w, 5] or along > wall_servo[w, 6]:
                delta = 0.0      # beyond an end of a finite wall: no contact (no end caps)
        if delta <= 0.0:
            if plastic:
                wdmax[q] = 0.0
            if friction:
                wxi[q, 0] = 0.0
                wxi[q, 1] = 0.0
            if rolling:
                wxir[q, 0] = 0.0
                wxir[q, 1] = 0.0
            if observe == OBSERVE_ALL:
                for c in range(8):
                    wrecord[q, c] = 0.0
                wrecord[q, 3] = BRANCH_NONE
            continue
        rvx = velocity[i, 0] - wall_velocity[w, 0]
        rvy = velocity[i, 1] - wall_velocity[w, 1]
        ai = radius[i] - lw[Law.LEVER_ARM] * delta
        a12 = 2.0 * radius[i]
        vrx = 0.0
        vry = 0.0
        if omega is not None:
            spin = ai * omega[i, 0]
            rvx += spin * ny
            rvy -= spin * nx
            if rolling:
                roll = -radius[i] * omega[i, 0]
                vrx = -roll * ny
                vry = roll * nx
        d0 = wdmax[q] if plastic else 0.0
        x0 = wxi[q, 0] if friction else 0.0
        x1 = wxi[q, 1] if friction else 0.0
        r0 = wxir[q, 0] if rolling else 0.0
        r1 = wxir[q, 1] if rolling else 0.0
        (f_n, f_hys, nd, branch, k_branch, ftx, fty, x0, x1, frx, fry, r0, r1) = contact_law(
            delta, nx, ny, rvx, rvy, vrx, vry, a12, mass[i], d0, x0, x1, r0, r1, lw,
            dt, normal, plastic, friction, rolling, source_version)
        if plastic:
            wdmax[q] = nd
        if friction:
            wxi[q, 0] = x0
            wxi[q, 1] = x1
        if rolling:
            wxir[q, 0] = r0
            wxir[q, 1] = r1
        fx = f_n * nx + ftx
        fy = f_n * ny + fty
        force[i, 0] += fx
        force[i, 1] += fy
        wall_force[w, 0] -= fx
        wall_force[w, 1] -= fy
        wall_obs[w, 0] += f_n
        wall_obs[w, 1] += k_branch
        wall_obs[w, 2] += 1.0
        if torque is not None:
            torque[i, 0] -= ai * (nx * fty - ny * ftx)
            if rolling:
                torque[i, 0] -= radius[i] * (nx * fry - ny * frx)
        if observe:
            # wall contacts enter the stress with the branch vector from the wall contact
            # point to the centre, l = gap n ... counted once (the wall holds no volume)
            obs[0] += fx * nx * gap
            obs[1] += fx * ny * gap
            obs[2] += fy * nx * gap
            obs[3] += fy * ny * gap
            obs[4] += contact_energy(f_hys, k_branch, lw, friction, rolling, x0, x1,
                                     r0, r1)
            obs[6] += 1.0
            if observe == OBSERVE_ALL:
                record_contact(wrecord, q, f_n, ftx, fty, branch, delta, f_hys, frx, fry)


@inline
def speed_limited(v, vmax):
    """v clipped to [-vmax, vmax] [m/s] (a servo's speed limit)."""
    if v > vmax:
        return vmax
    if v < -vmax:
        return -vmax
    return v


@inline
def integrates(trial, limit, error):
    """Anti-windup of a servo's integral term: integrate the error unless the output ``trial``
    is at its limit (|trial| >= limit) and the error would push it further (same sign). While
    capped the integral may still shrink, so a term wound up by a transient (a jammed fill's
    first contact with the lid) unwinds instead of holding the output at the cap."""
    return -limit < trial < limit or trial * error < 0.0


@numba.njit(nogil=True)
def servo_update(wall_normal, wall_offset, wall_velocity, wall_servo, wall_obs, dt):
    """Stress-controlled walls: v_n = alpha (F* - F + I) / (k_wall dt) = (F* - F + I) / (k_wall
    tau), |v_n| <= max_speed, with k_wall the summed branch stiffness of the wall's contacts and
    the integral I <- I + g_i (F* - F) (g_i = 0: proportional only; not integrated while the
    speed limit caps v_n in the error's direction, :func:`integrates`); without contacts the
    wall approaches at max_speed. A spanning wall's target follows its length, F* = (sigma L_z)
    L with L = -(offset_a + offset_b). Columns of wall_servo:
    :class:`micro.dem.layout.ServoColumn`."""
    for w in range(wall_servo.shape[0]):
        if wall_servo[w, 0] == 0.0:
            continue
        nx = wall_normal[w, 0]
        ny = wall_normal[w, 1]
        vmax = wall_servo[w, 3]
        a = np.int64(wall_servo[w, ServoColumn.SPAN_A])
        if a >= 0:
            b = np.int64(wall_servo[w, ServoColumn.SPAN_B])
            wall_servo[w, 1] = wall_servo[w, ServoColumn.STRESS] * -(wall_offset[a]
                                                                      + wall_offset[b])
        if wall_obs[w, 1] > 0.0:
            error = wall_servo[w, 1] - wall_obs[w, 0]
            integral_gain = wall_servo[w, ServoColumn.INTEGRAL_GAIN]
            if integral_gain > 0.0:
                trial = wall_servo[w, 2] * (error + wall_servo[w, ServoColumn.INTEGRAL]) / (
                    wall_obs[w, 1] * dt)
                if integrates(trial, vmax, error):
                    wall_servo[w, ServoColumn.INTEGRAL] += integral_gain * error
                error += wall_servo[w, ServoColumn.INTEGRAL]
            v = wall_servo[w, 2] * error / (wall_obs[w, 1] * dt)
        elif wall_servo[w, 1] > 0.0:
            v = vmax      # no contact: approach at the speed limit
        else:
            v = 0.0
        v = speed_limited(v, vmax)
        vn = wall_velocity[w, 0] * nx + wall_velocity[w, 1] * ny
        wall_velocity[w, 0] += (v - vn) * nx
        wall_velocity[w, 1] += (v - vn) * ny


@numba.njit(nogil=True)
def floating_update(wall_normal, wall_velocity, wall_servo, wall_force, wall_obs, wall_law,
                    ntypes, dt):
    """Floating wall groups (:class:`micro.dem.scene.FloatingWalls`), after the wall forces:
    per group (leader row g of ``wall_servo``, members m with column GROUP = g)::

        F_e = sum_m F_m . e,   k_e = sum_m [c_m^2 K_m + (1 - c_m^2) N_m k_t,m],   c_m = n_m . e,
        v_e = alpha (F_e - load) / (k_e dt),   |v_e| <= v_max,
        floor <= travel + v_e dt <= ceiling,
        v_e >= 0 for a group that does not sink (column GROUP_RISE_ONLY),

    with F_m the particles' force on member m [N], K_m its contacts' summed branch stiffness,
    N_m their number and k_t,m the tangential stiffness of its law (type 0's) [N/m]; without
    contacts the group stays (load 0) or falls at v_max. Each member's velocity component
    along e becomes v_e; the travel (column GROUP_TRAVEL of the leader) advances by v_e dt,
    the motion of the next drift."""
    n_walls = wall_servo.shape[0]
    for g in range(n_walls):
        if wall_servo[g, ServoColumn.GROUP] != g:
            continue
        ex = wall_servo[g, ServoColumn.GROUP_DIR_X]
        ey = wall_servo[g, ServoColumn.GROUP_DIR_Y]
        push = 0.0
        stiffness = 0.0
        for m in range(n_walls):
            if wall_servo[m, ServoColumn.GROUP] != g:
                continue
            push += wall_force[m, 0] * ex + wall_force[m, 1] * ey
            c = wall_normal[m, 0] * ex + wall_normal[m, 1] * ey
            stiffness += (c * c * wall_obs[m, 1]
                          + (1.0 - c * c) * wall_obs[m, 2] * wall_law[m * ntypes, Law.K_T])
        load = wall_servo[g, ServoColumn.GROUP_LOAD]
        vmax = wall_servo[g, ServoColumn.GROUP_MAX_SPEED]
        if stiffness > 0.0:
            v = wall_servo[g, ServoColumn.GROUP_ALPHA] * (push - load) / (stiffness * dt)
        elif load > 0.0:
            v = -vmax
        else:
            v = 0.0
        v = speed_limited(v, vmax)
        if v < 0.0 and wall_servo[g, ServoColumn.GROUP_RISE_ONLY] != 0.0:
            v = 0.0
        travel = wall_servo[g, ServoColumn.GROUP_TRAVEL]
        floor = wall_servo[g, ServoColumn.GROUP_FLOOR]
        if travel + v * dt < floor:
            v = (floor - travel) / dt
        ceiling = wall_servo[g, ServoColumn.GROUP_CEILING]
        if travel + v * dt > ceiling:
            v = (ceiling - travel) / dt
        wall_servo[g, ServoColumn.GROUP_TRAVEL] = travel + v * dt
        for m in range(n_walls):
            if wall_servo[m, ServoColumn.GROUP] != g:
                continue
            ve = wall_velocity[m, 0] * ex + wall_velocity[m, 1] * ey
            wall_velocity[m, 0] += (v - ve) * ex
            wall_velocity[m, 1] += (v - ve) * ey


@inline
def control_step(height_servo, step):
    """True when step ``step`` (counted from 0, after its increment) ends a height-control
    interval of the stress-controlled Lees-Edwards cell."""
    return height_servo[HeightServo.ACTIVE] != 0.0 and \
        step % np.int64(height_servo[HeightServo.INTERVAL]) == 0


@numba.njit(nogil=True)
def height_control(height_servo, position, mobility, displacement, obs, box, scalars, n):
    """One affine height correction of the stress-controlled Lees-Edwards cell, after the
    step whose contact sums are in ``obs`` (docs/dem.md; :class:`micro.dem.scene.LeesEdwards`)::

        sigma_yy = S_yy / (L_x L_y L_z),   e = sigma_yy - sigma*,
        I <- I + g_i e  (integral action, g_i = 0: proportional only; not while capped in
                         the error's direction, :func:`integrates`),
        d(eps_yy) = (e + I) / M g,   M = max(Z, 1) phi k / (pi L_z),   phi = pi sum r^2 / (L_x L_y)

    capped at |d(eps_yy)| <= 0.01 d / L_y; y positions strained affinely about the box bottom,
    L_y and the Lees-Edwards image velocity gamma_dot L_y follow. Group members (mobility 0:
    frozen or driven) are not moved; they keep their prescribed motion. Compression positive:
    too high a stress expands the cell. The integral I [Pa] is
    ``scalars[Scalar.HEIGHT_INTEGRAL]``."""
    area = box[BoxEntry.L_X] * box[BoxEntry.L_Y]
    thickness = height_servo[HeightServo.THICKNESS]
    sigma_yy = obs[3] / (area * thickness)
    error = sigma_yy - height_servo[HeightServo.TARGET]
    phi = height_servo[HeightServo.DISC_AREA] / area
    coordination = (2.0 * obs[5] + obs[6]) / n
    if coordination < 1.0:
        coordination = 1.0
    modulus = coordination * phi * height_servo[HeightServo.STIFFNESS] / (np.pi * thickness)
    gain = height_servo[HeightServo.GAIN]
    cap = height_servo[HeightServo.CAP] / box[BoxEntry.L_Y]
    integral_gain = height_servo[HeightServo.INTEGRAL_GAIN]
    if integral_gain > 0.0:
        trial = (error + scalars[Scalar.HEIGHT_INTEGRAL]) / modulus * gain
        if integrates(trial, cap, error):
            scalars[Scalar.HEIGHT_INTEGRAL] += integral_gain * error
        error += scalars[Scalar.HEIGHT_INTEGRAL]
    strain = error / modulus * gain
    if strain < -cap:
        strain = -cap
    elif strain > cap:
        strain = cap
    lower = box[BoxEntry.LO_Y]
    factor = 1.0 + strain
    for i in range(n):
        if mobility[i] == 0.0:
            continue
        y = position[i, 1]
        moved = lower + (y - lower) * factor
        displacement[i, 1] += moved - y
        position[i, 1] = moved
    box[BoxEntry.L_Y] *= factor
    box[BoxEntry.LE_VELOCITY] = height_servo[HeightServo.SHEAR_RATE] * box[BoxEntry.L_Y]


@numba.njit(nogil=True)
def _after_drift(tmax, tbad, nt, n_walls, wall_velocity, wall_normal, wall_offset, wall_disp,
                 wall_servo, box, scalars, dt, skin):
    """Serial part after a drift: explosion check, wall and Lees-Edwards motion, clock, and the
    rebuild criterion. Returns a kernel code (CODE_DONE meaning: go on) and a particle.

    A finite wall's extent moves by (v_w . t) dt, t = (-n_y, n_x); that tangential travel also
    counts in its rebuild displacement (its list is cut to the extent widened by the skin)."""
    max_disp2 = 0.0
    for t in range(nt):
        if tbad[t] >= 0:
            return CODE_EXPLODED, tbad[t]
        if tmax[t] > max_disp2:
            max_disp2 = tmax[t]
    max_wall = 0.0
    for w in range(n_walls):
        vn = wall_velocity[w, 0] * wall_normal[w, 0] + wall_velocity[w, 1] * wall_normal[w, 1]
        wall_offset[w] += vn * dt
        wall_disp[w] += abs(vn * dt)
        if wall_servo[w, 4] != 0.0:
            vt = -wall_velocity[w, 0] * wall_normal[w, 1] + wall_velocity[w, 1] * wall_normal[w, 0]
            wall_servo[w, 5] += vt * dt
            wall_servo[w, 6] += vt * dt
            wall_disp[w] += abs(vt * dt)
        if wall_disp[w] > max_wall:
            max_wall = wall_disp[w]
    if box[7] != 0.0:
        box[6] += box[7] * dt
        if box[6] >= box[2]:
            box[6] -= box[2]
        elif box[6] < 0.0:
            box[6] += box[2]
        scalars[2] += abs(box[7] * dt)
    scalars[0] += dt
    max_disp = math.sqrt(max_disp2)
    if 2.0 * max_disp + scalars[2] >= skin or (n_walls > 0 and max_disp + max_wall >= skin):
        return CODE_REBUILD, -1
    return CODE_DONE, -1


def _make_step(source_version: int, parallel: bool, normal_model: int):
    SOURCE = source_version
    PARALLEL = parallel
    # the normal slot's model id, frozen; the history, tangential and rolling slots decide which
    # state arrays exist (None when off), which numba specialises on
    NORMAL = normal_model

    def step(phase, nsteps, observe_last, threads, position, velocity, force, radius, mass,
             inv_mass, mobility, omega, torque, inv_inertia, angle, displacement, pair_i, pair_j,
             dmax, xi, xir, wall_w, wall_i, wdmax, wxi, wxir, wall_normal, wall_offset,
             wall_velocity, wall_servo, wall_force, wall_obs, wall_disp, law, wall_law, ptype,
             box, height_servo, scalars, counters, gravity, fbuf, tbuf, obuf, obs, record,
             wrecord):
        n = position.shape[0]
        # laws by type pair: T types, row t_i T + t_j (one type: ptype None, row 0)
        ntypes = 1 if ptype is None else int(math.sqrt(law.shape[0]) + 0.5)
        n_pairs = pair_i.shape[0]
        n_walls = wall_normal.shape[0]
        dt = scalars[1]
        half = 0.5 * dt
        skin = scalars[3]
        explode = scalars[4]
        nt = threads if PARALLEL else 1
        tmax = np.zeros(nt)
        tbad = np.full(nt, -1, dtype=np.int64)
        if PARALLEL:    # a frozen constant: the serial variant has no parallel code
            # Two parallel regions per step: [pair forces into per-thread buffers] and
            # [sum the buffers, second half kick, then the next step's first half kick, drift
            # and wrap]; wall forces and the servo run serially in between.
            drifted = False       # True when the next step's kick/drift is already done
            for s in range(nsteps):
                control = control_step(height_servo, counters[0] + 1)
                observe = (OBSERVE_ALL if observe_last and s == nsteps - 1
                           else OBSERVE_SUMS if control else OBSERVE_NONE)
                if not (s == 0 and phase == 1):
                    if not drifted:
                        for t in prange(nt):
                            lo = n * t // nt
                            hi = n * (t + 1) // nt
                            kick_range(lo, hi, half, velocity, force, inv_mass, mobility,
                                       gravity, omega, torque, inv_inertia)
                            md, bad = drift_range(lo, hi, dt, position, velocity, displacement,
                                                  omega, angle, radius, explode)
                            wrap_range(lo, hi, position, velocity, mobility, box)
                            tmax[t] = md
                            tbad[t] = bad
                    code, bad = _after_drift(tmax, tbad, nt, n_walls, wall_velocity,
                                             wall_normal, wall_offset, wall_disp, wall_servo,
                                             box, scalars, dt, skin)
                    if code != CODE_DONE:
                        return code, s, bad
                drifted = False
                if observe:
                    for c in range(8):
                        obs[c] = 0.0
                for t in prange(nt):
                    for i in range(n):
                        fbuf[t, i, 0] = 0.0
                        fbuf[t, i, 1] = 0.0
                    for c in range(8):
                        obuf[t, c] = 0.0
                    if tbuf is not None:
                        for i in range(n):
                            tbuf[t, i, 0] = 0.0
                        pair_forces(n_pairs * t // nt, n_pairs * (t + 1) // nt, position,
                                    velocity, radius, mass, mobility, omega, pair_i, pair_j, dmax,
                                    xi, xir, law, ptype, ntypes, box, dt, fbuf[t], tbuf[t],
                                    obuf[t], record, observe, NORMAL, SOURCE)
                    else:
                        pair_forces(n_pairs * t // nt, n_pairs * (t + 1) // nt, position,
                                    velocity, radius, mass, mobility, omega, pair_i, pair_j, dmax,
                                    xi, xir, law, ptype, ntypes, box, dt, fbuf[t], None,
                                    obuf[t], record, observe, NORMAL, SOURCE)
                if observe:
                    for u in range(nt):
                        for c in range(8):
                            obs[c] += obuf[u, c]
                for w in range(n_walls):
                    wall_force[w, 0] = 0.0
                    wall_force[w, 1] = 0.0
                    for c in range(4):
                        wall_obs[w, c] = 0.0
                if n_walls > 0:
                    # into thread 0's buffer, summed with the pair forces below
                    if tbuf is not None:
                        wall_forces(position, velocity, radius, mass, omega, wall_w, wall_i,
                                    wdmax, wxi, wxir, wall_normal, wall_offset, wall_velocity,
                                    wall_servo, wall_law, ptype, ntypes, dt, fbuf[0], tbuf[0],
                                    wall_force, wall_obs, obs, wrecord, observe, NORMAL, SOURCE)
                    else:
                        wall_forces(position, velocity, radius, mass, omega, wall_w, wall_i,
                                    wdmax, wxi, wxir, wall_normal, wall_offset, wall_velocity,
                                    wall_servo, wall_law, ptype, ntypes, dt, fbuf[0], None,
                                    wall_force, wall_obs, obs, wrecord, observe, NORMAL, SOURCE)
                    servo_update(wall_normal, wall_offset, wall_velocity, wall_servo, wall_obs, dt)
                    floating_update(wall_normal, wall_velocity, wall_servo, wall_force, wall_obs,
                                    wall_law, ntypes, dt)
                fuse = s < nsteps - 1 and not control
                for t in prange(nt):
                    lo = n * t // nt
                    hi = n * (t + 1) // nt
                    for i in range(lo, hi):
                        fx = 0.0
                        fy = 0.0
                        for u in range(nt):
                            fx += fbuf[u, i, 0]
                            fy += fbuf[u, i, 1]
                        force[i, 0] = fx
                        force[i, 1] = fy
                    if tbuf is not None:
                        for i in range(lo, hi):
                            tq = 0.0
                            for u in range(nt):
                                tq += tbuf[u, i, 0]
                            torque[i, 0] = tq
                    kick_range(lo, hi, half, velocity, force, inv_mass, mobility, gravity, omega,
                               torque, inv_inertia)
                    if fuse:
                        kick_range(lo, hi, half, velocity, force, inv_mass, mobility, gravity,
                                   omega, torque, inv_inertia)
                        md, bad = drift_range(lo, hi, dt, position, velocity, displacement,
                                              omega, angle, radius, explode)
                        wrap_range(lo, hi, position, velocity, mobility, box)
                        tmax[t] = md
                        tbad[t] = bad
                counters[0] += 1
                if control:
                    height_control(height_servo, position, mobility, displacement, obs, box,
                                   scalars, n)
                drifted = fuse
            return CODE_DONE, nsteps, -1
        # serial: the second half kick of a step is fused with the next step's first half
        # kick, drift, wrap and force reset (one particle pass per step; bit-identical)
        drifted = False
        for s in range(nsteps):
            control = control_step(height_servo, counters[0] + 1)
            observe = (OBSERVE_ALL if observe_last and s == nsteps - 1
                       else OBSERVE_SUMS if control else OBSERVE_NONE)
            if not (s == 0 and phase == 1):
                if not drifted:
                    # ---- half kick + drift + wrap --------------------------------------------
                    kick_range(0, n, half, velocity, force, inv_mass, mobility, gravity, omega,
                               torque, inv_inertia)
                    md, bad = drift_range(0, n, dt, position, velocity, displacement, omega,
                                          angle, radius, explode)
                    wrap_range(0, n, position, velocity, mobility, box)
                    tmax[0] = md
                    tbad[0] = bad
                code, bad = _after_drift(tmax, tbad, 1, n_walls, wall_velocity, wall_normal,
                                         wall_offset, wall_disp, wall_servo, box, scalars, dt,
                                         skin)
                if code != CODE_DONE:
                    return code, s, bad
            # ---- forces ------------------------------------------------------------------
            if not drifted:
                for i in range(n):
                    force[i, 0] = 0.0
                    force[i, 1] = 0.0
                if torque is not None:
                    for i in range(n):
                        torque[i, 0] = 0.0
            drifted = False
            if observe:
                for c in range(8):
                    obs[c] = 0.0
            pair_forces(0, n_pairs, position, velocity, radius, mass, mobility, omega, pair_i,
                        pair_j, dmax, xi, xir, law, ptype, ntypes, box, dt, force, torque, obs,
                        record, observe, NORMAL, SOURCE)
            for w in range(n_walls):
                wall_force[w, 0] = 0.0
                wall_force[w, 1] = 0.0
                for c in range(4):
                    wall_obs[w, c] = 0.0
            if n_walls > 0:
                wall_forces(position, velocity, radius, mass, omega, wall_w, wall_i, wdmax, wxi,
                            wxir, wall_normal, wall_offset, wall_velocity, wall_servo, wall_law,
                            ptype, ntypes, dt,
                            force, torque, wall_force, wall_obs, obs, wrecord, observe, NORMAL,
                            SOURCE)
                servo_update(wall_normal, wall_offset, wall_velocity, wall_servo, wall_obs, dt)
                floating_update(wall_normal, wall_velocity, wall_servo, wall_force, wall_obs,
                                wall_law, ntypes, dt)
            counters[0] += 1
            # ---- second half kick (fused with the next step's drift unless last or a
            # height-control step, which strains the cell in between) ----------------------
            if s < nsteps - 1 and not control:
                md, bad = kick_kick_drift_range(0, n, half, dt, position, velocity, force,
                                                inv_mass, mobility, gravity, omega, torque,
                                                inv_inertia, angle, displacement, radius,
                                                explode, box)
                tmax[0] = md
                tbad[0] = bad
                drifted = True
            else:
                kick_range(0, n, half, velocity, force, inv_mass, mobility, gravity, omega,
                           torque, inv_inertia)
                if control:
                    height_control(height_servo, position, mobility, displacement, obs, box,
                                   scalars, n)
        return CODE_DONE, nsteps, -1

    # nogil: a serial kernel releases the GIL, so replicas advanced by Python threads run
    # concurrently (micro.dem.ensemble)
    if parallel:
        return numba.njit(cache=True, nogil=True, parallel=True)(step)
    return numba.njit(cache=True, nogil=True)(step)


def step_kernel(slots: Slots, parallel: bool = False):
    """The step kernel for the contact ``slots`` (:class:`micro.contact.slots.Slots`) and the
    current law and kernel sources (serial or parallel variant).

    The normal law's model id is frozen into the closure and the history, tangential and rolling
    slots are None patterns of the state arrays (one compiled variant per composition); adhesion
    and damping act through their parameters. The frozen version hashes the contact laws and the
    DEM helper modules compiled into it (:data:`KERNEL_MODULES`), so a stale cached kernel is never
    reused after an edit."""
    return _step_kernel(slots.normal, bool(parallel))


@cache
def _step_kernel(normal_model: int, parallel: bool):
    return _make_step(law_source_version(KERNEL_MODULES), parallel, normal_model)
