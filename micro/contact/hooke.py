"""The linear (Hooke) normal law as a numba-compilable scalar function.

A linear elastic spring without history, f_hys = k delta for an overlap delta > 0 [m] with the
stiffness k [N/m]. Composed with the constant adhesion slot it is the DMT-like Hooke + f0 law,
f_n = k delta - f0 (+ dashpot): the pull-off force is f0 at every preload (docs/physics.md
section 3, "Other normal laws"). It is the second law of the normal slot
(:mod:`micro.contact.normal`), the demonstration that a law is added inside
:mod:`micro.contact` alone.
"""

from __future__ import annotations

import numba

from micro.contact.luding import BRANCH_LOADING

jit = numba.njit(cache=True, inline="always")


@jit
def kernel_normal(delta, delta_max, k, unused_1, unused_2, unused_3, a12, history):
    """The normal slot's interface for the linear law, ``delta`` > 0.

    Returns ``(f_hys, new_delta_max, branch, k_branch, f_coulomb)`` = (k delta, 0, virgin
    loading, k, k delta): no history, the dashpot set by k, the Coulomb limits acting on the
    elastic force k delta [N] (docs/physics.md section 5)."""
    f_hys = k * delta
    return f_hys, 0.0, BRANCH_LOADING, k, f_hys
