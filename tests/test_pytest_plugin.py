"""The pytest plugin (orchestrator.pytest_plugin, docs/testing.md) in this session, where it is loaded by its
entry point as in a user's: runs made once for the same settings and equal to the master's own; overrides
of every FMI type; one's own FMU in place of a component; each assertion passing at the bound the data
give and failing just inside it with the column, the time, the value and the bound found independently,
and its plot; and, in pytest sessions of their own, golden files that name the changed component, a sweep
file's cases in process, on two dask workers and on two xdist workers, and the docs page's example."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pythonfmu.builder import FmuBuilder
from test_robot_systems import USER_CONTROLLER

from orchestrator import SSPError, simulate
from orchestrator.results import metrics
from orchestrator.testing import (
    assert_no_saturation,
    assert_settles,
    assert_tensions_within,
    assert_tracks,
    runs,
)

ROOT = Path(__file__).parent.parent
PNG = b"\x89PNG\r\n\x1a\n"


def _plot_in(message):
    """The plot a failure message names, checked to be a PNG."""
    path = Path(re.search(r"Plot: (\S+\.png)", message).group(1))
    assert path.read_bytes()[:8] == PNG
    return path


@pytest.fixture
def circle(cosim, ncgpc_ssp):
    """Paper A's NCGPC on its circle, 1 s: run by the first test that asks, read by the others."""
    return cosim(ncgpc_ssp)


@pytest.fixture(scope="module")
def user_fmu(tmp_path_factory):
    """The user's controller of test_robot_systems, built with plain pythonfmu."""
    folder = tmp_path_factory.mktemp("user")
    script = folder / "user_pd.py"
    script.write_text(USER_CONTROLLER)
    return Path(FmuBuilder.build_FMU(script, dest=folder / "UserPD.fmu"))


def test_a_run_is_made_once_per_session_for_the_same_settings_and_is_the_masters(cosim, ncgpc_ssp, monkeypatch):
    calls = []
    monkeypatch.setattr(runs, "simulate", lambda *a, **k: calls.append(k) or simulate(*a, **k))
    first = cosim(ncgpc_ssp, stop_time=0.123, set={"controller.horizon": 0.02})
    again = cosim(ncgpc_ssp, stop_time=0.123, set={"controller.horizon": 0.02})
    assert len(calls) == 1 and again.folder == first.folder
    runs._MEMORY.clear()                                   # another process sharing the cache reads it from disk
    from_disk = cosim(ncgpc_ssp, stop_time=0.123, set={"controller.horizon": 0.02})
    assert len(calls) == 1 and np.array_equal(from_disk.data, first.data)
    other = cosim(ncgpc_ssp, stop_time=0.123, set={"controller.horizon": 0.03})
    assert len(calls) == 2 and other.folder != first.folder
    result, info = simulate(ncgpc_ssp, stop_time=0.123, overrides={"controller.horizon": 0.02})
    assert first.columns == result.dtype.names[1:] and np.array_equal(first.time, result["time"])
    for name in result.dtype.names:
        assert np.array_equal(first[name], result[name]), name
    timing = ("wall_time", "real_time_factor")
    assert ({k: v for k, v in json.loads(json.dumps(metrics(result, info))).items() if k not in timing}
            == {k: v for k, v in first.metrics.items() if k not in timing})
    assert first.parameters == info["parameters"] and first.parameters["controller"]["horizon"] == 0.02
    assert first.units["plant.x"] == "m" and (first.folder / "metrics.json").is_file()
    with pytest.raises(ValueError, match="read-only"):        # the tests reading one run share its columns
        first["plant.x"][0] = 1.0
    with pytest.raises(KeyError, match=re.escape("'plant.z' is not a column of the run of paperA_ncgpc_circle; "
                                                 "its columns: time, trajectory.x_ref")):
        first["plant.z"]


