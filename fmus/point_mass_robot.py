"""A point-mass robot (paper A's, or any ``robot.model = "point_mass"`` file) for its components: the robot
as FMI parameters (the plant's, each controller's nominal model, the circle's inverse kinematics), start
values from the robot the FMU is built for, and :class:`PointMassController`, the port list and the law
NCGPC and CTC share, so that they swap in an SSD.

Both controllers compute ``F_V = M_eq(X) [Kp e + Kd e' + X_r''] + N(X, X')`` on their own nominal
model and distribute it over the motor torques within ``[tau_min, tau_max]``; only the gains differ.
"""
import math
from operator import attrgetter

from cdpr import native
from cdpr.control import distributed_torques
from cdpr.native import point_mass as kernels
from cdpr.point_mass import PointMassModel
from fmus.base import Component
from fmus.errors import InputError

STATE = ("x", "y", "vx", "vy")
REFERENCE = ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
_STATE, _REFERENCE = attrgetter(*STATE), attrgetter(*REFERENCE)    # a tuple in one call, each step


def _described(what, text):
    """``text`` as the description of a parameter of ``what`` model (``"nominal"``: ``Nominal end-...``)."""
    return f"{what.capitalize()} {text[0].lower()}{text[1:]}" if what else text


def declare_point_mass_geometry(component, what=""):
    """Declare ``m``, ``r``, ``A_x[i]``, ``A_y[i]``, ``g_x``, ``g_y`` with the values of the robot the FMU is
    built for: what the kinematics and the end-effector's dynamics take, the winch dynamics left out.

    ``what`` prefixes the descriptions (``"nominal"`` in a controller's own model). Returns the
    robot description the start values came from.
    """
    robot = component.robot()
    component.parameter("m", robot["mass"], "kg", _described(what, "End-effector mass"), minimum=0.0, strict=True)
    component.parameter("r", robot["drum_radius"], "m", _described(what, "Winch drum radius"),
                        minimum=0.0, strict=True)
    component.parameter("A_x", [a[0] for a in robot["anchors"]], "m", _described(what, "Anchor A_i, x"))
    component.parameter("A_y", [a[1] for a in robot["anchors"]], "m", _described(what, "Anchor A_i, y"))
    component.parameter("g_x", robot["gravity"][0], "m/s2", _described(what, "Gravity acceleration, x"))
    component.parameter("g_y", robot["gravity"][1], "m/s2",
                        _described(what, "Gravity acceleration, y (vertical plane: -9.81)"))
    return robot


def declare_point_mass_parameters(component, what=""):
    """Declare :func:`declare_point_mass_geometry`'s parameters and the winches' ``J[i]``, ``C[i]``.
    Returns the robot description the start values came from."""
    robot = declare_point_mass_geometry(component, what)
    component.parameter("J", robot["inertia"], "kg.m2", _described(what, "Winch rotor inertia J_i"),
                        minimum=0.0, strict=True)
    component.parameter("C", robot["damping"], "N.m.s", _described(what, "Winch viscous damping C_i"), minimum=0.0)
    return robot


def point_mass_model_of(component):
    """The :class:`cdpr.point_mass.PointMassModel` of the parameters declared above."""
    return PointMassModel(component.m, component.r, tuple(component.A_x), tuple(component.A_y),
                          tuple(component.J), tuple(component.C), (component.g_x, component.g_y))


class PointMassController(Component):
    """Not an FMU itself: NCGPC and CTC subclass it and implement ``gains()``."""
    state_attributes = ("active_set",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        robot = declare_point_mass_parameters(self, "nominal")
        n = len(robot["anchors"])
        start = dict(zip(("x", "y"), robot["initial_position"]))     # the inputs' start values: at rest there
        self.parameter("tau_min", robot["torque_min"], "N.m", "Lowest motor torque")
        self.parameter("tau_max", robot["torque_max"], "N.m", "Highest motor torque")
        for name, unit, what in (("x", "m", "position, x"), ("y", "m", "position, y"),
                                 ("vx", "m/s", "velocity, x"), ("vy", "m/s", "velocity, y")):
            self.input(name, start.get(name, 0.0), unit, f"Measured end-effector {what}")
        for name, unit, what in (("x_ref", "m", "position, x"), ("y_ref", "m", "position, y"),
                                 ("vx_ref", "m/s", "velocity, x"), ("vy_ref", "m/s", "velocity, y"),
                                 ("ax_ref", "m/s2", "acceleration, x"), ("ay_ref", "m/s2", "acceleration, y")):
            self.input(name, start.get(name.removesuffix("_ref"), 0.0), unit, f"Reference {what}")
        feedthrough = STATE + REFERENCE
        self.output("tau", [0.0] * n, "N.m", "Motor torque command", depends_on=feedthrough)
        self.output("Fv", [0.0, 0.0], "N.m", "Virtual force F_V = S tau demanded by the law",
                    depends_on=feedthrough)
        self.flag("saturated", False, "True when no torques within the bounds produce F_V (best effort: "
                  "the nearest producible force)", depends_on=feedthrough)
        self.distributed_torques = kernels.distributed_torques or distributed_torques
        self.log(native.implementation())

    def gains(self):
        """``(kp, kd)``: proportional (1/s²) and derivative (1/s) gains per axis."""
        raise NotImplementedError

    def initialize(self):
        self.require_below("tau_min", "tau_max")
        self.model = point_mass_model_of(self)
        self.kp, self.kd = self.gains()
        n = len(self.tau)
        self.lower, self.upper = [self.tau_min] * n, [self.tau_max] * n
        self.active_set = None

    def evaluate(self):
        state, reference = _STATE(self), _REFERENCE(self)
        if not math.isfinite(sum(state + reference)):      # a NaN or an infinity anywhere makes the sum one
            for name, value in zip(STATE + REFERENCE, state + reference):
                if not math.isfinite(value):
                    raise InputError(f"input {name} = {value} is not finite")
        (f1, f2), tau, self.saturated, self.active_set = self.distributed_torques(
            state, reference, self.kp, self.kd, self.model, self.lower, self.upper, self.active_set)
        if not (math.isfinite(f1) and math.isfinite(f2)):
            raise InputError(f"virtual force F_V = ({f1}, {f2}) N m is not finite")
        self.tau[:] = tau
        self.Fv[:] = (f1, f2)
