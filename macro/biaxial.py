r"""Plane-strain biaxial (compression) test of a Mohr-Coulomb specimen.

The continuum counterpart of a DEM biaxial box. Specimen ``[0, W] x [0, H]``
(plane strain, unit out-of-plane thickness):

* bottom platen :math:`u_y = 0`; top platen :math:`u_y` prescribed (pushed down);
* side faces ``x = 0`` and ``x = W`` carry the confining pressure :math:`\sigma_3`
  [Pa] as a normal traction pointing into the specimen (compression positive), no
  other side constraint;
* ``platens = "smooth"``: :math:`u_x` free on both platens except the bottom dof at
  ``x = W/2`` (:math:`u_x = 0`, removes the rigid-body motion; with P2 elements that
  dof always exists); ``"rough"``: :math:`u_x = 0` on both platens (no slip) in both
  stages.

Stage 1 (one step) applies :math:`\sigma_3` on the sides with the top at the
homogeneous isotropic plane-strain value
:math:`u_{top} = -\varepsilon_0 H`, :math:`\varepsilon_0 = \sigma_3(1+\nu)(1-2\nu)/E`
(:math:`\sigma_{xx} = \sigma_{yy} = \sigma_3`, :math:`\sigma_{zz} = 2\nu\sigma_3`; the smooth
specimen is then exactly homogeneous). Stage 2 pushes the top further by
:math:`\varepsilon_a H` in ``n_steps`` steps. After each step it records, **from the
start of stage 2** (the isotropic state is the origin),

.. math::

    \varepsilon_1 = -\Delta u_{top}/H,\qquad \sigma_1 = -R_y/W,\qquad
    \varepsilon_3 = -\Delta(\bar u_x(W) - \bar u_x(0))/W,\qquad
    \varepsilon_v = \varepsilon_1 + \varepsilon_3,

:math:`R_y` [N/m] the reaction of the top platen's y dofs and :math:`\bar u_x` the mean
over the side dofs (compression positive: lateral expansion makes :math:`\varepsilon_3 < 0`).

Closed forms (homogeneous stress, smooth platens): the elastic slope at constant
:math:`\sigma_3` is :math:`E' = E/(1-\nu^2)`; the strength is

.. math::

    \sigma_1 = \sigma_3 K_p + 2c\sqrt{K_p},\qquad K_p = \frac{1+\sin\phi}{1-\sin\phi}

(:meth:`MohrCoulomb.compression_strength`) for any :math:`\psi \le \phi`. The
out-of-plane stress starts as the minor one (:math:`2\nu\sigma_3 < \sigma_3`) and is
elastically :math:`\nu(\sigma_1 + \sigma_3)`; where that is still below :math:`\sigma_3` at
the closed-form :math:`\sigma_1` (small :math:`\nu`, e.g. 0.1 at phi = 30 and
:math:`\sigma_3 = 3c`, or Tresca at :math:`\sigma_3 > 2c\nu/(1-2\nu)`) the specimen first
yields on the :math:`\sigma_1`-:math:`\sigma_{zz}` plane, and the out-of-plane plastic
extension raises :math:`\sigma_{zz}` until the stress reaches the edge
:math:`\sigma_{zz} = \sigma_3` at the closed-form :math:`\sigma_1`; the plateau is the same
(measured to 1e-11 for nu = 0, 0.1, 0.45).

The homogeneous stress field is statically admissible for rough platens too, so for
associated flow the closed form is a lower bound of the rough specimen's collapse load
(the band mechanism of the smooth specimen needs a horizontal motion of the top block,
which rough platens forbid).

Measured (c = 1000 Pa, sigma_3 = 3000 Pa, E = 1e6 Pa, nu = 0.3, default axial strain,
30 steps; table in docs/macro.md "Biaxial test"): smooth platens reproduce the closed
form to 1e-11 (phi = 30, psi = 30 or 0; Tresca 5e-9, the Newton tolerance) at ny = 4 and 8;
rough platens (phi = psi = 30) are 12.2 % and 5.6 % stronger at ny = 4 and 8 (psi = 0:
6.5 % and 2.9 %) and still hardening slowly at the end of the default path.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .assembly import vector_p2_basis
from .materials import MohrCoulomb
from .mesh import facets_where, rectangle, select_dofs
from .solver import NewtonSettings, Solver, traction_load

__all__ = ["BiaxialSpecimen", "BiaxialResult", "run_biaxial", "default_axial_strain", "PLATENS"]

PLATENS = ("smooth", "rough")


@dataclass(frozen=True)
class BiaxialSpecimen:
    """Geometry, mesh and platen friction of the biaxial specimen.

    Parameters
    ----------
    width, height : float
        Specimen size [m] (W, H).
    ny : int
        Elements over the height, an integer >= 2; ``nx = max(1, round(ny * width / height))``.
    platens : {"smooth", "rough"}
        ``"smooth"``: u_x free on the platens (one bottom dof at x = W/2 fixed);
        ``"rough"``: u_x = 0 on both platens.
    """

    width: float = 1.0
    height: float = 2.0
    ny: int = 8
    platens: str = "smooth"

    def __post_init__(self):
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.integer, np.floating)) and np.isfinite(v) and v > 0):
                raise ValueError(f"specimen {name} = {v!r} m is outside the allowed range (0, inf)")
        if isinstance(self.ny, bool) or not isinstance(self.ny, (int, np.integer, float, np.floating)) \
                or not np.isfinite(self.ny) or int(self.ny) != self.ny or self.ny < 2:
            raise ValueError(f"ny = {self.ny!r} must be an integer >= 2")
        if self.platens not in PLATENS:
            raise ValueError(f"platens = {self.platens!r} must be one of {', '.join(map(repr, PLATENS))}")

    @property
    def nx(self) -> int:
        return max(1, int(round(self.ny * self.width / self.height)))


@dataclass
class BiaxialResult:
    """Outputs of :func:`run_biaxial` (SI units, per unit thickness, compression positive).

    Strains are measured from the start of stage 2 (the isotropic state);
    ``consolidation_strain`` is the stage-1 axial strain :math:`\\varepsilon_0` before it.
    """

    specimen: BiaxialSpecimen
    material: MohrCoulomb
    sigma_3: float                    # confining pressure [Pa]
    axial_strain: np.ndarray          # eps_1 per accepted step of stage 2 [-]
    sigma_1: np.ndarray               # -R_y / W [Pa]
    lateral_strain: np.ndarray        # eps_3 [-] (negative: expansion)
    volumetric_strain: np.ndarray     # eps_v = eps_1 + eps_3 [-] (negative: dilation)
    sigma_1_initial: float            # sigma_1 after stage 1 [Pa] (= sigma_3 for smooth platens)
    sigma_1_peak: float               # max sigma_1 [Pa]
    sigma_1_limit: float              # sigma_1 at the last step [Pa]
    sigma_1_closed: float             # sigma_3 K_p + 2 c sqrt(K_p) [Pa]
    consolidation_strain: float       # eps_0 = sigma_3 (1 + nu)(1 - 2 nu) / E [-]
    completed: bool                   # both stages reached their end
    ndofs: int
    iterations: int
    cutbacks: int
    loose_steps: int
    wall_time: float                  # [s]
    records: list = field(repr=False, default_factory=list)
    solver: Solver | None = field(repr=False, default=None)

    @property
    def relative_error(self) -> float:
        """(sigma_1_peak - sigma_1_closed) / sigma_1_closed."""
        return (self.sigma_1_peak - self.sigma_1_closed) / self.sigma_1_closed

    @property
    def plane_strain_modulus(self) -> float:
        """E' = E / (1 - nu^2) [Pa], the closed-form elastic slope d sigma_1 / d eps_1."""
        return self.material.E / (1.0 - self.material.nu ** 2)

    def summary(self) -> dict:
        """JSON-ready summary (floats, ints, bools and the platen name only)."""
        last = lambda a: float(a[-1]) if a.size else float("nan")
        return {
            "sigma_3": self.sigma_3, "sigma_1_peak": self.sigma_1_peak, "sigma_1_limit": self.sigma_1_limit,
            "sigma_1_closed": self.sigma_1_closed, "relative_error": float(self.relative_error),
            "sigma_1_initial": self.sigma_1_initial, "axial_strain_final": last(self.axial_strain),
            "volumetric_strain_final": last(self.volumetric_strain),
            "consolidation_strain": self.consolidation_strain, "platens": self.specimen.platens,
            "width": float(self.specimen.width), "height": float(self.specimen.height),
            "nx": int(self.specimen.nx), "ny": int(self.specimen.ny), "completed": bool(self.completed),
            "ndofs": int(self.ndofs), "iterations": int(self.iterations), "cutbacks": int(self.cutbacks),
            "loose_steps": int(self.loose_steps), "wall_time": float(self.wall_time),
        }


