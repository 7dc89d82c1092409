"""A component's declaration as plain data, read through public paths only: the model description the
pythonfmu build wrote, and the component itself instantiated as pythonfmu's builder instantiates it,
called through its FMI methods.

The model description gives every variable's name, value reference, type, causality, variability,
unit and bounds. Two facts of a declaration do not appear in it, and the component's own refusals
tell them: whether a minimum is exclusive (``parameter m = 0 kg must be > 0``) and which values a
String parameter allows (``... must be one of 'elastic', 'rigid'``). Each is learnt by setting the
value and asking for initialization, with the last Real parameter set to NaN so that the bounds stop
before the component's ``initialize()`` runs (the bounds are checked in declaration order). The
start values, those of outputs included (which the model description does not carry), are read
from the instance before initialization.
"""
import ast
import importlib
import math
import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

from fmus.build import COMPONENTS, ROBOT_FILE

TYPES = ("Real", "Integer", "Boolean", "String")
Variable = dict[str, Any]          # one variable of a model description, as variables_of gives it
PROBE = "?"                      # a String value no component allows


def _component_class(model: str) -> Any:
    source = COMPONENTS[model].source
    root = Path(__file__).resolve().parents[2]
    module = ".".join(source.resolve().relative_to(root).with_suffix("").parts)
    return getattr(importlib.import_module(module), model)


def read_model_description(fmu: str | os.PathLike[str]) -> bytes:
    """The ``modelDescription.xml`` of an FMU file, as bytes."""
    with zipfile.ZipFile(fmu) as archive:
        return archive.read("modelDescription.xml")


def variables_of(description: bytes) -> list[Variable]:
    """Every variable of a model description (bytes), in its order: dicts with ``name``, ``vr``,
    ``type``, ``causality``, ``variability``, ``unit`` (None but for a Real), ``minimum`` and
    ``maximum`` (float or None)."""
    variables: list[Variable] = []
    for element in ElementTree.fromstring(description).iterfind("ModelVariables/ScalarVariable"):
        typed = next(child for child in element if child.tag in TYPES)
        bound = {key: None if (text := typed.get(attribute)) is None else float(text)
                 for key, attribute in (("minimum", "min"), ("maximum", "max"))}
        variables.append({"name": element.get("name"), "vr": int(element.attrib["valueReference"]),
                          "type": typed.tag, "causality": element.get("causality"),
                          "variability": element.get("variability"), "unit": typed.get("unit"), **bound})
    return variables


def _refusal(component: Any, sets: list[tuple[str, int, Any]]) -> str | None:
    """The message of the ``component``'s refused initialization after ``sets`` (``(setter name, vr,
    value)``), or None when it initializes."""
    for setter, vr, value in sets:
        getattr(component, setter)([vr], [value])
    component.enter_initialization_mode()
    try:
        component.exit_initialization_mode()
    except Exception as exc:      # the component's refusal, whatever its class: its message is what we read
        return str(exc)
    return None


def declared_checks(make: Callable[[], Any], variables: list[Variable]
                    ) -> tuple[set[str], dict[str, tuple[str, ...]]]:
    """``(strict, choices)``: the names of the Real parameters whose minimum is exclusive, and
    ``{name: allowed values}`` of the String parameters that have choices, from the refusals of
    components made by ``make()`` (a fresh one per question)."""
    real = [v for v in variables if v["type"] == "Real" and v["causality"] == "parameter"]
    strict: set[str] = set()
    for variable in real:
        if variable["minimum"] is None:
            continue
        sets = [("set_real", variable["vr"], variable["minimum"])]
        if variable is not real[-1]:
            sets.append(("set_real", real[-1]["vr"], math.nan))
        message = _refusal(make(), sets) or ""
        if message.startswith(f"parameter {variable['name']} = ") and " must be > " in message:
            strict.add(variable["name"])
    choices: dict[str, tuple[str, ...]] = {}
    for variable in (v for v in variables if v["type"] == "String" and v["causality"] == "parameter"):
        message = _refusal(make(), [("set_string", variable["vr"], PROBE)]) or ""
        head = f"parameter {variable['name']} = {PROBE!r} must be one of "
        if message.startswith(head):
            choices[variable["name"]] = tuple(ast.literal_eval(f"({message[len(head):]},)"))
    return strict, choices


def start_values(component: Any, variables: list[Variable]) -> dict[str, Any]:
    """``{name: value}`` of every variable before initialization, read through the component's getters."""
    getters = {"Real": component.get_real, "Integer": component.get_integer, "Boolean": component.get_boolean,
               "String": component.get_string}
    return {v["name"]: getters[v["type"]]([v["vr"]])[0] for v in variables}


def declaration(model: str, robot_file: str | os.PathLike[str], fmu: str | os.PathLike[str]) -> dict[str, Any]:
    """The declaration of ``model`` built for a robot, as the native build needs it.

    Parameters
    ----------
    model : str
        A model name of :data:`fmus.build.COMPONENTS`.
    robot_file : path-like
        The robot description the FMU was built for (the file its ``resources/robot.toml`` copies).
    fmu : path-like
        The pythonfmu FMU of that model and robot (:func:`fmus.build.build_fmus`).

    Returns
    -------
    dict
        ``description`` (the model description's bytes) and ``variables``: as :func:`variables_of`,
        each with ``start``, ``strict`` (bool) and ``choices`` (tuple or None).
    """
    description = read_model_description(fmu)
    variables = variables_of(description)
    if [v["vr"] for v in variables] != list(range(len(variables))):
        raise ValueError(f"{fmu}: value references are not 0 to {len(variables) - 1} in order")
    with tempfile.TemporaryDirectory(prefix="cdpr-native-") as resources:
        Path(resources, ROBOT_FILE).write_bytes(Path(robot_file).read_bytes())
        def make() -> Any:
            return _component_class(model)(instance_name="declaration", resources=resources)
        starts = start_values(make(), variables)
        strict, choices = declared_checks(make, variables)
    for v in variables:
        v.update(start=starts[v["name"]], strict=v["name"] in strict, choices=choices.get(v["name"]))
    return {"description": description, "variables": variables}
