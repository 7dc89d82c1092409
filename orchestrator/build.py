"""``cdpr-cosim build``: every FMU with its documentation, and every SSP packed once with the FMUs and
parameter sets it uses. Nothing is run here: the reference plots of the FMUs are the docs build's
(:func:`orchestrator.docs.reference_plots`)."""
import ast
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from fmpy import read_model_description
from lxml import etree

from fmus.build import COMPONENTS, build_fmus, built_for, motionless_defaults, robot_names, split_fmu_name
from fmus.native.build import build_native_fmus, has_native_form, unavailable_platforms
from orchestrator.catalogue import NATIVE_DIR, shipped_resources, ssp_names
from orchestrator.docs import add_documentation, catalogue_markdown, fmu_index_html
from orchestrator.ssp import NS, SSPError, StrPath, required_attribute
from orchestrator.systems import built_models, fmu_units, loops, parameter_set, rendered, start_values, system_ssd
from ssp import SOURCES as SSP_SOURCES


def fmu_sources(ssd_path: StrPath) -> list[str]:
    """The ``source`` of every component of an SSD (``resources/<robot>_<model>.fmu``)."""
    root = etree.parse(str(ssd_path)).getroot()
    return [required_attribute(component, "source") for component in root.iterfind(".//ssd:Component", NS)]


def shipped_robots() -> list[str]:
    """The bundled robots whose FMUs the shipped systems use (their sources ``resources/<robot>_<model>.fmu``)."""
    robots: set[str] = set()
    for name in ssp_names():
        for source in fmu_sources(SSP_SOURCES / f"{name}.ssd"):
            split = split_fmu_name(Path(source).stem)
            if split is None:
                raise SSPError(f"{SSP_SOURCES / name}.ssd: component source {source} is not <robot>_<model>.fmu "
                               f"for a model of {', '.join(COMPONENTS)}")
            robots.add(split[0])
    return sorted(robots)


def build_fmus_of(robots: Iterable[StrPath], out_dir: StrPath) -> dict[str, Path]:
    """The FMUs of every one of ``robots`` (bundled names or files) built into ``out_dir``, each with its
    ``documentation/index.html`` (equations, variable table, the robot it was built for).

    Returns
    -------
    dict
        ``{<robot>_<model>: path}``.
    """
    fmus: dict[str, Path] = {}
    for robot in robots:
        built = build_fmus(out_dir, robot)
        for stem, path in built.items():
            source = COMPONENTS[_model(stem)].source
            equations = ast.get_docstring(ast.parse(source.read_text())) or ""
            add_documentation(path, {"index.html": fmu_index_html(read_model_description(str(path)), equations,
                                                                  built_for(robot))})
        fmus |= built
    return fmus


def build_all(out_dir: StrPath = "build", native: bool = False) -> dict[str, dict[str, Path] | dict[str, str]]:
    """Build all FMUs into ``out_dir/fmus`` (:func:`build_fmus_of` the robots of the shipped systems)
    and pack every shipped SSP once into ``out_dir/ssp``; write ``out_dir/catalogue.md`` for the README;
    with ``native``, also :func:`build_native` into ``out_dir/native``.

    Returns
    -------
    dict
        ``{"fmus": {model name: path}, "ssps": {system name: path}}``, with ``native``
        :func:`build_native`'s too.
    """
    out_dir = Path(out_dir)
    fmus = build_fmus_of(shipped_robots(), out_dir / "fmus")
    (out_dir / "ssp").mkdir(parents=True, exist_ok=True)
    systems = shipped_systems()
    ssps = {name: pack_ssp(ssd, fmus, out_dir / "ssp" / f"{name}.ssp", parameter_sets)
            for name, (ssd, parameter_sets) in systems.items()}
    (out_dir / "catalogue.md").write_text(
        catalogue_markdown(fmus, {name: ssd for name, (ssd, _) in systems.items()},
                           {stem for stem, path in fmus.items() if has_native_form(path)}))
    built: dict[str, dict[str, Path] | dict[str, str]] = {"fmus": fmus, "ssps": ssps}
    if native:
        built |= build_native(out_dir, fmus, systems)
    return built


def shipped_systems() -> dict[str, tuple[Path, list[Path]]]:
    """``{system: (SSD, parameter sets its archive carries)}`` of the shipped systems."""
    resources = shipped_resources()
    return {name: (SSP_SOURCES / f"{name}.ssd", [SSP_SOURCES / "parameters" / f for f in resources.get(name, [])])
            for name in ssp_names()}


def build_native(out_dir: StrPath, fmus: Mapping[str, Path],
                 systems: Mapping[str, tuple[Path, list[Path]]]) -> dict[str, dict[str, Path] | dict[str, str]]:
    """``build --native``: the native form of every FMU of ``fmus`` whose model exists natively
    (:mod:`fmus.native`) into ``out_dir/native/fmus``, and each of ``systems`` (``{name: (SSD, parameter
    sets)}``) all of whose components exist natively packed with them into ``out_dir/native/ssp``
    (the same SSD: only the FMUs in the archive change).

    Returns
    -------
    dict
        ``{"native_fmus": {stem: path}, "native_ssps": {system: path}, "native_not_built": {platform: why}}``:
        the platforms whose binaries the native FMUs do not carry, their cross compiler missing
        (:func:`fmus.native.build.unavailable_platforms`).
    """
    native = Path(out_dir) / NATIVE_DIR
    native_fmus = build_native_fmus(fmus, native / "fmus")
    (native / "ssp").mkdir(parents=True, exist_ok=True)
    native_ssps = {}
    for name, (ssd, parameter_sets) in systems.items():
        if all(Path(source).stem in native_fmus for source in fmu_sources(ssd)):
            native_ssps[name] = pack_ssp(ssd, native_fmus, native / "ssp" / f"{name}.ssp", parameter_sets)
    return {"native_fmus": native_fmus, "native_ssps": native_ssps, "native_not_built": unavailable_platforms()}


