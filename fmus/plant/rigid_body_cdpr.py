"""RigidBodyCDPR: paper B's end-effector and winches, on four cables over the pulleys of passive
carriages (whose motion comes in from the CarriageDynamics component) or from fixed anchors (the
conventional scheme).

Elastic cables (the default, and the only model that splits from the carriages, see
:mod:`cdpr.carriage_split`): state ``(pose, rates, alpha, alpha')``, RK4 over each communication step
with the torques held and the carriages moving along ``x_c + v_c s + a_c s^2 / 2``. Rigid cables
(conventional scheme): state ``(pose, rates)``, :func:`cdpr.carriage.rigid_derivative`. Motor angles
``alpha_i = -l_i / r_w`` for a free (unstretched) cable length ``l_i``: the encoder zero of
:mod:`cdpr.trajectory_generation`. The plant starts at rest at ``(x0, y0, delta0)`` with the carriages at
``x_lc0, x_uc0`` and the elastic cables stretched to carry ``T0``. With ``start_at_rest`` the start is
derived at initialization instead: the static equilibrium of ``(x0, y0, delta0)`` with ``T_1 = T_offset``
(the trajectory generator's statics) gives the tensions and the carriages' positions, so that ``T_offset``
alone sets the start; ``T0`` is then not read, and ``x_lc0, x_uc0`` (where the carriages component starts
them) are checked against that equilibrium: a difference is logged as a warning naming both.
"""
import math

from pythonfmu.enums import Fmi2Status

from cdpr import carriage_split
from cdpr.carriage import (
    carriage_model,
    joint_angles,
    length_jacobian,
    pretensioned_joint_angles,
    rigid_derivative,
    rigid_tensions,
)
from cdpr.carriage_split import split_plant
from cdpr.integrators import rk4_step
from cdpr.native import carriage as kernels
from cdpr.native import implementation
from cdpr.statics import static_equilibrium
from fmus.base import Component
from fmus.carriage_robot import CARRIAGES, DYNAMICS, declare, declare_robot, robot_model
from fmus.errors import ParameterError

CARRIAGE_INPUTS = ("x_lc", "x_uc", "v_lc", "v_uc", "a_lc", "a_uc", "t_c")
START_TENSION_MAX = 1e4     # N: the start needs only T >= 0; this bound scales the statics' residual check
START_TOLERANCE = 1e-9      # m: carriage start positions farther from the start equilibrium are reported
# the published variable of each value of the state, rigid cables and elastic ones
RIGID_STATE = ("x", "y", "delta", "vx", "vy", "omega")
ELASTIC_STATE = RIGID_STATE + tuple(f"alpha[{i}]" for i in range(1, 5)) + tuple(f"alpha_dot[{i}]" for i in range(1, 5))


