"""Every shipped SSP runs unchanged in libcosim (Open Simulation Platform) and matches our Jacobi runs.

libcosim runs in a subprocess (``python -m orchestrator.libcosim``): it unloads the FMU libraries
when its execution is destroyed, which breaks pythonfmu FMUs loaded later in the same process.
"""
import json
import subprocess
import sys
from pathlib import Path
from zipfile import ZipFile

import numpy as np
import pytest
import test_native_hosts
from lxml import etree

from helpers.interop import STEP, STOP_TIME, assert_agree, per_system
from helpers.native_drive import drive
from orchestrator import simulate
from orchestrator.build import pack_ssp
from orchestrator.catalogue import ssp_names
from orchestrator.libcosim import NANOSECONDS
from orchestrator.ssp import NS
from orchestrator.systems import system_ssd
from ssp import SOURCES as SSP_SOURCES

pytestmark = pytest.mark.interop
native_loops = test_native_hosts.native_loops     # the exported native loops' fixture, found by its name here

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


def runnable_systems():
    """The shipped systems libcosim runs: those :func:`shipped_systems` does not mark."""
    return [case.values[0] for case in shipped_systems() if not case.marks]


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


@pytest.mark.slow
def test_libcosim_runs_the_native_ssps_to_the_pythonfmu_numbers(built, native_built, tmp_path):
    """The shipped systems libcosim runs, packed with native FMUs (``build --native``): libcosim gives the
    results it gives with the pythonfmu FMUs, bit for bit, from the same SSD."""
    ran = 0
    for system in runnable_systems():
        for form in ("pythonfmu", "native"):
            (tmp_path / form / system).mkdir(parents=True)
        theirs = run_libcosim(built["ssps"][system], tmp_path / "pythonfmu" / system)
        ours = run_libcosim(native_built["native_ssps"][system], tmp_path / "native" / system)
        assert ours.dtype.names == theirs.dtype.names and len(ours) == len(theirs), system
        for name in theirs.dtype.names:
            assert np.array_equal(ours[name], theirs[name]), (system, name)
        ran += 1
    assert ran >= 3


def libcosim_step(k):
    """libcosim's ``k``-th step of :data:`STEP`: (communication point, step size) (s), from integer ns."""
    start, end = (round(i * STEP * NANOSECONDS) / NANOSECONDS for i in (k, k + 1))
    return start, end - start


def one_component_ssp(fmu, destination):
    """An SSP of ``fmu`` alone as the component ``unit``, written by our SSD writer: no connection, so
    every input keeps its start value, no binding, so every parameter too; 1 ms steps."""
    stem = Path(fmu).stem
    ssd = destination.with_suffix(".ssd")
    ssd.write_bytes(system_ssd(stem, f"{stem} alone", {"unit": f"resources/{stem}.fmu"}, {"unit": fmu}, [],
                               STOP_TIME, step_size=STEP))
    return pack_ssp(ssd, {stem: fmu}, destination)


@pytest.mark.slow
def test_libcosim_runs_every_other_native_fmu_alone_to_fmpys_numbers(native_built, tmp_path):
    """Each native FMU no runnable shipped SSP holds, alone in a one-component SSP, 1 s in libcosim: to exit
    0 and fmpy's numbers for the same FMU at its start values, bit for bit when fmpy steps as libcosim does:
    libcosim counts time in integer nanoseconds and passes the FMU ``t_k = k 10^6 / 10^9`` s and the step
    ``t_(k+1) - t_k``, which differ from our ``k 10^-3`` and ``10^-3`` s by an ulp at some points, and the
    trajectories read the time. Together with the shipped SSPs that is every native FMU."""
    shipped = set()
    for system in runnable_systems():
        with ZipFile(native_built["native_ssps"][system]) as archive:
            shipped |= {Path(n).stem for n in archive.namelist() if n.endswith(".fmu")}
    alone = sorted(set(native_built["native_fmus"]) - shipped)
    for stem in alone:
        fmu = native_built["native_fmus"][stem]
        theirs = run_libcosim(one_component_ssp(fmu, tmp_path / f"{stem}.ssp"), tmp_path)
        names, rows = drive(fmu, lambda k, outputs: {}, steps=round(STOP_TIME / STEP), name=stem,
                            step=libcosim_step)
        assert sorted(theirs.dtype.names) == sorted(["time", *(f"unit.{n}" for n in names)]), stem
        assert len(theirs) == len(rows) - 1, stem           # libcosim records from after the first step
        for i, name in enumerate(names):
            assert np.array_equal(theirs[f"unit.{name}"], rows[1:, i]), (stem, name)
    assert alone and shipped | set(alone) == set(native_built["native_fmus"])


@pytest.mark.slow
@pytest.mark.parametrize("system", test_native_hosts.LOOPS)
def test_libcosim_runs_the_exported_native_loop_to_the_ordered_numbers(native_built, native_loops, system,
                                                                         tmp_path):
    """The container of native FMUs (``export SYSTEM --native``) alone in a one-component SSP, 1 s in
    libcosim: every output of our ordered run of the native SSP, bit for bit (the container steps its
    components in order, as tests/test_native_hosts.py shows in the C host). Only the time column is
    libcosim's own, its nanoseconds in seconds (:func:`libcosim_step`), an ulp off ``k h`` at some points."""
    theirs = run_libcosim(one_component_ssp(native_loops[system], tmp_path / f"{system}-loop.ssp"), tmp_path)
    ours, _ = simulate(native_built["native_ssps"][system], stop_time=STOP_TIME, scheme="ordered")
    assert np.array_equal(theirs["time"], [libcosim_step(k)[0] for k in range(1, len(ours))])
    assert np.allclose(theirs["time"], ours["time"][1:], rtol=0, atol=1e-15)
    columns = [c.removeprefix("unit.") for c in theirs.dtype.names[1:]]
    assert len(columns) >= 49 and "plant.x" in columns
    for column in columns:
        assert np.array_equal(theirs[f"unit.{column}"], ours[column][1:]), column
    assert np.ptp(ours["plant.x"]) > 1e-3
