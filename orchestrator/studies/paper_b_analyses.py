"""Paper B's analyses without co-simulation, as plain data for the reproduction report: Table 1's PID
gains (Section 4.4), the wrench-feasible workspace of Figure 3 and the x-stiffness of Figure 4
(Section 2.3), on the robot with passive carriages and on the conventional one with both ways of
attaching its cables to the end-effector."""
from dataclasses import replace
from typing import Any, TypedDict

import numpy as np

from cdpr.pid_tuning import designed_gains
from cdpr.robot import RigidBodyRobot
from cdpr.stiffness import x_stiffness_map
from cdpr.workspace import grid_axes, workspace_bounds
from orchestrator.analyses.workspace import FIGURE_3_ORIENTATIONS, compute_workspace
from orchestrator.studies.paper_b import paper_b_robot

PARALLEL = ((-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05))   # each cable to the corner on its side
STIFFNESS_TENSIONS = (10.0, 100.0)     # N, Pott's closed form's bounds (Figure 4)


class AreaRatio(TypedDict):
    """One orientation of :func:`area_ratios`."""
    degrees: float
    carriages: float
    crossed: float
    parallel: float
    against_crossed: float
    against_parallel: float


def table_1_gains() -> tuple[float, float]:
    """``(K_p N m/rad, K_d N m s/rad)`` of eq. 21-22 for paper B's motor, ``G(s) = 1/(J s^2 + b_m s)``, at
    the crossover, phase margin and ``K_i`` of its Table 1 (``cdpr/robots/paperB.toml``'s ``[controller]``:
    40 rad/s, 60 deg, 0.55), :func:`cdpr.pid_tuning.designed_gains`."""
    return designed_gains(paper_b_robot("paperB"))


def figure_3_robots() -> dict[str, RigidBodyRobot]:
    """``{key: robot}`` of Figure 3: ``carriages`` (paperB), ``conventional_crossed`` (paperB_conventional,
    each cable to the far corner) and ``conventional_parallel`` (each cable to the corner on its own side)."""
    robot, conventional = paper_b_robot("paperB"), paper_b_robot("paperB_conventional")
    parallel = replace(conventional, name="paperB_conventional (parallel attachment)",
                       cables=replace(conventional.cables, distal_anchors=PARALLEL))
    return {"carriages": robot, "conventional_crossed": conventional, "conventional_parallel": parallel}


def figure_3_workspaces(resolution: float, workers: int | None = None, scheduler: str | None = None
                        ) -> dict[str, dict[str, Any]]:
    """``{key: workspace}`` (:func:`orchestrator.analyses.workspace.compute_workspace`) of each of
    :func:`figure_3_robots` at Figure 3's orientations, on a grid of ``resolution`` (m)."""
    return {key: compute_workspace(robot, FIGURE_3_ORIENTATIONS, resolution=resolution, workers=workers,
                                   scheduler=scheduler)
            for key, robot in figure_3_robots().items()}


def area_ratios(workspaces: dict[str, dict[str, Any]]) -> list[AreaRatio]:
    """Per orientation of :func:`figure_3_workspaces`: ``degrees``, the three areas (m^2) ``carriages``,
    ``crossed`` and ``parallel``, and the carriages' over each conventional one's, ``against_crossed``
    and ``against_parallel``."""
    rows: list[AreaRatio] = []
    for k, degrees in enumerate(FIGURE_3_ORIENTATIONS):
        carriages, crossed, parallel = (workspaces[key]["orientations"][k]["area"]
                                        for key in ("carriages", "conventional_crossed", "conventional_parallel"))
        rows.append({"degrees": degrees, "carriages": carriages, "crossed": crossed, "parallel": parallel,
                     "against_crossed": carriages / crossed, "against_parallel": carriages / parallel})
    return rows


def figure_4_stiffness(resolution: float) -> dict[str, dict[str, Any]]:
    """``{key: map}`` of Figure 4 for ``carriages`` and ``conventional_crossed`` at delta = 0: ``x`` and ``y``
    (grid, m), ``stiffness`` (N/m, ``stiffness[j][i]`` at ``(x[i], y[j])``, None where the closed-form
    tensions leave :data:`STIFFNESS_TENSIONS`) and its ``median``, ``min`` and ``max``
    (:func:`cdpr.stiffness.x_stiffness_map`)."""
    robots = figure_3_robots()
    maps = {}
    for key in ("carriages", "conventional_crossed"):
        xs, ys = grid_axes(workspace_bounds(robots[key]), resolution)
        values = x_stiffness_map(robots[key], xs, ys, *STIFFNESS_TENSIONS)
        finite = [v for row in values for v in row if v is not None]
        maps[key] = {"x": xs, "y": ys, "stiffness": values, "median": float(np.median(finite)),
                     "min": float(np.min(finite)), "max": float(np.max(finite))}
    return maps
