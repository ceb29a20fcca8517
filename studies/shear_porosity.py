"""Study: Jenike-cell shear of packings at three porosities (the original study's Figure 4).

``python -m studies.shear_porosity [--quick] [--out DIR] [--particles N] [--travel T]
[--inertial I] [--presets NAME ...] [--seed S]`` (options, ranges and exit statuses: ``--help``
and ``docs/cli.md``)

Three packings, 2D porosity eps = 0.16, 0.18, 0.20, are consolidated in the 2D Jenike cell
(:mod:`micro.scenes.jenike`) under the lid stress sigma_N = 3 kPa and sheared at that lid stress
with the Table 1 laws named by ``--presets`` (default "cohesive_kc8e8" and "hooke", i.e.
Hooke + f0; ``--quick``: "cohesive_kc8e8" only), f0 = 5 nN, mu = 0.5. Stiffnesses are scaled
to kappa_s = k1 / (sigma L_z) = 1e3 and the drive set by the inertial number I (docs/physics.md
section 7; the scaling record and the dimensionless groups are written). Defaults: 600 discs (cell about
42 d wide, 14 d high), I = 1e-3, 4 d of travel; ``--quick``: 250 discs (27 d x 9 d),
I = 2e-3, 2 d. SI units; the disc thickness L_z is the mean diameter d.

Preparation (the rule of :mod:`micro.scenes.preparation`, moved into the walled cell). The cell
is filled at the area fraction 0.74, below jamming, with overlaps relaxed to below 1e-3 d, and
consolidated by the lid servo at sigma under a *temporary* law: friction coefficient mu_prep,
adhesion and plasticity off (elastic k1 loading, no contact history), lid approach speed
1e-3 d / t_c. mu_prep is searched on the grid :data:`MU_GRID` (small mu_prep gives dense, large
mu_prep loose packings) and refined once by linear interpolation between the grid neighbours
that bracket a target it misses by more than :data:`POROSITY_TOLERANCE`; the closest trial is
taken. Then the real law is switched on with a fresh contact history (delta_max = 0, so the
first step records the current overlap: every contact is virgin-loaded by its consolidation
force at 3 kPa) and the packing relaxed at sigma. The temporary law does not depend on the
preset (all three share k1 = 1e8 N/m and k_t = 2/7 k1), so every preset shears the same
consolidated packing. Why not fill at the target: a fill at eps <= 0.18 (area fraction >= 0.82)
is jammed in the walled cell and keeps overlaps of about 5e-3 d, which at kappa_s = 1e3 are
contact forces of 6-8 times the 3 kPa contact force sigma d L_z (median; 28 times at most); the
plastic law stores them in delta_max and its pull-off force (1 + kappa) f0 + kappa k1 delta_max
(kappa = 0.8 for kc = 8e8 N/m) grows with them, so such a packing is preconsolidated at about
20 kPa by its own fill. That was behind the earlier draft's tau of up to 22 kPa at 3.4 kPa.

Porosity: the target is the interior porosity eps_int = 1 - A_solid / A_window of the window
2 d inside the bottom, the lid and both side walls (discs counted by centre along x, their
exact area between the window's lines along y, :func:`homogenize.shear_band.porosity_profile`);
the disc layers at the walls are looser, so the whole-cell porosity
eps_cell = 1 - sum(pi r^2) / (W h) (W the cell width, h the lid height) is larger (by
0.014-0.018 at 600 discs, 0.02-0.03 at 250); both are reported. eps = 0.16 lies below the frictionless random
packing in the periodic cell (about 0.166); in the walled cell frictionless consolidation gives
eps_int = 0.163 (600 discs) and 0.153 (250), so the target is met within the tolerance or the
densest trial is reported.

Shear: the upper ring is driven at v = gamma_dot h_s (``geometry.drive_velocity``) for the
travel ``--travel``, about a tenth of the cell width (a Jenike cell shears by a few per cent of
its bore; a travel of a quarter of the width leaves the lower ring's corner under the upper
ring's rim without normal load, where cohesive discs open voids). Readings
(:func:`shear_record`): the cell's tau = F_s / (W L_z) and sigma_lid = F_N / (W L_z)
(:func:`micro.scenes.jenike.jenike_measurements`), the stresses on the split plane
tau_split = -sum F_x / (W L_z) and sigma_split = sum F_y / (W L_z) over the walls that touch
discs above it (upper side walls, lid, lower rim; F the force of the discs on a wall), the
bottom's normal stress and the volumetric strain from the lid height, eps_v = (h - h_0) / h_0
(dilation positive; W is constant, so this is the exact change of the cell volume).

Two features of the cell make tau / sigma_lid misleading, hence the split-plane stresses:

* the upper ring's side walls are kinematic in y (in ASTM D6128 the ring floats): the dilating
  packing slides up along the pushing wall, whose friction and adhesion (wall contacts use the
  cohesive law) drag it down, so the split plane carries more than the lid stress
  (kc = 8e8 N/m, 400 discs, over u = 0.5-2.5 d: lid 3.3 kPa, the pushing wall's vertical
  force 2.4-3.1 kPa x W L_z, bottom 7-8 kPa; 600 discs, last quarter of the travel:
  sigma_split 3.8-4.9 kPa against 3.1-3.2 kPa on the lid; Hooke + f0: 2.6-3.1 kPa, up to 14 %
  below the lid, where the lower rim carries part of the upper ring's discs).
  tau_split / sigma_split is the mobilised friction of the packing itself;
* F_s includes the upper rim, which drags the lower-ring discs under it (below the split
  plane); tau_split leaves it out.

The lid servo lags a dilating packing (the lag dF / F* = k_wall tau_servo v_dil / F* grows
with the dilation rate v_dil); the servo's relaxation time is 1 t_c (on 300 discs at
I = 1e-3, mean lid stress over 3 d of travel: +26 % with 2 t_c, +12 % with 1 t_c, the smallest
that :class:`micro.dem.scene.Servo` allows) and the mean sigma_lid over the shear is reported
against 3 kPa:
+6 to +12 % (kc = 8e8 N/m) and +1 to +8 % (Hooke) at I = 1e-3, +17 to +24 % at the quick
I = 2e-3.

Behaviour names (stated rules, applied to the mobilised friction tau_split / sigma_split, since
the normal stress on the plane is not constant; the curve is smoothed by a trailing mean over
0.5 d of travel; "end" is the last quarter of the travel):

* stress part: "peak then softening" if the smoothed maximum is >= (1 + PEAK_EXCESS) times the
  mean at the end and lies before the end window; else "hardening" if the end mean is >=
  (1 + HARDENING_EXCESS) times the mean over the second quarter; else "steady flow";
* volume part: "with dilatancy" if mean eps_v(end) > +VOLUME_THRESHOLD, "with compaction" if
  < -VOLUME_THRESHOLD, else "at constant volume".

The shear zone is located from the time-averaged x velocity profile over the last
``WINDOW_DIAMETERS`` of travel (at most half the travel; erf fit, :mod:`homogenize.shear_band`;
the full analysis is :mod:`studies.shear_band`) and drawn on the force network; it counts as
resolved ("band_resolved") if the fitted centre lies inside the cell and h_0.9 is below the
lid height (else the shear was spread over the whole cell in that window and the erf fit only
says so).

Findings (default run; numbers in the JSON and the README). The kc = 8e8 N/m law (granular Bond
number |f_pull| / (sigma d L_z) = 1.1) dilates at every porosity, by 8-14 % of the cell height
over 4 d, still dilating at the end; in the periodic simple-shear cell the same law dilates
from eps = 0.18 to 0.32 at shear strain 1 (200 discs, I = 2e-3, still rising), so its
critical-state porosity at 3 kPa lies near 0.3 or above and the dilation is the law's, not the
cell's. The dense packings (eps_int = 0.163, 0.176) peak and soften, the loose one (0.200) flows
steadily; the original's compaction of the loose packing is not reproduced with this law. The
Hooke law (Bo = 0.19) peaks, dilates by 2-5 % and then flows at nearly constant volume, at
tau_split / sigma_split = 0.29-0.42 (the kc = 8e8 N/m law: 0.72-0.91, cohesion included; its
linearised yield locus from the periodic cell, c = 0.95 kPa and phi_lin = 33 deg in
:mod:`studies.yield_locus`, gives 0.97 at 3 kPa). In cells of 250-600 discs
tau fluctuates by +-30 % over 0.5 d and one seed is one sample: re-chunking the last 2 d of a
run (bit-level changes) moved tau at the end by up to 5 %; the names are noise-limited.

Writes ``shear_porosity_tau.png`` (tau, mobilised friction, normal stresses),
``shear_porosity_volume.png``, ``shear_porosity_network.png`` (the sheared packings of the first
preset with their contact-force networks and shear zones), ``shear_porosity.h5`` (shear
records), ``shear_porosity.json`` (results, scaling, dimensionless groups, preparation trials)
and the sheared packings as VTK (``shear_porosity_<preset>_eps<target>_*.vtu``); the last
printed line is a JSON headline.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from dataclasses import dataclass

import h5py
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.patches import Circle

from homogenize.shear_band import ShearBand, fit_shear_band, porosity_profile, velocity_profile
from micro.cli import integer, real
from micro.cli import run as run_command
from micro.contact import table1_preset
from micro.contact.presets import TABLE1
from micro.dem.arrays import contact_arrays
from micro.dem.engine import Engine
from micro.dem.vtk import export
from micro.scenes.jenike import (JenikeCell, JenikeGeometry, jenike_cell, jenike_measurements,
                                 set_drive)
from micro.scenes.preparation import search_mu_prep
from micro.validation import ParameterError, in_range, positive
from studies.runner import headline, output_folder, parser, write_json

SIGMA = 3e3                       # Pa, the lid stress sigma_N
TARGETS = (0.16, 0.18, 0.20)      # 2D interior porosities of the original Figure 4
FILL_AREA_FRACTION = 0.74         # below jamming: no fill overlaps to remember
FILL_OVERLAP = 1e-3               # largest fill overlap [d]
LID_SPEED = 1e-3                  # lid approach speed [d / t_c]: impact overlaps << d / kappa_s
SERVO_CONTACTS = 1.0              # servo relaxation time [t_c] (the lag grows with it)
KAPPA_S = 1e3
MU_GRID = (0.0, 0.1, 0.3, 1.0)    # preparation friction coefficients searched
POROSITY_TOLERANCE = 0.005        # target met if |eps_int - target| <= this
WALL_MARGIN = 2.0                 # interior window: this many d from every wall
SETTLE_CHUNK = 10_000             # steps per consolidation chunk
SETTLE_MAX = 400_000              # steps at most per consolidation
SMOOTHING = 0.5                   # d of travel for the smoothed tau
PEAK_EXCESS = 0.15
HARDENING_EXCESS = 0.15
VOLUME_THRESHOLD = 0.01
WINDOW_DIAMETERS = 2.0            # travel over which the velocity profile is averaged [d]
WINDOW_SNAPSHOTS = 10
STRESS_PARTS = ("peak then softening", "steady flow", "hardening")
VOLUME_PARTS = ("with dilatancy", "at constant volume", "with compaction")
BEHAVIOURS = tuple(f"{s} {v}" for s in STRESS_PARTS for v in VOLUME_PARTS)
#: the fewest discs :func:`micro.scenes.jenike.jenike_cell` accepts at FILL_AREA_FRACTION (each
#: ring at least 3 mean diameters high)
MIN_PARTICLES = 91
MAX_INERTIAL = 1e-2               # the largest inertial number of the options (quasi-static)


# ---- cells and preparation ---------------------------------------------------------------
def build_cell(preset: str, particles: int, seed: int, inertial: float) -> JenikeCell:
    """The Jenike cell (:class:`micro.scenes.jenike.JenikeCell`) of ``preset`` filled at
    FILL_AREA_FRACTION."""
    return jenike_cell(particles, model=table1_preset(preset), sigma=SIGMA,
                       area_fraction=FILL_AREA_FRACTION, seed=seed, inertial=inertial,
                       kappa_s=KAPPA_S, relaxation_contacts=SERVO_CONTACTS,
                       lid_speed=LID_SPEED, max_overlap=FILL_OVERLAP,
                       name=f"jenike {preset}")


def consolidation_scene(scene, mu: float):
    """The temporary law: friction mu_s = mu_d = ``mu``, adhesion and plasticity off (the time
    step is re-derived for it)."""
    contact = scene.contact
    friction = dataclasses.replace(contact.friction, mu_s=mu, mu_d=mu)
    effects = dataclasses.replace(scene.effects, adhesion=False, plasticity=False)
    return scene.replace(contact=dataclasses.replace(contact, friction=friction),
                         effects=effects)


def with_fresh_history(arrays: dict, scene) -> Engine:
    """An engine of ``scene`` (the real law) continuing the state ``arrays`` of a temporary-law
    run, with delta_max = 0 for every pair and wall contact (virgin loading from here) and the
    time step of ``scene`` (:meth:`micro.dem.engine.Engine.from_arrays`, history "reset")."""
    return Engine.from_arrays(scene, arrays, history="reset")


def settle(engine, cell: JenikeCell, tolerance: float = 2e-4):
    """Consolidate ``engine`` (:meth:`JenikeCell.consolidate`: ring at rest; the engine may run
    a temporary law, :func:`consolidation_scene`) in chunks of SETTLE_CHUNK steps until the lid
    moved less than ``tolerance`` d over a chunk and sigma_lid is within 2 % of SIGMA, at most
    SETTLE_MAX steps. Returns the last reading."""
    d = cell.diameter
    reading = cell.reading(engine)
    for _ in range(SETTLE_MAX // SETTLE_CHUNK):
        before = reading.lid_height
        reading = cell.reading(cell.consolidate(engine, SETTLE_CHUNK))
        if (abs(reading.lid_height - before) < tolerance * d
                and abs(reading.sigma_lid / SIGMA - 1.0) < 0.02):
            break
    return reading


def interior_porosity(position, radius, geometry: JenikeGeometry, lid_height: float) -> float:
    """eps_int [-] of the window x in [m d, W - m d], y in [m d, h - m d] (m = WALL_MARGIN, h
    the lid height [m]) of the cell at rest (module docstring)."""
    m = WALL_MARGIN * geometry.diameter
    x_lo, x_hi = m, geometry.width - m
    y_lo, y_hi = m, lid_height - m
    if not (x_hi > x_lo and y_hi > y_lo):
        raise ParameterError("lid_height", lid_height,
                             f"> {2 * m:g} m (the window lies {WALL_MARGIN:g} d inside the walls)")
    inside = (position[:, 0] >= x_lo) & (position[:, 0] < x_hi)
    _, eps = porosity_profile(position[inside], radius[inside], np.array([y_lo, y_hi]),
                              cross_section=x_hi - x_lo)
    return float(eps[0])


def cell_porosity(radius, geometry: JenikeGeometry, lid_height) -> np.ndarray:
    """eps_cell = 1 - sum(pi r^2) / (W h) [-] for the lid height(s) h [m]."""
    return 1.0 - float(np.sum(np.pi * radius**2)) / (geometry.width * np.asarray(lid_height))


@dataclass(frozen=True)
class Trial:
    """One temporary-law consolidation: mu_prep, eps_int and eps_cell reached, steps used."""

    mu_prep: float
    interior_porosity: float
    cell_porosity: float
    steps: int


def prepare(particles: int, seed: int, inertial: float, targets=TARGETS):
    """Temporary-law consolidations on the mu_prep grid (plus one interpolated trial per target
    that the grid brackets but misses by more than POROSITY_TOLERANCE; the search is
    :func:`micro.scenes.preparation.search_mu_prep`). Returns (trials, chosen)
    with chosen[target] = (Trial, state arrays) of the closest trial."""
    cell = build_cell("hooke", particles, seed, inertial)
    scene, geometry = cell.scene, cell.geometry
    runs = {}

    def trial_at(mu):
        engine = Engine(consolidation_scene(scene, float(mu)))
        reading = settle(engine, cell)
        s = engine.state
        trial = Trial(float(mu), interior_porosity(s.position, s.radius, geometry,
                                                   reading.lid_height),
                      float(cell_porosity(s.radius, geometry, reading.lid_height)), s.step)
        runs[trial.mu_prep] = (trial, s.arrays())
        return trial

    search_mu_prep(lambda mu: trial_at(mu).interior_porosity, MU_GRID, targets,
                   POROSITY_TOLERANCE)
    chosen = {target: min(runs.values(), key=lambda entry: abs(entry[0].interior_porosity
                                                               - target))
              for target in targets}
    return sorted((t for t, _ in runs.values()), key=lambda t: t.mu_prep), chosen


def real_law_engine(preset: str, arrays: dict, particles: int, seed: int, inertial: float):
    """The prepared state under the real law of ``preset`` (fresh history), relaxed at SIGMA.
    Returns (engine, geometry, reading)."""
    cell = build_cell(preset, particles, seed, inertial)
    engine = with_fresh_history(arrays, cell.scene)
    return engine, cell.geometry, settle(engine, cell)


# ---- shearing and the time-averaged particle motion -------------------------------------------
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


def shear_record(engine, geometry: JenikeGeometry, travel: float,
                 samples_per_diameter: int = 50) -> dict:
    """Drive the upper ring for a further ``travel`` [m] (as :func:`micro.scenes.jenike.shear`)
    and read the cell ``samples_per_diameter`` times per d of travel. Arrays [SI]:
    shear_displacement u, tau = F_s / (W L_z), sigma_lid, lid_height, the split-plane stresses
    tau_split = -sum F_x / (W L_z) and sigma_split = sum F_y / (W L_z) [Pa] over the walls
    that touch discs above the split plane (upper side walls, lid and the lower rim; F the
    force of the discs on a wall): in quasi-static balance the force that the discs below the
    plane exert on those above it (the upper rim pushes on lower-ring discs and is left out; the
    area is W L_z, as for tau), sigma_bottom = -F_y,bottom / (W L_z), step and time."""
    positive("travel", travel)
    set_drive(engine, geometry, geometry.drive_velocity)
    chunk = max(1, int(geometry.diameter / (geometry.drive_velocity * engine.scene.dt)
                       / samples_per_diameter))
    above = list(geometry.upper_walls + (geometry.lid, geometry.lower_rim))
    area = geometry.area
    start = jenike_measurements(engine, geometry).shear_displacement
    rows = []
    while True:
        engine.advance(chunk, observe=False)
        reading = jenike_measurements(engine, geometry)
        force = engine.state.wall_force
        rows.append((reading.shear_displacement, reading.tau, reading.sigma_lid,
                     reading.lid_height, -force[above, 0].sum() / area,
                     force[above, 1].sum() / area, -force[geometry.bottom, 1] / area,
                     engine.state.step, engine.state.time))
        if reading.shear_displacement - start >= travel:
            break
    names = ("shear_displacement", "tau", "sigma_lid", "lid_height", "tau_split",
             "sigma_split", "sigma_bottom", "step", "time")
    return {name: np.array(column) for name, column in zip(names, zip(*rows))}


def shear_with_window(engine, geometry: JenikeGeometry, travel: float, window: float,
                      snapshots: int = WINDOW_SNAPSHOTS):
    """Shear by ``travel`` [m]; the last ``window`` [m] of it in ``snapshots`` pieces whose
    particle motion is averaged (:class:`MotionWindow`). Returns (record, window) with the
    record of :func:`shear_record` over the whole travel."""
    positive("travel", travel)
    in_range("window", window, 0.0, travel, low_open=True)
    records = []
    if travel > window:
        records.append(shear_record(engine, geometry, travel - window))
    s = engine.state
    first = np.array(s.position)
    angle = np.array(s.angle[:, 0])
    start_time = s.time
    start = jenike_measurements(engine, geometry).shear_displacement
    frames, lids = [first], [jenike_measurements(engine, geometry).lid_height]
    for k in range(1, int(snapshots) + 1):
        # each piece ends at its cumulative target, so the overshoot of a reading's chunk
        # (at most 1 / 50 d) does not add up over the pieces
        remaining = start + k * window / snapshots \
            - jenike_measurements(engine, geometry).shear_displacement
        if remaining > 0.0:
            records.append(shear_record(engine, geometry, remaining))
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


def velocity_bins(geometry: JenikeGeometry, motion: MotionWindow, width: float = 0.5):
    """Slab edges [m] of ``width`` d from the bottom to the lowest lid height of the window."""
    d = geometry.diameter
    count = max(5, int(motion.lid_heights.min() / (width * d)))
    return np.linspace(0.0, float(motion.lid_heights.min()), count + 1)


def fit_band(geometry: JenikeGeometry, motion: MotionWindow, width: float = 0.5):
    """Erf fit (:func:`homogenize.shear_band.fit_shear_band`) of the slab-mean x velocity of
    the window against height; empty slabs dropped. Returns (centres, mean velocity, counts,
    band)."""
    centres, mean, counts = velocity_profile(motion.positions, motion.velocities,
                                             velocity_bins(geometry, motion, width))
    keep = counts > 0
    band = fit_shear_band(centres[keep], mean[keep])
    return centres, mean, counts, band


def escaped(engine, geometry: JenikeGeometry) -> int:
    """Discs whose centre lies outside both rings [-] (containment check)."""
    s = engine.state
    reading = jenike_measurements(engine, geometry)
    u = reading.shear_displacement
    x, y = s.position.T
    slack = 1e-9 * geometry.width
    lower = (y <= geometry.y_gap) & (x >= -slack) & (x <= geometry.width + slack)
    upper = ((y >= geometry.y_gap) & (x >= u - slack) & (x <= geometry.width + u + slack)
             & (y <= reading.lid_height + slack))
    return int(np.sum(~(lower | upper)))


# ---- behaviour ----------------------------------------------------------------------------
def smoothed(u, values, span):
    """Trailing mean of ``values`` over ``span`` of ``u`` (same units as u)."""
    first = np.searchsorted(u, u - span, side="left")
    cumulative = np.concatenate([[0.0], np.cumsum(values)])
    index = np.arange(u.size)
    return (cumulative[index + 1] - cumulative[first]) / (index + 1 - first)


def behaviour(u, tau, strain, diameter: float) -> dict:
    """Name the behaviour of one shear record by the rules of the module docstring.

    ``u`` shear displacement since the start of shear [m], ``tau`` the shear curve (here the
    mobilised friction tau_split / sigma_split [-]; any unit), ``strain`` eps_v [-]. Returns
    the name and the measures it was decided on (peak of the smoothed curve and its
    displacement, mean at the end and over the second quarter, eps_v at the end, smallest and
    largest eps_v)."""
    u = np.asarray(u, dtype=float)
    tau = np.asarray(tau, dtype=float)
    travel = u[-1]
    smooth = smoothed(u, tau, SMOOTHING * diameter)
    end = u >= 0.75 * travel
    second = (u >= 0.25 * travel) & (u < 0.5 * travel)
    top = int(np.argmax(smooth))
    at_end = float(np.mean(tau[end]))
    at_second = float(np.mean(tau[second]))
    if smooth[top] >= (1.0 + PEAK_EXCESS) * at_end and u[top] < 0.75 * travel:
        stress = STRESS_PARTS[0]
    elif at_end >= (1.0 + HARDENING_EXCESS) * at_second:
        stress = STRESS_PARTS[2]
    else:
        stress = STRESS_PARTS[1]
    strain_end = float(np.mean(strain[end]))
    volume = (VOLUME_PARTS[0] if strain_end > VOLUME_THRESHOLD else
              VOLUME_PARTS[2] if strain_end < -VOLUME_THRESHOLD else VOLUME_PARTS[1])
    return {"name": f"{stress} {volume}", "peak": float(smooth[top]),
            "peak_displacement": float(u[top]), "end": at_end, "second_quarter": at_second,
            "peak_over_end": float(smooth[top] / at_end), "volumetric_strain_end": strain_end,
            "volumetric_strain_min": float(strain.min()),
            "volumetric_strain_max": float(strain.max())}


# ---- one run ------------------------------------------------------------------------------
def _end_mean(u, values):
    return float(np.mean(np.asarray(values)[u >= 0.75 * u[-1]]))


def run(preset: str, target: float, trial: Trial, arrays: dict, *, particles: int, seed: int,
        inertial: float, travel: float) -> dict:
    """Relax the prepared packing under ``preset``'s law and shear it by ``travel`` d.
    Returns the results (means over the last quarter of the travel: "_end") and, under keys
    starting with "_", the record, engine, geometry and fitted band."""
    start = time.perf_counter()
    engine, geometry, reading = real_law_engine(preset, arrays, particles, seed, inertial)
    d = geometry.diameter
    s = engine.state
    h0 = reading.lid_height
    engine.advance(1, observe=True)
    consolidated = {"interior_porosity": interior_porosity(s.position, s.radius, geometry, h0),
                    "cell_porosity": float(cell_porosity(s.radius, geometry, h0)),
                    "lid_height": h0, "sigma_lid": reading.sigma_lid,
                    "coordination": engine.coordination(), "gap_over_height": geometry.y_gap / h0}
    record, motion = shear_with_window(engine, geometry, travel * d,
                                       min(WINDOW_DIAMETERS, 0.5 * travel) * d)
    u = record["shear_displacement"] - reading.shear_displacement
    strain = (record["lid_height"] - h0) / h0
    record.update(displacement=u, volumetric_strain=strain,
                  cell_porosity=cell_porosity(s.radius, geometry, record["lid_height"]),
                  friction_split=record["tau_split"] / record["sigma_split"])
    centres, velocity, counts, band = fit_band(geometry, motion)
    engine.advance(1, observe=True)
    named = behaviour(u, record["friction_split"], strain, d)
    end = {key: _end_mean(u, record[key]) for key in
           ("tau", "sigma_lid", "tau_split", "sigma_split", "sigma_bottom", "friction_split",
            "cell_porosity")}
    end["tau_over_sigma_lid"] = _end_mean(u, record["tau"] / record["sigma_lid"])
    return {
        "preset": preset, "target_porosity": target, "mu_prep": trial.mu_prep,
        "target_met": abs(consolidated["interior_porosity"] - target) <= POROSITY_TOLERANCE,
        "consolidated": consolidated, "behaviour": named["name"], "measures": named,
        "end": end, "tau_peak": float(np.max(smoothed(u, record["tau"], SMOOTHING * d))),
        "sigma_lid_mean": float(record["sigma_lid"].mean()),
        "sigma_lid_mean_over_target": float(record["sigma_lid"].mean() / SIGMA),
        "band_centre": band.centre, "band_centre_stderr": band.centre_stderr,
        "band_height": band.height(0.9), "y_gap": geometry.y_gap,
        "band_resolved": bool(0.0 < band.centre < motion.lid_heights.min()
                              and band.height(0.9) < motion.lid_heights.min()),
        "escaped": escaped(engine, geometry), "travel": float(u[-1]), "diameter": d,
        "width": geometry.width, "steps": int(s.step), "seconds": time.perf_counter() - start,
        "scaling": geometry.scaling.to_dict(),
        "dimensionless_groups": {k: v for k, v in engine.scene.audit(
            stress=SIGMA, shear_rate=geometry.scaling.shear_rate, warn=False).items()
            if k != "warnings"},
        "_record": record, "_engine": engine, "_geometry": geometry, "_band": band,
        "_profile": {"centres": centres, "velocity": velocity, "counts": counts}}


# ---- figures ------------------------------------------------------------------------------
def _style(result, presets):
    return f"C{TARGETS.index(result['target_porosity'])}", \
        ("-", "--", ":")[presets.index(result["preset"])]


def _label(result):
    c = result["consolidated"]
    return (f"{result['preset']}, eps_int = {c['interior_porosity']:.3f} "
            f"(target {result['target_porosity']:.2f}): {result['behaviour']}")


def plot_stress(results, presets, path):
    """tau (the cell's reading), the mobilised friction on the split plane and the normal
    stresses (lid, split plane) against u / d; curves smoothed over SMOOTHING d."""
    figure, axes = plt.subplots(1, 3, figsize=(16, 4.8), constrained_layout=True)
    for r in results:
        colour, line = _style(r, presets)
        rec, d = r["_record"], r["diameter"]
        u = rec["displacement"]

        def mean(key):
            return smoothed(u, rec[key], SMOOTHING * d)
        axes[0].plot(u / d, rec["tau"] / 1e3, color=colour, lw=0.3, alpha=0.35, ls=line)
        axes[0].plot(u / d, mean("tau") / 1e3, color=colour, lw=1.6, ls=line, label=_label(r))
        axes[1].plot(u / d, mean("friction_split"), color=colour, lw=1.6, ls=line)
        axes[2].plot(u / d, mean("sigma_lid") / 1e3, color=colour, lw=1.0, ls=line)
        axes[2].plot(u / d, mean("sigma_split") / 1e3, color=colour, lw=2.2, ls=line)
    axes[2].axhline(SIGMA / 1e3, color="k", lw=0.8)
    axes[0].set_ylabel("shear stress tau = F_s / (W L_z) [kPa]")
    axes[0].set_title(f"Jenike cell, lid at sigma_N = {SIGMA / 1e3:g} kPa (thin: raw; thick: "
                      f"mean over {SMOOTHING:g} d)", fontsize=9)
    axes[0].legend(fontsize=6.5, loc="lower right")
    axes[1].set_ylabel("tau_split / sigma_split [-]")
    axes[1].set_title("mobilised friction on the split plane (named behaviour)", fontsize=9)
    axes[2].set_ylabel("normal stress [kPa]")
    axes[2].set_title("thin: lid sigma_lid; thick: split plane sigma_split; black: 3 kPa",
                      fontsize=9)
    for axis in axes:
        axis.set_xlabel("shear displacement u / d")
    figure.savefig(path, dpi=120)
    plt.close(figure)


def plot_volume(results, presets, path):
    figure, axis = plt.subplots(figsize=(7.5, 4.6), constrained_layout=True)
    for r in results:
        colour, line = _style(r, presets)
        rec = r["_record"]
        axis.plot(rec["displacement"] / r["diameter"], 100 * rec["volumetric_strain"],
                  color=colour, ls=line, lw=1.4, label=_label(r))
    axis.axhline(0.0, color="k", lw=0.6)
    axis.set_xlabel("shear displacement u / d")
    axis.set_ylabel("volumetric strain (h - h_0) / h_0 [%] (dilation > 0)")
    axis.set_title("Volumetric strain from the lid height", fontsize=9)
    axis.legend(fontsize=6.5)
    figure.savefig(path, dpi=130)
    plt.close(figure)


def draw_packing(axis, engine, geometry: JenikeGeometry, band: ShearBand | None = None,
                 title: str = ""):
    """Discs, contact normal forces as lines (width ~ |f_n|, black compressive, red tensile),
    the ring outlines and, if given, the shear zone y_c +- h_sz / 2 (h_sz = h_0.9 of the erf
    fit, clipped to the cell). Call after an observed step."""
    arrays = contact_arrays(engine)
    x, r = arrays["positions"], arrays["radii"]
    um = 1e6
    axis.add_collection(PatchCollection([Circle(p * um, q * um) for p, q in zip(x, r)],
                                        facecolor="0.88", edgecolor="0.6", lw=0.2))
    branch = arrays["branch"]
    if branch.shape[0]:
        unit = branch / np.linalg.norm(branch, axis=1, keepdims=True)
        normal = np.einsum("ij,ij->i", arrays["forces"], unit)
        i = arrays["contacts"][:, 0]
        lines = np.stack([x[i], x[i] - branch], axis=1) * um
        axis.add_collection(LineCollection(
            lines, linewidths=0.2 + 2.8 * np.abs(normal) / np.abs(normal).max(),
            colors=np.where(normal >= 0, "k", "tab:red")))
    reading = jenike_measurements(engine, geometry)
    u, h, w, g = reading.shear_displacement, reading.lid_height, geometry.width, geometry.y_gap
    axis.plot(np.array([0, 0, w, w]) * um, np.array([g, 0, 0, g]) * um, color="tab:blue", lw=1.5)
    axis.plot(np.array([u, u, w + u, w + u]) * um, np.array([g, h, h, g]) * um,
              color="tab:green", lw=1.5)
    if band is not None:
        half = 0.5 * band.height(0.9)
        low, high = max(band.centre - half, 0.0), min(band.centre + half, h)
        axis.fill_between([0.0, (w + u) * um], low * um, high * um, color="tab:orange",
                          alpha=0.2, lw=0)
        axis.plot([0.0, (w + u) * um], [band.centre * um] * 2, color="tab:orange", lw=1.0,
                  ls="--")
    axis.plot([0.0, (w + u) * um], [g * um] * 2, color="tab:blue", lw=0.6, ls=":")
    axis.set_aspect("equal")
    axis.set_xlim(-0.03 * w * um, (1.03 * w + u) * um)
    axis.set_ylim(-0.05 * h * um, 1.05 * h * um)
    axis.set_xlabel("x [um]")
    axis.set_ylabel("y [um]")
    axis.set_title(title, fontsize=8)


def plot_network(results, path):
    figure, axes = plt.subplots(len(results), 1, figsize=(9, 3.4 * len(results)),
                                constrained_layout=True, squeeze=False)
    for axis, r in zip(axes[:, 0], results):
        band, d = r["_band"], r["diameter"]
        draw_packing(axis, r["_engine"], r["_geometry"], band,
                     f"{r['preset']}, eps_int = {r['consolidated']['interior_porosity']:.3f}, "
                     f"after u = {r['travel'] / d:.1f} d. Shear zone (orange, erf fit of the "
                     f"velocity profile): y_c = {band.centre / d:.1f} d, h_0.9 = "
                     f"{band.height(0.9) / d:.1f} d"
                     f"{'' if r['band_resolved'] else ' (not resolved: spread over the cell)'}"
                     f"; ring gap (dotted) at {r['y_gap'] / d:.1f} d")
    figure.savefig(path, dpi=110)
    plt.close(figure)


# ---- outputs ------------------------------------------------------------------------------
def write_records(results, path):
    with h5py.File(path, "w") as handle:
        handle.attrs["sigma_N"] = SIGMA
        handle.attrs["units"] = ("SI: m, Pa, s, m/s; volumetric_strain, porosity, friction: [-]; "
                                 "velocity_profile: time-averaged slab means over the window")
        for r in results:
            group = handle.create_group(f"{r['preset']}/eps_{r['target_porosity']:.2f}")
            for key, values in r["_record"].items():
                group[key] = values
            for key, values in r["_profile"].items():
                group[f"velocity_profile/{key}"] = values
            for key in ("mu_prep", "behaviour", "sigma_lid_mean", "band_centre",
                        "band_height", "y_gap", "diameter", "width"):
                group.attrs[key] = r[key]
            for key, value in r["consolidated"].items():
                group.attrs[f"consolidated_{key}"] = value
            group.attrs["scene"] = r["_engine"].scene.to_json()


def markdown(results) -> str:
    lines = ["| preset | target eps | eps_int (eps_cell) reached | mu_prep | sigma_lid [Pa] "
             "| sigma_split [Pa] | tau peak / end [Pa] | tau/sigma_lid | tau/sigma split "
             "| eps_v end [%] | behaviour | y_c - y_gap, h_0.9 [d] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        c, e = r["consolidated"], r["end"]
        lines.append(
            f"| {r['preset']} | {r['target_porosity']:.2f} | {c['interior_porosity']:.3f} "
            f"({c['cell_porosity']:.3f}) | {r['mu_prep']:.3g} | {r['sigma_lid_mean']:.0f} "
            f"| {e['sigma_split']:.0f} | {r['tau_peak']:.0f} / {e['tau']:.0f} "
            f"| {e['tau_over_sigma_lid']:.2f} | {e['friction_split']:.2f} "
            f"| {100 * r['measures']['volumetric_strain_end']:+.1f} | {r['behaviour']} "
            f"| {(r['band_centre'] - r['y_gap']) / r['diameter']:+.1f}, "
            f"{r['band_height'] / r['diameter']:.1f}{'' if r['band_resolved'] else ' (spread)'} |")
    return "\n".join(lines)


def add_cell_options(arguments, *, particles: str, travel: str) -> None:
    """The options of the Jenike-cell studies (this one and :mod:`studies.shear_band`):
    ``--particles``, ``--travel``, ``--inertial`` and ``--seed``; ``particles`` and ``travel``
    say their defaults (e.g. ``"600; quick 250"``)."""
    arguments.add_argument("--particles", type=integer(MIN_PARTICLES, 20000), default=None,
                           help=f"discs in the cell, >= {MIN_PARTICLES} (each ring at least 3 d "
                                f"high) (default: {particles})")
    arguments.add_argument("--travel", type=real(0, 100, low_open=True, unit="d"), default=None,
                           help="shear displacement of the ring in mean diameters d [-] "
                                f"(default: {travel})")
    arguments.add_argument("--inertial", type=real(0, MAX_INERTIAL, low_open=True),
                           default=None,
                           help="inertial number I [-] of the shear, quasi-static "
                                f"(<= {MAX_INERTIAL:g}) (default: 1e-3; quick 2e-3)")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="packing seed")


def _presets(names):
    for name in names:
        if name not in TABLE1:
            raise ParameterError("--presets", name, f"one of {sorted(TABLE1)}")
    if len(set(names)) != len(names) or not 1 <= len(names) <= 3:
        raise ParameterError("--presets", names, "one to three different Table 1 names")
    return tuple(names)


def main(argv=None):
    arguments = parser("python -m studies.shear_porosity", __doc__.splitlines()[0],
                       "results/shear_porosity")
    add_cell_options(arguments, particles="600; quick 250", travel="4; quick 2")
    arguments.add_argument("--presets", nargs="+", choices=sorted(TABLE1), default=None,
                           metavar="PRESET",
                           help="one to three different Table 1 laws, of "
                                f"{', '.join(sorted(TABLE1))} (default: cohesive_kc8e8 hooke; "
                                "quick cohesive_kc8e8)")
    options = arguments.parse_args(argv)
    if options.presets is not None and (len(set(options.presets)) != len(options.presets)
                                        or len(options.presets) > 3):
        arguments.error(f"argument --presets: {' '.join(options.presets)} is not allowed: "
                        "must be one to three different Table 1 names")
    quick = options.quick
    particles = options.particles if options.particles is not None else (250 if quick else 600)
    travel = options.travel if options.travel is not None else (2.0 if quick else 4.0)
    inertial = options.inertial if options.inertial is not None else (2e-3 if quick else 1e-3)
    presets = _presets(options.presets or (["cohesive_kc8e8"] if quick
                                           else ["cohesive_kc8e8", "hooke"]))
    start = time.perf_counter()
    trials, chosen = prepare(particles, options.seed, inertial)
    prepare_seconds = time.perf_counter() - start
    results = []
    for preset in presets:
        for target in TARGETS:
            trial, arrays = chosen[target]
            r = run(preset, target, trial, arrays, particles=particles, seed=options.seed,
                    inertial=inertial, travel=travel)
            results.append(r)
            print(f"{preset} eps {target:.2f}: eps_int {r['consolidated']['interior_porosity']:.3f}"
                  f", sigma_lid {r['sigma_lid_mean']:.0f} Pa, sigma_split "
                  f"{r['end']['sigma_split']:.0f} Pa, tau end {r['end']['tau']:.0f} Pa, eps_v end "
                  f"{100 * r['measures']['volumetric_strain_end']:+.1f} %: {r['behaviour']} "
                  f"({r['seconds']:.0f} s)", flush=True)
    out = output_folder(options.out)   # only now: nothing is written if a run fails
    plot_stress(results, presets, out / "shear_porosity_tau.png")
    plot_volume(results, presets, out / "shear_porosity_volume.png")
    plot_network([r for r in results if r["preset"] == presets[0]],
                 out / "shear_porosity_network.png")
    write_records(results, out / "shear_porosity.h5")
    vtk = {}
    for r in results:
        stem = f"shear_porosity_{r['preset']}_eps{r['target_porosity']:.2f}"
        vtk[stem] = export(r["_engine"], out, stem=stem)
    table = markdown(results)
    elapsed = time.perf_counter() - start
    rows = [{k: v for k, v in r.items() if not k.startswith("_")} for r in results]
    write_json(out / "shear_porosity.json", {
        "rows": rows, "markdown": table, "particles": particles, "travel_diameters": travel,
        "inertial_number": inertial, "sigma_N": SIGMA, "kappa_s": KAPPA_S,
        "presets": list(presets), "quick": quick, "seed": options.seed,
        "preparation": {"fill_area_fraction": FILL_AREA_FRACTION, "mu_grid": list(MU_GRID),
                        "tolerance": POROSITY_TOLERANCE, "wall_margin_diameters": WALL_MARGIN,
                        "trials": [dataclasses.asdict(t) for t in trials],
                        "seconds": prepare_seconds},
        "rules": {"curve": "tau_split / sigma_split", "smoothing_diameters": SMOOTHING,
                  "peak_excess": PEAK_EXCESS, "hardening_excess": HARDENING_EXCESS,
                  "volume_threshold": VOLUME_THRESHOLD, "behaviours": list(BEHAVIOURS)},
        "vtk": vtk, "thickness_convention": "L_z = mean diameter", "wall_seconds": elapsed,
        "cpu_seconds": time.process_time()})
    print(table)
    print(f"wall time {elapsed:.1f} s (preparation {prepare_seconds:.1f} s; CPU "
          f"{time.process_time():.1f} s); wrote {out}/"
          "shear_porosity_tau.png, _volume.png, _network.png, .h5, .json, .vtu")
    headline({f"{r['preset']}@{r['target_porosity']:.2f}": {
        "porosity": r["consolidated"]["interior_porosity"], "tau_end": r["end"]["tau"],
        "friction_split_end": r["end"]["friction_split"],
        "volumetric_strain_end": r["measures"]["volumetric_strain_end"],
        "behaviour": r["behaviour"]} for r in results})
    return rows


if __name__ == "__main__":
    sys.exit(run_command(main, "python -m studies.shear_porosity"))
