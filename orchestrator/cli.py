"""The ``cdpr-cosim`` command line."""
import argparse
import contextlib
import os
import signal
import sys
import threading
from pathlib import Path

from cdpr.robot import RobotError
from orchestrator.binding import check_ssp
from orchestrator.build import build_all, ssp_names
from orchestrator.docs import update_catalogue
from orchestrator.errors import OrchestratorError, SimulationError, SSPError
from orchestrator.export import COMMAND as EXPORT
from orchestrator.loading import remove_unpacked_fmus, unpacked_fmu
from orchestrator.report import COMMAND as REPRODUCE
from orchestrator.results import ResultWriter
from orchestrator.stepping import SCHEMES, simulate
from orchestrator.sweep import COMMAND as SWEEP
from orchestrator.tune_pid import COMMAND as TUNE_PID
from orchestrator.workspace_cli import COMMAND as WORKSPACE

BUILD_DIR = Path("build")
PAPER_A = {  # paper A's least-squares average errors (cm), Figures 9-10: (NCGPC, CTC)
    ("x", "0-0.3"): (0.04, 0.2), ("x", "0.5-0.8"): (0.2, 0.8),
    ("y", "0-0.3"): (0.2, 0.8), ("y", "0.5-0.8"): (0.1, 0.4),
}


def _build_arguments(parser):
    parser.add_argument("--out", type=Path, default=BUILD_DIR, help="destination folder (default: build)")


def _run_arguments(parser):
    parser.add_argument("ssp", help=f"an .ssp archive or folder, or a shipped system: {', '.join(ssp_names())}")
    parser.add_argument("--stop-time", type=float, help="s (default: the SSP's DefaultExperiment)")
    parser.add_argument("--step", type=float, help="communication step, s (default: the SSP's, else 0.001)")
    parser.add_argument("--scheme", choices=SCHEMES, default="ordered")
    parser.add_argument("--ssv", action="append", default=[], metavar="[COMPONENT=]FILE",
                        help="extra parameter set: names component.variable, or a component's own names")
    parser.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                        help="override one parameter (applied last)")
    parser.add_argument("--out", type=Path, help="results folder (default: results/<system>-<scheme>)")
    parser.add_argument("--no-plots", action="store_true", help="write results.csv and metrics.json only")


def _validate_arguments(parser):
    parser.add_argument("paths", nargs="+", type=Path)


def _catalogue_arguments(parser):
    parser.add_argument("--update", type=Path, metavar="README", help="rewrite the catalogue section of this file")
    parser.add_argument("--build", type=Path, default=BUILD_DIR, help="where to build (default: build)")


def _catalogue(args):
    build_all(args.build)
    catalogue = (args.build / "catalogue.md").read_text()
    if args.update:
        try:
            updated = update_catalogue(args.update.read_text(), catalogue)
        except ValueError as exc:
            print(f"error: {args.update}: {exc}", file=sys.stderr)
            return 1
        args.update.write_text(updated)
        print(f"catalogue of {args.update} updated")
    else:
        print(catalogue, end="")
    return 0


def _demo_arguments(parser):
    parser.add_argument("--out", type=Path, default=Path("results/demo"))


def main(argv=None):
    """Parse ``argv`` and run one command; returns the exit code: 1 with one message on bad input,
    128 + the signal's number for a run stopped by SIGINT or SIGTERM (what was computed is kept)."""
    parser = argparse.ArgumentParser(prog="cdpr-cosim", description=__doc__)
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name, (summary, add_arguments, _) in COMMANDS.items():
        add_arguments(subparsers.add_parser(name, help=summary))
    args = parser.parse_args(argv)
    try:
        return COMMANDS[args.command][2](args)
    except ERRORS as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 128 + exc.info["signal"] if "signal" in getattr(exc, "info", {}) else 1


def _build(args):
    built = build_all(args.out)
    for kind, paths in built.items():
        for name, path in paths.items():
            print(f"{kind[:-1]:4} {name:24} {path}")
    return 0


