"""The public reference of the normal law: force along a prescribed overlap history.

:func:`normal_force_path` runs the same jitted scalar functions the DEM kernels call, over a
1-D history of one contact, carrying the state (delta_max). A non-positive overlap ends the
contact and clears its history (delta_max = 0), as the DEM does when a pair separates.
No dashpot acts here (a prescribed path has no well-defined mass).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from micro.contact.luding import BRANCH_NONE, hysteretic_force, plastic_flow_limit
from micro.contact.parameters import LudingParameters
from micro.jit import law_source_version
from micro.validation import ParameterError, finite_array, positive


def _make_path_kernel(source_version):
    @numba.njit(cache=True)
    def path_kernel(overlaps, k1, k2_hat, kc, f0, delta_max_star):
        return _walk(overlaps, k1, k2_hat, kc, f0, delta_max_star, source_version)
    return path_kernel


@numba.njit(inline="always")
def _walk(overlaps, k1, k2_hat, kc, f0, delta_max_star, source_version):
    n = overlaps.shape[0]
    force = np.zeros(n)
    hysteretic = np.zeros(n)
    history = np.zeros(n)
    branch = np.full(n, BRANCH_NONE, dtype=np.int64)
    delta_max = 0.0
    for step in range(n):
        delta = overlaps[step]
        if delta <= 0.0:
            delta_max = 0.0
            continue
        f_hys, delta_max, code = hysteretic_force(delta, delta_max, k1, k2_hat, kc,
                                                  delta_max_star)
        hysteretic[step] = f_hys
        force[step] = f_hys - f0
        branch[step] = code
        history[step] = delta_max
    return force, hysteretic, history, branch


_path_kernel = _make_path_kernel(law_source_version())


@dataclass(frozen=True)
class NormalForcePath:
    """State along a path: total force f_n = f_hys - f0 [N], f_hys [N], delta_max [m], branch."""

    force: np.ndarray
    hysteretic_force: np.ndarray
    delta_max: np.ndarray
    branch: np.ndarray


def normal_force_path(params: LudingParameters, overlaps, a12: float | None = None, *,
                      full_state: bool = False):
    """Normal force [N] of one contact along the overlap history ``overlaps`` [m].

    Parameters
    ----------
    params : LudingParameters
    overlaps : array_like, shape (n,)
        Prescribed overlaps delta [m]; delta <= 0 means no contact (force 0, history cleared).
    a12 : float [m], optional
        2 a1 a2 / (a1 + a2); required when ``params.phi_f`` is given.
    full_state : bool
        Return a :class:`NormalForcePath` (force, f_hys, delta_max, branch) instead of the force.
    """
    if not isinstance(params, LudingParameters):
        raise ParameterError("params", params, "a LudingParameters instance")
    overlaps = finite_array("overlaps", overlaps, ndim=1)
    if params.phi_f is not None:
        if a12 is None:
            raise ParameterError("a12", a12, "given (a positive length in m) when phi_f is given")
        star = plastic_flow_limit(params.k1, params.k2, params.phi_f, positive("a12", a12))
    else:
        star = np.inf
    force, f_hys, history, branch = _path_kernel(overlaps, params.k1, params.k2, params.kc,
                                                 params.f0, star)
    if full_state:
        return NormalForcePath(force, f_hys, history, branch)
    return force
