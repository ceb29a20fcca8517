"""Wall laws of the walled cells (biaxial box, Jenike cell): smooth or frictional walls built
from the particles' contact model (docs/dem.md, "Walls").

A wall law (:class:`micro.dem.scene.Wall` ``contact``) composes the particles' slots with its
own parameters. :func:`wall_law` gives the three walls the cells use:

* ``friction = 0``: smooth: the particles' normal law (k1, k2, plasticity, damping) without
  adhesion (f0 = kc = 0) and without friction: the wall transmits normal force only;
* ``friction = mu_w > 0``: the same with Coulomb friction mu_s = mu_d = mu_w (wall friction
  angle phi_w = atan mu_w), the particles' k_t and tangential damping;
* ``friction = None``: the particles' own law (rough and, for a cohesive law, adhesive as
  between particles); returned as None, the wall default.
"""

from __future__ import annotations

import dataclasses

from micro.contact.parameters import ContactModel
from micro.validation import ParameterError, non_negative


def wall_law(model: ContactModel, friction: float | None,
             option: str = "wall_friction") -> ContactModel | None:
    """The wall law of friction coefficient ``friction`` (module docstring) built from the
    particles' ``model``; a bad value names ``option`` (the caller's keyword)."""
    if friction is None:
        return None
    friction = non_negative(option, friction)
    normal = model.normal.with_effects(adhesion=False, plasticity=True, damping=True)
    if friction == 0.0:
        return ContactModel(normal, conventions=model.conventions)
    if model.friction is None:
        raise ParameterError(option, friction, "0 or None for a law without friction")
    return ContactModel(normal, dataclasses.replace(model.friction, mu_s=float(friction),
                                                    mu_d=float(friction)),
                        conventions=model.conventions)
