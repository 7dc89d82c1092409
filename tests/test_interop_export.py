"""``cdpr-cosim export``: one co-simulation FMU (fmpy's container) per closed loop, which passes
``fmpy validate`` and, run by ``fmpy.simulate_fmu`` outside the project, reproduces the SSP's
``ordered`` run."""
import functools
import json
import subprocess
import sys
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from helpers.commands import cli
from helpers.interop import (
    STOP_TIME,
    assert_agree,
    clean_environment,
    deviations,
    per_system,
    run_fmu,
    runtime_environment,
)
from helpers.paper_fmus import paper_fmu
from orchestrator import simulate
from orchestrator.catalogue import ssp_names
from orchestrator.export import export_fmu

pytestmark = pytest.mark.interop

NO_INPUTS = {"start_values": {}, "inputs": {}}


@pytest.fixture(scope="module")
def exported(built, tmp_path_factory):
    """System name -> (SSP, exported FMU), exported on first use."""
    return per_system(built, tmp_path_factory.mktemp("export"),
                      lambda ssp, tmp, name: (ssp, export_fmu(ssp, tmp / f"{name}.fmu")))


def test_export_command_writes_an_fmu_that_fmpy_validate_accepts(built, tmp_path):
    fmu = tmp_path / "loop.fmu"
    done = cli("export", built["ssps"]["paperA_ctc_circle"], "--out", fmu)
    assert done.returncode == 0, done.stderr
    done = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu)], capture_output=True, text=True)
    assert done.returncode == 0 and "No problems found" in done.stdout, done.stdout + done.stderr
    done = cli("validate", fmu)
    assert done.returncode == 0 and done.stdout.split() == ["valid", str(fmu)], done.stdout + done.stderr
    assert cli("export", tmp_path / "missing.ssp", "--out", fmu).returncode == 1


def test_exported_fmu_holds_the_container_and_its_components_only(exported, built):
    """Nothing else: no truncated ``Container.zip`` (fmpy zips the folder it writes into), no
    container binary for a platform its components have none for (pythonfmu: Linux and Windows)."""
    _, fmu = exported("paperB_case1")
    expected = {"modelDescription.xml", "resources/container.json", "binaries/linux64/container_fmu.so",
                "binaries/win64/container_fmu.dll"}
    for model in ("BezierTrajectory", "PIDOffset", "RigidBodyCDPR", "CarriageDynamics"):
        with zipfile.ZipFile(built["fmus"][paper_fmu(model)]) as component:
            expected |= {f"resources/{paper_fmu(model)}/{name}" for name in component.namelist()
                         if not name.endswith("/")}
    with zipfile.ZipFile(fmu) as archive:
        assert archive.testzip() is None
        assert set(archive.namelist()) == expected


STEPS_PROBE = """
import json, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
fmu, folder = sys.argv[1], sys.argv[2]
description = read_model_description(fmu)
x = next(v.valueReference for v in description.modelVariables if v.name == "plant.x")
unpacked, runs = extract(fmu, folder), []
for steps in json.loads(sys.argv[3]):
    slave = FMU2Slave(guid=description.guid, unzipDirectory=unpacked, instanceName="probe",
                      modelIdentifier=description.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    t, refused = 0.0, None
    for h in steps:
        try:
            slave.doStep(t, h)
        except FMICallException as exc:
            refused = h
            break
        t += h
    runs.append({"time": t, "x": slave.getReal([x])[0], "refused": refused})
print(json.dumps([description.coSimulation.canHandleVariableCommunicationStepSize, runs]), flush=True)
os._exit(0)   # no native teardown (see the README's notes)
"""


def test_exported_fmu_takes_variable_steps_that_are_multiples_of_its_own(exported, tmp_path):
    """It declares ``canHandleVariableCommunicationStepSize``: steps of 2, 3, 1 and 4 ms are those
    ten 1 ms steps of the ordered scheme, to the bit; a 0.5 ms step is refused."""
    _, fmu = exported("paperA_ctc_circle")
    steps = [[1e-3] * 10, [2e-3, 3e-3, 1e-3, 4e-3], [1e-3] * 9 + [5e-4]]
    done = subprocess.run([sys.executable, "-c", STEPS_PROBE, str(fmu), str(tmp_path / "probe"), json.dumps(steps)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    declared, (fixed, variable, shortened) = json.loads(done.stdout.splitlines()[-1])
    assert declared is True
    assert fixed["refused"] is None and variable["refused"] is None
    assert variable["time"] == pytest.approx(0.01) and variable["x"] == fixed["x"] != 0.0
    assert shortened["refused"] == 5e-4


@pytest.mark.parametrize("system", ssp_names())
def test_every_shipped_system_exports_to_a_valid_fmu(exported, system):
    _, fmu = exported(system)
    assert validate_fmu(str(fmu)) == []                    # what `fmpy validate` runs
    names = {v.name for v in read_model_description(str(fmu)).modelVariables}
    assert "plant.x" in names


@pytest.fixture(scope="module")
def runs(exported, tmp_path_factory):
    """(container run outside the project, our ordered run) per system, each run once, on first use."""
    tmp = tmp_path_factory.mktemp("container-runs")

    @functools.cache
    def run(name):
        ssp, fmu = exported(name)
        return (run_fmu(runtime_environment(), fmu, NO_INPUTS, tmp, env=clean_environment())[0],
                simulate(ssp, stop_time=STOP_TIME, scheme="ordered")[0])
    return run


@pytest.mark.parametrize("system", ["paperA_ncgpc_circle", "paperA_ctc_circle", "rebound"])
def test_exported_fmu_reproduces_the_ordered_run_from_the_first_step(runs, system):
    """The container reads its components' outputs in Initialization Mode: see assert_agree."""
    theirs, ours = runs(system)
    assert set(theirs.dtype.names) == set(ours.dtype.names)
    assert_agree(theirs, ours)


def test_exported_fmu_bakes_in_and_exposes_the_parameter_bindings(exported, tmp_path):
    ssp, fmu = exported("rebound")
    start = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
    assert float(start["controller.horizon"]) == 0.02      # inline binding
    assert float(start["plant.m"]) == pytest.approx(0.012)  # Table 4's .ssv: m +20 %
    assert float(start["trajectory.radius"]) == 0.2165      # no binding: the FMU's default
    changed = {"start_values": {"controller.horizon": 0.05, "plant.x0": 0.01}, "inputs": {}}
    theirs, _ = run_fmu(runtime_environment(), fmu, changed, tmp_path, env=clean_environment())
    ours, _ = simulate(ssp, stop_time=STOP_TIME, scheme="ordered", overrides=changed["start_values"])
    assert theirs["plant.x"][0] == 0.01
    assert deviations(theirs, ours)["plant.x"] <= 1e-9

