r"""Cross-scale consistency: does the Mohr-Coulomb continuum reproduce the DEM yield locus?

Input is a yield-locus result object (duck-typed, e.g. the one returned by
``homogenize.yield_locus.evaluate``; :mod:`macro` does not import ``homogenize``)
with the attributes

* ``cohesion`` [Pa] and ``phi_lin`` [deg]: the linearised locus
  :math:`\tau = c_h + \sigma\tan\phi_h` measured on the horizontal plane;
* ``shear_points``: list of ``(sigma, tau)`` [Pa], the DEM peak shear points;
* optionally ``dilatancy_angle`` [deg] (``None`` if not measured);
* optionally ``tau_interval``: one ``(low, high)`` [Pa] confidence interval per point,
  or ``tau_tolerance`` (relative); otherwise the check's ``rel_tolerance`` applies.

Interpretation of the horizontal plane (Davis 1968; docs/physics.md section 10). A
shear cell measures :math:`\sigma, \tau` on the horizontal plane, which is a
zero-extension plane, so the continuum's limit there is Davis' value

.. math::

    \tau = (\sigma + c\cot\phi)\,\frac{\sin\phi\cos\psi}{1 - \sin\phi\sin\psi}.

The Mohr-Coulomb parameters :math:`(c, \phi)` are chosen so that this value, for
the given :math:`\psi`, reproduces the measured locus for every :math:`\sigma`:
:math:`\tan\phi_h = \sin\phi\cos\psi/(1-\sin\phi\sin\psi)` and
:math:`c_h = c\cot\phi\tan\phi_h`, i.e.

.. math::

    \sin\phi = \frac{\sin\phi_h}{\cos(\phi_h - \psi)},\qquad
    c = c_h\,\frac{\tan\phi}{\tan\phi_h}\quad(c = c_h \text{ for } \phi_h = 0).

Without a measured dilatancy the flow is taken as associated (:math:`\psi=\phi`),
where the horizontal plane is the Coulomb plane: :math:`c = c_h`, :math:`\phi=\phi_h`.

The FEM split box (:mod:`macro.shear_cell`) then runs at each DEM point's
:math:`\sigma`. A point passes when

.. math::

    \tau^{lo}_{DEM} - a \le \tau_{FEM} \le \tau^{hi}_{DEM} + a,\qquad a = \epsilon_{FEM}\,\tau_{FEM},

with the DEM interval :math:`[\tau^{lo}, \tau^{hi}]` (from ``tau_interval``, or
:math:`\tau_{DEM}(1 \mp` tolerance)) and the stated FEM discretisation allowance
:math:`\epsilon_{FEM}` (``fem_tolerance``; the box converges from above to the
simple-shear value, see ``python -m macro.verify``), and the shear band must sit at
the ring gap: :math:`|y_{band} - H/2| \le \max(w_{band}/2, h)` (h the element height).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .materials import MohrCoulomb, davis_shear_strength
from .shear_cell import ShearCellResult, SplitBox, run_shear_cell
from .solver import NewtonSettings

__all__ = ["YieldLocusData", "ContinuumParameters", "PointCheck", "ConsistencyReport",
           "continuum_parameters", "check_consistency", "write_report", "locus_from_mapping"]


@dataclass(frozen=True)
class YieldLocusData:
    """Minimal yield-locus object with the attributes the check reads (for files and tests)."""

    cohesion: float
    phi_lin: float
    shear_points: list
    dilatancy_angle: float | None = None
    tau_interval: list | None = None
    tau_tolerance: float | None = None


def locus_from_mapping(data: dict) -> YieldLocusData:
    """Build :class:`YieldLocusData` from a mapping (e.g. a JSON file); ``{"yield_locus": {...}}`` too."""
    if "yield_locus" in data and isinstance(data["yield_locus"], dict):
        data = data["yield_locus"]
    missing = [k for k in ("cohesion", "phi_lin", "shear_points") if k not in data]
    if missing:
        raise ValueError(f"yield-locus data lack the keys {missing} (need cohesion [Pa], phi_lin [deg], "
                         "shear_points [[sigma, tau], ...] [Pa])")
    return YieldLocusData(float(data["cohesion"]), float(data["phi_lin"]),
                          [tuple(map(float, p)) for p in data["shear_points"]],
                          None if data.get("dilatancy_angle") is None else float(data["dilatancy_angle"]),
                          None if data.get("tau_interval") is None else
                          [tuple(map(float, p)) for p in data["tau_interval"]],
                          None if data.get("tau_tolerance") is None else float(data["tau_tolerance"]))


@dataclass(frozen=True)
class ContinuumParameters:
    """Mohr-Coulomb (c [Pa], phi [deg], psi [deg]) reproducing the horizontal-plane locus (c_h, phi_h)."""

    c: float
    phi: float
    psi: float
    c_h: float
    phi_h: float
    interpretation: str


def continuum_parameters(cohesion: float, phi_lin: float, dilatancy_angle: float | None = None
                         ) -> ContinuumParameters:
    """Invert Davis' relation (module docstring) for the Mohr-Coulomb c and phi.

    Raises
    ------
    ValueError
        If the locus parameters are out of range or psi exceeds the resulting phi.
    """
    c_h, phi_h = float(cohesion), float(phi_lin)
    if not (math.isfinite(c_h) and c_h >= 0):
        raise ValueError(f"locus cohesion = {c_h!r} Pa is outside the allowed range [0, inf)")
    if not (math.isfinite(phi_h) and 0 <= phi_h < 90):
        raise ValueError(f"locus phi_lin = {phi_h!r} deg is outside the allowed range [0, 90)")
    if dilatancy_angle is None:
        return ContinuumParameters(c_h, phi_h, phi_h, c_h, phi_h,
                                   "associated flow assumed (no dilatancy measured): horizontal plane = "
                                   "Coulomb plane, c = c_h, phi = phi_h")
    psi = float(dilatancy_angle)
    if not (math.isfinite(psi) and 0 <= psi < 90):
        raise ValueError(f"dilatancy_angle = {psi!r} deg is outside the allowed range [0, 90)")
    if phi_h == 0.0:
        if psi != 0.0:
            raise ValueError(f"dilatancy_angle = {psi!r} deg with phi_lin = 0: the allowed range is psi = 0")
        return ContinuumParameters(c_h, 0.0, 0.0, c_h, 0.0, "Tresca: tau = c on every plane")
    sphi = math.sin(math.radians(phi_h)) / math.cos(math.radians(phi_h - psi))
    phi = math.degrees(math.asin(min(sphi, 1.0)))
    if psi > phi + 1e-12:
        raise ValueError(f"dilatancy_angle = {psi!r} deg exceeds the Mohr-Coulomb phi = {phi:.4g} deg that "
                         f"reproduces phi_lin = {phi_h!r} deg on the horizontal plane; allowed psi <= phi_lin")
    c = c_h * math.tan(math.radians(phi)) / math.tan(math.radians(phi_h))
    return ContinuumParameters(c, phi, min(psi, phi), c_h, phi_h,
                               "Davis (1968): horizontal plane = zero-extension plane; "
                               "sin(phi) = sin(phi_h)/cos(phi_h - psi), c = c_h tan(phi)/tan(phi_h)")


@dataclass(frozen=True)
class PointCheck:
    """One DEM shear point against the FEM split box (stresses in Pa)."""

    sigma: float
    tau_dem: float
    tau_low: float
    tau_high: float
    tau_locus: float          # c_h + sigma tan(phi_h)
    tau_fem: float
    tau_davis: float          # exact continuum value at sigma
    fem_discretisation_error: float   # (tau_fem - tau_davis) / tau_davis
    allowance: float          # fem_tolerance * tau_fem [Pa]
    deviation: float          # tau_fem - tau_dem [Pa]
    margin: float             # distance inside the accepted band [Pa] (< 0: outside by that much)
    band_centre: float
    band_width: float
    band_at_gap: bool
    completed: bool
    passed: bool


@dataclass
class ConsistencyReport:
    """Result of :func:`check_consistency`."""

    parameters: ContinuumParameters
    material: MohrCoulomb
    box: SplitBox
    points: list
    fem_tolerance: float
    tolerance_source: str
    passed: bool
    runs: list = field(repr=False, default_factory=list)

    def to_dict(self) -> dict:
        return {
            "passed": self.passed,
            "parameters": asdict(self.parameters),
            "material": asdict(self.material),
            "box": asdict(self.box),
            "fem_tolerance": self.fem_tolerance,
            "tolerance_source": self.tolerance_source,
            "points": [asdict(p) for p in self.points],
            "tau_limit": [p.tau_fem for p in self.points],
            "max_relative_deviation": max(abs(p.deviation) / p.tau_dem for p in self.points),
        }


def _interval(locus, k: int, tau: float, rel_tolerance: float):
    intervals = getattr(locus, "tau_interval", None)
    if intervals is not None:
        lo, hi = map(float, intervals[k])
        if not lo <= tau <= hi:
            raise ValueError(f"tau_interval[{k}] = ({lo}, {hi}) Pa does not contain the point's tau = {tau} Pa")
        return lo, hi, "DEM confidence interval per point (tau_interval)"
    tol = getattr(locus, "tau_tolerance", None)
    tol = rel_tolerance if tol is None else float(tol)
    return tau * (1 - tol), tau * (1 + tol), f"relative tolerance {tol:g} on the DEM tau"


def check_consistency(locus, E: float | None = None, nu: float = 0.3, box: SplitBox | None = None,
                      n_steps: int = 30, rel_tolerance: float = 0.05, fem_tolerance: float = 0.03,
                      settings: NewtonSettings | None = None, keep_solvers: bool = False) -> ConsistencyReport:
    """Run the FEM split box at every DEM shear point and compare (see the module docstring).

    Parameters
    ----------
    locus : object
        Yield-locus result (attributes ``cohesion``, ``phi_lin``, ``shear_points``, optionally
        ``dilatancy_angle``, ``tau_interval`` or ``tau_tolerance``).
    E, nu : float
        Elastic constants [Pa], [-]; they do not change the limit stress. Default
        ``E = 1000 * max(sigma + c)``.
    box : SplitBox
        Default ``SplitBox(ny=8)``. Measured at ny = 8 with the default displacement
        (phi = 30, c = 10 Pa, sigma = 50 Pa): +1.7 % (associated), +1.4 % (psi = 0) and
        -1.4 % (Tresca) against the exact continuum limit, hence ``fem_tolerance = 0.03``
        (use about 0.05 at ny = 4: +3.4 % to +3.7 %, Tresca -2 %).
    rel_tolerance : float
        Relative tolerance on the DEM tau when the locus gives no interval.
    fem_tolerance : float
        Stated FEM discretisation allowance (relative to tau_fem).
    """
    params = continuum_parameters(locus.cohesion, locus.phi_lin, getattr(locus, "dilatancy_angle", None))
    points = [tuple(map(float, p)) for p in locus.shear_points]
    if not points:
        raise ValueError("shear_points is empty: the check needs at least one (sigma, tau) point")
    sig_max = max(s for s, _ in points)
    if E is None:
        E = 1000.0 * max(sig_max + params.c, 1e-300)
    material = MohrCoulomb(params.c, params.phi, params.psi, E, nu)
    box = box or SplitBox(ny=8)
    h = box.height / box.ny
    checks, runs, source = [], [], ""
    for k, (sigma, tau) in enumerate(points):
        lo, hi, source = _interval(locus, k, tau, rel_tolerance)
        run: ShearCellResult = run_shear_cell(material, sigma, box, n_steps=n_steps, settings=settings,
                                              keep_solver=keep_solvers)
        runs.append(run)
        a = fem_tolerance * abs(run.tau_limit)
        margin = min(run.tau_limit - (lo - a), (hi + a) - run.tau_limit)
        at_gap = bool(abs(run.band.centre - box.gap_y) <= max(0.5 * run.band.width, h))
        ok = bool(np.isfinite(run.tau_limit) and margin >= 0 and at_gap and run.completed)
        checks.append(PointCheck(
            sigma=sigma, tau_dem=tau, tau_low=lo, tau_high=hi,
            tau_locus=params.c_h + sigma * math.tan(math.radians(params.phi_h)),
            tau_fem=run.tau_limit, tau_davis=float(davis_shear_strength(sigma, params.c, params.phi, params.psi)),
            fem_discretisation_error=run.relative_error, allowance=a, deviation=run.tau_limit - tau,
            margin=float(margin), band_centre=run.band.centre, band_width=run.band.width, band_at_gap=at_gap,
            completed=run.completed, passed=ok))
    return ConsistencyReport(params, material, box, checks, fem_tolerance, source,
                             all(p.passed for p in checks), runs)


def write_report(report: ConsistencyReport, out_dir, stem: str = "macro_consistency") -> dict:
    """Write ``<stem>.json`` and ``<stem>.png`` (DEM points, fitted locus, FEM limits) to ``out_dir``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .io import write_json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path = write_json(out / f"{stem}.json", report.to_dict())
    pts = report.points
    s = np.array([p.sigma for p in pts])
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    smax = 1.15 * max(s.max(), 1e-12)
    line = np.linspace(0.0, smax, 50)
    par = report.parameters
    ax.plot(line, par.c_h + line * math.tan(math.radians(par.phi_h)), "k-",
            label=f"DEM locus: c = {par.c_h:.3g} Pa, phi_lin = {par.phi_h:.3g} deg")
    ax.plot(line, davis_shear_strength(line, par.c, par.phi, par.psi), "k:",
            label=f"MC Davis value: c = {par.c:.3g} Pa, phi = {par.phi:.3g}, psi = {par.psi:.3g} deg")
    tau_dem = np.array([p.tau_dem for p in pts])
    err = np.array([[p.tau_dem - p.tau_low for p in pts], [p.tau_high - p.tau_dem for p in pts]])
    ax.errorbar(s, tau_dem, yerr=err, fmt="o", color="C0", capsize=3, label="DEM shear points")
    for p in pts:
        ax.plot(p.sigma, p.tau_fem, "s", color="C2" if p.passed else "C3", ms=7, mfc="none")
    ax.plot([], [], "s", color="C2", mfc="none", label="FEM split box (pass)")
    ax.plot([], [], "s", color="C3", mfc="none", label="FEM split box (fail)")
    ax.set_xlabel("normal stress sigma [Pa]")
    ax.set_ylabel("shear stress tau [Pa]")
    ax.set_xlim(0, smax)
    ax.set_ylim(0, None)
    ax.set_title(f"cross-scale consistency: {'PASS' if report.passed else 'FAIL'}")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    png_path = out / f"{stem}.png"
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    return {"json": json_path, "png": png_path}
