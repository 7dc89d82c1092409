"""``cdpr-cosim build``: every FMU, and every SSP packed with the FMUs and parameter sets it uses."""
import ast
import os
import tomllib
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from fmpy import read_model_description
from lxml import etree

from fmus.build import COMPONENTS, build_fmus, built_for, fmu_name, motionless_defaults, robot_names, split_fmu_name
from orchestrator.docs import add_documentation, catalogue_markdown, fmu_index_html, reference_plot_png
from orchestrator.ssp import NS, SSPError
from orchestrator.stepping import simulate
from orchestrator.systems import WiringError, fmu_units, parameter_set, rendered, start_values, system_ssd, wiring
from ssp import SOURCES as SSP_SOURCES

BUILD_DIR = Path("build")   # where a shipped system named on the command line is built


def ssp_names() -> list[str]:
    """Names of the systems whose sources (``ssp/<name>.ssd``) ship with the library."""
    return sorted(p.stem for p in SSP_SOURCES.glob("*.ssd"))


def resolve_ssp(name_or_path: str | os.PathLike[str]) -> Path:
    """A path to an SSP, building the shipped systems into ``build/`` when a bare name is given."""
    path = Path(name_or_path)
    if path.exists():
        return path
    if name_or_path in ssp_names():
        built = BUILD_DIR / "ssp" / f"{name_or_path}.ssp"
        if not built.exists():
            build_all(BUILD_DIR)
        return built
    raise SSPError(f"{name_or_path}: no such file, and not a shipped system ({', '.join(ssp_names())})")


def shipped_resources() -> dict[str, list[str]]:
    """``{system: [parameter set file, ...]}``: the alternative parameter sets each shipped archive
    carries (``ssp/resources.toml``), checked against the shipped systems and files."""
    manifest = SSP_SOURCES / "resources.toml"
    resources = tomllib.loads(manifest.read_text(encoding="utf-8"))
    for system, files in resources.items():
        if system not in ssp_names():
            raise SSPError(f"{manifest}: {system} is not a shipped system ({', '.join(ssp_names())})")
        missing = [f for f in files if not (SSP_SOURCES / "parameters" / f).is_file()]
        if missing:
            raise SSPError(f"{manifest}: {system}: no such parameter set in ssp/parameters: {', '.join(missing)}")
    return resources


def fmu_sources(ssd_path: str | os.PathLike[str]) -> list[str]:
    """The ``source`` of every component of an SSD (``resources/<robot>_<model>.fmu``)."""
    return [component.get("source") for component in etree.parse(str(ssd_path)).getroot().iterfind(".//ssd:Component", NS)]


def shipped_robots() -> list[str]:
    """The bundled robots whose FMUs the shipped systems use (their sources ``resources/<robot>_<model>.fmu``)."""
    robots = set()
    for name in ssp_names():
        for source in fmu_sources(SSP_SOURCES / f"{name}.ssd"):
            split = split_fmu_name(Path(source).stem)
            if split is None:
                raise SSPError(f"{SSP_SOURCES / name}.ssd: component source {source} is not <robot>_<model>.fmu "
                               f"for a model of {', '.join(COMPONENTS)}")
            robots.add(split[0])
    return sorted(robots)


def build_all(out_dir: str | os.PathLike[str] = "build") -> dict[str, dict[str, Path]]:
    """Build all FMUs into ``out_dir/fmus`` and all SSPs into ``out_dir/ssp``, each FMU with its
    ``documentation/`` (equations, variable table, a reference plot from the first shipped system
    that uses it), and ``out_dir/catalogue.md`` for the README.

    Returns
    -------
    dict
        ``{"fmus": {model name: path}, "ssps": {system name: path}}``.
    """
    out_dir = Path(out_dir)
    fmus = {}
    for robot in shipped_robots():
        fmus |= build_fmus(out_dir / "fmus", robot)
    (out_dir / "ssp").mkdir(parents=True, exist_ok=True)

    resources = shipped_resources()

    def pack_all():
        return {name: pack_ssp(SSP_SOURCES / f"{name}.ssd", fmus, out_dir / "ssp" / f"{name}.ssp",
                               [SSP_SOURCES / "parameters" / f for f in resources.get(name, [])])
                for name in ssp_names()}

    ssps = pack_all()
    _document(fmus, ssps)
    ssps = pack_all()                 # again, with the documented FMUs
    (out_dir / "catalogue.md").write_text(
        catalogue_markdown(fmus, {name: SSP_SOURCES / f"{name}.ssd" for name in ssp_names()}))
    return {"fmus": fmus, "ssps": ssps}


def _document(fmus, ssps):
    reference = {}                    # FMU -> (system, component) of its reference run
    for system in ssp_names():
        root = etree.parse(str(SSP_SOURCES / f"{system}.ssd")).getroot()
        for component in root.iterfind(".//ssd:Component", NS):
            reference.setdefault(Path(component.get("source")).stem, (system, component.get("name")))
    runs = {}
    for stem, path in fmus.items():
        files = {}
        if stem in reference:
            system, component = reference[stem]
            if system not in runs:
                runs[system] = simulate(ssps[system])
            result, info = runs[system]
            files["reference.png"] = reference_plot_png(result, info["units"], component)
        source = COMPONENTS[split_fmu_name(stem)[1]]
        equations = ast.get_docstring(ast.parse(source.read_text())) or ""
        md = read_model_description(str(path))
        files["index.html"] = fmu_index_html(md, equations, "reference.png" if files else None,
                                             reference.get(stem, (None,))[0], built_for(split_fmu_name(stem)[0]))
        add_documentation(path, files)


