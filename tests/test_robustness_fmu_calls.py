"""Every built FMU under bad calls: NaN or Inf inputs, out-of-range and NaN parameters, doStep before
initialization, a fixed parameter set after it. The host survives, another instance of the same FMU
steps on bit for bit as it would alone, and a refused call comes with the reason it was refused.

What pythonfmu 0.7 can report: a Python exception in any call becomes fmi2Fatal, and ``do_step``
returning False becomes fmi2Discard; fmi2Error is never returned. So a refused doStep is a discard
and any other refused call is fatal, each with the reason our base logged first.

The calls run in a process of their own (tests/helpers/fmu_call_host.py): a crash there fails the test, not
the session. fmus/base.py refuses doStep before initialization, non-finite Real values and fixed
parameters set after initialization, each with its reason logged.
"""
import json
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fmpy import read_model_description

from fmus.build import COMPONENTS, split_fmu_name
from helpers.paper_fmus import paper_fmu, paper_fmus

HOST = Path(__file__).parent / "helpers" / "fmu_call_host.py"
FMUS = paper_fmus()                             # every FMU of the shipped build, <robot>_<model>
SOURCES = {"CircleTrajectory", "BezierTrajectory"}     # the models without inputs (the port contract)
FED = [name for name in FMUS if split_fmu_name(name)[1] not in SOURCES]    # the FMUs with inputs


@pytest.fixture(scope="module")
def calls(built):
    """For every FMU: the host's report after the bad calls, and its ``good`` outputs with none."""
    def host(name, mode):
        run = subprocess.run([sys.executable, str(HOST), str(built["fmus"][name]), mode], capture_output=True,
                             text=True, timeout=120)
        assert run.returncode == 0, f"{name} {mode}: the host did not survive (exit {run.returncode}): {run.stderr}"
        return json.loads(run.stdout)
    jobs = [(name, mode) for name in FMUS for mode in ("clean", "hostile")]
    with ThreadPoolExecutor(2) as pool:
        reports = dict(zip(jobs, pool.map(lambda job: host(*job), jobs)))
    return {name: (reports[name, "hostile"], reports[name, "clean"]["good"]) for name in FMUS}


def test_every_built_fmu_is_called(built):
    """Each model, in the FMU a shipped system runs it as, and every other FMU the shipped build makes."""
    assert set(FMUS) == set(built["fmus"]) >= {paper_fmu(model) for model in COMPONENTS}


def test_the_fmus_fed_non_finite_inputs_are_every_fmu_with_inputs(built, calls):
    """:data:`FED`, the FMUs the input scenarios run on, is every FMU that has an input: no FMU with
    inputs is left out, and the host fed non-finite values to each (and only to those)."""
    with_inputs = {name for name, path in built["fmus"].items()
                   if any(v.causality == "input" for v in read_model_description(str(path)).modelVariables)}
    assert set(FED) == with_inputs and len(FED) > len(SOURCES)
    assert all(bool(calls[name][0]["calls"]["NaN input"]) == (name in with_inputs) for name in FMUS)


@pytest.mark.parametrize("name", FMUS)
def test_host_survives_and_other_instances_step_on_unaffected(calls, name):
    report, alone = calls[name]
    assert report["survived"] and len(report["calls"]) == 6
    assert report["good"] == alone                     # bit for bit, every output
    assert all(v not in ("nan", "inf", "-inf") for v in alone)


@pytest.mark.parametrize("name", FMUS)
@pytest.mark.parametrize("scenario, shown", [("parameter below its minimum", r"-1 \S+ must be >=? -?\d"),
                                             ("NaN parameter", r"nan( \S+)? is not finite")])
def test_parameter_out_of_its_domain_is_fatal_with_its_reason(calls, name, scenario, shown):
    call = calls[name][0]["calls"][scenario]
    assert call["exitInitializationMode"]["status"] == "fatal"
    assert re.fullmatch(rf"initialization refused: parameter {re.escape(call['parameter'])} = {shown}.*",
                        call["exitInitializationMode"]["reason"]), call


@pytest.mark.parametrize("name", FED)
@pytest.mark.parametrize("scenario", ["NaN input", "Inf input"])
def test_non_finite_input_is_refused_naming_it_before_any_output_uses_it(calls, name, scenario):
    """The base refuses the value at setReal, whatever the component (fatal: pythonfmu's only word for a
    refused set), so no getReal or doStep of that instance runs on it."""
    call = calls[name][0]["calls"][scenario]
    value = "nan" if scenario == "NaN input" else "inf"
    assert call["setReal"] == {"status": "fatal", "value": None,
                               "reason": f"setReal at t = 0 s refused: input {call['input']} = {value} is not finite"}
    assert call["getReal"]["status"] == call["doStep"]["status"] == "not called: the instance is fatal"


@pytest.mark.parametrize("name", FMUS)
def test_step_before_initialization_is_discarded_with_its_reason(calls, name):
    call = calls[name][0]["calls"]["step before initialization"]["doStep"]
    assert call["status"] == "discard" and "before initialization" in call["reason"]


@pytest.mark.parametrize("name", FMUS)
def test_fixed_parameter_set_after_initialization_is_fatal_with_its_reason(calls, name):
    call = calls[name][0]["calls"]["fixed parameter set after initialization"]
    assert call["setReal"]["status"] == "fatal"
    assert f"parameter {call['parameter']} is fixed" in call["setReal"]["reason"]
