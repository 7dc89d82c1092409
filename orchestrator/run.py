"""One run of an SSP into a results folder, as the command line and the studies make it: the rows
written as they are computed, and kept, with the metrics, when the run fails or is stopped."""
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterable, Iterator
from types import FrameType
from typing import Any

from orchestrator.catalogue import resolve_ssp
from orchestrator.errors import SimulationError
from orchestrator.results import Result, ResultWriter
from orchestrator.stepping import simulate


def run_and_write(ssp: str | os.PathLike[str], out: str | os.PathLike[str], plots: bool = True,
                  windows: Iterable[tuple[float, float]] = (), **options: Any
                  ) -> tuple[Result, dict[str, Any], dict[str, Any]]:
    """Run one SSP, writing ``results.csv`` into ``out`` as it goes, then its metrics (the error
    statistics also over ``windows``, s) and plots.

    SIGINT or SIGTERM stops the run at its next block of rows (see :func:`stop_on_signals`). On a
    failure or a stop what was computed is written, with status ``failed`` or ``interrupted`` (and
    ``info["signal"]``), then the :class:`SimulationError` re-raised.
    """
    writer = ResultWriter(out, windows)
    with stop_on_signals() as received, contextlib.closing(writer):
        def on_rows(rows: Result) -> str | None:
            writer.write(rows)
            if received:
                return f"interrupted by {signal.Signals(received[0]).name} after t = {rows['time'][-1]:.6g} s"
            return None

        try:
            result, info = simulate(resolve_ssp(ssp), warn=lambda m: print(f"warning: {m}", file=sys.stderr),
                                    on_rows=on_rows, **options)
        except SimulationError as exc:
            if exc.result is not None:
                exc.info.setdefault("status", "failed")
                if received:
                    exc.info["signal"] = int(received[0])
                writer.finish(exc.result, exc.info, plots=plots)
                print(f"{len(exc.result)} completed communication points kept in {out}", file=sys.stderr)
            raise
        return result, info, writer.finish(result, info, plots=plots)


@contextlib.contextmanager
def stop_on_signals() -> Iterator[list[int]]:
    """For the time of a run, make SIGINT and SIGTERM ask it to stop at its next block of rows
    instead of killing it, so that every completed step is kept; a second signal acts as usual.

    Yields the list of signals received. The master's loop calls into the FMUs' Python code, so
    the handler only takes note: an exception raised there would fail an FMU, not stop the run.
    Handlers can only be set in the main thread; elsewhere (a worker) nothing changes.
    """
    received: list[int] = []
    previous: dict[int, Any] = {}

    def ask_to_stop(signum: int, frame: FrameType | None) -> None:
        received.append(signum)
        for number, handler in previous.items():
            signal.signal(number, handler)

    if threading.current_thread() is threading.main_thread():
        previous = {number: signal.signal(number, ask_to_stop) for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
