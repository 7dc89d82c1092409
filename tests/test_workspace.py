"""Wrench-feasible workspace (paper B, Section 2.3, Figure 3): the LP for fixed anchors against a hand
derivation and the null space of the structure matrix, the passive-carriage search against the
statics' Newton solve swept over T_1, mirror symmetry, the two schemes compared, and the
command line."""
import json
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from cdpr.errors import RobotError
from cdpr.rigid_body.errors import StaticsError
from cdpr.rigid_body.geometry import length_jacobian, structure_matrices
from cdpr.rigid_body.model import rigid_body_model
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import load_robot, robot_path
from cdpr.workspace import (
    grid_axes,
    inside_frame,
    workspace_area,
    workspace_bounds,
    wrench_feasible,
    wrench_feasible_grid,
)
from helpers.commands import cli
from orchestrator.analyses.workspace import FIGURE_3_ORIENTATIONS, compute_workspace

PARALLEL = ((-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05))   # each cable to the corner on its side


@pytest.fixture(scope="module")
def robot_b():
    return load_robot("paperB")


@pytest.fixture(scope="module")
def conventional():
    return load_robot("paperB_conventional")


def test_point_mass_boundary_on_the_axis_is_the_hand_derived_tension_ratio():
    """On y = 0 the mirror image of any balance is one too, so the symmetric balance T_1 = T_4, T_2 = T_3
    decides: T_2 / T_1 = cos(theta_1) / cos(theta_2) (x-components), feasible while it is <= T_max / T_min."""
    robot = load_robot("paperA")
    a = 0.325

    def ratio(x):
        return ((a + x) / math.hypot(a + x, a)) / ((a - x) / math.hypot(a - x, a))

    edge = brentq(lambda x: ratio(x) - 2.0, 0.0, a - 1e-6)
    assert 0.1 < edge < 0.3
    for x, expected in ((edge - 1e-6, True), (edge + 1e-6, False), (-edge + 1e-6, True), (-edge - 1e-6, False)):
        assert wrench_feasible(robot, (x, 0.0), 10.0, 20.0).feasible is expected
    found = wrench_feasible(robot, (0.5 * edge, 0.0), 10.0, 20.0)
    S = np.array([[(ax - 0.5 * edge), ay] for ax, ay in robot.cables.anchors]).T
    S /= np.linalg.norm(S, axis=0)
    assert np.allclose(S @ np.array(found.tensions), 0.0, atol=1e-9)     # no gravity in paper A's plane
    assert min(found.tensions) >= 10.0 - 1e-9 and max(found.tensions) <= 20.0 + 1e-9


def test_point_mass_default_bounds_are_the_torque_range_over_the_drum():
    robot = load_robot("paperA")
    assert robot.tension_range == pytest.approx((0.01 / 0.01, 10.0 / 0.01))


def _null_space_feasible(structure, wrench, low, high):
    """Four cables, three equations: T = T_p + s n, feasible when the bounds leave an interval of s."""
    A = np.asarray(structure)
    particular = np.linalg.lstsq(A, wrench, rcond=None)[0]
    null = np.linalg.svd(A)[2][-1]
    with np.errstate(divide="ignore"):
        ends = np.sort(np.vstack(((low - particular) / null, (high - particular) / null)), axis=0)
    return ends[0].max() <= ends[1].min()


def test_conventional_scheme_lp_agrees_with_the_null_space_interval(conventional):
    model = rigid_body_model(conventional)
    weight = -np.asarray(model.gravity)
    xs, ys = grid_axes(workspace_bounds(conventional), 0.05)
    delta = math.radians(7.0)
    grid = wrench_feasible_grid(conventional, xs, ys, 10.0, 100.0, delta)
    inside = inside_frame(conventional, delta)
    expected = [[inside(x, y) and _null_space_feasible(structure_matrices((x, y, delta), model)[0], weight, 10.0, 100.0)
                 for x in xs] for y in ys]
    assert grid == expected
    assert 100 < sum(map(sum, grid)) < len(xs) * len(ys)     # both kinds of pose are there


