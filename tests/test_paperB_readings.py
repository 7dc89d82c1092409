"""Paper B's offset of eq. 18 under its three readings (PIDOffset ``feedforward``), run through the built
FMUs and SSPs with the parameter sets the archives carry, and ``T_offset`` as the systems' one setting
of T*."""
import json

import pytest

from cdpr.robot import load_robot
from helpers.commands import cli
from orchestrator import SimulationError, simulate
from orchestrator.results import metrics, read_csv
from orchestrator.studies.paper_b import write_parameter_set as write_ssv
from orchestrator.studies.paper_b_readings import SWEEPS, meeting_duration
from orchestrator.studies.published import PAPER_B_CASES_EA
from orchestrator.sweep import SweepError, load_sweep, plan, run_sweep

# eq. (24) average errors (m-rad) per reading, ours with the waypoints and durations of
# orchestrator/studies/paper_b.py (recorded in docs/paperB_results.md)
OURS_EA = {
    "paperB_case1": (2.887e-3, 7.452e-4, 2.562e-4), "paperB_case2": (6.419e-3, 1.004e-4, 6.931e-5),
    "paperB_case3": (6.574e-3, 7.616e-4, 2.465e-4), "paperB_case4": (5.864e-3, 1.635e-3, 1.216e-3),
    "paperB_case5": (6.149e-3, 1.640e-3, 1.253e-3), "paperB_case6": (6.589e-3, 1.549e-3, 1.078e-3),
    "paperB_conventional_case2": (1.455e-2, 2.504e-4, 1.037e-5),
}


def _reading(reading):
    """The parameter set of a reading, as the archives carry it."""
    return (f"resources/paperB_feedforward{reading}.ssv",)


def test_static_tensions_lower_case_i_several_fold_and_the_motor_model_further(paper_b_run):
    pose = {k: paper_b_run("paperB_case1", ssv=_reading(k))[2]["pose_error"] for k in (0, 1, 2)}
    e_a = {k: p["mean_norm"] for k, p in pose.items()}
    assert e_a == pytest.approx(dict(enumerate(OURS_EA["paperB_case1"])), rel=0.01)
    assert e_a[0] / e_a[1] > 3.5 and e_a[1] / e_a[2] > 2.5        # 3.9x, then 2.9x
    # the feed-forward removes position error; the orientation part stays (the carriages' mode)
    assert pose[0]["position_mean_norm"] / pose[2]["position_mean_norm"] > 14.0
    assert pose[2]["orientation_mean_abs"] > 0.9 * pose[0]["orientation_mean_abs"]
    # reading 0 is the shipped system, bit for bit
    shipped, _, _ = paper_b_run("paperB_case1")
    printed, _, _ = paper_b_run("paperB_case1", ssv=_reading(0))
    assert (shipped == printed).all()
    assert e_a[2] < 2.0 * PAPER_B_CASES_EA["case1"][1] < e_a[1]


@pytest.mark.parametrize("reading", [1, 2])
@pytest.mark.parametrize("system", list(OURS_EA))
def test_every_case_under_every_reading_keeps_the_tensions_in_range(paper_b_run, system, reading):
    _, info, summary = paper_b_run(system, ssv=_reading(reading))
    assert info.get("error") is None and all("is not connected" in w for w in info["warnings"])
    assert summary["pose_error"]["mean_norm"] == pytest.approx(OURS_EA[system][reading], rel=0.01)
    assert summary["pose_error"]["mean_norm"] < OURS_EA[system][0] / 3.5
    assert summary["tension"]["min"] >= 10.0 and summary["tension"]["max"] <= 100.0
    assert summary["slack"]["first_time"] is None


def test_at_rest_on_the_reference_the_static_reading_gives_the_static_torques(built, tmp_path):
    """Half a second at rest before Case I moves, the integral starting at 0: under reading 1 the torques
    are r_w T_i* to 1e-12 (the static tensions of the generator), under reading 0 r_w T_o* on every motor."""
    drum_radius = load_robot("paperB").winches.drum_radius
    for reading, expected in ((1, "static"), (0, "offset")):
        rest = write_ssv(tmp_path / f"rest{reading}.ssv", {"controller.feedforward": reading,
                                                           "controller.preload": False, "trajectory.start_time": 0.5})
        result, _ = simulate(built["ssps"]["paperB_case1"], ssv=[str(rest)], stop_time=0.5)
        for i in range(1, 5):
            static = drum_radius * result[f"trajectory.T_ref[{i}]"]
            torque = result[f"controller.tau[{i}]"]
            if expected == "static":
                assert abs(torque - static).max() < 1e-12, i
            else:
                assert abs(torque[0] - drum_radius * 50.0) < 1e-15
    assert abs(result["trajectory.T_ref[3]"][0] - 50.58) < 0.01      # so that the two readings differ there


@pytest.mark.parametrize("value", [3, -1])
def test_a_feedforward_that_is_no_reading_is_refused_at_initialization(built, value):
    with pytest.raises(SimulationError) as refused:
        simulate(built["ssps"]["paperB_case1"], overrides={"controller.feedforward": value}, stop_time=0.01)
    assert str(refused.value) == (
        f"controller (paperB_PIDOffset.fmu): initialization refused: parameter feedforward = {value} is not a "
        f"reading of the offset: 0 for r_w T_o* on every motor, eq. 19 as printed; 1 for r_w T_i*(t) per motor, "
        f"the static tensions of the trajectory generator; 2 for r_w T_i*(t) + J alpha_i*'' + b_m alpha_i*' per "
        f"motor, reading 1 plus the motor model along the joint reference")


