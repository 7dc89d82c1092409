"""Paper B beside our runs: ``python -m orchestrator.studies.paper_b_page [--out docs]`` builds everything,
runs every paper B system and writes ``paperB_results.md`` with its figures into ``--out``.

Each number in the page comes from a run of the built ``.ssp`` files through :func:`orchestrator.simulate`
or the sweep engine (the readings of the offset, :mod:`orchestrator.studies.paper_b_readings`); the
tests in ``tests/test_paperB_*.py`` assert the same numbers independently.
"""
import argparse
import math
import tempfile
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from cdpr.pid_tuning import pid_settings
from cdpr.rigid_body.errors import StaticsError
from cdpr.rigid_body.model import rigid_body_model
from cdpr.rigid_body.statics import static_equilibrium
from cdpr.robot import RigidBodyRobot
from cdpr.trajectory_generation.plan import plan_trajectory
from orchestrator import simulate
from orchestrator.analyses.reference_loops import pid_offset_loop
from orchestrator.analyses.vibration import spectral_peaks
from orchestrator.build import build_all
from orchestrator.results import metrics, read_csv
from orchestrator.studies.paper_b import (
    CASES,
    VIBRATION_MOVE,
    FilePath,
    conventional_cases,
    paper_b_robot,
    radians,
    start_equilibrium,
    write_parameter_set,
)
from orchestrator.studies.paper_b_readings import (
    ATTRIBUTION_CASES,
    ATTRIBUTION_READING,
    ATTRIBUTION_VARIANTS,
    CaseRow,
    Entry,
    attribution,
    case_entries,
    case_i_durations,
    case_rows,
    case_table,
    closest_sentence,
    meeting_duration,
    orientation_by_segment,
    plot_durations,
    prototype_rows,
    reference_interpolation_error,
    run_readings,
    vibration_rows,
)
from orchestrator.studies.published import PAPER_B_CASES_EA

WORKERS = 2              # sweep workers: the page is written on a 2-core machine
WFW_ORIENTATIONS = {"case4": 0.0, "case5": -5.0, "case6": 9.0}

Ssps = Mapping[str, FilePath]   # system name -> built .ssp


def _row(values: Iterable[str]) -> str:
    return "| " + " | ".join(values) + " |"


def cases_table(ssps: Ssps, cold: str, entries: Iterable[Entry]) -> str:
    """The cases as shipped (reading 0) beside the paper's, and the same with the integral starting at 0."""
    lines = [_row(["case", "waypoints (x m, y m, delta deg)", "durations (s)", "e_a ours", "e_a cold start",
                   "e_a paper", "max position error (mm)", "max delta error (mrad)", "tensions (N)"]),
             _row(["---"] * 9)]
    for key, design, entry in case_entries(entries):
        if entry["feedforward"] != 0:
            continue
        case, summary = CASES[key], entry["metrics"]
        cold_ea = metrics(*simulate(ssps[entry["system"]], ssv=[cold]))["pose_error"]["mean_norm"]
        waypoints = " -> ".join(f"({x:g}, {y:g}, {d:g})" for x, y, d in case.waypoints)
        lines.append(_row([f"{case.title.split(':')[0]} ({design})", waypoints,
                           " + ".join(f"{d:g}" for d in case.durations) + f", hold {case.hold:g}",
                           f"{summary['pose_error']['mean_norm']:.3e}", f"{cold_ea:.3e}",
                           f"{PAPER_B_CASES_EA[key][1]:.3g}",
                           f"{summary['pose_error']['position_max_norm'] * 1e3:.2f}",
                           f"{summary['tracking_error']['delta']['max_abs'] * 1e3:.2f}",
                           f"[{summary['tension']['min']:.1f}, {summary['tension']['max']:.1f}]"]))
    return "\n".join(lines)