@pytest.mark.parametrize("degrees", [-5.0, 9.0])
def test_carriage_search_agrees_with_the_statics_swept_over_the_first_tension(robot_b, degrees):
    """The reference: cdpr.rigid_body.statics.static_equilibrium (Newton's method with T_1 held, carriages from
    under the end-effector) at T_1 = 10, 11, ..., 100 N; feasible when any holds within every bound."""
    model = rigid_body_model(robot_b)
    delta = math.radians(degrees)
    xs, ys = grid_axes(workspace_bounds(robot_b), 0.1)
    inside = inside_frame(robot_b, delta)
    outcomes = []
    for y in ys:
        for x in xs:
            if not inside(x, y):
                continue
            found = wrench_feasible(robot_b, (x, y, delta), 10.0, 100.0)
            reference = False
            for held in np.linspace(10.0, 100.0, 91):
                try:
                    static_equilibrium((x, y, delta), model, held)
                except StaticsError:
                    continue
                reference = True
                break
            outcomes.append((found.feasible, reference))
            if found.feasible:     # and what it found is a balance within every bound
                q, tensions = found.q, np.array(found.tensions)
                net = np.asarray(model.gravity) - np.asarray(length_jacobian(q, model)).T @ tensions
                assert np.abs(net).max() < 1e-9 * 110.0
                assert tensions.min() >= 10.0 - 1e-9 and tensions.max() <= 100.0 + 1e-9
                assert all(low <= xc <= high for xc, (low, high) in zip(q[3:], model.travel))
    assert [f for f, _ in outcomes] == [r for _, r in outcomes]
    assert 5 < sum(r for _, r in outcomes) < len(outcomes) - 5


def test_carriage_workspace_is_mirror_symmetric(robot_b):
    """Paper B's robot is its own mirror image in x = 0 with delta -> -delta (cables 1 <-> 2, 3 <-> 4)."""
    xs, ys = grid_axes(workspace_bounds(robot_b), 0.05)
    plus = wrench_feasible_grid(robot_b, xs, ys, 10.0, 100.0, math.radians(5.0))
    minus = wrench_feasible_grid(robot_b, xs, ys, 10.0, 100.0, math.radians(-5.0))
    assert [row[::-1] for row in minus] == plus
    # the end-effector must stand where the carriages can follow: |x| within the travel (0.45 m) + a cell
    for row in plus:
        for x, feasible in zip(xs, row):
            assert not feasible or abs(x) < 0.45 + 0.05


@pytest.mark.slow
def test_figure_3_both_schemes_at_every_orientation(robot_b, conventional):
    """Paper B's claim, that the carriages enlarge the workspace at every orientation, holds against
    the conventional scheme with each cable led to the end-effector corner on its own side, by 1.1x at
    0 deg up to 18x at +-9 deg (this 5 cm grid); against the crossed attachment that
    paperB_conventional uses (the one that gives the conventional scheme its largest workspace) the
    carriages lose 2-9 %: their travel keeps the end-effector within 0.45 m of the middle, while
    fixed anchors reach the frame."""
    parallel = replace(conventional, cables=replace(conventional.cables, distal_anchors=PARALLEL))
    areas = {name: compute_workspace(robot, FIGURE_3_ORIENTATIONS, resolution=0.05, workers=2)
             for name, robot in (("carriages", robot_b), ("crossed", conventional), ("parallel", parallel))}
    by_degrees = {name: {e["degrees"]: e["area"] for e in data["orientations"]} for name, data in areas.items()}
    for degrees in FIGURE_3_ORIENTATIONS:
        carriages, crossed, own_side = (by_degrees[n][degrees] for n in ("carriages", "crossed", "parallel"))
        assert carriages == by_degrees["carriages"][-degrees]            # mirror symmetry, as above
        assert carriages > 1.05 * own_side
        assert 0.9 * crossed < carriages < crossed
    assert by_degrees["carriages"][9.0] > 15 * by_degrees["parallel"][9.0]
    # the carriages keep their workspace when the end-effector turns; the parallel attachment does not
    assert by_degrees["carriages"][9.0] > 0.9 * by_degrees["carriages"][0.0]
    assert by_degrees["parallel"][9.0] < 0.1 * by_degrees["parallel"][0.0]


def test_area_is_the_count_of_feasible_cells():
    assert workspace_area([[True, False, True], [True, True, False]], 0.05) == pytest.approx(4 * 0.0025)
    xs, ys = grid_axes((-0.6, 0.6, 0.0, 0.8), 0.025)
    assert (len(xs), len(ys)) == (48, 32) and xs[0] == pytest.approx(-0.5875) and ys[-1] == pytest.approx(0.7875)


