"""``cdpr-cosim sweep``: many co-simulations over a grid or random samples of SSP parameters, run on
dask.distributed by :mod:`orchestrator.parallel`.

A sweep file (TOML) names the systems, the run settings and the swept parameters::

    [sweep]
    name = "paperA_horizons"
    systems = ["paperA_ncgpc_circle"]   # shipped names or .ssp paths; every sample runs on each
    stop_time = 1.0                     # s; also step (s) and scheme, else the SSP's
    samples = 200                       # random samples; without it, the grid of all values
    seed = 1                            # of the random samples
    windows = [[0.0, 0.3]]              # s: metrics.json's error statistics also over these

    [[parameters]]
    name = "horizon"                    # the column of the summary
    set = ["controller.horizon"]        # each variable takes the value itself ...
    values = [0.005, 0.01, 0.02]        # ... one of these (grid), or uniform in range = [a, b]

    [[parameters]]
    name = "dm"
    relative = ["plant.m"]              # ... or its value in the system times (1 + value)
    range = [0.0, 0.2]

Every run gets a folder ``runs/<system>/<index>`` with ``results.csv`` and ``metrics.json``
(:func:`orchestrator.results.write_outputs`, written by this process as each run finishes) and
``parameters.json`` (every parameter of the run, and the sweep's ``sample`` and ``overrides``). A run whose
``metrics.json`` says ``completed`` is not run again, so an interrupted sweep resumes where it stopped;
``plan.json`` keeps the sweep's runs so that another sweep is not resumed into the same folder. At the end:
``summary.csv`` (one row per run), ``statistics.json`` (median and 95th percentile of each error per system) and
``summary.png``.

Every bad input is refused before any run starts: the file's fields, and every swept variable
against the FMUs of every system (:mod:`orchestrator.binding`'s checks, as for a run).
"""
import argparse
import csv
import itertools
import json
import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from orchestrator.binding import bound_parameters, check_system, override
from orchestrator.catalogue import resolve_ssp
from orchestrator.errors import SSPError, SweepError
from orchestrator.loading import LoadedFMU, load_fmus
from orchestrator.parallel import add_engine_arguments, finished, run_many
from orchestrator.ssp import ParameterValue, StrPath, System, read_ssd, unpacked
from orchestrator.stepping import SCHEMES

ERROR_COLUMNS = ("rms", "max_abs")
# metrics.json's pose_error keys -> their summary.csv columns
POSE_COLUMNS = {"mean_norm": "pose_mean_norm", "position_mean_norm": "position_mean_norm",
                "position_max_norm": "position_max_norm", "orientation_mean_abs": "orientation_mean_abs"}
Sweep = Mapping[str, Any]   # a checked sweep file, as load_sweep returns it (plain data, as TOML holds it)
Row = dict[str, Any]        # a row of summary.csv


