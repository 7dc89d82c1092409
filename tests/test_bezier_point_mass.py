"""BezierTrajectory on point-mass robots (issue 10), through the built FMU run by fmpy: on a user's 3-cable
triangle in a vertical plane and on paper A's robot, the pose references are the quintic blend through
the waypoints, at rest at each; the joint references are the derivatives of each other; ``T_ref`` is
the bounded minimum-norm solution of ``S T = m (a_ref - g)``; a waypoint or a segment the tensions cannot
hold is refused at initialization, naming it and why; and ``cdpr-cosim build --robot`` writes the NCGPC,
CTC and PID loops on it, which track its default move."""
import json
import sys

import numpy as np
import pytest
from scipy.optimize import minimize

from cdpr.robot import load_robot
from fmus.build import build_fmus
from helpers.commands import cli
from helpers.interop import run_fmu
from orchestrator.results import read_csv

H = 1e-3                      # s, the runs' step
START_TIME = 0.1              # s: the motion starts; two segments, then held from 0.85 s
DURATIONS = (0.4, 0.35)
WAYPOINT_STEPS = (100, 500, 850)
# per robot, three waypoints (m) from its initial position, moving in x and y both
WAYPOINTS = {"triangle": ((0.0, 0.25), (0.12, 0.1), (-0.1, 0.15)), "paperA": ((0.0, 0.2165), (0.15, 0.0), (-0.1, -0.1))}
POSE = ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")


@pytest.fixture(scope="module")
def robots(triangle):
    return {"triangle": load_robot(triangle), "paperA": load_robot("paperA")}


@pytest.fixture(scope="module")
def bezier_fmus(triangle_build, tmp_path_factory):
    paper_a = build_fmus(tmp_path_factory.mktemp("paperA-build"), "paperA", names=["BezierTrajectory"])
    return {"triangle": triangle_build / "fmus" / "triangle_BezierTrajectory.fmu",
            "paperA": paper_a["paperA_BezierTrajectory"]}


@pytest.fixture(scope="module")
def runs(bezier_fmus, tmp_path_factory):
    """Each robot's BezierTrajectory FMU through its three waypoints, 1 s at 1 ms."""
    done = {}
    for name, fmu in bezier_fmus.items():
        values = {"waypoint_count": 3, "start_time": START_TIME,
                  **{f"duration[{k + 1}]": d for k, d in enumerate(DURATIONS)},
                  **{f"waypoint_{axis}[{k + 1}]": p[i] for k, p in enumerate(WAYPOINTS[name])
                     for i, axis in enumerate("xy")}}
        done[name] = run_fmu(sys.executable, fmu, {"start_values": values, "inputs": {}},
                             tmp_path_factory.mktemp(name))[0]
    return done


def _quintic(t, waypoints):
    """``(x, y, vx, vy, ax, ay)`` of the quintic blend at ``t``, written out: ``sigma = 10 tau^3 -
    15 tau^4 + 6 tau^5`` and its derivatives on the segment that holds ``t``."""
    start = START_TIME
    for k, duration in enumerate(DURATIONS):
        if t < start + duration or k == len(DURATIONS) - 1:
            break
        start += duration
    tau = min(max((t - start) / duration, 0.0), 1.0)
    sigma = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    rate = (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4) / duration
    acceleration = (60 * tau - 180 * tau ** 2 + 120 * tau ** 3) / duration ** 2
    p0, p1 = np.array(waypoints[k]), np.array(waypoints[k + 1])
    return np.concatenate([p0 + (p1 - p0) * sigma, (p1 - p0) * rate, (p1 - p0) * acceleration])


def _columns(result, name, n):
    return np.column_stack([result[f"{name}[{i}]"] for i in range(1, n + 1)])


@pytest.mark.parametrize("name, end", [("triangle", (0.0, 0.5 * (0.25 + 1.0 / 6.0))), ("paperA", (0.0, 0.10825))])
def test_the_default_path_moves_from_the_initial_position_halfway_to_the_anchors_centroid_in_one_second(
        bezier_fmus, name, end):
    from fmpy import read_model_description

    starts = {v.name: v.start for v in read_model_description(str(bezier_fmus[name])).modelVariables}
    assert starts["waypoint_count"] == "2"
    assert float(starts["duration[1]"]) == 1.0 and float(starts["start_time"]) == 0.0
    waypoints = [(float(starts[f"waypoint_x[{k}]"]), float(starts[f"waypoint_y[{k}]"])) for k in (1, 2)]
    assert waypoints[0] == tuple(WAYPOINTS[name][0]) and waypoints[1] == pytest.approx(end, abs=1e-16)
    assert not any(n.startswith(("waypoint_delta", "delta_ref", "omega", "x_c_ref", "T_offset")) for n in starts)


