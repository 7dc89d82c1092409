"""Both forms of the FMUs side by side: each system run with pythonfmu FMUs and with native ones
(``cdpr-cosim build --native``), in alternating rounds, 10 s simulated at 1 ms.

    python benchmarks/bench_native.py [--runs N] [--stop-time S] [--robot FILE]... [--libcosim] [SYSTEM ...]

Startup is excluded (the master times the stepping loop only). Prints per system and scheme the
median wall and CPU time of a step (us) of each form and their ratio, the figure of interest: both
forms run in the same rounds, so a load on the machine slows both. ``--robot FILE`` adds every loop
``build --robot FILE --native`` makes for that robot (an 8-cable rigid body, say). The column
``master`` is our master alone on the native system: every FMI call of the loop to a C function that
returns at once (``bench_budget.py``'s stub), CPU time.

``--libcosim`` then runs each system's two ``.ssp`` in libcosim (``python -m orchestrator.libcosim
SSP --no-record``, a process per run, wall time of the steps after the first), alternating the forms
in each round, and prints their ratio too.
"""
import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from bench import benchmark_arguments  # benchmarks/ is on the path when run as a script
from bench_budget import stub_library, stubbed
from bench_libcosim import libcosim_wall

from orchestrator import SimulationError, simulate
from orchestrator.build import build_robots

SYSTEMS = ["paperA_ncgpc_circle", "paperB_case1", "paperB_ncgpc_case1"]
STEP = 1e-3        # s, the shipped systems' communication step


def machine():
    """The processor's name, its cores and the load averages, for the table's caption."""
    cpuinfo = Path("/proc/cpuinfo")
    names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines()
             if line.startswith("model name")] if cpuinfo.is_file() else []
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "unknown"
    return f"{names[0] if names else platform.machine()}, {os.cpu_count()} cores, load {load}"


def _times(ssp, stop_time, scheme):
    """``(wall, CPU)`` seconds of one run's stepping."""
    info = simulate(ssp, stop_time=stop_time, scheme=scheme)[1]
    return info["wall_time"], info["cpu_time"]


def _libcosim(systems, stop_time, runs, steps):
    """Each system's two SSPs in libcosim, alternating, median wall time of ``runs`` rounds."""
    print(f"libcosim: {stop_time:g} s at 1 ms, median of {runs} alternating rounds, wall; {machine()}")
    print(f"{'system':32} {'pythonfmu us':>12} {'native us':>10} {'ratio':>7} {'RTF py':>7} {'RTF nat':>8}")
    for system, (python, native) in systems.items():
        try:
            libcosim_wall(native, stop_time)
        except subprocess.CalledProcessError as exc:      # as in our Jacobi scheme, a loop that does not hold
            print(f"{system:32} fails: {exc.stderr.strip().splitlines()[-1] if exc.stderr.strip() else exc}")
            continue
        rounds = [(libcosim_wall(python, stop_time), libcosim_wall(native, stop_time)) for _ in range(runs)]
        py, na = (statistics.median(r[form] for r in rounds) for form in (0, 1))
        print(f"{system:32} {py / steps * 1e6:12.1f} {na / steps * 1e6:10.2f} {py / na:6.1f}x "
              f"{stop_time / py:6.1f}x {stop_time / na:7.0f}x")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robot", action="append", default=[], type=Path, metavar="FILE",
                        help="also every loop of this robot file, built with --native (repeatable)")
    parser.add_argument("--libcosim", action="store_true", help="also both forms in libcosim")
    args, ssps = benchmark_arguments(argv, __doc__, SYSTEMS, runs=5, native=True, parser=parser)
    systems = {name: ssps[name] for name in args.systems}
    if args.robot:
        built = build_robots(args.robot, args.build / "robots", native=True)
        systems |= {name: (path, built["native_ssps"][name]) for name, path in built["ssps"].items()}
    steps = round(args.stop_time / STEP)
    print(f"{machine()}; {args.stop_time:g} s simulated at 1 ms, median of {args.runs} alternating rounds; "
          f"us per step, wall / CPU; real-time factors by wall time")
    print(f"{'system':32} {'scheme':8} {'pythonfmu':>15} {'native':>13} {'ratio':>13} {'RTF py':>7} "
          f"{'RTF nat':>8} {'master':>7}")
    with tempfile.TemporaryDirectory() as folder:
        stub = stub_library(folder)
        for system, (python, native) in systems.items():
            for scheme in ("ordered", "jacobi"):
                try:
                    _times(native, args.stop_time, scheme)
                except SimulationError as exc:        # a loop that does not hold this long in this scheme
                    print(f"{system:32} {scheme:8} fails: {exc}")
                    continue
                rounds = [(_times(python, args.stop_time, scheme), _times(native, args.stop_time, scheme))
                          for _ in range(args.runs)]
                (wall_py, cpu_py), (wall_na, cpu_na) = (
                    tuple(statistics.median(r[form][k] for r in rounds) for k in (0, 1)) for form in (0, 1))
                with stubbed(stub):
                    alone = statistics.median(_times(native, args.stop_time, scheme)[1] for _ in range(args.runs))
                print(f"{system:32} {scheme:8} {wall_py / steps * 1e6:7.1f} / {cpu_py / steps * 1e6:5.1f} "
                      f"{wall_na / steps * 1e6:5.2f} / {cpu_na / steps * 1e6:5.2f} {wall_py / wall_na:5.1f}x / "
                      f"{cpu_py / cpu_na:4.1f}x {args.stop_time / wall_py:6.1f}x {args.stop_time / wall_na:7.0f}x "
                      f"{alone / steps * 1e6:7.2f}")
    if args.libcosim:
        _libcosim(systems, args.stop_time, args.runs, steps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
