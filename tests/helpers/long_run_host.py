"""Long runs in a process of their own, for tests/test_robustness_long_runs.py; prints one JSON object.

    python long_run_host.py long SSP OUT                  # one run of 100 s simulated, results into OUT
    python long_run_host.py many COUNT KB SSP [SSP ...]   # COUNT runs of 5 ms, cycling through the SSPs

Measured from /proc/self: resident memory (kB), open file descriptors, native threads; also
Python's threads and what is left in the temporary directory (give the process a TMPDIR of its own).
"""
import gc
import json
import os
import sys
import tempfile
import threading

from orchestrator import simulate
from orchestrator.loading import _MESSAGES, remove_unpacked_fmus
from orchestrator.results import ResultWriter


def _status(field):
    with open("/proc/self/status") as status:
        return int(next(line for line in status if line.startswith(f"{field}:")).split()[1])


def measure():
    gc.collect()
    return {"rss_kb": _status("VmRSS"), "fds": len(os.listdir("/proc/self/fd")), "threads": _status("Threads"),
            "python_threads": threading.active_count(), "temporary": sorted(os.listdir(tempfile.gettempdir())),
            "messages": sum(map(len, _MESSAGES.values()))}


def long_run(ssp, out):
    before = measure()
    writer = ResultWriter(out)
    rss = {}

    def on_rows(rows):
        writer.write(rows)
        if writer.rows % 10_000 == 0:       # every 10 s simulated
            rss[writer.rows // 1000] = _status("VmRSS")
    result, info = simulate(ssp, stop_time=100.0, on_rows=on_rows)
    writer.finish(result, info, plots=False)
    rows = len(result)
    del result
    after = measure()
    remove_unpacked_fmus()
    return {"before": before, "after": after, "rss_by_time": rss, "rows": rows, "wall_time": info["wall_time"],
            "temporary_at_exit": sorted(os.listdir(tempfile.gettempdir()))}


def many_runs(count, kb_per_run, ssps):
    """``count`` runs, measured after runs 1, 100, 200, half and all; stopped after 200 when memory
    grew more than twice ``kb_per_run`` a run since run 100 (a leak that size makes the rest slow)."""
    samples = {}
    for i in range(1, count + 1):
        result, _ = simulate(ssps[i % len(ssps)], stop_time=0.005)
        assert len(result) == 6
        if i in (1, 100, 200, count // 2, count):
            samples[i] = measure()
        if i == 200 and samples[200]["rss_kb"] - samples[100]["rss_kb"] > 2 * kb_per_run * 100:
            break
    remove_unpacked_fmus()
    return {"runs": i, "after_runs": samples, "temporary_at_exit": sorted(os.listdir(tempfile.gettempdir()))}


if __name__ == "__main__":
    mode = sys.argv[1]
    report = long_run(*sys.argv[2:4]) if mode == "long" else many_runs(int(sys.argv[2]), float(sys.argv[3]),
                                                                         sys.argv[4:])
    print(json.dumps(report))
    sys.stdout.flush()
    os._exit(0)      # as the command line leaves (see orchestrator.cli.console_main)
