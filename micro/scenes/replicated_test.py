"""The replicated shear test: a yield locus as a measurement (docs/physics.md section 8,
"The replicated shear test").

For each preparation (one cell per independent packing):

1. **Preshear to a critical state**: shear in chunks of ``chunk_strain`` until
   :func:`micro.scenes.protocol.critical_state` accepts tau and the cell height over the last
   ``critical_window`` of strain (after at least ``min_strain``, with at least ``min_blocks``
   independent blocks), at most ``max_strain``. Defaults: a 1.0 strain window and 5 blocks
   (measured on 100-disc kc = 8e8 cells at I = 1e-2: tau_int about 0.025 strain for tau and
   0.04 for the height, so a 0.5 window holds only 3-5 blocks of 4 tau_int).
2. **Snapshots**: the state at detection and after every further ``snapshot_spacing`` of
   steady shear, ``snapshots`` in all; sigma_pre is the mean of the whole steady record (the
   critical window plus the snapshot stretch). tau_pre is either that record's mean, with
   block standard errors (:func:`micro.scenes.series_statistics.trend`), or - with
   **references** - the same statistic as the points on the continued steady preshear: from
   every snapshot the shear simply goes on at sigma_pre (no unload, no rest) for
   ``failure_strain``, and tau_pre is the window mean of step 4 over those curves (the same
   snapshots, the same strains, the same estimator as the points).
3. **Points** from every snapshot, at every target sigma of ``shear_sigmas`` and at the
   **control** sigma_sh = sigma_pre, each through the same steps: unload the shear stress
   (:meth:`ShearCell.unload <micro.scenes.periodic_shear.ShearCell.unload>`: reversed shear
   until tau is about 0, at ``unload_speed`` times the shear rate; a cell without that method
   is flagged), aim the normal stress at
   sigma_sh and hold the cell still for ``relax_contacts`` contact times, then shear for
   ``failure_strain``. The curves of one sigma (all preparations and snapshots) share a strain
   grid.
4. **Failure stress**: the mean of tau over ``failure_window`` (strain after the start of the
   shear at sigma_sh, fixed in advance), per curve, then over the curves
   (:func:`micro.scenes.failure_statistics.window_failure`; the bias table of the estimators is
   in docs/physics.md); sigma of a point is the mean measured sigma over the same window. The
   interval of a point is the t interval of the per-curve values over the preparations'
   means when there are >= 2 preparations, else over the snapshots (snapshots of one
   preparation are correlated: say so with one preparation).
5. **Checks, as flags** (strings; a physical outcome, never an exception): the control's
   interval does not contain tau_pre (the estimator or the protocol is biased; with references
   the paired excess control - reference per snapshot is reported too, its interval as a
   point's, and flagged when that interval excludes 0); the preshear
   point lies more than 2 combined standard errors off the line through the points (either
   side); tau was not unloaded; a point at sigma_sh < sigma_pre lies above tau_pre by more
   than 2 combined standard errors (by any amount where a point has no standard error).

The locus itself is :func:`homogenize.yield_locus.evaluate` of the result's points with
``replicates`` (per point an array (preparations, snapshots) of per-curve values:
:meth:`ReplicatedTest.replicates`) and, with >= 2 preparations, ``common_seeds`` and
``preshear_replicates`` = :attr:`ReplicatedTest.tau_pre_values`: the hierarchical bootstrap that
draws the preparations jointly for every point (docs/homogenize.md "Bootstrap intervals").

Three composable steps: :func:`preshear_to_critical_state` (steps 1-2, one preparation),
:func:`shear_curve` (step 3, one curve) and :func:`assemble` (steps 4-5).
:func:`replicated_yield_test` runs them in one process, the curves on ``workers`` threads
(:mod:`micro.dem.ensemble`: the step kernels release the interpreter lock; each run's numbers
are those it gives alone); the studies run the first two as stored runs
(``studies.pipeline.runs.replicated_runs``).
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from micro.scenes.cell import Cell, ShearRecord
from micro.scenes.failure_statistics import window_failure
from micro.scenes.critical_state import shear_to_critical_state
from micro.scenes.protocol import CriticalState
from micro.scenes.series_statistics import trend
from micro.validation import ParameterError, positive


@dataclass(frozen=True)
class ReplicatedPoint:
    """One point of a replicated test: target and measured sigma [Pa], the failure stress tau
    [Pa] (window mean over all curves), its standard error and 95 % interval (module
    docstring, step 4), the per-curve values (preparations, snapshots) [Pa] and whether it is
    the control at sigma_pre."""

    target_sigma: float
    sigma: float
    tau: float
    tau_error: float
    tau_interval: tuple[float, float]
    values: np.ndarray = field(repr=False)
    control: bool = False

    @property
    def n(self) -> int:
        return int(self.values.size)


@dataclass(frozen=True)
class ReplicatedTest:
    """The result: sigma_pre, tau_pre [Pa] with tau_pre's standard error and 95 % interval
    (over the preparations' steady means with >= 2 preparations, else from the block means of
    the one steady record) and the per-preparation steady means, the critical-state detection
    per preparation, the points (shear points, then the control), the flags, the offset of the
    preshear point from the weighted line through the points in combined standard errors and
    that standard error [Pa] (None with fewer than two points), the ensemble curves per target
    sigma ({sigma: (strain grid, curves (n, samples))}), the reverse strains of the unloading,
    the wall time [s], how tau_pre was read ("record": the steady record's mean; "continuation":
    the window mean of the continued preshear from the snapshots, module docstring step 2),
    the steady record's mean tau_pre_record [Pa] either way, and with references the paired
    excess of the control over them (mean, 95 % interval) [Pa]."""

    sigma_pre: float
    tau_pre: float
    tau_pre_error: float
    tau_pre_interval: tuple[float, float]
    tau_pre_values: tuple[float, ...]
    critical: tuple[CriticalState, ...]
    points: tuple[ReplicatedPoint, ...]
    control: ReplicatedPoint
    flags: tuple[str, ...]
    preshear_offset: float | None
    preshear_spread: float | None
    curves: dict = field(repr=False)
    unload_strains: tuple[float, ...] = ()
    seconds: float = 0.0
    tau_pre_statistic: str = "record"
    tau_pre_record: float = math.nan
    control_excess: tuple[float, float, float] | None = None

    @property
    def shear_points(self) -> list[tuple[float, float]]:
        return [(p.sigma, p.tau) for p in self.points]

    def replicates(self) -> list[np.ndarray]:
        """Per shear point the per-curve values, shape (preparations, snapshots), for
        ``homogenize.yield_locus.evaluate(..., replicates=...)``."""
        return [p.values for p in self.points]


@dataclass(frozen=True)
class SteadyPreshear:
    """One preparation presheared to a critical state (module docstring, steps 1-2): the
    detection, the state arrays of the ``snapshots`` (:meth:`State.arrays
    <micro.dem.state.State.arrays>`), and the steady record (strain [-], tau [Pa], sigma [Pa]:
    the critical window plus the snapshot stretch)."""

    critical: CriticalState
    snapshots: tuple[dict, ...] = field(repr=False)
    strain: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    sigma: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class ShearCurve:
    """One shear-to-failure curve from a snapshot (module docstring, step 3): strain [-] from
    the start of the shear at sigma_sh, tau and sigma [Pa], the reverse strain of the
    unloading (NaN: the cell has no unload step) and the cell height [m] (the dilatancy at
    failure, :func:`homogenize.dilatancy.simple_shear_dilatancy`; None where not read)."""

    strain: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    sigma: np.ndarray = field(repr=False)
    reversed_strain: float = math.nan
    height: np.ndarray | None = field(repr=False, default=None)


def preshear_to_critical_state(cell: Cell, *, snapshots: int = 4,
                               snapshot_spacing: float = 0.2, max_strain: float = 4.0,
                               chunk_strain: float = 0.1, samples_per_chunk: int = 50,
                               critical_window: float = 1.0, min_strain: float = 1.0,
                               min_blocks: int = 5) -> SteadyPreshear:
    """Steps 1-2 of the module docstring on a fresh engine of ``cell``. Raises
    :class:`~micro.validation.ParameterError` naming ``max_strain`` when no critical state is
    reached within it (a physical outcome: callers that run many preparations report it)."""
    if not isinstance(snapshots, int) or snapshots < 1:
        raise ParameterError("snapshots", snapshots, "an int >= 1")
    engine = cell.engine()
    records, state, strain = shear_to_critical_state(
        cell, engine, max_strain=max_strain, chunk_strain=chunk_strain,
        samples_per_chunk=samples_per_chunk, window=critical_window, min_strain=min_strain,
        min_blocks=min_blocks)
    if not state.reached:
        raise ParameterError("max_strain", max_strain,
                             f"large enough to reach a critical state ({state.reason} "
                             f"after strain {strain:.3g})")
    record = ShearRecord.concatenate(records)
    start = record.strain[-1] - critical_window
    arrays = [engine.state.arrays()]
    for _ in range(snapshots - 1):
        records.append(cell.shear(engine, snapshot_spacing,
                                  max(int(samples_per_chunk * snapshot_spacing
                                          / chunk_strain), 4)))
        arrays.append(engine.state.arrays())
    record = ShearRecord.concatenate(records)
    steady = record.strain >= start
    return SteadyPreshear(critical=state, snapshots=tuple(arrays), strain=record.strain[steady],
                          tau=record.tau[steady], sigma=record.sigma[steady])


def shear_curve(cell: Cell, arrays: dict, sigma: float, *, failure_strain: float = 0.15,
                samples: int = 60, relax_contacts: float = 100.0,
                unload_speed: float = 1.0) -> ShearCurve:
    """Step 3 of the module docstring from the snapshot ``arrays`` at sigma_sh = ``sigma``
    [Pa]: unload tau (where the cell can, reversing at ``unload_speed`` times the shear rate),
    aim the normal stress at ``sigma``, hold still for ``relax_contacts`` contact times, shear
    ``failure_strain``."""
    engine = cell.engine(arrays)
    unload = getattr(cell, "unload", None)
    reversed_strain = math.nan
    if unload is not None:
        engine, reversed_strain = unload(engine, speed=unload_speed)
    engine = cell.with_normal_stress(engine, sigma)
    engine = cell.consolidate(engine, int(relax_contacts * cell.scene.steps_per_contact))
    record = cell.shear(engine, failure_strain, samples)
    return ShearCurve(strain=record.strain - record.strain[0], tau=record.tau,
                      sigma=record.sigma, reversed_strain=float(reversed_strain),
                      height=record.height)


def continued_preshear(cell: Cell, arrays: dict, *, failure_strain: float = 0.15,
                       samples: int = 60) -> ShearCurve:
    """A reference curve (module docstring, step 2): the steady preshear of the snapshot
    ``arrays`` continued for ``failure_strain`` at sigma_pre, without unload or rest
    (reversed_strain 0)."""
    record = cell.shear(cell.engine(arrays), failure_strain, samples)
    return ShearCurve(strain=record.strain - record.strain[0], tau=record.tau,
                      sigma=record.sigma, reversed_strain=0.0, height=record.height)


def _interval(values: np.ndarray) -> tuple[float, float, tuple[float, float]]:
    """Mean, standard error and 95 % t interval of a (preparations, snapshots) array: over
    the preparations' means if there are >= 2 preparations, else over the snapshots."""
    units = values.mean(axis=1) if values.shape[0] >= 2 else values[0]
    mean = float(values.mean())
    if units.size < 2:
        return mean, math.nan, (math.nan, math.nan)
    error = float(units.std(ddof=1) / math.sqrt(units.size))
    t = float(stats.t.ppf(0.975, units.size - 1))
    return mean, error, (mean - t * error, mean + t * error)


