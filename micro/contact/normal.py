"""The normal slot: the registry of normal contact laws and the kernels' dispatch.

Each law is a validated parameter class (:mod:`micro.contact.parameters`) and a jitted
``kernel_normal(delta, delta_max, p0, p1, p2, p3, a12, history)`` with one signature
(:func:`micro.contact.luding.kernel_normal`), returning
``(f_hys, new_delta_max, branch, k_branch, f_coulomb)``. Its parameters travel in the first four
entries of the law vector, in the order of the class's ``kernel_parameters()``; the model id (its
place in :data:`NORMAL_LAWS`, from 1) is frozen into the step kernel's closure, so the compiled
kernel contains one law's code only (docs/physics.md section 3, "Other normal laws").

Adding a law: a module with its ``kernel_normal``, a parameter class with the normal-law
interface of :class:`micro.contact.parameters.NormalLaw`, one line in :data:`NORMAL_LAWS` and
one line in :func:`normal_elastic`.
"""

from __future__ import annotations

import numba

from micro.contact import hooke, luding
from micro.contact.parameters import HookeParameters, LudingParameters
from micro.validation import ParameterError

#: the registry: model name -> parameter class; the model id is the position, from 1
NORMAL_LAWS = {"luding": LudingParameters, "hooke": HookeParameters}
MODEL_ID = {name: index + 1 for index, name in enumerate(NORMAL_LAWS)}
LUDING = MODEL_ID["luding"]
HOOKE = MODEL_ID["hooke"]


@numba.njit(cache=True, inline="always")
def normal_elastic(model, delta, delta_max, p0, p1, p2, p3, a12, history):
    """The elastic(-plastic) part of the normal force of law ``model`` (an id of
    :data:`MODEL_ID`, a compile-time constant in the step kernel) for an overlap ``delta`` > 0
    [m]: ``(f_hys, new_delta_max, branch, k_branch, f_coulomb)``, see the module docstring."""
    if model == HOOKE:
        return hooke.kernel_normal(delta, delta_max, p0, p1, p2, p3, a12, history)
    return luding.kernel_normal(delta, delta_max, p0, p1, p2, p3, a12, history)


def normal_law(name: str):
    """The parameter class of the normal law ``name`` (a key of :data:`NORMAL_LAWS`)."""
    if name not in NORMAL_LAWS:
        raise ParameterError("normal law", name, f"one of {sorted(NORMAL_LAWS)}")
    return NORMAL_LAWS[name]
