"""Binding a system's parameter values and checking the system against its FMUs' model
descriptions, before anything is instantiated or stepped."""
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from fmpy.model_description import ScalarVariable

from orchestrator.errors import SSPError
from orchestrator.loading import LoadedFMU, load_fmus
from orchestrator.ssp import (
    FMI_TYPES,
    Connection,
    FMIValue,
    ParameterValue,
    StrPath,
    System,
    read_ssd,
    read_ssv,
    typed_value,
    unpacked,
)

ParameterSets = Sequence[StrPath | tuple[str, StrPath]]   # parameter set files, or (component, file)
Bound = Mapping[str, Mapping[str, ParameterValue]]        # {component: {variable: value}}


def check_ssp(ssp: StrPath) -> list[str]:
    """Validate an SSP without stepping it: schemas, components, connections, parameter bindings.

    Returns the warnings (unconnected inputs); raises :class:`SSPError` on the first problem.
    """
    with unpacked(ssp) as folder:
        system = read_ssd(folder)
        fmus = load_fmus(system)
        return check_system(system, fmus, bound_parameters(system, fmus, folder))


def bound_parameters(system: System, fmus: Mapping[str, LoadedFMU], folder: StrPath,
                     extra_sets: ParameterSets = (), overrides: Mapping[str, FMIValue] | None = None
                     ) -> dict[str, dict[str, ParameterValue]]:
    """Parameter values per component: SSD bindings, then ``extra_sets``, then ``overrides``.

    ``extra_sets`` are parameter set files whose names are ``component.variable``, or
    ``(component, file)`` whose names are that component's; a relative file is looked up on disk,
    then in ``folder`` (the SSP's). ``overrides`` are ``component.variable`` -> value (``--set``, a
    sweep's run), each typed as its FMU (``fmus``, :func:`orchestrator.loading.load_fmus`) declares the
    variable, by :func:`override`. A name that is one of the system's settings (:attr:`System.settings`)
    sets every variable it is mapped to.

    Raises
    ------
    SSPError
        A name that is no component's variable, or an override that is not a value of the variable's
        type: before anything is instantiated.
    """
    values = {name: dict(c.parameters) for name, c in system.components.items()}

    def assign(full_name: str, value: ParameterValue) -> None:
        if full_name in system.settings:
            for target in system.settings[full_name]:
                assign(target, ParameterValue(value.type, value.value, value.unit, f"{value.origin} ({full_name})"))
            return
        component, _, variable = full_name.partition(".")
        if component not in values or not variable:
            settings = f" or one of its settings ({', '.join(system.settings)})" if system.settings else ""
            raise SSPError(f"{value.origin}: {full_name!r} does not name a component of system "
                           f"{system.name!r} ({', '.join(values)}) and one of its variables{settings}")
        values[component][variable] = value if value.type is not None else override(fmus[component], variable, value)

    for name, value in system.system_parameters.items():
        assign(name, value)
    for entry in extra_sets:
        component, path = entry if isinstance(entry, tuple) else (None, entry)
        for name, value in read_ssv(_find_file(path, folder)).items():
            assign(name if component is None else f"{component}.{name}", value)
    for name, given in (overrides or {}).items():
        assign(name, ParameterValue(None, given, None, "--set"))
    return values


def override(fmu: LoadedFMU, variable_name: str, value: ParameterValue) -> ParameterValue:
    """``value`` (an override: ``value.type`` None) typed as ``fmu`` declares its parameter
    ``variable_name``: Real, Integer, Boolean or String, from text as FMI and SSV write values or
    from a Python value of the type (:func:`orchestrator.ssp.typed_value`).

    Raises
    ------
    SSPError
        In one message naming the origin, the variable, its type and the value: the variable is no
        settable parameter of ``fmu``, or the value not one of its type.
    """
    variable = _settable(fmu, variable_name, value.origin)
    try:
        typed = typed_value(variable.type, value.value)
    except ValueError as exc:
        article = "an" if variable.type == "Integer" else "a"
        raise SSPError(f"{value.origin}: {fmu.name}.{variable_name} is {article} {variable.type} parameter of "
                       f"{fmu.source.name}; {exc}") from None
    return ParameterValue(variable.type, typed, None, value.origin)


# a value as the FMU declares its type: the model description gives start values as text
TYPED: dict[str, Callable[[FMIValue], FMIValue]] = {
    "Real": float, "Integer": lambda v: int(float(v)), "Enumeration": lambda v: int(float(v)),
    "Boolean": lambda v: str(v).lower() in ("true", "1"), "String": str}


def parameter_values(fmus: Mapping[str, LoadedFMU], parameters: Bound) -> dict[str, dict[str, FMIValue | None]]:
    """``{component: {variable: value}}`` of every parameter of every FMU as a run sets it: the
    value bound by :func:`bound_parameters` (SSD, parameter sets, ``--set``), else the FMU's start
    value; typed as the FMU declares the variable (None where it gives no start value)."""
    values: dict[str, dict[str, FMIValue | None]] = {}
    for name, fmu in fmus.items():
        bound = parameters[name]
        values[name] = {}
        for variable in fmu.variables.values():
            if variable.causality == "parameter":
                value = bound[variable.name].value if variable.name in bound else variable.start
                values[name][variable.name] = None if value is None else TYPED[variable.type](value)
    return values


def _find_file(path: StrPath, folder: StrPath) -> Path:
    for candidate in (Path(path), Path(folder) / path):
        if candidate.is_file():
            return candidate
    raise SSPError(f"{path}: no such parameter set on disk or inside the SSP")


