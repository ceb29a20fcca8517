"""Two-disc collisions against analytic restitution coefficients."""

import math

import pytest

from dem_helpers import two_discs
from micro.contact import LudingParameters
from micro.dem.engine import Engine


def _restitution(scene, steps=1000):
    engine = Engine(scene)
    v0 = scene.particles.velocity[0, 0] - scene.particles.velocity[1, 0]
    engine.advance(steps)
    s = engine.state
    gap = abs(s.position[0, 0] - s.position[1, 0]) - 2 * s.radius[0]
    assert gap > 0, "the discs must have separated"
    return -(s.velocity[0, 0] - s.velocity[1, 0]) / v0


@pytest.mark.parametrize("e", [0.3, 0.7, 0.9])
def test_linear_spring_dashpot_restitution(e):
    # k1 = k2, no adhesion: linear spring-dashpot, e = exp(-pi zeta / sqrt(1 - zeta^2)).
    # dt = t_c / 200: the dashpot sees the half-step velocity, a lag of dt/2, which gives a
    # first-order relative error of about zeta omega dt = zeta pi / 200 (<= 5.6e-3 for e = 0.3,
    # zeta = 0.36); 1e-2 bounds it.
    scene = two_discs(LudingParameters(k1=1e8, k2=1e8, kc=0.0, restitution=e), speed=0.1)
    assert _restitution(scene) == pytest.approx(e, rel=1e-2)


@pytest.mark.parametrize("k2", [2e8, 5e8])
def test_luding_plastic_restitution(k2):
    # Luding constant-k2 law, no damping: loading k1, unloading k2 -> e = sqrt(k1 / k2).
    # Only the contact start/end within a step is discretised: error ~ 1/200 of a step's
    # overlap, well below 2e-3.
    scene = two_discs(LudingParameters(k1=1e8, k2=k2, kc=0.0), speed=0.1)
    assert _restitution(scene) == pytest.approx(math.sqrt(1e8 / k2), rel=2e-3)
