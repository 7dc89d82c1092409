"""CircleTrajectory: paper A's reference (eq. 37), a circle run at constant angular acceleration, for any
robot: ``x = c_x + R sin(a)``, ``y = c_y + R cos(a)``, ``a = a_0 + a'' t^2 / 2``, derivatives exact.

Start values from the robot file the FMU is built for (:func:`cdpr.first_motion.default_circle`):
the centre ``c`` is the centroid of the proximal anchors (fixed anchors, or winches), the radius ``R``
the distance from it to the robot's initial position, and ``a_0`` puts the circle's start there; a robot
that starts on the centroid gets a circle through its start of a tenth of its frame's size instead. Paper
A's robot gets paper A's circle exactly (``c = (0, 0)``, ``R = 0.2165 m``, ``a_0 = 0``: straight above
the centre). The angular acceleration ``a''`` defaults to :data:`ANGULAR_ACCELERATION`, one revolution
over the 1 s default experiment; paper A's 8 pi rad/s² (two) is bound in paper A's SSDs.

On a point-mass robot the circle also gives the joint references the PID with offset reads, as
BezierTrajectory does (:mod:`fmus.point_mass_references`), by the robot's inverse kinematics with
rigid cables (:func:`cdpr.point_mass.references.joint_references`, exact to the second derivative):
``alpha_ref[i] = -L_i / r`` and its two derivatives; and ``T_ref[i]``, the tensions the reference
needs, ``S T = m (a_ref - g)`` distributed within ``[T_min, T_max]`` by the bounded minimum-norm solver
of paper A's controllers (:mod:`cdpr.tension_distribution.minimum_norm`; the winches' inertia is not in them).
``shortfall`` (N) is the part of that force no tensions within the bounds give: 0 unless the
reference is infeasible there, where ``T_ref`` is the nearest. The pose and the joint references come
from one call a step (:func:`cdpr.point_mass.references.circle_references`). The number of cables is the robot's,
fixed when the FMU is built.

On a rigid-body robot it gives the pose references with the orientation held: ``delta_ref`` the
parameter ``orientation`` (default the robot's initial one), ``omega_ref = omega_dot_ref = 0``. It
gives no joint references there (they need the 3-DOF tension solvers), so a PID on a rigid body's
circle is refused by the wiring, which says so.
"""
import math
from typing import Any

from cdpr.first_motion import default_circle
from cdpr.point_mass import circle_references
from cdpr.point_mass.geometry import structure_matrix
from cdpr.point_mass.references import force_shortfall
from cdpr.robot import RigidBodyRobot
from cdpr.trajectory import circle_reference
from fmus.point_mass_references import declare_joint_references, initialize_joint_references
from fmus.robot_component import RobotComponent

ANGULAR_ACCELERATION = 4 * math.pi   # rad/s²: a = 2 pi (one revolution) at t = 1 s
# the pose references in the port contract's order: name, unit, what, only on a rigid body
POSE = (("x_ref", "m", "position, x", False), ("y_ref", "m", "position, y", False),
        ("delta_ref", "rad", "orientation (held)", True),
        ("vx_ref", "m/s", "velocity, x", False), ("vy_ref", "m/s", "velocity, y", False),
        ("omega_ref", "rad/s", "angular velocity (0: orientation held)", True),
        ("ax_ref", "m/s2", "acceleration, x", False), ("ay_ref", "m/s2", "acceleration, y", False),
        ("omega_dot_ref", "rad/s2", "angular acceleration (0)", True))


class CircleTrajectory(RobotComponent):
    description = ("Circle at constant angular acceleration, x = xc + R sin(a), y = yc + R cos(a), "
                   "a = a0 + a'' t^2 / 2, exact derivatives; joint references and tensions on a point mass")
    state_attributes = ("active_set",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = self.robot()
        (radius, centre_x, centre_y, start_angle), still = default_circle(robot)
        if still:
            self.log(f"the default circle does not move: {still}")
        self.parameter("radius", radius, "m", "Circle radius R (default: from the anchors' centroid to the "
                       "initial position; a tenth of the frame when that is 0, cdpr.first_motion)", minimum=0.0)
        self.parameter("angular_acceleration", ANGULAR_ACCELERATION, "rad/s2", "Angular acceleration a''")
        self.parameter("centre_x", centre_x, "m", "Circle centre, x (default: the anchors' centroid)")
        self.parameter("centre_y", centre_y, "m", "Circle centre, y (default: the anchors' centroid)")
        self.parameter("start_angle", start_angle, "rad", "Angle a0 at t = 0, from straight above the centre "
                       "towards +x (default: the initial position's)")
        self.rigid = isinstance(robot, RigidBodyRobot)
        start = dict(zip(("x_ref", "y_ref"), robot.initial_position))
        if isinstance(robot, RigidBodyRobot):
            self.parameter("orientation", robot.end_effector.initial_pose[2], "rad",
                           "Orientation delta held along the circle")
            start["delta_ref"] = self.orientation
        for name, unit, what, rigid_only in POSE:
            if self.rigid or not rigid_only:
                self.output(name, start.get(name, 0.0), unit, f"Reference {what}")
        if not self.rigid:
            declare_joint_references(self, on_demand=False)      # set with the pose, in one call a step
            self.circle_references = circle_references
            self.set_references = self.outputs_writer("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref",
                                                      "alpha_ref", "alpha_dot_ref", "alpha_ddot_ref", "T_ref")

    def initialize(self) -> None:
        self.circle = (self.radius, self.angular_acceleration, self.centre_x, self.centre_y, self.start_angle)
        if not self.rigid:
            initialize_joint_references(self)
            structure_matrix(*circle_reference(0.0, *self.circle)[:2], self.A_x, self.A_y)  # in the domain
        self.active_set: tuple[int, ...] | None = None

    def evaluate(self) -> None:
        if self.rigid:
            (self.x_ref, self.y_ref, self.vx_ref, self.vy_ref, self.ax_ref, self.ay_ref) = circle_reference(
                self.time, *self.circle)
            self.delta_ref = self.orientation
            return
        # the pose and the joint references in one kernel call: most of their cost is the call's
        outputs, infeasible, self.active_set = self.circle_references(self.time, self.circle, self.model, self.lower,
                                                                      self.upper, self.active_set)
        self.set_references(outputs)
        self.shortfall = force_shortfall(outputs[:6], self.T_ref, self.model) if infeasible else 0.0
