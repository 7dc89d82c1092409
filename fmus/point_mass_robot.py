"""A point-mass robot (paper A's, or any ``robot.model = "point_mass"`` file) for its components: the robot
as FMI parameters (the plant's, each controller's nominal model (:mod:`fmus.computed_torque`), the
circle's inverse kinematics), start values from the robot the FMU is built for.
"""
from cdpr.point_mass.model import PointMassModel
from cdpr.robot import PointMassRobot, RigidBodyRobot
from fmus.robot_component import RobotComponent

STATE = ("x", "y", "vx", "vy")


def _described(what: str, text: str) -> str:
    """``text`` as the description of a parameter of ``what`` model (``"nominal"``: ``Nominal end-...``)."""
    return f"{what.capitalize()} {text[0].lower()}{text[1:]}" if what else text


def declare_point_mass_geometry(component: RobotComponent, what: str = "") -> PointMassRobot | RigidBodyRobot:
    """Declare ``m``, ``r``, ``A_x[i]``, ``A_y[i]``, ``g_x``, ``g_y`` with the values of the robot the FMU is
    built for: what the kinematics and the end-effector's dynamics take, the winch dynamics left out.

    ``what`` prefixes the descriptions (``"nominal"`` in a controller's own model). Returns the
    robot description the start values came from.
    """
    robot = component.robot()
    component.parameter("m", robot.end_effector.mass, "kg", _described(what, "End-effector mass"), minimum=0.0,
                        strict=True)
    component.parameter("r", robot.winches.drum_radius, "m", _described(what, "Winch drum radius"),
                        minimum=0.0, strict=True)
    component.parameter("A_x", [a[0] for a in robot.cables.anchors], "m", _described(what, "Anchor A_i, x"))
    component.parameter("A_y", [a[1] for a in robot.cables.anchors], "m", _described(what, "Anchor A_i, y"))
    component.parameter("g_x", robot.gravity[0], "m/s2", _described(what, "Gravity acceleration, x"))
    component.parameter("g_y", robot.gravity[1], "m/s2",
                        _described(what, "Gravity acceleration, y (vertical plane: -9.81)"))
    return robot


def declare_point_mass_parameters(component: RobotComponent, what: str = "") -> PointMassRobot | RigidBodyRobot:
    """Declare :func:`declare_point_mass_geometry`'s parameters and the winches' ``J[i]``, ``C[i]``.
    Returns the robot description the start values came from."""
    robot = declare_point_mass_geometry(component, what)
    component.parameter("J", list(robot.winches.inertia), "kg.m2", _described(what, "Winch rotor inertia J_i"),
                        minimum=0.0, strict=True)
    component.parameter("C", list(robot.winches.damping), "N.m.s", _described(what, "Winch viscous damping C_i"),
                        minimum=0.0)
    return robot


def point_mass_model_of(component: RobotComponent) -> PointMassModel:
    """The :class:`cdpr.point_mass.model.PointMassModel` of the parameters declared above."""
    return PointMassModel(component.m, component.r, tuple(component.A_x), tuple(component.A_y),
                          tuple(component.J), tuple(component.C), (component.g_x, component.g_y))

