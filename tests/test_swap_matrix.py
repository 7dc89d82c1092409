"""The swap matrix (orchestrator/studies/swap_matrix.py): every controller on every paper robot for
its scenarios. The shipped systems of the matrix are what the module writes from the FMUs' ports;
every cell runs or is refused before its first step, with the reason."""
import math

import pytest

from orchestrator import SimulationError, simulate
from orchestrator.studies.swap_matrix import PUBLISHED, cell_name, cells, sources
from ssp import SOURCES


@pytest.fixture(scope="module")
def matrix(built):
    return sources(built["fmus"])


def test_the_matrix_systems_are_what_the_module_writes(matrix, built):
    files, refused = matrix
    for name, data in files.items():
        assert (SOURCES / name).read_bytes() == data, (f"{name} is stale: run "
                                                       f"`python -m orchestrator.studies.swap_matrix`")
    names = {cell_name(*cell) for cell in cells()}
    assert names == set(PUBLISHED.values()) | {n.removesuffix(".ssd") for n in files} | set(refused)
    assert names <= set(built["ssps"]) | set(refused)        # each cell is a shipped system or refused


def test_a_cell_the_statics_cannot_hold_is_refused_with_the_reason(matrix, built):
    _, refused = matrix
    assert set(refused) == {"paperB_conventional_pid_case1", "paperB_conventional_pid_case3"}
    assert refused["paperB_conventional_pid_case1"] == (
        "paperB_conventional case1: waypoint 2 (x, y, delta) = (0.2 m, 0.5 m, 0 rad) is outside the workspace: "
        "T_3 = 105.132 N is outside [10, 100] N")
    # the same cell, built from the shipped Case II system, stops at initialization: before any step
    overrides = {"trajectory.waypoint_x[1]": -0.2, "trajectory.waypoint_y[1]": 0.3,
                 "trajectory.waypoint_x[2]": 0.2, "trajectory.waypoint_y[2]": 0.5, "trajectory.waypoint_delta[2]": 0.0}
    with pytest.raises(SimulationError, match=r"trajectory \(paperB_conventional_BezierTrajectory.fmu\): "
                                              r"initialization refused: waypoint 2 .* T_3 = 105.132 N") as failed:
        simulate(built["ssps"]["paperB_conventional_case2"], overrides=overrides)
    assert failed.value.info.get("rows", 0) == 0


def test_ncgpc_on_paper_b_carriages_keeps_its_tensions_in_bounds_and_tracks(built):
    result, _ = simulate(built["ssps"]["paperB_ncgpc_case1"], stop_time=2.0)
    tensions = [result[f"plant.T[{i}]"] for i in range(1, 5)]
    assert not result["controller.saturated"].any()
    assert min(t.min() for t in tensions) >= 10.0 and max(t.max() for t in tensions) <= 100.0
    error = max(math.hypot(x - xr, y - yr) for x, xr, y, yr in zip(result["plant.x"], result["trajectory.x_ref"],
                                                                   result["plant.y"], result["trajectory.y_ref"]))
    assert error < 1e-3                       # the carriages, taken at rest, cost it ~0.5 mm on Case I


def test_the_pid_with_offset_drives_paper_a_point_mass(built):
    result, _ = simulate(built["ssps"]["paperA_pid_circle"], stop_time=0.3)
    error = max(math.hypot(x - xr, y - yr) for x, xr, y, yr in zip(result["plant.x"], result["trajectory.x_ref"],
                                                                   result["plant.y"], result["trajectory.y_ref"]))
    assert error < 1e-3
