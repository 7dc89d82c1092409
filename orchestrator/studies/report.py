"""``cdpr-cosim reproduce``: every scenario of both papers that exists, run, and a report that puts each
number the papers give (``docs/papers.md``, :mod:`orchestrator.studies.published`) beside ours, re-makes
their figures, and says plainly what we cannot reproduce and why. Written as ``report.md`` and
``report.html`` (same content, figures as PNG).

Every number in the report's tables comes from a file in the report folder, which its ``source``
column names: a run's ``metrics.json`` (``runs/<paper>/<run>/metrics.json``), the Monte Carlo's
``statistics.json``, or ``workspace/*.json`` and ``stiffness.json`` (paper B's Figures 3 and 4),
followed by the key path and the scale applied (``x 100``: m to cm). The rest are computed from a
run's ``results.csv`` and say so.
"""
import argparse
import html
import json
import math
import time as clock
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from cdpr.control import ncgpc_gains
from cdpr.pid_offset import FEEDFORWARD
from orchestrator.analyses.workspace import plot_workspaces
from orchestrator.animation import animate
from orchestrator.build import build_all
from orchestrator.errors import ResultsError
from orchestrator.parallel import add_engine_arguments, run_many
from orchestrator.results import read_csv
from orchestrator.studies import swap_matrix
from orchestrator.studies.paper_b import FilePath, FmuPaths
from orchestrator.studies.paper_b_analyses import (
    AreaRatio,
    area_ratios,
    figure_3_workspaces,
    figure_4_stiffness,
    table_1_gains,
)
from orchestrator.studies.paper_b_readings import (
    CaseRow,
    Entry,
    PrototypeRow,
    VibrationRow,
    case_entries,
    case_rows,
    case_table,
    closeness,
    closest_sentence,
    prototype_rows,
    run_readings,
    vibration_rows,
)
from orchestrator.studies.published import (
    PAPER_A_CTC_GAP,
    PAPER_A_ERROR_AT_4S_CM,
    PAPER_A_ERROR_RANGE_CM,
    PAPER_A_NCGPC_MAX_ERROR_CM,
    PAPER_A_NCGPC_WORST_TIME_S,
    PAPER_A_RMS_CM,
    PAPER_A_TABLE4_CM,
    PAPER_A_TABLE4_NCGPC_BETTER_PERCENT,
    PAPER_A_TENSIONS,
    PAPER_A_TORQUE_RANGE_NM,
    PAPER_A_WINDOWS,
    PAPER_B_KD,
    PAPER_B_KP,
    PAPER_B_TENSION_BOUNDS_N,
    PAPER_B_VIBRATION_TREND,
)
from orchestrator.sweep import load_sweep, run_sweep, statistics

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SWEEPS = Path(__file__).parents[2] / "sweeps"   # the repository's sweeps/ folder
HORIZONS = (0.005, 0.01, 0.02, 0.05)     # s, NCGPC prediction horizons of the Figures 5-6 runs
TABLE_4 = ("Lb-5", "Lb+10")
WORKSPACE_RESOLUTION = 0.025   # m
ANIMATION_DPI = 60             # 360 pixels wide: the report's animations are small
STIFFNESS_RESOLUTION = 0.025   # m

# a report's row of numbers: (quantity, paper, source or (value, how computed), note); ours read from the source
NumberRow = tuple[str, str, str | tuple[float | None, str], str]
Block = (tuple[Literal["heading"], int, str] | tuple[Literal["paragraph"], str] | tuple[Literal["figure"], str, str]
         | tuple[Literal["table"], Sequence[str], Sequence[Sequence[object]]])
Json = dict[str, Any]   # a JSON object as read: a run's metrics, a workspace, a stiffness map


# -- numbers with their sources ----------------------------------------------------------------
def lookup(folder: FilePath, source: str) -> float:
    """The value a table's ``source`` names: ``file: key/path x scale`` under ``folder`` (list entries by index)."""
    file, _, rest = source.partition(": ")
    path, _, scale = rest.partition(" x ")
    value = json.loads((Path(folder) / file).read_text())
    for key in path.split("/"):
        value = value[int(key)] if isinstance(value, list) else value[key]
    return value * float(scale or 1.0)


def _number(value: float | None) -> str:
    return "—" if value is None else f"{value:.4g}"


