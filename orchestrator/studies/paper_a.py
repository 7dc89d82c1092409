"""Paper A's study: the demo that runs NCGPC and CTC on the accelerating circle and prints them beside
the paper's errors (Figures 9-10)."""
import argparse
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orchestrator.build import build_all
from orchestrator.catalogue import BUILD_DIR
from orchestrator.run import run_and_write
from orchestrator.studies.published import PAPER_A_RMS_CM, PAPER_A_WINDOWS

CONTROLLERS = ("ncgpc", "ctc")   # each runs as the shipped system paperA_<controller>_circle


def demo(out: str | os.PathLike[str], build: str | os.PathLike[str] = BUILD_DIR) -> dict[str, dict[str, Any]]:
    """Build every shipped system into ``build``, run both controllers on the circle into ``out``,
    print the comparison with the paper, and plot both runs in ``out/comparison.png``.

    Returns
    -------
    dict
        ``{controller: metrics}`` of both runs.
    """
    out = Path(out)
    ssps = build_all(build)["ssps"]
    runs = {}
    for controller in CONTROLLERS:
        system = f"paperA_{controller}_circle"
        result, _, summary = run_and_write(ssps[system], out / system, windows=PAPER_A_WINDOWS)
        runs[controller] = (result, summary)
    print("Paper A, circle reference, nominal plant, 1 ms, ordered scheme")
    print(f"{'axis':4} {'window s':9} {'NCGPC RMS cm':>13} {'CTC RMS cm':>11} {'paper NCGPC':>12} {'paper CTC':>10}")
    for (axis, window), (paper_ncgpc, paper_ctc) in PAPER_A_RMS_CM.items():
        ours = [runs[c][1]["tracking_error"][axis]["intervals"][window]["rms"] * 100 for c in CONTROLLERS]
        print(f"{axis:4} {window:9} {ours[0]:13.5f} {ours[1]:11.5f} {paper_ncgpc:12.2f} {paper_ctc:10.2f}")
    for controller in CONTROLLERS:
        t = runs[controller][1].get("first_saturation_time")
        print(f"{controller.upper():5} torque saturation from t = {t if t is None else round(t, 3)} s")
    comparison_plot(out / "comparison.png", {c.upper(): r for c, (r, _) in runs.items()})
    print(f"plots and results in {out}")
    return {c: summary for c, (_, summary) in runs.items()}


def comparison_plot(path: str | os.PathLike[str], results: Mapping[str, NDArray[np.void]]) -> None:
    """Paths and x, y tracking errors (cm) of several runs of the circle in one PNG at ``path``.

    ``results`` maps a label to a run's result array (``plant.x``, ``trajectory.x_ref``, ...).
    """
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


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results/demo"), help="default: results/demo")


def _command(args: argparse.Namespace) -> int:
    demo(args.out)
    return 0


COMMAND = ("build, run NCGPC and CTC on paper A's circle, compare with the paper", _arguments, _command)
