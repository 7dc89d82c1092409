"""Paper B's offset ``tau_o`` (eq. 18) under its three readings, :data:`cdpr.pid_offset.FEEDFORWARD`:
every case, the prototype move and the Figure 8 move, each under each reading (the sweeps
``sweeps/paperB_*readings.toml``, run by the sweep engine), and Case I's eq. 24 error against its
segment duration.

Readings: 0, the printed eq. 19 (``r_w T_o*`` on every motor, "in a first approach"); 1, the static
tensions of the trajectory generator ``r_w T_i*(t)`` (Section 4.2); 2, reading 1 plus the motor model
``J alpha*'' + b_m alpha*'`` (eq. 13). 1 and 2 are our interpretation beside the printed one.

Everything here returns plain data read from the runs' ``metrics.json`` and ``results.csv``; the
reproduction report (:mod:`orchestrator.studies.report`) and the paper B page
(:mod:`orchestrator.studies.paper_b_page`) lay it out.
"""
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from itertools import pairwise
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from cdpr.pid_offset import FEEDFORWARD
from cdpr.rigid_body.model import RigidBodyModel, pretensioned_joint_angles
from cdpr.rigid_body.statics import Equilibrium, static_equilibrium
from cdpr.trajectory_generation.plan import plan_trajectory, reference
from orchestrator.analyses.vibration import spectral_peaks
from orchestrator.parallel import run_many
from orchestrator.results import read_csv
from orchestrator.studies.paper_b import CASES, VIBRATION_MOVE, Case, FilePath, radians
from orchestrator.studies.published import PAPER_B_CASES_EA, PAPER_B_PROTOTYPE_MAX_ERROR_MM
from orchestrator.sweep import load_sweep, run_sweep

SWEEPS = Path(__file__).resolve().parents[2] / "sweeps"
READING_SWEEPS = ("paperB_readings", "paperB_prototype_readings", "paperB_vibration_readings")
CASE_I_DURATIONS = (2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0)     # s, Case I's segment
SWAY_BAND = (3.0, 20.0)        # Hz: the end-effector's sway against the carriages (Figure 8)

Points = Sequence[tuple[float, float]]   # [(duration s, e_a m-rad)] of Case I


class Entry(TypedDict):
    """A run of the readings' sweeps (:func:`run_readings`)."""
    sweep: str
    folder: Path               # relative to the sweeps' folder
    system: str
    feedforward: int
    T_offset: float | None     # N, None where the sweep keeps the system's
    metrics: dict[str, Any]    # the run's metrics.json


class CaseRow(TypedDict):
    """A case under a reading (:func:`case_rows`)."""
    case: str
    design: str
    feedforward: int
    e_a: float
    paper: float
    ratio: float
    position: float
    orientation: float
    max_position: float
    max_orientation: float
    tensions: tuple[float, float]
    source: str


class PrototypeRow(TypedDict):
    """The prototype move under a reading (:func:`prototype_rows`)."""
    T_offset: float
    feedforward: int
    max_position: float
    paper_mm: float | None
    e_a: float
    tensions: tuple[float, float]
    source: str


class VibrationRow(TypedDict):
    """The Figure 8 move under a reading (:func:`vibration_rows`)."""
    T_offset: float
    feedforward: int
    frequency: float
    amplitude: float
    max_x_error: float
    source: str


def run_readings(resolve: Callable[[str], FilePath], out: FilePath, workers: int | None = None,
                 scheduler: str | None = None) -> list[Entry]:
    """Run the readings' sweeps into ``out/<sweep name>`` (finished runs are kept).

    Returns
    -------
    list of dict
        Per run: ``sweep``, ``folder`` (relative to ``out``), ``system``, ``feedforward`` (int),
        ``T_offset`` (N, None where the sweep keeps the system's) and ``metrics``.
    """
    out = Path(out)
    entries: list[Entry] = []
    for name in READING_SWEEPS:
        for row in run_sweep(load_sweep(SWEEPS / f"{name}.toml"), out / name, resolve, workers, scheduler):
            folder = Path(name) / "runs" / row["run"]
            entries.append({"sweep": name, "folder": folder, "system": row["system"],
                            "feedforward": int(row["feedforward"]), "T_offset": row.get("T_offset"),
                            "metrics": _metrics(out / folder)})
    return entries


