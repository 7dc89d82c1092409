"""The general tension solvers against hand-worked cases, against each other and against the hot path."""
import itertools
import math

import numpy as np
import pytest

from cdpr.point_mass.geometry import structure_matrix
from cdpr.point_mass.model import point_mass_model
from cdpr.robot import load_robot
from cdpr.tension_distribution.analysis import METHODS, solve_tensions
from cdpr.tension_distribution.minimum_norm import tension_distribution

PAPER_A = point_mass_model(load_robot("paperA"))
TAU_MIN, TAU_MAX = 0.01, 10.0          # N m, paper A's torque range


def paper_a_matrix(x, y):
    ux, uy, _ = structure_matrix(x, y, PAPER_A.anchors_x, PAPER_A.anchors_y)
    return np.array([ux, uy])


def planar_body_matrix(x, y, delta):
    """Rows force x, force y, moment about the body's centre, of paper B's conventional scheme: cables
    straight from the frame corners (W = 1.2 m, H = 0.8 m) to the corners of the 0.1 m square body."""
    anchors = np.array([[-0.6, 0.0], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8]])
    corners = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])
    c, s = math.cos(delta), math.sin(delta)
    arms = corners @ np.array([[c, s], [-s, c]])            # R(delta) b_i, as rows
    u = anchors - (np.array([x, y]) + arms)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return np.vstack([u.T, arms[:, 0] * u[:, 1] - arms[:, 1] * u[:, 0]])


def assert_solution(result, A, w, t_min, t_max):
    assert result.solved and result.reason == "" and result.excess == 0.0
    t = result.tensions
    np.testing.assert_allclose(A @ t, w, rtol=0, atol=1e-9)
    assert np.all(t >= t_min) and np.all(t <= t_max)


# --- 1 DOF, two opposed cables on a line: t_0 pulls +x, t_1 pulls -x ---------------------------------

LINE = [[1.0, -1.0]]
LINE_MIN, LINE_MAX = [1.0, 2.0], [10.0, 20.0]


def test_line_by_hand():
    # t_m = (5.5, 11) produces -5.5; the closed form adds (9.5/2)(1, -1): t_0 = 10.25 > 10
    closed = solve_tensions(LINE, [4.0], LINE_MIN, LINE_MAX, "closed_form")
    assert (closed.solved, closed.tensions, closed.cable, closed.bound) == (False, None, 0, "t_max")
    assert closed.excess == pytest.approx(0.25)
    assert "t[0] = 10.25 exceeds t_max[0] = 10 by 0.25" in closed.reason
    # improved: t_0 held at 10, then t_1 = 10 - 4
    improved = solve_tensions(LINE, [4.0], LINE_MIN, LINE_MAX, "improved_closed_form")
    np.testing.assert_allclose(improved.tensions, [10.0, 6.0], rtol=0, atol=1e-12)
    # least norm: t_1 at its lower bound 2, t_0 = 6
    np.testing.assert_allclose(solve_tensions(LINE, [4.0], LINE_MIN, LINE_MAX).tensions, [6.0, 2.0],
                               rtol=0, atol=1e-12)
    assert_solution(solve_tensions(LINE, [4.0], LINE_MIN, LINE_MAX, "lp"), np.array(LINE), [4.0],
                    LINE_MIN, LINE_MAX)


def test_line_infeasible_names_the_cable_and_bound():
    # the most the line produces is t_max_0 - t_min_1 = 8 < 9
    closed = solve_tensions(LINE, [9.0], LINE_MIN, LINE_MAX, "closed_form")
    assert (closed.cable, closed.bound) == (0, "t_max") and closed.excess == pytest.approx(2.75)
    improved = solve_tensions(LINE, [9.0], LINE_MIN, LINE_MAX, "improved_closed_form")
    assert (improved.solved, improved.cable, improved.bound) == (False, 1, "t_min")
    assert improved.excess == pytest.approx(1.0)
    assert "with t[0] held at t_max[0] = 10, t[1] = 1 is below t_min[1] = 2 by 1" in improved.reason
    for method in ("qp", "lp"):
        result = solve_tensions(LINE, [9.0], LINE_MIN, LINE_MAX, method)
        assert (result.solved, result.tensions, result.cable, result.bound) == (False, None, None, None)
        assert result.excess == pytest.approx(1.0)
        assert "needs y.w = 9, but the cables produce at most 8, with t[0] at t_max and t[1] at t_min" \
            in result.reason


