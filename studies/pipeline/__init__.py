"""The whole chain in one command: AFM fit -> parameter sets -> DEM yield tests -> yield locus
and fields -> FEM check -> report. See :mod:`studies.pipeline.cli`."""
