"""Paper B physics: robot descriptions, cable geometry over carriage pulleys, dynamics, statics, PID tuning.

Golden values come from independent constructions: the tangent point found by root finding on the
pulley circle, finite differences, energy balance, hand-derived symmetric equilibria and the paper's
numbers.
"""
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from cdpr.errors import RobotError
from cdpr.integrators import rk4_step
from cdpr.pid_tuning import open_loop_margins, pid_gains
from cdpr.rigid_body.errors import DomainError, StaticsError
from cdpr.rigid_body.geometry import (
    cable_geometry,
    cable_lengths,
    joint_angles,
    length_hessians,
    length_jacobian,
    structure_matrices,
)
from cdpr.rigid_body.model import (
    elastic_derivative,
    elastic_tensions,
    pretensioned_joint_angles,
    rigid_body_model,
    rigid_derivative,
    rigid_tensions,
)
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import load_robot, robot_path

CASE_I_START, CASE_I_END = (-0.2, 0.3, 0.0), (0.2, 0.5, 0.0)
GENERAL_Q = (0.05, 0.35, 0.07, -0.03, 0.1)   # off-centre, rotated, carriages off the end-effector
# b_i: each cable to the corner on the far side of its pulley (the bundled robots), or on its own side
CROSSED = ((0.05, -0.05), (-0.05, -0.05), (-0.05, 0.05), (0.05, 0.05))
PARALLEL = ((-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05))


@pytest.fixture(scope="module")
def robot_b():
    return load_robot("paperB")


@pytest.fixture(scope="module")
def model_b(robot_b):
    return rigid_body_model(robot_b)


@pytest.fixture(scope="module")
def model_conventional():
    return rigid_body_model(load_robot("paperB_conventional"))


def _rotate(delta, point):
    c, s = math.cos(delta), math.sin(delta)
    return np.array([c * point[0] - s * point[1], s * point[0] + c * point[1]])


def constructed_cable(robot, q, i):
    """Cable i built from the description by walking round its pulley: (length, tangent point, B_i).

    The run along the guide touches the pulley straight above or below its centre; the cable then
    wraps in the sense that turns it towards B_i, and leaves at the first point where the radius is
    perpendicular to the segment to B_i (found by root finding, not by the closed form under test).
    """
    cables = robot.cables
    k = cables.carriage[i]
    carriage = robot.carriages[k]
    centre = np.array([q[3 + k] + cables.pulley_offsets[i][0], carriage.guide_y + cables.pulley_offsets[i][1]])
    winch = np.array(cables.anchors[i])
    radius = cables.pulley_radius
    b_point = np.array(q[:2]) + _rotate(q[2], cables.distal_anchors[i])
    s = math.copysign(1.0, centre[0] - winch[0])
    n = math.copysign(1.0, winch[1] - centre[1])
    sense = -s * n                      # +1 counter-clockwise

    def point(beta):
        phi = n * math.pi / 2 + sense * beta
        return centre + radius * np.array([math.cos(phi), math.sin(phi)])

    def tangency(beta):
        t = point(beta)
        return float(np.dot(b_point - t, t - centre))

    grid = np.linspace(0.0, 2 * math.pi, 4001)
    values = [tangency(b) for b in grid]
    first = next(j for j in range(len(grid) - 1) if values[j] < 0.0 <= values[j + 1])
    beta = brentq(tangency, grid[first], grid[first + 1], xtol=1e-15)
    tangent = point(beta)
    length = abs(winch[0] - centre[0]) + radius * beta + float(np.linalg.norm(b_point - tangent))
    return length, tangent, b_point, beta, centre, winch


# --- robot descriptions ----------------------------------------------------------------------------

