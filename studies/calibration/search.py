"""The search of :mod:`studies.calibration`, free of any DEM: from the evaluations so far
(:class:`Observation`: parameters x = (f0, mu), responses y = (cohesion, phi_lin) with their
95 % intervals), a Bayesian affine surrogate of the response, its box-constrained Gauss-Newton
step inside a trust region, and the loop that stops at the target, a stalled step or the
budget (:func:`search`). The method is the study's docstring, "Search method"
(:mod:`studies.calibration.cli`); the tests run it on an analytic response.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import lsq_linear

from micro.validation import ParameterError

SCALE = (1e-8, 0.1)                               # the search's units of (f0 [N], mu)
BOUNDS = ((0.0, 4e-7), (0.05, 1.5))               # (f0 [N], mu)
TRUST = (0.5, 2e-8, 0.3)                          # f0: +- max(50 %, 20 nN); mu: +- 0.3
STALL = (5e-10, 5e-3)                             # a step this close to an evaluation stalls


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
    """Bayesian affine regression of each response on the scaled parameters (the study's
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
    """Run the search (the study's docstring): ``response(x)`` evaluates x = (f0, mu) and returns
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