def test_workspace_command_writes_json_and_figure(tmp_path):
    out = tmp_path / "ws"
    done = cli("workspace", "paperB_conventional", "--orientation", "0", "--orientation", "-9",
               "--resolution", "0.1", "--tension-min", "10", "--tension-max", "100", "--workers", "1",
               "--out", out)
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "workspace.json").read_text())
    assert (data["robot"], data["model"], data["routing"]) == ("paperB_conventional", "rigid_body", "fixed_anchors")
    assert [e["degrees"] for e in data["orientations"]] == [0.0, -9.0]
    robot = load_robot("paperB_conventional")
    for entry in data["orientations"]:
        expected = wrench_feasible_grid(robot, data["x"], data["y"], 10.0, 100.0, math.radians(entry["degrees"]))
        assert entry["feasible"] == expected
        assert entry["area"] == pytest.approx(sum(map(sum, expected)) * 0.01)
        assert f"{entry['degrees']:+6g} deg  {entry['area']:.4f} m^2" in done.stdout
    assert (out / "workspace.png").stat().st_size > 10_000


@pytest.mark.parametrize("arguments, message", [
    (["paperB", "--tension-min", "100", "--tension-max", "10"], "--tension-min 100 N must be below --tension-max 10 N"),
    (["paperB", "--tension-min", "50", "--tension-max", "50"], "--tension-min 50 N must be below --tension-max 50 N"),
    (["paperA", "--orientation", "5"], "robot 'paperA' is a point mass, which has no orientation"),
    (["paperB", "--resolution", "0"], "--resolution 0 m must be > 0"),
    (["paperB", "--resolution", "2"], "--resolution: resolution 2 m is coarser than"),
])
def test_bad_workspace_requests_are_refused_before_any_work(tmp_path, arguments, message):
    done = cli("workspace", *arguments, "--out", tmp_path / "never")
    assert done.returncode == 1
    assert message in done.stderr
    assert not (tmp_path / "never").exists()


def _edited(tmp_path, name, old, new):
    text = robot_path(name).read_text()
    assert old in text
    path = tmp_path / f"{name}_edited.toml"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize("name, old, new, message", [
    ("paperA", "[[-0.325, -0.325], [0.325, -0.325], [0.325, 0.325], [-0.325, 0.325]]",
     "[[-0.325, 0.0], [0.0, 0.0], [0.325, 0.0], [0.1, 0.0]]", "cables.anchors"),
    ("paperB_conventional", "anchors = [[-0.6, 0.0], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8]]",
     "anchors = [[-0.6, 0.0], [0.6, 0.0], [0.2, 0.0], [-0.2, 0.0]]", "cables.anchors"),
])
def test_robot_whose_anchors_do_not_span_the_plane_is_refused(tmp_path, name, old, new, message):
    path = _edited(tmp_path, name, old, new)
    with pytest.raises(RobotError, match="collinear and do not span the plane"):
        load_robot(path)
    done = cli("workspace", path, "--out", tmp_path / "never")
    assert done.returncode == 1
    assert f"{path}: {message}" in done.stderr and "do not span the plane" in done.stderr
    assert not (tmp_path / "never").exists()


def test_carriages_on_one_guide_do_not_span_the_plane(tmp_path):
    """Both carriages on the lower guide: every cable leaves a pulley on one line."""
    text = robot_path("paperB").read_text()
    text = text.replace("guide_y = 0.8 ", "guide_y = 0.0 ").replace(
        "winches = [[-0.6, 0.0], [0.6, 0.0], [0.6, 0.8], [-0.6, 0.8]]",
        "winches = [[-0.6, 0.0], [0.6, 0.0], [0.6, 0.0], [-0.6, 0.0]]").replace(
        "pulley_offsets = [[-0.1, 0.01], [0.1, 0.01], [0.1, -0.01], [-0.1, -0.01]]",
        "pulley_offsets = [[-0.1, 0.01], [0.1, 0.01], [0.1, 0.01], [-0.1, 0.01]]").replace(
        "distal_anchors = [[0.05, -0.05], [-0.05, -0.05], [-0.05, 0.05], [0.05, 0.05]]",
        "distal_anchors = [[0.05, -0.05], [-0.05, -0.05], [-0.05, -0.05], [0.05, -0.05]]")
    path = tmp_path / "one_guide.toml"
    path.write_text(text)
    with pytest.raises(RobotError, match=r"pulley centres .* are collinear and do not span the plane"):
        load_robot(path)
