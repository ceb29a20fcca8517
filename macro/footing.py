r"""Prandtl strip footing on a weightless Mohr-Coulomb layer (verification 2).

Smooth rigid strip footing of width :math:`B = 2b` pressed into a weightless
layer (plane strain) with a surcharge :math:`q` beside it. The collapse pressure
(Prandtl 1920, Reissner 1924) is

.. math::

    q_u = c\,N_c + q\,N_q,\qquad N_q = e^{\pi\tan\phi}\tan^2(45^\circ+\phi/2),\qquad
    N_c = (N_q - 1)\cot\phi \;(= 2 + \pi \text{ for } \phi \to 0),

exact for associated flow (:math:`\psi = \phi`). By symmetry half the layer is
modelled: ``x`` in [0, W], ``y`` in [0, D] (top at ``y = D``); ``u_x = 0`` on
``x = 0`` and ``x = W``, ``u = 0`` at the bottom, ``u_y = -delta`` on the footing
``x <= b`` (``u_x`` free: smooth). The mesh is graded towards the footing edge.
The finite elements converge to :math:`q_u` from above.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .assembly import vector_p2_basis
from .materials import MohrCoulomb
from .mesh import facets_where, geometric, rectangle, select_dofs
from .solver import NewtonSettings, Solver, traction_load

__all__ = ["bearing_capacity_factors", "prandtl_extent", "FootingResult", "strip_footing"]


def bearing_capacity_factors(phi: float) -> tuple[float, float]:
    """Prandtl-Reissner ``(N_c, N_q)`` for the friction angle ``phi`` [deg] (``N_c = 2 + pi`` at 0)."""
    if not 0.0 <= phi < 90.0:
        raise ValueError(f"phi = {phi!r} deg is outside the allowed range [0, 90)")
    if phi == 0.0:
        return 2.0 + math.pi, 1.0
    t = math.tan(math.radians(phi))
    Nq = math.exp(math.pi * t) * math.tan(math.radians(45.0 + 0.5 * phi)) ** 2
    return (Nq - 1.0) / t, Nq


@dataclass(frozen=True)
class FootingResult:
    """Footing pressure against settlement and the collapse pressure.

    Attributes: ``settlement`` [m], ``pressure`` [Pa] (mean pressure under the footing),
    ``q_limit`` [Pa] (last step), ``N_c`` (FE: (q_limit - q N_q) / c),
    ``N_c_exact``, ``relative_error``, ``ndofs``, ``completed``, ``iterations``,
    ``cutbacks``, ``loose_steps``, ``wall_time`` [s].
    """

    settlement: np.ndarray
    pressure: np.ndarray
    q_limit: float
    N_c: float
    N_c_exact: float
    relative_error: float
    ndofs: int
    completed: bool
    iterations: int
    cutbacks: int
    loose_steps: int
    wall_time: float


def prandtl_extent(phi: float, half_width: float = 1.0) -> tuple[float, float]:
    r"""Reach of the Prandtl mechanism from the footing centre: (x extent, radius of the fan end) [m].

    :math:`r_0 = b/\cos(45^\circ+\phi/2)`, :math:`r_1 = r_0 e^{(\pi/2)\tan\phi}`,
    :math:`x = b + 2 r_1\cos(45^\circ - \phi/2)` (3b for phi = 0).
    """
    r0 = half_width / math.cos(math.radians(45.0 + 0.5 * phi))
    r1 = r0 * math.exp(0.5 * math.pi * math.tan(math.radians(phi)))
    return half_width + 2.0 * r1 * math.cos(math.radians(45.0 - 0.5 * phi)), r1


def strip_footing(material: MohrCoulomb, n: int = 8, surcharge: float = 0.0, half_width: float = 1.0,
                  width: float | None = None, depth: float | None = None, grading: float = 8.0,
                  settlement: float | None = None, n_steps: int = 20,
                  settings: NewtonSettings | None = None) -> FootingResult:
    """Run the half-model footing; ``n`` elements under the footing width ``b`` sets the mesh.

    Parameters
    ----------
    material : MohrCoulomb
        Needs ``c > 0`` (N_c is the cohesion factor).
    n : int
        Mesh density: ``n`` elements under the footing (``b``), ``n (W - b) / 2b`` beside it and
        ``n D / 2b`` over the depth, sizes graded geometrically (largest/smallest = ``grading``)
        towards the footing edge ``x = b`` and the surface; a node sits at the edge.
    surcharge : float
        q beside the footing [Pa].
    width, depth : float, optional
        Half-model size [m]; default 1.4 times the reach of the Prandtl mechanism, at least 5 b.
    settlement : float, optional
        Final footing displacement [m]; default ``30 b q_u / E``.
    """
    if material.c <= 0:
        raise ValueError(f"c = {material.c!r} Pa: the footing check of N_c needs c > 0")
    tic = time.perf_counter()
    b = half_width
    Nc, Nq = bearing_capacity_factors(material.phi)
    extent, r1 = prandtl_extent(material.phi, b)
    width = max(5.0 * b, 1.4 * extent) if width is None else width
    depth = max(5.0 * b, 1.4 * r1) if depth is None else depth
    if settlement is None:
        settlement = 30.0 * b * (material.c * Nc + surcharge * Nq) / material.E
    n_in = max(1, int(n))
    n_out = max(2, int(round(n * (width - b) / b / 2)))
    ny = max(2, int(round(n * depth / b / 2)))
    x = np.concatenate([b - geometric(b, n_in, min(grading, 2.0))[::-1],
                        b + geometric(width - b, n_out, grading)[1:]])
    y = depth - geometric(depth, ny, grading)[::-1]
    mesh = rectangle(width, depth, x.size - 1, ny, x=x, y=y)
    basis = vector_p2_basis(mesh)
    tol = 1e-9 * max(width, depth)
    sides_x = select_dofs(basis, lambda x, y: (np.abs(x) < tol) | (np.abs(x - width) < tol), component=0)
    bottom = select_dofs(basis, lambda x, y: np.abs(y) < tol)
    footing = select_dofs(basis, lambda x, y: (np.abs(y - depth) < tol) & (x <= b + tol), component=1)
    solver = Solver(basis, material, np.concatenate([sides_x, bottom, footing]), settings=settings)
    f_q = np.zeros(basis.N)
    if surcharge:
        f_q = traction_load(basis, facets_where(mesh, lambda x, y: (np.abs(y - depth) < tol) & (x > b)),
                            (0.0, -surcharge))
    values = np.zeros(basis.N)

    def prescribed(delta):
        values[footing] = -delta
        return values[solver.dirichlet]

    s_list, p_list = [], []

    def monitor(t, s):
        s_list.append(t * settlement)
        p_list.append(-s.reaction(footing) / b)

    paths = []
    if surcharge:
        # the surcharge first, with the rigid footing held in place; then the footing is pushed
        # (the collapse pressure of perfect plasticity does not depend on this path)
        paths.append(solver.solve_path(lambda t: prescribed(0.0), lambda t: t * f_q, 1))
    paths.append(solver.solve_path(lambda t: prescribed(t * settlement), lambda t: f_q, n_steps, monitor))
    p = np.array(p_list)
    q_lim = float(p[-1]) if p.size else float("nan")
    Nc_fe = (q_lim - surcharge * Nq) / material.c
    return FootingResult(np.array(s_list), p, q_lim, Nc_fe, Nc, (Nc_fe - Nc) / Nc, basis.N,
                         all(pp.completed for pp in paths), sum(pp.iterations for pp in paths),
                         sum(pp.cutbacks for pp in paths), sum(pp.loose_steps for pp in paths),
                         time.perf_counter() - tic)
