"""Robot descriptions: TOML files loaded into plain dictionaries, checked field by field.

A robot is data. The bundled files live in ``cdpr/robots/``; a user's robot is another file of the
same shape. :func:`load_robot` takes a bundled name (``"paperA"``) or a path. Two models exist:
``robot.model = "point_mass"`` (paper A) and ``robot.model = "carriage"`` (paper B: a rectangular
end-effector on cables over passive carriages, or from fixed anchors for the conventional scheme).
"""
import math
import os
import tomllib
from pathlib import Path
from typing import Any

from cdpr.errors import CDPRError

ROBOTS_DIR = Path(__file__).parent / "robots"

Robot = dict[str, Any]   # a checked robot description, as load_robot returns it


class RobotError(CDPRError, ValueError):
    """A robot description is incomplete or unphysical; the message names the file and field."""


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


def load_robot(name_or_path: str | os.PathLike[str]) -> Robot:
    """Load and check a robot description.

    Parameters
    ----------
    name_or_path : str or path-like
        A bundled robot name (see :func:`bundled_robots`) or a path to a TOML file.

    Returns
    -------
    dict
        For ``robot.model = "point_mass"``: ``name``, ``description``, ``model``, ``mass`` (kg),
        ``anchors`` (list of ``[x, y]`` in m), ``inertia`` (kg m², per winch), ``damping``
        (N m s, per winch), ``drum_radius`` (m), ``torque_min`` and ``torque_max`` (N m),
        ``gravity`` (m/s²), ``initial_position`` (m).
        For ``robot.model = "carriage"``: the dictionary described in :func:`_carriage_robot`.

    Raises
    ------
    RobotError
        When a field is missing, mistyped or unphysical; the message names the file and field.
    """
    path = robot_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RobotError(f"{path}: not valid TOML: {exc}") from None
    field = _FieldReader(path, data)
    model = field.text("robot.model")
    if model == "carriage":
        return _carriage_robot(path, field)
    if model != "point_mass":
        raise RobotError(f"{path}: robot.model = {model!r} is not supported here "
                         f"(expected 'point_mass' or 'carriage')")
    anchors = field.points("cables.anchors")
    n = len(anchors)
    robot = {
        "name": field.text("robot.name"),
        "description": field.text("robot.description"),
        "model": model,
        "gravity": field.vector("robot.gravity", 2),
        "mass": field.positive("end_effector.mass"),
        "initial_position": field.vector("end_effector.initial_position", 2),
        "inertia": field.positive_list("winches.inertia", n),
        "damping": field.nonnegative_list("winches.damping", n),
        "drum_radius": field.positive("winches.drum_radius"),
        "torque_min": field.number("winches.torque_min"),
        "torque_max": field.number("winches.torque_max"),
        "anchors": anchors,
    }
    if not robot["torque_min"] < robot["torque_max"]:
        raise RobotError(f"{path}: winches.torque_min = {robot['torque_min']} must be below "
                         f"winches.torque_max = {robot['torque_max']}")
    _check_anchors_span_plane(path, anchors)
    return robot


def _check_anchors_span_plane(path, anchors, what="cables.anchors"):
    if len(anchors) < 3:
        raise RobotError(f"{path}: cables.anchors has {len(anchors)} anchors; a planar point mass needs at least 3")
    (x0, y0) = anchors[0]
    size = max(math.hypot(x - x0, y - y0) for x, y in anchors)
    area2 = max(abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0))
                for x1, y1 in anchors for x2, y2 in anchors)
    if size == 0.0 or area2 <= 1e-9 * size * size:
        raise RobotError(f"{path}: {what} {anchors} are collinear and do not span the plane")


SCHEMES = ("passive_carriages", "conventional")


