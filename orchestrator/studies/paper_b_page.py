"""Paper B beside our runs: ``python -m orchestrator.studies.paper_b_page [--out docs]`` builds everything,
runs every paper B system and writes ``paperB_results.md`` with its figures into ``--out``.

Each number in the page comes from a run of the built ``.ssp`` files through :func:`orchestrator.simulate`
(the tests in ``tests/test_paperB_*.py`` assert the same numbers independently).
"""
import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from cdpr.carriage import carriage_model
from cdpr.robot import load_robot
from cdpr.statics import StaticsError, static_equilibrium
from cdpr.trajectory_generation import plan_trajectory
from orchestrator import simulate
from orchestrator.analyses.reference_loops import carriage_loop
from orchestrator.analyses.vibration import spectral_peaks
from orchestrator.build import build_all
from orchestrator.results import metrics
from orchestrator.studies.paper_b import (
    CASES,
    VIBRATION_MOVE,
    VIBRATION_TENSION_MAX,
    radians,
    sources,
    start_parameters,
    write_parameter_set,
)
from orchestrator.studies.published import PAPER_B_CASES_EA, PAPER_B_PROTOTYPE_MAX_ERROR_MM

OFFSETS = (50.0, 100.0, 150.0, 200.0)
WFW_ORIENTATIONS = {"case4": 0.0, "case5": -5.0, "case6": 9.0}


def _row(values):
    return "| " + " | ".join(values) + " |"


def _max_position_error(result):
    return float(np.max(np.hypot(result["trajectory.x_ref"] - result["plant.x"],
                                 result["trajectory.y_ref"] - result["plant.y"])))


def cases_table(ssps, cold):
    lines = [_row(["case", "waypoints (x m, y m, delta deg)", "durations (s)", "e_a ours", "e_a cold start",
                   "e_a paper", "max position error (mm)", "max delta error (mrad)", "tensions (N)"]),
             _row(["---"] * 9)]
    for key, case in CASES.items():
        for scheme, system in (("novel", f"paperB_{key}"), ("conventional", f"paperB_conventional_{key}")):
            if system not in ssps:
                continue
            result, info = simulate(ssps[system])
            summary = metrics(result, info)
            cold_ea = metrics(*simulate(ssps[system], ssv=[cold]))["pose_error"]["mean_norm"]
            waypoints = " -> ".join(f"({x:g}, {y:g}, {d:g})" for x, y, d in case.waypoints)
            lines.append(_row([f"{case.title.split(':')[0]} ({scheme})", waypoints,
                               " + ".join(f"{d:g}" for d in case.durations) + f", hold {case.hold:g}",
                               f"{summary['pose_error']['mean_norm']:.3e}", f"{cold_ea:.3e}", f"{PAPER_B_CASES_EA[key][1]:.3g}",
                               f"{_max_position_error(result) * 1e3:.2f}",
                               f"{summary['tracking_error']['delta']['max_abs'] * 1e3:.2f}",
                               f"[{summary['tension']['min']:.1f}, {summary['tension']['max']:.1f}]"]))
    return "\n".join(lines)


def split_figures(ssps, robot, zoh):
    """Co-simulation against the monolithic loop over Case I (10 s), both schemes, and the zero-order hold."""
    case = CASES["case1"]
    start = start_parameters(robot, case, 50.0)
    gains = robot["controller"]
    controller = {"kp": [gains["kp"]] * 4, "ki": [gains["ki"]] * 4, "kd": [gains["kd"]] * 4, "tension_offset": 50.0,
                  "tau_min": -10.0, "tau_max": 10.0, "preload": True}
    q0 = tuple(start[f"plant.{n}"] for n in ("x0", "y0", "delta0", "x_lc0", "x_uc0"))
    plan = plan_trajectory(radians(case), case.durations, carriage_model(robot), 50.0)
    monolithic = carriage_loop(carriage_model(robot), plan, controller,
                               (q0, [start[f"plant.T0[{i}]"] for i in range(1, 5)]), 1e-3, 10000)["state"]
    names = ("plant.x", "plant.y", "plant.delta", "carriages.x_lc", "carriages.x_uc")
    rows = [_row(["run (Case I, 10 s, 1 ms)", "x (m)", "y (m)", "delta (rad)", "x_lc (m)", "x_uc (m)"]),
            _row(["---"] * 6)]
    for label, options in (("ordered, first-order hold", {}), ("Jacobi, first-order hold", {"scheme": "jacobi"}),
                           ("ordered, zero-order hold", {"ssv": [zoh]})):
        result, _ = simulate(ssps["paperB_case1"], stop_time=10.0, **options)
        rows.append(_row([label] + [f"{np.max(np.abs(result[n] - monolithic[:, j])):.2e}" for j, n in enumerate(names)]))
    return "\n".join(rows)