def test_overrides_of_every_fmi_type_are_the_parameters_as_run(cosim, built):
    pid, solver = built["ssps"]["paperA_pid_circle"], built["ssps"]["paperB_ncgpc_case1"]
    nominal = cosim(pid, stop_time=0.05)
    assert nominal.parameters["controller"]["feedforward"] == 2 and nominal.parameters["controller"]["preload"] is True
    typed = cosim(pid, stop_time=0.05, set={"controller.feedforward": 1, "controller.preload": False})
    assert typed.parameters["controller"]["feedforward"] == 1 and typed.parameters["controller"]["preload"] is False
    as_text = cosim(pid, stop_time=0.05, set={"controller.feedforward": "1", "controller.preload": "false"})
    assert as_text.parameters == typed.parameters and np.array_equal(as_text.data, typed.data)    # as --set
    assert any(not np.array_equal(typed[f"controller.tau[{i}]"], nominal[f"controller.tau[{i}]"]) for i in range(1, 5))
    qp = cosim(solver, stop_time=0.05, set={"controller.tension_solver": "qp"})
    assert qp.parameters["controller"]["tension_solver"] == "qp"
    improved = cosim(solver, stop_time=0.05)
    assert improved.parameters["controller"]["tension_solver"] == "improved_closed_form"
    assert not np.array_equal(qp["controller.T_set[1]"], improved["controller.T_set[1]"])
    with pytest.raises(SSPError, match=r"^--set: controller\.preload is a Boolean parameter of paperA_PIDOffset\.fmu; "
                                       r"'yes' is not true, false, 1 or 0$"):
        cosim(pid, stop_time=0.05, set={"controller.preload": "yes"})
    with pytest.raises(SSPError, match=r"^--set: controller\.tension_solver is a String parameter of "
                                       r"paperB_NCGPC\.fmu; 1 is not text$"):
        cosim(solver, stop_time=0.05, set={"controller.tension_solver": 1})
    with pytest.raises(SSPError, match=r"^--set: controller\.feedforward is an Integer parameter of "
                                       r"paperA_PIDOffset\.fmu; 1\.5 is not a whole number$"):
        cosim(pid, stop_time=0.05, set={"controller.feedforward": 1.5})


def test_ones_own_fmu_runs_in_place_of_a_component_and_is_recorded(cosim, ncgpc_ssp, user_fmu):
    run = cosim(ncgpc_ssp, stop_time=0.2, components={"controller": user_fmu})
    namespace = {}
    exec(USER_CONTROLLER, namespace)
    names = ("plant.x", "plant.y", "plant.vx", "plant.vy", "trajectory.x_ref", "trajectory.y_ref",
             "trajectory.vx_ref", "trajectory.vy_ref", "trajectory.ax_ref", "trajectory.ay_ref")
    expected = namespace["user_torques"](0.01, *(run[n][99] for n in names))
    assert np.allclose([run[f"controller.tau[{i}]"][100] for i in range(1, 5)], expected, rtol=0, atol=1e-12)
    assert run.fmus["controller"]["fmu"] == "UserPD.fmu" and run.fmus["plant"]["fmu"] == "paperA_PointMassCDPR.fmu"
    with pytest.raises(SSPError, match="has no component 'ctrl' \\(trajectory, controller, plant\\)"):
        cosim(ncgpc_ssp, stop_time=0.2, components={"ctrl": user_fmu})


