"""Study: calibrate the micro parameters (f0, mu) of the contact law to a target yield locus.

``python -m studies.calibration [--quick] [--out DIR] [--workers N] [--scheduler ADDRESS]
[--budget N] [--target-phi DEG] [--target-cohesion PA] [--kc N/M] [--mu-start MU]
[--tolerance Z] [--seed S] [--fresh]`` (options, ranges and exit statuses: ``--help`` and
``docs/cli.md``)

The inverse of the micro -> macro chain (docs/results.md section 9): given a target yield locus at the
consolidation stress sigma_pre = 3 kPa (default: the experimental TiO2 locus of the original
study, phi_i = 26 deg, tau_c = 3.09 kPa), find micro parameters of Luding's law (k1 = 1e8,
k2 = 2e8 N/m as in Table 1) and Coulomb friction that reproduce it, within a stated budget of
yield loci, and report how close they get.

Physics, and what a yield locus can identify. The macroscopic cohesion follows the maximal
microscopic attraction of a contact consolidated at the typical contact force F_N
(``studies.cohesion_vs_adhesion``; tau_c = (96 +- 288) Pa + (2.0 +- 1.0) x 1e10 Pa/N |f_min|
in 200-disc cells)::

    |f_min| = (1 + kappa) f0 + kappa F_N,    kappa = kc (k2 - k1) / (k1 (k2 + kc)),
    F_N = pi sigma_pre d L_z / (phi Z)                       (2D Love-Weber, inverted)

and the friction angle mostly follows the Coulomb friction mu. A yield locus (c, phi_lin) at one
sigma_pre therefore identifies |f_min| and mu, but **not kc and f0 separately**: every (f0, kc)
on the line f0(kc) = (|f_min| - kappa(kc) F_N) / (1 + kappa(kc)) gives the same attraction at
consolidation (to first order; a different kc changes the attraction of the contacts loaded
above or below F_N, a second-order effect the loci of these small cells cannot resolve, see
the pipeline's conjugate sets). So kc is fixed (``--kc``, default the Table 1 value 8e8 N/m;
take it from an AFM fit, ``studies.afm_fit``, where one exists), the search calibrates f0 and
mu, and the report gives |f_min| of the best law and the (f0, kc) line that keeps it.

Search method (:func:`search`, DEM-free and unit-tested on an analytic response). Unknowns
x = (f0, mu) within f0 in [0, 400] nN, mu in [0.05, 1.5]; responses y = (cohesion, phi_lin).

1. Start: f0 from the linear cohesion law, |f_min| = (tau_c* - 96 Pa) / 2.0e10 Pa/N with the
   nominal F_N of the presheared 200-disc cells (phi = 0.77, Z = 3.25), and the Table 1
   friction mu = 0.5 (``--mu-start``).
2. Surrogate: an affine model y = a + J x fitted to all evaluations so far by Bayesian linear
   regression, each evaluation weighted by its own DEM standard errors (those of the locus' t
   intervals), with a physics prior on J (dc/df0 = 2.0e10 (1 + kappa) Pa/N, dphi/dmu =
   15 deg, the cross terms 0; prior standard deviation the size of each row's largest entry) and a flat
   prior on a. One evaluation gives the prior's Newton step, two a secant (Broyden-like)
   update, more a least-squares Jacobian that averages the DEM noise instead of
   differentiating it (a design-based Jacobian, not finite differences of noisy loci).
3. Step: the Gauss-Newton step of the surrogate, solved as a box-constrained linear least
   squares problem (``scipy.optimize.lsq_linear``) in units of the DEM scatter, inside a trust
   region around the best evaluation so far (f0 +- max(50 %, 20 nN), mu +- 0.3, halved after a
   failed evaluation) and the bounds; an unreachable target thus gives the surrogate's
   closest point on the boundary instead of a wild step.
4. Stop: as soon as an evaluation's locus holds the target inside its own 95 % intervals of
   cohesion and phi_lin ("within the DEM scatter", distance <= ``--tolerance`` = 1), when the
   step would land within 0.5 nN and 0.005 of an evaluated point (stalled: with one packing
   seed the DEM is deterministic, so a repeat would return the same locus), or at the
   budget (``--budget``; default 8 loci, quick 4).

Distance to the target in units of the DEM interval: for each of cohesion and phi_lin the miss
(value - target) over the evaluation's interval half-width on the target's side, z_c and z_phi;
the distance is max(|z_c|, |z_phi|), so <= 1 means the target locus is inside both 95 %
intervals. The best evaluation is the one of smallest distance. Beware that a noisier locus has
wider intervals and looks closer: the plain misses in Pa and deg are reported beside it.

Each evaluation is one yield locus on the periodic shear cell as in ``studies.yield_locus``:
default 200 discs, kappa_s = 1e3, I = 1e-3, one packing seed for all evaluations (common random
numbers: the differences between evaluations are free of packing-to-packing scatter),
preshear to steady state at sigma_pre, then the shear points at 0.2, 0.4, 0.6, 0.8 sigma_pre
in parallel (the runs of :mod:`studies.pipeline.runs` through :class:`studies.runner.Runner`:
``--workers``, ``--scheduler``), the locus by :func:`homogenize.yield_locus.evaluate` where it
is a valid Mohr-Coulomb locus (c >= 0, phi_lin > 0); c, phi_lin and their t intervals come from
the same least-squares line (which the search needs even where evaluate declines a locus).
Every finished run (a failed one too, with its reason) is stored in ``OUT/runs`` (keyed by
every input and the code hash; ``--fresh`` deletes them first), and the search is
deterministic given the stored results, so a rerun resumes where it stopped and repeats the
same path. ``--quick``: 100 discs at I = 1e-2,
failure strain 0.2, budget 4 (under two minutes after compilation; a much noisier locus).

Reach. On a Jenike locus the preshear point ends the locus, so the target needs a steady
preshear stress tau_pre >= tau_c* + sigma_pre tan(phi*) (4.55 kPa for the TiO2 target, i.e.
tau_pre / sigma_pre >= 1.52); the table gives tau_pre of every evaluation, so a target out of reach
of the 2D model shows as tau_pre staying below it.

Writes ``calibration.json`` (every evaluation: parameters, |f_min|, phi_lin and cohesion with
their intervals, misses, wall time, the full locus; the best; the stop reason; the surrogate;
the (f0, kc) line), ``calibration.md`` (the table), ``calibration.png`` (the path in (f0, mu)
with the surrogate's target lines, the loci against the target locus, the (f0, kc) line) and
``calibration_locus.json`` (the best evaluation's locus, :func:`homogenize.yield_locus.save_json`
format where valid). The last printed line is a JSON object with the headline numbers.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import lsq_linear

from homogenize.linear_fit import line_fit
from homogenize.yield_locus import YieldLocus, evaluate, save_json
from micro.cli import integer, real, run
from micro.contact import LudingParameters, groups
from micro.contact.presets import TABLE1
from micro.validation import ParameterError
from studies.pipeline.runs import cell_of, preshear_spec, yield_runs
from studies.runner import (Runner, add_run_options, by_mode, headline, output_folder,
                            package_version, parser, write_json)

SIGMA_PRE = 3e3                                   # Pa
K1, K2 = 1e8, 2e8                                 # N/m, Table 1 (cohesive laws)
KC_TABLE1 = TABLE1["cohesive_kc8e8"]["kc"]        # 8e8 N/m
EXPERIMENT = {"phi": 26.0, "cohesion": 3090.0}    # TiO2 locus of the original study
FRACTIONS = (0.2, 0.4, 0.6, 0.8)                  # shear points, x sigma_pre
# the linear cohesion law measured by studies.cohesion_vs_adhesion (200 discs, I = 1e-3)
COHESION_SLOPE = 2.0e10                           # Pa/N
COHESION_INTERCEPT = 96.0                         # Pa
NOMINAL_AREA_FRACTION = groups.PRESHEARED_AREA_FRACTION   # 0.77, presheared cells there
NOMINAL_COORDINATION = groups.PRESHEARED_COORDINATION     # 3.25
PRIOR_PHI_PER_MU = 15.0                           # deg per unit mu (prior of the surrogate)
SCALE = (1e-8, 0.1)                               # the search's units of (f0 [N], mu)
BOUNDS = ((0.0, 4e-7), (0.05, 1.5))               # (f0 [N], mu)
TRUST = (0.5, 2e-8, 0.3)                          # f0: +- max(50 %, 20 nN); mu: +- 0.3
STALL = (5e-10, 5e-3)                             # a step this close to an evaluation stalls


@dataclass(frozen=True)
class Mode:
    name: str
    particles: int
    inertial: float
    failure_strain: float
    budget: int


MODES = {"default": Mode("default", 200, 1e-3, 0.3, 8),
         "quick": Mode("quick", 100, 1e-2, 0.2, 4)}


# ----------------------------------------------------------------------------- search
@dataclass(frozen=True)
class Observation:
    """One evaluation as the search sees it: parameters x = (f0 [N], mu), responses
    y = (cohesion [Pa], phi_lin [deg]) with their 95 % interval ends and standard errors;
    y is None for a failed evaluation."""

    x: tuple
    y: tuple | None = None
    low: tuple | None = None
    high: tuple | None = None
    se: tuple | None = None

    @property
    def ok(self) -> bool:
        return self.y is not None and all(np.isfinite(self.y))


def misses(observation: Observation, target) -> tuple[float, float]:
    """(z_c, z_phi): (value - target) over the interval half-width on the target's side."""
    if not observation.ok:
        return (math.inf, math.inf)
    out = []
    for y, low, high, t in zip(observation.y, observation.low, observation.high, target):
        half = (high - y) if t > y else (y - low)
        if half > 0:
            out.append((y - t) / half)
        else:
            out.append(0.0 if y == t else math.copysign(math.inf, y - t))
    return tuple(out)


