"""Paper B's co-simulation pieces without FMI: the split plant against the monolithic elastic model,
the exact carriage step, the trajectory generator against the statics it interpolates, the PID with
offset, and the tuning formulas."""
import math

import pytest

from cdpr.integrators import rk4_step
from cdpr.pid_offset import filter_rates, integrate, pid_torques, preloaded_integrals
from cdpr.pid_tuning import motor_for_gains, open_loop_margins, pid_gains, printed_eq23_kd
from cdpr.rigid_body.geometry import cable_lengths
from cdpr.rigid_body.model import elastic_derivative, pretensioned_joint_angles, rigid_body_model
from cdpr.rigid_body.split import (
    cable_state,
    carriage_coefficients,
    carriage_step,
    force_rates,
    plant_derivative,
    plant_step,
    split_plant,
)
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import load_robot
from cdpr.trajectory_generation.errors import WaypointError
from cdpr.trajectory_generation.plan import plan_trajectory, quintic_blend, reference

ZEROS = [0.0] * 4
TAU = [2.0, 2.1, 2.2, 1.9]


@pytest.fixture(scope="module")
def model():
    return rigid_body_model(load_robot("paperB"))


@pytest.fixture(scope="module")
def moving(model):
    """A stretched, moving robot off its equilibrium: full state, plant state, carriage motion."""
    equilibrium = static_equilibrium((-0.1, 0.35, 0.05), model, 50.0)
    q = list(equilibrium.q)
    q[0] += 0.001
    q[3] += 0.002
    alpha = [a + 1e-4 * i for i, a in enumerate(pretensioned_joint_angles(equilibrium.q, equilibrium.tensions,
                                                                           ZEROS, model))]
    rates, alpha_rates, accelerations = [0.1, -0.05, 0.3, 0.2, -0.1], [0.5, -0.3, 0.2, 0.1], [0.7, -0.4]
    full = (*q, *rates, *alpha, *alpha_rates)
    plant_state = (*q[:3], *rates[:3], *alpha, *alpha_rates)
    carriages = (*q[3:], *rates[3:], *accelerations)
    return full, plant_state, carriages


def test_split_plant_is_the_monolithic_elastic_model_with_the_carriages_given(model, moving):
    full, plant_state, carriages = moving
    plant = split_plant(model, ZEROS)
    monolithic = elastic_derivative(full, TAU, ZEROS, model)
    derivative = plant_derivative((*plant_state, 0.0), TAU, carriages, plant)
    assert derivative[:6] == monolithic[0:3] + monolithic[5:8]        # end-effector, to the bit
    assert derivative[6:14] == monolithic[10:18]                      # motors
    tensions, lengths, forces, _ = cable_state(plant_state, carriages, plant)
    # the carriage rows: m_c x'' + b_c x' = F
    assert forces == pytest.approx([3.0 * monolithic[8] + 0.2 * full[8], 3.0 * monolithic[9] + 0.2 * full[9]],
                                   rel=1e-13)
    assert tensions[1] == 0.0 and min(tensions[0], tensions[2], tensions[3]) > 0.0    # one slack cable
    assert lengths == pytest.approx(cable_lengths(full[:5], model), rel=1e-15, abs=0.0)   # the geometry's


def test_force_rate_is_the_time_derivative_along_the_motion(model, moving):
    _, plant_state, carriages = moving
    plant = split_plant(model, ZEROS)
    _, _, forces, detail = cable_state(plant_state, carriages, plant)
    rates = force_rates(detail, plant_state, TAU, carriages, plant)
    derivative = plant_derivative((*plant_state, 0.0), TAU, carriages, plant)
    eps = 1e-7
    later_plant = [s + eps * d for s, d in zip(plant_state, derivative)]
    x, v, a = carriages[:2], carriages[2:4], carriages[4:]
    later_carriages = (*[xi + eps * vi for xi, vi in zip(x, v)], *[vi + eps * ai for vi, ai in zip(v, a)], *a)
    numeric = [(f1 - f0) / eps for f1, f0 in zip(cable_state(later_plant, later_carriages, plant)[2], forces)]
    assert rates == pytest.approx(numeric, rel=2e-6)
    assert abs(rates[0]) > 1e3                   # the damper's share: not a vanishing quantity


def test_plant_step_reuses_the_first_stage_without_changing_a_bit(model, moving):
    _, plant_state, carriages = moving
    plant = split_plant(model, ZEROS)
    detail = cable_state(plant_state, carriages, plant)[3]
    assert plant_step(plant_state, TAU, carriages, 1e-3, plant, detail) == plant_step(
        plant_state, TAU, carriages, 1e-3, plant)


@pytest.mark.parametrize("damping", [0.0, 0.2, 50.0, 3000.0])
def test_carriage_step_is_exact_for_a_first_order_hold(damping):
    step = carriage_step(0.1, 0.2, 5.0, 300.0, carriage_coefficients(1e-3, 3.0, damping))

    def derivative(state, force, rate):
        return (state[1], (force + rate * state[2] - damping * state[1]) / 3.0, 1.0)

    fine = (0.1, 0.2, 0.0)
    for _ in range(1000):
        fine = rk4_step(derivative, fine, 1e-6, 5.0, 300.0)
    assert step[:2] == pytest.approx(fine[:2], rel=1e-13, abs=1e-16)
    assert step[2] == pytest.approx((5.0 + 0.3 - damping * step[1]) / 3.0, rel=1e-14)


