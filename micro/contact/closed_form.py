"""Closed forms of the Luding law with constant adhesion, vectorised over numpy arrays.

Used by the AFM fit (the model it fits) and by the tests (the values the path must reproduce).
All forces in N, overlaps in m; preload and pull-off are positive magnitudes.

Unloading from delta_max along the k2 line meets the adhesive branch -kc delta at::

    delta_min = (k2 - k1) / (k2 + kc) delta_max         (delta_max < delta_max_star)
              = k2_hat phi_f a12 / (k2_hat + kc)          (past the plastic flow limit: saturated)
    f_min     = -kc delta_min - f0

and the preload reached at delta_max is F_N = k1 delta_max - f0 (on the limit line:
F_N = k2_hat (delta_max - phi_f a12) - f0). For constant k2 this gives Tomas' line
``|f_pull| = (1 + kappa) f0 + kappa F_N`` with kappa = kc (k2 - k1) / (k1 (k2 + kc)).
"""

from __future__ import annotations

import numpy as np

from micro.contact.parameters import LudingParameters
from micro.validation import ParameterError


def _delta_star(params: LudingParameters, a12) -> float:
    if params.phi_f is None:
        return np.inf
    if a12 is None:
        raise ParameterError("a12", a12, "given (a positive length in m) when phi_f is given")
    return params.plastic_flow_limit(a12)


def force_free_overlap(params: LudingParameters, delta_max, a12=None):
    """delta_0 = (1 - k1 / k2(delta_max)) delta_max [m] (delta_max capped at delta_max_star)."""
    delta_max = np.minimum(np.asarray(delta_max, dtype=float), _delta_star(params, a12))
    return (1.0 - params.k1 / unloading_stiffness(params, delta_max, a12)) * delta_max


def unloading_stiffness(params: LudingParameters, delta_max, a12=None):
    """k2(delta_max) [N/m]."""
    delta_max = np.asarray(delta_max, dtype=float)
    star = _delta_star(params, a12)
    if np.isinf(star):
        return np.full_like(delta_max, params.k2)
    return np.where(delta_max >= star, params.k2,
                    params.k1 + (params.k2 - params.k1) * delta_max / star)


def minimum_overlap(params: LudingParameters, delta_max, a12=None):
    """delta_min [m]: where the un/reloading line from delta_max meets -kc delta."""
    delta_max = np.minimum(np.asarray(delta_max, dtype=float), _delta_star(params, a12))
    k2 = unloading_stiffness(params, delta_max, a12)
    return (k2 - params.k1) / (k2 + params.kc) * delta_max


def maximal_attraction(params: LudingParameters, delta_max, a12=None):
    """f_min = -kc delta_min - f0 [N] (negative: attraction)."""
    return -params.kc * minimum_overlap(params, delta_max, a12) - params.f0


def overlap_at_preload(params: LudingParameters, preload, a12=None):
    """History maximum delta_max [m] reached when the force peaks at ``preload`` F_N [N]."""
    preload = np.asarray(preload, dtype=float)
    star = _delta_star(params, a12)
    on_loading = (preload + params.f0) / params.k1
    if np.isinf(star):
        return on_loading
    phi_a12 = (1.0 - params.k1 / params.k2) * star
    on_limit = (preload + params.f0) / params.k2 + phi_a12
    return np.where(on_loading < star, on_loading, on_limit)


def non_negative_preload(preload) -> np.ndarray:
    """``preload`` as a float array; ParameterError naming the first entry that is not >= 0
    (negative or NaN): a preload is the magnitude of the peak compressive force."""
    preload = np.asarray(preload, dtype=float)
    bad = np.flatnonzero(~(preload >= 0))
    if bad.size:
        name = "preload" if preload.ndim == 0 else (
            f"preload[{', '.join(map(str, np.unravel_index(bad[0], preload.shape)))}]")
        raise ParameterError(name, float(preload.ravel()[bad[0]]),
                             ">= 0 (a preload F_N is a compressive force magnitude in N)")
    return preload


def pull_off_force(params: LudingParameters, preload, a12=None):
    """|f_pull| [N] after loading a fresh contact to the preload F_N >= 0 [N] and unloading.

    Constant k2: (1 + kappa) f0 + kappa F_N. With phi_f: non-linear, saturating at
    f0 + kc k2_hat phi_f a12 / (k2_hat + kc) once delta_max >= delta_max_star. A negative
    (or NaN) preload, scalar or in an array, raises ParameterError.
    """
    return pull_off_force_unchecked(params, non_negative_preload(preload), a12)


def pull_off_force_unchecked(params: LudingParameters, preload, a12=None):
    """:func:`pull_off_force` without the preload check, for the fit's latent preloads (errors in
    both variables), which may step below 0 while the solver searches."""
    return -maximal_attraction(params, overlap_at_preload(params, preload, a12), a12)


def tomas_pull_off(params: LudingParameters, preload):
    """Tomas' line |f_pull| = (1 + kappa) f0 + kappa F_N [N] at the preload F_N >= 0 [N]
    (scalar or array; a negative or NaN one raises ParameterError): the pull-off of the
    constant-k2 law, evaluated on kappa. phi_f is ignored (no plastic flow limit, no a12), so
    with phi_f given it is the small-preload line, not :func:`pull_off_force`."""
    non_negative_preload(preload)
    if np.ndim(preload):
        preload = np.asarray(preload, dtype=float)
    return (1.0 + params.kappa) * params.f0 + params.kappa * preload
