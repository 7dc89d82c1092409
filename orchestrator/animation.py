"""``cdpr-cosim animate RESULTS_DIR``: a run of any robot drawn from its results folder as an animated
GIF (matplotlib's Pillow writer).

Everything comes from the folder: ``results.csv`` and the ``parameters.json`` the run wrote beside it
(every parameter of every component as the run set it, :class:`orchestrator.results.ResultWriter`).
Nothing is known of either paper; the robot is found by its ports and parameter names:

- the plant is the component with outputs ``x``, ``y`` and ``T[1..n]`` (n cables): a rigid body when
  it also has ``delta`` and distal anchors ``b_x[i], b_y[i]`` (end-effector frame), else a point mass;
- its proximal anchors (winches or fixed anchors) are ``A_x[i], A_y[i]``;
- the FMUs carry no frame size: the frame is drawn as the proximal anchors' bounding box (the bundled
  robots have them at the frame's corners);
- carriages are there when a component outputs their positions ``x_c[1..k]``: carriage k runs on the
  guide at the plant's ``guide_y[k]``; cable i runs over the carriage whose guide is nearest its
  winch, and is drawn from the winch along the guide to
  its pulley's centre (x_c + ``v_x[i]``, guide_y + ``v_y[i]``, radius ``r_p``), then straight to the
  distal anchor: the wrap around the pulley is not drawn;
- cables are coloured by tension on one scale over the whole run (colour bar in N); the end-effector
  is a point, or the polygon of its distal anchors; the reference path is the ``x_ref, y_ref`` of the
  component that outputs them, with the present reference point; a time stamp.

Frame j shows the row nearest to t_0 + j S / f (speed-up S, f frames per second, real time for
S = 1), while that is within the run.
"""
import argparse
import json
import math
import re
import time as clock
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from orchestrator.errors import ResultsError
from orchestrator.results import Result, column_names, read_csv
from orchestrator.ssp import StrPath

if TYPE_CHECKING:       # matplotlib is imported when a figure is drawn
    from matplotlib.animation import PillowWriter
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# a GIF's frame delay is a whole number of 1/100 s, and browsers stretch delays under 2/100 s: rates
# whose delay is exact and at least that
FRAME_RATES = (1, 2, 4, 5, 10, 20, 25, 50)
MAX_FRAMES = 1500          # frames are held in memory until the GIF is written (about 0.4 MB each at 80 dpi)
FIGURE_SIZE = (6.0, 4.5)   # in: the width, and the largest height (the height follows the drawing's)
DPI = 80                   # pixels per inch: 480 pixels wide
MARGIN = 0.06              # of the drawing's larger span, around it
END_EFFECTOR_COLOUR = "#d62728"   # a red the tension colour map (viridis) does not contain
TENSION_COLOURS = "viridis"
CARRIAGE = re.compile(r"x_c\[(\d+)\]")
# {component: {parameter: value}} of a run's parameters.json, and what scene() finds to draw: plain data
Parameters = Mapping[str, Mapping[str, Any]]
Scene = Mapping[str, Any]


