"""A robot's first run moves (cdpr.first_motion): robot files whose initial pose is the anchors' centroid, the
natural first choice for a symmetric frame, of each kind (a point mass, a rigid body on fixed anchors, one over
carriages), built by `cdpr-cosim build --robot`: every system's default run moves the end-effector by at least
a tenth of the frame's size, its reference inside the wrench-feasible workspace (the LP of cdpr.workspace, not
the statics the defaults were chosen by); a robot whose tension bounds hold it only near its centroid builds,
and the build names, per system, why its run cannot move and which parameters to set. And `cdpr-cosim --version`."""
import math
import re

import numpy as np
import pytest

import cdpr
from cdpr.robot import RigidBodyRobot, load_robot
from cdpr.workspace import wrench_feasible
from helpers.commands import cli
from ssp import SOURCES

ROBOTS = SOURCES.parent / "cdpr" / "robots"
# (bundled file, the key of its start, the anchors' centroid): paper A's anchors at (+-0.325, +-0.325) m,
# paper B's anchors and winches at the corners of its 1.2 x 0.8 m frame
CENTRED = {"point_mass": ("paperA.toml", "initial_position = [0.0, 0.2165]", "initial_position = [0.0, 0.0]"),
           "fixed_anchors": ("paperB_conventional.toml", "initial_pose = [-0.2, 0.3, 0.0]",
                             "initial_pose = [0.0, 0.4, 0.0]"),
           "carriages": ("paperB.toml", "initial_pose = [-0.2, 0.3, 0.0]", "initial_pose = [0.0, 0.4, 0.0]")}
SIZE = {"point_mass": 0.65, "fixed_anchors": 1.2, "carriages": 1.2}      # m, the larger side of the anchors' box


def _robot_file(folder, kind, *replacements):
    bundled, start, centred = CENTRED[kind]
    text = (ROBOTS / bundled).read_text()
    for old, new in ((start, centred), *replacements):
        assert old in text, old
        text = text.replace(old, new)
    name = re.search(r'^name = "(\w+)"', text, re.M).group(1)
    text = text.replace(f'name = "{name}"', f'name = "centred_{kind}"', 1)
    path = folder / f"centred_{kind}.toml"
    path.write_text(text)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("kind", CENTRED)
def test_every_default_run_of_a_robot_started_on_its_centroid_moves_a_tenth_of_its_frame(kind, tmp_path, cosim,
                                                                                        cosim_build):
    path = _robot_file(tmp_path, kind)
    robot = load_robot(path)
    assert robot.routing == ("passive_carriages" if kind == "carriages" else "fixed_anchors")
    anchors = np.array(robot.cables.anchors)         # the proximal anchors: fixed anchors, or the winches
    start = robot.initial_position
    assert np.allclose(anchors.mean(axis=0), start, rtol=0, atol=1e-15)
    assert np.ptp(anchors, axis=0).max() == SIZE[kind]
    built = cosim_build(path)
    loops = {f"centred_{kind}_{c}_{t}" for c in ("ncgpc", "ctc", "pid") for t in ("circle", "bezier")}
    refused = {f"centred_{kind}_pid_circle"} if kind != "point_mass" else set()   # no joint references there
    assert set(built["ssps"]) == loops - refused and set(built["refused"]) == refused
    assert built["motionless"] == {}
    low, high = robot.tension_range
    for system, ssp in built["ssps"].items():
        run = cosim(ssp)
        x, y = run["plant.x"], run["plant.y"]
        moved = np.hypot(x - x[0], y - y[0]).max()
        assert (x[0], y[0]) == tuple(start) and moved >= 0.1 * SIZE[kind], (system, moved)
        # the whole move is run: a rigid body's Bezier takes 5 s, every other default 1 s
        assert run.time[-1] == (5.0 if system.endswith("bezier") and kind != "point_mass" else 1.0), system
        orientation = [robot.end_effector.initial_pose[2]] if isinstance(robot, RigidBodyRobot) else []
        rows = range(0, len(run.time), 25)
        outside = [run.time[k] for k in rows if not wrench_feasible(
            robot, [run["trajectory.x_ref"][k], run["trajectory.y_ref"][k], *orientation], low, high).feasible]
        assert outside == [], (system, outside[:3])


def test_a_robot_held_only_near_its_centroid_builds_and_names_what_to_set(tmp_path):
    # tensions within [500, 501] N (the torques over the 1 cm drum): equal tensions hold the point mass at its
    # centroid in the horizontal plane, and nowhere a circle or move of a tenth of the frame goes
    path = _robot_file(tmp_path, "point_mass", ("torque_min = 0.01 ", "torque_min = 5.0 "),
                       ("torque_max = 10.0 ", "torque_max = 5.01 "))
    assert load_robot(path).tension_range == pytest.approx((500.0, 501.0), rel=1e-12)
    run = cli("build", "--robot", path, "--out", tmp_path / "out")
    assert run.returncode == 0, run.stderr
    motionless = dict(re.findall(r"^motionless (\S+): its default run does not move: (.*)$", run.stdout, re.M))
    systems = {f"centred_point_mass_{c}_{t}" for c in ("ncgpc", "ctc", "pid") for t in ("circle", "bezier")}
    assert set(motionless) == systems and {p.stem for p in (tmp_path / "out" / "ssp").glob("*.ssp")} == systems
    for system, reason in motionless.items():
        if system.endswith("circle"):
            assert reason == (
                "the initial position (0, 0) m is the anchors' centroid, so the default circle about it has radius 0, "
                "and no circle through it of radius 0.065 or 0.039 m (below, above, left, right of it) holds the "
                "end-effector within the tension bounds: set trajectory.radius, trajectory.centre_x, "
                "trajectory.centre_y and trajectory.start_angle")
        else:
            assert reason.startswith(
                "the initial position (0, 0) m is the anchors' centroid, so the default move halfway to it has "
                "length 0, and no move of 0.13 or 0.078 m (right, up, left, down) is accepted by the trajectory "
                "generator (the first: waypoint 2 (x, y) = (0.13 m, 0 m) is outside the workspace: no tensions "
                "within [500, 501] N give m (a - g) = (0, 0) N there")
            assert reason.endswith("set trajectory.waypoint_x[2] and trajectory.waypoint_y[2] (and "
                                   "trajectory.duration[1])")
    # the statics agree: 0.13 m off the centroid no tensions within [500, 501] N balance, at the centroid they do
    robot = load_robot(path)
    assert wrench_feasible(robot, [0.0, 0.0], 500.0, 501.0).feasible
    assert not any(wrench_feasible(robot, [0.13 * math.cos(a), 0.13 * math.sin(a)], 500.0, 501.0).feasible
                   for a in np.linspace(0.0, 2 * math.pi, 8, endpoint=False))


def test_the_command_line_prints_its_version():
    run = cli("--version")
    assert run.returncode == 0 and run.stdout == f"cdpr-cosim {cdpr.__version__}\n"
