"""Scale-out shown: sweeps through ``cdpr-cosim sweep --scheduler`` on a real dask cluster (the
``dask scheduler`` and ``dask worker`` commands, on 127.0.0.1, ports chosen free, no dashboard) that
lose a worker process half-way still get every run exactly once, with a local run's summary; and a
sweep whose standard error is a file logs no progress bar."""
import contextlib
import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers.commands import cli_command

SWEEPS = Path(__file__).parent.parent / "sweeps"
DASK = Path(sys.executable).with_name("dask")   # the command of the installed distributed package
TIMEOUT = 120.0                                 # s: the longest wait on any process these tests start
HTTP = ("--no-dashboard", "--dashboard-address", "127.0.0.1:0")   # without it the HTTP server takes 0.0.0.0:8787


def _montecarlo_file(folder, built, samples):
    """The shipped Table 4 Monte Carlo cut to ``samples`` samples (2 ``samples`` runs of 0.3 s), on
    the built SSPs."""
    text = (SWEEPS / "paperA_table4_montecarlo.toml").read_text()
    systems = json.dumps([str(built["ssps"][s]) for s in ("paperA_ncgpc_circle", "paperA_ctc_circle")])
    text, n_systems = re.subn(r"(?m)^systems = .*$", f"systems = {systems}", text)
    text, n_samples = re.subn(r"(?m)^samples = \d+", f"samples = {samples}", text)
    assert n_systems == n_samples == 1
    path = folder / "montecarlo.toml"
    path.write_text(text)
    return path


def _environment(folder):
    """This process's environment, with dask's scratch folders kept under ``folder``."""
    return {**os.environ, "DASK_TEMPORARY_DIRECTORY": str(folder / "dask")}


def _wait_for(condition, what):
    deadline = time.monotonic() + TIMEOUT
    while not (value := condition()):
        assert time.monotonic() < deadline, f"{what}: not within {TIMEOUT:g} s"
        time.sleep(0.05)
    return value


@contextlib.contextmanager
def _processes(env):
    """``start(args, log)`` starts a process in a session of its own, its output into ``log``; on
    leaving, every process of every session still led by its process is killed (SIGKILL)."""
    started = []

    def start(args, log):
        handle = open(log, "w")     # noqa: SIM115 - the process writes it; closed in the finally below
        started.append((subprocess.Popen([str(a) for a in args], stdout=handle, stderr=subprocess.STDOUT,
                                         env=env, start_new_session=True), handle))
        return started[-1][0]

    try:
        yield start
    finally:
        for process, handle in started:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(TIMEOUT)
            handle.close()


@contextlib.contextmanager
def _cluster(folder, workers, start):
    """A dask scheduler and ``workers`` workers of one thread each (each under its nanny, as
    ``dask worker`` starts them), listening on 127.0.0.1 only, on ports the system chose free; yields
    ``(address, client, {worker address: worker process id})``."""
    from distributed import Client

    info = folder / "scheduler.json"
    start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", *HTTP, "--scheduler-file", info,
           "--idle-timeout", f"{TIMEOUT:g}s"], folder / "scheduler.log")

    def address():
        with contextlib.suppress(OSError, ValueError):
            return json.loads(info.read_text())["address"]
    address = _wait_for(address, "the scheduler's address")
    for index in range(workers):
        start([DASK, "worker", address, "--host", "127.0.0.1", "--nthreads", "1", *HTTP,
               "--death-timeout", f"{TIMEOUT:g}s"], folder / f"worker{index}.log")
    with Client(address, timeout=TIMEOUT) as client:
        client.wait_for_workers(workers, timeout=TIMEOUT)
        yield address, client, client.run(os.getpid)


def _finished(out):
    """``{run id: its metrics.json}`` of the runs written whole into the sweep folder ``out``."""
    written = {}
    for path in (out / "runs").glob("*/*/metrics.json"):
        with contextlib.suppress(ValueError):       # being written
            written[str(path.parent.relative_to(out / "runs"))] = json.loads(path.read_text())
    return written


def _summary(out):
    with open(out / "summary.csv") as handle:
        return list(csv.DictReader(handle))


