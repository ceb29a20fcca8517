"""Finite walls (``Wall.extent``): inside the extent a wall acts exactly like the infinite line,
beyond its ends it does not act at all, and the extent moves with the tangential wall
velocity."""

import numpy as np
import pytest

from dem_helpers import R
from micro.contact import ContactModel, FrictionParameters, LudingParameters
from micro.dem.engine import Engine
from micro.dem.scene import Box, Effects, Particles, Scene, Wall
from micro.dem.state import State
from micro.dem.walls import segment
from micro.validation import ParameterError

D = 2 * R
MODEL = ContactModel(LudingParameters(k1=100.0, k2=200.0, kc=100.0, f0=2e-8, restitution=0.5),
                     FrictionParameters(mu_s=0.5, k_t=2.0 / 7.0 * 100.0, restitution=0.5))
BOX = Box((-20 * D, -20 * D), (20 * D, 20 * D), (False, False))


def _disc_on_floor(x, *, extent=None, wall_velocity=(0.0, 0.0), velocity=(0.0, 0.0),
                   overlap=0.02 * D, effects=Effects()):
    """One disc at (x, R - overlap) on the floor y = 0 (normal +y)."""
    particles = Particles(np.array([[x, R - overlap]]), np.array([R]),
                          velocity=np.array([velocity]))
    floor = Wall((0.0, 1.0), 0.0, velocity=wall_velocity, extent=extent)
    return Scene(particles, MODEL, BOX, effects=effects, walls=(floor,))


def test_inside_the_extent_is_the_infinite_wall():
    # a sliding, spinning, pressed disc well inside the extent: bit-identical to the line
    kwargs = dict(velocity=(1e-3, -1e-3), wall_velocity=(-2e-3, 0.0))
    finite = Engine(_disc_on_floor(0.0, extent=(-5 * D, 5 * D), **kwargs))
    line = Engine(_disc_on_floor(0.0, **kwargs))
    for engine in (finite, line):
        engine.advance(300, observe=True)
    assert np.abs(line.state.wall_force[0]).max() > 0          # the contact is loaded
    np.testing.assert_array_equal(finite.state.wall_force, line.state.wall_force)
    np.testing.assert_array_equal(finite.state.position, line.state.position)
    np.testing.assert_array_equal(finite.state.omega, line.state.omega)
    np.testing.assert_array_equal(finite.state.wall_spring, line.state.wall_spring)


def test_beyond_the_end_there_is_no_contact():
    # centre 0.3 d beyond the end (the rim overlaps the end point): no end cap, no force
    engine = Engine(_disc_on_floor(5.3 * D, extent=(-5 * D, 5 * D)))
    engine.advance(50, observe=True)
    assert np.all(engine.state.wall_force == 0.0)
    assert np.all(engine.state.force == 0.0)
    np.testing.assert_array_equal(engine.state.position, engine.scene.particles.position)
    # and the same disc on the infinite line is pushed
    line = Engine(_disc_on_floor(5.3 * D))
    line.advance(1, observe=True)
    assert line.state.wall_force[0, 1] < 0


def test_the_extent_moves_with_the_tangential_wall_velocity():
    # floor normal +y: t = (-1, 0), so extent (-d, d) in t . x = -x is x in [-d, d]; the disc
    # centre is at x = 1.5 d; the floor slides at v in +x (v . t = -v), so its right end
    # reaches the centre at t* = 0.5 d / v (about 200 steps); friction off keeps the disc still
    effects = Effects(adhesion=False, friction=False, rotation=False, damping=False)
    probe = _disc_on_floor(1.5 * D, extent=(-D, D), effects=effects)
    v = 0.5 * D / (200.5 * probe.dt)
    engine = Engine(_disc_on_floor(1.5 * D, extent=(-D, D), wall_velocity=(v, 0.0),
                                   effects=effects))
    onset = None
    for step in range(1, 260):
        engine.advance(1, observe=True)
        if onset is None and engine.state.wall_force[0, 1] != 0.0:
            onset = step
    assert onset == 201            # the first step whose time t = step dt passes t*
    s = engine.state
    np.testing.assert_allclose(s.wall_extent[0, 1:], np.array([-D, D]) - v * s.time,
                               rtol=0, atol=1e-12 * D)
    assert s.wall_extent[0, 0] == 1.0
    assert s.rebuilds > 1          # the tangential travel triggered list rebuilds