def distance(observation: Observation, target) -> float:
    """max(|z_c|, |z_phi|): <= 1 when the target is inside both 95 % intervals."""
    return float(max(abs(z) for z in misses(observation, target)))


@dataclass(frozen=True)
class Problem:
    """The fixed inputs of the search: target (cohesion [Pa], phi_lin [deg]), the prior
    Jacobian d(c, phi)/d(f0, mu) [[Pa/N, Pa], [deg/N, deg]], bounds, units, trust region,
    stall distance and the stopping tolerance (in units of the DEM interval)."""

    target: tuple
    prior_jacobian: tuple
    bounds: tuple = BOUNDS
    scale: tuple = SCALE
    trust: tuple = TRUST
    stall: tuple = STALL
    tolerance: float = 1.0
    prior_spread: float = 1.0


@dataclass(frozen=True)
class Surrogate:
    """y = offset + jacobian x (physical units), fitted to ``used`` evaluations."""

    offset: tuple
    jacobian: tuple
    used: int

    def predict(self, x) -> np.ndarray:
        return np.asarray(self.offset) + np.asarray(self.jacobian) @ np.asarray(x, dtype=float)


def surrogate(history: list[Observation], problem: Problem) -> Surrogate:
    """Bayesian affine regression of each response on the scaled parameters (module
    docstring, step 2): flat prior on the offset, N(prior J, (spread x max|prior row|)^2)
    on each row of J, noise variance se^2 of each evaluation."""
    good = [o for o in history if o.ok]
    if not good:
        raise ParameterError("history", len(history), "at least one successful evaluation")
    scale = np.asarray(problem.scale, dtype=float)
    prior = np.asarray(problem.prior_jacobian, dtype=float) * scale   # per search unit
    design = np.array([[1.0, *(np.asarray(o.x) / scale)] for o in good])
    offset, jacobian = np.zeros(2), np.zeros((2, 2))
    for i in range(2):
        y = np.array([o.y[i] for o in good])
        weight = np.array([1.0 / max(o.se[i], 1e-12) ** 2 for o in good])
        spread = problem.prior_spread * max(np.abs(prior[i]).max(), 1e-12)
        precision = np.diag([0.0, 1.0 / spread**2, 1.0 / spread**2])
        mean = np.array([0.0, *prior[i]])
        lhs = design.T @ (weight[:, None] * design) + precision
        rhs = design.T @ (weight * y) + precision @ mean
        theta = np.linalg.solve(lhs, rhs)
        offset[i], jacobian[i] = theta[0], theta[1:] / scale
    return Surrogate(tuple(offset), tuple(map(tuple, jacobian)), len(good))


