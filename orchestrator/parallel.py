"""Many co-simulations at once on dask.distributed: the engine (a local cluster or an existing
scheduler), tasks yielded as they finish, and runs of SSPs written into folders as they finish.
The sweeps, the reports and the workspace grids run on it."""
import argparse
import hashlib
import json
import logging
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from orchestrator.errors import SimulationError, SweepError
from orchestrator.results import Result, write_json, write_outputs
from orchestrator.ssp import StrPath
from orchestrator.stepping import simulate

if TYPE_CHECKING:       # dask is imported when an engine starts
    from distributed import Client

Task = TypeVar("Task", bound=tuple[Any, ...])    # a task's arguments, whatever the function takes
Answer = TypeVar("Answer")                       # what the function returns

SCHEDULER_TIMEOUT = 5.0   # s to wait for an existing scheduler to answer


@contextmanager
def engine(workers: int | None = None, scheduler: str | None = None) -> Iterator["Client"]:
    """A dask.distributed client: on the scheduler at ``scheduler``, else on a local cluster.

    The local cluster runs ``workers`` processes (default: one per core) of one thread each: the
    FMUs are pythonfmu libraries holding one Python interpreter per process, so a process runs one
    simulation at a time.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"--scheduler {scheduler}: no dask scheduler answered within "
                             f"{SCHEDULER_TIMEOUT:g} s ({exc})") from None
        with client:
            yield client
        return
    if workers is not None and workers < 1:
        raise SweepError(f"--workers {workers}: must be at least 1")
    with LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def as_finished(client: "Client", function: Callable[..., Answer], tasks: Iterable[Task], description: str,
                unit: str = "run") -> Iterator[tuple[Task, Answer]]:
    """Submit ``function(*task)`` for every task; yield ``(task, result)`` as each finishes, with a
    progress bar (tqdm) on standard error when it is a terminal.

    A task lost with its worker (the process killed, the machine gone) is run again by dask on
    another worker, up to ``distributed.scheduler.allowed-failures`` times; one that kills its
    workers more often raises :class:`SweepError`, what finished before it having been yielded. Each
    result is released once taken, so that a worker lost later is not asked to compute it again.
    """
    from distributed import KilledWorker, as_completed
    from tqdm import tqdm

    futures = {client.submit(function, *task, pure=False): task for task in tasks}
    with tqdm(total=len(futures), desc=description, unit=unit, smoothing=0.1, disable=None) as bar:
        for future in as_completed(futures):
            task = futures.pop(future)
            try:
                result = future.result()
            except KilledWorker:
                raise SweepError(f"{description}: {unit} {task[-1]} killed every worker it ran on, "
                                 f"{len(futures)} {unit}s left unfinished; what finished is kept, and the "
                                 f"same command resumes the rest") from None
            future.release()
            yield task, result
            bar.update()


def run_many(runs: Sequence[Mapping[str, Any]], out: StrPath, workers: int | None = None, scheduler: str | None = None,
             description: str = "runs", started: Callable[[], None] | None = None) -> int:
    """Co-simulate every run not yet finished in ``out`` on the engine, writing each as it finishes.

    Parameters
    ----------
    runs : list of dict
        ``id`` (the folder under ``out``), ``ssp`` (path), ``options`` for
        :func:`orchestrator.stepping.simulate`, and optionally ``windows`` (time windows of the error
        statistics, s, see :func:`orchestrator.results.metrics`) and ``files``: ``{name: JSON object}``
        written beside the outputs, merged into the one they wrote under that name (``parameters.json``).
    out : path-like
    workers, scheduler
        As :func:`engine`.
    description : str
        The progress bar's label.
    started : callable, optional
        Called once the engine is up, before the first run (nothing is written before it).

    Returns
    -------
    int
        How many runs were run (the others were finished already).
    """
    out = Path(out)
    pending = [r for r in runs if not finished(out / r["id"])]
    if not pending:
        return 0
    with engine(workers, scheduler) as client:
        if started is not None:
            started()
        archives = {}
        for ssp in sorted({str(r["ssp"]) for r in pending}):
            data = Path(ssp).read_bytes()
            digest = hashlib.sha256(data).hexdigest()
            archives[ssp] = (digest, client.submit(_archive_bytes, data, key=f"ssp-{digest}"))
        by_id = {r["id"]: r for r in pending}
        tasks = [(*archives[str(r["ssp"])], r["options"], r["id"]) for r in pending]
        for task, (result, info) in as_finished(client, simulate_run, tasks, description):
            run = by_id[task[-1]]
            if result is None:   # refused before its first row (an FMU refused its parameters): the why is the record
                (out / run["id"]).mkdir(parents=True, exist_ok=True)
                write_json(out / run["id"] / "metrics.json", {"status": info["status"], "error": info["error"],
                                                              "tracking_error": {}})
            else:
                write_outputs(out / run["id"], result, info, plots=False, windows=run.get("windows", ()))
            for name, data in run.get("files", {}).items():
                path = out / run["id"] / name
                write_json(path, {**(json.loads(path.read_text()) if path.is_file() else {}), **data})
    return len(pending)


def finished(folder: StrPath) -> bool:
    """True when ``folder/metrics.json`` records a completed run."""
    try:
        return json.loads((Path(folder) / "metrics.json").read_text()).get("status") == "completed"
    except (OSError, ValueError):
        return False


def _archive_bytes(data: bytes) -> bytes:
    """An SSP's bytes as a task of their own: the workers fetch them from each other, and, unlike
    scattered data, the scheduler computes them again when every worker holding them is lost."""
    return data


_ARCHIVES: dict[str, Path] = {}   # sha256 -> path of an SSP written into this worker process's temporary folder


def simulate_run(digest: str, data: bytes, options: Mapping[str, Any], run_id: str
                 ) -> tuple[Result | None, dict[str, Any]]:
    """Run one simulation in a worker: the SSP arrives as bytes (the cluster's workers need not share
    this machine's files), written once per worker process. A failed run returns its completed rows
    with ``status`` failed; invalid input raises (the plan was checked before)."""
    if digest not in _ARCHIVES:
        path = Path(tempfile.mkdtemp(prefix="cdpr-sweep-")) / f"{digest[:16]}.ssp"
        path.write_bytes(data)
        _ARCHIVES[digest] = path
    try:
        return simulate(_ARCHIVES[digest], **options)
    except SimulationError as exc:
        info = dict(exc.info, status=exc.info.get("status", "failed"), error=str(exc))
        return exc.result, info


# -- command line -------------------------------------------------------------------------------
def add_engine_arguments(parser: argparse.ArgumentParser) -> None:
    """``--workers N | --scheduler ADDRESS``: where the tasks run (shared by the grid commands)."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes, one thread each (default: "
                                                    "one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing dask scheduler, e.g. "
                                                              "tcp://10.0.0.5:8786")
