"""``cdpr-cosim workspace``: a robot's wrench-feasible workspace over a grid (paper B's Figure 3),
computed by :mod:`cdpr.workspace` on the engine of :mod:`orchestrator.parallel`, written as
``workspace.json`` and ``workspace.png``."""
import argparse
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from cdpr.errors import RobotError
from cdpr.robot import AnyRobot, PointMassRobot, load_robot
from cdpr.workspace import grid_axes, workspace_area, workspace_bounds, wrench_feasible_grid
from orchestrator.parallel import add_engine_arguments, as_finished, engine

FIGURE_3_ORIENTATIONS = (0.0, 1.0, -1.0, 3.0, -3.0, 5.0, -5.0, 7.0, -7.0, 9.0, -9.0)   # deg
ROWS_PER_TASK = 4   # grid rows per task: enough tasks to keep every worker busy to the end


def checked_request(robot: AnyRobot, orientations: Sequence[float] | None, tension_min: float | None,
                    tension_max: float | None, resolution: float) -> tuple[list[float], float, float]:
    """Fill the defaults of a workspace request and refuse what cannot be computed, before any work.

    Returns ``(orientations in degrees, tension_min, tension_max)``; raises :class:`RobotError`
    naming the robot and the argument.
    """
    default_min, default_max = robot.tension_range
    tension_min = default_min if tension_min is None else tension_min
    tension_max = default_max if tension_max is None else tension_max
    if not (math.isfinite(tension_min) and math.isfinite(tension_max) and tension_min < tension_max):
        raise RobotError(f"--tension-min {tension_min:g} N must be below --tension-max {tension_max:g} N")
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise RobotError(f"--resolution {resolution:g} m must be > 0")
    if isinstance(robot, PointMassRobot):
        if any(orientations or ()):
            raise RobotError(f"--orientation: robot {robot.name!r} is a point mass, which has no orientation")
        orientations = [0.0]
    elif not orientations:
        orientations = [0.0]
    return list(orientations), tension_min, tension_max


def compute_workspace(robot: AnyRobot, orientations: Sequence[float] | None = None, tension_min: float | None = None,
                      tension_max: float | None = None, resolution: float = 0.025, workers: int | None = None,
                      scheduler: str | None = None) -> dict[str, Any]:
    """The wrench-feasible workspace of ``robot`` at each orientation (deg), as plain data.

    Returns
    -------
    dict
        What ``workspace.json`` holds: ``robot``, ``model``, ``routing`` (one of
        :data:`cdpr.robot.ROUTINGS`: how the cables leave the frame), ``tension_min`` and
        ``tension_max`` (N), ``resolution`` (m), ``bounds`` (m), ``x`` and ``y`` (grid, m),
        ``swept_area`` (m^2, the grid's), and per orientation ``degrees``, ``area`` (m^2), ``points``
        and ``feasible`` (``feasible[j][i]`` at ``(x[i], y[j])``).
    """
    orientations, tension_min, tension_max = checked_request(robot, orientations, tension_min, tension_max,
                                                             resolution)
    bounds = workspace_bounds(robot)
    try:
        xs, ys = grid_axes(bounds, resolution)
    except ValueError as exc:
        raise RobotError(f"--resolution: {exc}") from None
    chunks = [(start, ys[start:start + ROWS_PER_TASK]) for start in range(0, len(ys), ROWS_PER_TASK)]
    tasks = [(robot, xs, rows, tension_min, tension_max, math.radians(degrees), k, start)
             for k, degrees in enumerate(orientations) for start, rows in chunks]
    blocks: dict[tuple[int, int], list[list[bool]]] = {}     # (orientation, first row) -> its rows
    with engine(workers, scheduler) as client:
        for task, feasible in as_finished(client, _rows, tasks, f"workspace {robot.name}", "block"):
            k, start = task[-2:]
            blocks[k, start] = feasible
    grids = [[row for start, _ in chunks for row in blocks[k, start]] for k in range(len(orientations))]
    return {
        "robot": robot.name, "model": robot.model, "routing": robot.routing,
        "tension_min": tension_min, "tension_max": tension_max, "resolution": resolution,
        "bounds": list(bounds), "x": xs, "y": ys, "swept_area": len(xs) * len(ys) * resolution ** 2,
        "orientations": [{"degrees": degrees, "area": workspace_area(grid, resolution),
                          "points": sum(map(sum, grid)), "feasible": grid}
                         for degrees, grid in zip(orientations, grids)],
    }


