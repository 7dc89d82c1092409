"""The exchange plan: what is read, set and recorded at each communication point, in which order
(the feedthrough levels), and the exchange that carries it out with few FMI calls.

Each FMU's Real outputs are read into one array, the connected ones first: a read of only the
connected outputs leaves the others unevaluated, which matters when an output is costly and its
inputs are about to change (the plant's tensions).
"""
import ctypes
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Boolean, fmi2Real, fmi2ValueReference
from fmpy.model_description import ModelDescription, ScalarVariable

from orchestrator.errors import SSPError
from orchestrator.loading import Unit
from orchestrator.ssp import Connection, Endpoint, System


# -- the plan -------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Outputs:
    """One FMU's outputs in the order they are read and recorded: Real ones, then Boolean ones."""
    real: list[ScalarVariable]          # the connected ones first
    n_connected: int                    # how many of ``real`` are connected
    boolean: list[ScalarVariable]


def recorded_outputs(system: System, units: Mapping[str, Unit]) -> dict[str, Outputs]:
    """The outputs of every FMU, in the order of the result's columns after ``time``."""
    connected = {c.start for c in system.connections}
    outputs = {}
    for name, unit in units.items():
        real = [v for v in unit.variables.values() if v.causality == "output" and v.type == "Real"]
        first = [v for v in real if (name, v.name) in connected]
        outputs[name] = Outputs(real=first + [v for v in real if (name, v.name) not in connected],
                                n_connected=len(first),
                                boolean=[v for v in unit.variables.values()
                                         if v.causality == "output" and v.type == "Boolean"])
    return outputs


def direct_feedthrough(descriptions: Mapping[str, ModelDescription]) -> dict[Endpoint, list[Endpoint]]:
    """The inputs each output depends on directly: its model description's ``dependencies``, and
    every input of its FMU where none are given."""
    feedthrough = {}
    for name, description in descriptions.items():
        inputs = [v.name for v in description.modelVariables if v.causality == "input"]
        for unknown in description.outputs:
            deps = inputs if unknown.dependencies is None else [v.name for v in unknown.dependencies]
            feedthrough[Endpoint(name, unknown.variable.name)] = [Endpoint(name, d) for d in deps]
    return feedthrough


def feedthrough_levels(system: System, feedthrough: Mapping[Endpoint, list[Endpoint]]) -> list[list[Connection]]:
    """The connections of ``system`` grouped into levels along the feedthrough chains.

    A connection is in level ``k`` when its output depends (``feedthrough``, see
    :func:`direct_feedthrough`) on inputs of levels below ``k`` only: once the levels below are
    set, its output is up to date. Within a level the connections keep the order of a depth-first
    walk from the SSD's connections.

    Raises
    ------
    SSPError
        The connections form an algebraic loop; the message names its inputs and outputs.
    """
    feeds = {c.end: c for c in system.connections}
    level = {}

    def level_of(target, path):
        if target in level:
            return level[target]
        if target in path:
            raise SSPError(f"{system.file}: algebraic loop {_loop(path[path.index(target):], feeds)}: each "
                           f"output depends directly on the input before it, so no input can be set first")
        upstream = [level_of(d, path + (target,)) for d in feedthrough.get(feeds[target].start, []) if d in feeds]
        level[target] = 1 + max(upstream, default=-1)
        return level[target]

    for target in feeds:
        level_of(target, ())
    levels = [[] for _ in range(1 + max(level.values(), default=-1))]
    for target, k in level.items():
        levels[k].append(feeds[target])
    return levels


def _loop(inputs, feeds):
    """``a.u -> a.y -> b.v -> b.z -> a.u``: the loop of ``inputs``, each of which waits for the next
    one (the output feeding it depends on that one), written in the direction the values go."""
    chain = [inputs[0]]
    for target in reversed(inputs):
        chain += [feeds[target].start, target]
    return " -> ".join(".".join(endpoint) for endpoint in chain)


# -- the exchange ---------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class _Part:
    """One FMU's side of the exchange: its FMI functions, and its outputs' buffers and columns."""
    unit: Unit
    component: object                   # the fmi2Component handle
    get_real: Callable
    get_bool: Callable
    set_real: Callable
    real_vr: ctypes.Array
    n_real: int
    n_connected: int                    # the first ``n_connected`` Real outputs are the connected ones
    real: ctypes.Array                  # the Real outputs as last read
    bool_vr: ctypes.Array
    n_bool: int
    bool: ctypes.Array
    columns: slice                      # of a result row: the Real outputs ...
    bool_columns: slice                 # ... and the Boolean ones
    position: dict[str, int]            # Real output name -> its index in ``real``
    view: np.ndarray | None             # ``real`` as a numpy array, None without Real outputs
    bool_view: np.ndarray | None


@dataclass(frozen=True, slots=True)
class _InputSet:
    """The inputs of one FMU that one level sets, in one FMI call, from the outputs feeding them."""
    target: int                         # the FMU's index in the exchange's parts
    reads: list[tuple[int, bool]]       # (source FMU, read all its outputs) to read first if not up to date
    sources: list[tuple[ctypes.Array, int]]   # per input: its source FMU's Real outputs, and the position
    vrs: ctypes.Array
    n: int
    values: ctypes.Array