def _best(history: list[Observation], target) -> int:
    return min(range(len(history)), key=lambda k: (distance(history[k], target), k))


def _solve(model: Surrogate, history: list[Observation], problem: Problem, low, high):
    """argmin over low <= x <= high of |(model(x) - target) / se_typical|, se_typical the
    median standard errors of the successful evaluations."""
    good = [o for o in history if o.ok]
    scale = np.asarray(problem.scale, dtype=float)
    units = np.array([np.median([o.se[i] for o in good]) for i in range(2)])
    a = np.asarray(model.jacobian) * scale / units[:, None]
    b = (np.asarray(problem.target) - np.asarray(model.offset)) / units
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    return np.clip(lsq_linear(a, b, bounds=(low / scale, high / scale)).x * scale, low, high)


def _at_bound(x, problem: Problem) -> list[str]:
    return [name for name, value, (lo, hi) in zip(("f0", "mu"), x, problem.bounds)
            if np.isclose(value, lo, rtol=1e-9, atol=1e-15) or np.isclose(value, hi, rtol=1e-9)]


def propose(history: list[Observation], problem: Problem, failures: int = 0):
    """The next parameters (f0, mu), the surrogate, and the parameters at their bounds:
    the surrogate's Gauss-Newton step in units of the DEM scatter inside the trust region
    around the best evaluation (halved ``failures`` times) and the bounds."""
    model = surrogate(history, problem)
    base = np.asarray(history[_best(history, problem.target)].x, dtype=float)
    fraction, floor, mu_radius = problem.trust
    radius = np.array([max(fraction * base[0], floor), mu_radius]) * 0.5**failures
    low = np.maximum([b[0] for b in problem.bounds], base - radius)
    high = np.minimum([b[1] for b in problem.bounds], base + radius)
    solution = _solve(model, history, problem, low, high)
    return tuple(float(v) for v in solution), model, _at_bound(solution, problem)


def surrogate_solution(history: list[Observation], problem: Problem) -> tuple:
    """The surrogate's own estimate of the target's parameters, within the bounds but not the
    trust region (not a DEM result: it averages all evaluations through the affine model)."""
    model = surrogate(history, problem)
    solution = _solve(model, history, problem, [b[0] for b in problem.bounds],
                      [b[1] for b in problem.bounds])
    return tuple(float(v) for v in solution), tuple(float(v) for v in model.predict(solution))


@dataclass
class SearchResult:
    history: list = field(default_factory=list)
    notes: list = field(default_factory=list)      # how each evaluation's x was chosen
    best: int = 0
    stop: str = ""
    surrogate: Surrogate | None = None
    at_bound: list = field(default_factory=list)


def search(response: Callable[[tuple], Observation], start, problem: Problem, budget: int,
           progress: Callable[[str], None] = print) -> SearchResult:
    """Run the search (module docstring): ``response(x)`` evaluates x = (f0, mu) and returns
    an :class:`Observation`; at most ``budget`` evaluations."""
    if int(budget) < 1:
        raise ParameterError("budget", budget, ">= 1 evaluation")
    result = SearchResult()
    x, note, failures = tuple(float(v) for v in start), "start", 0
    while True:
        observation = response(x)
        result.history.append(observation)
        result.notes.append(note)
        failures += not observation.ok
        k = len(result.history)
        progress(f"evaluation {k}/{budget}: f0 = {x[0] * 1e9:.4g} nN, mu = {x[1]:.4g}: "
                 + (f"c = {observation.y[0]:.0f} Pa, phi_lin = {observation.y[1]:.1f} deg, "
                    f"distance {distance(observation, problem.target):.2f}"
                    if observation.ok else "failed"))
        good = [o for o in result.history if o.ok]
        if good:
            result.best = _best(result.history, problem.target)
        if observation.ok and distance(observation, problem.target) <= problem.tolerance:
            result.stop = "converged"
            break
        if not good:
            result.stop = "failed"
            break
        x, result.surrogate, result.at_bound = propose(result.history, problem, failures)
        if k >= budget:
            result.stop = "budget"
            break
        if any(all(abs(x[i] - o.x[i]) <= problem.stall[i] for i in range(2))
               for o in result.history):
            result.stop = "stalled"
            break
        note = "surrogate step" + (f" (at the bound of {', '.join(result.at_bound)})"
                                   if result.at_bound else "")
    if good:  # the final surrogate, fitted to every evaluation (reported)
        result.surrogate = surrogate(result.history, problem)
    return result


