"""A rigid-body robot description (``robot.model`` of paper B's ``cdpr/robots/paperB*.toml``) as FMI
parameters, for ``n`` cables (4 to 8) and ``k`` carriages (0: fixed anchors).

One table per group says each parameter's name, unit, description and where its value sits in a
robot description; the components declare their groups from it (start values from the robot the
FMU is built for) and :mod:`orchestrator.studies.paper_b` writes parameter sets (``.ssv``) from it for
other robots of the same counts. A value the robot does not have (None: the pulleys of a robot on
fixed anchors, the axial stiffness of rigid cables) is not a parameter of its FMUs. Names follow the
paper: proximal anchors ``A_i`` (the winches, or the fixed anchors), distal anchors ``b_i``
(end-effector frame), pulley offsets ``v_ci`` from the carriage point (eq. 4); per-carriage arrays
``[1..k]`` in the order of the robot's ``[[carriages]]``.

Fixed when an FMU is built, as FMI variables are: the counts ``n`` and ``k``, and the routing, which
carriage each cable runs over (``cables.carriage``): structure, not a parameter.
"""
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, NotRequired, TypedDict, TypeVar

from cdpr.pid_tuning import pid_settings
from cdpr.rigid_body.model import RigidBodyModel, rigid_body_model
from cdpr.robot import Point, PointMassRobot, RigidBodyRobot, Robot
from fmus.errors import ParameterError

if TYPE_CHECKING:      # the tables are read without the FMI plumbing too (orchestrator.studies.paper_b)
    from fmus.base import Component
    from fmus.robot_component import RobotComponent


class Bounds(TypedDict, total=False):
    """The bounds of a parameter, as :meth:`fmus.base.Component.parameter` takes them."""

    minimum: float
    strict: bool


class Dynamics(TypedDict):
    """:data:`DYNAMICS` values by name, as :func:`robot_model` takes them."""

    I_e: float
    J: Sequence[float]
    b_m: Sequence[float]
    c_a: NotRequired[float | None]


R = TypeVar("R", bound=Robot)
# name, unit, description, value in a robot description (None: not a parameter of this robot), bounds
Row = tuple[str, str, str, Callable[[R], float | list[float] | None], Bounds]
Table = tuple[Row[R], ...]

CABLE_MODELS = ("elastic", "rigid")
POSITIVE: Bounds = {"minimum": 0.0, "strict": True}
NONNEGATIVE: Bounds = {"minimum": 0.0}
TORQUE_BOUND = 10.0    # N m: PIDOffset's torque bounds where the robot file gives none


def cable_count(robot: Robot) -> int:
    """``n``: the cables of a robot description of either model."""
    return robot.cable_count


def carriage_count(robot: PointMassRobot | RigidBodyRobot) -> int:
    """``k``: the passive carriages of a robot description (0 for fixed anchors and for a point mass)."""
    return len(robot.carriages)


def rigid_body(robot: PointMassRobot | RigidBodyRobot) -> RigidBodyRobot:
    """``robot``, refused unless it is a rigid body (:class:`~fmus.errors.ParameterError`): for what needs its
    rigid-body description."""
    if not isinstance(robot, RigidBodyRobot):
        raise ParameterError(f"robot {robot.name} is a {robot.model} robot, not a rigid body")
    return robot


def _torque_bound(bound: float, default: float) -> float:
    return default if abs(bound) == float("inf") else bound


def _axes(points: Sequence[Point], axis: int) -> list[float] | None:
    return [p[axis] for p in points] or None


