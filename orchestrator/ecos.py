"""Run an SSP or an FMU in Ecos (PyPI ``ecospy``, a C++ co-simulation engine), to check our master.

Two ways into the same engine:

- its command line, ``ecos simulate`` (:func:`ecos_command`): what a user runs. ecospy 0.7.2 installs the
  program without the execute bit, so it is started through the dynamic loader, and it needs the
  ``libtbb.so.12`` of the PyPI package ``tbb`` on ``LD_LIBRARY_PATH``. It writes ``<stem>.csv`` in its
  working folder, every value with six decimals (``std::to_string``).
- its Python API (:func:`simulate_ecos`), which reads every output at full precision. Run it in a
  process of its own (``python -m orchestrator.ecos``): the library is loaded with ``libtbb`` found
  through ``LD_LIBRARY_PATH``, which a process reads only when it starts.

Ecos applies the parameter bindings of an SSP's components only as the parameter set named on its
command line (``--parameterSet``, ``parameter_set`` here): it files each binding under its
``ssv:ParameterSet``'s name. Every set the library writes is named
:data:`orchestrator.systems.PARAMETER_SET`, so that this one name applies them all.

Its fixed-step algorithm is Jacobi, like our ``--scheme jacobi``: each FMU gets its inputs, steps, and
its outputs are read; then every connection is transferred, the inputs are set and the outputs read
again, which is what Ecos records. An output that depends on an input is therefore recorded after the
step's new inputs are set (we record it before): only the outputs that depend on no input
(:func:`input_free_outputs`) are read by both at the same point. Ecos's time is the sum of its steps.

Command line::

    python -m orchestrator.ecos SSP --stop-time S [--step H] [--parameter-set NAME] [--out FILE.npy]

prints ``{"stop_time": ..., "steps": ...}`` as JSON; ``--out`` writes the recorded outputs.
"""
import argparse
import importlib.metadata
import importlib.util
import json
import os
import sys
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

import numpy as np
from lxml import etree

from orchestrator.results import Result
from orchestrator.ssp import read_ssd, unpacked
from orchestrator.systems import PARAMETER_SET

# the program's interpreter (its PT_INTERP): ecospy ships the Linux x86-64 program only
LOADER = "/lib64/ld-linux-x86-64.so.2"


def _ecospy_folder() -> Path:
    """ecospy's package folder, found without importing it (the import loads the library, which needs libtbb)."""
    spec = importlib.util.find_spec("ecospy")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("ecospy is not installed: pip install ecospy tbb (both in the test extra)")
    return Path(next(iter(spec.submodule_search_locations)))


def tbb_library_folder() -> Path:
    """The folder of the ``libtbb.so.12`` that the PyPI package ``tbb`` installs (``<venv>/lib``)."""
    try:
        files = importlib.metadata.files("tbb") or []
    except importlib.metadata.PackageNotFoundError:
        raise RuntimeError("tbb is not installed: pip install tbb (Ecos's program and library need "
                           "libtbb.so.12)") from None
    library = next((f for f in files if f.name == "libtbb.so.12"), None)
    if library is None:
        raise RuntimeError("the tbb package holds no libtbb.so.12")
    return Path(str(library.locate())).resolve().parent


def ecos_environment() -> dict[str, str]:
    """This process's environment with :func:`tbb_library_folder` first on ``LD_LIBRARY_PATH``."""
    folders = [str(tbb_library_folder()), *filter(None, os.environ.get("LD_LIBRARY_PATH", "").split(":"))]
    return {**os.environ, "LD_LIBRARY_PATH": ":".join(folders)}


def ecos_command(path: str | os.PathLike[str], stop_time: float, step: float,
                 parameter_set: str | None = PARAMETER_SET) -> list[str]:
    """The command line of ``ecos simulate`` on an ``.ssp`` or ``.fmu`` for ``stop_time`` s at ``step`` s.

    Run it with :func:`ecos_environment` in the folder that is to receive ``<stem>.csv``. Ecos steps
    while its time plus a step does not pass ``--stopTime``, its time being the sum of its steps, so the
    stop given is half a step past ``stop_time``: it takes ``round(stop_time / step)`` steps.
    ``parameter_set`` None applies no parameter binding (Ecos's default).
    """
    program = _ecospy_folder() / "binaries" / "ecos"
    command = [LOADER, str(program), "simulate", "--path", str(path), "--stepSize", repr(step),
               "--stopTime", repr(stop_time + step / 2)]
    return command + (["--parameterSet", parameter_set] if parameter_set is not None else [])