def _sweep_losing_a_worker(folder, sweep, workers, runs, kill):
    """Run ``sweep`` on a cluster of ``workers``, calling ``kill(worker process id)`` on a worker that
    is running a task once a third of the ``runs`` are written. Returns the sweep folder, the runs
    written before the kill, the sweep's log and the scheduler's record of the lost worker."""
    out = folder / "cluster"
    with _processes(_environment(folder)) as start, _cluster(folder, workers, start) as (address, client, pids):
        sweep_run = start(cli_command("sweep", sweep, "--scheduler", address, "--out", out), folder / "sweep.log")
        _wait_for(lambda: sweep_run.poll() is not None or len(_finished(out)) >= runs // 3, "a third of the runs")
        busy = [worker for worker, keys in client.processing().items() if keys]
        before = _finished(out)
        assert sweep_run.poll() is None and busy and 0 < len(before) < runs, "the sweep ended before the kill"
        kill(pids[busy[0]])
        assert sweep_run.wait(TIMEOUT) == 0, (folder / "sweep.log").read_text()[-3000:]
        lost = [event for _, event in client.get_events(busy[0])
                if isinstance(event, dict) and event.get("action") == "remove-worker"]
    return out, before, (folder / "sweep.log").read_text(), lost


@pytest.mark.slow
def test_a_cluster_sweep_losing_a_worker_half_way_runs_everything_once_as_a_local_sweep(built, tmp_path):
    samples = 10
    runs = 2 * samples
    sweep = _montecarlo_file(tmp_path, built, samples)
    local = subprocess.run(cli_command("sweep", sweep, "--workers", "2", "--out", tmp_path / "local"),
                           capture_output=True, text=True, timeout=TIMEOUT, env=_environment(tmp_path))
    assert local.returncode == 0, local.stderr

    def machine_lost(pid):   # the worker with its nanny, as when its machine goes
        os.killpg(os.getpgid(pid), signal.SIGKILL)
    out, before, log, lost = _sweep_losing_a_worker(tmp_path, sweep, 2, runs, machine_lost)

    assert f"paperA_table4_montecarlo: {runs} of {runs} runs completed" in log
    assert len(lost) == 1 and lost[0]["processing-tasks"]        # a run was lost with it, and run again
    expected, got = _summary(tmp_path / "local"), _summary(out)
    assert [row["run"] for row in got] == [row["run"] for row in expected] and len({r["run"] for r in got}) == runs
    assert all(row["status"] == "completed" for row in got)
    for mine, theirs in zip(got, expected):
        assert {k: v for k, v in mine.items() if k != "wall_time"} == {k: v for k, v in theirs.items()
                                                                      if k != "wall_time"}
    written = _finished(out)
    assert sorted(written) == sorted(row["run"] for row in got)
    assert {run: written[run] for run in before} == before   # not written again (the wall times would differ)
    assert "\r" not in log


@pytest.mark.slow
def test_a_sweep_survives_losing_the_only_worker_holding_its_systems(built, tmp_path):
    """One worker whose process is killed half-way (its nanny starts a new one): the SSPs' bytes it
    held are computed again on the new worker, and the sweep goes on."""
    samples = 4
    sweep = _montecarlo_file(tmp_path, built, samples)
    out, _, log, lost = _sweep_losing_a_worker(tmp_path, sweep, 1, 2 * samples,
                                               lambda pid: os.kill(pid, signal.SIGKILL))
    assert f"{2 * samples} of {2 * samples} runs completed" in log
    assert len(lost) == 1 and lost[0]["processing-tasks"]
    assert sum(key.startswith("ssp-") for key in lost[0]["lost-computed-tasks"]) == 2
    rows = _summary(out)
    assert len({row["run"] for row in rows}) == len(rows) == 2 * samples
    assert all(row["status"] == "completed" for row in rows)


def test_a_sweep_logs_no_progress_bar_when_its_standard_error_is_a_file(built, tmp_path):
    sweep = _montecarlo_file(tmp_path, built, 1)
    with open(tmp_path / "stderr.log", "w") as log:
        done = subprocess.run(cli_command("sweep", sweep, "--workers", "1", "--out", tmp_path / "out"),
                              stdout=subprocess.PIPE, stderr=log, text=True, timeout=TIMEOUT,
                              env=_environment(tmp_path))
    assert done.returncode == 0
    assert "paperA_table4_montecarlo: 2 of 2 runs completed" in done.stdout
    logged = (tmp_path / "stderr.log").read_text()
    assert "\r" not in logged and "run/s" not in logged
