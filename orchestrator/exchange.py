"""The exchange plan: what is read, set and recorded at each communication point, in which order
(the feedthrough levels), and the exchange that carries it out in few FMI calls.

A plan is a list of FMI reads and writes at numbered points of one communication point: the
reads of a point come before its writes. The ordered scheme's plan (:func:`ordered_plan`) reads
each output once, as soon as every input it depends on is set, in as few reads per FMU as the
feedthrough chains allow, and sets each FMU's inputs in as few writes as its outputs allow; the
Jacobi plan (:func:`jacobi_plan`) reads every output, then sets every input: per FMU one read of
each type and one write. Every output is recorded, Boolean ones included, so each FMU with
Boolean outputs is read once by getBoolean. :class:`Exchange` carries a plan out on
preallocated ctypes arrays: the Real outputs are read straight into the row the result records. It
steps blocks of communication points in C (:mod:`orchestrator.master`), or in Python where that
cannot be compiled: the same calls in the same order.
"""
import _ctypes
import ctypes
import itertools
import operator
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from fmpy.fmi2 import fmi2Boolean, fmi2Real, fmi2ValueReference
from fmpy.model_description import ModelDescription, ScalarVariable
from numpy.typing import NDArray

from orchestrator import master
from orchestrator.errors import SSPError
from orchestrator.loading import LoadedFMU
from orchestrator.ssp import Connection, Endpoint, System


# -- the plan -------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Outputs:
    """One FMU's outputs in the order they are read and recorded: Real ones, then Boolean ones."""
    real: list[ScalarVariable]          # the connected ones first
    boolean: list[ScalarVariable]


def recorded_outputs(system: System, fmus: Mapping[str, LoadedFMU]) -> dict[str, Outputs]:
    """The outputs of every FMU, in the order of the result's columns after ``time``."""
    connected = {c.start for c in system.connections}
    outputs: dict[str, Outputs] = {}
    for name, fmu in fmus.items():
        real = [v for v in fmu.variables.values() if v.causality == "output" and v.type == "Real"]
        first = [v for v in real if (name, v.name) in connected]
        outputs[name] = Outputs(real=first + [v for v in real if (name, v.name) not in connected],
                                boolean=[v for v in fmu.variables.values()
                                         if v.causality == "output" and v.type == "Boolean"])
    return outputs


def direct_feedthrough(descriptions: Mapping[str, ModelDescription]) -> dict[Endpoint, list[Endpoint]]:
    """The inputs each output depends on directly: its model description's ``dependencies``, and
    every input of its FMU where none are given."""
    feedthrough: dict[Endpoint, list[Endpoint]] = {}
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
    level: dict[Endpoint, int] = {}

    def level_of(target: Endpoint, path: tuple[Endpoint, ...]) -> int:
        if target in level:
            return level[target]
        if target in path:
            raise SSPError(f"{system.file}: algebraic loop {_loop(path[path.index(target):], feeds)}: each "
                           f"output depends directly on the input before it, so no input can be set first")
        upstream = [level_of(d, (*path, target)) for d in feedthrough.get(feeds[target].start, []) if d in feeds]
        level[target] = 1 + max(upstream, default=-1)
        return level[target]

    for target in feeds:
        level_of(target, ())
    levels: list[list[Connection]] = [[] for _ in range(1 + max(level.values(), default=-1))]
    for target, k in level.items():
        levels[k].append(feeds[target])
    return levels


def _loop(inputs: Sequence[Endpoint], feeds: Mapping[Endpoint, Connection]) -> str:
    """``a.u -> a.y -> b.v -> b.z -> a.u``: the loop of ``inputs``, each of which waits for the next
    one (the output feeding it depends on that one), written in the direction the values go."""
    chain = [inputs[0]]
    for target in reversed(inputs):
        chain += [feeds[target].start, target]
    return " -> ".join(".".join(endpoint) for endpoint in chain)


@dataclass(frozen=True, slots=True)
class Read:
    """One FMI read (getReal or getBoolean) of outputs of one FMU, at ``point``."""
    point: int
    component: str
    type: str                           # "Real" or "Boolean"
    outputs: tuple[str, ...]            # in the order of the result's columns


@dataclass(frozen=True, slots=True)
class Write:
    """One FMI write (setReal or setBoolean) of inputs of one FMU, after the reads of ``point``."""
    point: int
    component: str
    type: str
    connections: tuple[Connection, ...]