def test_t_offset_is_one_setting_of_generator_controller_and_start(built, tmp_path):
    """``--set T_offset=85`` on the prototype: the generator plans with T_1 = 85 N, the plant starts at rest
    carrying it and the controller's preload holds it, as the full 85 N parameter set does."""
    ssp = built["ssps"]["paperB_prototype_horizontal"]
    one = cli("run", ssp, "--set", "T_offset=85", "--no-plots", "--out", tmp_path / "one")
    assert one.returncode == 0, one.stderr
    assert "warning" not in one.stderr
    result = read_csv(tmp_path / "one" / "results.csv")
    drum_radius = load_robot("paperB_prototype").winches.drum_radius
    assert result["trajectory.T_ref[1]"][0] == 85.0 and result["trajectory.T_ref[1]"][-1] == 85.0
    assert result["plant.T[1]"][0] == pytest.approx(85.0, abs=1e-6)
    for i in range(1, 5):
        assert result[f"controller.tau[{i}]"][0] == pytest.approx(drum_radius * result[f"trajectory.T_ref[{i}]"][0],
                                                                  abs=1e-12)
        assert result[f"plant.T[{i}]"][0] == pytest.approx(result[f"trajectory.T_ref[{i}]"][0], abs=1e-6)
    full, _ = simulate(ssp, ssv=["resources/paperB_prototype_T85.ssv"])
    for name in ("plant.x", "plant.y", "plant.delta", "plant.T[3]", "carriages.x_c[1]"):
        assert abs(result[name] - full[name]).max() < 1e-9, name
    metrics = json.loads((tmp_path / "one" / "metrics.json").read_text())
    assert metrics["pose_error"]["position_max_norm"] == pytest.approx(7.44e-3, rel=0.01)


def test_a_component_set_alone_warns_naming_both_values(built, tmp_path):
    alone = cli("run", built["ssps"]["paperB_prototype_horizontal"], "--set", "controller.T_offset=85",
                "--stop-time", "0.01", "--no-plots", "--out", tmp_path / "alone")
    assert alone.returncode == 0, alone.stderr
    warning, = [line for line in alone.stderr.splitlines() if line.startswith("warning: ")]
    assert "trajectory.T_offset = 50.0 (" in warning and "plant.T_offset = 50.0 (" in warning
    assert "but controller.T_offset = 85.0 (--set)" in warning
    assert warning.endswith("these are one setting, T_offset, and disagree; --set T_offset=VALUE changes them together")
    assert "paperB_prototype_horizontal.ssp/SystemStructure.ssd:" in warning      # the archive, not a temporary folder


def test_carriages_left_at_another_equilibrium_are_named_before_the_first_step(built):
    """Case VI starts rotated by 9 deg, where the carriages' rest depends on T*: with T_offset = 55 N and the
    carriages where 50 N holds them, the plant says so, naming both positions."""
    warnings = []
    simulate(built["ssps"]["paperB_case6"], overrides={"T_offset": 55.0}, stop_time=0.01, warn=warnings.append)
    assert warnings == [
        "plant: the lower carriage starts at x_c0[1] = -0.402340409 m, but the start equilibrium with T_1 = T_offset = "
        "55 N has it at -0.402372845 m: the carriages start off balance",
        "plant: the upper carriage starts at x_c0[2] = -0.415225263 m, but the start equilibrium with T_1 = T_offset = "
        "55 N has it at -0.415097906 m: the carriages start off balance"]
    # at delta = 0 the carriages rest under the end-effector whatever T* is
    assert not simulate(built["ssps"]["paperB_case1"], overrides={"T_offset": 85.0}, stop_time=0.01)[1]["warnings"]


def test_the_sweep_engine_runs_the_readings_and_keeps_integers_whole(built, tmp_path):
    sweep = load_sweep(SWEEPS / "paperB_readings.toml")
    sweep["systems"], sweep["options"]["stop_time"] = ["paperB_case2"], 0.5
    rows = run_sweep(sweep, tmp_path / "readings", lambda name: built["ssps"][name], workers=1)
    assert [(r["feedforward"], r["status"]) for r in rows] == [(0.0, "completed"), (1.0, "completed"),
                                                               (2.0, "completed")]
    for row in rows:        # each the run of its reading's parameter set
        result, info = simulate(built["ssps"]["paperB_case2"], ssv=_reading(int(row["feedforward"])), stop_time=0.5)
        assert row["pose_mean_norm"] == metrics(result, info)["pose_error"]["mean_norm"]
    assert len({r["pose_mean_norm"] for r in rows}) == 3
    prototype = plan(load_sweep(SWEEPS / "paperB_prototype_readings.toml"), lambda name: built["ssps"][name])
    assert [r["overrides"] for r in prototype][4] == {"T_offset": 85.0, "controller.feedforward": 1.0}
    fraction = tmp_path / "fraction.toml"
    fraction.write_text('[sweep]\nsystems = ["paperB_case2"]\n[[parameters]]\nname = "f"\n'
                        'set = ["controller.feedforward"]\nvalues = [0, 1.5]\n')
    with pytest.raises(SweepError, match=r"controller.feedforward is an Integer: sweep it with set = \[...\] over "
                                         r"whole values = \[...\], not \[0.0, 1.5\]"):
        plan(load_sweep(fraction), lambda name: built["ssps"][name])


def test_the_duration_meeting_a_target_is_interpolated_log_log():
    points = [(2.0, 4e-3), (4.0, 2e-3), (8.0, 1e-3)]
    assert meeting_duration(points, 2e-3) == 4.0
    assert meeting_duration(points, 1.5e-3) == pytest.approx(4.0 * (2e-3 / 1.5e-3))       # e_a ~ 1/T here
    assert meeting_duration(points, 5e-4) is None and meeting_duration(points, 1e-2) == 2.0
