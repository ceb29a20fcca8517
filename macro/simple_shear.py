r"""Homogeneous plane-strain simple shear of a periodic layer (verification 1).

A layer of width ``L`` and height ``H``, periodic in x, bottom fixed, top
displaced by :math:`u_x = \gamma H` with a constant normal traction
:math:`\sigma` (Pa, compression positive) and free vertical displacement. The
horizontal plane is a zero-extension plane, so the limit shear stress is Davis'
value (Davis 1968)

.. math::

    \tau_{lim} = (\sigma + c\cot\phi)\,\frac{\sin\phi\cos\psi}{1-\sin\phi\sin\psi}.

The exact field is homogeneous (linear u), so the mesh size does not matter; the
only errors are not having sheared far enough (the stress approaches the limit
while the principal axes rotate) and the step size.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .assembly import vector_p2_basis
from .materials import MohrCoulomb
from .mesh import facets_where, periodic_pairs, rectangle, select_dofs
from .solver import NewtonSettings, PathResult, Solver, traction_load

__all__ = ["SimpleShearResult", "ShearLayer", "simple_shear"]


@dataclass(frozen=True)
class SimpleShearResult:
    """Shear stress on the horizontal plane against shear strain.

    Attributes: ``gamma`` [-] and ``tau`` [Pa] per accepted step, ``tau_limit`` (the
    last value) [Pa], ``tau_davis`` [Pa], ``relative_error``, ``ndofs``, the
    convergence ``paths`` (consolidation, shear), ``wall_time`` [s].
    """

    gamma: np.ndarray
    tau: np.ndarray
    tau_limit: float
    tau_davis: float
    relative_error: float
    ndofs: int
    paths: tuple
    wall_time: float
    completed: bool


class ShearLayer:
    """The periodic layer as a sequence of load stages (normal stress, shear strain or traction).

    Parameters
    ----------
    material : MohrCoulomb
    nx, ny : int
        Elements along x and y (two triangles per rectangle).
    length, height : float
        Layer size [m].
    shear_control : {"displacement", "traction"}
        Drive the top by ``u_x = gamma H`` or by a shear traction ``tau`` [Pa].
    """

    def __init__(self, material: MohrCoulomb, nx: int = 2, ny: int = 2, length: float = 1.0,
                 height: float = 1.0, shear_control: str = "displacement",
                 settings: NewtonSettings | None = None):
        if shear_control not in ("displacement", "traction"):
            raise ValueError(f"shear_control = {shear_control!r} must be 'displacement' or 'traction'")
        self.material, self.length, self.height = material, length, height
        mesh = rectangle(length, height, nx, ny)
        basis = vector_p2_basis(mesh)
        tol = 1e-9 * max(length, height)
        bottom = select_dofs(basis, lambda x, y: np.abs(y) < tol)
        self.top_x = select_dofs(basis, lambda x, y: np.abs(y - height) < tol, component=0)
        dirichlet = np.concatenate([bottom, self.top_x]) if shear_control == "displacement" else bottom
        self.solver = Solver(basis, material, dirichlet, periodic=periodic_pairs(basis, length),
                             settings=settings)
        top = facets_where(mesh, lambda x, y: np.abs(y - height) < tol)
        self._unit_normal = traction_load(basis, top, (0.0, -1.0))   # sigma = 1 Pa (compression)
        self._unit_shear = traction_load(basis, top, (1.0, 0.0))     # tau = 1 Pa along +x
        self.control = shear_control
        self.sigma, self.gamma, self.tau_applied = 0.0, 0.0, 0.0
        self._values = np.zeros(basis.N)

    @property
    def ndofs(self) -> int:
        return int(self.solver.basis.N)

    def _prescribed(self, gamma):
        self._values[self.top_x] = gamma * self.height
        return self._values[self.solver.dirichlet]

    def _external(self, sigma, tau):
        return sigma * self._unit_normal + tau * self._unit_shear

    def shear_stress(self) -> float:
        r"""tau on the horizontal plane [Pa] carried by the layer.

        Displacement control: the top's shear reaction over L. Traction control: the
        area average of the shear stress, :math:`-\langle\sigma_{xy}\rangle` (positive
        along +x in the compression-positive convention), i.e. what the material carries,
        not the applied traction.
        """
        if self.control == "traction":
            kin = self.solver.kin
            return -kin.integrate(self.solver.state.stress[3]) / kin.integrate(np.ones_like(kin.dx))
        return self.solver.reaction(self.top_x) / self.length

    def normal_stress(self, sigma: float, n_steps: int = 1, monitor=None) -> PathResult:
        """Change the normal stress on the top linearly to ``sigma`` [Pa] (shear held)."""
        s0, g, tau = self.sigma, self.gamma, self.tau_applied
        path = self.solver.solve_path(lambda t: self._prescribed(g),
                                      lambda t: self._external(s0 + t * (sigma - s0), tau), n_steps, monitor)
        self.sigma = s0 + path.load_factor * (sigma - s0)
        return path

    def shear(self, gamma: float, n_steps: int, monitor=None) -> PathResult:
        """Displacement control: shear strain to ``gamma`` [-] at constant normal stress."""
        if self.control != "displacement":
            raise ValueError("shear(gamma) needs shear_control = 'displacement'")
        g0, sigma = self.gamma, self.sigma
        path = self.solver.solve_path(lambda t: self._prescribed(g0 + t * (gamma - g0)),
                                      lambda t: self._external(sigma, 0.0), n_steps, monitor)
        self.gamma = g0 + path.load_factor * (gamma - g0)
        return path

    def shear_traction(self, tau: float, n_steps: int, monitor=None) -> PathResult:
        """Load control: shear traction to ``tau`` [Pa]. Past the limit the path stops at the
        last equilibrium (``completed = False``); :attr:`tau_applied` is then the limit reached."""
        if self.control != "traction":
            raise ValueError("shear_traction(tau) needs shear_control = 'traction'")
        t0, sigma = self.tau_applied, self.sigma
        path = self.solver.solve_path(lambda t: self._prescribed(0.0),
                                      lambda t: self._external(sigma, t0 + t * (tau - t0)), n_steps, monitor)
        self.tau_applied = t0 + path.load_factor * (tau - t0)
        return path


def simple_shear(material: MohrCoulomb, sigma: float, gamma_max: float = 0.5, n_steps: int = 25,
                 nx: int = 2, ny: int = 2, length: float = 1.0, height: float = 1.0,
                 settings: NewtonSettings | None = None) -> SimpleShearResult:
    """Run the periodic simple-shear layer (displacement control); see the module docstring.

    Parameters
    ----------
    material : MohrCoulomb
    sigma : float
        Normal stress on the top [Pa], compression positive.
    gamma_max : float
        Final shear strain [-].
    n_steps : int
        Nominal shear steps (the normal load is applied in one step first).
    nx, ny : int
        Elements along x and y.
    """
    tic = time.perf_counter()
    layer = ShearLayer(material, nx, ny, length, height, settings=settings)
    gammas, taus = [], []

    def monitor(t, s):
        gammas.append(t * gamma_max)
        taus.append(layer.shear_stress())

    p1 = layer.normal_stress(sigma, 1)
    p2 = layer.shear(gamma_max, n_steps, monitor)
    tau = np.array(taus)
    tau_lim = float(tau[-1]) if tau.size else float("nan")
    exact = float(material.davis_shear_strength(sigma))
    return SimpleShearResult(np.array(gammas), tau, tau_lim, exact, (tau_lim - exact) / exact,
                             layer.ndofs, (p1, p2), time.perf_counter() - tic,
                             p1.completed and p2.completed)
