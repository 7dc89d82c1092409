"""Where a step's time goes, by replacing parts with no-ops: 10 s simulated at 1 ms, median of runs.

    python benchmarks/bench_budget.py [--runs N] [--stop-time S] [--no-kernels] [SYSTEM ...]

Three runs of the ordered scheme per system, each timed as the master times its loop (wall and CPU
time of the stepping alone):

- ``whole``: as shipped;
- ``no-op hooks``: every component's ``evaluate()``, ``step()`` and on-demand outputs do nothing
  (after a real initialization), so what is left is the master, pythonfmu's FMI calls and the
  base's bookkeeping;
- ``C stub``: every FMI call the loop makes (getReal, getBoolean, setReal, doStep) goes to a C
  function that returns at once: the master alone.

Prints per step: the whole, the master alone, FMI calls and base bookkeeping (no-op hooks less the
master), and the physics and component code (the whole less the no-op hooks). Needs a C compiler
for the stub.
"""
import contextlib
import ctypes
import gc
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from bench import benchmark_arguments  # benchmarks/ is on the path when run as a script

from orchestrator import exchange, simulate, stepping

SYSTEMS = ["paperA_ncgpc_circle", "paperB_case1"]
STUB_SOURCE = "int cdpr_stub(void *component, const void *a, const void *b, const void *c) { return 0; }\n"


def stub_library(folder):
    """A shared library with one function that returns 0 whatever its arguments."""
    source = Path(folder) / "stub.c"
    source.write_text(STUB_SOURCE)
    library = Path(folder) / "stub.so"
    compiler = next(filter(shutil.which, ("cc", "gcc", "clang")))
    subprocess.run([compiler, "-O2", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    return ctypes.CDLL(str(library))


@contextlib.contextmanager
def patched(module, name, value):
    original = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, original)


def stubbed(library):
    """Every FMI call of the loop goes to the stub, called as the loop calls the FMUs' functions."""
    functions = exchange.fmi_functions
    return patched(exchange, "fmi_functions", lambda unit: dict.fromkeys(functions(unit), library["cdpr_stub"]))


def after_initialization(patch):
    """Each FMU patched by ``patch(unit)`` once it is initialized."""
    initialize = stepping._initialize

    def initialized(unit, *args):
        initialize(unit, *args)
        patch(unit)
    return patched(stepping, "_initialize", initialized)


def no_op_hooks(unit):
    """After the FMU's initialization: its component's hooks and on-demand methods do nothing, its
    outputs keep what they hold (the FMU runs in this process: its instance is found among the objects)."""
    gc.collect()
    for component in [o for o in gc.get_objects() if type(o).__name__ == unit.description.coSimulation.modelIdentifier
                      and getattr(o, "instance_name", None) == unit.name and not hasattr(o, "_benchmark_no_op")]:
        component._benchmark_no_op = True
        component.evaluate = lambda: None
        component.step = lambda t, h: None
        component._demands = [lambda: None for _ in component._demands]


def timed(ssp, stop_time, runs, patch=None):
    """Median wall and CPU time (s) of the stepping loop, run inside ``patch`` (a context manager)."""
    with patch or contextlib.nullcontext():
        infos = [simulate(ssp, stop_time=stop_time, scheme="ordered")[1] for _ in range(runs)]
    return statistics.median(i["wall_time"] for i in infos), statistics.median(i["cpu_time"] for i in infos)


def main(argv=None):
    args, ssps = benchmark_arguments(argv, __doc__, SYSTEMS, runs=5)
    steps = round(args.stop_time / 1e-3)
    code = "plain-float code" if args.no_kernels else "native kernels"
    print(f"{code}, ordered scheme, {args.stop_time:g} s at 1 ms, median of {args.runs} runs; us per step, wall / CPU")
    print(f"{'system':24} {'whole':>13} {'master alone':>13} {'FMI + base':>13} {'physics':>13}")
    with tempfile.TemporaryDirectory() as folder:
        stub = stub_library(folder)
        for system in args.systems:
            whole = timed(ssps[system], args.stop_time, args.runs)
            hooks = timed(ssps[system], args.stop_time, args.runs, after_initialization(no_op_hooks))
            master = timed(ssps[system], args.stop_time, args.runs, stubbed(stub))
            columns = (whole, master, [h - m for h, m in zip(hooks, master)], [w - h for w, h in zip(whole, hooks)])
            print(f"{system:24} " + " ".join(f"{w / steps * 1e6:6.1f}/{c / steps * 1e6:<6.1f}" for w, c in columns))
    return 0


if __name__ == "__main__":
    sys.exit(main())
