"""A host in C (``tests/helpers/c_host/host.c``, compiled here with the system ``cc``) runs the FMUs' Linux
binaries through the whole life cycle: dlopen, instantiate, set up, initialize, 1000 steps, terminate,
free, dlclose, and the same again after a fresh dlopen; then the process exits normally. pythonfmu's
binary needs the Python runtime loaded with RTLD_GLOBAL first. The interpreter it embeds is given
only the standard library: a path entry first on ``sys.path`` whose ``numpy`` and ``scipy`` raise
ImportError, and nothing of the project's environment."""
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description

from helpers.interop import SPECS, STEP, STOP_TIME, clean_environment, run_fmu
from helpers.paper_fmus import paper_fmu
from orchestrator import simulate

HERE = Path(__file__).parent
HOST_SOURCE = HERE / "helpers" / "c_host" / "host.c"
PYTHON_HOST = HERE / "helpers" / "python_host.py"
LIBPYTHON = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
STEPS = round(STOP_TIME / STEP)
CYCLES = 2
BLOCKED = ("numpy", "scipy")
# Start values per FMU (inputs are then held): each moves the outputs, or sets them away from the defaults
HELD = {
    "CircleTrajectory": SPECS["CircleTrajectory"]["start_values"],
    "PointMassCDPR": SPECS["PointMassCDPR"]["start_values"],
    "NCGPC": {"horizon": 0.02, "x": 0.01, "y": 0.21, "vx": 0.02, "ax_ref": 5.0},
    "CTC": {"Kp[1]": 500.0, "x": -0.02, "y": 0.23, "vy": 0.03, "ay_ref": -4.0},
    "BezierTrajectory": {},                                   # Case I, 5 s: the first second of it
    "PIDOffset": {"alpha_ref[1]": 0.1, "alpha[1]": 0.05, "alpha_dot[2]": -0.2, "T_ref[3]": 60.0},
    "RigidBodyCDPR": {"x0": -0.195},                           # 5 mm off its static equilibrium
    "CarriageDynamics": {"F_c[1]": 0.3, "dF_c[1]": 0.1, "F_c[2]": -0.2},
}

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


@pytest.fixture(scope="module")
def standard_library_only(tmp_path_factory):
    """The environment of a host whose Python has nothing but its standard library: ``PYTHONPATH`` is
    one folder whose ``numpy`` and ``scipy`` raise ImportError on import, user site-packages off."""
    folder = tmp_path_factory.mktemp("no_numpy")
    for name in BLOCKED:
        (folder / name).mkdir()
        (folder / name / "__init__.py").write_text(f"raise ImportError('{name} is blocked: this host offers "
                                                   f"the standard library only')\n")
    env = clean_environment()
    env.update(PYTHONPATH=str(folder), PYTHONNOUSERSITE="1")
    return env


def host_arguments(fmu, tmp_path, start_values, outputs, steps=STEPS):
    """The unpacked FMU, then ``FMU_DIR MODEL GUID STEPS STEP VR=VALUE ... -- VR ...``."""
    description = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    model = description.coSimulation.modelIdentifier
    folder = Path(tmp_path) / model
    if not folder.is_dir():
        extract(str(fmu), unzipdir=str(folder))
    return [str(folder), model, description.guid, str(steps), repr(STEP),
            *[f"{vr[n]}={v!r}" for n, v in start_values.items()], "--", *[str(vr[n]) for n in outputs]]


def real_outputs(fmu):
    return [v.name for v in read_model_description(str(fmu)).modelVariables
            if v.causality == "output" and v.type == "Real"]


def rows_of(done):
    """The printed rows, ``cycle, time, outputs...``, as an array (None unless the run succeeded)."""
    if done.returncode != 0:
        return None
    return np.array([[float(x) for x in line.split(",")] for line in done.stdout.splitlines()])


def run_host(host, fmu, tmp_path, start_values=(), outputs=(), libpython=True, cycles=1, env=None):
    """Run the C host on ``fmu``; ``start_values`` are (name, value) pairs, ``outputs`` names.

    ``env`` defaults to ours without the virtual environment (the FMUs need nothing on
    ``PYTHONPATH``). Returns the CompletedProcess and :func:`rows_of` it.
    """
    done = subprocess.run([str(host), *(["--libpython", str(LIBPYTHON)] if libpython else []),
                           "--cycles", str(cycles), *host_arguments(fmu, tmp_path, dict(start_values), outputs)],
                          capture_output=True, text=True, timeout=600, env=env or clean_environment())
    return done, rows_of(done)


def test_without_libpython_the_binary_does_not_load(host, built, tmp_path):
    done, _ = run_host(host, built["fmus"]["paperA_CircleTrajectory"], tmp_path, outputs=["x_ref"], libpython=False)
    assert done.returncode == 1
    assert "cannot load the FMU" in done.stderr and "undefined symbol: _Py" in done.stderr


def test_blocked_packages_cannot_be_imported_by_that_interpreter(standard_library_only):
    interpreter = Path(sysconfig.get_config_var("BINDIR")) / f"python{sysconfig.get_python_version()}"
    for name in BLOCKED:
        done = subprocess.run([str(interpreter), "-c", f"import {name}"], capture_output=True, text=True,
                              env=standard_library_only)
        assert done.returncode == 1 and f"{name} is blocked" in done.stderr, done.stderr


