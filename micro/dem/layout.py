"""Layouts of the packed kernel arrays: the index of every entry, named in one place.

The step kernel (:mod:`micro.dem.kernels`) takes flat float arrays (numba-friendly); these
IntEnums name their entries. numba freezes a member as an integer constant, so a kernel that
indexes ``law[Law.K1]`` compiles to the same code as ``law[0]``. The module is hashed into the
kernel cache key (:data:`micro.dem.kernels.KERNEL_MODULES`): renumbering gives a new kernel.

Outside :mod:`micro.dem` read the named views of :class:`micro.dem.state.State`
(``lees_edwards_offset``, ``box_length``, ``servo_target``, ...) instead of indexing.
"""

from __future__ import annotations

from enum import IntEnum


class Law(IntEnum):
    """``State.law`` (:meth:`micro.dem.scene.Scene.law_vector`), SI; a switched-off sub-model
    has zeros."""

    K1 = 0        #: loading stiffness [N/m]
    K2 = 1        #: un/reloading stiffness (k2_hat with phi_f) [N/m]
    KC = 2        #: cohesive stiffness of the adhesive branch [N/m]
    F0 = 3        #: constant adhesion force [N]
    PHI_F = 4     #: plasticity depth phi_f [-] (0: the constant-k2 model)
    ZETA_N = 5    #: normal damping ratio [-]
    K_T = 6       #: tangential spring stiffness [N/m]
    MU_S = 7      #: static friction coefficient [-]
    MU_D = 8      #: dynamic friction coefficient [-]
    ZETA_T = 9    #: tangential damping ratio [-]
    K_R = 10      #: rolling spring stiffness [N/m]
    MU_R = 11     #: rolling friction coefficient [-]
    ZETA_R = 12   #: rolling damping ratio [-]


#: length of the law vector
LAW_SIZE = len(Law)


class BoxEntry(IntEnum):
    """``State.box``: the periodic box and its Lees-Edwards images."""

    LO_X = 0          #: lower corner x [m]
    LO_Y = 1          #: lower corner y [m]
    L_X = 2           #: box length along x [m]
    L_Y = 3           #: box length along y [m] (the height control rescales it)
    PERIODIC_X = 4    #: 1.0 if x is periodic, else 0.0
    PERIODIC_Y = 5    #: 1.0 if y is periodic, else 0.0
    LE_OFFSET = 6     #: Lees-Edwards x shift of the upper image, in [0, L_x) [m]
    LE_VELOCITY = 7   #: Lees-Edwards x velocity of the upper image, gamma_dot L_y [m/s]


class Scalar(IntEnum):
    """``State.scalars``: the clocks and step parameters of a run."""

    TIME = 0               #: simulated time [s]
    DT = 1                 #: time step [s]
    LE_SHIFT = 2           #: Lees-Edwards image travel since the last rebuild [m]
    SKIN = 3               #: Verlet skin [m]
    EXPLODE_FRACTION = 4   #: divergence threshold: largest step displacement over radius [-]


class ServoColumn(IntEnum):
    """Columns of ``State.wall_servo`` (one row per wall)."""

    ACTIVE = 0      #: 1.0 for a stress-controlled wall, else 0.0
    TARGET = 1      #: servo target force F* = sigma L L_z [N]
    ALPHA = 2       #: servo gain dt / tau [-]
    MAX_SPEED = 3   #: servo speed limit [m/s]
    FINITE = 4      #: 1.0 for a finite wall, else 0.0
    S_LO = 5        #: lower end of a finite wall's current extent along t = (-n_y, n_x) [m]
    S_HI = 6        #: upper end of that extent [m]
