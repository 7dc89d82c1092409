"""Run an SSP in libcosim (Open Simulation Platform) through ``libcosimpy``, to check our master.

libcosim reads the ``.ssp`` archive itself: the SSD, the FMUs, inline and ``.ssv`` parameter
bindings, and the step from the ``osp:FixedStepAlgorithm`` annotation. Its fixed-step algorithm is
Jacobi: every FMU steps, then every connection is transferred. Times are integer nanoseconds.

Run it in a process of its own (``python -m orchestrator.libcosim``): destroying the execution
unloads the FMU libraries, and pythonfmu FMUs loaded again later in that process crashed.

Command line::

    python -m orchestrator.libcosim SSP --stop-time S [--out FILE.npy] [--no-record]

prints ``{"wall_time": ..., "stop_time": ...}`` as JSON; ``--out`` writes the recorded outputs.
"""
import argparse
import json
import os
import sys
import time as clock
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from orchestrator.results import Result

NANOSECONDS = 10**9


def simulate_libcosim(ssp: str | os.PathLike[str], stop_time: float, record: bool = True
                      ) -> tuple[Result | None, dict[str, float]]:
    """Co-simulate an SSP archive in libcosim from its start until ``stop_time``.

    Parameters
    ----------
    ssp : path-like
        ``.ssp`` archive, loaded by libcosim unchanged.
    stop_time : float
        s; rounded to integer nanoseconds as libcosim counts time.
    record : bool
        Read every Real and Boolean output after every step. Without it the outputs are still
        observed inside libcosim (as our master records them), but not copied out: for timing.

    Returns
    -------
    result : numpy structured array or None
        ``time``, then ``component.variable`` for every output, one row per step *after* the first
        step: libcosimpy's observer cannot be read before libcosim initializes, which happens in
        the first step.
    info : dict
        ``wall_time`` (s, the steps after the first: initialization excluded), ``stop_time`` (s,
        libcosim's time at the end).
    """
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    try:
        execution = CosimExecution.from_ssp_file(str(ssp))
    except AssertionError:        # libcosimpy's only word; libcosim's reason is kept aside
        raise RuntimeError(f"{ssp}: libcosim refused it: {get_last_error_message()}") from None
    observer = CosimObserver.create_last_value()
    if record:                    # an observer reads every variable of every slave at every step
        execution.add_observer(observer)
    outputs = []                  # (slave index, reals [(name, vr)], booleans [(name, vr)])
    for slave in execution.slave_infos():
        name, index = slave.name.decode(), slave.index
        variables = [v for v in execution.slave_variables(index)
                     if v.causality == CosimVariableCausality.OUTPUT.value]
        outputs.append((index, *([(f"{name}.{v.name.decode()}", v.reference) for v in variables
                                  if v.type == kind.value]
                                 for kind in (CosimVariableType.REAL, CosimVariableType.BOOLEAN))))
    stop_ns = round(stop_time * NANOSECONDS)
    if not execution.step():      # initialization, then the first step
        raise RuntimeError(f"{ssp}: libcosim failed to initialize or take the first step: "
                           f"{get_last_error_message()}")
    rows: list[list[float]] = []
    wall = clock.perf_counter()
    if record:
        while True:
            now = execution.status().current_time
            row = [now / NANOSECONDS]
            for index, reals, booleans in outputs:   # libcosimpy refuses an empty list
                if reals:
                    row += observer.last_real_values(index, [vr for _, vr in reals])
                if booleans:
                    row += map(float, observer.last_boolean_values(index, [vr for _, vr in booleans]))
            rows.append(row)
            if now >= stop_ns:
                break
            if not execution.step():
                raise RuntimeError(f"{ssp}: libcosim failed at t = {now / NANOSECONDS} s: "
                                   f"{get_last_error_message()}")
    elif not execution.simulate_until(stop_ns):
        raise RuntimeError(f"{ssp}: libcosim failed before t = {stop_time} s: {get_last_error_message()}")
    wall = clock.perf_counter() - wall
    info = {"wall_time": wall, "stop_time": execution.status().current_time / NANOSECONDS}
    if not record:
        return None, info
    columns = ["time"] + [name for _, reals, booleans in outputs for name, _ in reals + booleans]
    data = np.array(rows, dtype=np.float64)
    return np.ascontiguousarray(data).view([(c, np.float64) for c in columns]).reshape(len(rows)), info


def main(argv: Sequence[str] | None = None) -> NoReturn:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("ssp")
    parser.add_argument("--stop-time", type=float, required=True)
    parser.add_argument("--out", help="write the recorded outputs here (numpy .npy)")
    parser.add_argument("--no-record", action="store_true", help="time the run; record nothing")
    args = parser.parse_args(argv)
    result, info = simulate_libcosim(args.ssp, args.stop_time, record=not args.no_record)
    if args.out and result is not None:
        np.save(args.out, result)
    print(json.dumps(info))
    sys.stdout.flush()
    # libcosim's teardown unloads the pythonfmu libraries, whose threads then crashed the process
    # at exit; everything is written by now
    os._exit(0)


if __name__ == "__main__":
    main()
