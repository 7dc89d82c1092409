"""Systems from components: the connections the port contract implies, and the SSD that holds them.

Every component of the library names its ports by one contract (README, "Port contract"): an input
is fed by the one output of the same name in another component of the system. :func:`wiring` reads
those connections off the FMUs' model descriptions and refuses, before anything runs, a system in
which an input has no source, saying what the input means; :func:`loops` makes every loop a robot's
FMUs make; :func:`system_ssd` writes the SSD, the one writer of the library's systems (the swap
matrix's, paper B's, ``cdpr-cosim build --robot``'s), its parameters typed as the FMUs declare them
(:func:`typed`). A user's FMU that names its ports by the contract is wired the same way.
"""
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from fmpy import read_model_description
from lxml import etree

from fmus.build import COMPONENTS, ROLES, split_fmu_name
from orchestrator.errors import OrchestratorError
from orchestrator.ssp import NS, FMIValue, StrPath

SSD, SSC, SSV, SSM, OSP = (f"{{{NS[k]}}}" for k in ("ssd", "ssc", "ssv", "ssm", "osp"))
# what an input means, by its name before the index: the refusal says what the system lacks
MEANING = {
    "alpha_ref": "joint references", "alpha_dot_ref": "joint references", "alpha_ddot_ref": "joint references",
    "T_ref": "the reference's static tensions", "x_c_ref": "carriage references",
    "delta_ref": "an orientation reference", "omega_ref": "an orientation reference",
    "omega_dot_ref": "an orientation reference", "ax_ref": "the reference's acceleration",
    "ay_ref": "the reference's acceleration", "x_c": "carriage positions", "v_c": "carriage motion",
    "a_c": "carriage motion", "t_c": "carriage motion", "F_c": "cable forces on carriages",
    "dF_c": "cable forces on carriages", "delta": "a measured orientation", "omega": "a measured orientation",
    "alpha": "measured motor angles", "alpha_dot": "measured motor angles", "tau": "motor torques",
}

# the short names a system is named by: <robot>_<controller>_<trajectory>
SHORT_NAMES = {"NCGPC": "ncgpc", "CTC": "ctc", "PIDOffset": "pid", "CircleTrajectory": "circle",
               "BezierTrajectory": "bezier"}

Connection = tuple[str, str, str, str]      # (start component, output, end component, input)
# (value, unit or type) of a parameter set's entry: a Real's value (a list for variable[1], ...) with its unit, or a
# value with its FMI type ("Integer", "Boolean", "String")
TypedValue = tuple[FMIValue | list[float], str]
ParameterValue = FMIValue | list[float] | TypedValue   # what typed() takes: a bare value or one typed already
Loop = tuple[dict[str, str], list[Connection]]  # ({role: FMU stem}, connections) of a system
# The name of every parameter set the library writes, inline in an SSD or as an .ssv. Ecos files each
# component's binding under its set's name and applies one name, when asked (``ecos simulate --parameterSet
# parameters``): one name for all makes that one option apply every binding, an .ssv shared by several
# systems or swapped in for another included. Our master and libcosim read no set's name.
PARAMETER_SET = "parameters"


class WiringError(OrchestratorError, ValueError):
    """A system's components cannot be connected by the port contract; the message says why."""


def _families(names: Iterable[str]) -> list[str]:
    """``alpha_ref[1..4], T_ref[1..4], x_ref`` for a list of variable names."""
    counts: dict[str, int] = {}
    for name in names:
        base, bracket, _ = name.partition("[")
        counts[base] = counts.get(base, 0) + bool(bracket)
    return [f"{base}[1..{n}]" if n else base for base, n in counts.items()]