def jacobi_plan(system: System, outputs: Mapping[str, Outputs], types: Mapping[Endpoint, str]) -> list[Read | Write]:
    """Every output read, then every input set from what was read: per FMU one read of each type
    of output it has and one write of each type of input connected."""
    plan = [Read(0, name, kind, tuple(v.name for v in variables)) for name, o in outputs.items()
            for kind, variables in (("Real", o.real), ("Boolean", o.boolean)) if variables]
    return plan + _writes(system, {c.end: 0 for c in system.connections}, types)


def ordered_plan(system: System, outputs: Mapping[str, Outputs], feedthrough: Mapping[Endpoint, list[Endpoint]],
                 levels: list[list[Connection]], types: Mapping[Endpoint, str]) -> list[Read | Write]:
    """The reads and writes of the ordered scheme: each input set once the outputs it is wired to
    are up to date, each output read once the inputs it depends on are set.

    Points ``0 .. len(levels)``: an input starts in the write of its feedthrough level (``levels``,
    :func:`feedthrough_levels`); an FMU's write is merged into its next one while none of its
    outputs that depend on the inputs moved is needed in between (an FMU whose outputs do not
    depend on its inputs is written once, last). Each output may then be read from the point after
    its inputs are set up to the first write it feeds (the last point for what is only recorded):
    the fewest reads per FMU and type that cover those intervals, each output in the latest read
    it may be in.
    """
    final = len(levels)
    position = {c.end: k for k, level in enumerate(levels) for c in level}
    feeds: dict[Endpoint, list[Endpoint]] = {}
    for c in system.connections:
        feeds.setdefault(c.start, []).append(c.end)
    recorded = {name: [(kind, v.name) for kind, variables in (("Real", o.real), ("Boolean", o.boolean))
                       for v in variables] for name, o in outputs.items()}

    def inputs_of(output: Endpoint) -> list[Endpoint]:               # the connected inputs it depends on
        return [d for d in feedthrough.get(output, []) if d in position]

    def needed(output: Endpoint) -> int:
        return min([position[u] for u in feeds.get(output, [])], default=final)

    merged = True
    while merged:                        # a merge can only delay what an output is needed for: repeat
        merged = False
        for name in recorded:
            points = sorted({k for u, k in position.items() if u.component == name})
            for early, late in itertools.pairwise(points):
                moved = {u for u, k in position.items() if u.component == name and k == early}
                if all(not early < needed(Endpoint(name, y)) <= late for _, y in recorded[name]
                       if moved.intersection(inputs_of(Endpoint(name, y)))):
                    position.update(dict.fromkeys(moved, late))
                    merged = True
                    break
    plan: list[Read | Write] = []
    for name, variables in recorded.items():
        for kind in ("Real", "Boolean"):
            spans = [(1 + max((position[u] for u in inputs_of(Endpoint(name, y))), default=-1),
                      needed(Endpoint(name, y)), y) for k, y in variables if k == kind]
            points = []
            for ready, need, _ in sorted(spans, key=lambda span: span[1]):
                if not any(ready <= p <= need for p in points):
                    points.append(need)
            # each output in the latest read it may be in: what is only recorded goes with the last
            at = {y: max(p for p in points if ready <= p <= need) for ready, need, y in spans}
            plan += [Read(p, name, kind, tuple(y for _, _, y in spans if at[y] == p)) for p in points]
    return plan + _writes(system, position, types)


def _writes(system: System, position: Mapping[Endpoint, int], types: Mapping[Endpoint, str]) -> list[Write]:
    """One :class:`Write` per FMU, point and type of the inputs ``position`` places there."""
    writes: dict[tuple[int, str, str], list[Connection]] = {}
    for c in system.connections:
        writes.setdefault((position[c.end], c.end.component, types[c.end]), []).append(c)
    return [Write(point, name, kind, tuple(connections)) for (point, name, kind), connections in writes.items()]


def connector_types(system: System, fmus: Mapping[str, LoadedFMU]) -> dict[Endpoint, str]:
    """The type of every connected variable, ``Real`` or ``Boolean``.

    Raises
    ------
    SSPError
        A connection joins variables of another type: the master exchanges Real and Boolean values only.
    """
    types: dict[Endpoint, str] = {}
    for c in system.connections:
        for end in (c.start, c.end):
            types[end] = fmus[end.component].variables[end.connector].type
        if types[c.end] not in _KINDS:
            raise SSPError(f"{system.file}:{c.line}: connection {'.'.join(c.start)} -> {'.'.join(c.end)} joins "
                           f"{types[c.end]} variables: the master exchanges Real and Boolean values only")
    return types


