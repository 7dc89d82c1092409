"""NCGPC and CTC on every robot, through the built FMUs and SSPs: robot files of a user's (test_robot_files'
3-cable point mass and 8-cable rigid body, both in a vertical plane) built by `cdpr-cosim build --robot`, their
loops against the in-process reference loops of the same sample and hold to 1e-9, at rest on the static
tensions; NCGPC of horizon T is CTC of Kp = 10/(3T^2), Kd = 10/(4T) on the 3-DOF robot; and on paper B's
robot, with carriages and conventional, a short Case I keeps the tensions within their bounds whenever
the controller does not flag saturation."""
import math

import numpy as np
import pytest
from fmpy import read_model_description
from test_robot_files import BASES

from cdpr.control import ncgpc_gains
from cdpr.point_mass.geometry import structure_matrix
from cdpr.point_mass.model import point_mass_model
from cdpr.rigid_body.control import rigid_body_torques
from cdpr.rigid_body.geometry import structure_matrices
from cdpr.rigid_body.model import rigid_body_model
from cdpr.robot import load_robot
from cdpr.tension_distribution import analysis
from cdpr.trajectory import circle_reference
from fmus.computed_torque import TENSION_SOLVER, TENSION_SOLVERS
from fmus.controllers.ncgpc import HORIZON_POINT_MASS, HORIZON_RIGID_BODY
from helpers.commands import cli
from orchestrator import simulate
from orchestrator.analyses.reference_loops import point_mass_loop, rigid_body_loop
from orchestrator.build import pack_ssp
from orchestrator.loading import LoadedFMU
from orchestrator.systems import system_ssd, wiring
from orchestrator.testing import assert_no_saturation, assert_tensions_within

STEPS = 1000                    # 1 s at 1 ms

# a circle of 5 cm about (0, 0.05) m from the triangle's start above its centre, once round in 1 s
POINT_MASS_CIRCLE = {"radius": 0.05, "angular_acceleration": 4 * math.pi, "centre_x": 0.0, "centre_y": 0.05,
                     "start_angle": 0.0}
# 10 cm about (0, 0.9) m from the octagon's start, half round in 1 s
RIGID_BODY_CIRCLE = {"radius": 0.1, "angular_acceleration": 2 * math.pi, "centre_x": 0.0, "centre_y": 0.9,
                     "start_angle": 0.0}


def _build(tmp_path_factory, name):
    """test_robot_files' robot ``name`` written as a user's file and built by `cdpr-cosim build --robot`."""
    folder = tmp_path_factory.mktemp(name)
    robot = folder / f"{name}.toml"
    robot.write_text(BASES[name])
    run = cli("build", "--robot", robot, "--out", folder / "out")
    assert run.returncode == 0, run.stderr
    return robot, folder / "out"


@pytest.fixture(scope="module")
def triangle(tmp_path_factory):
    return _build(tmp_path_factory, "triangle")


@pytest.fixture(scope="module")
def octagon(tmp_path_factory):
    return _build(tmp_path_factory, "octagon")


def _gains(axes, horizon):
    """NCGPC's gains of ``horizon`` on ``axes`` axes."""
    k = ncgpc_gains(horizon, 2)
    return (k[0],) * axes, (k[1],) * axes


def _overrides(component, values):
    return {f"{component}.{name}": value for name, value in values.items()}


def _columns(result, name, n):
    return np.column_stack([result[f"{name}[{i}]"] for i in range(1, n + 1)])


def _same_loop_round_the_circle(result, info, loop, state, circle):
    """The co-simulation is the in-process loop to 1e-9 in every ``state`` variable (measured: bit for bit),
    unsaturated, and it went round the circle (its width in x) within 0.1 mm, under gravity."""
    assert info["scheme"] == "ordered" and len(result) == STEPS + 1 and not loop["saturated"].any()
    for i, name in enumerate(state):
        assert np.abs(result[f"plant.{name}"] - loop["state"][:, i]).max() <= 1e-9, name
    path = np.array([circle_reference(t, *circle)[:2] for t in result["time"]])
    assert np.ptp(result["plant.x"]) > 0.0999
    assert np.abs(path - np.column_stack([result["plant.x"], result["plant.y"]])).max() < 1e-4