def test_quintic_blend_rests_at_both_ends():
    h = 1e-5
    for tau in (0.0, 1.0):
        sigma, slope = quintic_blend(tau)
        second = (quintic_blend(tau + h)[1] - quintic_blend(tau - h)[1]) / (2 * h)
        assert (sigma, slope) == (tau, 0.0) and abs(second) < 1e-3
    assert quintic_blend(0.5) == (0.5, 1.875)


@pytest.fixture(scope="module")
def plan(model):
    return plan_trajectory([(-0.2, 0.3, 0.0), (0.2, 0.5, math.radians(-6.0)), (0.0, 0.4, 0.0)], [4.0, 2.0],
                           model, 50.0, samples=32)


def test_references_are_the_statics_between_samples_to_a_micrometre(model, plan):
    for t in (1.37, 2.0, 4.9):
        pose, _, carriages, tensions, alpha, _ = reference(plan, t)
        exact = static_equilibrium(pose, model, 50.0)
        assert carriages == pytest.approx(exact.q[3:], abs=1e-6)
        assert tensions == pytest.approx(exact.tensions, abs=1e-4)
        stretched = pretensioned_joint_angles(exact.q, exact.tensions, ZEROS, model)
        assert alpha == pytest.approx(stretched, abs=1e-6 / model.drum_radius)
    # the stretch compensation is real: 50 N on a 0.7 m cable of EA = 1e5 N is 0.35 mm
    rigid = plan_trajectory([(-0.2, 0.3, 0.0), (0.2, 0.5, 0.0)], [4.0], model, 50.0, elastic=False)
    assert (reference(plan, 0.0)[4][0] - reference(rigid, 0.0)[4][0]) * model.drum_radius == pytest.approx(
        0.5933 * 50.0 / 1.0005e5, rel=1e-3)


def test_reference_rates_are_the_time_derivatives(plan):
    h = 1e-6
    for t in (0.7, 3.1, 5.2):
        later, earlier, now = reference(plan, t + h), reference(plan, t - h), reference(plan, t)
        assert now[1] == pytest.approx([(a - b) / (2 * h) for a, b in zip(later[0], earlier[0])], rel=1e-6)
        assert now[5] == pytest.approx([(a - b) / (2 * h) for a, b in zip(later[4], earlier[4])], rel=1e-5)
    assert reference(plan, 4.0)[1] == [0.0, 0.0, 0.0] and reference(plan, 9.0)[0] == [0.0, 0.4, 0.0]


def test_waypoint_outside_the_workspace_is_named_with_its_reason(model):
    with pytest.raises(WaypointError, match=r"waypoint 3 \(x, y, delta\) = \(0 m, 0.7 m, 0 rad\) is outside the "
                                            r"workspace: T_3 = 168.313 N is outside \[10, 100\] N"):
        plan_trajectory([(-0.2, 0.3, 0.0), (0.2, 0.5, 0.0), (0.0, 0.7, 0.0)], [4.0, 2.0], model, 50.0)
    with pytest.raises(WaypointError, match=r"waypoint 2 .* carriage 1 at x = 0.5 m is outside its travel"):
        plan_trajectory([(-0.2, 0.3, 0.0), (0.5, 0.4, 0.0)], [4.0], model, 50.0)


def test_pid_preload_holds_the_static_torques_and_the_clamp_freezes_the_integral():
    tensions = [50.0, 47.0, 61.0, 58.0]
    integrals = preloaded_integrals(tensions, [50.0] * 4, 0.04, [0.55] * 4)
    torques, _ = pid_torques(ZEROS, ZEROS, integrals, [0.6357] * 4, [0.55] * 4, [0.0121] * 4, [2.0] * 4, -10.0, 10.0)
    assert torques == pytest.approx([0.04 * t for t in tensions], rel=1e-14)
    errors = [20.0, -20.0, 0.1, -0.1]
    torques, unclamped = pid_torques(errors, ZEROS, ZEROS, [0.6357] * 4, [0.55] * 4, [0.0121] * 4, [2.0] * 4,
                                     -10.0, 10.0)
    assert torques[:2] == [10.0, -10.0] and unclamped[0] > 10.0
    assert integrate(ZEROS, errors, unclamped, -10.0, 10.0, 1e-3) == [0.0, 0.0, 1e-4, -1e-4]


def test_derivative_filter_is_the_exact_first_order_lag():
    # T_f d' + d = r with r held: d(h) = r + (d0 - r) exp(-h / T_f)
    assert filter_rates([1.0], [3.0], 0.01, 0.02) == pytest.approx([3.0 - 2.0 * math.exp(-0.5)], rel=1e-15)


def test_tuning_formulas_exact_printed_and_inverse():
    inertia, damping, margin = 4.61e-4, 7.69e-3, math.radians(60.0)
    kp, kd = pid_gains(inertia, damping, 40.0, margin, 0.55)
    printed = printed_eq23_kd(inertia, damping, 40.0, margin, 0.55)
    assert round(kp, 3) == 0.635 and round(printed, 4) == 0.0118 and kd - printed == pytest.approx(2 * 0.55 / 1600)
    crossover, achieved = open_loop_margins(kp, 0.55, printed, inertia, damping)
    assert (round(crossover, 2), round(math.degrees(achieved), 2)) == (39.45, 58.28)
    assert motor_for_gains(kp, 0.55, kd, 40.0, margin) == pytest.approx((inertia, damping), rel=1e-12)
    # the prototype's gains need 7 % less inertia and 30 % more friction than Table 2's motor
    j, b = motor_for_gains(0.6891, 0.57, 0.0102, 40.0, margin)
    assert (round(j, 7), round(b, 5)) == (4.285e-4, 0.01)