def resolve_ssp(name_or_path):
    """A path to an SSP, building the shipped systems into ``build/`` when a bare name is given."""
    path = Path(name_or_path)
    if path.exists():
        return path
    if name_or_path in ssp_names():
        built = BUILD_DIR / "ssp" / f"{name_or_path}.ssp"
        if not built.exists():
            build_all(BUILD_DIR)
        return built
    raise SSPError(f"{name_or_path}: no such file, and not a shipped system ({', '.join(ssp_names())})")


def _parse_overrides(items):
    overrides = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            overrides[name.strip()] = float(value)
        except ValueError:
            raise SSPError(f"--set {item!r}: expected COMPONENT.VARIABLE=NUMBER") from None
        if not sep:
            raise SSPError(f"--set {item!r}: expected COMPONENT.VARIABLE=NUMBER")
    return overrides


def _parse_ssv(items):
    parsed = []
    for item in items:
        component, sep, path = item.partition("=")
        parsed.append((component, path) if sep and "/" not in component else item)
    return parsed


def run_and_write(ssp, out, plots=True, **options):
    """Run one SSP, writing ``results.csv`` into ``out`` as it goes, then its metrics and plots.

    SIGINT or SIGTERM stops the run at its next block of rows (see :func:`_stop_on_signals`). On a
    failure or a stop what was computed is written, with status ``failed`` or ``interrupted`` (and
    ``info["signal"]``), then the :class:`SimulationError` re-raised.
    """
    writer = ResultWriter(out)
    with _stop_on_signals() as received, contextlib.closing(writer):
        def on_rows(rows):
            writer.write(rows)
            if received:
                return f"interrupted by {signal.Signals(received[0]).name} after t = {rows['time'][-1]:.6g} s"
            return None

        try:
            result, info = simulate(resolve_ssp(ssp), warn=lambda m: print(f"warning: {m}", file=sys.stderr),
                                    on_rows=on_rows, **options)
        except SimulationError as exc:
            if exc.result is not None:
                exc.info.setdefault("status", "failed")
                if received:
                    exc.info["signal"] = int(received[0])
                writer.finish(exc.result, exc.info, plots=plots)
                print(f"{len(exc.result)} completed communication points kept in {out}", file=sys.stderr)
            raise
        return result, info, writer.finish(result, info, plots=plots)