# --- the point mass ---------------------------------------------------------------------------------

def test_point_mass_ncgpc_on_a_circle_is_the_in_process_loop(triangle):
    robot_file, out = triangle
    robot = load_robot(robot_file)
    model = point_mass_model(robot)
    result, info = simulate(out / "ssp" / "triangle_ncgpc_circle.ssp", stop_time=STEPS * 1e-3,
                            overrides=_overrides("trajectory", POINT_MASS_CIRCLE))
    circle = tuple(POINT_MASS_CIRCLE.values())
    loop = point_mass_loop(model, model, *_gains(2, HORIZON_POINT_MASS),
                           (robot.winches.torque_min, robot.winches.torque_max), circle,
                           (*robot.initial_position, 0.0, 0.0), 1e-3, STEPS)
    _same_loop_round_the_circle(result, info, loop, ("x", "y", "vx", "vy"), circle)
    np.testing.assert_allclose(_columns(result, "controller.tau", 3), loop["tau"], rtol=0, atol=1e-9)


def test_point_mass_at_rest_holds_the_static_tensions(triangle, cosim):
    robot_file, out = triangle
    robot = load_robot(robot_file)
    x0, y0 = robot.initial_position
    result = cosim(out / "ssp" / "triangle_ncgpc_circle.ssp", stop_time=0.2,
                   set=_overrides("trajectory", {"radius": 0.0, "centre_x": x0, "centre_y": y0}))
    assert np.abs(result["plant.x"] - x0).max() < 1e-13 and np.abs(result["plant.y"] - y0).max() < 1e-13
    # the bounded minimum-norm tensions that hold the weight: S T = -m g
    ux, uy, _ = structure_matrix(x0, y0, *zip(*robot.cables.anchors))
    n = len(ux)
    weight = -robot.end_effector.mass * np.array(robot.gravity)
    low, high = robot.tension_range
    static = analysis.solve_tensions(np.array([ux, uy]), weight, np.full(n, low), np.full(n, high), "qp")
    # the cable below on its lowest tension, the two above carrying the weight and it
    assert static.solved and static.tensions[2] == low and static.tensions[:2].min() > 20.0
    np.testing.assert_allclose(_columns(result, "plant.T", n), np.tile(static.tensions, (len(result.time), 1)),
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(_columns(result, "controller.tau", n) / robot.winches.drum_radius,
                               np.tile(static.tensions, (len(result.time), 1)), rtol=0, atol=1e-9)
    assert_no_saturation(result)


# --- the rigid body ---------------------------------------------------------------------------------

def _pose_circle(circle, delta):
    """The circle as a pose reference at a constant orientation ``delta``."""
    def reference(t):
        x, y, vx, vy, ax, ay = circle_reference(t, *circle)
        return (x, y, delta, vx, vy, 0.0, ax, ay, 0.0)
    return reference


def _nominal(robot):
    """The controller FMU's model of a rigid-body robot: its tensions within :attr:`cdpr.robot.Robot.tension_range`
    (the octagon's 200 N of cables.tension_max are 100 N within its torques over the drum)."""
    low, high = robot.tension_range
    return rigid_body_model(robot)._replace(tension_min=low, tension_max=high)


def test_rigid_body_ncgpc_on_a_circle_is_the_in_process_loop(octagon):
    """Measured: bit for bit. (With the cables' own 200 N as the bound the improved closed form's tensions
    are others, and the torques held over each step move the body 6e-6 m away from this loop in 1 s.)"""
    robot_file, out = octagon
    robot = load_robot(robot_file)
    model = _nominal(robot)
    pose = robot.end_effector.initial_pose
    result, info = simulate(out / "ssp" / "octagon_ncgpc_circle.ssp", stop_time=STEPS * 1e-3,
                            overrides=_overrides("trajectory", RIGID_BODY_CIRCLE))
    circle = tuple(RIGID_BODY_CIRCLE.values())
    loop = rigid_body_loop(model, model, *_gains(3, HORIZON_RIGID_BODY), TENSION_SOLVER, _pose_circle(circle, pose[2]),
                           (*pose, 0.0, 0.0, 0.0), 1e-3, STEPS)
    _same_loop_round_the_circle(result, info, loop, ("x", "y", "delta", "vx", "vy", "omega"), circle)
    np.testing.assert_allclose(_columns(result, "controller.T_set", 8), loop["tensions"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(_columns(result, "controller.Fv", 3), loop["wrench"], rtol=0, atol=1e-9)


def test_rigid_body_at_rest_holds_the_static_tensions(octagon, cosim):
    robot_file, out = octagon
    robot = load_robot(robot_file)
    model = _nominal(robot)
    pose = robot.end_effector.initial_pose
    result = cosim(out / "ssp" / "octagon_ncgpc_circle.ssp", stop_time=0.2,
                   set=_overrides("trajectory", {"radius": 0.0, "centre_x": pose[0], "centre_y": pose[1]}))
    for name, value in zip(("x", "y", "delta"), pose):
        assert np.abs(result[f"plant.{name}"] - value).max() < 1e-13, name
    n = len(model.inertia)
    static = analysis.solve_tensions(np.array(structure_matrices(pose, model)[0]), -np.array(model.gravity),
                                            np.full(n, model.tension_min), np.full(n, model.tension_max),
                                            TENSION_SOLVER)
    assert static.solved
    for name in ("controller.T_set", "plant.T"):
        np.testing.assert_allclose(_columns(result, name, n), np.tile(static.tensions, (len(result.time), 1)),
                                   rtol=0, atol=1e-9, err_msg=name)
    assert_no_saturation(result)
    assert_tensions_within(result, bounds=(model.tension_min, model.tension_max))


@pytest.mark.parametrize("horizon", [0.01, 0.05])
def test_ncgpc_is_ctc_with_matched_gains_on_the_rigid_body(octagon, horizon):
    _, out = octagon
    kp, kd = 10 / (3 * horizon ** 2), 10 / (4 * horizon)
    trajectory = _overrides("trajectory", RIGID_BODY_CIRCLE)
    ncgpc, _ = simulate(out / "ssp" / "octagon_ncgpc_circle.ssp", stop_time=0.5,
                        overrides={**trajectory, "controller.horizon": horizon})
    ctc, _ = simulate(out / "ssp" / "octagon_ctc_circle.ssp", stop_time=0.5,
                      overrides={**trajectory, **{f"controller.Kp[{i}]": kp for i in (1, 2, 3)},
                                 **{f"controller.Kd[{i}]": kd for i in (1, 2, 3)}})
    for name in ("controller.tau[1]", "controller.tau[5]", "controller.tau[8]", "controller.T_set[3]", "plant.x",
                 "plant.delta"):
        assert np.array_equal(ncgpc[name], ctc[name]), name
    # and CTC's own gains make another controller
    other, _ = simulate(out / "ssp" / "octagon_ctc_circle.ssp", stop_time=0.5, overrides=trajectory)
    assert not np.array_equal(other["controller.tau[1]"], ncgpc["controller.tau[1]"])


# --- paper B's robot ---------------------------------------------------------------------------------

def test_paper_b_controller_fmus_evaluate_the_law_with_the_carriages_measured(built, tmp_path):
    """paperB_NCGPC and paperB_CTC driven through FMI at poses about Case I's start, carriages within
    5 cm of the end-effector, every tension solver: the outputs are :func:`cdpr.rigid_body.control.rigid_body_torques`
    of the robot file's model, bit for bit, and a reference acceleration beyond the tensions is flagged."""
    model = rigid_body_model(load_robot("paperB"))
    rng = np.random.default_rng(12)
    cases = []
    for _ in range(10):
        pose, rates = np.array([-0.2, 0.3, 0.0]) + rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.3, 0.3, 3)
        # errors of 0.1 mm and 1 mm/s, and accelerations of 1 m/s^2: what the gains ask is within the tensions
        cases.append([*pose, *rates, *(pose + rng.uniform(-1e-4, 1e-4, 3)), *(rates + rng.uniform(-1e-3, 1e-3, 3)),
                      *rng.uniform(-1.0, 1.0, 3), *(pose[0] + rng.uniform(-0.05, 0.05, 2))])
    cases.append([-0.2, 0.3, 0.0, 0.0, 0.0, 0.0, -0.2, 0.3, 0.0, 0.0, 0.0, 0.0, 200.0, 0.0, 0.0, -0.2, -0.2])
    for name, kp, kd in (("paperB_NCGPC", *_gains(3, HORIZON_RIGID_BODY)), ("paperB_CTC", (1000.0,) * 3, (60.0,) * 3)):
        fmu = LoadedFMU("controller", built["fmus"][name])
        names = [v.name for v in read_model_description(str(built["fmus"][name])).modelVariables]
        inputs = [n for n in names if fmu.variables[n].causality == "input"]
        outputs = [n for n in names if fmu.variables[n].causality == "output" and n != "saturated"]
        assert inputs == ["x", "y", "delta", "vx", "vy", "omega", "x_ref", "y_ref", "delta_ref", "vx_ref", "vy_ref",
                          "omega_ref", "ax_ref", "ay_ref", "omega_dot_ref", "x_c[1]", "x_c[2]"]
        for method in TENSION_SOLVERS:
            fmu.instantiate()
            slave = fmu.slave
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.setString([fmu.variables["tension_solver"].valueReference], [method])
            slave.exitInitializationMode()
            flags = []
            for case in cases:
                slave.setReal([fmu.variables[n].valueReference for n in inputs], case)
                got = slave.getReal([fmu.variables[n].valueReference for n in outputs])
                [saturated] = slave.getBoolean([fmu.variables["saturated"].valueReference])
                wrench, tensions, tau, expected = rigid_body_torques(case[:6], case[15:], case[6:15], kp, kd, model,
                                                                     method)
                assert got == [*tau, *wrench, *tensions] and saturated == expected, (name, method, case)
                flags.append(saturated)
            assert flags[-1] and not any(flags[:-1]), (name, method, flags)
            slave.terminate()


def _system(built, robot, controller, folder):
    """The loop of ``robot``'s BezierTrajectory, ``controller`` and plant (and carriages where it has them),
    wired by the port contract from the built FMUs and packed as an SSP."""
    fmus = built["fmus"]
    models = ("BezierTrajectory", controller, "RigidBodyCDPR", "CarriageDynamics")
    components = {role: f"{robot}_{model}" for role, model in zip(("trajectory", "controller", "plant", "carriages"),
                                                                    models) if f"{robot}_{model}" in fmus}
    paths = {role: fmus[stem] for role, stem in components.items()}
    name = f"{robot}_{controller.lower()}_case1"
    ssd = folder / f"{name}.ssd"
    ssd.write_bytes(system_ssd(name, f"{controller} on {robot}, Case I", {role: f"resources/{stem}.fmu"
                                                                         for role, stem in components.items()},
                               paths, wiring(paths), 5.0))
    return pack_ssp(ssd, fmus, folder / f"{name}.ssp")


# Case I (-0.2, 0.3, 0) -> (0.2, 0.5, 0) m, m, rad in 4 s, the generator's default path; on the conventional
# scheme with T_1 = 30 N in the generator's statics (T_1 = T_o* = 50 N leaves them at (0.2, 0.5, 0))
CASE_I = {"paperB": {"trajectory.duration[1]": 4.0},
          "paperB_conventional": {"trajectory.duration[1]": 4.0, "trajectory.T_offset": 30.0}}


@pytest.mark.parametrize("robot", CASE_I)
@pytest.mark.parametrize("controller", ["NCGPC", "CTC"])
def test_paper_b_case_i_keeps_the_tensions_within_their_bounds_unless_saturated(built, tmp_path, robot, controller,
                                                                               cosim):
    """Case I through the FMUs, each controller at its defaults (NCGPC's horizon 0.05 s on the rigid body),
    the plant starting at rest in the generator's start equilibrium (T_1 = T_o* = 50 N)."""
    result = cosim(_system(built, robot, controller, tmp_path), set=CASE_I[robot])
    cables = load_robot(robot).cables
    tensions, commanded = _columns(result, "plant.T", 4), _columns(result, "controller.T_set", 4)
    assert_no_saturation(result)                # never flagged: the bounds below hold at every sample
    assert_tensions_within(result, bounds=(cables.tension_min, cables.tension_max))
    assert commanded.min() >= cables.tension_min and commanded.max() <= cables.tension_max
    # Pott's tensions about the middle of [10, 100] N: measured 49.3 to 60.2 N (carriages), 30.7 to 71.7 N
    assert tensions.min() > 30.0 and tensions.max() < 72.0
    error = np.hypot(result["trajectory.x_ref"] - result["plant.x"], result["trajectory.y_ref"] - result["plant.y"])
    # measured: 0.55 mm (NCGPC) and 0.73 mm (CTC) over carriages, whose motion the law neglects; 0.024 mm
    assert error.max() < (1e-3 if robot == "paperB" else 5e-5)


@pytest.mark.parametrize("controller, peak, slack_until, settled", [("ncgpc", 1.3574e-4, 0.062, 4.2e-9),
                                                                     ("ctc", 1.3273e-4, 0.183, 1.4e-7)])
def test_under_qp_the_conventional_case_ii_starts_off_the_controllers_tensions(built, controller, peak, slack_until,
                                                                                settled):
    """The plant starts in the generator's statics, T_1 = T_o* = 50 N (start_at_rest); the controller asks
    for its own distribution from the first sample: the improved closed form (the shipped solver) 0.17 N
    off, no transient; the bounded minimum norm 40 N less on every cable, the cables go slack and the
    end-effector sinks 0.14 mm (docs/papers.md, Paper B choice: start state)."""
    ssp = built["ssps"][f"paperB_conventional_{controller}_case2"]
    runs = {solver: simulate(ssp, overrides={"controller.tension_solver": solver})[0]
            for solver in ("improved_closed_form", "qp")}
    for solver, expected in (("improved_closed_form", [49.827, 49.827, 60.173, 60.173]),
                             ("qp", [10.0, 10.0, 20.346, 20.346])):
        result = runs[solver]
        assert _columns(result, "plant.T", 4)[0] == pytest.approx([50.0, 50.0, 60.346, 60.346], abs=1e-3)
        assert _columns(result, "controller.T_set", 4)[0] == pytest.approx(expected, abs=1e-3)
    error = {solver: np.hypot(r["trajectory.x_ref"] - r["plant.x"], r["trajectory.y_ref"] - r["plant.y"])
             for solver, r in runs.items()}
    closed, qp, time = error["improved_closed_form"], error["qp"], runs["qp"]["time"]
    assert closed[:201].max() < 3e-10 and not _columns(runs["improved_closed_form"], "plant.slack", 4).any()
    assert qp.max() == pytest.approx(peak, rel=1e-3) and time[qp.argmax()] == pytest.approx(0.009)
    slack = np.flatnonzero(_columns(runs["qp"], "plant.slack", 4).any(axis=1))
    assert time[slack[0]] == pytest.approx(0.003) and time[slack[-1]] == pytest.approx(slack_until)
    assert qp[500:].max() == pytest.approx(settled, rel=0.05)