def _carriage_robot(path, field):
    """Check a ``robot.model = "carriage"`` description (paper B) and return it as a dict.

    The sections mirror the TOML file (SI units throughout):

    - ``name``, ``description``, ``model`` (``"carriage"``), ``scheme`` (one of :data:`SCHEMES`),
      ``gravity`` (m/s²);
    - ``frame``: ``width`` W and ``height`` H (m); the origin is the middle of the lower edge;
    - ``end_effector``: ``mass`` (kg), ``inertia`` (kg m²), ``width``, ``height`` (m),
      ``initial_pose`` ``[x, y, delta]`` (m, m, rad);
    - ``carriages``: one dict per ``[[carriages]]`` table, in the order of their coordinates in ``q``:
      ``name``, ``guide_y`` (m), ``mass`` (kg), ``damping`` (N s/m), ``travel`` ``[min, max]`` (m,
      limits of the carriage position); empty for the conventional scheme;
    - ``cables``: ``distal_anchors`` b_i (m, end-effector frame), ``tension_min`` and ``tension_max``
      (N), ``axial_stiffness`` EA (N) and ``axial_damping`` (N s/m), both None when the file gives no
      elastic cable; for passive carriages also ``carriage`` (index into ``carriages``), ``winches``
      A_i (m), ``pulley_offsets`` v_ci (m, from the carriage point ``(x_c, guide_y)`` to the pulley
      centre) and ``pulley_radius`` r_p (m); for the conventional scheme ``anchors`` (m, fixed);
    - ``winches``: ``inertia`` J (kg m²) and ``damping`` b_m (N m s) per winch, ``drum_radius`` r_w (m);
    - ``controller``: ``tension_offset`` T_o* (N), ``crossover_frequency`` omega_c (rad/s),
      ``phase_margin`` phi_m (rad), ``kp`` (N m/rad), ``ki`` (N m/(rad s)), ``kd`` (N m s/rad).
    """
    scheme = field.text("robot.scheme")
    if scheme not in SCHEMES:
        field._fail("robot.scheme", scheme, f"one of {', '.join(SCHEMES)}")
    frame = {"width": field.positive("frame.width"), "height": field.positive("frame.height")}
    end_effector = {
        "mass": field.positive("end_effector.mass"),
        "inertia": field.positive("end_effector.inertia"),
        "width": field.positive("end_effector.width"),
        "height": field.positive("end_effector.height"),
        "initial_pose": field.vector("end_effector.initial_pose", 3),
    }
    distal_anchors = field.points("cables.distal_anchors")
    n = len(distal_anchors)
    if n < 4:
        raise RobotError(f"{path}: cables.distal_anchors has {n} anchors; a planar rigid body needs "
                         f"at least 4 cables to be fully constrained")
    half_width, half_height = 0.5 * end_effector["width"], 0.5 * end_effector["height"]
    for i, (bx, by) in enumerate(distal_anchors):
        if abs(bx) > half_width * (1 + 1e-9) or abs(by) > half_height * (1 + 1e-9):
            field._fail(f"cables.distal_anchors[{i}]", [bx, by],
                        "on the end-effector (|x| <= end_effector.width/2, |y| <= end_effector.height/2)")
    cables = {
        "distal_anchors": distal_anchors,
        "tension_min": field.nonnegative("cables.tension_min"),
        "tension_max": field.positive("cables.tension_max"),
        "axial_stiffness": None,
        "axial_damping": None,
    }
    if not cables["tension_min"] < cables["tension_max"]:
        raise RobotError(f"{path}: cables.tension_min = {cables['tension_min']} must be below "
                         f"cables.tension_max = {cables['tension_max']}")
    if field.has("cables.axial_stiffness") or field.has("cables.axial_damping"):
        cables["axial_stiffness"] = field.positive("cables.axial_stiffness")
        cables["axial_damping"] = field.nonnegative("cables.axial_damping")
    if scheme == "passive_carriages":
        carriages = [_carriage(reader, frame) for reader in field.tables("carriages")]
        cables.update(_carriage_cables(path, field, carriages, frame, end_effector, distal_anchors))
        # the cables leave the pulleys: with every guide at one height they all pull along one line
        _check_anchors_span_plane(path, [[0.5 * sum(carriages[k]["travel"]) + vx, carriages[k]["guide_y"] + vy]
                                         for k, (vx, vy) in zip(cables["carriage"], cables["pulley_offsets"])],
                                  "the pulley centres (carriages[].guide_y + cables.pulley_offsets, carriages "
                                  "at mid-travel)")
    else:
        if field.has("carriages"):
            raise RobotError(f"{path}: carriages are given but robot.scheme = 'conventional' "
                             f"has fixed anchors (use 'passive_carriages')")
        carriages = []
        cables["anchors"] = _points_in_frame(field, "cables.anchors", n, frame)
        _check_anchors_span_plane(path, cables["anchors"])
    controller = {
        "tension_offset": field.positive("controller.tension_offset"),
        "crossover_frequency": field.positive("controller.crossover_frequency"),
        "phase_margin": field.positive("controller.phase_margin"),
        "kp": field.nonnegative("controller.kp"),
        "ki": field.nonnegative("controller.ki"),
        "kd": field.nonnegative("controller.kd"),
    }
    if not cables["tension_min"] <= controller["tension_offset"] <= cables["tension_max"]:
        field._fail("controller.tension_offset", controller["tension_offset"],
                    f"within [cables.tension_min, cables.tension_max] = "
                    f"[{cables['tension_min']}, {cables['tension_max']}]")
    if not controller["phase_margin"] < math.pi:
        field._fail("controller.phase_margin", controller["phase_margin"], "below pi (radians)")
    return {
        "name": field.text("robot.name"),
        "description": field.text("robot.description"),
        "model": "carriage",
        "scheme": scheme,
        "gravity": field.vector("robot.gravity", 2),
        "frame": frame,
        "end_effector": end_effector,
        "carriages": carriages,
        "cables": cables,
        "winches": {
            "inertia": field.positive_list("winches.inertia", n),
            "damping": field.nonnegative_list("winches.damping", n),
            "drum_radius": field.positive("winches.drum_radius"),
        },
        "controller": controller,
    }


