"""Time of the co-simulation hot path: 10 s simulated at 1 ms, median of several runs.

    python benchmarks/bench.py [--runs N] [--stop-time S] [--no-kernels] [SYSTEM ...]

Startup (unpacking, instantiation, initialization) is excluded: the master times the stepping
loop only. Prints, per system and scheme, the wall time and the process's CPU time (which other
work on the machine inflates less), each as a real-time factor (simulated time / time) and per
step. ``--no-kernels`` runs the FMUs' plain-float code instead of their native kernels.
"""
import argparse
import os
import statistics
import sys
from pathlib import Path

from orchestrator import simulate
from orchestrator.build import build_all
from orchestrator.catalogue import ssp_names

SYSTEMS = ["paperA_ncgpc_circle", "paperB_case1"]


def _positive(kind):
    """An argument's type: a number of ``kind`` (int or float) > 0."""
    def positive(text):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{text}: must be > 0")
        return value
    return positive


def benchmark_arguments(argv, description, systems, runs, stop_time=10.0, samples=None, native=False, parser=None):
    """The benchmarks' shared command line: ``[--runs N] [--stop-time S] [--build DIR] [SYSTEM ...]``,
    and ``--samples N`` for the benchmarks that sweep (given its default ``samples``); ``parser`` takes a
    script's own options first. Returns the arguments and the built SSPs (``{system: path}``; with
    ``native``, ``build --native``'s ``{system: (pythonfmu SSP, native SSP)}``); an unknown system is
    refused before anything is built."""
    parser = parser or argparse.ArgumentParser(description=description,
                                               formatter_class=argparse.RawDescriptionHelpFormatter)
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
    parser.add_argument("--no-kernels", action="store_true",
                        help="run the FMUs' plain-float code (CDPR_NATIVE=0 for every FMU of this process)")
    args = parser.parse_args(argv)
    unknown = [system for system in args.systems if system not in ssp_names()]
    if unknown:
        parser.error(f"{', '.join(unknown)}: not a shipped system ({', '.join(ssp_names())})")
    if args.no_kernels:
        os.environ["CDPR_NATIVE"] = "0"     # read by each FMU's cdpr.native when it first loads
    built = build_all(args.build, native=native)
    if native:
        return args, {name: (path, built["native_ssps"][name]) for name, path in built["ssps"].items()}
    return args, built["ssps"]


def main(argv=None):
    args, ssps = benchmark_arguments(argv, __doc__, SYSTEMS, runs=5)
    code = "plain-float code" if args.no_kernels else "native kernels"
    print(f"{code}, {args.stop_time:g} s simulated at 1 ms, median of {args.runs} runs")
    print(f"{'system':24} {'scheme':8} {'wall s':>7} {'wall RTF':>9} {'us/step':>8} {'CPU s':>7} {'CPU RTF':>8} "
          f"{'us/step':>8}")
    steps = round(args.stop_time / 1e-3)
    for system in args.systems:
        for scheme in ("ordered", "jacobi"):
            infos = [simulate(ssps[system], stop_time=args.stop_time, scheme=scheme)[1] for _ in range(args.runs)]
            wall = statistics.median(i["wall_time"] for i in infos)
            cpu = statistics.median(i["cpu_time"] for i in infos)
            print(f"{system:24} {scheme:8} {wall:7.3f} {args.stop_time / wall:8.1f}x {wall / steps * 1e6:8.1f} "
                  f"{cpu:7.3f} {args.stop_time / cpu:7.1f}x {cpu / steps * 1e6:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
