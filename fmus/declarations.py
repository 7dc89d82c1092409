"""The declaration calls of a component, what they record, and the parameter checks it implies.

A component declares its variables in ``__init__``, in the order they appear in
``modelDescription.xml``, by the methods of :class:`Declaring` (which :class:`fmus.base.Component`
derives from). Each call makes the variable an attribute of the component holding its start value
(a list start value declares an array ``name[1]`` ... ``name[n]``, held by that list, which the
component updates in place), registers it with pythonfmu, and records in the component's
:class:`Declaration` what pythonfmu does not keep: units, bounds, choices, output dependencies, the
on-demand methods.
"""
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, String

from fmus.errors import ParameterError
from fmus.model_description import UNITS

NameIndex = tuple[str, int | None]         # (base name, index or None) of one element of a variable
Start = float | list[float] | tuple[float, ...]   # a Real's start value: an array's as a list or tuple
Flags = bool | list[bool] | tuple[bool, ...]       # a Boolean's, the same


@dataclass
class Declaration:
    """What a component declared beyond pythonfmu's variables (names: a variable's base name, the
    attribute holding it; full names: ``name`` or ``name[i]``; value references as pythonfmu gives them)."""

    # full name of a Real -> (unit, min or None, max or None)
    attributes: dict[str, tuple[str, float | None, float | None]] = field(default_factory=dict)
    # output or flag name -> tuple of input names
    dependencies: dict[str, tuple[str, ...]] = field(default_factory=dict)
    # (name, min, max, strict) of each Real parameter
    bounds: list[tuple[str, float | None, float | None, bool]] = field(default_factory=list)
    # (name, allowed values) of each String parameter
    choices: list[tuple[str, tuple[str, ...]]] = field(default_factory=list)
    reals: dict[int, NameIndex] = field(default_factory=dict)      # value reference -> (name, index or None) of a Real
    booleans: dict[int, NameIndex] = field(default_factory=dict)   # the same of a Boolean
    real_parameters: set[int] = field(default_factory=set)     # value references of the Real parameters (all fixed)
    on_demand: dict[str, int] = field(default_factory=dict)   # output name -> index of its method in Declaring._demands


