"""The ``cdpr-cosim`` command line: a leaf that parses arguments and calls the engine, the analyses
and the studies; nothing imports it."""
import argparse
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import NoReturn

from cdpr import __version__
from cdpr.errors import CDPRError
from orchestrator.analyses.tune_pid import COMMAND as TUNE_PID
from orchestrator.analyses.workspace import COMMAND as WORKSPACE
from orchestrator.animation import COMMAND as ANIMATE
from orchestrator.animation import animate, describe
from orchestrator.binding import check_ssp
from orchestrator.build import build_all, build_robots
from orchestrator.catalogue import BUILD_DIR, ssp_names
from orchestrator.docs import reference_plots, update_catalogue
from orchestrator.errors import OrchestratorError, SSPError
from orchestrator.export import COMMAND as EXPORT
from orchestrator.loading import remove_unpacked_fmus, unpacked_fmu
from orchestrator.results import AXES
from orchestrator.run import run_and_write
from orchestrator.stepping import SCHEMES
from orchestrator.studies.paper_a import COMMAND as DEMO
from orchestrator.studies.report import COMMAND as REPRODUCE
from orchestrator.sweep import COMMAND as SWEEP


def _build_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=BUILD_DIR, help="destination folder (default: build)")
    parser.add_argument("--robot", action="append", default=[], metavar="FILE",
                        help="build this robot's FMUs and a system per controller and trajectory (repeatable; "
                             "a robot file or a bundled robot name) instead of the shipped systems")
    parser.add_argument("--native", action="store_true",
                        help="also the native (C) form of every FMU that has one, in OUT/native/fmus, and the "
                             "systems all of whose components do, packed with them, in OUT/native/ssp")


def _run_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("ssp", help=f"an .ssp archive or folder, or a shipped system: {', '.join(ssp_names())}")
    parser.add_argument("--stop-time", type=float, help="s (default: the SSP's DefaultExperiment)")
    parser.add_argument("--step", type=float, help="communication step, s (default: the SSP's, else 0.001)")
    parser.add_argument("--scheme", choices=SCHEMES, default="ordered")
    parser.add_argument("--ssv", action="append", default=[], metavar="[COMPONENT=]FILE",
                        help="extra parameter set: names component.variable, or a component's own names")
    parser.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                        help="override one parameter (applied last): a number, a whole number, true/false/1/0 or "
                             "text, as the FMU declares the variable")
    parser.add_argument("--out", type=Path, help="results folder (default: results/<system>-<scheme>)")
    parser.add_argument("--window", action="append", default=[], metavar="START:STOP",
                        help="also give the error statistics over this time window (s)")
    parser.add_argument("--no-plots", action="store_true",
                        help="no PNG plots: results.csv, metrics.json and parameters.json only")
    parser.add_argument("--animate", action="store_true", help="also draw the run into animation.gif (real time)")


def _validate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="+", type=Path)


def _catalogue_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--update", type=Path, metavar="README", help="rewrite the catalogue section of this file")
    parser.add_argument("--build", type=Path, default=BUILD_DIR, help="where to build (default: build)")
    parser.add_argument("--plots", type=Path, metavar="DIR", help="also run the shipped systems and draw each FMU's "
                        "outputs in the first that uses it into DIR/<fmu>.png (the project's: docs/reference)")


