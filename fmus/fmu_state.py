"""An FMU state as plain data, and as the JSON bytes of fmi2SerializeFMUstate.

A state holds the time, the life-cycle mode, every variable a host can set and the component's
internal state beyond them (its ``state_attributes``), each a deep copy: a state saved and then
changed by more steps must restore what it held. JSON keeps tuples apart from lists, so that a
restored internal state has the types it was saved with.
"""
import copy
import json
from collections.abc import Mapping
from typing import TypedDict, cast

from pythonfmu.variables import ScalarVariable

Data = object    # plain data: a float, bool, int, str, None, or a list, tuple or dict of them


class FmuState(TypedDict):
    """An FMU state, as :func:`saved` makes it (after JSON, the value references are strings)."""

    time: float
    mode: str
    variables: dict[int, Data] | dict[str, Data]
    internal: dict[str, Data]


def saved(time: float, mode: str, variables: Mapping[int, ScalarVariable], internal: Mapping[str, Data]
          ) -> FmuState:
    """The state of an instance at ``time`` (s) in ``mode`` (a :class:`fmus.base.Mode` value).

    Parameters
    ----------
    time : float
        The instance's time (s).
    mode : str
        The value of its :class:`fmus.base.Mode`.
    variables : mapping
        pythonfmu's variables by value reference; those with a setter are saved.
    internal : mapping
        Attribute name -> value of the internal state to save (empty before the state is built).

    Returns
    -------
    dict
        ``{"time", "mode", "variables": {value reference: value}, "internal": {name: value}}``.
    """
    return {
        "time": time, "mode": mode,
        "variables": {vr: copy.deepcopy(v.getter()) for vr, v in variables.items() if v.setter is not None},
        "internal": {name: copy.deepcopy(value) for name, value in internal.items()},
    }


def restore_variables(variables: Mapping[int, ScalarVariable], state: FmuState) -> None:
    """Set pythonfmu's ``variables`` to the values ``state`` saved (value references as ints or, from
    JSON, as strings)."""
    for vr, value in state["variables"].items():
        variables[int(vr)].setter(copy.deepcopy(value))


def internal(state: FmuState) -> dict[str, Data]:
    """The internal state ``state`` saved, attribute name -> a copy of its value."""
    return {name: copy.deepcopy(value) for name, value in state["internal"].items()}


def to_bytes(state: FmuState) -> bytes:
    """``state`` as JSON bytes (NaN and infinities as JavaScript writes them)."""
    return json.dumps(_tagged(state), allow_nan=True).encode()


def from_bytes(data: bytes) -> FmuState:
    """The state :func:`to_bytes` wrote as ``data``."""
    return cast(FmuState, _untagged(json.loads(data.decode())))


def _tagged(value: Data) -> Data:
    """JSON-ready copy of plain data that keeps tuples apart from lists."""
    if isinstance(value, tuple):
        return {"__tuple__": [_tagged(v) for v in value]}
    if isinstance(value, list):
        return [_tagged(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _tagged(v) for k, v in value.items()}
    return value


def _untagged(value: Data) -> Data:
    if isinstance(value, dict):
        if set(value) == {"__tuple__"}:
            return tuple(_untagged(v) for v in value["__tuple__"])
        return {k: _untagged(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_untagged(v) for v in value]
    return value
