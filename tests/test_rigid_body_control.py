"""NCGPC and CTC on the planar rigid body: the plain-float tension solvers against numpy's, the
computed-torque law against the rigid-cable plant it inverts, and the in-process reference loop."""
import math

import numpy as np
import pytest

from cdpr.control import ncgpc_gains
from cdpr.integrators import rk4_step
from cdpr.linear_algebra import least_norm
from cdpr.rigid_body.control import rigid_body_torques
from cdpr.rigid_body.geometry import length_hessians, length_jacobian, structure_matrices
from cdpr.rigid_body.model import (
    RigidBodyModel,
    elastic_tensions,
    pretensioned_joint_angles,
    rigid_body_model,
    rigid_derivative,
    rigid_tensions,
)
from cdpr.robot import load_robot
from cdpr.tension_distribution import analysis
from cdpr.tension_distribution.solvers import METHODS, solve_tensions
from cdpr.trajectory import circle_reference
from orchestrator.analyses.reference_loops import rigid_body_loop

AGREEMENT = 1e-10           # N, the plain-float tensions against numpy's


def eight_cable_body():
    """A 1.5 kg body, 0.1 m x 0.1 m, on 8 cables from fixed anchors round a 1 m x 1 m frame, two per
    corner of the body, in a vertical plane."""
    anchors = [(-0.5, -0.4), (-0.3, -0.5), (0.3, -0.5), (0.5, -0.4), (0.5, 0.4), (0.3, 0.5), (-0.3, 0.5), (-0.5, 0.4)]
    distal = [(-0.05, -0.04), (-0.04, -0.05), (0.04, -0.05), (0.05, -0.04),
              (0.05, 0.04), (0.04, 0.05), (-0.04, 0.05), (-0.05, 0.04)]
    mass = 1.5
    return RigidBodyModel(
        mass=(mass, mass, 4e-3), damping=(0.0, 0.0, 0.0), gravity=(0.0, -9.81 * mass, 0.0), coordinate=(-1,) * 8,
        pulley_x=tuple(a[0] for a in anchors), pulley_y=tuple(a[1] for a in anchors),
        winch_x=tuple(a[0] for a in anchors), run_direction=(1.0,) * 8, run_side=(1.0,) * 8, pulley_radius=0.0,
        distal_x=tuple(b[0] for b in distal), distal_y=tuple(b[1] for b in distal),
        inertia=(2e-4,) * 8, motor_damping=(5e-3,) * 8, drum_radius=0.03, tension_min=5.0, tension_max=80.0,
        travel=(), axial_stiffness=2e5, axial_damping=40.0)


# robot -> (model, circle centre (m), circle radius (m)) inside its wrench-feasible workspace
ROBOTS = {
    "paperB_conventional": (rigid_body_model(load_robot("paperB_conventional")), (-0.2, 0.3), 0.05),
    "eight_cables": (eight_cable_body(), (0.0, 0.0), 0.1),
}


def floats(*arrays):
    return [np.asarray(a, dtype=float).tolist() for a in arrays]


def compare_with_numpy(A, w, t_min, t_max):
    """Both implementations of every method on one problem; returns which ones solved it."""
    solved = {}
    for method in METHODS:
        ours, ok = solve_tensions(*floats(A, w, t_min, t_max), method)
        theirs = analysis.solve_tensions(A, w, t_min, t_max, method)
        assert ok == theirs.solved, (method, theirs.reason)
        ours = np.array(ours)
        assert np.all(ours >= t_min) and np.all(ours <= t_max), method
        if ok:
            assert np.abs(A @ ours - w).max() <= 1e-9, method
            if method != "lp":                      # "lp" returns some vertex, optimal in no sense
                assert np.abs(ours - theirs.tensions).max() <= AGREEMENT, method
        elif method in ("qp", "lp"):
            # the best effort misses the wrench by the least 1-norm, as HiGHS finds it
            assert np.abs(A @ ours - w).sum() == pytest.approx(theirs.excess, rel=1e-9, abs=1e-9), method
        solved[method] = ok
    return solved


# --- the tension solvers on plain floats ------------------------------------------------------------

