"""PIDOffset: paper B's joint-space PID with a control signal offset (eq. 18-20), one per motor,
as a 1 ms digital controller (:mod:`cdpr.pid_offset`): derivative on the measured motor rate,
optional first-order derivative filter, conditional integration (the integral held while the torque is
clamped and its error pushes it further past that bound, :func:`cdpr.pid_offset.integrate`), and an
optional preloaded integral so that the loop starts in the trajectory generator's static equilibrium.
It reads joint signals only, so it drives any robot: ``n`` motors (fixed when the FMU is built), the
start values of its gains, ``T_offset`` and motor model from the robot file's ``[controller]`` and
winches (:func:`cdpr.pid_tuning.pid_settings` designs the gains where a file has no ``[controller]``), its torque
bounds from ``winches.torque_min/max`` (+-10 N m where the file gives none).

The offset ``tau_o`` of eq. 18 (``tau = Delta tau + tau_o``) in one of three readings, the Integer
parameter ``feedforward``:

- ``0`` (the default): ``r_w T_o*`` on every motor, eq. 19 as printed: "tau_o can be set, in a first
  approach, equal for all cables to a fixed value within the allowed tension range T_o* in
  [T_min, T_max] multiplied by the winch pulley radius, r_w".
- ``1``: ``r_w T_i*(t)`` per motor, the static tensions the trajectory generator solves at every
  reference pose (Section 4.2 c: "for the established values of Q_e* and T_1 = T_o*, the static
  equilibrium problem is solved"); ``T_ref`` is then used at every sample.
- ``2``: reading 1 plus the motor sets' dynamics along the joint reference, ``J alpha*'' + b_m alpha*'``
  (eq. 13: "tau = J alpha'' + b_m alpha' + r_w T"), with this component's ``J`` and ``b_m``.

The torque depends directly on every input (proportional and derivative terms; the static tensions
at the start time through the preload, and at every sample under readings 1 and 2; the reference's
acceleration under reading 2); the integral and the filter advance in ``step``.
"""
from typing import Any

from cdpr.pid_offset import FEEDFORWARD, filter_rates, integrate, offset_torques, pid_torques, preloaded_integrals
from cdpr.pid_tuning import pid_settings
from fmus.errors import ParameterError
from fmus.rigid_body_robot import GAINS, MOTOR, TORQUES, cable_count, declare
from fmus.robot_component import RobotComponent

INPUTS = ("alpha_ref", "alpha_dot_ref", "alpha_ddot_ref", "alpha", "alpha_dot", "T_ref")


class PIDOffset(RobotComponent):
    description = ("Joint PID per motor plus the offset of eq. 18 (paper B), anti-windup, optional derivative "
                   "filter; feedforward 0: r_w T_o* on every motor (eq. 19 as printed, 'in a first "
                   "approach'), 1: r_w T_i*(t) of the generator's statics (Section 4.2), 2: 1 plus "
                   "J alpha*'' + b_m alpha*' (motor dynamics, eq. 13)")
    state_attributes = ("integrals", "filtered")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        robot = self.robot()
        n = cable_count(robot)
        offset = pid_settings(robot).tension_offset
        declare(self, GAINS, robot)
        declare(self, MOTOR, robot)
        self.parameter("T_offset", offset, "N", "T_o*: the offset torque is r_w T_o* (eq. 19)", minimum=0.0)
        self.integer_parameter("feedforward", 0, "The offset tau_o of eq. 18: " + "; ".join(
            f"{k}: {what} ('{sentence}')" for k, (what, sentence) in FEEDFORWARD.items()))
        self.parameter("T_f", 0.0, "s", "Derivative filter time constant (0: the measured rate, unfiltered)",
                       minimum=0.0)
        declare(self, TORQUES, robot)
        self.boolean_parameter("preload", True, "Start with the integral that holds the static torques r_w T_ref "
                               "at rest, instead of 0")
        self.input("alpha_ref", [0.0] * n, "rad", "Joint reference alpha_i*")
        self.input("alpha_dot_ref", [0.0] * n, "rad/s", "Rate of the joint reference")
        self.input("alpha_ddot_ref", [0.0] * n, "rad/s2", "Acceleration of the joint reference (feedforward 2)")
        self.input("alpha", [0.0] * n, "rad", "Measured motor angle alpha_i")
        self.input("alpha_dot", [0.0] * n, "rad/s", "Measured motor angular velocity")
        self.input("T_ref", [offset] * n, "N", "Static cable tension of the reference (at the start time "
                   "for the preload; at every sample under feedforward 1 and 2)")
        self.output("tau", [0.0] * n, "N.m", "Motor torque command", depends_on=INPUTS)
        self.flag("saturated", False, "True when a torque is clamped to [tau_min, tau_max]", depends_on=INPUTS)

    def initialize(self) -> None:
        if self.feedforward not in FEEDFORWARD:
            raise ParameterError(f"parameter feedforward = {self.feedforward} is not a reading of the offset: "
                                 + "; ".join(f"{k} for {what}" for k, (what, _) in FEEDFORWARD.items()))
        self.require_below("tau_min", "tau_max")
        if self.preload and min(self.Ki) <= 0.0:
            raise ParameterError("preload needs Ki > 0 on every motor: the integral holds the static torques")
        self.integrals: list[float] | None = None   # the first sample sets them, from its inputs
        self.filtered: list[float] | None = None

    def evaluate(self) -> None:
        integrals = self.integrals
        if integrals is None:
            held = [self.T_offset] * len(self.T_ref) if self.feedforward == 0 else self.T_ref
            integrals = (preloaded_integrals(self.T_ref, held, self.r_w, self.Ki) if self.preload
                         else [0.0] * len(self.T_ref))
        errors = [r - a for r, a in zip(self.alpha_ref, self.alpha)]
        rates = [r - a for r, a in zip(self.alpha_dot_ref, self.alpha_dot)]
        derivative = self.filtered if self.T_f > 0.0 and self.filtered is not None else rates
        offsets = offset_torques(self.feedforward, self.T_offset, self.T_ref, self.alpha_dot_ref,
                                 self.alpha_ddot_ref, self.r_w, self.J, self.b_m)
        torques, unclamped = pid_torques(errors, derivative, integrals, self.Kp, self.Ki, self.Kd, offsets,
                                         self.tau_min, self.tau_max)
        self.tau[:] = torques
        self.saturated = torques != unclamped
        self._sample = errors, rates, derivative, integrals, unclamped

    def step(self, t: float, h: float) -> None:
        self.refresh_outputs()         # the sample of the inputs set, whether or not the host read it
        errors, rates, derivative, integrals, unclamped = self._sample
        self.integrals = integrate(integrals, errors, unclamped, self.tau_min, self.tau_max, h)
        if self.T_f > 0.0:
            self.filtered = filter_rates(derivative, rates, h, self.T_f)
