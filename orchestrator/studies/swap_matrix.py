"""The swap matrix: every controller on every paper robot, on the scenarios that make sense there
(paper A's circle on its point mass; paper B's Cases I-III on its robot with carriages and on the
conventional one). Neither paper made this comparison.

The cells the papers' own systems are (``ssp/paperA_*_circle``, ``ssp/paperB_case1..3``,
``ssp/paperB_conventional_case2``) run as shipped; the others are written from the FMUs' ports by
:mod:`orchestrator.systems` (``python -m orchestrator.studies.swap_matrix`` writes them into ``ssp/``).
A cell that cannot run is refused before its first step with the reason: the wiring's, or the
trajectory generator's statics.

Gains, and how they were chosen:

- NCGPC on paper A: the paper's horizon, T = 0.01 s. CTC on paper A: the paper's Kp = 1000, Kd = 60
  (its SSD). PID on paper A: ``cdpr-cosim tune-pid`` at 200 rad/s and 60 deg (``cdpr/robots/paperA.toml``).
- NCGPC on paper B's robots: T = 0.05 s, the shortest horizon the elastic cables tolerate (0.02 s
  and below excite the cable-winch mode); CTC there: the same error dynamics' natural frequency
  sqrt(10/3)/T = 36.5 rad/s, critically damped (Kp = 1333, Kd = 73): close to the PID's 40 rad/s
  crossover. PID on paper B: Table 1's gains.
- Every PID cell runs the offset as reading 2 (``feedforward = 2``: the generator's static tensions
  and the motor model fed forward, docs/paperB_results.md), the reading closest to paper B's figures.
"""
import json
import math
import sys
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.pid_tuning import pid_settings
from cdpr.robot import load_robot
from cdpr.trajectory_generation.errors import WaypointError
from fmus.build import COMPONENTS, fmu_name, models_for
from orchestrator.build import build_fmus_of, shipped_robots
from orchestrator.results import read_csv, tracking_errors
from orchestrator.studies.paper_b import CASES, FilePath, FmuPaths, paper_b_robot, radians, start_parameters
from orchestrator.systems import SHORT_NAMES, ParameterValue, WiringError, system_ssd, typed, wiring
from ssp import SOURCES

SCENARIOS = {"paperA": ("circle",), "paperB": ("case1", "case2", "case3"),
             "paperB_conventional": ("case1", "case2", "case3")}
CONTROLLERS = {short: model for model, short in SHORT_NAMES.items() if COMPONENTS[model].role == "controller"}
PUBLISHED = {("paperA", "ncgpc", "circle"): "paperA_ncgpc_circle", ("paperA", "ctc", "circle"): "paperA_ctc_circle",
             **{("paperB", "pid", f"case{k}"): f"paperB_case{k}" for k in (1, 2, 3)},
             ("paperB_conventional", "pid", "case2"): "paperB_conventional_case2"}
HORIZON_B = 0.05                                  # s, NCGPC on paper B's robots
CTC_B = (10 / (3 * HORIZON_B ** 2), 2 * math.sqrt(10 / 3) / HORIZON_B)   # Kp 1/s2, Kd 1/s: critically damped
GAINS: dict[str, dict[str, dict[str, ParameterValue]]] = {
    "paperA": {"pid": {"feedforward": 2}},
    "paperB": {"ncgpc": {"horizon": HORIZON_B}, "ctc": {"Kp": [CTC_B[0]] * 3, "Kd": [CTC_B[1]] * 3},
               "pid": {"feedforward": 2}},
}
CIRCLE_A = {"angular_acceleration": 8 * math.pi}     # rad/s2, paper A's eq. 37
OVERRIDES = {"pid": {"controller.feedforward": 2}}               # the published PID systems, run under reading 2


Cell = tuple[str, str, str]   # (robot, controller short name, scenario)


def cell_name(robot: str, controller: str, scenario: str) -> str:
    """The system of a cell: the published one, else ``<robot>_<controller>_<scenario>``."""
    return PUBLISHED.get((robot, controller, scenario), f"{robot}_{controller}_{scenario}")


def cells() -> list[Cell]:
    """Every ``(robot, controller, scenario)`` of the matrix, in table order."""
    return [(r, c, s) for r, scenarios in SCENARIOS.items() for c in CONTROLLERS for s in scenarios]


def _bezier(robot: str, case: str, controller: str) -> tuple[dict[str, dict[str, ParameterValue]], float]:
    """``{component: {variable: value}}`` of a paper B case on ``robot``: waypoints, the plant and
    carriages at rest in the first waypoint's statics. T_o* is the robot's (:func:`cdpr.pid_tuning.pid_settings`:
    the paper's 50 N); where its statics do not hold the case, NCGPC and CTC (which read no static tensions)
    take the nearest T_1 that does, the PID is refused."""
    described = paper_b_robot(robot)
    paper = pid_settings(described).tension_offset
    offsets = [paper] + ([] if controller == "pid" else [t for d in range(5, 50, 5) for t in (paper - d, paper + d)])
    for offset in offsets:
        try:
            start = start_parameters(described, CASES[case], offset)
            break
        except WaypointError as exc:
            reason = exc
    else:
        raise WaypointError(f"{robot} {case}: {reason}")
    waypoints = radians(CASES[case])
    values: dict[str, dict[str, ParameterValue]] = {
        "trajectory": {"waypoint_count": len(waypoints), "waypoint_x": [w[0] for w in waypoints],
                       "waypoint_y": [w[1] for w in waypoints], "waypoint_delta": [w[2] for w in waypoints],
                       "duration": list(CASES[case].durations), "T_offset": offset},
        "plant": {"start_at_rest": True, "T_offset": offset}, "carriages": {}}
    for key, value in start.items():
        component, _, variable = key.partition(".")
        if component in values:
            values[component][variable] = value
    if controller == "pid":
        values["controller"] = {"T_offset": offset}
    return values, sum(CASES[case].durations) + CASES[case].hold


