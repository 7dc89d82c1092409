"""The native FMUs, and the closed loop exported as a container of them, in hosts with nothing installed
(issue 18, item 5): the C host (``tests/helpers/c_host/host.c``) started with an empty environment
(``env -i``: no Python, no libpython anywhere it can find), through whole life cycles (dlopen to dlclose,
twice), and the same under valgrind's memcheck with no error and no leak.

A pythonfmu FMU cannot even be loaded there (tests/test_interop_c_host.py: undefined ``_Py`` symbols), so a
run to exit 0 is itself the proof that no component of the loop needs Python.
"""
import shutil
import subprocess
from zipfile import ZipFile

import numpy as np
import pytest
from fmpy import read_model_description
from test_interop_c_host import HOST_SOURCE, host_arguments, rows_of
from test_native_fmus import SANITIZED, _host, _host_run

from helpers.commands import cli
from orchestrator import simulate

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc) on this machine")
needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
# memcheck's verdict as an exit status; a leak counts only if the memory can no longer be reached
VALGRIND_OPTIONS = ("--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect")
VALGRIND_STEPS = 100     # per cycle: the life cycle's calls and a step's every path, at valgrind's 20-50x cost
LOOPS = ("paperA_ncgpc_circle", "paperB_case1")     # paper A's circle and paper B's Case I
LOOP_STEPS, STEP = 1000, 1e-3


def _under_valgrind():
    """``env -i valgrind OPTIONS``: the prefix of a host's command line (valgrind by its full path, as
    an empty environment has no PATH)."""
    return ("env", "-i", shutil.which("valgrind"), *VALGRIND_OPTIONS)


def _assert_clean(done):
    """A valgrind run's verdict: exit status 0 and memcheck's summary of no error."""
    assert done.returncode == 0, done.stderr[-5000:]
    assert "ERROR SUMMARY: 0 errors from 0 contexts" in done.stderr, done.stderr[-5000:]
    assert "definitely lost: 0 bytes" in done.stderr or "All heap blocks were freed" in done.stderr


@needs_cc
@needs_valgrind
@pytest.mark.interop
@pytest.mark.slow
def test_every_native_fmu_runs_clean_under_valgrind(native_built, tmp_path):
    """Every native FMU of the shipped build, two whole life cycles under memcheck in an empty
    environment (with tests/test_native_fmus.py's parameters that reach the static start and a saturated
    law): exit 0, no error, nothing lost, both libraries unloaded, the numbers of the plain run."""
    host = _host(tmp_path / "host")
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        parameters = SANITIZED.get(stem, {})
        done, rows, _ = _host_run(host, fmu, tmp_path / stem, _under_valgrind(), steps=VALGRIND_STEPS,
                                  parameters=parameters)
        _assert_clean(done)
        assert done.stderr.count(": unloaded\n") == 2, (stem, done.stderr[-3000:])
        plain, plain_rows, _ = _host_run(host, fmu, tmp_path / stem, steps=VALGRIND_STEPS, parameters=parameters)
        assert plain.returncode == 0, (stem, plain.stderr)
        assert rows.shape == (2 * (VALGRIND_STEPS + 1), plain_rows.shape[1]), stem
        assert np.array_equal(rows, plain_rows), stem


@needs_cc
@needs_valgrind
@pytest.mark.interop
@pytest.mark.slow
def test_valgrinds_verdict_sees_an_instance_not_freed(native_built, tmp_path):
    """The same options fail a run whose host never calls fmi2FreeInstance: what the FMU allocated is lost."""
    source = HOST_SOURCE.read_text().replace("f.free_instance(c);", "(void)f.free_instance;")
    assert "(void)f.free_instance;" in source
    (tmp_path / "leaking.c").write_text(source)
    host = tmp_path / "leaking"
    subprocess.run(["cc", "-O1", "-I", str(HOST_SOURCE.parent), "-o", str(host), str(tmp_path / "leaking.c"),
                    "-ldl"], check=True)
    done, _, _ = _host_run(host, native_built["native_fmus"]["paperA_NCGPC"], tmp_path / "fmu", _under_valgrind(),
                           steps=10)
    assert done.returncode == 99 and "definitely lost: 0 bytes" not in done.stderr, done.stderr[-3000:]


@pytest.fixture(scope="module")
def native_loops(native_built, tmp_path_factory):
    """``cdpr-cosim export SYSTEM --native --out FILE`` of each of :data:`LOOPS`, by name, in a folder whose
    ``build/`` holds the shipped native build as ``cdpr-cosim build --native`` writes it: ``{system: FMU}``."""
    folder = tmp_path_factory.mktemp("native-export")
    (folder / "build" / "native" / "ssp").mkdir(parents=True)
    loops = {}
    for system in LOOPS:
        (folder / "build" / "native" / "ssp" / f"{system}.ssp").symlink_to(native_built["native_ssps"][system])
        loops[system] = folder / f"{system}.fmu"
        done = cli("export", system, "--native", "--out", loops[system].name, cwd=folder)
        assert done.returncode == 0 and done.stdout.split() == ["fmu", loops[system].name], done.stderr
    return loops


