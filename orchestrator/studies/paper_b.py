"""Paper B's systems as SSP sources: the six simulated cases (Section 5) on the novel scheme and,
where the trajectory generator finds them feasible, on the conventional one; the prototype's
horizontal move (Section 6.2); the fast horizontal move of the ``T_o*`` sweep (Figure 8).

``python -m orchestrator.studies.paper_b`` writes ``ssp/paperB_*.ssd`` and ``ssp/parameters/paperB_*.ssv``;
the tests check that the shipped files are what it writes. Every system starts at rest in the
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
from collections import namedtuple
from pathlib import Path

from lxml import etree

from cdpr.pid_offset import FEEDFORWARD
from cdpr.rigid_body.model import rigid_body_model
from cdpr.robot import load_robot
from cdpr.trajectory_generation.errors import WaypointError
from cdpr.trajectory_generation.plan import plan_trajectory, reference
from fmus.base import UNITS
from fmus.build import fmu_name
from fmus.rigid_body_robot import (
    CARRIAGE,
    DYNAMICS,
    GAINS,
    GEOMETRY,
    LIMITS,
    MOTOR,
    cable_count,
    carriage_count,
    values,
)
from orchestrator import systems
from orchestrator.systems import parameter_set
from ssp import SOURCES

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
SSD, SSC, SSV, SSM, OSP = ("{%s}" % NS[k] for k in ("ssd", "ssc", "ssv", "ssm", "osp"))
Case = namedtuple("Case", "title waypoints durations hold", defaults=(1.0,))
Case.__doc__ = """A paper B trajectory: ``waypoints`` ``(x m, y m, delta deg)``, segment ``durations`` (s), and
the ``hold`` (s) at the last waypoint before the run stops."""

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


def radians(case):
    """The waypoints of ``case`` with delta in radians."""
    return [(x, y, math.radians(d)) for x, y, d in case.waypoints]


def start_equilibrium(robot, case, tension_offset, tension_max=None):
    """The rest the systems start in, ``(q0, tensions)``: the static equilibrium of the first waypoint with
    ``T_1 = T_o*`` (m, m, rad, m...; N), solved as the trajectory generator and the plant's
    ``start_at_rest`` solve it.

    Raises
    ------
    cdpr.trajectory_generation.errors.WaypointError
        When the case is not feasible for ``robot``.
    """
    if tension_max is not None:
        robot = {**robot, "cables": {**robot["cables"], "tension_max": tension_max}}
    plan = plan_trajectory(radians(case)[:2], case.durations[:1], rigid_body_model(robot), tension_offset,
                           samples=2)
    pose, _, carriages, tensions, _, _ = reference(plan, 0.0)
    return (*pose, *carriages), tensions


def start_parameters(robot, case, tension_offset, tension_max=None):
    """``{"component.variable" or setting: value}`` that start a system at rest in its first waypoint's
    equilibrium (:func:`start_equilibrium`): the setting ``T_offset`` (T_o*), the start pose and where
    the carriages start. The plant derives its start tensions from them (``start_at_rest``)."""
    q0, _ = start_equilibrium(robot, case, tension_offset, tension_max)
    start = {SETTING: tension_offset, "plant.x0": q0[0], "plant.y0": q0[1], "plant.delta0": q0[2]}
    for k, x in enumerate(q0[3:], start=1):
        start[f"plant.x_c0[{k}]"] = start[f"carriages.x_c0[{k}]"] = x
    return start


def _parameter_set(parent, name, reals, others=()):
    """:func:`orchestrator.systems.parameter_set` of Real parameters ``{name: (value, unit)}`` and
    ``others`` ``(name, type, value)``, in fmus.base's units."""
    return parameter_set(parent, name, {**reals, **{key: (value, kind) for key, kind, value in others}}, UNITS)


def _units_of(name):
    """Unit of a start parameter (``component.variable``) or setting, by name."""
    return {"x0": "m", "y0": "m", "delta0": "rad", "x_c0": "m", SETTING: "N"}[
        (name.partition(".")[2] or name).partition("[")[0]]


