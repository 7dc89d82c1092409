"""Stiffness (paper B, Section 2.3, Figure 4): Pott's matrix against finite differences of the cable
wrench, the free carriages' Schur complement against re-balanced carriages, Pott's force distribution
with the carriages in balance, and the x-stiffness map of both schemes."""
import numpy as np
import pytest
from scipy.optimize import fsolve

from cdpr.rigid_body.geometry import cable_lengths, length_jacobian, structure_matrices
from cdpr.rigid_body.model import rigid_body_model
from cdpr.robot import load_robot
from cdpr.stiffness import (
    cable_stiffness,
    directional_stiffness,
    pott_equilibrium,
    reduced_stiffness,
    rigid_body_stiffness_matrix,
    x_stiffness_map,
)
from cdpr.tension_distribution.analysis import solve_tensions
from cdpr.workspace import grid_axes, workspace_bounds

POSES = [(0.0, 0.4, 0.0), (0.2, 0.3, 0.05), (-0.15, 0.5, -0.05)]


@pytest.fixture(scope="module", params=["paperB", "paperB_conventional"])
def model(request):
    return rigid_body_model(load_robot(request.param))


def _spring_force(model, q0, tensions0):
    """The generalized force of cables and gravity, ``W - J_L(q)^T T(q)``, with the motors locked: each
    cable a linear spring of the stiffness it has at ``q0`` about the tension it carries there."""
    lengths0 = np.array(cable_lengths(q0, model))
    k = np.array(cable_stiffness(lengths0, tensions0, model.axial_stiffness))

    def force(q):
        tensions = np.asarray(tensions0) + k * (np.array(cable_lengths(q, model)) - lengths0)
        return np.asarray(model.gravity) - np.asarray(length_jacobian(q, model)).T @ tensions
    return force


@pytest.mark.parametrize("pose", POSES)
def test_stiffness_matrix_is_minus_the_derivative_of_the_cable_wrench(model, pose):
    q0, tensions = pott_equilibrium(pose, model, 10.0, 100.0)
    K = rigid_body_stiffness_matrix(q0, tensions, model)
    force = _spring_force(model, q0, tensions)
    assert np.abs(force(q0)).max() < 1e-8                  # Pott's tensions balance the robot at q0
    h = 1e-6
    numerical = np.array([-(force(np.add(q0, h * e)) - force(np.subtract(q0, h * e))) / (2 * h)
                          for e in np.eye(len(q0))]).T
    assert np.allclose(K, numerical, rtol=1e-6, atol=1e-6 * np.abs(K).max())
    assert np.allclose(K, K.T, atol=1e-9 * np.abs(K).max())
    geometric = K - np.asarray(length_jacobian(q0, model)).T @ np.diag(
        cable_stiffness(cable_lengths(q0, model), tensions, model.axial_stiffness)) @ np.asarray(
        length_jacobian(q0, model))
    assert np.abs(geometric).max() > 1.0                   # the tension term is there, and counted


def test_free_carriages_give_the_schur_complement():
    """Push the end-effector by dx with the motors locked, let the carriages slide until they feel no
    force again, measure the force on the end-effector: that is the reduced stiffness."""
    model = rigid_body_model(load_robot("paperB"))
    q0, tensions = pott_equilibrium((0.1, 0.35, 0.03), model, 10.0, 100.0)
    force = _spring_force(model, q0, tensions)
    reduced = reduced_stiffness(rigid_body_stiffness_matrix(q0, tensions, model), range(3))
    h = 1e-5
    columns = []
    for e in np.eye(3):
        pushed = []
        for sign in (1.0, -1.0):
            pose = np.asarray(q0[:3]) + sign * h * e
            carriages = fsolve(lambda c, pose=pose: force((*pose, *c))[3:], q0[3:], xtol=1e-12)
            pushed.append(force((*pose, *carriages))[:3])
        columns.append(-(pushed[0] - pushed[1]) / (2 * h))
    assert np.allclose(reduced, np.array(columns).T, rtol=1e-5, atol=1e-5 * np.abs(reduced).max())
    held = rigid_body_stiffness_matrix(q0, tensions, model)[:3, :3]
    assert directional_stiffness(reduced, [1, 0, 0]) < 0.05 * directional_stiffness(held, [1, 0, 0])


def test_directional_stiffness_by_hand():
    K = np.diag([2000.0, 5000.0, 30.0])
    assert directional_stiffness(K, [1, 0, 0]) == pytest.approx(2000.0)
    # a force along (1, 1)/sqrt(2) on two springs in series along it: 1 / (1/2 (1/k_x + 1/k_y))
    assert directional_stiffness(K, [1, 1, 0]) == pytest.approx(1.0 / (0.5 / 2000.0 + 0.5 / 5000.0))


@pytest.mark.parametrize("pose", POSES)
def test_pott_tensions_are_the_closed_form_with_carriages_in_balance(model, pose):
    q, tensions = pott_equilibrium(pose, model, 10.0, 100.0)
    end_effector, carriage_rows = structure_matrices(q, model)
    weight = -np.asarray(model.gravity[:3])
    assert np.allclose(tensions, solve_tensions(end_effector, weight, 10.0, 100.0, "closed_form").tensions)
    assert np.allclose(np.asarray(carriage_rows).reshape(-1, 4) @ tensions, 0.0, atol=1e-9)   # none: fixed anchors
    # the closed form is the solution nearest the middle of the bounds: T - 55 N is orthogonal to the
    # null space of the end-effector's structure matrix
    null = np.linalg.svd(np.asarray(end_effector))[2][-1]
    assert abs(null @ (np.asarray(tensions) - 55.0)) < 1e-9


@pytest.mark.parametrize("pose", POSES)
def test_x_stiffness_rises_with_pretension(model, pose):
    def x_stiffness(low, high):
        q, tensions = pott_equilibrium(pose, model, low, high)
        K = rigid_body_stiffness_matrix(q, tensions, model)
        return directional_stiffness(reduced_stiffness(K, range(3)), [1, 0, 0])

    stiffness = [x_stiffness(low, low + 90.0) for low in (10.0, 20.0, 30.0)]
    assert stiffness[0] < stiffness[1] < stiffness[2]


def test_figure_4_carriages_are_much_softer_along_x():
    """Paper B, Figure 4: "a significant decrease of the stiffness ... in the x axis"."""
    maps = {}
    for name in ("paperB", "paperB_conventional"):
        robot = load_robot(name)
        xs, ys = grid_axes(workspace_bounds(robot), 0.1)
        maps[name] = x_stiffness_map(robot, xs, ys, 10.0, 100.0)
    carriages = np.array([[np.nan if v is None else v for v in row] for row in maps["paperB"]])
    fixed = np.array([[np.nan if v is None else v for v in row] for row in maps["paperB_conventional"]])
    both = np.isfinite(carriages) & np.isfinite(fixed)
    assert both.sum() > 30
    assert np.nanmax(carriages[both]) < 0.02 * np.nanmin(fixed[both])
    # the carriages follow the end-effector: along a row the x-stiffness barely changes with x
    middle = carriages[len(carriages) // 2]
    assert np.nanmax(middle) - np.nanmin(middle) < 0.01 * np.nanmax(middle)
    # and poses where the end-effector leaves the frame have no value
    assert all(v is None for v in maps["paperB_conventional"][0])