def read_ecos_csv(path: str | os.PathLike[str]) -> Result:
    """The CSV ``ecos simulate`` writes, as a structured array: ``time``, then ``component.variable``
    (Ecos's ``component::variable[REAL]``) for every Real; one row after initialization and one a step."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split(", ")
    keep = [k for k, name in enumerate(header) if name == "time" or name.endswith("[REAL]")]
    names = ["time" if header[k] == "time" else header[k].removesuffix("[REAL]").replace("::", ".") for k in keep]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=keep, ndmin=2)
    return np.ascontiguousarray(data).view([(n, np.float64) for n in names]).reshape(len(data))


def input_free_outputs(ssp: str | os.PathLike[str]) -> list[str]:
    """``component.variable`` of the Real outputs of an SSP's FMUs that depend on no input: those whose
    ``ModelStructure`` entry lists dependencies, none of them an input (an entry without the attribute
    depends on everything)."""
    names = []
    with unpacked(ssp) as folder:
        for component, element in read_ssd(folder).components.items():
            with zipfile.ZipFile(element.source) as fmu:
                root = etree.fromstring(fmu.read("modelDescription.xml"))
            variables = root.findall("ModelVariables/ScalarVariable")
            for unknown in root.iterfind("ModelStructure/Outputs/Unknown"):
                variable = variables[int(unknown.get("index", "")) - 1]     # FMI 2.0 requires the index
                depends = unknown.get("dependencies")
                if (variable.find("Real") is None or depends is None
                        or any(variables[int(i) - 1].get("causality") == "input" for i in depends.split())):
                    continue
                names.append(f"{component}.{variable.get('name')}")
    return names


def simulate_ecos(ssp: str | os.PathLike[str], stop_time: float, step: float = 1e-3,
                  parameter_set: str | None = PARAMETER_SET) -> Result:
    """Co-simulate an SSP archive in Ecos through its Python API from 0 to ``stop_time`` s.

    Parameters
    ----------
    ssp : path-like
        ``.ssp`` archive, loaded by Ecos unchanged.
    stop_time, step : float
        s; ``round(stop_time / step)`` steps of ``step``.
    parameter_set : str or None
        The parameter set Ecos applies (None: none).

    Returns
    -------
    numpy structured array
        ``time`` (Ecos's, the sum of its steps), then ``component.variable`` for every Real output of the
        FMUs, full precision; one row after initialization and one after each step.
    """
    from ecospy import EcosSimulation

    outputs = []
    with unpacked(ssp) as folder:
        for component, element in read_ssd(folder).components.items():
            with zipfile.ZipFile(element.source) as fmu:
                root = etree.fromstring(fmu.read("modelDescription.xml"))
            outputs += [f"{component}.{v.get('name')}" for v in root.iterfind("ModelVariables/ScalarVariable")
                        if v.get("causality") == "output" and v.find("Real") is not None]
    identifiers = [name.replace(".", "::", 1) for name in outputs]
    simulation = EcosSimulation(step_size=step, ssp_path=str(ssp))
    try:
        simulation.init(parameter_set=parameter_set)
        rows = [[simulation.get_time(), *map(simulation.get_real, identifiers)]]
        for _ in range(round(stop_time / step)):
            simulation.step()
            rows.append([simulation.get_time(), *map(simulation.get_real, identifiers)])
        simulation.terminate()
    finally:
        simulation.free()
    data = np.array(rows, dtype=np.float64)
    return np.ascontiguousarray(data).view([(c, np.float64) for c in ["time", *outputs]]).reshape(len(rows))


def main(argv: Sequence[str] | None = None) -> NoReturn:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("ssp")
    parser.add_argument("--stop-time", type=float, required=True)
    parser.add_argument("--step", type=float, default=1e-3)
    parser.add_argument("--parameter-set", default=PARAMETER_SET,
                        help=f"the parameter set Ecos applies (default {PARAMETER_SET!r}; '' for none)")
    parser.add_argument("--out", help="write the recorded outputs here (numpy .npy)")
    args = parser.parse_args(argv)
    result = simulate_ecos(args.ssp, args.stop_time, args.step, args.parameter_set or None)
    if args.out:
        np.save(args.out, result)
    print(json.dumps({"stop_time": float(result["time"][-1]), "steps": len(result) - 1}))
    sys.stdout.flush()
    # as for libcosim: nothing may run after the engine has unloaded the FMU libraries
    os._exit(0)


if __name__ == "__main__":
    main()
