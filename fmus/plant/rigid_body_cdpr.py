"""RigidBodyCDPR: a planar rigid end-effector (3-DOF) and its winches on ``n`` cables (4 to 8), over
the pulleys of ``k`` passive carriages (whose motion comes in from the CarriageDynamics component) or
from fixed anchors (``k = 0``): paper B's robot and any other rigid_body robot file. ``n``, ``k`` and
which carriage each cable runs over are fixed when the FMU is built (FMI variables are).

Elastic cables (the default where the robot gives ``cables.axial_stiffness``, and the only model that
splits from the carriages, see :mod:`cdpr.rigid_body.split`): state ``(pose, rates, alpha, alpha')``, RK4
over each communication step with the torques held and the carriages moving along
``x_c + v_c s + a_c s^2 / 2``. Rigid cables (fixed anchors only): state ``(pose, rates)``,
:func:`cdpr.rigid_body.model.rigid_derivative`. Motor angles ``alpha_i = -l_i / r_w`` for a free (unstretched)
cable length ``l_i``: the encoder zero of :mod:`cdpr.trajectory_generation.plan`; ``L_i`` is the cable's
length. The plant starts at rest at ``(x0, y0, delta0)`` with the carriages at ``x_c0[1..k]`` and the
elastic cables stretched to carry ``T0``; the start values are the static equilibrium of the robot
file's initial pose. With ``start_at_rest`` the start is derived at initialization instead: the static
equilibrium of ``(x0, y0, delta0)`` with ``T_1 = T_offset`` (the trajectory generator's statics) gives
the tensions and the carriages' positions, so that ``T_offset`` alone sets the start; ``T0`` is then
not read, and ``x_c0`` (where the carriages component starts them) is checked against that
equilibrium: a difference is logged as a warning naming both. On more than four cables the statics
take the tensions nearest ``T_offset`` (:func:`cdpr.rigid_body.statics.rest_tensions`), which leave the carriages'
positions free: they are held at ``x_c0`` (by default under the end-effector).
"""
import math
from collections.abc import Sequence
from typing import Any

from pythonfmu.enums import Fmi2Status

from cdpr.integrators import rk4_step
from cdpr.native import implementation
from cdpr.pid_tuning import pid_settings
from cdpr.rigid_body import cable_state, force_rates, plant_step
from cdpr.rigid_body.geometry import cable_lengths, length_jacobian
from cdpr.rigid_body.model import pretensioned_joint_angles, rigid_body_model, rigid_derivative, rigid_tensions
from cdpr.rigid_body.split import SplitPlant, split_plant
from cdpr.rigid_body.statics import static_equilibrium
from fmus.errors import ParameterError
from fmus.rigid_body_robot import DYNAMICS, cable_count, carriage_count, declare, declare_robot, rigid_body, robot_model
from fmus.robot_component import RobotComponent

CARRIAGE_INPUTS = ("x_c", "v_c", "a_c", "t_c")
START_TENSION_MAX = 1e4     # N: the start needs only T >= 0; this bound scales the statics' residual check
START_TOLERANCE = 1e-9      # m: carriage start positions farther from the start equilibrium are reported
RIGID_STATE = ("x", "y", "delta", "vx", "vy", "omega")   # the published variable of each value of the state