GEOMETRY: Table[RigidBodyRobot] = (
    ("g_x", "m/s2", "Gravity acceleration, x", lambda r: r.gravity[0], {}),
    ("g_y", "m/s2", "Gravity acceleration, y (vertical plane: -9.81)", lambda r: r.gravity[1], {}),
    ("m_e", "kg", "End-effector mass m_e", lambda r: r.end_effector.mass, POSITIVE),
    ("A_x", "m", "Proximal anchor A_i, x: the winch, or the fixed anchor", lambda r: _axes(r.cables.anchors, 0), {}),
    ("A_y", "m", "Proximal anchor A_i, y: the winch, or the fixed anchor", lambda r: _axes(r.cables.anchors, 1), {}),
    ("b_x", "m", "Distal anchor b_i, x, end-effector frame",
     lambda r: _axes(r.cables.distal_anchors, 0), {}),
    ("b_y", "m", "Distal anchor b_i, y, end-effector frame",
     lambda r: _axes(r.cables.distal_anchors, 1), {}),
    ("guide_y", "m", "Height of carriage k's guide", lambda r: [c.guide_y for c in r.carriages] or None, {}),
    ("v_x", "m", "Pulley centre offset v_ci from the carriage point, x (eq. 4)",
     lambda r: _axes(r.cables.pulley_offsets, 0), {}),
    ("v_y", "m", "Pulley centre offset v_ci from the guide, y (eq. 4)",
     lambda r: _axes(r.cables.pulley_offsets, 1), {}),
    ("r_p", "m", "Passive pulley radius r_p", lambda r: r.cables.pulley_radius, NONNEGATIVE),
    ("r_w", "m", "Winch radius r_w", lambda r: r.winches.drum_radius, POSITIVE),
    ("EA", "N", "Cable axial stiffness EA (elastic cables)", lambda r: r.cables.axial_stiffness, POSITIVE),
)
DYNAMICS: Table[RigidBodyRobot] = (
    ("I_e", "kg.m2", "End-effector inertia I_e", lambda r: r.end_effector.inertia, POSITIVE),
    ("J", "kg.m2", "Motor/winch inertia J_i", lambda r: list(r.winches.inertia), POSITIVE),
    ("b_m", "N.m.s", "Motor viscous friction b_m,i", lambda r: list(r.winches.damping), NONNEGATIVE),
    ("c_a", "N.s/m", "Cable axial damping (elastic cables)", lambda r: r.cables.axial_damping, NONNEGATIVE),
)
# the controller's model of the motors (PIDOffset, feedforward 2), of a robot of either model
MOTOR: Table[Robot] = (
    ("J", "kg.m2", "Motor/winch inertia J_i, in the controller's motor model (feedforward 2)",
     lambda r: list(r.winches.inertia), POSITIVE),
    ("b_m", "N.m.s", "Motor viscous friction b_m,i, in the controller's motor model (feedforward 2)",
     lambda r: list(r.winches.damping), NONNEGATIVE),
)
# the controller's nominal model (NCGPC, CTC): rigid cables, so neither EA nor the axial damping
NOMINAL: Table[RigidBodyRobot] = tuple((name, unit, f"{description}, in the controller's nominal model", value, bounds)
                for name, unit, description, value, bounds in GEOMETRY + DYNAMICS if name not in ("EA", "c_a"))
LIMITS: Table[RigidBodyRobot] = (
    ("T_min", "N", "Lowest cable tension allowed (cables.tension_min, within winches.torque_min / r_w)",
     lambda r: r.tension_range[0], NONNEGATIVE),
    ("T_max", "N", "Highest cable tension allowed (cables.tension_max, within winches.torque_max / r_w)",
     lambda r: r.tension_range[1], NONNEGATIVE),
    ("x_min", "m", "Carriage k's travel, lowest position", lambda r: [c.travel[0] for c in r.carriages] or None, {}),
    ("x_max", "m", "Carriage k's travel, highest position", lambda r: [c.travel[1] for c in r.carriages] or None, {}),
)
CARRIAGE: Table[RigidBodyRobot] = (
    ("m_c", "kg", "Carriage k's mass m_c", lambda r: [c.mass for c in r.carriages] or None, POSITIVE),
    ("b_c", "N.s/m", "Carriage k's viscous friction b_c", lambda r: [c.damping for c in r.carriages] or None,
     NONNEGATIVE),
    ("x_min", "m", "Guide limit, carriage k's lowest position",
     lambda r: [c.travel[0] for c in r.carriages] or None, {}),
    ("x_max", "m", "Guide limit, carriage k's highest position",
     lambda r: [c.travel[1] for c in r.carriages] or None, {}),
)
# PIDOffset's, on a robot of either model (its PID settings: cdpr.pid_tuning.pid_settings)
GAINS: Table[Robot] = (
    ("Kp", "N.m/rad", "Proportional gain K_p per motor",
     lambda r: [pid_settings(r).kp] * r.cable_count, NONNEGATIVE),
    ("Ki", "N.m/(rad.s)", "Integral gain K_i per motor",
     lambda r: [pid_settings(r).ki] * r.cable_count, NONNEGATIVE),
    ("Kd", "N.m.s/rad", "Derivative gain K_d per motor",
     lambda r: [pid_settings(r).kd] * r.cable_count, NONNEGATIVE),
    ("r_w", "m", "Winch radius r_w (the offset torque is r_w T_o*)", lambda r: r.winches.drum_radius, POSITIVE),
)
TORQUES: Table[Robot] = (
    ("tau_min", "N.m", f"Lowest motor torque (anti-windup clamps to it): the robot's winches.torque_min, "
                       f"-{TORQUE_BOUND:g} where it gives none",
     lambda r: _torque_bound(r.winches.torque_min, -TORQUE_BOUND), {}),
    ("tau_max", "N.m", f"Highest motor torque (anti-windup clamps to it): the robot's winches.torque_max, "
                       f"{TORQUE_BOUND:g} where it gives none",
     lambda r: _torque_bound(r.winches.torque_max, TORQUE_BOUND), {}),
)


