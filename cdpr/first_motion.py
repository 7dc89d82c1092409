"""The default motion of a robot's trajectories, so that a robot's first run moves.

A robot's circle is centred on the centroid of its proximal anchors and passes through its initial
position; its Bezier path goes from the initial position halfway to that centroid
(:func:`circle_through_start`, and the halfway end here). A robot that starts on the centroid, the natural
first choice for a symmetric frame, would get a circle of radius 0 and a move of length 0: runs that
"track" to 1e-16 and say nothing. For such a robot (its start within :data:`CENTRED` of the frame's size
from the centroid) the defaults are chosen here instead:

- the circle passes through the start with a radius of :data:`CIRCLE_RADII` of the frame's size, its
  centre below, above, left or right of the start (tried in that order), the first whose
  :data:`SAMPLES` points hold the end-effector at rest within the tension bounds;
- the move goes :data:`MOVE_LENGTHS` of the frame's size to the right, up, left or down, the first that
  the trajectory generator itself accepts (its checks at initialization: the statics along the path on a
  rigid body, the tensions the reference needs on a point mass).

The frame's size is the larger side of the proximal anchors' bounding box, so that every default moves
the end-effector by at least a tenth of it. When no candidate is feasible the old default stays, with the
reason and the parameters to set. Everything is on plain floats: the FMUs call it when they are made.
"""
import math
from collections.abc import Callable, Sequence

from cdpr.pid_tuning import pid_settings
from cdpr.point_mass.errors import DomainError
from cdpr.point_mass.model import point_mass_model
from cdpr.point_mass.references import joint_references
from cdpr.rigid_body.errors import DomainError as RigidBodyDomainError
from cdpr.rigid_body.errors import StaticsError
from cdpr.rigid_body.model import rigid_body_model
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import AnyRobot, Point, PointMassRobot, RigidBodyRobot, Robot
from cdpr.trajectory import circle_through_start
from cdpr.trajectory_generation.errors import WaypointError
from cdpr.trajectory_generation.plan import plan_point_mass_path, plan_trajectory

CENTRED = 0.05                 # of the frame's size: a start this near the centroid is "at" it
CIRCLE_RADII = (0.1, 0.06)     # of the frame's size: a diameter of at least a tenth of it
MOVE_LENGTHS = (0.2, 0.12)     # of the frame's size
SAMPLES = 32                   # points of a candidate circle checked
CIRCLE_SIDES = {"below": 0.0, "above": math.pi, "left": 0.5 * math.pi, "right": -0.5 * math.pi}   # start angle a_0
MOVE_DIRECTIONS = {"right": (1.0, 0.0), "up": (0.0, 1.0), "left": (-1.0, 0.0), "down": (0.0, -1.0)}
RIGID_BODY_DURATION = 5.0      # s: the rigid body's default move
POINT_MASS_DURATION = 1.0      # s: the point mass's default move, its default experiment


def frame_size(robot: Robot) -> float:
    """The larger side (m) of the bounding box of the robot's proximal anchors (fixed anchors or winches)."""
    anchors = robot.cables.anchors
    return max(max(a[i] for a in anchors) - min(a[i] for a in anchors) for i in (0, 1))


def centroid(robot: Robot) -> tuple[float, float]:
    """``(x, y)`` (m): the centroid of the robot's proximal anchors."""
    anchors = robot.cables.anchors
    x, y = (sum(a[i] for a in anchors) / len(anchors) for i in (0, 1))
    return x, y


def starts_centred(robot: Robot) -> bool:
    """Whether the robot starts within :data:`CENTRED` of its frame's size from its anchors' centroid."""
    return math.dist(robot.initial_position, centroid(robot)) <= CENTRED * frame_size(robot)


def default_circle(robot: AnyRobot) -> tuple[tuple[float, float, float, float], str | None]:
    """The circle of a robot's CircleTrajectory.

    Returns
    -------
    circle : tuple of float
        ``(radius, centre_x, centre_y, start_angle)`` (m, m, m, rad), through the initial position.
    reason : str or None
        Why the circle does not move (it is the one through the start about the centroid, radius 0),
        naming the parameters to set; None when it moves.
    """
    start = robot.initial_position
    if not starts_centred(robot):
        return circle_through_start(robot.cables.anchors, start), None
    held = _held_at_rest(robot)
    size = frame_size(robot)
    for fraction in CIRCLE_RADII:
        radius = fraction * size
        for a0 in CIRCLE_SIDES.values():
            centre = (start[0] - radius * math.sin(a0), start[1] - radius * math.cos(a0))
            angles = [a0 + 2 * math.pi * k / SAMPLES for k in range(SAMPLES)]
            if all(held((centre[0] + radius * math.sin(a), centre[1] + radius * math.cos(a))) for a in angles):
                return (radius, *centre, a0), None
    return circle_through_start(robot.cables.anchors, start), (
        f"the initial position {_point(start)} m is the anchors' centroid, so the default circle about it has "
        f"radius 0, and no circle through it of radius {' or '.join(f'{f * size:.4g}' for f in CIRCLE_RADII)} m "
        f"({', '.join(CIRCLE_SIDES)} of it) holds the end-effector within the tension bounds: set "
        f"trajectory.radius, trajectory.centre_x, trajectory.centre_y and trajectory.start_angle")