@pytest.fixture(scope="module")
def life_cycles(host, built, standard_library_only, tmp_path_factory):
    """Model -> (C host run without numpy, its rows, the same calls by a Python host in the project's
    environment, the outputs' names), each run once, on first use."""
    tmp = tmp_path_factory.mktemp("life_cycles")
    cache = {}

    def run(model):
        if model not in cache:
            fmu = built["fmus"][paper_fmu(model)]
            outputs = real_outputs(fmu)
            done, rows = run_host(host, fmu, tmp, HELD[model], outputs, cycles=CYCLES, env=standard_library_only)
            python = subprocess.run([sys.executable, str(PYTHON_HOST), str(CYCLES),
                                     *host_arguments(fmu, tmp, HELD[model], outputs)],
                                    capture_output=True, text=True, timeout=600)
            assert python.returncode == 0, python.stderr
            cache[model] = done, rows, rows_of(python), outputs
        return cache[model]

    return run


@pytest.mark.interop
@pytest.mark.parametrize("model", sorted(HELD))
def test_c_host_runs_the_whole_life_cycle_twice_and_exits_cleanly(life_cycles, model):
    done, rows, _, outputs = life_cycles(model)
    assert done.returncode == 0, done.stderr                 # 139 was BezierTrajectory's segfault at exit
    assert rows.shape == (CYCLES * (STEPS + 1), 2 + len(outputs))
    first, second = rows[rows[:, 0] == 1, 1:], rows[rows[:, 0] == 2, 1:]
    assert np.array_equal(first[:, 0], np.arange(STEPS + 1) * STEP)
    assert np.all(np.isfinite(first))
    assert np.array_equal(first, second)                     # a fresh instance after dlclose and dlopen
    changed = first[-1, 1:] != first[0, 1:]
    assert changed.any() or model in ("NCGPC", "CTC"), outputs      # those two are stateless: inputs held
    # pythonfmu's binary cannot be unloaded (README): dlclose leaves it, and its interpreter, loaded
    assert re.findall(r"cycle \d: ([a-z ]+)", done.stderr) == ["still loaded"] * CYCLES, done.stderr
    assert "Fatal" not in done.stderr


@pytest.mark.interop
@pytest.mark.parametrize("model", sorted(HELD))
def test_a_host_without_numpy_gives_bit_identical_outputs(life_cycles, model):
    _, rows, python, _ = life_cycles(model)
    assert rows.shape == python.shape
    assert np.array_equal(rows, python)


def test_c_host_trajectory_matches_the_orchestrator(host, built, tmp_path):
    names = ["x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref"]
    done, rows = run_host(host, built["fmus"]["paperA_CircleTrajectory"], tmp_path,
                          SPECS["CircleTrajectory"]["start_values"], names)     # as the shipped SSD binds it
    assert done.returncode == 0, done.stderr
    ours, _ = simulate(built["ssps"]["paperA_ncgpc_circle"], stop_time=STOP_TIME, scheme="jacobi")
    assert rows.shape == (STEPS + 1, 2 + len(names))
    assert np.array_equal(rows[:, 1], ours["time"])
    for i, name in enumerate(names, start=2):
        assert np.array_equal(rows[:, i], ours[f"trajectory.{name}"]), name


def test_c_host_plant_with_constant_torques_matches_python(host, built, tmp_path):
    fmu = built["fmus"]["paperA_PointMassCDPR"]
    python, _ = run_fmu(sys.executable, fmu, SPECS["PointMassCDPR"], tmp_path)
    names = list(python.dtype.names[1:])
    done, rows = run_host(host, fmu, tmp_path, SPECS["PointMassCDPR"]["start_values"], names)
    assert done.returncode == 0, done.stderr
    assert np.ptp(rows[:, names.index("x") + 2]) > 1e-3            # the torques moved the mass
    # fmpy steps by differences of grid points ((k+1) h - k h, off h by an ulp), the host by h
    for i, name in enumerate(names, start=2):
        assert np.abs(rows[:, i] - python[name]).max() <= 1e-12 * (1 + np.abs(python[name]).max()), name


VALGRIND_STEPS = 100     # the life cycle under valgrind: initialization and teardown are what it checks


def memory_errors(report):
    """``(kind, function)`` of every invalid read, write or free in a valgrind report, ``function`` the
    innermost frame's."""
    return re.findall(r"== (Invalid (?:read|write|free)|Mismatched free)[^\n]*\n==\d+==\s+at 0x[0-9A-F]+: (\S+)",
                      report)


@pytest.mark.interop
@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_under_valgrind_the_only_invalid_access_is_pythonfmus_exit_handler(host, built, standard_library_only,
                                                                           tmp_path):
    """BezierTrajectory imported scipy (statics and splines), whose ``_uarray`` module freed objects
    that the interpreter's finalization then read: its segfault at exit. What remains is pythonfmu's
    own: its exit handler reads the interpreter state's block after a static destructor freed it
    (README). CPython's "uninitialised value" reports (it shows them for ``python -c pass`` too) are
    not counted."""
    model = "BezierTrajectory"
    fmu = built["fmus"][paper_fmu(model)]
    done = subprocess.run(["valgrind", str(host), "--libpython", str(LIBPYTHON),
                           *host_arguments(fmu, tmp_path, HELD[model], real_outputs(fmu)[:1], steps=VALGRIND_STEPS)],
                          capture_output=True, text=True, timeout=600,
                          env=dict(standard_library_only, PYTHONMALLOC="malloc"))
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(done.stdout.splitlines()) == VALGRIND_STEPS + 1
    assert memory_errors(done.stderr) == [("Invalid read", "finalizePythonInterpreter")], done.stderr[-5000:]
