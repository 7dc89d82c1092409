"""Robot descriptions: TOML files loaded into frozen dataclasses, checked field by field.

A robot is data. The bundled files live in ``cdpr/robots/``; a user's robot is another file of the
same shape (every key: ``docs/robot_files.md``). :func:`load_robot` takes a bundled name
(``"paperA"``) or a path. One description covers every planar robot of the library, in two models,
one type each:

- ``robot.model = "point_mass"`` (2-DOF, paper A), :class:`PointMassRobot`: a point end-effector on 3
  to 8 rigid cables from fixed anchors;
- ``robot.model = "rigid_body"`` (3-DOF, paper B), :class:`RigidBodyRobot`: a rectangular end-effector
  on 4 to 8 rigid or elastic cables, either from fixed anchors (``cables.anchors``) or over pulleys on
  passive carriages (``[[carriages]]`` and ``cables.carriage``).

Code chooses between the models by type (``isinstance``), never by a string. Both types share
:class:`Robot`'s fields and properties; the sections of the file are nested frozen dataclasses, every
sequence a tuple, so that a robot is hashable and ``dataclasses.asdict`` gives the whole description.

At least DOF + 1 cables hold an end-effector; the components are built for at most :data:`MAX_CABLES`.
A file that cannot work is refused with one :class:`cdpr.errors.RobotError` naming the file, the key and why,
unknown keys included.
"""
import difflib
import math
import os
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, NoReturn, TypeVar

from cdpr.errors import RobotError

ROBOTS_DIR = Path(__file__).parent / "robots"
MAX_CABLES = 8                                # the components are built for at most this many cables
ROUTINGS = ("fixed_anchors", "passive_carriages")   # how the cables leave the frame (Robot.routing)

Point = tuple[float, float]   # (x, y), m


@dataclass(frozen=True)
class Winches:
    """The file's ``[winches]``: one motor and drum per cable."""

    inertia: tuple[float, ...]
    """Rotor inertia J_i (kg m^2), one per cable."""
    damping: tuple[float, ...]
    """Viscous friction b_m,i (N m s; paper A's C_i), one per cable."""
    drum_radius: float
    """Drum radius r (m): one for every winch, the models have one (the file may list it per cable)."""
    torque_min: float
    """Lowest motor torque (N m); -inf where the file gives none (a rigid body's is optional)."""
    torque_max: float
    """Highest motor torque (N m); +inf where the file gives none."""


@dataclass(frozen=True)
class Controller:
    """The file's ``[controller]``: paper B's PID with offset, as the file gives it (all six keys or none).

    A robot without one gets its settings designed by :func:`cdpr.pid_tuning.pid_settings`, which every
    component and study reads them from."""

    tension_offset: float
    """T_o* (N): the offset tension of eq. 19, within :attr:`Robot.tension_range`; also ``T_1`` of the
    trajectory generator's statics."""
    crossover_frequency: float
    """omega_c (rad/s), the gain crossover the gains were designed for."""
    phase_margin: float
    """phi_m (rad), below pi."""
    kp: float
    """K_p (N m/rad)."""
    ki: float
    """K_i (N m/(rad s))."""
    kd: float
    """K_d (N m s/rad)."""


@dataclass(frozen=True)
class Robot:
    """What every robot has; a robot is a :class:`PointMassRobot` or a :class:`RigidBodyRobot`."""

    model: ClassVar[str]
    """The file's ``robot.model``, for records and messages (code chooses by type)."""
    degrees_of_freedom: ClassVar[int]
    """Of the end-effector: 2 for a point mass, 3 for a rigid body."""

    name: str
    """``robot.name``."""
    description: str
    """``robot.description``."""
    gravity: Point
    """``(g_x, g_y)`` (m/s^2)."""
    cables: "PointMassCables | RigidBodyCables"
    """``[cables]``, of the model's type."""
    winches: Winches
    controller: Controller | None
    """The file's ``[controller]``, None where it gives none (:func:`cdpr.pid_tuning.pid_settings`)."""

    if TYPE_CHECKING:
        # every model has these, a rigid body's carriages as a field, the rest as properties (a dataclass
        # field cannot override a property of its base): declared here for the type checker only
        @property
        def initial_position(self) -> Point: ...

        @property
        def carriages(self) -> "tuple[Carriage, ...]": ...

    @property
    def cable_count(self) -> int:
        """``n``, the number of cables."""
        return len(self.cables.anchors)

    @property
    def routing(self) -> str:
        """How the cables leave the frame, one of :data:`ROUTINGS`: over passive carriages where the robot
        has them (paper B's novel scheme), from fixed anchors otherwise (paper A's, paper B's conventional)."""
        return ROUTINGS[1] if self.carriages else ROUTINGS[0]

    @property
    def tension_range(self) -> tuple[float, float]:
        """``(T_min, T_max)`` (N): the tensions a cable may hold at rest, its bounds within those the torque
        bounds give through the drum (``T = tau / r`` at rest); infinite where neither pair bounds it."""
        r = self.winches.drum_radius
        return (max(self.cables.tension_min, self.winches.torque_min / r),
                min(self.cables.tension_max, self.winches.torque_max / r))


