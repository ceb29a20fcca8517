r"""Incremental Newton solver for plane-strain Mohr-Coulomb boundary value problems.

Load (displacement or traction) stepping in a load factor :math:`t\in[0,1]` per
stage, with for each step

* a tangent predictor: :math:`K_n\,\Delta u = f_{ext}(t_{n+1}) - f_{int}(\sigma_n)`
  with the prescribed increment on the Dirichlet dofs (``condense(..., x=...)``);
* full Newton with the consistent tangent of :mod:`macro.return_mapping`,
  :math:`K(C + \eta D_e)\,\delta u = r`, where the small :math:`\eta D_e`
  (default :math:`\eta = 10^{-6}`) regularises the singular tangent at steady
  perfectly plastic flow and at the apex. It enters the Newton matrix only, never
  the residual, so the converged answer is unchanged;
* a backtracking line search on :math:`\lVert r\rVert`;
* convergence when :math:`\lVert r_{free}\rVert / \max(\lVert f_{ext}\rVert,
  \lVert f_{int}\rVert, F_{max}) \le` ``rtol``, :math:`F_{max}` the largest committed
  :math:`\lVert f_{int}\rVert` of the run (so that unloading to zero, e.g. to the apex
  of a cohesionless material, still has a meaningful scale);
* when Newton stagnates (points cycling between elastic and plastic states next to
  the band, typical of non-associated flow), initial-stiffness iterations
  :math:`u \leftarrow u + K_e^{-1} r` with the once-factorised elastic matrix
  (Zienkiewicz, Valliappan & King 1969; slow but steady) bring the residual to
  ``switch``, then Newton finishes (measured: 2 iterations from 1e-4 to 1e-10);
* a displacement-controlled step that still does not converge but whose best residual
  is below ``rtol_loose`` is accepted as "loose" and counted (never a load-controlled
  step: past a limit load that would accept unbalanced loads); any other failure (no
  convergence, a non-finite value) halves the step (cut-back) and retries.
  The residual is the total one, so a loose step's imbalance is corrected by the next.

If the cut-backs run out (no equilibrium: the load is past the limit load under
load control), the path stops at the last converged load factor and reports
``completed = False``; nothing is raised and no non-finite value is committed.
Periodic constraints are imposed by a dof map :math:`u = T u_r`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, LinearForm, FacetBasis, condense, solve

from .assembly import Kinematics
from .materials import MohrCoulomb
from .return_mapping import update

__all__ = ["NewtonSettings", "StepRecord", "PathResult", "QuadratureState", "Solver", "traction_load"]


@dataclass(frozen=True)
class NewtonSettings:
    """Newton and step-control settings.

    Parameters
    ----------
    rtol : float
        Relative residual for convergence.
    rtol_loose : float
        A step whose best residual is below this is accepted as "loose" (counted).
    max_iterations : int
        Newton iterations per attempt.
    line_search : int
        Maximum halvings of the Newton update in the line search.
    max_cutbacks : int
        Maximum consecutive step halvings before the path stops.
    regularisation : float
        eta in the Newton matrix K(C + eta De).
    stagnation : int
        Newton stops when the best residual of its last ``stagnation`` iterations is not below
        half the best before them (elastic/plastic cycling, typical of psi < phi).
    initial_stiffness : int
        Maximum initial-stiffness iterations per phase after a stagnating Newton (0: none).
    switch : float
        Residual at which the initial-stiffness phase hands back to Newton.
    """

    rtol: float = 1e-8
    rtol_loose: float = 1e-3
    max_iterations: int = 25
    line_search: int = 4
    max_cutbacks: int = 10
    regularisation: float = 1e-6
    stagnation: int = 8
    initial_stiffness: int = 300
    switch: float = 1e-4

    def __post_init__(self):
        for name in ("rtol", "rtol_loose", "regularisation", "switch"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r} is outside the allowed range [0, inf)")
        if self.rtol_loose < self.rtol:
            raise ValueError(f"rtol_loose = {self.rtol_loose!r} must be >= rtol = {self.rtol!r}")
        for name in ("max_iterations", "line_search", "max_cutbacks", "stagnation", "initial_stiffness"):
            v = getattr(self, name)
            if int(v) != v or v < 0:
                raise ValueError(f"{name} = {v!r} must be a non-negative integer")


@dataclass
class StepRecord:
    """Convergence record of one accepted step."""

    load_factor: float
    step: float
    iterations: int
    residual_norms: list
    status: str          # "converged" or "loose"
    cutbacks: int        # halvings spent on the way to this step
    wall_time: float
    initial_stiffness_iterations: int = 0


@dataclass
class PathResult:
    """Outcome of one load stage."""

    completed: bool
    load_factor: float                 # last converged load factor of the stage
    records: list = field(default_factory=list)
    failed_attempts: list = field(default_factory=list)

    @property
    def iterations(self) -> int:
        return sum(r.iterations for r in self.records)

    @property
    def cutbacks(self) -> int:
        return len(self.failed_attempts)

    @property
    def initial_stiffness_iterations(self) -> int:
        return sum(r.initial_stiffness_iterations for r in self.records)

    @property
    def loose_steps(self) -> int:
        return sum(r.status == "loose" for r in self.records)


@dataclass
class QuadratureState:
    """History at the quadrature points (compression positive)."""

    stress: np.ndarray            # (4, nel, nqp) xx, yy, zz, xy [Pa]
    plastic_strain: np.ndarray    # (4, nel, nqp) tensor components [-]
    plastic_shear: np.ndarray     # (nel, nqp) accumulated plastic shear strain [-]
    region: np.ndarray            # (nel, nqp) last return-map region code
    tangent: np.ndarray           # (3, 3, nel, nqp) last consistent tangent [Pa]

    @classmethod
    def initial(cls, material: MohrCoulomb, nel: int, nqp: int) -> "QuadratureState":
        De = material.elastic_matrix()
        return cls(np.zeros((4, nel, nqp)), np.zeros((4, nel, nqp)), np.zeros((nel, nqp)),
                   np.zeros((nel, nqp), dtype=np.int64),
                   np.broadcast_to(De[:, :, None, None], (3, 3, nel, nqp)).copy())


def traction_load(basis: Basis, facets: np.ndarray, traction) -> np.ndarray:
    """Load vector [N/m] of a uniform traction vector ``(t_x, t_y)`` [Pa] on ``facets``.

    The traction is the force per area acting on the body (a compressive normal
    stress ``sigma`` on a lid with outward normal +y is ``(0, -sigma)``).
    """
    tx, ty = float(traction[0]), float(traction[1])
    fb = FacetBasis(basis.mesh, basis.elem, facets=facets, intorder=4)

    @LinearForm
    def load(v, w):
        return tx * v[0] + ty * v[1]

    return load.assemble(fb)


class Solver:
    """Quasi-static elastic-perfectly plastic solver on a vector scikit-fem basis.

    Parameters
    ----------
    basis : skfem.Basis
        Vector basis (e.g. :func:`macro.assembly.vector_p2_basis`).
    material : MohrCoulomb
    dirichlet : array_like of int
        Dofs with prescribed displacement (full numbering).
    periodic : tuple (slaves, masters) of int arrays, optional
        ``u[slave] = u[master]``.
    settings : NewtonSettings, optional
    """

    def __init__(self, basis: Basis, material: MohrCoulomb, dirichlet, periodic=None,
                 settings: NewtonSettings | None = None):
        self.basis = basis
        self.material = material
        self.settings = settings or NewtonSettings()
        self.kin = Kinematics(basis)
        N = basis.N
        nel, nqp = basis.dx.shape
        self.dirichlet = np.unique(np.asarray(dirichlet, dtype=np.int64))
        self._red = np.arange(N)
        if periodic is not None:
            slaves, masters = (np.asarray(a, dtype=np.int64) for a in periodic)
            owner = np.arange(N)
            owner[slaves] = masters
            for _ in range(4):                      # resolve chains (corner dofs)
                owner = owner[owner]
            keep = np.unique(owner)
            red_index = -np.ones(N, dtype=np.int64)
            red_index[keep] = np.arange(keep.size)
            self._red = red_index[owner]
        self.n_reduced = int(self._red.max()) + 1
        self._red_first = np.unique(self._red, return_index=True)[1]   # a full dof of each reduced dof
        self._T = sp.csr_matrix((np.ones(N), (np.arange(N), self._red)), shape=(N, self.n_reduced))
        self._D = np.unique(self._red[self.dirichlet])
        self._free = np.setdiff1d(np.arange(self.n_reduced), self._D)
        self.u = np.zeros(N)
        self.state = QuadratureState.initial(material, nel, nqp)
        self.f_int = np.zeros(N)
        De = material.elastic_matrix()
        self._K_elastic = self.kin.stiffness(np.broadcast_to(De[:, :, None, None], (3, 3, nel, nqp)))
        self.return_map_unresolved = 0
        self._lu = None
        self._force_scale = 0.0   # largest force norm committed so far (floor of the residual scale)
        self.history: list[PathResult] = []

    # --- reduced-space helpers -------------------------------------------
    def _reduce(self, r: np.ndarray) -> np.ndarray:
        return np.bincount(self._red, weights=r, minlength=self.n_reduced)

    def _reduce_matrix(self, K: sp.spmatrix) -> sp.csr_matrix:
        if self.n_reduced == self.basis.N:
            return K
        return (self._T.T @ K @ self._T).tocsr()

    def _newton_matrix(self, tangent: np.ndarray) -> sp.csr_matrix:
        K = self.kin.stiffness(tangent)
        if self.settings.regularisation > 0:
            K = K + self.settings.regularisation * self._K_elastic
        return self._reduce_matrix(K)

    def _evaluate(self, u: np.ndarray, f_ext: np.ndarray):
        deps = self.kin.strain(u - self.u)
        res = update(self.material, self.state.stress, deps)
        f_int = self.kin.internal_force(res.stress)
        r = self._reduce(f_ext - f_int)
        r[self._D] = 0.0
        scale = max(np.linalg.norm(f_ext), np.linalg.norm(f_int), self._force_scale, 1e-300)
        norm = np.linalg.norm(r) / scale
        if not np.isfinite(norm) or not np.all(np.isfinite(res.stress)):
            norm = np.inf
        return res, f_int, r, norm

    # --- one step -----------------------------------------------------------
    def _elastic_lu(self):
        """LU factors of the free-free elastic matrix (constant; factorised once)."""
        if self._lu is None:
            Ke = self._reduce_matrix(self._K_elastic)
            self._lu = spla.splu(Ke[self._free][:, self._free].tocsc())
        return self._lu

    def _newton(self, ur, f_ext, norms, best, max_iterations):
        """Newton iterations with line search from ``ur``; stops on convergence or stagnation."""
        s = self.settings
        start = len(norms)
        for it in range(max_iterations + 1):
            res, f_int, r, norm = self._evaluate(ur[self._red], f_ext)
            norms.append(norm)
            if best[0] is None or norm < best[0][0]:
                best[0] = (norm, ur, res, f_int)
            own = norms[start:]
            if norm <= s.rtol or not np.isfinite(norm) or it == max_iterations:
                break
            if it >= s.stagnation and min(own[-s.stagnation:]) > 0.5 * min(own[:-s.stagnation]):
                break   # stagnating (elastic/plastic cycling)
            K = self._newton_matrix(res.tangent)
            with np.errstate(all="ignore"):
                d = solve(*condense(K, r, D=self._D))
            if not np.all(np.isfinite(d)):
                break
            alpha, chosen = 1.0, None
            for _ in range(s.line_search + 1):
                _, _, _, n_trial = self._evaluate((ur + alpha * d)[self._red], f_ext)
                if chosen is None or n_trial < chosen[1]:
                    chosen = (alpha, n_trial)
                if n_trial < norm:
                    break
                alpha *= 0.5
            # no decrease at all: take the full step (the best iterate is kept anyway)
            ur = ur + (chosen[0] if chosen[1] < norm else 1.0) * d
        return len(norms) - start - 1

    def _initial_stiffness(self, ur, f_ext, norms, best, target):
        """Initial-stiffness iterations ``u += K_e^-1 r`` (Zienkiewicz et al. 1969) down to ``target``."""
        lu = self._elastic_lu()
        start = len(norms)
        for it in range(self.settings.initial_stiffness + 1):
            res, f_int, r, norm = self._evaluate(ur[self._red], f_ext)
            norms.append(norm)
            if best[0] is None or norm < best[0][0]:
                best[0] = (norm, ur, res, f_int)
            if norm <= target or not np.isfinite(norm) or it == self.settings.initial_stiffness:
                break
            ur = ur.copy()
            ur[self._free] += lu.solve(r[self._free])
        return len(norms) - start - 1

    def _attempt(self, u_D: np.ndarray, f_ext: np.ndarray):
        """One step: predictor, Newton; on stagnation initial stiffness to ``switch``, Newton again."""
        s = self.settings
        x = np.zeros(self.n_reduced)
        x[self._red[self.dirichlet]] = u_D - self.u[self.dirichlet]
        r0 = self._reduce(f_ext - self.f_int)
        K = self._newton_matrix(self.state.tangent)
        with np.errstate(all="ignore"):
            ur = self.u[self._red_first] + solve(*condense(K, r0, x=x, D=self._D))
        if not np.all(np.isfinite(ur)):
            ur = self.u[self._red_first] + x
        norms, best = [], [None]
        counts = {"newton": self._newton(ur, f_ext, norms, best, s.max_iterations), "initial_stiffness": 0}
        if best[0][0] > s.rtol and s.initial_stiffness > 0 and np.isfinite(best[0][0]):
            counts["initial_stiffness"] += self._initial_stiffness(best[0][1], f_ext, norms, best, s.switch)
            if best[0][0] > s.rtol:
                counts["newton"] += self._newton(best[0][1], f_ext, norms, best, s.max_iterations)
            if best[0][0] > s.rtol:
                counts["initial_stiffness"] += self._initial_stiffness(best[0][1], f_ext, norms, best, s.rtol)
        norm, ur, res, f_int = best[0]
        # A load-controlled step (no prescribed increment) is never accepted loose: near a limit
        # load an unbalanced residual would let the applied load exceed what the material carries.
        load_controlled = not np.any(x)
        if norm <= s.rtol:
            status = "converged"
        elif norm <= s.rtol_loose and not load_controlled:
            status = "loose"
        else:
            return None, norms, counts
        return (ur[self._red], res, f_int, status), norms, counts

    def _commit(self, u, res, f_int):
        st = self.state
        st.stress = res.stress
        st.plastic_strain = st.plastic_strain + res.plastic_strain_increment
        st.plastic_shear = st.plastic_shear + res.plastic_shear_increment
        st.region = res.region
        st.tangent = res.tangent
        self.u = u
        self.f_int = f_int
        self._force_scale = max(self._force_scale, float(np.linalg.norm(f_int)))
        self.return_map_unresolved += res.unresolved

    # --- a load stage -----------------------------------------------------
    def solve_path(self, prescribed: Callable[[float], np.ndarray],
                   external: Callable[[float], np.ndarray], n_steps: int,
                   monitor: Callable[[float, "Solver"], None] | None = None) -> PathResult:
        """Step the load factor from 0 to 1 in ``n_steps`` nominal steps (with cut-backs).

        Parameters
        ----------
        prescribed : callable t -> ndarray
            Displacements [m] of the Dirichlet dofs (in the order of ``self.dirichlet``).
        external : callable t -> ndarray
            External force vector [N/m] (full numbering).
        n_steps : int
            Nominal number of steps.
        monitor : callable (t, solver), optional
            Called after each accepted step (record reactions, profiles, ...).
        """
        if int(n_steps) != n_steps or n_steps < 1:
            raise ValueError(f"n_steps = {n_steps!r} must be a positive integer")
        s = self.settings
        dt_nominal = 1.0 / n_steps
        dt, t, halvings = dt_nominal, 0.0, 0
        result = PathResult(completed=False, load_factor=0.0)
        while t < 1.0 - 1e-12:
            dt = min(dt, 1.0 - t)
            t1 = t + dt
            tic = time.perf_counter()
            out, norms, counts = self._attempt(np.asarray(prescribed(t1), float),
                                               np.asarray(external(t1), float))
            if out is None:
                result.failed_attempts.append({"load_factor": t1, "step": dt, "residual_norms": norms,
                                               **counts})
                halvings += 1
                if halvings > s.max_cutbacks:
                    break
                dt *= 0.5
                continue
            u, res, f_int, status = out
            self._commit(u, res, f_int)
            result.records.append(StepRecord(t1, dt, counts["newton"], norms, status, halvings,
                                             time.perf_counter() - tic, counts["initial_stiffness"]))
            t = t1
            result.load_factor = t
            dt = min(2.0 * dt, dt_nominal)   # grow back towards the nominal step after cut-backs
            halvings = 0
            if monitor is not None:
                monitor(t, self)
        result.completed = t >= 1.0 - 1e-12
        self.history.append(result)
        return result

    def reaction(self, dofs) -> float:
        """Sum of the internal forces [N/m] at ``dofs`` (the reaction at prescribed dofs)."""
        return float(np.sum(self.f_int[np.asarray(dofs, dtype=np.int64)]))
