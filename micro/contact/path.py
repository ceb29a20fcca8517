"""The public reference of the normal laws: force along a prescribed overlap history.

:func:`normal_force_path` runs the same jitted scalar functions the DEM kernels call (the
normal slot's dispatch, :func:`micro.contact.normal.normal_elastic`, then the constant adhesion
f0), over a 1-D history of one contact, carrying the state (delta_max). A non-positive overlap
ends the contact and clears its history (delta_max = 0), as the DEM does when a pair separates.
No dashpot acts here (a prescribed path has no well-defined mass).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from micro.contact.luding import BRANCH_NONE
from micro.contact.normal import MODEL_ID, NORMAL_LAWS, normal_elastic
from micro.jit import law_source_version
from micro.validation import ParameterError, finite_array, positive


def _make_path_kernel(source_version):
    @numba.njit(cache=True)
    def path_kernel(overlaps, model, p0, p1, p2, p3, f0, a12):
        return _walk(overlaps, model, p0, p1, p2, p3, f0, a12, source_version)
    return path_kernel


@numba.njit(inline="always")
def _walk(overlaps, model, p0, p1, p2, p3, f0, a12, source_version):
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
        f_hys, delta_max, code, _, _ = normal_elastic(model, delta, delta_max, p0, p1, p2, p3,
                                                      a12, True)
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


def normal_force_path(params, overlaps, a12: float | None = None, *,
                      full_state: bool = False):
    """Normal force [N] of one contact along the overlap history ``overlaps`` [m].

    Parameters
    ----------
    params : a normal law (:data:`micro.contact.normal.NORMAL_LAWS`: LudingParameters,
        HookeParameters)
    overlaps : array_like, shape (n,)
        Prescribed overlaps delta [m]; delta <= 0 means no contact (force 0, history cleared).
    a12 : float [m], optional
        2 a1 a2 / (a1 + a2); required when ``params.phi_f`` is given.
    full_state : bool
        Return a :class:`NormalForcePath` (force, f_hys, delta_max, branch) instead of the force.
    """
    if not isinstance(params, tuple(NORMAL_LAWS.values())):
        names = ", ".join(cls.__name__ for cls in NORMAL_LAWS.values())
        raise ParameterError("params", params, f"an instance of one of {names}")
    overlaps = finite_array("overlaps", overlaps, ndim=1)
    if getattr(params, "phi_f", None) is not None:
        if a12 is None:
            raise ParameterError("a12", a12, "given (a positive length in m) when phi_f is given")
        a12 = positive("a12", a12)
    force, f_hys, history, branch = _path_kernel(
        overlaps, MODEL_ID[params.model], *params.kernel_parameters(), params.f0,
        1.0 if a12 is None else float(a12))
    if full_state:
        return NormalForcePath(force, f_hys, history, branch)
    return force
