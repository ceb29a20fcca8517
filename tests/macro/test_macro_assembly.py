"""Vectorised assembly against scikit-fem's BilinearForm; kinematics and solver bookkeeping."""
import numpy as np
import pytest

from macro.assembly import Kinematics, stiffness_bilinear_form, vector_p2_basis
from macro.materials import MohrCoulomb
from macro.mesh import periodic_pairs, rectangle, select_dofs
from macro.return_mapping import update
from macro.solver import NewtonSettings, Solver


@pytest.fixture(scope="module")
def basis():
    return vector_p2_basis(rectangle(3.0, 1.0, 6, 2))


def test_vectorised_stiffness_equals_bilinear_form(basis):
    rng = np.random.default_rng(0)
    m = MohrCoulomb(10.0, 30.0, 0.0, 1e4, 0.3)
    nel, nqp = basis.dx.shape
    stress = np.zeros((4, nel, nqp))
    stress[:3] = 50.0
    C = update(m, stress, rng.normal(0.0, 5e-3, (3, nel, nqp))).tangent   # non-symmetric plastic tangent
    K1 = Kinematics(basis).stiffness(C)
    K2 = stiffness_bilinear_form(basis, C)
    # same sums in another order: round-off only
    assert abs(K1 - K2).max() <= 1e-12 * abs(K1).max()
    assert abs(K1 - K1.T).max() > 1e-6 * abs(K1).max()   # psi != phi: the tangent is not symmetric


def test_internal_force_is_elastic_stiffness_times_u(basis):
    m = MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3)
    kin = Kinematics(basis)
    nel, nqp = basis.dx.shape
    u = np.random.default_rng(1).normal(0.0, 1e-7, basis.N)    # strains ~1e-6: stresses ~0.01 Pa << c
    r = update(m, np.zeros((4, nel, nqp)), kin.strain(u))
    assert np.all(r.region == 0)
    K = kin.stiffness(np.broadcast_to(m.elastic_matrix()[:, :, None, None], (3, 3, nel, nqp)))
    f = kin.internal_force(r.stress)
    assert np.allclose(f, K @ u, rtol=1e-10, atol=1e-12 * np.abs(f).max())


def test_compression_positive_strain_of_a_uniform_shortening(basis):
    x, y = basis.doflocs
    comp = np.zeros(basis.N, int)
    comp[basis.nodal_dofs[1]] = 1
    comp[basis.facet_dofs[1]] = 1
    u = np.where(comp == 1, -0.01 * y, 0.0)           # vertical shortening by 1 %
    eps = Kinematics(basis).strain(u)
    assert np.allclose(eps[1], 0.01) and np.allclose(eps[0], 0.0) and np.allclose(eps[2], 0.0)


def test_periodic_pairs_match_positions(basis):
    slaves, masters = periodic_pairs(basis, 3.0)
    x, y = basis.doflocs
    assert np.allclose(x[slaves], 3.0) and np.allclose(x[masters], 0.0)
    assert np.allclose(y[slaves], y[masters])


def test_invalid_settings_and_steps():
    with pytest.raises(ValueError, match="rtol_loose"):
        NewtonSettings(rtol=1e-6, rtol_loose=1e-8)
    with pytest.raises(ValueError, match="max_cutbacks"):
        NewtonSettings(max_cutbacks=-1)
    b = vector_p2_basis(rectangle(1.0, 1.0, 1, 1))
    s = Solver(b, MohrCoulomb(10.0, 30.0, 30.0, 1e4, 0.3), select_dofs(b, lambda x, y: y < 1e-9))
    with pytest.raises(ValueError, match="n_steps"):
        s.solve_path(lambda t: np.zeros(s.dirichlet.size), lambda t: np.zeros(b.N), 0)
