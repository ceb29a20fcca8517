"""The sweeps of :mod:`studies.accuracy_cost`: the base points and the values of each sweep
(quick and full mode), the DEM tasks they need (deduplicated across sweeps, :func:`plan`), and
the :class:`studies.runner.RunSpec` s of the FEM and DEM runs with their submission order
(:func:`run_specs`, :func:`run_cost`).
"""

from __future__ import annotations

import math

from studies.accuracy_cost.tasks import dem_task, estimated_cost, fem_task
from studies.runner import RunSpec

BASE_QUICK = dict(particles=100, kappa_s=1e2, inertial=1e-2, steps_per_contact=50, seed=1,
                  transient=0.3, window=0.9, blocks=6, samples_per_block=20)
BASE_FULL = dict(particles=400, kappa_s=1e3, inertial=1e-3, steps_per_contact=50, seed=1,
                 transient=0.4, window=1.0, blocks=8, samples_per_block=25)

# (name, parameter, values, overrides of the base, cohesion leg); the most accurate value last
SWEEPS_QUICK = (
    ("time_step", "steps_per_contact", (10, 20, 50, 100), {}, False),
    ("particles", "particles", (50, 100, 200), {}, False),
    ("inertial", "inertial", (1e-2, 3e-3), {}, False),
    ("stiffness", "kappa_s", (1e2, 1e3), {}, True),
)
SWEEPS_FULL = (
    ("time_step", "steps_per_contact", (10, 20, 35, 50, 100), {}, False),
    ("particles", "particles", (500, 1000, 2000, 4000, 8000), {"inertial": 1e-2}, False),
    ("inertial", "inertial", (1e-2, 3e-3, 1e-3, 3e-4), {}, False),
    ("stiffness", "kappa_s", (1e2, 1e3, 1e4, 1e5), {"inertial": 3e-3}, True),
)
CG_WIDTHS = {"quick": (0.25, 0.5, 1.0, 2.0), "full": (0.25, 0.5, 1.0, 2.0, 4.0)}
CG_SNAPSHOTS = {"quick": 4, "full": 8}
FEM_NY = {"quick": (2, 4, 8), "full": (2, 4, 8, 16, 32)}
SECTIONS = ("time_step", "particles", "inertial", "stiffness", "coarse_graining", "fem_mesh")


def run_specs(dem_params: list[dict], fem_params: list[dict] = ()) -> list[RunSpec]:
    """The runs of the study: the FEM runs (``fem_task``), then the DEM runs (``dem_task``)."""
    return ([RunSpec("fem", fem_task, p) for p in fem_params]
            + [RunSpec("dem", dem_task, p) for p in dem_params])


def run_cost(spec: RunSpec) -> float:
    """The submission order of :meth:`studies.runner.Runner.map`: the FEM runs first (they are
    short), then the DEM runs by :func:`~studies.accuracy_cost.tasks.estimated_cost`, most
    expensive first."""
    return math.inf if spec.kind == "fem" else estimated_cost(spec.params)


def _key(params: dict) -> tuple:
    return tuple(sorted((k, v) for k, v in params.items() if k not in ("cohesion", "snapshots")))


def plan(mode: str, only=None) -> tuple[list[dict], dict]:
    """The DEM tasks (deduplicated across sweeps) and, per sweep, the task index of each value.

    ``only``: names of the sections to run (default all, :data:`SECTIONS`)."""
    base = BASE_QUICK if mode == "quick" else BASE_FULL
    sweeps = [s for s in (SWEEPS_QUICK if mode == "quick" else SWEEPS_FULL)
              if only is None or s[0] in only]
    tasks, index, layout = [], {}, {"_sweeps": sweeps}

    def add(params):
        key = _key(params)
        if key not in index:
            index[key] = len(tasks)
            tasks.append(dict(params))
        return index[key]

    for name, parameter, values, overrides, cohesion in sweeps:
        layout[name] = []
        for value in values:
            k = add({**base, **overrides, parameter: value})
            tasks[k]["cohesion"] = bool(tasks[k].get("cohesion")) or cohesion
            layout[name].append(k)
    layout["_cg_source"] = None
    if only is None or "coarse_graining" in only:
        # snapshots from the base run (or the first run of the first sweep without it)
        k = index.get(_key(base), layout[sweeps[0][0]][0] if sweeps else None)
        k = add(base) if k is None else k
        tasks[k]["snapshots"] = CG_SNAPSHOTS[mode]
        layout["_cg_source"] = k
    return tasks, layout
