"""Speed-up of a sweep on 2 local worker processes against 1: the Table 4 Monte Carlo cut to
--samples samples (a run of --stop-time s per sample on each system), each time into a fresh folder.

    python benchmarks/sweep_speedup.py [--samples N] [--runs N] [--stop-time S] [--build DIR] [SYSTEM ...]

Reports the wall time of the runs alone (from the cluster being up to the last run written) and
with the cluster's start, the best of --runs attempts each. Other load on the machine skews it:
check ``uptime`` first.
"""
import sys
import tempfile
import time
from pathlib import Path

from bench import benchmark_arguments  # benchmarks/ is on the path when run as a script

from orchestrator.parallel import run_many
from orchestrator.sweep import load_sweep, plan

SWEEP = Path(__file__).parent.parent / "sweeps" / "paperA_table4_montecarlo.toml"


def main(argv=None):
    sweep = load_sweep(SWEEP)
    args, ssps = benchmark_arguments(argv, __doc__, sweep["systems"], runs=2,
                                     stop_time=sweep["options"]["stop_time"], samples=50)
    sweep.update(systems=args.systems, samples=args.samples, options=dict(sweep["options"], stop_time=args.stop_time))
    runs = [{"id": r["id"], "ssp": r["ssp"], "options": {**sweep["options"], "overrides": r["overrides"]}}
            for r in plan(sweep, ssps.__getitem__)]
    walls = {}
    with tempfile.TemporaryDirectory() as folder:
        for attempt in range(args.runs):
            for workers in (1, 2):
                up = []
                start = time.perf_counter()
                run_many(runs, Path(folder) / f"out{attempt}-{workers}", workers=workers,
                         started=lambda up=up: up.append(time.perf_counter()))
                end = time.perf_counter()
                walls.setdefault(workers, []).append((end - up[0], end - start))
    best = {w: (min(r for r, _ in t), min(s for _, s in t)) for w, t in walls.items()}
    print(f"{len(runs)} runs of {args.stop_time:g} s, runs alone: 1 worker {best[1][0]:.1f} s, 2 workers "
          f"{best[2][0]:.1f} s, speed-up {best[1][0] / best[2][0]:.2f}x; with the cluster's start: "
          f"{best[1][1]:.1f} s and {best[2][1]:.1f} s, {best[1][1] / best[2][1]:.2f}x")
    return 0


if __name__ == "__main__":     # the local cluster spawns processes that import this file
    sys.exit(main())