def test_least_norm_is_the_pseudo_inverse_at_any_rank():
    rng = np.random.default_rng(1)
    cases = [rng.normal(size=shape) for shape in ((1, 3), (2, 4), (3, 4), (3, 8), (3, 3))]
    cases += [np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]),   # rank 2
              np.array([[1.0, -1.0], [2.0, -2.0]])]                            # rank 1
    for A in cases:
        b = rng.normal(size=A.shape[0])
        x, nu, rank = least_norm(*floats(A, b))
        assert rank == np.linalg.matrix_rank(A)
        np.testing.assert_allclose(x, np.linalg.pinv(A) @ b, rtol=0, atol=1e-14)
        np.testing.assert_allclose(A.T @ nu, x, rtol=0, atol=1e-14)
        np.testing.assert_allclose(nu, np.linalg.pinv(A.T) @ x, rtol=0, atol=1e-13)   # the least-norm nu


def test_line_by_hand():
    # 1 DOF, two opposed cables, as in tests/test_tension_solvers.py: the closed form tries
    # (10.25, 6.25), beyond t_max[0] = 10; improved holds t_0 at 10; least norm puts t_1 at its t_min
    line, t_min, t_max = [[1.0, -1.0]], [1.0, 2.0], [10.0, 20.0]
    assert solve_tensions(line, [4.0], t_min, t_max, "closed_form") == ([10.0, 6.25], False)
    assert solve_tensions(line, [4.0], t_min, t_max, "improved_closed_form") == ([10.0, 6.0], True)
    tensions, solved = solve_tensions(line, [4.0], t_min, t_max, "qp")
    assert solved and tensions == pytest.approx([6.0, 2.0], abs=1e-12)
    # the most the line produces is t_max[0] - t_min[1] = 8: the best effort gives that, with the flag
    for method in ("qp", "lp"):
        assert solve_tensions(line, [9.0], t_min, t_max, method) == ([10.0, 2.0], False)


def test_rank_lost_by_holding_a_cable_is_not_solved():
    # paper A's point mass at the centre, an infeasible force: improved holds t_0, then t_2, leaving
    # the opposed cables 1 and 3 on one line (tests/test_tension_solvers.py gives the numbers)
    root = math.sqrt(0.5)
    S = np.array([[-root, root, root, -root], [-root, -root, root, root]])
    assert compare_with_numpy(S, np.array([20.0, 0.0]), np.full(4, 0.01), np.full(4, 10.0)) == dict.fromkeys(
        METHODS, False)


def test_every_method_agrees_with_numpy_on_random_problems():
    rng = np.random.default_rng(5)
    branches = {"closed_form": 0, "improved_only": 0, "qp_from_lp": 0, "infeasible": 0}
    for trial in range(400):
        d = int(rng.integers(2, 4))
        n = int(rng.integers(d + 1, 9))
        A = rng.normal(size=(d, n))
        t_min, t_max = rng.uniform(0.0, 2.0, n), rng.uniform(3.0, 12.0, n)
        if trial % 2:               # tensions near a vertex: where the closed forms fail most
            w = A @ (np.where(rng.random(n) < 0.5, t_min, t_max) * 0.98 + 0.01 * (t_min + t_max))
        else:
            w = A @ rng.uniform(t_min - 3.0, t_max + 3.0)
        solved = compare_with_numpy(A, w, t_min, t_max)
        if solved["closed_form"]:
            branches["closed_form"] += 1
        elif solved["improved_closed_form"]:
            branches["improved_only"] += 1
        elif solved["qp"]:
            branches["qp_from_lp"] += 1
        else:
            branches["infeasible"] += 1
    # every branch was taken, the minimum-norm tensions from the LP's start among them
    assert min(branches.values()) > 0, branches


@pytest.mark.parametrize("robot", ["paperB_conventional", "paperB"])
def test_every_method_agrees_with_numpy_on_paper_b_poses(robot):
    model = rigid_body_model(load_robot(robot))
    rng = np.random.default_rng(11)
    outcomes = set()
    for _ in range(150):
        q = [*rng.uniform([-0.35, 0.2, -0.15], [0.35, 0.6, 0.15]), *rng.uniform(-0.05, 0.05, len(model.mass) - 3)]
        A = np.array(structure_matrices(q, model)[0])
        w = np.array([0.0, 9.81, 0.0]) + rng.uniform(-60.0, 60.0, 3) * [1.0, 1.0, 0.05]
        outcomes.add(tuple(compare_with_numpy(A, w, np.full(4, 10.0), np.full(4, 100.0)).values()))
    assert {(True,) * 4, (False, True, True, True), (False,) * 4} <= outcomes


# --- the computed-torque law -----------------------------------------------------------------------

def gains(horizon):
    k = ncgpc_gains(horizon, 2)
    return [k[0]] * 3, [k[1]] * 3


