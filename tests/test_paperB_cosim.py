"""Paper B's loops run through the built FMUs and SSPs, as a user runs them: the carriage split against
the monolithic loop, the six cases beside the paper's eq. (24) errors, the offset's effect, the
prototype, and what bad input does."""
import itertools
import json
import math

import numpy as np
import pytest

from cdpr.pid_tuning import pid_settings
from cdpr.rigid_body.errors import StaticsError
from cdpr.rigid_body.model import rigid_body_model
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import load_robot
from cdpr.trajectory_generation.plan import plan_trajectory
from helpers.commands import cli
from orchestrator import SimulationError, simulate
from orchestrator.analyses.reference_loops import pid_offset_loop
from orchestrator.analyses.vibration import spectral_peaks
from orchestrator.studies.paper_b import (
    CASES,
    VIBRATION_MOVE,
    VIBRATION_TENSION_MAX,
    radians,
    start_equilibrium,
    start_parameters,
)
from orchestrator.studies.paper_b import write_parameter_set as write_ssv
from orchestrator.studies.published import PAPER_B_CASES_EA

# eq. (24) average errors (m-rad), ours with the waypoints and durations of
# orchestrator/studies/paper_b.py (recorded in docs/paperB_results.md)
OURS_EA = {"case1": 2.887e-3, "case2": 6.419e-3, "case3": 6.574e-3, "case4": 5.864e-3, "case5": 6.149e-3,
           "case6": 6.589e-3}
SPLIT_TOLERANCE = {"plant.x": 1e-6, "plant.y": 1e-6, "plant.delta": 1e-5, "carriages.x_c[1]": 1e-6,
                   "carriages.x_c[2]": 1e-6}      # m, m, rad, m, m: co-simulation against one integrator


@pytest.fixture(scope="module")
def robot():
    return load_robot("paperB")


def _monolithic(robot, case, stop_time, tension_offset=50.0):
    start = start_equilibrium(robot, case, tension_offset)
    gains = pid_settings(robot)
    controller = {"kp": [gains.kp] * 4, "ki": [gains.ki] * 4, "kd": [gains.kd] * 4,
                  "tension_offset": tension_offset, "tau_min": -10.0, "tau_max": 10.0, "preload": True}
    plan = plan_trajectory(radians(case), case.durations, rigid_body_model(robot), tension_offset)
    return pid_offset_loop(rigid_body_model(robot), plan, controller, start, 1e-3, round(stop_time / 1e-3))


@pytest.mark.slow
def test_carriage_split_matches_the_monolithic_loop_and_stays_stable(paper_b_run, robot, tmp_path):
    """Case I for 10 s (4 s of motion, 6 s at rest): the plant and carriage FMUs exchanging forces
    with their rates, against the whole robot under one RK4."""
    result, info, _ = paper_b_run("paperB_case1", stop_time=10.0)
    reference = _monolithic(robot, CASES["case1"], 10.0)
    assert info["scheme"] == "ordered" and len(result) == 10001
    differences = {}
    for column, name in enumerate(SPLIT_TOLERANCE):
        differences[name] = np.max(np.abs(result[name] - reference["state"][:, column]))
        assert differences[name] < SPLIT_TOLERANCE[name], name
    assert np.max(np.abs(result["controller.tau[3]"] - reference["tau"][:, 2])) < 1e-4
    # the split is not trivially exact: the carriages really move, and the difference is there
    assert np.ptp(result["carriages.x_c[1]"]) > 0.39 and differences["plant.delta"] > 1e-8
    # stable: at rest, the carriages' speed decays and the difference to the monolithic loop too
    rest = result["time"] > 4.0
    speed = np.abs(result["carriages.v_c[1]"][rest])
    assert speed[-1000:].max() < 0.1 * speed[:1000].max()
    late = np.abs(result["plant.delta"][-1000:] - reference["state"][-1000:, 2]).max()
    assert late < 0.5 * differences["plant.delta"]
    # the parallel (Jacobi) scheme reads the forces before the carriages' new values are set: the
    # plant moves them on by the step, and the run stays within the PID's one-step delay of this one
    jacobi, _, _ = paper_b_run("paperB_case1", scheme="jacobi")
    assert np.max(np.abs(jacobi["plant.delta"] - result["plant.delta"][:5001])) < 2e-5
    # the first-order hold is what makes the split this close: held forces are 10x further off
    held, _, _ = paper_b_run("paperB_case1", ssv=(str(write_ssv(tmp_path / "zoh.ssv",
                                                                 {"carriages.first_order_hold": False})),))
    assert np.max(np.abs(held["plant.delta"] - reference["state"][:5001, 2])) > 10 * differences["plant.delta"]


