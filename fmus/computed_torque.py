"""The computed-torque law NCGPC and CTC share (paper A eq. 26-36), on the robot an FMU is built for:
:class:`ComputedTorqueController` declares the ports and the nominal model that robot implies and
evaluates the law of its model; NCGPC and CTC differ only in their gains (``gains()``), so that they
swap in an SSD.

Both ask for the acceleration ``a = X_r'' + K_D e' + K_P e`` (``e = X_r - X``, diagonal gains per axis)
of their own nominal model of the robot:

- point mass (2-DOF, ``X = (x, y)``): ``F_V = M_eq(X) a + N(X, X')``
  (:func:`cdpr.point_mass.control.distributed_torques`), distributed over the motor torques within
  ``[tau_min, tau_max]``;
- rigid body (3-DOF, ``X = (x, y, delta)``): the wrench ``W = M_e a - W_g`` distributed over the
  cable tensions ``T_set`` within ``[T_min, T_max]`` by the solver ``tension_solver``, and the motor
  torques that deliver them as the winches turn along the commanded motion
  (:func:`cdpr.rigid_body.control.rigid_body_torques`).

On a robot with carriages the rigid-body law takes the carriages as measured and at rest (their
velocity and acceleration are not inputs): the torques then omit the winch terms of the carriage
motion, which the feedback has to reject (up to 1.0 N per cable along paper B's Cases I-VI, mostly
the winch damping). The tensions are Pott's improved closed form by default, about the middle of
``[T_min, T_max]``: a margin for that and for elastic cables, which the law models as rigid.
"""
import math
from collections.abc import Sequence
from operator import attrgetter
from typing import Any

from cdpr.native import implementation
from cdpr.point_mass import distributed_torques
from cdpr.point_mass.model import PointMassModel
from cdpr.rigid_body.control import rigid_body_torques
from cdpr.rigid_body.model import RigidBodyModel
from cdpr.robot import PointMassRobot
from fmus.errors import InputError
from fmus.point_mass_robot import STATE as POINT_MASS_STATE
from fmus.point_mass_robot import declare_point_mass_parameters, point_mass_model_of
from fmus.rigid_body_robot import LIMITS, NOMINAL, declare, robot_model
from fmus.robot_component import RobotComponent

POINT_MASS_REFERENCE = ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
RIGID_BODY_STATE = ("x", "y", "delta", "vx", "vy", "omega")
RIGID_BODY_REFERENCE = ("x_ref", "y_ref", "delta_ref", "vx_ref", "vy_ref", "omega_ref", "ax_ref", "ay_ref",
                        "omega_dot_ref")
# what each input is, by name: (unit, description)
PORTS = {
    "x": ("m", "Measured end-effector position, x"), "y": ("m", "Measured end-effector position, y"),
    "delta": ("rad", "Measured end-effector orientation"),
    "vx": ("m/s", "Measured end-effector velocity, x"), "vy": ("m/s", "Measured end-effector velocity, y"),
    "omega": ("rad/s", "Measured end-effector angular velocity"),
    "x_ref": ("m", "Reference position, x"), "y_ref": ("m", "Reference position, y"),
    "delta_ref": ("rad", "Reference orientation"),
    "vx_ref": ("m/s", "Reference velocity, x"), "vy_ref": ("m/s", "Reference velocity, y"),
    "omega_ref": ("rad/s", "Reference angular velocity"),
    "ax_ref": ("m/s2", "Reference acceleration, x"), "ay_ref": ("m/s2", "Reference acceleration, y"),
    "omega_dot_ref": ("rad/s2", "Reference angular acceleration"),
}
# the tension solvers offered (cdpr.tension_distribution.solvers.METHODS but "lp", whose tensions are any vertex of the
# feasible set: they jump between vertices from one step to the next, and the torques with them)
TENSION_SOLVERS = ("closed_form", "improved_closed_form", "qp")
# about the middle of [T_min, T_max]: a margin for what the law does not model (carriage motion, elastic
# cables), where qp's minimum-norm tensions sit on T_min and the plant's cross it (9.7 N of 10 N, Case I)
TENSION_SOLVER = "improved_closed_form"
Gains = tuple[tuple[float, ...], tuple[float, ...]]   # (kp, kd): one per axis each