def pack_ssp(ssd_path: StrPath, fmus: Mapping[str, StrPath], destination: Path,
             parameter_sets: Iterable[Path] = ()) -> Path:
    """Zip an SSD as ``SystemStructure.ssd`` with the FMUs it references, the parameter sets its
    bindings name (``resources/<file>``, from the SSD's ``parameters/`` folder) and ``parameter_sets``
    (paths), each as ``resources/<file name>``."""
    ssd_path = Path(ssd_path)
    root = etree.parse(str(ssd_path)).getroot()
    bound = {Path(required_attribute(b, "source")).name for b in root.iterfind(".//ssd:ParameterBinding[@source]", NS)}
    sets = {p.name: Path(p) for p in parameter_sets} | {n: ssd_path.parent / "parameters" / n for n in bound}
    with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.write(ssd_path, "SystemStructure.ssd")
        for component in root.iterfind(".//ssd:Component", NS):
            source = required_attribute(component, "source")
            archive.write(fmus[Path(source).stem], source)
        for name, path in sorted(sets.items()):
            archive.write(path, f"resources/{name}")
    return destination


def build_robots(robots: Iterable[StrPath], out_dir: StrPath, native: bool = False
                 ) -> dict[str, dict[str, Path] | dict[str, str]]:
    """``cdpr-cosim build --robot FILE ...``: each robot's FMUs and a runnable SSP per loop they make.

    Every robot description is checked before anything is built. Writes ``out_dir/fmus/<robot>_<model>.fmu``,
    ``out_dir/ssd/<system>.ssd`` with ``out_dir/ssd/parameters/<robot>_plant.ssv`` (the robot's plant
    parameters, bound on the plant: the file to edit for a variant of the robot) and
    ``out_dir/ssp/<system>.ssp``, systems named ``<robot>_<controller>_<trajectory>``; with ``native``,
    also :func:`build_native` into ``out_dir/native``.

    Returns
    -------
    dict
        ``{"fmus": {stem: path}, "ssps": {system: path}, "refused": {system: reason}, "motionless": {system:
        reason}}``, the last the built systems whose default run does not move the end-effector, saying why
        and which parameters to set (:func:`fmus.build.motionless_defaults`); with ``native``
        ``"native_fmus"`` and ``"native_ssps"`` too.
    """
    robots = list(robots)
    names = robot_names(robots)
    out_dir = Path(out_dir)
    fmus: dict[str, Path] = {}
    ssps: dict[str, Path] = {}
    refused: dict[str, str] = {}
    motionless: dict[str, str] = {}
    for robot, robot_name in zip(robots, names):
        fmus |= build_fmus_of([robot], out_dir / "fmus")
        made, refused_here = loops(robot_name, fmus)
        refused |= refused_here
        still = motionless_defaults(robot)
        motionless |= {system: still[_model(components["trajectory"])] for system, (components, _)
                       in made.items() if _model(components["trajectory"]) in still}
        for folder in (out_dir / "ssd" / "parameters", out_dir / "ssp"):
            folder.mkdir(parents=True, exist_ok=True)
        plant = fmus[next(stem for model, stem in built_models(robot_name, fmus).items()
                          if COMPONENTS[model].role == "plant")]
        plant_set = f"{robot_name}_plant.ssv"
        (out_dir / "ssd" / "parameters" / plant_set).write_bytes(rendered(parameter_set(
            None, start_values(plant), fmu_units(plant)),
            f"The plant of {robot_name}: its parameters as built (written by cdpr-cosim build, option robot)"))
        for system, (components, connections) in made.items():
            paths = {role: fmus[stem] for role, stem in components.items()}
            ssd = out_dir / "ssd" / f"{system}.ssd"
            stop = _default_stop_time(paths["trajectory"])
            ssd.write_bytes(system_ssd(
                system, f"{robot_name}: {_model(components['controller'])} on "
                f"{_model(components['trajectory'])} (written by cdpr-cosim build, option robot)",
                {role: f"resources/{stem}.fmu" for role, stem in components.items()}, paths, connections,
                stop, bindings={"plant": f"resources/{plant_set}"}))
            ssps[system] = pack_ssp(ssd, fmus, out_dir / "ssp" / f"{system}.ssp")
    built: dict[str, dict[str, Path] | dict[str, str]] = {"fmus": fmus, "ssps": ssps, "refused": refused,
                                                         "motionless": motionless}
    if native:
        built |= build_native(out_dir, fmus, {system: (out_dir / "ssd" / f"{system}.ssd", []) for system in ssps})
    return built


def _model(stem: str) -> str:
    """The model of an FMU stem the build made (``<robot>_<model>``)."""
    split = split_fmu_name(stem)
    assert split is not None, f"{stem} is a built FMU's stem"
    return split[1]


def _default_stop_time(trajectory):
    """The stop time (s) of a system on ``trajectory`` (an FMU): its default experiment's, or the end of its
    default move where that is later (a Bezier move on a rigid body takes 5 s), so that a robot's first run
    shows the whole move."""
    stop = float(read_model_description(str(trajectory)).defaultExperiment.stopTime)
    values = start_values(trajectory)
    if "waypoint_count" not in values:
        return stop
    count = int(values["waypoint_count"][0])
    return max(stop, values["start_time"][0] + sum(values[f"duration[{k}]"][0] for k in range(1, count)))
