"""Speed-up of a sweep on 2 local worker processes against 1: the Table 4 Monte Carlo cut to N samples
(2 N runs of 0.3 s), each time into a fresh folder. Reports the wall time of the runs alone (from the
cluster being up to the last run written) and with the cluster's start, best of two each.
``python benchmarks/sweep_speedup.py [N]`` (default 50). Other load on the machine skews it: check
``uptime`` first."""
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.build import build_all
from orchestrator.sweep import load_sweep, plan, run_many

if __name__ == "__main__":     # the local cluster spawns processes that import this file
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    with tempfile.TemporaryDirectory() as folder:
        ssps = build_all(Path(folder) / "build")["ssps"]
        sweep = load_sweep(Path(__file__).parent.parent / "sweeps" / "paperA_table4_montecarlo.toml")
        sweep["samples"] = samples
        runs = [{"id": r["id"], "ssp": r["ssp"], "options": {**sweep["options"], "overrides": r["overrides"]}}
                for r in plan(sweep, ssps.__getitem__)]
        walls = {}
        for attempt, workers in enumerate((1, 2, 1, 2)):
            up = []
            start = time.perf_counter()
            run_many(runs, Path(folder) / f"out{attempt}", workers=workers, started=lambda up=up: up.append(time.perf_counter()))
            end = time.perf_counter()
            walls.setdefault(workers, []).append((end - up[0], end - start))
        best = {w: (min(r for r, _ in t), min(s for _, s in t)) for w, t in walls.items()}
        print(f"{len(runs)} runs of 0.3 s, runs alone: 1 worker {best[1][0]:.1f} s, 2 workers {best[2][0]:.1f} s, "
              f"speed-up {best[1][0] / best[2][0]:.2f}x; with the cluster's start: {best[1][1]:.1f} s and "
              f"{best[2][1]:.1f} s, {best[1][1] / best[2][1]:.2f}x")
