"""The peers' contact conventions (micro.contact.conventions): damping, friction limit, lever arm.

Each damping convention is checked on a two-disc collision against an independent solution of
the collision's equation of motion (closed form for the linear law, scipy's ODE solver for
Luding's law with its branch switches); the friction limit and the lever arm on one sliding,
spinning contact against the formulas they state.
"""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dem_helpers import R
from micro.contact import ContactModel, Conventions, FrictionParameters, LudingParameters
from micro.contact.parameters import HookeParameters
from micro.dem.engine import Engine
from micro.dem.scene import Box, Effects, Particles, Scene
from micro.validation import ParameterError
from test_collision import _restitution

BOX = Box((-2e-5, -2e-5), (2e-5, 2e-5), (False, False))
NO_ROTATION = Effects(adhesion=False, friction=False, rotation=False, damping=True)


def _pair(normal, conventions, radii=(R, R), speed=0.1, friction=None, effects=NO_ROTATION):
    """Two discs just apart on the x axis, approaching head-on with relative speed ``speed``."""
    r0, r1 = radii
    pos = np.array([[-r0 - 1e-13, 0.0], [r1 + 1e-13, 0.0]])
    vel = np.array([[0.5 * speed, 0.0], [-0.5 * speed, 0.0]])
    return Scene(Particles(pos, np.array(radii, dtype=float), velocity=vel),
                 ContactModel(normal, friction, conventions=conventions), BOX, effects=effects,
                 steps_per_contact=200)


def _effective_mass(scene):
    m = scene.particles.mass
    return float(m[0] * m[1] / (m[0] + m[1]))


# ---- parameters --------------------------------------------------------------------------
def test_conventions_validate_and_name_the_option():
    with pytest.raises(ParameterError, match="damping"):
        Conventions(damping="lammps")
    with pytest.raises(ParameterError, match="friction_limit"):
        Conventions(friction_limit="normal")
    with pytest.raises(ParameterError, match="lever_arm"):
        Conventions(lever_arm="center")
    with pytest.raises(ParameterError, match="gamma_n"):
        Conventions(gamma_n=1e5)                       # a rate with a restitution-based dashpot
    with pytest.raises(ParameterError, match="gamma_t"):
        Conventions.lammps(gamma_n=1.0, gamma_t=-1.0)
    with pytest.raises(ParameterError, match="normal.restitution"):
        ContactModel(HookeParameters(k=1e8, restitution=0.5), conventions=Conventions.lammps(1.0))
    assert Conventions.liggghts() != Conventions() != Conventions.lammps()


def test_scene_json_keeps_the_conventions_and_old_files_read_as_defaults():
    conventions = Conventions.lammps(gamma_n=2e5, gamma_t=1e5)
    scene = _pair(HookeParameters(k=1e8), conventions,
                  friction=FrictionParameters(mu_s=0.5, k_t=2e7),
                  effects=Effects(adhesion=False, rotation=True))
    again = Scene.from_json(scene.to_json())
    assert again.contact.conventions == conventions
    np.testing.assert_array_equal(again.law_vector(), scene.law_vector())
    assert scene.slots.names["damping"] == "per_unit_mass"
    old = scene.to_dict()
    del old["contact"]["conventions"]
    assert Scene.from_json(json.dumps(old)).contact.conventions == Conventions()


def test_scaling_keeps_the_damping_ratio_of_per_unit_mass_dashpots():
    # g m_eff = 2 zeta sqrt(m_eff k): k -> 100 k needs g -> 10 g for the same zeta
    model = ContactModel(HookeParameters(k=1e8), conventions=Conventions.lammps(3e5, 2e5))
    scaled = model.scaled(100.0).conventions
    assert (scaled.gamma_n, scaled.gamma_t) == pytest.approx((3e6, 2e6), rel=1e-15)


def test_damping_off_removes_the_per_unit_mass_dashpot():
    scene = _pair(HookeParameters(k=1e8), Conventions.lammps(2e5),
                  effects=Effects(adhesion=False, friction=False, rotation=False, damping=False))
    assert scene.slots.names["damping"] == "none"
    assert _restitution(scene) == pytest.approx(1.0, abs=1e-3)


# ---- damping: pair collisions -------------------------------------------------------------
@pytest.mark.parametrize("radius_ratio", [1.0, 2.0])
def test_per_unit_mass_damping_restitution_of_a_linear_pair(radius_ratio):
    # m_eff x'' = -k x - g m_eff x': zeta = g / (2 omega_0), omega_0 = sqrt(k / m_eff), and
    # e = exp(-pi zeta / sqrt(1 - zeta^2)); the same g gives a lighter pair more damping.
    # First-order dashpot lag of the half-step velocity at dt = t_c / 200: <= zeta pi / 200
    # (3e-3 here), bounded by 1e-2 (as in test_collision).
    k, g = 1e8, 1.5e10
    scene = _pair(HookeParameters(k=k), Conventions.lammps(gamma_n=g),
                  radii=(R, radius_ratio * R))
    zeta = g / (2.0 * math.sqrt(k / _effective_mass(scene)))
    expected = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta ** 2))
    assert 0.05 < zeta < 0.3
    assert _restitution(scene, steps=3000) == pytest.approx(expected, rel=1e-2)


