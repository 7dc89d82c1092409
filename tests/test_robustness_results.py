"""Crash-safe results: results.csv is written block by block as the run goes, byte for byte what a
completed run always wrote; SIGINT or SIGTERM stops ``cdpr-cosim run`` keeping every completed step
(status "interrupted", exit 128 + signal); a SIGKILL leaves whole rows; a killed sweep resumes
without redoing or losing runs."""
import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from orchestrator import SimulationError, simulate
from orchestrator.results import ResultWriter, read_csv, write_csv
from orchestrator.stepping import NAN_CHECK_EVERY


def _savetxt_bytes(path, result):
    """What results.csv held before it was streamed: numpy.savetxt's text (the reference)."""
    names = result.dtype.names
    np.savetxt(path, result.view(np.float64).reshape(len(result), len(names)), delimiter=",",
               header=",".join(names), comments="", fmt="%.17g")
    return path.read_bytes()


def _reference_csv(ssp, tmp_path, rows, **options):
    """results.csv of an in-process run of ``rows`` rows (``rows - 1`` steps of 1 ms)."""
    result, _ = simulate(ssp, stop_time=(rows - 1) * 1e-3, **options)
    write_csv(tmp_path / "reference.csv", result)
    return (tmp_path / "reference.csv").read_bytes()


def test_streamed_results_are_byte_identical_to_what_numpy_wrote(ncgpc_ssp, tmp_path):
    writer = ResultWriter(tmp_path / "run")
    seen = []

    def on_rows(rows):      # after each block the file on disk holds exactly the rows so far
        writer.write(rows)
        seen.append(len((tmp_path / "run" / "results.csv").read_bytes().splitlines()) - 1)
    result, info = simulate(ncgpc_ssp, stop_time=0.35, scheme="jacobi", on_rows=on_rows)
    summary = writer.finish(result, info, plots=False)
    assert seen == [100, 200, 300, 351] and summary["status"] == "completed"
    expected = _savetxt_bytes(tmp_path / "savetxt.csv", result)
    assert (tmp_path / "run" / "results.csv").read_bytes() == expected
    write_csv(tmp_path / "whole.csv", result)
    assert (tmp_path / "whole.csv").read_bytes() == expected


def test_a_stop_asked_by_on_rows_keeps_every_delivered_row(ncgpc_ssp, tmp_path):
    delivered = []

    def on_rows(rows):
        delivered.append(len(rows))
        return "enough" if sum(delivered) >= 250 else None
    with pytest.raises(SimulationError, match=r"^enough$") as info:
        simulate(ncgpc_ssp, stop_time=1.0, on_rows=on_rows)
    kept = info.value.result
    assert len(kept) == sum(delivered) == 300 and info.value.info["status"] == "interrupted"
    write_csv(tmp_path / "kept.csv", kept)
    assert (tmp_path / "kept.csv").read_bytes() == _reference_csv(ncgpc_ssp, tmp_path, 300)


def test_wall_time_counts_the_stepping_not_the_writing(ncgpc_ssp):
    started = time.perf_counter()
    _, info = simulate(ncgpc_ssp, stop_time=0.499, on_rows=lambda rows: time.sleep(0.05))
    elapsed = time.perf_counter() - started
    assert info["wall_time"] < elapsed - 5 * 0.05


def _run_until(ncgpc_ssp, out, rows, *extra):
    """Start ``cdpr-cosim run`` for 30 s simulated; return the process once results.csv holds ``rows``."""
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(ncgpc_ssp), "--stop-time", "30",
                                "--no-plots", "--out", str(out), *extra], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "results.csv").exists() and (out / "results.csv").read_bytes().count(b"\n") > rows:
            return process
        time.sleep(0.02)
    process.kill()
    raise AssertionError("the run wrote no rows")


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_halfway_stops_the_run_keeping_every_completed_step(ncgpc_ssp, tmp_path, number):
    out = tmp_path / "out"
    process = _run_until(ncgpc_ssp, out, 1500)
    process.send_signal(number)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 128 + number, stderr
    kept = read_csv(out / "results.csv")
    summary = json.loads((out / "metrics.json").read_text())
    name = signal.Signals(number).name
    assert f"error: interrupted by {name} after t = {kept['time'][-1]:.6g} s" in stderr
    assert f"{len(kept)} completed communication points kept in {out}" in stderr
    assert summary["status"] == "interrupted" and summary["error"].startswith(f"interrupted by {name}")
    assert summary["steps_completed"] == len(kept) - 1 and 1500 <= len(kept) < 30001
    assert len(kept) % NAN_CHECK_EVERY == 0        # stopped at the end of a block
    assert (out / "results.csv").read_bytes() == _reference_csv(ncgpc_ssp, tmp_path, len(kept))