# ----------------------------------------------------------------------------- physics
def kappa_of(kc: float) -> float:
    return LudingParameters(k1=K1, k2=K2, kc=kc, f0=0.0).kappa


def typical_contact_force(area_fraction=NOMINAL_AREA_FRACTION,
                          coordination=NOMINAL_COORDINATION, diameter=3e-6, thickness=3e-6,
                          sigma=SIGMA_PRE) -> float:
    """F_N = pi sigma d L_z / (phi Z) [N], the mean force per contact
    (:func:`micro.contact.groups.mean_contact_force`; default phi, Z: the presheared cells)."""
    return groups.mean_contact_force(sigma, diameter, thickness, area_fraction, coordination)


def f_min_of(f0: float, kc: float, contact_force: float) -> float:
    """|f_min| = (1 + kappa) f0 + kappa F_N [N] (Tomas' line of the constant-k2 law,
    :func:`micro.contact.groups.pull_off`; :func:`degenerate_line` inverts it)."""
    law = LudingParameters(k1=K1, k2=K2, kc=kc, f0=f0)
    return groups.pull_off(law, contact_force, constant_k2=True)


def degenerate_line(f_min: float, contact_force: float, kcs) -> list[dict]:
    """The (kc, f0) pairs with the same |f_min| at F_N (f0 < 0: not reachable at that kc)."""
    rows = []
    for kc in kcs:
        kappa = kappa_of(float(kc))
        rows.append({"kc": float(kc), "kappa": kappa,
                     "f0": (f_min - kappa * contact_force) / (1.0 + kappa)})
    return rows


def start_point(target_cohesion: float, kc: float, mu_start: float) -> tuple[float, float]:
    """f0 from the linear cohesion law at the nominal F_N, and the friction guess."""
    f_min = max(target_cohesion - COHESION_INTERCEPT, 0.0) / COHESION_SLOPE
    kappa = kappa_of(kc)
    f0 = (f_min - kappa * typical_contact_force()) / (1.0 + kappa)
    return (float(np.clip(f0, *BOUNDS[0])), float(np.clip(mu_start, *BOUNDS[1])))


def prior_jacobian(kc: float) -> tuple:
    return ((COHESION_SLOPE * (1.0 + kappa_of(kc)), 0.0), (0.0, PRIOR_PHI_PER_MU))


# ----------------------------------------------------------------------------- DEM evaluation
def evaluation_spec(f0: float, mu: float, *, kc: float, mode: Mode, seed: int) -> dict:
    """Every input of one evaluation (recorded with its row; its runs are keyed by them)."""
    return {"k1": K1, "k2": K2, "kc": float(kc), "f0": float(f0), "mu": float(mu),
            "restitution": 0.5, "particles": mode.particles, "seed": int(seed),
            "inertial": mode.inertial, "kappa_s": 1e3, "sigma_pre": SIGMA_PRE,
            "fractions": list(FRACTIONS), "failure_strain": mode.failure_strain,
            "max_strain": 2.0, "samples": 150, "smoothing": 0.03, "drop": 0.03,
            "version": package_version()}


def _preshear_of(spec: dict):
    return preshear_spec(k1=spec["k1"], k2=spec["k2"], kc=spec["kc"], f0=spec["f0"],
                         mu=spec["mu"], restitution=spec["restitution"],
                         particles=spec["particles"], seed=spec["seed"],
                         inertial=spec["inertial"], kappa_s=spec["kappa_s"],
                         sigma_pre=spec["sigma_pre"], max_strain=spec["max_strain"])


def run_evaluation(spec: dict, runner: Runner) -> dict:
    """One yield locus of ``spec`` (its preshear, then its shear points, through ``runner``:
    stored runs reused), as plain data; a preshear without steady state or a diverged run is
    returned with its error. The seconds are those of the runs in their workers (the points
    summed)."""
    pre_spec = _preshear_of(spec)
    [test] = yield_runs(runner, [pre_spec], spec["fractions"], spec["failure_strain"],
                        samples=spec["samples"], smoothing=spec["smoothing"], drop=spec["drop"])
    seconds = test.preshear_seconds + test.points_seconds
    failed = next((run["failed"] for run in (test.pre, *test.points) if "failed" in run), None)
    if failed is not None:
        return {"error": failed, "wall_seconds": seconds}
    record = test.record
    late = record["strain"] >= 0.5 * record["strain"][-1]
    coordination = float(record["coordination"][late].mean())
    cell = cell_of(pre_spec.params)
    packing = cell.scene.particles
    area_fraction = float(np.pi * np.sum(packing.radius**2)) / (
        float(cell.scene.box.length[0]) * float(record["height"][-1]))
    force = typical_contact_force(area_fraction, coordination, packing.mean_diameter,
                                  packing.thickness, spec["sigma_pre"])
    points = test.points
    return {"error": "", "preshear": list(test.preshear), "steady_strain": test.steady_strain,
            "sigma": np.array([p["sigma"] for p in points]),
            "tau": np.array([p["tau"] for p in points]),
            "target_sigma": np.array([p["target_sigma"] for p in points]),
            "failure_strain_at": np.array([p["strain"] for p in points]),
            "kind": [p["kind"] for p in points], "area_fraction": area_fraction,
            "coordination": coordination, "contact_force": force,
            "kappa": LudingParameters(k1=spec["k1"], k2=spec["k2"], kc=spec["kc"], f0=spec["f0"],
                                      restitution=spec["restitution"]).kappa,
            "f_min": f_min_of(spec["f0"], spec["kc"], force),
            "preshear_seconds": test.preshear_seconds, "points_seconds": test.points_seconds,
            "wall_seconds": seconds, "scaling": test.pre["scaling"]}


