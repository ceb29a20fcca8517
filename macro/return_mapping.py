r"""Mohr-Coulomb return mapping in principal stresses with the consistent tangent.

Plane strain, perfect plasticity, non-associated flow (de Souza Neto, Peric & Owen
2008, *Computational Methods for Plasticity*, ch. 8.2, Boxes 8.4-8.5; Clausen,
Damkilde & Andersen 2007, Comput. Struct. 85:1795). Vectorised over any number
of quadrature points.

Convention: **compression positive** (stresses and strains, docs/physics.md section 1), the
same as the public API, so nothing is converted here. Stress arrays have the
components ``(xx, yy, zz, xy)`` on axis 0; strain increments are Voigt
``(xx, yy, gamma_xy)`` with ``eps_zz = 0`` (plane strain). The only sign
conversion of the package is the kinematic one in :mod:`macro.solver`
(compression-positive strain = minus the symmetric displacement gradient).

Surfaces in the sorted sextant :math:`\sigma_1\ge\sigma_2\ge\sigma_3`, each linear,
:math:`f_i = a_i\cdot\sigma - k_i \le 0`, with flow vector :math:`b_i`:

==========  ======================================================  =====================================
bit         surface                                                 active with bit 0 gives
==========  ======================================================  =====================================
0 (1)       :math:`f_{13}=(\sigma_1-\sigma_3)-(\sigma_1+\sigma_3)\sin\phi-2c\cos\phi`  main plane
1 (2)       :math:`f_{12}` (same with :math:`\sigma_1,\sigma_2`)      right edge :math:`\sigma_2=\sigma_3`
2 (4)       :math:`f_{23}` (same with :math:`\sigma_2,\sigma_3`)      left edge :math:`\sigma_1=\sigma_2`
3..5 (8..)  tension cut-off :math:`-\sigma_{3,2,1}-\sigma_t`         (only with ``tension_cutoff``)
==========  ======================================================  =====================================

For a set :math:`J` of active surfaces the closed-form return is

.. math::

    A_{ij} = a_i\cdot D_p b_j,\qquad A\,\Delta\gamma = f^{trial}_J,\qquad
    \sigma = \sigma^{trial} - \sum_j \Delta\gamma_j D_p b_j,

    D^{ep} = D_p - D_p B^T A^{-1} A_a D_p\quad\text{(principal consistent tangent)},

with :math:`D_p=\lambda\mathbf{1}\mathbf{1}^T+2GI`. Three active planes (a cut-off
corner) give :math:`D^{ep}=0`. The sets are tried from the fewest planes up (main
plane, edges, cut-off combinations); a set is the return when all
:math:`\Delta\gamma_j\ge0` and the full Mohr-Coulomb surface (all six planes, the
cut-off) holds at the result - the complete Kuhn-Tucker check, so ordering tests and
de Souza Neto's edge selector are not needed; rank-deficient sets are skipped. The
apex :math:`\sigma_i=-c\cot\phi` is special: all six planes meet there, so its flow
cone is not that of the three sextant planes. As in de Souza Neto's Box 8.5 it is the
return wherever no other set is (:math:`D^{ep}=0`); it does not exist for Tresca
(phi = 0) or when a tension cut-off below :math:`c\cot\phi` removes it.

The in-plane tangent (Voigt) adds the eigenvector spin term (de Souza Neto App. A):

.. math::

    C = \sum_{a,b\in\{A,B\}} D^{ep}_{ab}\,M_a\otimes M_b
        + 2\,\frac{\sigma_A-\sigma_B}{\varepsilon^{tr}_A-\varepsilon^{tr}_B}\,s\otimes s,

:math:`M_a=(n_{ax}^2, n_{ay}^2, n_{ax}n_{ay})`,
:math:`s=(n_{Ax}n_{Bx}, n_{Ay}n_{By}, \tfrac12(n_{Ax}n_{By}+n_{Ay}n_{Bx}))`,
:math:`\varepsilon^{tr}_A-\varepsilon^{tr}_B=(\sigma^{tr}_A-\sigma^{tr}_B)/2G`; at
coinciding in-plane eigenvalues the ratio is replaced by its limit. The tangent is
the exact derivative of the return map (zero at the apex: regularise it in the
global Newton matrix, see :mod:`macro.solver`).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations

import numpy as np

from .materials import MohrCoulomb

__all__ = [
    "ELASTIC", "MAIN_PLANE", "EDGE_RIGHT", "EDGE_LEFT", "APEX",
    "ReturnMapResult", "elastic_trial", "return_map", "update", "yield_function", "region_name",
]

# Region codes: bit mask of the active surfaces (stable for every material).
ELASTIC = 0
MAIN_PLANE = 0b001
EDGE_RIGHT = 0b011   # sigma_2 = sigma_3 (compression positive; de Souza Neto's right edge)
EDGE_LEFT = 0b101    # sigma_1 = sigma_2 (left edge)
APEX = 0b111         # sigma_1 = sigma_2 = sigma_3 = -c cot(phi)

_SURFACE_NAMES = ("f13", "f12", "f23", "t3", "t2", "t1")
_NAMED = {ELASTIC: "elastic", MAIN_PLANE: "main plane", EDGE_RIGHT: "right edge (s2=s3)",
          EDGE_LEFT: "left edge (s1=s2)", APEX: "apex", 0b1000: "tension cut-off",
          0b11000: "tension edge (s2=s3=-t)", 0b111000: "tension apex"}

# Relative tolerance of the region tests; scaled by the stress magnitude of each point.
_TOL = 1e-10


def region_name(code: int) -> str:
    """Readable name of a region code (bit mask of the active surfaces)."""
    code = int(code)
    if code in _NAMED:
        return _NAMED[code]
    return "corner " + "+".join(n for i, n in enumerate(_SURFACE_NAMES) if code >> i & 1)


@dataclass(frozen=True)
class ReturnMapResult:
    """Result of the return map at ``n`` points (any leading shape ``...``).

    Attributes
    ----------
    stress : ndarray, shape (4, ...)
        Returned stress (xx, yy, zz, xy) [Pa], compression positive.
    tangent : ndarray, shape (3, 3, ...)
        Consistent tangent d(sigma_xx, sigma_yy, sigma_xy)/d(eps_xx, eps_yy, gamma_xy) [Pa].
    region : ndarray of int, shape (...)
        Region code (bit mask, see :func:`region_name`); 0 is elastic.
    plastic_strain_increment : ndarray, shape (4, ...)
        Tensor components (xx, yy, zz, xy) of the plastic strain increment [-].
    plastic_shear_increment : ndarray, shape (...)
        Largest minus smallest principal plastic strain increment [-] (engineering
        plastic shear strain in simple shear).
    unresolved : int
        Points where no active set passed the Kuhn-Tucker test (expected 0); these
        take the set with the smallest violation.
    """

    stress: np.ndarray
    tangent: np.ndarray
    region: np.ndarray
    plastic_strain_increment: np.ndarray
    plastic_shear_increment: np.ndarray
    unresolved: int = 0


def elastic_trial(material: MohrCoulomb, stress_old, strain_increment) -> np.ndarray:
    r"""Elastic trial stress :math:`\sigma^{tr} = \sigma_n + D_e\,\Delta\varepsilon` (plane strain).

    Parameters
    ----------
    stress_old : array_like, shape (4, ...)
        (xx, yy, zz, xy) [Pa], compression positive.
    strain_increment : array_like, shape (3, ...)
        Voigt (xx, yy, gamma_xy) [-], compression positive; ``eps_zz = 0``.
    """
    s = np.array(stress_old, dtype=float, copy=True)
    de = np.asarray(strain_increment, dtype=float)
    lam, G = material.lame_lambda, material.shear_modulus
    tr = de[0] + de[1]
    s[0] += lam * tr + 2 * G * de[0]
    s[1] += lam * tr + 2 * G * de[1]
    s[2] += lam * tr
    s[3] += G * de[2]
    return s


def update(material: MohrCoulomb, stress_old, strain_increment) -> ReturnMapResult:
    """Stress update: elastic trial from ``stress_old`` plus the return map."""
    return return_map(material, elastic_trial(material, stress_old, strain_increment))


def _full_yield(material: MohrCoulomb, smax, smin):
    """Max over all Mohr-Coulomb planes (and the cut-off) given the extreme principal stresses."""
    sphi, cphi = material.sin_phi, material.cos_phi
    f = (smax - smin) - (smax + smin) * sphi - 2.0 * material.c * cphi
    if material.tension_cutoff is not None:
        f = np.maximum(f, -smin - material.tension_cutoff)
    return f


def yield_function(material: MohrCoulomb, stress) -> np.ndarray:
    """Largest yield function value [Pa] at ``stress`` (4, ...), compression positive; <= 0 is admissible."""
    s = np.asarray(stress, dtype=float)
    p = 0.5 * (s[0] + s[1])
    R = np.hypot(0.5 * (s[0] - s[1]), s[3])
    smax = np.maximum(p + R, s[2])
    smin = np.minimum(p - R, s[2])
    return _full_yield(material, smax, smin)


@dataclass(frozen=True)
class _ActiveSet:
    code: int
    rows: tuple
    flow: np.ndarray      # (3, k): columns D_p b_j
    inverse: np.ndarray   # (k, k): A^-1
    tangent: np.ndarray   # (3, 3): principal D^ep
    strain: np.ndarray    # (3, k): columns b_j


@lru_cache(maxsize=64)
def _active_sets(material: MohrCoulomb):
    """Surfaces (a, b, k) and all non-singular active sets, fewest planes first (constant per material)."""
    sphi, spsi = material.sin_phi, material.sin_psi
    k_mc = 2.0 * material.c * material.cos_phi
    a = [(1 - sphi, 0, -(1 + sphi)), (1 - sphi, -(1 + sphi), 0), (0, 1 - sphi, -(1 + sphi))]
    b = [(1 - spsi, 0, -(1 + spsi)), (1 - spsi, -(1 + spsi), 0), (0, 1 - spsi, -(1 + spsi))]
    k = [k_mc] * 3
    if material.tension_cutoff is not None:
        for i in (2, 1, 0):
            e = [0.0, 0.0, 0.0]
            e[i] = -1.0
            a.append(tuple(e))
            b.append(tuple(e))
            k.append(float(material.tension_cutoff))
    a, b, k = np.array(a, float), np.array(b, float), np.array(k, float)
    Dp = material.principal_elastic_matrix()
    sets = []
    for size in (1, 2, 3):
        for rows in combinations(range(len(k)), size):
            if rows == (0, 1, 2):
                continue   # the apex: all six Mohr-Coulomb planes are active there, see _principal_return
            r = list(rows)
            A = a[r] @ Dp @ b[r].T
            if abs(np.linalg.det(A)) <= 1e-10 * np.abs(A).max() ** size:
                continue   # rank deficient (e.g. the Tresca apex)
            Ainv = np.linalg.inv(A)
            flow = Dp @ b[r].T
            Dep = Dp - flow @ Ainv @ (a[r] @ Dp)
            sets.append(_ActiveSet(sum(1 << i for i in rows), tuple(r), flow, Ainv, Dep, b[r].T.copy()))
    return a, k, sets


def _principal_return(material: MohrCoulomb, s_tr):
    """Return of sorted principal trial stresses ``s_tr`` (n, 3), s1 >= s2 >= s3."""
    a, k, sets = _active_sets(material)
    n = s_tr.shape[0]
    scale = np.abs(s_tr).max(axis=1) + material.c + 1e-300
    tol = _TOL * scale
    s = s_tr.copy()
    Dep = np.broadcast_to(material.principal_elastic_matrix(), (n, 3, 3)).copy()
    code = np.zeros(n, dtype=np.int64)
    deps_p = np.zeros((n, 3))
    todo = _full_yield(material, s_tr[:, 0], s_tr[:, 2]) > tol
    f_tr = s_tr @ a.T - k                                  # (n, m)
    best_violation = np.full(n, np.inf)
    fb_set = np.zeros(n, dtype=np.int64)
    fb_s = np.zeros((n, 3))
    fb_deps = np.zeros((n, 3))
    two_g = 2.0 * material.shear_modulus
    for iset, act in enumerate(sets):
        idx = np.flatnonzero(todo)
        if idx.size == 0:
            break
        dgam = f_tr[idx][:, act.rows] @ act.inverse.T      # (ni, k)
        s_new = s_tr[idx] - dgam @ act.flow.T
        viol = np.maximum(_full_yield(material, s_new.max(axis=1), s_new.min(axis=1)),
                          -two_g * dgam.min(axis=1))
        ok = viol <= tol[idx]
        good = idx[ok]
        s[good] = s_new[ok]
        Dep[good] = act.tangent
        code[good] = act.code
        deps_p[good] = dgam[ok] @ act.strain.T
        todo[good] = False
        better = (~ok) & (viol < best_violation[idx])
        ib = idx[better]
        best_violation[ib] = viol[better]
        fb_set[ib] = iset
        fb_s[ib] = s_new[better]
        fb_deps[ib] = dgam[better] @ act.strain.T
    # Apex: all six Mohr-Coulomb planes meet at sigma_i = -c cot(phi), so its flow cone is not the
    # one of the three sextant planes; it is the return wherever no other set is (de Souza Neto
    # Box 8.5). It is admissible only if a tension cut-off does not remove it (sigma_t = c cot phi).
    apex = material.apex_tension
    if np.isfinite(apex) and (material.tension_cutoff is None or material.tension_cutoff >= apex):
        idx = np.flatnonzero(todo)
        s[idx] = -apex
        Dep[idx] = 0.0
        code[idx] = APEX
        deps_p[idx] = np.linalg.solve(material.principal_elastic_matrix(), (s_tr[idx] + apex).T).T
        todo[idx] = False
    left = np.flatnonzero(todo)
    # not expected (the tests assert zero): keep the least-violating set, finite and nearly admissible
    for i in left:
        act = sets[fb_set[i]]
        s[i], Dep[i], code[i], deps_p[i] = fb_s[i], act.tangent, act.code, fb_deps[i]
    return s, Dep, code, deps_p, int(left.size)


def return_map(material: MohrCoulomb, stress_trial) -> ReturnMapResult:
    """Return the trial stress to the Mohr-Coulomb surface; consistent tangent included.

    Parameters
    ----------
    material : MohrCoulomb
    stress_trial : array_like, shape (4, ...)
        Elastic trial stress (xx, yy, zz, xy) [Pa], compression positive.

    Returns
    -------
    ReturnMapResult
    """
    st = np.asarray(stress_trial, dtype=float)
    shape = st.shape[1:]
    st = st.reshape(4, -1)
    n = st.shape[1]
    G = material.shear_modulus
    # in-plane spectral decomposition: sigma_A = p + R along n_A = (cos t, sin t)
    p = 0.5 * (st[0] + st[1])
    R_tr = np.hypot(0.5 * (st[0] - st[1]), st[3])
    theta = 0.5 * np.arctan2(st[3], 0.5 * (st[0] - st[1]))
    cs, sn = np.cos(theta), np.sin(theta)
    unsorted = np.stack([p + R_tr, p - R_tr, st[2]], axis=1)          # (n, 3): A, B, z
    perm = np.argsort(-unsorted, axis=1, kind="stable")              # sorted i <- unsorted perm[i]
    s_sorted = np.take_along_axis(unsorted, perm, axis=1)
    s_ret, Dep_s, code, deps_sorted, unresolved = _principal_return(material, s_sorted)

    rows = np.arange(n)[:, None]
    s_u = np.empty_like(unsorted)
    s_u[rows, perm] = s_ret
    de_u = np.empty_like(unsorted)
    de_u[rows, perm] = deps_sorted
    Dep_u = np.empty_like(Dep_s)
    for i in range(3):
        for j in range(3):
            Dep_u[np.arange(n), perm[:, i], perm[:, j]] = Dep_s[:, i, j]

    c2, s2, csn = cs * cs, sn * sn, cs * sn
    M_A = np.stack([c2, s2, csn], axis=1)            # (n, 3)
    M_B = np.stack([s2, c2, -csn], axis=1)
    spin = np.stack([-csn, csn, 0.5 * (c2 - s2)], axis=1)

    def rebuild(vals):
        return np.stack([vals[:, 0] * c2 + vals[:, 1] * s2, vals[:, 0] * s2 + vals[:, 1] * c2,
                         vals[:, 2], (vals[:, 0] - vals[:, 1]) * csn])

    stress = rebuild(s_u)
    deps_p = rebuild(de_u)
    # tangent
    M = np.stack([M_A, M_B], axis=1)                 # (n, 2, 3)
    C = np.einsum("nai,nab,nbj->nij", M, Dep_u[:, :2, :2], M)
    dsig = s_u[:, 0] - s_u[:, 1]
    small = 2.0 * R_tr <= 1e-12 * (np.abs(unsorted).max(axis=1) + material.c + 1e-300)
    ratio = np.where(small,
                     0.5 * (Dep_u[:, 0, 0] - Dep_u[:, 0, 1] - Dep_u[:, 1, 0] + Dep_u[:, 1, 1]),
                     dsig * 2.0 * G / np.where(small, 1.0, 2.0 * R_tr))
    C += 2.0 * ratio[:, None, None] * spin[:, :, None] * spin[:, None, :]
    elastic = code == ELASTIC
    C[elastic] = material.elastic_matrix()
    stress[:, elastic] = st[:, elastic]
    deps_p[:, elastic] = 0.0
    gamma_p = np.where(elastic, 0.0, deps_sorted.max(axis=1) - deps_sorted.min(axis=1))
    return ReturnMapResult(
        stress=stress.reshape((4,) + shape),
        tangent=np.moveaxis(C, 0, -1).reshape((3, 3) + shape),
        region=code.reshape(shape),
        plastic_strain_increment=deps_p.reshape((4,) + shape),
        plastic_shear_increment=gamma_p.reshape(shape),
        unresolved=unresolved,
    )
