"""The biaxial box: one pair of walls stress controlled, the other strain driven.

A rectangle of discs between four infinite line walls: the side walls (normals +x, -x) hold the
confining stress sigma_3 through servos, the bottom wall is fixed and the top wall moves down at
v = eps_dot H (axial strain rate eps_dot [1/s] from the target inertial number,
eps_dot = I / (d sqrt(rho / sigma_3))). The side walls span the bottom and the top
(:class:`micro.dem.scene.Wall` ``span``): their servo targets F* = sigma_3 H L_z follow the
current height H inside the kernel, every step, and their servos have the critically damped
integral term (``Servo(integral_gain=None)``), so sigma_3 is held without a lag behind the
lateral dilation and independently of how the run is sampled. Walls: the side walls are smooth
by default (their own wall law: the particles' normal law without adhesion and without friction,
``side_wall_friction=0``; a positive value gives Coulomb friction mu_w, ``None`` the particles'
law), the platens (top and bottom) are rough by default: the particles' law, friction and
adhesion included (``platen_friction`` None; 0 makes them smooth like the side walls).

Readings: sigma_1 on the top wall, sigma_3 on the side walls, and the same two from the interior
Love-Weber stress sigma_ab = sum_c f_a l_b / (A_in L_z) over the contacts whose midpoints lie in
the interior, the box inset by one mean diameter from every wall (:data:`INTERIOR_MARGIN`;
compression positive; f the force on i from j, l = x_i - x_j); the axial strain eps_1 = -dH / H_0, the volumetric strain
eps_v = -dA / A_0 (compression positive) and the mobilised friction
sin(phi_mob) = (sigma_1 - sigma_3) / (sigma_1 + sigma_3), from the walls and from the interior.

:class:`BiaxialBox` implements the cell protocol (:class:`micro.scenes.cell.Cell`) with
sigma = sigma_3 as the cell's target: consolidation holds the top wall (under its servo before
the first compression, i.e. isotropic consolidation at sigma_3; stopped after it) and
:meth:`BiaxialBox.shear` compresses by a further axial strain. Its record's (sigma, tau) =
((sigma_1 + sigma_3) / 2, (sigma_1 - sigma_3) / 2) is the top of the Mohr circle, not the stress
on a plane.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from micro.contact.parameters import ContactModel
from micro.dem.engine import Engine
from micro.dem.packing import fit_into_cell, random_packing
from micro.dem.scene import Box, Effects, Particles, Scene, Servo, Wall
from micro.dem.state import State
from micro.scenes.cell import ShearRecord, strain_origin
from micro.scenes.scaling import Scaling, scale_for_shear
from micro.scenes.wall_laws import wall_law
from micro.validation import ParameterError, in_range, non_negative, positive

BOTTOM, TOP, LEFT, RIGHT = 0, 1, 2, 3
#: the interior of the Love-Weber readings: the box inset by this many mean diameters
INTERIOR_MARGIN = 1.0


@dataclass(frozen=True)
class BiaxialBox:
    """The built box: scene, initial width and height [m], confining stress [Pa], axial
    velocity of the top wall [m/s] and the scaling record.

    The cell protocol (:class:`micro.scenes.cell.Cell`), with the record of :meth:`shear`:
    strain = the axial strain 1 - H / H_0 (H_0 the height at the engine's first shear), tau =
    (sigma_1 - sigma_3) / 2, sigma = (sigma_1 + sigma_3) / 2 [Pa] (the top of the Mohr circle,
    not a plane's stress), height = H [m]; extras: volumetric_strain 1 - A / A_0, sigma_1,
    sigma_3 [Pa] and sin_phi = (sigma_1 - sigma_3) / (sigma_1 + sigma_3)."""

    scene: Scene
    width: float
    height: float
    sigma_3: float
    axial_velocity: float
    scaling: Scaling

    @property
    def sigma(self) -> float:
        """The confining stress sigma_3 [Pa] the box was built for."""
        return self.sigma_3

    def engine(self, state_arrays: dict | None = None, *, threads: int = 1) -> Engine:
        """A fresh engine of the box (all four walls but the bottom under servo), or one
        continuing ``state_arrays`` under its scene (the servo table comes from the scene: the
        top wall is under servo again until :meth:`shear` releases it)."""
        if state_arrays is None:
            return Engine(self.scene, threads=threads)
        return Engine(self.scene, threads=threads,
                      state=State.from_arrays(self.scene, state_arrays))

    def with_normal_stress(self, engine: Engine, sigma: float) -> Engine:
        """A new engine continuing ``engine`` with every servo aiming at the confining stress
        ``sigma`` [Pa]: the side walls at sigma H L_z of the current height H, the top wall at
        sigma W L_z while it is still under servo (a released top wall stays released).
        sigma = 0: the walls under servo follow the packing without pushing (unconfined)."""
        sigma = non_negative("sigma", sigma)
        scene = engine.scene
        walls = tuple(w if w.servo is None
                      else dataclasses.replace(w, servo=dataclasses.replace(w.servo,
                                                                            stress=sigma))
                      for w in scene.walls)
        new = engine.continue_with(scene.replace(walls=walls))
        if not engine.state.servo_active[TOP]:
            new.state.release_servo(TOP)
        return new

    def consolidate(self, engine: Engine, steps: int) -> Engine:
        """Hold the box for ``steps`` steps at its current targets: a top wall still under its
        servo (a fresh box) consolidates isotropically with the side walls; a released one (after
        :meth:`shear`) is stopped. Returns ``engine``, advanced in place."""
        steps = int(positive("steps", steps))
        if not engine.state.servo_active[TOP]:
            engine.state.wall_velocity[TOP] = (0.0, 0.0)
        engine.advance(steps, observe=False)
        return engine

    def shear(self, engine: Engine, strain: float, samples: int) -> ShearRecord:
        """Drive the top wall down at the axial velocity by a further axial ``strain`` [-] of
        the current height (its servo released), reading the box after each of ``samples``
        chunks (the side servos' targets follow the height in the kernel)."""
        positive("strain", strain)
        samples = int(positive("samples", samples))
        s = engine.state
        lz = self.scene.particles.thickness
        margin = INTERIOR_MARGIN * self.scene.particles.mean_diameter
        s.release_servo(TOP)  # servo off: the top wall now moves at the prescribed velocity
        s.wall_velocity[TOP] = (0.0, -self.axial_velocity)
        height_now = -s.wall_offset[TOP] - s.wall_offset[BOTTOM]
        height_0, width_0 = strain_origin(
            engine, (height_now, -s.wall_offset[RIGHT] - s.wall_offset[LEFT]))
        steps = int(strain * height_now / (self.axial_velocity * engine.scene.dt))
        chunk = max(1, steps // samples)
        rows = []
        for _ in range(max(1, steps // chunk)):
            engine.advance(chunk, observe=True)
            height = -s.wall_offset[TOP] - s.wall_offset[BOTTOM]
            width = -s.wall_offset[RIGHT] - s.wall_offset[LEFT]
            force = s.wall_force
            sigma_1 = float(force[TOP] @ np.array([0.0, 1.0])) / (width * lz)
            sigma_side = 0.5 * float(force[RIGHT, 0] - force[LEFT, 0]) / (height * lz)
            inner = interior_stress(engine, margin)
            rows.append((1.0 - height / height_0, 1.0 - height * width / (height_0 * width_0),
                         sigma_1, sigma_side, height, inner[1, 1], inner[0, 0]))
        (axial, volumetric, sigma_1, sigma_side, heights, inner_1,
         inner_3) = (np.array(c) for c in zip(*rows))
        return ShearRecord(strain=axial, tau=0.5 * (sigma_1 - sigma_side),
                           sigma=0.5 * (sigma_1 + sigma_side), height=heights,
                           extras={"volumetric_strain": volumetric, "sigma_1": sigma_1,
                                   "sigma_3": sigma_side,
                                   "sin_phi": (sigma_1 - sigma_side) / (sigma_1 + sigma_side),
                                   "sigma_1_interior": inner_1, "sigma_3_interior": inner_3,
                                   "sin_phi_interior": (inner_1 - inner_3) / (inner_1 + inner_3)})


def interior_stress(engine: Engine, margin: float) -> np.ndarray:
    """The Love-Weber contact stress [Pa] of the box interior (compression positive)::

        sigma_ab = sum_c f_a l_b / (A_in L_z),

    over the particle contacts c whose midpoint lies at least ``margin`` [m] inside every wall
    (A_in the area of that inset rectangle; f the force on i from j, l = x_i - x_j), from the
    engine's last observed step. Wall contacts are left out: the interior holds none."""
    s = engine.state
    record = engine.record
    x_lo, x_hi = s.wall_offset[LEFT] + margin, -s.wall_offset[RIGHT] - margin
    y_lo, y_hi = s.wall_offset[BOTTOM] + margin, -s.wall_offset[TOP] - margin
    if x_hi <= x_lo or y_hi <= y_lo:
        raise ParameterError("margin", margin, "smaller than half the box's width and height")
    active = np.flatnonzero(record[:, 3] >= 0) if record.shape[0] == s.pair_i.shape[0] else \
        np.zeros(0, dtype=np.int64)
    i, j = s.pair_i[active], s.pair_j[active]
    branch = s.position[i] - s.position[j]
    middle = 0.5 * (s.position[i] + s.position[j])
    inside = ((middle[:, 0] >= x_lo) & (middle[:, 0] <= x_hi)
              & (middle[:, 1] >= y_lo) & (middle[:, 1] <= y_hi))
    normal = branch / np.linalg.norm(branch, axis=1, keepdims=True)
    force = record[active, 0:1] * normal + record[active, 1:3]
    total = np.einsum("ca,cb->ab", force[inside], branch[inside])
    return total / ((x_hi - x_lo) * (y_hi - y_lo) * engine.scene.particles.thickness)


def biaxial_box(model: ContactModel, *, sigma_3: float, particles: int = 200,
                area_fraction: float = 0.82, aspect: float = 2.0, seed: int = 0,
                kappa_s: float = 1e3, inertial: float = 3e-4,
                effects: Effects = Effects(), relaxation_contacts: float = 1.0,
                side_wall_friction: float | None = 0.0,
                platen_friction: float | None = None) -> BiaxialBox:
    """A biaxial box of ``particles`` discs, height/width ``aspect``, confined at ``sigma_3``.

    ``side_wall_friction``: the side walls' Coulomb coefficient mu_w with the particles' normal
    law without adhesion (0, default: smooth walls); ``None``: the particles' law (friction and
    adhesion as between particles). ``platen_friction``: the platens' law the same way (None,
    default: the particles' law, rough platens; 0: smooth platens, frictionless and
    non-adhesive, for a homogeneous test against the closed form). The servos have
    the critically damped integral term, so the proportional lag behind the lateral dilation
    (before it: sigma_3 +7.5 % at I = 3e-4, tau = 1 t_c on 200 frictional discs) is gone."""
    positive("sigma_3", sigma_3)
    in_range("aspect", aspect, 0.25, 4.0)
    if int(particles) < 16:
        raise ParameterError("particles", particles, ">= 16")
    packing, periodic = random_packing(int(particles), area_fraction, seed=seed,
                                       aspect=1.0 / aspect, max_overlap=1e-3)
    width, height = (float(v) for v in periodic.length)
    position = np.array(packing.position)
    d = packing.mean_diameter
    fit_into_cell(position, packing.radius, width, height, 1e-3 * d)
    disc = Particles(position, packing.radius, density=packing.density,
                     thickness=packing.thickness)
    scaled, record = scale_for_shear(model, sigma=sigma_3, diameter=d, density=packing.density,
                                     thickness=packing.thickness, kappa_s=kappa_s,
                                     inertial=inertial)
    velocity = record.shear_rate * height
    top = float(np.max(position[:, 1] + packing.radius))
    servo = Servo(sigma_3, relaxation_contacts=relaxation_contacts, integral_gain=None)
    side = wall_law(scaled, side_wall_friction, "side_wall_friction")
    platen = wall_law(scaled, platen_friction, "platen_friction")
    # the top wall starts under a servo too (isotropic consolidation); BiaxialBox.shear
    # switches it to the prescribed axial velocity. Each servo's length follows the walls it
    # spans (the platens' the side walls, the sides' the bottom and the top), as do their
    # stresses (Engine.wall_stress)
    walls = (Wall((0.0, 1.0), 0.0, span=(LEFT, RIGHT), contact=platen),
             Wall((0.0, -1.0), -top, servo=servo, span=(LEFT, RIGHT), contact=platen),
             Wall((1.0, 0.0), 0.0, servo=servo, contact=side, span=(BOTTOM, TOP)),
             Wall((-1.0, 0.0), -width, servo=servo, contact=side, span=(BOTTOM, TOP)))
    scene = Scene(disc, scaled, Box((-width, -height), (2 * width, 2 * height), (False, False)),
                  effects=effects, walls=walls, name="biaxial")
    return BiaxialBox(scene, width, top, float(sigma_3), velocity, record)
