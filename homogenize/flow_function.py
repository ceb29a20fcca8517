"""Flowability classes and the flow function sigma_c(sigma_1) from several yield loci.

Flowability (Jenike; Schulze), ffc = sigma_1 / sigma_c, lower bounds inclusive:

    ffc < 1 not flowing | 1 <= ffc < 2 very cohesive | 2 <= ffc < 4 cohesive
    4 <= ffc < 10 easy flowing | ffc >= 10 free flowing

Flow function: the points (sigma_1, sigma_c) of the loci (one per preshear stress)
and the least-squares line sigma_c = a + b sigma_1. Its ffc is 1/b (the value that
ffc(sigma_1) = sigma_1 / (a + b sigma_1) tends to; equal to it everywhere when a = 0).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import linregress

from ._checks import fail

FLOWABILITY_CLASSES = (
    (1.0, "not flowing"),
    (2.0, "very cohesive"),
    (4.0, "cohesive"),
    (10.0, "easy flowing"),
    (np.inf, "free flowing"),
)


def flowability(ffc: float) -> str:
    """Jenike/Schulze flowability class of ``ffc`` (module docstring)."""
    x = float(ffc)
    if np.isnan(x) or x < 0:
        fail("ffc", ffc, ">= 0 (sigma_1 / sigma_c)")
    for bound, name in FLOWABILITY_CLASSES:
        if x < bound:
            return name
    return FLOWABILITY_CLASSES[-1][1]


@dataclass(frozen=True, eq=False)
class FlowFunction:
    """Flow function from several yield loci.

    Attributes
    ----------
    sigma_1, sigma_c : (k,) arrays [Pa], one entry per locus (sorted by sigma_1)
    ffc_points : (k,) array, sigma_1 / sigma_c of each locus
    intercept, slope : line sigma_c = intercept + slope sigma_1 [Pa], [-]
    ffc : float, 1 / slope; flowability : its class
    """

    sigma_1: np.ndarray
    sigma_c: np.ndarray
    ffc_points: np.ndarray
    intercept: float
    slope: float
    ffc: float
    flowability: str

    def sigma_c_at(self, sigma_1):
        """The fitted sigma_c(sigma_1) [Pa]."""
        return self.intercept + self.slope * np.asarray(sigma_1)

    def ffc_at(self, sigma_1):
        """ffc(sigma_1) = sigma_1 / sigma_c(sigma_1) on the fitted line."""
        return np.asarray(sigma_1) / self.sigma_c_at(sigma_1)


def flow_function(loci: Sequence) -> FlowFunction:
    """Flow function from yield loci (objects with ``sigma_1`` and ``sigma_c`` in Pa)."""
    loci = list(loci)
    if len(loci) < 2:
        fail("loci", f"{len(loci)} yield locus/loci", "at least 2 (one per preshear stress)")
    s1 = np.array([float(lc.sigma_1) for lc in loci])
    sc = np.array([float(lc.sigma_c) for lc in loci])
    if np.unique(s1).size < 2:
        fail("loci", f"sigma_1 = {s1.tolist()}", "at least two different sigma_1 values")
    order = np.argsort(s1)
    s1, sc = s1[order], sc[order]
    fit = linregress(s1, sc)
    if not fit.slope > 0:
        fail("loci", f"flow-function slope {fit.slope!r}", "> 0 (sigma_c grows with sigma_1)")
    ffc = 1.0 / fit.slope
    with np.errstate(divide="ignore"):
        points = s1 / sc
    return FlowFunction(sigma_1=s1, sigma_c=sc, ffc_points=points, intercept=float(fit.intercept),
                        slope=float(fit.slope), ffc=float(ffc), flowability=flowability(ffc))
