"""CarriageDynamics: paper B's two passive carriages, ``m_c x'' + b_c x' = F`` along their guides
(eq. 14), driven by the horizontal cable forces the plant computes.

The force is a first-order hold, ``F + (dF/dt) s`` over a step, and the step is solved exactly
(:func:`cdpr.carriage_split.carriage_step`). The accelerations ``a_lc, a_uc`` are the hold's prediction
for the end of the step: a function of the state alone, so no output depends directly on an input.
With ``first_order_hold = false`` the force is held constant and the accelerations read 0: the plain
zero-order coupling, to measure what the hold buys.
A carriage that ends a step beyond its guide limit stops the run: the step fails with a message
naming the carriage, its position, the limit and the time (an end stop is a hard contact the model
does not describe; a flag would let the run continue with a meaningless state).
"""
from cdpr.carriage_split import carriage_coefficients, carriage_step
from fmus.base import Component
from fmus.carriage_robot import CARRIAGE, CARRIAGES, declare
from fmus.errors import ParameterError, StateError

# the published variable of each value of the carriages' states (x, v, a), lower then upper
STATE = tuple(f"{quantity}_{name[0]}c" for name in CARRIAGES for quantity in ("x", "v", "a"))


class CarriageDynamics(Component):
    description = "Paper B passive carriages: m_c x'' + b_c x' = F on horizontal guides with end limits"
    state_attributes = ("state",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        robot = self.robot()
        x0 = robot["end_effector"]["initial_pose"][0]
        declare(self, CARRIAGE, robot)
        self.parameter("x_lc0", x0, "m", "Initial lower carriage position (at rest)")
        self.parameter("x_uc0", x0, "m", "Initial upper carriage position (at rest)")
        self.boolean_parameter("first_order_hold", True, "Force F + (dF/dt) s over a step and the predicted "
                               "accelerations as outputs; false: F held, accelerations 0")
        for name in CARRIAGES:
            c = name[0]
            self.input(f"F_{c}c", 0.0, "N", f"Horizontal cable force on the {name} carriage")
            self.input(f"dF_{c}c", 0.0, "N/s", f"Rate of the force on the {name} carriage (first-order hold)")
        for name in CARRIAGES:
            c = name[0]
            self.output(f"x_{c}c", x0, "m", f"Position of the {name} carriage")
            self.output(f"v_{c}c", 0.0, "m/s", f"Velocity of the {name} carriage")
            self.output(f"a_{c}c", 0.0, "m/s2", f"Acceleration of the {name} carriage, predicted by the "
                        f"force's first-order hold")
        self.output("t_c", 0.0, "s", "Time the carriage outputs hold at")

    def initialize(self):
        for k, name in enumerate(CARRIAGES):
            if not self.x_min[k] < self.x_max[k]:
                raise ParameterError(f"guide limits of the {name} carriage: x_min[{k + 1}] = {self.x_min[k]:g} m "
                                     f"must be below x_max[{k + 1}] = {self.x_max[k]:g} m")
        self.state = [(self.x_lc0, 0.0, 0.0), (self.x_uc0, 0.0, 0.0)]
        self._coefficients = {}                 # (step, carriage) -> carriage_coefficients
        self._check_limits()

    def evaluate(self):
        (self.x_lc, self.v_lc, self.a_lc), (self.x_uc, self.v_uc, self.a_uc) = self.state
        self.t_c = self.time

    def step(self, t, h):
        hold = self.first_order_hold
        forces = ((self.F_lc, self.dF_lc if hold else 0.0), (self.F_uc, self.dF_uc if hold else 0.0))
        state = []
        for k, ((x, v, _), (force, rate)) in enumerate(zip(self.state, forces)):
            key = (h, k)
            if key not in self._coefficients:
                self._coefficients[key] = carriage_coefficients(h, self.m_c[k], self.b_c[k])
            x, v, a = carriage_step(x, v, force, rate, self._coefficients[key])
            state.append((x, v, a if hold else 0.0))
        self.finite_state(state[0] + state[1], STATE)
        self.state = state
        self._check_limits(t + h)

    def _check_limits(self, t=None):
        for k, (name, (x, _, _)) in enumerate(zip(CARRIAGES, self.state)):
            for limit, bound, beyond in (("x_min", self.x_min[k], x < self.x_min[k]),
                                         ("x_max", self.x_max[k], x > self.x_max[k])):
                if beyond:
                    when = "at the start" if t is None else f"at t = {t:.6g} s"
                    raise StateError(f"the {name} carriage at x = {x:.6g} m is past its guide limit "
                                     f"{limit}[{k + 1}] = {bound:g} m {when}")
