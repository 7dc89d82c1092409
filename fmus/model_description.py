"""What pythonfmu leaves out of ``modelDescription.xml``, written from a component's declaration: units
with their SI base units, display units and type definitions, min/max, output dependencies and
InitialUnknowns.
"""
import math
from collections.abc import Iterable, Mapping
from typing import Protocol
from xml.etree.ElementTree import Element, SubElement

# Exponents of the SI base units (kg, m, s, rad) of every unit a component may declare.
UNITS = {
    "1": {}, "s": {"s": 1}, "1/s": {"s": -1}, "1/s2": {"s": -2},
    "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "kg": {"kg": 1}, "kg.m": {"kg": 1, "m": 1}, "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s": {"kg": 1, "m": 2, "s": -1},
    "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3}, "N.s/m": {"kg": 1, "s": -1}, "rad.s": {"rad": 1, "s": 1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1}, "N.m/(rad.s)": {"kg": 1, "m": 2, "s": -3, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}

# Units with a physical quantity get a TypeDefinition; display units for what people read in mm
# and degrees: unit -> (type name, quantity, display unit or None)
QUANTITIES = {
    "s": ("Time", "Time", None), "m": ("Length", "Length", "mm"),
    "m/s": ("Velocity", "Velocity", "mm/s"), "m/s2": ("Acceleration", "Acceleration", None),
    "kg": ("Mass", "Mass", None), "kg.m2": ("MomentOfInertia", "MomentOfInertia", None),
    "N": ("Force", "Force", None), "N.m": ("Torque", "Torque", None),
    "N.m.s": ("RotationalDampingCoefficient", "RotationalDampingCoefficient", None),
    "N.s/m": ("TranslationalDampingCoefficient", "TranslationalDampingCoefficient", None),
    "rad": ("Angle", "Angle", "deg"), "rad/s": ("AngularVelocity", "AngularVelocity", "deg/s"),
    "rad/s2": ("AngularAcceleration", "AngularAcceleration", None),
}
DISPLAY_UNITS = {"mm": 1000.0, "mm/s": 1000.0, "deg": 180.0 / math.pi, "deg/s": 180.0 / math.pi}


class Described(Protocol):
    """What :func:`completed` reads of a :class:`fmus.declarations.Declaration` (which imports this module)."""

    @property
    def attributes(self) -> Mapping[str, tuple[str, float | None, float | None]]:
        """Full name of a Real -> (unit, min or None, max or None)."""

    @property
    def dependencies(self) -> Mapping[str, Iterable[str]]:
        """Output base name -> the input base names it has direct feedthrough from."""


def completed(root: Element, declaration: Described) -> Element:
    """pythonfmu's model description ``root`` completed from ``declaration``, in place.

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        The ``fmiModelDescription`` element pythonfmu's ``Fmi2Slave.to_xml`` makes.
    declaration : fmus.declarations.Declaration
        What the component declared: each Real's unit and bounds, each output's inputs.

    Returns
    -------
    xml.etree.ElementTree.Element
        ``root``, with UnitDefinitions, TypeDefinitions, the Reals' ``unit``, ``declaredType``,
        ``min`` and ``max``, and a ModelStructure whose Outputs state their dependencies.
    """
    variables = _child(root, "ModelVariables")
    _describe_reals(variables, declaration.attributes)
    used = sorted({unit for unit, _, _ in declaration.attributes.values()})
    root.insert(1, unit_definitions(used))
    root.insert(2, type_definitions(used))
    root.remove(_child(root, "ModelStructure"))
    root.append(model_structure(variables, declaration.dependencies))
    return root


def _child(element: Element, tag: str) -> Element:
    """The first child ``tag`` of ``element``, which pythonfmu's model description has."""
    child = element.find(tag)
    if child is None:
        raise ValueError(f"no {tag} in the model description's {element.tag}")
    return child


def _describe_reals(variables: Element, attributes: Mapping[str, tuple[str, float | None, float | None]]) -> None:
    """Set each declared Real's unit, type and bounds (``attributes``: full name -> (unit, min, max))."""
    for element in variables:
        name = element.get("name", "")          # every variable has one; "" is no declared name
        if name in attributes:
            unit, minimum, maximum = attributes[name]
            real = _child(element, "Real")
            if unit in QUANTITIES:
                real.set("declaredType", QUANTITIES[unit][0])
            real.set("unit", unit)
            if minimum is not None:
                real.set("min", f"{minimum:.16g}")
            if maximum is not None:
                real.set("max", f"{maximum:.16g}")


def model_structure(variables: Element, dependencies: Mapping[str, Iterable[str]]) -> Element:
    """The ModelStructure of the ModelVariables ``variables``: each output of ``dependencies`` (output
    base name -> the input base names it has direct feedthrough from) with the indices of those inputs'
    elements, and as an InitialUnknown."""
    index_of: dict[str, int] = {}
    input_indices: dict[str, list[int]] = {}
    for i, element in enumerate(variables, start=1):
        name = element.attrib["name"]
        index_of[name] = i
        if element.get("causality") == "input":
            input_indices.setdefault(name.split("[")[0], []).append(i)
    structure = Element("ModelStructure")
    outputs = SubElement(structure, "Outputs")
    initial = SubElement(structure, "InitialUnknowns")
    for name, i in index_of.items():
        base = name.split("[")[0]
        if base not in dependencies:
            continue
        depends = sorted(j for d in dependencies[base] for j in input_indices[d])
        SubElement(outputs, "Unknown", {"index": str(i), "dependencies": " ".join(map(str, depends))})
        SubElement(initial, "Unknown", {"index": str(i)})
    return structure


def unit_definitions(units: Iterable[str]) -> Element:
    """The UnitDefinitions of ``units`` (names in :data:`UNITS`), with their display units."""
    definitions = Element("UnitDefinitions")
    for unit in units:
        element = SubElement(definitions, "Unit", {"name": unit})
        SubElement(element, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
        display = QUANTITIES.get(unit, (None, None, None))[2]
        if display:
            SubElement(element, "DisplayUnit", {"name": display, "factor": f"{DISPLAY_UNITS[display]:.16g}"})
    return definitions


def type_definitions(units: Iterable[str]) -> Element:
    """The TypeDefinitions of those of ``units`` that have a quantity (:data:`QUANTITIES`)."""
    definitions = Element("TypeDefinitions")
    for unit in units:
        if unit in QUANTITIES:
            name, quantity, display = QUANTITIES[unit]
            simple = SubElement(definitions, "SimpleType", {"name": name})
            attributes = {"quantity": quantity, "unit": unit}
            if display:
                attributes["displayUnit"] = display
            SubElement(simple, "Real", attributes)
    return definitions
