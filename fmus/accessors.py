"""The compiled readers and writers behind getReal, getBoolean and setReal.

A host reads and sets the same lists of value references several times per step: each list is
compiled once into one function of the component (``[s.x, s.T[0], s.T[1], *s.W[0:16]]``), whose one
expression costs a fraction of a call per variable. The functions read the component's attributes
by name and array elements by index: a component updates an array in place and keeps its length.
"""
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TypeVar

from fmus.declarations import Declaration, Declaring, NameIndex, elements

V = TypeVar("V")
F = TypeVar("F")
# of a component (a fmus.base.Component: this module is the base's, which imports it)
Reader = Callable[[Declaring], list[V]]                  # a compiled reader: the values of its references
Write = Callable[[Declaring, Sequence[float]], None]     # a compiled writer: sets its variables to the values
Writing = tuple[Write, bool, bool]                         # writer(): (write, parameters, evaluated)

COMPILED = 64          # compiled readers (or writers) kept per instance; a host reading ever new lists
# array elements in a row read and written one by one up to this many, as one slice beyond (measured:
# a slice costs ~90 ns, an element ~7 ns)
SLICED = 12


def reader(declaration: Declaration, variables: dict[int, NameIndex], vrs: Sequence[int]) -> Reader[Any]:
    """The compiled reader of the value references ``vrs`` of ``variables`` (the declaration's
    ``reals`` or ``booleans``): a function of the component returning their values as a list (floats or
    bools), after the on-demand methods that set any of them (a reference that is not there is a KeyError)."""
    read = [variables[vr] for vr in vrs]
    demands = frozenset(declaration.on_demand[name] for name, _ in read if name in declaration.on_demand)
    values = ", ".join(place if count == 1 else f"*{place}" for place, count in _places(read))
    demand = "    if s._pending and not DEMANDS.isdisjoint(s._pending):\n        s._demand(DEMANDS)\n"
    return _compiled(f"def read(s):\n{demand if demands else ''}    return [{values}]\n", "read", DEMANDS=demands)


def writer(declaration: Declaration, vrs: Sequence[int]) -> Writing:
    """``(write, parameters, evaluated)`` for setting the Reals ``vrs``: the compiled writer (a function
    of the component and the values), whether any is a parameter, and whether ``evaluate()`` must run
    again after they are set (an output it sets depends on one of them, or they hold a parameter).
    A reference that is not a Real, or one to an output set on demand, is a KeyError."""
    written = [declaration.reals[vr] for vr in vrs]
    for name, index in written:
        if name in declaration.on_demand:
            full_name = name if index is None else f"{name}[{index + 1}]"
            raise KeyError(f"{full_name} is computed on demand: it cannot be set")
    names = {name for name, _ in written}
    evaluated = any(output not in declaration.on_demand and not names.isdisjoint(inputs)
                    for output, inputs in declaration.dependencies.items())
    parameters = not declaration.real_parameters.isdisjoint(vrs)
    return compiled_writer(written), parameters, evaluated or parameters


def outputs_writer(component: Declaring, names: Sequence[str]) -> Write:
    """The compiled writer of the whole variables ``names`` of ``component``, as a function of one
    sequence of their values in that order."""
    return compiled_writer([(name, index) for name in names for index, _ in elements(component, name)])


def kept(functions: dict[tuple[int, ...], F], vrs: tuple[int, ...], function: F) -> F:
    """``function``, kept as ``functions[vrs]``: at most :data:`COMPILED` are kept, a host reading ever
    new lists of references starts them again."""
    if len(functions) >= COMPILED:
        functions.clear()
    functions[vrs] = function
    return function


def compiled_writer(written: Sequence[NameIndex]) -> Write:
    """A function of a component and a list of values setting ``written`` (``(name, index or None)``
    each) to them in order, arrays in place."""
    lines, position = [], 0
    for place, count in _places(written):
        lines.append(f"    {place} = v[{position}]\n" if count == 1 else
                     f"    {place} = v[{position}:{position + count}]\n")
        position += count
    return _compiled("def write(s, v):\n" + "".join(lines), "write")


def _places(elements: Iterable[NameIndex]) -> list[tuple[str, int]]:
    """``(place, count)``: where the values of ``elements`` live, more than :data:`SLICED` consecutive
    elements of one array as one slice: ``("s.x", 1)``, ``("s.T[1]", 1)``, ``("s.W[0:16]", 16)``."""
    runs: list[list[Any]] = []         # [name, first index or None, count]
    for name, index in elements:
        if index is not None and runs and runs[-1][0] == name and runs[-1][1] is not None \
                and runs[-1][1] + runs[-1][2] == index:
            runs[-1][2] += 1
        else:
            runs.append([name, index, 1])
    places = []
    for name, first, count in runs:
        if first is None:
            places.append((f"s.{name}", 1))
        elif count > SLICED:
            places.append((f"s.{name}[{first}:{first + count}]", count))
        else:
            places.extend((f"s.{name}[{i}]", 1) for i in range(first, first + count))
    return places


def _compiled(source: str, name: str, **namespace: Any) -> Callable[..., Any]:
    # Any: namespace is the source's globals, to which exec() adds the function the source defines
    exec(compile(source, f"<fmus.accessors {name}>", "exec"), namespace)
    return namespace[name]