def _carriage(field, frame):
    carriage = {
        "name": field.text("name"),
        "guide_y": field.number("guide_y"),
        "mass": field.positive("mass"),
        "damping": field.nonnegative("damping"),
        "travel": field.interval("travel"),
    }
    if not 0.0 <= carriage["guide_y"] <= frame["height"]:
        field._fail("guide_y", carriage["guide_y"], f"within the frame [0, frame.height = {frame['height']}]")
    if max(abs(x) for x in carriage["travel"]) > 0.5 * frame["width"]:
        field._fail("travel", carriage["travel"],
                    f"within the frame (|x| <= frame.width/2 = {0.5 * frame['width']})")
    return carriage


def _carriage_cables(path, field, carriages, frame, end_effector, distal_anchors):
    """Routing of cables over carriage pulleys, checked so that eq. (6) holds over the whole travel:
    the run from the winch is horizontal, tangent to the pulley on the side away from the
    end-effector (at its initial pose), and never passes the winch."""
    n = len(distal_anchors)
    _, y0, delta0 = end_effector["initial_pose"]
    names = [c["name"] for c in carriages]
    if len(set(names)) != len(names):
        raise RobotError(f"{path}: carriages have repeated names {names}")
    carriage_names = field.texts("cables.carriage", n)
    for i, name in enumerate(carriage_names):
        if name not in names:
            field._fail(f"cables.carriage[{i}]", name, f"one of the carriages {names}")
    carriage = [names.index(name) for name in carriage_names]
    for k, name in enumerate(names):
        if carriage.count(k) < 2:
            raise RobotError(f"{path}: carriage {name!r} carries {carriage.count(k)} cable(s) in "
                             f"cables.carriage; it needs at least 2 to be held along its guide")
    winches = _points_in_frame(field, "cables.winches", n, frame)
    offsets = field.points("cables.pulley_offsets")
    if len(offsets) != n:
        field._fail("cables.pulley_offsets", offsets, f"a list of {n} [x, y] offsets, one per cable")
    radius = field.positive("cables.pulley_radius")
    for i, ((ax, ay), (vx, vy), k) in enumerate(zip(winches, offsets, carriage)):
        pulley_y = carriages[k]["guide_y"] + vy
        if abs(abs(ay - pulley_y) - radius) > 1e-9 * max(1.0, frame["height"]):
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
        gaps = [x + vx - ax for x in carriages[k]["travel"]]
        if gaps[0] * gaps[1] <= 0.0 or min(abs(g) for g in gaps) <= radius:
            raise RobotError(
                f"{path}: over carriages[{k}].travel = {carriages[k]['travel']} m the pulley of cable "
                f"{i + 1} (offset {vx} m) reaches its winch at x = {ax} m (cables.winches[{i}])")
    return {"carriage": carriage, "winches": winches, "pulley_offsets": offsets, "pulley_radius": radius}


