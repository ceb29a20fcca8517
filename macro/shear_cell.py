r"""Split-box (Jenike-like) shear cell at continuum scale.

Plane strain, box ``[0, L] x [0, H]`` split at the ring gap :math:`y_g = H/2`:

* lower ring: bottom fixed (:math:`u = 0`), side walls :math:`u_x = 0` below the gap;
* upper ring and rough lid: :math:`u_x = \delta` on the side walls above the gap and on
  the lid; the lid carries the constant normal traction :math:`\sigma` [Pa]
  (compression positive) with free vertical displacement;
* side-wall dofs inside the gap (:math:`|y - y_g| \le g/2`, at least the nodes at
  :math:`y_g`) are free. Walls are frictionless in y.

First the normal stress is applied (:math:`\delta = 0`), then :math:`\delta` is
stepped to ``displacement``. Outputs (per unit out-of-plane thickness): the shear
force :math:`F(\delta)` [N/m] (reaction of the upper ring and lid), the shear
stress on the shear plane :math:`\tau = F/L` [Pa], its limit (last step, with the
peak and the drift over the last 20 % of the displacement), the lid's rise
:math:`\Delta h(\delta)` [m] (mean vertical displacement of the lid nodes from the
end of the normal loading, up positive; at the limit a band of dilatancy angle
:math:`\psi` lifts it by :math:`\tan\psi` per unit of slip), and the shear band
from the x-averaged accumulated plastic shear strain in the central half of the box.

With mesh refinement the box limit approaches the simple-shear (Davis) value
(Potts, Dounias & Vaughan 1987 describe the same behaviour of the central zone).
Measured (``python -m macro.verify``, L = 60, H = 20, delta = 1.5): associated flow
+2.8 %, +1.2 %, -0.35 % at ny = 4, 8, 16; psi = 0 +2.3 %, +0.9 % at ny = 4, 8, with a
non-monotonic tau(delta) (peak 3.7 % above the end value at ny = 8). The shear band is
one element row next to the gap (perfect plasticity has no length scale), so its
width is the mesh's, not a material property.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .assembly import vector_p2_basis
from .materials import MohrCoulomb
from .mesh import facets_where, rectangle, select_dofs
from .solver import NewtonSettings, Solver, traction_load

__all__ = ["SplitBox", "ShearBand", "ShearCellResult", "run_shear_cell", "shear_band_from_profile"]


@dataclass(frozen=True)
class SplitBox:
    """Geometry and mesh of the split box.

    Parameters
    ----------
    length, height : float
        Box size [m] (L, H); the ring gap is at H/2.
    ny : int
        Elements over the height; ``nx = round(ny * length / height)``.
    gap : float
        Width of the ring gap [m] (free side-wall dofs); 0 frees only the nodes at H/2.
    """

    length: float = 3.0
    height: float = 1.0
    ny: int = 4
    gap: float = 0.0

    def __post_init__(self):
        if not (self.length > 0 and self.height > 0):
            raise ValueError(f"box length = {self.length!r} m and height = {self.height!r} m must be > 0")
        if int(self.ny) != self.ny or self.ny < 2 or self.ny % 2:
            raise ValueError(f"ny = {self.ny!r} must be an even integer >= 2 (a mesh line at the gap)")
        if not 0.0 <= self.gap < self.height:
            raise ValueError(f"gap = {self.gap!r} m is outside the allowed range [0, height)")

    @property
    def nx(self) -> int:
        return max(1, int(round(self.ny * self.length / self.height)))

    @property
    def gap_y(self) -> float:
        return 0.5 * self.height


@dataclass(frozen=True)
class ShearBand:
    """Shear band from a plastic-strain profile: centre ``y`` [m], full width at half maximum [m]."""

    centre: float
    width: float
    peak: float            # largest x-averaged plastic shear strain [-]
    y: np.ndarray          # profile abscissa (row centres) [m]
    profile: np.ndarray    # x-averaged plastic shear strain per row [-]


@dataclass
class ShearCellResult:
    """Outputs of :func:`run_shear_cell` (SI units, per unit thickness)."""

    material: MohrCoulomb
    sigma: float
    box: SplitBox
    displacement: np.ndarray          # delta per accepted step [m]
    shear_force: np.ndarray           # F [N/m]
    tau: np.ndarray                   # F / L [Pa]
    tau_limit: float                  # tau at the last step [Pa]
    tau_peak: float
    plateau_drift: float              # relative change of tau over the last 20 % of delta
    tau_davis: float                  # simple-shear (Davis) value of the material at sigma [Pa]
    band: ShearBand
    completed: bool
    ndofs: int
    iterations: int
    cutbacks: int
    loose_steps: int
    wall_time: float
    equilibrium_error: float          # |F_upper + F_lower| / |F_upper| at the end
    records: list = field(repr=False, default_factory=list)
    solver: Solver | None = field(repr=False, default=None)
    lid_rise: np.ndarray | None = field(repr=False, default=None)   # Delta h per step [m]

    def lid_rise_rate(self, fraction: float = 0.2) -> float:
        """d(Delta h)/d(delta) [-]: the slope of the lid's rise against the shear
        displacement over the last ``fraction`` of it (least squares)."""
        late = self.displacement >= (1.0 - fraction) * self.displacement[-1]
        return float(np.polyfit(self.displacement[late], self.lid_rise[late], 1)[0])

    @property
    def relative_error(self) -> float:
        """(tau_limit - tau_davis) / tau_davis."""
        return (self.tau_limit - self.tau_davis) / self.tau_davis

    def summary(self) -> dict:
        """JSON-ready summary (floats and ints only)."""
        return {
            "sigma": self.sigma, "tau_limit": self.tau_limit, "tau_peak": self.tau_peak,
            "tau_davis": self.tau_davis, "relative_error": self.relative_error,
            "plateau_drift": self.plateau_drift, "band_centre": self.band.centre,
            "band_width": self.band.width, "gap_y": self.box.gap_y, "completed": self.completed,
            "ndofs": int(self.ndofs), "iterations": self.iterations, "cutbacks": self.cutbacks,
            "loose_steps": self.loose_steps, "wall_time": self.wall_time,
            "equilibrium_error": self.equilibrium_error,
        }


def shear_band_from_profile(y: np.ndarray, profile: np.ndarray) -> ShearBand:
    """Band centre (profile maximum, refined by a parabola through its neighbours) and FWHM.

    Parameters
    ----------
    y : ndarray
        Row centres [m], increasing.
    profile : ndarray
        Non-negative plastic shear strain per row [-].
    """
    y, g = np.asarray(y, float), np.asarray(profile, float)
    k = int(np.argmax(g))
    peak = float(g[k])
    if peak <= 0.0:
        return ShearBand(float("nan"), float("nan"), 0.0, y, g)
    centre = y[k]
    if 0 < k < len(g) - 1:
        den = g[k - 1] - 2 * g[k] + g[k + 1]
        if den < 0:
            centre = y[k] + 0.5 * (g[k - 1] - g[k + 1]) / den * 0.5 * (y[k + 1] - y[k - 1])
    half = 0.5 * peak
    lo = k
    while lo > 0 and g[lo - 1] >= half:
        lo -= 1
    hi = k
    while hi < len(g) - 1 and g[hi + 1] >= half:
        hi += 1
    y_lo = y[lo] if lo == 0 else np.interp(half, [g[lo - 1], g[lo]], [y[lo - 1], y[lo]])
    y_hi = y[hi] if hi == len(g) - 1 else np.interp(half, [g[hi + 1], g[hi]], [y[hi + 1], y[hi]])
    return ShearBand(float(centre), float(y_hi - y_lo), peak, y, g)


def _band(solver: Solver, box: SplitBox) -> ShearBand:
    mesh = solver.basis.mesh
    centroid = mesh.p[:, mesh.t].mean(axis=1)
    gp = solver.kin.cell_average(solver.state.plastic_shear)
    area = solver.kin.dx.sum(axis=1)
    central = np.abs(centroid[0] - 0.5 * box.length) <= 0.25 * box.length
    edges = np.unique(mesh.p[1])
    row = np.clip(np.searchsorted(edges, centroid[1]) - 1, 0, edges.size - 2)
    w = np.bincount(row[central], weights=area[central], minlength=edges.size - 1)
    s = np.bincount(row[central], weights=(gp * area)[central], minlength=edges.size - 1)
    profile = np.where(w > 0, s / np.where(w > 0, w, 1.0), 0.0)
    return shear_band_from_profile(0.5 * (edges[1:] + edges[:-1]), profile)


def default_displacement(material: MohrCoulomb, sigma: float, box: SplitBox) -> float:
    r"""Shear displacement that reaches the plateau: :math:`20\,\tau_D H / G` [m].

    Measured (ny = 4): at :math:`8\,\tau_D H/G` the Tresca box is still 0.9 % below its
    plateau, at 20 it is within 0.2 %; the associated box drifts by less than 0.2 %.
    """
    return 20.0 * float(material.davis_shear_strength(sigma)) * box.height / material.shear_modulus


def run_shear_cell(material: MohrCoulomb, sigma: float, box: SplitBox | None = None,
                   displacement: float | None = None, n_steps: int = 30,
                   settings: NewtonSettings | None = None, keep_solver: bool = False) -> ShearCellResult:
    """Run the split-box shear test; see the module docstring.

    Parameters
    ----------
    material : MohrCoulomb
    sigma : float
        Normal stress on the lid [Pa], compression positive, >= 0.
    box : SplitBox, optional
    displacement : float, optional
        Final shear displacement [m]; default :func:`default_displacement`.
    n_steps : int
        Nominal number of shear steps (cut-backs add more).
    keep_solver : bool
        Keep the solver (fields for VTK output) in the result.
    """
    sigma = float(sigma)
    if not (np.isfinite(sigma) and sigma >= 0.0):
        raise ValueError(f"normal stress sigma = {sigma!r} Pa is outside the allowed range [0, inf)")
    box = box or SplitBox()
    if displacement is None:
        displacement = default_displacement(material, sigma, box)
    if not (np.isfinite(displacement) and displacement > 0):
        raise ValueError(f"displacement = {displacement!r} m must be > 0")
    tic = time.perf_counter()
    L, H, yg = box.length, box.height, box.gap_y
    mesh = rectangle(L, H, box.nx, box.ny)
    basis = vector_p2_basis(mesh)
    tol = 1e-9 * max(L, H)
    half_gap = 0.5 * box.gap + tol
    wall = lambda x: (np.abs(x) < tol) | (np.abs(x - L) < tol)
    bottom = select_dofs(basis, lambda x, y: np.abs(y) < tol)
    lower_x = select_dofs(basis, lambda x, y: wall(x) & (y < yg - half_gap) & (y > tol), component=0)
    upper_x = select_dofs(basis, lambda x, y: (wall(x) & (y > yg + half_gap)) | (np.abs(y - H) < tol),
                          component=0)
    bottom_x = bottom[np.isin(bottom, select_dofs(basis, lambda x, y: np.abs(y) < tol, component=0))]
    lid_y = select_dofs(basis, lambda x, y: np.abs(y - H) < tol, component=1)
    solver = Solver(basis, material, np.concatenate([bottom, lower_x, upper_x]), settings=settings)
    f_sigma = traction_load(basis, facets_where(mesh, lambda x, y: np.abs(y - H) < tol), (0.0, -sigma))
    values = np.zeros(basis.N)

    def prescribed(delta):
        values[upper_x] = delta
        return values[solver.dirichlet]

    deltas, forces, rises = [], [], []

    def monitor(t, s):
        deltas.append(t * displacement)
        forces.append(s.reaction(upper_x))
        rises.append(float(s.u[lid_y].mean()))

    p1 = solver.solve_path(lambda t: prescribed(0.0), lambda t: t * f_sigma, 1)
    loaded = float(solver.u[lid_y].mean())
    p2 = solver.solve_path(lambda t: prescribed(t * displacement), lambda t: f_sigma, n_steps, monitor)
    F = np.array(forces)
    d = np.array(deltas)
    tau = F / L
    if tau.size:
        tau_lim, tau_peak = float(tau[-1]), float(tau.max())
        late = d >= 0.8 * d[-1]
        drift = float((tau[-1] - tau[late][0]) / tau[-1]) if tau[-1] != 0 else float("nan")
        f_lower = solver.reaction(np.concatenate([bottom_x, lower_x]))
        eq = abs(F[-1] + f_lower) / max(abs(F[-1]), 1e-300)
    else:
        tau_lim = tau_peak = drift = eq = float("nan")
    paths = (p1, p2)
    return ShearCellResult(
        material=material, sigma=sigma, box=box, displacement=d, shear_force=F, tau=tau,
        tau_limit=tau_lim, tau_peak=tau_peak, plateau_drift=drift,
        tau_davis=float(material.davis_shear_strength(sigma)), band=_band(solver, box),
        completed=p1.completed and p2.completed, ndofs=basis.N,
        iterations=sum(p.iterations for p in paths), cutbacks=sum(p.cutbacks for p in paths),
        loose_steps=sum(p.loose_steps for p in paths), wall_time=time.perf_counter() - tic,
        equilibrium_error=float(eq), records=p1.records + p2.records,
        solver=solver if keep_solver else None, lid_rise=np.array(rises) - loaded)