def test_bundled_paper_b_robots_carry_their_table_values(robot_b):
    assert (robot_b.frame.width, robot_b.frame.height) == (1.2, 0.8)
    assert [c.mass for c in robot_b.carriages] == [3.0, 3.0] and robot_b.routing == "passive_carriages"
    assert robot_b.winches.drum_radius == 0.04 and robot_b.winches.inertia[0] == 4.61e-4
    assert robot_b.controller.kp == 0.6357 and robot_b.controller.tension_offset == 50.0
    assert robot_b.cables.carriage == (0, 0, 1, 1)          # the carriages' indices, from their names
    spacing = [robot_b.cables.pulley_offsets[j][0] - robot_b.cables.pulley_offsets[i][0]
               for i, j in ((0, 1), (3, 2))]
    assert spacing == pytest.approx([0.2, 0.2])            # w_cl = w_cu
    prototype = load_robot("paperB_prototype")
    assert (prototype.frame.width, prototype.end_effector.mass, prototype.winches.drum_radius,
            prototype.cables.pulley_radius, prototype.controller.kd) == (2.0, 1.8, 0.06, 0.01, 0.0102)
    conventional = load_robot("paperB_conventional")
    assert conventional.carriages == () and conventional.routing == "fixed_anchors"
    assert conventional.cables.anchors == robot_b.cables.anchors       # the fixed anchors at paperB's winches


@pytest.mark.parametrize("edit, message", [
    (("mass = 3.0 ", "mass = -3.0 "), r"carriages\[0\].mass = -3.0 must be > 0"),
    (("inertia = 2.0e-3 ", "inertai = 2.0e-3 "), r"missing field end_effector.inertia"),
    (('model = "rigid_body"', 'model = "carriage"'),
     r"robot.model = 'carriage' must be one of 'point_mass', 'rigid_body'"),
    (("tension_offset = 50.0", "tension_offset = 150.0"), r"controller.tension_offset = 150.0 must be within"),
    (("[[-0.6, 0.0], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8]]", "[[-0.6, 0.02], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8]]"),
     r"cables.winches\[0\] at y = 0.02 m runs onto its pulley .* on the end-effector's side"),
    (("[[-0.6, 0.0], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8]]", "[[-0.6, 0.03], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8]]"),
     r"cables.winches\[0\] at y = 0.03 m is not tangent to its pulley"),
    (("travel = [-0.45, 0.45]        # m, our", "travel = [-0.55, 0.45]        # m, our"),
     r"pulley of cable 1 .* reaches its winch at x = -0.6 m"),
    (('carriage = ["lower", "lower", "upper", "upper"]', 'carriage = ["lower", "upper", "upper", "upper"]'),
     r"carriage 'lower' carries 1 cable"),
    (('carriage = ["lower", "lower", "upper", "upper"]', 'carriage = ["lower", "lower", "top", "upper"]'),
     r"cables.carriage\[2\] = 'top' must be one of the carriages"),
    (("[[0.05, -0.05], [-0.05, -0.05]", "[[0.08, -0.05], [-0.05, -0.05]"),
     r"cables.distal_anchors\[0\] .* on the end-effector"),
    (("axial_damping = 20.0", ""), r"missing field cables.axial_damping"),
])
def test_carriage_robot_loader_names_the_bad_field(tmp_path, edit, message):
    _assert_rejected(tmp_path, "paperB", *edit, message)


def test_fixed_anchors_and_carriages_together_are_refused(tmp_path):
    _assert_rejected(tmp_path, "paperB_conventional", "[winches]", '[[carriages]]\nname = "lower"\n\n[winches]',
                     r"cables.anchors and \[\[carriages\]\] are both given")


def _assert_rejected(tmp_path, name, old, new, message):
    """Load a bundled robot with ``old`` replaced by ``new``; the error must match and name the file."""
    text = robot_path(name).read_text()
    assert old in text
    edited = tmp_path / f"{name}_edited.toml"
    edited.write_text(text.replace(old, new, 1))
    with pytest.raises(RobotError, match=message) as info:
        load_robot(edited)
    assert str(edited) in str(info.value)


# --- cable geometry ----------------------------------------------------------------------------------

@pytest.mark.parametrize("q", [GENERAL_Q, (-0.2, 0.3, 0.0, -0.2, -0.2), (0.3, 0.6, -0.15, 0.05, 0.4),
                               (0.0, 0.4, 0.1, 0.35, -0.35)])