class Report:
    """The report as blocks (headings, paragraphs, tables, figures), rendered as Markdown and HTML."""

    ssps: dict[str, Path]   # the systems built for it, by name: set by :func:`reproduce`

    def __init__(self, folder: FilePath) -> None:
        self.folder = Path(folder)
        self.blocks: list[Block] = []

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(("heading", level, text))

    def paragraph(self, text: str) -> None:
        self.blocks.append(("paragraph", text))

    def figure(self, name: str, caption: str) -> None:
        self.blocks.append(("figure", name, caption))

    def table(self, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
        self.blocks.append(("table", header, rows))

    def numbers(self, rows: Iterable[NumberRow]) -> None:
        """A table of ``(quantity, paper, source or (value, how computed), note)``: ours read from the source."""
        table = []
        for quantity, paper, source, note in rows:
            if isinstance(source, str):
                ours, where = _number(lookup(self.folder, source)), source
            else:
                ours, where = _number(source[0]), source[1]
            table.append((quantity, paper, ours, where, note))
        self.table(("quantity", "paper", "ours", "source", "note"), table)

    def markdown(self) -> str:
        lines = []
        for block in self.blocks:
            if block[0] == "heading":
                lines += ["#" * block[1] + " " + block[2], ""]
            elif block[0] == "paragraph":
                lines += [block[1], ""]
            elif block[0] == "figure":
                lines += [f"![{block[2]}]({block[1]})", "", f"*{block[2]}*", ""]
            else:
                _, header, rows = block
                lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
                lines.append("")
        return "\n".join(lines)

    def html(self) -> str:
        parts = ["<!DOCTYPE html>", '<html><head><meta charset="utf-8"><title>cdpr-cosim reproduction report</title>',
                 "<style>body{font-family:sans-serif;max-width:70em;margin:auto}table{border-collapse:collapse}"
                 "td,th{border:1px solid #bbb;padding:2px 6px;font-size:90%}img{max-width:100%}</style>",
                 "</head><body>"]
        for block in self.blocks:
            if block[0] == "heading":
                parts.append(f"<h{block[1]}>{html.escape(block[2])}</h{block[1]}>")
            elif block[0] == "paragraph":
                parts.append(f"<p>{html.escape(block[1])}</p>")
            elif block[0] == "figure":
                parts.append(f'<figure><img src="{html.escape(block[1])}" alt="{html.escape(block[2])}">'
                             f"<figcaption>{html.escape(block[2])}</figcaption></figure>")
            else:
                _, header, rows = block
                parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>")
                parts += ["<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows]
                parts.append("</table>")
        parts.append("</body></html>")
        return "\n".join(parts)

    def write(self) -> None:
        (self.folder / "report.md").write_text(self.markdown())
        (self.folder / "report.html").write_text(self.html())


# -- paper A ------------------------------------------------------------------------------------
def paper_a_runs(ssps: Mapping[str, Path]) -> list[dict[str, Any]]:
    """The runs of paper A's figures: both controllers nominal and on both Table 4 plants, NCGPC at each
    horizon, and CTC with NCGPC's gains (the two laws are then one)."""
    ncgpc, ctc = ssps["paperA_ncgpc_circle"], ssps["paperA_ctc_circle"]
    runs = [{"id": "A/ncgpc", "ssp": ncgpc, "options": {}}, {"id": "A/ctc", "ssp": ctc, "options": {}}]
    for plant in TABLE_4:
        ssv = [("plant", f"resources/paperA_plant_table4_{plant}.ssv")]
        runs += [{"id": f"A/{c}_{plant}", "ssp": s, "options": {"ssv": ssv}}
                 for c, s in (("ncgpc", ncgpc), ("ctc", ctc))]
    runs += [{"id": f"A/ncgpc_T{h:g}", "ssp": ncgpc, "options": {"overrides": {"controller.horizon": h}}}
             for h in HORIZONS if h != 0.01]
    k0, k1, _ = ncgpc_gains(0.01, 2)
    runs.append({"id": "A/ctc_matched", "ssp": ctc, "options": {"overrides": {
        "controller.Kp[1]": k0, "controller.Kp[2]": k0, "controller.Kd[1]": k1, "controller.Kd[2]": k1}}})
    return [{**run, "windows": PAPER_A_WINDOWS} for run in runs]


def _errors(folder: Path, run: str, start: float = 0.0, stop: float = math.inf
            ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]], NDArray[np.void]]:
    result = read_csv(folder / "runs" / run / "results.csv")
    window = (result["time"] >= start - 1e-12) & (result["time"] <= stop + 1e-12)
    errors = {a: (result[f"trajectory.{a}_ref"] - result[f"plant.{a}"])[window] for a in ("x", "y")}
    return result["time"][window], errors, result


