"""The 2D Jenike split cell (ASTM D6128 proportions, scaled to the particle count).

Geometry (x to the right, y up, origin at the bottom-left inner corner)::

        y_top  |                       |            upper ring: side walls x = u and
               |                       |            x = W + u from y_gap to y_top (well
         lid   |=======================|  <- servo  above the lid), driven at v in +x;
               |      upper ring       |            u(t) = int v dt' is the shear displacement
        y_gap  +.......................+
               |      lower ring       |            lower ring: fixed side walls x = 0 and
         0     |_______________________|            x = W from below the bottom to y_gap
                        bottom

The cell is W wide and filled to H = A / W with the packing area A = sum(pi r_i^2) / phi
(phi the area fraction, porosity eps = 1 - phi). ASTM D6128's standard cell (95 mm bore, base
and ring together about 35 mm high) has a filled-height-to-diameter ratio of about 0.37; in 2D
that ratio fixes W = sqrt(A / 0.37), H = 0.37 W, and the two rings are equally high:
y_gap = H / 2 (heights H / 2 each at the start; the upper one ends at the lid, which moves).

Walls (indices in :class:`JenikeGeometry`): a fixed infinite bottom (normal +y); the lower ring
side walls, finite (``Wall.extent``) from H below the bottom (past the corner) to y_gap; the
upper ring side walls, finite from y_gap to y_top = y_gap + 2 H, moving at (v, 0) (for these
vertical walls that is the normal direction); the lid, a finite wall of length W moving at v in x
with a :class:`~micro.dem.scene.Servo` holding sigma on it; two rims that close the split plane
once the rings are offset (finite walls have no end caps, and without them discs would be
squeezed out through the open gap corners): the top face of the lower ring's right wall
(y = y_gap, normal +y, x in [W, W + W], fixed) and the underside of the upper ring's left wall
(y = y_gap, normal -y, x in [u - W, u], moving with the ring). The rims cover shear
displacements 0 <= u <= W.

Drive rate: the target inertial number I = gamma_dot d sqrt(rho / sigma) sets gamma_dot
(:func:`micro.contact.groups.shear_rate_for`); the assumption is that the shear localises in a
zone of height h_s = min(10 d, H) (``shear_zone_diameters``; a small cell shears over all of
its height), so v = gamma_dot h_s [m/s]. The :class:`~micro.scenes.scaling.Scaling` record
carries v as ``lab_velocity`` (the same rate over a shear zone of the same height; ASTM D6128
shears at about 1-3 mm/min, i.e. I ~ 1e-6 for 3 um TiO2 at 3 kPa).

Measurements (:func:`jenike_measurements`): the shear force the drive exerts on the upper ring,
F_s = -sum_k F_x,k over its walls (side walls, lid and its rim; F_k is the force of the particles
on wall k), tau = F_s / (W L_z); the lid normal force F_N (compression positive),
sigma_lid = F_N / (W L_z); the lid height; the shear displacement u. :func:`drive` drives the
ring by a displacement and yields a reading after every chunk of steps (the split-plane record
and the motion window of :mod:`micro.scenes.jenike_shear` read more at each one).

:func:`jenike_cell` returns a :class:`JenikeCell` (scene and :class:`JenikeGeometry`), which
implements the cell protocol (:class:`micro.scenes.cell.Cell`): a fresh or continued engine, a
new lid stress (:meth:`JenikeCell.with_normal_stress`), the unload of the shear force by a
reversed drive (:meth:`JenikeCell.unload`), consolidation with the ring at rest and
shear by a strain u / h_s into a :class:`~micro.scenes.cell.ShearRecord`
(:meth:`JenikeCell.shear`; :meth:`JenikeCell.travel` drives by a displacement and returns every
reading).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np

from micro.contact.parameters import ContactModel
from micro.dem.engine import Engine
from micro.dem.packing import fit_into_cell, random_packing
from micro.contact.groups import inertial_number, shear_rate_for, stiffness_number
from micro.dem.scene import (TIO2_DENSITY, AuditWarning, Box, Effects, FloatingWalls, Particles,
                             Scene, Servo, SizeDistribution, Wall, contact_time,
                             kernel_contact_model)
from micro.dem.state import State
from micro.dem.walls import segment
from micro.scenes.cell import ShearRecord
from micro.scenes.scaling import Scaling, scale_for_shear, steps_per_unit_strain
from micro.scenes.wall_laws import wall_law
from micro.validation import ParameterError, finite, in_range, positive

#: filled height / cell diameter of the ASTM D6128 standard cell (about 35 mm / 95 mm)
ASTM_HEIGHT_RATIO = 0.37
#: the smallest ring height [mean diameters] for which a shear plane between rings makes sense
MIN_RING_DIAMETERS = 3.0
#: the most a floating upper ring may rise [largest diameters]; its right wall reaches as far
#: below the split plane and the lower ring's left wall as far above it (skirts), so the split
#: stays closed at both ends while the ring is lifted
RING_LIFT_LIMIT = 1.0


@dataclass(frozen=True)
class JenikeGeometry:
    """The cell's dimensions [m], drive and wall indices (into ``scene.walls``).

    width W, lower_height and upper_height (split_fraction H and the rest of the filled
    height H at the start), y_gap (the split plane), y_top (top of the upper side walls),
    thickness L_z, diameter (mean d), drive_velocity v [m/s], shear_zone_height h_s [m];
    bottom, lower_walls (left, right), upper_walls (left,
    right), lid, lower_rim, upper_rim; scaling: the Scaling record (stiffness factor, kappa_s,
    I, gamma_dot, lab-equivalent velocity).
    """

    width: float
    lower_height: float
    upper_height: float
    y_gap: float
    y_top: float
    thickness: float
    diameter: float
    drive_velocity: float
    shear_zone_height: float
    scaling: Scaling
    bottom: int = 0
    lower_walls: tuple[int, int] = (1, 2)
    upper_walls: tuple[int, int] = (3, 4)
    lid: int = 5
    lower_rim: int = 6
    upper_rim: int = 7

    @property
    def upper_ring(self) -> tuple[int, ...]:
        """The walls the drive moves: upper side walls, lid and the upper rim."""
        return self.upper_walls + (self.lid, self.upper_rim)

    @property
    def lower_ring(self) -> tuple[int, ...]:
        return (self.bottom,) + self.lower_walls + (self.lower_rim,)

    @property
    def area(self) -> float:
        """W L_z [m^2]: the shear plane's area for tau and sigma."""
        return self.width * self.thickness


