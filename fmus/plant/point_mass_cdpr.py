"""PointMassCDPR: paper A's robot, a point mass pulled by four cables from fixed anchors through winches.

State ``(x, y, vx, vy)`` integrated by RK4 (ode4) over each communication step, torques held; the
tensions follow from the rigid-cable model and depend directly on the torque inputs.
"""
from cdpr import native
from cdpr.native import point_mass as kernels
from cdpr.point_mass import cable_tensions, step_state, structure_matrix
from fmus.base import Component
from fmus.point_mass_robot import STATE, declare_point_mass_parameters, point_mass_model_of


class PointMassCDPR(Component):
    description = "Paper A planar CDPR: point mass, four cables from fixed anchors, winch dynamics, RK4"
    state_attributes = ("state",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        robot = declare_point_mass_parameters(self)
        n = len(robot["anchors"])
        self.parameter("x0", robot["initial_position"][0], "m", "Initial position, x")
        self.parameter("y0", robot["initial_position"][1], "m", "Initial position, y")
        self.parameter("vx0", 0.0, "m/s", "Initial velocity, x")
        self.parameter("vy0", 0.0, "m/s", "Initial velocity, y")
        self.input("tau", [0.0] * n, "N.m", "Motor torque, positive winding the cable in")
        self.output("x", self.x0, "m", "End-effector position, x")
        self.output("y", self.y0, "m", "End-effector position, y")
        self.output("vx", 0.0, "m/s", "End-effector velocity, x")
        self.output("vy", 0.0, "m/s", "End-effector velocity, y")
        self.output("T", [0.0] * n, "N", "Cable tension (negative: the rigid model needs a push)",
                    depends_on=("tau",), on_demand=self.tensions)
        self.output("L", [0.0] * n, "m", "Cable length", on_demand=self.lengths)
        self.step_state = kernels.step_state or step_state
        self.cable_tensions = kernels.cable_tensions or cable_tensions
        self.log(native.implementation())

    def initialize(self):
        self.model = point_mass_model_of(self)
        self.state = (self.x0, self.y0, self.vx0, self.vy0)
        structure_matrix(self.x0, self.y0, self.model.anchors_x, self.model.anchors_y)  # in the domain

    def evaluate(self):
        self.x, self.y, self.vx, self.vy = self.state

    def tensions(self):
        self.T[:] = self.cable_tensions(*self.state, self.tau, self.model)

    def lengths(self):
        self.L[:] = structure_matrix(self.x, self.y, self.model.anchors_x, self.model.anchors_y)[2]

    def step(self, t, h):
        self.state = self.finite_state(self.step_state(self.state, self.tau, h, self.model), STATE)