def _case(system: str) -> tuple[str, str] | None:
    """``(case key, design)`` of a paper B case system, None for the others: its robot, the paper's novel
    design (passive carriages) or the conventional one (fixed anchors)."""
    for key in CASES:
        if system == f"paperB_{key}":
            return key, "novel"
        if system == f"paperB_conventional_{key}":
            return key, "conventional"
    return None


def case_entries(entries: Iterable[Entry]) -> list[tuple[str, str, Entry]]:
    """The runs of Cases I-VI, ``[(case key, design, entry)]`` in case, design and reading order."""
    found = [(*case, e) for e in entries if (case := _case(e["system"]))]
    order = list(CASES)
    return sorted(found, key=lambda f: (order.index(f[0]), f[1] != "novel", f[2]["feedforward"]))


def case_rows(entries: Iterable[Entry]) -> list[CaseRow]:
    """One row per case and reading: the eq. 24 error beside the paper's with its parts, the largest
    errors and the tensions.

    Returns
    -------
    list of dict
        ``case`` (roman numeral), ``design`` (novel or conventional), ``feedforward``, ``e_a`` and ``paper`` (m-rad),
        ``ratio`` (ours / paper), ``position`` (m) and ``orientation`` (rad) parts, ``max_position``
        (m), ``max_orientation`` (rad), ``tensions`` (min, max; N), ``source`` (the metrics file).
    """
    rows: list[CaseRow] = []
    for key, design, entry in case_entries(entries):
        m = entry["metrics"]
        roman, paper = PAPER_B_CASES_EA[key]
        pose = m["pose_error"]
        rows.append({"case": roman, "design": design, "feedforward": entry["feedforward"], "e_a": pose["mean_norm"],
                     "paper": paper, "ratio": pose["mean_norm"] / paper, "position": pose["position_mean_norm"],
                     "orientation": pose["orientation_mean_abs"], "max_position": pose["position_max_norm"],
                     "max_orientation": m["tracking_error"]["delta"]["max_abs"],
                     "tensions": (m["tension"]["min"], m["tension"]["max"]),
                     "source": str(entry["folder"] / "metrics.json")})
    return rows


CASE_HEADER = ("case", "reading", "e_a ours (m-rad)", "e_a paper", "ours / paper", "position part (m)",
               "orientation part (rad)", "max position error (mm)", "max orientation error (mrad)", "tensions (N)")


def case_table(rows: Iterable[CaseRow]) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """:data:`CASE_HEADER` and the formatted rows of :func:`case_rows`."""
    return CASE_HEADER, [(f"{r['case']}" + (" (conventional)" if r["design"] != "novel" else ""), f"{r['feedforward']}",
                          f"{r['e_a']:.3e}", f"{r['paper']:.3g}", f"{r['ratio']:.2f}", f"{r['position']:.3e}",
                          f"{r['orientation']:.3e}", f"{r['max_position'] * 1e3:.2f}",
                          f"{r['max_orientation'] * 1e3:.2f}", f"[{r['tensions'][0]:.1f}, {r['tensions'][1]:.1f}]")
                         for r in rows]


def closeness(rows: Sequence[CaseRow]) -> dict[int, tuple[float, float, float]]:
    """Per reading, over the novel design's Cases I-VI: ``{reading: (geometric mean, lowest, highest)}``
    of ours / paper."""
    found = {}
    for reading in FEEDFORWARD:
        ratios = [r["ratio"] for r in rows if r["feedforward"] == reading and r["design"] == "novel"]
        if ratios:
            found[reading] = (math.exp(sum(map(math.log, ratios)) / len(ratios)), min(ratios), max(ratios))
    return found


def closest_sentence(rows: Sequence[CaseRow]) -> str:
    """Which reading comes closest to the paper's eq. 24 errors, and by how much, as a sentence."""
    found = closeness(rows)
    best = min(found, key=lambda k: abs(math.log(found[k][0])))
    parts = "; ".join(f"reading {k} ({FEEDFORWARD[k][0]}): {g:.2g} times the paper's on geometric mean, "
                      f"{lo:.2g} to {hi:.2g}" for k, (g, lo, hi) in found.items())
    return (f"Closest to the paper's Cases I-VI: reading {best}, {FEEDFORWARD[best][0]} (our interpretation; "
            f"the paper prints reading 0). Ours over the paper's e_a, per reading: {parts}.")