@pytest.mark.parametrize("name", ["triangle", "paperA"])
def test_the_pose_references_are_the_quintic_through_the_waypoints_at_rest_at_each(runs, robots, name):
    result, waypoints, n = runs[name], WAYPOINTS[name], robots[name].cable_count
    exact = np.array([_quintic(t, waypoints) for t in result["time"]])
    ours = np.column_stack([result[p] for p in POSE])
    assert np.abs(ours - exact).max() < 1e-12 * np.abs(exact).max()
    assert np.abs(ours[:, 4:]).max() > 5.0                          # m/s2: a motion, not a rest
    joint_motion = np.hstack([_columns(result, "alpha_dot_ref", n), _columns(result, "alpha_ddot_ref", n)])
    for k, waypoint in zip(WAYPOINT_STEPS, waypoints):
        assert ours[k, :2] == pytest.approx(waypoint, abs=1e-15)
        assert np.abs(ours[k, 2:]).max() < 1e-12 and np.abs(joint_motion[k]).max() < 1e-10   # at rest there
    assert (ours[:WAYPOINT_STEPS[0], :2] == waypoints[0]).all() and not ours[:WAYPOINT_STEPS[0], 2:].any()
    assert (ours[WAYPOINT_STEPS[-1]:, :2] == waypoints[-1]).all()   # held after the last segment


@pytest.mark.parametrize("name", ["triangle", "paperA"])
def test_rates_and_accelerations_of_pose_and_joints_match_finite_differences(runs, robots, name):
    """Central differences over 1 ms: h^2 errors, below 2e-4 of each signal's largest value, except for
    the accelerations at the steps next to a waypoint, where the third derivative of the blend jumps (the
    difference is O(h) there)."""
    result, robot = runs[name], robots[name]
    n, r = robot.cable_count, robot.winches.drum_radius
    smooth = np.ones(len(result) - 2, dtype=bool)
    for k in WAYPOINT_STEPS:
        smooth[k - 2:k + 1] = False                                 # differences centred on k - 1, k, k + 1
    pairs = [(result["x_ref"], result["vx_ref"], True), (result["y_ref"], result["vy_ref"], True),
             (result["vx_ref"], result["ax_ref"], smooth), (result["vy_ref"], result["ay_ref"], smooth)]
    for i in range(1, n + 1):
        alpha, rate, acceleration = (result[f"{v}[{i}]"] for v in ("alpha_ref", "alpha_dot_ref", "alpha_ddot_ref"))
        pairs += [(alpha, rate, True), (rate, acceleration, smooth)]
    for signal, derivative, where in pairs:
        difference = (signal[2:] - signal[:-2]) / (2 * H)
        assert np.abs(difference - derivative[1:-1])[where].max() < 2e-4 * np.abs(derivative).max()
    anchors = np.array(robot.cables.anchors)
    for k in (250, 640):                                            # the inverse kinematics: alpha_i = -L_i / r
        lengths = np.hypot(anchors[:, 0] - result["x_ref"][k], anchors[:, 1] - result["y_ref"][k])
        assert _columns(result, "alpha_ref", n)[k] == pytest.approx(-lengths / r, rel=1e-14)


@pytest.mark.parametrize("name", ["triangle", "paperA"])
def test_t_ref_is_the_bounded_minimum_norm_solution_of_the_reference_force(runs, robots, name):
    """At instants along both segments, a QP solved here (scipy's SLSQP): minimise |T|^2 with
    S T = m (a_ref - g) and T within the robot's tensions at rest."""
    result, robot = runs[name], robots[name]
    anchors, n = np.array(robot.cables.anchors), robot.cable_count
    low, high = {"triangle": (10.0, 400.0), "paperA": (1.0, 1000.0)}[name]
    tensions = _columns(result, "T_ref", n)
    for k in (50, 230, 420, 640, 800, 950):
        position = np.array([result["x_ref"][k], result["y_ref"][k]])
        towards = anchors - position
        s = (towards / np.linalg.norm(towards, axis=1)[:, None]).T
        w = robot.end_effector.mass * (np.array([result["ax_ref"][k], result["ay_ref"][k]]) - np.array(robot.gravity))
        qp = minimize(lambda f: f @ f, np.full(n, 0.5 * (low + high)), jac=lambda f: 2 * f, method="SLSQP",
                      bounds=[(low, high)] * n, constraints=[{"type": "eq", "fun": lambda f, s=s, w=w: s @ f - w,
                                                              "jac": lambda f, s=s: s}],
                      options={"ftol": 1e-10, "maxiter": 500})
        assert qp.success and tensions[k] == pytest.approx(qp.x, abs=1e-6), k
        assert s @ tensions[k] == pytest.approx(w, abs=1e-9)
    assert result["shortfall"].max() == 0.0
    if name == "triangle":                      # the lower bound is active: bounds, not a pseudo-inverse
        assert tensions.min() == 10.0


