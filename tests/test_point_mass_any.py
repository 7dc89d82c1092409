"""Point-mass components for any point-mass robot file (issue 10): a user's 3-cable point mass in a vertical
plane, written here, builds with ``cdpr-cosim build --robot``; its plant holds still on the static torques,
its circle starts where the robot starts and gives joint references that are the derivatives of each
other and tensions that produce the reference's force; NCGPC and CTC track that circle, NCGPC as the
in-process loop does. The circle's rule gives paper A's circle for paper A's robot, bit for bit; the
kernels of the new paths give the plain-float results; tune-pid tunes a point mass."""
import json
import math
import random
import sys

import numpy as np
import pytest

from cdpr.control import ncgpc_gains
from cdpr.pid_tuning import open_loop_margins
from cdpr.point_mass.errors import DomainError
from cdpr.point_mass.geometry import structure_matrix
from cdpr.point_mass.model import PointMassModel, cable_kinematics, point_mass_model
from cdpr.point_mass.references import circle_references, force_shortfall, joint_references
from cdpr.robot import load_robot
from cdpr.tension_distribution.minimum_norm import active_sets
from cdpr.trajectory import circle_reference, circle_through_start
from helpers.commands import cli
from helpers.interop import run_fmu
from helpers.robot_files import HELD_TRIANGLE as TRIANGLE
from orchestrator.analyses.reference_loops import point_mass_loop
from orchestrator.results import read_csv

START = (0.0, 0.25)
CENTRE = (0.0, 1.0 / 6.0)                 # the anchors' centroid
RADIUS = 0.25 - 1.0 / 6.0


@pytest.fixture(scope="module")
def robot(triangle):
    return load_robot(triangle)


@pytest.fixture(scope="module")
def model(robot):
    return point_mass_model(robot)


def _circle(robot):
    return circle_through_start(robot.cables.anchors, robot.initial_position)


def _static_tensions(robot, model, x, y):
    """The tensions of the reference at rest at ``(x, y)``: the bounded minimum-norm static solution
    within the robot's tensions at rest."""
    lower, upper = robot.tension_range
    return joint_references((x, y, 0.0, 0.0, 0.0, 0.0), model, [lower] * 3, [upper] * 3)[3]


# --- the circle of a robot -----------------------------------------------------------------------------

def test_the_circle_rule_gives_paper_a_its_circle_exactly_and_any_robot_a_circle_through_its_start(triangle):
    assert _circle(load_robot("paperA")) == (0.2165, 0.0, 0.0, 0.0)      # eq. 37's: bit for bit
    radius, cx, cy, start_angle = _circle(load_robot(triangle))
    assert (cx, cy) == pytest.approx(CENTRE, abs=1e-16) and radius == pytest.approx(RADIUS, rel=1e-15)
    assert start_angle == 0.0                                             # straight above the centroid
    # a start off the vertical: the circle still starts there, at rest
    radius, cx, cy, start_angle = circle_through_start([[-0.5, 0.5], [0.5, 0.5], [0.0, -0.5]], (0.1, 0.05))
    assert start_angle == pytest.approx(math.atan2(0.1, 0.05 - 1 / 6), rel=1e-15)
    x, y, vx, vy, ax, ay = circle_reference(0.0, radius, 4 * math.pi, cx, cy, start_angle)
    assert (x, y) == pytest.approx((0.1, 0.05), abs=1e-16) and (vx, vy) == (0.0, 0.0)
    assert math.hypot(ax, ay) == pytest.approx(radius * 4 * math.pi, rel=1e-14)   # tangential only


def _reference(t, radius, cx, cy, start_angle, acceleration=4 * math.pi):
    return circle_reference(t, radius, acceleration, cx, cy, start_angle)


