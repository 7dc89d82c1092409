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

from fmus.build import COMPONENTS, split_fmu_name
from tests.helpers.paper_fmus import paper_fmu, paper_fmus

HOST = Path(__file__).parent / "helpers" / "fmu_call_host.py"
REFUSE_NON_FINITE_INPUTS = {"NCGPC", "CTC"}    # whose evaluate() checks its inputs
FMUS = paper_fmus()                             # every FMU of the shipped build, <robot>_<model>


def _expected_failure(names, what):
    """Every FMU: the base refuses these calls for all of them (``names``, ``what`` say which
    components needed fmus/base.py's refusal, kept for the reader)."""
    return FMUS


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


@pytest.mark.parametrize("name", _expected_failure(
    {n for n in FMUS if split_fmu_name(n)[1] not in REFUSE_NON_FINITE_INPUTS}, "set_real: refuse non-finite input values"))
@pytest.mark.parametrize("scenario", ["NaN input", "Inf input"])
def test_non_finite_input_is_refused_naming_it_before_any_output_uses_it(calls, name, scenario):
    call = calls[name][0]["calls"][scenario]
    if not call:
        pytest.skip(f"{name} has no inputs")
    sequence = [call["setReal"], call["getReal"], call["doStep"]]
    refused = next((c for c in sequence if c["status"] in ("fatal", "discard")), None)
    accepted = sequence[:sequence.index(refused)] if refused else sequence
    assert all(v not in ("nan", "inf", "-inf") for c in accepted for v in c["value"] or ())
    assert refused is not None and refused["status"] in ("fatal", "discard")
    value = "nan" if scenario == "NaN input" else "inf"
    assert f"input {call['input']} = {value} is not finite" in refused["reason"]


@pytest.mark.parametrize("name", _expected_failure(COMPONENTS, "do_step: refuse a step before initialization"))
def test_step_before_initialization_is_discarded_with_its_reason(calls, name):
    call = calls[name][0]["calls"]["step before initialization"]["doStep"]
    assert call["status"] == "discard" and "before initialization" in call["reason"]


@pytest.mark.parametrize("name", _expected_failure(COMPONENTS, "set_real: refuse fixed parameters after initialization"))
def test_fixed_parameter_set_after_initialization_is_fatal_with_its_reason(calls, name):
    call = calls[name][0]["calls"]["fixed parameter set after initialization"]
    assert call["setReal"]["status"] == "fatal"
    assert f"parameter {call['parameter']} is fixed" in call["setReal"]["reason"]
