"""What accuracy costs in time, in one command: ``python -m studies.accuracy_cost``. The study
is described in :mod:`studies.accuracy_cost.cli` (options and the command); the work is split
by job: :mod:`~studies.accuracy_cost.tasks` (the picklable DEM and FEM runs),
:mod:`~studies.accuracy_cost.sweeps` (the sweeps, their tasks and run order),
:mod:`~studies.accuracy_cost.coarse_graining` (the coarse-graining sweep),
:mod:`~studies.accuracy_cost.analysis` (rows, errors, the recommendation),
:mod:`~studies.accuracy_cost.figures` and :mod:`~studies.accuracy_cost.report` (Markdown, the
saved JSON)."""