def check_system(system: System, fmus: Mapping[str, LoadedFMU], parameters: Bound) -> list[str]:
    """Check connectors, connections and parameters against the FMUs before anything is stepped.

    Returns the warnings (unconnected inputs, settings whose variables were given different
    values); raises :class:`SSPError` on the first problem, naming the SSD's line or the value's origin.
    """
    _check_connectors(system, fmus)
    driven = _check_connections(system, fmus)
    warnings = []
    for name, fmu in fmus.items():
        for variable in fmu.variables.values():
            if variable.causality == "input" and (name, variable.name) not in driven:
                warnings.append(f"input {name}.{variable.name} is not connected; it keeps its start "
                                f"value {variable.start}")
        for variable_name, value in parameters[name].items():
            _check_parameter(fmu, variable_name, value)
    return warnings + _disagreements(system, parameters)


def _disagreements(system: System, parameters: Bound) -> list[str]:
    """A warning per setting whose variables were given different values (one of them set alone)."""
    warnings = []
    for setting, targets in system.settings.items():
        given: dict[FMIValue, list[str]] = {}
        for target in targets:
            component, _, variable = target.partition(".")
            value = parameters.get(component, {}).get(variable)
            if value is not None:
                given.setdefault(value.value, []).append(f"{target} = {value.value} ({value.origin})")
        if len(given) > 1:
            warnings.append(f"{' but '.join('; '.join(names) for names in given.values())}: these are one "
                            f"setting, {setting}, and disagree; --set {setting}=VALUE changes them together")
    return warnings


def _check_connectors(system: System, fmus: Mapping[str, LoadedFMU]) -> None:
    path = system.file
    for name, component in system.components.items():
        variables = fmus[name].variables
        for connector, spec in component.connectors.items():
            variable = variables.get(connector)
            if variable is None:
                raise SSPError(f"{path}:{spec.line}: component {name!r}: connector {connector!r} "
                               f"is not a variable of {fmus[name].source.name}")
            if spec.kind in ("input", "output") and variable.causality != spec.kind:
                raise SSPError(f"{path}:{spec.line}: connector {name}.{connector} is declared "
                               f"{spec.kind} but the FMU has it as {variable.causality}")
            if spec.type not in (None, variable.type):
                raise SSPError(f"{path}:{spec.line}: connector {name}.{connector} is declared "
                               f"{spec.type} but the FMU has it as {variable.type}")
            if spec.unit and variable.unit and spec.unit != variable.unit:
                raise SSPError(f"{path}:{spec.line}: connector {name}.{connector} is declared in "
                               f"{spec.unit} but the FMU has it in {variable.unit}")


def _unit(system: System, component: str, name: str, variable: ScalarVariable) -> str | None:
    """The unit of a connected variable: the FMU's, else the one its SSD connector declares (an FMU
    from a tool that writes no units, such as plain pythonfmu, takes the SSD's)."""
    connector = system.components[component].connectors.get(name)
    return variable.unit or (connector.unit if connector is not None else None)


def _check_connections(system: System, fmus: Mapping[str, LoadedFMU]) -> dict[tuple[str, str], str]:
    """Returns ``{(component, input): "component.output"}`` of every connected input."""
    path = system.file
    driven: dict[tuple[str, str], str] = {}
    for c in system.connections:
        (a, y), (b, u) = c.start, c.end
        source, target = _endpoint(system, fmus, a, y, c), _endpoint(system, fmus, b, u, c)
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


def _endpoint(system: System, fmus: Mapping[str, LoadedFMU], component: str, connector: str,
              connection: Connection) -> ScalarVariable:
    if component not in fmus:
        raise SSPError(f"{system.file}:{connection.line}: connection to unknown component "
                       f"{component!r}")
    variable = fmus[component].variables.get(connector)
    if variable is None:
        raise SSPError(f"{system.file}:{connection.line}: connection to {component}.{connector}: "
                       f"{fmus[component].source.name} has no variable {connector!r}")
    return variable


def _settable(fmu: LoadedFMU, variable_name: str, origin: str) -> ScalarVariable:
    """The variable ``variable_name`` of ``fmu`` if a value can be given to it: a parameter of one of
    :data:`orchestrator.ssp.FMI_TYPES`; raises :class:`SSPError` naming ``origin`` otherwise."""
    variable = fmu.variables.get(variable_name)
    full_name = f"{fmu.name}.{variable_name}"
    if variable is None:
        raise SSPError(f"{origin}: {full_name} is not a variable of {fmu.source.name}")
    if variable.causality != "parameter":
        raise SSPError(f"{origin}: {full_name} is not a parameter (its causality is {variable.causality})")
    if variable.type not in FMI_TYPES:
        raise SSPError(f"{origin}: {full_name} is an {variable.type}; "
                       f"only Real, Integer, Boolean and String parameters can be set")
    return variable


def _check_parameter(fmu: LoadedFMU, variable_name: str, value: ParameterValue) -> None:
    variable = _settable(fmu, variable_name, value.origin)
    full_name, origin = f"{fmu.name}.{variable_name}", value.origin
    if not (value.type == variable.type or (value.type == "Real" and variable.type == "Integer"
                                            and float(value.value).is_integer())):
        raise SSPError(f"{origin}: {full_name} is a {variable.type}, the value given is a {value.type}")
    if value.unit and variable.unit and value.unit != variable.unit:
        raise SSPError(f"{origin}: {full_name} is in {variable.unit}, the value given is in {value.unit}")