def pose_circle(centre, radius):
    """The circle of paper A for the centre, with the orientation swinging by 0.02 rad at 3 rad/s."""
    def reference(t):
        x, y, vx, vy, ax, ay = circle_reference(t, radius, 2.0, *centre)
        return (x, y, 0.02 * math.sin(3.0 * t), vx, vy, 0.06 * math.cos(3.0 * t), ax, ay, -0.18 * math.sin(3.0 * t))
    return reference


def random_motion(model, centre, rng):
    """A pose within 5 cm and 0.05 rad of ``centre``, carriages within 5 cm of the end-effector, a rate."""
    pose = [*(np.array([*centre, 0.0]) + rng.uniform(-0.05, 0.05, 3))]
    carriages = pose[0] + rng.uniform(-0.05, 0.05, len(model.mass) - 3)
    return [*pose, *carriages], [*rng.uniform(-0.5, 0.5, 2), rng.uniform(-1.0, 1.0)]


def random_reference(q, rng):
    """A reference pose within 1 cm and 0.01 rad of ``q``, and its rate and acceleration."""
    return [*(np.array(q[:3]) + rng.uniform(-0.01, 0.01, 3)), *rng.uniform(-0.3, 0.3, 6)]


def asked_acceleration(reference, q, rates, kp, kd):
    """``X_r'' + Kd e' + Kp e``."""
    return [reference[6 + p] + kd[p] * (reference[3 + p] - rates[p]) + kp[p] * (reference[p] - q[p]) for p in range(3)]


# the law's robots: those of the loops and paper B's, on carriages, about its Case I start
LAW_ROBOTS = {**ROBOTS, "paperB": (rigid_body_model(load_robot("paperB")), (0.0, 0.3), None)}