def _rows(robot: AnyRobot, xs: Sequence[float], ys: Sequence[float], tension_min: float, tension_max: float,
          orientation: float, *_: int) -> list[list[bool]]:
    """A task: a block of grid rows (the trailing task keys only place the rows in the result)."""
    return wrench_feasible_grid(robot, xs, ys, tension_min, tension_max, orientation)


def plot_workspaces(path: str | os.PathLike[str], workspaces: Sequence[Mapping[str, Any]],
                    titles: Sequence[str] | None = None) -> None:
    """Paper B's Figure 3: per robot a panel with the outline of its workspace at each orientation."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, len(workspaces), figsize=(5.6 * len(workspaces), 4.4), squeeze=False)
    for ax, data, title in zip(axes[0], workspaces, titles or [w["robot"] for w in workspaces]):
        x_min, x_max, y_min, y_max = data["bounds"]
        ax.add_patch(plt.Rectangle((x_min, y_min), x_max - x_min, y_max - y_min, fill=False, color="0.3", lw=1))
        colours = plt.cm.viridis(np.linspace(0.0, 0.95, len(data["orientations"])))
        order = sorted(range(len(data["orientations"])), key=lambda k: data["orientations"][k]["degrees"])
        for colour, k in zip(colours, order):
            entry = data["orientations"][k]
            mask = np.asarray(entry["feasible"], dtype=float)
            if mask.any():
                ax.contour(data["x"], data["y"], mask, levels=[0.5], colors=[colour], linewidths=1.1)
            ax.plot([], [], color=colour, label=f"{entry['degrees']:+g} deg: {entry['area']:.3f} m$^2$")
        ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title=title,
               xlim=(x_min - 0.02, x_max + 0.02), ylim=(y_min - 0.02, y_max + 0.02))
        ax.legend(fontsize=6.5, loc="center", ncol=2, framealpha=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_workspace(out: str | os.PathLike[str], data: Mapping[str, Any]) -> None:
    """``workspace.json`` and ``workspace.png`` in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "workspace.json").write_text(json.dumps(data) + "\n")
    plot_workspaces(out / "workspace.png", [data])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("robot", help="a bundled robot name (paperA, paperB, paperB_conventional, ...) or a "
                                      "robot TOML file")
    parser.add_argument("--orientation", type=float, action="append", metavar="DEG",
                        help="end-effector orientation (deg), repeatable (default 0)")
    parser.add_argument("--tension-min", type=float, metavar="N", help="N (default: the robot's)")
    parser.add_argument("--tension-max", type=float, metavar="N", help="N (default: the robot's)")
    parser.add_argument("--resolution", type=float, default=0.025, metavar="M", help="grid step, m (default 0.025)")
    parser.add_argument("--out", type=Path, help="folder (default: results/workspace/<robot>)")
    add_engine_arguments(parser)


def command(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    data = compute_workspace(robot, args.orientation, args.tension_min, args.tension_max, args.resolution,
                             args.workers, args.scheduler)
    out = args.out or Path("results") / "workspace" / robot.name
    write_workspace(out, data)
    print(f"{robot.name}: tensions in [{data['tension_min']:g}, {data['tension_max']:g}] N, "
          f"{data['resolution']:g} m grid of {data['swept_area']:.3f} m^2 -> {out}")
    for entry in data["orientations"]:
        print(f"  {entry['degrees']:+6g} deg  {entry['area']:.4f} m^2  ({entry['points']} points)")
    return 0


COMMAND = ("wrench-feasible workspace of a robot over a grid (paper B, Figure 3)", add_arguments, command)
