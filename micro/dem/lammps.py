"""LAMMPS and LIGGGHTS files: read and write a data file of discs, write a dump
(docs/interop.md).

Data file (LAMMPS ``read_data`` format, ``atom_style sphere``; LIGGGHTS' ``atom_style
granular`` has the same Atoms columns): a header with ``N atoms``, ``xlo xhi``, ``ylo yhi``,
``zlo zhi`` and optionally ``xy xz yz`` (the triclinic tilt), then the sections

* ``Atoms``: ``atom-ID atom-type diameter density x y z [ix iy iz]``,
* ``Velocities`` (optional): ``atom-ID vx vy vz wx wy wz``.

2D discs: every z must be the same (the plane of the discs); z velocities and the spins about x
and y are ignored. The tilt xy of a 2D box is the shift of the image row above the box, i.e. the
Lees-Edwards offset (:class:`micro.dem.scene.LeesEdwards` ``offset``); ``xz``, ``yz`` must be 0.
Positions outside the box are mapped into it as images (a crossing of the y boundary shifts x
by the tilt, and the velocity by nothing: a file has no shear rate; the engine's
:meth:`State.wrap <micro.dem.state.State.wrap>` does the same with the image velocity). Image
flags are read and ignored (they count periodic crossings for unwrapped trajectories).

Masses (the ``density`` convention; LAMMPS ``read_data`` takes the density column as mass per
volume, m = 4/3 pi r^3 rho, also in 2D; after ``set type N density/disc rho`` a 2D disc has
m = pi r^2 rho, rho per area):

* ``"disc"`` (default, what LAMMPS 2D granular inputs use, and what :func:`write_lammps_data`
  writes): the column is mass per area; a disc of thickness L_z has density rho / L_z.
* ``"sphere"``: the column is mass per volume (read_data's default): m = 4/3 pi r^3 rho; a disc
  of thickness L_z gets the same mass with the density 4 r rho / (3 L_z) (one per disc when the
  radii differ).

The disc densities become one density (a float) when they are all equal (to 1e-12), else one
per particle (:class:`~micro.dem.scene.Particles` with a density array; masses rho_i pi r_i^2
L_z). ``thickness`` L_z [m] defaults to one length unit of the file (LAMMPS' 2D stresses are
per unit thickness, so with L_z = 1 unit the stresses of both codes compare directly).
:func:`write_lammps_data` writes one density column value per atom.

Units (``units``, LAMMPS ``units`` styles): ``si``; ``cgs`` (cm, g, s); ``micro`` (um,
picogram, us). Every value is converted to SI on reading and from SI on writing.

Dump (``write_lammps_dump``): LAMMPS text dump ``ITEM: ATOMS id type x y vx vy omegaz radius``
with the box bounds (triclinic ``xy xz yz`` bounds when the Lees-Edwards offset is not 0), one
frame per call (appended), readable by OVITO and LAMMPS' ``read_dump``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from micro.dem.scene import Box, Particles, Scene
from micro.validation import ParameterError

#: LAMMPS unit styles: SI value of one (length, mass, time) unit
UNITS = {"si": (1.0, 1.0, 1.0), "cgs": (1e-2, 1e-3, 1.0), "micro": (1e-6, 1e-15, 1e-6)}
#: what the density column of a data file means (module docstring)
DENSITY_CONVENTIONS = ("disc", "sphere")


@dataclass(frozen=True, eq=False)
class LammpsData:
    """A data file read into SI: the particles (positions, radii, velocities, spins, density,
    thickness), the periodic box, the Lees-Edwards offset (the tilt xy) [m], and the atom ids
    and types in the order of the particles (sorted by id). The particles carry no types (a
    scene needs one contact law per type): ``dataclasses.replace(data.particles,
    types=data.types - 1)`` with ``Scene(..., type_contacts=...)`` gives each its law."""

    particles: Particles
    box: Box
    offset: float
    ids: np.ndarray
    types: np.ndarray


def _units(units):
    if units not in UNITS:
        raise ParameterError("units", units, "one of " + ", ".join(sorted(UNITS)))
    return UNITS[units]


def _bad(path, line_number, text, expected):
    return ParameterError(f"{path}:{line_number}", text.strip(), expected)


HEADER = {"atoms": re.compile(r"^\s*(\d+)\s+atoms\s*$"),
          "x": re.compile(r"^\s*(\S+)\s+(\S+)\s+xlo\s+xhi\s*$"),
          "y": re.compile(r"^\s*(\S+)\s+(\S+)\s+ylo\s+yhi\s*$"),
          "z": re.compile(r"^\s*(\S+)\s+(\S+)\s+zlo\s+zhi\s*$"),
          "tilt": re.compile(r"^\s*(\S+)\s+(\S+)\s+(\S+)\s+xy\s+xz\s+yz\s*$")}


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _sections(path: Path):
    """Header values and the data lines of each section (a line whose first word is not a
    number names a section: "Atoms", "Velocities", "Masses", "Pair Coeffs", ...), with line
    numbers."""
    lines = path.read_text().splitlines()
    header, sections, current = {}, {}, None
    for number, raw in enumerate(lines[1:], start=2):        # line 1 is a comment
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        fields = text.split()
        if not _is_number(fields[0]):
            current = text
            sections[current] = []
            continue
        if current is None:
            for key, pattern in HEADER.items():
                match = pattern.match(text)
                if match:
                    header[key] = (match.groups(), number, raw)
                    break
            continue
        sections[current].append((number, raw, fields))
    return header, sections


def read_lammps_data(path, *, units: str = "si", density: str = "disc",
                     thickness: float | None = None) -> LammpsData:
    """Read a LAMMPS / LIGGGHTS data file of discs into SI (module docstring)."""
    path = Path(path)
    length, mass, time = _units(units)
    if density not in DENSITY_CONVENTIONS:
        raise ParameterError("density", density, " or ".join(DENSITY_CONVENTIONS))
    if not path.is_file():
        raise ParameterError("path", str(path), "an existing LAMMPS data file")
    header, sections = _sections(path)
    for key, what in (("atoms", "an 'N atoms' line"), ("x", "an 'xlo xhi' line"),
                      ("y", "a 'ylo yhi' line")):
        if key not in header:
            raise ParameterError(str(path), "a data file without " + what,
                                 "a LAMMPS data file header (read_data format)")
    count = int(header["atoms"][0][0])
    if "Atoms" not in sections:
        raise ParameterError(str(path), "a data file without an Atoms section",
                             "an Atoms section (atom_style sphere: id type diameter density x y z)")
    rows = sections["Atoms"]
    if len(rows) != count:
        raise ParameterError(str(path), f"{len(rows)} Atoms lines",
                             f"{count} (the header's atom count)")
    values = []
    for number, raw, fields in rows:
        if len(fields) not in (7, 10):
            raise _bad(path, number, raw, "id type diameter density x y z [ix iy iz] "
                                          "(atom_style sphere / granular)")
        try:
            values.append([float(v) for v in fields[:7]])
        except ValueError:
            raise _bad(path, number, raw, "numbers") from None
    table = np.array(values)
    order = np.argsort(table[:, 0], kind="stable")
    table = table[order]
    ids, types = table[:, 0].astype(np.int64), table[:, 1].astype(np.int64)
    if np.unique(ids).size != ids.size:
        raise ParameterError(str(path), "repeated atom ids", "one Atoms line per atom id")
    radius = 0.5 * table[:, 2] * length
    if np.any(radius <= 0):
        number, raw, _ = rows[int(order[np.flatnonzero(radius <= 0)[0]])]
        raise _bad(path, number, raw, "a diameter > 0 (point particles are not discs)")
    z = table[:, 6]
    if np.ptp(z) > 1e-12 * max(1.0, float(np.abs(z).max())):
        raise ParameterError(str(path), "atoms at different z",
                             "2D discs in one plane (every z equal; no 3D engine room yet)")
    rho = table[:, 3] * mass / length**3
    if np.any(rho <= 0):
        number, raw, _ = rows[int(order[np.flatnonzero(rho <= 0)[0]])]
        raise _bad(path, number, raw, "a density > 0")
    lz = length if thickness is None else float(thickness)
    if not lz > 0:
        raise ParameterError("thickness", thickness, "> 0 [m]")
    if density == "disc":
        per_disc = rho * length / lz                      # mass per area / L_z
    else:
        per_disc = 4.0 * radius * rho / (3.0 * lz)        # the sphere's mass m = 4/3 pi r^3 rho
    if np.ptp(per_disc) <= 1e-12 * float(per_disc.max()):
        # one density (as the file's first atom gives it, the same arithmetic as one value)
        disc_density = (float(rho[0]) * length / lz if density == "disc"
                        else 4.0 * float(radius[0]) * float(rho[0]) / (3.0 * lz))
    else:
        disc_density = per_disc
    (xlo, xhi), (ylo, yhi) = ([float(v) * length for v in header[k][0]] for k in ("x", "y"))
    tilt = 0.0
    if "tilt" in header:
        xy, xz, yz = (float(v) for v in header["tilt"][0])
        if xz != 0.0 or yz != 0.0:
            raise _bad(path, header["tilt"][1], header["tilt"][2], "xz = yz = 0 for 2D discs")
        tilt = xy * length
    position = table[:, 4:6] * length
    velocity = np.zeros_like(position)
    omega = np.zeros(position.shape[0])
    if "Velocities" in sections:
        index = {int(i): k for k, i in enumerate(ids)}
        for number, raw, fields in sections["Velocities"]:
            if len(fields) != 7:
                raise _bad(path, number, raw, "id vx vy vz wx wy wz (atom_style sphere)")
            try:
                k = index[int(float(fields[0]))]
                numbers = [float(v) for v in fields[1:]]
            except (KeyError, ValueError):
                raise _bad(path, number, raw, "the id of an atom and numbers") from None
            velocity[k] = np.array(numbers[:2]) * length / time
            omega[k] = numbers[5] / time
    height = yhi - ylo
    k = np.floor((position[:, 1] - ylo) / height)
    position[:, 1] -= k * height
    position[:, 0] -= k * tilt
    position[:, 0] = xlo + np.mod(position[:, 0] - xlo, xhi - xlo)
    particles = Particles(position, radius, density=disc_density, thickness=lz,
                          velocity=velocity, angular_velocity=omega)
    box = Box((xlo, ylo), (xhi, yhi), (True, True))
    return LammpsData(particles, box, float(tilt), ids, types)


def _state_arrays(scene: Scene, state):
    """Positions, velocities, spins, box [lo_x, lo_y, L_x, L_y] and offset of ``state`` (or of
    the scene's particles at time 0)."""
    if state is None:
        p = scene.particles
        le = scene.lees_edwards
        box = np.concatenate([scene.box.lower, scene.box.length])
        offset = 0.0 if le is None else float(np.mod(le.offset, box[2]))
        return p.position, p.velocity, p.angular_velocity[:, 0], box, offset
    omega = state.omega[:, 0] if state.omega is not None else np.zeros(state.count)
    return state.position, state.velocity, omega, np.array(state.box[:4]), float(state.box[6])


def _tilt(offset, lx):
    """The offset as LAMMPS' tilt, wrapped to [-L_x/2, L_x/2]."""
    return offset - lx if offset > 0.5 * lx else offset


def write_lammps_data(path, scene: Scene, state=None, *, units: str = "si",
                      title: str = "cohesive-powder-toolkit discs") -> None:
    """Write the discs of ``scene`` (or of ``state``, a :class:`~micro.dem.state.State` of
    it: current positions, velocities, spins, box height and Lees-Edwards offset) as a LAMMPS
    data file, density column = mass per area rho_i L_z of each disc (the ``disc``
    convention: in LAMMPS use ``set type 1 density/disc <that value>`` after ``read_data``
    for one density; with several, ``set atom <id> density/disc``), atom type t + 1 for the
    particle type t (``Particles.types``; 1 without types), ids 1..n. Particle groups and the
    contact laws do not travel (a data file has no section for them)."""
    length, mass, time = _units(units)
    if not all(scene.box.periodic):
        raise ParameterError("scene", scene, "a doubly periodic scene (walls have no data-file "
                                             "form)")
    p = scene.particles
    position, velocity, omega, box, offset = _state_arrays(scene, state)
    area_density = np.broadcast_to(np.asarray(p.density) * p.thickness / (mass / length**2),
                                   (p.count,))
    lo, size = box[:2] / length, box[2:] / length
    tilt = _tilt(offset, box[2]) / length
    half = 0.5 * p.thickness / length
    types = np.zeros(p.count, dtype=np.int64) if p.types is None else p.types
    lines = [title, "", f"{p.count} atoms", f"{p.type_count} atom types", "",
             f"{lo[0]:.17g} {lo[0] + size[0]:.17g} xlo xhi",
             f"{lo[1]:.17g} {lo[1] + size[1]:.17g} ylo yhi",
             f"{-half:.17g} {half:.17g} zlo zhi",
             f"{tilt:.17g} 0 0 xy xz yz", "", "Atoms # sphere", ""]
    for k in range(p.count):
        lines.append(f"{k + 1} {types[k] + 1} {2 * p.radius[k] / length:.17g} "
                     f"{float(area_density[k]):.17g} "
                     f"{position[k, 0] / length:.17g} {position[k, 1] / length:.17g} 0")
    lines += ["", "Velocities", ""]
    for k in range(p.count):
        lines.append(f"{k + 1} {velocity[k, 0] * time / length:.17g} "
                     f"{velocity[k, 1] * time / length:.17g} 0 0 0 {omega[k] * time:.17g}")
    Path(path).write_text("\n".join(lines) + "\n")


def write_lammps_dump(path, engine, *, units: str = "si", append: bool = True) -> None:
    """Append one frame of ``engine`` (timestep = its step) to a LAMMPS text dump: ``id type x
    y vx vy omegaz radius`` (module docstring)."""
    length, _, time = _units(units)
    s = engine.state
    position, velocity, omega, box, offset = _state_arrays(engine.scene, s)
    lo, size = box[:2] / length, box[2:] / length
    tilt = _tilt(offset, box[2]) / length
    lines = ["ITEM: TIMESTEP", str(s.step), "ITEM: NUMBER OF ATOMS", str(s.count)]
    periodic = " ".join("pp" if p else "ff" for p in engine.scene.box.periodic) + " pp"
    half = 0.5 * engine.scene.particles.thickness / length
    if tilt != 0.0:
        lines += [f"ITEM: BOX BOUNDS xy xz yz {periodic}",
                  f"{lo[0] + min(0.0, tilt):.17g} {lo[0] + size[0] + max(0.0, tilt):.17g} "
                  f"{tilt:.17g}",
                  f"{lo[1]:.17g} {lo[1] + size[1]:.17g} 0", f"{-half:.17g} {half:.17g} 0"]
    else:
        lines += [f"ITEM: BOX BOUNDS {periodic}", f"{lo[0]:.17g} {lo[0] + size[0]:.17g}",
                  f"{lo[1]:.17g} {lo[1] + size[1]:.17g}", f"{-half:.17g} {half:.17g}"]
    lines.append("ITEM: ATOMS id type x y vx vy omegaz radius")
    types = engine.scene.particles.types
    for k in range(s.count):
        kind = 1 if types is None else int(types[k]) + 1
        lines.append(f"{k + 1} {kind} {position[k, 0] / length:.17g} "
                     f"{position[k, 1] / length:.17g} "
                     f"{velocity[k, 0] * time / length:.17g} "
                     f"{velocity[k, 1] * time / length:.17g} {omega[k] * time:.17g} "
                     f"{s.radius[k] / length:.17g}")
    with open(path, "a" if append else "w") as f:
        f.write("\n".join(lines) + "\n")