def test_cable_length_and_direction_match_a_numerical_tangent_construction(robot_b, model_b, q):
    geometry = cable_geometry(q, model_b)
    for i, (length, ux, uy, _, _, tangent_length) in enumerate(geometry):
        expected, tangent, b_point, _, _, _ = constructed_cable(robot_b, q, i)
        assert length == pytest.approx(expected, abs=1e-12)
        segment = b_point - tangent
        assert tangent_length == pytest.approx(np.linalg.norm(segment), abs=1e-12)
        assert (ux, uy) == pytest.approx(tuple(segment / np.linalg.norm(segment)), abs=1e-12)


def test_wrap_angle_is_the_papers_eq_7_read_with_acos_of_signed_dx(robot_b, model_b):
    """beta = acos(L_2/BC) + acos(sign(c_x - A_x) d_x / BC), from the lengths and the construction."""
    r_p = robot_b.cables.pulley_radius
    for i, g in enumerate(cable_geometry(GENERAL_Q, model_b)):
        _, _, b_point, beta, centre, winch = constructed_cable(robot_b, GENERAL_Q, i)
        d = b_point - centre
        bc = np.linalg.norm(d)
        l2 = math.sqrt(bc * bc - r_p * r_p)
        eq7 = math.acos(l2 / bc) + math.acos(math.copysign(1.0, centre[0] - winch[0]) * d[0] / bc)
        assert eq7 == pytest.approx(beta, abs=1e-12)
        assert (g[0] - abs(winch[0] - centre[0]) - g[5]) / r_p == pytest.approx(eq7, abs=1e-9)


def test_conventional_lengths_are_straight_lines(model_conventional):
    pose = (0.1, 0.45, -0.2)
    corners = [(-0.6, 0.0), (0.6, 0.0), (0.6, 0.8), (-0.6, 0.8)]
    b = CROSSED
    expected = [np.linalg.norm(np.array(pose[:2]) + _rotate(pose[2], bi) - a) for a, bi in zip(corners, b)]
    assert cable_lengths(pose, model_conventional) == pytest.approx(expected, abs=1e-14)


@pytest.mark.parametrize("model_name, q", [("paperB", GENERAL_Q), ("paperB_conventional", GENERAL_Q[:3]),
                                           ("paperB_prototype", (0.3, 0.7, -0.1, 0.2, 0.45))])
def test_jacobian_and_hessians_match_finite_differences(model_name, q):
    model = rigid_body_model(load_robot(model_name))
    q = np.array(q)
    h = 1e-6
    steps = np.eye(len(q)) * h
    numeric = np.array([np.subtract(cable_lengths(q + e, model), cable_lengths(q - e, model)) / (2 * h)
                        for e in steps]).T
    assert np.array(length_jacobian(q, model)) == pytest.approx(numeric, abs=1e-8)
    numeric_h = np.array([np.subtract(length_jacobian(q + e, model), length_jacobian(q - e, model)) / (2 * h)
                          for e in steps]).transpose(1, 2, 0)
    assert np.array(length_hessians(q, model)) == pytest.approx(numeric_h, abs=1e-7)


def test_structure_matrices_are_the_cable_pulls_on_end_effector_and_carriages(robot_b, model_b):
    a_e, a_c = structure_matrices(GENERAL_Q, model_b)
    for i in range(4):
        _, tangent, b_point, _, centre, winch = constructed_cable(robot_b, GENERAL_Q, i)
        pull = (tangent - b_point) / np.linalg.norm(tangent - b_point)     # on B_i, towards the pulley
        arm = b_point - np.array(GENERAL_Q[:2])
        assert [row[i] for row in a_e] == pytest.approx([pull[0], pull[1], arm[0] * pull[1] - arm[1] * pull[0]],
                                                        abs=1e-12)
        # on the carriage: towards the winch along the run, and towards B_i along the free segment
        towards_winch = math.copysign(1.0, winch[0] - centre[0])
        k = robot_b.cables.carriage[i]
        assert a_c[k][i] == pytest.approx(towards_winch - pull[0], abs=1e-12)
        assert a_c[1 - k][i] == 0.0


def test_distal_anchor_inside_a_pulley_is_outside_the_domain(model_b):
    # cable 1's corner (lower right) on the centre of its pulley (left lower) at (-0.1, 0.01)
    with pytest.raises(DomainError, match="is on the pulley"):
        cable_geometry((-0.15, 0.06, 0.0, 0.0, 0.0), model_b)


