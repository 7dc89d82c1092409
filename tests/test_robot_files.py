"""Robot files for any planar CDPR (issue 10, part 1): a user's robots written here load with the values
they give; each file that cannot work is refused with one message naming the file, the key and why,
by ``load_robot`` and by the command line; the point mass falls, and stays at rest, under gravity."""
import dataclasses
import math
import re

import numpy as np
import pytest

from cdpr.errors import RobotError
from cdpr.pid_tuning import open_loop_margins, pid_gains, pid_settings
from cdpr.point_mass import control
from cdpr.point_mass.geometry import structure_matrix
from cdpr.point_mass.model import acceleration, cable_outputs, motor_angles, point_mass_model, step_state
from cdpr.rigid_body.model import rigid_body_model
from cdpr.robot import Controller, PointMassRobot, RigidBodyRobot, load_robot, robot_path
from cdpr.workspace import wrench_feasible
from helpers.commands import cli
from helpers.robot_files import TRIANGLE
from orchestrator.cli import main

# a user's 8-cable rigid body on fixed anchors at the frame's corners and edge midpoints, each cable led to
# an end-effector corner off its line to the centre (else no cable would have a moment arm)
OCTAGON = """\
[robot]
name = "octagon"
description = "8-cable rigid body on fixed anchors"
model = "rigid_body"
gravity = [0.0, -9.81]

[frame]
width = 2.0
height = 2.0

[end_effector]
mass = 2.0
inertia = 0.01
width = 0.2
height = 0.2
initial_pose = [0.0, 1.0, 0.0]

[cables]
anchors = [[-1.0, 0.0], [1.0, 0.0], [1.0, 2.0], [-1.0, 2.0], [-1.0, 1.0], [1.0, 1.0], [0.0, 2.0], [0.0, 0.0]]
distal_anchors = [[0.1, -0.1], [-0.1, -0.1], [-0.1, 0.1], [0.1, 0.1], [-0.1, 0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, -0.1]]
tension_min = 5.0
tension_max = 200.0

[winches]
inertia = [5.0e-4, 5.0e-4, 5.0e-4, 5.0e-4, 5.0e-4, 5.0e-4, 5.0e-4, 5.0e-4]
damping = [0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01]
drum_radius = 0.03
torque_min = 0.1
torque_max = 3.0
"""  # noqa: E501 - a robot file as users write one, a cable a pair on one line
BASES = {"triangle": TRIANGLE, "octagon": OCTAGON}


def _write(tmp_path, name, old="", new=""):
    """A user's robot file: ``name`` a robot above or a bundled one, with ``old`` replaced by ``new``."""
    text = BASES[name] if name in BASES else robot_path(name).read_text()
    assert old in text
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace(old, new, 1))
    return path


# --- robots that load --------------------------------------------------------------------------------

def test_a_three_cable_point_mass_in_a_vertical_plane_loads_with_its_values(tmp_path):
    robot = load_robot(_write(tmp_path, "triangle"))
    assert isinstance(robot, PointMassRobot) and robot.gravity == (0.0, -9.81) and robot.end_effector.mass == 5.0
    assert robot.cables.anchors == ((-0.5, 0.5), (0.5, 0.5), (0.0, -0.5))
    winches = robot.winches
    assert winches.drum_radius == 0.05 and isinstance(winches.drum_radius, float)      # one radius, from the list
    assert (winches.torque_min, winches.torque_max) == (0.0, 20.0)
    assert (robot.cables.tension_min, robot.cables.tension_max) == (-math.inf, math.inf)   # none given: no bound
    assert robot.tension_range == (0.0, 400.0)                                          # the torques through the drum
    assert robot.routing == "fixed_anchors" and robot.carriages == () and robot.cable_count == 3
    described = dataclasses.asdict(robot)                       # readable generically, every section nested
    assert described["winches"]["inertia"] == (1.0e-3,) * 3 and described["controller"] is None


