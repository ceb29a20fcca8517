"""The contact law between particles of two types: the mixing rule.

A scene may give each particle type its own contact law (``Scene(contact=law_of_type_0,
type_contacts=(law_of_type_1, ...))``, docs/dem.md "Particle types"). The law between types a
and b is mixed from theirs, entry by entry of the kernel's law vector
(:class:`micro.dem.layout.Law`), by the geometric mean::

    p_ab = sqrt(p_a p_b)        for every stiffness (k1, k2_hat, kc; k_t; k_r), phi_f, f0,
                                every damping ratio zeta (or dashpot per unit mass g), and
                                every friction and rolling coefficient (mu_s, mu_d, mu_r)

the rule LAMMPS ``pair granular`` applies to its coefficients when no ``pair_coeff i j`` is
given. Equal values mix to themselves exactly (p_ab = p_a when p_a = p_b, so a second type
with the same law runs bit for bit like one type). The rule keeps a valid law: k2_hat >= k1
and mu_d <= mu_s hold for the mixture when they hold for both types; a law without plastic
flow limit (phi_f = 0, the constant-k2 model) or without adhesion on one side gives none to
the mixture (sqrt(0 p) = 0). The convention codes (damping, friction limit, lever arm) are
not mixed: all types share one set of conventions (checked by the scene).

The time step is set by the stiffest type's law (a geometric mean is at most the larger
value), so the mixture never needs a smaller one.
"""

from __future__ import annotations

import numpy as np

from micro.dem.layout import Law

#: law-vector entries that are codes, not parameters (never mixed)
CODE_ENTRIES = (Law.DAMPING, Law.FRICTION_LIMIT, Law.LEVER_ARM)


def mixed_law_vector(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The law vector between types of law vectors ``a`` and ``b`` (module docstring)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = np.where(a == b, a, np.sqrt(a * b))
    out[list(CODE_ENTRIES)] = a[list(CODE_ENTRIES)]
    return out


def law_table(vectors) -> np.ndarray:
    """(T * T, LAW_SIZE): row a T + b is the law between types a and b, from the T types' own
    law vectors (row a T + a is type a's law)."""
    vectors = [np.asarray(v, dtype=float) for v in vectors]
    count = len(vectors)
    out = np.empty((count * count, vectors[0].size))
    for a in range(count):
        for b in range(count):
            out[a * count + b] = mixed_law_vector(vectors[a], vectors[b])
    return out