def robot_parameters(robot):
    """``{"component.variable": (value, unit)}`` that set the components to ``robot`` (FMUs built for a
    robot of the same numbers of cables and carriages)."""
    entries = {}
    for component, tables in (("plant", (GEOMETRY, DYNAMICS)), ("trajectory", (GEOMETRY, LIMITS)),
                              ("carriages", (CARRIAGE,) if carriage_count(robot) else ()),
                              ("controller", (GAINS, MOTOR))):
        for table in tables:
            for name, value in values(table, robot).items():
                entries[f"{component}.{name}"] = value
    return entries


def connections(cables, carriages):
    """``[(component, output, component, input)]`` of a system: the carriages' exchange with the plant
    first (none for fixed anchors), then the loop of generator, PID and plant."""
    indices, carried = range(1, cables + 1), range(1, carriages + 1)
    exchange = ([("carriages", f"{n}[{k}]", "plant", f"{n}[{k}]") for n in ("x_c", "v_c", "a_c") for k in carried]
                + ([("carriages", "t_c", "plant", "t_c")] if carriages else [])
                + [("plant", f"{n}[{k}]", "carriages", f"{n}[{k}]") for n in ("F_c", "dF_c") for k in carried])
    return (exchange
            + [("trajectory", f"{n}[{i}]", "controller", f"{n}[{i}]")
               for n in ("alpha_ref", "alpha_dot_ref", "alpha_ddot_ref", "T_ref") for i in indices]
            + [("plant", f"{n}[{i}]", "controller", f"{n}[{i}]") for n in ("alpha", "alpha_dot") for i in indices]
            + [("controller", f"tau[{i}]", "plant", f"tau[{i}]") for i in indices])


SETTING = "T_offset"                  # T_o*: one setting of the system, mapped onto the components
SET_BY_SETTING = ("trajectory", "controller", "plant")
SOURCES_OF = {"trajectory": "BezierTrajectory", "controller": "PIDOffset", "plant": "RigidBodyCDPR",
              "carriages": "CarriageDynamics"}
CONNECTOR_UNITS = {"alpha_ref": "rad", "alpha_dot_ref": "rad/s", "alpha_ddot_ref": "rad/s2", "T_ref": "N", "alpha": "rad",
                   "alpha_dot": "rad/s", "tau": "N.m", "x_c": "m", "v_c": "m/s", "a_c": "m/s2", "F_c": "N",
                   "dF_c": "N/s", "t_c": "s"}


def _connectors(element, component, connections):
    """Declare the connectors ``component`` has in ``connections`` (libcosim connects only declared ones)."""
    connectors = etree.SubElement(element, f"{SSD}Connectors")
    for a, y, b, u in connections:
        for owner, name, kind in ((a, y, "output"), (b, u, "input")):
            if owner == component:
                connector = etree.SubElement(connectors, f"{SSD}Connector", name=name, kind=kind)
                etree.SubElement(connector, f"{SSC}Real", unit=CONNECTOR_UNITS[name.split("[")[0]])


