"""The trajectory generator's statics and splines on plain floats (:mod:`cdpr.rigid_body.statics`,
:mod:`cdpr.trajectory_generation.cubic_spline`) against the numpy/scipy code they replace
(``tests/helpers/scipy_statics.py``: scipy's Levenberg-Marquardt and ``CubicSpline``), on every waypoint
and sample of Cases I-VI and the prototype's move, and through the built BezierTrajectory FMU."""
import random

import numpy as np
import pytest

from cdpr.rigid_body.model import rigid_body_model
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import load_robot
from cdpr.trajectory_generation.cubic_spline import linspace, not_a_knot_spline
from cdpr.trajectory_generation.plan import plan_trajectory, reference
from helpers import scipy_statics
from orchestrator.studies.paper_b import CASES, PROTOTYPE_MOVE, PROTOTYPE_OFFSETS, radians

# (system, parameter sets applied) -> (robot, trajectory, T_o*): the runs of the shipped systems whose
# generator has carriages that the paper B tests make
SYSTEMS = {**{(f"paperB_{key}", ()): ("paperB", case, 50.0) for key, case in CASES.items()},
           **{("paperB_prototype_horizontal", (f"resources/paperB_prototype_T{t:g}.ssv",)):
              ("paperB_prototype", PROTOTYPE_MOVE, t) for t in PROTOTYPE_OFFSETS}}
RUNS = list(SYSTEMS.values())
TOLERANCE = 1e-12
SAMPLES = 32                # the generator's default


def close(ours, theirs, scale=1.0):
    """Largest ``|ours - theirs|`` relative to ``max(scale, |theirs|)``, over paired sequences."""
    return max(abs(a - b) / max(scale, abs(b)) for a, b in zip(ours, theirs))


@pytest.mark.parametrize("knots", [4, 5, 9, SAMPLES + 1])
def test_not_a_knot_spline_is_scipys_bit_for_bit(knots):
    x = linspace(knots)
    assert x == np.linspace(0.0, 1.0, knots).tolist()
    rng = random.Random(knots)
    rows = [[rng.uniform(-100.0, 100.0) for _ in range(10)] for _ in range(knots)]
    assert not_a_knot_spline(x, rows) == scipy_statics.spline_coefficients(np.array(x), rows)


def test_three_knots_give_scipys_parabola():
    rows = [[0.0, 1.0], [0.3, -2.0], [1.1, 4.0]]
    ours, theirs = not_a_knot_spline(linspace(3), rows), scipy_statics.spline_coefficients(np.linspace(0, 1, 3), rows)
    for interval, expected in zip(ours, theirs):
        for quantity, want in zip(interval, expected):
            assert quantity[0] == pytest.approx(0.0, abs=1e-12)          # a parabola: no cubic term
            assert close(quantity, want) <= TOLERANCE


@pytest.mark.parametrize("robot, case, offset", RUNS)
def test_statics_at_every_waypoint_equal_scipys(robot, case, offset):
    model = rigid_body_model(load_robot(robot))
    for pose in radians(case):
        ours = static_equilibrium(pose, model, offset)
        q, tensions = scipy_statics.equilibrium(pose, model, offset)
        assert close(ours.q, q) <= TOLERANCE, pose                       # m, rad
        assert close(ours.tensions, tensions) <= TOLERANCE, pose         # N, relative
        assert ours.tensions[0] == offset


def scipy_plan(robot, case, offset):
    """The generator's plan with scipy's statics and splines in place of ours (the samples of each
    segment warm-started along the path as :func:`cdpr.trajectory_generation.plan.plan_trajectory` does)."""
    model = rigid_body_model(load_robot(robot))
    plan = plan_trajectory(radians(case), case.durations, model, offset, samples=SAMPLES)
    segments, guess = [], None
    for segment, pose0, pose1 in zip(plan.segments, radians(case), radians(case)[1:]):
        sigmas, rows, guess = scipy_statics.segment_samples(pose0, pose1, model, offset, SAMPLES, guess)
        segments.append(segment._replace(coefficients=scipy_statics.spline_coefficients(sigmas, rows)))
    return plan, plan._replace(segments=segments)


@pytest.mark.parametrize("robot, case, offset", RUNS)
def test_references_at_every_sample_and_millisecond_equal_scipys(robot, case, offset):
    ours, theirs = scipy_plan(robot, case, offset)
    for mine, scipys in zip(ours.segments, theirs.segments):
        for interval, expected in zip(mine.coefficients, scipys.coefficients):
            # the samples themselves (carriage positions, tensions, joint angles)
            assert close([c[3] for c in interval], [c[3] for c in expected]) <= TOLERANCE
    worst = 0.0
    for k in range(round(ours.end_time / 1e-3) + 1):
        for a, b in zip(reference(ours, k * 1e-3), reference(theirs, k * 1e-3)):
            worst = max(worst, close(a, b) if a else 0.0)
    assert worst <= TOLERANCE


OUTPUTS = (["x_ref", "y_ref", "delta_ref"], ["vx_ref", "vy_ref", "omega_ref"], ["x_c_ref[1]", "x_c_ref[2]"],
           [f"T_ref[{i}]" for i in range(1, 5)], [f"alpha_ref[{i}]" for i in range(1, 5)],
           [f"alpha_dot_ref[{i}]" for i in range(1, 5)])


@pytest.mark.parametrize("system, ssv", sorted(SYSTEMS))
def test_bezier_fmu_outputs_equal_the_scipy_references(paper_b_run, system, ssv):
    """Through the built FMU in the shipped system: references, carriage references and static
    tensions as the scipy statics and splines give them, at every step."""
    result = paper_b_run(system, ssv=ssv)[0]
    _, theirs = scipy_plan(*SYSTEMS[system, ssv])
    expected = [reference(theirs, t) for t in result["time"]]
    for group, names in enumerate(OUTPUTS):
        for i, name in enumerate(names):
            column = result[f"trajectory.{name}"]
            want = np.array([e[group][i] for e in expected])
            assert np.abs(column - want).max() <= TOLERANCE * max(1.0, np.abs(want).max()), name
    assert np.all(result["trajectory.T_ref[1]"] == SYSTEMS[system, ssv][2])       # T_1 = T_o*
