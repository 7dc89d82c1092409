"""fmi2GetFMUstate/fmi2SetFMUstate and serialization restore every FMU exactly, internal state included."""
import math

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from helpers.paper_fmus import paper_fmu

H = 1e-3


def _start(path, name):
    md = read_model_description(str(path))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, md


def _drive(slave, md, k_from, k_to):
    """Step with inputs that move (start value plus a slow wave), recording every Real output."""
    inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    rows = []
    for k in range(k_from, k_to):
        t = k * H
        if inputs:
            slave.setReal([v.valueReference for v in inputs],
                          [float(v.start or 0.0) * (1 + 0.01 * math.sin(7 * t)) + 0.01 * math.sin(3 * t + i)
                           for i, v in enumerate(inputs)])
        slave.doStep(t, H)
        rows.append(slave.getReal(outputs))
    return rows


def _close(slave):
    slave.terminate()
    slave.fmi2FreeInstance(slave.component)


def test_every_fmu_declares_state_capabilities(built):
    for name, path in built["fmus"].items():
        cs = read_model_description(str(path)).coSimulation
        assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate, name


@pytest.mark.parametrize("name", ["PointMassCDPR", "CircleTrajectory", "NCGPC", "CTC"])
def test_state_restores_exactly_and_survives_serialization(built, name):
    slave, md = _start(built["fmus"][paper_fmu(name)], "original")
    _drive(slave, md, 0, 300)
    state = slave.getFMUstate()
    first = _drive(slave, md, 300, 600)
    slave.setFMUstate(state)
    again = _drive(slave, md, 300, 600)
    assert again == first
    assert first[0] != first[-1]           # the outputs do move over the interval

    slave.setFMUstate(state)
    serialized = slave.serializeFMUstate(state)
    slave.freeFMUstate(state)
    other, _ = _start(built["fmus"][paper_fmu(name)], "restored")
    _drive(other, md, 0, 17)                # a different history, overwritten by the state
    restored = other.deSerializeFMUstate(serialized)
    other.setFMUstate(restored)
    assert _drive(other, md, 300, 600) == first
    other.freeFMUstate(restored)
    for s in (slave, other):
        _close(s)


def test_controller_warm_start_is_part_of_the_state(built):
    # the active set is internal, not an FMI variable: restoring must bring it back, or the saturated
    # regime's results (found through it) could differ in the last bits
    slave, md = _start(built["fmus"]["paperA_NCGPC"], "warm")
    _drive(slave, md, 0, 50)
    serialized = slave.serializeFMUstate(slave.getFMUstate())
    assert b"active_set" in serialized and b"__tuple__" in serialized
    _close(slave)
