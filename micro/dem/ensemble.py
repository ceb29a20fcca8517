"""Many replicas per call: an :class:`Ensemble` advances R independent engines together,
concurrently on ``threads`` worker threads (docs/dem.md, "Ensembles").

>>> ensemble = Ensemble([Engine(scene_a), Engine(scene_b), Engine(scene_c)], threads=2)
>>> outcome = ensemble.run(10_000, sample_every=100)     # every replica 10,000 steps
>>> outcome.series[1]                                    # replica 1's time series
>>> outcome.diverged                                     # {replica index: diagnostic}

Each replica is an ordinary :class:`~micro.dem.engine.Engine` with its own state, neighbour
lists, servos (in-kernel height or wall control), sample series and run file; the replicas may
differ in state, servo target, seed, even scene. One call advances every replica by the same
number of steps. The replicas are shared out over a pool of ``threads`` Python threads; the
step kernel and the neighbour-list kernels are compiled with ``nogil`` (they release the
interpreter lock), so the threads run the compiled loops of different replicas at the same time
and only the short Python parts (sampling, the rebuild's history carry, the run file) take turns.

Why threads and not one compiled call with a ``prange`` over replicas: a replica returns to
Python for each neighbour rebuild (the lists change length), and its arrays differ in size and
in which history arrays exist; one compiled call would need typed lists of every state array
and an in-kernel rebuild. Threads over the unchanged serial kernel give the same parallelism
(measured by ``python -m micro.bench --workload sheared-cohesive --replicas R --threads T``)
and make each replica execute exactly the operations of a single run, so the ensemble's numbers
are bit-identical to those of the replicas run one by one (tested), and resume from each
replica's run file is bit-identical too.

A replica that diverges (:class:`~micro.dem.engine.SimulationDiverged`) stops with its
diagnostic (and, with a run file, the failure written and the last good checkpoint kept); it is
reported by index in :attr:`EnsembleRun.diverged` while the others finish, and later calls leave
it where it stopped.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numba
import numpy as np

from micro.dem.engine import Engine, SimulationDiverged
from micro.validation import ParameterError


@dataclass
class EnsembleRun:
    """What :meth:`Ensemble.run` returns: one time series (list of sample rows) per replica
    and the replicas that diverged, ``{index: diagnostic}`` (the diagnostic of
    :meth:`Engine.diagnose <micro.dem.engine.Engine.diagnose>`, its message under
    ``"message"``)."""

    series: list
    diverged: dict = field(default_factory=dict)

    @property
    def finished(self) -> list[int]:
        """Indices of the replicas that did not diverge."""
        return [k for k in range(len(self.series)) if k not in self.diverged]


class Ensemble:
    """R engines advanced together on ``threads`` worker threads (module docstring).

    Parameters
    ----------
    engines : sequence of Engine
        The replicas, each with its own state; each must use the serial kernel
        (``threads=1``): the ensemble's parallelism is over replicas.
    threads : int
        Worker threads, 1 to numba's thread count (1: the replicas one after another in this
        thread).
    """

    def __init__(self, engines, threads: int = 1):
        engines = list(engines)
        if not engines or not all(isinstance(e, Engine) for e in engines):
            raise ParameterError("engines", engines, "a non-empty sequence of Engine instances")
        if len({id(e) for e in engines}) != len(engines):
            raise ParameterError("engines", engines, "distinct Engine objects (one per replica)")
        for k, engine in enumerate(engines):
            if engine.threads != 1:
                raise ParameterError(f"engines[{k}].threads", engine.threads,
                                     "1 (an ensemble runs serial kernels, in parallel over "
                                     "replicas)")
        if not isinstance(threads, (int, np.integer)) or not \
                1 <= threads <= numba.config.NUMBA_NUM_THREADS:
            raise ParameterError("threads", threads,
                                 f"an int in [1, {numba.config.NUMBA_NUM_THREADS}] (numba's "
                                 "thread count)")
        self.engines = engines
        self.threads = int(threads)
        #: replica index -> diagnostic, for every replica that has diverged so far
        self.diverged: dict = {}
        #: wall time [s] of the last :meth:`advance` or :meth:`run` call, and the kernel time
        #: the replicas spent in it (summed over replicas)
        self.wall_seconds = 0.0
        self.kernel_seconds = 0.0

    def __len__(self) -> int:
        return len(self.engines)

    @property
    def python_fraction(self) -> float:
        """Share of the last call's worker-thread time spent outside the compiled kernel:
        1 - (kernel seconds summed over replicas) / (min(threads, R) x wall seconds)."""
        busy = min(self.threads, len(self.engines)) * self.wall_seconds
        return float(1.0 - self.kernel_seconds / busy) if busy > 0 else 0.0

    def _each(self, task) -> dict:
        """Apply ``task(k, engine)`` to every replica that has not diverged, on the pool;
        returns {index: diagnostic} of those that diverged in this call."""
        live = [k for k in range(len(self.engines)) if k not in self.diverged]
        before = sum(self.engines[k].kernel_seconds for k in live)
        firsts = {k: self.engines[k].first_call_seconds for k in live}

        def guarded(k):
            try:
                task(k, self.engines[k])
            except SimulationDiverged as error:
                return k, error.diagnostic
            return k, None

        start = time.perf_counter()
        if self.threads == 1 or len(live) == 1:
            outcomes = [guarded(k) for k in live]
        else:
            with ThreadPoolExecutor(max_workers=min(self.threads, len(live)),
                                    thread_name_prefix="replica") as pool:
                outcomes = list(pool.map(guarded, live))
        self.wall_seconds = time.perf_counter() - start
        after = 0.0
        for k in live:
            engine = self.engines[k]
            after += engine.kernel_seconds
            if firsts[k] is None and engine.first_call_seconds is not None:
                after += engine.first_call_seconds     # a first call (compile/cache load)
        self.kernel_seconds = after - before
        new = {k: diagnostic for k, diagnostic in outcomes if diagnostic is not None}
        self.diverged.update(new)
        return new

    def advance(self, steps: int, observe: bool = True) -> dict:
        """Advance every live replica by ``steps`` steps (:meth:`Engine.advance`); returns the
        replicas that diverged in this call, {index: diagnostic}."""
        if not isinstance(steps, (int, np.integer)) or steps < 0:
            raise ParameterError("steps", steps, "an int >= 0")
        return self._each(lambda k, engine: engine.advance(int(steps), observe=observe))

    def run(self, steps: int, paths=None, *, sample_every: int = 100,
            checkpoint_every: int | None = None, snapshot_every: int | None = None,
            series: list | None = None) -> EnsembleRun:
        """Every live replica runs :meth:`Engine.run` for ``steps`` steps, sampling every
        ``sample_every``; with ``paths`` (one run file per replica) each writes its run file
        and checkpoints as a single run does. ``series``: the replicas' series so far (e.g.
        from :meth:`resume`), extended in place."""
        if paths is not None:
            paths = list(paths)
            if len(paths) != len(self.engines) or len(set(map(str, paths))) != len(paths):
                raise ParameterError("paths", paths,
                                     f"{len(self.engines)} distinct run-file paths (one per "
                                     "replica)")
        if series is None:
            series = [[] for _ in self.engines]
        elif len(series) != len(self.engines):
            raise ParameterError("series", f"{len(series)} series",
                                 f"one per replica ({len(self.engines)})")
        if steps < 0:
            raise ParameterError("steps", steps, ">= 0")
        if sample_every < 1:
            raise ParameterError("sample_every", sample_every, ">= 1")

        def task(k, engine):
            engine.run(steps, None if paths is None else paths[k], sample_every=sample_every,
                       checkpoint_every=checkpoint_every, snapshot_every=snapshot_every,
                       series=series[k])

        self._each(task)
        return EnsembleRun(series=series, diverged=dict(self.diverged))

    @classmethod
    def resume(cls, paths, threads: int = 1) -> tuple["Ensemble", list]:
        """The ensemble and the replicas' series from the last checkpoints of their run files
        (:meth:`Engine.resume`), in the order of ``paths``."""
        pairs = [Engine.resume(path) for path in paths]
        return cls([engine for engine, _ in pairs], threads=threads), \
            [series for _, series in pairs]
