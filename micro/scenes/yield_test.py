"""The shear-test protocol on a periodic shear cell: preshear to steady state, then shear
points at reduced normal stress, in parallel (ASTM D6128 / D6773 logic, docs/physics.md section 8).

1. Preshear at sigma_pre: shear in chunks of ``chunk_strain`` until tau reaches steady state by
   the rule of :func:`micro.scenes.protocol.steady_state` (relative drift and half-difference
   of tau over a strain window); tau_pre is the window mean. The preshear end state is the
   checkpoint every shear point starts from (``scene`` JSON + state arrays, picklable).
2. Each shear point: from the preshear checkpoint, the shear stops and the height servo
   relaxes the cell to sigma_sh < sigma_pre for ``relax_contacts`` contact times (the normal
   load is reduced before shearing, as in the test), then the cell shears for
   ``failure_strain``; the failure stress is
   :func:`micro.scenes.protocol.peak` (a peak if tau falls by ``drop`` after it, else the
   plateau). The points run through a ``concurrent.futures`` executor (a process pool by
   default; any executor, e.g. ``dask.distributed.Client(...).get_executor()``, can be passed).
   sigma of a point is the mean measured sigma_yy over the failure window, so the servo's
   residual error does not bias the locus.
"""

from __future__ import annotations

import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field


from micro.dem.engine import Engine
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.scenes.periodic_shear import ShearCell, shear_record, with_normal_stress
from micro.scenes.protocol import Failure, SteadyState, peak, steady_state
from micro.validation import ParameterError, positive


@dataclass(frozen=True)
class YieldPoint:
    """One shear point: measured sigma and failure tau [Pa], the kind of failure, the strain
    of failure after the start of shearing at sigma_sh, and the target sigma_sh [Pa]."""

    sigma: float
    tau: float
    kind: str
    strain: float
    target_sigma: float


@dataclass(frozen=True)
class YieldTest:
    """Preshear point (sigma_pre, tau_pre) [Pa], the strain at which steady state was detected,
    the shear points, wall times [s] and the scaling record of the cell."""

    preshear: tuple[float, float]
    steady_strain: float
    points: tuple[YieldPoint, ...]
    preshear_seconds: float
    points_seconds: float
    scaling: dict
    preshear_record: dict = field(repr=False)
    preshear_checkpoint: tuple = field(repr=False, default=())  # (scene JSON, state arrays)

    def preshear_engine(self) -> Engine:
        """An engine at the preshear end state (for export or further runs)."""
        scene_json, arrays = self.preshear_checkpoint
        scene = Scene.from_json(scene_json)
        return Engine(scene, state=State.from_arrays(scene, arrays))

    @property
    def shear_points(self) -> list[tuple[float, float]]:
        return [(p.sigma, p.tau) for p in self.points]