def wiring(fmus: Mapping[str, StrPath]) -> list[Connection]:
    """The connections of a system: each input fed by the output of the same name elsewhere.

    Parameters
    ----------
    fmus : dict
        Component name (one of :data:`fmus.build.ROLES`, or any other) -> ``.fmu`` path.

    Returns
    -------
    list of (str, str, str, str)
        ``(start component, output, end component, input)`` in the order of :data:`fmus.build.ROLES`
        (the carriages' first).

    Raises
    ------
    WiringError
        When an input has no source, or two components give it; the message names the component,
        its FMU, the inputs and what they mean (for example: the PID needs joint references and the
        trajectory gives none).
    """
    variables = {name: read_model_description(str(path)).modelVariables for name, path in fmus.items()}
    sources: dict[str, list[str]] = {}
    for name, listed in variables.items():
        for v in listed:
            if v.causality == "output":
                sources.setdefault(v.name, []).append(name)
    connections: list[Connection] = []
    missing: dict[str, list[str]] = {}
    for name, listed in variables.items():
        for v in listed:
            if v.causality != "input":
                continue
            given = [s for s in sources.get(v.name, []) if s != name]
            if len(given) > 1:
                raise WiringError(f"{name} ({Path(fmus[name]).name}) input {v.name}: given by {' and '.join(given)}; "
                                  f"the port contract needs one source")
            if given:
                connections.append((given[0], v.name, name, v.name))
            else:
                missing.setdefault(name, []).append(v.name)
    if missing:
        name, inputs = next(iter(missing.items()))
        needs = sorted({MEANING.get(n.partition("[")[0], n.partition("[")[0]) for n in inputs})
        others = ", ".join(f"{n} ({Path(p).name})" for n, p in fmus.items() if n != name)
        raise WiringError(f"{name} ({Path(fmus[name]).name}) needs {' and '.join(needs)} "
                          f"({', '.join(_families(inputs))}) and no component of the system gives them: {others}")
    rank = {role: k for k, role in enumerate(ROLES)}

    def order(connection: Connection) -> tuple[int, int]:
        start, _, end, _ = connection
        return (0 if "carriages" in (start, end) else 1, rank.get(start, len(ROLES)))

    return sorted(connections, key=order)


def built_models(robot_name: str, fmus: Mapping[str, os.PathLike[str]]) -> dict[str, str]:
    """``{model: FMU stem}`` of the FMUs among ``fmus`` (``<robot>_<model>`` stems) built for ``robot_name``."""
    return {split[1]: stem for stem in fmus if (split := split_fmu_name(stem)) and split[0] == robot_name}


def loops(robot_name: str, fmus: Mapping[str, os.PathLike[str]]) -> tuple[dict[str, Loop], dict[str, str]]:
    """Every loop (controller x trajectory) the FMUs built for ``robot_name`` make, wired by the port contract.

    Returns
    -------
    (dict, dict)
        ``{system name: ({role: FMU stem}, connections)}`` of the loops that wire (:func:`wiring`),
        systems named ``<robot>_<controller>_<trajectory>`` (:data:`SHORT_NAMES`), and ``{system name:
        reason}`` of those that do not (the controller needs a signal no component gives).
    """
    built = built_models(robot_name, fmus)
    of = {role: [m for m in COMPONENTS if m in built and COMPONENTS[m].role == role] for role in ROLES}
    made: dict[str, Loop] = {}
    refused: dict[str, str] = {}
    for controller in of["controller"]:
        for trajectory in of["trajectory"]:
            name = f"{robot_name}_{SHORT_NAMES[controller]}_{SHORT_NAMES[trajectory]}"
            components = {"trajectory": built[trajectory], "controller": built[controller],
                          "plant": built[of["plant"][0]]}
            if of["carriages"]:
                components["carriages"] = built[of["carriages"][0]]
            try:
                made[name] = components, wiring({role: fmus[stem] for role, stem in components.items()})
            except WiringError as exc:
                refused[name] = str(exc)
    return made, refused


