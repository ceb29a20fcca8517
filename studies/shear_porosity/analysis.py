"""The array analysis of :mod:`studies.shear_porosity` (and :mod:`studies.shear_band`): the
behaviour names, by which a shear curve (the mobilised friction tau_split / sigma_split) and
the volumetric strain of one run are named by the stated rules of the study's docstring
(:mod:`studies.shear_porosity.cli`, "Behaviour names"), on the curve smoothed by a trailing
mean over SMOOTHING d of travel; the interior porosity of the consolidated cell
(:func:`interior_porosity`); the slabs and the erf fit of the time-averaged velocity profile
(:func:`velocity_bins`, :func:`fit_band`).

The last three are plain-array analysis (no engine) and belong in :mod:`homogenize.shear_band`
(they compose its :func:`~homogenize.shear_band.porosity_profile`,
:func:`~homogenize.shear_band.velocity_profile` and
:func:`~homogenize.shear_band.fit_shear_band`); they live here until they move there.
"""

from __future__ import annotations

import numpy as np

from homogenize.shear_band import fit_shear_band, porosity_profile, velocity_profile
from micro.scenes.jenike import JenikeGeometry
from micro.scenes.jenike_shear import MotionWindow
from micro.validation import ParameterError

SMOOTHING = 0.5                   # d of travel for the smoothed tau
PEAK_EXCESS = 0.15
HARDENING_EXCESS = 0.15
VOLUME_THRESHOLD = 0.01
WALL_MARGIN = 2.0                 # interior window: this many d from every wall
STRESS_PARTS = ("peak then softening", "steady flow", "hardening")
VOLUME_PARTS = ("with dilatancy", "at constant volume", "with compaction")
BEHAVIOURS = tuple(f"{s} {v}" for s in STRESS_PARTS for v in VOLUME_PARTS)


def smoothed(u, values, span):
    """Trailing mean of ``values`` over ``span`` of ``u`` (same units as u)."""
    first = np.searchsorted(u, u - span, side="left")
    cumulative = np.concatenate([[0.0], np.cumsum(values)])
    index = np.arange(u.size)
    return (cumulative[index + 1] - cumulative[first]) / (index + 1 - first)


def behaviour(u, tau, strain, diameter: float) -> dict:
    """Name the behaviour of one shear record by the rules of the study's docstring.

    ``u`` shear displacement since the start of shear [m], ``tau`` the shear curve (here the
    mobilised friction tau_split / sigma_split [-]; any unit), ``strain`` eps_v [-]. Returns
    the name and the measures it was decided on (peak of the smoothed curve and its
    displacement, mean at the end and over the second quarter, eps_v at the end, smallest and
    largest eps_v)."""
    u = np.asarray(u, dtype=float)
    tau = np.asarray(tau, dtype=float)
    travel = u[-1]
    smooth = smoothed(u, tau, SMOOTHING * diameter)
    end = u >= 0.75 * travel
    second = (u >= 0.25 * travel) & (u < 0.5 * travel)
    top = int(np.argmax(smooth))
    at_end = float(np.mean(tau[end]))
    at_second = float(np.mean(tau[second]))
    if smooth[top] >= (1.0 + PEAK_EXCESS) * at_end and u[top] < 0.75 * travel:
        stress = STRESS_PARTS[0]
    elif at_end >= (1.0 + HARDENING_EXCESS) * at_second:
        stress = STRESS_PARTS[2]
    else:
        stress = STRESS_PARTS[1]
    strain_end = float(np.mean(strain[end]))
    volume = (VOLUME_PARTS[0] if strain_end > VOLUME_THRESHOLD else
              VOLUME_PARTS[2] if strain_end < -VOLUME_THRESHOLD else VOLUME_PARTS[1])
    return {"name": f"{stress} {volume}", "peak": float(smooth[top]),
            "peak_displacement": float(u[top]), "end": at_end, "second_quarter": at_second,
            "peak_over_end": float(smooth[top] / at_end), "volumetric_strain_end": strain_end,
            "volumetric_strain_min": float(strain.min()),
            "volumetric_strain_max": float(strain.max())}


def interior_porosity(position, radius, geometry: JenikeGeometry, lid_height: float,
                      margin: float = WALL_MARGIN) -> float:
    """eps_int = 1 - A_solid / A_window [-] of the window x in [m d, W - m d],
    y in [m d, h - m d] (m = ``margin``, d the mean diameter, W the cell width, h the lid
    height [m]) of the cell at rest (the study's docstring, "Porosity"): discs counted by
    centre along x, their exact area between the window's lines along y
    (:func:`homogenize.shear_band.porosity_profile` over one slab of cross-section
    W - 2 m d). ``position`` (n, 2) [m], ``radius`` (n,) [m]."""
    m = margin * geometry.diameter
    x_lo, x_hi = m, geometry.width - m
    y_lo, y_hi = m, lid_height - m
    if not (x_hi > x_lo and y_hi > y_lo):
        raise ParameterError("lid_height", lid_height,
                             f"> {2 * m:g} m (the window lies {margin:g} d inside the walls)")
    inside = (position[:, 0] >= x_lo) & (position[:, 0] < x_hi)
    _, eps = porosity_profile(position[inside], radius[inside], np.array([y_lo, y_hi]),
                              cross_section=x_hi - x_lo)
    return float(eps[0])


def velocity_bins(geometry: JenikeGeometry, motion: MotionWindow, width: float = 0.5):
    """Slab edges [m]: max(5, int(h_min / (width d))) slabs of equal height from the bottom
    (y = 0) to the lowest lid height h_min of the window (about ``width`` d high each)."""
    d = geometry.diameter
    count = max(5, int(motion.lid_heights.min() / (width * d)))
    return np.linspace(0.0, float(motion.lid_heights.min()), count + 1)


def fit_band(geometry: JenikeGeometry, motion: MotionWindow, width: float = 0.5):
    """Erf fit (:func:`homogenize.shear_band.fit_shear_band`) of the slab-mean x velocity
    [m/s] of the window (:func:`homogenize.shear_band.velocity_profile` over the slabs of
    :func:`velocity_bins`) against height [m]; empty slabs dropped. Returns (centres, mean
    velocity, counts, band)."""
    centres, mean, counts = velocity_profile(motion.positions, motion.velocities,
                                             velocity_bins(geometry, motion, width))
    keep = counts > 0
    band = fit_shear_band(centres[keep], mean[keep])
    return centres, mean, counts, band