def test_without_a_controller_section_the_gains_meet_paper_b_specification_for_the_robot_motor(tmp_path):
    robot = load_robot(_write(tmp_path, "triangle"))
    assert robot.controller is None                                     # the loader keeps what the file says
    controller = pid_settings(robot)
    assert controller.tension_offset == 200.0                           # the middle of [0, 400] N
    assert (controller.crossover_frequency, controller.phase_margin) == (40.0, math.pi / 3)
    assert controller.ki == pytest.approx(controller.kp * 40.0 / 10.0, rel=1e-15)
    assert open_loop_margins(controller.kp, controller.ki, controller.kd, 1.0e-3, 0.01) == pytest.approx(
        (40.0, math.pi / 3), rel=1e-9)
    # paper B's robot without its [controller]: its motor and specification give Table 1's K_p (0.6357)
    text = robot_path("paperB").read_text()
    derived = pid_settings(load_robot(_write(tmp_path, "paperB", text[text.index("[controller]"):], "")))
    assert derived.kp == pytest.approx(0.6357, rel=1e-3) and derived.tension_offset == 55.0
    assert derived.kd == pid_gains(4.61e-4, 7.69e-3, 40.0, math.pi / 3, derived.ki)[1]


def test_an_eight_cable_rigid_body_on_fixed_anchors_loads_and_holds_its_weight(tmp_path):
    robot = load_robot(_write(tmp_path, "octagon"))
    assert isinstance(robot, RigidBodyRobot) and (robot.routing, robot.carriages) == ("fixed_anchors", ())
    assert (robot.cables.carriage, robot.cables.pulley_offsets, robot.cables.pulley_radius) == ((), (), None)
    assert len(robot.cables.anchors) == len(robot.cables.distal_anchors) == robot.cable_count == 8
    assert (robot.winches.torque_min, robot.winches.torque_max) == (0.1, 3.0)
    low, high = robot.tension_range
    assert (low, high) == pytest.approx((5.0, 100.0), rel=1e-15)      # 0.1/0.03 < 5 N; 3/0.03 = 100 N < 200 N
    assert pid_settings(robot).tension_offset == pytest.approx(52.5, rel=1e-15)
    model = rigid_body_model(robot)
    assert len(model.distal_x) == 8 and model.coordinate == (-1,) * 8
    found = wrench_feasible(robot, (0.0, 1.0, 0.0), low, high)
    assert found.feasible and all(low - 1e-9 <= t <= high + 1e-9 for t in found.tensions)
    # the tensions balance the weight about the centre: sum T_i u_i + m g = 0 and sum b_i x T_i u_i = 0
    force, moment = np.array([0.0, -9.81 * 2.0]), 0.0
    for (ax, ay), (bx, by), tension in zip(robot.cables.anchors, robot.cables.distal_anchors,
                                           found.tensions):
        pull = tension * (np.array([ax, ay - 1.0]) - (bx, by)) / np.hypot(ax - bx, ay - 1.0 - by)
        force += pull
        moment += bx * pull[1] - by * pull[0]
    assert np.abs(force).max() < 1e-8 and abs(moment) < 1e-8


def test_a_controller_section_is_taken_as_given(tmp_path):
    section = ("\n[controller]\ntension_offset = 30.0\ncrossover_frequency = 20.0\nphase_margin = 1.0\n"
               "kp = 1.5\nki = 0.5\nkd = 0.02\n")
    robot = load_robot(_write(tmp_path, "octagon", "", section))
    assert robot.controller == Controller(tension_offset=30.0, crossover_frequency=20.0, phase_margin=1.0,
                                          kp=1.5, ki=0.5, kd=0.02)
    assert pid_settings(robot) is robot.controller


# --- robots that are refused -------------------------------------------------------------------------