def default_axial_strain(material: MohrCoulomb, sigma_3: float) -> float:
    r"""Stage-2 axial strain that reaches the limit plateau: :math:`3\,\sigma_{1,closed}/E'` [-].

    :math:`E' = E/(1-\nu^2)`. The elastic part needs :math:`(\sigma_{1,closed}-\sigma_3)/E'`
    (at most one third of this); measured (ny = 4 and 8, 30 steps, phi = 30 or 0,
    sigma_3 = 0 or 3 c, nu = 0.1 or 0.3): the smooth specimen reaches the closed form to
    1e-8 by 1/3 of the path at the latest (unconfined: at 1/3; Tresca at sigma_3 = 3 c,
    which first yields out of plane: at 1/6) and stays there. The rough specimen has no
    plateau yet: its sigma_1 still rises by 0.3-1.3 % over the last 20 % of this path
    (phi = 30), and by 24 sigma_1_closed / E' it has grown 2-5 % more.
    """
    e_plane = material.E / (1.0 - material.nu ** 2)
    return 3.0 * float(material.compression_strength(sigma_3)) / e_plane


def _check_sigma_3(material: MohrCoulomb, sigma_3) -> float:
    try:
        s3 = float(sigma_3)
    except (TypeError, ValueError):
        raise ValueError(f"confining pressure sigma_3 = {sigma_3!r} Pa is outside the allowed range "
                         f"[0, inf)") from None
    if not (np.isfinite(s3) and s3 >= 0.0):
        raise ValueError(f"confining pressure sigma_3 = {s3!r} Pa is outside the allowed range [0, inf)")
    if s3 == 0.0 and material.c == 0.0:
        raise ValueError("confining pressure sigma_3 = 0.0 Pa with c = 0 Pa gives no strength; the allowed "
                         "range is sigma_3 > 0 for a cohesionless material (sigma_3 >= 0 for c > 0)")
    return s3