def system_ssd(name, description, case, start, robot, tension_max=None):
    """The SSD of one system (an ``lxml`` root element) on the FMUs built for ``robot`` (a robot
    description: its FMU names, its numbers of cables and carriages; no carriages component on fixed
    anchors).

    ``start`` holds ``{"component.variable": value or (value, unit)}``, bound inline on each
    component, one binding per component: libcosim applies only a component's first binding, and
    none on the System. Its :data:`SETTING` ``T_offset`` is bound on the System and mapped onto the
    generator's, the controller's and the plant's ``T_offset`` (one setting for the three, the plant
    starting at rest in the equilibrium it implies); each of them also carries the value in its own
    binding, which is what libcosim runs. The carriages' connections come first: the master then
    sets the plant's carriage inputs before it reads the plant's outputs for the controller.
    """
    root = etree.Element(f"{SSD}SystemStructureDescription", nsmap=NS, version="1.0", name=name)
    system = etree.SubElement(root, f"{SSD}System", name=name, description=description)
    offset = start[SETTING]
    binding = etree.SubElement(etree.SubElement(system, f"{SSD}ParameterBindings"), f"{SSD}ParameterBinding")
    _parameter_set(etree.SubElement(binding, f"{SSD}ParameterValues"), f"{name}_settings", {SETTING: (offset, "N")})
    mapping = etree.SubElement(etree.SubElement(binding, f"{SSD}ParameterMapping"), f"{SSM}ParameterMapping",
                               version="1.0")
    for component in SET_BY_SETTING:
        etree.SubElement(mapping, f"{SSM}MappingEntry", source=SETTING, target=f"{component}.{SETTING}")
    elements = etree.SubElement(system, f"{SSD}Elements")
    carriages = carriage_count(robot)
    components = ["trajectory", "controller", "plant"] + (["carriages"] if carriages else [])
    waypoints = radians(case)
    inline = {
        "trajectory": ({"waypoint_x": ([w[0] for w in waypoints], "m"), "waypoint_y": ([w[1] for w in waypoints], "m"),
                        "waypoint_delta": ([w[2] for w in waypoints], "rad"),
                        "duration": (list(case.durations), "s"),
                        **({"T_max": (tension_max, "N")} if tension_max else {})},
                       [("waypoint_count", "Integer", len(waypoints))]),
    }
    wiring = connections(cable_count(robot), carriages)
    for component in components:
        element = etree.SubElement(elements, f"{SSD}Component", name=component,
                                   type="application/x-fmu-sharedlibrary",
                                   source=f"resources/{fmu_name(robot['name'], SOURCES_OF[component])}.fmu")
        _connectors(element, component, wiring)
        reals, others = inline.get(component, ({}, []))
        reals = dict(reals)
        if component in SET_BY_SETTING:
            reals[SETTING] = (offset, "N")
        for key, value in start.items():
            owner, _, variable = key.partition(".")
            if owner == component:
                reals[variable] = value if isinstance(value, tuple) else (value, _units_of(key))
        others = others + ([("start_at_rest", "Boolean", "true")] if component == "plant" else [])
        if reals or others:
            binding = etree.SubElement(etree.SubElement(element, f"{SSD}ParameterBindings"),
                                       f"{SSD}ParameterBinding")
            _parameter_set(etree.SubElement(binding, f"{SSD}ParameterValues"), f"{name}_{component}",
                           reals, others)
    listed = etree.SubElement(system, f"{SSD}Connections")
    for a, y, b, u in wiring:
        etree.SubElement(listed, f"{SSD}Connection", startElement=a, startConnector=y, endElement=b, endConnector=u)
    stop = sum(case.durations) + case.hold
    experiment = etree.SubElement(root, f"{SSD}DefaultExperiment", startTime="0", stopTime=f"{stop:g}")
    annotation = etree.SubElement(etree.SubElement(experiment, f"{SSD}Annotations"), f"{SSC}Annotation",
                                  type="com.opensimulationplatform")
    etree.SubElement(etree.SubElement(annotation, f"{OSP}Algorithm"), f"{OSP}FixedStepAlgorithm",
                     baseStepSize="0.001")
    return root


def rendered(root, comment):
    """The bytes of a source file: XML declaration, a comment naming this module, the document."""
    return systems.rendered(root, f"{comment} (written by orchestrator/studies/paper_b.py)")


