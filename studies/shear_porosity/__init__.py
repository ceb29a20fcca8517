"""Jenike-cell shear of packings at three porosities (the original study's Figure 4), in one
command: ``python -m studies.shear_porosity``. The study, its rules and findings are described
in :mod:`studies.shear_porosity.cli` (options and the command); the work is split by job:
:mod:`~studies.shear_porosity.preparation` (the study's cell, mu_prep trials and real-law
switch, composed from :mod:`micro.scenes.jenike_preparation`),
:mod:`~studies.shear_porosity.runs` (one run: shear with the motion window of
:mod:`micro.scenes.jenike_shear`), :mod:`~studies.shear_porosity.analysis` (behaviour names,
interior porosity, velocity-profile fit),
:mod:`~studies.shear_porosity.figures` and :mod:`~studies.shear_porosity.report` (HDF5 records,
Markdown table)."""