def paper_a_section(report: Report, montecarlo_samples: int, workers: int | None, scheduler: str | None) -> None:
    folder = report.folder
    report.heading("Paper A: NCGPC against CTC on the point mass (Inel et al. 2021)")
    report.paragraph("Runs: 1 ms, ordered scheme, 0-1 s of the accelerating circle (eq. 37); anchors at the "
                     "corners of the 0.65 m square (docs/papers.md, Paper A choice: anchors); our CTC gains "
                     "Kp = 1000 1/s^2, "
                     "Kd = 60 1/s (the paper's are not given). Errors are reference minus measured; RMS is the "
                     "paper's 'least-squares average'.")
    nominal = "runs/A/ncgpc/metrics.json"
    when = _errors(folder, "A/ncgpc", 0.0, 0.3)
    worst = {a: float(when[0][np.argmax(np.abs(e))]) for a, e in when[1].items()}
    rows: list[NumberRow] = [
        ("NCGPC T = 0.01 s: max x error 0-0.3 s (cm)", PAPER_A_NCGPC_MAX_ERROR_CM["x"],
         f"{nominal}: tracking_error/x/intervals/0-0.3/max_abs x 100",
         "a computed-torque law on an exact model at 1 ms leaves only the hold error"),
        ("NCGPC T = 0.01 s: max y error 0-0.3 s (cm)", PAPER_A_NCGPC_MAX_ERROR_CM["y"],
         f"{nominal}: tracking_error/y/intervals/0-0.3/max_abs x 100", ""),
        ("time of the largest x error in 0-0.3 s (s)", PAPER_A_NCGPC_WORST_TIME_S,
         (worst["x"], "computed from runs/A/ncgpc/results.csv"), "ours grows with the reference's speed"),
        ("torque, smallest (N m)", PAPER_A_TORQUE_RANGE_NM[0], f"{nominal}: torque/min", ""),
        ("torque, largest (N m)", PAPER_A_TORQUE_RANGE_NM[1], f"{nominal}: torque/max", ""),
        ("torque saturation from (s)", "not given", f"{nominal}: first_saturation_time",
         "the circle's speed grows as 8 pi t; J/r^2 = 8 kg per cable dwarfs the 10 g mass"),
        ("tension, smallest (N)", PAPER_A_TENSIONS, f"{nominal}: tension/min",
         "over 0-1 s, saturation included; before it the rigid cable is asked to push (to about -20 N) "
         "once the torques hold the slack side at 0.01 N m"),
        ("tension, largest (N)", "not given", f"{nominal}: tension/max", ""),
    ]
    for horizon in HORIZONS:
        run = "ncgpc" if horizon == 0.01 else f"ncgpc_T{horizon:g}"
        rows.append((f"NCGPC T = {horizon:g} s: max x error 0-0.3 s (cm)", "moves with T (values not given)",
                     f"runs/A/{run}/metrics.json: tracking_error/x/intervals/0-0.3/max_abs x 100",
                     "about T^2: the hold error of the stiffer error dynamics"))
    report.heading("Phase 1: NCGPC alone (Figures 5-8)", 3)
    report.numbers(rows)
    report.figure(_plot_paper_a_horizons(folder), "Figures 5-6 re-made: NCGPC tracking error for several horizons")
    report.figure(_plot_paper_a_loop(folder), "Figures 7-8 re-made: NCGPC (T = 0.01 s) path, torques and tensions")
    _animation(report, "runs/A/ncgpc", "paperA_circle.gif", 0.25, 25,
               "NCGPC (T = 0.01 s) on the accelerating circle, drawn from runs/A/ncgpc")

    rows = []
    for (axis, window), (paper_ncgpc, paper_ctc) in PAPER_A_RMS_CM.items():
        for name, run, paper in (("NCGPC", "ncgpc", paper_ncgpc), ("CTC", "ctc", paper_ctc)):
            rows.append((f"{name}: RMS {axis} error {window} s (cm)", f"{paper:g}",
                         f"runs/A/{run}/metrics.json: tracking_error/{axis}/intervals/{window}/rms x 100",
                         "saturated from 0.67 s" if window == "0.5-0.8" else ""))
    for name, run in (("NCGPC", "ncgpc"), ("CTC", "ctc")):
        _, errors, _ = _errors(folder, f"A/{run}", 0.0, 0.8)
        low, high = min(e.min() for e in errors.values()) * 100, max(e.max() for e in errors.values()) * 100
        rows.append((f"{name}: error range 0-0.8 s, x and y (cm), lowest", PAPER_A_ERROR_RANGE_CM[name][0],
                     (low, f"computed from runs/A/{run}/results.csv"), "set by the torque limit from 0.67 s on"))
        rows.append((f"{name}: error range 0-0.8 s, x and y (cm), highest", PAPER_A_ERROR_RANGE_CM[name][1],
                     (high, f"computed from runs/A/{run}/results.csv"), ""))
    _, _, ncgpc = _errors(folder, "A/ncgpc")
    _, _, matched = _errors(folder, "A/ctc_matched")
    same = max(float(np.max(np.abs(ncgpc[f"plant.{a}"] - matched[f"plant.{a}"]))) for a in ("x", "y"))
    rows.append(("largest difference NCGPC vs CTC with NCGPC's gains (m)", PAPER_A_CTC_GAP,
                 (same, "computed from runs/A/ncgpc and runs/A/ctc_matched results.csv"),
                 "the same law: the paper's gap is its CTC gains"))
    report.heading("Phase 2: NCGPC against CTC (Figures 9-10)", 3)
    report.numbers(rows)
    report.figure(_plot_paper_a_compare(folder, ["A/ncgpc", "A/ctc"], "Figures 9-10"),
                  "Figures 9-10 re-made: NCGPC and CTC tracking errors, nominal plant")

    rows = []
    for plant in TABLE_4:
        for name, run in (("NCGPC", "ncgpc"), ("CTC", "ctc")):
            paper_dev, paper_y = PAPER_A_TABLE4_CM[name]
            _, _, uncertain = _errors(folder, f"A/{run}_{plant}", 0.0, 0.3)
            _, _, base = _errors(folder, f"A/{run}", 0.0, 0.3)
            early = base["time"] <= 0.3 + 1e-12
            deviation = max(float(np.max(np.abs(uncertain[f"plant.{a}"][early] - base[f"plant.{a}"][early])))
                            for a in ("x", "y")) * 100
            rows.append((f"{name}, Table 4 {plant}: largest deviation from its nominal run 0-0.3 s (cm)", paper_dev,
                         (deviation, f"computed from runs/A/{run}_{plant} and runs/A/{run} results.csv"), ""))
            at = int(np.argmin(np.abs(uncertain["time"] - 0.25)))
            y_error = (uncertain["trajectory.y_ref"][at] - uncertain["plant.y"][at]) * 100
            rows.append((f"{name}, Table 4 {plant}: y error at t = 0.25 s (cm)", paper_y,
                         (float(y_error), f"computed from runs/A/{run}_{plant}/results.csv"), ""))
        for axis in ("x", "y"):
            ours = [lookup(folder, f"runs/A/{c}_{plant}/metrics.json: tracking_error/{axis}/intervals/0-0.3/rms")
                    for c in ("ncgpc", "ctc")]
            rows.append((f"Table 4 {plant}: NCGPC better than CTC, RMS {axis} 0-0.3 s (%)",
                         PAPER_A_TABLE4_NCGPC_BETTER_PERCENT,
                         (100 * (1 - ours[0] / ours[1]),
                          f"computed from runs/A/ncgpc_{plant} and runs/A/ctc_{plant} metrics.json"),
                         "NCGPC's gains are higher"))
    rows.append(("x error at t = 4 s (cm), NCGPC / CTC", PAPER_A_ERROR_AT_4S_CM, (None, "not run"),
                 "cannot be reproduced: the reference moves at 22 m/s at t = 4 s, far past the torque limit"))
    report.heading("Phase 3: the Table 4 uncertainties (Figures 11-14)", 3)
    report.numbers(rows)
    report.figure(_plot_paper_a_compare(folder, ["A/ncgpc", "A/ncgpc_Lb-5", "A/ncgpc_Lb+10", "A/ctc", "A/ctc_Lb-5",
                                                 "A/ctc_Lb+10"], "Figures 11-14"),
                  "Figures 11-14 re-made: both controllers on the nominal and the Table 4 plants")
    report.paragraph("What we cannot reproduce, and why. (1) The centimetre-level errors of phase 1: with the "
                     "stated model and trajectory, a computed-torque law on an exact model at 1 ms tracks to "
                     "micrometres until the torque limit, which the accelerating circle reaches at 0.67 s; the "
                     "paper's numbers suggest a coarser integration or a model mismatch that the text does not "
                     "state. (2) The 0.5-0.8 s window is saturated for both laws, so neither is better there by "
                     "design. (3) The values at t = 4 s: the reference then moves at 22 m/s. (4) CTC's gap to "
                     "NCGPC: the paper's CTC gains are not given; with NCGPC's gains CTC is the same law (the "
                     "difference above is 0), so any gap measures the gains chosen, ours included.")

    sweep = load_sweep(SWEEPS / "paperA_table4_montecarlo.toml")
    sweep["samples"] = montecarlo_samples
    rows_mc = run_sweep(sweep, folder / "montecarlo", _resolver(report.ssps), workers, scheduler)
    stats = statistics(rows_mc)
    report.heading(f"Monte Carlo over the Table 4 box ({montecarlo_samples} samples, 0-0.3 s each)", 3)
    report.paragraph("Not in the paper: every Table 4 change drawn uniformly between nominal and its stated "
                     "value (L_b from -5 % to +10 %), the same samples on both controllers "
                     "(sweeps/paperA_table4_montecarlo.toml).")
    rows = []
    for system in stats:
        for column in ("x_max_abs", "y_max_abs", "x_rms", "y_rms"):
            for quantile in ("median", "p95"):
                rows.append((f"{system}: {column} {quantile} (cm)", "—",
                             f"montecarlo/statistics.json: {system}/{column}/{quantile} x 100", ""))
    report.numbers(rows)
    report.figure("montecarlo/summary.png", "Monte Carlo: distributions of the errors (empirical CDF)")