class RigidBodyCDPR(Component):
    description = ("Paper B planar CDPR: end-effector and winches on four cables over passive carriages "
                   "(carriage motion as inputs) or from fixed anchors; elastic or rigid cables; RK4")
    state_attributes = ("state",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        robot = self.robot()
        declare_robot(self, robot)
        declare(self, DYNAMICS, robot)
        # start values: the static equilibrium at the robot file's initial pose, T_1 = T_o*
        pose = robot["end_effector"]["initial_pose"]
        start = static_equilibrium(pose, carriage_model(robot), robot["controller"]["tension_offset"])
        self.parameter("x0", pose[0], "m", "Initial end-effector position, x")
        self.parameter("y0", pose[1], "m", "Initial end-effector position, y")
        self.parameter("delta0", pose[2], "rad", "Initial end-effector orientation")
        self.parameter("x_lc0", start.q[3], "m", "Initial lower carriage position (passive carriages)")
        self.parameter("x_uc0", start.q[4], "m", "Initial upper carriage position (passive carriages)")
        self.parameter("T0", list(start.tensions), "N", "Initial cable tension (elastic cables start "
                       "stretched to carry it; not read with start_at_rest)", minimum=0.0)
        self.parameter("T_offset", robot["controller"]["tension_offset"], "N", "T_o*: T_1 of the start "
                       "equilibrium (start_at_rest)", minimum=0.0)
        self.boolean_parameter("start_at_rest", False, "Start in the static equilibrium of (x0, y0, delta0) "
                               "with T_1 = T_offset, derived at initialization (T0 not read)")
        self.input("tau", [self.r_w * t for t in start.tensions], "N.m", "Motor torque, positive winding the "
                   "cable in (start: the static torques r_w T0)")
        for carriage, x in zip(CARRIAGES, start.q[3:]):
            c = carriage[0]
            self.input(f"x_{c}c", x, "m", f"Position of the {carriage} carriage (passive carriages)")
            self.input(f"v_{c}c", 0.0, "m/s", f"Velocity of the {carriage} carriage")
            self.input(f"a_{c}c", 0.0, "m/s2", f"Acceleration of the {carriage} carriage, predicted for "
                       f"the step's start")
        self.input("t_c", 0.0, "s", "Time the carriage inputs hold at: the plant moves the carriages on from "
                   "there to its own time (passive carriages; connect it)")
        self.output("x", self.x0, "m", "End-effector position, x")
        self.output("y", self.y0, "m", "End-effector position, y")
        self.output("delta", self.delta0, "rad", "End-effector orientation")
        self.output("vx", 0.0, "m/s", "End-effector velocity, x")
        self.output("vy", 0.0, "m/s", "End-effector velocity, y")
        self.output("omega", 0.0, "rad/s", "End-effector angular velocity")
        self.output("alpha", [0.0] * 4, "rad", "Motor angle alpha_i = -l_i / r_w (l_i: free cable length), "
                    "positive winding in")
        self.output("alpha_dot", [0.0] * 4, "rad/s", "Motor angular velocity")
        every_input = ("tau",) + CARRIAGE_INPUTS
        cables = self.cable_outputs
        self.output("T", list(start.tensions), "N", "Cable tension (elastic: 0 when slack; rigid: negative "
                    "when the model needs a push)", depends_on=every_input, on_demand=cables)
        self.output("F_lc", 0.0, "N", "Horizontal cable force on the lower carriage (A_c T)", depends_on=CARRIAGE_INPUTS,
                    on_demand=cables)
        self.output("F_uc", 0.0, "N", "Horizontal cable force on the upper carriage (A_c T)", depends_on=CARRIAGE_INPUTS,
                    on_demand=cables)
        self.output("dF_lc", 0.0, "N/s", "Rate of F_lc along the present motion (first-order hold)",
                    depends_on=every_input, on_demand=cables)
        self.output("dF_uc", 0.0, "N/s", "Rate of F_uc along the present motion (first-order hold)",
                    depends_on=every_input, on_demand=cables)
        self.flag("slack", [False] * 4, "True when the cable carries no tension (elastic) or would have to push "
                  "(rigid)", depends_on=every_input, on_demand=cables)
        self._cable_state = kernels.cable_state or carriage_split.cable_state
        self._force_rates = kernels.force_rates or carriage_split.force_rates
        self._plant_step = kernels.plant_step or carriage_split.plant_step
        self.log(implementation())

    # -- initialization ------------------------------------------------------------------------
    def initialize(self):
        self._detail = None                            # the cable state's detail, for the step (elastic cables)
        self.elastic = self.cable_model == "elastic"
        self.passive = self.scheme == "passive_carriages"
        if self.passive and not self.elastic:
            raise ParameterError("cable_model = 'rigid' cannot be split from the carriages: the carriage "
                                 "acceleration enters rigid-cable tensions (an algebraic loop through the "
                                 "carriage mass); use cable_model = 'elastic' with scheme = 'passive_carriages'")
        carriages = (self.x_lc0, self.x_uc0) if self.passive else ()
        self.model = robot_model(self, [(x, x) for x in carriages], (0.0, math.inf),
                                 {name: getattr(self, name) for name, *_ in DYNAMICS})
        q0, tensions = (self.x0, self.y0, self.delta0, *carriages), self.T0
        if self.start_at_rest:
            q0, tensions = self.start_equilibrium()
        zeros = [0.0] * 4
        if self.elastic:
            self.plant = split_plant(self.model, zeros)
            alpha = pretensioned_joint_angles(q0, tensions, zeros, self.model)
            self.state = (*q0[:3], 0.0, 0.0, 0.0, *alpha, *zeros)
        else:
            joint_angles(q0, zeros, self.model)        # in the geometric domain
            self.state = (*q0, 0.0, 0.0, 0.0)

    def start_equilibrium(self):
        """``(q0, tensions)`` at rest in ``(x0, y0, delta0)`` with ``T_1 = T_offset``; a carriage start
        ``x_lc0, x_uc0`` elsewhere is logged as a warning naming both positions."""
        pose = (self.x0, self.y0, self.delta0)
        unbounded = ((-math.inf, math.inf),) * len(self.model.travel)
        statics = self.model._replace(tension_max=START_TENSION_MAX, travel=unbounded)
        equilibrium = static_equilibrium(pose, statics, self.T_offset)
        for carriage, name, given, found in zip(CARRIAGES, ("x_lc0", "x_uc0"), (self.x_lc0, self.x_uc0),
                                                equilibrium.q[3:]):
            if abs(given - found) > START_TOLERANCE:
                self.log(f"{self.instance_name}: the {carriage} carriage starts at {name} = {given:.9g} m, but "
                         f"the start equilibrium with T_1 = T_offset = {self.T_offset:g} N has it at "
                         f"{found:.9g} m: the carriages start off balance", Fmi2Status.warning)
        return equilibrium.q, equilibrium.tensions

    # -- outputs -------------------------------------------------------------------------------
    def evaluate(self):
        s = self.state
        self.x, self.y, self.delta, self.vx, self.vy, self.omega = s[:6]
        if self.elastic:
            self.alpha[:], self.alpha_dot[:] = s[6:10], s[10:14]
        else:
            rows = length_jacobian(s[:3], self.model)
            r = self.model.drum_radius
            self.alpha[:] = joint_angles(s[:3], [0.0] * 4, self.model)
            self.alpha_dot[:] = [-sum(a * v for a, v in zip(row, s[3:6])) / r for row in rows]

    def cable_outputs(self):
        """The outputs that depend on the inputs (on demand): tensions, slack flags and, with passive
        carriages, the cable forces on the carriages and their rates; for elastic cables also the
        cable state's detail the step starts from."""
        s = self.state
        if self.elastic:
            carriages = self.carriage_motion()
            tensions, forces, self._detail = self._cable_state(s, carriages, self.plant, self.lag())
            self.T[:] = tensions
            self.slack[:] = [t == 0.0 for t in tensions]
            if self.passive:
                self.F_lc, self.F_uc = forces
                self.dF_lc, self.dF_uc = self._force_rates(self._detail, s, self.tau, carriages, self.plant)
        else:
            self.T[:] = rigid_tensions(s, self.tau, self.model)
            self.slack[:] = [t < 0.0 for t in self.T]

    def lag(self):
        """How long before the plant's time the carriage inputs held (s): 0 when the master sets them
        first (ordered scheme), one step in the parallel (Jacobi) scheme."""
        return self.time - self.t_c if self.passive else 0.0

    def carriage_motion(self):
        """``x_c..., v_c..., a_c...`` of the carriages (empty for fixed anchors)."""
        if not self.passive:
            return ()
        return (self.x_lc, self.x_uc, self.v_lc, self.v_uc, self.a_lc, self.a_uc)

    # -- stepping ------------------------------------------------------------------------------
    def step(self, t, h):
        tau = list(self.tau)
        if self.elastic:
            self.refresh_outputs()                     # the cable state for the inputs stepped with
            state = self._plant_step(self.state, tau, self.carriage_motion(), h, self.plant, self._detail,
                                     self.lag())
        else:
            state = rk4_step(rigid_derivative, self.state, h, tau, self.model)
        self.state = self.finite_state(state, ELASTIC_STATE if self.elastic else RIGID_STATE)
