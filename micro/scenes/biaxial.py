"""The biaxial box: one pair of walls stress controlled, the other strain driven.

A rectangle of discs between four infinite line walls: the side walls (normals +x, -x) hold the
confining stress sigma_3 through servos, the bottom wall is fixed and the top wall moves down at
v = eps_dot H (axial strain rate eps_dot [1/s] from the target inertial number,
eps_dot = I / (d sqrt(rho / sigma_3))). The servo targets follow the current height
(F* = sigma_3 H L_z), updated between chunks of the run. Readings: sigma_1 on the top wall,
sigma_3 on the side walls, the axial strain eps_1 = -dH / H_0, the volumetric strain
eps_v = -dA / A_0 (compression positive) and the mobilised friction
sin(phi_mob) = (sigma_1 - sigma_3) / (sigma_1 + sigma_3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from micro.contact.parameters import ContactModel
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import Box, Effects, Particles, Scene, Servo, Wall
from micro.scenes.jenike import _fit_into_cell
from micro.scenes.scaling import Scaling, scale_for_shear
from micro.validation import ParameterError, in_range, positive

BOTTOM, TOP, LEFT, RIGHT = 0, 1, 2, 3


@dataclass(frozen=True)
class BiaxialBox:
    """The built box: scene, initial width and height [m], confining stress [Pa], axial
    velocity of the top wall [m/s] and the scaling record."""

    scene: Scene
    width: float
    height: float
    sigma_3: float
    axial_velocity: float
    scaling: Scaling


def biaxial_box(model: ContactModel, *, sigma_3: float, particles: int = 200,
                area_fraction: float = 0.82, aspect: float = 2.0, seed: int = 0,
                kappa_s: float = 1e3, inertial: float = 3e-4,
                effects: Effects = Effects(), relaxation_contacts: float = 1.0) -> BiaxialBox:
    """A biaxial box of ``particles`` discs, height/width ``aspect``, confined at ``sigma_3``.

    The side servos lag behind the lateral dilation roughly in proportion to I tau: measured on
    200 frictional discs (kappa_s = 1e3, strain 0.02-0.06) sigma_3 was +26 % at I = 1e-3 with
    tau = 1 t_c, +18 % at I = 3e-4 with 2 t_c and +7.5 % at the defaults I = 3e-4, 1 t_c."""
    positive("sigma_3", sigma_3)
    in_range("aspect", aspect, 0.25, 4.0)
    if int(particles) < 16:
        raise ParameterError("particles", particles, ">= 16")
    packing, periodic = random_packing(int(particles), area_fraction, seed=seed,
                                       aspect=1.0 / aspect, max_overlap=1e-3)
    width, height = (float(v) for v in periodic.length)
    position = np.array(packing.position)
    d = packing.mean_diameter
    _fit_into_cell(position, packing.radius, width, height, 1e-3 * d)
    disc = Particles(position, packing.radius, density=packing.density,
                     thickness=packing.thickness)
    scaled, record = scale_for_shear(model, sigma=sigma_3, diameter=d, density=packing.density,
                                     thickness=packing.thickness, kappa_s=kappa_s,
                                     inertial=inertial)
    velocity = record.shear_rate * height
    top = float(np.max(position[:, 1] + packing.radius))
    servo = Servo(sigma_3, relaxation_contacts=relaxation_contacts)
    # the top wall starts under a servo too (isotropic consolidation); compress() switches it
    # to the prescribed axial velocity
    walls = (Wall((0.0, 1.0), 0.0), Wall((0.0, -1.0), -top, servo=servo, length=width),
             Wall((1.0, 0.0), 0.0, servo=servo, length=height),
             Wall((-1.0, 0.0), -width, servo=servo, length=height))
    scene = Scene(disc, scaled, Box((-width, -height), (2 * width, 2 * height), (False, False)),
                  effects=effects, walls=walls, name="biaxial")
    return BiaxialBox(scene, width, top, float(sigma_3), velocity, record)


def consolidate(box: BiaxialBox, steps: int = 60_000) -> Engine:
    """Isotropic consolidation at sigma_3: all four walls under servo for ``steps`` steps."""
    engine = Engine(box.scene)
    engine.advance(int(positive("steps", steps)), observe=False)
    return engine


def compress(box: BiaxialBox, strain: float, *, samples: int = 100,
             engine: Engine | None = None) -> dict:
    """From the consolidated state (``engine``, default: :func:`consolidate`), drive the top
    wall down at the axial velocity to the axial strain ``strain`` [-]; returns the readings
    (SI) and the engine. Strains are measured from the consolidated height and width."""
    positive("strain", strain)
    engine = engine or consolidate(box)
    s = engine.state
    lz = box.scene.particles.thickness
    s.release_servo(TOP)  # servo off: the top wall now moves at the prescribed velocity
    s.wall_velocity[TOP] = (0.0, -box.axial_velocity)
    height_0 = -s.wall_offset[TOP] - s.wall_offset[BOTTOM]
    width_0 = -s.wall_offset[RIGHT] - s.wall_offset[LEFT]
    steps = int(strain * height_0 / (box.axial_velocity * box.scene.dt))
    chunk = max(1, steps // samples)
    rows = []
    for _ in range(max(1, steps // chunk)):
        height = -s.wall_offset[TOP] - s.wall_offset[BOTTOM]
        for k in (LEFT, RIGHT):  # servo target follows the current height
            s.set_servo_target(k, box.sigma_3 * height * lz)
        engine.advance(chunk, observe=False)
        height = -s.wall_offset[TOP] - s.wall_offset[BOTTOM]
        width = -s.wall_offset[RIGHT] - s.wall_offset[LEFT]
        force = s.wall_force
        sigma_1 = float(force[TOP] @ np.array([0.0, 1.0])) / (width * lz)
        sigma_3 = 0.5 * float(force[RIGHT, 0] - force[LEFT, 0]) / (height * lz)
        rows.append((1.0 - height / height_0, 1.0 - height * width / (height_0 * width_0),
                     sigma_1, sigma_3))
    axial, volumetric, sigma_1, sigma_3 = (np.array(column) for column in zip(*rows))
    return {"axial_strain": axial, "volumetric_strain": volumetric, "sigma_1": sigma_1,
            "sigma_3": sigma_3, "sin_phi": (sigma_1 - sigma_3) / (sigma_1 + sigma_3),
            "engine": engine}
