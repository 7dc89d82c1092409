"""Binding a system's parameter values and checking the system against its FMUs' model
descriptions, before anything is instantiated or stepped."""
import numbers
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from orchestrator.errors import SSPError
from orchestrator.loading import Unit, load_units
from orchestrator.ssp import ParameterValue, System, read_ssd, read_ssv, unpacked

ParameterSets = Sequence[str | os.PathLike | tuple[str, str | os.PathLike]]


def check_ssp(ssp: str | os.PathLike) -> list[str]:
    """Validate an SSP without stepping it: schemas, components, connections, parameter bindings.

    Returns the warnings (unconnected inputs); raises :class:`SSPError` on the first problem.
    """
    with unpacked(ssp) as folder:
        system = read_ssd(folder)
        return check_system(system, load_units(system), bound_parameters(system, folder, (), {}))


def bound_parameters(system: System, folder: str | os.PathLike, extra_sets: ParameterSets,
                     overrides: Mapping[str, float | bool | str]) -> dict[str, dict[str, ParameterValue]]:
    """Parameter values per component: SSD bindings, then ``extra_sets``, then ``overrides``.

    ``extra_sets`` are parameter set files whose names are ``component.variable``, or
    ``(component, file)`` whose names are that component's; a relative file is looked up on disk,
    then in ``folder`` (the SSP's). ``overrides`` are ``component.variable`` -> value (``--set``), typed
    by :func:`override_value`.
    A name that is one of the system's settings (:attr:`System.settings`) sets every variable it is
    mapped to.
    """
    values = {name: dict(c.parameters) for name, c in system.components.items()}

    def assign(full_name, value):
        if full_name in system.settings:
            for target in system.settings[full_name]:
                assign(target, ParameterValue(value.type, value.value, value.unit, f"{value.origin} ({full_name})"))
            return
        component, _, variable = full_name.partition(".")
        if component not in values or not variable:
            settings = f" or one of its settings ({', '.join(system.settings)})" if system.settings else ""
            raise SSPError(f"{value.origin}: {full_name!r} does not name a component of system "
                           f"{system.name!r} ({', '.join(values)}) and one of its variables{settings}")
        values[component][variable] = value

    for name, value in system.system_parameters.items():
        assign(name, value)
    for entry in extra_sets:
        component, path = entry if isinstance(entry, tuple) else (None, entry)
        for name, value in read_ssv(_find_file(path, folder)).items():
            assign(name if component is None else f"{component}.{name}", value)
    for name, value in overrides.items():
        assign(name, override_value(value))
    return values


def override_value(value: float | bool | str, origin: str = "--set") -> ParameterValue:
    """An override's value as the FMI type its Python type names: a bool a Boolean, a str a String, any
    other number a Real (which an Integer parameter takes when it is whole, set as the integer)."""
    if isinstance(value, bool):
        return ParameterValue("Boolean", value, None, origin)
    if isinstance(value, str):
        return ParameterValue("String", value, None, origin)
    if isinstance(value, numbers.Real):
        return ParameterValue("Real", float(value), None, origin)
    raise SSPError(f"{origin}: {value!r} is not a number, a bool or a str")


def parse_override(item: str) -> tuple[str, float | bool | str]:
    """``"component.variable=VALUE"`` (the command line's ``--set``) -> ``(name, value)`` for
    :func:`override_value`: ``true`` or ``false`` a bool, a number a float, anything else a str (quote it,
    ``"1"``, for a String that reads as a number or a bool)."""
    name, sep, text = item.partition("=")
    name, text = name.strip(), text.strip()
    if not sep or not name:
        raise SSPError(f"--set {item!r}: expected COMPONENT.VARIABLE=VALUE")
    if text.lower() in ("true", "false"):
        return name, text.lower() == "true"
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return name, text[1:-1]
    try:
        return name, float(text)
    except ValueError:
        return name, text


# a value as the FMU declares its type: the model description gives start values as text
TYPED = {"Real": float, "Integer": lambda v: int(float(v)), "Enumeration": lambda v: int(float(v)),
         "Boolean": lambda v: str(v).lower() in ("true", "1"), "String": str}


def parameter_values(units: Mapping[str, Unit], parameters: Mapping[str, Mapping[str, ParameterValue]]
                     ) -> dict[str, dict[str, float | int | bool | str | None]]:
    """``{component: {variable: value}}`` of every parameter of every FMU as a run sets it: the
    value bound by :func:`bound_parameters` (SSD, parameter sets, ``--set``), else the FMU's start
    value; typed as the FMU declares the variable (None where it gives no start value)."""
    values = {}
    for name, unit in units.items():
        bound = parameters[name]
        values[name] = {}
        for variable in unit.variables.values():
            if variable.causality == "parameter":
                value = bound[variable.name].value if variable.name in bound else variable.start
                values[name][variable.name] = None if value is None else TYPED[variable.type](value)
    return values


def _find_file(path, folder):
    for candidate in (Path(path), Path(folder) / path):
        if candidate.is_file():
            return candidate
    raise SSPError(f"{path}: no such parameter set on disk or inside the SSP")


