"""The rigid-body components for any rigid_body robot file (issue 10): n cables and k carriages fixed
when the FMUs are built, the port contract's names sized n and k, the plant at rest in its static
equilibrium staying put, and the trajectory generator's statics and pose accelerations."""
import sys
from collections import Counter

import numpy as np
import pytest
from fmpy import read_model_description
from test_robot_files import BASES

from cdpr.pid_tuning import pid_settings
from cdpr.rigid_body.geometry import length_jacobian
from cdpr.rigid_body.model import rigid_body_model
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import load_robot
from fmus.build import build_fmus
from fmus.robot_component import ROBOT_FILE
from fmus.trajectory.bezier_trajectory import BezierTrajectory
from helpers.interop import run_fmu

# test_robot_files' 8 cables from fixed anchors (rigid: no axial stiffness), started off-centre and turned
OCTAGON = BASES["octagon"].replace("initial_pose = [0.0, 1.0, 0.0]", "initial_pose = [0.1, 0.9, 0.05]")

# 6 elastic cables over 3 passive carriages: paper B's lower and upper ones and a middle guide pulling up
SIX = """\
[robot]
name = "six"
description = "6-cable rigid body over 3 passive carriages"
model = "rigid_body"
gravity = [0.0, -9.81]

[frame]
width = 1.2
height = 0.8

[end_effector]
mass = 1.0
inertia = 2.0e-3
width = 0.1
height = 0.1
initial_pose = [0.0, 0.25, 0.0]

[[carriages]]
name = "lower"
guide_y = 0.0
mass = 3.0
damping = 0.2
travel = [-0.45, 0.45]

[[carriages]]
name = "middle"
guide_y = 0.4
mass = 2.0
damping = 0.2
travel = [-0.45, 0.45]

[[carriages]]
name = "upper"
guide_y = 0.8
mass = 3.0
damping = 0.2
travel = [-0.45, 0.45]

[cables]
carriage = ["lower", "lower", "upper", "upper", "middle", "middle"]
winches = [[-0.6, 0.0], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8], [-0.6, 0.4], [0.6, 0.4]]
pulley_offsets = [[-0.1, 0.01], [0.1, 0.01], [0.1, -0.01], [-0.1, -0.01], [-0.1, -0.01], [0.1, -0.01]]
pulley_radius = 0.01
distal_anchors = [[0.05, -0.05], [-0.05, -0.05], [-0.05, 0.05], [0.05, 0.05], [0.05, 0.05], [-0.05, 0.05]]
tension_min = 5.0
tension_max = 100.0
axial_stiffness = 1.0e5
axial_damping = 20.0

[winches]
inertia = [4.61e-4, 4.61e-4, 4.61e-4, 4.61e-4, 4.61e-4, 4.61e-4]
damping = [7.69e-3, 7.69e-3, 7.69e-3, 7.69e-3, 7.69e-3, 7.69e-3]
drum_radius = 0.04
"""
ROBOTS = {"octagon": OCTAGON, "six": SIX}


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    """``{name: (robot file, {model: built FMU})}`` of the two robots, each built as a user would."""
    folder = tmp_path_factory.mktemp("robots")
    built = {}
    for name, text in ROBOTS.items():
        path = folder / f"{name}.toml"
        path.write_text(text)
        built[name] = path, {stem.removeprefix(f"{name}_"): fmu for stem, fmu in
                             build_fmus(folder / "fmus", path).items()}
    return built


def _ports(fmu, causality):
    """``{base name: element count}`` of an FMU's variables of ``causality`` (0 for a scalar)."""
    counts = Counter()
    for v in read_model_description(str(fmu)).modelVariables:
        if v.causality == causality:
            base, bracket, _ = v.name.partition("[")
            counts[base] += bool(bracket)
    return dict(counts)


def _start(fmu, name):
    """The start values of the array parameter ``name[1..]`` of an FMU."""
    return [float(v.start) for v in read_model_description(str(fmu)).modelVariables if v.name.startswith(f"{name}[")]


def _min_norm_tensions(robot, q):
    """numpy's tensions nearest T_o* holding every coordinate of ``q`` at rest: ``J_L^T T = W``."""
    model = rigid_body_model(robot)
    matrix = np.array(length_jacobian(q, model)).T
    offset = np.full(matrix.shape[1], pid_settings(robot).tension_offset)
    tensions = offset + np.linalg.lstsq(matrix, np.array(model.gravity) - matrix @ offset, rcond=None)[0]
    assert np.abs(matrix @ tensions - model.gravity).max() < 1e-12
    return tensions


