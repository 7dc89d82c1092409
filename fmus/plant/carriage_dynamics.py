"""CarriageDynamics: the ``k`` passive carriages of a rigid_body robot (paper B's two, or any other
number, fixed when the FMU is built), ``m_c x'' + b_c x' = F`` along their guides (eq. 14), driven by
the horizontal cable forces the plant computes.

The force is a first-order hold, ``F + (dF/dt) s`` over a step, and the step is solved exactly
(:func:`cdpr.rigid_body.split.carriage_step`). The accelerations ``a_c`` are the hold's prediction for the
end of the step: a function of the state alone, so no output depends directly on an input.
With ``first_order_hold = false`` the force is held constant and the accelerations read 0: the plain
zero-order coupling, to measure what the hold buys.
A carriage that ends a step beyond its guide limit stops the run: the step fails with a message
naming the carriage, its position, the limit and the time (an end stop is a hard contact the model
does not describe; a flag would let the run continue with a meaningless state).
"""
from typing import Any

from cdpr.rigid_body.split import carriage_coefficients, carriage_step
from cdpr.robot import RigidBodyRobot
from fmus.errors import ParameterError, StateError
from fmus.rigid_body_robot import CARRIAGE, carriage_count, declare
from fmus.robot_component import RobotComponent


class CarriageDynamics(RobotComponent):
    description = "Passive carriages: m_c x'' + b_c x' = F on horizontal guides with end limits, k of them"
    state_attributes = ("state",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = self.robot()
        k = carriage_count(robot)
        if not k or not isinstance(robot, RigidBodyRobot):     # a point mass has no carriages
            raise ParameterError(f"robot {robot.name} has no carriages (fixed anchors): no CarriageDynamics")
        x0 = robot.initial_position[0]
        self.names = tuple(c.name for c in robot.carriages)
        declare(self, CARRIAGE, robot)
        self.parameter("x_c0", [x0] * k, "m", "Initial position of carriage k (at rest)")
        self.boolean_parameter("first_order_hold", True, "Force F + (dF/dt) s over a step and the predicted "
                               "accelerations as outputs; false: F held, accelerations 0")
        self.input("F_c", [0.0] * k, "N", "Horizontal cable force on carriage k")
        self.input("dF_c", [0.0] * k, "N/s", "Rate of the force on carriage k (first-order hold)")
        self.output("x_c", [x0] * k, "m", "Position of carriage k")
        self.output("v_c", [0.0] * k, "m/s", "Velocity of carriage k")
        self.output("a_c", [0.0] * k, "m/s2", "Acceleration of carriage k, predicted by the force's first-order hold")
        self.output("t_c", 0.0, "s", "Time the carriage outputs hold at")
        # the published variable of each value of the state: positions, velocities, accelerations
        self._state_names = tuple(f"{quantity}_c[{i}]" for quantity in ("x", "v", "a") for i in range(1, k + 1))

    def initialize(self) -> None:
        for k, name in enumerate(self.names):
            if not self.x_min[k] < self.x_max[k]:
                raise ParameterError(f"guide limits of the {name} carriage: x_min[{k + 1}] = {self.x_min[k]:g} m "
                                     f"must be below x_max[{k + 1}] = {self.x_max[k]:g} m")
        zeros = [0.0] * len(self.x_c0)
        self.state = (list(self.x_c0), zeros, zeros)   # positions, velocities, accelerations
        self._coefficients: dict[float, list[tuple[float, ...]]] = {}   # step -> carriage_coefficients per carriage
        self._check_limits()

    def evaluate(self) -> None:
        self.x_c[:], self.v_c[:], self.a_c[:] = self.state
        self.t_c = self.time

    def step(self, t: float, h: float) -> None:
        hold = self.first_order_hold
        coefficients = self._coefficients.get(h)
        if coefficients is None:
            coefficients = self._coefficients[h] = [carriage_coefficients(h, m, b) for m, b in zip(self.m_c, self.b_c)]
        positions, velocities, accelerations = [], [], []
        for x, v, force, rate, c in zip(self.state[0], self.state[1], self.F_c, self.dF_c, coefficients):
            x, v, a = carriage_step(x, v, force, rate if hold else 0.0, c)
            positions.append(x)
            velocities.append(v)
            accelerations.append(a if hold else 0.0)
        self.finite_state(positions + velocities + accelerations, self._state_names)
        self.state = positions, velocities, accelerations
        self._check_limits(t + h)

    def _check_limits(self, t: float | None = None) -> None:
        for k, (name, x) in enumerate(zip(self.names, self.state[0])):
            for limit, bound, beyond in (("x_min", self.x_min[k], x < self.x_min[k]),
                                         ("x_max", self.x_max[k], x > self.x_max[k])):
                if beyond:
                    when = "at the start" if t is None else f"at t = {t:.6g} s"
                    raise StateError(f"the {name} carriage at x = {x:.6g} m is past its guide limit "
                                     f"{limit}[{k + 1}] = {bound:g} m {when}")
