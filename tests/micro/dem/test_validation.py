"""Bad input: each invalid scene parameter raises a ParameterError naming it."""

import numpy as np
import pytest

from micro.contact import ContactModel, FrictionParameters, LudingParameters, TimeStepError
from micro.dem.engine import Engine
from micro.dem.scene import (Box, Effects, LeesEdwards, Particles, Scene, Servo,
                             SizeDistribution, Wall)
from micro.validation import ParameterError

POS = np.array([[0.0, 0.0], [4e-6, 0.0], [0.0, 4e-6]])
RAD = np.full(3, 1.5e-6)
MODEL = ContactModel(LudingParameters(k1=1e8, k2=2e8, kc=1e8, f0=1e-9),
                     FrictionParameters(0.5, 2e7))
BOX = Box((-1e-5, -1e-5), (1e-5, 1e-5), (False, False))


def _scene(**kw):
    args = dict(particles=Particles(POS, RAD), contact=MODEL, box=BOX)
    args.update(kw)
    return Scene(**args)


@pytest.mark.parametrize("build,name", [
    (lambda: Particles(POS, -RAD), "radius[0]"),
    (lambda: Particles(POS, RAD[:2]), "radius"),
    (lambda: Particles(np.zeros((3, 3)), RAD), "position"),
    (lambda: Particles(POS * np.nan, RAD), "position[0]"),
    (lambda: Particles(POS, RAD, density=0.0), "density"),
    (lambda: Particles(POS, RAD, thickness=-1.0), "thickness"),
    (lambda: Particles(POS, RAD, velocity=np.zeros((2, 2))), "velocity"),
    (lambda: SizeDistribution(mean=-1.0), "mean"),
    (lambda: SizeDistribution(spread=5e-6), "spread"),
    (lambda: SizeDistribution(kind="lognormal"), "kind"),
    (lambda: Box((0.0, 0.0), (0.0, 1.0)), "upper[0]"),
    (lambda: Effects(rolling=True, rotation=False), "rolling"),
    (lambda: Effects(gravity="yes"), "gravity"),
    (lambda: Wall((0.0, 0.0), 0.0), "normal"),
    (lambda: Servo(-1.0), "stress"),
    (lambda: Servo(1.0, relaxation_contacts=0.5), "relaxation_contacts"),
    (lambda: LeesEdwards(float("nan")), "shear_rate"),
    (lambda: _scene(effects=Effects(rolling=True)), "effects.rolling"),
    (lambda: _scene(contact=ContactModel(MODEL.normal)), "effects.friction"),
    (lambda: _scene(box=Box((0, 0), (5e-6, 5e-6), (True, True)),
                    lees_edwards=LeesEdwards(1.0)), "box length[0]"),
    (lambda: _scene(lees_edwards=LeesEdwards(1.0)), "lees_edwards"),
    (lambda: _scene(box=Box((-1e-5, -1e-5), (1e-5, 1e-5), (True, False)),
                    walls=(Wall((1.0, 0.0), 0.0),)), "walls[0].normal"),
    (lambda: _scene(gravity=(0.0, 1.0, 2.0)), "gravity"),
    (lambda: _scene(skin=0.0), "skin"),
    (lambda: _scene(explode_fraction=2.0), "explode_fraction"),
    (lambda: _scene(steps_per_contact=0), "steps_per_contact"),
    (lambda: _scene(particles="discs"), "particles"),
    (lambda: Engine(_scene(), threads=0), "threads"),
])
def test_bad_input_names_parameter(build, name):
    with pytest.raises(ParameterError) as info:
        build()
    assert info.value.name == name
    assert "must be" in str(info.value)


def test_time_step_above_limit_is_an_error_unless_forced():
    scene = _scene()
    with pytest.raises(TimeStepError):
        _scene(dt=2 * scene.critical_time_step)
    assert _scene(dt=2 * scene.critical_time_step, force_dt=True).dt > scene.critical_time_step


def test_audit_warns_about_effects():
    scene = _scene(effects=Effects(adhesion=False))
    report = scene.audit(stress=1.0, warn=False)
    assert any("adhesion is off" in w for w in report["warnings"])
    assert report["stiffness_number"] == pytest.approx(1e8 / (1.0 * scene.particles.thickness))
    report = _scene(effects=Effects(gravity=True)).audit(stress=1e6, warn=False)
    assert any("gravity is on but negligible" in w for w in report["warnings"])


def test_audit_without_stress_says_so():
    report = _scene(effects=Effects(adhesion=False)).audit(warn=False)
    assert any("no confining stress" in w for w in report["warnings"])
    assert not any("gravity is off" in w for w in report["warnings"])