def line_locus(sigma, tau, confidence: float = 0.95) -> dict:
    """Least-squares line tau = c + sigma tan(phi_lin) with t intervals (as in
    :func:`homogenize.yield_locus.evaluate`) and standard errors, for any sign of c and phi."""
    sigma, tau = np.asarray(sigma, dtype=float), np.asarray(tau, dtype=float)
    fit = line_fit(sigma, tau, confidence)
    b, c = float(fit.slope), float(fit.intercept)
    se_b, se_c = float(fit.slope_stderr), float(fit.intercept_stderr)
    return {"cohesion": c, "phi_lin": math.degrees(math.atan(b)),
            "cohesion_interval": fit.intercept_interval,
            "phi_lin_interval": tuple(math.degrees(math.atan(v)) for v in fit.slope_interval),
            "cohesion_se": se_c, "phi_lin_se": math.degrees(se_b / (1.0 + b * b))}


def observation_of(x, result: dict) -> tuple[Observation, dict | None]:
    """The search's view of a stored evaluation, and the line locus (None if it failed)."""
    if result.get("error"):
        return Observation(tuple(x)), None
    line = line_locus(result["sigma"], result["tau"])
    keys = ("cohesion", "phi_lin")
    return Observation(tuple(x), y=tuple(line[k] for k in keys),
                       low=tuple(line[f"{k}_interval"][0] for k in keys),
                       high=tuple(line[f"{k}_interval"][1] for k in keys),
                       se=tuple(line[f"{k}_se"] for k in keys)), line


def full_locus(result: dict):
    """:func:`homogenize.yield_locus.evaluate` of the evaluation (the linearised locus only is
    used, so a preshear point above it is accepted), or (None, why) where it is no valid
    Mohr-Coulomb locus."""
    points = list(zip(result["sigma"].tolist(), result["tau"].tolist()))
    try:
        return evaluate(tuple(result["preshear"]), points, above_tolerance=np.inf), None
    except ValueError as error:
        return None, str(error)


# ----------------------------------------------------------------------------- report
def _figure(rows, best, target, model, solution, line, kc, out):
    figure, axes = plt.subplots(1, 3, figsize=(15, 4.8), constrained_layout=True)
    ok = [r for r in rows if r["ok"]]
    # 1. path in parameter space with the surrogate's target lines
    axis = axes[0]
    f0 = np.array([r["f0"] for r in rows]) * 1e9
    mu = np.array([r["mu"] for r in rows])
    axis.plot(f0, mu, "-", color="0.6", zorder=1)
    for r in rows:
        axis.annotate(str(r["index"]), (r["f0"] * 1e9, r["mu"]), textcoords="offset points",
                      xytext=(5, 4), fontsize=8)
    scatter = axis.scatter([r["f0"] * 1e9 for r in ok], [r["mu"] for r in ok],
                           c=[min(r["distance"], 10.0) for r in ok], cmap="viridis_r",
                           vmin=0, vmax=max(2.0, min(10.0, max(r["distance"] for r in ok))),
                           zorder=2, edgecolor="k")
    failed = [r for r in rows if not r["ok"]]
    if failed:
        axis.plot([r["f0"] * 1e9 for r in failed], [r["mu"] for r in failed], "rx",
                  label="failed")
    figure.colorbar(scatter, ax=axis, label="distance to target [DEM 95 % intervals]")
    axis.plot(best["f0"] * 1e9, best["mu"], "*", ms=16, mfc="none", mec="C3", label="best")
    span_f, span_mu = max(1.3 * f0.max(), 10.0), max(1.6, 1.1 * mu.max())
    if model is not None:
        grid_f, grid_mu = np.meshgrid(np.linspace(0.0, span_f, 121), np.linspace(0.0, span_mu, 121))
        jac, off = np.asarray(model.jacobian), np.asarray(model.offset)
        for i, (colour, label) in enumerate((("C0", "surrogate: cohesion = target"),
                                             ("C1", "surrogate: phi_lin = target"))):
            level = off[i] + jac[i, 0] * grid_f * 1e-9 + jac[i, 1] * grid_mu - target[i]
            if level.min() < 0 < level.max():
                axis.contour(grid_f, grid_mu, level, levels=[0.0], colors=colour,
                             linestyles="--")
            axis.plot([], [], "--", color=colour, label=label)
        axis.plot(solution[0] * 1e9, solution[1], "P", ms=10, color="C3", mfc="none",
                  label="surrogate's estimate")
    axis.set_xlim(0, span_f)
    axis.set_ylim(0, span_mu)
    axis.set_xlabel(f"f0 [nN] (kc = {kc:.3g} N/m)")
    axis.set_ylabel("Coulomb friction mu")
    axis.set_title("search path in (f0, mu)", fontsize=10)
    axis.legend(fontsize=7, loc="upper right")
    # 2. the loci against the target
    axis = axes[1]
    sigma = np.linspace(0.0, 1.15 * SIGMA_PRE, 50)
    axis.plot(sigma, target[0] + sigma * math.tan(math.radians(target[1])), "k--", lw=2,
              label=f"target: c = {target[0]:.0f} Pa, phi = {target[1]:.1f} deg")
    for r in ok:
        is_best = r["index"] == best["index"]
        axis.plot(sigma, r["cohesion"] + sigma * math.tan(math.radians(r["phi_lin"])),
                  color="C3" if is_best else "0.65", lw=2 if is_best else 1,
                  zorder=3 if is_best else 1,
                  label=f"best (#{r['index']})" if is_best else None)
        axis.annotate(str(r["index"]), (sigma[-1], r["cohesion"] + sigma[-1] * math.tan(
            math.radians(r["phi_lin"]))), fontsize=7, color="0.4")
    points = np.array(best["shear_points"])
    axis.plot(points[:, 0], points[:, 1], "o", color="C3", label="best: shear points")
    axis.plot(*best["preshear"], "s", color="C3", mfc="none", label="best: preshear point")
    axis.set_xlabel("normal stress sigma [Pa]")
    axis.set_ylabel("shear stress tau [Pa]")
    axis.set_title(f"yield loci at sigma_pre = {SIGMA_PRE / 1e3:g} kPa", fontsize=10)
    axis.legend(fontsize=7)
    axis.set_ylim(bottom=0)
    # 3. the (f0, kc) line of the best |f_min|
    axis = axes[2]
    kcs = np.array([r["kc"] for r in line])
    f0s = np.array([r["f0"] for r in line]) * 1e9
    axis.semilogx(kcs, np.where(f0s >= 0, f0s, np.nan), "C2-",
                  label=f"|f_min| = {best['f_min'] * 1e9:.0f} nN at F_N = "
                        f"{best['contact_force'] * 1e9:.0f} nN")
    axis.plot(kc, best["f0"] * 1e9, "*", ms=14, color="C3", label="calibrated (kc fixed)")
    axis.axvline(KC_TABLE1, color="0.6", ls=":", label="Table 1 kc = 8e8 N/m")
    axis.set_xlabel("kc [N/m]")
    axis.set_ylabel("f0 [nN] giving the same |f_min|")
    axis.set_title("what the locus cannot separate: the (f0, kc) line", fontsize=10)
    axis.legend(fontsize=7)
    figure.savefig(out / "calibration.png", dpi=120)
    plt.close(figure)


