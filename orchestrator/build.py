"""``cdpr-cosim build``: every FMU, and every SSP packed with the FMUs and parameter sets it uses."""
import ast
import zipfile
from pathlib import Path

from lxml import etree

from fmpy import read_model_description

from fmus.build import COMPONENTS, build_fmus
from orchestrator.docs import add_documentation, catalogue_markdown, fmu_index_html, reference_plot_png
from orchestrator.ssp import NS
from orchestrator.stepping import simulate
from ssp import SOURCES as SSP_SOURCES


def ssp_names():
    """Names of the systems whose sources (``ssp/<name>.ssd``) ship with the library."""
    return sorted(p.stem for p in SSP_SOURCES.glob("*.ssd"))


def build_all(out_dir="build"):
    """Build all FMUs into ``out_dir/fmus`` and all SSPs into ``out_dir/ssp``, each FMU with its
    ``documentation/`` (equations, variable table, a reference plot from the first shipped system
    that uses it), and ``out_dir/catalogue.md`` for the README.

    Returns
    -------
    dict
        ``{"fmus": {model name: path}, "ssps": {system name: path}}``.
    """
    out_dir = Path(out_dir)
    fmus = build_fmus(out_dir / "fmus")
    (out_dir / "ssp").mkdir(parents=True, exist_ok=True)

    def pack_all():
        return {name: pack_ssp(SSP_SOURCES / f"{name}.ssd", fmus, out_dir / "ssp" / f"{name}.ssp")
                for name in ssp_names()}

    ssps = pack_all()
    _document(fmus, ssps)
    ssps = pack_all()                 # again, with the documented FMUs
    (out_dir / "catalogue.md").write_text(
        catalogue_markdown(fmus, {name: SSP_SOURCES / f"{name}.ssd" for name in ssp_names()}))
    return {"fmus": fmus, "ssps": ssps}


def _document(fmus, ssps):
    reference = {}                    # model -> (system, component) of its reference run
    for system in ssp_names():
        root = etree.parse(str(SSP_SOURCES / f"{system}.ssd")).getroot()
        for component in root.iterfind(".//ssd:Component", NS):
            reference.setdefault(Path(component.get("source")).stem, (system, component.get("name")))
    runs = {}
    for model, path in fmus.items():
        files = {}
        if model in reference:
            system, component = reference[model]
            if system not in runs:
                runs[system] = simulate(ssps[system])
            result, info = runs[system]
            files["reference.png"] = reference_plot_png(result, info["units"], component)
        source = COMPONENTS[model]
        equations = ast.get_docstring(ast.parse(source.read_text())) or ""
        md = read_model_description(str(path))
        files["index.html"] = fmu_index_html(md, equations, "reference.png" if files else None,
                                             reference.get(model, (None,))[0])
        add_documentation(path, files)


def pack_ssp(ssd_path, fmus, destination):
    """Zip an SSD as ``SystemStructure.ssd`` with the FMUs it references and its paper's parameter sets.

    An archive carries every ``ssp/parameters/<paper>_*.ssv`` of its paper (the SSD's name up to the
    first underscore), so that the alternative sets (e.g. Table 4's uncertain plant) travel with it.
    """
    root = etree.parse(str(ssd_path)).getroot()
    paper = ssd_path.stem.split("_")[0]
    with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.write(ssd_path, "SystemStructure.ssd")
        for component in root.iterfind(".//ssd:Component", NS):
            model = Path(component.get("source")).stem
            archive.write(fmus[model], component.get("source"))
        for ssv in sorted((SSP_SOURCES / "parameters").glob(f"{paper}_*.ssv")):
            archive.write(ssv, f"resources/{ssv.name}")
    return destination
