"""What the point-mass model's plain-float code, its C twin (``kernels.c``) and its binding
(:mod:`cdpr.point_mass.kernels`) share: the domain's tolerance and the layout of every array the kernels
take, written into ``layout.h`` (:mod:`cdpr.native.layout`). ``n`` is the number of cables."""
from cdpr.native.layout import Header, layout

# m: an end-effector nearer an anchor than this is on it, where the cable has no direction
ON_ANCHOR = 1e-9
DOMAIN_ERROR = -1            # what a kernel returns where the plain-float code raises DomainError

# a model (cdpr.point_mass.model.PointMassModel, in its units)
MODEL = layout(("mass", 1), ("drum_radius", 1), ("anchors_x", "n"), ("anchors_y", "n"), ("inertia", "n"),
               ("damping", "n"), ("gravity", 2))
# step_state(): the state (x, y, vx, vy), the torques held, the step
STEP_INPUTS = layout(("state", 4), ("tau", "n"), ("h", 1))
# cable_outputs(): at the state under the torques, the tensions, lengths and motor encoders
CABLE_INPUTS = layout(("state", 4), ("tau", "n"))
CABLE_OUTPUTS = layout(("tensions", "n"), ("lengths", "n"), ("alpha", "n"), ("alpha_dot", "n"))
# distributed_torques(): the state, the reference (x, y, vx, vy, ax, ay), the gains, the torque bounds
TORQUE_INPUTS = layout(("state", 4), ("reference", 6), ("kp", 2), ("kd", 2), ("lower", "n"), ("upper", "n"))
TORQUE_OUTPUTS = layout(("force", 2), ("tau", "n"))
# circle_references(): the time, the circle (R, a'', c_x, c_y, a_0), the tension bounds
CIRCLE_INPUTS = layout(("t", 1), ("circle", 5), ("lower", "n"), ("upper", "n"))
CIRCLE_OUTPUTS = layout(("reference", 6), ("alpha", "n"), ("alpha_dot", "n"), ("alpha_ddot", "n"), ("tensions", "n"))
# joint_references(): a reference motion (x, y, vx, vy, ax, ay), the tension bounds; its outputs are the
# CIRCLE_OUTPUTS, the reference copied into them
JOINT_INPUTS = layout(("reference", 6), ("lower", "n"), ("upper", "n"))

HEADER = Header(
    prefix="CDPR_POINT_MASS",
    summary="""Kernels of the point-mass robot (cdpr/point_mass/kernels.c) for n cables: the RK4 step, the
cables' outputs, the computed-torque force distributed within bounds, paper A's circle, the joint
references of a reference motion (the circle's or any other). Every array is laid out as below; a kernel
returns DOMAIN_ERROR where the plain-float code raises, else what it says.""",
    constants={"ON_ANCHOR": ON_ANCHOR, "DOMAIN_ERROR": DOMAIN_ERROR},
    layouts={"MODEL": MODEL, "STEP_INPUTS": STEP_INPUTS, "CABLE_INPUTS": CABLE_INPUTS,
             "CABLE_OUTPUTS": CABLE_OUTPUTS, "TORQUE_INPUTS": TORQUE_INPUTS, "TORQUE_OUTPUTS": TORQUE_OUTPUTS,
             "CIRCLE_INPUTS": CIRCLE_INPUTS, "CIRCLE_OUTPUTS": CIRCLE_OUTPUTS, "JOINT_INPUTS": JOINT_INPUTS})
