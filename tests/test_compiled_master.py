"""The compiled stepping loop (``orchestrator/master.c``) against the Python one it replaces where it
compiles: the same bits on both forms of the FMUs and both schemes, the same failures reported alike
(the FMU, its reason, the time) with the same rows kept."""
import shutil
import subprocess

import pytest

from orchestrator import SimulationError, master, simulate


def _in_both_loops(monkeypatch, run):
    """``run()`` by the compiled loop, then by the Python one (the compiled library hidden)."""
    compiled = run()
    with monkeypatch.context() as patch:
        patch.setattr(master, "library", lambda: None)
        python = run()
    return compiled, python


@pytest.mark.parametrize("form", ["pythonfmu", "native"])
@pytest.mark.parametrize("scheme", ["ordered", "jacobi"])
@pytest.mark.parametrize("system", ["paperA_ncgpc_circle", "paperB_case1"])
def test_the_compiled_loop_gives_the_python_loops_bits(built, native_built, monkeypatch, system, scheme, form):
    ssp = (built["ssps"] if form == "pythonfmu" else native_built["native_ssps"])[system]
    (compiled, info), (python, python_info) = _in_both_loops(
        monkeypatch, lambda: simulate(ssp, stop_time=1.0, scheme=scheme))
    assert (info["master"], python_info["master"]) == ("compiled", "python")
    assert compiled.dtype == python.dtype and compiled.tobytes() == python.tobytes()


def _failure(ssp, **options):
    with pytest.raises(SimulationError) as caught:
        simulate(ssp, **options)
    return str(caught.value), caught.value.result, caught.value.info


@pytest.mark.parametrize("form", ["pythonfmu", "native"])
def test_a_failing_step_is_reported_alike_with_the_rows_before_it(built, native_built, monkeypatch, form):
    # Case I takes the lower carriage past a guide ending at 0.1 m: its doStep from 2.56 s fails
    ssp = (built["ssps"] if form == "pythonfmu" else native_built["native_ssps"])["paperB_case1"]
    compiled, python = _in_both_loops(monkeypatch, lambda: _failure(ssp, overrides={"carriages.x_max[1]": 0.1}))
    assert compiled[0] == python[0]
    assert compiled[0].startswith("carriages (paperB_CarriageDynamics.fmu): doStep from t = 2.56 s to 2.561 s failed")
    assert len(compiled[1]) == 2560 and compiled[1].tobytes() == python[1].tobytes()
    assert compiled[2]["error"] == python[2]["error"] == compiled[0]


def test_a_failing_exchange_call_is_reported_alike_with_the_rows_before_it(ncgpc_ssp, monkeypatch):
    # the controller refuses its infinite reference where it is set or read (a setReal or a getReal)
    compiled, python = _in_both_loops(monkeypatch, lambda: _failure(
        ncgpc_ssp, scheme="jacobi", overrides={"trajectory.angular_acceleration": 1e200}))
    assert compiled[0] == python[0] and "controller (paperA_NCGPC.fmu): " in compiled[0]
    assert "input ax_ref = inf is not finite" in compiled[0]
    assert len(compiled[1]) >= 1 and compiled[1].tobytes() == python[1].tobytes()


def test_the_loop_is_compiled_once_into_the_cache_or_else_steps_in_python(monkeypatch, tmp_path):
    load = master._load.__wrapped__              # uncached: the process's library stays as it is
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert load()[1].startswith(f"compiled master {tmp_path / 'cdpr-cosim' / 'cdpr_master-'}")
    [library] = (tmp_path / "cdpr-cosim").iterdir()
    compiled_at = library.stat().st_mtime_ns
    assert load()[1] == f"compiled master {library}" and library.stat().st_mtime_ns == compiled_at
    monkeypatch.setenv("CC", "/bin/false")      # another compiler: compiled anew, and that fails
    assert load() == (None, "Python master: /bin/false -O2 -fPIC -shared -std=c99 -ffp-contract=off failed (exit "
                            "status 1): no output")
    assert list((tmp_path / "cdpr-cosim").iterdir()) == [library]
    monkeypatch.setenv("CDPR_COMPILED_MASTER", "0")
    assert load() == (None, "Python master: CDPR_COMPILED_MASTER=0")


def test_the_loops_c_is_strict_c99(tmp_path):
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler")
    subprocess.run([compiler, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", "-c",
                    str(master.SOURCE), "-o", str(tmp_path / "master.o")], check=True)