# -- the exchange ---------------------------------------------------------------------------------
_KINDS = {"Real": (fmi2Real, np.float64, "fmi2GetReal", "fmi2SetReal"),
          "Boolean": (fmi2Boolean, np.int32, "fmi2GetBoolean", "fmi2SetBoolean")}
# a step of an exchange's program: (function, its arguments, the FMU called or None for a copy, FMI function name)
Instruction = tuple[Callable[..., int | None], tuple[object, ...], LoadedFMU | None, str | None]
Buffer = tuple["ctypes.Array[Any]", NDArray[Any]]    # a ctypes array and a numpy view of its memory
_COPIES = {(np.dtype(np.float64), np.dtype(np.float64)): master.COPY_REAL,     # (destination, source) dtypes
           (np.dtype(np.int32), np.dtype(np.int32)): master.COPY_BOOLEAN,
           (np.dtype(np.float64), np.dtype(np.int32)): master.BOOLEAN_TO_REAL}


class CallFailed(Exception):
    """An FMI call of the loop did not return fmi2OK: ``fmu``'s ``function`` (``fmi2GetReal``, ...,
    ``doStep``) at communication point ``k`` (of the exchange, or the one the step went from)."""

    def __init__(self, fmu: LoadedFMU, function: str, k: int) -> None:
        super().__init__(f"{fmu.name}: {function} at communication point {k} failed")
        self.fmu, self.function, self.k = fmu, function, k


def fmi_functions(fmu: LoadedFMU) -> dict[str, _ctypes.CFuncPtr]:
    """``unit``'s FMI functions the loop calls, without declared argument types: the loop passes
    ctypes objects of the exact types (fmpy's declared types cost ~1 us more a call to convert).

    They keep the interpreter lock over the call: a pythonfmu FMU takes it at once, where releasing
    it first would cost two handovers of the lock per call.
    """
    library = ctypes.PyDLL(fmu.instance.dll._name, handle=fmu.instance.dll._handle)
    return {name: library[name] for name in ("fmi2GetReal", "fmi2GetBoolean", "fmi2SetReal", "fmi2SetBoolean",
                                             "fmi2DoStep")}


