"""``cdpr-cosim export SSP --out FILE.fmu``: a whole closed loop as one co-simulation FMU.

For FMI tools that import FMUs but not SSPs. Built on fmpy's container FMU
(:mod:`fmpy.container_fmu`: a native binary that loads the nested FMUs from its resources folder,
steps them at a fixed step and moves values along its connections). What the export adds:

- **Parameters baked in and exposed.** Every parameter of every component becomes a container
  parameter ``component.variable`` whose start value is the SSP's binding (inline or ``.ssv``), or
  the FMU's own default; the container sets them all before initialization, and a tool can still
  change them as start values. Unconnected inputs become container inputs the same way.
- **Outputs.** Every output of every component is a container output ``component.variable``.
- **Step semantics.** After every step the container transfers the connections one at a time, in
  the order given. The export lists them along the feedthrough chains (an input is set only once
  the outputs feeding it are up to date, as the master's ``ordered`` scheme does), so a step of
  the container is a step of ``cdpr-cosim run --scheme ordered``. Algebraic loops are refused.
- **Step size.** The container steps its components at a fixed internal step (the SSP's, 1 ms) and
  takes any communication step that is a multiple of it (a 3 ms step is three of ``ordered``), so it
  declares ``canHandleVariableCommunicationStepSize``; a step that is not a multiple is refused
  with an error naming both.
- **Gaps of fmpy's writer.** It writes a connection's type as its variables' FMI 2 type name
  (``Real``), which the container binary does not read (it expects ``Float64``, ``Int32``): the
  connections are given copies of the variables carrying the container's names. It zips the
  folder it writes into, archive included (a truncated ``Container.zip`` inside the FMU): the
  export zips the folder itself. And it adds its binary for every platform it has one for: the
  export keeps those on which every component has a binary too (no ``darwin64``: pythonfmu has
  none).
- **The native form by name.** ``cdpr-cosim export SYSTEM --native`` packs a shipped system's native SSP
  (:func:`orchestrator.catalogue.resolve_ssp`): a container that needs no Python in the host.

What the export cannot change: the container transfers its connections once more just before its
components leave Initialization Mode, and reads their outputs there. See the README ("Using the
FMUs in other tools") for what that does to the first step.
"""
import argparse
import shutil
import tempfile
import uuid
import zipfile
from collections.abc import Mapping
from copy import copy
from pathlib import Path

from fmpy import read_model_description
from fmpy.container_fmu.cli import create_container_fmu
from fmpy.container_fmu.config import Component, Configuration, Connection
from fmpy.model_description import (
    CoSimulation,
    DefaultExperiment,
    ModelDescription,
    ModelVariable,
    ScalarVariable,
    Unknown,
)

from orchestrator.binding import TYPED, bound_parameters, check_ssp
from orchestrator.catalogue import resolve_ssp
from orchestrator.exchange import direct_feedthrough, feedthrough_levels
from orchestrator.loading import load_fmus
from orchestrator.ssp import ParameterValue, StrPath, System, read_ssd, unpacked

CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32"}   # FMI 2 name -> the container binary's name


