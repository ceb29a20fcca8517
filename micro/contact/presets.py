"""Contact-law presets of Table 1 of the original study (Tykhoniuk, Tomas, Luding et al. 2005).

=====  ================  ======  ======  ======
 sim   contact model      k1      k2      kc
=====  ================  ======  ======  ======
 1     Hooke + f0         1e8     1e8     1e8   N/m
 2     cohesive           1e8     2e8     2e8   N/m
 3     cohesive           1e8     2e8     8e8   N/m
=====  ================  ======  ======  ======

Choices the paper leaves open, written down here:

* f0 = 5e-9 N. The paper quotes a constant adhesion "of 1-10 mN (0.1-1 % of average contact
  forces)"; at 3 kPa on 3 um discs of thickness 3 um a typical contact force is about
  sigma d L_z = 2.7e-8 N, so milli-newtons cannot be meant; we read nano-newtons and take the
  middle of 1-10 nN. It is a keyword of :func:`table1_preset`.
* Friction mu = 0.5 with k_t = 2/7 k1 (MercuryDPM's customary ratio); no rolling resistance.
* Restitution e = 0.5 (normal and tangential): quasi-static shear is insensitive to it.
* phi_f = None: the constant-k2 model the original simulations used.
"""

from __future__ import annotations

from micro.contact.parameters import ContactModel, FrictionParameters, LudingParameters

DEFAULT_F0 = 5e-9  # N
TABLE1 = {
    "hooke": dict(k1=1e8, k2=1e8, kc=1e8),
    "cohesive_kc2e8": dict(k1=1e8, k2=2e8, kc=2e8),
    "cohesive_kc8e8": dict(k1=1e8, k2=2e8, kc=8e8),
}


def table1_preset(name: str, *, f0: float = DEFAULT_F0, mu: float = 0.5,
                  restitution: float = 0.5) -> ContactModel:
    """The contact model of Table 1, simulation ``name`` (one of :data:`TABLE1`)."""
    if name not in TABLE1:
        raise ValueError(f"preset = {name!r} is not allowed: preset must be one of {sorted(TABLE1)}")
    normal = LudingParameters(**TABLE1[name], f0=f0, restitution=restitution)
    return with_friction(normal, mu=mu)


def with_friction(normal: LudingParameters, *, mu: float = 0.5) -> ContactModel:
    """``normal`` composed with Coulomb friction mu (k_t = 2/7 k1, the normal law's
    restitution): the presets' friction choice for any normal law, e.g. a fitted one."""
    friction = FrictionParameters(mu_s=mu, k_t=2.0 / 7.0 * normal.k1,
                                  restitution=normal.restitution)
    return ContactModel(normal=normal, friction=friction)