@dataclass(frozen=True)
class PointMassEndEffector:
    """A point mass's ``[end_effector]``."""

    mass: float
    """m (kg)."""
    initial_position: Point
    """Where it starts, ``(x, y)`` (m)."""


@dataclass(frozen=True)
class PointMassCables:
    """A point mass's ``[cables]``: rigid cables from fixed anchors."""

    anchors: tuple[Point, ...]
    """A_i (m), one per cable."""
    tension_min: float
    """Lowest cable tension (N); -inf where the file gives none (a point mass's is optional)."""
    tension_max: float
    """Highest cable tension (N); +inf where the file gives none."""


@dataclass(frozen=True)
class PointMassRobot(Robot):
    """``robot.model = "point_mass"`` (paper A): a point end-effector on 3 to 8 rigid cables from fixed
    anchors. Its torque bounds are required, its tension bounds optional."""

    model: ClassVar[str] = "point_mass"
    degrees_of_freedom: ClassVar[int] = 2

    end_effector: PointMassEndEffector
    cables: PointMassCables

    @property
    def initial_position(self) -> Point:
        """``(x, y)`` (m) where the end-effector starts."""
        return self.end_effector.initial_position

    @property
    def carriages(self) -> tuple[()]:
        """None: a point mass's cables leave fixed anchors."""
        return ()


@dataclass(frozen=True)
class Frame:
    """A rigid body's ``[frame]``; the origin is the middle of its lower edge."""

    width: float
    """W (m)."""
    height: float
    """H (m)."""


@dataclass(frozen=True)
class RigidBodyEndEffector:
    """A rigid body's ``[end_effector]``: a rectangle about its centre of mass."""

    mass: float
    """m_e (kg)."""
    inertia: float
    """I_e (kg m^2), about the centre of mass."""
    width: float
    """w (m)."""
    height: float
    """h (m)."""
    initial_pose: tuple[float, float, float]
    """Where it starts, ``(x, y, delta)`` (m, m, rad)."""


@dataclass(frozen=True)
class Carriage:
    """One ``[[carriages]]`` table: a passive carriage along a horizontal guide."""

    name: str
    """``name``, distinct among the carriages (``cables.carriage`` refers to it)."""
    guide_y: float
    """Height of the guide (m)."""
    mass: float
    """m_c (kg)."""
    damping: float
    """Viscous friction b_c (N s/m)."""
    travel: tuple[float, float]
    """``(min, max)`` (m): the limits of the carriage position ``x_c`` along the guide."""


@dataclass(frozen=True)
class RigidBodyCables:
    """A rigid body's ``[cables]``. The routing fields are empty (``()``, None) on fixed anchors."""

    anchors: tuple[Point, ...]
    """A_i (m), the proximal anchors, one per cable: where a cable leaves the frame, the file's
    ``cables.anchors`` (fixed anchors) or its ``cables.winches`` (cables over carriages)."""
    distal_anchors: tuple[Point, ...]
    """b_i (m, end-effector frame), one per cable."""
    tension_min: float
    """Lowest cable tension (N), required."""
    tension_max: float
    """Highest cable tension (N), required."""
    axial_stiffness: float | None
    """EA (N) of elastic cables; None where the file gives no elastic cable."""
    axial_damping: float | None
    """Axial damping (N s/m) of elastic cables; None with ``axial_stiffness``."""
    carriage: tuple[int, ...]
    """Per cable, the index in :attr:`RigidBodyRobot.carriages` of the carriage it runs over (the file
    names it); ``()`` on fixed anchors."""
    pulley_offsets: tuple[Point, ...]
    """v_ci (m) per cable, from the carriage point ``(x_c, guide_y)`` to the pulley centre; ``()`` on
    fixed anchors."""
    pulley_radius: float | None
    """r_p (m) of every pulley; None on fixed anchors."""