def test_joint_angles_are_positive_winding_in(model_b):
    q0 = (0.0, 0.4, 0.0, 0.0, 0.0)
    lengths0 = cable_lengths(q0, model_b)
    raised = (0.0, 0.41, 0.0, 0.0, 0.0)
    alpha = joint_angles(raised, lengths0, model_b)
    change = np.subtract(cable_lengths(raised, model_b), lengths0)
    assert alpha == pytest.approx(list(-change / 0.04), abs=1e-12)
    assert alpha[0] < 0.0 < alpha[3]        # lower cables pay out, upper ones wind in


# --- dynamics ------------------------------------------------------------------------------------------

def _undamped(robot):
    return rigid_body_model(replace(robot, carriages=tuple(replace(c, damping=0.0) for c in robot.carriages),
                                    winches=replace(robot.winches, damping=(0.0,) * 4)))


def test_rigid_dynamics_conserve_energy_minus_motor_work(robot_b):
    model = _undamped(robot_b)
    tau = [2.0, 2.1, 2.3, 2.2]
    q0 = np.array(GENERAL_Q)
    lengths0 = cable_lengths(q0, model)

    def energy(state):
        q, qd = np.array(state[:5]), np.array(state[5:])
        alpha_rate = -np.array(length_jacobian(q, model)) @ qd / model.drum_radius
        kinetic = 0.5 * qd @ (np.array(model.mass) * qd) + 0.5 * np.array(model.inertia) @ alpha_rate ** 2
        return kinetic - np.dot(model.gravity, q) - np.dot(tau, joint_angles(q, lengths0, model))

    state = (*q0, 0.1, -0.05, 0.2, 0.3, -0.1)
    start = energy(state)
    for _ in range(500):
        state = rk4_step(rigid_derivative, state, 2e-4, tau, model)
    assert abs(state[2] - q0[2]) > 0.05                  # a real motion, not a standstill
    assert energy(state) == pytest.approx(start, abs=1e-9 * abs(start))


def test_rigid_tensions_balance_the_mechanism_in_motion(model_b):
    state = (*GENERAL_Q, 0.1, -0.05, 0.2, 0.3, -0.1)
    tau = [2.0, 2.1, 2.3, 2.2]
    qdd = np.array(rigid_derivative(state, tau, model_b)[5:])
    tensions = np.array(rigid_tensions(state, tau, model_b))
    jacobian = np.array(length_jacobian(GENERAL_Q, model_b))
    # M q'' + D q' = W - J_L^T T, independently of how T was eliminated
    residual = (np.array(model_b.mass) * qdd + np.array(model_b.damping) * np.array(state[5:])
                - np.array(model_b.gravity) + jacobian.T @ tensions)
    assert residual == pytest.approx(np.zeros(5), abs=1e-10)


@pytest.mark.parametrize("model_name", ["paperB", "paperB_conventional"])
def test_static_tensions_as_torques_hold_the_robot_at_rest(model_name):
    model = rigid_body_model(load_robot(model_name))
    equilibrium = static_equilibrium(CASE_I_START, model, 50.0)
    state = (*equilibrium.q, *[0.0] * len(equilibrium.q))
    tau = [model.drum_radius * t for t in equilibrium.tensions]
    assert rigid_derivative(state, tau, model) == pytest.approx([0.0] * len(state), abs=1e-10)
    assert rigid_tensions(state, tau, model) == pytest.approx(equilibrium.tensions, abs=1e-9)


def test_pretensioned_elastic_cables_rest_in_static_equilibrium(model_b):
    equilibrium = static_equilibrium(CASE_I_START, model_b, 50.0)
    lengths0 = cable_lengths(equilibrium.q, model_b)
    alpha = pretensioned_joint_angles(equilibrium.q, equilibrium.tensions, lengths0, model_b)
    state = (*equilibrium.q, *[0.0] * 5, *alpha, *[0.0] * 4)
    tau = [model_b.drum_radius * t for t in equilibrium.tensions]
    assert elastic_tensions(state, lengths0, model_b) == (pytest.approx(equilibrium.tensions, abs=1e-9), [False] * 4)
    assert elastic_derivative(state, tau, lengths0, model_b) == pytest.approx([0.0] * 18, abs=1e-8)


