"""Floating wall groups (micro.dem.scene.FloatingWalls): a load held by the contacts, the
floor, the members' other velocity components, resume, JSON, bad input."""

import numpy as np
import pytest

from dem_helpers import R
from micro.contact import ContactModel, LudingParameters
from micro.dem.engine import Engine
from micro.dem.scene import Box, Effects, FloatingWalls, Particles, Scene, Servo, Wall
from micro.dem.state import State
from micro.validation import ParameterError

LAW = ContactModel(LudingParameters(k1=100.0, k2=100.0, kc=0.0, restitution=0.5))
BOX = Box((-2e-5, -2e-5), (2e-5, 2e-5), (False, False))
EFFECTS = Effects(adhesion=False, plasticity=False, friction=False, rotation=False)


def column(load, floor=0.0, gap=0.0, members=None, sinks=True, ceiling=None):
    """Two discs stacked on a fixed floor (y = 0) under a floating lid (normal -y, axis +y)
    that starts ``gap`` [m] above the top disc; the lid is pressed down by ``load`` [N]."""
    particles = Particles(np.array([[0.0, R], [0.0, 3 * R]]), np.full(2, R))
    walls = (Wall((0.0, 1.0), 0.0), Wall((0.0, -1.0), -(4 * R + gap)),
             Wall((1.0, 0.0), -2 * R, velocity=(0.0, 3e-4)))
    group = FloatingWalls(members or (1,), axis=(0.0, 1.0), load=load, floor=floor,
                          sinks=sinks, ceiling=ceiling)
    return Scene(particles, LAW, BOX, effects=EFFECTS, walls=walls, floating=(group,),
                 gravity=(0.0, 0.0))


def test_the_contacts_carry_the_load_when_the_group_comes_to_rest():
    # statics: the lid sinks until the discs push it up with the load: k1 delta = load in each
    # of the three contacts in series (lid-disc, disc-disc, disc-floor; the same k1 for a wall)
    load = 2e-4 * 100.0 * R                  # an overlap of 2e-4 R per contact
    engine = Engine(column(load, floor=None))
    engine.advance(40_000)
    s = engine.state
    assert s.wall_force[1, 1] == pytest.approx(load, rel=1e-6)
    assert s.wall_force[0, 1] == pytest.approx(-load, rel=1e-6)
    travel = s.wall_group_travel[1]
    assert travel == pytest.approx(-3 * load / 100.0, rel=1e-6)
    assert -s.wall_offset[1] == pytest.approx(4 * R + travel, rel=1e-12)


def test_without_contacts_a_loaded_group_falls_to_its_floor_and_stops_there():
    floor = -0.5 * R
    engine = Engine(column(1e-6, floor=floor, gap=2 * R))
    engine.advance(20_000)
    s = engine.state
    assert s.wall_group_travel[1] == floor            # clamped exactly at the support
    assert -s.wall_offset[1] == pytest.approx(4 * R + 2 * R + floor, rel=1e-12)
    assert s.wall_velocity[1, 1] == 0.0
    assert not s.wall_obs[1, 2]                       # it never reached the discs
    held = Engine(column(1e-6, floor=floor, gap=2 * R, sinks=False))
    held.advance(2000)
    assert held.state.wall_group_travel[1] == 0.0     # a group that does not sink stays
    assert held.state.wall_velocity[1, 1] == 0.0


def test_a_group_pushed_up_stops_at_its_ceiling():
    # the lid starts 1e-3 R into the top disc with no load: the discs push it up until the
    # overlap is gone, unless a ceiling at 2e-4 R holds it (then it carries the discs' push)
    free = Engine(column(0.0, gap=-1e-3 * R))
    free.advance(20_000)
    assert free.state.wall_group_travel[1] > 5e-4 * R
    capped = Engine(column(0.0, gap=-1e-3 * R, ceiling=2e-4 * R))
    capped.advance(20_000)
    assert capped.state.wall_group_travel[1] == 2e-4 * R
    assert capped.state.wall_force[1, 1] > 0.0


def test_a_member_keeps_its_velocity_across_the_axis():
    # the side wall (normal +x) joins the lid's group: its y velocity is the group's (0 at
    # rest on the floor: load 0, no contact), its prescribed x velocity 0 stays; the scene's
    # y velocity 3e-4 m/s is overridden
    engine = Engine(column(0.0, gap=R, members=(1, 2)))
    engine.advance(10)
    s = engine.state
    assert tuple(s.wall_velocity[2]) == (0.0, 0.0)
    assert s.wall_group_travel[1] == 0.0


def test_resume_continues_bit_identically():
    scene = column(2e-4 * 100.0 * R, floor=None)
    straight = Engine(scene)
    straight.advance(3000)
    first = Engine(scene)
    first.advance(1700)
    arrays = first.state.arrays()
    assert "wall_group_travel" in arrays and arrays["wall_group_travel"][1] != 0.0
    second = Engine(scene, state=State.from_arrays(scene, arrays))
    second.advance(1300)
    for name in ("position", "velocity", "wall_offset", "wall_velocity", "wall_group_travel"):
        np.testing.assert_array_equal(getattr(second.state, name),
                                      getattr(straight.state, name), err_msg=name)
    again = Scene.from_json(scene.to_json())
    assert again.floating == scene.floating


@pytest.mark.parametrize("options, name", [
    (dict(walls=()), "walls"),
    (dict(walls=(1, 1)), "walls"),
    (dict(walls=(-1,)), "walls"),
    (dict(walls=(1,), axis=(0.0, 0.0)), "axis"),
    (dict(walls=(1,), load=-1.0), "load"),
    (dict(walls=(1,), relaxation_contacts=0.5), "relaxation_contacts"),
    (dict(walls=(1,), floor=float("inf")), "floor"),
    (dict(walls=(1,), sinks=0), "sinks"),
    (dict(walls=(1,), ceiling=-1.0), "ceiling"),
])
def test_bad_groups_name_the_field(options, name):
    with pytest.raises(ParameterError) as info:
        FloatingWalls(**options)
    assert info.value.name == name


def test_bad_membership_is_named_by_the_scene():
    particles = Particles(np.array([[0.0, R]]), np.full(1, R))
    walls = (Wall((0.0, 1.0), 0.0), Wall((0.0, -1.0), -4 * R, servo=Servo(1.0)))
    for floating, allowed in (((FloatingWalls((2,)),), "< 2"),
                              ((FloatingWalls((0,)), FloatingWalls((0,))), "no other group"),
                              ((FloatingWalls((1,)),), "without a Servo")):
        with pytest.raises(ParameterError, match=allowed):
            Scene(particles, LAW, BOX, effects=EFFECTS, walls=walls, floating=floating)