def _animation(report: Report, run: FilePath, name: str, speed_up: float, fps: int, caption: str) -> None:
    """Embed the animation of the run in ``report.folder / run`` as ``name``; or say why it is not drawn
    (a folder of runs written before parameters.json existed)."""
    try:
        done = animate(report.folder / run, report.folder / name, speed_up, fps, dpi=ANIMATION_DPI)
    except ResultsError as exc:
        report.paragraph(f"Animation {name} not drawn: {exc}")
        return
    report.figure(name, f"{caption}: t = {done['start']:g}-{done['stop']:g} s at {speed_up:g}x real time, "
                  f"{done['frames']} frames at {fps} fps; cables coloured by tension")


def _resolver(ssps: Mapping[str, Path]) -> Callable[[str], Path]:
    return lambda name: ssps[name]


def _pyplot() -> ModuleType:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig: "Figure", folder: Path, name: str) -> str:
    fig.tight_layout()
    fig.savefig(folder / name, dpi=110)
    _pyplot().close(fig)
    return name


def _plot_paper_a_horizons(folder: Path) -> str:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for horizon in HORIZONS:
        time, errors, _ = _errors(folder, "A/ncgpc" if horizon == 0.01 else f"A/ncgpc_T{horizon:g}", 0.0, 0.7)
        for ax, axis in zip(axes, ("x", "y")):
            ax.plot(time, errors[axis] * 100, lw=1, label=f"T = {horizon:g} s")
    for ax, axis in zip(axes, ("x", "y")):
        ax.set(xlabel="time (s)", ylabel=f"{axis} error (cm)", title=f"NCGPC {axis} error, 0-0.7 s")
        ax.legend(fontsize=8)
    return _save(fig, folder, "paperA_fig5_6_horizons.png")


