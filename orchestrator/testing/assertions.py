"""Assertions on a co-simulation's outputs that read as requirements and fail with the evidence.

Each takes a :class:`orchestrator.testing.runs.Run` and raises :class:`AssertionError` whose message names the
column, the time, the value and the bound, and the path of a plot of the offending signals (PNG, matplotlib's
Agg backend) saved in the run's ``output_dir`` (the test's ``tmp_path`` under the ``cosim`` fixture), else in a
new temporary folder. Times are s; values in the columns' units.
"""
import re
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orchestrator.results import AXES
from orchestrator.testing.runs import Run

SLACK = 1e-12                  # s: a sample at a window's end belongs to it (as metrics.json's windows)
CABLE_TENSION = re.compile(r"^T\[\d+\]$")
MOTOR_TORQUE = re.compile(r"^tau\[\d+\]$")


def assert_tracks(run: Run, within: float | Mapping[str, float], window: tuple[float, float] | None = None,
                  axes: Sequence[str] | None = None) -> None:
    """The end-effector tracks its reference: ``|reference - plant|`` at most ``within`` on every axis.

    Parameters
    ----------
    run : Run
    within : float or dict
        The bound, m (rad for ``delta``), or ``{axis: bound}``.
    window : (start, stop), optional
        The time window the bound holds over, s, both ends included; by default the whole run.
    axes : sequence of str, optional
        Of ``x``, ``y``, ``delta``; by default every axis the run tracks (a ``*.<axis>_ref`` column and
        ``plant.<axis>``), and those of ``within`` when it is a dict.
    """
    __tracebackhide__ = True
    tracked = _tracked_axes(run)
    axes = list(axes or (within if isinstance(within, Mapping) else tracked))
    missing = [a for a in axes if a not in tracked]
    if missing or not axes:
        raise ValueError(f"the run of {run.system} does not track {', '.join(missing) or 'any axis'}: it tracks "
                         f"{', '.join(tracked) or 'none'} (a *.<axis>_ref column and plant.<axis>)")
    start, stop = window if window is not None else (run.time[0], run.time[-1])
    inside = _between(run.time, start, stop)
    for axis in axes:
        bound = within[axis] if isinstance(within, Mapping) else within
        reference, measured = tracked[axis]
        error = run[reference] - run[measured]
        beyond = inside & ~(np.abs(error) <= bound)
        if beyond.any():
            k = int(np.argmax(beyond))
            worst = int(np.flatnonzero(inside)[np.argmax(np.abs(error[inside]))])
            unit = AXES[axis]
            plot = failure_plot(run, f"tracks-{axis}", [
                {"title": f"{measured} and its reference", "lines": [measured, reference]},
                {"title": f"error {reference} - {measured} ({unit})", "values": {"error": error},
                 "band": (-bound, bound), "span": (start, stop), "mark": (run.time[k], error[k])}])
            raise AssertionError(
                f"{measured} does not track {reference} within {bound:g} {unit} over {start:g}-{stop:g} s: at "
                f"t = {run.time[k]:.6g} s the error {reference} - {measured} = {_shown(error[k], bound)} {unit} "
                f"({measured} = {run[measured][k]:.10g}, {reference} = {run[reference][k]:.10g}), beyond the bound "
                f"{bound:g} {unit}; the largest |error| is {abs(error[worst]):.4g} {unit} at "
                f"t = {run.time[worst]:.6g} s. Plot: {plot}")


def assert_no_saturation(run: Run, before: float | None = None, bounds: tuple[float, float] | None = None) -> None:
    """No motor torque saturates before ``before`` (s; the whole run by default).

    Saturated means the controller's ``saturated`` flag is set, or, given ``bounds`` ``(tau_min, tau_max)``
    (N m), a torque ``*.tau[i]`` at or beyond a bound. Without ``bounds`` the flag is read where the run
    records one, else the bounds are the ``tau_min`` and ``tau_max`` parameters of the component giving the
    torques. The flag is the better witness where there is one: a controller that distributes its torques
    within the bounds (paper A's) may hold one on a bound while it still gives the wrench it wants.
    """
    __tracebackhide__ = True
    torques = [c for c in run.columns if MOTOR_TORQUE.match(c.partition(".")[2])]
    flags = [c for c in run.columns if c.partition(".")[2] == "saturated"]
    stop = run.time[-1] + 1.0 if before is None else before
    early = run.time < stop
    window = "" if before is None else f" before {before:g} s"
    known = ((tuple(bounds), ("tau_min", "tau_max")) if bounds is not None
             else _parameter_pair(run, torques, "tau_min", "tau_max"))
    if bounds is None and flags:
        flag = flags[0]
        hits = early & (run[flag] > 0.5)
        if hits.any():
            k = int(np.argmax(hits))
            detail = ""
            if known is not None and torques:
                nearest = min(torques, key=lambda c: min(abs(run[c][k] - known[0][0]), abs(run[c][k] - known[0][1])))
                side = 0 if abs(run[nearest][k] - known[0][0]) <= abs(run[nearest][k] - known[0][1]) else 1
                detail = (f"; then {nearest} = {run[nearest][k]:.6g} N.m, at its bound {known[1][side]} = "
                          f"{known[0][side]:g} N.m")
            plot = failure_plot(run, "saturation", [
                {"title": "torques (N m)", "lines": torques, "band": known[0] if known else None,
                 "span": (run.time[0], stop), "mark": (run.time[k], run[torques[0]][k] if torques else 1.0)},
                {"title": flag, "lines": [flag], "mark": (run.time[k], 1.0)}])
            raise AssertionError(f"{flag} is set at t = {run.time[k]:.6g} s: the torques saturate{window}{detail}. "
                                 f"Plot: {plot}")
        return
    if known is None or not torques:
        raise ValueError(f"the run of {run.system} records no saturated flag and its torques "
                         f"({', '.join(torques) or 'none'}) no tau_min, tau_max: give bounds=(tau_min, tau_max)")
    (low, high), names = known
    at = np.column_stack([early & ((run[c] <= low) | (run[c] >= high)) for c in torques])
    if at.any():
        k = int(np.flatnonzero(at.any(axis=1))[0])            # the first time, the first torque on a bound then
        column = torques[int(np.argmax(at[k]))]
        side = 0 if run[column][k] <= low else 1
        plot = failure_plot(run, "saturation", [
            {"title": "torques (N m)", "lines": torques, "band": (low, high), "span": (run.time[0], stop),
             "mark": (run.time[k], run[column][k])}])
        raise AssertionError(f"{column} = {_shown(run[column][k], (low, high)[side])} N.m at t = {run.time[k]:.6g} s "
                             f"is at or beyond its bound "
                             f"{names[side]} = {(low, high)[side]:g} N.m: the torques saturate{window}. Plot: {plot}")