class RigidBodyCDPR(RobotComponent):
    description = ("Planar CDPR: rigid end-effector and winches on n cables over passive carriages (carriage "
                   "motion as inputs) or from fixed anchors; elastic or rigid cables; RK4")
    state_attributes = ("state",)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = rigid_body(self.robot())
        n, k = cable_count(robot), carriage_count(robot)
        declare_robot(self, robot)
        declare(self, DYNAMICS, robot)
        # start values: the rest at the robot file's initial pose (T_1 = T_o* on four cables)
        pose, offset = robot.end_effector.initial_pose, pid_settings(robot).tension_offset
        model = rigid_body_model(robot)
        under = [min(max(pose[0], c.travel[0]), c.travel[1]) for c in robot.carriages]
        q0, tensions = static_equilibrium(pose, model, offset, carriages=under)[:2]
        self.parameter("x0", pose[0], "m", "Initial end-effector position, x")
        self.parameter("y0", pose[1], "m", "Initial end-effector position, y")
        self.parameter("delta0", pose[2], "rad", "Initial end-effector orientation")
        if k:
            self.parameter("x_c0", list(q0[3:]), "m", "Initial position of carriage k")
        self.parameter("T0", list(tensions), "N", "Initial cable tension (elastic cables start "
                       "stretched to carry it; not read with start_at_rest)", minimum=0.0)
        self.parameter("T_offset", offset, "N", "T_o*: T_1 of the start "
                       "equilibrium on four cables, the tension the others are held nearest to (start_at_rest)",
                       minimum=0.0)
        self.boolean_parameter("start_at_rest", False, "Start in the static equilibrium of (x0, y0, delta0) "
                               "with T_1 = T_offset, derived at initialization (T0 not read)")
        self.input("tau", [self.r_w * t for t in tensions], "N.m", "Motor torque, positive winding the "
                   "cable in (start: the static torques r_w T0)")
        if k:
            self.input("x_c", list(q0[3:]), "m", "Position of carriage k")
            self.input("v_c", [0.0] * k, "m/s", "Velocity of carriage k")
            self.input("a_c", [0.0] * k, "m/s2", "Acceleration of carriage k, predicted for the step's start")
            self.input("t_c", 0.0, "s", "Time the carriage inputs hold at: the plant moves the carriages on from "
                       "there to its own time (connect it)")
        self.output("x", self.x0, "m", "End-effector position, x")
        self.output("y", self.y0, "m", "End-effector position, y")
        self.output("delta", self.delta0, "rad", "End-effector orientation")
        self.output("vx", 0.0, "m/s", "End-effector velocity, x")
        self.output("vy", 0.0, "m/s", "End-effector velocity, y")
        self.output("omega", 0.0, "rad/s", "End-effector angular velocity")
        self.output("alpha", [0.0] * n, "rad", "Motor angle alpha_i = -l_i / r_w (l_i: free cable length), "
                    "positive winding in")
        self.output("alpha_dot", [0.0] * n, "rad/s", "Motor angular velocity")
        carriage_inputs = CARRIAGE_INPUTS if k else ()
        every_input = ("tau", *carriage_inputs)
        cables = self.cable_outputs
        self.output("T", list(tensions), "N", "Cable tension (elastic: 0 when slack; rigid: negative "
                    "when the model needs a push)", depends_on=every_input, on_demand=cables)
        self.output("L", cable_lengths(q0, model), "m", "Cable length L_i (the geometric path, "
                    "stretch included)", depends_on=carriage_inputs, on_demand=cables)
        if k:
            self.output("F_c", [0.0] * k, "N", "Horizontal cable force on carriage k (A_c T)",
                        depends_on=carriage_inputs, on_demand=cables)
            self.output("dF_c", [0.0] * k, "N/s", "Rate of F_c along the present motion (first-order hold)",
                        depends_on=every_input, on_demand=cables)
        self.flag("slack", [False] * n, "True when the cable carries no tension (elastic) or would have to push "
                  "(rigid)", depends_on=every_input, on_demand=cables)
        self.passive = k > 0
        self.carriage_names = tuple(c.name for c in robot.carriages)
        self._elastic_state = RIGID_STATE + tuple(f"{name}[{i}]" for name in ("alpha", "alpha_dot")
                                                  for i in range(1, n + 1))
        self._cable_state = cable_state
        self._force_rates = force_rates
        self._plant_step = plant_step
        self.log(implementation())

    # -- initialization ------------------------------------------------------------------------
    def initialize(self) -> None:
        # the cable state's detail, for the step (elastic cables): the kernel's array or the plain floats' Detail
        self._detail: Any = None
        self.elastic = self.cable_model == "elastic"
        if self.passive and not self.elastic:
            raise ParameterError("cable_model = 'rigid' cannot be split from the carriages: the carriage "
                                 "acceleration enters rigid-cable tensions (an algebraic loop through the "
                                 "carriage mass); use cable_model = 'elastic' (a robot with carriages needs "
                                 "cables.axial_stiffness)")
        carriages = tuple(self.x_c0) if self.passive else ()
        # the DYNAMICS the robot has (c_a only with elastic cables)
        self.model = robot_model(self, [(x, x) for x in carriages], (0.0, math.inf),
                                 {"I_e": self.I_e, "J": self.J, "b_m": self.b_m, "c_a": getattr(self, "c_a", None)})
        q0, tensions = (self.x0, self.y0, self.delta0, *carriages), self.T0
        if self.start_at_rest:
            q0, tensions = self.start_equilibrium()
        zeros = [0.0] * len(self.alpha)
        if self.elastic:
            self.plant: SplitPlant = split_plant(self.model, zeros)
            alpha = pretensioned_joint_angles(q0, tensions, zeros, self.model)
            self.state = (*q0[:3], 0.0, 0.0, 0.0, *alpha, *zeros)
        else:
            cable_lengths(q0, self.model)              # in the geometric domain
            self.state = (*q0, 0.0, 0.0, 0.0)

    def start_equilibrium(self) -> tuple[tuple[float, ...], Sequence[float]]:
        """``(q0, tensions)`` at rest in ``(x0, y0, delta0)`` with ``T_1 = T_offset`` (on more than four cables,
        the tensions nearest it, the carriages held at ``x_c0``); a carriage start ``x_c0`` elsewhere is
        logged as a warning naming both positions."""
        pose = (self.x0, self.y0, self.delta0)
        unbounded = ((-math.inf, math.inf),) * len(self.model.travel)
        statics = self.model._replace(tension_max=START_TENSION_MAX, travel=unbounded)
        given = list(self.x_c0) if self.passive else []
        equilibrium = static_equilibrium(pose, statics, self.T_offset, carriages=given)
        for k, (name, x, found) in enumerate(zip(self.carriage_names, given, equilibrium.q[3:]), start=1):
            if abs(x - found) > START_TOLERANCE:
                self.log(f"{self.instance_name}: the {name} carriage starts at x_c0[{k}] = {x:.9g} m, but the "
                         f"start equilibrium with T_1 = T_offset = {self.T_offset:g} N has it at {found:.9g} m: "
                         f"the carriages start off balance", Fmi2Status.warning)
        return equilibrium.q, equilibrium.tensions

    # -- outputs -------------------------------------------------------------------------------
    def evaluate(self) -> None:
        s = self.state
        self.x, self.y, self.delta, self.vx, self.vy, self.omega = s[:6]
        if self.elastic:
            n = len(self.alpha)
            self.alpha[:], self.alpha_dot[:] = s[6:6 + n], s[6 + n:6 + 2 * n]
        else:
            rows = length_jacobian(s[:3], self.model)
            r = self.model.drum_radius
            self.alpha[:] = [-length / r for length in cable_lengths(s[:3], self.model)]
            self.alpha_dot[:] = [-sum(a * v for a, v in zip(row, s[3:6])) / r for row in rows]

    def cable_outputs(self) -> None:
        """The outputs that depend on the inputs (on demand): tensions, lengths, slack flags and, with
        carriages, the cable forces on the carriages and their rates; for elastic cables also the
        cable state's detail the step starts from."""
        s = self.state
        if self.elastic:
            carriages = self.carriage_motion()
            tensions, self.L[:], forces, self._detail = self._cable_state(s, carriages, self.plant, self.lag())
            self.T[:] = tensions
            self.slack[:] = [t == 0.0 for t in tensions]
            if self.passive:
                self.F_c[:] = forces
                self.dF_c[:] = self._force_rates(self._detail, s, self.tau, carriages, self.plant)
        else:
            self.T[:] = rigid_tensions(s, self.tau, self.model)
            self.L[:] = cable_lengths(s[:3], self.model)
            self.slack[:] = [t < 0.0 for t in self.T]

    def lag(self) -> float:
        """How long before the plant's time the carriage inputs held (s): 0 when the master sets them
        first (ordered scheme), one step in the parallel (Jacobi) scheme."""
        return self.time - self.t_c if self.passive else 0.0

    def carriage_motion(self) -> tuple[float, ...]:
        """``x_c..., v_c..., a_c...`` of the carriages (empty for fixed anchors)."""
        return (*self.x_c, *self.v_c, *self.a_c) if self.passive else ()

    # -- stepping ------------------------------------------------------------------------------
    def step(self, t: float, h: float) -> None:
        tau = list(self.tau)
        if self.elastic:
            self.refresh_outputs()                     # the cable state for the inputs stepped with
            state = self._plant_step(self.state, tau, self.carriage_motion(), h, self.plant, self._detail,
                                     self.lag())
        else:
            state = rk4_step(rigid_derivative, self.state, h, tau, self.model)
        self.state = self.finite_state(state, self._elastic_state if self.elastic else RIGID_STATE)