@pytest.mark.parametrize("case", ["case1", "case2", "case3", "case4", "case5", "case6"])
def test_cases_average_error_beside_the_papers_and_tensions_inside_the_range(paper_b_run, case):
    result, _, summary = paper_b_run(f"paperB_{case}")
    assert summary["pose_error"]["mean_norm"] == pytest.approx(OURS_EA[case], rel=0.01)
    assert summary["pose_error"]["mean_norm"] > 10 * PAPER_B_CASES_EA[case][1]        # we do not reproduce the paper's
    assert summary["tension"]["min"] >= 10.0 and summary["tension"]["max"] <= 100.0
    assert summary["slack"]["first_time"] is None
    final = {axis: result[f"trajectory.{axis}_ref"][-1] for axis in ("x", "y", "delta")}
    assert (final["x"], final["y"], math.degrees(final["delta"])) == pytest.approx(CASES[case].waypoints[-1],
                                                                                abs=1e-9)


@pytest.mark.parametrize("case", ["case4", "case5", "case6"])
def test_cases_iv_to_vi_run_near_the_limits_of_the_computed_wfw(robot, case):
    """Every waypoint is feasible for the generator (T_1 = 50 N), and 6 cm further out along its edge
    (sideways, and up at the top) it is not: the multi-line paths sit near the WFW's limits."""
    model = rigid_body_model(robot)
    for x, y, degrees in CASES[case].waypoints:
        delta = math.radians(degrees)
        static_equilibrium((x, y, delta), model, 50.0)
        with pytest.raises(StaticsError):
            static_equilibrium((x + math.copysign(0.06, x), y, delta), model, 50.0)
        if y > 0.6:
            with pytest.raises(StaticsError):
                static_equilibrium((x, y + 0.06, delta), model, 50.0)


def test_conventional_scheme_runs_case_ii_and_refuses_case_i(paper_b_run, tmp_path):
    _, _, summary = paper_b_run("paperB_conventional_case2")
    assert summary["pose_error"]["mean_norm"] == pytest.approx(1.455e-2, rel=0.01)
    assert summary["tension"]["min"] >= 10.0 and summary["tension"]["max"] <= 100.0
    # Case I on fixed anchors (the conventional system's FMUs): with T_1 = 50 N the end pose needs T_3 = 105 N
    (x0, y0, _), (x1, y1, _) = CASES["case1"].waypoints
    case_i = write_ssv(tmp_path / "case1.ssv", {"trajectory.waypoint_x[1]": x0, "trajectory.waypoint_y[1]": y0,
                                                "trajectory.waypoint_x[2]": x1, "trajectory.waypoint_y[2]": y1,
                                                "trajectory.waypoint_delta[2]": 0.0})
    with pytest.raises(SimulationError, match=r"trajectory \(paperB_conventional_BezierTrajectory.fmu\): "
                                              r"initialization refused: waypoint 2 \(x, y, delta\) = "
                                              r"\(0.2 m, 0.5 m, 0 rad\) is outside the workspace: T_3 = 105.132 N"):
        paper_b_run("paperB_conventional_case2", ssv=(str(case_i),))