@pytest.mark.parametrize("robot", LAW_ROBOTS)
def test_law_by_its_formula(robot):
    """W = M_e a - W_g, A_e T = W, and tau = r T - (J (J_L a + q'^T H q') + b_m J_L q') / r with the
    carriages at rest, the Hessian term from :func:`cdpr.rigid_body.geometry.length_hessians`."""
    model, centre, _ = LAW_ROBOTS[robot]
    rng = np.random.default_rng(3)
    kp, kd = gains(0.1)
    n_q = len(model.mass)
    for _ in range(20):
        q, rates = random_motion(model, centre, rng)
        reference = random_reference(q, rng)
        wrench, tensions, tau, saturated = rigid_body_torques((*q[:3], *rates), q[3:], reference, kp, kd, model, "qp")
        assert not saturated
        a = asked_acceleration(reference, q, rates, kp, kd)
        np.testing.assert_allclose(wrench, np.array(model.mass[:3]) * a - model.gravity[:3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.array(structure_matrices(q, model)[0]) @ tensions, wrench, rtol=0, atol=1e-9)
        qd = np.r_[rates, np.zeros(n_q - 3)]
        jacobian = np.array(length_jacobian(q, model))
        convective = np.array([qd @ np.array(h) @ qd for h in length_hessians(q, model)])
        length_acceleration = jacobian[:, :3] @ a + convective
        expected = (model.drum_radius * np.array(tensions)
                    - (np.array(model.inertia) * length_acceleration + np.array(model.motor_damping) * (jacobian @ qd))
                    / model.drum_radius)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("method", METHODS)
def test_law_inverts_the_rigid_cable_plant(robot, method):
    """Under the torques of the law the rigid-cable plant's cables carry the controller's tensions and
    it accelerates as their wrench makes it: as asked, unless saturated."""
    model, centre, _ = ROBOTS[robot]
    rng = np.random.default_rng(4)
    kp, kd = gains(0.1)
    unsaturated = 0
    for _ in range(10):
        q, rates = random_motion(model, centre, rng)
        reference = random_reference(q, rng)
        _, tensions, tau, saturated = rigid_body_torques((*q, *rates), (), reference, kp, kd, model, method)
        assert rigid_tensions((*q, *rates), tau, model) == pytest.approx(tensions, abs=1e-9)
        produced = (np.array(structure_matrices(q, model)[0]) @ tensions + model.gravity) / model.mass
        acceleration = rigid_derivative((*q, *rates), tau, model)[3:]
        assert acceleration == pytest.approx(produced, abs=1e-9)
        if not saturated:
            unsaturated += 1
            assert acceleration == pytest.approx(asked_acceleration(reference, q, rates, kp, kd), abs=1e-10)
    assert unsaturated >= 5


def analytic_error(t, e0, kp, kd):
    """``e(t)`` of ``e'' + kd e' + kp e = 0`` from ``e(0) = e0``, ``e'(0) = 0``, underdamped."""
    natural = math.sqrt(kp)
    zeta = kd / (2.0 * natural)
    damped = natural * math.sqrt(1.0 - zeta * zeta)
    return math.exp(-zeta * natural * t) * (math.cos(damped * t) + zeta * natural / damped * math.sin(damped * t)) * e0


E0 = np.array([0.004, -0.003, 0.01])       # m, m, rad: the initial offset from the reference


def error_deviation(time, states, reference, kp, kd):
    """Largest deviation per axis of the tracking error from the linear error dynamics' solution."""
    errors = np.array([reference(t)[:3] for t in time]) - np.asarray(states)[:, :3]
    predicted = np.array([[analytic_error(t, e, kp[0], kd[0]) for e in E0] for t in time])
    return np.abs(errors - predicted).max(axis=0)


@pytest.mark.parametrize("robot", ROBOTS)
def test_closed_loop_error_decays_as_the_linear_error_dynamics(robot):
    """The law evaluated at every RK4 stage (continuous control) on the rigid-cable plant, 1 s at 1 ms:
    from an offset of 4 mm, 3 mm and 0.01 rad the error follows ``e'' + Kd e' + Kp e = 0`` to within
    the integration error (measured: 7e-12 on both robots)."""
    model, centre, radius = ROBOTS[robot]
    reference = pose_circle(centre, radius)
    kp, kd = gains(0.1)

    def closed_loop(timed_state):
        # the time rides along as the last state, so that every RK4 stage reads the reference at its own
        state, t = timed_state[:-1], timed_state[-1]
        _, _, tau, saturated = rigid_body_torques(state, (), reference(t), kp, kd, model, "improved_closed_form")
        assert not saturated
        return (*rigid_derivative(state, tau, model), 1.0)

    start = reference(0.0)
    states = [(*(np.array(start[:3]) - E0), *start[3:6], 0.0)]
    for _ in range(1000):
        states.append(rk4_step(closed_loop, states[-1], 1e-3))
    time, state = [s[-1] for s in states], states[-1]
    assert error_deviation(time, states, reference, kp, kd).max() < 1e-10
    assert np.abs(np.array(reference(1.0)[:3]) - state[:3]).max() < 1e-7         # and it did decay


@pytest.mark.parametrize("robot", ROBOTS)
def test_sampled_loop_tends_to_the_linear_error_dynamics(robot):
    """The same at 1 ms sample and hold (:func:`rigid_body_loop`): the hold adds a deviation of first
    order in the step (the torques are held while the pose moves), halving with the step."""
    model, centre, radius = ROBOTS[robot]
    reference = pose_circle(centre, radius)
    kp, kd = gains(0.1)
    start = reference(0.0)
    state = (*(np.array(start[:3]) - E0), *start[3:6])
    deviations = []
    for step in (1e-3, 5e-4):
        loop = rigid_body_loop(model, model, kp, kd, "qp", reference, state, step, round(1.0 / step))
        assert not loop["saturated"].any()
        deviations.append(error_deviation(loop["time"], loop["state"], reference, kp, kd))
    # measured at 1 ms: (1.4e-5 m, 1.2e-5 m, 5.7e-5 rad) on paper B's robot, (1.2e-5, 1.1e-5, 2.1e-4) on 8 cables
    assert np.all(deviations[0] < [2e-5, 2e-5, 3e-4])
    np.testing.assert_allclose(deviations[0] / deviations[1], 2.0, rtol=0.05)


@pytest.mark.parametrize("robot", ROBOTS)
def test_ncgpc_gains_give_the_ctc_torques_bit_for_bit(robot):
    model, centre, _ = ROBOTS[robot]
    rng = np.random.default_rng(8)
    for horizon in (0.01, 0.03, 0.1, 0.37):
        k = ncgpc_gains(horizon, 2)
        ctc_kp, ctc_kd = [10 / (3 * horizon ** 2)] * 3, [10 / (4 * horizon)] * 3
        assert [k[0]] * 3 == ctc_kp and [k[1]] * 3 == ctc_kd
        for _ in range(5):
            q, rates = random_motion(model, centre, rng)
            reference = random_reference(q, rng)
            for method in METHODS:
                ncgpc = rigid_body_torques((*q, *rates), (), reference, [k[0]] * 3, [k[1]] * 3, model, method)
                assert ncgpc == rigid_body_torques((*q, *rates), (), reference, ctc_kp, ctc_kd, model, method)


def test_saturation_is_flagged_with_a_best_effort_within_the_bounds():
    model = ROBOTS["paperB_conventional"][0]
    q, rates = [-0.2, 0.3, 0.0], [0.0, 0.0, 0.0]
    A = np.array(structure_matrices(q, model)[0])
    # 200 m/s^2 sideways asks 43 N (1-norm) more than four cables between 10 and 100 N give here
    reference = [*q, 0.0, 0.0, 0.0, 200.0, 0.0, 0.0]
    for method in METHODS:
        wrench, tensions, tau, saturated = rigid_body_torques((*q, *rates), (), reference, [0.0] * 3, [0.0] * 3,
                                                              model, method)
        assert saturated, method
        assert min(tensions) >= model.tension_min and max(tensions) <= model.tension_max
        assert np.abs(A @ tensions - wrench).max() > 1.0
        assert analysis.solve_tensions(A, wrench, model.tension_min, model.tension_max, "lp").excess == \
            pytest.approx(43.0, abs=0.01)
        # the torques still make the winches turn as commanded: the plant's cables carry the tensions
        assert rigid_tensions((*q, *rates), tau, model) == pytest.approx(tensions, abs=1e-9)


# --- the reference loop ----------------------------------------------------------------------------

@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("elastic", [False, True])
def test_loop_at_rest_under_gravity_holds_the_static_tensions(robot, elastic):
    model, centre, _ = ROBOTS[robot]
    n = len(model.inertia)
    q0 = (*centre, 0.0)
    static, solved = solve_tensions(structure_matrices(q0, model)[0], [-g for g in model.gravity],
                                    [model.tension_min] * n, [model.tension_max] * n, "qp")
    assert solved
    start = (*q0, 0.0, 0.0, 0.0)
    if elastic:
        start += (*pretensioned_joint_angles(q0, static, [0.0] * n, model), *[0.0] * n)
    kp, kd = gains(0.1)
    loop = rigid_body_loop(model, model, kp, kd, "qp", lambda t: (*q0, *[0.0] * 6), start, 1e-3, 200, elastic=elastic)
    # the pose to rounding; the elastic winches' angles (about 20 rad) to 1e-11 rad
    assert np.abs(loop["state"][:, :3] - q0).max() < 1e-13
    assert np.abs(loop["state"] - np.array(start)).max() < 1e-10
    np.testing.assert_allclose(loop["tensions"], np.tile(static, (201, 1)), rtol=0, atol=1e-11)
    plant = (elastic_tensions(loop["state"][-1], [0.0] * n, model)[0] if elastic
             else rigid_tensions(loop["state"][-1], loop["tau"][-1], model))
    np.testing.assert_allclose(plant, static, rtol=0, atol=1e-9)


@pytest.mark.parametrize("robot", ROBOTS)
def test_loop_with_elastic_cables_tracks_as_with_rigid_ones(robot):
    """On the circle from rest at its start, 1 s: stiff elastic cables (EA 1e5 N on paper B's robot,
    2e5 N on 8 cables) move the body within 3e-7 m and 3.5e-6 rad of the rigid-cable run (measured),
    which tracks within 1.1e-5 m."""
    model, centre, radius = ROBOTS[robot]
    n = len(model.inertia)

    def reference(t):
        x, y, vx, vy, ax, ay = circle_reference(t, radius, 2.0, *centre)
        return (x, y, 0.0, vx, vy, 0.0, ax, ay, 0.0)

    q0 = reference(0.0)[:3]
    static, _ = solve_tensions(structure_matrices(q0, model)[0], [-g for g in model.gravity], [model.tension_min] * n,
                               [model.tension_max] * n, "qp")
    kp, kd = gains(0.1)
    rigid = rigid_body_loop(model, model, kp, kd, "qp", reference, (*q0, 0.0, 0.0, 0.0), 1e-3, 1000)
    elastic_start = (*q0, 0.0, 0.0, 0.0, *pretensioned_joint_angles(q0, static, [0.0] * n, model), *[0.0] * n)
    elastic = rigid_body_loop(model, model, kp, kd, "qp", reference, elastic_start, 1e-3, 1000, elastic=True)
    assert not (rigid["saturated"].any() or elastic["saturated"].any())
    path = np.array([reference(t)[:3] for t in rigid["time"]])
    assert np.abs(path - rigid["state"][:, :3])[:, :2].max() < 2e-5
    difference = np.abs(elastic["state"][:, :3] - rigid["state"][:, :3]).max(axis=0)
    assert np.all(difference < [5e-7, 5e-7, 5e-6]) and np.all(difference > 1e-8)