def test_fmus_of_a_robot_have_ports_sized_by_its_cables_and_carriages(robots):
    scalars = {"x": 0, "y": 0, "delta": 0, "vx": 0, "vy": 0, "omega": 0}
    reference = {f"{n}_ref": 0 for n in ("x", "y", "delta", "vx", "vy", "omega", "ax", "ay", "omega_dot")}
    for name, n, k in (("octagon", 8, 0), ("six", 6, 3)):
        fmus = robots[name][1]
        carried = {"x_c": k, "v_c": k, "a_c": k, "t_c": 0} if k else {}
        assert set(fmus) == ({"RigidBodyCDPR", "BezierTrajectory", "CircleTrajectory", "PIDOffset", "NCGPC", "CTC"}
                             | ({"CarriageDynamics"} if k else set()))
        assert _ports(fmus["RigidBodyCDPR"], "input") == {"tau": n, **carried}
        assert _ports(fmus["RigidBodyCDPR"], "output") == {
            **scalars, "alpha": n, "alpha_dot": n, "T": n, "L": n, **({"F_c": k, "dF_c": k} if k else {}), "slack": n}
        assert _ports(fmus["BezierTrajectory"], "output") == {
            **reference, **({"x_c_ref": k} if k else {}), "alpha_ref": n, "alpha_dot_ref": n, "alpha_ddot_ref": n,
            "T_ref": n}
        joints = {"alpha_ref": n, "alpha_dot_ref": n, "alpha_ddot_ref": n, "alpha": n, "alpha_dot": n, "T_ref": n}
        assert _ports(fmus["PIDOffset"], "input") == joints
        assert _ports(fmus["PIDOffset"], "output") == {"tau": n, "saturated": 0}
        for law in ("NCGPC", "CTC"):
            assert _ports(fmus[law], "input") == {**scalars, **reference, **({"x_c": k} if k else {})}
            assert _ports(fmus[law], "output") == {"tau": n, "Fv": 3, "T_set": n, "saturated": 0}
        parameters = _ports(fmus["RigidBodyCDPR"], "parameter")
        assert parameters["A_x"] == parameters["b_y"] == parameters["J"] == parameters["T0"] == n
        assert "scheme" not in parameters and parameters["g_x"] == parameters["g_y"] == 0
        if k:
            assert _ports(fmus["CarriageDynamics"], "input") == {"F_c": k, "dF_c": k}
            assert _ports(fmus["CarriageDynamics"], "output") == {"x_c": k, "v_c": k, "a_c": k, "t_c": 0}
            assert parameters["x_c0"] == parameters["guide_y"] == k and parameters["v_x"] == n
        else:
            assert not {"x_c0", "guide_y", "v_x", "r_p", "EA"} & set(parameters)    # fixed anchors, rigid cables


@pytest.mark.parametrize("name", ["octagon", "six"])
def test_the_plant_at_rest_in_its_static_equilibrium_stays_put(robots, name, tmp_path):
    """Through fmpy: the plant started at rest, its tensions numpy's statics (nearest T_o*), the torques
    r T held; with carriages, held where the statics have them, and their forces stay at zero."""
    path, fmus = robots[name]
    robot = load_robot(path)
    pose = robot.end_effector.initial_pose
    q = [*pose, *[pose[0]] * len(robot.carriages)]          # carriages under the end-effector
    tensions = _min_norm_tensions(robot, q)
    low, high = robot.tension_range
    assert low < tensions.min() and tensions.max() < high
    r = robot.winches.drum_radius
    start = {**{f"T0[{i}]": t for i, t in enumerate(tensions, 1)},
             **{f"tau[{i}]": r * t for i, t in enumerate(tensions, 1)}}
    if robot.carriages:
        start |= {f"x_c0[{k}]": x for k, x in enumerate(q[3:], 1)} | {f"x_c[{k}]": x for k, x in enumerate(q[3:], 1)}
    result, _ = run_fmu(sys.executable, fmus["RigidBodyCDPR"], {"start_values": start, "inputs": {}}, tmp_path)
    assert result["time"][-1] == pytest.approx(1.0)
    for axis, value in zip(("x", "y", "delta"), pose):
        assert np.abs(result[axis] - value).max() < 1e-9, axis
    assert np.abs(np.array([result[f"T[{i}]"] for i in range(1, len(tensions) + 1)]).T - tensions).max() < 1e-6
    for k in range(1, len(robot.carriages) + 1):
        assert np.abs(result[f"F_c[{k}]"]).max() < 1e-6