def _part(unit, outputs, column):
    """The exchange's part for ``unit``, whose outputs take the result's columns from ``column`` on."""
    real_vr = [v.valueReference for v in outputs.real]
    bool_vr = [v.valueReference for v in outputs.boolean]
    real, booleans = (fmi2Real * len(real_vr))(), (fmi2Boolean * len(bool_vr))()
    end = column + len(real_vr)
    return _Part(unit=unit, component=unit.slave.component, get_real=unit.slave.dll.fmi2GetReal,
                 get_bool=unit.slave.dll.fmi2GetBoolean, set_real=unit.slave.dll.fmi2SetReal,
                 real_vr=(fmi2ValueReference * len(real_vr))(*real_vr), n_real=len(real_vr),
                 n_connected=outputs.n_connected, real=real,
                 bool_vr=(fmi2ValueReference * len(bool_vr))(*bool_vr), n_bool=len(bool_vr), bool=booleans,
                 columns=slice(column, end), bool_columns=slice(end, end + len(bool_vr)),
                 position={v.name: i for i, v in enumerate(outputs.real)},
                 view=np.frombuffer(real, dtype=np.float64) if real_vr else None,
                 bool_view=np.frombuffer(booleans, dtype=np.int32) if bool_vr else None)


def _input_sets(levels, units, parts, index):
    """Per level, the :class:`_InputSet` of every FMU whose inputs that level sets."""
    last_set = {}                       # FMU -> the last level that sets one of its inputs
    for k, connections in enumerate(levels):
        for c in connections:
            last_set[index[c.end.component]] = k
    plan = []
    for k, connections in enumerate(levels):
        by_target = {}
        for c in connections:
            by_target.setdefault(c.end.component, []).append(c)
        sets = []
        for target, items in by_target.items():
            vrs = [units[target].variables[c.end.connector].valueReference for c in items]
            sources = [parts[index[c.start.component]] for c in items]
            # a source read after its last input set is read whole: it will not change again
            reads = sorted({(index[c.start.component], last_set.get(index[c.start.component], -1) < k)
                            for c in items})
            sets.append(_InputSet(target=index[target], reads=reads,
                                  sources=[(p.real, p.position[c.start.connector]) for p, c in zip(sources, items)],
                                  vrs=(fmi2ValueReference * len(vrs))(*vrs), n=len(vrs),
                                  values=(fmi2Real * len(vrs))()))
        plan.append(sets)
    return plan


class Exchange:
    """Moves values along the connections at one communication point, with few FMI calls.

    Parameters
    ----------
    units : dict
        The instantiated FMUs, in the order of ``outputs``' columns.
    outputs : dict
        :func:`recorded_outputs`.
    levels : list
        :func:`feedthrough_levels`.
    data : numpy array
        The result, one row per communication point: column 0 the time, then ``outputs``.
    """

    def __init__(self, units, outputs, levels, data):
        self.data, self.failed_unit = data, None
        self.parts = []
        column = 1
        for name, unit in units.items():
            self.parts.append(_part(unit, outputs[name], column))
            column = self.parts[-1].bool_columns.stop
        self.levels = _input_sets(levels, units, self.parts, {name: i for i, name in enumerate(units)})
        self.whole = [False] * len(self.parts)      # all outputs read since the last change
        self.connected = [False] * len(self.parts)  # the connected outputs read since the last change

    def _get(self, i, whole=True):
        p = self.parts[i]
        n = p.n_real if whole else p.n_connected
        if n and p.get_real(p.component, p.real_vr, n, p.real) != 0:
            self.failed_unit = p.unit
            raise FMICallException("fmi2GetReal", 3)
        if whole and p.n_bool and p.get_bool(p.component, p.bool_vr, p.n_bool, p.bool) != 0:
            self.failed_unit = p.unit
            raise FMICallException("fmi2GetBoolean", 3)
        self.connected[i] = True
        self.whole[i] = whole or (p.n_connected == p.n_real and not p.n_bool)

    def _set(self, inputs):
        values = inputs.values
        for j, (array, position) in enumerate(inputs.sources):
            values[j] = array[position]
        p = self.parts[inputs.target]
        if p.set_real(p.component, inputs.vrs, inputs.n, values) != 0:
            self.failed_unit = p.unit
            raise FMICallException("fmi2SetReal", 3)
        self.whole[inputs.target] = self.connected[inputs.target] = False

    def _record(self, k):
        row = self.data[k]
        for p in self.parts:
            if p.view is not None:
                row[p.columns] = p.view
            if p.bool_view is not None:
                row[p.bool_columns] = p.bool_view

    def ordered(self, k=0):
        """Set inputs level by level, then read whatever changed since, and record."""
        whole, connected = self.whole, self.connected
        for i in range(len(whole)):
            whole[i] = connected[i] = False
        for sets in self.levels:
            for inputs in sets:
                for i, read_whole in inputs.reads:
                    if not connected[i]:
                        self._get(i, read_whole)
                self._set(inputs)
        for i in range(len(whole)):
            if not whole[i]:
                self._get(i)
        self._record(k)

    def jacobi(self, k):
        """Read every output, record, then set every input from what was read."""
        for i in range(len(self.parts)):
            self._get(i)
        self._record(k)
        for sets in self.levels:
            for inputs in sets:
                self._set(inputs)