def test_elastic_cable_goes_slack_when_paid_out(model_b):
    q = (*CASE_I_START, -0.2, -0.2)
    lengths0 = cable_lengths(q, model_b)
    stretch = 1e-4                                      # m, cables 2-4; cable 1 paid out by 1 mm
    alpha = [-1e-3 / 0.04, stretch / 0.04, stretch / 0.04, stretch / 0.04]
    state = (*q, *[0.0] * 5, *alpha, 0.0, 0.0, 0.0, 0.5)
    tensions, slack = elastic_tensions(state, lengths0, model_b)
    assert slack == [True, False, False, False] and tensions[0] == 0.0
    unstretched = lengths0[1] - stretch
    assert tensions[1] == pytest.approx(1e5 * stretch / unstretched, rel=1e-12)
    # winding cable 4 in at 0.5 rad/s stretches it at 0.02 m/s through the 20 N s/m damper
    assert tensions[3] == pytest.approx(1e5 * stretch / (lengths0[3] - stretch) + 20.0 * 0.02, rel=1e-12)


# --- statics --------------------------------------------------------------------------------------------

def _hand_symmetric_equilibrium(robot, pose):
    """At delta = 0 both carriages sit under the end-effector, T_1 = T_2 = 50 N, and T_3 = T_4 follow
    from the vertical balance, with cable directions from the tangent construction."""
    q = (*pose, pose[0], pose[0])
    _, t1, b1, _, _, _ = constructed_cable(robot, q, 0)
    _, t3, b3, _, _, _ = constructed_cable(robot, q, 2)
    u1 = (b1 - t1) / np.linalg.norm(b1 - t1)
    u3 = (b3 - t3) / np.linalg.norm(b3 - t3)
    t_upper = (robot.end_effector.mass * 9.81 + 2 * 50.0 * u1[1]) / (-2 * u3[1])
    return q, [50.0, 50.0, t_upper, t_upper]


@pytest.mark.parametrize("pose", [CASE_I_START, CASE_I_END])
def test_case_i_poses_are_statically_feasible_as_derived_by_hand(robot_b, model_b, pose):
    equilibrium = static_equilibrium(pose, model_b, 50.0)
    q, tensions = _hand_symmetric_equilibrium(robot_b, pose)
    assert equilibrium.q == pytest.approx(q, abs=1e-9)
    assert equilibrium.tensions == pytest.approx(tensions, abs=1e-8)
    assert equilibrium.residual < 1e-9
    assert all(10.0 <= t <= 100.0 for t in equilibrium.tensions)


def test_rotated_pose_equilibrium_has_zero_residual_and_warm_start_agrees(model_b):
    pose = (0.2, 0.5, -0.1)
    cold = static_equilibrium(pose, model_b, 50.0)
    nearby = static_equilibrium((0.19, 0.49, -0.09), model_b, 50.0)
    warm = static_equilibrium(pose, model_b, 50.0, guess=nearby)
    net = np.array(model_b.gravity) - np.array(length_jacobian(cold.q, model_b)).T @ np.array(cold.tensions)
    assert np.linalg.norm(net) < 1e-9
    assert abs(cold.q[3] - cold.q[4]) > 0.02                  # the carriages really move apart
    assert warm.q == pytest.approx(cold.q, abs=1e-9)
    assert warm.tensions == pytest.approx(cold.tensions, abs=1e-7)


def test_conventional_case_i_start_tensions_balance_straight_cables(model_conventional):
    equilibrium = static_equilibrium(CASE_I_START, model_conventional, 50.0)
    corners = np.array([(-0.6, 0.0), (0.6, 0.0), (0.6, 0.8), (-0.6, 0.8)])
    b = np.array(CROSSED)
    points = np.array(CASE_I_START[:2]) + b
    pulls = (corners - points) / np.linalg.norm(corners - points, axis=1)[:, None]
    wrench = np.array([pulls[:, 0], pulls[:, 1], b[:, 0] * pulls[:, 1] - b[:, 1] * pulls[:, 0]])
    assert wrench @ np.array(equilibrium.tensions) + [0.0, -9.81, 0.0] == pytest.approx(np.zeros(3), abs=1e-12)
    assert equilibrium.tensions[0] == 50.0 and all(10.0 <= t <= 100.0 for t in equilibrium.tensions)


