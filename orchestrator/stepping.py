"""The co-simulation master's stepping loop: FMUs of an SSP stepped at a fixed communication step
through fmpy.

Two schemes (recorded with every result):

- ``jacobi``: at each communication point every output is read, then every input is set from those
  values, then every FMU steps. A connection through a direct-feedthrough output therefore acts one
  step late, as in other FMI masters.
- ``ordered``: inputs are set in the order of the feedthrough chains (an input is set only once the
  outputs it is wired to are up to date), so a 1 ms controller acts on the plant without an extra
  sample of delay. Algebraic loops are refused.

In both, initial outputs are propagated to the connected inputs (ordered) before the first step,
and the row recorded at ``t_k`` holds the outputs exchanged at ``t_k``.

The loop calls the FMI functions with preallocated ctypes arrays (:mod:`orchestrator.exchange`),
from C for a block of :data:`NAN_CHECK_EVERY` points at a time (:mod:`orchestrator.master`; in Python
where it cannot be compiled): each call into a pythonfmu FMU crosses into Python, so the number of
calls per step is what the loop minimises: per step, one doStep per FMU and the reads and writes of
the scheme's plan. Between blocks the rows are checked finite and handed on.
"""
import math
import time as clock
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException
from numpy.typing import NDArray

from orchestrator.binding import Bound, ParameterSets, bound_parameters, check_system, parameter_values
from orchestrator.errors import SimulationError, SSPError
from orchestrator.exchange import (
    CallFailed,
    Exchange,
    connector_types,
    direct_feedthrough,
    feedthrough_levels,
    jacobi_plan,
    ordered_plan,
    recorded_outputs,
)
from orchestrator.loading import LoadedFMU, load_fmus
from orchestrator.results import Result
from orchestrator.ssp import FMIValue, ParameterValue, StrPath, System, read_ssd, unpacked

SCHEMES = ("ordered", "jacobi")
NAN_CHECK_EVERY = 100   # steps between checks of the recorded block for NaN or Inf
MAX_RESULT_BYTES = 4 << 30   # a run whose results would take more memory is refused before it starts
# receives rows of the result (a structured array); a message returned stops the run
RowsCallback = Callable[[Result], str | None]


def simulate(ssp: StrPath, stop_time: float | None = None, step: float | None = None, scheme: str = "ordered",
             ssv: ParameterSets = (), overrides: Mapping[str, FMIValue] | None = None, start_time: float | None = None,
             warn: Callable[[str], None] | None = None, on_rows: RowsCallback | None = None
             ) -> tuple[Result, dict[str, Any]]:
    """Co-simulate the system of an SSP archive or folder.

    Parameters
    ----------
    ssp : path-like
        ``.ssp`` archive or unpacked SSP folder.
    stop_time, start_time, step : float, optional
        Simulated time span and communication step (s); by default the SSD's DefaultExperiment
        and its ``osp:FixedStepAlgorithm`` step (else 1 ms).
    scheme : {"ordered", "jacobi"}
    ssv : sequence of str or (component, path)
        Extra parameter sets applied after the SSD's bindings: a path whose names are
        ``component.variable``, or ``(component, path)`` whose names are that component's.
        Relative paths are looked up on disk, then inside the SSP.
    overrides : dict, optional
        ``"component.variable"`` (or a setting) -> value, applied last (the CLI's ``--set``): each
        typed as the FMU declares the variable, from text as FMI writes values (``"2.5"``, ``"2"``,
        ``"true"``/``"1"``, ``"false"``/``"0"``) or a Python value of the type, and refused before
        anything is instantiated when it is not one (:func:`orchestrator.binding.override`).
    warn : callable, optional
        Receives warnings (unconnected inputs, settings given different values, what the FMUs
        logged as warnings at initialization), all before the first step; they are also collected in
        ``info["warnings"]``.
    on_rows : callable, optional
        Receives the rows of the result as the run goes (a structured array like ``result``),
        every :data:`NAN_CHECK_EVERY` rows once they are checked finite, and the last rows at the
        end. Returning a message stops the run there: :class:`SimulationError` with that message,
        ``info["status"]`` ``"interrupted"``, every row delivered in ``.result``. Its time is not
        counted in ``wall_time`` or ``cpu_time``.

    Returns
    -------
    result : numpy structured array
        Field ``time`` (s), then ``component.variable`` for every output, one row per
        communication point.
    info : dict
        ``scheme``, ``step``, ``wall_time`` and ``cpu_time`` (s, stepping only: the process's CPU
        time, which other load on the machine does not inflate), ``start_time``, ``stop_time``,
        ``warnings``, ``units`` (per column), ``system`` (its name), ``parameters`` (every
        parameter's value as the run set it, :func:`orchestrator.binding.parameter_values`),
        ``master`` (``"compiled"`` or ``"python"``: which loop stepped, :mod:`orchestrator.master`).

    Raises
    ------
    SSPError
        The SSP, its connections or its parameters are invalid (nothing was stepped).
    SimulationError
        An FMU refused its parameters or failed, or a signal became NaN or Inf; ``.result`` holds
        every step completed before.
    """
    if scheme not in SCHEMES:
        raise SSPError(f"unknown scheme {scheme!r}: choose one of {', '.join(SCHEMES)}")
    with unpacked(ssp) as folder:
        system = read_ssd(folder)
        fmus = load_fmus(system)
        try:
            parameters = bound_parameters(system, fmus, folder, ssv, overrides)
            warn = warn or (lambda m: None)
            warnings = [m.replace(str(folder), str(ssp)) for m in check_system(system, fmus, parameters)]
            for message in warnings:
                warn(message)
            return _run(system, fmus, parameters, scheme, start_time, stop_time, step, warnings, on_rows, warn)
        finally:
            for fmu in fmus.values():
                fmu.close()


