"""The time-step rule: dt <= t_c / N_c over the stiffest active branch (docs/physics.md section 6).

t_c = pi sqrt(m_eff / k_max) [s] is the half period of the stiffest undamped contact
oscillation; damping only lengthens the real contact, so this is the conservative choice.
N_c = 50 steps per contact time by default.
"""

from __future__ import annotations

from micro.contact import groups
from micro.contact.parameters import ContactModel
from micro.validation import ParameterError, positive

DEFAULT_STEPS_PER_CONTACT = 50


class TimeStepError(ParameterError):
    """A time step above the stable limit (raise with ``force=True`` to override)."""


def effective_mass(mass_i: float, mass_j: float | None = None) -> float:
    """m_eff = m_i m_j / (m_i + m_j) [kg]; a wall contact (mass_j None) gives m_i."""
    mass_i = positive("mass_i", mass_i)
    if mass_j is None:
        return mass_i
    mass_j = positive("mass_j", mass_j)
    return mass_i * mass_j / (mass_i + mass_j)


def collision_time(effective_mass_kg: float, stiffness: float) -> float:
    """t_c = pi sqrt(m_eff / k) [s] (:func:`micro.contact.groups.collision_time`)."""
    return groups.collision_time(effective_mass_kg, stiffness)


def critical_time_step(model: ContactModel, effective_mass_kg: float, *,
                       steps_per_contact: float = DEFAULT_STEPS_PER_CONTACT,
                       dimension: int = 2, rotation: bool = True) -> float:
    """Largest allowed time step t_c / N_c [s] with t_c over the stiffest active branch.

    ``effective_mass_kg`` should be the smallest effective mass in the system (the two lightest
    particles), so that the rule holds for every contact.
    """
    positive("steps_per_contact", steps_per_contact)
    k_max = model.stiffest(dimension=dimension, rotation=rotation)
    return collision_time(effective_mass_kg, k_max) / steps_per_contact


def check_time_step(dt: float, model: ContactModel, effective_mass_kg: float, *,
                    steps_per_contact: float = DEFAULT_STEPS_PER_CONTACT, dimension: int = 2,
                    rotation: bool = True, force: bool = False) -> float:
    """Return ``dt`` if it respects t_c / N_c, else raise TimeStepError (unless ``force``)."""
    dt = positive("dt", dt)
    limit = critical_time_step(model, effective_mass_kg, steps_per_contact=steps_per_contact,
                               dimension=dimension, rotation=rotation)
    if dt > limit and not force:
        raise TimeStepError(
            "dt", dt,
            f"<= t_c / N_c = {limit:.4g} s (N_c = {steps_per_contact:g}, "
            f"k_max = {model.stiffest(dimension=dimension, rotation=rotation):.4g} N/m, "
            f"m_eff = {effective_mass_kg:.4g} kg); pass force=True to run above the limit")
    return dt