def check_system(system: System, units: Mapping[str, Unit],
                 parameters: Mapping[str, Mapping[str, ParameterValue]]) -> list[str]:
    """Check connectors, connections and parameters against the FMUs before anything is stepped.

    Returns the warnings (unconnected inputs, settings whose variables were given different
    values); raises :class:`SSPError` on the first problem, naming the SSD's line or the value's origin.
    """
    _check_connectors(system, units)
    driven = _check_connections(system, units)
    warnings = []
    for name, unit in units.items():
        for variable in unit.variables.values():
            if variable.causality == "input" and (name, variable.name) not in driven:
                warnings.append(f"input {name}.{variable.name} is not connected; it keeps its start "
                                f"value {variable.start}")
        for variable_name, value in parameters[name].items():
            _check_parameter(unit, variable_name, value)
    return warnings + _disagreements(system, parameters)


def _disagreements(system, parameters):
    """A warning per setting whose variables were given different values (one of them set alone)."""
    warnings = []
    for setting, targets in system.settings.items():
        given = {}
        for target in targets:
            component, _, variable = target.partition(".")
            value = parameters.get(component, {}).get(variable)
            if value is not None:
                given.setdefault(value.value, []).append(f"{target} = {value.value} ({value.origin})")
        if len(given) > 1:
            warnings.append(f"{' but '.join('; '.join(names) for names in given.values())}: these are one "
                            f"setting, {setting}, and disagree; --set {setting}=VALUE changes them together")
    return warnings


def _check_connectors(system, units):
    path = system.file
    for name, component in system.components.items():
        variables = units[name].variables
        for connector, spec in component.connectors.items():
            variable = variables.get(connector)
            if variable is None:
                raise SSPError(f"{path}:{spec.line}: component {name!r}: connector {connector!r} "
                               f"is not a variable of {units[name].source.name}")
            if spec.kind in ("input", "output") and variable.causality != spec.kind:
                raise SSPError(f"{path}:{spec.line}: connector {name}.{connector} is declared "
                               f"{spec.kind} but the FMU has it as {variable.causality}")
            if spec.type not in (None, variable.type):
                raise SSPError(f"{path}:{spec.line}: connector {name}.{connector} is declared "
                               f"{spec.type} but the FMU has it as {variable.type}")
            if spec.unit and variable.unit and spec.unit != variable.unit:
                raise SSPError(f"{path}:{spec.line}: connector {name}.{connector} is declared in "
                               f"{spec.unit} but the FMU has it in {variable.unit}")


def _unit(system, component, name, variable):
    """The unit of a connected variable: the FMU's, else the one its SSD connector declares (an FMU
    from a tool that writes no units, such as plain pythonfmu, takes the SSD's)."""
    connector = system.components[component].connectors.get(name)
    return variable.unit or (connector.unit if connector is not None else None)


def _check_connections(system, units):
    """Returns ``{(component, input): "component.output"}`` of every connected input."""
    path = system.file
    driven = {}
    for c in system.connections:
        (a, y), (b, u) = c.start, c.end
        source, target = _endpoint(system, units, a, y, c), _endpoint(system, units, b, u, c)
        if source.causality != "output" or target.causality != "input":
            raise SSPError(f"{path}:{c.line}: connection {a}.{y} -> {b}.{u} must run from an output "
                           f"to an input (they are {source.causality} and {target.causality})")
        if source.type != target.type:
            raise SSPError(f"{path}:{c.line}: connection {a}.{y} -> {b}.{u} joins a {source.type} "
                           f"to a {target.type}")
        source_unit, target_unit = _unit(system, a, y, source), _unit(system, b, u, target)
        if (source_unit or "") != (target_unit or ""):
            raise SSPError(f"{path}:{c.line}: connection {a}.{y} -> {b}.{u} joins unit "
                           f"{source_unit!r} to unit {target_unit!r}")
        if (b, u) in driven:
            raise SSPError(f"{path}:{c.line}: input {b}.{u} is driven twice ({driven[(b, u)]} "
                           f"and {a}.{y})")
        driven[(b, u)] = f"{a}.{y}"
    return driven


def _endpoint(system, units, component, connector, connection):
    if component not in units:
        raise SSPError(f"{system.file}:{connection.line}: connection to unknown component "
                       f"{component!r}")
    variable = units[component].variables.get(connector)
    if variable is None:
        raise SSPError(f"{system.file}:{connection.line}: connection to {component}.{connector}: "
                       f"{units[component].source.name} has no variable {connector!r}")
    return variable


def _check_parameter(unit, variable_name, value):
    variable = unit.variables.get(variable_name)
    full_name, origin = f"{unit.name}.{variable_name}", value.origin
    if variable is None:
        raise SSPError(f"{origin}: {full_name} is not a variable of {unit.source.name}")
    if variable.causality != "parameter":
        raise SSPError(f"{origin}: {full_name} is not a parameter (its causality is {variable.causality})")
    if variable.type not in ("Real", "Integer", "Boolean", "String"):
        raise SSPError(f"{origin}: {full_name} is an {variable.type}; "
                       f"only Real, Integer, Boolean and String parameters can be set")
    if not (value.type == variable.type or (value.type == "Real" and variable.type == "Integer"
                                            and float(value.value).is_integer())):
        raise SSPError(f"{origin}: {full_name} is a {variable.type}, the value given is a {value.type}")
    if value.unit and variable.unit and value.unit != variable.unit:
        raise SSPError(f"{origin}: {full_name} is in {variable.unit}, the value given is in {value.unit}")