class Exchange:
    """Carries out plans at each communication point: reads, writes and the result's row.

    Parameters
    ----------
    fmus : dict
        The instantiated FMUs, in the order of ``outputs``' columns.
    outputs : dict
        :func:`recorded_outputs`.
    plans : dict
        Scheme name -> plan (:func:`ordered_plan`, :func:`jacobi_plan`).
    data : numpy array
        The result, one row per communication point: column 0 the time, then ``outputs``.

    Attributes
    ----------
    steps : list
        ``(fmi2DoStep, component handle, fmu)`` per FMU, for the loop's doStep calls.
    compiled : bool
        Whether :meth:`run` steps in C (:mod:`orchestrator.master`): its library compiled, and every
        function the loop calls a C function (ctypes'; not a Python wrapper of one).
    """

    def __init__(self, fmus: Mapping[str, LoadedFMU], outputs: Mapping[str, Outputs],
                 plans: Mapping[str, Sequence[Read | Write]], data: NDArray[np.float64]) -> None:
        if not data.flags.c_contiguous:
            raise ValueError("the result's array must be C-contiguous: the compiled loop writes its rows")
        self.rows = data
        self.row = (fmi2Real * data.shape[1])()       # this point's time and outputs, as recorded
        self._row = np.frombuffer(self.row, dtype=np.float64)
        self._column: dict[Endpoint, int] = {}
        for name, o in outputs.items():
            for v in o.real + o.boolean:
                self._column[Endpoint(name, v.name)] = 1 + len(self._column)
        self._fmus = fmus
        self._functions = {name: fmi_functions(fmu) for name, fmu in fmus.items()}
        self._handles = {name: ctypes.c_void_p(fmu.instance.component) for name, fmu in fmus.items()}
        self.steps = [(self._functions[name]["fmi2DoStep"], self._handles[name], fmu) for name, fmu in fmus.items()]
        self._programs = {scheme: self._program(plan) for scheme, plan in plans.items()}
        self._library = master.library()
        compiled = {scheme: _compiled(program) for scheme, program in self._programs.items()}
        self._steppers = (master.Stepper * len(self.steps))(
            *(master.Stepper(_address(do_step), handle.value) for do_step, handle, _ in self.steps))
        self.compiled = self._library is not None and all(isinstance(f, _ctypes.CFuncPtr) for f, _, _ in self.steps) \
            and all(program is not None for program in compiled.values())
        self._compiled = {scheme: program for scheme, program in compiled.items() if program is not None}
        self._at = ctypes.c_long(0)

    def _program(self, plan: Sequence[Read | Write]) -> list[Instruction]:
        """The plan as ``(function, arguments, fmu or None, FMI function name)``: FMI calls, which
        return a status (0 when it succeeded), and copies between arrays, which return None. A copy
        is ``view[...] = view`` between views made here: ~0.1 us a step, where an index array or a
        slice made per step costs 0.3-0.6 us."""
        program: list[Instruction] = []
        buffers: list[Buffer] = [(self.row, self._row)]
        values: dict[Endpoint, tuple[int, int]] = {}   # output -> (its buffer's index, its index there)
        for point in sorted({item.point for item in plan}):
            for read in [i for i in plan if i.point == point and isinstance(i, Read)]:
                program += self._read(read, buffers, values)
            for write in [i for i in plan if i.point == point and isinstance(i, Write)]:
                program += self._write(write, buffers, values)
        return program

    def _read(self, read: Read, buffers: list[Buffer], values: dict[Endpoint, tuple[int, int]]) -> list[Instruction]:
        ctype, dtype, get, _ = _KINDS[read.type]
        fmu, n = self._fmus[read.component], len(read.outputs)
        columns = [self._column[Endpoint(read.component, y)] for y in read.outputs]
        copies: list[Instruction] = []
        if read.type == "Real" and columns == list(range(columns[0], columns[0] + n)):
            which, first = 0, columns[0]                              # read into the row itself
        else:
            buffer = (ctype * n)()
            which, first = len(buffers), 0
            buffers.append((buffer, np.frombuffer(buffer, dtype=dtype)))
            copies = _copies(self._row, buffers[which][1], zip(columns, range(n)))
        buffer = buffers[which][0]
        for i, y in enumerate(read.outputs):
            values[Endpoint(read.component, y)] = which, first + i
        vrs = (fmi2ValueReference * n)(*(fmu.variables[y].valueReference for y in read.outputs))
        call: Instruction = (self._functions[read.component][get],
                             (self._handles[read.component], vrs, ctypes.c_size_t(n), _window(buffer, first, n, ctype)),
                             fmu, get)
        return [call, *copies]

    def _write(self, write: Write, buffers: list[Buffer], values: dict[Endpoint, tuple[int, int]]
               ) -> list[Instruction]:
        ctype, dtype, _, set_ = _KINDS[write.type]
        fmu, n = self._fmus[write.component], len(write.connections)
        # the inputs in the order their values lie in: in one run they are set from where they were read
        connections = sorted(write.connections, key=lambda c: values[c.start])
        runs: list[list[int]] = []         # [buffer's index, first index, count]
        for which, index in (values[c.start] for c in connections):
            if runs and runs[-1][0] == which and runs[-1][1] + runs[-1][2] == index:
                runs[-1][2] += 1
            else:
                runs.append([which, index, 1])
        copies: list[Instruction] = []
        if len(runs) == 1:
            array = _window(buffers[runs[0][0]][0], runs[0][1], n, ctype)
        else:
            array = (ctype * n)()
            view, at = np.frombuffer(array, dtype=dtype), 0
            for which, index, count in runs:
                copies.append((operator.setitem,
                               (view[at:at + count], Ellipsis, buffers[which][1][index:index + count]), None, None))
                at += count
        vrs = (fmi2ValueReference * n)(*(fmu.variables[c.end.connector].valueReference for c in connections))
        call: Instruction = (self._functions[write.component][set_],
                             (self._handles[write.component], vrs, ctypes.c_size_t(n), array), fmu, set_)
        return [*copies, call]

    def exchange(self, scheme: str, k: int = 0, t: float = 0.0) -> None:
        """Carry out the plan of ``scheme``, then record the time ``t`` (s) and the outputs read in
        row ``k``. Raises :class:`CallFailed` (at ``k``)."""
        self.row[0] = t
        for function, arguments, fmu, name in self._programs[scheme]:
            if function(*arguments):
                assert fmu is not None and name is not None      # a copy returns None
                raise CallFailed(fmu, name, k)
        self.rows[k] = self._row

    def run(self, scheme: str, first: int, last: int, t0: float, h: float) -> None:
        """Communication points ``first`` to ``last`` of a run from ``t0`` by steps of ``h`` (s): at each
        point ``k > 0`` every FMU steps from ``t0 + (k - 1) h`` by ``h``, then at each ``k`` the exchange of
        ``scheme`` at ``t0 + k h`` records row ``k``. In C where :attr:`compiled`, else in Python.

        Raises
        ------
        CallFailed
            A call did not return fmi2OK; the rows before its point are recorded.
        """
        if not self.compiled:
            self._run_in_python(scheme, first, last, t0, h)
            return
        program = self._compiled[scheme]
        assert self._library is not None
        failed = self._library.cdpr_master_run(program, len(program), self._steppers, len(self._steppers),
                                               self.row, self.rows.ctypes.data, self.rows.shape[1], t0, h, first,
                                               last, ctypes.byref(self._at))
        if failed > 0:
            _, _, fmu, name = self._programs[scheme][failed - 1]
            assert fmu is not None and name is not None
            raise CallFailed(fmu, name, self._at.value)
        if failed < 0:
            raise CallFailed(self.steps[-failed - 1][2], "doStep", self._at.value)

    def _run_in_python(self, scheme: str, first: int, last: int, t0: float, h: float) -> None:
        step_size = ctypes.c_double(h)
        for k in range(first, last + 1):
            if k:
                time = ctypes.c_double(t0 + (k - 1) * h)
                for do_step, component, fmu in self.steps:
                    if do_step(component, time, step_size, 1) != 0:
                        raise CallFailed(fmu, "doStep", k - 1)
            self.exchange(scheme, k, t0 + k * h)