@dataclass(frozen=True)
class JenikeReading:
    """One reading of the cell (SI): shear_force F_s [N], tau [Pa], normal_force F_N [N],
    sigma_lid [Pa], lid_height [m], shear_displacement u [m], lower_shear_force [N] (the x force
    of the particles on the lower ring: -F_s in static balance), ring_force [N] (the y force of
    the particles on the upper ring's side walls and rim, up positive) and ring_lift [m] (how far
    a floating ring has risen; 0 for a fixed one)."""

    shear_force: float
    tau: float
    normal_force: float
    sigma_lid: float
    lid_height: float
    shear_displacement: float
    lower_shear_force: float
    ring_force: float
    ring_lift: float


def _area_fraction(porosity, area_fraction) -> float:
    """phi = 1 - eps from exactly one of ``porosity`` eps or ``area_fraction`` phi."""
    if (porosity is None) == (area_fraction is None):
        raise ParameterError("porosity/area_fraction", (porosity, area_fraction),
                             "exactly one given (phi = 1 - eps)")
    if porosity is not None:
        return 1.0 - in_range("porosity", porosity, 0.1, 0.5)
    return in_range("area_fraction", area_fraction, 0.5, 0.9)


def _walls(width, y_gap, y_top, lid_y, drive, servo, rim, side, rough, skirt=0.0) -> tuple:
    """The eight walls in the index order of :class:`JenikeGeometry` (module docstring): the
    ring walls and rims with the wall law ``side``, the bottom and the lid with ``rough``
    (:func:`micro.scenes.wall_laws.wall_law`; None: the particles' law). ``skirt`` [m] extends
    the upper ring's right wall below the split plane and the lower ring's left wall above it
    (a floating ring's: they close the split on both sides while the ring is lifted by up to
    ``skirt``)."""
    below = -2.0 * y_gap
    v = (drive, 0.0)
    return (Wall((0.0, 1.0), 0.0, contact=rough),
            segment((1.0, 0.0), (0.0, below), (0.0, y_gap + skirt), contact=side),
            segment((-1.0, 0.0), (width, below), (width, y_gap), contact=side),
            segment((1.0, 0.0), (0.0, y_gap), (0.0, y_top), velocity=v, contact=side),
            segment((-1.0, 0.0), (width, y_gap - skirt), (width, y_top), velocity=v,
                    contact=side),
            segment((0.0, -1.0), (0.0, lid_y), (width, lid_y), velocity=v, servo=servo,
                    contact=rough),
            segment((0.0, 1.0), (width, y_gap), (width + rim, y_gap), contact=side),
            segment((0.0, -1.0), (-rim, y_gap), (0.0, y_gap), velocity=v, contact=side))