def _plot_paper_a_loop(folder: Path) -> str:
    plt = _pyplot()
    result = read_csv(folder / "runs" / "A" / "ncgpc" / "results.csv")
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    axes[0].plot(result["trajectory.x_ref"], result["trajectory.y_ref"], "k--", lw=0.8, label="reference")
    axes[0].plot(result["plant.x"], result["plant.y"], lw=1, label="NCGPC")
    axes[0].set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="path, 0-1 s")
    for i in range(1, 5):
        axes[1].plot(result["time"], result[f"controller.tau[{i}]"], lw=1, label=f"tau[{i}]")
        axes[2].plot(result["time"], result[f"plant.T[{i}]"], lw=1, label=f"T[{i}]")
    axes[1].set(xlabel="time (s)", ylabel="torque (N m)", title="motor torques")
    axes[2].set(xlabel="time (s)", ylabel="tension (N)", title="cable tensions")
    for ax in axes:
        ax.legend(fontsize=7)
    return _save(fig, folder, "paperA_fig7_8_loop.png")


def _plot_paper_a_compare(folder: Path, runs: Iterable[str], figures: str) -> str:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for run in runs:
        time, errors, _ = _errors(folder, run, 0.0, 0.8)
        for ax, axis in zip(axes, ("x", "y")):
            ax.plot(time, errors[axis] * 100, lw=1, label=run.split("/")[1])
    for ax, axis in zip(axes, ("x", "y")):
        ax.set(xlabel="time (s)", ylabel=f"{axis} error (cm)", title=f"{axis} error, 0-0.8 s")
        ax.legend(fontsize=7)
    return _save(fig, folder, f"paperA_{figures.replace(' ', '').replace('-', '_').lower()}.png")


# -- paper B ------------------------------------------------------------------------------------
def paper_b_section(report: Report, workers: int | None, scheduler: str | None) -> None:
    """Paper B's analyses (:mod:`orchestrator.studies.paper_b_analyses`, recorded in ``workspace/*.json``
    and ``stiffness.json``) and its cases under the readings of the offset (:func:`run_readings`)."""
    folder = report.folder
    report.heading("Paper B: the passive-carriage robot (Juárez-Pérez et al. 2022)")
    _tuning_paragraphs(report, *table_1_gains())
    workspaces = figure_3_workspaces(WORKSPACE_RESOLUTION, workers, scheduler)
    (folder / "workspace").mkdir(exist_ok=True)
    for key, data in workspaces.items():
        (folder / "workspace" / f"{key}.json").write_text(json.dumps(data) + "\n")
    _workspace_paragraphs(report, workspaces, area_ratios(workspaces))
    maps = figure_4_stiffness(STIFFNESS_RESOLUTION)
    (folder / "stiffness.json").write_text(json.dumps(maps) + "\n")
    _stiffness_paragraphs(report, maps)
    if not any(name.startswith("paperB_") for name in report.ssps):
        report.paragraph("No paper B system (ssp/paperB_*.ssd) exists yet: its cases are not run.")
        return
    entries = run_readings(_resolver(report.ssps), folder, workers, scheduler)
    rows = case_rows(entries)
    _readings_paragraphs(report, entries, rows, prototype_rows(entries), vibration_rows(folder, entries),
                         closeness(rows))


