"""Paper B's systems as SSP sources: the six simulated cases (Section 5) on the novel scheme and,
where the trajectory generator finds them feasible, on the conventional one; the prototype's
horizontal move (Section 6.2); the fast horizontal move of the ``T_o*`` sweep (Figure 8).

``python -m orchestrator.studies.paper_b`` builds paper B's FMUs and writes ``ssp/paperB_*.ssd`` and
``ssp/parameters/paperB_*.ssv`` from them: :mod:`orchestrator.systems` wires each system by the port
contract and types its parameters as the FMUs declare them; the tests check that the shipped files are
what it writes. Every system starts at rest in the
static equilibrium of its first waypoint (plant, carriages and the PID's preloaded integral), which
:func:`start_parameters` computes with the same statics as the trajectory generator. The conventional
systems run the FMUs built for ``paperB_conventional`` (fixed anchors: no carriages component, no
carriage ports); the others those built for ``paperB``, the prototype binding its own values.

Waypoints of Cases IV-VI: the paper gives them only in its Figure 13. Ours lie 2-5 cm inside the
limits of the workspace the trajectory generator finds feasible with ``T_1 = 50 N`` (its statics on a
grid, :func:`orchestrator.studies.paper_b_page.workspace_figure`): at these orientations the rectangle x in
[-0.45, 0.45] m (the carriage travel; 1-2 cm less when rotated) by y in [0.065, 0.656] m. They keep 8 cm
above its bottom edge: there the mechanism mode (the carriages' sway, which no motor controls) softens to
0.3-0.7 Hz and the lower carriage drifts to its guide limit. Durations are not in the paper; ours give
peak speeds of 0.2-0.26 m/s (Cases I-VI), 0.47 m/s (prototype) and 0.75 m/s (the sweep's move).
"""
import math
import os
import tempfile
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import NamedTuple

from cdpr.pid_offset import FEEDFORWARD
from cdpr.pid_tuning import pid_settings
from cdpr.rigid_body.model import rigid_body_model
from cdpr.robot import RigidBodyRobot, load_robot
from cdpr.trajectory_generation.errors import WaypointError
from cdpr.trajectory_generation.plan import plan_trajectory, reference
from fmus.build import COMPONENTS, fmu_name, models_for
from fmus.rigid_body_robot import CARRIAGE, DYNAMICS, GAINS, GEOMETRY, LIMITS, MOTOR, carriage_count, values
from orchestrator.build import build_fmus_of
from orchestrator.systems import (
    ParameterValue,
    TypedValue,
    fmu_units,
    parameter_set,
    rendered,
    system_ssd,
    typed,
    wiring,
)
from ssp import SOURCES

Waypoint = tuple[float, float, float]   # (x m, y m, delta deg or rad)
FilePath = str | os.PathLike[str]   # a file or folder, as open() takes it
FmuPaths = Mapping[str, FilePath]   # <robot>_<model> or role -> .fmu path


class Case(NamedTuple):
    """A paper B trajectory: ``waypoints`` ``(x m, y m, delta deg)``, segment ``durations`` (s), and
    the ``hold`` (s) at the last waypoint before the run stops."""
    title: str
    waypoints: list[Waypoint]
    durations: list[float]
    hold: float = 1.0


CASES = {
    "case1": Case("Case I: diagonal", [(-0.2, 0.3, 0.0), (0.2, 0.5, 0.0)], [4.0]),
    "case2": Case("Case II: reorientation", [(0.0, 0.4, 0.0), (0.0, 0.4, 6.0)], [4.0]),
    "case3": Case("Case III: diagonal with reorientation", [(-0.2, 0.3, 0.0), (0.2, 0.5, -6.0)], [4.0]),
    "case4": Case("Case IV: multi-line near the WFW limits, delta = 0 deg",
                  [(-0.42, 0.15, 0.0), (0.42, 0.15, 0.0), (0.42, 0.63, 0.0), (-0.42, 0.63, 0.0),
                   (-0.42, 0.39, 0.0)], [6.0, 4.0, 6.0, 2.0]),
    "case5": Case("Case V: multi-line near the WFW limits, delta = -5 deg",
                  [(-0.41, 0.15, -5.0), (0.41, 0.15, -5.0), (0.41, 0.63, -5.0), (-0.41, 0.63, -5.0),
                   (-0.41, 0.39, -5.0)], [6.0, 4.0, 6.0, 2.0]),
    "case6": Case("Case VI: multi-line near the WFW limits, delta = 9 deg",
                  [(-0.40, 0.15, 9.0), (0.40, 0.15, 9.0), (0.40, 0.63, 9.0), (-0.40, 0.63, 9.0),
                   (-0.40, 0.39, 9.0)], [6.0, 4.0, 6.0, 2.0]),
}
PROTOTYPE_MOVE = Case("Prototype: 0.5 m horizontal move at delta = 0 (Section 6.2)",
                      [(-0.25, 0.6, 0.0), (0.25, 0.6, 0.0)], [2.0])