def _run_strain(engine: Engine, strain: float, samples: int) -> list[dict]:
    rate = engine.scene.lees_edwards.shear_rate
    steps = max(int(round(strain / (rate * engine.scene.dt))), samples)
    return engine.run(steps, sample_every=max(steps // samples, 1))


def preshear(cell: ShearCell, *, max_strain: float = 2.0, chunk_strain: float = 0.05,
             window: float = 0.2, tolerance: float = 0.03, samples_per_chunk: int = 25,
             threads: int = 1) -> tuple[Engine, dict, SteadyState]:
    """Shear ``cell`` at its sigma until steady state; returns (engine, record, steady)."""
    positive("max_strain", max_strain)
    engine = Engine(cell.scene, threads=threads)
    rate = cell.scene.lees_edwards.shear_rate
    series: list[dict] = []
    strain = 0.0
    while strain < max_strain:
        series += _run_strain(engine, chunk_strain, samples_per_chunk)
        strain += chunk_strain
        record = shear_record(series, rate)
        state = steady_state(record["strain"], record["tau"], window=window,
                             tolerance=tolerance)
        if state.reached:
            return engine, record, state
    raise ParameterError("max_strain", max_strain,
                         f"large enough to reach steady state (tau drift over a strain window of "
                         f"{window:g} above {tolerance:.0%} after strain {strain:.3g}); raise "
                         f"max_strain or the tolerance")


def shear_point(scene_json: str, arrays: dict, sigma: float, failure_strain: float,
                samples: int, smoothing: float, drop: float,
                relax_contacts: float = 100.0) -> YieldPoint:
    """Shear from a preshear checkpoint at the normal stress ``sigma`` [Pa] to failure.

    Module-level and built from plain data so that it runs in any executor's worker."""
    scene = Scene.from_json(scene_json)
    engine = Engine(scene, state=State.from_arrays(scene, arrays))
    rate = scene.lees_edwards.shear_rate
    still = with_normal_stress(engine, sigma, shear_rate=0.0)
    still.advance(int(relax_contacts * scene.steps_per_contact))
    engine = with_normal_stress(still, sigma, shear_rate=rate)
    series = _run_strain(engine, failure_strain, samples)
    record = shear_record(series, scene.lees_edwards.shear_rate)
    failure: Failure = peak(record["strain"], record["tau"], smoothing=smoothing, drop=drop)
    window = record["strain"] >= min(failure.strain, record["strain"][-1]) - smoothing
    return YieldPoint(sigma=float(record["sigma"][window].mean()), tau=failure.tau,
                      kind=failure.kind, strain=failure.strain, target_sigma=float(sigma))


@dataclass(frozen=True)
class Presheared:
    """The preshear end state as plain, picklable data: the checkpoint (scene JSON, state
    arrays) every shear point starts from, the shear record (arrays [SI]), the steady-state
    detection, sigma_pre (mean measured sigma_yy over the steady window) [Pa] and the wall
    time [s]."""

    scene_json: str
    arrays: dict = field(repr=False)
    record: dict = field(repr=False)
    steady: SteadyState
    sigma_pre: float
    seconds: float


def presheared(cell: ShearCell, **preshear_options) -> Presheared:
    """:func:`preshear` ``cell`` and keep its end state as plain data."""
    start = time.perf_counter()
    engine, record, steady = preshear(cell, **preshear_options)
    window = record["strain"] >= steady.strain - preshear_options.get("window", 0.2)
    return Presheared(scene_json=engine.scene.to_json(), arrays=engine.state.arrays(),
                      record=record, steady=steady,
                      sigma_pre=float(record["sigma"][window].mean()),
                      seconds=time.perf_counter() - start)


def yield_test(cell: ShearCell, shear_sigmas, *, executor: Executor | None = None,
               failure_strain: float = 0.3, samples: int = 150, smoothing: float = 0.03,
               drop: float = 0.03, **preshear_options) -> YieldTest:
    """Preshear ``cell`` at its sigma, then one shear point per sigma in ``shear_sigmas``
    (each < sigma_pre), run through ``executor`` (default: a process pool)."""
    sigmas = [positive("shear_sigmas", s) for s in shear_sigmas]
    for value in sigmas:
        if value >= cell.sigma:
            raise ParameterError("shear_sigmas", value,
                                 f"< sigma_pre = {cell.sigma:g} Pa (shear points lie below the "
                                 f"preshear stress)")
    pre = presheared(cell, **preshear_options)
    own = executor is None
    executor = executor or ProcessPoolExecutor(max_workers=min(len(sigmas), 2) or 1)
    start = time.perf_counter()
    try:
        futures = [executor.submit(shear_point, pre.scene_json, pre.arrays, s, failure_strain,
                                   samples, smoothing, drop) for s in sigmas]
        points = tuple(future.result() for future in futures)
    finally:
        if own:
            executor.shutdown()
    return YieldTest(preshear=(pre.sigma_pre, pre.steady.tau), steady_strain=pre.steady.strain,
                     points=points, preshear_seconds=pre.seconds,
                     points_seconds=time.perf_counter() - start,
                     scaling=cell.scaling.to_dict(), preshear_record=pre.record,
                     preshear_checkpoint=(pre.scene_json, pre.arrays))
