"""Helpers of the interoperability tests: foreign interpreters and hosts, each in a process of its own.

The FMUs are run by other programs than our master, so each run is a subprocess: fmpy's
``simulate_fmu`` and libcosim unload the FMU library at the end, after which a pythonfmu FMU
loaded again in the same process crashed.
"""
import functools
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
RUN_FMU = HERE / "interop_run_fmu.py"
# What a Python host needs to run the FMUs, which need only the standard library themselves: an FMI
# library (fmpy brings numpy for its own use). The README's "Using the FMUs in other tools" says the same
RUNTIME_REQUIREMENTS = ("fmpy>=0.3.20",)
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "cdpr-cosim"

# Inputs and parameters per FMU for a 1 s run at 1 ms; each sets a parameter away from its default,
# so that a start value that did not arrive would show
SPECS = {
    "CircleTrajectory": {"start_values": {"angular_acceleration": 8 * math.pi}, "inputs": {}},   # paper A's
    # constant torques as start values: fmpy's interpolation of a constant table is not exact
    "PointMassCDPR": {"start_values": {"m": 0.012, "x0": 0.01, "tau[1]": 0.6, "tau[2]": 0.4, "tau[3]": 0.45,
                                       "tau[4]": 0.55}, "inputs": {}},
    "NCGPC": {"start_values": {"horizon": 0.02},
              "inputs": {"time": [0.0, 1.0], "x": [0.0, 0.02], "y": [0.2165, 0.2], "vx": [0.0, 0.02],
                         "y_ref": [0.2165, 0.2165], "ax_ref": [0.0, 5.0]}},
    "CTC": {"start_values": {"Kp[1]": 500.0},
            "inputs": {"time": [0.0, 1.0], "x": [0.0, -0.02], "y": [0.2165, 0.23], "vy": [0.0, 0.03],
                       "y_ref": [0.2165, 0.2165], "ay_ref": [0.0, -4.0]}},
}
STOP_TIME, STEP = 1.0, 1e-3


def run_fmu(python, fmu, spec, tmp_path, env=None):
    """Run ``interop_run_fmu.py`` on ``fmu`` for 1 s at 1 ms under the interpreter ``python``.

    ``spec`` holds ``start_values`` and ``inputs`` (as :data:`SPECS`). Returns the result
    (structured array) and the project packages that interpreter could import.
    """
    tag = hashlib.sha256(json.dumps([str(python), str(fmu), spec]).encode()).hexdigest()[:8]
    spec_path, out = tmp_path / f"{Path(fmu).stem}-{tag}.json", tmp_path / f"{Path(fmu).stem}-{tag}.npy"
    spec_path.write_text(json.dumps({"stop_time": STOP_TIME, "step": STEP, **spec}))
    done = subprocess.run([str(python), str(RUN_FMU), str(fmu), str(spec_path), str(out)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    return np.load(out), json.loads(done.stdout.splitlines()[-1])["project_packages_visible"]


def runtime_environment():
    """A virtual environment holding only :data:`RUNTIME_REQUIREMENTS`, created once and cached.

    Kept under ``~/.cache/cdpr-cosim/`` keyed by the requirement list and the interpreter version;
    a creation that did not finish is started again. Returns its interpreter.
    """
    key = hashlib.sha256(json.dumps([RUNTIME_REQUIREMENTS, sys.version]).encode()).hexdigest()[:12]
    venv = CACHE / f"fmu-runtime-{key}"
    python, complete = venv / "bin" / "python", venv / "complete"
    if not complete.exists():
        shutil.rmtree(venv, ignore_errors=True)
        subprocess.run([sys._base_executable, "-m", "venv", str(venv)], check=True, timeout=300)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                        *RUNTIME_REQUIREMENTS], check=True, timeout=900)
        complete.write_text("\n".join(RUNTIME_REQUIREMENTS) + "\n")
    return python


def clean_environment():
    """The environment for a foreign host: ours without the virtual environment's traces."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["OPENBLAS_NUM_THREADS"] = "1"   # as cdpr sets it; here numpy is loaded before the FMU
    return env


def deviations(theirs, ours):
    """Largest |theirs - ours| per column of ``theirs`` at the times both recorded."""
    rows = np.searchsorted(ours["time"], theirs["time"])
    assert np.allclose(ours["time"][rows], theirs["time"], rtol=0, atol=1e-12)
    return {c: np.abs(theirs[c] - ours[c][rows]).max() for c in theirs.dtype.names[1:]}


def per_system(built, tmp_path, compute):
    """A function of a system's name returning ``compute(ssp, tmp_path, name)``, computed once per name.

    The names are the shipped systems' and ``rebound``, the NCGPC system bound otherwise (:func:`rebind`).
    """
    ssps = dict(built["ssps"], rebound=rebind(built["ssps"]["paperA_ncgpc_circle"], tmp_path / "rebound.ssp"))
    return functools.cache(lambda name: compute(ssps[name], tmp_path, name))


def assert_agree(theirs, ours):
    """A foreign master's run against ours, from the first step: positions within 1e-9 m, every other
    output within 1e-6 of its scale (paper B's carriage force rates are differences over one step and
    carry the 1e-11 N of rounding by which the forces differ, 3e-8 of their scale).

    From the first step because our FMUs compute their outputs in Initialization Mode, where
    libcosim and the container FMU read them (tests/test_initialization_mode.py): FMUs that reported
    their start values there made paper A's loops differ by up to 7e-5 m over the first steps
    (docs/interop.md).
    """
    deviation_of = deviations(theirs, ours)
    assert max(deviation_of["plant.x"], deviation_of["plant.y"]) <= 1e-9
    for column, deviation in deviation_of.items():
        assert deviation <= 1e-6 * (1 + np.abs(ours[column]).max()), column


def rebind(ssp, destination):
    """A copy of the NCGPC system whose plant is bound to Table 4's L_b +10 % set and whose inline
    horizon is 0.02 s: the shipped bindings equal the FMUs' defaults, these do not, so a foreign
    tool that ignored either binding would not match our run of the same file."""
    with zipfile.ZipFile(ssp) as source, zipfile.ZipFile(destination, "w") as target:
        for entry in source.infolist():
            data = source.read(entry)
            if entry.filename == "SystemStructure.ssd":
                text = data.decode()
                for old, new in (('source="resources/paperA_plant_nominal.ssv"',
                                  'source="resources/paperA_plant_table4_Lb+10.ssv"'),
                                 ('name="horizon"><ssv:Real value="0.01"', 'name="horizon"><ssv:Real value="0.02"')):
                    assert old in text
                    text = text.replace(old, new)
                data = text.encode()
            target.writestr(entry, data)
    return destination