# -- the sweep file -----------------------------------------------------------------------------
def load_sweep(path: StrPath) -> dict[str, Any]:
    """Read and check a sweep file.

    Returns
    -------
    dict
        ``name``, ``systems`` (names or paths as given), ``options`` (``stop_time``, ``step``,
        ``scheme`` for :func:`orchestrator.stepping.simulate`), ``samples`` (int or None), ``seed``,
        ``parameters``: per swept parameter ``name``, ``mode`` (``"set"`` or ``"relative"``),
        ``variables``, and ``values`` (grid) or ``range`` (random).

    Raises
    ------
    SweepError
        Naming the file and the field.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{path}: no such sweep file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SweepError(f"{path}: not valid TOML: {exc}") from None

    def fail(field: str, message: str) -> NoReturn:
        raise SweepError(f"{path}: {field} {message}")

    head = data.get("sweep")
    if not isinstance(head, dict):
        fail("[sweep]", "is missing")
    unknown = set(head) - {"name", "systems", "stop_time", "step", "scheme", "samples", "seed", "windows"}
    if unknown:
        fail("[sweep]", f"has unknown fields {sorted(unknown)}")
    systems = head.get("systems")
    if not isinstance(systems, list) or not systems or not all(isinstance(s, str) for s in systems):
        fail("sweep.systems", f"= {systems!r} must be a list of system names or .ssp paths")
    options: dict[str, Any] = {}
    for key in ("stop_time", "step"):
        if key in head:
            value = head[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                fail(f"sweep.{key}", f"= {value!r} must be a number > 0 (s)")
            options[key] = float(value)
    if "scheme" in head:
        if head["scheme"] not in SCHEMES:
            fail("sweep.scheme", f"= {head['scheme']!r} must be one of {', '.join(SCHEMES)}")
        options["scheme"] = head["scheme"]
    windows = head.get("windows", [])
    if not isinstance(windows, list) or not all(_is_window(w) for w in windows):
        fail("sweep.windows", f"= {windows!r} must be a list of [start, stop] times (s), start < stop")
    samples = head.get("samples")
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, int) or samples < 1):
        fail("sweep.samples", f"= {samples!r} must be a whole number >= 1")
    seed = head.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        fail("sweep.seed", f"= {seed!r} must be a whole number")
    entries = data.get("parameters")
    if not isinstance(entries, list) or not entries or not all(isinstance(e, dict) for e in entries):
        fail("[[parameters]]", "is missing: a sweep needs at least one swept parameter")
    parameters = [_parameter(entry, i, samples is not None, fail) for i, entry in enumerate(entries)]
    names = [p["name"] for p in parameters]
    if len(set(names)) != len(names):
        fail("[[parameters]]", f"repeat names {names}")
    return {"file": str(path), "name": head.get("name", path.stem), "systems": systems, "options": options,
            "windows": [tuple(map(float, w)) for w in windows], "samples": samples, "seed": seed,
            "parameters": parameters}


def _is_window(window: object) -> bool:
    return (isinstance(window, list) and len(window) == 2
            and all(_finite(t) for t in window) and window[0] < window[1])


def _parameter(entry: dict[str, Any], index: int, random: bool, fail: Callable[[str, str], NoReturn]
               ) -> dict[str, Any]:
    where = f"parameters[{index}]"
    name = entry.get("name")
    if not isinstance(name, str) or not name:
        fail(f"{where}.name", f"= {name!r} must be a non-empty string")
    where = f"parameters[{index}] ({name!r})"
    unknown = set(entry) - {"name", "set", "relative", "values", "range"}
    if unknown:
        fail(where, f"has unknown fields {sorted(unknown)}")
    modes = [mode for mode in ("set", "relative") if mode in entry]
    if len(modes) != 1:
        fail(where, "needs exactly one of set = [...] (the values themselves) or relative = [...] "
                    "(the system's value times 1 + the sample)")
    variables = entry[modes[0]]
    if not isinstance(variables, list) or not variables or not all(isinstance(v, str) and v for v in variables):
        fail(f"{where}.{modes[0]}", f"= {variables!r} must be a list of 'component.variable' names or "
                                    f"settings of the systems")
    parameter: dict[str, Any] = {"name": name, "mode": modes[0], "variables": variables}
    if random:
        low_high = entry.get("range")
        if (not isinstance(low_high, list) or len(low_high) != 2 or not all(_finite(v) for v in low_high)
                or not low_high[0] < low_high[1]):
            fail(f"{where}.range", f"= {low_high!r} must be [low, high] with low < high (sweep.samples "
                                   f"draws uniformly from it)")
        parameter["range"] = [float(v) for v in low_high]
    else:
        values = entry.get("values")
        if not isinstance(values, list) or not values or not all(_finite(v) for v in values):
            fail(f"{where}.values", f"= {values!r} must be a list of numbers (without sweep.samples the "
                                    f"sweep runs the grid of every parameter's values)")
        parameter["values"] = [float(v) for v in values]
    return parameter


def _finite(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def samples(sweep: Sweep) -> list[dict[str, float]]:
    """The swept values of every run: a list of ``{parameter name: value}``, the grid in file order
    (the last parameter varying fastest) or ``sweep["samples"]`` uniform draws from ``seed``."""
    names = [p["name"] for p in sweep["parameters"]]
    if sweep["samples"] is None:
        return [dict(zip(names, point)) for point in itertools.product(*(p["values"] for p in sweep["parameters"]))]
    rng = np.random.default_rng(sweep["seed"])
    low, high = np.array([p["range"] for p in sweep["parameters"]]).T
    return [dict(zip(names, map(float, row))) for row in rng.uniform(low, high, (sweep["samples"], len(names)))]


def system_values(ssp: StrPath, sweep: Sweep) -> dict[str, float]:
    """Check ``ssp`` and every swept variable against its FMUs; returns each one's value in the system.

    The value is the one bound in the SSP (SSD or parameter sets), else the FMU's start value: the
    nominal of a ``relative`` parameter. The system is checked as for a run (``check_system``), each
    swept value as a run checks its overrides (:func:`orchestrator.binding.override`): the variable
    must exist and be a parameter whose type the value is; an Integer one takes whole ``values`` only,
    set as they are. A system setting (``read_ssd``'s ``settings``) is checked on every variable it sets.

    Raises
    ------
    SweepError
        Naming the sweep file, the parameter and the variable.
    """
    with unpacked(ssp) as folder:
        system = read_ssd(folder)
        fmus = load_fmus(system)
        try:
            bound = bound_parameters(system, fmus, folder)
            check_system(system, fmus, bound)
        except SSPError as exc:
            raise SweepError(f"{sweep['file']}: sweep.systems: {exc}") from None
        values: dict[str, float] = {}
        for parameter in sweep["parameters"]:
            origin = f"{sweep['file']}: parameter {parameter['name']!r}"
            for full_name in parameter["variables"]:
                targets = system.settings.get(full_name, [full_name])
                for target in targets:
                    _check_swept(system, fmus, parameter, target, origin)
                component, _, variable = targets[0].partition(".")
                given = bound[component].get(variable)
                values[full_name] = float(given.value) if given else float(fmus[component].variables[variable].start)
    return values


def _check_swept(system: System, fmus: Mapping[str, LoadedFMU], parameter: Mapping[str, Any], full_name: str,
                 origin: str) -> None:
    component, _, variable = full_name.partition(".")
    if component not in fmus:
        raise SweepError(f"{origin}: {full_name} names no component of system {system.name!r} "
                         f"({', '.join(fmus)}) nor one of its settings")
    declared = fmus[component].variables.get(variable)
    if declared is not None and declared.type == "Integer" and (
            parameter["mode"] != "set" or "values" not in parameter
            or not all(float(v).is_integer() for v in parameter["values"])):
        raise SweepError(f"{origin}: {full_name} is an Integer: sweep it with set = [...] over whole "
                         f"values = [...], not {parameter.get('values') or 'a range'}"
                         f"{' relative to its value' if parameter['mode'] != 'set' else ''}")
    for value in parameter.get("values", parameter.get("range")):
        try:
            override(fmus[component], variable, ParameterValue(None, value, None, origin))
        except SSPError as exc:
            raise SweepError(str(exc)) from None


def overrides(parameters: Sequence[Mapping[str, Any]], sample: Mapping[str, float], nominal: Mapping[str, float]
              ) -> dict[str, float]:
    """``{component.variable: value}`` of one run: a sample of every parameter applied to its variables."""
    values: dict[str, float] = {}
    for parameter in parameters:
        value = sample[parameter["name"]]
        for variable in parameter["variables"]:
            values[variable] = value if parameter["mode"] == "set" else nominal[variable] * (1.0 + value)
    return values


# -- running ------------------------------------------------------------------------------------
def plan(sweep: Sweep, resolve: Callable[[str], StrPath]) -> list[dict[str, Any]]:
    """The runs of a sweep, checked: a list of ``{"id", "system", "ssp", "index", "sample",
    "overrides"}``. ``resolve`` maps a system name or path to an SSP path (the CLI builds shipped ones)."""
    draws = samples(sweep)
    runs = []
    for system in sweep["systems"]:
        try:
            ssp = Path(resolve(system))
        except SSPError as exc:
            raise SweepError(f"{sweep['file']}: sweep.systems: {exc}") from None
        nominal = system_values(ssp, sweep)
        for index, sample in enumerate(draws):
            runs.append({"id": f"{ssp.stem}/{index:04d}", "system": ssp.stem, "ssp": str(ssp), "index": index,
                         "sample": sample, "overrides": overrides(sweep["parameters"], sample, nominal)})
    return runs


def run_sweep(sweep: Sweep, out: StrPath, resolve: Callable[[str], StrPath], workers: int | None = None,
              scheduler: str | None = None) -> list[Row]:
    """Run every unfinished run of ``sweep`` into ``out`` (see the module docstring).

    Returns
    -------
    list of dict
        The rows of ``summary.csv``.
    """
    out = Path(out)
    runs = plan(sweep, resolve)
    recorded = {"sweep": {k: sweep[k] for k in ("name", "options", "samples", "seed", "parameters")},
                "runs": [{k: r[k] for k in ("id", "system", "sample", "overrides")} for r in runs]}
    plan_file = out / "plan.json"
    if plan_file.exists() and json.loads(plan_file.read_text()) != json.loads(json.dumps(recorded)):
        raise SweepError(f"{out} holds another sweep (its plan.json differs from {sweep['file']}'s runs); "
                         f"choose another --out")

    def started() -> None:
        out.mkdir(parents=True, exist_ok=True)
        plan_file.write_text(json.dumps(recorded, indent=1) + "\n")

    run_many([{"id": r["id"], "ssp": r["ssp"], "options": {**sweep["options"], "overrides": r["overrides"]},
               "windows": sweep.get("windows", ()),
               "files": {"parameters.json": {"sample": r["sample"], "overrides": r["overrides"]}}} for r in runs],
             out / "runs", workers, scheduler, sweep["name"], started)
    rows = [summary_row(r, json.loads((out / "runs" / r["id"] / "metrics.json").read_text())) for r in runs]
    _write_summary(out, sweep, rows)
    return rows


# -- summary ------------------------------------------------------------------------------------
def summary_row(run: Mapping[str, Any], metrics: Mapping[str, Any]) -> Row:
    """One row of ``summary.csv``: run, system, status, the swept values, errors (m) and wall time (s)."""
    row = {"run": run["id"], "system": run["system"], "status": metrics["status"], **run["sample"]}
    for axis, entry in metrics["tracking_error"].items():
        for key in ERROR_COLUMNS:
            row[f"{axis}_{key}"] = entry.get(key)
    for key, value in metrics.get("pose_error", {}).items():
        row[POSE_COLUMNS[key]] = value
    row["first_saturation_time"] = metrics.get("first_saturation_time")
    row["wall_time"] = metrics.get("wall_time")
    return row


def statistics(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per system and error column (tracking and pose errors), over completed runs: ``n``, ``median``,
    ``p95`` (95th percentile) and ``max`` (m, rad, m-rad)."""
    stats: dict[str, dict[str, Any]] = {}
    for system in dict.fromkeys(r["system"] for r in rows):
        done = [r for r in rows if r["system"] == system and r["status"] == "completed"]
        columns = [c for c in done[0] if c.endswith(tuple(f"_{k}" for k in ERROR_COLUMNS))
                   or c in POSE_COLUMNS.values()] if done else []
        stats[system] = {"runs": len([r for r in rows if r["system"] == system]), "completed": len(done)}
        for column in columns:
            values = np.array([r[column] for r in done], dtype=float)
            stats[system][column] = {"median": float(np.median(values)), "p95": float(np.percentile(values, 95)),
                                     "max": float(np.max(values))}
    return stats


def _write_summary(out: Path, sweep: Sweep, rows: Sequence[Row]) -> None:
    columns = list(dict.fromkeys(key for row in rows for key in row))
    with open(out / "summary.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    (out / "statistics.json").write_text(json.dumps(statistics(rows), indent=2) + "\n")
    _plot_summary(out / "summary.png", sweep, rows)


def _plot_summary(path: Path, sweep: Sweep, rows: Sequence[Row]) -> None:
    """One panel per error column: the errors against the parameter for a one-parameter grid, else
    their distribution per system (empirical CDF)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in rows if r["status"] == "completed"]
    columns = [c for c in dict.fromkeys(k for r in done for k in r) if c.endswith(("_rms", "_max_abs"))]
    if not columns:
        return
    systems = list(dict.fromkeys(r["system"] for r in done))
    against = sweep["parameters"][0]["name"] if sweep["samples"] is None and len(sweep["parameters"]) == 1 else None
    fig, axes = plt.subplots(1, len(columns), figsize=(4.2 * len(columns), 3.6), squeeze=False)
    for ax, column in zip(axes[0], columns):
        scale, unit = (1.0, "rad") if column.startswith("delta_") else (100.0, "cm")
        for system in systems:
            mine = [r for r in done if r["system"] == system]
            if against:
                mine.sort(key=lambda r: r[against])
                ax.plot([r[against] for r in mine], [r[column] * scale for r in mine], "o-", ms=3, label=system)
            else:
                values = np.sort([r[column] * scale for r in mine])
                ax.step(values, np.arange(1, len(values) + 1) / len(values), where="post", label=system)
        if against:
            ax.set(xlabel=against, ylabel=f"{column} ({unit})")
        else:
            ax.set(xlabel=f"{column} ({unit})", ylabel="fraction of runs", xscale="log")
        ax.legend(fontsize=7)
    fig.suptitle(sweep["name"])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# -- command line -------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sweep", type=Path, help="sweep file (TOML), e.g. sweeps/paperA_horizons.toml")
    add_engine_arguments(parser)
    parser.add_argument("--out", type=Path, help="sweep folder (default: results/sweeps/<name>); "
                                                 "finished runs in it are not run again")


def command(args: argparse.Namespace) -> int:
    sweep = load_sweep(args.sweep)
    out = args.out or Path("results") / "sweeps" / sweep["name"]
    try:
        rows = run_sweep(sweep, out, resolve_ssp, args.workers, args.scheduler)
    except KeyboardInterrupt:
        done = sum(finished(folder.parent) for folder in (out / "runs").glob("*/*/metrics.json"))
        print(f"interrupted: {done} runs finished in {out}; the same command resumes the rest")
        return 130
    completed = sum(r["status"] == "completed" for r in rows)
    print(f"{sweep['name']}: {completed} of {len(rows)} runs completed -> {out}")
    for system, entry in statistics(rows).items():
        for column, values in entry.items():
            if isinstance(values, dict):
                print(f"  {system:28} {column:14} median {values['median']:.4g}  p95 {values['p95']:.4g}  "
                      f"max {values['max']:.4g}")
    for row in rows:
        if row["status"] != "completed":
            error = json.loads((out / "runs" / row["run"] / "metrics.json").read_text()).get("error", "")
            print(f"  {row['status']} {row['run']}: {error}")
    return 0 if completed == len(rows) else 1


COMMAND = ("run co-simulations over a grid or random samples of SSP parameters (dask)", add_arguments, command)