def test_assert_tracks_holds_at_the_largest_error_and_fails_inside_it_naming_where(circle):
    window = circle.time <= 0.6 + 1e-12
    ex = circle["trajectory.x_ref"] - circle["plant.x"]
    ey = circle["trajectory.y_ref"] - circle["plant.y"]
    bx, by = np.abs(ex[window]).max(), np.abs(ey[window]).max()
    assert 1e-6 < bx < 1e-4 and np.abs(ex).max() > 1e-2           # saturation after 0.669 s leaves the window
    assert_tracks(circle, within={"x": bx, "y": by}, window=(0.0, 0.6))
    with pytest.raises(AssertionError) as failed:
        assert_tracks(circle, within=0.5 * bx, window=(0.0, 0.6))
    k = int(np.argmax(window & (np.abs(ex) > 0.5 * bx)))
    worst = int(np.argmax(np.abs(ex) * window))
    assert str(failed.value).startswith(
        f"plant.x does not track trajectory.x_ref within {0.5 * bx:g} m over 0-0.6 s: at t = {circle.time[k]:.6g} s "
        f"the error trajectory.x_ref - plant.x = {ex[k]:.6g} m (plant.x = {circle['plant.x'][k]:.10g}, "
        f"trajectory.x_ref = {circle['trajectory.x_ref'][k]:.10g}), beyond the bound {0.5 * bx:g} m; the largest "
        f"|error| is {abs(ex[worst]):.4g} m at t = {circle.time[worst]:.6g} s. Plot: ")
    assert _plot_in(str(failed.value)).name == "tracks-x.png"
    with pytest.raises(ValueError, match="does not track delta: it tracks x, y"):
        assert_tracks(circle, within=1.0, axes=["delta"])


def test_assert_no_saturation_holds_before_the_flag_and_fails_after_it(circle, cosim, ncgpc_ssp, user_fmu):
    flagged = circle["controller.saturated"] > 0.5
    first = circle.time[np.argmax(flagged)]
    assert first == circle.metrics["first_saturation_time"] == pytest.approx(0.669, abs=0.002)
    assert_no_saturation(circle, before=first)
    with pytest.raises(AssertionError) as failed:
        assert_no_saturation(circle, before=0.9)
    k = int(np.argmax(flagged))
    at_bound = [i for i in range(1, 5) if circle[f"controller.tau[{i}]"][k] == 10.0]
    assert str(failed.value).startswith(
        f"controller.saturated is set at t = {first:.6g} s: the torques saturate before 0.9 s; then "
        f"controller.tau[{at_bound[0]}] = 10 N.m, at its bound controller.tau_max = 10 N.m. Plot: ")
    _plot_in(str(failed.value))
    # by the bounds alone: paper A's distribution holds tau[1] on tau_min = 0.01 N m from the start
    assert circle["controller.tau[1]"][0] == 0.01 and not flagged[0]
    with pytest.raises(AssertionError, match=r"^controller.tau\[1\] = 0.01 N.m at t = 0 s is at or beyond its bound "
                                             r"tau_min = 0.01 N.m: the torques saturate before 0.5 s"):
        assert_no_saturation(circle, before=0.5, bounds=(0.01, 10.0))
    users = cosim(ncgpc_ssp, stop_time=0.2, components={"controller": user_fmu})
    with pytest.raises(ValueError, match=r"records no saturated flag and its torques \(controller.tau\[1\], "
                                         r".*\) no tau_min, tau_max: give bounds=\(tau_min, tau_max\)"):
        assert_no_saturation(users)
    largest = max(np.abs(users[f"controller.tau[{i}]"]).max() for i in range(1, 5))
    assert_no_saturation(users, bounds=(-1.001 * largest, 1.001 * largest))
    with pytest.raises(AssertionError, match=rf"N.m at t = [\d.]+ s is at or beyond its bound tau_(min|max) = "
                                             rf"-?{0.999 * largest:g} N.m: the torques saturate. Plot: "):
        assert_no_saturation(users, bounds=(-0.999 * largest, 0.999 * largest))