def sweep(ssps, robot, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [_row(["T_o* (N)", "sway f (Hz)", "sway amplitude in x (mm, spectral)", "servo-mode f (Hz)",
                  "servo-mode amplitude (mm)", "max x error during the move (mm)"]), _row(["---"] * 6)]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    moved = VIBRATION_MOVE.durations[0]
    found = []
    for offset in OFFSETS:
        result, _ = simulate(ssps["paperB_vibration"], overrides=start_parameters(robot, VIBRATION_MOVE, offset,
                                                                                  VIBRATION_TENSION_MAX))
        t, x = result["time"], result["plant.x"]
        (servo_f, servo_a), = spectral_peaks(t, x, moved, band=(1.0, 3.0), count=1)
        (sway_f, sway_a), = spectral_peaks(t, x, moved, band=(3.0, 20.0), count=1)
        found.append((offset, sway_f, sway_a))
        during = t <= moved
        rows.append(_row([f"{offset:g}", f"{sway_f:.2f}", f"{sway_a * 1e3:.3f}", f"{servo_f:.2f}",
                          f"{servo_a * 1e3:.3f}",
                          f"{np.max(np.abs(result['trajectory.x_ref'] - x)[during]) * 1e3:.1f}"]))
        axes[0].plot(t, (x - result["trajectory.x_ref"]) * 1e3, lw=1, label=f"T_o* = {offset:g} N")
    offsets, frequencies, amplitudes = zip(*found)
    axes[1].plot(offsets, frequencies, "o-")
    axes[2].plot(offsets, np.array(amplitudes) * 1e3, "o-")
    axes[0].set(xlabel="time (s)", ylabel="x - x* (mm)", title="0.4 m in 1 s, then at rest")
    axes[1].set(xlabel="T_o* (N)", ylabel="sway frequency (Hz)", title="End-effector sway, from x")
    axes[2].set(xlabel="T_o* (N)", ylabel="sway amplitude in x (mm)", title="End-effector sway, from x")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "paperB_toffset_sweep.png", dpi=110)
    plt.close(fig)
    return "\n".join(rows)


def prototype(ssps):
    rows = [_row(["T* (N)", "max position error ours (mm)", "paper (experiment, mm)", "tensions (N)"]),
            _row(["---"] * 4)]
    for offset, paper in PAPER_B_PROTOTYPE_MAX_ERROR_MM.items():
        result, info = simulate(ssps["paperB_prototype_horizontal"], ssv=[f"resources/paperB_prototype_T{offset}.ssv"])
        summary = metrics(result, info)
        rows.append(_row([f"{offset}", f"{_max_position_error(result) * 1e3:.2f}", f"{paper:g}",
                          f"[{summary['tension']['min']:.1f}, {summary['tension']['max']:.1f}]"]))
    return "\n".join(rows)


def workspace_figure(robot, out):
    """The generator's workspace (T_1 = 50 N) at Cases IV-VI's orientations, their paths over it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = carriage_model(robot)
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


def wall_times(ssps):
    rows = []
    for scheme in ("ordered", "jacobi"):
        cpu = time.process_time()
        _, info = simulate(ssps["paperB_case1"], stop_time=10.0, scheme=scheme)
        cpu = time.process_time() - cpu
        rows.append(f"- {scheme}: {info['wall_time']:.2f} s of stepping for 10 s ({10.0 / info['wall_time']:.1f}x real "
                    f"time), {cpu:.2f} s of CPU")
    return "\n".join(rows)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    robot = load_robot("paperB")
    with tempfile.TemporaryDirectory() as scratch:
        ssps = build_all(Path(scratch) / "build")["ssps"]
        cold = str(write_parameter_set(Path(scratch) / "cold.ssv", {"controller.preload": False}))
        zoh = str(write_parameter_set(Path(scratch) / "zoh.ssv", {"carriages.first_order_hold": False}))
        sections = {"cases": cases_table(ssps, cold), "split": split_figures(ssps, robot, zoh),
                    "sweep": sweep(ssps, robot, args.out), "prototype": prototype(ssps), "wall": wall_times(ssps)}
    workspace_figure(robot, args.out)
    refused = "\n".join(f"- {CASES[k].title.split(':')[0]}: {reason}" for k, reason in sources()[1].items())
    template = (Path(__file__).parent / "paper_b_page.md.in").read_text()
    (args.out / "paperB_results.md").write_text(template.format(refused=refused, **sections))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