def _tuning_paragraphs(report: Report, kp: float, kd: float) -> None:
    report.heading("Tuning (Section 4.4, Table 1)", 3)
    report.numbers([
        ("K_p from eq. 21, G(s) = 1/(J s^2 + b_m s) (N m/rad)", f"{PAPER_B_KP:g}", (kp, "cdpr.pid_tuning.pid_gains"),
         ""),
        ("K_d from eq. 22 (N m s/rad)", f"{PAPER_B_KD:g}", (kd, "cdpr.pid_tuning.pid_gains"),
         "close, not exact: the paper's G may hold more than the motor"),
    ])


def _workspace_paragraphs(report: Report, workspaces: Mapping[str, Json], ratios: Sequence[AreaRatio]) -> None:
    report.heading("Wrench-feasible workspace (Section 2.3, Figure 3)", 3)
    report.paragraph(f"Tensions in [10, 100] N, a {WORKSPACE_RESOLUTION * 1000:g} mm grid of the end-effector's "
                     "centre over the frame, every corner inside it. The carriage scheme holds its end-effector "
                     "only over the carriages' travel (|x| <= 0.45 m, our choice: the paper gives none); the "
                     "conventional scheme is computed with both ways of attaching the cables to the end-effector "
                     "corners: crossed (each cable to the far corner, the bundled paperB_conventional and the "
                     "larger workspace) and parallel (each to the corner on its own side).")
    report.table(("delta (deg)", "carriages (m^2)", "conventional, crossed (m^2)", "conventional, parallel (m^2)",
                  "carriages / crossed", "carriages / parallel"),
                 [(f"{r['degrees']:+g}", _number(r["carriages"]), _number(r["crossed"]), _number(r["parallel"]),
                   f"{r['against_crossed']:.3f}", f"{r['against_parallel']:.2f}") for r in ratios])
    against_crossed, against_parallel = [r["against_crossed"] for r in ratios], [r["against_parallel"] for r in ratios]
    report.paragraph("Areas from workspace/carriages.json, workspace/conventional_crossed.json and "
                     "workspace/conventional_parallel.json (orientations.k.area). The paper's claim, a much larger "
                     "workspace with carriages at every orientation, holds against the parallel attachment "
                     f"({min(against_parallel):.2f} to {max(against_parallel):.1f} times its area), most of all "
                     "once the end-effector turns. Against the crossed attachment it does not: the fixed anchors "
                     "reach the whole frame, and the carriages' area is "
                     f"{100 * (1 - max(against_crossed)):.0f}-{100 * (1 - min(against_crossed)):.0f} % smaller, "
                     "bounded by their travel. Figure 1a, which would settle the attachment, is not in the text.")
    plot_workspaces(report.folder / "paperB_fig3_workspace.png", list(workspaces.values()),
                    ["(b) passive carriages", "(a) conventional, crossed", "(a') conventional, parallel"])
    report.figure("paperB_fig3_workspace.png", "Figure 3 re-made: workspace outlines at each orientation")


def _stiffness_paragraphs(report: Report, maps: Mapping[str, Json]) -> None:
    report.heading("Stiffness along x (Section 2.3, Figure 4)", 3)
    report.paragraph("Pott's stiffness matrix K = J^T k J + sum T_i d2L_i/dq2 (EA = 1e5 N, our choice), tensions "
                     "by Pott's closed form in [10, 100] N (for carriages: where the closed-form tensions leave them "
                     "in balance), the carriages free to slide (Schur complement), directional stiffness "
                     "1 / (e_x^T K^-1 e_x), delta = 0.")
    report.numbers([
        (f"{key}: x-stiffness {stat} (N/m)", "much lower with carriages" if key == "carriages" else "—",
         f"stiffness.json: {key}/{stat}", "negative: unstable along x there" if maps[key][stat] < 0 else "")
        for key in maps for stat in ("median", "min", "max")])
    _plot_stiffness(report.folder, maps)
    report.figure("paperB_fig4_stiffness.png", "Figure 4 re-made: x-stiffness maps (log scale); blank where the "
                  "closed form leaves [10, 100] N or, for the carriages next to the lower guide, the stiffness is "
                  "negative")