@pytest.mark.parametrize("start", [(0.0, 0.25), (0.1, 0.05)])
def test_joint_references_are_the_derivatives_of_each_other_along_the_circle(model, start):
    """Central differences (h = 1e-5 s) of alpha_ref and alpha_dot_ref against the rate and the exact
    acceleration; the turning term of alpha'', (|X'|^2 - (u . X')^2) / (L r), is above 10 rad/s^2 at
    t = 0.9 s, five orders above the tolerance."""
    circle = circle_through_start(list(zip(model.anchors_x, model.anchors_y)), start)
    lower, upper = [10.0] * 3, [400.0] * 3
    h = 1e-5
    x, y, vx, vy, _, _ = _reference(0.9, *circle)
    ux, uy, lengths = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    along = np.array(ux) * vx + np.array(uy) * vy
    assert np.abs((vx * vx + vy * vy - along ** 2) / np.array(lengths) / model.drum_radius).max() > 10.0

    def joints(t):
        return [np.array(v) for v in joint_references(_reference(t, *circle), model, lower, upper)[:3]]

    for t in (0.3, 0.9):
        alpha, rate, acceleration = joints(t)
        (ahead, ahead_rate, _), (behind, behind_rate, _) = joints(t + h), joints(t - h)
        assert np.allclose(rate, (ahead - behind) / (2 * h), rtol=0, atol=1e-7 * np.abs(rate).max())
        assert np.allclose(acceleration, (ahead_rate - behind_rate) / (2 * h), rtol=0,
                           atol=1e-6 * np.abs(acceleration).max())
        lengths = structure_matrix(*_reference(t, *circle)[:2], model.anchors_x, model.anchors_y)[2]
        assert list(alpha) == [-length / model.drum_radius for length in lengths]


def test_the_reference_tensions_produce_its_force_within_the_bounds(model):
    circle = circle_through_start(list(zip(model.anchors_x, model.anchors_y)), START)
    lower, upper = [10.0] * 3, [400.0] * 3
    for t in (0.0, 0.4, 0.8):
        reference = _reference(t, *circle)
        *_, tensions, saturated, _ = joint_references(reference, model, lower, upper)
        ux, uy, _ = structure_matrix(*reference[:2], model.anchors_x, model.anchors_y)
        force = np.array([ux, uy]) @ tensions
        assert force == pytest.approx(model.mass * (np.array(reference[4:]) - model.gravity), abs=1e-12)
        assert not saturated and min(tensions) >= 10.0 and max(tensions) <= 400.0
        assert force_shortfall(reference, tensions, model) < 1e-12
    # beyond the bounds: the nearest tensions, and the force they miss
    reference = (*START, 0.0, 0.0, 0.0, 200.0)
    *_, tensions, saturated, _ = joint_references(reference, model, lower, upper)
    assert saturated and max(tensions) == 400.0
    assert force_shortfall(reference, tensions, model) > 100.0