def _luding_collision(k1, k2, zeta, m_eff, v0, convention):
    """Restitution of a head-on collision under Luding's constant-k2 law without kc and f0,
    from scipy's ODE solver: m_eff x'' = -f_hys(x) - gamma x' with the branch sequence
    loading (k1, until x' = 0 at x_max), unloading (k2 (x - x0), x0 = (1 - k1/k2) x_max, until
    x = x0) and the zero-force adhesive branch (-kc x, kc = 0, until x = 0). gamma =
    2 zeta sqrt(m_eff k) with k the branch's dashpot stiffness (restitution: k1 on loading, k2
    on un/reloading and on the adhesive branch, whose -kc slope is no restoring spring) or k1
    on every branch (k1_based)."""
    def gamma(k):
        return 2.0 * zeta * math.sqrt(m_eff * (k1 if convention == "k1_based" else k))

    def run(rhs, y0, event):
        event.terminal = True
        sol = solve_ivp(rhs, (0.0, 1.0), y0, events=event, rtol=1e-11, atol=1e-20,
                        max_step=1e-3 * math.pi * math.sqrt(m_eff / k2))
        return sol.y_events[0][0]

    x_max, _ = run(lambda t, y: (y[1], -(k1 * y[0] + gamma(k1) * y[1]) / m_eff),
                   (0.0, v0), lambda t, y: y[1])
    x0 = (1.0 - k1 / k2) * x_max
    _, v1 = run(lambda t, y: (y[1], -(k2 * (y[0] - x0) + gamma(k2) * y[1]) / m_eff),
                (x_max, 0.0), lambda t, y: y[0] - x0)
    _, v2 = run(lambda t, y: (y[1], -gamma(k2) * y[1] / m_eff), (x0, v1), lambda t, y: y[0])
    return -v2 / v0


def test_branch_and_k1_based_dashpots_against_the_ode_of_the_collision():
    # Luding's law, k2 = 4 k1: the toolkit's dashpot doubles on unloading (sqrt(k2 / k1)) and
    # keeps k2 on the zero-force adhesive branch; LIGGGHTS' k1-based one stays constant. The
    # scipy solution of the same collision is the reference for both; tolerance 1e-2 (the
    # dashpot lag, test_collision), while the two conventions differ by more than 4x that.
    k1, k2, e = 1e8, 4e8, 0.7
    measured = {}
    for name in ("restitution", "k1_based"):
        scene = _pair(LudingParameters(k1=k1, k2=k2, kc=0.0, restitution=e),
                      Conventions(damping=name))
        zeta = scene.contact.normal.damping_ratio
        expected = _luding_collision(k1, k2, zeta, _effective_mass(scene), 0.1, name)
        measured[name] = _restitution(scene, steps=3000)
        assert measured[name] == pytest.approx(expected, rel=1e-2), name
    assert abs(measured["restitution"] / measured["k1_based"] - 1.0) > 0.04


# ---- friction limit and lever arm: one sliding, spinning contact ---------------------------
MU = 1e-6   # small enough for the first step's trial force to slide


def _sliding_contact(conventions):
    """Two overlapping discs (overlap 2 % of R), approaching at 0.1 m/s, the first spinning
    and sliding on the second: one step; the contact's record, its normal and the torques."""
    delta = 0.02 * R
    pos = np.array([[-R + 0.5 * delta, 0.0], [R - 0.5 * delta, 0.0]])
    vel = np.array([[0.05, 0.0], [-0.05, 0.0]])
    omega = np.array([[2e5], [0.0]])
    e = 1.0 if conventions.damping == "per_unit_mass" else 0.5
    normal = LudingParameters(k1=1e8, k2=2e8, kc=5e7, f0=0.5, restitution=e)
    friction = FrictionParameters(mu_s=MU, k_t=2e7, restitution=e)
    scene = Scene(Particles(pos, np.full(2, R), velocity=vel, angular_velocity=omega),
                  ContactModel(normal, friction, conventions=conventions), BOX,
                  effects=Effects(adhesion=True, friction=True, rotation=True, damping=True))
    engine = Engine(scene)
    engine.advance(1)
    s = engine.state
    i, j = int(s.pair_i[0]), int(s.pair_j[0])
    n = (s.position[i] - s.position[j]) / np.linalg.norm(s.position[i] - s.position[j])
    return engine, engine.record[0], n


@pytest.mark.parametrize("conventions", [Conventions(), Conventions.lammps(2e10, 1e10),
                                         Conventions.liggghts()],
                         ids=["toolkit", "lammps", "liggghts"])
def test_friction_limit_and_lever_arm_of_a_sliding_contact(conventions):
    engine, (f_n, ftx, fty, _, delta, f_hys, _, _), n = _sliding_contact(conventions)
    law = engine.scene.contact.normal
    # virgin loading: f_hys = k1 delta; f_n = f_hys - f0 + gamma d(delta)/dt, the dashpot far
    # above round-off, so the 1e-12 identities below tell |f_n| with and without it apart
    assert f_hys == pytest.approx(law.k1 * delta, rel=1e-12)
    assert abs(f_n - (f_hys - law.f0)) > 1e-8 * f_hys
    base = abs(f_n) if conventions.friction_limit == "total_normal" else f_hys + law.kc * delta
    assert math.hypot(ftx, fty) == pytest.approx(MU * base, rel=1e-12)   # sliding at mu base
    # the torque on each disc: -a (n x f_t), a = r - delta / 2 (contact point) or r (radius)
    cross = n[0] * fty - n[1] * ftx
    lever = (R - 0.5 * delta) if conventions.lever_arm == "contact_point" else R
    np.testing.assert_allclose(engine.state.torque[:, 0], -lever * cross, rtol=1e-12)