@dataclass(frozen=True)
class RigidBodyRobot(Robot):
    """``robot.model = "rigid_body"`` (paper B): a rectangular end-effector on 4 to 8 cables, from fixed
    anchors (``carriages`` empty, paper B's conventional robot) or over pulleys on passive carriages.

    One type for both routings, not two: the generalized coordinates are the pose and one position per
    carriage, and every use of a robot (its model :func:`cdpr.rigid_body.model.rigid_body_model`, the
    statics, the FMUs built for ``k`` carriages) takes ``k = 0`` as the case it is, fixed anchors being
    cables whose pulley never moves. Two types would split each of those in two for no difference in the
    equations; where the routing matters, ``carriages`` says it (:attr:`Robot.routing`). Its tension bounds are
    required, its torque bounds optional.
    """

    model: ClassVar[str] = "rigid_body"
    degrees_of_freedom: ClassVar[int] = 3

    frame: Frame
    end_effector: RigidBodyEndEffector
    carriages: tuple[Carriage, ...]
    """In the order of their coordinates in ``q = (x, y, delta, x_c1, ...)``; empty on fixed anchors."""
    cables: RigidBodyCables

    @property
    def initial_position(self) -> Point:
        """``(x, y)`` (m) where the end-effector starts."""
        return self.end_effector.initial_pose[:2]


AnyRobot = PointMassRobot | RigidBodyRobot    # a robot of either model, what load_robot returns
MODELS = {kind.model: kind for kind in (PointMassRobot, RigidBodyRobot)}   # robot.model -> its type
_ModelRobot = TypeVar("_ModelRobot", PointMassRobot, RigidBodyRobot)


def bundled_robots() -> list[str]:
    """Names of the robot descriptions shipped with the library."""
    return sorted(p.stem for p in ROBOTS_DIR.glob("*.toml"))