def default_path_end(robot: AnyRobot) -> tuple[list[float], str | None]:
    """The end of a robot's default Bezier move, from its initial pose, in the default duration.

    Returns
    -------
    end : list of float
        ``[x, y]`` (m), and the initial orientation (rad) on a rigid body.
    reason : str or None
        Why the move does not move (it ends halfway to the centroid, where it starts), naming the
        parameters to set; None when it moves.
    """
    start, middle = robot.initial_position, centroid(robot)
    orientation = [robot.end_effector.initial_pose[2]] if isinstance(robot, RigidBodyRobot) else []
    halfway = [0.5 * (start[i] + middle[i]) for i in (0, 1)] + orientation
    if not starts_centred(robot):
        return halfway, None
    accepted = _accepted_move(robot)
    size = frame_size(robot)
    reasons = []
    for fraction in MOVE_LENGTHS:
        for direction in MOVE_DIRECTIONS.values():
            end = [start[i] + fraction * size * direction[i] for i in (0, 1)] + orientation
            reason = accepted(end)
            if reason is None:
                return end, None
            reasons.append(reason)
    return halfway, (
        f"the initial position {_point(start)} m is the anchors' centroid, so the default move halfway to it "
        f"has length 0, and no move of {' or '.join(f'{f * size:.4g}' for f in MOVE_LENGTHS)} m "
        f"({', '.join(MOVE_DIRECTIONS)}) is accepted by the trajectory generator (the first: {reasons[0]}): set "
        f"trajectory.waypoint_x[2] and trajectory.waypoint_y[2] (and trajectory.duration[1])")


def _point(position: Sequence[float]) -> str:
    return f"({position[0]:.4g}, {position[1]:.4g})"


def _held_at_rest(robot: AnyRobot) -> Callable[[Point], bool]:
    """A function of a position ``(x, y)`` (m): whether tensions within the robot's bounds hold the
    end-effector at rest there (at its initial orientation on a rigid body, by the statics with
    ``T_1 = T_o*`` the trajectory generator uses, carriages under the end-effector beyond four cables)."""
    if isinstance(robot, PointMassRobot):
        model, (low, high) = point_mass_model(robot), robot.tension_range
        n = len(model.anchors_x)

        def point_mass(position: Point) -> bool:
            try:
                return not joint_references((*position, 0.0, 0.0, 0.0, 0.0), model, [low] * n, [high] * n)[4]
            except DomainError:
                return False
        return point_mass

    rigid_model, offset = rigid_body_model(robot), pid_settings(robot).tension_offset
    delta = robot.end_effector.initial_pose[2]
    carriages = len(robot.carriages)

    def rigid_body(position: Point) -> bool:
        try:
            static_equilibrium((*position, delta), rigid_model, offset, carriages=[position[0]] * carriages)
        except (StaticsError, RigidBodyDomainError):
            return False
        return True
    return rigid_body


def _accepted_move(robot: AnyRobot) -> Callable[[list[float]], str | None]:
    """A function of an end pose: None when the trajectory generator accepts the move there from the initial
    pose in the default duration (the checks of its initialization, at its default parameters), else why not."""
    if isinstance(robot, PointMassRobot):
        start, model, (low, high) = robot.initial_position, point_mass_model(robot), robot.tension_range

        def point_mass(end: list[float]) -> str | None:
            try:
                plan_point_mass_path([start, end], [POINT_MASS_DURATION], model, low, high)
            except (WaypointError, DomainError) as exc:
                return str(exc)
            return None
        return point_mass

    start_pose, rigid_model = robot.end_effector.initial_pose, rigid_body_model(robot)
    offset = pid_settings(robot).tension_offset
    elastic = robot.cables.axial_stiffness is not None

    def rigid_body(end: list[float]) -> str | None:
        try:
            plan_trajectory([start_pose, end], [RIGID_BODY_DURATION], rigid_model, offset, elastic=elastic)
        except (WaypointError, ValueError, DomainError, RigidBodyDomainError) as exc:
            return str(exc)
        return None
    return rigid_body