def _fmt_interval(interval, spec="{:.0f}"):
    return "-" if interval is None else "[" + ", ".join(spec.format(v) for v in interval) + "]"


def _markdown(payload) -> str:
    target, best = payload["target"], payload["best"]
    lines = [f"# Calibration to a target yield locus ({payload['mode']} mode)", "",
             f"Target at sigma_pre = {SIGMA_PRE:g} Pa: cohesion {target['cohesion']:.0f} Pa, "
             f"phi_lin {target['phi']:.1f} deg. kc fixed at {payload['kc']:.3g} N/m "
             f"(kappa = {payload['kappa']:.3f}); calibrated f0 and mu. "
             f"{payload['particles']} discs, I = {payload['inertial']:g}, seed "
             f"{payload['seed']}; budget {payload['budget']} loci; stop: {payload['stop']}.", "",
             "| # | f0 [nN] | mu | \\|f_min\\| [nN] | phi_lin [deg] | cohesion [Pa] | tau_pre [Pa] "
             "| z_c | z_phi | distance | wall [s] | how chosen |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in payload["evaluations"]:
        if r["ok"]:
            lines.append(
                f"| {r['index']} | {r['f0'] * 1e9:.3g} | {r['mu']:.3g} | "
                f"{r['f_min'] * 1e9:.3g} | {r['phi_lin']:.1f} "
                f"{_fmt_interval(r['phi_lin_interval'], '{:.1f}')} | {r['cohesion']:.0f} "
                f"{_fmt_interval(r['cohesion_interval'])} | {r['preshear'][1]:.0f} | "
                f"{r['z'][0]:+.2f} | {r['z'][1]:+.2f} | {r['distance']:.2f} | "
                f"{r['wall_seconds']:.0f}{' (stored)' if r['reused'] else ''} | {r['note']} |")
        else:
            lines.append(f"| {r['index']} | {r['f0'] * 1e9:.3g} | {r['mu']:.3g} | - | failed | "
                         f"{r['error'][:60]} | - | - | - | - | {r['wall_seconds']:.0f} | "
                         f"{r['note']} |")
    reach = payload["reach"]
    lines += ["", f"Best: #{best['index']}, f0 = {best['f0'] * 1e9:.3g} nN, mu = "
              f"{best['mu']:.3g}: cohesion {best['cohesion']:.0f} Pa "
              f"{_fmt_interval(best['cohesion_interval'])}, phi_lin {best['phi_lin']:.1f} deg "
              f"{_fmt_interval(best['phi_lin_interval'], '{:.1f}')} (95 %); misses "
              f"{best['cohesion'] - target['cohesion']:+.0f} Pa and "
              f"{best['phi_lin'] - target['phi']:+.1f} deg, distance {best['distance']:.2f} "
              f"DEM intervals. |f_min| = {best['f_min'] * 1e9:.3g} nN at F_N = "
              f"{best['contact_force'] * 1e9:.3g} nN.", "",
              f"Reach: the target locus passes sigma_pre at tau = {reach['target_tau_at_pre']:.0f} "
              f"Pa (tau/sigma = {reach['target_ratio']:.2f}); the evaluations' steady preshear "
              f"tau_pre/sigma_pre ranged {reach['ratio_range'][0]:.2f}-"
              f"{reach['ratio_range'][1]:.2f}; the highest shear point over tau_pre ranged "
              f"{reach['points_over_preshear_range'][0]:.2f}-"
              f"{reach['points_over_preshear_range'][1]:.2f} (above 1: the cell, held still "
              f"at sigma_sh before it shears, peaks above its steady preshear stress).", "",
              f"Resolution: the best locus' 95 % half-widths are "
              f"{(best['cohesion_interval'][1] - best['cohesion_interval'][0]) / 2:.0f} Pa and "
              f"{(best['phi_lin_interval'][1] - best['phi_lin_interval'][0]) / 2:.1f} deg "
              f"(four shear points, two degrees of freedom): a match within them says no more "
              f"than that.", "",
              "Degeneracy: the same |f_min| (so, to first order, the same locus) follows from "
              "every (f0, kc) on the line f0 = (|f_min| - kappa F_N) / (1 + kappa):", "",
              "| kc [N/m] | kappa | f0 [nN] |", "|---|---|---|"]
    for r in payload["degenerate_line"][::3]:
        lines.append(f"| {r['kc']:.3g} | {r['kappa']:.3f} | "
                     f"{r['f0'] * 1e9:.3g} |" if r["f0"] >= 0 else
                     f"| {r['kc']:.3g} | {r['kappa']:.3f} | (< 0: unreachable) |")
    jac, sol = payload["surrogate"]["jacobian"], payload["surrogate"]["solution"]
    lines += ["", f"Surrogate sensitivities (fitted to {payload['surrogate']['used']} loci): "
              f"dc/df0 = {jac[0][0] * 1e-9:.3g} Pa/nN (prior {payload['prior_jacobian'][0][0] * 1e-9:.3g}), "
              f"dc/dmu = {jac[0][1]:.3g} Pa, dphi/df0 = {jac[1][0] * 1e-9:.3g} deg/nN, "
              f"dphi/dmu = {jac[1][1]:.3g} deg (prior {payload['prior_jacobian'][1][1]:.3g}). "
              f"Its own estimate of the target's parameters (all loci averaged through the "
              f"affine model, not a DEM result): f0 = {sol['f0'] * 1e9:.3g} nN, mu = "
              f"{sol['mu']:.3g}, predicted cohesion {sol['predicted_cohesion']:.0f} Pa and "
              f"phi_lin {sol['predicted_phi_lin']:.1f} deg.", "",
              f"Wall time {payload['wall_seconds']:.0f} s in this run ({payload['computed']} "
              f"loci computed, {payload['reused']} reused from `runs/`); the loci took "
              f"{payload['dem_seconds']:.0f} s in all when they were computed.", ""]
    return "\n".join(lines)


def _arguments(argv):
    arguments = parser("python -m studies.calibration", __doc__.splitlines()[0],
                       "results/calibration")
    arguments.add_argument("--target-phi", type=real(0, 90, low_open=True, high_open=True,
                                                     unit="deg"),
                           default=EXPERIMENT["phi"],
                           help="target phi_lin [deg] (default: TiO2, %(default)g)")
    arguments.add_argument("--target-cohesion", type=real(0, 1e7, unit="Pa"),
                           default=EXPERIMENT["cohesion"],
                           help="target cohesion [Pa] (default: TiO2, %(default)g)")
    arguments.add_argument("--kc", type=real(0, 1e12, unit="N/m"), default=KC_TABLE1,
                           help="fixed cohesive stiffness kc [N/m], e.g. an AFM fit's "
                                "(default: Table 1, %(default)g)")
    arguments.add_argument("--mu-start", type=real(*BOUNDS[1]), default=0.5,
                           help="Coulomb friction mu [-] of the first evaluation, within the "
                                "search bounds (default: %(default)g)")
    arguments.add_argument("--budget", type=integer(1, 100), default=None,
                           help="most yield loci (default: 8; quick 4)")
    arguments.add_argument("--tolerance", type=real(0, 100, low_open=True), default=1.0,
                           help="stop at this distance [DEM 95 %% intervals] (default: 1)")
    arguments.add_argument("--seed", type=integer(0), default=1,
                           help="packing seed (all loci)")
    add_run_options(arguments, store=True)
    return arguments.parse_args(argv)


def main(argv=None):
    options = _arguments(argv)
    mode = by_mode(options, MODES["default"], MODES["quick"])
    budget = mode.budget if options.budget is None else options.budget
    target = (float(options.target_cohesion), float(options.target_phi))
    kc = float(options.kc)
    problem = Problem(target=target, prior_jacobian=prior_jacobian(kc),
                      tolerance=options.tolerance)
    start_x = start_point(target[0], kc, options.mu_start)
    start = time.perf_counter()
    records = []

    with Runner.from_options(options, store=options.out / "runs", progress="DEM runs") as runner:
        out = output_folder(options.out)

        def response(x):
            spec = evaluation_spec(x[0], x[1], kc=kc, mode=mode, seed=options.seed)
            computed = runner.computed
            result = run_evaluation(spec, runner)
            observation, line = observation_of(x, result)
            records.append({"spec": spec, "result": result, "line": line,
                            "reused": runner.computed == computed})
            return observation

        outcome = search(response, start_x, problem, budget)
    wall = time.perf_counter() - start

    rows = []
    for k, (observation, record, note) in enumerate(zip(outcome.history, records,
                                                         outcome.notes)):
        result, spec = record["result"], record["spec"]
        row = {"index": k + 1, "f0": spec["f0"], "mu": spec["mu"], "kc": kc,
               "ok": observation.ok, "note": note, "reused": record["reused"],
               "wall_seconds": float(result["wall_seconds"]), "error": result.get("error", ""),
               "spec": spec}
        if observation.ok:
            locus, why = full_locus(result)
            row.update({**record["line"], "z": misses(observation, target),
                        "distance": distance(observation, target),
                        "f_min": result["f_min"], "contact_force": result["contact_force"],
                        "kappa": result["kappa"], "area_fraction": result["area_fraction"],
                        "coordination": result["coordination"],
                        "preshear": result["preshear"], "steady_strain": result["steady_strain"],
                        "shear_points": np.column_stack([result["sigma"], result["tau"]]),
                        "failure_kinds": result["kind"],
                        "points_over_preshear": float(np.max(result["tau"])
                                                      / result["preshear"][1]),
                        "preshear_seconds": result["preshear_seconds"],
                        "points_seconds": result["points_seconds"],
                        "locus": locus.to_dict() if locus else None, "locus_note": why,
                        "scaling": result["scaling"]})
        rows.append(row)
    if not any(r["ok"] for r in rows):
        raise ParameterError("evaluations", [r["error"] for r in rows],
                             "at least one yield locus (every evaluation failed)")
    best = rows[outcome.best]
    line = degenerate_line(best["f_min"], best["contact_force"], np.geomspace(1e7, 1e10, 16))
    model = outcome.surrogate
    solution, predicted = surrogate_solution(outcome.history, problem)
    ok = [r for r in rows if r["ok"]]
    target_tau = target[0] + SIGMA_PRE * math.tan(math.radians(target[1]))
    ratios = [r["preshear"][1] / r["preshear"][0] for r in ok]
    reach = {"target_tau_at_pre": target_tau, "target_ratio": target_tau / SIGMA_PRE,
             "ratio_range": (min(ratios), max(ratios)),
             "points_over_preshear_range": (min(r["points_over_preshear"] for r in ok),
                                            max(r["points_over_preshear"] for r in ok)),
             "note": ("the preshear point ends a Jenike locus, so the target needs a steady "
                      "tau_pre of at least the target locus' tau at sigma_pre")}
    payload = {
        "mode": mode.name, "target": {"cohesion": target[0], "phi": target[1],
                                      "sigma_pre": SIGMA_PRE},
        "kc": kc, "k1": K1, "k2": K2, "kappa": kappa_of(kc), "particles": mode.particles,
        "inertial": mode.inertial, "seed": options.seed, "budget": budget,
        "tolerance": options.tolerance, "stop": outcome.stop, "at_bound": outcome.at_bound,
        "converged": outcome.stop == "converged", "start": {"f0": start_x[0], "mu": start_x[1]},
        "prior_jacobian": problem.prior_jacobian, "bounds": problem.bounds,
        "method": ("Gauss-Newton steps of a Bayesian affine surrogate of (cohesion, phi_lin) in "
                   "(f0, mu), fitted to every evaluation with a physics prior on its Jacobian, "
                   "box-constrained and trust-region limited around the best evaluation; stop "
                   "when the target lies inside an evaluation's 95 % intervals, at a stalled "
                   "step or at the budget (module docstring of studies.calibration)"),
        "physics": ("|f_min| = (1 + kappa) f0 + kappa F_N, kappa = kc (k2 - k1)/(k1 (k2 + kc)),"
                    " F_N = pi sigma_pre d L_z/(phi Z); the locus identifies |f_min| and mu, not"
                    " kc and f0 separately: kc is fixed"),
        "evaluations": rows, "best": best, "final_locus": best.get("locus"),
        "degenerate_line": line, "reach": reach,
        "surrogate": {"offset": model.offset, "jacobian": model.jacobian, "used": model.used,
                      "solution": {"f0": solution[0], "mu": solution[1],
                                   "predicted_cohesion": predicted[0],
                                   "predicted_phi_lin": predicted[1]}},
        "wall_seconds": wall, "computed": sum(not r["reused"] for r in rows),
        "reused": sum(r["reused"] for r in rows),
        "dem_seconds": sum(r["wall_seconds"] for r in rows),
    }
    write_json(out / "calibration.json", payload)
    if best["locus"] is not None:
        save_json(YieldLocus.from_dict(best["locus"]), out / "calibration_locus.json")
    else:  # no valid Mohr-Coulomb locus (c < 0 or phi_lin <= 0): the line and why
        write_json(out / "calibration_locus.json", {
            k: best[k] for k in ("cohesion", "phi_lin", "cohesion_interval", "phi_lin_interval",
                                 "preshear", "shear_points", "locus_note")})
    (out / "calibration.md").write_text(_markdown(payload))
    _figure(rows, best, target, model, solution, line, kc, out)
    print(f"best #{best['index']}: f0 = {best['f0'] * 1e9:.3g} nN, mu = {best['mu']:.3g}: "
          f"c = {best['cohesion']:.0f} Pa, phi_lin = {best['phi_lin']:.1f} deg, distance "
          f"{best['distance']:.2f}; stop: {outcome.stop} after {len(rows)} loci; wall time "
          f"{wall:.0f} s")
    headline({"best": {k: best[k] for k in ("index", "f0", "mu", "f_min", "cohesion",
                                             "phi_lin", "distance")},
              "evaluations": len(rows), "stop": outcome.stop, "budget": budget,
              "wall_seconds": wall})
    return payload


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.calibration"))