def assert_tensions_within(run: Run, bounds: tuple[float, float] | None = None, until: float | None = None,
                           tolerance: float = 0.0) -> None:
    """Every cable tension ``*.T[i]`` (N) within ``bounds`` ``(T_min, T_max)`` up to ``until`` (s; the whole run
    by default), give or take ``tolerance`` (N). Without ``bounds``, the ``T_min`` and ``T_max`` parameters the
    run's components agree on."""
    __tracebackhide__ = True
    tensions = [c for c in run.columns if CABLE_TENSION.match(c.partition(".")[2])]
    if not tensions:
        raise ValueError(f"the run of {run.system} records no cable tensions (*.T[i])")
    if bounds is None:
        known = _parameter_pair(run, None, "T_min", "T_max")
        if known is None:
            raise ValueError(f"no component of {run.system} gives both T_min and T_max: give bounds=(T_min, T_max)")
        (low, high), names = known
        origin = f" (the bounds are {names[0]} and {names[1]})"
    else:
        (low, high), names, origin = bounds, ("T_min", "T_max"), ""
    stop = run.time[-1] if until is None else until
    early = run.time <= stop + SLACK
    outside = np.column_stack([early & ~((run[c] >= low - tolerance) & (run[c] <= high + tolerance)) for c in tensions])
    if outside.any():
        k = int(np.flatnonzero(outside.any(axis=1))[0])       # the first time, the first cable out then
        column = tensions[int(np.argmax(outside[k]))]
        side = 0 if run[column][k] < low - tolerance else 1
        count = int(outside.sum())
        plot = failure_plot(run, "tensions", [
            {"title": "cable tensions (N)", "lines": tensions, "band": (low, high), "span": (run.time[0], stop),
             "mark": (run.time[k], run[column][k])}])
        raise AssertionError(
            f"{column} = {_shown(run[column][k], (low, high)[side])} N at t = {run.time[k]:.6g} s is "
            f"{('below', 'above')[side]} its bound "
            f"{names[side].split('.')[-1]} = {(low, high)[side]:g} N{origin}"
            f"{f' (tolerance {tolerance:g} N)' if tolerance else ''}; {count} samples of the tensions are "
            f"outside [{low:g}, {high:g}] N up to t = {stop:g} s. Plot: {plot}")


