"""Simulate one FMU with ``fmpy.simulate_fmu``, as a user of the FMU alone would: numpy and fmpy only.

    python interop_run_fmu.py FMU SPEC.json OUT.npy

``SPEC.json`` holds ``stop_time``, ``step``, ``start_values`` (name -> value) and ``inputs``
(``{"time": [...], name: [...]}``, linearly interpolated by fmpy; may be empty). Writes every output
at every communication point, and prints which of this project's packages the interpreter can
import without the FMU (the test expects none). Run once per process: fmpy unloads the FMU's
library at the end, and a pythonfmu FMU loaded again after that in the same process crashed.
"""
import importlib.util
import json
import os
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu


def main(fmu, spec_path, out):
    visible = [m for m in ("cdpr", "fmus", "orchestrator", "pythonfmu") if importlib.util.find_spec(m)]
    with open(spec_path) as file:
        spec = json.load(file)
    inputs = None
    if spec["inputs"]:
        names = list(spec["inputs"])
        inputs = np.array(list(zip(*spec["inputs"].values())), dtype=[(n, np.float64) for n in names])
    outputs = [v.name for v in read_model_description(fmu).modelVariables if v.causality == "output"]
    result = simulate_fmu(fmu, stop_time=spec["stop_time"], step_size=spec["step"],
                          output_interval=spec["step"], start_values=spec["start_values"], input=inputs,
                          output=outputs, fmi_type="CoSimulation")
    np.save(out, result)
    print(json.dumps({"project_packages_visible": visible}))
    sys.stdout.flush()
    # pythonfmu's per-library threads were seen to make glibc abort at interpreter teardown, after
    # a complete run; everything is written by now
    os._exit(0)


if __name__ == "__main__":
    main(*sys.argv[1:4])