def test_line_at_the_edge_of_the_feasible_set():
    # w = 8 is produced only by t = (10, 2); 1e-6 more is not produced at all
    for method in METHODS:
        edge = solve_tensions(LINE, [8.0], LINE_MIN, LINE_MAX, method)
        if method != "closed_form":                      # the closed form tries (12.25, 4.25)
            np.testing.assert_allclose(edge.tensions, [10.0, 2.0], rtol=0, atol=1e-12)
        beyond = solve_tensions(LINE, [8.0 + 1e-6], LINE_MIN, LINE_MAX, method)
        assert not beyond.solved
        if method in ("qp", "lp"):
            assert beyond.excess == pytest.approx(1e-6, rel=1e-6)


# --- paper A's point mass at the centre: S = [u_i], u_i = (+-1, +-1)/sqrt(2), S S^T = 2 I -------------

def test_symmetric_point_mass_at_the_centre_by_hand():
    S = paper_a_matrix(0.0, 0.0)
    root = math.sqrt(0.5)
    np.testing.assert_allclose(S, [[-root, root, root, -root], [-root, -root, root, root]], atol=1e-15)
    # S t_m = 0 for equal bounds, S^+ = S^T / 2: t = t_m + S^T w / 2
    expected = 5.005 + np.array([-1.0, 1.0, 1.0, -1.0]) * root / 2
    for method in ("closed_form", "improved_closed_form"):
        np.testing.assert_allclose(solve_tensions(S, [1.0, 0.0], TAU_MIN, TAU_MAX, method).tensions,
                                   expected, rtol=0, atol=1e-12)
    # least norm: S^+ w has t_0, t_3 < 0, so they sit at 0.01; t_1 = t_2 = (1 + 0.01 sqrt 2) / sqrt 2
    least = solve_tensions(S, [1.0, 0.0], TAU_MIN, TAU_MAX, "qp").tensions
    np.testing.assert_allclose(least, [0.01, root + 0.01, root + 0.01, 0.01], rtol=0, atol=1e-12)
    hot, saturated, _ = tension_distribution(S, (1.0, 0.0), [TAU_MIN] * 4, [TAU_MAX] * 4)
    assert not saturated
    np.testing.assert_allclose(least, hot, rtol=0, atol=1e-12)


def test_symmetric_point_mass_infeasible():
    S = paper_a_matrix(0.0, 0.0)
    # along x the cables produce at most (10 + 10 - 0.01 - 0.01) / sqrt 2 < 20, with y = 0
    for method in ("qp", "lp"):
        result = solve_tensions(S, [20.0, 0.0], TAU_MIN, TAU_MAX, method)
        assert not result.solved
        assert result.excess == pytest.approx(20.0 - 19.98 / math.sqrt(2), abs=1e-9)
    closed = solve_tensions(S, [20.0, 0.0], TAU_MIN, TAU_MAX, "closed_form")
    assert (closed.cable, closed.bound) == (0, "t_min")
    assert closed.excess == pytest.approx(0.01 - (5.005 - 10.0 / math.sqrt(2)), abs=1e-12)
    # improved holds t_0 at t_min, then t_2 at t_max; t_1 and t_3 are opposed, one line: rank 1
    improved = solve_tensions(S, [20.0, 0.0], TAU_MIN, TAU_MAX, "improved_closed_form")
    assert (improved.solved, improved.cable, improved.bound) == (False, 2, "t_max")
    # with t_0 at 0.01, the closed form of cables 1-3 (Gram [[1.5, -0.5], [-0.5, 1.5]]) gives
    # t_2 = 5.005 + (20 - 9.99 / sqrt 2) / sqrt 2 = 10 sqrt 2 + 0.01
    assert improved.excess == pytest.approx(10.0 * math.sqrt(2) - 9.99, abs=1e-12)
    assert "t[0] held at t_min[0] = 0.01, t[2] held at t_max[2] = 10" in improved.reason
    assert "the free cables t[1], t[3] cannot produce the rest of the wrench (their columns have rank 1" \
        in improved.reason


