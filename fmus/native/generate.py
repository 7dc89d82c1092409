"""What the native build writes from a component's declaration (:mod:`fmus.native.declaration`): the
native FMU's model description and the C table of its variables.

The model description is the pythonfmu FMU's with what truly differs changed: the generation tool
(and no generation date: the native build is reproducible), the GUID, and the ``<CoSimulation>``
element's attributes (no execution tool needed) with its ``<SourceFiles>`` (the C sources in the FMU's
``sources/``: an FMI 2.0 source-code FMU as well). Every variable, unit, type definition and the
ModelStructure are that document's, untouched.

The table (``variables.h``, ``variables.c``) gives the C plumbing (``fmus/native/c/fmi2.c``) every
variable by value reference: name, unit as messages print it, type, causality, offset of its value
in the ``Variables`` struct, bounds (the minimum exclusive or not) and a String's choices; the start
values; ``VR_<name>``, the value reference of each variable (an array's first element); and the
robot's build-time constants: ``POINT_MASS`` (1, or 0 for a rigid body), ``N_CABLES``, ``N_CARRIAGES``,
``ROUTING`` (each cable's carriage, 0-based, -1 for a fixed anchor) and ``CARRIAGE_NAMES``.
"""
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any
from xml.etree import ElementTree

from cdpr import __version__
from cdpr.robot import AnyRobot, PointMassRobot

GENERATION_TOOL = f"cdpr-cosim {__version__} native (C99)"
# what a native FMU can do: it runs without any tool, and saves its state as plain bytes
CO_SIMULATION = {"needsExecutionTool": "false", "canHandleVariableCommunicationStepSize": "true",
                 "canInterpolateInputs": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
                 "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
                 "canNotUseMemoryManagementFunctions": "true"}
C_TYPES = {"Real": "double", "Integer": "fmi2Integer", "Boolean": "fmi2Boolean"}
SIZES = {"Real": "sizeof(double)", "Integer": "sizeof(fmi2Integer)", "Boolean": "sizeof(fmi2Boolean)",
         "String": "STRING_CAPACITY"}
CAUSALITIES = {"parameter": "CAUSALITY_PARAMETER", "input": "CAUSALITY_INPUT", "output": "CAUSALITY_OUTPUT"}


def model_description(declared: Mapping[str, Any], guid: str, source_files: Sequence[str] = ()) -> bytes:
    """The native FMU's ``modelDescription.xml`` (bytes) from the pythonfmu FMU's, for ``guid``, with
    ``<SourceFiles>`` listing ``source_files`` (names in the FMU's ``sources/``) where given."""
    root = ElementTree.fromstring(declared["description"])
    root.set("generationTool", GENERATION_TOOL)
    root.set("guid", guid)
    root.attrib.pop("generationDateAndTime", None)
    co_simulation = root.find("CoSimulation")
    identifier = None if co_simulation is None else co_simulation.get("modelIdentifier")
    assert co_simulation is not None and identifier is not None, "a pythonfmu co-simulation model description"
    co_simulation.attrib.clear()
    co_simulation.attrib.update(modelIdentifier=identifier, **CO_SIMULATION)
    if source_files:                                 # indented as the rest of the document
        co_simulation.text = "\n\t\t"
        listed = ElementTree.SubElement(co_simulation, "SourceFiles")
        listed.text, listed.tail = "\n\t\t\t", "\n\t"
        for name in source_files:
            ElementTree.SubElement(listed, "File", name=name).tail = "\n\t\t\t"
        listed[-1].tail = "\n\t\t"
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def base_name(name: str) -> str:
    """``A_x`` of ``A_x[2]``; the name itself for a scalar."""
    return name.partition("[")[0]


def _index(name: str) -> int | None:
    return int(name[name.index("[") + 1:-1]) - 1 if "[" in name else None