def _swept_offset(entry: Entry) -> float:
    """T_o* (N) of a run of a sweep over it."""
    offset = entry["T_offset"]
    if offset is None:
        raise ValueError(f"{entry['folder']}: the sweep {entry['sweep']} sets no T_offset")
    return offset


def prototype_rows(entries: Iterable[Entry]) -> list[PrototypeRow]:
    """The prototype move per T* and reading: largest position error (m) beside the paper's (mm), tensions."""
    rows: list[PrototypeRow] = []
    for e in sorted((e for e in entries if e["sweep"] == "paperB_prototype_readings"),
                    key=lambda e: (_swept_offset(e), e["feedforward"])):
        m = e["metrics"]
        rows.append({"T_offset": _swept_offset(e), "feedforward": e["feedforward"],
                     "max_position": m["pose_error"]["position_max_norm"],
                     "paper_mm": PAPER_B_PROTOTYPE_MAX_ERROR_MM.get(int(_swept_offset(e))),
                     "e_a": m["pose_error"]["mean_norm"], "tensions": (m["tension"]["min"], m["tension"]["max"]),
                     "source": str(e["folder"] / "metrics.json")})
    return rows


def vibration_rows(out: FilePath, entries: Iterable[Entry]) -> list[VibrationRow]:
    """The Figure 8 move per T_o* and reading: the sway after the move (frequency Hz, amplitude m, from
    ``plant.x``'s spectrum) and the largest x error during it (m)."""
    rows: list[VibrationRow] = []
    for e in sorted((e for e in entries if e["sweep"] == "paperB_vibration_readings"),
                    key=lambda e: (e["feedforward"], _swept_offset(e))):
        result = read_csv(Path(out) / e["folder"] / "results.csv")
        moved = VIBRATION_MOVE.durations[0]
        (frequency, amplitude), = spectral_peaks(result["time"], result["plant.x"], moved, band=SWAY_BAND, count=1)
        during = result["time"] <= moved
        rows.append({"T_offset": _swept_offset(e), "feedforward": e["feedforward"], "frequency": frequency,
                     "amplitude": amplitude,
                     "max_x_error": float(np.max(np.abs(result["trajectory.x_ref"] - result["plant.x"])[during])),
                     "source": str(e["folder"] / "results.csv")})
    return rows


def _metrics(run: Path) -> dict[str, Any]:
    """A run's ``metrics.json``."""
    return json.loads((run / "metrics.json").read_text())


# -- Case I against its duration ----------------------------------------------------------------
def case_i_durations(ssp: FilePath, out: FilePath, workers: int | None = None, scheduler: str | None = None,
                     durations: Sequence[float] = CASE_I_DURATIONS) -> dict[int, list[tuple[float, float]]]:
    """Case I's eq. 24 error for each segment duration and reading, each run holding 1 s at the end
    as the shipped case does; runs in ``out/case1_T<duration>_ff<reading>``.

    Returns
    -------
    dict
        ``{reading: [(duration s, e_a m-rad), ...]}``.
    """
    hold = CASES["case1"].hold
    runs = [{"id": f"case1_T{d:g}_ff{k}", "ssp": ssp,
             "options": {"stop_time": d + hold,
                         "overrides": {"trajectory.duration[1]": d, "controller.feedforward": k}}}
            for k in FEEDFORWARD for d in durations]
    run_many(runs, out, workers, scheduler, "Case I durations")
    return {k: [(d, _metrics(Path(out) / f"case1_T{d:g}_ff{k}")["pose_error"]["mean_norm"]) for d in durations]
            for k in FEEDFORWARD}



def meeting_duration(points: Points, target: float) -> float | None:
    """The duration (s) at which ``points`` ``[(duration, e_a)]`` reach ``target`` (log-log interpolation
    between the two runs around it), None if no run reaches it, the shortest if all do."""
    for (d0, e0), (d1, e1) in pairwise(points):
        if e0 <= target:
            return d0
        if e1 <= target:
            return math.exp(math.log(d0) + math.log(target / e0) / math.log(e1 / e0) * math.log(d1 / d0))
    return points[-1][0] if points[-1][1] <= target else None