def _loop_run(host, fmu, folder, steps, environment=("env", "-i")):
    """The C host on an exported loop, two cycles, every Real output of the container read; ``(run, its rows,
    the outputs' names)``. Quiet: fmpy's container logs each of its calls to the components otherwise."""
    outputs = [v.name for v in read_model_description(str(fmu)).modelVariables
               if v.causality == "output" and v.type == "Real"]
    done = subprocess.run([*environment, str(host), "--cycles", "2", "--quiet",
                           *host_arguments(fmu, folder, {}, outputs, steps)],
                          capture_output=True, text=True, timeout=600)
    return done, rows_of(done), outputs


def test_export_picks_a_shipped_systems_native_form_by_name(native_built, native_loops, tmp_path):
    """The container holds the native FMUs of the system's native SSP, and its own binary for exactly the
    platforms they all have binaries for; ``--native`` with a file is refused."""
    fmu = native_loops["paperA_ncgpc_circle"]
    with ZipFile(fmu) as archive:
        binaries = {n for n in archive.namelist() if n.endswith((".so", ".dll", ".dylib"))}
    models = ("CircleTrajectory", "NCGPC", "PointMassCDPR")
    assert {n for n in binaries if "/linux64/" in n} == {"binaries/linux64/container_fmu.so",
                                                          *(f"resources/paperA_{model}/binaries/linux64/{model}.so"
                                                            for model in models)}
    platforms = {n.split("/")[1] for n in binaries if n.startswith("binaries/")}
    for model in models:
        assert {n.split("/")[3] for n in binaries if n.startswith(f"resources/paperA_{model}/")} >= platforms
    refused = cli("export", native_built["native_ssps"]["paperA_ncgpc_circle"], "--native", "--out",
                  tmp_path / "loop.fmu")
    assert refused.returncode == 1 and "a native form is chosen by a shipped system's name" in refused.stderr
    assert not (tmp_path / "loop.fmu").exists()


@needs_cc
@pytest.mark.interop
@pytest.mark.parametrize("system", LOOPS)
def test_the_exported_native_loop_runs_in_a_c_host_with_an_empty_environment(native_built, native_loops,
                                                                             system, tmp_path):
    """Two whole life cycles of the container to exit 0, each giving every Real output of our master's
    ordered run of the native SSP (the column ``component.variable``), bit for bit: the container steps
    every component, then transfers the connections one at a time along the feedthrough chains, which is
    what ``--scheme ordered`` does, operation for operation (tests/test_interop_export.py), and reads
    the outputs it transfers in Initialization Mode, where ours already give the values they give after
    it. The host's time grid is ``k h``, the master's too."""
    host = _host(tmp_path / "host")
    done, rows, outputs = _loop_run(host, native_loops[system], tmp_path / "loop", LOOP_STEPS)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stderr.splitlines() == ["cycle 1: unloaded", "cycle 2: unloaded"]
    first, second = rows[rows[:, 0] == 1, 1:], rows[rows[:, 0] == 2, 1:]
    assert np.array_equal(first, second)                      # a fresh container after dlclose and dlopen
    ours, _ = simulate(native_built["native_ssps"][system], stop_time=LOOP_STEPS * STEP, scheme="ordered")
    assert np.array_equal(first[:, 0], ours["time"])
    assert len(outputs) >= 49 and "plant.x" in outputs
    for i, name in enumerate(outputs, start=1):
        assert np.array_equal(first[:, i], ours[name]), name
    assert np.ptp(ours["plant.x"]) > 1e-3                     # the loop moved the platform


@needs_cc
@needs_valgrind
@pytest.mark.interop
@pytest.mark.slow
@pytest.mark.parametrize("system", LOOPS)
def test_the_exported_native_loop_runs_clean_under_valgrind(native_loops, system, tmp_path):
    """The same life cycles under memcheck, fmpy's container binary and our components together: no error,
    nothing lost (what remains reachable at exit is glibc's thread-local block for the container's Rust
    runtime, allocated by ``__tls_get_addr``: not a leak), the numbers of the plain run."""
    host = _host(tmp_path / "host")
    done, rows, _ = _loop_run(host, native_loops[system], tmp_path / "loop", VALGRIND_STEPS, _under_valgrind())
    _assert_clean(done)
    _, plain_rows, _ = _loop_run(host, native_loops[system], tmp_path / "loop", VALGRIND_STEPS)
    assert rows.shape == plain_rows.shape and np.array_equal(rows, plain_rows)
