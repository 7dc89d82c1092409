"""The joint references a trajectory gives on a point-mass robot (CircleTrajectory, BezierTrajectory): their
parameters, outputs and values, one definition for every trajectory.

From the pose references the component has set, ``x_ref .. ay_ref``: ``alpha_ref[i] = -L_i / r`` and its
two derivatives by the robot's inverse kinematics with rigid cables
(:func:`cdpr.point_mass.references.joint_references`, exact to the second derivative); ``T_ref[i]``, the
tensions the reference needs, ``S T = m (a_ref - g)`` distributed within ``[T_min, T_max]`` by the bounded
minimum-norm solver of paper A's controllers (:mod:`cdpr.tension_distribution.minimum_norm`; the winches'
inertia is not in them); ``shortfall`` (N), the part of that force no tensions within the bounds give (0
unless the reference is infeasible there, where ``T_ref`` is the nearest). They are set on demand: a system
that reads none of them does not compute them.
"""
from functools import partial

from cdpr.point_mass.model import PointMassModel
from cdpr.point_mass.references import force_shortfall, joint_references
from fmus.point_mass_robot import declare_point_mass_geometry
from fmus.robot_component import RobotComponent


def declare_joint_references(component: RobotComponent, on_demand: bool = True) -> None:
    """Declare the reference's model (:func:`declare_point_mass_geometry`), ``T_min``, ``T_max`` and the
    outputs ``alpha_ref``, ``alpha_dot_ref``, ``alpha_ddot_ref``, ``T_ref`` (one per cable of the robot the
    FMU is built for) and ``shortfall``, set on demand by :func:`set_joint_references` (or, without
    ``on_demand``, by the component itself)."""
    robot = declare_point_mass_geometry(component, "reference")
    low, high = robot.tension_range
    component.parameter("T_min", low, "N", "Lowest cable tension of T_ref (default: the robot's tensions at rest)")
    component.parameter("T_max", high, "N", "Highest cable tension of T_ref")
    n = robot.cable_count
    demand = partial(set_joint_references, component) if on_demand else None
    component.output("alpha_ref", [0.0] * n, "rad", "Joint reference alpha_i* = -L_i / r (inverse kinematics, "
                     "rigid cables)", on_demand=demand)
    component.output("alpha_dot_ref", [0.0] * n, "rad/s", "Rate of the joint reference", on_demand=demand)
    component.output("alpha_ddot_ref", [0.0] * n, "rad/s2", "Acceleration of the joint reference (exact)",
                     on_demand=demand)
    component.output("T_ref", [low] * n, "N", "Cable tensions the reference needs: S T = m (a_ref - g) within "
                     "[T_min, T_max], minimum norm", on_demand=demand)
    component.output("shortfall", 0.0, "N", "The part of m (a_ref - g) that no tensions within [T_min, T_max] "
                     "give (0 when the reference is feasible; otherwise T_ref is the nearest)", on_demand=demand)
    component.joint_references_of = joint_references      # the circle's kernel takes the time, not a pose


def initialize_joint_references(component: RobotComponent) -> None:
    """At initialization: refuse ``T_min >= T_max``; set ``component.model``, the reference's
    :class:`cdpr.point_mass.model.PointMassModel`, and the bounds per cable ``lower``, ``upper`` (N)."""
    component.require_below("T_min", "T_max")
    n = len(component.T_ref)
    component.lower, component.upper = [component.T_min] * n, [component.T_max] * n
    # the winches are not in the reference's tensions: no inertia, no damping
    component.model = PointMassModel(component.m, component.r, tuple(component.A_x), tuple(component.A_y),
                                     (0.0,) * n, (0.0,) * n, (component.g_x, component.g_y))


def set_joint_references(component: RobotComponent) -> None:
    """Set the outputs of :func:`declare_joint_references` from the component's pose references; the
    active set of the tensions is kept in ``component.active_set`` (None at the start)."""
    c = component
    reference = (c.x_ref, c.y_ref, c.vx_ref, c.vy_ref, c.ax_ref, c.ay_ref)
    (c.alpha_ref[:], c.alpha_dot_ref[:], c.alpha_ddot_ref[:], c.T_ref[:], infeasible,
     c.active_set) = c.joint_references_of(reference, c.model, c.lower, c.upper, c.active_set)
    c.shortfall = force_shortfall(reference, c.T_ref, c.model) if infeasible else 0.0