CARRIAGE_ROUTING = 'carriage = ["lower", "lower", "upper", "upper"]'
REFUSED = [
    ("triangle", "anchors = [[-0.5, 0.5], [0.5, 0.5], [0.0, -0.5]]", "anchors = [[-0.5, 0.5], [0.5, 0.5]]",
     r"cables.anchors = \[\[-0.5, 0.5\], \[0.5, 0.5\]\]: 2 points, one per cable: a point_mass robot needs "
     r"3 to 8 cables \(at least DOF \+ 1 = 3"),
    ("triangle", "anchors = [[-0.5, 0.5], [0.5, 0.5], [0.0, -0.5]]",
     "anchors = [" + ", ".join(["[0.0, 0.0]"] * 9) + "]",
     r"cables.anchors = .*: 9 points, one per cable: .* the components take at most 8"),
    ("octagon", "[0.0, 2.0], [0.0, 0.0]]", "[0.0, 2.0]]",
     r"cables.anchors = .* must be a list of 8 \[x, y\] points, one per cable"),
    ("octagon", "distal_anchors = [[0.1, -0.1], [-0.1, -0.1], [-0.1, 0.1], [0.1, 0.1], [-0.1, 0.1], [0.1, -0.1], "
                "[0.1, 0.1], [-0.1, -0.1]]", "distal_anchors = [[0.1, -0.1], [-0.1, -0.1], [-0.1, 0.1]]",
     r"cables.distal_anchors = .*: 3 points, one per cable: a rigid_body robot needs 4 to 8 cables"),
    ("triangle", "anchors = [[-0.5, 0.5], [0.5, 0.5], [0.0, -0.5]]", "anchors = [[-0.5, 0.5], [0.5, 0.5], [0.0, 0.5]]",
     r"cables.anchors = \[\[-0.5, 0.5\], \[0.5, 0.5\], \[0.0, 0.5\]\] are collinear and do not span the plane"),
    ("paperB", CARRIAGE_ROUTING, 'carriage = ["lower", "lower", "lower", "lower"]',
     r"cables.carriage = \['lower', 'lower', 'lower', 'lower'\]: carriage 'upper' carries 0 cable\(s\); it "
     r"needs at least 2"),
    ("triangle", "torque_min = 0.0", "torque_min = 20.0",
     r"winches.torque_min = 20.0 must be below winches.torque_max = 20.0"),
    ("octagon", "tension_min = 5.0", "tension_min = 300.0",
     r"cables.tension_min = 300.0 must be below cables.tension_max = 200.0"),
    ("triangle", "[cables]\n", "[cables]\ntension_min = 50.0\ntension_max = 10.0\n",
     r"cables.tension_min = 50.0 must be below cables.tension_max = 10.0"),
    ("triangle", "[cables]\n", "[cables]\ntension_min = 500.0\n",
     r"cables.tension_min/max and winches.torque_min/max over winches.drum_radius leave no tension at rest "
     r"\(within both: \[500.0, 400.0\] N\)"),
    ("triangle", "[cables]\n", "[cables]\nanchor = [[0.0, 0.0]]\n",
     r"unknown key cables.anchor \(not a field of a point_mass robot\)"),
    ("triangle", "[cables]\n", "[frame]\nwidth = 1.0\n\n[cables]\n",
     r"unknown key frame \(not a field of a point_mass robot\)"),
    ("octagon", "tension_min = 5.0", "pulley_radius = 0.01\ntension_min = 5.0",
     r"unknown key cables.pulley_radius \(not a field of a rigid_body robot with fixed anchors\)"),
    ("paperB", 'model = "rigid_body"', 'model = "rigid_body"\nscheme = "passive_carriages"',
     r"unknown key robot.scheme \(not a field of a rigid_body robot with carriages\)"),
    ("paperB", "mass = 3.0 ", 'colour = "red"\nmass = 3.0 ',
     r"unknown key carriages\[0\].colour \(not a field of a rigid_body robot with carriages\)"),
    ("triangle", "[cables]\n", "[cables]\naxial_stiffness = 1.0e5\n",
     r"cables.axial_stiffness = 100000.0: a point_mass robot's cables are rigid .* elastic cables need "
     r"robot.model = 'rigid_body'"),
    ("triangle", "drum_radius = [0.05, 0.05, 0.05]", "drum_radius = [0.05, 0.04, 0.05]",
     r"winches.drum_radius = \[0.05, 0.04, 0.05\] must be the same for every cable \(the models use one drum "
     r"radius r\)"),
    ("octagon", "[winches]", '[[carriages]]\nname = "lower"\n\n[winches]',
     r"cables.anchors and \[\[carriages\]\] are both given"),
    ("octagon", "anchors = [[-1.0, 0.0]", "winch_points = [[-1.0, 0.0]",
     r"missing field cables.anchors \(fixed anchors\), or \[\[carriages\]\] with cables.carriage"),
    ("triangle", 'model = "point_mass"', 'model = "carriage"',
     r"robot.model = 'carriage' must be one of 'point_mass', 'rigid_body'"),
    ("triangle", "inertia = [1.0e-3, 1.0e-3, 1.0e-3]", "inertia = [1.0e-3, 2.0e-3, 1.0e-3]",
     r"missing section \[controller\]: its gains are derived for one motor \(eq. 21\) and winches.inertia = "
     r"\[0.001, 0.002, 0.001\], winches.damping = \[0.01, 0.01, 0.01\] differ between cables"),
    ("triangle", "mass = 5.0", "mas = 5.0",
     r"missing field end_effector.mass \(is end_effector.mas a misspelling\?\)"),
]
IDS = ["2 cables", "9 cables", "anchors not one per cable", "rigid body on 3 cables", "collinear anchors",
       "carriage without cable", "torque min = max", "tension min > max", "point mass tension min > max",
       "tension and torque bounds disjoint", "unknown key", "unknown section", "key of another layout",
       "old scheme key", "unknown key in a carriage", "elastic point mass", "unequal drum radii",
       "anchors and carriages", "neither anchors nor carriages", "old model name",
       "no controller, unequal motors", "misspelt key"]