def _experiment(system: System, start_time: float | None, stop_time: float | None, step: float | None
                ) -> tuple[float, float, float, int]:
    """The run's start and stop time and step (s), given or the SSD's, and its number of steps."""
    t0 = start_time if start_time is not None else (system.start_time or 0.0)
    t_end = stop_time if stop_time is not None else system.stop_time
    h = step if step is not None else (system.step_size or 1e-3)
    if t_end is None:
        raise SSPError(f"{system.file}: no stop time in the DefaultExperiment; give one")
    if not (h > 0 and t_end > t0 and all(map(math.isfinite, (h, t0, t_end)))):
        raise SSPError(f"step {h} s must be > 0 and stop time {t_end} s after start time {t0} s, all finite")
    n_steps = round((t_end - t0) / h)
    if abs(n_steps * h - (t_end - t0)) > 1e-9 * max(1.0, abs(t_end)):
        raise SSPError(f"stop time {t_end} s - start time {t0} s is not a whole number of {h} s steps")
    return t0, t_end, h, n_steps


def _run(system: System, fmus: Mapping[str, LoadedFMU], parameters: Bound, scheme: str, start_time: float | None,
         stop_time: float | None, step: float | None, warnings: list[str], on_rows: RowsCallback | None,
         warn: Callable[[str], None]) -> tuple[Result, dict[str, Any]]:
    t0, t_end, h, n_steps = _experiment(system, start_time, stop_time, step)
    outputs = recorded_outputs(system, fmus)
    units_of = {"time": "s"} | {f"{name}.{v.name}": v.unit or "" for name, o in outputs.items()
                                for v in o.real + o.boolean}
    columns = list(units_of)
    if (n_steps + 1) * len(columns) * 8 > MAX_RESULT_BYTES:
        raise SSPError(f"{n_steps} steps of {len(columns)} columns need {(n_steps + 1) * len(columns) * 8 / 2**30:.3g}"
                       f" GiB for the results, more than the limit of {MAX_RESULT_BYTES / 2**30:g} GiB: shorten the "
                       f"run or lengthen the step")
    feedthrough = direct_feedthrough({n: fmu.description for n, fmu in fmus.items()})
    levels = feedthrough_levels(system, feedthrough)
    types = connector_types(system, fmus)
    plans = {"ordered": ordered_plan(system, outputs, feedthrough, levels, types),
             "jacobi": jacobi_plan(system, outputs, types)}
    for fmu in fmus.values():
        fmu.instantiate()
    info: dict[str, Any] = {"scheme": scheme, "step": h, "start_time": t0, "stop_time": t_end, "warnings": warnings,
            "units": units_of, "system": system.name, "parameters": parameter_values(fmus, parameters)}
    data = np.full((n_steps + 1, len(columns)), np.nan)
    for name, fmu in fmus.items():
        _initialize(fmu, parameters[name], t0, t_end)
        for message in fmu.warnings:
            warnings.append(message)
            warn(message)
    exchange = Exchange(fmus, outputs, plans, data)
    info["master"] = "compiled" if exchange.compiled else "python"

    k = 0
    stepping = _Stopwatch()
    try:
        exchange.exchange("ordered")        # propagate initial outputs to connected inputs
        first = 0
        while True:                         # blocks of points, each checked and handed on at its end
            k = min(first - first % NAN_CHECK_EVERY + NAN_CHECK_EVERY - 1, n_steps)
            exchange.run(scheme, first, k, t0, h)
            _check_finite(data, k, columns)
            if on_rows is not None:
                with stepping.paused():                         # writing results is not stepping
                    stop = on_rows(_records(data, columns, k + 1)[k - k % NAN_CHECK_EVERY:])
                if stop and k < n_steps:
                    info["status"] = "interrupted"
                    raise SimulationError(stop, info={"rows": k + 1})
            if k == n_steps:
                break
            first = k + 1
    except SimulationError as exc:
        exc.result, exc.info = _records(data, columns, exc.info.get("rows", k)), info
        info.update(stepping.times())
        info["error"] = str(exc)
        raise
    except CallFailed as exc:
        info.update(stepping.times())
        message = exc.fmu.reason(f"{exc.function} at t = {t0 + exc.k * h:.6g} s failed")
        info["error"] = message
        raise SimulationError(message, _records(data, columns, exc.k), info) from None
    info.update(stepping.times())
    return _records(data, columns, n_steps + 1), info


