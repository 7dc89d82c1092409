"""Ecos (PyPI ``ecospy``) runs the native SSPs, FMUs and exported loops from its command line.

``ecos simulate`` is the program a user runs (started through the dynamic loader: ecospy installs it
without the execute bit; orchestrator/ecos.py). It applies the SSPs' parameter bindings with the one
option ``--parameterSet parameters``: every set the library writes has that name. Ecos steps as our
``--scheme jacobi`` does, but counts time as the sum of its steps; the outputs that depend on no input
are read by both at the same point of the step (orchestrator/ecos.py).
"""
import importlib.metadata
import subprocess
import sys

import numpy as np
import pytest

from helpers.interop import STEP, STOP_TIME, rebind
from orchestrator import simulate
from orchestrator.ecos import ecos_command, ecos_environment, input_free_outputs, read_ecos_csv
from orchestrator.export import export_fmu

pytestmark = pytest.mark.interop

try:                                    # the import of ecospy loads its library, which needs libtbb: not here
    importlib.metadata.version("ecospy"), importlib.metadata.version("tbb")
except importlib.metadata.PackageNotFoundError:
    pytest.skip("ecospy and tbb are in the test extra: pip install -e '.[test]'", allow_module_level=True)

SYSTEMS = ("paperA_ncgpc_circle", "paperB_case1")
# the CSV of `ecos simulate` holds six decimals: half a unit of the sixth, and the 1e-10 below
CSV_ROUNDING = 5e-7
POSITIONS = {"plant.x", "plant.y", "plant.delta", "carriages.x_c[1]", "carriages.x_c[2]"}     # m, rad