def test_sigkill_halfway_leaves_whole_rows_and_no_stale_summary(ncgpc_ssp, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text('{"status": "completed"}')     # an earlier run's
    (out / "results.csv").write_text("time\n0\n")
    process = _run_until(ncgpc_ssp, out, 1500)
    process.kill()
    process.communicate(timeout=60)
    assert process.returncode == -signal.SIGKILL
    data = (out / "results.csv").read_bytes()
    kept = read_csv(out / "results.csv")
    assert data.endswith(b"\n") and len(kept) % NAN_CHECK_EVERY == 0 and len(kept) >= 1500
    assert data == _reference_csv(ncgpc_ssp, tmp_path, len(kept))
    assert not (out / "metrics.json").exists()     # removed when the new rows began


SWEEP = """[sweep]
name = "resume"
systems = ["{ssp}"]
stop_time = 0.5

[[parameters]]
name = "horizon"
set = ["controller.horizon"]
values = [0.005, 0.006, 0.007, 0.008, 0.009, 0.010, 0.011, 0.012, 0.013, 0.014]
"""


@pytest.mark.slow
def test_sweep_killed_halfway_resumes_without_redoing_or_losing_runs(ncgpc_ssp, tmp_path):
    sweep = tmp_path / "resume.toml"
    sweep.write_text(SWEEP.format(ssp=ncgpc_ssp))
    out = tmp_path / "sweep"
    command = [sys.executable, "-m", "orchestrator.cli", "sweep", str(sweep), "--workers", "1", "--out", str(out)]
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 180
    while sum(1 for _ in out.glob("runs/*/*/metrics.json")) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(first.pid, signal.SIGKILL)           # the command and its dask workers, at once
    first.communicate(timeout=60)
    done = {p.parent.name: (p.stat().st_mtime_ns, (p.parent / "results.csv").read_bytes())
            for p in out.glob("runs/*/*/metrics.json")}
    assert 2 <= len(done) < 10
    second = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    assert "resume: 10 of 10 runs completed" in second.stdout
    runs = sorted(out.glob("runs/*/*/metrics.json"))
    assert len(runs) == 10 and all(json.loads(p.read_text())["status"] == "completed" for p in runs)
    for name, (written, data) in done.items():      # not run again, not rewritten
        metrics = next(out.glob(f"runs/*/{name}/metrics.json"))
        assert metrics.stat().st_mtime_ns == written and (metrics.parent / "results.csv").read_bytes() == data
    for p in runs:
        horizon = json.loads((p.parent / "parameters.json").read_text())["sample"]["horizon"]
        assert (p.parent / "results.csv").read_bytes() == _reference_csv(
            ncgpc_ssp, tmp_path, 501, overrides={"controller.horizon": horizon}), p
    with open(out / "summary.csv") as summary:
        assert [row["status"] for row in csv.DictReader(summary)] == ["completed"] * 10


@pytest.mark.xfail(strict=True, reason="orchestrator/parallel.py: each worker leaves its copy of the SSP "
                                       "(cdpr-sweep-*) and dask its dask-scratch-space in the temporary directory: "
                                       "proposed in issue 6")
def test_sweep_leaves_no_temporary_files(ncgpc_ssp, tmp_path):
    sweep = tmp_path / "small.toml"
    sweep.write_text(SWEEP.format(ssp=ncgpc_ssp).replace("0.005, 0.006, 0.007, 0.008, 0.009, 0.010, 0.011, 0.012, "
                                                          "0.013, 0.014", "0.005, 0.01"))
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(sweep), "--workers", "2", "--out",
                          str(tmp_path / "sweep")], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "TMPDIR": str(temporary)})
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in temporary.iterdir()) == []


def test_results_of_a_single_row_read_back_as_one_row(ncgpc_ssp, tmp_path):
    result, _ = simulate(ncgpc_ssp, stop_time=0.001)
    write_csv(tmp_path / "one.csv", result[:1])
    kept = read_csv(tmp_path / "one.csv")
    assert kept.shape == (1,) and kept["time"][-1] == 0.0 and kept.dtype.names == result.dtype.names