def _readings_paragraphs(report: Report, entries: Sequence[Entry], rows: Sequence[CaseRow],
                         prototype: Sequence[PrototypeRow], vibration: Sequence[VibrationRow],
                         found: Mapping[int, tuple[float, float, float]]) -> None:
    report.heading("Cases I-VI under the three readings of the offset (Sections 4.3 and 5)", 3)
    report.paragraph("The offset tau_o of eq. 18, per reading (PIDOffset feedforward): 0, r_w T_o* on every motor, "
                     "eq. 19 as printed ('in a first approach'); 1, the trajectory generator's static tensions "
                     "r_w T_i*(t) (Section 4.2), our interpretation; 2, reading 1 plus the motor model "
                     "J alpha*'' + b_m alpha*' of eq. 13, our interpretation. Each row's numbers are its "
                     "metrics.json's pose_error (mean_norm = e_a of eq. 24, position_mean_norm, orientation_mean_abs, "
                     "position_max_norm), tracking_error/delta/max_abs and tension (sweeps/paperB_readings.toml). "
                     + closest_sentence(rows))
    header, table = case_table(rows)
    report.table((*header, "source"), [(*cells, row["source"]) for cells, row in zip(table, rows)])
    low, high = PAPER_B_TENSION_BOUNDS_N
    outside = [r for r in rows if not (low <= r["tensions"][0] and r["tensions"][1] <= high)]
    report.paragraph(f"Tensions inside [{low:g}, {high:g}] N in every case under every reading."
                     if not outside else f"Tensions leave [{low:g}, {high:g}] N in: "
                     + ", ".join(f"Case {r['case']} reading {r['feedforward']}" for r in outside))
    if prototype:
        report.heading("Prototype move, T* = 50 and 85 N, under each reading (Section 6.2, Figures 15-16)", 3)
        report.table(("T* (N)", "reading", "max position error ours (mm)", "paper, experiment (mm)", "e_a (m-rad)",
                      "tensions (N)", "source"),
                     [(f"{r['T_offset']:g}", f"{r['feedforward']}", f"{r['max_position'] * 1e3:.2f}",
                       f"about {r['paper_mm']:g}", f"{r['e_a']:.3e}",
                       f"[{r['tensions'][0]:.1f}, {r['tensions'][1]:.1f}]", r["source"]) for r in prototype])
    if vibration:
        report.heading("Vibration against T_o*, under each reading (Section 4.3, Figure 8)", 3)
        report.paragraph("The sway after the move, read from plant.x's spectrum (computed from each run's "
                         f"results.csv); Figure 8: the sway frequency {PAPER_B_VIBRATION_TREND[0]}, its amplitude "
                         f"{PAPER_B_VIBRATION_TREND[1]}.")
        report.table(("T_o* (N)", "reading", "sway frequency (Hz)", "sway amplitude (mm)",
                      "max x error during the move (mm)", "source"),
                     [(f"{r['T_offset']:g}", f"{r['feedforward']}", f"{r['frequency']:.2f}",
                       f"{r['amplitude'] * 1e3:.3f}", f"{r['max_x_error'] * 1e3:.2f}", r["source"]) for r in vibration])
    report.figure(_plot_paper_b_cases(report.folder, entries),
                  "Cases I-VI: pose error |Q* - Q| per reading of the offset")
    case_iv = next(e for e in entries if e["system"] == "paperB_case4" and e["feedforward"] == 2)
    _animation(report, case_iv["folder"], "paperB_case4.gif", 4.0, 20,
               f"Case IV under reading 2 of the offset, drawn from {case_iv['folder']}")
    printed, best = found[0], min(found.values(), key=lambda f: abs(math.log(f[0])))
    report.paragraph("What we cannot reproduce, and why. (1) The cases' average errors e_a: with the offset as eq. 19 "
                     f"prints it, ours are {printed[1]:.0f}-{printed[2]:.0f} times the paper's; every change of the "
                     "static tensions along the path must then come from the PID's integral. Fed forward as our "
                     f"interpretation of Section 4.2 reads it, the closest reading is {best[1]:.2g}-{best[2]:.2g} "
                     "times the paper's: what is left is the passive carriages' mode, excited by the move (see "
                     "docs/paperB_results.md), and the durations and Cases IV-VI's waypoints, which the paper does "
                     "not give (ours: orchestrator/studies/paper_b.py). (2) The prototype: the paper measured a 97 % "
                     "lower error with T* = 85 N; on our model of it the higher offset changes it by "
                     f"{_prototype_change(prototype)} "
                     "and the prototype's friction, cables and sensors are not described. (3) The "
                     "workspace comparison turns on how the conventional scheme's cables meet the end-effector "
                     "(Figure 1a is not in the text): see above. (4) The stiffness values scale with the cables' EA, "
                     "which the paper does not give; the carriages' x-stiffness comes from the tensions alone, hence "
                     "two orders below the fixed anchors' whatever EA is. Reproduced: tensions within [10, 100] N in "
                     "every case, and the trend of Figure 8 (higher T_o*, higher sway frequency, lower amplitude).")