VIBRATION_MOVE = Case("Fast horizontal move for the T_o* sweep (Figure 8)",
                      [(-0.2, 0.4, 0.0), (0.2, 0.4, 0.0)], [1.0], hold=4.0)
PROTOTYPE_OFFSETS = (50.0, 85.0)      # N, T* of Figures 15-16
VIBRATION_TENSION_MAX = 250.0         # N: room for T_o* = 200 N and the tensions above it


def paper_b_robot(name: str) -> RigidBodyRobot:
    """:func:`cdpr.robot.load_robot` of one of paper B's robots, a rigid body on cables."""
    robot = load_robot(name)
    if not isinstance(robot, RigidBodyRobot):
        raise TypeError(f"{name} is not a rigid-body robot")
    return robot


def radians(case: Case) -> list[Waypoint]:
    """The waypoints of ``case`` with delta in radians."""
    return [(x, y, math.radians(d)) for x, y, d in case.waypoints]


def start_equilibrium(robot: RigidBodyRobot, case: Case, tension_offset: float, tension_max: float | None = None
                      ) -> tuple[tuple[float, ...], list[float]]:
    """The rest the systems start in, ``(q0, tensions)``: the static equilibrium of the first waypoint with
    ``T_1 = T_o*`` (m, m, rad, m...; N), solved as the trajectory generator and the plant's
    ``start_at_rest`` solve it.

    Raises
    ------
    cdpr.trajectory_generation.errors.WaypointError
        When the case is not feasible for ``robot``.
    """
    if tension_max is not None:
        robot = replace(robot, cables=replace(robot.cables, tension_max=tension_max))
    plan = plan_trajectory(radians(case)[:2], case.durations[:1], rigid_body_model(robot), tension_offset,
                           samples=2)
    pose, _, carriages, tensions, _, _ = reference(plan, 0.0)
    return (*pose, *carriages), tensions


def start_parameters(robot: RigidBodyRobot, case: Case, tension_offset: float, tension_max: float | None = None
                     ) -> dict[str, float]:
    """``{"component.variable" or setting: value}`` that start a system at rest in its first waypoint's
    equilibrium (:func:`start_equilibrium`): the setting ``T_offset`` (T_o*), the start pose and where
    the carriages start. The plant derives its start tensions from them (``start_at_rest``)."""
    q0, _ = start_equilibrium(robot, case, tension_offset, tension_max)
    start = {SETTING: tension_offset, "plant.x0": q0[0], "plant.y0": q0[1], "plant.delta0": q0[2]}
    for k, x in enumerate(q0[3:], start=1):
        start[f"plant.x_c0[{k}]"] = start[f"carriages.x_c0[{k}]"] = x
    return start


def robot_parameters(robot: RigidBodyRobot) -> dict[str, TypedValue]:
    """``{"component.variable": (value, unit)}`` that set the components to ``robot`` (FMUs built for a
    robot of the same numbers of cables and carriages)."""
    entries: dict[str, TypedValue] = {}
    for component, tables in (("plant", (GEOMETRY, DYNAMICS)), ("trajectory", (GEOMETRY, LIMITS)),
                              ("carriages", (CARRIAGE,) if carriage_count(robot) else ()),
                              ("controller", (GAINS, MOTOR))):
        for table in tables:
            for name, value in values(table, robot).items():
                entries[f"{component}.{name}"] = value
    return entries


SETTING = "T_offset"                  # T_o*: one setting of the system, mapped onto the components
SET_BY_SETTING = ("trajectory", "controller", "plant")
LOOP = {"trajectory": "BezierTrajectory", "controller": "PIDOffset"}   # paper B's loop: the PID with offset
WRITER = "written by orchestrator/studies/paper_b.py"