# --- cross-checks on random wrenches -----------------------------------------------------------------

def test_methods_agree_with_each_other_and_the_hot_path_for_paper_a():
    rng = np.random.default_rng(7)
    lo, hi = [TAU_MIN] * 4, [TAU_MAX] * 4
    outcomes = {"feasible": 0, "infeasible": 0, "closed_form": 0, "improved_only": 0}
    for _ in range(300):
        x, y = rng.uniform(-0.25, 0.25, 2)
        S = paper_a_matrix(x, y)
        w = rng.uniform(-14.0, 14.0, 2)
        hot, saturated, _ = tension_distribution(S, w, lo, hi)
        results = {method: solve_tensions(S, w, TAU_MIN, TAU_MAX, method) for method in METHODS}
        for result in results.values():
            if result.solved:
                assert_solution(result, S, w, TAU_MIN, TAU_MAX)
        assert results["lp"].solved == results["qp"].solved == (not saturated)
        if saturated:
            outcomes["infeasible"] += 1
            assert not (results["closed_form"].solved or results["improved_closed_form"].solved)
            # the 1-norm of the missed wrench lies between the 2-norm the hot path misses and sqrt 2 times it
            missed = math.hypot(*(S @ hot - w))
            assert missed - 1e-9 <= results["lp"].excess <= math.sqrt(2) * missed + 1e-9
            continue
        outcomes["feasible"] += 1
        np.testing.assert_allclose(results["qp"].tensions, hot, rtol=0, atol=1e-8)
        if results["closed_form"].solved:
            outcomes["closed_form"] += 1
            assert results["improved_closed_form"].solved       # it starts with the same solve
        elif results["improved_closed_form"].solved:
            outcomes["improved_only"] += 1
    # every branch above was taken, so none of the checks is vacuous
    assert min(outcomes.values()) > 0, outcomes


def test_planar_rigid_body_against_the_segment_of_solutions():
    """3 DOF, 4 cables: the solutions are the segment ``t = A^+ w + lam h`` (``h`` spans the null space)
    cut by the bounds, so feasibility, the closed form (``lam = h . t_m / h . h``) and the least norm
    (``lam = 0`` clipped to the segment, as ``A^+ w`` is orthogonal to ``h``) follow by hand."""
    rng = np.random.default_rng(11)
    t_min, t_max = 10.0, 100.0                         # N, paper B's range
    weight = np.array([0.0, 1.0 * 9.81, 0.0])          # m_e g held up, N
    seen = {"feasible": 0, "infeasible": 0, "closed_form": 0, "closed_form_failed": 0}
    for _ in range(150):
        pose = rng.uniform([-0.35, 0.2, -0.15], [0.35, 0.6, 0.15])
        A = planar_body_matrix(*pose)
        w = weight + rng.uniform(-60.0, 60.0, 3) * [1.0, 1.0, 0.05]
        particular = np.linalg.pinv(A) @ w
        h = np.linalg.svd(A)[2][-1]
        with np.errstate(divide="ignore"):
            ends = np.sort([(t_min - particular) / h, (t_max - particular) / h], axis=0)
        lam_lo, lam_hi = ends[0].max(), ends[1].min()
        feasible = lam_lo <= lam_hi
        results = {method: solve_tensions(A, w, t_min, t_max, method) for method in METHODS}
        assert results["lp"].solved == results["qp"].solved == feasible
        for result in results.values():
            if result.solved:
                assert_solution(result, A, w, t_min, t_max)
        lam_closed = h @ np.full(4, 55.0) / (h @ h)
        assert results["closed_form"].solved == (lam_lo <= lam_closed <= lam_hi)
        if not feasible:
            seen["infeasible"] += 1
            continue
        seen["feasible"] += 1
        seen["closed_form" if results["closed_form"].solved else "closed_form_failed"] += 1
        np.testing.assert_allclose(results["qp"].tensions, particular + np.clip(0.0, lam_lo, lam_hi) * h,
                                   rtol=0, atol=1e-8)
    assert min(seen.values()) > 0, seen