@pytest.mark.parametrize("model_name, pose, reason", [
    ("paperB", (0.5, 0.4, 0.0), r"carriage 1 at x = 0.5 m is outside its travel \[-0.45, 0.45\] m"),
    ("paperB_conventional", CASE_I_END, r"T_3 = 105.132 N is outside \[10, 100\] N"),
    ("paperB", (0.0, 0.7, 0.0), r"T_3 = 168.313 N is outside \[10, 100\] N; T_4 = 168.313 N"),
])
def test_infeasible_pose_raises_a_statics_error_naming_pose_and_reason(model_name, pose, reason):
    model = rigid_body_model(load_robot(model_name))
    with pytest.raises(StaticsError, match=reason) as info:
        static_equilibrium(pose, model, 50.0)
    assert f"pose (x, y, delta) = ({pose[0]:.6g} m, {pose[1]:.6g} m" in str(info.value)


def test_routing_reading_decides_the_oriented_workspace(robot_b):
    """With the parallel reading (each pulley to the corner on its own side; docs/papers.md, Paper B
    choice: routing) Case II's end pose (0, 0.4, 6 deg) is not statically feasible: T_2 passes 100 N at
    about 2 deg. The crossed routing of the bundled robot (each pulley to the opposite corner) holds it
    within 10-100 N."""
    parallel = rigid_body_model(replace(robot_b, cables=replace(robot_b.cables, distal_anchors=PARALLEL)))
    static_equilibrium((0.0, 0.4, math.radians(2.0)), parallel, 50.0)
    with pytest.raises(StaticsError, match=r"T_2 = .* is outside"):
        static_equilibrium((0.0, 0.4, math.radians(2.5)), parallel,
                           50.0, guess=static_equilibrium((0.0, 0.4, math.radians(2.0)), parallel, 50.0))
    with pytest.raises(StaticsError, match=r"no static equilibrium found|is outside"):
        static_equilibrium((0.0, 0.4, math.radians(6.0)), parallel, 50.0)
    assert robot_b.cables.distal_anchors == CROSSED
    for degrees in (6.0, 9.0, -15.0, 15.0):
        equilibrium = static_equilibrium((0.0, 0.4, math.radians(degrees)), rigid_body_model(robot_b), 50.0)
        assert all(10.0 <= t <= 100.0 for t in equilibrium.tensions)


# --- PID tuning -----------------------------------------------------------------------------------------

def test_pid_tuning_reproduces_table_1_and_meets_its_specification():
    inertia, damping, crossover, margin = 4.61e-4, 7.69e-3, 40.0, math.radians(60.0)
    kp, kd = pid_gains(inertia, damping, crossover, margin, 0.55)
    # J w^2 cos(phi) + b w sin(phi) by hand
    assert kp == pytest.approx(4.61e-4 * 1600 * 0.5 + 7.69e-3 * 40 * math.sqrt(3) / 2, rel=1e-12)
    assert kp == pytest.approx(0.6357, rel=1e-3)
    assert open_loop_margins(kp, 0.55, kd, inertia, damping) == pytest.approx((crossover, margin), rel=1e-9)
    # the paper's K_d = 0.0121 is the PD design, before K_i is added
    assert round(pid_gains(inertia, damping, crossover, margin, 0.0)[1], 4) == 0.0121
    assert kd == pytest.approx(0.012468, abs=1e-6)


def test_paper_gains_do_not_meet_sixty_degrees_on_the_motor_model():
    table_1 = open_loop_margins(0.6357, 0.55, 0.0121, 4.61e-4, 7.69e-3)
    prototype = open_loop_margins(0.6891, 0.57, 0.0102, 4.61e-4, 7.69e-3)
    assert table_1 == pytest.approx((39.71, math.radians(59.07)), abs=0.01)
    assert prototype == pytest.approx((39.83, math.radians(52.35)), abs=0.01)