def cell_models(robot: str, controller: str, scenario: str) -> dict[str, str]:
    """``{role: model}`` of a cell: the trajectory of the scenario, the controller, the robot's plant and
    carriages (those :func:`fmus.build.models_for` builds for it)."""
    models = {"trajectory": "CircleTrajectory" if scenario == "circle" else "BezierTrajectory",
              "controller": CONTROLLERS[controller]}
    for model in models_for(load_robot(robot)):
        if COMPONENTS[model].role in ("plant", "carriages"):
            models[COMPONENTS[model].role] = model
    return models


def sources(fmus: FmuPaths) -> tuple[dict[str, bytes], dict[str, str]]:
    """``({ssd file name: bytes}, {system: reason})``: the cells to write and those refused.

    Parameters
    ----------
    fmus : dict
        ``<robot>_<model>`` -> ``.fmu`` path, as :func:`orchestrator.build.build_fmus_of` builds them.
    """
    files: dict[str, bytes] = {}
    refused: dict[str, str] = {}
    for robot, controller, scenario in cells():
        name = cell_name(robot, controller, scenario)
        if name in PUBLISHED.values():
            continue
        models = cell_models(robot, controller, scenario)
        paths = {role: fmus[fmu_name(robot, model)] for role, model in models.items()}
        gains = GAINS["paperA" if robot == "paperA" else "paperB"].get(controller, {})
        values: dict[str, dict[str, ParameterValue]]
        try:
            connections = wiring(paths)
            if scenario == "circle":
                values, stop = {"trajectory": dict(CIRCLE_A)}, 1.0
            else:
                values, stop = _bezier(robot, scenario, controller)
        except (WiringError, WaypointError) as exc:
            refused[name] = str(exc)
            continue
        values["controller"] = {**values.get("controller", {}), **gains}
        bindings = {"plant": "resources/paperA_plant_nominal.ssv"} if robot == "paperA" else {}
        parameters = {role: typed(v, paths[role]) for role, v in values.items() if v and role not in bindings}
        files[f"{name}.ssd"] = system_ssd(
            name,
            f"Swap matrix: {CONTROLLERS[controller]} on {robot}, {scenario} (orchestrator/studies/swap_matrix.py)",
            {role: f"resources/{fmu_name(robot, model)}.fmu" for role, model in models.items()}, paths, connections,
            stop, parameters, bindings)
    return files, refused


def runs(ssps: Mapping[str, FilePath], refused: Collection[str] = ()) -> list[dict[str, Any]]:
    """The matrix's runs for :func:`orchestrator.parallel.run_many`: every cell with a system (the PID
    under reading 2), ids ``swap/<system>``."""
    listed: list[dict[str, Any]] = []
    for robot, controller, scenario in cells():
        name = cell_name(robot, controller, scenario)
        if name in ssps and name not in refused:
            overrides = OVERRIDES.get(controller, {})
            listed.append({"id": f"swap/{name}", "ssp": ssps[name], "options": {"overrides": dict(overrides)}})
    return listed


HEADER = ("robot", "controller", "scenario", "system", "eq. 24 (m-rad)", "mean position error (m)",
          "max position error (m)", "tensions (N)", "saturated from (s)", "wall time per step (µs)")


def rows(folder: FilePath, refused: Mapping[str, str]) -> list[tuple[str, ...]]:
    """The matrix's rows (:data:`HEADER`) from the runs in ``folder`` (``swap/<system>/``) and the
    refused cells: eq. 24's mean pose error norm (rigid body, m-rad), the mean and largest position
    error norm (m), the tensions' range, the first saturation, the wall time per 1 ms step."""
    listed: list[tuple[str, ...]] = []
    for robot, controller, scenario in cells():
        name = cell_name(robot, controller, scenario)
        head = (robot, CONTROLLERS[controller], scenario, f"`{name}`")
        if name in refused:
            listed.append(head + (f"refused: {refused[name]}",) + ("",) * 5)
            continue
        run = Path(folder) / "swap" / name
        metrics = json.loads((run / "metrics.json").read_text())
        errors = tracking_errors(read_csv(run / "results.csv"))
        position = np.hypot(errors["x"], errors["y"])
        pose = metrics.get("pose_error", {}).get("mean_norm")
        tension = metrics.get("tension", {})
        saturated = metrics.get("first_saturation_time")
        listed.append((*head, "—" if pose is None else f"{pose:.3g}", f"{np.mean(position):.3g}",
                       f"{np.max(position):.3g}",
                       f"{tension.get('min', math.nan):.3g} to {tension.get('max', math.nan):.3g}",
                       "never" if saturated is None else f"{saturated:.3g}",
                       f"{1e6 * metrics['wall_time'] / max(metrics['steps_completed'], 1):.0f}"))
    return listed


def markdown_table(header: Sequence[str], table_rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table (the README's)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in table_rows]) + "\n"


def write_sources(folder: FilePath = SOURCES, build_dir: Path = Path("build")
                  ) -> tuple[dict[str, bytes], dict[str, str]]:
    """Build the shipped FMUs into ``build_dir/fmus``, write the matrix's systems into ``folder``, print the
    refusals."""
    files, refused = sources(build_fmus_of(shipped_robots(), build_dir / "fmus"))
    for name, data in files.items():
        (Path(folder) / name).write_bytes(data)
    for name, reason in refused.items():
        print(f"{name}: not written, {reason}", file=sys.stderr)
    return files, refused


if __name__ == "__main__":
    write_sources()
