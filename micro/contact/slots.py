"""The five slots of a contact, LAMMPS ``pair granular`` style (docs/physics.md section 5).

A contact's force is composed of sub-models, one per slot, each with a ``none`` variant:

==========  ===============================================  ==========================
slot        models (id)                                      parameters (law vector)
==========  ===============================================  ==========================
normal      luding (1), hooke (2): :data:`micro.contact.     the law's four entries
            normal.NORMAL_LAWS`; ``history`` when it stores
            delta_max (Luding with plasticity on)
damping     none (0), viscoelastic (1): gamma_n = 2 zeta     zeta_n (g_n per unit mass)
            sqrt(m_eff k_branch) on d(delta)/dt; k1_based
            (2), per_unit_mass (3): the conventions of
            :mod:`micro.contact.conventions`
adhesion    none (0), constant (1): -f0 while in contact     f0
tangential  none (0), coulomb (1): Cundall-Strack spring     k_t, mu_s, mu_d, zeta_t
            with Coulomb limit on the law's f_coulomb
rolling     none (0), spring (1): rolling spring with limit  k_r, mu_r, zeta_r
==========  ===============================================  ==========================

The slots are derived from the contact model as the kernel sees it (the scene's effects already
applied, :func:`micro.dem.scene.kernel_contact_model`): a slot whose parameters vanish is
``none``. They are the one switchboard of the kernel: the normal law's model id is frozen into
the step kernel's closure (:func:`micro.dem.kernels.step_kernel`) and the state allocates a
history array only for a slot that has one (history, tangential, rolling), so a compiled kernel
contains the code of its models only. The adhesion and damping slots (one subtraction, one
multiply-add per contact) act through their parameters, f0 = 0 and zeta_n = 0 when ``none``:
freezing them too doubled the kernel variants the test suite compiles (30 instead of 15 in a
clean-clone CI run, each 10-20 s).
"""

from __future__ import annotations

from dataclasses import dataclass

from micro.contact.normal import MODEL_ID, NORMAL_LAWS
from micro.contact.parameters import ContactModel

DAMPING_MODELS = ("none", "viscoelastic", "k1_based", "per_unit_mass")
ADHESION_MODELS = ("none", "constant")
TANGENTIAL_MODELS = ("none", "coulomb")
ROLLING_MODELS = ("none", "spring")


@dataclass(frozen=True)
class Slots:
    """Model ids of the five slots (ints, 0 = none; ``normal`` from 1) and whether the normal
    law stores its history."""

    normal: int
    history: bool
    damping: int
    adhesion: int
    tangential: int
    rolling: int

    @classmethod
    def of(cls, contact: ContactModel, plasticity: bool = True) -> "Slots":
        """The slots of ``contact`` as the kernel sees it (effects applied); ``plasticity``: the
        scene's plasticity switch (a law with history stores delta_max only while it is on)."""
        normal = contact.normal
        conventions = contact.conventions
        damped = (conventions.gamma_n if conventions.damping == "per_unit_mass"
                  else normal.damping_ratio) > 0.0
        return cls(normal=MODEL_ID[normal.model],
                   history=bool(plasticity and normal.has_history),
                   damping=1 + conventions.damping_code if damped else 0,
                   adhesion=int(normal.f0 > 0.0),
                   tangential=int(contact.friction is not None),
                   rolling=int(contact.rolling is not None))

    @property
    def names(self) -> dict:
        """Slot -> model name, e.g. {"normal": "luding", "damping": "viscoelastic", ...}."""
        return {"normal": list(NORMAL_LAWS)[self.normal - 1],
                "damping": DAMPING_MODELS[self.damping],
                "adhesion": ADHESION_MODELS[self.adhesion],
                "tangential": TANGENTIAL_MODELS[self.tangential],
                "rolling": ROLLING_MODELS[self.rolling]}

    @property
    def key(self) -> str:
        """The composition's derived name: the models that are on, e.g.
        ``luding(history)+viscoelastic+constant+coulomb``."""
        names = self.names
        parts = [names["normal"] + ("(history)" if self.history else "")]
        parts += [names[slot] for slot in ("damping", "adhesion", "tangential", "rolling")
                  if names[slot] != "none"]
        return "+".join(parts)