def _address(function: Any) -> int | None:
    """The address of a ctypes C function, else None (a Python callable, which C cannot call)."""
    return ctypes.cast(function, ctypes.c_void_p).value if isinstance(function, _ctypes.CFuncPtr) else None


def _compiled(program: Sequence[Instruction]) -> "ctypes.Array[master.Instruction] | None":
    """A program as the compiled loop takes it, pointing into the same arrays; None if a call is
    not to a C function or a copy is not one the loop makes."""
    items = []
    for function, arguments, fmu, _ in program:
        if fmu is None:                              # a copy: (destination view, Ellipsis, source view)
            destination, _, source = arguments
            assert isinstance(destination, np.ndarray) and isinstance(source, np.ndarray)
            kind = _COPIES.get((destination.dtype, source.dtype))
            if kind is None or not (destination.flags.c_contiguous and source.flags.c_contiguous):
                return None
            items.append(master.Instruction(kind, None, None, None, len(destination), destination.ctypes.data,
                                            source.ctypes.data))
        else:
            handle, vrs, n, values = arguments
            address = _address(function)
            if address is None:
                return None
            assert isinstance(handle, ctypes.c_void_p) and isinstance(n, ctypes.c_size_t)
            assert isinstance(vrs, ctypes.Array) and isinstance(values, ctypes.Array)
            items.append(master.Instruction(master.CALL, address, handle.value, ctypes.addressof(vrs), n.value,
                                            ctypes.addressof(values), None))
    return (master.Instruction * len(items))(*items)


def _copies(destination: NDArray[Any], source: NDArray[Any], pairs: Iterable[tuple[int, int]]) -> list[Instruction]:
    """Program items copying ``source[j]`` to ``destination[i]`` for each ``(i, j)`` of ``pairs``
    (numpy arrays), one per run of consecutive indices on both sides."""
    runs: list[list[int]] = []         # [first i, first j, count]
    for i, j in pairs:
        if runs and (runs[-1][0] + runs[-1][2], runs[-1][1] + runs[-1][2]) == (i, j):
            runs[-1][2] += 1
        else:
            runs.append([i, j, 1])
    return [(operator.setitem, (destination[i:i + count], Ellipsis, source[j:j + count]), None, None)
            for i, j, count in runs]


def _window(buffer: "ctypes.Array[Any]", first: int, n: int, ctype: type[ctypes.c_double | ctypes.c_int]
            ) -> "ctypes.Array[Any]":
    """``n`` values of ``buffer`` from index ``first`` on, as a ctypes array sharing its memory."""
    if first == 0 and len(buffer) == n:
        return buffer
    return (ctype * n).from_buffer(buffer, first * ctypes.sizeof(ctype))
