"""Calibration of the contact law's micro parameters (f0, mu) to a target yield locus, in one
command: ``python -m studies.calibration``. The study is described in
:mod:`studies.calibration.cli` (options and the command); the work is split by job:
:mod:`~studies.calibration.search` (the DEM-free surrogate search),
:mod:`~studies.calibration.physics` (kappa, F_N, |f_min|, the (f0, kc) line, start and prior),
:mod:`~studies.calibration.runs` (one DEM yield locus per evaluation),
:mod:`~studies.calibration.analysis` (line locus, the search's observation, the full locus),
:mod:`~studies.calibration.figures` and :mod:`~studies.calibration.report` (Markdown)."""