def ecos_simulate(path, folder, parameter_set="parameters"):
    """Run ``ecos simulate`` on ``path`` for STOP_TIME at STEP in ``folder``: (completed process, its CSV)."""
    done = subprocess.run(ecos_command(path, STOP_TIME, STEP, parameter_set), cwd=folder, env=ecos_environment(),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, (done.returncode, done.stdout[-2000:], done.stderr[-2000:])
    return done, read_ecos_csv(folder / f"{path.stem}.csv")


@pytest.fixture(scope="module")
def runs(native_built, tmp_path_factory):
    """Per system of SYSTEMS, once: the native SSP, Ecos's command line run (process, CSV), its Python API
    run (full precision, ``python -m orchestrator.ecos``) and our Jacobi run."""
    cache = {}

    def run(system):
        if system not in cache:
            ssp, folder = native_built["native_ssps"][system], tmp_path_factory.mktemp(f"ecos-{system}")
            done = subprocess.run([sys.executable, "-m", "orchestrator.ecos", str(ssp), "--stop-time", str(STOP_TIME),
                                   "--out", str(folder / "api.npy")], env=ecos_environment(), capture_output=True,
                                  text=True, timeout=300)
            assert done.returncode == 0, done.stderr[-2000:]
            cache[system] = (ssp, *ecos_simulate(ssp, folder), np.load(folder / "api.npy"),
                             simulate(ssp, stop_time=STOP_TIME, scheme="jacobi")[0])
        return cache[system]

    return run


@pytest.mark.parametrize("system", SYSTEMS)
def test_ecos_simulate_runs_the_native_ssp_to_our_jacobi_numbers(runs, system):
    """The command line, to its CSV's six decimals, on every output that depends on no input."""
    ssp, done, theirs, _, ours = runs(system)
    print(done.stdout)                                      # the program's own words, for the record
    assert "100% complete, simulated 1.000s" in done.stdout and "Wrote CSV data" in done.stdout
    assert len(theirs) == len(ours) == round(STOP_TIME / STEP) + 1
    assert np.abs(theirs["time"] - ours["time"]).max() <= 1e-12
    free = input_free_outputs(ssp)
    assert {"plant.x", "plant.y", "trajectory.x_ref"} <= set(free)
    for column in free:
        assert np.abs(theirs[column] - ours[column]).max() <= CSV_ROUNDING + 1e-10 * (1 + np.abs(ours[column]).max()), \
            column


@pytest.mark.parametrize("system", SYSTEMS)
def test_ecos_steps_as_our_jacobi_scheme_bit_for_bit_until_its_time_drifts(runs, system):
    """Full precision (Ecos's Python API, the same engine): every input-free output is ours bit for bit
    while Ecos's time (a sum of steps) equals ours (k h); from the step after the first ulp of
    difference in time (t = 0.01 s) the time-dependent references carry it. Over 1 s, measured: positions
    within 2.3e-14 (m, rad; the bound 1e-13), every other such output within 2.3e-11 of 1 + its scale
    (Case I's carriage accelerations; the bound 1e-10)."""
    ssp, _, _, theirs, ours = runs(system)
    assert len(theirs) == len(ours)
    drift = int(np.argmax(theirs["time"] != ours["time"]))
    assert drift > 0 and np.abs(theirs["time"] - ours["time"]).max() <= 1e-15
    for column in input_free_outputs(ssp):
        assert np.array_equal(theirs[column][:drift + 1], ours[column][:drift + 1]), column
        scale = 1 + np.abs(ours[column]).max()
        assert np.abs(theirs[column] - ours[column]).max() <= (1e-13 if column in POSITIONS else 1e-10 * scale), column


def test_without_the_option_ecos_applies_no_binding(runs, tmp_path):
    """Ecos's default: the FMUs' start values. Paper A's circle is bound to 8 pi rad/s2 in the SSD; without
    the binding the plant stays where it starts, up to 0.43 m from ours."""
    ssp, *_, ours = runs("paperA_ncgpc_circle")
    _, theirs = ecos_simulate(ssp, tmp_path, parameter_set=None)
    assert np.hypot(theirs["plant.x"] - ours["plant.x"], theirs["plant.y"] - ours["plant.y"]).max() > 0.4


def test_the_one_option_applies_an_ssv_swapped_in_for_another(runs, tmp_path):
    """Paper A's plant bound to Table 4's L_b +10 % set and the horizon to 0.02 s (helpers.interop.rebind):
    every set being named alike, ``--parameterSet parameters`` applies the swapped-in .ssv too."""
    nominal_ssp, *_, nominal = runs("paperA_ncgpc_circle")
    ssp = rebind(nominal_ssp, tmp_path / "rebound.ssp")
    _, theirs = ecos_simulate(ssp, tmp_path)
    ours = simulate(ssp, stop_time=STOP_TIME, scheme="jacobi")[0]
    assert np.abs(ours["plant.x"] - nominal["plant.x"]).max() > 1e-4
    for column in ("plant.x", "plant.y", "plant.L[1]", "plant.alpha[1]"):
        assert np.abs(theirs[column] - ours[column]).max() <= CSV_ROUNDING + 1e-10 * (1 + np.abs(ours[column]).max()), \
            column


def test_ecos_simulate_runs_every_native_fmu(native_built, tmp_path):
    """Each native FMU alone, its parameters and inputs at their start values, through Ecos's command
    line: 1 s at 1 ms, exit status 0, every step in the CSV."""
    assert len(native_built["native_fmus"]) >= 19
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        _, result = ecos_simulate(fmu, tmp_path, parameter_set=None)
        assert len(result) == round(STOP_TIME / STEP) + 1, stem
        assert all(np.isfinite(result[c]).all() for c in result.dtype.names), stem


@pytest.mark.slow
@pytest.mark.parametrize("system", SYSTEMS)
def test_ecos_simulate_runs_the_exported_native_loop_to_our_ordered_numbers(native_built, system, tmp_path):
    """``cdpr-cosim export`` of the native SSP: one container FMU of native FMUs, a step of which is a step
    of ``--scheme ordered``. Ecos's command line runs it to our ordered run on every output, to the
    CSV's six decimals."""
    ssp = native_built["native_ssps"][system]
    loop = export_fmu(ssp, tmp_path / f"{system}_loop.fmu")
    _, theirs = ecos_simulate(loop, tmp_path, parameter_set=None)
    ours = simulate(ssp, stop_time=STOP_TIME, scheme="ordered")[0]
    columns = [c for c in theirs.dtype.names if c.removeprefix("instance.") in ours.dtype.names and c != "time"]
    assert {"instance.plant.x", "instance.plant.y"} <= set(columns) and len(columns) >= 50
    for column in columns:
        reference = ours[column.removeprefix("instance.")]
        assert np.abs(theirs[column] - reference).max() <= CSV_ROUNDING + 1e-10 * (1 + np.abs(reference).max()), column


def test_ecos_cannot_run_the_pythonfmu_form(built, tmp_path):
    """Why the native form: Ecos loads no libpython, and the pythonfmu FMUs' binaries need one. Its
    program dies with a segmentation fault and prints nothing (docs/interop.md)."""
    done = subprocess.run(ecos_command(built["ssps"]["paperA_ncgpc_circle"], STOP_TIME, STEP), cwd=tmp_path,
                          env=ecos_environment(), capture_output=True, text=True, timeout=300)
    assert done.returncode == -11 and "Simulation commencing" not in done.stdout
