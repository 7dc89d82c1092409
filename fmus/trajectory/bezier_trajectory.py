"""BezierTrajectory: the trajectory generator of paper B (Section 4.2), :mod:`cdpr.trajectory_generation`,
for any robot: on a rigid_body robot ``n`` cables (4 to 8) and ``k`` carriages (0: fixed anchors), on a
point_mass robot ``n`` cables (3 to 8), fixed when the FMU is built.

Waypoints are fixed-size parameter arrays, ``waypoint_x[k]``, ``waypoint_y[k]`` and, on a rigid body,
``waypoint_delta[k]`` for ``k = 1 .. waypoint_count`` (at most :data:`MAX_WAYPOINTS`; the entries beyond
the count are ignored), and ``duration[k]``, the time from waypoint ``k`` to ``k + 1``. Between two
waypoints the pose runs the straight segment by the quintic blend
``sigma = 10 tau^3 - 15 tau^4 + 6 tau^5`` (one function for both models,
:func:`cdpr.trajectory_generation.plan.path_reference`): velocity and acceleration zero at every waypoint,
the pose accelerations ``ax_ref, ay_ref`` (``omega_dot_ref``) exact. The first waypoint is held before
the motion starts at ``start_time``, the last one after it ends. A waypoint or path outside the
workspace refuses initialization, naming it and why.

The default path, for any robot (:func:`cdpr.first_motion.default_path_end`): from the initial position
halfway to the centroid of the proximal anchors (the default circle's centre), at the initial orientation
on a rigid body; in 5 s on a rigid body, in 1 s (the default experiment) on a point mass. A robot that
starts on the centroid moves a fifth of its frame's size instead.

On a rigid body, at initialization the statics of every path are solved on ``samples`` intervals of
the Bezier parameter per segment; a step only interpolates. The statics: on four cables
``T_1 = T_offset`` (paper B's); on more cables from fixed anchors the tensions nearest ``T_offset`` on
every cable (the minimum-norm distribution about it, :func:`cdpr.rigid_body.statics.rest_tensions`); more than four
cables over carriages are refused at initialization: the carriage references would need a tension
distribution that also places the carriages, which the tension solvers (:mod:`cdpr.tension_distribution.solvers`, for
a given structure matrix) do not.

On a point mass the joint references ``alpha_ref``, ``alpha_dot_ref``, ``alpha_ddot_ref`` and the
tensions ``T_ref`` (with ``shortfall``) are those of every point-mass trajectory, exact at every step
(:mod:`fmus.point_mass_references`): rigid-cable inverse kinematics and ``S T = m (a_ref - g)`` within
``[T_min, T_max]``, minimum norm. At initialization each waypoint, at rest, and ``samples`` instants of
each segment must have such tensions (:func:`cdpr.trajectory_generation.plan.plan_point_mass_path`):
otherwise the waypoint is outside the workspace, or the segment leaves it or runs too fast for the
bounds, and the message says which.
"""
from collections.abc import Sequence
from typing import Any

from cdpr.first_motion import POINT_MASS_DURATION, RIGID_BODY_DURATION, default_path_end
from cdpr.native import implementation
from cdpr.pid_tuning import pid_settings
from cdpr.robot import RigidBodyRobot
from cdpr.trajectory_generation import accelerations, reference
from cdpr.trajectory_generation.plan import path_reference, plan_point_mass_path, plan_trajectory
from fmus.errors import ParameterError
from fmus.point_mass_references import declare_joint_references, initialize_joint_references
from fmus.rigid_body_robot import LIMITS, cable_count, carriage_count, declare, declare_robot, robot_model
from fmus.robot_component import RobotComponent

MAX_WAYPOINTS = 8