def parameter_set(parent: etree._Element | None, values: Mapping[str, TypedValue],
                  units: Mapping[str, Mapping[str, float]]) -> etree._Element:
    """An ``ssv:ParameterSet`` named :data:`PARAMETER_SET` under ``parent`` (a document root when None).

    Parameters
    ----------
    values : dict
        ``{variable: (value, unit)}`` for Real values (a list expands to ``variable[1]``, ...; unit
        ``"1"`` or ``""`` writes none) and ``{variable: (value, "Integer" | "Boolean" | "String")}``.
    units : dict
        ``{unit: {base unit: exponent, ...}}`` for every unit used.
    """
    attributes = {"version": "1.0", "name": PARAMETER_SET}
    element = (etree.Element(f"{SSV}ParameterSet", attributes, nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]})
               if parent is None else etree.SubElement(parent, f"{SSV}ParameterSet", attributes))
    parameters = etree.SubElement(element, f"{SSV}Parameters")
    used: set[str] = set()
    for variable, (value, kind) in values.items():
        if kind in ("Integer", "Boolean", "String"):
            text = str(value).lower() if kind == "Boolean" else str(value)
            etree.SubElement(etree.SubElement(parameters, f"{SSV}Parameter", name=variable), f"{SSV}{kind}", value=text)
            continue
        entries = ([(f"{variable}[{i + 1}]", v) for i, v in enumerate(value)] if isinstance(value, list)
                   else [(variable, value)])
        for entry, v in entries:
            real = etree.SubElement(etree.SubElement(parameters, f"{SSV}Parameter", name=entry), f"{SSV}Real",
                                    value=repr(float(v)))
            if kind not in ("1", ""):
                real.set("unit", kind)
                used.add(kind)
    if used:
        listed = etree.SubElement(element, f"{SSV}Units")
        for unit in sorted(used):
            etree.SubElement(etree.SubElement(listed, f"{SSC}Unit", name=unit), f"{SSC}BaseUnit",
                             {k: str(v) for k, v in units[unit].items()})
    return element