def _refused(triangle_build, tmp_path, *settings):
    done = cli("run", triangle_build / "ssp" / "triangle_ncgpc_bezier.ssp", "--no-plots", "--out", tmp_path,
               *(a for s in settings for a in ("--set", f"trajectory.{s}")))
    assert done.returncode == 1
    assert not (tmp_path / "results.csv").exists()
    prefix = "trajectory (triangle_BezierTrajectory.fmu): initialization refused: "
    return next(line for line in done.stderr.splitlines() if prefix in line).split(prefix, 1)[1]


def test_a_waypoint_outside_the_workspace_is_refused_at_initialization_naming_it_and_why(triangle_build, tmp_path):
    # above the two upper anchors: no cable pulls up, the weight is not held
    assert _refused(triangle_build, tmp_path, "waypoint_y[2]=0.6") == (
        "waypoint 2 (x, y) = (0 m, 0.6 m) is outside the workspace: no tensions within [10, 400] N give "
        "m (a - g) = (0, 49.05) N there, short by 62.97 N")


def test_a_segment_that_leaves_the_workspace_or_runs_too_fast_is_refused_naming_it(triangle_build, tmp_path):
    # with T_max = 100 N the upper middle is out of reach between two feasible corners
    corners = ("waypoint_x[1]=-0.35", "waypoint_y[1]=0.4", "waypoint_x[2]=0.35", "waypoint_y[2]=0.4", "T_max=100")
    assert _refused(triangle_build, tmp_path / "leaves", *corners) == (
        "the path from waypoint 1 to 2 leaves the workspace at t = 0.1875 s (tau = 0.1875), (x, y) = "
        "(-0.315862 m, 0.4 m): no tensions within [10, 100] N give m (a - g) = (19.9951, 49.05) N there, "
        "short by 1.298 N")
    # the default move, 1/24 m down, in 50 ms: up to 5.77 / 24 / 0.05^2 = 96 m/s2
    assert _refused(triangle_build, tmp_path / "fast", "duration[1]=0.05") == (
        "the path from waypoint 1 to 2 is too fast for the tension bounds at t = 0.0078125 s (tau = 0.1562), "
        "(x, y) = (0 m, 0.24876 m): no tensions within [10, 400] N give m (a - g) = (0, -404.136) N there, "
        "short by 13.12 N; at rest they hold it there: a longer duration of segment 1 lowers the acceleration")


def test_build_robot_writes_the_bezier_loops_and_each_tracks_the_default_move(triangle_build, tmp_path):
    """The default path: from the initial position (0, 0.25) m halfway to the anchors' centroid (0, 1/6) m
    in 1 s. Measured: NCGPC 3.6e-8 m, CTC 8.5e-7 m, the PID (derived gains, eq. 19 offset) 3.2e-3 m,
    1.9e-3 m at the end; the PID is flagged saturated at t = 0 only, where the minimum-norm T_ref puts
    cable 3 on T_min = 10 N and its torque on tau_min."""
    for controller, largest, final in (("ncgpc", 1e-7, 1e-7), ("ctc", 2e-6, 2e-6), ("pid", 5e-3, 3e-3)):
        out = tmp_path / controller
        run = cli("run", triangle_build / "ssp" / f"triangle_{controller}_bezier.ssp", "--out", out, "--no-plots")
        assert run.returncode == 0, run.stderr
        result, summary = read_csv(out / "results.csv"), json.loads((out / "metrics.json").read_text())
        assert (result["trajectory.x_ref"][0], result["trajectory.y_ref"][0]) == (0.0, 0.25)
        assert result["trajectory.y_ref"][-1] == pytest.approx(0.5 * (0.25 + 1.0 / 6.0), abs=1e-15)
        errors = np.hypot(result["trajectory.x_ref"] - result["plant.x"],
                          result["trajectory.y_ref"] - result["plant.y"])
        assert np.isfinite(errors).all() and errors.max() < largest and errors[-1] < final, (controller, errors.max())
        assert summary["tension"]["min"] > 9.0
        if controller == "pid":
            assert result["controller.saturated"][1:].sum() == 0
        else:
            assert summary["first_saturation_time"] is None