def test_the_kernels_give_the_plain_float_circle_references_and_encoders(kernels):
    rng = random.Random(20261215)
    saturated = 0
    for case in range(2000):
        n = rng.randint(3, 8)
        angles = sorted(rng.uniform(0.0, 2.0 * math.pi) for _ in range(n))
        model = PointMassModel(rng.uniform(0.01, 5.0), rng.uniform(0.005, 0.05),
                               tuple(0.5 * math.cos(a) for a in angles), tuple(0.5 * math.sin(a) for a in angles),
                               (0.0,) * n, (0.0,) * n, (rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)))
        state = (rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0))
        tau = [rng.uniform(-1.0, 10.0) for _ in range(n)]
        # a circle within the anchors (|X| <= 0.4 m), at up to ~100 m/s2: within the bounds and beyond
        circle = (rng.uniform(0.05, 0.3), rng.uniform(-50.0, 50.0), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1),
                  rng.uniform(-math.pi, math.pi))
        t = rng.uniform(0.0, 1.0)
        lower, upper = [rng.uniform(0.0, 5.0) for _ in range(n)], [rng.uniform(20.0, 100.0) for _ in range(n)]
        hint = rng.choice((None, rng.choice(active_sets(n))))
        plain = circle_references(t, circle, model, lower, upper, hint)
        reference = circle_reference(t, *circle)
        *joint, saturated_there, active_set = joint_references(reference, model, lower, upper, hint)
        assert plain == ((*reference, *(v for values in joint for v in values)), saturated_there, active_set), case
        assert kernels.circle_references(t, circle, model, lower, upper, hint) == plain, case
        kinematics = cable_kinematics(*state, model)
        assert kernels.cable_outputs(*state, tau, model)[n:] == tuple(v for values in kinematics for v in values), case
        saturated += saturated_there
    assert 0.05 * 2000 < saturated < 0.95 * 2000                          # both branches covered
    on_anchor = (0.0, 0.0, 0.5, 0.0, 0.0)                  # radius 0 about the first anchor
    with pytest.raises(DomainError, match=r"end-effector at \(0.5, 0\) m is on anchor"):
        kernels.circle_references(0.0, on_anchor, model._replace(anchors_x=(0.5, *model.anchors_x[1:]),
                                                                 anchors_y=(0.0, *model.anchors_y[1:])),
                                  lower, upper)


# --- the user's robot built and run ------------------------------------------------------------------

def test_build_robot_makes_the_triangle_fmus_with_its_cables_and_gravity_and_both_loops(triangle_build):
    from fmpy import read_model_description

    out = triangle_build
    assert {p.name for p in (out / "ssp").glob("*.ssp")} == {f"triangle_{c}_{t}.ssp" for c in ("ncgpc", "ctc", "pid")
                                                          for t in ("circle", "bezier")}
    variables = {v.name: v
                 for v in read_model_description(str(out / "fmus" / "triangle_PointMassCDPR.fmu")).modelVariables}
    assert [n for n in variables if n.startswith("tau[")] == ["tau[1]", "tau[2]", "tau[3]"]
    assert float(variables["g_y"].start) == -9.81 and float(variables["A_y[3]"].start) == -0.5
    assert {"alpha[3]", "alpha_dot[3]", "T[3]", "L[3]"} <= set(variables) and "alpha[4]" not in variables
    circle = {v.name: v
              for v in read_model_description(str(out / "fmus" / "triangle_CircleTrajectory.fmu")).modelVariables}
    assert float(circle["radius"].start) == pytest.approx(RADIUS, rel=1e-15)
    assert float(circle["T_min"].start) == 10.0 and float(circle["T_max"].start) == 400.0    # torques over r


@pytest.mark.parametrize("start", [START, (0.1, 0.05)])
def test_the_triangle_plant_at_rest_on_the_static_torques_stays_there_through_fmpy(triangle_build, robot, model,
                                                                                   tmp_path, start):
    tensions = _static_tensions(robot, model, *start)
    ux, uy, lengths = structure_matrix(*start, model.anchors_x, model.anchors_y)
    assert np.array([ux, uy]) @ tensions == pytest.approx(-model.mass * np.array(model.gravity), abs=1e-12)
    assert min(tensions) >= 10.0 - 1e-12 and sum(tensions) > 49.05       # within the bounds, holding 49 N
    values = {"x0": start[0], "y0": start[1],
              **{f"tau[{i + 1}]": model.drum_radius * t for i, t in enumerate(tensions)}}
    result, _ = run_fmu(sys.executable, triangle_build / "fmus" / "triangle_PointMassCDPR.fmu",
                        {"start_values": values, "inputs": {}}, tmp_path)
    assert result["time"][-1] == pytest.approx(1.0)
    assert np.hypot(result["x"] - start[0], result["y"] - start[1]).max() < 1e-9
    assert np.abs(np.column_stack([result[f"T[{i}]"] for i in (1, 2, 3)]) - tensions).max() < 1e-9
    assert np.allclose(result["alpha[3]"], -lengths[2] / 0.05, rtol=0, atol=1e-9)   # the encoder of cable 3