def test_more_than_four_cables_take_the_tensions_nearest_the_offset(robots):
    """The statics the plant's start values and the generator's references rest on: numpy's minimum-norm
    solution about T_o*; over carriages, with the carriages held where given, else refused saying why."""
    octagon, six = (load_robot(robots[name][0]) for name in ("octagon", "six"))
    pose = octagon.end_effector.initial_pose
    equilibrium = static_equilibrium(pose, rigid_body_model(octagon), pid_settings(octagon).tension_offset)
    assert equilibrium.tensions == pytest.approx(_min_norm_tensions(octagon, pose), abs=1e-10)
    assert _start(robots["octagon"][1]["RigidBodyCDPR"], "T0") == pytest.approx(equilibrium.tensions, abs=1e-12)
    # over carriages (a symmetric pose: the statics lose rank) they hold the carriages where they are put
    pose = six.end_effector.initial_pose
    with pytest.raises(ValueError, match="6 cables over 3 carriages: the statics leave the carriage positions free "
                                         "besides 3 tensions"):
        static_equilibrium(pose, rigid_body_model(six), 50.0)
    held = static_equilibrium(pose, rigid_body_model(six), pid_settings(six).tension_offset, carriages=[0.0] * 3)
    assert held.tensions == pytest.approx(_min_norm_tensions(six, [*pose, 0.0, 0.0, 0.0]), abs=1e-10)
    plant = robots["six"][1]["RigidBodyCDPR"]
    assert _start(plant, "T0") == pytest.approx(held.tensions, abs=1e-12) and _start(plant, "x_c0") == [0.0] * 3


def _trajectory(robot_file, tmp_path, **parameters):
    (tmp_path / ROBOT_FILE).write_text(robot_file.read_text())
    trajectory = BezierTrajectory(instance_name="unit", resources=str(tmp_path))
    trajectory.setup_experiment(0.0, None, None)
    trajectory.enter_initialization_mode()
    for name, value in parameters.items():
        getattr(trajectory, name)[:len(value)] = value
    return trajectory


def test_the_generator_gives_the_pose_accelerations_and_the_statics_of_eight_cables(robots, tmp_path):
    path = robots["octagon"][0]
    trajectory = _trajectory(path, tmp_path, waypoint_x=[0.1, 0.3], waypoint_y=[0.9, 1.1], waypoint_delta=[0.05, -0.1])
    trajectory.exit_initialization_mode()
    h = 1e-5
    for t in (0.7, 1.9, 4.1):             # not 2.5 s, half-way, where the quintic does not accelerate
        rates, accelerations = [], []
        for time in (t - h, t, t + h):
            assert trajectory.do_step(trajectory.time, time - trajectory.time)
            trajectory.refresh_outputs()
            rates.append(np.array([trajectory.vx_ref, trajectory.vy_ref, trajectory.omega_ref]))
            accelerations.append(np.array([trajectory.ax_ref, trajectory.ay_ref, trajectory.omega_dot_ref]))
        assert accelerations[1] == pytest.approx((rates[2] - rates[0]) / (2 * h), rel=1e-7)
        assert np.abs(accelerations[1]).min() > 1e-3
        robot = load_robot(path)
        pose = (trajectory.x_ref, trajectory.y_ref, trajectory.delta_ref)
        assert trajectory.T_ref == pytest.approx(_min_norm_tensions(robot, pose), abs=1e-6)     # the splines'


def test_the_generator_refuses_more_than_four_cables_over_carriages_saying_why(robots, tmp_path):
    trajectory = _trajectory(robots["six"][0], tmp_path, waypoint_x=[0.0, 0.1], waypoint_y=[0.25, 0.3])
    with pytest.raises(ValueError, match="6 cables over 3 carriages"):
        trajectory.exit_initialization_mode()
    assert trajectory.log_queue[-1].msg.startswith("unit: initialization refused: 6 cables over 3 carriages: the "
                                                   "statics leave the carriage positions free")


def test_the_pid_is_built_for_a_point_mass_with_the_robot_files_motor_and_gains(built):
    """PIDOffset reads joint signals only: paper A's FMU has its 4 motors, paper A's drum, winches and
    torque bounds, and the gains of :func:`cdpr.pid_tuning.pid_settings` (here the file's [controller])."""
    robot = load_robot("paperA")
    pid = built["fmus"]["paperA_PIDOffset"]
    assert _ports(pid, "input") == {n: 4 for n in ("alpha_ref", "alpha_dot_ref", "alpha_ddot_ref", "alpha",
                                                   "alpha_dot", "T_ref")}
    starts = {v.name: float(v.start) for v in read_model_description(str(pid)).modelVariables
              if v.causality == "parameter" and v.type == "Real"}
    settings, winches = pid_settings(robot), robot.winches
    assert (starts["Kp[3]"], starts["Kd[1]"]) == pytest.approx((settings.kp, settings.kd), rel=1e-15)   # 16 digits
    assert (starts["r_w"], starts["J[2]"], starts["b_m[4]"]) == (winches.drum_radius, winches.inertia[1],
                                                                 winches.damping[3])
    assert (starts["tau_min"], starts["tau_max"], starts["T_offset"]) == (
        winches.torque_min, winches.torque_max, settings.tension_offset)