def load_run(folder: StrPath) -> tuple[Result, dict[str, dict[str, Any]]]:
    """The rows of ``folder/results.csv`` and ``{component: {parameter: value}}`` of its
    ``parameters.json``; :class:`ResultsError` naming the folder and what is missing."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ResultsError(f"{folder}: no such results folder")
    missing = [name for name in ("results.csv", "parameters.json") if not (folder / name).is_file()]
    if missing:
        raise ResultsError(f"{folder}: no {' and no '.join(missing)}: a run is drawn from the results.csv and "
                           "parameters.json that cdpr-cosim run writes (runs before parameters.json existed: run "
                           "again)")
    try:
        parameters = json.loads((folder / "parameters.json").read_text())["components"]
    except (ValueError, KeyError, TypeError):
        raise ResultsError(f"{folder / 'parameters.json'}: not a run's parameters (a JSON object with "
                           "'components')") from None
    try:
        with warnings.catch_warnings():      # numpy's on an empty file: the message below says it
            warnings.simplefilter("ignore")
            result = read_csv(folder / "results.csv")
    except (ValueError, IndexError):
        result = None
    if result is None or len(result) == 0 or column_names(result)[0] != "time":
        raise ResultsError(f"{folder / 'results.csv'}: not a run's results (a header time,component.variable,... "
                           "and rows)")
    return result, parameters


def scene(result: Result, parameters: Parameters) -> dict[str, Any]:
    """What is drawn of a run, found as the module's docstring says.

    Parameters
    ----------
    result : numpy structured array
        A run's rows (:func:`orchestrator.results.read_csv`).
    parameters : dict
        ``{component: {parameter: value}}`` (``parameters.json``'s ``components``).

    Returns
    -------
    dict
        ``plant`` (component), ``tensions`` (its ``T[i]`` columns), ``pose`` (the ``x``, ``y`` and
        ``delta`` columns, ``delta`` None for a point mass), ``anchors`` (n x 2, m), ``distal`` (n x 2,
        m, end-effector frame; zeros for a point mass), ``outline`` (indices of ``distal`` around the
        end-effector's polygon, empty for a point mass), ``carriages`` (per carriage its ``column`` and
        ``guide_y``, m), ``carriage_of`` (per cable the index into ``carriages``, None without),
        ``pulleys`` (n x 2 offsets from the carriage point, m), ``pulley_radius`` (m), ``reference``
        (the ``x_ref``, ``y_ref`` columns, or None).
    """
    outputs: dict[str, set[str]] = {}
    for name in column_names(result)[1:]:
        component, _, variable = name.partition(".")
        outputs.setdefault(component, set()).add(variable)
    plant = next((c for c, names in outputs.items() if {"x", "y", "T[1]"} <= names), None)
    if plant is None:
        raise ResultsError("results.csv: no component has the outputs x, y and T[1..n] of a plant "
                           f"(components: {', '.join(outputs)})")
    n = 1
    while f"T[{n + 1}]" in outputs[plant]:
        n += 1
    if plant not in parameters:
        raise ResultsError(f"parameters.json: no parameters of the plant {plant!r}")
    values = parameters[plant]
    anchors = _pairs(values, plant, ("A_x", "A_y"), n)
    rigid = "delta" in outputs[plant] and "b_x[1]" in values
    distal = _pairs(values, plant, ("b_x", "b_y"), n) if rigid else np.zeros((n, 2))
    carriages = _carriages(outputs, values, plant)
    guides = np.array([c["guide_y"] for c in carriages])
    reference = next(((f"{c}.x_ref", f"{c}.y_ref") for c, names in outputs.items() if {"x_ref", "y_ref"} <= names),
                     None)
    return {
        "plant": plant,
        "tensions": [f"{plant}.T[{i}]" for i in range(1, n + 1)],
        "pose": (f"{plant}.x", f"{plant}.y", f"{plant}.delta" if rigid else None),
        "anchors": anchors,
        "distal": distal,
        "outline": _around(distal) if rigid else [],
        "carriages": carriages,
        "carriage_of": [int(np.argmin(np.abs(guides - a[1]))) for a in anchors] if carriages else [None] * n,
        "pulleys": _pairs(values, plant, ("v_x", "v_y"), n) if carriages else np.zeros((n, 2)),
        "pulley_radius": float(values.get("r_p", 0.0)) if carriages else 0.0,
        "reference": reference,
    }


def _pairs(values: Mapping[str, Any], plant: str, names: tuple[str, str], n: int) -> NDArray[np.float64]:
    """``[[x_1, y_1], ...]`` (n x 2) of the parameters ``names[0][i]``, ``names[1][i]``."""
    missing = [f"{name}[{i}]" for i in range(1, n + 1) for name in names if f"{name}[{i}]" not in values]
    if missing:
        raise ResultsError(f"parameters.json: the plant {plant!r} of {n} cables has no {', '.join(missing)}")
    return np.array([[float(values[f"{name}[{i}]"]) for name in names] for i in range(1, n + 1)])


def _carriages(outputs: Mapping[str, set[str]], values: Mapping[str, Any], plant: str) -> list[dict[str, Any]]:
    """The carriages, by index k: the column of their position and their guide's height."""
    found: dict[int, str] = {}
    for component, names in outputs.items():
        for name in names:
            match = CARRIAGE.fullmatch(name)
            if match:
                found.setdefault(int(match.group(1)), f"{component}.{name}")
    missing = [f"guide_y[{k}]" for k in sorted(found) if f"guide_y[{k}]" not in values]
    if missing:
        raise ResultsError(f"parameters.json: the plant {plant!r} has no {', '.join(missing)} for the carriages "
                           f"{', '.join(found[k] for k in sorted(found))}")
    return [{"column": found[k], "guide_y": float(values[f"guide_y[{k}]"])} for k in sorted(found)]


def _around(points: NDArray[np.float64]) -> list[int]:
    """Indices of the distinct ``points`` in order of their angle about their centroid."""
    distinct = np.unique(np.round(points, 12), axis=0, return_index=True)[1]
    centre = points[distinct].mean(axis=0)
    angles = np.arctan2(points[distinct, 1] - centre[1], points[distinct, 0] - centre[0])
    return [int(i) for i in distinct[np.argsort(angles)]]


def frame_rows(time: NDArray[np.float64], speed_up: float = 1.0, fps: int = 25, stop_time: float | None = None
               ) -> NDArray[np.intp]:
    """Indices of the rows the frames show: nearest to ``t_0 + j speed_up / fps`` (s) up to the last row
    (or ``stop_time``, s); :class:`ResultsError` on a speed-up, rate or length that cannot be drawn."""
    if not (math.isfinite(speed_up) and speed_up > 0):
        raise ResultsError(f"--speed-up {speed_up:g}: must be a positive number (1: real time)")
    if fps not in FRAME_RATES:
        raise ResultsError(f"--fps {fps}: must be one of {', '.join(map(str, FRAME_RATES))} (a GIF's frame delay is "
                           "a whole number of 1/100 s, and browsers stretch delays under 2/100 s)")
    interval = speed_up / fps
    step = float(time[1] - time[0]) if len(time) > 1 else interval
    if interval < step * (1 - 1e-9):
        raise ResultsError(f"--speed-up {speed_up:g} at --fps {fps} draws a frame every {interval:g} s of simulated "
                           f"time, less than the results' step of {step:g} s: raise the speed-up or lower the rate")
    end = time[-1] if stop_time is None else min(max(stop_time, time[0]), time[-1])
    count = math.floor((end - time[0]) / interval + 1e-9) + 1
    if count > MAX_FRAMES:
        raise ResultsError(f"{end - time[0]:g} s at --speed-up {speed_up:g} and --fps {fps} is {count} frames, more "
                           f"than {MAX_FRAMES} (held in memory until the GIF is written): raise the speed-up")
    shown = time[0] + interval * np.arange(count)
    right = np.clip(np.searchsorted(time, shown), 0, len(time) - 1)
    left = np.maximum(right - 1, 0)
    return np.where(shown - time[left] < time[right] - shown, left, right)


def geometry(drawn: Scene, rows: Result) -> dict[str, NDArray[np.float64]]:
    """Where everything that moves is, per row of ``rows`` (a structured array of a run's rows).

    Returns
    -------
    dict
        ``position`` (rows x 2, m), ``end_effector`` (rows x corners x 2, m: the polygon of the distal
        anchors, one point for a point mass), ``cables`` (rows x n x 3 x 2, m: proximal anchor, pulley
        centre (the anchor again without carriages), distal anchor), ``carriages`` (rows x k x 2, m:
        carriage points on their guides), ``tensions`` (rows x n, N).
    """
    x_name, y_name, delta_name = drawn["pose"]
    position = np.column_stack([rows[x_name], rows[y_name]])
    delta = rows[delta_name] if delta_name else np.zeros(len(rows))
    cos, sin = np.cos(delta)[:, None], np.sin(delta)[:, None]
    b = drawn["distal"]
    distal = position[:, None, :] + np.stack([cos * b[:, 0] - sin * b[:, 1], sin * b[:, 0] + cos * b[:, 1]], axis=-1)
    carriages = np.stack([np.column_stack([rows[c["column"]], np.full(len(rows), c["guide_y"])])
                          for c in drawn["carriages"]], axis=1) if drawn["carriages"] else np.zeros((len(rows), 0, 2))
    anchors = np.broadcast_to(drawn["anchors"], distal.shape)
    pulleys = anchors.copy()
    for i, k in enumerate(drawn["carriage_of"]):
        if k is not None:
            pulleys[:, i] = carriages[:, k] + drawn["pulleys"][i]
    return {"position": position,
            "end_effector": distal[:, drawn["outline"]] if drawn["outline"] else position[:, None, :],
            "cables": np.stack([anchors, pulleys, distal], axis=2),
            "carriages": carriages,
            "tensions": np.column_stack([rows[name] for name in drawn["tensions"]])}


def figure(drawn: Scene, result: Result, rows: NDArray[np.intp], speed_up: float = 1.0, title: str = "",
           dpi: float = DPI) -> tuple["Figure", "Axes", Callable[[int], None]]:
    """The animation's figure and ``show(j)``, which draws frame j (the row ``rows[j]``) on its canvas.

    What does not move is drawn once; ``show`` draws the moving artists over it (blitting), so the
    canvas's buffer is the frame; ``show(0)`` has been called.

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes, callable)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure
    from matplotlib.layout_engine import ConstrainedLayoutEngine
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon, Rectangle

    moving = geometry(drawn, result[rows])
    reference = np.column_stack([result[c] for c in drawn["reference"]]) if drawn["reference"] else np.zeros((0, 2))
    anchors = drawn["anchors"]
    (left, bottom), (right, top) = anchors.min(axis=0), anchors.max(axis=0)
    everything = np.concatenate([anchors, moving["cables"].reshape(-1, 2), moving["end_effector"].reshape(-1, 2),
                                 reference])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    lo, hi = lo - MARGIN * max(hi - lo), hi + MARGIN * max(hi - lo)
    width = FIGURE_SIZE[0]
    # the axes take about 0.7 of the width (the colour bar the rest), labels and stamp about 0.9 in of the height
    fig = Figure(figsize=(width, min(max(0.7 * width * (hi[1] - lo[1]) / (hi[0] - lo[0]) + 0.9, 3.0), FIGURE_SIZE[1])),
                 dpi=dpi, layout="constrained")
    layout = fig.get_layout_engine()
    assert isinstance(layout, ConstrainedLayoutEngine)      # layout="constrained"
    layout.set(h_pad=0.08)   # in: room above the stamp (the default clipped its top at 60 dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), aspect="equal", xlabel="x (m)", ylabel="y (m)")
    ax.set_title(title, loc="right", fontsize=9)
    ax.add_patch(Rectangle((left, bottom), right - left, top - bottom, fill=False, edgecolor="0.6", lw=1))
    ax.plot(anchors[:, 0], anchors[:, 1], "ks", ms=4, zorder=3)
    for carriage in drawn["carriages"]:
        ax.plot([left, right], [carriage["guide_y"]] * 2, color="0.45", lw=2.5, solid_capstyle="butt", zorder=1)
    ax.plot(reference[:, 0], reference[:, 1], "k--", lw=0.8, alpha=0.6, zorder=1)
    all_tensions = np.column_stack([result[name] for name in drawn["tensions"]])
    low, high = float(all_tensions.min()), float(all_tensions.max())
    cables = LineCollection(moving["cables"][0], cmap=TENSION_COLOURS, norm=Normalize(low, max(high, low + 1.0)),
                            lw=1.6, zorder=2)
    ax.add_collection(cables)
    fig.colorbar(cables, ax=ax, label="tension (N)", shrink=0.9)
    span = max(right - left, top - bottom)
    size = np.array([max(0.04 * span, 2 * drawn["pulley_radius"]), 0.03 * span])
    bodies = [Rectangle((0, 0), *size, color="0.25", zorder=3) for _ in drawn["carriages"]]
    routed = [i for i, k in enumerate(drawn["carriage_of"]) if k is not None and drawn["pulley_radius"] > 0]
    pulleys = [Circle((0, 0), drawn["pulley_radius"], fill=False, lw=1, zorder=3) for _ in routed]
    for patch in bodies + pulleys:
        ax.add_patch(patch)
    (target,) = ax.plot([], [], "o", mfc="none", mec="k", ms=7, zorder=4)
    end_effector: Polygon | Line2D
    if drawn["outline"]:
        end_effector = Polygon(moving["end_effector"][0], color=END_EFFECTOR_COLOUR, zorder=5)
        ax.add_patch(end_effector)
    else:
        (end_effector,) = ax.plot([], [], "o", color=END_EFFECTOR_COLOUR, ms=7, zorder=5)
    time = result["time"][rows]
    digits = max(3, -math.floor(math.log10(time[1] - time[0]))) if len(time) > 1 else 3
    stamps = [f"t = {t:.{digits}f} s ({_rate(speed_up)})" for t in time]
    stamp = ax.set_title(stamps[0], loc="left", family="monospace", fontsize=9)
    artists = [cables, *bodies, *pulleys, target, end_effector, stamp]
    canvas.draw()                       # laid out with everything as at frame 0 ...
    fig.set_layout_engine("none")       # ... and kept so, to draw the moving artists on that background
    for artist in artists:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    def show(j: int) -> None:
        cables.set_segments(moving["cables"][j])
        cables.set_array(moving["tensions"][j])
        for body, point in zip(bodies, moving["carriages"][j]):
            body.set_xy(point - size / 2)
        for circle, i in zip(pulleys, routed):
            circle.center = moving["cables"][j, i, 1]
        if len(reference):
            target.set_data(*reference[rows[j], :, None])
        if isinstance(end_effector, Polygon):       # drawn["outline"]
            end_effector.set_xy(moving["end_effector"][j])
        else:
            end_effector.set_data(*moving["position"][j, :, None])
        stamp.set_text(stamps[j])
        canvas.restore_region(background)
        for artist in artists:
            ax.draw_artist(artist)

    show(0)
    return fig, ax, show


def title(folder: StrPath) -> str:
    """The animation's title: the system's name in the run's ``metrics.json``, else the folder's name."""
    try:
        return json.loads((Path(folder) / "metrics.json").read_text())["system"] or Path(folder).name
    except (OSError, ValueError, KeyError, TypeError):
        return Path(folder).name


def _writer(fps: int) -> "PillowWriter":
    """matplotlib's Pillow writer, taking each frame from the canvas as :func:`figure`'s ``show`` drew
    it (not redrawn by ``savefig``), kept as the palette image the GIF stores: what Pillow converts it
    to when writing, in a third of the memory of matplotlib's RGB frames."""
    from matplotlib.animation import PillowWriter
    from PIL import Image

    class Writer(PillowWriter):
        def grab_frame(self, **savefig_kwargs):
            frame = Image.frombuffer("RGBA", self.frame_size, self.fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
            self._frames.append(frame.convert("RGB").convert("P", palette=Image.Palette.ADAPTIVE))

    return Writer(fps=fps)


def animate(folder: StrPath, out: StrPath | None = None, speed_up: float = 1.0, fps: int = 25,
            stop_time: float | None = None, dpi: float = DPI) -> dict[str, Any]:
    """Draw the run in ``folder`` into an animated GIF.

    Parameters
    ----------
    folder : path-like
        A results folder (``results.csv`` and ``parameters.json``).
    out : path-like, optional
        The GIF (default ``folder/animation.gif``).
    speed_up : float
        Simulated seconds per second of animation (1: real time).
    fps : int
        Frames per second, one of :data:`FRAME_RATES`.
    stop_time : float, optional
        Draw up to this time (s) only; by default the whole run.
    dpi : float
        Pixels per inch of the figure (:data:`FIGURE_SIZE` wide).

    Returns
    -------
    dict
        ``path``, ``frames``, ``fps``, ``speed_up``, ``start`` and ``stop`` (s, the times of the first
        and last frame), ``wall_time`` (s, drawing and writing).
    """
    started = clock.perf_counter()
    folder = Path(folder)
    out = Path(out) if out is not None else folder / "animation.gif"
    result, parameters = load_run(folder)
    try:
        drawn = scene(result, parameters)
    except ResultsError as exc:     # its message starts with the file's name
        raise ResultsError(f"{folder}/{exc}") from None
    rows = frame_rows(result["time"], speed_up, fps, stop_time)
    fig, _, show = figure(drawn, result, rows, speed_up, title=title(folder), dpi=dpi)
    writer = _writer(fps)
    with writer.saving(fig, out, dpi):
        for j in range(len(rows)):
            show(j)
            writer.grab_frame()
    return {"path": out, "frames": len(rows), "fps": fps, "speed_up": speed_up, "start": float(result["time"][rows[0]]),
            "stop": float(result["time"][rows[-1]]), "wall_time": clock.perf_counter() - started}


def _rate(speed_up: float) -> str:
    return "real time" if speed_up == 1 else f"{speed_up:g}x real time"


def describe(done: Mapping[str, Any]) -> str:
    """One line on a written animation (:func:`animate`'s return)."""
    return (f"animation {done['path']}: {done['frames']} frames at {done['fps']} fps, t = {done['start']:g}-"
            f"{done['stop']:g} s at {_rate(done['speed_up'])}, drawn in {done['wall_time']:.1f} s")


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", type=Path, metavar="RESULTS_DIR", help="a run's results folder")
    parser.add_argument("--out", type=Path, metavar="FILE.gif", help="default RESULTS_DIR/animation.gif")
    parser.add_argument("--speed-up", type=float, default=1.0, metavar="S",
                        help="simulated seconds per second of animation (default 1: real time)")
    parser.add_argument("--fps", type=int, default=25, metavar="N",
                        help=f"frames per second, one of {', '.join(map(str, FRAME_RATES))} (default 25)")


def _run(args: argparse.Namespace) -> int:
    print(describe(animate(args.results, args.out, args.speed_up, args.fps)))
    return 0


# the ``cdpr-cosim animate`` entry of orchestrator.cli.COMMANDS
COMMAND = ("draw a run's robot, cables and path from its results folder as an animated GIF", _arguments, _run)