def robot_path(name_or_path: str | os.PathLike[str]) -> Path:
    """Resolve a bundled robot name or a file path to an existing file path."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists():
        if not candidate.is_file():
            raise RobotError(f"{candidate}: no such robot file")
        return candidate
    bundled = ROBOTS_DIR / f"{name_or_path}.toml"
    if not bundled.is_file():
        raise RobotError(
            f"unknown robot {name_or_path!r}: not a file and not one of the bundled robots "
            f"{', '.join(bundled_robots())}")
    return bundled


def load_robot(name_or_path: str | os.PathLike[str]) -> AnyRobot:
    """Load and check a robot description.

    Parameters
    ----------
    name_or_path : str or path-like
        A bundled robot name (see :func:`bundled_robots`) or a path to a TOML file.

    Returns
    -------
    PointMassRobot or RigidBodyRobot
        As ``robot.model`` says; every value in SI units, as the fields' docstrings state. A bound the
        file leaves out is no bound: ``-inf`` for a minimum, ``+inf`` for a maximum. The point mass needs
        its torque bounds, the rigid body its tension bounds; the other pair is optional.
        ``winches.drum_radius`` is one radius (m) even where the file lists one per cable. ``controller``
        is the file's ``[controller]`` (checked: ``tension_offset`` within :attr:`Robot.tension_range`,
        ``phase_margin`` below pi), None without one; a file without one must have the same motor on
        every cable, for which :func:`cdpr.pid_tuning.pid_settings` designs the gains.

    Raises
    ------
    RobotError
        When a field is missing, mistyped, unphysical or unknown; the message names the file and field.
    """
    path = robot_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RobotError(f"{path}: not valid TOML: {exc}") from None
    field = _FieldReader(path, data)
    model = field.choice("robot.model", tuple(MODELS))
    robot: AnyRobot
    if MODELS[model] is PointMassRobot:
        robot, kind = _point_mass_robot(path, field), "a point_mass robot"
    else:
        robot = _rigid_body_robot(path, field)
        kind = f"a rigid_body robot with {'carriages' if robot.carriages else 'fixed anchors'}"
    field.refuse_unread(kind)
    return robot


def _points(points: list[list[float]]) -> tuple[Point, ...]:
    return tuple((x, y) for x, y in points)


def _pair(values: list[float]) -> Point:
    """``(x, y)`` of a vector the reader checked to hold two numbers."""
    x, y = values
    return x, y


def _point_mass_robot(path: Path, field: "_FieldReader") -> PointMassRobot:
    for key in ("cables.axial_stiffness", "cables.axial_damping"):
        if field.has(key):
            field.refuse(key, "a point_mass robot's cables are rigid (its dynamics, paper A eq. 1-4, eliminate "
                              "the tensions of inextensible cables): elastic cables need robot.model = 'rigid_body'")
    anchors = _cable_points(field, "cables.anchors", PointMassRobot)
    n = len(anchors)
    name, description = field.text("robot.name"), field.text("robot.description")
    gravity = _pair(field.vector("robot.gravity", 2))
    end_effector = PointMassEndEffector(mass=field.positive("end_effector.mass"),
                                        initial_position=_pair(field.vector("end_effector.initial_position", 2)))
    winches = Winches(inertia=tuple(field.positive_list("winches.inertia", n)),
                      damping=tuple(field.nonnegative_list("winches.damping", n)),
                      drum_radius=field.drum_radius("winches.drum_radius", n),
                      **_bounds(field, "winches.torque", field.number, field.number, required=True))
    cables = PointMassCables(anchors=_points(anchors),
                             **_bounds(field, "cables.tension", field.nonnegative, field.positive, required=False))
    _check_span_plane(path, anchors, "cables.anchors")
    robot = PointMassRobot(name=name, description=description, gravity=gravity, winches=winches, controller=None,
                           end_effector=end_effector, cables=cables)
    return _with_controller(field, robot)


def _cable_points(field: "_FieldReader", dotted: str, kind: type[Robot]) -> list[list[float]]:
    """The points of ``dotted``, one per cable, checked to be DOF + 1 to :data:`MAX_CABLES` of them."""
    points = field.points(dotted)
    fewest = kind.degrees_of_freedom + 1
    if not fewest <= len(points) <= MAX_CABLES:
        field.refuse(dotted, f"{len(points)} points, one per cable: a {kind.model} robot needs {fewest} to "
                             f"{MAX_CABLES} cables (at least DOF + 1 = {fewest} to hold it; the components take "
                             f"at most {MAX_CABLES})")
    return points


def _bounds(field: "_FieldReader", prefix: str, read_min: Callable[[str], float], read_max: Callable[[str], float],
            required: bool) -> dict[str, float]:
    """``{name_min, name_max}`` of ``prefix`` (``"winches.torque"``): read, or +-inf where optional and absent."""
    low_key, high_key = f"{prefix}_min", f"{prefix}_max"
    low = read_min(low_key) if required or field.has(low_key) else -math.inf
    high = read_max(high_key) if required or field.has(high_key) else math.inf
    if not low < high:
        raise RobotError(f"{field.path}: {low_key} = {low} must be below {high_key} = {high}")
    name = prefix.rpartition(".")[2]
    return {f"{name}_min": low, f"{name}_max": high}


def _check_span_plane(path: Path, points: list[list[float]], what: str) -> None:
    (x0, y0) = points[0]
    size = max(math.hypot(x - x0, y - y0) for x, y in points)
    area2 = max(abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0))
                for x1, y1 in points for x2, y2 in points)
    if size == 0.0 or area2 <= 1e-9 * size * size:
        raise RobotError(f"{path}: {what} = {points} are collinear and do not span the plane")


def _with_controller(field: "_FieldReader", robot: _ModelRobot) -> _ModelRobot:
    """``robot`` with the file's ``[controller]``, checked: the tension offset within
    :attr:`Robot.tension_range`, the phase margin below pi. Without one the file must have one motor,
    the one :func:`cdpr.pid_tuning.pid_settings` designs the gains for."""
    low, high = robot.tension_range
    if not low < high:
        raise RobotError(f"{field.path}: cables.tension_min/max and winches.torque_min/max over "
                         f"winches.drum_radius leave no tension at rest (within both: [{low}, {high}] N)")
    if not field.has("controller"):
        inertia, damping = list(robot.winches.inertia), list(robot.winches.damping)
        if len(set(inertia)) > 1 or len(set(damping)) > 1:
            raise RobotError(f"{field.path}: missing section [controller]: its gains are derived for one motor "
                             f"(eq. 21) and winches.inertia = {inertia}, winches.damping = {damping} differ "
                             f"between cables")
        return robot
    controller = Controller(
        tension_offset=field.positive("controller.tension_offset"),
        crossover_frequency=field.positive("controller.crossover_frequency"),
        phase_margin=field.positive("controller.phase_margin"),
        kp=field.nonnegative("controller.kp"),
        ki=field.nonnegative("controller.ki"),
        kd=field.nonnegative("controller.kd"),
    )
    if not low <= controller.tension_offset <= high:
        field._fail("controller.tension_offset", controller.tension_offset,
                    f"within the tensions at rest [{low}, {high}] N (cables.tension_min/max within "
                    f"winches.torque_min/max over winches.drum_radius)")
    if not controller.phase_margin < math.pi:
        field._fail("controller.phase_margin", controller.phase_margin, "below pi (radians)")
    return replace(robot, controller=controller)


def _rigid_body_robot(path: Path, field: "_FieldReader") -> RigidBodyRobot:
    """Check a ``robot.model = "rigid_body"`` description (paper B's robots) and return it
    (:class:`RigidBodyRobot`, whose fields say what each value is)."""
    frame = Frame(width=field.positive("frame.width"), height=field.positive("frame.height"))
    # the keyword arguments of RigidBodyEndEffector and of RigidBodyCables, values of several types
    end_effector: dict[str, Any] = {
        "mass": field.positive("end_effector.mass"),
        "inertia": field.positive("end_effector.inertia"),
        "width": field.positive("end_effector.width"),
        "height": field.positive("end_effector.height"),
        "initial_pose": field.vector("end_effector.initial_pose", 3),
    }
    distal_anchors = _cable_points(field, "cables.distal_anchors", RigidBodyRobot)
    n = len(distal_anchors)
    half_width, half_height = 0.5 * end_effector["width"], 0.5 * end_effector["height"]
    for i, (bx, by) in enumerate(distal_anchors):
        if abs(bx) > half_width * (1 + 1e-9) or abs(by) > half_height * (1 + 1e-9):
            field._fail(f"cables.distal_anchors[{i}]", [bx, by],
                        "on the end-effector (|x| <= end_effector.width/2, |y| <= end_effector.height/2)")
    cables: dict[str, Any] = {
        "distal_anchors": _points(distal_anchors),
        **_bounds(field, "cables.tension", field.nonnegative, field.positive, required=True),
        "axial_stiffness": None,
        "axial_damping": None,
        "carriage": (),
        "pulley_offsets": (),
        "pulley_radius": None,
    }
    if field.has("cables.axial_stiffness") or field.has("cables.axial_damping"):
        cables["axial_stiffness"] = field.positive("cables.axial_stiffness")
        cables["axial_damping"] = field.nonnegative("cables.axial_damping")
    fixed, carried = field.has("cables.anchors"), field.has("carriages") or field.has("cables.carriage")
    if fixed and carried:
        raise RobotError(f"{path}: cables.anchors and [[carriages]] are both given: a rigid_body robot's cables "
                         f"leave fixed anchors (cables.anchors) or pulleys on passive carriages ([[carriages]], "
                         f"cables.carriage), not both")
    if not (fixed or carried):
        raise RobotError(f"{path}: missing field cables.anchors (fixed anchors), or [[carriages]] with "
                         f"cables.carriage (cables over passive carriages)")
    carriages: tuple[Carriage, ...]
    if carried:
        carriages = tuple(_carriage(reader, frame) for reader in field.tables("carriages"))
        cables.update(_carriage_cables(path, field, carriages, frame, end_effector, distal_anchors))
        # the cables leave the pulleys: with every guide at one height they all pull along one line
        _check_span_plane(path, [[0.5 * sum(carriages[k].travel) + vx, carriages[k].guide_y + vy]
                                 for k, (vx, vy) in zip(cables["carriage"], cables["pulley_offsets"])],
                          "the pulley centres (carriages[].guide_y + cables.pulley_offsets, carriages "
                          "at mid-travel)")
    else:
        carriages = ()
        anchors = _points_in_frame(field, "cables.anchors", n, frame)
        cables["anchors"] = _points(anchors)
        _check_span_plane(path, anchors, "cables.anchors")
    winches = Winches(inertia=tuple(field.positive_list("winches.inertia", n)),
                      damping=tuple(field.nonnegative_list("winches.damping", n)),
                      drum_radius=field.drum_radius("winches.drum_radius", n),
                      **_bounds(field, "winches.torque", field.number, field.number, required=False))
    robot = RigidBodyRobot(
        name=field.text("robot.name"), description=field.text("robot.description"),
        gravity=_pair(field.vector("robot.gravity", 2)), winches=winches, controller=None, frame=frame,
        end_effector=RigidBodyEndEffector(**{**end_effector, "initial_pose": tuple(end_effector["initial_pose"])}),
        carriages=carriages, cables=RigidBodyCables(**cables))
    return _with_controller(field, robot)


def _carriage(field: "_FieldReader", frame: Frame) -> Carriage:
    name, guide_y = field.text("name"), field.number("guide_y")
    mass, damping, travel = field.positive("mass"), field.nonnegative("damping"), field.interval("travel")
    if not 0.0 <= guide_y <= frame.height:
        field._fail("guide_y", guide_y, f"within the frame [0, frame.height = {frame.height}]")
    if max(abs(x) for x in travel) > 0.5 * frame.width:
        field._fail("travel", travel, f"within the frame (|x| <= frame.width/2 = {0.5 * frame.width})")
    return Carriage(name=name, guide_y=guide_y, mass=mass, damping=damping, travel=_pair(travel))


def _carriage_cables(path: Path, field: "_FieldReader", carriages: tuple[Carriage, ...], frame: Frame,
                     end_effector: dict[str, Any], distal_anchors: list[list[float]]) -> dict[str, Any]:
    """Routing of cables over carriage pulleys, checked so that eq. (6) holds over the whole travel:
    the run from the winch is horizontal, tangent to the pulley on the side away from the
    end-effector (at its initial pose), and never passes the winch."""
    n = len(distal_anchors)
    _, y0, delta0 = end_effector["initial_pose"]
    names = [c.name for c in carriages]
    if len(set(names)) != len(names):
        raise RobotError(f"{path}: carriages[].name = {names!r} must be distinct names")
    carriage_names = field.texts("cables.carriage", n)
    for i, name in enumerate(carriage_names):
        if name not in names:
            field._fail(f"cables.carriage[{i}]", name, f"one of the carriages {names}")
    carriage = [names.index(name) for name in carriage_names]
    for k, name in enumerate(names):
        if carriage.count(k) < 2:
            raise RobotError(f"{path}: cables.carriage = {carriage_names!r}: carriage {name!r} carries "
                             f"{carriage.count(k)} cable(s); it needs at least 2 to be held along its guide")
    winches = _points_in_frame(field, "cables.winches", n, frame)
    offsets = field.points("cables.pulley_offsets")
    if len(offsets) != n:
        field._fail("cables.pulley_offsets", offsets, f"a list of {n} [x, y] offsets, one per cable")
    radius = field.positive("cables.pulley_radius")
    for i, ((ax, ay), (vx, vy), k) in enumerate(zip(winches, offsets, carriage)):
        pulley_y = carriages[k].guide_y + vy
        if abs(abs(ay - pulley_y) - radius) > 1e-9 * max(1.0, frame.height):
            raise RobotError(
                f"{path}: cables.winches[{i}] at y = {ay} m is not tangent to its pulley (centre "
                f"y = carriages[{k}].guide_y + cables.pulley_offsets[{i}][1] = {pulley_y} m, "
                f"cables.pulley_radius = {radius} m): the run along the guide must be horizontal")
        bx, by = distal_anchors[i]
        anchor_y = y0 + math.sin(delta0) * bx + math.cos(delta0) * by
        if (ay - pulley_y) * (anchor_y - pulley_y) >= 0.0:
            raise RobotError(
                f"{path}: cables.winches[{i}] at y = {ay} m runs onto its pulley (centre "
                f"y = {pulley_y} m) on the end-effector's side (distal anchor at y = {anchor_y:.6g} m at "
                f"end_effector.initial_pose): the run must touch the pulley on the far side")
        gaps = [x + vx - ax for x in carriages[k].travel]
        if gaps[0] * gaps[1] <= 0.0 or min(abs(g) for g in gaps) <= radius:
            raise RobotError(
                f"{path}: over carriages[{k}].travel = {list(carriages[k].travel)} m the pulley of cable "
                f"{i + 1} (offset {vx} m) reaches its winch at x = {ax} m (cables.winches[{i}])")
    return {"carriage": tuple(carriage), "anchors": _points(winches), "pulley_offsets": _points(offsets),
            "pulley_radius": radius}


def _points_in_frame(field: "_FieldReader", dotted: str, n: int, frame: Frame) -> list[list[float]]:
    points = field.points(dotted)
    if len(points) != n:
        field._fail(dotted, points, f"a list of {n} [x, y] points, one per cable")
    tolerance = 1e-9 * max(frame.width, frame.height)
    for i, (x, y) in enumerate(points):
        if abs(x) > 0.5 * frame.width + tolerance or not -tolerance <= y <= frame.height + tolerance:
            field._fail(f"{dotted}[{i}]", [x, y], f"within the frame (|x| <= frame.width/2 = "
                        f"{0.5 * frame.width}, 0 <= y <= frame.height = {frame.height})")
    return points


class _FieldReader:
    """Reads dotted fields from parsed TOML, raising :class:`RobotError` that names the field.

    ``prefix`` names the table ``data`` sits in (``"carriages[1]."`` for an array-of-tables entry).
    Every key read, and each table above it, is recorded in ``read`` (shared with the readers of
    :meth:`tables`), so that :meth:`refuse_unread` finds the keys no field asked for.
    """

    def __init__(self, path: Path, data: dict[str, Any], prefix: str = "", read: set[str] | None = None) -> None:
        self.path, self.data, self.prefix = path, data, prefix
        self.read = set() if read is None else read

    def _lookup(self, dotted: str) -> Any:
        """The value at ``dotted``, or None where the file has no such key (TOML has no null)."""
        node = self.data
        for key in dotted.split("."):
            if not isinstance(node, dict) or key not in node:
                return None
            node = node[key]
        return node

    def _get(self, dotted: str) -> Any:
        value = self._lookup(dotted)
        if value is None:
            raise RobotError(f"{self.path}: missing field {self.prefix}{dotted}{self._misspelt(dotted)}")
        keys = f"{self.prefix}{dotted}".split(".")
        self.read.update(".".join(keys[:k]) for k in range(1, len(keys) + 1))
        return value

    def _misspelt(self, dotted: str) -> str:
        """`` (is X a misspelling?)`` when the table of a missing key holds a key of nearly its name."""
        table, _, key = dotted.rpartition(".")
        node = self._lookup(table) if table else self.data
        close = difflib.get_close_matches(key, list(node), n=1, cutoff=0.8) if isinstance(node, dict) else []
        return f" (is {self.prefix}{table + '.' if table else ''}{close[0]} a misspelling?)" if close else ""

    def _fail(self, dotted: str, value: object, expected: str) -> NoReturn:
        raise RobotError(f"{self.path}: {self.prefix}{dotted} = {value!r} must be {expected}")

    def refuse(self, dotted: str, why: str) -> NoReturn:
        """Refuse the value the file gives at ``dotted``: ``<file>: <key> = <value>: <why>``."""
        raise RobotError(f"{self.path}: {self.prefix}{dotted} = {self._lookup(dotted)!r}: {why}")

    def refuse_unread(self, kind: str) -> None:
        """Refuse the first key of the file, in file order, that no field read: it is not one of ``kind``'s."""
        key = _first_unread(self.data, "", self.read)
        if key is not None:
            raise RobotError(f"{self.path}: unknown key {key} (not a field of {kind})")

    def has(self, dotted: str) -> bool:
        return self._lookup(dotted) is not None

    def tables(self, dotted: str) -> "list[_FieldReader]":
        """Readers for the entries of an array of tables (``[[dotted]]``), in file order."""
        value = self._get(dotted)
        if not isinstance(value, list) or not value or not all(isinstance(t, dict) for t in value):
            self._fail(dotted, value, "an array of tables [[...]]")
        return [_FieldReader(self.path, t, f"{self.prefix}{dotted}[{i}].", self.read) for i, t in enumerate(value)]

    def choice(self, dotted: str, options: Sequence[str]) -> str:
        value = self.text(dotted)
        if value not in options:
            self._fail(dotted, value, f"one of {', '.join(map(repr, options))}")
        return value

    def texts(self, dotted: str, length: int) -> list[str]:
        value = self._get(dotted)
        if (not isinstance(value, list) or len(value) != length
                or not all(isinstance(v, str) for v in value)):
            self._fail(dotted, value, f"a list of {length} strings")
        return value

    def nonnegative(self, dotted: str) -> float:
        value = self.number(dotted)
        if value < 0.0:
            self._fail(dotted, value, ">= 0")
        return value

    def interval(self, dotted: str) -> list[float]:
        low, high = self.vector(dotted, 2)
        if not low < high:
            self._fail(dotted, [low, high], "an interval [min, max] with min < max")
        return [low, high]

    def text(self, dotted: str) -> str:
        value = self._get(dotted)
        if not isinstance(value, str):
            self._fail(dotted, value, "a string")
        return value

    def number(self, dotted: str, value: object = None) -> float:
        value = self._get(dotted) if value is None else value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self._fail(dotted, value, "a finite number")
        return float(value)

    def positive(self, dotted: str) -> float:
        value = self.number(dotted)
        if value <= 0.0:
            self._fail(dotted, value, "> 0")
        return value

    def drum_radius(self, dotted: str, length: int) -> float:
        """One radius (m, > 0), given once or once per cable: the models have one drum radius."""
        if not isinstance(self._get(dotted), list):
            return self.positive(dotted)
        radii = self.positive_list(dotted, length)
        if len(set(radii)) > 1:
            self._fail(dotted, radii, "the same for every cable (the models use one drum radius r)")
        return radii[0]

    def vector(self, dotted: str, length: int) -> list[float]:
        value = self._get(dotted)
        if not isinstance(value, list) or len(value) != length:
            self._fail(dotted, value, f"a list of {length} numbers")
        return [self.number(dotted, v) for v in value]

    def positive_list(self, dotted: str, length: int) -> list[float]:
        values = self.vector(dotted, length)
        if min(values) <= 0.0:
            self._fail(dotted, values, "all > 0")
        return values

    def nonnegative_list(self, dotted: str, length: int) -> list[float]:
        values = self.vector(dotted, length)
        if min(values) < 0.0:
            self._fail(dotted, values, "all >= 0")
        return values

    def points(self, dotted: str) -> list[list[float]]:
        value = self._get(dotted)
        if not isinstance(value, list) or not value:
            self._fail(dotted, value, "a list of [x, y] points")
        return [self._point(dotted, i, p) for i, p in enumerate(value)]

    def _point(self, dotted: str, index: int, point: object) -> list[float]:
        if not isinstance(point, list) or len(point) != 2:
            self._fail(f"{dotted}[{index}]", point, "an [x, y] point")
        return [self.number(f"{dotted}[{index}]", v) for v in point]


def _first_unread(node: dict[str, Any], prefix: str, read: set[str]) -> str | None:
    """The first key under the table ``node`` (named by ``prefix``) that is not in ``read``, or None."""
    for key, value in node.items():
        dotted = f"{prefix}{key}"
        if dotted not in read:
            return dotted
        if isinstance(value, dict):
            entries = [(f"{dotted}.", value)]
        elif isinstance(value, list) and value and all(isinstance(t, dict) for t in value):
            entries = [(f"{dotted}[{i}].", t) for i, t in enumerate(value)]
        else:
            continue
        for entry_prefix, table in entries:
            unread = _first_unread(table, entry_prefix, read)
            if unread is not None:
                return unread
    return None