def sources(folder=SOURCES):
    """``{relative path: (root element, comment)}`` of every paper B source file, and the cases
    the conventional scheme cannot run, ``{case: reason}``."""
    files, infeasible = {}, {}
    table1, conventional, prototype = (load_robot(n) for n in ("paperB", "paperB_conventional", "paperB_prototype"))
    offset = table1["controller"]["tension_offset"]
    for key, case in CASES.items():
        files[f"paperB_{key}.ssd"] = (system_ssd(f"paperB_{key}", f"Paper B {case.title}, novel scheme, "
                                                 f"Table 1, T_o* = {offset:g} N", case,
                                                 start_parameters(table1, case, offset), table1),
                                      f"Paper B {case.title}: novel scheme")
        try:
            start = start_parameters(conventional, case, offset)
            plan_trajectory(radians(case), case.durations, rigid_body_model(conventional), offset)
        except WaypointError as exc:
            infeasible[key] = str(exc)
            continue
        files[f"paperB_conventional_{key}.ssd"] = (
            system_ssd(f"paperB_conventional_{key}", f"Paper B {case.title}, conventional scheme, Table 1, "
                       f"T_o* = {offset:g} N", case, start, conventional),
            f"Paper B {case.title}: conventional scheme (fixed corner anchors)")
    whole_robot = robot_parameters(prototype)
    files["parameters/paperB_robot_prototype.ssv"] = (
        _parameter_set(None, "paperB_robot_prototype", whole_robot),
        "Paper B prototype, Table 2 and Section 6.1, for the four components built for paperB")
    for t in PROTOTYPE_OFFSETS:
        start = start_parameters(prototype, PROTOTYPE_MOVE, t)
        files[f"parameters/paperB_prototype_T{t:g}.ssv"] = (
            _parameter_set(None, f"paperB_prototype_T{t:g}", {k: (v, _units_of(k)) for k, v in start.items()}),
            f"Paper B prototype move with T* = {t:g} N: the setting T_offset, and the start at rest it implies")
    for reading, (what, _) in FEEDFORWARD.items():
        files[f"parameters/paperB_feedforward{reading}.ssv"] = (
            _parameter_set(None, f"paperB_feedforward{reading}", {}, [("controller.feedforward", "Integer", reading)]),
            f"Paper B offset, reading {reading}: {what}")
    files["paperB_prototype_horizontal.ssd"] = (
        system_ssd("paperB_prototype_horizontal", "Paper B prototype (Table 2): 0.5 m horizontal move, "
                   f"T* = {PROTOTYPE_OFFSETS[0]:g} N (paperB_prototype_T85.ssv for 85 N)", PROTOTYPE_MOVE,
                   {**whole_robot, **start_parameters(prototype, PROTOTYPE_MOVE, PROTOTYPE_OFFSETS[0])}, table1),
        "Paper B prototype, horizontal move (Section 6.2)")
    files["paperB_vibration.ssd"] = (
        system_ssd("paperB_vibration", f"Paper B fast horizontal move for the T_o* sweep, Table 1, tensions "
                   f"up to {VIBRATION_TENSION_MAX:g} N", VIBRATION_MOVE,
                   start_parameters(table1, VIBRATION_MOVE, offset), table1, tension_max=VIBRATION_TENSION_MAX),
        "Paper B fast horizontal move, T_o* sweep of Figure 8")
    return files, infeasible


def write_parameter_set(path, values):
    """Write an SSV of ``{"component.variable": value}`` (a float, bool or str; no units) to ``path``."""
    kinds = {bool: "Boolean", str: "String", int: "Integer"}
    reals = {k: (v, "1") for k, v in values.items() if isinstance(v, float)}
    others = [(k, kinds[type(v)], str(v).lower() if isinstance(v, bool) else v)
              for k, v in values.items() if not isinstance(v, float)]
    Path(path).write_bytes(rendered(_parameter_set(None, Path(path).stem, reals, others), "a parameter set"))
    return path


def write_sources(folder=SOURCES):
    """Write every paper B source file into ``folder``; returns :func:`sources`' infeasible cases."""
    files, infeasible = sources()
    for relative, (root, comment) in files.items():
        (Path(folder) / relative).write_bytes(rendered(root, comment))
    return infeasible


if __name__ == "__main__":
    for case, reason in write_sources().items():
        print(f"conventional {case}: not generated, {reason}")
