"""Layouts of the packed kernel arrays: the index of every entry, named in one place.

The step kernel (:mod:`micro.dem.kernels`) takes flat float arrays (numba-friendly); these
IntEnums name their entries. numba freezes a member as an integer constant, so a kernel that
indexes ``law[Law.K1]`` compiles to the same code as ``law[0]``. The module is hashed into the
kernel cache key (:data:`micro.dem.d2.kernels.KERNEL_MODULES`): renumbering gives a new kernel.

Outside :mod:`micro.dem` read the named views of :class:`micro.dem.state.State`
(``lees_edwards_offset``, ``box_length``, ``servo_target``, ...) instead of indexing.
"""

from __future__ import annotations

from enum import IntEnum


class Law(IntEnum):
    """A row of ``State.law`` (the law of one type pair, :meth:`micro.dem.scene.Scene.law_table`;
    :meth:`~micro.dem.scene.Scene.law_vector` for type 0), SI; a switched-off sub-model
    has zeros. The first four entries are the normal law's own parameters, in the order of its
    ``kernel_parameters()`` (:mod:`micro.contact.normal`; Luding: k1, k2, kc, phi_f; Hooke: k)."""

    NORMAL_0 = 0  #: first parameter of the normal law (Luding: k1 [N/m]; Hooke: k [N/m])
    NORMAL_1 = 1  #: second (Luding: k2, k2_hat with phi_f [N/m])
    NORMAL_2 = 2  #: third (Luding: kc [N/m])
    NORMAL_3 = 3  #: fourth (Luding: phi_f [-], 0 for the constant-k2 model)
    F0 = 4        #: constant adhesion force of the adhesion slot [N]
    ZETA_N = 5    #: normal dashpot of the damping slot: zeta_n [-], or g_n [1/s] per unit mass
    K_T = 6       #: tangential spring stiffness [N/m]
    MU_S = 7      #: static friction coefficient [-]
    MU_D = 8      #: dynamic friction coefficient [-]
    ZETA_T = 9    #: tangential dashpot: zeta_t [-], or g_t [1/s] per unit mass
    K_R = 10      #: rolling spring stiffness [N/m]
    MU_R = 11     #: rolling friction coefficient [-]
    ZETA_R = 12   #: rolling damping ratio [-]
    DAMPING = 13  #: damping convention code (:mod:`micro.contact.conventions`) [-]
    FRICTION_LIMIT = 14  #: 0: mu (f_hys + kc delta), 1: mu |f_n| [-]
    LEVER_ARM = 15  #: lever arm a_i = r_i - LEVER_ARM delta: 0.5 (contact point) or 0 [-]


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
    HEIGHT_INTEGRAL = 5    #: integral term I of the Lees-Edwards height control [Pa]


class HeightServo(IntEnum):
    """``State.height_servo``: the stress-controlled Lees-Edwards height, run in the kernel
    (:func:`micro.dem.d2.kernels.height_control`); rebuilt from the scene, so a scene with a new
    target continues a state. ACTIVE = 0: no height control."""

    ACTIVE = 0          #: 1.0 when the cell height is stress controlled
    TARGET = 1          #: target sigma_yy [Pa]
    INTERVAL = 2        #: control every k steps, counted from step 0
    GAIN = 3            #: g = k dt / tau [-]
    STIFFNESS = 4       #: elastic (un/reloading) stiffness of the normal law [N/m]
    THICKNESS = 5       #: disc thickness L_z [m]
    DISC_AREA = 6       #: pi sum r^2 [m^2]
    CAP = 7             #: largest affine move per control, 0.01 mean diameters [m]
    SHEAR_RATE = 8      #: Lees-Edwards shear rate [1/s]
    INTEGRAL_GAIN = 9   #: g_i, integral action per control step [-] (0: proportional only)


#: length of the height-servo array
HEIGHT_SERVO_SIZE = len(HeightServo)


class ServoColumn(IntEnum):
    """Columns of ``State.wall_servo`` (one row per wall)."""

    ACTIVE = 0      #: 1.0 for a stress-controlled wall, else 0.0
    TARGET = 1      #: servo target force F* = sigma L L_z [N]
    ALPHA = 2       #: servo gain dt / tau [-]
    MAX_SPEED = 3   #: servo speed limit [m/s]
    FINITE = 4      #: 1.0 for a finite wall, else 0.0
    S_LO = 5        #: lower end of a finite wall's current extent along t = (-n_y, n_x) [m]
    S_HI = 6        #: upper end of that extent [m]
    SPAN_A = 7      #: first wall of the span whose distance is this wall's length (-1: none)
    SPAN_B = 8      #: second wall of the span (-1: none)
    STRESS = 9      #: servo target stress times L_z for a spanning wall [N/m]: F* = it * L
    INTEGRAL_GAIN = 10  #: g_i of the servo's integral term [-] (0: proportional only)
    INTEGRAL = 11   #: the servo's integral term I [N] (state, checkpointed)
    GROUP = 12      #: first wall of this wall's floating group, its leader (-1: none)
    GROUP_DIR_X = 13     #: leader rows: the group's axis e, x component [-]
    GROUP_DIR_Y = 14     #: leader rows: e, y component [-]
    GROUP_LOAD = 15      #: leader rows: the load pressing the group against -e [N]
    GROUP_ALPHA = 16     #: leader rows: the group servo's gain dt / tau [-]
    GROUP_MAX_SPEED = 17  #: leader rows: its speed limit [m/s]
    GROUP_FLOOR = 18     #: leader rows: the least travel along e [m] (its support)
    GROUP_TRAVEL = 19    #: leader rows: the travel along e since the start [m] (state)
    GROUP_RISE_ONLY = 20  #: leader rows: 1.0 if the group never moves against e, else 0.0
    GROUP_CEILING = 21   #: leader rows: the most travel along e [m] (inf: none)


#: columns of ``State.wall_servo``
SERVO_SIZE = len(ServoColumn)