def _check_window(failure_window, failure_strain):
    a, b = (float(v) for v in failure_window)
    if not 0.0 <= a < b <= failure_strain:
        raise ParameterError("failure_window", failure_window,
                             f"(a, b) with 0 <= a < b <= failure_strain = {failure_strain:g}")
    return a, b


def replicated_yield_test(cells, shear_sigmas, *, snapshots: int = 4,
                          snapshot_spacing: float = 0.2, failure_strain: float = 0.15,
                          failure_window=(0.03, 0.12), samples: int = 60,
                          relax_contacts: float = 100.0, max_strain: float = 4.0,
                          chunk_strain: float = 0.1, samples_per_chunk: int = 50,
                          critical_window: float = 1.0, min_strain: float = 1.0,
                          min_blocks: int = 5, unload_speed: float = 1.0,
                          references: bool = False, workers: int = 1) -> ReplicatedTest:
    """The replicated shear test on ``cells`` (one cell per preparation, or one cell), each
    presheared at its sigma (all equal), at the targets ``shear_sigmas`` (< sigma_pre) plus the
    control (module docstring): :func:`preshear_to_critical_state` per cell, :func:`shear_curve`
    per snapshot and target (and with ``references`` :func:`continued_preshear` per snapshot)
    on ``workers`` threads, then :func:`assemble`. (The studies run the
    same two steps as separate stored runs: ``studies.pipeline.runs``.)"""
    start_time = time.perf_counter()
    cells = list(cells) if isinstance(cells, (list, tuple)) else [cells]
    if not cells:
        raise ParameterError("cells", cells, "at least one cell")
    sigma_pre_target = cells[0].sigma
    if any(c.sigma != sigma_pre_target for c in cells):
        raise ParameterError("cells", [c.sigma for c in cells],
                             "cells of one preshear stress (their sigma)")
    targets = check_targets(shear_sigmas, sigma_pre_target)
    if not isinstance(snapshots, int) or snapshots < 1:
        raise ParameterError("snapshots", snapshots, "an int >= 1")
    _check_window(failure_window, failure_strain)
    if not isinstance(workers, int) or workers < 1:
        raise ParameterError("workers", workers, "an int >= 1")

    preshears = [preshear_to_critical_state(
        cell, snapshots=snapshots, snapshot_spacing=snapshot_spacing, max_strain=max_strain,
        chunk_strain=chunk_strain, samples_per_chunk=samples_per_chunk,
        critical_window=critical_window, min_strain=min_strain, min_blocks=min_blocks)
        for cell in cells]
    tasks = [(cell, snapshot, sigma) for sigma in targets + ([None] if references else [])
             for cell, preshear in zip(cells, preshears) for snapshot in preshear.snapshots]

    def curve(task):
        cell, snapshot, sigma = task
        if sigma is None:
            return continued_preshear(cell, snapshot, failure_strain=failure_strain,
                                      samples=samples)
        return shear_curve(cell, snapshot, sigma, failure_strain=failure_strain,
                           samples=samples, relax_contacts=relax_contacts,
                           unload_speed=unload_speed)

    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="replica") as pool:
            curves = list(pool.map(curve, tasks))
    else:
        curves = [curve(task) for task in tasks]
    per_target = len(cells) * snapshots
    return assemble(preshears, [curves[k * per_target:(k + 1) * per_target]
                                for k in range(len(targets))], targets,
                    failure_window=failure_window,
                    references=curves[len(targets) * per_target:] if references else None,
                    seconds=time.perf_counter() - start_time)


