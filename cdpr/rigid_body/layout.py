"""What the split plant's plain-float code (:mod:`cdpr.rigid_body.split`, with the cable geometry of
:mod:`cdpr.rigid_body.geometry`), its C twin (``kernels.c``) and its binding (:mod:`cdpr.rigid_body.kernels`)
share: the domain's tolerance and the layout of every array the kernels take, written into
``layout.h`` (:mod:`cdpr.native.layout`). ``n`` is the number of cables, ``n_c`` of carriages."""
from cdpr.native.layout import Header, layout, size

# m^2: a distal anchor whose tangent to the pulley (or whose distance to a fixed anchor) squared is below
# this is on the pulley or anchor, where the cable has no direction
ON_PULLEY = 1e-18
DOMAIN_ERROR = 1             # what a kernel returns where the plain-float code raises DomainError

# a cable of cdpr.rigid_body.split.SplitPlant.cables, in its units (carriage: its index, -1 for a fixed anchor)
CABLE = layout(("carriage", 1), ("pulley_x", 1), ("pulley_y", 1), ("winch_x", 1), ("run_direction", 1),
               ("run_side", 1), ("distal_x", 1), ("distal_y", 1), ("unstretched0", 1), ("inertia", 1),
               ("motor_damping", 1))
# a SplitPlant
PLANT = layout(("n", 1), ("n_c", 1), ("mass", 1), ("inertia", 1), ("gravity_x", 1), ("gravity_y", 1),
               ("pulley_radius", 1), ("drum_radius", 1), ("axial_stiffness", 1), ("axial_damping", 1),
               ("cables", (size(CABLE), "n")))
# a cable of the cable state, as cdpr.rigid_body.split._evaluate's details (transverse: the speed of the
# distal anchor across the cable; along: R b_i . u_i; carriage and run_direction copied from the plant)
DETAIL = layout(("tension", 1), ("ux", 1), ("uy", 1), ("arm", 1), ("carriage", 1), ("run_direction", 1),
                ("transverse", 1), ("tangent", 1), ("along", 1), ("stretch", 1), ("unstretched", 1),
                ("stretch_rate", 1), ("length", 1))
# the cable state of cable_state(): the end-effector's accelerations under zero torques, the forces on the
# carriages, the cables
CABLE_STATE = layout(("accelerations", 3), ("forces", "n_c"), ("cables", (size(DETAIL), "n")))
# a plant state: pose (x, y, delta), its rates, motor angles, their rates
STATE = layout(("pose", 3), ("rates", 3), ("alpha", "n"), ("alpha_dot", "n"))
# the carriages' motion at the step's start
CARRIAGES = layout(("x_c", "n_c"), ("v_c", "n_c"), ("a_c", "n_c"))
STATE_SIZE, CARRIAGES_SIZE = {"": 6, "n": 2}, (3, "n_c")
CABLE_STATE_INPUTS = layout(("lag", 1), ("state", STATE_SIZE), ("carriages", CARRIAGES_SIZE))
FORCE_RATE_INPUTS = layout(("state", STATE_SIZE), ("tau", "n"), ("carriages", CARRIAGES_SIZE))
STEP_INPUTS = layout(("h", 1), ("lag", 1), ("state", STATE_SIZE), ("tau", "n"), ("carriages", CARRIAGES_SIZE))

HEADER = Header(
    prefix="CDPR_SPLIT",
    summary="""Kernels of the split plant (cdpr/rigid_body/kernels.c, the plant half of cdpr/rigid_body/split.py):
the cable state at a communication point, the rates of the carriage forces, the RK4 step. For n cables
and n_c carriages; every array is laid out as below, a kernel returns DOMAIN_ERROR where the plain-float
code raises, else 0.""",
    constants={"ON_PULLEY": ON_PULLEY, "DOMAIN_ERROR": DOMAIN_ERROR},
    layouts={"CABLE": CABLE, "PLANT": PLANT, "DETAIL": DETAIL, "CABLE_STATE": CABLE_STATE, "STATE": STATE,
             "CARRIAGES": CARRIAGES, "CABLE_STATE_INPUTS": CABLE_STATE_INPUTS,
             "FORCE_RATE_INPUTS": FORCE_RATE_INPUTS, "STEP_INPUTS": STEP_INPUTS})