def assert_settles(run: Run, within: float, by: float, column: str | None = None,
                   target: float | str | None = None, axes: Sequence[str] | None = None) -> None:
    """A signal stays within ``within`` of its target from ``by`` (s) to the end of the run.

    By default the signals are the tracking errors of ``axes`` (every tracked axis): ``|reference - plant|``
    at most ``within`` (m, rad). Given ``column``, ``|column - target|`` at most ``within``, the target a
    number or another column (by default the column's reference, ``plant.x`` -> ``*.x_ref``).
    """
    __tracebackhide__ = True
    if by > run.time[-1]:
        raise ValueError(f"the run of {run.system} ends at t = {run.time[-1]:g} s, before by = {by:g} s")
    tracked = _tracked_axes(run)
    signals: list[tuple[str, float | str, str]]     # (measured column, target: a number or a column, unit)
    if column is None:
        chosen = list(axes or tracked)
        if not chosen:
            raise ValueError(f"the run of {run.system} tracks no axis: give column= and target=")
        signals = [(tracked[a][1], tracked[a][0], AXES[a]) for a in chosen]
    else:
        if target is None:
            axis = next((a for a, (_, measured) in tracked.items() if measured == column), None)
            if axis is None:
                raise ValueError(f"{column} has no reference in the run of {run.system}: give target=")
            target = tracked[axis][0]
        signals = [(column, target, run.units.get(column, ""))]
    late = run.time >= by - SLACK
    for measured, goal, unit in signals:
        wanted = run[goal] if isinstance(goal, str) else np.full(len(run.time), float(goal))
        error = run[measured] - wanted
        beyond = late & ~(np.abs(error) <= within)
        if beyond.any():
            k, last = int(np.argmax(beyond)), int(np.flatnonzero(beyond)[-1])
            since = (f"it stays within from t = {run.time[last + 1]:.6g} s" if last + 1 < len(run.time)
                     else f"it is still outside at the end, t = {run.time[-1]:.6g} s")
            name = goal if isinstance(goal, str) else f"{float(goal):g}"
            plot = failure_plot(run, f"settles-{measured}", [
                {"title": f"{measured} and its target",
                 "lines": [measured, *([goal] if isinstance(goal, str) else [])]},
                {"title": f"{measured} - {name} ({unit})", "values": {"deviation": error}, "band": (-within, within),
                 "span": (by, run.time[-1]), "mark": (run.time[k], error[k])}])
            raise AssertionError(
                f"{measured} has not settled within {within:g} {unit} of {name} by t = {by:g} s: at t = "
                f"{run.time[k]:.6g} s {measured} - {name} = {_shown(error[k], within)} {unit} "
                f"({measured} = {run[measured][k]:.10g}), "
                f"beyond the bound {within:g} {unit}; {since}. Plot: {plot}")


def _shown(value: float, bound: float) -> str:
    """``value`` with the fewest significant digits (6 at least) that tell it from ``bound``."""
    for digits in range(6, 18):
        if f"{value:.{digits}g}" != f"{bound:.{digits}g}":
            return f"{value:.{digits}g}"
    return f"{value:.17g}"


def _tracked_axes(run: Run) -> dict[str, tuple[str, str]]:
    """``{axis: (reference column, measured column)}`` of the axes the run tracks."""
    tracked: dict[str, tuple[str, str]] = {}
    for axis in AXES:
        reference = next((c for c in run.columns if c.partition(".")[2] == f"{axis}_ref"), None)
        if reference is not None and f"plant.{axis}" in run.columns:
            tracked[axis] = reference, f"plant.{axis}"
    return tracked


def _between(time: NDArray[np.float64], start: float, stop: float) -> NDArray[np.bool_]:
    return (time >= start - SLACK) & (time <= stop + SLACK)


def _parameter_pair(run: Run, columns: Sequence[str] | None, low: str, high: str
                    ) -> tuple[tuple[float, float], tuple[str, str]] | None:
    """``((low value, high value), (low name, high name))`` of the parameters ``low`` and ``high`` of the
    components of ``columns`` (all components when None), when they agree; None when none has both."""
    components = {c.partition(".")[0] for c in columns} if columns is not None else set(run.parameters)
    pairs: dict[tuple[float, float], list[str]] = {}
    for component in sorted(components):
        values = run.parameters.get(component, {})
        if values.get(low) is not None and values.get(high) is not None:
            pairs.setdefault((float(values[low]), float(values[high])), []).append(component)
    if not pairs:
        return None
    if len(pairs) > 1:
        raise ValueError(f"the components of {run.system} disagree on {low}, {high}: " + "; ".join(
            f"{', '.join(names)}: {pair}" for pair, names in pairs.items()) + ": give bounds=")
    (pair, names), = pairs.items()
    return pair, (f"{names[0]}.{low}", f"{names[0]}.{high}")


def failure_plot(run: Run, name: str, panels: Sequence[Mapping[str, Any]]) -> Path:
    """Save a plot of offending signals against time as ``<run.output_dir>/<name>.png`` and return its path.

    Each panel has a ``title``, and ``lines`` (columns of the run) and/or ``values`` (``{label: array}``), and
    optionally a ``band`` ``(low, high)`` drawn over ``span`` ``(start, stop)`` (s) and a ``mark`` ``(t, value)``,
    the first violation.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = (Path(run.output_dir) if run.output_dir is not None
              else Path(tempfile.mkdtemp(prefix="cdpr-cosim-failure-")))
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{re.sub(r'[^A-Za-z0-9_.-]+', '_', name)}.png"
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.8 * len(panels)), sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], panels):
        for column in panel.get("lines", ()):
            ax.plot(run.time, run[column], lw=1, label=column)
        for label, values in panel.get("values", {}).items():
            ax.plot(run.time, values, lw=1, label=label)
        if panel.get("band") is not None:
            start, stop = panel.get("span", (run.time[0], run.time[-1]))
            for level in panel["band"]:
                ax.hlines(level, start, stop, colors="red", linestyles="--", lw=1)
        if panel.get("mark") is not None:
            ax.plot(*panel["mark"], "o", mfc="none", mec="red", ms=9, label="first violation")
        ax.set(title=panel["title"])
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set(xlabel="time (s)")
    fig.suptitle(f"{run.system}: {name}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