def _markdown(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    return "\n".join([_row(header), _row(["---"] * len(header))] + [_row(r) for r in rows])


def readings_table(rows: Iterable[CaseRow]) -> str:
    return _markdown(*case_table(rows))


def split_figures(ssps: Ssps, robot: RigidBodyRobot, zoh: str) -> str:
    """Co-simulation against the monolithic loop over Case I (10 s), both schemes, and the zero-order hold."""
    case = CASES["case1"]
    gains = pid_settings(robot)
    start = start_equilibrium(robot, case, gains.tension_offset)
    controller = {"kp": [gains.kp] * 4, "ki": [gains.ki] * 4, "kd": [gains.kd] * 4,
                  "tension_offset": gains.tension_offset, "tau_min": -10.0, "tau_max": 10.0, "preload": True}
    plan = plan_trajectory(radians(case), case.durations, rigid_body_model(robot), gains.tension_offset)
    monolithic = pid_offset_loop(rigid_body_model(robot), plan, controller, start, 1e-3, 10000)["state"]
    names = ("plant.x", "plant.y", "plant.delta", "carriages.x_c[1]", "carriages.x_c[2]")
    rows = [_row(["run (Case I, 10 s, 1 ms)", "x (m)", "y (m)", "delta (rad)", "x_c[1] (m)", "x_c[2] (m)"]),
            _row(["---"] * 6)]
    for label, options in (("ordered, first-order hold", {}), ("Jacobi, first-order hold", {"scheme": "jacobi"}),
                           ("ordered, zero-order hold", {"ssv": [zoh]})):
        result, _ = simulate(ssps["paperB_case1"], stop_time=10.0, **options)
        rows.append(_row([label] + [f"{np.max(np.abs(result[n] - monolithic[:, j])):.2e}"
                                    for j, n in enumerate(names)]))
    return "\n".join(rows)


def sweep(folder: Path, entries: Iterable[Entry], out: Path) -> str:
    """Figure 8 per reading: the sway and the servo mode after the move, and the x error during it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [_row(["reading", "T_o* (N)", "sway f (Hz)", "sway amplitude in x (mm, spectral)", "servo-mode f (Hz)",
                  "servo-mode amplitude (mm)", "max x error during the move (mm)"]), _row(["---"] * 7)]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    moved = VIBRATION_MOVE.durations[0]
    found = vibration_rows(folder, entries)
    for row in found:
        result = read_csv(folder / row["source"])
        t, x = result["time"], result["plant.x"]
        (servo_f, servo_a), = spectral_peaks(t, x, moved, band=(1.0, 3.0), count=1)
        rows.append(_row([f"{row['feedforward']}", f"{row['T_offset']:g}", f"{row['frequency']:.2f}",
                          f"{row['amplitude'] * 1e3:.3f}", f"{servo_f:.2f}", f"{servo_a * 1e3:.3f}",
                          f"{row['max_x_error'] * 1e3:.1f}"]))
        if row["feedforward"] == 0:
            axes[0].plot(t, (x - result["trajectory.x_ref"]) * 1e3, lw=1, label=f"T_o* = {row['T_offset']:g} N")
    for reading in sorted({r["feedforward"] for r in found}):
        mine = [r for r in found if r["feedforward"] == reading]
        axes[1].plot([r["T_offset"] for r in mine], [r["frequency"] for r in mine], "o-", label=f"reading {reading}")
        axes[2].plot([r["T_offset"] for r in mine], [r["amplitude"] * 1e3 for r in mine], "o-",
                     label=f"reading {reading}")
    axes[0].set(xlabel="time (s)", ylabel="x - x* (mm)", title="0.4 m in 1 s, then at rest (reading 0)")
    axes[1].set(xlabel="T_o* (N)", ylabel="sway frequency (Hz)", title="End-effector sway, from x")
    axes[2].set(xlabel="T_o* (N)", ylabel="sway amplitude in x (mm)", title="End-effector sway, from x")
    for ax in axes:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "paperB_toffset_sweep.png", dpi=110)
    plt.close(fig)
    return "\n".join(rows)


def prototype(entries: Iterable[Entry]) -> str:
    return _markdown(["T* (N)", "reading", "max position error ours (mm)", "paper (experiment, mm)", "e_a (m-rad)",
                      "tensions (N)"],
                     [[f"{r['T_offset']:g}", f"{r['feedforward']}", f"{r['max_position'] * 1e3:.2f}",
                       f"{r['paper_mm']:g}", f"{r['e_a']:.3e}", f"[{r['tensions'][0]:.1f}, {r['tensions'][1]:.1f}]"]
                      for r in prototype_rows(entries)])


def durations(ssps: Ssps, scratch: Path, out: Path) -> str:
    """Case I's e_a against its duration per reading, the figure and the durations that meet the paper's."""
    target = PAPER_B_CASES_EA["case1"][1]
    found = case_i_durations(ssps["paperB_case1"], scratch, workers=WORKERS)
    plot_durations(out / "paperB_case1_durations.png", found, target)
    header = ["reading"] + [f"{d:g} s" for d, _ in found[0]] + [f"duration for {target:g} m-rad"]
    rows = []
    for reading, points in found.items():
        meets = meeting_duration(points, target)
        rows.append([f"{reading}"] + [f"{e:.3e}" for _, e in points]
                    + ["beyond the longest run" if meets is None else f"{meets:.1f} s"])
    return _markdown(header, rows)


def what_is_left(ssps: Ssps, scratch: Path, folder: Path, entries: Iterable[Entry], robot: RigidBodyRobot
                 ) -> tuple[str, str, str]:
    """The remaining error under reading 2: the model changed one thing at a time, the generator's
    interpolation, and Case IV's orientation error per segment."""
    found = attribution(ssps, scratch, workers=WORKERS)
    header = ["change (reading 2)"] + [f"{CASES[c].title.split(':')[0]}: e_a, orientation part"
                                       for c in ATTRIBUTION_CASES]
    rows = []
    for variant in ATTRIBUTION_VARIANTS:
        cells = [variant]
        for case in ATTRIBUTION_CASES:
            pose = found[case][variant]
            cells.append("run failed" if pose is None
                         else f"{pose['mean_norm']:.3e}, {pose['orientation_mean_abs']:.3e}")
        rows.append(cells)
    variants = _markdown(header, rows)
    model = rigid_body_model(robot)
    interpolation = ", ".join(
        f"{CASES[c].title.split(':')[0]} {reference_interpolation_error(model, CASES[c], 50.0) * 1e6:.2g} µm"
        for c in ATTRIBUTION_CASES)
    case4 = next(e for key, design, e in case_entries(entries)
                 if key == "case4" and design == "novel" and e["feedforward"] == ATTRIBUTION_READING)
    segments = _markdown(["segment (Case IV, reading 2)", "mean orientation error (mrad)", "strongest oscillation"],
                         [[f"{a:g}-{b:g} s", f"{m * 1e3:.3f}", f"{f:.2f} Hz, {amp * 1e3:.3f} mrad"]
                          for a, b, m, (f, amp) in orientation_by_segment(folder, case4, CASES["case4"])])
    return variants, interpolation, segments


def workspace_figure(robot: RigidBodyRobot, out: Path) -> None:
    """The generator's workspace (T_1 = 50 N) at Cases IV-VI's orientations, their paths over it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = rigid_body_model(robot)
    xs, ys = np.arange(-0.55, 0.5501, 0.01), np.arange(0.03, 0.77, 0.01)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for ax, (key, degrees) in zip(axes, WFW_ORIENTATIONS.items()):
        feasible = np.zeros((len(ys), len(xs)), bool)
        for j, y in enumerate(ys):
            guess = None
            for i, x in enumerate(xs):
                try:
                    guess = static_equilibrium((x, y, math.radians(degrees)), model, 50.0, guess)
                    feasible[j, i] = True
                except StaticsError:
                    guess = None
        ax.contourf(xs, ys, feasible, levels=[0.5, 1.5], colors=["#cfe3f5"])
        path = np.array(CASES[key].waypoints)
        ax.plot(path[:, 0], path[:, 1], "k-o", ms=4)
        ax.plot(*path[0, :2], "o", color="green", ms=9)
        ax.plot(*path[-1, :2], "o", color="red", ms=9)
        ax.set(xlim=(-0.6, 0.6), ylim=(0.0, 0.8), aspect="equal", xlabel="x (m)", ylabel="y (m)",
               title=f"{CASES[key].title.split(':')[0]}, delta = {degrees:g} deg")
    fig.tight_layout()
    fig.savefig(out / "paperB_wfw.png", dpi=110)
    plt.close(fig)


def wall_times(ssps: Ssps) -> str:
    rows = []
    for scheme in ("ordered", "jacobi"):
        cpu = time.process_time()
        _, info = simulate(ssps["paperB_case1"], stop_time=10.0, scheme=scheme)
        cpu = time.process_time() - cpu
        rows.append(f"- {scheme}: {info['wall_time']:.2f} s of stepping for 10 s ({10.0 / info['wall_time']:.1f}x real "
                    f"time), {cpu:.2f} s of CPU")
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    robot = paper_b_robot("paperB")
    with tempfile.TemporaryDirectory() as scratch_dir:
        scratch = Path(scratch_dir)
        ssps = build_all(scratch / "build")["ssps"]
        cold = str(write_parameter_set(scratch / "cold.ssv", {"controller.preload": False}))
        zoh = str(write_parameter_set(scratch / "zoh.ssv", {"carriages.first_order_hold": False}))
        entries = run_readings(lambda name: ssps[name], scratch / "readings", workers=WORKERS)
        rows = case_rows(entries)
        variants, interpolation, segments = what_is_left(ssps, scratch / "attribution", scratch / "readings", entries,
                                                         robot)
        sections = {"cases": cases_table(ssps, cold, entries), "readings": readings_table(rows),
                    "closest": closest_sentence(rows), "durations": durations(ssps, scratch / "durations", args.out),
                    "variants": variants, "interpolation": interpolation, "segments": segments,
                    "split": split_figures(ssps, robot, zoh), "sweep": sweep(scratch / "readings", entries, args.out),
                    "prototype": prototype(entries), "wall": wall_times(ssps)}
    workspace_figure(robot, args.out)
    refused = "\n".join(f"- {CASES[k].title.split(':')[0]}: {reason}" for k, reason in conventional_cases()[1].items())
    template = (Path(__file__).parent / "paper_b_page.md.in").read_text()
    (args.out / "paperB_results.md").write_text(template.format(refused=refused, **sections))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