def fmu_units(path: StrPath) -> dict[str, dict[str, float]]:
    """``{unit: {base unit: exponent}}`` of the unit definitions in an FMU's model description."""
    units: dict[str, dict[str, float]] = {}
    for unit in read_model_description(str(path)).unitDefinitions:
        base = unit.baseUnit
        exponents = {k: getattr(base, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad") if getattr(base, k)}
        if base.factor != 1.0:
            exponents["factor"] = base.factor
        if base.offset != 0.0:
            exponents["offset"] = base.offset
        units[unit.name] = exponents
    return units


def start_values(path: StrPath) -> dict[str, TypedValue]:
    """``{parameter: (start value, unit or type)}`` of an FMU's parameters, for :func:`parameter_set`."""
    values: dict[str, TypedValue] = {}
    for v in read_model_description(str(path)).modelVariables:
        if v.causality == "parameter":
            values[v.name] = (float(v.start), v.unit or "1") if v.type == "Real" else (v.start, v.type)
    return values


def typed(values: Mapping[str, ParameterValue], path: StrPath) -> dict[str, TypedValue]:
    """``{variable: (value, unit or type)}`` for :func:`parameter_set`: each of ``values`` (``{variable:
    value}``, a list for ``variable[1]``, ...) typed as the FMU at ``path`` declares the variable; a
    ``(value, unit)`` pair is kept as given."""
    declared = start_values(path)
    return {name: value if isinstance(value, tuple) else
            (value, declared[f"{name}[1]" if isinstance(value, list) else name][1]) for name, value in values.items()}


def rendered(root: etree._Element, comment: str | None = None) -> bytes:
    """The bytes of an SSD or SSV file: XML declaration, an optional comment, the document indented."""
    if comment:
        root.addprevious(etree.Comment(f" {comment} "))
    tree = etree.ElementTree(root)
    etree.indent(tree, space="  ")
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def system_ssd(name: str, description: str, sources: Mapping[str, str], fmus: Mapping[str, StrPath],
               connections: Sequence[Connection], stop_time: float,
               parameters: Mapping[str, Mapping[str, TypedValue]] | None = None,
               bindings: Mapping[str, str] | None = None, step_size: float = 1e-3,
               settings: Mapping[str, tuple[TypedValue, Sequence[str]]] | None = None,
               comment: str | None = None) -> bytes:
    """The SSD of a system, as the bytes of the file.

    Parameters
    ----------
    name, description : str
    sources : dict
        Component name -> its ``source`` in the SSP (``resources/<file>.fmu``).
    fmus : dict
        Component name -> ``.fmu`` path (for the connectors' types and units).
    connections : list
        From :func:`wiring`.
    stop_time : float
        Of the default experiment (s).
    parameters : dict, optional
        Component name -> ``{variable: (value, unit or type)}``, bound on the component
        (:func:`parameter_set`); one binding per component, which is what libcosim applies.
    bindings : dict, optional
        Component name -> the ``source`` of a parameter set in the SSP (``resources/<file>.ssv``) bound
        on it, for a component without inline ``parameters``.
    step_size : float
        The fixed communication step (s), as the OSP annotation.
    settings : dict, optional
        Setting name -> ``((value, unit), ["component.variable", ...])``: one parameter of the System
        (a parameter set of the System) mapped onto those variables, so that one value sets them all.
        libcosim applies no System binding: give each target its value in ``parameters`` too.
    comment : str, optional
        Put before the document (which program wrote the file).
    """
    prefixes = ("ssd", "ssc", "ssv") + (("ssm",) if settings else ()) + ("osp",)
    root = etree.Element(f"{SSD}SystemStructureDescription", nsmap={k: NS[k] for k in prefixes}, version="1.0",
                         name=name)
    system = etree.SubElement(root, f"{SSD}System", name=name, description=description)
    if settings:
        _settings(system, settings, fmus)
    elements = etree.SubElement(system, f"{SSD}Elements")
    for component, source in sources.items():
        _component(elements, component, source, fmus[component], connections,
                   (parameters or {}).get(component), (bindings or {}).get(component))
    listed = etree.SubElement(system, f"{SSD}Connections")
    for start, output, end, input_ in connections:
        etree.SubElement(listed, f"{SSD}Connection", startElement=start, startConnector=output, endElement=end,
                         endConnector=input_)
    experiment = etree.SubElement(root, f"{SSD}DefaultExperiment", startTime="0", stopTime=f"{stop_time:g}")
    annotation = etree.SubElement(etree.SubElement(experiment, f"{SSD}Annotations"), f"{SSC}Annotation",
                                  type="com.opensimulationplatform")
    etree.SubElement(etree.SubElement(annotation, f"{OSP}Algorithm"), f"{OSP}FixedStepAlgorithm",
                     baseStepSize=f"{step_size:g}")
    return rendered(root, comment)


def _component(elements: etree._Element, component: str, source: str, fmu: StrPath, connections: Sequence[Connection],
               values: Mapping[str, TypedValue] | None, bound: str | None) -> None:
    """The element of one component: its connectors in ``connections``, typed as its FMU declares
    them (libcosim connects only declared ones), and its parameters: ``values`` inline or the parameter
    set ``bound``, not both (libcosim applies one binding)."""
    variables = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    element = etree.SubElement(elements, f"{SSD}Component", name=component, type="application/x-fmu-sharedlibrary",
                               source=source)
    connectors = etree.SubElement(element, f"{SSD}Connectors")
    for start, output, end, input_ in connections:
        for owner, variable, kind in ((start, output, "output"), (end, input_, "input")):
            if owner == component:
                v = variables[variable]
                connector = etree.SubElement(connectors, f"{SSD}Connector", name=variable, kind=kind)
                typed_connector = etree.SubElement(connector, f"{SSC}{v.type}")
                if v.type == "Real" and v.unit:
                    typed_connector.set("unit", v.unit)
    if values and bound:
        raise ValueError(f"{component}: inline parameters and the binding {bound}: libcosim applies only one")
    if values or bound:
        binding = etree.SubElement(etree.SubElement(element, f"{SSD}ParameterBindings"), f"{SSD}ParameterBinding")
        if bound:
            binding.set("source", bound)
        elif values:
            parameter_set(etree.SubElement(binding, f"{SSD}ParameterValues"), values, fmu_units(fmu))


def _settings(system: etree._Element, settings: Mapping[str, tuple[TypedValue, Sequence[str]]],
              fmus: Mapping[str, StrPath]) -> None:
    """The System's binding of ``settings`` (see :func:`system_ssd`): their values, and the mapping of
    each onto its targets; units as the first target's FMU defines them."""
    binding = etree.SubElement(etree.SubElement(system, f"{SSD}ParameterBindings"), f"{SSD}ParameterBinding")
    first = next(iter(settings.values()))[1][0].partition(".")[0]
    parameter_set(etree.SubElement(binding, f"{SSD}ParameterValues"),
                  {setting: value for setting, (value, _) in settings.items()}, fmu_units(fmus[first]))
    mapping = etree.SubElement(etree.SubElement(binding, f"{SSD}ParameterMapping"), f"{SSM}ParameterMapping",
                               version="1.0")
    for setting, (_, targets) in settings.items():
        for target in targets:
            etree.SubElement(mapping, f"{SSM}MappingEntry", source=setting, target=target)