@contextlib.contextmanager
def _stop_on_signals():
    """For the time of a run, make SIGINT and SIGTERM ask it to stop at its next block of rows
    instead of killing it, so that every completed step is kept; a second signal acts as usual.

    Yields the list of signals received. The master's loop calls into the FMUs' Python code, so
    the handler only takes note: an exception raised there would fail an FMU, not stop the run.
    Handlers can only be set in the main thread; elsewhere (a worker) nothing changes.
    """
    received = []
    previous = {}

    def ask_to_stop(signum, frame):
        received.append(signum)
        for number, handler in previous.items():
            signal.signal(number, handler)

    if threading.current_thread() is threading.main_thread():
        previous = {number: signal.signal(number, ask_to_stop) for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _run(args):
    name = Path(args.ssp).stem
    out = args.out or Path("results") / f"{name}-{args.scheme}"
    _, _, summary = run_and_write(args.ssp, out, plots=not args.no_plots, stop_time=args.stop_time,
                                  step=args.step, scheme=args.scheme, ssv=_parse_ssv(args.ssv),
                                  overrides=_parse_overrides(args.set))
    print(f"{summary['system']}: {summary['steps_completed']} steps of {summary['step']} s "
          f"({summary['scheme']}) in {summary['wall_time']:.3f} s, "
          f"{summary['real_time_factor']:.1f}x real time -> {out}")
    for axis, entry in summary["tracking_error"].items():
        print(f"  {axis} error: RMS {entry['rms']:.3e} m, max {entry['max_abs']:.3e} m")
    if summary.get("first_saturation_time") is not None:
        print(f"  torque saturation from t = {summary['first_saturation_time']:.3f} s")
    return 0


def _validate(args):
    from fmpy.validation import validate_fmu

    failures = 0
    for path in args.paths:
        try:
            if path.suffix == ".fmu":   # unpacked and its model description read safely first
                problems = validate_fmu(unpacked_fmu(path))
            else:
                problems = []
                for warning in check_ssp(path):
                    print(f"warning: {path}: {warning}")
        except SSPError as exc:
            problems = [str(exc)]
        status = "valid" if not problems else "INVALID"
        print(f"{status:8} {path}")
        for problem in problems:
            print(f"         {problem}")
        failures += bool(problems)
    return 1 if failures else 0


def _demo(args):
    build_all(BUILD_DIR)
    runs = {}
    for controller in ("ncgpc", "ctc"):
        system = f"paperA_{controller}_circle"
        result, _, summary = run_and_write(BUILD_DIR / "ssp" / f"{system}.ssp", args.out / system)
        runs[controller] = (result, summary)
    print("Paper A, circle reference, nominal plant, 1 ms, ordered scheme")
    print(f"{'axis':4} {'window s':9} {'NCGPC RMS cm':>13} {'CTC RMS cm':>11} {'paper NCGPC':>12} {'paper CTC':>10}")
    for (axis, window), (paper_ncgpc, paper_ctc) in PAPER_A.items():
        ours = [runs[c][1]["tracking_error"][axis]["intervals"][window]["rms"] * 100 for c in ("ncgpc", "ctc")]
        print(f"{axis:4} {window:9} {ours[0]:13.5f} {ours[1]:11.5f} {paper_ncgpc:12.2f} {paper_ctc:10.2f}")
    for controller in ("ncgpc", "ctc"):
        t = runs[controller][1].get("first_saturation_time")
        print(f"{controller.upper():5} torque saturation from t = {t if t is None else round(t, 3)} s")
    _comparison_plot(args.out / "comparison.png", {c.upper(): r for c, (r, _) in runs.items()})
    print(f"plots and results in {args.out}")
    return 0


def _comparison_plot(path, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for label, result in results.items():
        axes[0].plot(result["plant.x"], result["plant.y"], lw=1, label=label)
        for ax, axis in zip(axes[1:], ("x", "y")):
            ax.plot(result["time"], (result[f"trajectory.{axis}_ref"] - result[f"plant.{axis}"]) * 100,
                    lw=1, label=label)
    first = next(iter(results.values()))
    axes[0].plot(first["trajectory.x_ref"], first["trajectory.y_ref"], "k--", lw=0.8, label="reference")
    axes[0].set(xlabel="x (m)", ylabel="y (m)", title="Path", aspect="equal")
    for ax, axis in zip(axes[1:], ("x", "y")):
        ax.set(xlabel="time (s)", ylabel=f"{axis} error (cm)", title=f"{axis} tracking error")
    for ax in axes:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# name -> (help, add_arguments(parser), run(args) -> exit code); a command in a module of its own
# adds one line here.
COMMANDS = {
    "build": ("build every FMU and SSP", _build_arguments, _build),
    "run": ("co-simulate an SSP", _run_arguments, _run),
    "validate": ("validate FMUs and SSPs (exit 0 only if all are valid)", _validate_arguments, _validate),
    "demo": ("build, run NCGPC and CTC on paper A's circle, compare", _demo_arguments, _demo),
    "catalogue": ("print (or --update README.md with) the catalogue of FMUs and systems",
                  _catalogue_arguments, _catalogue),
    "tune-pid": TUNE_PID,
    "export": EXPORT,
    "sweep": SWEEP,
    "workspace": WORKSPACE,
    "reproduce": REPRODUCE,
}
ERRORS = (OrchestratorError, RobotError)   # the layers' bases: bad input, one message, exit code 1


def console_main():
    """The ``cdpr-cosim`` script: :func:`main`, then an exit that skips native library teardown.

    pythonfmu's binaries start a thread per loaded library; at interpreter teardown glibc was seen
    to abort freeing those threads' storage ("corrupted double-linked list") after a complete,
    correct run. Everything is written and flushed before, so nothing is lost by skipping it.
    """
    code = main()
    remove_unpacked_fmus()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    console_main()
