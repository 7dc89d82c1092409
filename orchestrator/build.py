"""``cdpr-cosim build``: every FMU, and every SSP packed with the FMUs and parameter sets it uses."""
import ast
import os
import tomllib
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from fmpy import read_model_description
from lxml import etree

from fmus.build import COMPONENTS, build_fmus, built_for, split_fmu_name
from orchestrator.docs import add_documentation, catalogue_markdown, fmu_index_html, reference_plot_png
from orchestrator.ssp import NS, SSPError
from orchestrator.stepping import simulate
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


def _fmu_sources(ssd_path):
    return [component.get("source") for component in etree.parse(str(ssd_path)).getroot().iterfind(".//ssd:Component", NS)]


def shipped_robots() -> list[str]:
    """The bundled robots whose FMUs the shipped systems use (their sources ``resources/<robot>_<model>.fmu``)."""
    robots = set()
    for name in ssp_names():
        for source in _fmu_sources(SSP_SOURCES / f"{name}.ssd"):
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
