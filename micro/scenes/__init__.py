"""Shear-test scenes on the DEM engine (the cells of the protocol in :mod:`micro.scenes.cell`)
and the protocol that runs them."""