def loop_components(robot: RigidBodyRobot, fmus: FmuPaths) -> dict[str, FilePath]:
    """``{role: .fmu path}`` of paper B's loop on the FMUs built for ``robot`` (a robot description),
    in the SSD's order: :data:`LOOP`, the robot's plant and, where it has them, its carriages.

    ``fmus`` maps ``<robot>_<model>`` to ``.fmu`` paths (:func:`fmus.build.build_fmus`)."""
    robot_models = {COMPONENTS[m].role: m for m in models_for(robot) if COMPONENTS[m].role in ("plant", "carriages")}
    models = {**LOOP, **robot_models}
    return {role: fmus[fmu_name(robot.name, model)] for role, model in models.items()}


def _typed_names(values: Mapping[str, ParameterValue], paths: FmuPaths) -> dict[str, TypedValue]:
    """:func:`orchestrator.systems.typed` of ``{"component.variable" or setting: value}``, each typed by its
    component's FMU (``paths``), the setting as the plant declares it."""
    found = {}
    for key, value in values.items():
        role, _, variable = key.partition(".") if "." in key else ("plant", "", key)
        found[key] = typed({variable: value}, paths[role])[variable]
    return found


def system(name: str, description: str, comment: str, case: Case, start: Mapping[str, float | TypedValue],
           robot: RigidBodyRobot, fmus: FmuPaths, tension_max: float | None = None) -> bytes:
    """The SSD of one system (the file's bytes) on the FMUs built for ``robot`` (a robot description:
    no carriages component on fixed anchors), wired by the port contract
    (:func:`orchestrator.systems.wiring`).

    ``start`` holds ``{"component.variable": value or (value, unit)}`` (a bare value typed as its FMU
    declares the variable, :func:`orchestrator.systems.typed`), bound inline on each component, one
    binding per component: libcosim applies only a component's first binding, and
    none on the System. Its :data:`SETTING` ``T_offset`` is bound on the System and mapped onto the
    generator's, the controller's and the plant's ``T_offset`` (one setting for the three, the plant
    starting at rest in the equilibrium it implies); each of them also carries the value in its own
    binding, which is what libcosim runs.
    """
    paths = loop_components(robot, fmus)
    waypoints = radians(case)
    parameters: dict[str, dict[str, ParameterValue]] = {role: {} for role in paths}
    parameters["trajectory"] = {"waypoint_x": [w[0] for w in waypoints], "waypoint_y": [w[1] for w in waypoints],
                                "waypoint_delta": [w[2] for w in waypoints], "duration": list(case.durations),
                                **({"T_max": tension_max} if tension_max else {})}
    for role in SET_BY_SETTING:
        parameters[role][SETTING] = start[SETTING]
    for key, value in start.items():
        role, _, variable = key.partition(".")
        if role in parameters:
            parameters[role][variable] = value
    parameters["trajectory"]["waypoint_count"] = len(waypoints)
    parameters["plant"]["start_at_rest"] = True
    settings = {SETTING: (_typed_names({SETTING: start[SETTING]}, paths)[SETTING],
                          [f"{role}.{SETTING}" for role in SET_BY_SETTING])}
    return system_ssd(name, description, {role: f"resources/{Path(path).name}" for role, path in paths.items()},
                      paths, wiring(paths), sum(case.durations) + case.hold,
                      {role: typed(values, paths[role]) for role, values in parameters.items() if values},
                      settings=settings, comment=f"{comment} ({WRITER})")


def conventional_cases() -> tuple[dict[str, dict[str, float]], dict[str, str]]:
    """The cases the conventional robot runs with Table 1's T_o*, ``{case: start parameters}``
    (:func:`start_parameters`), and those its trajectory generator refuses, ``{case: reason}``."""
    conventional = paper_b_robot("paperB_conventional")
    offset = pid_settings(load_robot("paperB")).tension_offset
    runnable, infeasible = {}, {}
    for key, case in CASES.items():
        try:
            start = start_parameters(conventional, case, offset)
            plan_trajectory(radians(case), case.durations, rigid_body_model(conventional), offset)
        except WaypointError as exc:
            infeasible[key] = str(exc)
            continue
        runnable[key] = start
    return runnable, infeasible


def _parameter_file(values: Mapping[str, TypedValue], comment: str, paths: FmuPaths) -> bytes:
    """The bytes of an SSV of ``{"component.variable": (value, unit or type)}``, units as the FMUs define them."""
    units = {unit: base for path in paths.values() for unit, base in fmu_units(path).items()}
    return rendered(parameter_set(None, values, units), f"{comment} ({WRITER})")