def pack_ssp(ssd_path: str | os.PathLike[str], fmus: Mapping[str, str | os.PathLike[str]], destination: Path,
             parameter_sets: Iterable[Path] = ()) -> Path:
    """Zip an SSD as ``SystemStructure.ssd`` with the FMUs it references, the parameter sets its
    bindings name (``resources/<file>``, from the SSD's ``parameters/`` folder) and ``parameter_sets``
    (paths), each as ``resources/<file name>``."""
    ssd_path = Path(ssd_path)
    root = etree.parse(str(ssd_path)).getroot()
    bound = {Path(b.get("source")).name for b in root.iterfind(".//ssd:ParameterBinding[@source]", NS)}
    sets = {p.name: Path(p) for p in parameter_sets} | {n: ssd_path.parent / "parameters" / n for n in bound}
    with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.write(ssd_path, "SystemStructure.ssd")
        for component in root.iterfind(".//ssd:Component", NS):
            model = Path(component.get("source")).stem
            archive.write(fmus[model], component.get("source"))
        for name, path in sorted(sets.items()):
            archive.write(path, f"resources/{name}")
    return destination


# the loops a robot's FMUs make: every controller on every trajectory, short names for the systems
CONTROLLERS = {"NCGPC": "ncgpc", "CTC": "ctc", "PIDOffset": "pid"}
TRAJECTORIES = {"CircleTrajectory": "circle", "BezierTrajectory": "bezier"}
PLANTS = ("PointMassCDPR", "RigidBodyCDPR")


def robot_loops(robot_name: str, fmus: Mapping[str, Path]) -> tuple[dict[str, tuple], dict[str, str]]:
    """Every loop (controller x trajectory) the FMUs built for ``robot_name`` make, wired by the port contract.

    Returns
    -------
    (dict, dict)
        ``{system name: ({component: FMU stem}, connections)}`` of the loops that wire
        (:func:`orchestrator.systems.wiring`), and ``{system name: reason}`` of those that do not (the
        controller needs a signal no component gives).
    """
    built = {split_fmu_name(stem)[1]: stem for stem in fmus if split_fmu_name(stem)[0] == robot_name}
    plant = next(built[m] for m in PLANTS if m in built)
    loops, refused = {}, {}
    for controller, c in CONTROLLERS.items():
        for trajectory, t in TRAJECTORIES.items():
            if controller not in built or trajectory not in built:
                continue
            name = f"{robot_name}_{c}_{t}"
            components = {"trajectory": built[trajectory], "controller": built[controller], "plant": plant}
            if "CarriageDynamics" in built:
                components["carriages"] = built["CarriageDynamics"]
            try:
                loops[name] = components, wiring({role: fmus[stem] for role, stem in components.items()})
            except WiringError as exc:
                refused[name] = str(exc)
    return loops, refused


def build_robots(robots: Iterable[str | os.PathLike[str]], out_dir: str | os.PathLike[str]) -> dict[str, dict]:
    """``cdpr-cosim build --robot FILE ...``: each robot's FMUs and a runnable SSP per loop they make.

    Every robot description is checked before anything is built. Writes ``out_dir/fmus/<robot>_<model>.fmu``,
    ``out_dir/ssd/<system>.ssd`` with ``out_dir/ssd/parameters/<robot>_plant.ssv`` (the robot's plant
    parameters, bound on the plant: the file to edit for a variant of the robot) and
    ``out_dir/ssp/<system>.ssp``, systems named ``<robot>_<controller>_<trajectory>``.

    Returns
    -------
    dict
        ``{"fmus": {stem: path}, "ssps": {system: path}, "refused": {system: reason}, "motionless": {system:
        reason}}``, the last the built systems whose default run does not move the end-effector, saying why
        and which parameters to set (:func:`fmus.build.motionless_defaults`).
    """
    robots = list(robots)
    names = robot_names(robots)
    out_dir = Path(out_dir)
    fmus, ssps, refused, motionless = {}, {}, {}, {}
    for robot, robot_name in zip(robots, names):
        fmus |= build_fmus(out_dir / "fmus", robot)
        loops, refused_here = robot_loops(robot_name, fmus)
        refused |= refused_here
        still = motionless_defaults(robot)
        motionless |= {system: still[split_fmu_name(components["trajectory"])[1]] for system, (components, _)
                       in loops.items() if split_fmu_name(components["trajectory"])[1] in still}
        for folder in (out_dir / "ssd" / "parameters", out_dir / "ssp"):
            folder.mkdir(parents=True, exist_ok=True)
        plant = fmus[fmu_name(robot_name, next(m for m in PLANTS if fmu_name(robot_name, m) in fmus))]
        plant_set = f"{robot_name}_plant.ssv"
        (out_dir / "ssd" / "parameters" / plant_set).write_bytes(rendered(parameter_set(
            None, f"{robot_name}_plant", start_values(plant), fmu_units(plant)),
            f"The plant of {robot_name}: its parameters as built (written by cdpr-cosim build, option robot)"))
        for system, (components, connections) in loops.items():
            paths = {role: fmus[stem] for role, stem in components.items()}
            ssd = out_dir / "ssd" / f"{system}.ssd"
            stop = _default_stop_time(paths["trajectory"])
            ssd.write_bytes(system_ssd(
                system, f"{robot_name}: {split_fmu_name(components['controller'])[1]} on "
                f"{split_fmu_name(components['trajectory'])[1]} (written by cdpr-cosim build, option robot)",
                {role: f"resources/{stem}.fmu" for role, stem in components.items()}, paths, connections,
                stop, bindings={"plant": f"resources/{plant_set}"}))
            ssps[system] = pack_ssp(ssd, fmus, out_dir / "ssp" / f"{system}.ssp")
    return {"fmus": fmus, "ssps": ssps, "refused": refused, "motionless": motionless}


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