def test_assert_tensions_within_takes_the_bounds_the_components_give_and_names_the_first_cable_out(cosim, built,
                                                                                                     circle):
    run = cosim(built["ssps"]["paperB_case1"], stop_time=1.0)
    tensions = np.column_stack([run[f"plant.T[{i}]"] for i in range(1, 5)])
    assert 10.0 < tensions.min() < 50.0 < tensions.max() < 100.0
    assert_tensions_within(run)                               # trajectory.T_min, T_max: 10 and 100 N
    assert_tensions_within(run, bounds=(10.0, 100.0))
    floor = 0.5 * (tensions.min() + tensions[0].min())          # below the start's lowest, above the run's
    with pytest.raises(AssertionError) as failed:
        assert_tensions_within(run, bounds=(floor, 100.0))
    k = int(np.flatnonzero((tensions < floor).any(axis=1))[0])
    cable = int(np.argmax(tensions[k] < floor)) + 1
    assert k > 0 and str(failed.value).startswith(
        f"plant.T[{cable}] = {tensions[k, cable - 1]:.6g} N at t = {run.time[k]:.6g} s is below its bound T_min = "
        f"{floor:g} N; {int((tensions < floor).sum())} samples of the tensions are outside [{floor:g}, 100] N up to "
        f"t = 1 s. Plot: ")
    _plot_in(str(failed.value))
    assert_tensions_within(run, bounds=(floor, 100.0), until=run.time[k - 1])
    with pytest.raises(AssertionError, match=r"^plant.T\[2\] = 49.99999999999\d* N at t = 0 s is below its bound "
                                             r"T_min = 50 N"):
        assert_tensions_within(run, bounds=(50.0, 100.0))       # the value shown as far as it differs from the bound
    # paper A's NCGPC bounds its torques, not the tensions: the plant's fall below the trajectory's T_min = 1 N
    # (the torque bounds over the drum, 0.01 / 0.01 m) well before the torques saturate
    paper_a = np.column_stack([circle[f"plant.T[{i}]"] for i in range(1, 5)])
    low, outside = paper_a < 1.0, (paper_a < 1.0) | (paper_a > 1000.0)
    k = int(np.flatnonzero(outside.any(axis=1))[0])
    cable = int(np.argmax(low[k])) + 1
    assert circle.time[k] < 0.669
    with pytest.raises(AssertionError) as failed:
        assert_tensions_within(circle)
    assert str(failed.value).startswith(
        f"plant.T[{cable}] = {circle[f'plant.T[{cable}]'][k]:.6g} N at t = {circle.time[k]:.6g} s is below its bound "
        f"T_min = 1 N (the bounds are trajectory.T_min and trajectory.T_max); {int(outside.sum())} samples")


def test_assert_settles_finds_where_the_signal_stays_within(circle):
    late = circle.time >= 0.3
    ey = circle["plant.y"] - circle["trajectory.y_ref"]
    bound = np.abs(ey[late]).max()
    assert_settles(circle, within=bound, by=0.3, axes=["y"])
    assert_settles(circle, within=bound, by=0.3, column="plant.y")
    with pytest.raises(AssertionError) as failed:
        assert_settles(circle, within=1e-5, by=0.3, column="plant.y")
    beyond = late & (np.abs(ey) > 1e-5)
    k, last = int(np.argmax(beyond)), int(np.flatnonzero(beyond)[-1])
    assert last == len(ey) - 1 and k > 0                       # saturated to the end
    assert str(failed.value).startswith(
        f"plant.y has not settled within 1e-05 m of trajectory.y_ref by t = 0.3 s: at t = {circle.time[k]:.6g} s "
        f"plant.y - trajectory.y_ref = {ey[k]:.6g} m (plant.y = {circle['plant.y'][k]:.10g}), beyond the bound "
        f"1e-05 m; it is still outside at the end, t = 1 s. Plot: ")
    _plot_in(str(failed.value))
    # a numeric target: x = 0, which the circle leaves at once and crosses again at its end (two turns in 1 s)
    x = circle["plant.x"]
    within = max(abs(x[-2]), abs(x[-1]))
    last = int(np.flatnonzero(np.abs(x) > within)[-1])
    with pytest.raises(AssertionError, match=rf"; it stays within from t = {circle.time[last + 1]:.6g} s. Plot: "):
        assert_settles(circle, within=within, by=0.0, column="plant.x", target=0.0)


# --- in pytest sessions of their own, as a user runs them --------------------------------------------

