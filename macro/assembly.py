r"""Quadrature-point kinematics and assembly for vector P2 triangles (scikit-fem).

The strain is **compression positive** (docs/physics.md section 1), the one sign conversion
of :mod:`macro`:

.. math::

    \varepsilon = -\nabla^s u,\qquad
    \varepsilon^{V} = (\varepsilon_{xx}, \varepsilon_{yy}, \gamma_{xy})
    = -(\partial_x u_x,\ \partial_y u_y,\ \partial_y u_x + \partial_x u_y) = B\,u .

With compression-positive stress :math:`\sigma^V=(\sigma_{xx},\sigma_{yy},\sigma_{xy})`
the internal virtual work is :math:`\int \sigma:\varepsilon(v)\,dA` (both signs flip),
so for a unit out-of-plane thickness (forces in N/m)

.. math::

    f_{int} = \int B^T\sigma^V\,dA,\qquad K = \int B^T C\,B\,dA .

``K`` is assembled vectorised over elements and quadrature points (batched
``matmul``, i.e. the einsum ``B^T C B dA``) into a precomputed CSR pattern
(:meth:`Kinematics.stiffness`);
:func:`stiffness_bilinear_form` assembles the same matrix with scikit-fem's
generic :class:`skfem.BilinearForm` for cross-checking and timing.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementTriP2, ElementVector, MeshTri

__all__ = ["Kinematics", "vector_p2_basis", "stiffness_bilinear_form"]


def vector_p2_basis(mesh: MeshTri, intorder: int = 2) -> Basis:
    """Vector P2 (6-node triangle) basis with the 3-point rule (exact for P2 stiffness)."""
    return Basis(mesh, ElementVector(ElementTriP2()), intorder=intorder)


class Kinematics:
    """Strain operator ``B`` at the quadrature points and the assembly of ``f_int`` and ``K``.

    Parameters
    ----------
    basis : skfem.Basis
        Vector basis (two displacement components).

    Attributes
    ----------
    B : ndarray, shape (3, nloc, nel, nqp)
        Compression-positive Voigt strain per local basis function.
    dx : ndarray, shape (nel, nqp)
        Quadrature weight times Jacobian [m^2].
    element_dofs : ndarray, shape (nloc, nel)
    """

    def __init__(self, basis: Basis):
        self.basis = basis
        self.ndofs = basis.N
        self.element_dofs = basis.element_dofs
        grads = np.stack([basis.basis[i][0].grad for i in range(basis.Nbfun)])  # (nloc, 2, 2, nel, nqp)
        self.B = -np.stack([grads[:, 0, 0], grads[:, 1, 1], grads[:, 0, 1] + grads[:, 1, 0]])
        self.dx = basis.dx
        nloc, nel = self.element_dofs.shape
        nqp = self.dx.shape[1]
        # (nel, nqp, 3, nloc) and its transpose stacked over (qp, component) for batched matmul
        self._Bq = np.ascontiguousarray(np.transpose(self.B, (2, 3, 0, 1)))
        self._BqT = np.ascontiguousarray(self._Bq.reshape(nel, nqp * 3, nloc).transpose(0, 2, 1))
        dofs = self.element_dofs.T                                   # (nel, nloc)
        rows = np.broadcast_to(dofs[:, :, None], (nel, nloc, nloc)).ravel()
        cols = np.broadcast_to(dofs[:, None, :], (nel, nloc, nloc)).ravel()
        keys = rows.astype(np.int64) * self.ndofs + cols
        unique, self._coo_to_csr = np.unique(keys, return_inverse=True)
        ur, uc = np.divmod(unique, self.ndofs)
        self._indptr = np.searchsorted(ur, np.arange(self.ndofs + 1)).astype(np.int32)
        self._indices = uc.astype(np.int32)
        self._nnz = unique.size

    def strain(self, u: np.ndarray) -> np.ndarray:
        """Compression-positive Voigt strain (3, nel, nqp) of a displacement vector ``u`` [m]."""
        ue = u[self.element_dofs]                              # (nloc, nel)
        return np.einsum("aieq,ie->aeq", self.B, ue)

    def internal_force(self, stress: np.ndarray) -> np.ndarray:
        """``f_int = int B^T sigma dA`` [N/m] from stress (4, nel, nqp) = (xx, yy, zz, xy)."""
        sv = stress[[0, 1, 3]]
        fe = np.einsum("aieq,aeq,eq->ie", self.B, sv, self.dx)
        return np.bincount(self.element_dofs.ravel(), weights=fe.ravel(), minlength=self.ndofs)

    def stiffness(self, C: np.ndarray) -> sp.csr_matrix:
        """``K = int B^T C B dA`` [N/m] from the tangent C (3, 3, nel, nqp), vectorised.

        Element matrices by two batched matrix products over (element, quadrature point),
        ``K_e = sum_q B_q^T (C_q dA_q) B_q``, summed into a precomputed CSR pattern.
        """
        nel, nqp = self.dx.shape
        Cw = np.transpose(C * self.dx, (2, 3, 0, 1))                  # (nel, nqp, 3, 3)
        CB = np.matmul(Cw, self._Bq).reshape(nel, nqp * 3, -1)        # (nel, nqp*3, nloc)
        Ke = np.matmul(self._BqT, CB)                                 # (nel, nloc, nloc)
        data = np.bincount(self._coo_to_csr, weights=Ke.ravel(), minlength=self._nnz)
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.ndofs, self.ndofs))

    def integrate(self, field: np.ndarray) -> float:
        """Area integral of a quadrature-point field (nel, nqp) [unit * m^2]."""
        return float(np.sum(field * self.dx))

    def cell_average(self, field: np.ndarray) -> np.ndarray:
        """Area average per element of a quadrature-point field (..., nel, nqp)."""
        return np.sum(field * self.dx, axis=-1) / np.sum(self.dx, axis=-1)


def _voigt(grad):
    return (grad[0, 0], grad[1, 1], grad[0, 1] + grad[1, 0])


@BilinearForm
def _tangent_form(u, v, w):
    eu, ev = _voigt(u.grad), _voigt(v.grad)   # the compression-positive signs cancel in v.C.u
    C = w["C"]
    return sum(ev[i] * C[i, j] * eu[j] for i in range(3) for j in range(3))


def stiffness_bilinear_form(basis: Basis, C: np.ndarray) -> sp.csr_matrix:
    """Same ``K`` as :meth:`Kinematics.stiffness`, assembled by scikit-fem's generic BilinearForm."""
    return _tangent_form.assemble(basis, C=C).tocsr()
