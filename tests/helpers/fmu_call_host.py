"""A host process making bad FMI calls on one built FMU, for tests/test_robustness_fmu_calls.py.

    python fmu_call_host.py FMU (clean | hostile)

An instance ``good`` steps with its inputs held at fixed values off their start values, 10 steps at a time. In
``hostile`` mode, between those bursts, every scenario of :data:`SCENARIOS` makes its bad calls on
a fresh instance of the same FMU (failed instances are left allocated, as the master leaves them);
``clean`` makes none. Prints one JSON object: per scenario the status and the reason the FMU logged
for each call, ``good``'s outputs at the end (the same in both modes if the bad calls affected no
other instance), and ``survived``. Run in a process of its own because a bad call could crash it.
"""
import json
import math
import os
import sys

from fmpy.fmi1 import FMICallException

from orchestrator.loading import LoadedFMU

STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal"}
H = 1e-3
SCENARIOS = ("step before initialization", "NaN input", "Inf input", "parameter below its minimum",
             "NaN parameter", "fixed parameter set after initialization")


def _call(unit, function, *args):
    """``{"status", "reason": the instance's own last message or None, "value"}`` of one FMI call;
    none after a fatal status (FMI allows no call then, and pythonfmu was seen to crash on one)."""
    if unit.failed:
        return {"status": "not called: the instance is fatal", "reason": None, "value": None}
    seen = len(unit.messages)
    try:
        value, status = function(*args), "ok"
    except FMICallException as exc:
        value, status = None, STATUS[exc.status]
        unit.failed = status == "fatal"
    ours = [m for m in unit.messages[seen:] if m.startswith(f"{unit.name}: ")]
    return {"status": status, "reason": ours[-1].removeprefix(f"{unit.name}: ") if ours else None,
            "value": [repr(v) for v in value] if isinstance(value, list) else value}


def _initialized(unit, parameters=()):
    slave = unit.slave
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for vr, value in parameters:
        slave.setReal([vr], [value])
    return _call(unit, slave.exitInitializationMode)


def _of(unit, causality):
    return [v for v in unit.variables.values() if v.causality == causality and v.type == "Real"]


def _bad_calls(unit, scenario):
    slave = unit.slave
    inputs, outputs = _of(unit, "input"), [v.valueReference for v in _of(unit, "output")]
    calls = {}
    if scenario == "step before initialization":
        calls["doStep"] = _call(unit, slave.doStep, 0.0, H)
        calls["getReal"] = _call(unit, slave.getReal, outputs)
    elif scenario in ("NaN input", "Inf input") and inputs:
        _initialized(unit)
        value = math.nan if scenario == "NaN input" else math.inf
        calls["input"] = inputs[0].name
        calls["setReal"] = _call(unit, slave.setReal, [inputs[0].valueReference], [value])
        calls["getReal"] = _call(unit, slave.getReal, outputs)
        calls["doStep"] = _call(unit, slave.doStep, 0.0, H)
    elif scenario in ("parameter below its minimum", "NaN parameter"):
        variable = next(v for v in _of(unit, "parameter") if v.min is not None)
        value = float(variable.min) - 1.0 if scenario == "parameter below its minimum" else math.nan
        calls["parameter"] = variable.name
        calls["exitInitializationMode"] = _initialized(unit, [(variable.valueReference, value)])
    elif scenario == "fixed parameter set after initialization":
        _initialized(unit)
        variable = next(v for v in _of(unit, "parameter") if v.variability == "fixed")
        calls["parameter"] = variable.name
        calls["setReal"] = _call(unit, slave.setReal, [variable.valueReference], [float(variable.start) * 2 + 1])
        calls["getReal"] = _call(unit, slave.getReal, outputs)
    return calls


def main(fmu, mode):
    good = LoadedFMU("good", fmu)
    good.instantiate()
    _initialized(good)
    inputs = _of(good, "input")
    if inputs:
        # about the start values, where each robot's geometry holds
        good.slave.setReal([v.valueReference for v in inputs],
                           [float(v.start) + 0.01 * (i + 1) for i, v in enumerate(inputs)])
    t = 0.0
    calls = {}
    for i, scenario in enumerate(SCENARIOS):
        for _ in range(10):
            good.slave.doStep(t, H)
            t += H
        if mode == "hostile":
            bad = LoadedFMU(f"bad{i}", fmu)
            bad.instantiate()
            calls[scenario] = _bad_calls(bad, scenario)
    outputs = good.slave.getReal([v.valueReference for v in _of(good, "output")])
    print(json.dumps({"calls": calls, "good": [repr(v) for v in outputs], "survived": True}))
    sys.stdout.flush()
    # pythonfmu's finalizePythonInterpreter, run at exit, reads an instance already freed (valgrind):
    # depending on the heap's layout glibc then aborts, after everything is written
    os._exit(0)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