def least_norm_by_enumeration(A, w, t_min, t_max):
    """The bounded least-norm tensions by brute force: the optimum holds some cables at bounds and is
    the least-norm solution for the rest, so it is the smallest-norm such candidate within the bounds."""
    best = None
    for pattern in itertools.product((None, "t_min", "t_max"), repeat=A.shape[1]):
        free = np.array([p is None for p in pattern])
        t = np.array([t_min[i] if p == "t_min" else t_max[i] if p == "t_max" else 0.0
                      for i, p in enumerate(pattern)])
        rest = w - A[:, ~free] @ t[~free]
        t[free] = np.linalg.lstsq(A[:, free], rest, rcond=None)[0]
        if (np.abs(A @ t - w).max() < 1e-9 and np.all(t >= t_min - 1e-12) and np.all(t <= t_max + 1e-12)
                and (best is None or t @ t < best @ best)):
            best = t
    return best


def test_least_norm_matches_enumeration_for_six_cables_and_three_dof():
    rng = np.random.default_rng(3)
    t_min, t_max = rng.uniform(0.0, 2.0, 6), rng.uniform(8.0, 12.0, 6)
    holding = 0
    for _ in range(12):
        A = rng.normal(size=(3, 6))
        w = A @ rng.uniform(t_min, t_max)                  # feasible by construction
        result = solve_tensions(A, w, t_min, t_max)
        assert_solution(result, A, w, t_min, t_max)
        np.testing.assert_allclose(result.tensions, least_norm_by_enumeration(A, w, t_min, t_max),
                                   rtol=0, atol=1e-9)
        holding += np.any(np.isclose(result.tensions, t_min)) or np.any(np.isclose(result.tensions, t_max))
    assert holding > 6                                     # most answers hold a cable at a bound


# --- malformed input -----------------------------------------------------------------------------------

@pytest.mark.parametrize("arguments, message", [
    (([[1.0, -1.0]], [1.0], 1.0, 10.0, "simplex"), "method 'simplex' is not one of closed_form"),
    (([[1.0, -1.0], [0.0, 1.0]], [1.0, 0.0], 1.0, 10.0),
     r"shape \(2, 2\): expected \(m, n\) with 1 <= m < n"),
    (([[1.0, -1.0]], [1.0, 0.0], 1.0, 10.0), r"wrench of shape \(2,\): expected \(1,\)"),
    (([[1.0, -1.0]], [1.0], [1.0, 2.0, 3.0], 10.0), r"t_min of shape \(3,\): expected a number or \(2,\)"),
    (([[1.0, -1.0]], [1.0], [1.0, 12.0], 10.0), r"t_min\[1\] = 12 must be below t_max\[1\] = 10"),
    (([[1.0, -1.0]], [math.nan], 1.0, 10.0), "wrench .nan. is not finite"),
    (([[1.0, -1.0, 0.0], [2.0, -2.0, 0.0]], [1.0, 2.0], 1.0, 10.0), "has rank 1 < m = 2: a singular pose"),
])
def test_malformed_input_is_refused_with_the_reason(arguments, message):
    with pytest.raises(ValueError, match=message):
        solve_tensions(*arguments)