def _refused(path):
    """The one message :func:`load_robot` refuses ``path`` with."""
    with pytest.raises(RobotError) as info:
        load_robot(path)
    return str(info.value)


def _robot_commands(path, out):
    """The command lines that take a robot file: ``workspace FILE`` and ``build --robot FILE``."""
    return [["workspace", str(path), "--out", str(out)], ["build", "--robot", str(path), "--out", str(out)]]


@pytest.mark.parametrize("name, old, new, message", REFUSED, ids=IDS)
def test_a_robot_file_that_cannot_work_is_refused_with_one_message(tmp_path, capsys, name, old, new, message):
    path = _write(tmp_path, name, old, new)
    text = _refused(path)
    assert text.startswith(f"{path}: ") and "\n" not in text
    assert re.match(message, text[len(f"{path}: "):]), text
    for argv in _robot_commands(path, tmp_path / "never"):   # the command line's code, in this process
        code = main(argv)
        assert (code, *capsys.readouterr()) == (1, "", f"error: {text}\n"), argv[0]
        assert not (tmp_path / "never").exists()                        # nothing built or written


@pytest.mark.parametrize("command", [0, 1], ids=["workspace", "build"])
def test_the_installed_command_line_refuses_a_robot_file_that_cannot_work_with_its_one_message(tmp_path, command):
    """As a user runs it, in a process of its own: exit 1, the one message, nothing else printed or written
    (every refusal of :data:`REFUSED` takes this path; the test above holds each to its message)."""
    path = _write(tmp_path, *REFUSED[0][:3])
    done = cli(*_robot_commands(path, tmp_path / "never")[command])
    assert (done.returncode, done.stdout, done.stderr) == (1, "", f"error: {_refused(path)}\n")
    assert not (tmp_path / "never").exists()


# --- gravity on the point mass -----------------------------------------------------------------------

def _triangle_model(tmp_path, **changes):
    return point_mass_model(load_robot(_write(tmp_path, "triangle")))._replace(**changes)


@pytest.mark.parametrize("gravity", [(0.0, -9.81), (3.0, -4.0)])
def test_with_zero_torques_and_massless_winches_the_point_mass_falls_at_g(tmp_path, kernels, gravity):
    model = _triangle_model(tmp_path, inertia=(0.0,) * 3, damping=(0.0,) * 3, gravity=gravity)
    assert acceleration(0.1, 0.05, 0.0, 0.0, (0.0,) * 3, model) == pytest.approx(gravity, rel=1e-14)
    h = 0.01
    expected = (0.1 + 0.5 * gravity[0] * h * h, 0.05 + 0.5 * gravity[1] * h * h, gravity[0] * h, gravity[1] * h)
    for step in (step_state, kernels.step_state):
        assert step((0.1, 0.05, 0.0, 0.0), (0.0,) * 3, h, model) == pytest.approx(expected, rel=1e-13, abs=1e-16)


def test_with_zero_torques_the_winches_inertia_slows_the_fall(tmp_path, kernels):
    """``(r m I + S J S^T / r) X'' = r m g`` at rest, solved here by numpy: slower than g, and not straight
    down where the cables pull unevenly."""
    model = _triangle_model(tmp_path)
    x, y = 0.1, 0.05
    ux, uy, _ = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    s = np.array([ux, uy])
    r, m = model.drum_radius, model.mass
    expected = np.linalg.solve(r * m * np.eye(2) + s @ np.diag(model.inertia) @ s.T / r, r * m * np.array([0.0, -9.81]))
    assert acceleration(x, y, 0.0, 0.0, (0.0,) * 3, model) == pytest.approx(tuple(expected), rel=1e-12)
    assert -9.0 < expected[1] < -8.0 and expected[0] > 0.1
    h = 1e-6                                 # short enough that the damping of the rates gained is below 1e-6
    for step in (step_state, kernels.step_state):
        assert step((x, y, 0.0, 0.0), (0.0,) * 3, h, model)[2:] == pytest.approx(tuple(h * expected), rel=1e-6)