def run_biaxial(material: MohrCoulomb, sigma_3: float, specimen: BiaxialSpecimen | None = None,
                axial_strain: float | None = None, n_steps: int = 30,
                settings: NewtonSettings | None = None, keep_solver: bool = False) -> BiaxialResult:
    """Run the plane-strain biaxial test; see the module docstring.

    Parameters
    ----------
    material : MohrCoulomb
    sigma_3 : float
        Confining pressure on the side faces [Pa], compression positive, >= 0
        (0: unconfined, needs c > 0).
    specimen : BiaxialSpecimen, optional
        Default ``BiaxialSpecimen()`` (1 m x 2 m, ny = 8, smooth platens).
    axial_strain : float, optional
        Final stage-2 axial strain [-] (top displacement ``axial_strain * H`` beyond the
        isotropic state), > 0; default :func:`default_axial_strain`.
    n_steps : int
        Nominal number of stage-2 steps (cut-backs add more).
    settings : NewtonSettings, optional
    keep_solver : bool
        Keep the solver in the result (fields for :func:`macro.io.write_vtk`).

    Raises
    ------
    ValueError
        For sigma_3 < 0 or non-finite (or 0 with c = 0), axial_strain <= 0 or non-finite,
        a bad ``n_steps``; :class:`BiaxialSpecimen` checks its own options.
    """
    s3 = _check_sigma_3(material, sigma_3)
    specimen = BiaxialSpecimen() if specimen is None else specimen
    if not isinstance(specimen, BiaxialSpecimen):
        raise ValueError(f"specimen = {specimen!r} must be a BiaxialSpecimen")
    if axial_strain is None:
        axial_strain = default_axial_strain(material, s3)
    axial_strain = float(axial_strain)
    if not (np.isfinite(axial_strain) and 0.0 < axial_strain < 1.0):
        raise ValueError(f"axial_strain = {axial_strain!r} is outside the allowed range (0, 1)")
    if isinstance(n_steps, bool) or int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} must be an integer >= 1")
    tic = time.perf_counter()
    W, H = float(specimen.width), float(specimen.height)
    mesh = rectangle(W, H, specimen.nx, int(specimen.ny))
    basis = vector_p2_basis(mesh)
    tol = 1e-9 * max(W, H)
    top_y = select_dofs(basis, lambda x, y: np.abs(y - H) < tol, component=1)
    bottom_y = select_dofs(basis, lambda x, y: np.abs(y) < tol, component=1)
    if specimen.platens == "rough":
        platen_x = select_dofs(basis, lambda x, y: (np.abs(y) < tol) | (np.abs(y - H) < tol), component=0)
    else:
        bottom_x = select_dofs(basis, lambda x, y: np.abs(y) < tol, component=0)
        platen_x = bottom_x[[int(np.argmin(np.abs(basis.doflocs[0, bottom_x] - 0.5 * W)))]]
    solver = Solver(basis, material, np.concatenate([bottom_y, top_y, platen_x]), settings=settings)
    left = select_dofs(basis, lambda x, y: np.abs(x) < tol, component=0)
    right = select_dofs(basis, lambda x, y: np.abs(x - W) < tol, component=0)
    f_conf = np.zeros(basis.N)
    if s3 > 0.0:
        f_conf = (traction_load(basis, facets_where(mesh, lambda x, y: np.abs(x) < tol), (s3, 0.0))
                  + traction_load(basis, facets_where(mesh, lambda x, y: np.abs(x - W) < tol), (-s3, 0.0)))
    eps0 = s3 * (1.0 + material.nu) * (1.0 - 2.0 * material.nu) / material.E
    values = np.zeros(basis.N)

    def prescribed(u_top):
        values[top_y] = u_top
        return values[solver.dirichlet]

    width_change = lambda s: float(s.u[right].mean() - s.u[left].mean())
    eps1, sig1, eps3 = [], [], []
    ref = {}

    def monitor(t, s):
        eps1.append(t * axial_strain)
        sig1.append(-s.reaction(top_y) / W)
        eps3.append(-(width_change(s) - ref["dw"]) / W)

    p1 = solver.solve_path(lambda t: prescribed(-t * eps0 * H), lambda t: t * f_conf, 1)
    ref["dw"] = width_change(solver)
    sigma_1_initial = -solver.reaction(top_y) / W
    paths = [p1]
    if p1.completed:
        paths.append(solver.solve_path(lambda t: prescribed(-(eps0 + t * axial_strain) * H),
                                       lambda t: f_conf, n_steps, monitor))
    e1, s1, e3 = np.array(eps1), np.array(sig1), np.array(eps3)
    peak = float(s1.max()) if s1.size else float("nan")
    limit = float(s1[-1]) if s1.size else float("nan")
    return BiaxialResult(
        specimen=specimen, material=material, sigma_3=s3, axial_strain=e1, sigma_1=s1,
        lateral_strain=e3, volumetric_strain=e1 + e3, sigma_1_initial=float(sigma_1_initial),
        sigma_1_peak=peak, sigma_1_limit=limit,
        sigma_1_closed=float(material.compression_strength(s3)), consolidation_strain=float(eps0),
        completed=len(paths) == 2 and all(p.completed for p in paths), ndofs=basis.N,
        iterations=sum(p.iterations for p in paths), cutbacks=sum(p.cutbacks for p in paths),
        loose_steps=sum(p.loose_steps for p in paths), wall_time=time.perf_counter() - tic,
        records=[r for p in paths for r in p.records], solver=solver if keep_solver else None)
