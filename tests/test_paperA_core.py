"""Paper A's physics and control maths, checked against hand derivations and independent methods."""
import math
import random

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import linprog, lsq_linear, minimize

from cdpr.control import error_dynamics_poles, ncgpc_gains
from cdpr.errors import RobotError
from cdpr.integrators import rk4_step
from cdpr.point_mass.control import computed_torque_force
from cdpr.point_mass.errors import DomainError
from cdpr.point_mass.geometry import structure_matrix
from cdpr.point_mass.model import acceleration, cable_tensions, derivative, mass_matrix_and_drift
from cdpr.robot import PointMassRobot, load_robot, robot_path
from cdpr.tension_distribution.minimum_norm import tension_distribution
from cdpr.trajectory import circle_reference


@pytest.mark.parametrize("rho", [1, 2, 3, 4])
@pytest.mark.parametrize("horizon", [0.005, 0.01, 0.1])
def test_eq28_gains_equal_the_pi_matrix_derivation(rho, horizon):
    # Pi = int_0^T Gamma^T Gamma, Gamma = [1, t, t^2/2!, ...]: integrated numerically, not in closed form
    def pi(i, j):
        return quad(lambda t: t ** i / math.factorial(i) * t ** j / math.factorial(j), 0.0, horizon,
                    epsabs=0, epsrel=1e-13)[0]
    expected = [pi(rho, j) / pi(rho, rho) for j in range(rho + 1)]
    assert ncgpc_gains(horizon, rho) == pytest.approx(expected, rel=1e-10)


def test_rho2_gains_and_closed_loop_poles():
    horizon = 0.01
    k = ncgpc_gains(horizon, 2)
    assert k == pytest.approx([10 / (3 * horizon ** 2), 10 / (4 * horizon), 1.0], rel=1e-14)
    poles = sorted(error_dynamics_poles(k), key=lambda p: p.imag)
    # (-1.25 +- j sqrt(10/3 - 1.25^2)) / T = (-1.25 +- 1.3307j) / T
    assert poles[0] * horizon == pytest.approx(complex(-1.25, -math.sqrt(10 / 3 - 1.5625)), abs=1e-12)
    assert poles[1] * horizon == pytest.approx(complex(-1.25, 1.3307), abs=1e-4)


@pytest.mark.parametrize("bad", [0, 5, 2.0])
def test_gains_refuse_undefined_relative_degree(bad):
    with pytest.raises(ValueError, match="relative degree 1 to 4"):
        ncgpc_gains(0.01, bad)


def test_mass_matrix_at_the_centre_by_hand(paper_a_model):
    # at the centre u_i = (+-1, +-1)/sqrt(2): S J S^T = 2 J I, so M_eq = (r m + 2 J / r) I
    (m11, m12, m22), (n1, n2), _ = mass_matrix_and_drift(0.0, 0.0, 0.0, 0.0, paper_a_model)
    expected = 0.01 * 0.01 + 2 * 0.0008 / 0.01
    assert (m11, m12, m22) == pytest.approx((expected, 0.0, expected), abs=1e-15)
    assert (n1, n2) == (0.0, 0.0)


def test_internal_torques_give_tension_and_no_motion(paper_a_model):
    # tau in the null space of S moves nothing; at rest every cable then carries tau_i / r
    x, y = 0.05, -0.02
    ux, uy, _ = structure_matrix(x, y, paper_a_model.anchors_x, paper_a_model.anchors_y)
    null = np.linalg.svd(np.array([ux, uy]))[2][2]
    tau = 3.0 * null / np.max(np.abs(null))
    assert acceleration(x, y, 0.0, 0.0, tau, paper_a_model) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert cable_tensions(x, y, 0.0, 0.0, tau, paper_a_model) == pytest.approx(tau / 0.01, rel=1e-12)