def test_extent_survives_checkpoint_and_json():
    scene = _disc_on_floor(0.0, extent=(-D, D), wall_velocity=(1e-2, 0.0))
    engine = Engine(scene)
    engine.advance(100)
    arrays = engine.state.arrays()
    assert "wall_extent" in arrays
    again = Scene.from_json(scene.to_json())
    assert again.walls[0].extent == scene.walls[0].extent
    state = State.from_arrays(again, arrays)
    np.testing.assert_array_equal(state.wall_extent, engine.state.wall_extent)
    arrays.pop("wall_extent")                     # an older checkpoint: the scene's extent
    assert State.from_arrays(again, arrays).wall_extent[0, 1] == -D


def test_validation_and_segment():
    with pytest.raises(ParameterError, match=r"extent\[0\]"):
        Wall((0.0, 1.0), 0.0, extent=(1e-6, 0.0))
    with pytest.raises(ParameterError, match="extent"):
        Wall((0.0, 1.0), 0.0, extent=(0.0, 1e-6, 2e-6))
    with pytest.raises(ParameterError, match=r"extent\[1\]"):
        Wall((0.0, 1.0), 0.0, extent=(0.0, float("nan")))
    wall = Wall((0.0, 1.0), 0.0, extent=(0.0, 2e-6))
    assert wall.length == 2e-6 and wall.tangent == (-1.0, 0.0)
    assert Wall((0.0, 1.0), 0.0).extent is None
    # a vertical segment x = 1e-6 from y = 0 to y = 3e-6, particles on its left (normal -x):
    # t = (0, -1), so the extent in t . x is [-3e-6, 0]
    seg = segment((-1.0, 0.0), (1e-6, 0.0), (1e-6, 3e-6))
    assert seg.offset == -1e-6 and seg.extent == (-3e-6, 0.0) and seg.length == 3e-6
    with pytest.raises(ParameterError, match="end"):
        segment((1.0, 0.0), (0.0, 0.0), (1e-6, 1e-6))
    # a finite floor in a box periodic along it: the extent would not wrap
    periodic = Box(BOX.lower, BOX.upper, (True, False))
    with pytest.raises(ParameterError, match=r"walls\[0\]\.extent"):
        _disc_on_floor(0.0, extent=(-D, D)).replace(box=periodic)


def _moving_extent_scene():
    # a disc pressed on a sliding finite floor whose end passes under its centre at step ~600
    probe = _disc_on_floor(1.5 * D, extent=(-D, D))
    v = 0.5 * D / (600.5 * probe.dt)
    return _disc_on_floor(1.5 * D, extent=(-D, D), wall_velocity=(v, 0.0))


def test_finite_wall_resumes_bit_identically(tmp_path):
    scene = _moving_extent_scene()
    straight = Engine(scene)
    straight.run(1200, sample_every=100)
    path = tmp_path / "run.h5"
    first = Engine(scene)
    first.run(600, path=path, sample_every=100, checkpoint_every=300)
    resumed, series = Engine.resume(path)
    assert resumed.scene.walls[0].extent == (-D, D)
    resumed.run(600, path=path, sample_every=100, series=series)
    assert np.abs(straight.state.wall_force).max() > 0     # the end has passed: in contact
    for name in ("position", "velocity", "omega", "wall_extent", "wall_spring"):
        np.testing.assert_array_equal(getattr(resumed.state, name),
                                      getattr(straight.state, name))


def test_finite_wall_parallel_matches_serial():
    scene = _moving_extent_scene()
    a = Engine(scene, threads=1)
    b = Engine(scene, threads=2)
    a.advance(1200)
    b.advance(1200)
    np.testing.assert_array_equal(b.state.wall_extent, a.state.wall_extent)
    np.testing.assert_allclose(b.state.position, a.state.position, rtol=1e-12, atol=1e-18)
    assert np.abs(a.state.wall_force).max() > 0
