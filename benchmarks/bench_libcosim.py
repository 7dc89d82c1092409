"""Our Jacobi master against libcosim on the same ``.ssp``: 10 s simulated at 1 ms, median of runs.

    python benchmarks/bench_libcosim.py [--runs N] [--stop-time S] [SYSTEM ...]

Both exclude start-up (unpacking, instantiation, initialization) and both record every output at
every step (libcosim into its last-value observer). libcosim runs in a subprocess of its own
(``python -m orchestrator.libcosim``), as it must: see that module. Prints the wall times and
the ratio libcosim / ours (the target is at least 3).
"""
import json
import statistics
import subprocess
import sys

from bench import benchmark_arguments  # benchmarks/ is on the path when run as a script

from orchestrator import simulate

SYSTEMS = ["paperA_ncgpc_circle"]


def libcosim_wall(ssp, stop_time):
    done = subprocess.run([sys.executable, "-m", "orchestrator.libcosim", str(ssp), "--stop-time", str(stop_time),
                           "--no-record"], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.splitlines()[-1])["wall_time"]


def main(argv=None):
    args, ssps = benchmark_arguments(argv, __doc__, SYSTEMS, runs=3)
    print(f"{'system':24} {'ours jacobi s':>14} {'libcosim s':>11} {'libcosim / ours':>16}")
    for system in args.systems:
        ours = statistics.median(simulate(ssps[system], stop_time=args.stop_time, scheme="jacobi")[1]["wall_time"]
                                 for _ in range(args.runs))
        theirs = statistics.median(libcosim_wall(ssps[system], args.stop_time) for _ in range(args.runs))
        print(f"{system:24} {ours:14.3f} {theirs:11.3f} {theirs / ours:15.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