def test_energy_balance_with_motors_off(paper_a_model):
    # kinetic energy 1/2 m v^2 + 1/2 sum J alpha'^2 is lost at the rate sum C alpha'^2: an
    # independent check of M_eq and N (eq. 2) against first principles
    m, r, ax, ay, j, c, _ = paper_a_model

    def energy_and_loss(state):
        x, y, vx, vy = state
        ux, uy, _ = structure_matrix(x, y, ax, ay)
        rates = [(uxi * vx + uyi * vy) / r for uxi, uyi in zip(ux, uy)]
        return (0.5 * m * (vx * vx + vy * vy) + 0.5 * sum(ji * w * w for ji, w in zip(j, rates)),
                sum(ci * w * w for ci, w in zip(c, rates)))

    state, h, dissipated = (0.02, 0.01, 0.3, -0.2), 1e-5, 0.0
    e0, loss = energy_and_loss(state)
    for _ in range(2000):
        new = rk4_step(derivative, state, h, (0.0,) * 4, paper_a_model)
        dissipated += 0.5 * h * (loss + energy_and_loss(new)[1])
        state, loss = new, energy_and_loss(new)[1]
    e1 = energy_and_loss(state)[0]
    assert e0 - e1 == pytest.approx(dissipated, rel=1e-6)
    assert e1 < 0.9 * e0


def test_rk4_is_fourth_order():
    # y' = -y: global error at t = 1 falls 16-fold when h halves
    def f(s):
        return (-s[0],)
    errors = []
    for n in (10, 20):
        s = (1.0,)
        for _ in range(n):
            s = rk4_step(f, s, 1.0 / n)
        errors.append(abs(s[0] - math.exp(-1.0)))
    assert errors[0] / errors[1] == pytest.approx(16.0, rel=0.05)


def test_circle_reference_derivatives_match_finite_differences():
    t, d = 0.37, 1e-6
    p = circle_reference(t, 0.2165, 8 * math.pi, 0.1, -0.05)
    before = circle_reference(t - d, 0.2165, 8 * math.pi, 0.1, -0.05)
    after = circle_reference(t + d, 0.2165, 8 * math.pi, 0.1, -0.05)
    for i in range(4):
        assert p[i + 2] == pytest.approx((after[i] - before[i]) / (2 * d), rel=1e-7)
    assert math.hypot(p[0] - 0.1, p[1] + 0.05) == pytest.approx(0.2165, rel=1e-14)


def _unit_vectors(x, y, anchors):
    ux, uy, _ = structure_matrix(x, y, [a[0] for a in anchors], [a[1] for a in anchors])
    return ux, uy


@pytest.mark.parametrize("seed", range(4))
def test_tension_distribution_is_the_bounded_minimum_norm_solution(seed):
    rng = random.Random(seed)
    anchors = load_robot("paperA").cables.anchors
    lo, hi = [0.01] * 4, [10.0] * 4
    checked_feasible = checked_saturated = 0
    for _ in range(60):
        ux, uy = _unit_vectors(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), anchors)
        w = np.array([rng.uniform(-20, 20), rng.uniform(-20, 20)])
        forces, saturated, _ = tension_distribution((ux, uy), w, lo, hi)
        s = np.array([ux, uy])
        feasible = linprog(np.zeros(4), A_eq=s, b_eq=w, bounds=list(zip(lo, hi)), method="highs").status == 0
        assert saturated == (not feasible)
        assert np.all(np.array(forces) >= 0.01) and np.all(np.array(forces) <= 10.0)
        if feasible:
            qp = minimize(lambda f: f @ f, np.full(4, 5.0), jac=lambda f: 2 * f, method="SLSQP",
                          bounds=list(zip(lo, hi)), constraints=[{"type": "eq", "fun": lambda f, s=s, w=w: s @ f - w}],
                          options={"ftol": 1e-15, "maxiter": 500})
            assert s @ forces == pytest.approx(w, abs=1e-10)
            assert forces == pytest.approx(qp.x, abs=1e-6)
            checked_feasible += 1
        else:
            best = lsq_linear(s, w, bounds=(lo, hi), method="bvls", tol=1e-14)
            assert np.linalg.norm(s @ forces - w) <= np.linalg.norm(s @ best.x - w) * (1 + 1e-9) + 1e-12
            checked_saturated += 1
    assert checked_feasible > 5 and checked_saturated > 5