def test_energy_with_gravity_is_lost_only_to_the_winch_damping(tmp_path):
    """Kinetic energy of the mass and winches minus ``m g . X`` falls at the rate ``sum C alpha'^2``,
    the motor rates from :func:`motor_angles`: an independent check of the weight in ``N``."""
    model = _triangle_model(tmp_path, gravity=(2.0, -9.81))
    m, g = model.mass, model.gravity

    def energy_and_loss(state):
        x, y, vx, vy = state
        _, rates = motor_angles(x, y, vx, vy, model)
        kinetic = 0.5 * m * (vx * vx + vy * vy) + 0.5 * sum(j * w * w for j, w in zip(model.inertia, rates))
        return kinetic - m * (g[0] * x + g[1] * y), sum(c * w * w for c, w in zip(model.damping, rates))

    state, h, dissipated = (0.05, 0.1, 0.2, -0.1), 1e-5, 0.0
    e0, loss = energy_and_loss(state)
    for _ in range(2000):
        new = step_state(state, (0.0,) * 3, h, model)
        dissipated += 0.5 * h * (loss + energy_and_loss(new)[1])
        state, loss = new, energy_and_loss(new)[1]
    assert e0 - energy_and_loss(state)[0] == pytest.approx(dissipated, rel=1e-6)
    assert dissipated > 1e-4


def _static_torques(model, x, y, third_tension):
    """``tau = r T`` with ``S T + m g = 0`` and ``T_3`` chosen (3 cables, 2 equations)."""
    ux, uy, _ = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    weight = np.array(model.gravity) * model.mass
    first_two = np.linalg.solve(np.array([ux[:2], uy[:2]]), -weight - third_tension * np.array([ux[2], uy[2]]))
    tensions = [*first_two, third_tension]
    assert min(tensions) > 0.0
    return [model.drum_radius * t for t in tensions], tensions


def test_at_rest_under_gravity_the_static_tensions_as_torques_hold_the_point_mass(tmp_path, kernels):
    model = _triangle_model(tmp_path)
    start = (0.1, 0.05, 0.0, 0.0)
    tau, tensions = _static_torques(model, *start[:2], 20.0)
    for step, outputs in ((step_state, cable_outputs), (kernels.step_state, kernels.cable_outputs)):
        state = start
        for _ in range(1000):
            state = step(state, tau, 1e-3, model)
        assert max(abs(a - b) for a, b in zip(state, start)) < 1e-12
        assert outputs(*state, tau, model)[:3] == pytest.approx(tensions, rel=1e-12)


def test_the_computed_torque_law_holds_the_nominal_weight(tmp_path, kernels):
    """On the reference at rest the law asks ``F_V = N = -r m g``; its torques hold the mass still."""
    model = _triangle_model(tmp_path)
    state, reference = (0.1, 0.05, 0.0, 0.0), (0.1, 0.05, 0.0, 0.0, 0.0, 0.0)
    weight = model.drum_radius * model.mass * 9.81
    (f1, f2), _, _ = control.computed_torque_force(state, reference, (100.0, 100.0), (20.0, 20.0), model)
    assert (f1, f2) == pytest.approx((0.0, weight), rel=1e-15, abs=1e-15)
    for distributed_torques in (control.distributed_torques, kernels.distributed_torques):
        force, tau, saturated, _ = distributed_torques(state, reference, (100.0, 100.0), (20.0, 20.0), model,
                                                       [0.0] * 3, [20.0] * 3)
        assert force == pytest.approx((0.0, weight), rel=1e-15, abs=1e-15) and not saturated
        assert acceleration(*state, tau, model) == pytest.approx((0.0, 0.0), abs=1e-12)


# --- motor angles of rigid cables --------------------------------------------------------------------

@pytest.mark.parametrize("state", [(0.1, 0.05, 0.3, -0.2), (-0.2, 0.3, -1.0, 0.5)])
def test_motor_angles_are_minus_the_cable_lengths_over_r_and_their_rates_a_finite_difference(tmp_path, state):
    model = _triangle_model(tmp_path)
    x, y, vx, vy = state
    alpha, alpha_dot = motor_angles(*state, model)
    _, _, lengths = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    assert alpha == [-length / 0.05 for length in lengths]
    dt = 1e-6
    ahead, _ = motor_angles(x + vx * dt, y + vy * dt, vx, vy, model)
    behind, _ = motor_angles(x - vx * dt, y - vy * dt, vx, vy, model)
    assert alpha_dot == pytest.approx([(a - b) / (2 * dt) for a, b in zip(ahead, behind)], rel=1e-7)
