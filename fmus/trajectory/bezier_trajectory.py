"""BezierTrajectory: the trajectory generator of paper B (Section 4.2), :mod:`cdpr.trajectory_generation`,
for any rigid_body robot: ``n`` cables (4 to 8) and ``k`` carriages (0: fixed anchors), fixed when the
FMU is built.

Waypoints are fixed-size parameter arrays, ``waypoint_x[k]``, ``waypoint_y[k]``, ``waypoint_delta[k]``
for ``k = 1 .. waypoint_count`` (at most :data:`MAX_WAYPOINTS`; the entries beyond the count are
ignored), and ``duration[k]``, the time from waypoint ``k`` to ``k + 1``. The first waypoint is held
before the motion starts at ``start_time``, the last one after it ends. At initialization the statics
of every path are solved on ``samples`` intervals of the Bezier parameter per segment; a step only
interpolates. A waypoint or path outside the workspace refuses initialization, naming it and why.

The statics: on four cables ``T_1 = T_offset`` (paper B's); on more cables from fixed anchors the
tensions nearest ``T_offset`` on every cable (the minimum-norm distribution about it,
:func:`cdpr.statics.rest_tensions`); more than four cables over carriages are refused at
initialization: the carriage references would need a tension distribution that also places the
carriages, which the tension solvers (:mod:`cdpr.tension_floats`, for a given structure matrix) do not. The pose accelerations ``ax_ref, ay_ref, omega_dot_ref`` are the quintic's, exact.
"""
from cdpr import trajectory_generation
from cdpr.native import implementation
from cdpr.native import trajectory as kernels
from cdpr.robot import proximal_anchors
from cdpr.trajectory_generation import plan_trajectory
from fmus.base import Component
from fmus.errors import ParameterError
from fmus.rigid_body_robot import LIMITS, cable_count, carriage_count, declare, declare_robot, robot_model

MAX_WAYPOINTS = 8


def default_end(robot):
    """The default path's end: halfway from the robot's initial pose to the centroid of its proximal
    anchors, at the initial orientation (a move any robot whose start is held can usually make; set
    the waypoints for another)."""
    anchors = proximal_anchors(robot)
    pose = robot["end_effector"]["initial_pose"]
    return [0.5 * (pose[i] + sum(a[i] for a in anchors) / len(anchors)) for i in (0, 1)] + [pose[2]]


class BezierTrajectory(Component):
    description = ("Rigid-body references: quintic Bezier segments through waypoints, carriage references and "
                   "static tensions by the statics with T_1 = T_o* (nearest T_o* on more than four cables), "
                   "joint references by inverse kinematics")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        robot = self.robot()
        declare_robot(self, robot)
        declare(self, LIMITS, robot)
        self.parameter("T_offset", robot["controller"]["tension_offset"], "N",
                       "T_o*: the tension T_1 is fixed to in the statics (Section 4.2 b); on more than four "
                       "cables, the tension every cable is held nearest to", minimum=0.0)
        start, rest = robot["end_effector"]["initial_pose"], [0.0] * (MAX_WAYPOINTS - 2)
        end = default_end(robot)
        self.integer_parameter("waypoint_count", 2, f"Number of waypoints (2 to {MAX_WAYPOINTS})")
        self.parameter("waypoint_x", [start[0], end[0], *rest], "m", "Waypoint k, end-effector x")
        self.parameter("waypoint_y", [start[1], end[1], *rest], "m", "Waypoint k, end-effector y")
        self.parameter("waypoint_delta", [start[2], end[2], *rest], "rad", "Waypoint k, orientation")
        self.parameter("duration", [5.0] + [1.0] * (MAX_WAYPOINTS - 2), "s",
                       "Time from waypoint k to waypoint k + 1", minimum=0.0, strict=True)
        self.parameter("start_time", 0.0, "s", "When the motion from the first waypoint starts")
        self.integer_parameter("samples", 32, "Intervals of the Bezier parameter per segment on which "
                               "the statics are solved and interpolated (>= 2)")
        n, k = cable_count(robot), carriage_count(robot)
        self.output("x_ref", start[0], "m", "Reference end-effector position, x")
        self.output("y_ref", start[1], "m", "Reference end-effector position, y")
        self.output("delta_ref", start[2], "rad", "Reference end-effector orientation")
        self.output("vx_ref", 0.0, "m/s", "Reference end-effector velocity, x")
        self.output("vy_ref", 0.0, "m/s", "Reference end-effector velocity, y")
        self.output("omega_ref", 0.0, "rad/s", "Reference end-effector angular velocity")
        self.output("ax_ref", 0.0, "m/s2", "Reference end-effector acceleration, x")
        self.output("ay_ref", 0.0, "m/s2", "Reference end-effector acceleration, y")
        self.output("omega_dot_ref", 0.0, "rad/s2", "Reference end-effector angular acceleration")
        if k:
            self.output("x_c_ref", [start[0]] * k, "m", "Reference position of carriage k (statics)")
        self.output("alpha_ref", [0.0] * n, "rad", "Joint reference alpha_i* (inverse kinematics, eq. 8, with "
                    "the stretch of elastic cables compensated)")
        self.output("alpha_dot_ref", [0.0] * n, "rad/s", "Rate of the joint reference")
        self.output("alpha_ddot_ref", [0.0] * n, "rad/s2", "Acceleration of the joint reference (for the "
                    "controller's motor-model feed-forward)")
        self.output("T_ref", [robot["cables"]["tension_min"]] * n, "N", "Static cable tension at the reference pose")
        self._reference = kernels.reference or trajectory_generation.reference
        self._accelerations = kernels.accelerations or trajectory_generation.accelerations
        self.log(implementation())

    def initialize(self):
        if not 2 <= self.waypoint_count <= MAX_WAYPOINTS:
            raise ParameterError(f"waypoint_count = {self.waypoint_count}: between 2 and {MAX_WAYPOINTS} waypoints")
        self.require_below("T_min", "T_max")
        n = self.waypoint_count
        model = robot_model(self, list(zip(self.x_min, self.x_max)) if self.routing else [],
                            (self.T_min, self.T_max))
        waypoints = list(zip(self.waypoint_x[:n], self.waypoint_y[:n], self.waypoint_delta[:n]))
        self.plan = plan_trajectory(waypoints, self.duration[:n - 1], model, self.T_offset,
                                    elastic=self.cable_model == "elastic", samples=self.samples,
                                    start_time=self.start_time)

    def evaluate(self):
        pose, rates, carriages, tensions, alpha, alpha_rates = self._reference(self.plan, self.time)
        self.x_ref, self.y_ref, self.delta_ref = pose
        self.vx_ref, self.vy_ref, self.omega_ref = rates
        if carriages:
            self.x_c_ref[:] = carriages
        self.T_ref[:] = tensions
        self.alpha_ref[:] = alpha
        self.alpha_dot_ref[:] = alpha_rates
        (self.ax_ref, self.ay_ref, self.omega_dot_ref), self.alpha_ddot_ref[:] = self._accelerations(self.plan, self.time)
