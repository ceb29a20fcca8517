"""This engine set to LAMMPS' conventions against LAMMPS itself, step by step (micro.peer_physics).

From one sheared state (64 discs, linear spring-dashpot, Coulomb friction with tangential
history, rotation, Lees-Edwards shear) LAMMPS ``gran/hooke/history`` and this engine with
``Conventions.lammps`` do the same arithmetic: their pressure and shear stress agree to round-off
growth over the first steps, while the toolkit's own conventions differ from the first step.
Needs LAMMPS (``lmp`` on the PATH); skipped without it.
"""

import shutil

import numpy as np
import pytest

from micro.bench import PRESETS
from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.packing import random_packing
from micro.dem.scene import LeesEdwards, Particles, Scene
from micro.peer_physics import engine_series, fresh, lammps_series, with_lammps_conventions

pytestmark = pytest.mark.skipif(shutil.which("lmp") is None,
                                reason="LAMMPS (apt-get install lammps) absent")
STEPS = 10


def _start():
    packing, box = random_packing(64, 0.86, seed=4, max_overlap=0.02)
    rng = np.random.default_rng(4)
    particles = Particles(packing.position, packing.radius, packing.density, packing.thickness,
                          velocity=rng.normal(0.0, 1e-3, (64, 2)),
                          angular_velocity=rng.normal(0.0, 3e2, 64))
    model = ContactModel(LudingParameters(k1=100.0, k2=100.0, kc=0.0, restitution=0.5),
                         FrictionParameters(mu_s=0.5, k_t=100.0 * 2 / 7, restitution=0.5))
    scene = Scene(particles, model, box, effects=PRESETS["lammps"],
                  lees_edwards=LeesEdwards(2e2))
    return scene, Engine(scene).state.arrays()


def _pressure(series):
    return 0.5 * (np.asarray(series["sxx"]) + np.asarray(series["syy"]))


def test_lammps_conventions_reproduce_lammps_step_by_step():
    scene, arrays = _start()
    reference = lammps_series(fresh(scene, arrays), STEPS, 0, 1)
    ours = engine_series(with_lammps_conventions(fresh(scene, arrays)), STEPS, 0, 1)
    own = engine_series(fresh(scene, arrays), STEPS, 0, 1)
    assert len(reference["sxx"]) == len(ours["sxx"]) == STEPS
    p_ref = _pressure(reference)
    same = np.abs(_pressure(ours) / p_ref - 1.0).max()
    other = np.abs(_pressure(own) / p_ref - 1.0).max()
    # LAMMPS prints 11 digits; the forces at the start differ in round-off and by the tilt's
    # one-step lead (micro.peer_physics.lammps_series): measured 7e-9 here
    assert same < 1e-6
    np.testing.assert_allclose(ours["sxy"], reference["sxy"], rtol=1e-5)   # measured 3e-7
    np.testing.assert_allclose(ours["z"], reference["z"], atol=0)
    assert other > 30 * same       # the toolkit's conventions are another arithmetic
