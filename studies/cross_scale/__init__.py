"""Study: the continuum model, fitted on the periodic shear test, predicts the DEM biaxial
boxes it never saw (``python -m studies.cross_scale``; docs/cross_scale.md).

Modules: :mod:`studies.cross_scale.runs` (the DEM biaxial boxes as stored runs),
:mod:`studies.cross_scale.analysis` (parameters from the DEM with bootstrap intervals, the
DEM peaks, the verdict), :mod:`studies.cross_scale.cli` (the command).
"""