def jenike_cell(n_particles: int, *, model: ContactModel, sigma: float,
                porosity: float | None = None, area_fraction: float | None = None,
                seed: int = 0, inertial: float = 1e-3, kappa_s: float | None = 1e3,
                effects: Effects = Effects(), sizes: SizeDistribution = SizeDistribution(),
                density: float = TIO2_DENSITY, height_ratio: float = ASTM_HEIGHT_RATIO,
                shear_zone_diameters: float = 10.0, relaxation_contacts: float = 2.0,
                lid_speed: float = 1e-2, max_overlap: float = 1e-2,
                lid_integral_gain: float | None = None,
                side_wall_friction: float | None = 0.0, lid_friction: float | None = None,
                floating_ring: bool = False, split_fraction: float = 0.5,
                name: str = "jenike") -> "JenikeCell":
    """A 2D Jenike cell of ``n_particles`` discs under the lid stress ``sigma`` [Pa].

    ``model`` holds the physical contact parameters; with ``kappa_s`` (default 1e3) it is scaled
    by :func:`micro.scenes.scaling.scale_for_shear` to the stiffness number
    kappa_s = k1 / (sigma L_z); ``kappa_s=None`` takes it as given. The drive velocity
    v = gamma_dot h_s follows from the inertial number ``inertial`` (module docstring); the scene
    is built with the drive on (:meth:`JenikeCell.consolidate` stops it). The lid's servo has
    relaxation time ``relaxation_contacts`` t_c and approach speed ``lid_speed`` d / t_c, and
    the integral gain ``lid_integral_gain`` (:class:`micro.dem.scene.Servo`: None, the default,
    the critically damped alpha / 4; 0 proportional only). The integral term removes the
    proportional servo's steady lag behind a dilating packing: kc = 8e8 law, 200 discs,
    I = 2e-3, smooth ring walls, seeds 2-5, mean lid stress over u = 1-3 d of readings -0.3 to
    +0.4 % off the 3 kPa preshear and -1.1 to +6.1 % off 300 Pa after it (time means over every
    step, seeds 2 and 3: +0.05 to +0.08 % and +0.7 to +1.1 %), against +25 to +40 % and
    853-1,329 Pa proportional only. The largest overlaps of those runs (on the driving ring
    wall) do not depend on the servo: 0.023-0.127 d with it, 0.045-0.120 d without. Its
    anti-windup lets a wound-up term unwind while the speed limit holds the lid
    (:func:`micro.dem.d2.kernels.integrates`). Consolidation overshoots a little: +3.6 % at
    most from a fill below jamming (:mod:`micro.scenes.jenike_preparation`, 250 discs); from a
    jammed fill (``porosity`` <= 0.18) the first contact's overlaps drive a transient to about
    2.8 sigma (200 Hooke discs), which a plastic law would store (that fill is preloaded
    anyway, see the AuditWarning below).
    The default 2 t_c is faster than the engine's 10 t_c: the servo's force lag behind a
    dilatancy rate v_dil is dF / F* = k_wall tau v_dil / F*, which grows like sqrt(kappa_s) I;
    measured on 200 discs (kappa_s = 1e3, mu = 0.5, sigma = 3 kPa) the mean lid stress over
    u = 2-6 d was +8 % (I = 1e-3) and +39 % (I = 3e-3) off sigma with 10 t_c, and within 3 %
    with 1.5-3 t_c (stable; the mean over 1 d of travel scatters by up to +-16 %).
    Walls have their own law (:func:`micro.scenes.wall_laws.wall_law`, scaled with the
    particles' law): the ring side walls and the rims are smooth by default
    (``side_wall_friction=0``: the particles' normal law without adhesion and friction, as the
    polished rings of ASTM D6128; mu_w > 0 gives a wall friction angle atan mu_w; None the
    particles' law, which sticks a cohesive packing to the rings), the bottom and the lid are
    rough (``lid_friction=None``: the particles' law, friction and adhesion included; a number
    gives the non-adhesive wall law of that friction coefficient).
    ``floating_ring``: the upper ring (its side walls and its rim) floats as in ASTM D6128
    instead of being fixed vertically: one massless body (:class:`micro.dem.scene.FloatingWalls`)
    that the powder lifts against zero load, with the lid servo's relaxation time and speed
    limit; it rises and holds (``FloatingWalls(sinks=False)``), by at most RING_LIFT_LIMIT
    largest diameters; its right wall reaches that far below the split plane and the lower
    ring's left wall that far above it (skirts). These keep the finite walls (no end caps) from
    catching discs: without them a ring lifted 0.7-1.1 d by a frictional dilating packing
    opened the split at both ends and discs left the cell through the gaps; in 3 of 12 runs of
    three incomplete versions (neither rule, rise-only without skirts, the right skirt only)
    one was later caught on the wrong side of a wall end and driven to 84-97 m/s. While the
    packing dilates the ring carries no net vertical force; at the ceiling, or on a compacting
    packing, it carries what holds it (readings ``ring_force`` and ``ring_lift``). At u = 0
    each skirt lies on the other ring's wall, so a disc touching both there feels that wall
    twice (consolidation only; the skirts part with the drive).
    ``porosity`` eps or ``area_fraction`` phi = 1 - eps (exactly one) sets the packing area;
    the random packing (:func:`micro.dem.packing.random_packing`) is moved into the cell and
    its overlaps relaxed to below ``max_overlap`` d. The split plane lies at ``split_fraction``
    of the filled height H (0.5: the rings equally filled; a loose fill that the lid will
    compact to phi_c is split at 0.5 phi / phi_c, so that the split lies at mid-height of the
    consolidated packing). Returns the :class:`JenikeCell` (scene and geometry).
    """
    if not isinstance(model, ContactModel):
        raise ParameterError("model", model, "a ContactModel")
    sigma = positive("sigma", sigma)
    if not isinstance(n_particles, (int, np.integer)) or isinstance(n_particles, bool):
        raise ParameterError("n_particles", n_particles, "an int")
    phi = _area_fraction(porosity, area_fraction)
    in_range("inertial", inertial, 0.0, 1.0, low_open=True)
    ratio = in_range("height_ratio", height_ratio, 0.1, 2.0)
    split = in_range("split_fraction", split_fraction, 0.2, 0.8)
    d = sizes.mean
    # m H >= MIN_RING_DIAMETERS d (m = min(split, 1 - split), the lower ring's or the upper
    # ring's share of the fill) with H^2 = ratio A and A = n pi <d^2> / (4 phi)
    mean_d2 = d**2 + (sizes.spread**2 / 3.0 if sizes.kind == "uniform" else sizes.spread**2)
    share = min(split, 1.0 - split)
    n_min = math.ceil((MIN_RING_DIAMETERS * d / share)**2 / ratio * 4.0 * phi
                      / (math.pi * mean_d2))
    if n_particles < n_min:
        raise ParameterError("n_particles", n_particles,
                             f">= {n_min} (each ring at least {MIN_RING_DIAMETERS:g} diameters "
                             f"high at area fraction {phi:g}, height ratio {ratio:g})")
    positive("shear_zone_diameters", shear_zone_diameters)
    positive("lid_speed", lid_speed)
    packing, periodic = random_packing(int(n_particles), phi, sizes=sizes, aspect=1.0 / ratio,
                                       seed=seed, max_overlap=max_overlap, density=density)
    width, height = (float(v) for v in periodic.length)
    position = np.array(packing.position)
    d = packing.mean_diameter
    worst = fit_into_cell(position, packing.radius, width, height, max_overlap * d)
    if worst > max_overlap * d:
        warnings.warn(f"the fill left overlaps up to {worst / d:.3g} d (max_overlap = "
                      f"{max_overlap:g} d): a plastic law stores them as a preload, so the "
                      f"packing behaves as consolidated above sigma; fill below jamming and "
                      f"consolidate (micro.scenes.jenike_preparation)", AuditWarning,
                      stacklevel=2)
    particles = Particles(position, packing.radius, density=packing.density,
                          thickness=packing.thickness)
    if kappa_s is None:
        scaled = model
        rate = shear_rate_for(inertial, d, packing.density, sigma)
    else:
        scaled, record = scale_for_shear(model, sigma=sigma, diameter=d,
                                         density=packing.density,
                                         thickness=packing.thickness, kappa_s=kappa_s,
                                         inertial=inertial)
        rate = record.shear_rate
    zone = min(shear_zone_diameters * d, height)
    drive = rate * zone
    physical = stiffness_number(model.normal.k1, sigma, packing.thickness)
    scaling = Scaling(
        stiffness_factor=1.0 if kappa_s is None else kappa_s / physical,
        kappa_s_physical=physical,
        kappa_s=stiffness_number(scaled.normal.k1, sigma, packing.thickness),
        inertial_number=inertial_number(rate, d, packing.density, sigma), shear_rate=rate,
        shear_band_height=zone, lab_velocity=drive,
        steps_per_unit_strain=steps_per_unit_strain(
            stiffness_number(scaled.normal.k1, sigma, packing.thickness), inertial))
    y_gap = split * height
    y_top = y_gap + 2.0 * height
    lid_y = float(np.max(position[:, 1] + packing.radius))     # the lid rests on the top disc
    # the servo's approach speed lid_speed d / t_c (the scene's t_c, as in State)
    t_c = contact_time(particles, kernel_contact_model(scaled, effects), effects.rotation)
    servo = Servo(sigma, relaxation_contacts=relaxation_contacts, max_speed=lid_speed * d / t_c,
                  integral_gain=lid_integral_gain)
    lift_limit = RING_LIFT_LIMIT * 2.0 * float(packing.radius.max())
    walls = _walls(width, y_gap, y_top, lid_y, drive, servo, rim=width,
                   skirt=lift_limit if floating_ring else 0.0,
                   side=wall_law(scaled, side_wall_friction, "side_wall_friction"),
                   rough=wall_law(scaled, lid_friction, "lid_friction"))
    if not isinstance(floating_ring, bool):
        raise ParameterError("floating_ring", floating_ring, "True or False")
    ring = JenikeGeometry.upper_walls + (JenikeGeometry.upper_rim,)    # the wall indices
    floating = ((FloatingWalls(ring, axis=(0.0, 1.0), load=0.0,
                               relaxation_contacts=relaxation_contacts,
                               max_speed=lid_speed * d / t_c, sinks=False,
                               ceiling=lift_limit),)
                if floating_ring else ())
    scene = Scene(particles, scaled, Box((-width, -height), (3.0 * width, y_top),
                                         (False, False)),
                  effects=effects, walls=walls, name=name, floating=floating)
    geometry = JenikeGeometry(width=width, lower_height=y_gap, upper_height=height - y_gap,
                              y_gap=y_gap, y_top=y_top, thickness=packing.thickness,
                              diameter=d, drive_velocity=drive, shear_zone_height=zone,
                              scaling=scaling)
    return JenikeCell(scene, geometry)


