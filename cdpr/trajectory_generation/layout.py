"""What the trajectory generator's references (:func:`cdpr.trajectory_generation.plan.reference` and
:func:`~cdpr.trajectory_generation.plan.accelerations`), their C twin (``kernels.c``) and its binding
(:mod:`cdpr.trajectory_generation.kernels`) share: the layout of a plan and of the references, written
into ``layout.h`` (:mod:`cdpr.native.layout`). ``n_segments`` segments, ``n_c`` carriages, ``n`` cables."""
from cdpr.native.layout import Header, layout

DOMAIN_ERROR = 1             # what a kernel returns where the plain-float code raises (a time that is NaN)

# a cdpr.trajectory_generation.plan.Plan; coefficients: per segment, per sigma interval, per quantity
# (carriage positions, static tensions, joint angles) the cubic's 4 coefficients, highest power first
PLAN = layout(("n_segments", 1), ("intervals", 1), ("n_c", 1), ("n", 1), ("starts", "n_segments"),
              ("durations", "n_segments"), ("poses", (3, "n_segments")), ("delta_poses", (3, "n_segments")),
              ("coefficients", None))
# reference(): the pose (x, y, delta), its rate, the carriages, the static tensions, the joint angles, their rates
REFERENCE = layout(("pose", 3), ("pose_rate", 3), ("carriages", "n_c"), ("tensions", "n"), ("alpha", "n"),
                   ("alpha_rate", "n"))
# accelerations(): the pose's, the joint angles'
ACCELERATIONS = layout(("pose", 3), ("alpha", "n"))

HEADER = Header(
    prefix="CDPR_TRAJECTORY",
    summary="""Kernels of the trajectory generator's references (cdpr/trajectory_generation/kernels.c, the
twins of reference() and accelerations() of cdpr/trajectory_generation/plan.py). Every array is laid out
as below; a kernel returns DOMAIN_ERROR where the plain-float code raises, else 0.""",
    constants={"DOMAIN_ERROR": DOMAIN_ERROR},
    layouts={"PLAN": PLAN, "REFERENCE": REFERENCE, "ACCELERATIONS": ACCELERATIONS})
