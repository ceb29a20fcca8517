"""Particle rotation averaged over a region: mean spin and accumulated rotation.

    omega_mean = sum_p w_p omega_p / sum_p w_p       [rad/s]

with w_p = 1 (``weighting="number"``) or the moment of inertia I_p
(``"inertia"``). 2D spins are the z component (scalar per particle).
Accumulated rotation theta(t) = int_0^t omega dt' (trapezoid rule).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.integrate import cumulative_trapezoid

from ._checks import fail, finite_array
from .regions import Box, ParticleSet, particle_mask
from .snapshot import Snapshot


def _weights(snap, region, weighting):
    inside = particle_mask(region, snap)
    if weighting == "number":
        w = inside.astype(float)
    elif weighting == "inertia":
        w = np.where(inside, snap.inertia, 0.0)
    else:
        fail("weighting", weighting, "'number' or 'inertia'")
    return w


def mean_spin(snap: Snapshot, region: Box | ParticleSet | None = None, weighting: str = "number"):
    """Mean spin [rad/s] of the region: float in 2D, (3,) array in 3D; NaN if empty."""
    w = _weights(snap, region, weighting)
    if w.sum() == 0:
        return float("nan") if snap.dim == 2 else np.full(3, np.nan)
    out = np.tensordot(w, snap.spins, axes=1) / w.sum()
    return float(out) if snap.dim == 2 else out


def mean_rotation(snap: Snapshot, region: Box | ParticleSet | None = None, weighting: str = "number"):
    """Mean accumulated rotation [rad] from ``snap.rotations`` (float in 2D, (3,) in 3D)."""
    if snap.rotations is None:
        fail("snap.rotations", None, "an array of accumulated rotations",
             "this snapshot carries none; use accumulated_rotation(snapshots) to integrate spins")
    w = _weights(snap, region, weighting)
    if w.sum() == 0:
        return float("nan") if snap.dim == 2 else np.full(3, np.nan)
    out = np.tensordot(w, snap.rotations, axes=1) / w.sum()
    return float(out) if snap.dim == 2 else out


def integrate_spins(times, spins) -> np.ndarray:
    """Per-particle rotation theta_p(t_k) = int_{t_0}^{t_k} omega_p dt [rad] (trapezoid rule).

    Parameters
    ----------
    times : (T,) increasing array [s]
    spins : (T, n) or (T, n, 3) array [rad/s]
    """
    t = finite_array("times", times, ndim=1)
    if t.size < 2 or np.any(np.diff(t) <= 0):
        fail("times", t, "at least two strictly increasing times")
    w = finite_array("spins", spins)
    if w.shape[0] != t.size:
        fail("spins", f"array of shape {w.shape}", f"first axis of length {t.size} (one row per time)")
    return cumulative_trapezoid(w, t, axis=0, initial=0.0)


def accumulated_rotation(snapshots: Sequence[Snapshot], region: Box | ParticleSet | None = None,
                         weighting: str = "number"):
    """Time integral of the region's mean spin over a series of snapshots.

    Returns
    -------
    (times (T,), rotation (T,) in 2D or (T, 3) in 3D) : [s], [rad]; rotation[0] = 0.
    The region membership is re-evaluated at each snapshot.
    """
    times = np.array([s.time for s in snapshots])
    spins = np.array([mean_spin(s, region, weighting) for s in snapshots])
    return times, integrate_spins(times, spins)