def _pytest(folder, *args, env=None):
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "--strict-markers",
                           *map(str, args)], cwd=folder, capture_output=True, text=True, timeout=600, env=env)


def _shipped(built):
    return Path(built["ssps"]["paperA_ncgpc_circle"]).parent.parent


GOLDEN_TEST = '''
def test_loop(cosim, cosim_golden):
    run = cosim({ssp!r}, stop_time=0.2, components={{"controller": {fmu!r}}})
    cosim_golden(run, columns=["plant.x", "plant.y", "controller.tau[[]*"], rows=201)
'''


@pytest.mark.slow
def test_a_golden_file_is_written_then_holds_and_names_the_component_that_changed(ncgpc_ssp, tmp_path):
    script, fmu = tmp_path / "user_pd.py", tmp_path / "UserPD.fmu"

    def build(text):
        script.write_text(text)
        FmuBuilder.build_FMU(script, dest=fmu)
        from fmpy import read_model_description
        return read_model_description(str(fmu)).guid

    project = tmp_path / "project"
    project.mkdir()
    (project / "test_golden.py").write_text(GOLDEN_TEST.format(ssp=str(ncgpc_ssp), fmu=str(fmu)))
    made = build(USER_CONTROLLER)
    first = _pytest(project)
    assert first.returncode == 1 and "File not found in data directory, created:" in first.stdout, first.stdout
    golden, record = project / "test_golden" / "test_loop.csv", project / "test_golden" / "test_loop.fmus.json"
    assert golden.is_file() and len(golden.read_text().splitlines()) == 202
    recorded = json.loads(record.read_text())
    assert recorded["components"]["controller"]["guid"] == made and recorded["settings"]["stop_time"] == 0.2
    assert _pytest(project).returncode == 0
    rebuilt = build(USER_CONTROLLER)                          # the same files again: a new GUID, no change
    assert rebuilt != made and _pytest(project).returncode == 0
    changed = build(USER_CONTROLLER.replace("0.01 * (1.0 + np.linalg.pinv", "0.01 * (1.5 + np.linalg.pinv"))
    failing = _pytest(project)
    assert failing.returncode == 1
    from fmpy import read_model_description
    version = read_model_description(str(fmu)).version
    assert (f"component controller changed: GUID {made} -> {changed}, version {version} -> {version} (UserPD.fmu -> "
            f"UserPD.fmu; files changed: resources/user_pd.py)") in failing.stdout, failing.stdout
    assert re.search(r"E +controller.tau\[1\] first differs at t = 0.001 s: [\d.e-]+ against golden [\d.e-]+, "
                     r"\|difference\| [\d.e-]+ > [\d.e-]+ \(atol 1e-12 \+ rtol 1e-09 x \|golden\|\)", failing.stdout)
    _plot_in(failing.stdout)
    regenerated = _pytest(project, "--force-regen")
    assert regenerated.returncode == 1 and "Files differ and --force-regen set, regenerating file" in regenerated.stdout
    assert json.loads(record.read_text())["components"]["controller"]["guid"] == changed
    assert _pytest(project).returncode == 0


SWEEP = """
[sweep]
name = "three_horizons"
systems = [{ssp!r}]
stop_time = 0.2
windows = [[0.0, 0.1]]

[[parameters]]
name = "horizon"
set = ["controller.horizon"]
values = [0.005, 0.01, 0.02]
"""

SWEEP_TEST = '''
import json, os, pytest

@pytest.mark.cosim_sweep("three_horizons.toml")
def test_case(cosim_sweep_run, request):
    run = cosim_sweep_run
    assert run.parameters["controller"]["horizon"] == run.sample["horizon"] == run.settings["set"]["controller.horizon"]
    out = os.path.join(os.environ["CASES"], request.node.callspec.id + ".json")
    with open(out, "w") as handle:
        json.dump({{"x": run["plant.x"].tolist(), "window": run.metrics["tracking_error"]["x"]["intervals"],
                   "engine": run.settings.get("engine")}}, handle)
'''


