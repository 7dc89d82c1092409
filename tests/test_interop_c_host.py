"""A host in C (``tests/c_host/host.c``, compiled here with the system ``cc``) runs the FMUs' Linux
binaries: instantiate, set up, initialize, 1000 steps, terminate, free. pythonfmu's binary needs the
Python runtime loaded with RTLD_GLOBAL first, and the packages the components import on the path."""
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from interop import SPECS, STEP, STOP_TIME, clean_environment, run_fmu

from orchestrator import simulate

HOST_SOURCE = Path(__file__).parent / "c_host" / "host.c"
LIBPYTHON = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
STEPS = round(STOP_TIME / STEP)

pytestmark = [
    pytest.mark.interop,
    pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc) on this machine"),
    pytest.mark.skipif(not sysconfig.get_config_var("Py_ENABLE_SHARED") or not LIBPYTHON.is_file(),
                       reason="this Python has no shared libpython for a C host to load (README)"),
]


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    binary = tmp_path_factory.mktemp("c_host") / "host"
    subprocess.run(["cc", "-Wall", "-Werror", "-O2", "-o", str(binary), str(HOST_SOURCE), "-ldl"], check=True)
    return binary


def run_host(host, fmu, tmp_path, start_values=(), outputs=(), libpython=True):
    """Run the C host on ``fmu``; ``start_values`` are (name, value) pairs, ``outputs`` names.

    Returns the CompletedProcess and the printed rows (time first) as an array.
    """
    description = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    folder = extract(str(fmu), unzipdir=str(tmp_path / description.coSimulation.modelIdentifier))
    env = clean_environment()
    env["PYTHONPATH"] = sysconfig.get_paths()["purelib"]     # where numpy is, for the components
    done = subprocess.run(
        [str(host), *(["--libpython", str(LIBPYTHON)] if libpython else []), folder,
         description.coSimulation.modelIdentifier, description.guid, str(STEPS), repr(STEP),
         *[f"{vr[n]}={v!r}" for n, v in start_values], "--",
         *[str(vr[n]) for n in outputs]], capture_output=True, text=True, timeout=120, env=env)
    rows = np.array([[float(x) for x in line.split(",")] for line in done.stdout.splitlines()]) \
        if done.returncode == 0 else None
    return done, rows


def test_without_libpython_the_binary_does_not_load(host, built, tmp_path):
    done, _ = run_host(host, built["fmus"]["CircleTrajectory"], tmp_path, outputs=["x_ref"], libpython=False)
    assert done.returncode == 1
    assert "cannot load the FMU" in done.stderr and "undefined symbol: _Py" in done.stderr


def test_c_host_trajectory_matches_the_orchestrator(host, built, tmp_path):
    names = ["x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref"]
    done, rows = run_host(host, built["fmus"]["CircleTrajectory"], tmp_path, outputs=names)
    assert done.returncode == 0, done.stderr
    ours, _ = simulate(built["ssps"]["paperA_ncgpc_circle"], stop_time=STOP_TIME, scheme="jacobi")
    assert rows.shape == (STEPS + 1, 1 + len(names))
    assert np.array_equal(rows[:, 0], ours["time"])
    for i, name in enumerate(names, start=1):
        assert np.array_equal(rows[:, i], ours[f"trajectory.{name}"]), name


def test_c_host_plant_with_constant_torques_matches_python(host, built, tmp_path):
    fmu = built["fmus"]["PointMassCDPR"]
    python, _ = run_fmu(sys.executable, fmu, SPECS["PointMassCDPR"], tmp_path)
    names = list(python.dtype.names[1:])
    done, rows = run_host(host, fmu, tmp_path, SPECS["PointMassCDPR"]["start_values"].items(), names)
    assert done.returncode == 0, done.stderr
    assert np.ptp(rows[:, names.index("x") + 1]) > 1e-3            # the torques moved the mass
    # fmpy steps by differences of grid points ((k+1) h - k h, off h by an ulp), the host by h
    for i, name in enumerate(names, start=1):
        assert np.abs(rows[:, i] - python[name]).max() <= 1e-12 * (1 + np.abs(python[name]).max()), name
