"""Every shipped SSP runs unchanged in libcosim (Open Simulation Platform) and matches our Jacobi runs.

libcosim runs in a subprocess (``python -m orchestrator.libcosim``): it unloads the FMU libraries
when its execution is destroyed, which breaks pythonfmu FMUs loaded later in the same process.
"""
import json
import subprocess
import sys

import numpy as np
import pytest
from lxml import etree

from helpers.interop import STOP_TIME, assert_agree, per_system
from orchestrator import simulate
from orchestrator.catalogue import ssp_names
from orchestrator.ssp import NS
from ssp import SOURCES as SSP_SOURCES

pytestmark = pytest.mark.interop

pytest.importorskip("libcosimpy", reason="libcosimpy is in the test extra: pip install -e '.[test]'")


def run_libcosim(ssp, tmp_path):
    out = tmp_path / f"{ssp.stem}-libcosim.npy"
    done = subprocess.run([sys.executable, "-m", "orchestrator.libcosim", str(ssp), "--stop-time",
                           str(STOP_TIME), "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[-1])["stop_time"] == STOP_TIME
    return np.load(out)


@pytest.fixture(scope="module")
def runs(built, tmp_path_factory):
    """(libcosim result, our jacobi result) per system, each run once, on first use."""
    return per_system(built, tmp_path_factory.mktemp("libcosim"), lambda ssp, tmp, name: (
        run_libcosim(ssp, tmp), simulate(ssp, stop_time=STOP_TIME, scheme="jacobi")[0]))


def undeclared_connectors(system):
    """``component.connector`` of the shipped SSD ``system`` that are connected but not declared in
    their component's ``ssd:Connectors``: libcosim refuses such a connection ("No connector named")."""
    root = etree.parse(str(SSP_SOURCES / f"{system}.ssd")).getroot()
    declared = {(c.get("name"), k.get("name")) for c in root.iterfind(".//ssd:Component", NS)
                for k in c.iterfind("ssd:Connectors/ssd:Connector", NS)}
    used = {(c.get(f"{end}Element"), c.get(f"{end}Connector")) for c in root.iterfind(".//ssd:Connection", NS)
            for end in ("start", "end")}
    return sorted(".".join(u) for u in used - declared)


def _inline_values(element):
    return {p.get("name"): next(p.iterchildren(etree.Element)).get("value") for p in element.iterfind(
        "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet/ssv:Parameters/"
        "ssv:Parameter", NS)}


def system_level_bindings(system):
    """Whether the shipped SSD binds parameters on the System element (through its mappings) to values
    its components' own bindings do not give them: libcosim ignores System-level bindings."""
    root = etree.parse(str(SSP_SOURCES / f"{system}.ssd")).getroot()
    element = root.find("ssd:System", NS)
    targets = {}
    for entry in element.iterfind(".//ssm:MappingEntry", NS):
        targets.setdefault(entry.get("source"), []).append(entry.get("target"))
    components = {c.get("name"): _inline_values(c) for c in element.iterfind("ssd:Elements/ssd:Component", NS)}
    return any(components.get(target.partition(".")[0], {}).get(target.partition(".")[2]) != value
               for name, value in _inline_values(element).items() for target in targets.get(name, [name]))


def shipped_systems():
    """The shipped systems, those libcosim must refuse or misread marked as expected to fail."""
    for system in ssp_names():
        missing = undeclared_connectors(system)
        reason = (f"libcosim refuses connections to undeclared connectors: {', '.join(missing[:3])}"
                  f"{' ...' if len(missing) > 3 else ''} are not in ssp/{system}.ssd's ssd:Connectors"
                  if missing else
                  f"ssp/{system}.ssd binds parameter sets on the System element; libcosim applies only "
                  f"component-level bindings, so it runs the components' defaults"
                  if system_level_bindings(system) else None)
        yield pytest.param(system, marks=[pytest.mark.xfail(strict=True, reason=reason)] if reason else [])


@pytest.mark.parametrize("system", [*shipped_systems(), "rebound"])
def test_libcosim_runs_the_ssp_unchanged_and_matches_jacobi_from_the_first_step(runs, system):
    """libcosim reads the outputs in Initialization Mode, after setting the parameters: the FMUs give it
    the outputs of those parameters there (tests/test_initialization_mode.py), so its first step is ours."""
    theirs, ours = runs(system)
    assert len(theirs) == round(STOP_TIME / 1e-3)          # its step came from osp:FixedStepAlgorithm
    assert set(theirs.dtype.names) == set(ours.dtype.names)
    assert_agree(theirs, ours)


def test_libcosim_applies_the_parameter_bindings(runs):
    rebound, nominal = runs("rebound")[0], runs("paperA_ncgpc_circle")[0]
    assert np.abs(rebound["plant.x"] - nominal["plant.x"]).max() > 1e-4