def plot_durations(path: FilePath, found: Mapping[int, Points], target: float) -> FilePath:
    """e_a against Case I's duration per reading (log-log), the paper's value as a line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for k, points in found.items():
        durations, errors = zip(*points)
        ax.loglog(durations, errors, "o-", label=f"reading {k}: {FEEDFORWARD[k][0].split(',')[0]}")
    ax.axhline(target, color="k", ls="--", lw=1, label=f"paper, Case I: {target:g} m-rad")
    ax.axvline(CASES["case1"].durations[0], color="grey", ls=":", lw=1, label="our shipped duration")
    ax.set(xlabel="Case I segment duration (s)", ylabel="e_a, eq. 24 (m-rad)",
           title="Case I: eq. 24 error against the duration of the move")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -- what is left after the feed-forward --------------------------------------------------------
# changes of the model, one at a time, on the cases below under reading 2: what the remaining error rests on
ATTRIBUTION_VARIANTS: dict[str, dict[str, float]] = {
    "as shipped": {},
    "cables 3x softer (EA = 3e4 N)": {"plant.EA": 3e4, "trajectory.EA": 3e4},
    "no pulley wrap (r_p = 0)": {"plant.r_p": 0.0, "trajectory.r_p": 0.0},
    "no carriage friction (b_c = 0)": {"carriages.b_c[1]": 0.0, "carriages.b_c[2]": 0.0},
    "carriages 3x lighter (m_c = 1 kg)": {"carriages.m_c[1]": 1.0, "carriages.m_c[2]": 1.0},
    "statics sampled 4x finer (samples = 128)": {"trajectory.samples": 128},
}
ATTRIBUTION_CASES = ("case1", "case4", "case6")
ATTRIBUTION_READING = 2


def attribution(ssps: Mapping[str, FilePath], out: FilePath, workers: int | None = None, scheduler: str | None = None
                ) -> dict[str, dict[str, dict[str, Any] | None]]:
    """Each :data:`ATTRIBUTION_VARIANTS` on each :data:`ATTRIBUTION_CASES` under reading 2.

    Returns
    -------
    dict
        ``{case: {variant: metrics["pose_error"] or None if the run failed}}``.
    """
    runs = [{"id": f"{case}/{i}", "ssp": ssps[f"paperB_{case}"],
             "options": {"overrides": {**changes, "controller.feedforward": ATTRIBUTION_READING}}}
            for case in ATTRIBUTION_CASES for i, changes in enumerate(ATTRIBUTION_VARIANTS.values())]
    run_many(runs, out, workers, scheduler, "attribution")
    found: dict[str, dict[str, dict[str, Any] | None]] = {}
    for case in ATTRIBUTION_CASES:
        found[case] = {}
        for i, variant in enumerate(ATTRIBUTION_VARIANTS):
            metrics = _metrics(Path(out) / case / str(i))
            found[case][variant] = metrics.get("pose_error") if metrics["status"] == "completed" else None
    return found


def reference_interpolation_error(model: RigidBodyModel, case: Case, tension_offset: float,
                                  samples: int = 400) -> float:
    """Largest difference (m of cable) between the generator's joint references and the inverse
    kinematics of the statics solved afresh at the same reference pose, over ``samples`` times of
    ``case``: what the generator's interpolation adds to the joint references."""
    plan = plan_trajectory(radians(case), case.durations, model, tension_offset)
    worst = 0.0
    guess: Equilibrium | None = None
    for t in np.linspace(0.0, sum(case.durations), samples):
        pose, _, _, _, alpha, _ = reference(plan, t)
        guess = static_equilibrium(pose, model, tension_offset, guess)
        direct = pretensioned_joint_angles(guess.q, guess.tensions, [0.0] * len(alpha), model)
        worst = max(worst, max(abs(a - b) for a, b in zip(alpha, direct)) * model.drum_radius)
    return worst


def orientation_by_segment(out: FilePath, entry: Entry, case: Case
                           ) -> list[tuple[float, float, float, tuple[float, float]]]:
    """Per segment of ``case``: ``(start s, end s, mean |delta* - delta| rad, (peak frequency Hz,
    amplitude rad))`` of a run's orientation error, the peak the strongest of its spectrum in 0.2-20 Hz."""
    result = read_csv(Path(out) / entry["folder"] / "results.csv")
    time, error = result["time"], result["trajectory.delta_ref"] - result["plant.delta"]
    bounds = np.concatenate(([0.0], np.cumsum(case.durations)))
    segments = []
    for start, end in pairwise(bounds):
        inside = (time >= start) & (time < end)
        (peak,) = spectral_peaks(time[inside], error[inside], start, band=(0.2, 20.0), count=1)
        segments.append((float(start), float(end), float(np.mean(np.abs(error[inside]))), peak))
    return segments