def test_the_triangle_circle_gives_joint_references_that_match_finite_differences(triangle_build, model, tmp_path):
    result, _ = run_fmu(sys.executable, triangle_build / "fmus" / "triangle_CircleTrajectory.fmu",
                        {"start_values": {}, "inputs": {}}, tmp_path)
    assert (result["x_ref"][0], result["y_ref"][0]) == pytest.approx(START, abs=1e-16)    # where the robot starts
    h = result["time"][1] - result["time"][0]
    worst_rate = worst_acceleration = 0.0
    for i in (1, 2, 3):
        alpha, rate, acceleration = (result[f"{n}[{i}]"] for n in ("alpha_ref", "alpha_dot_ref", "alpha_ddot_ref"))
        worst_rate = max(worst_rate, np.abs((alpha[2:] - alpha[:-2]) / (2 * h) - rate[1:-1]).max() / np.abs(rate).max())
        worst_acceleration = max(worst_acceleration, np.abs((rate[2:] - rate[:-2]) / (2 * h) - acceleration[1:-1]).max()
                                 / np.abs(acceleration).max())
    assert worst_rate < 1e-4 and worst_acceleration < 1e-4        # h^2 errors of a 1 ms difference
    k = 700
    reference = [result[n][k] for n in ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")]
    tensions = [result[f"T_ref[{i}]"][k] for i in (1, 2, 3)]
    assert force_shortfall(reference, tensions, model) < 1e-9
    assert result["shortfall"].max() == 0.0 and min(tensions) >= 10.0


@pytest.fixture(scope="module")
def triangle_runs(triangle_build, tmp_path_factory):
    runs = {}
    for controller in ("ncgpc", "ctc"):
        out = tmp_path_factory.mktemp(controller)
        run = cli("run", triangle_build / "ssp" / f"triangle_{controller}_circle.ssp", "--out", out, "--no-plots")
        assert run.returncode == 0, run.stderr
        runs[controller] = read_csv(out / "results.csv"), json.loads((out / "metrics.json").read_text())
    return runs


def test_ncgpc_and_ctc_track_the_triangle_circle(triangle_runs):
    for controller, largest in (("ncgpc", 5e-6), ("ctc", 1e-4)):      # measured 2.3e-6 m and 5.9e-5 m
        result, summary = triangle_runs[controller]
        errors = np.hypot(result["trajectory.x_ref"] - result["plant.x"],
                          result["trajectory.y_ref"] - result["plant.y"])
        assert np.isfinite(errors).all() and errors.max() < largest, (controller, errors.max())
        assert summary["first_saturation_time"] is None and summary["tension"]["min"] > 0.0


def test_the_triangle_ncgpc_loop_equals_the_in_process_loop(triangle_runs, robot, model):
    result, _ = triangle_runs["ncgpc"]
    k = ncgpc_gains(0.01, 2)
    radius, cx, cy, start_angle = _circle(robot)
    torques = (robot.winches.torque_min, robot.winches.torque_max)
    loop = point_mass_loop(model, model, (k[0], k[0]), (k[1], k[1]), torques,
                           (radius, 4 * math.pi, cx, cy, start_angle), (*START, 0.0, 0.0), 1e-3, len(result) - 1)
    for i, name in enumerate(("plant.x", "plant.y")):
        assert np.abs(result[name] - loop["state"][:, i]).max() < 1e-9, name


def test_ncgpc_holds_the_triangle_still_on_the_static_tensions(triangle_build, robot, model, tmp_path):
    """A circle with no angular acceleration is a reference at rest at the start: NCGPC holds the weight
    with the bounded minimum-norm torques, so the plant's tensions are the circle's T_ref."""
    run = cli("run", triangle_build / "ssp" / "triangle_ncgpc_circle.ssp", "--set", "trajectory.angular_acceleration=0",
              "--out", tmp_path, "--no-plots")
    assert run.returncode == 0, run.stderr
    result = read_csv(tmp_path / "results.csv")
    assert np.hypot(result["plant.x"] - START[0], result["plant.y"] - START[1]).max() < 1e-9
    tensions = np.column_stack([result[f"plant.T[{i}]"] for i in (1, 2, 3)])
    assert np.abs(tensions - _static_tensions(robot, model, *START)).max() < 1e-9
    assert np.abs(tensions - np.column_stack([result[f"trajectory.T_ref[{i}]"] for i in (1, 2, 3)])).max() < 1e-9


# --- tune-pid on a point mass ----------------------------------------------------------------------------

def test_tune_pid_tunes_paper_a_s_winch_and_its_controller_section_meets_the_specification():
    done = cli("tune-pid", "--robot", "paperA", "--omega-c", "200", "--phase-margin", "60", "--ki", "354.64")
    assert done.returncode == 0, done.stderr
    assert "J = 0.0008 kg m^2, b_m = 0.01 N m s" in done.stdout
    assert "Kp = 17.73205 N m/rad" in done.stdout and "Kd = 0.142430 N m s/rad" in done.stdout
    controller = load_robot("paperA").controller
    crossover, margin = open_loop_margins(controller.kp, controller.ki, controller.kd, 8e-4, 0.01)
    assert crossover == pytest.approx(200.0, abs=0.01) and math.degrees(margin) == pytest.approx(60.0, abs=0.01)
    low, high = load_robot("paperA").tension_range
    assert controller.tension_offset * 0.01 == pytest.approx(0.5 * (0.01 + 10.0), abs=0.01) and low < 500 < high


def test_tune_pid_refuses_a_robot_whose_winches_differ(tmp_path):
    path = tmp_path / "uneven.toml"
    path.write_text(TRIANGLE.replace("inertia = [1.0e-3, 1.0e-3, 1.0e-3]", "inertia = [1.0e-3, 2.0e-3, 1.0e-3]")
                    + "\n[controller]\ntension_offset = 50.0\ncrossover_frequency = 40.0\nphase_margin = 1.0\n"
                      "kp = 1.0\nki = 1.0\nkd = 0.01\n")
    done = cli("tune-pid", "--robot", path, "--omega-c", "40", "--phase-margin", "60", "--ki", "1")
    assert done.returncode == 1
    assert done.stderr.strip() == (f"error: {path}: tune-pid tunes one motor and winches.inertia = [0.001, 0.002, "
                                   f"0.001], winches.damping = [0.01, 0.01, 0.01] differ between cables")


# --- the circle on a rigid body --------------------------------------------------------------------------

def test_on_a_rigid_body_the_circle_gives_pose_references_with_the_orientation_held(built, tmp_path):
    from fmpy import read_model_description

    fmu = built["fmus"]["paperB_CircleTrajectory"]
    outputs = [v.name for v in read_model_description(str(fmu)).modelVariables if v.causality == "output"]
    assert outputs == ["x_ref", "y_ref", "delta_ref", "vx_ref", "vy_ref", "omega_ref", "ax_ref", "ay_ref",
                       "omega_dot_ref"]                          # no joint references: they need 3-DOF statics
    result, _ = run_fmu(sys.executable, fmu, {"start_values": {"orientation": 0.1}, "inputs": {}}, tmp_path)
    assert (result["x_ref"][0], result["y_ref"][0]) == pytest.approx((-0.2, 0.3), abs=1e-15)   # paper B's start
    assert np.hypot(result["x_ref"], result["y_ref"] - 0.4) == pytest.approx(math.sqrt(0.05), rel=1e-14)
    assert (result["delta_ref"] == 0.1).all() and not result["omega_ref"].any() and not result["omega_dot_ref"].any()