def _points_in_frame(field, dotted, n, frame):
    points = field.points(dotted)
    if len(points) != n:
        field._fail(dotted, points, f"a list of {n} [x, y] points, one per cable")
    tolerance = 1e-9 * max(frame["width"], frame["height"])
    for i, (x, y) in enumerate(points):
        if abs(x) > 0.5 * frame["width"] + tolerance or not -tolerance <= y <= frame["height"] + tolerance:
            field._fail(f"{dotted}[{i}]", [x, y], f"within the frame (|x| <= frame.width/2 = "
                        f"{0.5 * frame['width']}, 0 <= y <= frame.height = {frame['height']})")
    return points


class _FieldReader:
    """Reads dotted fields from parsed TOML, raising :class:`RobotError` that names the field.

    ``prefix`` names the table ``data`` sits in (``"carriages[1]."`` for an array-of-tables entry).
    """

    def __init__(self, path, data, prefix=""):
        self.path, self.data, self.prefix = path, data, prefix

    def _get(self, dotted):
        node = self.data
        for key in dotted.split("."):
            if not isinstance(node, dict) or key not in node:
                raise RobotError(f"{self.path}: missing field {self.prefix}{dotted}")
            node = node[key]
        return node

    def _fail(self, dotted, value, expected):
        raise RobotError(f"{self.path}: {self.prefix}{dotted} = {value!r} must be {expected}")

    def has(self, dotted):
        try:
            self._get(dotted)
        except RobotError:
            return False
        return True

    def tables(self, dotted):
        """Readers for the entries of an array of tables (``[[dotted]]``), in file order."""
        value = self._get(dotted)
        if not isinstance(value, list) or not value or not all(isinstance(t, dict) for t in value):
            self._fail(dotted, value, "an array of tables [[...]]")
        return [_FieldReader(self.path, t, f"{self.prefix}{dotted}[{i}].") for i, t in enumerate(value)]

    def texts(self, dotted, length):
        value = self._get(dotted)
        if (not isinstance(value, list) or len(value) != length
                or not all(isinstance(v, str) for v in value)):
            self._fail(dotted, value, f"a list of {length} strings")
        return value

    def nonnegative(self, dotted):
        value = self.number(dotted)
        if value < 0.0:
            self._fail(dotted, value, ">= 0")
        return value

    def interval(self, dotted):
        low, high = self.vector(dotted, 2)
        if not low < high:
            self._fail(dotted, [low, high], "an interval [min, max] with min < max")
        return [low, high]

    def text(self, dotted):
        value = self._get(dotted)
        if not isinstance(value, str):
            self._fail(dotted, value, "a string")
        return value

    def number(self, dotted, value=None):
        value = self._get(dotted) if value is None else value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self._fail(dotted, value, "a finite number")
        return float(value)

    def positive(self, dotted):
        value = self.number(dotted)
        if value <= 0.0:
            self._fail(dotted, value, "> 0")
        return value

    def vector(self, dotted, length):
        value = self._get(dotted)
        if not isinstance(value, list) or len(value) != length:
            self._fail(dotted, value, f"a list of {length} numbers")
        return [self.number(dotted, v) for v in value]

    def positive_list(self, dotted, length):
        values = self.vector(dotted, length)
        if min(values) <= 0.0:
            self._fail(dotted, values, "all > 0")
        return values

    def nonnegative_list(self, dotted, length):
        values = self.vector(dotted, length)
        if min(values) < 0.0:
            self._fail(dotted, values, "all >= 0")
        return values

    def points(self, dotted):
        value = self._get(dotted)
        if not isinstance(value, list) or not value:
            self._fail(dotted, value, "a list of [x, y] points")
        return [self._point(dotted, i, p) for i, p in enumerate(value)]

    def _point(self, dotted, index, point):
        if not isinstance(point, list) or len(point) != 2:
            self._fail(f"{dotted}[{index}]", point, "an [x, y] point")
        return [self.number(f"{dotted}[{index}]", v) for v in point]