@pytest.mark.slow
def test_tension_offset_raises_the_sway_frequency_and_lowers_its_amplitude(paper_b_run, robot):
    """Figure 8 on a 0.4 m move in 1 s: after it, x carries two oscillations. The end-effector's sway
    against the carriages, stiffened by the cable tensions, rises in frequency and falls in amplitude
    with T_o*; the 2 Hz mode of the carriages on the joint servo barely moves."""
    sway, servo = [], []
    for offset in (50.0, 100.0, 150.0, 200.0):
        result, _, summary = paper_b_run("paperB_vibration", overrides=start_parameters(
            robot, VIBRATION_MOVE, offset, VIBRATION_TENSION_MAX))
        assert summary["tension"]["min"] > 10.0 and summary["tension"]["max"] < VIBRATION_TENSION_MAX
        moved = VIBRATION_MOVE.durations[0]
        servo.append(spectral_peaks(result["time"], result["plant.x"], moved, band=(1.0, 3.0), count=1)[0])
        sway.append(spectral_peaks(result["time"], result["plant.x"], moved, band=(3.0, 20.0), count=1)[0])
    frequencies, amplitudes = zip(*sway)
    assert all(a < b for a, b in itertools.pairwise(frequencies)), sway
    assert all(a > b for a, b in itertools.pairwise(amplitudes)), sway
    assert frequencies[-1] / frequencies[0] == pytest.approx(1.86, abs=0.05)     # about sqrt(200/50)
    assert amplitudes[0] > 5 * amplitudes[-1]
    assert max(f for f, _ in servo) / min(f for f, _ in servo) < 1.05


def test_prototype_move_with_50_and_85_newtons(paper_b_run):
    errors = {}
    for offset in (50, 85):
        result, _, summary = paper_b_run("paperB_prototype_horizontal",
                                         ssv=(f"resources/paperB_prototype_T{offset}.ssv",))
        errors[offset] = np.max(np.hypot(result["trajectory.x_ref"] - result["plant.x"],
                                         result["trajectory.y_ref"] - result["plant.y"]))
        assert summary["tension"]["min"] > offset - 2.0 and summary["tension"]["max"] < 100.0
    # paper (experiment): 16 mm and 0.5 mm; the model lowers the error by 6 %, not 97 %
    assert errors[50] == pytest.approx(7.91e-3, rel=0.01) and errors[85] == pytest.approx(7.44e-3, rel=0.01)


def test_without_the_offset_the_cables_go_slack_and_runs_report_it(paper_b_run, tmp_path, built):
    """T_o* = 0 and no preload: the motors start at zero torque. Elastic cables go slack (flagged, in
    metrics.json, the run completes); the rigid model of the conventional scheme needs negative tensions."""
    no_offset = write_ssv(tmp_path / "no_offset.ssv", {"controller.T_offset": 0.0, "controller.preload": False})
    result, info, summary = paper_b_run("paperB_case1", ssv=(str(no_offset),), stop_time=0.5)
    assert info.get("error") is None and len(result) == 501
    # 3 ms after the start: the winches, unloaded, pay out the 0.3 mm of stretch that carried 50 N
    assert summary["slack"]["first_time"] == pytest.approx(0.003, abs=1e-9)
    assert len(summary["slack"]["cables"]) == 4 and summary["tension"]["min"] == 0.0
    rigid = write_ssv(tmp_path / "rigid.ssv", {"controller.T_offset": 0.0, "controller.preload": False,
                                               "plant.cable_model": "rigid", "trajectory.cable_model": "rigid"})
    result, _, summary = paper_b_run("paperB_conventional_case2", ssv=(str(rigid),), stop_time=0.2)
    assert summary["tension"]["min"] < -5.0 and summary["slack"]["fraction"] > 0.5
    out = tmp_path / "run"
    completed = cli("run", built["ssps"]["paperB_case1"], "--ssv", no_offset, "--stop-time", "0.2",
                    "--no-plots", "--out", out)
    assert completed.returncode == 0, completed.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["slack"]["first_time"] == pytest.approx(0.003) and metrics["pose_error"]["mean_norm"] > 0.0


