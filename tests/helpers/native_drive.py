"""Driving one FMU of either form through fmpy, step by step, for the native-against-pythonfmu checks."""
import numpy as np

from orchestrator.loading import LoadedFMU

H = 1e-3


def drive(fmu, inputs, parameters=None, steps=200, name="driven", step=lambda k: (k * H, H)):
    """Every Real and Boolean output of ``fmu`` after initialization and after each of ``steps`` steps of
    ``H`` (s), the inputs set to ``inputs(k, outputs)`` (``{name: value}`` from the step index and the
    outputs read before it) before each step.

    Parameters
    ----------
    fmu : path-like
        A co-simulation FMU.
    inputs : callable
        ``inputs(k, outputs) -> {input name: value}``, ``outputs`` a dict of the last read outputs.
    parameters : dict, optional
        ``{name: value}`` set in Initialization Mode (Real, Integer, Boolean or String by the variable's type).
    steps : int
    step : callable, optional
        ``step(k) -> (communication point, step size)`` (s) of the ``k``-th step: ``(k H, H)`` as our master's.

    Returns
    -------
    (names, numpy.ndarray)
        The outputs' names and one row per communication point (``steps + 1`` rows); Booleans as 0/1.
    """
    unit = LoadedFMU(name, fmu)
    unit.instantiate()
    slave, variables = unit.slave, unit.variables
    outputs = [v for v in variables.values() if v.causality == "output"]
    reals = [v.valueReference for v in outputs if v.type == "Real"]
    booleans = [v.valueReference for v in outputs if v.type == "Boolean"]
    names = [v.name for v in outputs if v.type == "Real"] + [v.name for v in outputs if v.type == "Boolean"]
    setters = {"Real": slave.setReal, "Integer": slave.setInteger, "Boolean": slave.setBoolean,
               "String": slave.setString}

    def read():
        return list(slave.getReal(reals)) + [float(b) for b in slave.getBoolean(booleans)]

    def set_values(values):
        for key, value in values.items():
            setters[variables[key].type]([variables[key].valueReference], [value])

    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    set_values(parameters or {})
    slave.exitInitializationMode()
    rows = []
    for k in range(steps + 1):
        row = read()
        rows.append(row)
        if k == steps:
            break
        set_values(inputs(k, dict(zip(names, row))))
        slave.doStep(*step(k))
    unit.close()
    return names, np.array(rows)