def _plot_stiffness(folder: Path, maps: Mapping[str, Json]) -> str:
    plt = _pyplot()
    from matplotlib.colors import LogNorm

    fig, axes = plt.subplots(1, len(maps), figsize=(6 * len(maps), 4))
    for ax, (key, data) in zip(np.atleast_1d(axes), maps.items()):
        values = np.array([[np.nan if v is None or v <= 0 else v for v in row] for row in data["stiffness"]])
        mesh = ax.pcolormesh(data["x"], data["y"], values, norm=LogNorm(), shading="nearest")
        fig.colorbar(mesh, ax=ax, label="x-stiffness (N/m)")
        ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title=key.replace("_", ", "))
    return _save(fig, folder, "paperB_fig4_stiffness.png")


def _prototype_change(rows: Iterable[PrototypeRow]) -> str:
    """'x % under reading k, ...': how T* = 85 N changes the largest position error against 50 N."""
    by = {(r["T_offset"], r["feedforward"]): r["max_position"] for r in rows}
    return ", ".join(f"{100 * (by[(85.0, k)] / by[(50.0, k)] - 1):+.0f} % under reading {k}"
                     for k in FEEDFORWARD if (50.0, k) in by and (85.0, k) in by) + ";"


def _plot_paper_b_cases(folder: Path, entries: Sequence[Entry]) -> str:
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(FEEDFORWARD), figsize=(15, 4), sharey=True)
    for ax, reading in zip(axes, FEEDFORWARD):
        for key, design, entry in case_entries(entries):
            if entry["feedforward"] == reading:
                result = read_csv(folder / entry["folder"] / "results.csv")
                error = np.sqrt(sum((result[f"trajectory.{a}_ref"] - result[f"plant.{a}"]) ** 2
                                    for a in ("x", "y", "delta")))
                ax.plot(result["time"], error, lw=0.8, label=f"{key}" + (" conventional" if design != "novel" else ""))
        ax.set(xlabel="time (s)", yscale="log", title=f"reading {reading}: {FEEDFORWARD[reading][0].split(',')[0]}")
    axes[0].set(ylabel="|Q* - Q| (m-rad, eq. 24)")
    axes[-1].legend(fontsize=7)
    return _save(fig, folder, "paperB_runs.png")


# -- the command --------------------------------------------------------------------------------
def matrix_section(report: Report, fmus: FmuPaths, workers: int | None, scheduler: str | None) -> None:
    """Every controller on every paper robot (:mod:`orchestrator.studies.swap_matrix`): the table."""
    _, refused = swap_matrix.sources(fmus)
    run_many(swap_matrix.runs(report.ssps, refused), report.folder / "runs", workers, scheduler, "swap matrix")
    report.heading("The swap matrix: every controller on every paper robot")
    summary = swap_matrix.__doc__
    assert summary is not None, "the swap matrix's docstring is the report's text (stripped only by python -OO)"
    report.paragraph(" ".join(summary.split("\n\n")[0].split()))
    report.table(swap_matrix.HEADER, swap_matrix.rows(report.folder / "runs", refused))


def reproduce(out: FilePath, papers: Collection[str] = ("A", "B"), montecarlo_samples: int = 200,
              workers: int | None = None, scheduler: str | None = None) -> Path:
    """Build every FMU and SSP into ``out/build``, run the scenarios of ``papers``, write the report.

    Returns the path of ``report.md``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = clock.perf_counter()
    report = Report(out)
    built = build_all(out / "build")
    report.ssps = {name: Path(path) for name, path in built["ssps"].items()}
    report.heading("cdpr-cosim: the two papers reproduced", 1)
    report.paragraph("Made by `cdpr-cosim reproduce`. Each table gives the paper's number, ours, and where ours "
                     "comes from (a file in this folder, its key and the scale applied, or how it was computed).")
    if "A" in papers:
        run_many(paper_a_runs(report.ssps), out / "runs", workers, scheduler, "paper A")
        paper_a_section(report, montecarlo_samples, workers, scheduler)
    if "B" in papers:
        paper_b_section(report, workers, scheduler)
    if "matrix" in papers:
        matrix_section(report, built["fmus"], workers, scheduler)
    report.paragraph(f"Run time: {clock.perf_counter() - start:.0f} s.")
    report.write()
    return out / "report.md"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results/reproduce"), help="report folder "
                        "(default results/reproduce)")
    parser.add_argument("--paper", choices=("A", "B", "matrix"), action="append",
                        help="only this paper, or the swap matrix of every controller on every paper robot "
                             "(repeatable; default A and B)")
    parser.add_argument("--montecarlo-samples", type=int, default=200, metavar="N",
                        help="samples of paper A's Table 4 Monte Carlo (default 200)")
    add_engine_arguments(parser)


def command(args: argparse.Namespace) -> int:
    path = reproduce(args.out, tuple(args.paper or ("A", "B")), args.montecarlo_samples, args.workers, args.scheduler)
    print(f"report: {path} and {path.with_suffix('.html')}")
    return 0


COMMAND = ("run every scenario of both papers and write the reproduction report", add_arguments, command)