def _catalogue(args: argparse.Namespace) -> int:
    built = build_all(args.build)
    if args.plots:
        reference_plots(built["ssps"], args.plots)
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


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run one command; returns the exit code: 1 with one message on bad input,
    128 + the signal's number for a run stopped by SIGINT or SIGTERM (what was computed is kept)."""
    parser = argparse.ArgumentParser(prog="cdpr-cosim", description="Build, run, validate and study FMI "
                                     "co-simulations of planar cable-driven parallel robots.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name, (summary, add_arguments, _) in COMMANDS.items():
        add_arguments(subparsers.add_parser(name, help=summary))
    args = parser.parse_args(argv)
    try:
        return COMMANDS[args.command][2](args)
    except ERRORS as exc:
        print(f"error: {exc}", file=sys.stderr)
        info = getattr(exc, "info", {})         # a SimulationError's: the signal that stopped a run
        return 128 + info["signal"] if "signal" in info else 1


def _build(args: argparse.Namespace) -> int:
    built = build_robots(args.robot, args.out, args.native) if args.robot else build_all(args.out, args.native)
    for kind, label in (("fmus", "fmu"), ("ssps", "ssp"), ("native_fmus", "native fmu"), ("native_ssps", "native ssp")):
        for name, path in built.get(kind, {}).items():
            print(f"{label:10} {name:24} {path}")
    for name, reason in built.get("refused", {}).items():
        print(f"refused {name}: {reason}")
    for name, reason in built.get("motionless", {}).items():
        print(f"motionless {name}: its default run does not move: {reason}")
    for platform, reason in built.get("native_not_built", {}).items():
        print(f"not built: the native FMUs' {platform} binaries, {reason}: they carry linux64 and sources/ only")
    return 0


def _parse_overrides(items: Iterable[str]) -> dict[str, str]:
    """``{component.variable: text}`` of ``--set`` items, each value typed where it is bound, as its FMU
    declares the variable (:func:`orchestrator.binding.override`)."""
    overrides: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise SSPError(f"--set {item!r}: expected COMPONENT.VARIABLE=VALUE")
        overrides[name.strip()] = value
    return overrides


def _parse_ssv(items: Iterable[str]) -> list[str | tuple[str, str]]:
    parsed: list[str | tuple[str, str]] = []
    for item in items:
        component, sep, path = item.partition("=")
        parsed.append((component, path) if sep and "/" not in component else item)
    return parsed


def _parse_windows(items: Iterable[str]) -> list[tuple[float, float]]:
    windows = []
    for item in items:
        start, sep, stop = item.partition(":")
        window: tuple[float, float] | None
        try:
            window = (float(start), float(stop))
        except ValueError:
            window = None
        if not sep or window is None or not window[0] < window[1]:
            raise SSPError(f"--window {item!r}: expected START:STOP in s with START < STOP")
        windows.append(window)
    return windows


def _run(args: argparse.Namespace) -> int:
    name = Path(args.ssp).stem
    out = args.out or Path("results") / f"{name}-{args.scheme}"
    _, _, summary = run_and_write(args.ssp, out, plots=not args.no_plots, windows=_parse_windows(args.window),
                                  stop_time=args.stop_time, step=args.step, scheme=args.scheme,
                                  ssv=_parse_ssv(args.ssv), overrides=_parse_overrides(args.set))
    print(f"{summary['system']}: {summary['steps_completed']} steps of {summary['step']} s "
          f"({summary['scheme']}) in {summary['wall_time']:.3f} s, "
          f"{summary['real_time_factor']:.1f}x real time -> {out}")
    for axis, entry in summary["tracking_error"].items():
        unit = AXES[axis]
        print(f"  {axis} error: RMS {entry['rms']:.3e} {unit}, max {entry['max_abs']:.3e} {unit}")
        for window, stats in entry["intervals"].items():
            if stats is not None:
                print(f"    {window} s: RMS {stats['rms']:.3e} {unit}, max {stats['max_abs']:.3e} {unit}")
    if "pose_error" in summary:
        pose = summary["pose_error"]
        print(f"  pose error, mean norm {pose['mean_norm']:.3e} m-rad (position {pose['position_mean_norm']:.3e} m, "
              f"orientation {pose['orientation_mean_abs']:.3e} rad)")
    if summary.get("first_saturation_time") is not None:
        print(f"  torque saturation from t = {summary['first_saturation_time']:.3f} s")
    if args.animate:
        print(describe(animate(out)))
    return 0


def _validate(args: argparse.Namespace) -> int:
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


# name -> (help, add_arguments(parser), run(args) -> exit code); a command in a module of its own
# adds one line here.
Command = tuple[str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]
COMMANDS: dict[str, Command] = {
    "build": ("build every FMU and SSP", _build_arguments, _build),
    "run": ("co-simulate an SSP", _run_arguments, _run),
    "validate": ("validate FMUs and SSPs (exit 0 only if all are valid)", _validate_arguments, _validate),
    "demo": DEMO,
    "catalogue": ("print (or --update README.md with) the catalogue of FMUs and systems; --plots: reference plots",
                  _catalogue_arguments, _catalogue),
    "tune-pid": TUNE_PID,
    "export": EXPORT,
    "animate": ANIMATE,
    "sweep": SWEEP,
    "workspace": WORKSPACE,
    "reproduce": REPRODUCE,
}
ERRORS = (OrchestratorError, CDPRError)   # the bases of the layers the CLI calls: bad input, one message, exit 1


def console_main() -> NoReturn:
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