def _real(value: float) -> str:
    """A C expression of a double, exact: Python's repr reads back as the same double."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(float(value))


def _string(value: str) -> str:
    """A C string literal (json escapes are C's for what our values hold: ASCII, quotes, backslashes)."""
    return json.dumps(value, ensure_ascii=True)


def robot_constants(robot: AnyRobot) -> tuple[int, int, list[int], list[str]]:
    """``(n, k, routing, carriage names)`` of a robot (:func:`cdpr.robot.load_robot`'s): the counts fixed when
    an FMU is built."""
    n = robot.cable_count
    if isinstance(robot, PointMassRobot):
        return n, 0, [-1] * n, []
    routing = list(robot.cables.carriage) if robot.carriages else [-1] * n
    return n, len(robot.carriages), routing, [c.name for c in robot.carriages]


def variable_sources(declared: Mapping[str, Any], model: str, robot: AnyRobot, guid: str) -> tuple[str, str]:
    """``(variables.h, variables.c)``: the C table of the declared variables of ``model`` built for
    ``robot`` (a robot description), whose FMU has ``guid``."""
    variables = declared["variables"]
    fields: dict[str, tuple[str, int | None]] = {}   # base name -> (type, elements or None for a scalar), in order
    for v in variables:
        base, index = base_name(v["name"]), _index(v["name"])
        kind, count = fields.get(base, (v["type"], None if index is None else 0))
        if base in fields and (count is None or kind != v["type"] or index != count):
            raise ValueError(f"{model}: {v['name']} does not continue {base} (type {kind}, {count} elements)")
        fields[base] = (kind, None if count is None else count + 1)
    n, k, routing, names = robot_constants(robot)
    header = [f"/* The variables of {model} built for the robot {robot.name}: generated by fmus/native/generate.py "
              f"from the component's\n * declaration (do not edit). */",
              "#ifndef CDPR_VARIABLES_H", "#define CDPR_VARIABLES_H", "",
              f'#define MODEL_IDENTIFIER "{model}"', f'#define MODEL_GUID "{guid}"',
              f"#define POINT_MASS {int(isinstance(robot, PointMassRobot))}       /* else a rigid body */",
              f"#define N_CABLES {n}", f"#define N_CARRIAGES {k}", "",
              "extern const int ROUTING[N_CABLES];       /* each cable's carriage (0-based), -1: a fixed anchor */",
              *(["extern const char *const CARRIAGE_NAMES[N_CARRIAGES];"] if k else []), ""]
    first: dict[str, int] = {}
    for v in variables:
        first.setdefault(base_name(v["name"]), v["vr"])
    header += [f"#define VR_{base} {vr}" for base, vr in first.items()]
    header += ["", "typedef struct {"]
    for base, (kind, count) in fields.items():
        array = "" if count is None else f"[{count}]"
        header.append(f"    char {base}{array}[STRING_CAPACITY];" if kind == "String" else
                      f"    {C_TYPES[kind]} {base}{array};")
    header += ["} Variables;", "", "#endif", ""]

    source = [f"/* The table of {model} built for the robot {robot.name}: generated by fmus/native/generate.py "
              f"(do not edit). */",
              "#include <math.h>", "#include <string.h>", "", '#include "native.h"', ""]
    for v in variables:
        if v["choices"]:
            source.append(f"static const char *const CHOICES_{base_name(v['name'])}[] = "
                          f"{{{', '.join(map(_string, v['choices']))}, NULL}};")
    source += ["", "const Variable VARIABLES[] = {"]
    for v in variables:
        base, index = base_name(v["name"]), _index(v["name"])
        if v["causality"] not in CAUSALITIES:
            raise ValueError(f"{model}: {v['name']} has causality {v['causality']}, which the native plumbing lacks")
        unit = "" if v["unit"] in (None, "1") else f" {v['unit']}"
        offset = f"offsetof(Variables, {base})" + (f" + {index} * {SIZES[v['type']]}" if index else "")
        bounds = [int(v["minimum"] is not None), int(v["maximum"] is not None), int(v["strict"]),
                  _real(v["minimum"] or 0.0), _real(v["maximum"] or 0.0)]
        choices = f"CHOICES_{base}" if v["choices"] else "NULL"
        source.append(f"    {{{_string(v['name'])}, {_string(unit)}, TYPE_{v['type'].upper()}, "
                      f"{CAUSALITIES[v['causality']]}, {offset}, {', '.join(map(str, bounds))}, {choices}}},")
    source += ["};", "const size_t VARIABLE_COUNT = sizeof VARIABLES / sizeof VARIABLES[0];", "",
               f"const int ROUTING[N_CABLES] = {{{', '.join(map(str, routing))}}};"]
    if k:
        source.append(f"const char *const CARRIAGE_NAMES[N_CARRIAGES] = {{{', '.join(map(_string, names))}}};")
    source += ["", "void variables_start(Variables *v)", "{"]
    for v in variables:
        base, index = base_name(v["name"]), _index(v["name"])
        place = f"v->{base}" + ("" if index is None else f"[{index}]")
        if v["type"] == "String":
            source.append(f"    strcpy({place}, {_string(v['start'])});")
        elif v["type"] == "Real":
            source.append(f"    {place} = {_real(v['start'])};")
        else:
            source.append(f"    {place} = {int(v['start'])};")
    source += ["}", ""]
    return "\n".join(header), "\n".join(source)
