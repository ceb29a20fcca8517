"""Shear-test scenes on the DEM engine and the protocol that runs them."""
