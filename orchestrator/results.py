"""What a run leaves behind: ``results.csv``, ``metrics.json``, ``parameters.json`` and PNG plots.

Columns follow one convention: references are ``<component>.<q>_ref`` and the measured quantity is
``plant.<q>`` (the SSDs name the robot component ``plant``); torques are ``*.tau[i]`` of the
controller, tensions ``plant.T[i]``, torque saturation a Boolean ``*.saturated``.
"""
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray

AXES = {"x": "m", "y": "m", "delta": "rad"}   # the pose axes a run may track, and their units
CSV_BLOCK_ROWS = 10_000    # rows formatted and written at a time when a whole result is written
Result = NDArray[np.void]  # a run's rows: a structured array of float64 fields, time (s) then component.variable


def column_names(result: Result) -> tuple[str, ...]:
    """The columns of a result, ``time`` first: the fields of its structured dtype."""
    names = result.dtype.names
    assert names is not None, "a result is a structured array"
    return names


def write_csv(path: str | os.PathLike[str], result: Result) -> None:
    """Write a structured result array as CSV: header ``time,component.variable,...``, 17 digits."""
    with open(path, "wb", buffering=0) as file:
        _write_rows(file, result, header=True)


def _write_rows(file: BinaryIO, rows: Result, header: bool) -> None:
    """Append ``rows`` (a structured array) to an unbuffered binary ``file``, each block of at most
    :data:`CSV_BLOCK_ROWS` in one write, so that a process killed at any moment leaves whole lines.

    The text is what ``numpy.savetxt(..., delimiter=",", fmt="%.17g")`` writes, byte for byte.
    """
    names = column_names(rows)
    line = ",".join(["%.17g"] * len(names)) + "\n"
    table = rows.view(np.float64).reshape(len(rows), len(names))
    if header:
        file.write((",".join(names) + "\n").encode())
    for start in range(0, len(rows), CSV_BLOCK_ROWS):
        file.write("".join([line % tuple(r) for r in table[start:start + CSV_BLOCK_ROWS].tolist()]).encode())