@pytest.mark.slow
def test_a_sweep_makes_one_test_per_case_in_process_on_two_dask_workers_and_on_two_xdist_workers(built, ncgpc_ssp,
                                                                                              tmp_path):
    project = tmp_path / "project"
    project.mkdir()
    (project / "three_horizons.toml").write_text(SWEEP.format(ssp=str(ncgpc_ssp)))
    (project / "test_sweep.py").write_text(SWEEP_TEST.format())
    found = {}
    for mode, args in {"in process": (), "dask": ("--cosim-workers", "2"), "xdist": ("-n", "2")}.items():
        cases = tmp_path / mode
        cases.mkdir()
        done = _pytest(project, "-v", *args, env={**os.environ, "CASES": str(cases)})
        assert done.returncode == 0, done.stdout + done.stderr
        assert done.stdout.count(" PASSED") == 3, done.stdout
        found[mode] = {p.stem: json.loads(p.read_text()) for p in cases.glob("*.json")}
        if mode == "dask":
            assert "cdpr-cosim: sweep three_horizons.toml: 3 runs on dask (2 local workers) in " in done.stdout
    ids = [f"paperA_ncgpc_circle-{i:04d}" for i in range(3)]
    assert sorted(found["in process"]) == sorted(found["dask"]) == sorted(found["xdist"]) == ids
    assert {c["engine"]["workers"] for c in found["dask"].values()} == {2}
    for case in ids:                       # the same runs, however they were run
        assert found["dask"][case]["x"] == found["in process"][case]["x"] == found["xdist"][case]["x"], case
        assert found["dask"][case]["window"] == found["in process"][case]["window"], case
    assert len({json.dumps(c["x"]) for c in found["dask"].values()}) == 3        # three horizons, three runs
    direct, _ = simulate(ncgpc_ssp, stop_time=0.2, overrides={"controller.horizon": 0.01})
    assert found["dask"][ids[1]]["x"] == direct["plant.x"].tolist()


def test_the_plugin_loads_without_the_engine_and_registers_its_marker(tmp_path):
    (tmp_path / "test_light.py").write_text(
        "import sys\n\ndef test_light():\n    assert 'orchestrator.pytest_plugin' in sys.modules\n"
        "    assert not {'numpy', 'fmpy', 'orchestrator.stepping'} & set(sys.modules)\n")
    assert _pytest(tmp_path).returncode == 0
    markers = _pytest(tmp_path, "--markers")
    assert "@pytest.mark.cosim_sweep(path): one test per run of the sweep file at path" in markers.stdout


def _example_files(page):
    """The fenced blocks of a docs page whose first line is ``# <file name>``: ``{file name: text}``."""
    files = {}
    for body in re.findall(r"```\w+\n(.*?)```", page.read_text(), re.S):
        first = body.splitlines()[0]
        if re.fullmatch(r"# [\w.]+\.(py|toml)", first):
            files[first[2:]] = body
    return files


@pytest.mark.slow
def test_the_docs_example_runs_as_shown(built, tmp_path):
    files = _example_files(ROOT / "docs" / "testing.md")
    assert sorted(files) == ["horizons.toml", "test_my_loops.py"]
    assert len(files["test_my_loops.py"].splitlines()) <= 26
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    first = _pytest(tmp_path, "--cosim-build", _shipped(built))
    assert first.returncode == 1 and " 1 failed, 5 passed in " in first.stdout.splitlines()[-1], first.stdout
    golden = tmp_path / "test_my_loops" / "test_ctc_is_its_golden_self.csv"
    assert "File not found in data directory, created:" in first.stdout and f"- {golden}" in first.stdout
    assert golden.is_file() and golden.with_suffix(".fmus.json").is_file()
    again = _pytest(tmp_path, "--cosim-build", _shipped(built))
    assert again.returncode == 0 and " 6 passed in " in again.stdout.splitlines()[-1], again.stdout