def export_fmu(ssp: StrPath, destination: StrPath) -> Path:
    """Pack the closed loop of an SSP into one co-simulation FMU at ``destination``.

    Parameters
    ----------
    ssp : path-like
        ``.ssp`` archive or folder; validated as a run would validate it.
    destination : path-like
        The ``.fmu`` to write (its folder is created).

    Returns
    -------
    pathlib.Path
        ``destination``.

    Raises
    ------
    SSPError
        The SSP is invalid, or its connections form an algebraic loop.
    """
    destination = Path(destination)
    check_ssp(ssp)
    with unpacked(ssp) as folder:
        system = read_ssd(folder)
        values = bound_parameters(system, load_fmus(system), folder)      # the same bindings a run applies
        components, descriptions = {}, {}
        for name, c in system.components.items():
            descriptions[name] = read_model_description(str(c.source))
            components[name] = Component(name=name, filename=Path(c.source), modelDescription=descriptions[name])
        driven = {c.end for c in system.connections}
        h = system.step_size or 1e-3
        description = ModelDescription(
            fmiVersion="2.0", modelName=system.name, instantiationToken=str(uuid.uuid4()),
            description=f"{system.name} (cdpr-cosim export: fmpy container FMU, ordered scheme at {h:g} s; "
                        f"communication steps: multiples of {h:g} s)",
            generationTool="cdpr-cosim export", variableNamingConvention="structured",
            defaultExperiment=DefaultExperiment(startTime=str(system.start_time or 0.0),
                                                stopTime=None if system.stop_time is None
                                                else str(system.stop_time), stepSize=str(h)),
            coSimulation=CoSimulation(fixedInternalStepSize=h, canHandleVariableCommunicationStepSize=True),
            modelVariables=[ModelVariable(type="Real", variability="continuous", causality="independent",
                                          name="time", description="Simulation time")])
        mappings = {}
        for name in system.components:
            for v in descriptions[name].modelVariables:
                exposed = v.causality in ("parameter", "output") or \
                    (v.causality == "input" and (name, v.name) not in driven)
                if exposed:
                    outer = _outer_variable(v, f"{name}.{v.name}", values[name].get(v.name))
                    description.modelVariables.append(outer)
                    mappings[outer] = [(components[name], v)]
        outputs = [v for v in description.modelVariables if v.causality == "output"]
        description.outputs = [Unknown(variable=v) for v in outputs]
        description.initialUnknowns = [Unknown(variable=v) for v in outputs]
        used = {v.unit for v in description.modelVariables if v.unit}
        description.unitDefinitions = list({u.name: u for d in descriptions.values() for u in d.unitDefinitions
                                            if u.name in used}.values())
        configuration = Configuration(parallelDoStep=False, modelDescription=description,
                                      components=list(components.values()),
                                      connections=_connections(system, descriptions, components),
                                      variableMappings=mappings)
        destination.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="cdpr-export-") as staging:
            folder = Path(staging) / "container"
            folder.mkdir()                     # fmpy empties it first
            create_container_fmu(configuration, folder, Path(staging) / "fmpy.fmu")
            platforms = set.intersection(*(_platforms(folder / "resources" / Path(c.filename).stem)
                                           for c in components.values()))
            for unsupported in _platforms(folder) - platforms:
                shutil.rmtree(folder / "binaries" / unsupported)
            _zip_folder(folder, destination)
    return destination


def _platforms(fmu_folder: Path) -> set[str]:
    """The platforms an unpacked FMU has binaries for (``linux64``, ``win64``, ...)."""
    return {p.name for p in (fmu_folder / "binaries").iterdir() if p.is_dir() and any(p.iterdir())}


def _zip_folder(folder: Path, destination: Path) -> None:
    """Write every file under ``folder`` into the archive ``destination``, paths relative to ``folder``."""
    with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(p for p in folder.rglob("*") if p.is_file()):
            archive.write(path, path.relative_to(folder).as_posix())


def _outer_variable(inner: ScalarVariable, name: str, bound: ParameterValue | None) -> ScalarVariable:
    """The container's copy of a component variable; a parameter or input starts at ``bound``, the
    SSP's binding (a :class:`~orchestrator.ssp.ParameterValue`), else at the component's own start value."""
    outer = copy(inner)
    outer.name, outer.valueReference, outer.declaredType = name, None, None
    if inner.causality != "output":
        value = TYPED[inner.type](inner.start if bound is None else bound.value)
        outer.start = {"Real": repr, "Boolean": lambda b: "true" if b else "false"}.get(inner.type, str)(value)
    return outer


def _connections(system: System, descriptions: Mapping[str, ModelDescription], components: Mapping[str, Component]
                 ) -> list[Connection]:
    """The container's connections, level by level along the feedthrough chains: the container
    transfers them in the order given."""
    variables = {name: {v.name: v for v in d.modelVariables} for name, d in descriptions.items()}
    connections = []
    for level in feedthrough_levels(system, direct_feedthrough(descriptions)):
        for c in level:
            (a, y), (b, u) = c.start, c.end
            connections.append(Connection(
                startElement=components[a], startConnectors=[_container_typed(variables[a][y])],
                endElement=components[b], endConnectors=[_container_typed(variables[b][u])]))
    return connections


def _container_typed(variable: ScalarVariable) -> ScalarVariable:
    typed = copy(variable)
    typed.type = CONTAINER_TYPES.get(variable.type, variable.type)
    return typed


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("ssp", help="an .ssp archive or folder, or a shipped system")
    parser.add_argument("--out", type=Path, required=True, help="the .fmu to write")
    parser.add_argument("--native", action="store_true",
                        help="a shipped system's native form (its native FMUs, built by build --native if need be): "
                             "a container that runs in any FMI host, no Python needed")


def _run(args: argparse.Namespace) -> int:
    path = export_fmu(resolve_ssp(args.ssp, args.native), args.out)
    print(f"fmu {path}")
    return 0


# the ``cdpr-cosim export`` entry of orchestrator.cli.COMMANDS
COMMAND = ("pack an SSP's closed loop into one co-simulation FMU (fmpy container)", _arguments, _run)