def set_drive(engine, geometry: JenikeGeometry, velocity: float) -> None:
    """Set the x velocity [m/s] of the upper ring (side walls, lid, upper rim) in a running
    engine; 0 holds the ring still (consolidation), ``geometry.drive_velocity`` shears. The
    lid keeps its servo-controlled normal (y) velocity."""
    v = finite("velocity", velocity)
    for k in geometry.upper_ring:
        engine.state.wall_velocity[k, 0] = v


def jenike_measurements(engine, geometry: JenikeGeometry) -> JenikeReading:
    """The cell's reading after the last step (instantaneous wall forces, module docstring).

    F_s = -sum_{k in upper ring} F_x,k [N], tau = F_s / (W L_z) [Pa];
    F_N = -F_lid . n_lid [N] (compression positive), sigma_lid = F_N / (W L_z) [Pa];
    lid height = -offset_lid [m] (normal (0, -1)); u = x of the upper-left wall [m]; the ring's
    y force sum_{k in side walls, rim} F_y,k [N] and lift (the floating group's travel) [m]."""
    s = engine.state
    force = s.wall_force
    shear = -float(sum(force[k, 0] for k in geometry.upper_ring))
    lower = float(sum(force[k, 0] for k in geometry.lower_ring))
    lid = geometry.lid
    normal = -float(force[lid] @ s.wall_normal[lid])
    ring = geometry.upper_walls + (geometry.upper_rim,)
    return JenikeReading(shear_force=shear, tau=shear / geometry.area, normal_force=normal,
                         sigma_lid=normal / geometry.area,
                         lid_height=-float(s.wall_offset[lid]),
                         shear_displacement=float(s.wall_offset[geometry.upper_walls[0]]),
                         lower_shear_force=lower,
                         ring_force=float(sum(force[k, 1] for k in ring)),
                         ring_lift=float(s.wall_group_travel[geometry.upper_walls[0]]))


