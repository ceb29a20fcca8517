"""The shear-test protocol on any shear cell (:class:`micro.scenes.cell.Cell`): preshear to
steady state, then shear points at reduced normal stress (ASTM D6128 / D6773 logic,
docs/physics.md section 8).

1. Preshear at sigma_pre (the cell's sigma): :meth:`Cell.shear` in chunks of ``chunk_strain``
   from a fresh engine until tau reaches steady state by the rule of
   :func:`micro.scenes.protocol.steady_state` (relative drift and half-difference of tau over a
   strain window); tau_pre is the window mean. The preshear end state is the checkpoint every
   shear point starts from (state arrays, plain data; with the cell, a frozen dataclass, it is
   picklable).
2. Each shear point: from the preshear checkpoint, :meth:`Cell.with_normal_stress` aims the
   normal-stress control at sigma_sh < sigma_pre and :meth:`Cell.consolidate` holds the cell
   still for ``relax_contacts`` contact times (the normal load is reduced before shearing, as
   in the test), then the cell shears for ``failure_strain``; the failure stress is
   :func:`micro.scenes.protocol.peak` (a peak if tau falls by ``drop`` after it, else the
   plateau). The points run through any ``concurrent.futures`` executor that is passed (a
   process pool, ``dask.distributed.Client(...).get_executor()``, ...), else as replicas of an
   ensemble on ``workers`` threads of this process (:mod:`micro.dem.ensemble`: the step kernels
   release the interpreter lock, so the points advance at the same time; each point's numbers
   are those it has run alone, bit for bit), one after another for ``workers=1``. sigma of a point is the mean measured sigma over the failure window, so the
   servo's residual error does not bias the locus.

The cells read strain, tau and sigma differently (periodic: gamma, -sigma_xy, sigma_yy; Jenike:
ring displacement / shear-zone height, the ring's shear force and the lid stress per area;
biaxial: axial strain and the top of the Mohr circle, :mod:`micro.scenes.cell`).
"""

from __future__ import annotations

import time
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass, field

from micro.dem.engine import Engine
from micro.dem.scene import Scene
from micro.dem.state import State
from micro.scenes.cell import Cell, ShearRecord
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


def preshear(cell: Cell, *, max_strain: float = 2.0, chunk_strain: float = 0.05,
             window: float = 0.2, tolerance: float = 0.03, samples_per_chunk: int = 25,
             threads: int = 1) -> tuple[Engine, ShearRecord, SteadyState]:
    """Shear a fresh engine of ``cell`` at its sigma until steady state; returns (engine,
    record, steady)."""
    positive("max_strain", max_strain)
    engine = cell.engine(threads=threads)
    records: list[ShearRecord] = []
    strain = 0.0
    while strain < max_strain:
        records.append(cell.shear(engine, chunk_strain, samples_per_chunk))
        strain += chunk_strain
        record = ShearRecord.concatenate(records)
        state = steady_state(record.strain, record.tau, window=window, tolerance=tolerance)
        if state.reached:
            return engine, record, state
    raise ParameterError("max_strain", max_strain,
                         f"large enough to reach steady state (tau drift over a strain window of "
                         f"{window:g} above {tolerance:.0%} after strain {strain:.3g}); raise "
                         f"max_strain or the tolerance")


def shear_point(cell: Cell, arrays: dict, sigma: float, failure_strain: float,
                samples: int, smoothing: float, drop: float,
                relax_contacts: float = 100.0) -> YieldPoint:
    """Shear ``cell`` from a preshear checkpoint (its state ``arrays``) at the normal stress
    ``sigma`` [Pa] to failure.

    Module-level and built from plain, picklable data (the frozen cell and the arrays) so that
    it runs in any executor's worker."""
    engine = cell.engine(arrays)
    engine = cell.with_normal_stress(engine, sigma)
    engine = cell.consolidate(engine, int(relax_contacts * cell.scene.steps_per_contact))
    record = cell.shear(engine, failure_strain, samples)
    strain = record.strain - record.strain[0]
    failure: Failure = peak(strain, record.tau, smoothing=smoothing, drop=drop)
    window = strain >= min(failure.strain, strain[-1]) - smoothing
    return YieldPoint(sigma=float(record.sigma[window].mean()), tau=failure.tau,
                      kind=failure.kind, strain=failure.strain, target_sigma=float(sigma))


@dataclass(frozen=True)
class Presheared:
    """The preshear end state as plain, picklable data: the checkpoint (scene JSON, state
    arrays) every shear point starts from, the shear record (:meth:`ShearRecord.as_dict
    <micro.scenes.cell.ShearRecord.as_dict>`, arrays [SI]), the steady-state detection,
    sigma_pre (mean measured sigma over the steady window) [Pa] and the wall time [s]."""

    scene_json: str
    arrays: dict = field(repr=False)
    record: dict = field(repr=False)
    steady: SteadyState
    sigma_pre: float
    seconds: float


def presheared(cell: Cell, **preshear_options) -> Presheared:
    """:func:`preshear` ``cell`` and keep its end state as plain data."""
    start = time.perf_counter()
    engine, record, steady = preshear(cell, **preshear_options)
    window = record.strain >= steady.strain - preshear_options.get("window", 0.2)
    return Presheared(scene_json=engine.scene.to_json(), arrays=engine.state.arrays(),
                      record=record.as_dict(), steady=steady,
                      sigma_pre=float(record.sigma[window].mean()),
                      seconds=time.perf_counter() - start)


def yield_test(cell: Cell, shear_sigmas, *, executor: Executor | None = None,
               workers: int = 1, failure_strain: float = 0.3, samples: int = 150,
               smoothing: float = 0.03, drop: float = 0.03, **preshear_options) -> YieldTest:
    """Preshear ``cell`` at its sigma, then one shear point per sigma in ``shear_sigmas``
    (each < sigma_pre), run through ``executor`` if one is given, else on ``workers`` threads
    of this process (1: one after another; module docstring)."""
    if not isinstance(workers, int) or workers < 1:
        raise ParameterError("workers", workers, "an int >= 1")
    sigmas = [positive("shear_sigmas", s) for s in shear_sigmas]
    for value in sigmas:
        if value >= cell.sigma:
            raise ParameterError("shear_sigmas", value,
                                 f"< sigma_pre = {cell.sigma:g} Pa (shear points lie below the "
                                 f"preshear stress)")
    pre = presheared(cell, **preshear_options)
    start = time.perf_counter()
    arguments = [(cell, pre.arrays, s, failure_strain, samples, smoothing, drop) for s in sigmas]
    if executor is None and workers > 1:
        with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="replica") as pool:
            points = tuple(pool.map(lambda a: shear_point(*a), arguments))
    elif executor is None:
        points = tuple(shear_point(*a) for a in arguments)
    else:
        futures = [executor.submit(shear_point, *a) for a in arguments]
        points = tuple(future.result() for future in futures)
    return YieldTest(preshear=(pre.sigma_pre, pre.steady.tau), steady_strain=pre.steady.strain,
                     points=points, preshear_seconds=pre.seconds,
                     points_seconds=time.perf_counter() - start,
                     scaling={} if cell.scaling is None else cell.scaling.to_dict(),
                     preshear_record=pre.record,
                     preshear_checkpoint=(pre.scene_json, pre.arrays))
