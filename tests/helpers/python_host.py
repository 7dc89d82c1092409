"""The C host's calls (``tests/helpers/c_host/host.c``) from Python, through fmpy's ``FMU2Slave``: the same
life cycle, start values, ``fmi2DoStep(k h, h)`` and output format, for comparing the two bit for bit.

    python python_host.py CYCLES FMU_DIR MODEL_IDENTIFIER GUID STEPS STEP [VR=VALUE ...] -- VR ...

Prints ``cycle,time,out1,...`` (``%.17g``) at every communication point of every cycle; each cycle
instantiates, runs and frees an instance (fmpy's ``freeInstance`` also unloads the library, after
which pythonfmu crashed in a Python host: the cycles here keep it loaded, as the master does).
"""
import os
import sys

from fmpy.fmi2 import FMU2Slave


def main(cycles, folder, model, guid, steps, step, *rest):
    split = rest.index("--")
    start = {int(vr): float(value) for vr, value in (a.split("=") for a in rest[:split])}
    outputs = [int(vr) for vr in rest[split + 1:]]
    steps, h = int(steps), float(step)
    slave = FMU2Slave(guid=guid, unzipDirectory=folder, modelIdentifier=model, instanceName="host")
    for k in range(1, int(cycles) + 1):
        slave.instantiate()
        if start:
            slave.setReal(list(start), list(start.values()))
        slave.setupExperiment(startTime=0.0, stopTime=steps * h)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for i in range(steps + 1):
            t = i * h
            print(",".join([str(k), f"{t:.17g}", *(f"{v:.17g}" for v in slave.getReal(outputs))]))
            if i < steps:
                slave.doStep(t, h)
        slave.terminate()
        slave.fmi2FreeInstance(slave.component)
    sys.stdout.flush()
    os._exit(0)   # no native teardown (README, notes for the next engineer)


if __name__ == "__main__":
    main(*sys.argv[1:])
