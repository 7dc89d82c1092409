"""PointMassCDPR: a point mass pulled by n cables from fixed anchors through winches (paper A's robot,
and any ``robot.model = "point_mass"`` robot file), in the plane of gravity ``(g_x, g_y)``.

The number of cables n (3 to 8) is the robot file's, fixed when the FMU is built (FMI variables are);
the anchors ``A_x[i], A_y[i]``, mass, winches and gravity are parameters, their start values the
robot file's. State ``(x, y, vx, vy)`` integrated by RK4 (ode4) over each communication step, torques
held; the tensions follow from the rigid-cable model and depend directly on the torque inputs. The
motor encoders of rigid cables read ``alpha_i = -L_i / r`` and ``alpha_i' = u_i . X' / r``
(:func:`cdpr.point_mass.model.cable_kinematics`). The cable outputs come from one call
(:func:`cdpr.point_mass.model.cable_outputs`) when a host first reads one of them.
"""
from typing import Any

from cdpr.native import implementation
from cdpr.point_mass import cable_outputs, step_state
from cdpr.point_mass.geometry import structure_matrix
from fmus.point_mass_robot import STATE, declare_point_mass_parameters, point_mass_model_of
from fmus.robot_component import RobotComponent


class PointMassCDPR(RobotComponent):
    description = "Planar point mass on n cables from fixed anchors (n fixed at build), winch dynamics, gravity, RK4"
    state_attributes = ("state",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = declare_point_mass_parameters(self)
        n = robot.cable_count
        self.parameter("x0", robot.initial_position[0], "m", "Initial position, x")
        self.parameter("y0", robot.initial_position[1], "m", "Initial position, y")
        self.parameter("vx0", 0.0, "m/s", "Initial velocity, x")
        self.parameter("vy0", 0.0, "m/s", "Initial velocity, y")
        self.input("tau", [0.0] * n, "N.m", "Motor torque, positive winding the cable in")
        self.output("x", self.x0, "m", "End-effector position, x")
        self.output("y", self.y0, "m", "End-effector position, y")
        self.output("vx", 0.0, "m/s", "End-effector velocity, x")
        self.output("vy", 0.0, "m/s", "End-effector velocity, y")
        self.output("T", [0.0] * n, "N", "Cable tension (negative: the rigid model needs a push)",
                    depends_on=("tau",), on_demand=self.cables)
        self.output("L", [0.0] * n, "m", "Cable length", on_demand=self.cables)
        self.output("alpha", [0.0] * n, "rad", "Motor angle alpha_i = -L_i / r (rigid cable, positive winding in)",
                    on_demand=self.cables)
        self.output("alpha_dot", [0.0] * n, "rad/s", "Motor angular velocity", on_demand=self.cables)
        self.step_state = step_state
        self.cable_outputs = cable_outputs
        self.set_cable_outputs = self.outputs_writer("T", "L", "alpha", "alpha_dot")
        self.log(implementation())

    def initialize(self) -> None:
        self.model = point_mass_model_of(self)
        self.state: tuple[float, ...] = (self.x0, self.y0, self.vx0, self.vy0)
        structure_matrix(self.x0, self.y0, self.model.anchors_x, self.model.anchors_y)  # in the domain

    def evaluate(self) -> None:
        self.x, self.y, self.vx, self.vy = self.state

    def cables(self) -> None:
        x, y, vx, vy = self.state
        self.set_cable_outputs(self.cable_outputs(x, y, vx, vy, self.tau, self.model))

    def step(self, t: float, h: float) -> None:
        self.state = self.finite_state(self.step_state(self.state, self.tau, h, self.model), STATE)