def test_carriage_driven_past_its_guide_limit_stops_the_run_naming_it(built):
    # Case I takes the lower carriage from -0.2 m to 0.2 m: a guide ending at 0.1 m stops it
    with pytest.raises(SimulationError, match=r"carriages \(paperB_CarriageDynamics.fmu\): doStep from t = 2.56 s to "
                                              r"2.561 s failed: the lower carriage at x = 0.100141 m is past its "
                                              r"guide limit x_max\[1\] = 0.1 m at t = 2.561 s") as info:
        simulate(built["ssps"]["paperB_case1"], overrides={"carriages.x_max[1]": 0.1})
    kept = info.value.result                        # the communication points before the failing step
    assert len(kept) == 2560 and kept["time"][-1] == pytest.approx(2.559)
    assert 0.0995 < kept["carriages.x_c[1]"][-1] < 0.1


def test_waypoint_outside_the_workspace_refuses_initialization(built):
    completed = cli("run", built["ssps"]["paperB_case1"], "--set", "trajectory.waypoint_y[2]=0.7", "--no-plots",
                    "--out", built["ssps"]["paperB_case1"].parent / "refused")
    assert completed.returncode == 1
    assert ("trajectory (paperB_BezierTrajectory.fmu): initialization refused: waypoint 2 (x, y, delta) = "
            "(0.2 m, 0.7 m, 0 rad) is outside the workspace: T_3 = 168.3" in completed.stderr)


def test_tune_pid_prints_both_derivative_gains_and_the_prototype_finding():
    completed = cli("tune-pid", "--omega-c", "40", "--phase-margin", "60", "--ki", "0.55")
    assert completed.returncode == 0, completed.stderr
    assert "Kp = 0.63519" in completed.stdout and "Kd = 0.012468" in completed.stdout
    assert "Kd = 0.011781 N m s/rad (printed eq. 23" in completed.stdout and "58.28 deg" in completed.stdout
    prototype = cli("tune-pid", "--omega-c", "40", "--phase-margin", "60", "--ki", "0.57", "--robot",
                    "paperB_prototype").stdout
    assert "crosses at 39.83 rad/s with 52.35 deg" in prototype and "J = 0.0004285" in prototype
    assert "no added inertia explains these gains" in prototype


def test_derivative_filter_and_torque_clamp_act_in_the_controller_fmu(paper_b_run):
    plain, _, plain_summary = paper_b_run("paperB_case1", stop_time=2.0)
    filtered, _, filtered_summary = paper_b_run("paperB_case1", stop_time=2.0, overrides={"controller.T_f": 0.005})
    lag = np.max(np.abs(filtered["controller.tau[1]"] - plain["controller.tau[1]"]))
    assert 1e-5 < lag < 1e-3            # the derivative term is small: K_d times the rate error
    assert filtered_summary["pose_error"]["mean_norm"] == pytest.approx(plain_summary["pose_error"]["mean_norm"],
                                                                        rel=0.1)
    # the upper cables' static tension rises past 2.1 N m / 0.04 m = 52.5 N along Case I: clamped there,
    # the torque saturates from then on, the flag says when, and the end-effector sags below its path
    clamped, _, summary = paper_b_run("paperB_case1", stop_time=2.0, overrides={"controller.tau_max": 2.1})
    assert clamped["controller.tau[3]"].max() == 2.1
    assert summary["first_saturation_time"] == pytest.approx(1.132, abs=2e-3)
    assert summary["saturated_fraction"] == pytest.approx((2.0 - 1.132) / 2.0, abs=0.01)
    sag = clamped["trajectory.y_ref"][-1] - clamped["plant.y"][-1]
    assert sag > 1.5 * (plain["trajectory.y_ref"][-1] - plain["plant.y"][-1])
