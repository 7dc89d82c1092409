"""Wall time of the co-simulation hot path: 10 s simulated at 1 ms, median of several runs.

    python benchmarks/bench.py [--runs N] [--stop-time S] [SYSTEM ...]

Startup (unpacking, instantiation, initialization) is excluded: the master times the stepping
loop only. Prints the real-time factor (simulated time / wall time) per system and scheme.
"""
import argparse
import statistics
import sys
from pathlib import Path

from orchestrator import simulate
from orchestrator.build import build_all, ssp_names

SYSTEMS = ["paperA_ncgpc_circle", "paperB_case1"]


def _positive(kind):
    """An argument's type: a number of ``kind`` (int or float) > 0."""
    def positive(text):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{text}: must be > 0")
        return value
    return positive


def benchmark_arguments(argv, description, systems, runs, stop_time=10.0, samples=None):
    """The benchmarks' shared command line: ``[--runs N] [--stop-time S] [--build DIR] [SYSTEM ...]``,
    and ``--samples N`` for the benchmarks that sweep (given its default ``samples``). Returns the
    arguments and the built SSPs; an unknown system is refused before anything is built."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("systems", nargs="*", default=systems, metavar="SYSTEM",
                        help=f"shipped systems (default: {' '.join(systems)})")
    parser.add_argument("--runs", type=_positive(int), default=runs,
                        help="repetitions of each measurement (default: %(default)s)")
    parser.add_argument("--stop-time", type=_positive(float), default=stop_time,
                        help="simulated time of each run, s (default: %(default)s)")
    parser.add_argument("--build", type=Path, default=Path("build"),
                        help="where the FMUs and SSPs are built (default: build)")
    if samples is not None:
        parser.add_argument("--samples", type=_positive(int), default=samples,
                            help="samples of the sweep (default: %(default)s)")
    args = parser.parse_args(argv)
    unknown = [system for system in args.systems if system not in ssp_names()]
    if unknown:
        parser.error(f"{', '.join(unknown)}: not a shipped system ({', '.join(ssp_names())})")
    return args, build_all(args.build)["ssps"]


def main(argv=None):
    args, ssps = benchmark_arguments(argv, __doc__, SYSTEMS, runs=5)
    print(f"{'system':24} {'scheme':8} {'wall s (median)':>16} {'real-time factor':>17} {'us/step':>8}")
    for system in args.systems:
        for scheme in ("ordered", "jacobi"):
            walls = [simulate(ssps[system], stop_time=args.stop_time, scheme=scheme)[1]["wall_time"]
                     for _ in range(args.runs)]
            wall = statistics.median(walls)
            steps = round(args.stop_time / 1e-3)
            print(f"{system:24} {scheme:8} {wall:16.3f} {args.stop_time / wall:16.1f}x {wall / steps * 1e6:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