class ComputedTorqueController(RobotComponent):
    """Not an FMU itself: NCGPC and CTC subclass it and implement ``gains()``."""
    state_attributes = ("active_set",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = self.robot()
        self.point_mass = isinstance(robot, PointMassRobot)
        n = robot.cable_count
        state: tuple[str, ...]
        reference: tuple[str, ...]
        start: Sequence[float]
        if isinstance(robot, PointMassRobot):
            k = 0
            declare_point_mass_parameters(self, "nominal")
            self.parameter("tau_min", robot.winches.torque_min, "N.m", "Lowest motor torque")
            self.parameter("tau_max", robot.winches.torque_max, "N.m", "Highest motor torque")
            state, reference, start = POINT_MASS_STATE, POINT_MASS_REFERENCE, robot.initial_position
        else:
            k = len(robot.carriages)
            declare(self, NOMINAL, robot)
            declare(self, LIMITS, robot)
            self.routing = robot.cables.carriage   # structure, fixed when built
            self.choice_parameter("tension_solver", TENSION_SOLVER, TENSION_SOLVERS, "Distribution of the wrench "
                                  "over the cable tensions (cdpr.tension_distribution.solvers): closed_form (Pott: "
                                  "about the middle of [T_min, T_max]), improved_closed_form (Pott's improved: the "
                                  "same, holding a cable on its bound where the middle cannot; the default, a margin "
                                  "from the bounds for what the law does not model), qp (bounded minimum 2-norm: "
                                  "cables on T_min); lp is not offered: its tensions jump between vertices of the "
                                  "feasible set, and the torques with them")
            state, reference, start = RIGID_BODY_STATE, RIGID_BODY_REFERENCE, robot.end_effector.initial_pose
        self.axes = len(start)
        for name in state + reference:
            axis = (state if name in state else reference).index(name)
            unit, description = PORTS[name]
            self.input(name, start[axis] if axis < self.axes else 0.0, unit, description)
        if k:
            self.input("x_c", [min(max(start[0], c.travel[0]), c.travel[1]) for c in robot.carriages],
                       "m", "Measured position of carriage k (taken at rest: its motion is neglected)")
        feedthrough = state + reference + (("x_c",) if k else ())
        self.output("tau", [0.0] * n, "N.m", "Motor torque command", depends_on=feedthrough)
        if self.point_mass:
            self.output("Fv", [0.0, 0.0], "N.m", "Virtual force F_V = S tau demanded by the law",
                        depends_on=feedthrough)
            self.flag("saturated", False, "True when no torques within the bounds produce F_V (best effort: "
                      "the nearest producible force)", depends_on=feedthrough)
        else:
            self.output("Fv", [0.0, 0.0, 0.0], ("N", "N", "N.m"), "Wrench W = M_e a - W_g the law asks of the "
                        "cables: force x, y, moment", depends_on=feedthrough)
            self.output("T_set", [0.0] * n, "N", "Cable tension the law sets, within [T_min, T_max]: "
                        "A_e T_set = W unless saturated", depends_on=feedthrough)
            self.flag("saturated", False, "True when the tension solver finds no tensions within the bounds "
                      "that produce W (best effort: the solver's nearest, flagged)", depends_on=feedthrough)
        self.saturated: bool                   # the flag declared above: evaluate() sets it
        self._state, self._reference = attrgetter(*state), attrgetter(*reference)   # a tuple in one call
        self._names = state + reference + tuple(f"x_c[{i + 1}]" for i in range(k))
        self.carried = k > 0
        self.distributed_torques = distributed_torques
        self.log(implementation())

    def gains(self) -> Gains:
        """``(kp, kd)``: proportional (1/s²) and derivative (1/s) gains, one per axis (``self.axes``)."""
        raise NotImplementedError

    def initialize(self) -> None:
        self.kp, self.kd = self.gains()
        if self.point_mass:
            self.require_below("tau_min", "tau_max")
            self.model: PointMassModel | RigidBodyModel = point_mass_model_of(self)
            n = len(self.tau)
            self.lower, self.upper = [self.tau_min] * n, [self.tau_max] * n
        else:
            self.require_below("T_min", "T_max")
            travel = list(zip(self.x_min, self.x_max)) if self.carried else []
            self.model = robot_model(self, travel, (self.T_min, self.T_max),
                                     {"I_e": self.I_e, "J": self.J, "b_m": self.b_m})
        self.active_set: tuple[int, ...] | None = None

    def evaluate(self) -> None:
        state, reference = self._state(self), self._reference(self)
        carriages = tuple(self.x_c) if self.carried else ()
        measured = state + reference + carriages
        if not math.isfinite(sum(measured)):     # a NaN or an infinity anywhere makes the sum one
            for name, value in zip(self._names, measured):
                if not math.isfinite(value):
                    raise InputError(f"input {name} = {value} is not finite")
        force: Sequence[float]
        if isinstance(self.model, PointMassModel):     # initialize() made it so on a point mass
            force, tau, self.saturated, self.active_set = self.distributed_torques(
                state, reference, self.kp, self.kd, self.model, self.lower, self.upper, self.active_set)
        else:
            force, tensions, tau, self.saturated = rigid_body_torques(
                state, carriages, reference, self.kp, self.kd, self.model, self.tension_solver)
            self.T_set[:] = tensions
        if not math.isfinite(sum(force)):
            raise InputError(f"virtual force F_V = {tuple(force)} is not finite")
        self.tau[:] = tau
        self.Fv[:] = force
