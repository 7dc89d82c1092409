"""``cdpr-cosim animate`` and ``run --animate`` on short real runs of both papers' robots: the GIF's frames
and their delays, the end-effector drawn where the results put it (through the axes' transform), the
cables in the colour of their tension, the carriages' cable routing, and the folders it refuses."""
import json

import numpy as np
import pytest
from fmpy import read_model_description
from matplotlib import colormaps
from PIL import Image

from helpers.commands import cli
from orchestrator.animation import (
    END_EFFECTOR_COLOUR,
    TENSION_COLOURS,
    figure,
    frame_rows,
    geometry,
    load_run,
    scene,
    title,
)
from orchestrator.results import read_csv
from orchestrator.ssp import read_ssd, unpacked

RED = np.array([int(END_EFFECTOR_COLOUR[k:k + 2], 16) for k in (1, 3, 5)])


@pytest.fixture(scope="module")
def paper_a_run(ncgpc_ssp, tmp_path_factory):
    out = tmp_path_factory.mktemp("animation") / "paperA"
    done = cli("run", ncgpc_ssp, "--stop-time", "0.5", "--no-plots", "--animate", "--set", "controller.horizon=0.02",
               "--out", out)
    assert done.returncode == 0, done.stderr
    return out, done.stdout


@pytest.fixture(scope="module", params=["paperB_case4", "paperB_conventional_case2"])
def paper_b_run(request, built, tmp_path_factory):
    out = tmp_path_factory.mktemp("animation") / request.param
    done = cli("run", built["ssps"][request.param], "--stop-time", "1", "--no-plots", "--out", out)
    assert done.returncode == 0, done.stderr
    return out


def _frames(path):
    """Every frame of a GIF as an RGB array, and each frame's delay (ms)."""
    image = Image.open(path)
    frames, delays = [], []
    for k in range(image.n_frames):
        image.seek(k)
        delays.append(image.info["duration"])
        frames.append(np.asarray(image.convert("RGB"), dtype=float))
    return frames, delays


def _pixel(ax, point, height):
    """(column, row) of the image pixel whose centre shows ``point`` (m)."""
    x, y = ax.transData.transform(point)
    return np.array([x - 0.5, height - y - 0.5])


def _red_centroid(frame):
    """(column, row) of the centroid of the end-effector's red pixels."""
    rows, columns = np.nonzero(np.abs(frame - RED).max(axis=2) < 40)
    assert len(rows) > 20
    return np.array([columns.mean(), rows.mean()])


def _drawn_figure(folder, speed_up, fps):
    """The animation's figure of the run in ``folder``, at frame 0, with the rows its frames show."""
    result, parameters = load_run(folder)
    drawn = scene(result, parameters)
    rows = frame_rows(result["time"], speed_up, fps)
    fig, ax, show = figure(drawn, result, rows, speed_up, title=title(folder))
    return result, drawn, rows, fig, ax, show


def test_run_animate_draws_the_point_mass_in_real_time_where_the_results_put_it(paper_a_run):
    out, stdout = paper_a_run
    frames, delays = _frames(out / "animation.gif")
    # 0.5 s at 25 frames per second of real time: t = 0, 0.04, ..., 0.48 s, 40 ms apart
    assert len(frames) == 13 and delays == [40] * 13
    assert f"animation {out / 'animation.gif'}: 13 frames at 25 fps, t = 0-0.48 s at real time" in stdout
    result = read_csv(out / "results.csv")
    assert title(out) == "paperA_ncgpc_circle"          # the system's name, from metrics.json
    _, _, rows, _, ax, _ = _drawn_figure(out, 1.0, 25)
    assert list(result["time"][rows]) == pytest.approx([0.04 * j for j in range(13)], abs=1e-12)
    height = frames[0].shape[0]
    for j, t in ((0, 0.0), (12, 0.48)):
        k = int(np.argmin(np.abs(result["time"] - t)))
        expected = _pixel(ax, (result["plant.x"][k], result["plant.y"][k]), height)
        assert np.abs(_red_centroid(frames[j]) - expected).max() < 1.0, t
    # at t = 0.48 s cable 2 carries the most (463 N, near the run's highest) and cable 3 the least (62 N):
    # each drawn, halfway from its anchor to the mass, in the colour map's colour of its tension
    k = int(np.argmin(np.abs(result["time"] - 0.48)))
    tensions = np.concatenate([result[f"plant.T[{i}]"] for i in range(1, 5)])
    parameters = json.loads((out / "parameters.json").read_text())["components"]["plant"]
    for cable in (2, 3):
        anchor = np.array([parameters[f"A_x[{cable}]"], parameters[f"A_y[{cable}]"]])
        middle = (anchor + np.array([result["plant.x"][k], result["plant.y"][k]])) / 2
        column, row = np.rint(_pixel(ax, middle, height)).astype(int)
        around = frames[12][row - 2:row + 3, column - 2:column + 3].reshape(-1, 3)
        ink = around[np.argmax(np.linalg.norm(255 - around, axis=1))]      # the line's centre: farthest from white
        share = (result[f"plant.T[{cable}]"][k] - tensions.min()) / (tensions.max() - tensions.min())
        assert np.abs(ink - 255 * np.array(colormaps[TENSION_COLOURS](share)[:3])).max() < 30, cable


