"""The pytest plugin outside this repository: a user's project in a temporary folder, with nothing but
``pip install 'cdpr-cosim[testing]'`` of this package in a fresh virtual environment (one per session), its
own controller FMU (plain pythonfmu, written here), its own robot file and a test file using the plugin,
run by pytest in a process of its own: a passing test; a failing one whose message names the column, the
time, the value and the bound, checked against the run's recorded results, and whose plot exists; a golden
file written, then holding; a sweep of the user's system on two dask workers."""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_robot_systems import USER_CONTROLLER

pytestmark = [pytest.mark.interop, pytest.mark.slow]

ROOT = Path(__file__).parent.parent

# the user's robot: paper A's frame and winches, their own mass and start
ROBOT = (ROOT / "cdpr" / "robots" / "paperA.toml").read_text().replace('name = "paperA"', 'name = "my_robot"').replace(
    "initial_position = [0.0, 0.2165]", "initial_position = [0.05, 0.1]")

CONFTEST = '''
import pytest


@pytest.fixture(scope="session")
def cosim_systems(cosim_build):
    return cosim_build("my_robot.toml")["ssps"]
'''

TESTS = '''
import pytest

from orchestrator.testing import assert_tensions_within, assert_tracks


@pytest.fixture
def mine(cosim):
    return cosim("my_robot_ncgpc_circle", components={"controller": "UserPD.fmu"}, stop_time=0.5)


def test_my_controller_tracks_within_a_centimetre(mine):
    assert_tracks(mine, within=0.01)
    assert_tensions_within(mine, bounds=(0.0, 10.0))


def test_my_controller_tracks_within_a_millimetre(mine):
    assert_tracks(mine, within=1e-3)


def test_my_controller_is_its_golden_self(mine, cosim_golden):
    cosim_golden(mine, columns=["plant.x", "plant.y", "controller.tau[[]*"], every=0.01)


@pytest.mark.cosim_sweep("horizons.toml")
def test_ncgpc_tracks_my_robot_at_every_horizon(cosim_sweep_run):
    assert_tracks(cosim_sweep_run, within=1e-4)
'''

SWEEP = '''
[sweep]
name = "horizons"
systems = ["my_robot_ncgpc_circle"]
stop_time = 0.3

[[parameters]]
name = "horizon"
set = ["controller.horizon"]
values = [0.005, 0.01, 0.02]
'''


@pytest.fixture(scope="session")
def user_python(tmp_path_factory):
    """A fresh virtual environment with this package installed as a user installs it, once per session."""
    venv = tmp_path_factory.mktemp("user-venv")
    subprocess.run([sys._base_executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    # from a copy of the sources: setuptools builds in the tree, where a build/ left by an earlier install
    # would bring files the sources no longer have
    package = tmp_path_factory.mktemp("package") / "cdpr-cosim"
    shutil.copytree(ROOT, package, ignore=shutil.ignore_patterns(".git", ".venv", "build", "results", "*.egg-info",
                                                                 "__pycache__", "*.so"))
    done = subprocess.run([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                           f"{package}[testing]"], capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stderr
    return python


@pytest.fixture(scope="session")
def project(user_python, tmp_path_factory):
    folder = tmp_path_factory.mktemp("my_project")
    (folder / "user_pd.py").write_text(USER_CONTROLLER)
    built = subprocess.run([str(user_python), "-m", "pythonfmu", "build", "-f", "user_pd.py", "-d", "."], cwd=folder,
                           capture_output=True, text=True, timeout=300)
    assert built.returncode == 0 and (folder / "UserPD.fmu").is_file(), built.stderr
    for name, text in {"my_robot.toml": ROBOT, "conftest.py": CONFTEST, "test_my_loop.py": TESTS,
                       "horizons.toml": SWEEP}.items():
        (folder / name).write_text(text)
    return folder


def _pytest(python, folder, *args):
    return subprocess.run([str(python), "-m", "pytest", "-p", "no:cacheprovider", "--strict-markers", *map(str, args)],
                          cwd=folder, capture_output=True, text=True, timeout=900)


def test_a_passing_test_passes(user_python, project):
    done = _pytest(user_python, project, "-k", "centimetre")
    assert done.returncode == 0 and " 1 passed, " in done.stdout.splitlines()[-1], done.stdout + done.stderr


def test_a_failing_test_names_column_time_value_and_bound_and_draws_them(user_python, project, tmp_path):
    done = _pytest(user_python, project, "-k", "millimetre", "--basetemp", tmp_path / "base")
    assert done.returncode == 1 and " 1 failed, " in done.stdout.splitlines()[-1], done.stdout + done.stderr
    found = re.search(r"E +AssertionError: plant\.(\w+) does not track trajectory\.\1_ref within 0\.001 m over "
                      r"0-0\.5 s: at t = ([\d.]+) s the error trajectory\.\1_ref - plant\.\1 = (-?[\d.e-]+) m",
                      done.stdout)
    assert found, done.stdout
    axis, time, error = found.group(1), float(found.group(2)), float(found.group(3))
    # the user's run as its cache recorded it: the first sample beyond the bound, of the first axis beyond it
    [folder] = (tmp_path / "base" / "cdpr-cosim" / "runs").glob("*/")
    result = np.load(folder / "results.npy")
    assert json.loads((folder / "run.json").read_text())["fmus"]["controller"]["fmu"] == "UserPD.fmu"
    errors = {a: result[f"trajectory.{a}_ref"] - result[f"plant.{a}"] for a in ("x", "y")}
    first = {a: np.flatnonzero(np.abs(e) > 1e-3)[0] for a, e in errors.items() if (np.abs(e) > 1e-3).any()}
    assert axis == next(iter(first)) and result["time"][first[axis]] == pytest.approx(time, abs=5e-7)
    assert errors[axis][first[axis]] == pytest.approx(error, rel=1e-5) and abs(error) > 1e-3
    plot = Path(re.search(r"Plot: (\S+\.png)", done.stdout).group(1))
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.parent.parent == tmp_path / "base"


def test_a_golden_file_is_written_then_holds(user_python, project):
    first = _pytest(user_python, project, "-k", "golden")
    assert first.returncode == 1 and "File not found in data directory, created:" in first.stdout, first.stdout
    record = json.loads((project / "test_my_loop" / "test_my_controller_is_its_golden_self.fmus.json").read_text())
    assert record["components"]["controller"]["fmu"] == "UserPD.fmu"
    assert record["components"]["plant"]["fmu"] == "my_robot_PointMassCDPR.fmu"
    rows = (project / "test_my_loop" / "test_my_controller_is_its_golden_self.csv").read_text().splitlines()
    assert rows[0] == ",time,plant.x,plant.y,controller.tau[1],controller.tau[2],controller.tau[3],controller.tau[4]"
    assert len(rows) == 1 + 51                                  # every 10 ms of 0.5 s
    again = _pytest(user_python, project, "-k", "golden")       # a new session: its own build of the robot
    assert again.returncode == 0 and " 1 passed, " in again.stdout.splitlines()[-1], again.stdout + again.stderr


def test_a_sweep_runs_one_test_per_case_on_two_dask_workers(user_python, project):
    done = _pytest(user_python, project, "-v", "-k", "horizon", "--cosim-workers", "2")
    assert done.returncode == 0, done.stdout + done.stderr
    assert [f"my_robot_ncgpc_circle-{i:04d}" for i in range(3)] == re.findall(
        r"test_ncgpc_tracks_my_robot_at_every_horizon\[(\S+)\] PASSED", done.stdout)
    assert "cdpr-cosim: sweep horizons.toml: 3 runs on dask (2 local workers) in " in done.stdout