class ResultWriter:
    """The outputs of one run in ``out_dir``, written as the run goes.

    :meth:`write` appends rows to ``results.csv`` as they are computed (give it as the master's
    ``on_rows``), each block in one unbuffered write: a run stopped or killed at any moment leaves
    a CSV of whole rows. When it starts the CSV it removes the ``metrics.json`` and
    ``parameters.json`` an earlier run left, which would describe other rows. :meth:`finish` writes
    the rows not yet written, then ``metrics.json``, ``parameters.json`` (``{"components":
    {component: {parameter: value}}}``, every parameter as the run set it: what
    :mod:`orchestrator.animation` draws the robot from) and the plots.
    """

    def __init__(self, out_dir: str | os.PathLike[str], windows: Iterable[tuple[float, float]] = ()) -> None:
        self.out_dir = Path(out_dir)
        self.windows = tuple(windows)
        self.rows = 0
        self._file: BinaryIO | None = None

    def write(self, rows: Result) -> None:
        """Append ``rows`` (the next rows of the result) to ``results.csv``."""
        header = self._file is None
        if self._file is None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            for stale in ("metrics.json", "parameters.json"):
                (self.out_dir / stale).unlink(missing_ok=True)
            # kept open across calls (each a block of rows) and closed by close(), so no context manager
            self._file = open(self.out_dir / "results.csv", "wb", buffering=0)  # noqa: SIM115
        _write_rows(self._file, rows, header)
        self.rows += len(rows)

    def finish(self, result: Result, info: dict[str, Any], plots: bool = True) -> dict[str, Any]:
        """Complete ``results.csv`` with the rows of ``result`` not yet written, close it, and write
        ``metrics.json``, ``parameters.json`` (when ``info`` has the run's ``parameters``) and (if
        ``plots``) the PNG plots. Returns the metrics dictionary."""
        try:
            self.write(result[self.rows:])
        finally:
            self.close()
        summary = metrics(result, info, self.windows)
        if "parameters" in info:
            write_json(self.out_dir / "parameters.json", {"components": info["parameters"]})
        write_json(self.out_dir / "metrics.json", summary)
        if plots and len(result) > 1:
            plot_run(self.out_dir, result)
        return summary

    def close(self) -> None:
        """Close ``results.csv`` (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None


def write_json(path: str | os.PathLike[str], data: Any) -> None:
    """Write ``data`` as indented JSON, aside and renamed: a process killed meanwhile leaves no
    half-written file."""
    partial = Path(f"{path}.partial")
    partial.write_text(json.dumps(data, indent=2, default=_json_default) + "\n")
    os.replace(partial, path)


def read_csv(path: str | os.PathLike[str]) -> Result:
    """Read a ``results.csv`` back into a structured array (the inverse of :func:`write_csv`)."""
    # genfromtxt gives a 0-d array for a single row: a run that failed at its first step
    return np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True, deletechars="", dtype=np.float64))


def column(result: Result, suffix: str, component: str | None = None) -> NDArray[np.float64] | None:
    """The first column named ``component.suffix`` (or ``*.suffix``), or None."""
    for name in column_names(result):
        head, _, tail = name.partition(".")
        if tail == suffix and (component is None or head == component):
            return result[name]
    return None


def _window(values: NDArray[np.float64], mask: NDArray[np.bool_]) -> dict[str, float] | None:
    chosen = values[mask]
    if chosen.size == 0:
        return None
    return {"rms": float(np.sqrt(np.mean(chosen ** 2))), "max_abs": float(np.max(np.abs(chosen)))}


def tracking_errors(result: Result) -> dict[str, NDArray[np.float64]]:
    """``{axis: reference - measured}`` for every axis that has both a reference and a plant output."""
    errors: dict[str, NDArray[np.float64]] = {}
    for axis in AXES:
        reference, measured = column(result, f"{axis}_ref"), column(result, axis, "plant")
        if reference is not None and measured is not None:
            errors[axis] = reference - measured
    return errors


def metrics(result: Result, info: dict[str, Any], windows: Sequence[tuple[float, float]] = ()) -> dict[str, Any]:
    """Summary of a run as plain data (what ``metrics.json`` holds).

    Parameters
    ----------
    result : numpy structured array
        As returned by :func:`orchestrator.simulate`.
    info : dict
        The run's info (scheme, step, wall time, error).
    windows : sequence of (float, float)
        Time windows (s) over which the error statistics are also given (``tracking_error/<axis>/
        intervals/<a>-<b>``); none by default.

    Returns
    -------
    dict
        Tracking error RMS and maximum per axis (m, rad) over the run and each window; when x, y and
        delta are all tracked, the pose error's mean norm (m-rad: position and angle in one norm), with
        the mean and largest position error norm (m) and mean absolute orientation error (rad) apart;
        first time of torque saturation (s, None if never), slack cables (first time, fraction of
        samples, which), tension and torque ranges, the run's settings.
    """
    time = result["time"]
    simulated = float(time[-1] - time[0]) if len(time) else 0.0
    summary: dict[str, Any] = {
        "system": info.get("system"),
        "status": info.get("status", "failed" if info.get("error") else "completed"),
        "error": info.get("error"),
        "scheme": info.get("scheme"),
        "step": info.get("step"),
        "start_time": info.get("start_time"),
        "stop_time": info.get("stop_time"),
        "steps_completed": max(len(time) - 1, 0),
        "simulated_time": simulated,
        "wall_time": info.get("wall_time"),
        "real_time_factor": simulated / info["wall_time"] if info.get("wall_time") else None,
        "warnings": info.get("warnings", []),
        "tracking_error": {},
    }
    errors = tracking_errors(result)
    for axis, error in errors.items():
        entry: dict[str, Any] = _window(error, np.ones(len(error), bool)) or {}   # rms, max_abs and intervals
        entry["intervals"] = {f"{a:g}-{b:g}": _window(error, (time >= a - 1e-12) & (time <= b + 1e-12))
                              for a, b in windows}
        summary["tracking_error"][axis] = entry
    if len(errors) == len(AXES):
        summary["pose_error"] = {
            "mean_norm": float(np.mean(np.sqrt(sum(e ** 2 for e in errors.values())))),
            "position_mean_norm": float(np.mean(np.hypot(errors["x"], errors["y"]))),
            "position_max_norm": float(np.max(np.hypot(errors["x"], errors["y"]))) if len(time) else None,
            "orientation_mean_abs": float(np.mean(np.abs(errors["delta"]))),
        }
    slack = [n for n in column_names(result) if n.partition(".")[2].startswith("slack[")]
    if slack and len(time):
        flags = np.column_stack([result[n] > 0.5 for n in slack])
        hits = np.flatnonzero(flags.any(axis=1))
        summary["slack"] = {"first_time": float(time[hits[0]]) if hits.size else None,
                            "fraction": float(np.mean(flags.any(axis=1))),
                            "cables": [n for n, f in zip(slack, flags.T) if f.any()]}
    saturated = column(result, "saturated")
    if saturated is not None:
        hits = np.flatnonzero(saturated > 0.5)
        summary["first_saturation_time"] = float(time[hits[0]]) if hits.size else None
        summary["saturated_fraction"] = float(np.mean(saturated > 0.5)) if len(saturated) else 0.0
    for key, prefix, component in (("tension", "T[", "plant"), ("torque", "tau[", None)):
        names = [n for n in column_names(result) if n.partition(".")[2].startswith(prefix)
                 and (component is None or n.partition(".")[0] == component)]
        if names and len(time):
            values = np.concatenate([result[n] for n in names])
            summary[key] = {"min": float(np.min(values)), "max": float(np.max(values))}
    return summary


def write_outputs(out_dir: str | os.PathLike[str], result: Result, info: dict[str, Any], plots: bool = True,
                  windows: Iterable[tuple[float, float]] = ()) -> dict[str, Any]:
    """Write ``results.csv``, ``metrics.json`` (with the error statistics over ``windows``, s) and
    (if ``plots``) the PNG plots into ``out_dir``.

    Returns the metrics dictionary.
    """
    return ResultWriter(out_dir, windows).finish(result, info, plots)


def _json_default(value: object) -> object:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{value!r} is not JSON serialisable")


def plot_run(out_dir: str | os.PathLike[str], result: Result) -> None:
    """Path vs reference, tracking errors, torques and tensions, one PNG each."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    time = result["time"]
    figures = []
    x_ref, y_ref = column(result, "x_ref"), column(result, "y_ref")
    x, y = column(result, "x", "plant"), column(result, "y", "plant")
    if x is not None and y is not None:
        fig, ax = plt.subplots(figsize=(5, 5))
        if x_ref is not None and y_ref is not None:
            ax.plot(x_ref, y_ref, "k--", lw=1, label="reference")
        ax.plot(x, y, lw=1.2, label="end-effector")
        ax.set(xlabel="x (m)", ylabel="y (m)", title="Path", aspect="equal")
        ax.legend()
        figures.append(("path.png", fig))
    errors = tracking_errors(result)
    if errors:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for axis, error in errors.items():
            ax.plot(time, error * (1e3 if axis != "delta" else 1.0), lw=1,
                    label=f"{axis} ({'mm' if axis != 'delta' else 'rad'})")
        ax.set(xlabel="time (s)", ylabel="reference - measured", title="Tracking error")
        ax.legend()
        figures.append(("errors.png", fig))
    for filename, prefix, component, label in (("torques.png", "tau[", None, "torque (N m)"),
                                                ("tensions.png", "T[", "plant", "tension (N)")):
        names = [n for n in column_names(result) if n.partition(".")[2].startswith(prefix)
                 and (component is None or n.partition(".")[0] == component)]
        if names:
            fig, ax = plt.subplots(figsize=(7, 3.5))
            for n in names:
                ax.plot(time, result[n], lw=1, label=n)
            ax.set(xlabel="time (s)", ylabel=label)
            ax.legend(fontsize=7)
            figures.append((filename, fig))
    for filename, fig in figures:
        fig.tight_layout()
        fig.savefig(Path(out_dir) / filename, dpi=110)
        plt.close(fig)