def check_targets(shear_sigmas, sigma_pre: float) -> list[float]:
    """The shear sigmas [Pa] (each > 0 and < ``sigma_pre``), then the control ``sigma_pre``:
    the targets of a replicated test, in the order :func:`assemble` takes its curves."""
    sigmas = [positive("shear_sigmas", s) for s in shear_sigmas]
    for value in sigmas:
        if value >= sigma_pre:
            raise ParameterError("shear_sigmas", value, f"< sigma_pre = {sigma_pre:g} Pa")
    return sigmas + [float(sigma_pre)]


def assemble(preshears, curves, targets, *, failure_window=(0.03, 0.12), references=None,
             seconds: float = 0.0) -> ReplicatedTest:
    """Steps 4-5 of the module docstring: the :class:`ReplicatedTest` of the presheared
    preparations ``preshears`` (:class:`SteadyPreshear`, P of them, K snapshots each) and
    ``curves``: per target of ``targets`` (the shear sigmas, then the control sigma_pre, as
    :func:`check_targets` gives them) the P x K :class:`ShearCurve` s, preparation by
    preparation, snapshot by snapshot; ``references`` (None, or the P x K continued preshears
    of :func:`continued_preshear` in the same order) read tau_pre by the points' statistic."""
    preparations = len(preshears)
    snapshots = len(preshears[0].snapshots)
    if len(curves) != len(targets) or any(len(group) != preparations * snapshots
                                          for group in curves) or \
            (references is not None and len(references) != preparations * snapshots):
        raise ParameterError("curves", [len(group) for group in curves],
                             f"{len(targets)} groups of {preparations} x {snapshots} curves")
    # the window is checked against the shear strain where the curves are made (their last
    # sample falls short of it by up to a sample interval); here it must hold samples
    a, b = _check_window(failure_window, math.inf)
    steady_tau = [trend(p.strain, p.tau) for p in preshears]
    sigma_pre = float(np.mean([p.sigma.mean() for p in preshears]))
    tau_pre_values = tuple(float(line.mean) for line in steady_tau)
    tau_pre_record = float(np.mean(tau_pre_values))
    reference_values = None
    if references is not None:
        grid = references[0].strain
        reference_values = window_failure(
            grid, np.array([np.interp(grid, c.strain, c.tau) for c in references]),
            (a, b)).per_replicate.reshape(preparations, snapshots)
        tau_pre, tau_pre_error, tau_pre_interval = _interval(reference_values)
        tau_pre_values = tuple(float(v) for v in reference_values.mean(axis=1))
    elif preparations >= 2:
        tau_pre, tau_pre_error, tau_pre_interval = _interval(np.array(tau_pre_values)[:, None])
    else:
        (line,) = steady_tau
        tau_pre, tau_pre_error = float(line.mean), float(line.mean_error)
        tau_pre_interval = (tau_pre - line.t * tau_pre_error, tau_pre + line.t * tau_pre_error)

    points, ensemble, flags = [], {}, []
    for index, (target, group) in enumerate(zip(targets, curves)):
        grid = group[0].strain
        taus = np.array([np.interp(grid, c.strain, c.tau) for c in group])
        sig = np.array([np.interp(grid, c.strain, c.sigma) for c in group])
        estimate = window_failure(grid, taus, (a, b))
        inside = (grid >= a) & (grid <= b)
        values = estimate.per_replicate.reshape(preparations, snapshots)
        mean, error, interval = _interval(values)
        control = index == len(targets) - 1
        point = ReplicatedPoint(target_sigma=float(target), sigma=float(sig[:, inside].mean()),
                                tau=mean, tau_error=error, tau_interval=interval,
                                values=values, control=control)
        ensemble[float(target)] = (grid, taus)
        if control:
            control_point = point
        else:
            points.append(point)
    unload_strains = tuple(c.reversed_strain for group in curves for c in group)

    if any(math.isnan(s) for s in unload_strains):
        flags.append("tau not unloaded before the normal stress was reduced (the cell has no "
                     "unload step)")
    excess = None
    if reference_values is not None:
        mean, _, (low, high) = _interval(control_point.values - reference_values)
        excess = (mean, low, high)
        if not low <= 0.0 <= high:           # NaN (one unit): not a finding
            flags.append(f"control point differs from its paired references: excess "
                         f"{mean:+.4g} Pa, interval [{low:.4g}, {high:.4g}]")
    lo, hi = control_point.tau_interval
    if not lo <= tau_pre <= hi:
        flags.append(f"control point misses tau_pre: {control_point.tau:.4g} Pa, interval "
                     f"[{lo:.4g}, {hi:.4g}], tau_pre {tau_pre:.4g} Pa")
    for point in points:
        spread = math.hypot(point.tau_error, tau_pre_error)
        if point.tau > tau_pre and not point.tau - tau_pre <= 2.0 * spread:   # NaN: flagged
            flags.append(f"point at sigma = {point.sigma:.4g} Pa above tau_pre by more than 2 "
                         f"combined standard errors ({point.tau:.4g} > {tau_pre:.4g} Pa)")
    off, spread = _preshear_offset(points, sigma_pre, tau_pre, tau_pre_error)
    if off is not None and abs(off) > 2.0:
        side = "above" if off > 0 else "below"
        flags.append(f"preshear point {abs(off):.1f} standard errors {side} the line through "
                     f"the points")
    if preparations == 1 and snapshots > 1:
        flags.append("one preparation: the intervals are over snapshots of one packing, which "
                     "are correlated (too narrow)")
    return ReplicatedTest(sigma_pre=sigma_pre, tau_pre=tau_pre, tau_pre_error=tau_pre_error,
                          tau_pre_interval=tau_pre_interval, tau_pre_values=tau_pre_values,
                          preshear_offset=off, preshear_spread=spread,
                          critical=tuple(p.critical for p in preshears), points=tuple(points),
                          control=control_point, flags=tuple(flags), curves=ensemble,
                          unload_strains=unload_strains, seconds=float(seconds),
                          tau_pre_statistic="record" if references is None else "continuation",
                          tau_pre_record=tau_pre_record, control_excess=excess)


def _preshear_offset(points, sigma_pre, tau_pre, tau_pre_error):
    """((tau_pre - line(sigma_pre)) / s, s), s the combined standard error [Pa] of tau_pre and
    of the line at sigma_pre, the line weighted by the points' standard errors; (None, None)
    with fewer than two points or a point without a standard error."""
    if len(points) < 2 or not all(p.tau_error > 0 for p in points):
        return None, None
    x = np.array([p.sigma for p in points])
    y = np.array([p.tau for p in points])
    w = 1.0 / np.array([p.tau_error for p in points])
    if len(points) >= 3:
        coefficients, covariance = np.polyfit(x, y, 1, w=w, cov="unscaled")
    else:
        coefficients = np.polyfit(x, y, 1, w=w)
        design = np.vstack([x, np.ones_like(x)]).T * w[:, None]
        covariance = np.linalg.inv(design.T @ design)
    predicted = coefficients[0] * sigma_pre + coefficients[1]
    gradient = np.array([sigma_pre, 1.0])
    spread = math.sqrt(float(gradient @ covariance @ gradient) + tau_pre_error ** 2)
    return float((tau_pre - predicted) / spread), spread
