"""Contact laws: Luding's elasto-plastic adhesive normal law and the linear (Hooke + f0) law,
Coulomb friction, rolling resistance, the slots they are composed in, the peers' conventions, the time-step rule and the
Table 1 presets. See docs/physics.md sections 3-6."""

from micro.contact.closed_form import (force_free_overlap, maximal_attraction, minimum_overlap,
                                       overlap_at_preload, pull_off_force)
from micro.contact.conventions import Conventions
from micro.contact.luding import BRANCH_NAMES
from micro.contact.parameters import (ContactModel, FrictionParameters, HookeParameters,
                                      LudingParameters, RollingParameters)
from micro.contact.path import NormalForcePath, normal_force_path
from micro.contact.presets import TABLE1, table1_preset
from micro.contact.slots import Slots
from micro.contact.timestep import (TimeStepError, check_time_step, collision_time,
                                    critical_time_step, effective_mass)

__all__ = [
    "BRANCH_NAMES", "ContactModel", "Conventions", "FrictionParameters", "HookeParameters", "LudingParameters",
    "NormalForcePath", "RollingParameters", "Slots", "TABLE1", "TimeStepError", "check_time_step", "collision_time",
    "critical_time_step", "effective_mass", "force_free_overlap", "maximal_attraction",
    "minimum_overlap", "normal_force_path", "overlap_at_preload", "pull_off_force",
    "table1_preset",
]