def declare(component: "Component", table: Table[R], robot: R) -> None:
    """Declare the Real parameters of ``table`` that ``robot`` has on ``component``, start values from it."""
    for name, unit, description, value, bounds in table:
        start = value(robot)
        if start is not None:
            component.parameter(name, start, unit, description, **bounds)


def values(table: Table[R], robot: R) -> dict[str, tuple[float | list[float], str]]:
    """``{name: (value, unit)}`` of ``table`` for ``robot`` (a list value for an array parameter), the
    parameters it has."""
    return {name: (v, unit) for name, unit, _, value, _ in table if (v := value(robot)) is not None}


def declare_robot(component: "RobotComponent", robot: RigidBodyRobot) -> None:
    """Declare the cable model and :data:`GEOMETRY` (what the statics need); keep the routing.

    Sets ``component.routing``, the carriage of each cable (0-based, empty for fixed anchors): fixed
    when the FMU is built.
    """
    elastic = robot.cables.axial_stiffness is not None
    choices = CABLE_MODELS if elastic else CABLE_MODELS[1:]
    component.choice_parameter("cable_model", choices[0], choices, "elastic (EA, axial damping; tension 0 when "
                               "slack) or rigid (inextensible; fixed anchors only)" if elastic else
                               "rigid (inextensible): the robot gives no cables.axial_stiffness for elastic ones")
    declare(component, GEOMETRY, robot)
    component.routing = robot.cables.carriage


def robot_model(component: "RobotComponent", travel: Sequence[tuple[float, float]], tension_range: tuple[float, float],
                dynamics: Dynamics | None = None) -> RigidBodyModel:
    """The :class:`cdpr.rigid_body.model.RigidBodyModel` of the declared parameters: the robot the FMU
    was built for (``component.robot()``, which fixes the cables and carriages) with their values.

    Parameters
    ----------
    component : fmus.base.Component
        With :func:`declare_robot`'s parameters.
    travel : sequence of (float, float)
        Carriage travel per carriage (m); it also fixes on which side of its winch each pulley runs.
    tension_range : (float, float)
        ``T_min, T_max`` (N).
    dynamics : Dynamics, optional
        :data:`DYNAMICS` values by name; without it they are NaN, for components that only solve
        statics.

    Carriage masses never enter: the guides are horizontal, gravity acts on the carriages only
    along them through ``g_x``, and the carriage dynamics are the CarriageDynamics component's.
    """
    c = component
    nan = float("nan")
    n = len(c.b_x)
    dynamics = dynamics or {"I_e": nan, "J": [nan] * n, "b_m": [nan] * n, "c_a": nan}
    carried = bool(c.routing)
    robot = rigid_body(component.robot())
    cables = replace(robot.cables, anchors=tuple(zip(c.A_x, c.A_y)), distal_anchors=tuple(zip(c.b_x, c.b_y)),
                     tension_min=tension_range[0], tension_max=tension_range[1],
                     axial_stiffness=getattr(c, "EA", None), axial_damping=dynamics.get("c_a"))
    if carried:
        cables = replace(cables, pulley_radius=c.r_p, pulley_offsets=tuple(zip(c.v_x, c.v_y)))
    carriages = tuple(replace(carriage, guide_y=y, mass=0.0, damping=0.0, travel=span)
                      for carriage, y, span in zip(robot.carriages, c.guide_y, travel)) if carried else ()
    return rigid_body_model(replace(
        robot, gravity=(c.g_x, c.g_y), end_effector=replace(robot.end_effector, mass=c.m_e, inertia=dynamics["I_e"]),
        carriages=carriages, cables=cables,
        winches=replace(robot.winches, inertia=tuple(dynamics["J"]), damping=tuple(dynamics["b_m"]),
                        drum_radius=c.r_w)))
