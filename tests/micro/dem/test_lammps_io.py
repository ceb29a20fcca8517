"""LAMMPS data files in and out: a shipped data file written by hand from the read_data format
(units micro, a tilted box, one atom outside it, velocities), its round trip, the Lees-Edwards
offset it carries, the dump writer, and the initial pressure against LAMMPS."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from micro.contact import ContactModel, LudingParameters
from micro.dem.engine import Engine
from micro.dem.lammps import read_lammps_data, write_lammps_data, write_lammps_dump
from micro.dem.scene import Effects, LeesEdwards, Scene
from micro.validation import ParameterError

DATA = Path(__file__).parent / "data" / "eight_discs.data"
UM = 1e-6
#: LAMMPS (29 Sep 2021 - Update 2, Debian), docs/interop.md: `compute pressure NULL virial` of
#: eight_discs.data with gran/hooke kn = 1e5 (units micro: 100 N/m), in micro pressure units
LAMMPS_PRESSURE = 515.90842747300258
LAMMPS_STRESS = (550.31968973988944, 481.49716520611582, 159.1510870556607)   # xx, yy, xy


def hooke_scene(data, **options):
    """A linear spring of 100 N/m: Luding's law with every effect off (no plasticity, so
    k1 delta on every contact; no adhesion, damping, friction, rotation) - LAMMPS'
    gran/hooke with kn = 100 N/m and no damping, the kernel variant of
    tests/micro/dem/test_conservation.py."""
    model = ContactModel(LudingParameters(k1=100.0, k2=100.0, kc=0.0))
    return Scene(data.particles, model, data.box, effects=Effects.all_off(),
                 lees_edwards=LeesEdwards(0.0, offset=data.offset), **options)


def test_the_shipped_data_file_reads_into_si():
    data = read_lammps_data(DATA, units="micro")
    p = data.particles
    assert p.count == 8 and list(data.ids) == list(range(1, 9)) and set(data.types) == {1}
    np.testing.assert_allclose(p.radius[:3] / UM, [1.5, 1.25, 1.4], rtol=1e-15)
    assert data.offset == pytest.approx(1.5 * UM, rel=1e-15)
    # atom 7 at y = 13 um lies above the 12 um box: its image is at y = 1, x = 9 - 1.5
    np.testing.assert_allclose(p.position[6] / UM, [7.5, 1.0], rtol=1e-14)
    np.testing.assert_allclose(p.velocity[6], [0.5, -0.25], rtol=1e-15)      # um/us = m/s
    assert p.angular_velocity[6, 0] == pytest.approx(1e5, rel=1e-15)        # 0.1 / us
    assert p.thickness == pytest.approx(UM, rel=1e-15)           # one length unit of the file
    assert p.density == pytest.approx(4000.0, rel=1e-14)         # 4 pg/um^2 over 1 um
    assert data.box.length[0] == pytest.approx(12 * UM, rel=1e-15)


def test_the_initial_pressure_equals_that_of_lammps():
    """Pair stress of the static packing (zero velocities at its contacts; the moving atom 7
    has none), the Lees-Edwards offset taking the place of the tilt: agrees with LAMMPS to
    1e-12 (the target: 1e-6); the pressure unit of LAMMPS' units micro in 2D is 1e3 Pa with
    L_z = 1 um."""
    engine = Engine(hooke_scene(read_lammps_data(DATA, units="micro")))
    engine.advance(1, observe=True)
    sigma = engine.stress() / 1e3
    assert 0.5 * (sigma[0, 0] + sigma[1, 1]) == pytest.approx(LAMMPS_PRESSURE, rel=1e-12)
    # the same without a step: the forces and stress of the state itself (LAMMPS' setup)
    still = Engine(hooke_scene(read_lammps_data(DATA, units="micro")))
    still.setup_forces()
    np.testing.assert_allclose(still.stress(), engine.stress(), rtol=1e-12)
    assert still.state.step == 0 and np.any(still.state.force != 0.0)
    np.testing.assert_allclose([sigma[0, 0], sigma[1, 1], sigma[0, 1]], LAMMPS_STRESS,
                               rtol=1e-12)


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (apt-get install lammps) absent")
def test_lammps_itself_gives_the_stored_pressure(tmp_path):
    script = tmp_path / "in.pressure"
    script.write_text(f"""units micro
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
read_data {DATA}
pair_style gran/hooke 1.0e5 0.0 0.0 0.0 0.0 0
pair_coeff * *
compute p all pressure NULL virial
thermo_style custom step c_p
thermo_modify format float %.17g
run 0
""")
    out = subprocess.run(["lmp", "-in", str(script), "-log", "none"], capture_output=True,
                         text=True, cwd=tmp_path).stdout
    lines = out.splitlines()
    value = float(lines[lines.index(next(l for l in lines if l.split()[:2] == ["Step", "c_p"]))
                        + 1].split()[1])
    assert value == pytest.approx(LAMMPS_PRESSURE, rel=1e-12)


def test_a_state_goes_to_a_data_file_and_back(tmp_path):
    data = read_lammps_data(DATA, units="micro")
    engine = Engine(hooke_scene(data).replace(lees_edwards=LeesEdwards(1e3, offset=data.offset)))
    engine.advance(30)
    path = tmp_path / "state.data"
    write_lammps_data(path, engine.scene, engine.state, units="micro")
    back = read_lammps_data(path, units="micro", thickness=engine.scene.particles.thickness)
    s = engine.state
    np.testing.assert_allclose(back.particles.position, s.position, rtol=1e-15, atol=1e-21)
    np.testing.assert_allclose(back.particles.velocity, s.velocity, rtol=1e-15, atol=1e-21)
    np.testing.assert_allclose(back.particles.radius, s.radius, rtol=1e-15)
    assert back.particles.density == pytest.approx(engine.scene.particles.density, rel=1e-14)
    offset = s.box[6] if s.box[6] <= 0.5 * s.box[2] else s.box[6] - s.box[2]
    assert back.offset == pytest.approx(offset, rel=1e-14)
    si = tmp_path / "si.data"
    write_lammps_data(si, engine.scene, engine.state)              # SI file, same state
    np.testing.assert_allclose(read_lammps_data(si).particles.position, s.position, rtol=1e-15)


def test_the_lees_edwards_offset_starts_the_state_and_survives_json():
    data = read_lammps_data(DATA, units="micro")
    scene = hooke_scene(data)
    engine = Engine(scene)
    assert engine.state.box[6] == pytest.approx(1.5 * UM, rel=1e-15)
    assert Scene.from_json(scene.to_json()).lees_edwards.offset == scene.lees_edwards.offset
    shifted = Engine(scene.replace(lees_edwards=LeesEdwards(0.0, offset=-10.5 * UM)))
    assert shifted.state.box[6] == pytest.approx(1.5 * UM, rel=1e-9)   # wrapped into [0, L_x)


def test_the_dump_has_the_lammps_layout(tmp_path):
    engine = Engine(hooke_scene(read_lammps_data(DATA, units="micro")))
    path = tmp_path / "run.dump"
    write_lammps_dump(path, engine, units="micro", append=False)
    engine.advance(5)
    write_lammps_dump(path, engine, units="micro")
    lines = path.read_text().splitlines()
    assert lines.count("ITEM: TIMESTEP") == 2 and lines[1] == "0"
    assert lines[4].startswith("ITEM: BOX BOUNDS xy xz yz pp pp pp")
    header = lines.index("ITEM: ATOMS id type x y vx vy omegaz radius")
    rows = np.array([[float(v) for v in line.split()] for line in lines[header + 1:header + 9]])
    np.testing.assert_allclose(rows[:, 7], engine.scene.particles.radius / UM, rtol=1e-15)
    assert lines[lines.index("ITEM: TIMESTEP", 1) + 1] == "5"


def test_bad_data_files_name_the_file_or_option(tmp_path):
    text = DATA.read_text()
    with pytest.raises(ParameterError, match="units"):
        read_lammps_data(DATA, units="lj")
    with pytest.raises(ParameterError, match="density"):
        read_lammps_data(DATA, density="volume")
    with pytest.raises(ParameterError, match="path"):
        read_lammps_data(tmp_path / "missing.data")
    three_d = tmp_path / "z.data"
    three_d.write_text(text.replace("0.8 7.2 0.0 0 0 0", "0.8 7.2 0.3 0 0 0"))
    with pytest.raises(ParameterError, match="different z"):
        read_lammps_data(three_d)
    # several densities, and the sphere convention with several radii, read per particle
    # (tests/micro/dem/test_particle_groups.py); a density <= 0 names the line
    bad_rho = tmp_path / "rho.data"
    bad_rho.write_text(text.replace("1 1 3.0 4.0 2.0", "1 1 3.0 -4.0 2.0"))
    with pytest.raises(ParameterError, match="rho.data:13"):
        read_lammps_data(bad_rho)
    short = tmp_path / "short.data"
    short.write_text(text.replace("8 1 2.0 4.0 0.8 7.2 0.0 0 0 0\n", "8 1 2.0 4.0\n"))
    with pytest.raises(ParameterError, match="short.data:"):
        read_lammps_data(short)


def test_a_peer_time_step_is_allowed_with_a_warning_and_recorded(tmp_path):
    import json

    import h5py

    from micro.dem.scene import AuditWarning
    data = read_lammps_data(DATA, units="micro")
    with pytest.warns(AuditWarning, match="steps_per_contact = 44"):
        scene = hooke_scene(data, steps_per_contact=44)
    assert scene.dt == pytest.approx(scene.collision_time / 44, rel=1e-12)
    path = tmp_path / "run.h5"
    Engine(scene).run(10, path=path, sample_every=5)
    with h5py.File(path) as f:
        assert json.loads(f.attrs["provenance"])["steps_per_contact"] == 44