@pytest.mark.parametrize("w, saturated", [((3.0, -1.0), False), ((30.0, -10.0), True)])
def test_tension_distribution_warm_start_gives_the_same_answer(w, saturated):
    anchors = load_robot("paperA").cables.anchors
    ux, uy = _unit_vectors(0.1, 0.05, anchors)
    cold, flag, active = tension_distribution((ux, uy), w, [0.01] * 4, [10.0] * 4)
    assert flag == saturated and active.count(0) == (1 if saturated else 2)
    assert tension_distribution((ux, uy), w, [0.01] * 4, [10.0] * 4, active) == (cold, saturated, active)
    # a stale hint from the other regime, or a wrong one, still ends at the same answer
    for hint in ((0, 0, -1, -1), (0, 1, 1, 1), tuple(-a for a in active)):
        assert tension_distribution((ux, uy), w, [0.01] * 4, [10.0] * 4, hint)[:2] == (pytest.approx(cold, abs=1e-12),
                                                                                        saturated)


def test_computed_torque_force_cancels_the_dynamics(paper_a_model):
    # applying F_V exactly (no saturation) makes the plant's acceleration equal Kp e + Kd e' + a_ref
    state = (0.03, 0.1, 0.2, -0.1)
    reference = (0.04, 0.09, 0.25, -0.12, 1.0, -2.0)
    kp, kd = (400.0, 300.0), (40.0, 30.0)
    (f1, f2), ux, uy = computed_torque_force(state, reference, kp, kd, paper_a_model)
    tau, saturated, _ = tension_distribution((ux, uy), (f1, f2), [-1e9] * 4, [1e9] * 4)
    assert not saturated
    expected = [kp[i] * (reference[i] - state[i]) + kd[i] * (reference[i + 2] - state[i + 2]) + reference[i + 4]
                for i in range(2)]
    assert acceleration(*state, tau, paper_a_model) == pytest.approx(expected, rel=1e-9)


def test_end_effector_on_an_anchor_is_outside_the_domain(paper_a_model):
    with pytest.raises(DomainError, match=r"on anchor \(-0.325, -0.325\)"):
        structure_matrix(-0.325, -0.325, paper_a_model.anchors_x, paper_a_model.anchors_y)


def test_bundled_robots_load_with_their_table_values():
    robot = load_robot("paperA")
    assert isinstance(robot, PointMassRobot)
    assert robot.cables.anchors == ((-0.325, -0.325), (0.325, -0.325), (0.325, 0.325), (-0.325, 0.325))
    winches = robot.winches
    assert (robot.end_effector.mass, winches.drum_radius, winches.inertia[0], winches.damping[0]) == (0.01, 0.01,
                                                                                                     0.0008, 0.01)
    assert (winches.torque_min, winches.torque_max) == (0.01, 10.0)
    assert load_robot("paperA_table").cables.anchors[0] == (-0.325, 0.0)


@pytest.mark.parametrize("edit, message", [
    (("mass = 0.01", "mass = -1"), r"end_effector.mass = -1.0 must be > 0"),
    (("mass = 0.01 ", "massa = 0.01 "), r"missing field end_effector.mass"),
    (("torque_min = 0.01", "torque_min = 20.0"), r"torque_min = 20.0 must be below winches.torque_max = 10.0"),
    (("damping = [0.01, 0.01, 0.01, 0.01]", "damping = [0.01, 0.01]"),
     r"winches.damping .* must be a list of 4 numbers"),
    (("[[-0.325, -0.325], [0.325, -0.325], [0.325, 0.325], [-0.325, 0.325]]",
      "[[0.0, 0.0], [0.1, 0.1], [0.2, 0.2], [0.3, 0.3]]"), r"collinear and do not span the plane"),
])
def test_robot_loader_names_the_bad_field(tmp_path, edit, message):
    text = robot_path("paperA").read_text()
    assert edit[0] in text
    path = tmp_path / "robot.toml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(RobotError, match=message) as info:
        load_robot(path)
    assert str(path) in str(info.value)


def test_unknown_robot_name_lists_the_bundled_ones():
    with pytest.raises(RobotError, match="paperA, paperA_table"):
        load_robot("paperZ")