def sources(fmus: FmuPaths) -> dict[str, bytes]:
    """``{relative path: bytes}`` of every paper B source file (:data:`ssp.SOURCES`), written on ``fmus``:
    ``<robot>_<model>`` -> ``.fmu`` path of the FMUs built for paperB and paperB_conventional."""
    files = {}
    table1, conventional, prototype = (paper_b_robot(n) for n in ("paperB", "paperB_conventional", "paperB_prototype"))
    offset = pid_settings(table1).tension_offset
    runnable, _ = conventional_cases()
    for key, case in CASES.items():
        files[f"paperB_{key}.ssd"] = system(
            f"paperB_{key}", f"Paper B {case.title}, novel scheme, Table 1, T_o* = {offset:g} N",
            f"Paper B {case.title}: novel scheme", case, start_parameters(table1, case, offset), table1, fmus)
        if key in runnable:
            files[f"paperB_conventional_{key}.ssd"] = system(
                f"paperB_conventional_{key}", f"Paper B {case.title}, conventional scheme, Table 1, "
                f"T_o* = {offset:g} N", f"Paper B {case.title}: conventional scheme (fixed corner anchors)", case,
                runnable[key], conventional, fmus)
    paths = loop_components(table1, fmus)          # the prototype's values are for the FMUs built for paperB
    whole_robot = robot_parameters(prototype)
    files["parameters/paperB_robot_prototype.ssv"] = _parameter_file(
        whole_robot,
        "Paper B prototype, Table 2 and Section 6.1, for the four components built for paperB", paths)
    for t in PROTOTYPE_OFFSETS:
        files[f"parameters/paperB_prototype_T{t:g}.ssv"] = _parameter_file(
            _typed_names(start_parameters(prototype, PROTOTYPE_MOVE, t), paths),
            f"Paper B prototype move with T* = {t:g} N: the setting T_offset, and the start at rest it implies", paths)
    for reading, (what, _) in FEEDFORWARD.items():
        files[f"parameters/paperB_feedforward{reading}.ssv"] = _parameter_file(
            _typed_names({"controller.feedforward": reading}, paths),
            f"Paper B offset, reading {reading}: {what}", paths)
    files["paperB_prototype_horizontal.ssd"] = system(
        "paperB_prototype_horizontal", "Paper B prototype (Table 2): 0.5 m horizontal move, "
        f"T* = {PROTOTYPE_OFFSETS[0]:g} N (paperB_prototype_T85.ssv for 85 N)",
        "Paper B prototype, horizontal move (Section 6.2)", PROTOTYPE_MOVE,
        {**whole_robot, **start_parameters(prototype, PROTOTYPE_MOVE, PROTOTYPE_OFFSETS[0])}, table1, fmus)
    files["paperB_vibration.ssd"] = system(
        "paperB_vibration", f"Paper B fast horizontal move for the T_o* sweep, Table 1, tensions "
        f"up to {VIBRATION_TENSION_MAX:g} N", "Paper B fast horizontal move, T_o* sweep of Figure 8", VIBRATION_MOVE,
        start_parameters(table1, VIBRATION_MOVE, offset), table1, fmus, tension_max=VIBRATION_TENSION_MAX)
    return files


def write_parameter_set(path: FilePath, values: Mapping[str, float | bool | int | str]) -> FilePath:
    """Write an SSV of ``{"component.variable": value}`` (a float, bool, int or str; no units) to ``path``."""
    kinds = {bool: "Boolean", str: "String", int: "Integer"}
    reals = {k: (v, "1") for k, v in values.items() if isinstance(v, float)}
    others = {k: (v, kinds[type(v)]) for k, v in values.items() if not isinstance(v, float)}
    Path(path).write_bytes(rendered(parameter_set(None, {**reals, **others}, {}), "a parameter set"))
    return path


def write_sources(folder: FilePath = SOURCES) -> dict[str, str]:
    """Build paper B's FMUs into a temporary folder and write every paper B source file into ``folder``;
    returns :func:`conventional_cases`' refused cases."""
    with tempfile.TemporaryDirectory(prefix="paper-b-fmus-") as built:
        for relative, data in sources(build_fmus_of(("paperB", "paperB_conventional"), built)).items():
            (Path(folder) / relative).write_bytes(data)
    return conventional_cases()[1]


if __name__ == "__main__":
    for case, reason in write_sources().items():
        print(f"conventional {case}: not generated, {reason}")