class _Stopwatch:
    """Wall and CPU time since it was made, less the time spent ``paused()``."""

    def __init__(self) -> None:
        self.wall, self.cpu = clock.perf_counter(), clock.process_time()

    @contextmanager
    def paused(self) -> Iterator[None]:
        wall, cpu = clock.perf_counter(), clock.process_time()
        yield
        self.wall += clock.perf_counter() - wall
        self.cpu += clock.process_time() - cpu

    def times(self) -> dict[str, float]:
        return {"wall_time": clock.perf_counter() - self.wall, "cpu_time": clock.process_time() - self.cpu}


def _initialize(fmu: LoadedFMU, parameters: Mapping[str, ParameterValue], t0: float, t_end: float) -> None:
    slave = fmu.instance
    try:
        slave.setupExperiment(startTime=t0, stopTime=t_end)
        for variable_name, value in parameters.items():
            variable = fmu.variables[variable_name]
            setter = {"Real": slave.setReal, "Integer": slave.setInteger,
                      "Boolean": slave.setBoolean, "String": slave.setString}[variable.type]
            setter([variable.valueReference], [int(value.value) if variable.type == "Integer" else value.value])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
    except FMICallException as exc:
        raise SimulationError(fmu.reason(f"initialization failed ({exc.function})")) from None


def _check_finite(data: NDArray[np.float64], k: int, columns: Sequence[str]) -> None:
    start = k - k % NAN_CHECK_EVERY
    block = data[start:k + 1, 1:]
    bad = ~np.isfinite(block)
    if bad.any():
        row, column = np.argwhere(bad)[0]
        row += start
        raise SimulationError(f"{columns[column + 1]} = {block[row - start, column]} at t = "
                              f"{data[row, 0]:.6g} s", info={"rows": int(row)})


def _records(data: NDArray[np.float64], columns: Sequence[str], rows: int) -> Result:
    dtype = np.dtype([(c, np.float64) for c in columns])
    return np.ascontiguousarray(data[:rows]).view(dtype).reshape(rows)