def drive(engine, geometry: JenikeGeometry, displacement: float, chunk: int,
          observe: bool = False):
    """Drive the upper ring at ``geometry.drive_velocity`` [m/s] until it has travelled a
    further ``displacement`` [m] (u - u_start >= displacement), advancing ``chunk`` steps at a
    time (with ``observe`` the last step of each chunk is observed: the engine's contact
    records then hold it; observing does not change the trajectory). A generator: yields the
    :class:`JenikeReading` after each chunk, the last one the first at or past the target; at
    each yield the engine's state is that of the reading, so the caller may read more of it
    (e.g. the wall forces) before the next chunk."""
    set_drive(engine, geometry, geometry.drive_velocity)
    start = jenike_measurements(engine, geometry).shear_displacement
    while True:
        engine.advance(chunk, observe=observe)
        reading = jenike_measurements(engine, geometry)
        yield reading
        if reading.shear_displacement - start >= displacement:
            return


def _drive(engine, geometry: JenikeGeometry, displacement: float, chunk: int):
    """:func:`drive` to the end; returns (readings, steps)."""
    rows, steps = [], []
    for reading in drive(engine, geometry, displacement, chunk):
        rows.append(reading)
        steps.append(engine.state.step)
    return rows, steps


@dataclass(frozen=True)
class JenikeCell:
    """A built Jenike cell: the scene and its :class:`JenikeGeometry` (dimensions, drive, wall
    indices, scaling record).

    The cell protocol (:class:`micro.scenes.cell.Cell`), with the record of :meth:`shear`:
    strain = u / h_s (ring displacement u from its start position over the shear-zone height
    h_s), tau = F_s / (W L_z), sigma = the lid stress F_N / (W L_z) [Pa], height = the lid
    height [m]; extras: the other fields of :class:`JenikeReading` and the step."""

    scene: Scene
    geometry: JenikeGeometry

    @property
    def scaling(self) -> Scaling:
        return self.geometry.scaling

    @property
    def sigma(self) -> float:
        """The lid stress [Pa] the cell was built for (its lid servo's target)."""
        return self.scene.walls[self.geometry.lid].servo.stress

    @property
    def diameter(self) -> float:
        """Mean disc diameter d [m]."""
        return self.geometry.diameter

    @property
    def shear_zone_height(self) -> float:
        """h_s [m]: the height over which a ring displacement u counts as the strain u / h_s."""
        return self.geometry.shear_zone_height

    def engine(self, state_arrays: dict | None = None, *, threads: int = 1) -> Engine:
        """A fresh engine of the cell (drive on), or one continuing ``state_arrays`` (its wall
        velocities, i.e. the drive, included) under its scene."""
        if state_arrays is None:
            return Engine(self.scene, threads=threads)
        return Engine(self.scene, threads=threads,
                      state=State.from_arrays(self.scene, state_arrays))

    def reading(self, engine) -> JenikeReading:
        """:func:`jenike_measurements` of ``engine``."""
        return jenike_measurements(engine, self.geometry)

    def with_normal_stress(self, engine: Engine, sigma: float) -> Engine:
        """A new engine that continues ``engine``'s state (same clock, dt, drive and history)
        with the lid's servo aiming at ``sigma`` [Pa]: the target force F* = sigma W L_z lives in
        the state's servo table, rebuilt from the scene, so a scene with the new Servo continues
        the state (at the same stress it continues bit-identically)."""
        positive("sigma", sigma)
        scene = engine.scene
        lid = scene.walls[self.geometry.lid]
        walls = list(scene.walls)
        walls[self.geometry.lid] = dataclasses.replace(
            lid, servo=dataclasses.replace(lid.servo, stress=sigma))
        return engine.continue_with(scene.replace(walls=tuple(walls)))

    def consolidate(self, engine: Engine, steps: int) -> Engine:
        """Hold the upper ring still (drive 0) for ``steps`` steps while the lid servo brings
        the packing to its target; the drive is left off (:meth:`shear` and :meth:`travel`
        switch it on). Returns ``engine``, advanced in place (:meth:`reading` reads it)."""
        set_drive(engine, self.geometry, 0.0)
        engine.advance(int(positive("steps", steps)), observe=False)
        return engine

    def unload(self, engine: Engine, *, fraction: float = 0.05, max_travel: float = 1.0,
               speed: float = 1.0, samples_per_diameter: int = 20) -> tuple[Engine, float]:
        """Unload the shear force before the lid stress is reduced (ASTM D6128): drive the
        upper ring back at ``speed`` v (0 < speed <= 1), reading tau after every
        d / ``samples_per_diameter`` of reverse travel, until tau <= ``fraction`` of its value
        at the start (at most ``max_travel`` mean diameters); the ring is left at rest.
        Returns (``engine``, advanced in place, the reverse strain = reverse travel / h_s)."""
        in_range("speed", speed, 0.0, 1.0, low_open=True)
        g = self.geometry
        start = self.reading(engine)
        chunk = max(1, int(g.diameter / (speed * g.drive_velocity * engine.scene.dt)
                           / int(positive("samples_per_diameter", samples_per_diameter))))
        set_drive(engine, g, -speed * g.drive_velocity)
        reading = start
        while start.shear_displacement - reading.shear_displacement < max_travel * g.diameter:
            engine.advance(chunk, observe=False)
            reading = self.reading(engine)
            if reading.tau <= fraction * start.tau:
                break
        set_drive(engine, g, 0.0)
        return engine, (start.shear_displacement - reading.shear_displacement) / g.shear_zone_height

    def shear(self, engine: Engine, strain: float, samples: int) -> ShearRecord:
        """Drive the ring a further u = ``strain`` h_s, read in chunks of max(1, int(u /
        (v dt) / samples)) steps (about ``samples`` readings)."""
        g = self.geometry
        displacement = positive("strain", strain) * g.shear_zone_height
        samples = int(positive("samples", samples))
        chunk = max(1, int(displacement / (g.drive_velocity * engine.scene.dt) / samples))
        rows, steps = _drive(engine, g, displacement, chunk)
        column = {name: np.array([getattr(r, name) for r in rows])
                  for name in JenikeReading.__dataclass_fields__}
        return ShearRecord(strain=column["shear_displacement"] / g.shear_zone_height,
                           tau=column.pop("tau"), sigma=column.pop("sigma_lid"),
                           height=column.pop("lid_height"),
                           extras={**column, "step": np.array(steps)})

    def travel(self, engine: Engine, displacement: float, *,
               samples_per_diameter: int = 50) -> dict:
        """Drive the upper ring at ``geometry.drive_velocity`` until it has travelled a further
        ``displacement`` [m]; read the cell ``samples_per_diameter`` times per mean diameter of
        travel. Returns arrays [SI] keyed like :class:`JenikeReading` plus "step"."""
        g = self.geometry
        positive("displacement", displacement)
        chunk = max(1, int(g.diameter / (g.drive_velocity * engine.scene.dt)
                           / int(positive("samples_per_diameter", samples_per_diameter))))
        rows, steps = _drive(engine, g, displacement, chunk)
        out = {name: np.array([getattr(r, name) for r in rows])
               for name in JenikeReading.__dataclass_fields__}
        out["step"] = np.array(steps)
        return out