class BezierTrajectory(RobotComponent):
    description = ("Quintic Bezier segments through waypoints; on a rigid body carriage references and static "
                   "tensions by the statics with T_1 = T_o* (nearest T_o* on more than four cables), joint "
                   "references by inverse kinematics; on a point mass the joint references and the tensions "
                   "the reference needs, exact")
    state_attributes = ("active_set",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = self.robot()
        self.rigid = isinstance(robot, RigidBodyRobot)
        start: Sequence[float]                # the initial pose, or position on a point mass
        if isinstance(robot, RigidBodyRobot):
            declare_robot(self, robot)
            declare(self, LIMITS, robot)
            self.parameter("T_offset", pid_settings(robot).tension_offset, "N",
                           "T_o*: the tension T_1 is fixed to in the statics (Section 4.2 b); on more than four "
                           "cables, the tension every cable is held nearest to", minimum=0.0)
            start, durations = robot.end_effector.initial_pose, [RIGID_BODY_DURATION] + [1.0] * (MAX_WAYPOINTS - 2)
            start_delta = start[2]
        else:
            start, durations = robot.initial_position, [POINT_MASS_DURATION] * (MAX_WAYPOINTS - 1)
        (end, still), rest = default_path_end(robot), [0.0] * (MAX_WAYPOINTS - 2)
        if still:
            self.log(f"the default move does not move: {still}")
        self.integer_parameter("waypoint_count", 2, f"Number of waypoints (2 to {MAX_WAYPOINTS})")
        self.parameter("waypoint_x", [start[0], end[0], *rest], "m", "Waypoint k, end-effector x")
        self.parameter("waypoint_y", [start[1], end[1], *rest], "m", "Waypoint k, end-effector y")
        if self.rigid:
            self.parameter("waypoint_delta", [start_delta, end[2], *rest], "rad", "Waypoint k, orientation")
        self.parameter("duration", durations, "s", "Time from waypoint k to waypoint k + 1", minimum=0.0, strict=True)
        self.parameter("start_time", 0.0, "s", "When the motion from the first waypoint starts")
        self.integer_parameter("samples", 32, "Intervals of the Bezier parameter per segment on which the statics "
                               "are solved and interpolated (>= 2)" if self.rigid else "Intervals of each "
                               "segment's time at which initialization checks that tensions within [T_min, T_max] "
                               "give the reference's force (>= 2)")
        self.output("x_ref", start[0], "m", "Reference end-effector position, x")
        self.output("y_ref", start[1], "m", "Reference end-effector position, y")
        if self.rigid:
            self.output("delta_ref", start_delta, "rad", "Reference end-effector orientation")
        self.output("vx_ref", 0.0, "m/s", "Reference end-effector velocity, x")
        self.output("vy_ref", 0.0, "m/s", "Reference end-effector velocity, y")
        if self.rigid:
            self.output("omega_ref", 0.0, "rad/s", "Reference end-effector angular velocity")
        self.output("ax_ref", 0.0, "m/s2", "Reference end-effector acceleration, x")
        self.output("ay_ref", 0.0, "m/s2", "Reference end-effector acceleration, y")
        if isinstance(robot, RigidBodyRobot):
            self.output("omega_dot_ref", 0.0, "rad/s2", "Reference end-effector angular acceleration")
            self._declare_statics_references(robot, start)
        else:
            declare_joint_references(self)
        self.log(implementation())

    def _declare_statics_references(self, robot: RigidBodyRobot, start: Sequence[float]) -> None:
        n, k = cable_count(robot), carriage_count(robot)
        if k:
            self.output("x_c_ref", [start[0]] * k, "m", "Reference position of carriage k (statics)")
        self.output("alpha_ref", [0.0] * n, "rad", "Joint reference alpha_i* (inverse kinematics, eq. 8, with "
                    "the stretch of elastic cables compensated)")
        self.output("alpha_dot_ref", [0.0] * n, "rad/s", "Rate of the joint reference")
        self.output("alpha_ddot_ref", [0.0] * n, "rad/s2", "Acceleration of the joint reference (for the "
                    "controller's motor-model feed-forward)")
        self.output("T_ref", [robot.cables.tension_min] * n, "N", "Static cable tension at the reference pose")
        self._reference = reference
        self._accelerations = accelerations

    def initialize(self) -> None:
        if not 2 <= self.waypoint_count <= MAX_WAYPOINTS:
            raise ParameterError(f"waypoint_count = {self.waypoint_count}: between 2 and {MAX_WAYPOINTS} waypoints")
        n = self.waypoint_count
        if self.rigid:
            self.require_below("T_min", "T_max")
            model = robot_model(self, list(zip(self.x_min, self.x_max)) if self.routing else [],
                                (self.T_min, self.T_max))
            waypoints = list(zip(self.waypoint_x[:n], self.waypoint_y[:n], self.waypoint_delta[:n]))
            self.plan = plan_trajectory(waypoints, self.duration[:n - 1], model, self.T_offset,
                                        elastic=self.cable_model == "elastic", samples=self.samples,
                                        start_time=self.start_time)
        else:
            initialize_joint_references(self)
            self.path = plan_point_mass_path(list(zip(self.waypoint_x[:n], self.waypoint_y[:n])), self.duration[:n - 1],
                                             self.model, self.T_min, self.T_max, samples=self.samples,
                                             start_time=self.start_time)
        self.active_set: tuple[int, ...] | None = None

    def evaluate(self) -> None:
        if not self.rigid:
            (self.x_ref, self.y_ref), (self.vx_ref, self.vy_ref), (self.ax_ref, self.ay_ref) = path_reference(
                self.path, self.time)
            return
        pose, rates, carriages, tensions, alpha, alpha_rates = self._reference(self.plan, self.time)
        self.x_ref, self.y_ref, self.delta_ref = pose
        self.vx_ref, self.vy_ref, self.omega_ref = rates
        if carriages:
            self.x_c_ref[:] = carriages
        self.T_ref[:] = tensions
        self.alpha_ref[:] = alpha
        self.alpha_dot_ref[:] = alpha_rates
        (self.ax_ref, self.ay_ref, self.omega_dot_ref), self.alpha_ddot_ref[:] = self._accelerations(
            self.plan, self.time)