def test_parameters_json_holds_every_parameter_as_the_run_set_it(paper_a_run, ncgpc_ssp):
    out, _ = paper_a_run
    components = json.loads((out / "parameters.json").read_text())["components"]
    with unpacked(ncgpc_ssp) as folder:
        system = read_ssd(folder)
        declared = {name: {v.name for v in read_model_description(str(c.source)).modelVariables
                           if v.causality == "parameter"} for name, c in system.components.items()}
    assert set(components) == set(declared) == {"plant", "controller", "trajectory"}
    for component, names in declared.items():
        assert set(components[component]) == names, component
    assert components["controller"]["horizon"] == 0.02          # --set
    assert components["controller"]["rho"] == 2.0               # the FMU's start value
    assert components["plant"]["A_x[3]"] == 0.325


def test_animate_draws_the_rigid_body_its_carriages_and_their_cables(paper_b_run, tmp_path):
    gif = tmp_path / "slow.gif"
    done = cli("animate", paper_b_run, "--speed-up", "0.5", "--fps", "20", "--out", gif)
    assert done.returncode == 0, done.stderr
    frames, delays = _frames(gif)
    # 1 s at half speed, 20 frames per second: a frame every 25 ms of simulated time, 50 ms apart
    assert len(frames) == 41 and delays == [50] * 41
    result, drawn, rows, _, ax, _ = _drawn_figure(paper_b_run, 0.5, 20)
    parameters = json.loads((paper_b_run / "parameters.json").read_text())["components"]["plant"]
    b = np.array([[parameters[f"b_x[{i}]"], parameters[f"b_y[{i}]"]] for i in range(1, 5)])
    height = frames[0].shape[0]
    for j in (0, 40):
        k = rows[j]
        assert result["time"][k] == pytest.approx(0.025 * j, abs=1e-12)
        x, y, delta = (result[f"plant.{q}"][k] for q in ("x", "y", "delta"))
        turn = np.array([[np.cos(delta), -np.sin(delta)], [np.sin(delta), np.cos(delta)]])
        centre = np.array([x, y]) + turn @ b.mean(axis=0)       # the square of the distal anchors
        assert np.abs(_red_centroid(frames[j]) - _pixel(ax, centre, height)).max() < 1.0, j
    # cable i: from its winch A_i, over its pulley (carriage x + v_x, guide y + v_y), to its distal anchor
    names = result.dtype.names
    carriages = [next((n for n in names if n.endswith(f".x_c[{k}]")), None) for k in (1, 2)]
    moved = geometry(drawn, result[rows])
    k = rows[40]
    x, y, delta = (result[f"plant.{q}"][k] for q in ("x", "y", "delta"))
    turn = np.array([[np.cos(delta), -np.sin(delta)], [np.sin(delta), np.cos(delta)]])
    for i in range(1, 5):
        winch = np.array([parameters[f"A_x[{i}]"], parameters[f"A_y[{i}]"]])
        if carriages[0] is None:       # fixed anchors: straight to the end-effector
            pulley = winch
        else:                          # cables 1-2 on the lower carriage, 3-4 on the upper one
            guide = 1 if i <= 2 else 2
            pulley = np.array([result[carriages[guide - 1]][k] + parameters[f"v_x[{i}]"],
                               parameters[f"guide_y[{guide}]"] + parameters[f"v_y[{i}]"]])
        distal = np.array([x, y]) + turn @ b[i - 1]
        assert moved["cables"][40, i - 1] == pytest.approx(np.array([winch, pulley, distal]), abs=1e-12), i
    assert (carriages[0] is None) == paper_b_run.name.startswith("paperB_conventional")


@pytest.mark.parametrize("missing", [("results.csv",), ("parameters.json",), ("results.csv", "parameters.json")])
def test_a_folder_without_the_run_is_refused_naming_what_is_missing(paper_a_run, tmp_path, missing):
    out, _ = paper_a_run
    folder = tmp_path / "incomplete"
    folder.mkdir()
    for name in {"results.csv", "parameters.json"} - set(missing):
        (folder / name).write_bytes((out / name).read_bytes())
    done = cli("animate", folder)
    assert done.returncode == 1 and done.stderr.strip() == (
        f"error: {folder}: no {' and no '.join(missing)}: a run is drawn from the results.csv and parameters.json "
        "that cdpr-cosim run writes (runs before parameters.json existed: run again)")
    assert not (folder / "animation.gif").exists()


@pytest.mark.parametrize("options, message", [
    (("--fps", "30"), "--fps 30: must be one of 1, 2, 4, 5, 10, 20, 25, 50 (a GIF's frame delay is a whole "
                      "number of 1/100 s, and browsers stretch delays under 2/100 s)"),
    (("--speed-up", "0.01"), "--speed-up 0.01 at --fps 25 draws a frame every 0.0004 s of simulated time, less "
                             "than the results' step of 0.001 s: raise the speed-up or lower the rate"),
    (("--speed-up", "0"), "--speed-up 0: must be a positive number (1: real time)"),
])
def test_a_rate_that_cannot_be_drawn_is_refused(paper_a_run, tmp_path, options, message):
    out, _ = paper_a_run
    done = cli("animate", out, *options, "--out", tmp_path / "refused.gif")
    assert done.returncode == 1 and done.stderr.strip() == f"error: {message}"
    assert not (tmp_path / "refused.gif").exists()