class Declaring:
    """The declaration calls; a component's :class:`Declaration` is ``self.declaration``."""

    def __init__(self, **kwargs: Any) -> None:   # pythonfmu's, passed on along the MRO to its Fmi2Slave
        super().__init__(**kwargs)
        self.declaration = Declaration()
        self._demands: list[Callable[[], None]] = []    # the on-demand methods, each once
        self._every_demand: frozenset[int] = frozenset()    # their indices

    def parameter(self, name: str, start: Start, unit: str, description: str,
                  minimum: float | None = None, maximum: float | None = None, strict: bool = False) -> None:
        """Declare a fixed Real parameter (a list ``start`` declares ``name[1]`` ... ``name[n]``).

        ``minimum``/``maximum`` are inclusive bounds checked at initialization, ``strict`` makes the
        minimum exclusive (a mass must be > 0).
        """
        self._declare(name, start, unit, description, Fmi2Causality.parameter, Fmi2Variability.fixed,
                      minimum, maximum)
        self.declaration.bounds.append((name, minimum, maximum, strict))

    def integer_parameter(self, name: str, start: int, description: str) -> None:
        """Declare a fixed Integer parameter (a count); ``initialize()`` checks its range."""
        self._fixed(Integer, name, int(start), description)

    def boolean_parameter(self, name: str, start: bool, description: str) -> None:
        """Declare a fixed Boolean parameter (a switch)."""
        self._fixed(Boolean, name, bool(start), description)

    def choice_parameter(self, name: str, start: str, choices: Sequence[str], description: str) -> None:
        """Declare a fixed String parameter that must be one of ``choices``, checked at initialization."""
        self._fixed(String, name, start, description)
        self.declaration.choices.append((name, tuple(choices)))

    def input(self, name: str, start: Start, unit: str, description: str) -> None:
        """Declare a continuous Real input (a list ``start`` declares an array)."""
        self._declare(name, start, unit, description, Fmi2Causality.input, Fmi2Variability.continuous)

    def output(self, name: str, start: Start, unit: str | Sequence[str], description: str,
               depends_on: Sequence[str] = (), on_demand: Callable[[], None] | None = None) -> None:
        """Declare a Real output; ``depends_on`` names the inputs it has direct feedthrough from. An
        array may give a ``unit`` per element (a wrench: ``("N", "N", "N.m")``).

        ``on_demand``, a method that sets this output (and every other declared with the same
        method), runs when a host first reads one of them after ``evaluate()``, instead of
        ``evaluate()`` setting them: outputs that nobody reads cost nothing.
        """
        self._declare(name, start, unit, description, Fmi2Causality.output, Fmi2Variability.continuous,
                      on_demand=on_demand)
        self.declaration.dependencies[name] = tuple(depends_on)

    def flag(self, name: str, start: Flags, description: str, depends_on: Sequence[str] = (),
             on_demand: Callable[[], None] | None = None) -> None:
        """Declare a Boolean output (a list ``start`` declares an array); ``depends_on`` and
        ``on_demand`` as for outputs."""
        setattr(self, name, list(start) if isinstance(start, (list, tuple)) else bool(start))
        self._demanded_by(name, on_demand)
        array = getattr(self, name)
        for index, full_name in elements(self, name):
            getter = None if index is None else (lambda index=index: array[index])
            self.declaration.booleans[self._register(Boolean(
                full_name, causality=Fmi2Causality.output, getter=getter, variability=Fmi2Variability.discrete,
                description=description))] = (name, index)
        self.declaration.dependencies[name] = tuple(depends_on)

    def _fixed(self, kind: type, name: str, start: int | bool | str, description: str) -> None:
        setattr(self, name, start)
        vr = self._register(kind(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                 description=description))
        if kind is Boolean:
            self.declaration.booleans[vr] = (name, None)

    def _declare(self, name: str, start: Start, unit: str | Sequence[str], description: str,
                 causality: Fmi2Causality, variability: Fmi2Variability, minimum: float | None = None,
                 maximum: float | None = None, on_demand: Callable[[], None] | None = None) -> None:
        setattr(self, name, list(start) if isinstance(start, (list, tuple)) else float(start))
        declared = elements(self, name)
        units = [unit] * len(declared) if isinstance(unit, str) else list(unit)
        if len(units) != len(declared) or not set(units) <= UNITS.keys():
            raise KeyError(f"{name}: units {units} must be one per element ({len(declared)}), each in "
                           f"fmus.model_description.UNITS")
        self._demanded_by(name, on_demand)
        for (index, full_name), unit in zip(declared, units):
            self.declaration.attributes[full_name] = (unit, minimum, maximum)
            getter, setter = self._accessors(name, index)
            vr = self._register(Real(full_name, causality=causality, variability=variability,
                                     description=description, getter=getter, setter=setter))
            self.declaration.reals[vr] = (name, index)
            if causality == Fmi2Causality.parameter:
                self.declaration.real_parameters.add(vr)

    def _register(self, variable):
        self.register_variable(variable)
        return variable.value_reference

    def _demanded_by(self, name: str, method: Callable[[], None] | None) -> None:
        if not name.isidentifier():
            raise ValueError(f"{name!r} is not a Python identifier: a variable's base name is an attribute")
        if method is not None:
            if method not in self._demands:
                self._demands.append(method)
                self._every_demand = frozenset(range(len(self._demands)))
            self.declaration.on_demand[name] = self._demands.index(method)

    def _accessors(self, name: str, index: int | None
                   ) -> tuple[Callable[[], float], Callable[[float], None] | None]:
        """pythonfmu's getter and setter of ``name`` (element ``index``); no setter for an output set on demand."""
        demanded = name in self.declaration.on_demand
        if index is None:
            return (lambda: getattr(self, name)), None if demanded else (lambda v: setattr(self, name, float(v)))
        array = getattr(self, name)
        return (lambda: array[index]), None if demanded else (lambda v: array.__setitem__(index, float(v)))


def elements(component: Declaring, name: str) -> list[tuple[int | None, str]]:
    """``[(index or None, full name)]`` of the variable ``name`` of ``component``: one per array element."""
    value = getattr(component, name)
    if isinstance(value, list):
        return [(i, f"{name}[{i + 1}]") for i in range(len(value))]
    return [(None, name)]


def unit_suffix(declaration: Declaration, name: str) -> str:
    """`` kg`` after a value of the Real ``name`` (a full name; nothing for a dimensionless one)."""
    unit = declaration.attributes[name][0]
    return "" if unit == "1" else f" {unit}"


def check_parameters(component: Declaring, declaration: Declaration) -> None:
    """Refuse the parameters of ``component`` outside the bounds and choices ``declaration`` holds:
    :class:`~fmus.errors.ParameterError` naming the first, its value and unit, and what it must be."""
    for name, minimum, maximum, strict in declaration.bounds:
        value = getattr(component, name)
        for index, full_name in elements(component, name):
            v = value if index is None else value[index]
            unit = unit_suffix(declaration, full_name)
            if not math.isfinite(v):
                raise ParameterError(f"parameter {full_name} = {v}{unit} is not finite")
            if minimum is not None and (v <= minimum if strict else v < minimum):
                raise ParameterError(f"parameter {full_name} = {v:g}{unit} must be "
                                     f"{'>' if strict else '>='} {minimum:g}")
            if maximum is not None and v > maximum:
                raise ParameterError(f"parameter {full_name} = {v:g}{unit} must be <= {maximum:g}")
    for name, choices in declaration.choices:
        value = getattr(component, name)
        if value not in choices:
            raise ParameterError(f"parameter {name} = {value!r} must be one of {', '.join(map(repr, choices))}")
