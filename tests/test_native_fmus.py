"""The native form of the FMUs (issue 18, ``cdpr-cosim build --native``): built from the same declaration as
the pythonfmu FMUs, it must be the same component in every number a host sees.

- The model descriptions agree but for what truly differs, listed in :data:`MAY_DIFFER`.
- Driven by fmpy with the same inputs, every output of every step is bit-identical to the pythonfmu FMU's.
- The same refusals, with the same messages; the same outputs in Initialization Mode.
- A host in C with an empty environment runs them (no Python anywhere), also built with ASan and UBSan;
  their binaries need the C library and libm only.
"""
import json
import math
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import read_model_description
from test_interop_c_host import HOST_SOURCE, host_arguments, rows_of
from test_rigid_body_robots import ROBOTS

from cdpr.robot import RigidBodyRobot, load_robot
from fmus.build import build_fmus, split_fmu_name
from fmus.native.build import MODELS, build_native_fmu
from fmus.native.declaration import read_model_description as model_description_bytes
from helpers.commands import cli
from helpers.native_drive import H, drive
from orchestrator import simulate
from orchestrator.build import build_robots
from orchestrator.errors import SimulationError
from orchestrator.loading import LoadedFMU

HOST = Path(__file__).parent / "helpers" / "fmu_call_host.py"
# what may differ between the two forms' model descriptions, and what the native one says there
MAY_DIFFER = {
    "fmiModelDescription": {"generationTool", "guid", "generationDateAndTime"},
    "CoSimulation": {"needsExecutionTool", "canHandleVariableCommunicationStepSize", "canInterpolateInputs",
                     "canBeInstantiatedOnlyOncePerProcess", "canGetAndSetFMUstate", "canSerializeFMUstate",
                     "canNotUseMemoryManagementFunctions"},
}
NATIVE_SAYS = {"needsExecutionTool": "false", "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true"}
# elements only the native one has: its C sources (an FMI 2.0 source-code FMU as well)
NATIVE_ONLY = {"CoSimulation": {"SourceFiles"}}
# pythonfmu can only say fmi2Fatal and fmi2Discard; the native form says fmi2Error for a refused call
NATIVE_STATUS = {"fatal": "error", "discard": "error", "ok": "ok"}
STEPS = 400

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc) on this machine")


def _pairs(built, native_built):
    """``(stem, pythonfmu FMU, native FMU)`` of every shipped FMU that has a native form."""
    return [(stem, built["fmus"][stem], path) for stem, path in sorted(native_built["native_fmus"].items())]


def test_every_native_model_of_every_shipped_robot_is_built(built, native_built):
    expected = {stem for stem in built["fmus"] if isinstance(load_robot(split_fmu_name(stem)[0]),
                                                             MODELS.get(split_fmu_name(stem)[1], ()))}
    assert set(native_built["native_fmus"]) == expected
    assert {split_fmu_name(stem)[1] for stem in expected} == set(MODELS)


# -- one declaration ----------------------------------------------------------------------------------

def _canonical(element, tag_path=""):
    """An element as comparable plain data, without the attributes :data:`MAY_DIFFER` allows to differ."""
    allowed = MAY_DIFFER.get(element.tag, set())
    attributes = {k: v for k, v in element.attrib.items() if k not in allowed}
    return (element.tag, sorted(attributes.items()), (element.text or "").strip(),
            [_canonical(child) for child in element if child.tag not in NATIVE_ONLY.get(element.tag, ())])


def test_model_descriptions_agree_but_for_what_may_differ(built, native_built):
    for stem, python, native in _pairs(built, native_built):
        ours = ElementTree.fromstring(model_description_bytes(native))
        theirs = ElementTree.fromstring(model_description_bytes(python))
        assert _canonical(ours) == _canonical(theirs), stem
        co_simulation = ours.find("CoSimulation").attrib
        assert {k: co_simulation[k] for k in NATIVE_SAYS} == NATIVE_SAYS, stem
        assert co_simulation["modelIdentifier"] == theirs.find("CoSimulation").get("modelIdentifier")
        assert ours.get("guid") != theirs.get("guid") and "native" in ours.get("generationTool")
        with zipfile.ZipFile(native) as archive:                  # every source file listed is in sources/
            listed = [f"sources/{f.get('name')}" for f in ours.find("CoSimulation/SourceFiles")]
            assert listed and set(listed) <= set(archive.namelist()) and "sources/variables.c" in listed, stem
        # fmpy reads the same variables, value references, causalities and start values
        a, b = read_model_description(str(native)), read_model_description(str(python))
        assert [(v.name, v.valueReference, v.causality, v.variability, v.initial, v.start, v.unit)
                for v in a.modelVariables] == [(v.name, v.valueReference, v.causality, v.variability, v.initial,
                                                v.start, v.unit) for v in b.modelVariables], stem


def test_the_comparison_sees_a_changed_variable(built, native_built):
    _, python, native = _pairs(built, native_built)[0]
    theirs = ElementTree.fromstring(model_description_bytes(python))
    theirs.find("ModelVariables")[0].set("causality", "input")
    assert _canonical(ElementTree.fromstring(model_description_bytes(native))) != _canonical(theirs)


def test_the_native_build_is_reproducible(built, native_built, tmp_path):
    stem, python, native = _pairs(built, native_built)[0]
    again = build_native_fmu(python, tmp_path / f"{stem}.fmu")
    assert again.read_bytes() == Path(native).read_bytes()


# -- the same numbers -------------------------------------------------------------------------------------

def _start(fmu):
    return {v.name: float(v.start) for v in read_model_description(str(fmu)).modelVariables
            if v.start is not None and v.type == "Real"}


def _inputs(fmu):
    """A deterministic input sequence for ``fmu``'s model about its start values: the torques (or forces)
    and every other input turn slowly around them, carriage motion is fed as a carriage moving at a
    constant acceleration."""
    description = read_model_description(str(fmu))
    start = _start(fmu)
    names = [v.name for v in description.modelVariables if v.causality == "input"]

    def inputs(k, outputs):
        t = k * H
        values = {}
        for i, name in enumerate(names):
            base = name.partition("[")[0]
            if base in ("tau", "F_c"):
                values[name] = start[name] + (0.05 + 0.01 * i) * math.sin((3.0 + i) * t) + 0.02 * (i % 3)
            elif base == "dF_c":
                values[name] = (0.05 + 0.01 * i) * (3.0 + i) * math.cos((3.0 + i) * t)
            elif base in ("x_c", "v_c", "a_c"):
                a = 0.02 * (1 if i % 2 else -1)
                values[name] = {"x_c": start[name] + 0.5 * a * t * t, "v_c": a * t, "a_c": a}[base]
            elif base == "t_c":
                values[name] = t
            else:
                values[name] = start[name] + (0.01 + 0.002 * i) * (1.0 + abs(start[name])) * math.sin((3.0 + i) * t)
        return values
    return inputs


def _cases(fmu):
    """The parameter sets a model's comparison runs with: its defaults, and each other path of its code
    (the hold off; the static start; rigid cables where the robot has fixed anchors and elastic ones)."""
    variables = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    cases = [{}]
    if "first_order_hold" in variables:
        cases.append({"first_order_hold": False})
    if "start_at_rest" in variables:
        cases.append({"start_at_rest": True})
    if "cable_model" in variables and variables["cable_model"].start == "elastic" and "x_c0[1]" not in variables:
        cases.append({"cable_model": "rigid"})
        if "start_at_rest" in variables:
            cases.append({"cable_model": "rigid", "start_at_rest": True})
    if "feedforward" in variables:
        cases += [{"feedforward": 1, "preload": False}, {"feedforward": 2, "T_f": 0.01}]
    if "Fv[1]" in variables and "tau_max" in variables:
        cases.append({"tau_max": float(variables["tau_max"].start) / 3.0})      # saturated: the nearest force
    if "shortfall" in variables and "waypoint_count" not in variables:   # a Bezier plan refuses such bounds
        cases.append({"T_max": float(variables["T_min"].start) + 0.5})           # infeasible: the shortfall
    if "tension_solver" in variables:
        low, high = float(variables["T_min"].start), float(variables["T_max"].start)
        cases += [{"tension_solver": "closed_form"}, {"tension_solver": "qp"},
                  {"tension_solver": "qp", "T_min": 0.4 * high},               # the active set holds cables at T_min
                  {"tension_solver": "qp", "T_max": low + 2.0}]                # saturated: the simplex's best effort
    return cases


# components both forms refuse to initialize with their defaults, with the same message: the Bezier plan
# of 6 cables over 3 carriages (its statics are not implemented; cdpr.statics says so)
REFUSED_ALIKE = {"six_BezierTrajectory"}


def _same_steps(python, native, name):
    """Drive both forms with the same inputs under every :func:`_cases`; assert every output of every step
    is bit-identical, and that the inputs moved the component (or, for :data:`REFUSED_ALIKE`, that both
    refuse the initialization with the same message)."""
    for k, parameters in enumerate(_cases(python)):
        if name in REFUSED_ALIKE:
            theirs = _initialization(python, parameters, f"python-{name}-{k}", False)
            assert theirs[1] and _initialization(native, parameters, f"native-{name}-{k}", False) == theirs
            continue
        names, theirs = drive(python, _inputs(python), parameters, STEPS, name=f"python-{name}-{k}")
        native_names, ours = drive(native, _inputs(python), parameters, STEPS, name=f"native-{name}-{k}")
        assert native_names == names
        assert np.ptp(theirs, axis=0).max() > 1e-4, (name, parameters)
        assert np.array_equal(ours, theirs), (name, parameters, np.abs(ours - theirs).max())


@pytest.mark.parametrize("model", MODELS)
def test_native_components_give_every_output_of_every_step_bit_for_bit(built, native_built, model):
    pairs = [pair for pair in _pairs(built, native_built) if split_fmu_name(pair[0])[1] == model]
    assert pairs
    for stem, python, native in pairs:
        _same_steps(python, native, stem)


def test_the_cases_reach_saturation_and_shortfall(built, native_built):
    """The comparison's cases run the distributions' saturated branches, in both forms alike."""
    for stem, output, case in (("paperA_NCGPC", "saturated", -1), ("paperA_CircleTrajectory", "shortfall", -1),
                               ("paperB_NCGPC", "saturated", -1), ("paperB_conventional_CTC", "saturated", -1)):
        python, native = built["fmus"][stem], native_built["native_fmus"][stem]
        parameters = _cases(python)[case]
        names, theirs = drive(python, _inputs(python), parameters, STEPS, name=f"python-reach-{stem}")
        _, ours = drive(native, _inputs(python), parameters, STEPS, name=f"native-reach-{stem}")
        assert theirs[:, names.index(output)].max() > 0.0 and np.array_equal(ours, theirs), stem


@pytest.mark.slow
def test_native_components_of_robots_from_files_bit_for_bit(tmp_path):
    """tests/test_rigid_body_robots.py's robots, every model they have natively: 8 rigid cables from fixed
    anchors (the least-norm statics, the rigid-cable dynamics), 6 elastic cables over 3 carriages."""
    models = [m for m, robots in MODELS.items() if RigidBodyRobot in robots]
    for name, text in ROBOTS.items():
        robot = tmp_path / f"{name}.toml"
        robot.write_text(text)
        for stem, python in build_fmus(tmp_path / "fmus", robot, [m for m in models if m != "CarriageDynamics"
                                                                  or name == "six"]).items():
            native = build_native_fmu(python, tmp_path / "native" / f"{stem}.fmu", platforms=["linux64"])
            _same_steps(python, native, stem)


# -- whole systems -----------------------------------------------------------------------------------------

def test_native_systems_are_the_shipped_systems_whose_components_all_exist_natively(native_built):
    from orchestrator.build import fmu_sources, shipped_systems
    expected = {name for name, (ssd, _) in shipped_systems().items()
                if all(Path(source).stem in native_built["native_fmus"] for source in fmu_sources(ssd))}
    assert set(native_built["native_ssps"]) == expected == set(shipped_systems())      # every one, now


def _forms(catalogue):
    """``{FMU or system: its forms}`` of a catalogue's rows."""
    rows = [[cell.strip(" `") for cell in line.strip("|").split("|")] for line in catalogue.splitlines()
            if line.startswith("| `")]
    return {row[0]: row[-1] for row in rows}


def test_the_catalogue_names_the_native_form_of_exactly_what_build_native_makes(built, native_built):
    from orchestrator.build import shipped_systems
    from orchestrator.docs import catalogue_markdown
    forms = _forms((built["fmus"]["paperA_NCGPC"].parent.parent / "catalogue.md").read_text())
    assert forms == dict.fromkeys([*native_built["native_fmus"], *native_built["native_ssps"]], "pythonfmu, native")
    # without a native PIDOffset for paper B, it and the systems that use it are pythonfmu only
    ssds = {name: ssd for name, (ssd, _) in shipped_systems().items()}
    forms = _forms(catalogue_markdown(built["fmus"], ssds, set(native_built["native_fmus"]) - {"paperB_PIDOffset"}))
    pythonfmu_only = {name for name, form in forms.items() if form == "pythonfmu"}
    assert pythonfmu_only == {"paperB_PIDOffset"} | {name for name in ssds if "paperB_PIDOffset.fmu" in
                                                     Path(ssds[name]).read_text()}
    assert "paperB_case1" in pythonfmu_only and "paperA_pid_circle" not in pythonfmu_only


def _same_results(python_ssp, native_ssp, scheme):
    """Run a system packed both ways; assert every column of the results is bit-identical, or that both
    stop at the same step of the same component, every step before bit-identical, and say why alike: the
    same message, but where a kernel found an RK4 stage out of the model's domain (docs/native.md: the
    native message names the state the step started from, pythonfmu's the stage). Returns the results
    (None when stopped)."""
    try:
        theirs, _ = simulate(python_ssp, scheme=scheme)
    except SimulationError as exc:
        with pytest.raises(SimulationError) as ours:
            simulate(native_ssp, scheme=scheme)
        (where, _, reason), (native_where, _, native_reason) = (str(exc).partition(" failed: "),
                                                                str(ours.value).partition(" failed: "))
        assert native_where == where and (native_reason == reason or native_reason.startswith("an RK4 stage from"))
        assert (ours.value.result is None) == (exc.result is None)              # None: refused at initialization
        for name in exc.result.dtype.names if exc.result is not None else ():
            assert np.array_equal(ours.value.result[name], exc.result[name]), (native_ssp, scheme, name)
        return None
    ours, _ = simulate(native_ssp, scheme=scheme)
    assert ours.dtype.names == theirs.dtype.names and len(ours) == len(theirs) > 100
    for name in theirs.dtype.names:
        assert np.array_equal(ours[name], theirs[name]), (native_ssp, scheme, name)
    return theirs


# paper A's three loops and paper B's Case I in the fast set, every shipped system in the slow one
FAST_SYSTEMS = ("paperA_ncgpc_circle", "paperA_ctc_circle", "paperA_pid_circle", "paperB_case1")


@pytest.mark.parametrize("scheme", ["ordered", "jacobi"])
def test_native_systems_give_the_pythonfmu_results_bit_for_bit(built, native_built, scheme):
    for system in FAST_SYSTEMS:
        theirs = _same_results(built["ssps"][system], native_built["native_ssps"][system], scheme)
        assert np.ptp(theirs["plant.x"]) > 0.1, system                 # the loop ran its path


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["ordered", "jacobi"])
def test_every_shipped_system_gives_the_pythonfmu_results_bit_for_bit(built, native_built, scheme):
    for system, ssp in sorted(native_built["native_ssps"].items()):
        assert _same_results(built["ssps"][system], ssp, scheme) is not None, system


@pytest.mark.slow
def test_systems_of_robots_from_files_give_the_pythonfmu_results(triangle, tmp_path):
    """``build --robot FILE --native`` for the tests' robots: a 3-cable point mass, 8 rigid cables, 6 elastic
    cables over 3 carriages (whose Bezier statics both forms refuse alike); every loop in both schemes."""
    files = [triangle]
    for name, text in ROBOTS.items():
        files.append(tmp_path / f"{name}.toml")
        files[-1].write_text(text)
    built = build_robots(files, tmp_path / "out", native=True)
    assert set(built["native_ssps"]) == set(built["ssps"]) and len(built["ssps"]) >= 8
    ran = 0
    for system, ssp in sorted(built["ssps"].items()):
        for scheme in ("ordered", "jacobi"):
            ran += _same_results(ssp, built["native_ssps"][system], scheme) is not None
    assert ran >= 8


def test_run_writes_the_same_results_csv_with_native_fmus(built, native_built, tmp_path):
    for form, ssp in (("python", built["ssps"]["paperA_ncgpc_circle"]),
                      ("native", native_built["native_ssps"]["paperA_ncgpc_circle"])):
        run = cli("run", ssp, "--scheme", "jacobi", "--no-plots", "--out", tmp_path / form)
        assert run.returncode == 0, run.stderr
    assert (tmp_path / "native" / "results.csv").read_bytes() == (tmp_path / "python" / "results.csv").read_bytes()


# -- refusals -------------------------------------------------------------------------------------------

def _call_host(fmu, mode="hostile"):
    run = subprocess.run([sys.executable, str(HOST), str(fmu), mode], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


@pytest.mark.slow
def test_hostile_calls_are_refused_with_the_pythonfmu_messages(built, native_built):
    """tests/test_robustness_fmu_calls.py's bad calls on both forms: the same reasons, call for call; the
    native form answers fmi2Error where pythonfmu can only say fmi2Fatal or fmi2Discard, and an instance
    that refused a call stays usable (its values unchanged), so the calls after it are made."""
    for stem, python, native in _pairs(built, native_built):
        theirs, ours = _call_host(python), _call_host(native)
        assert ours["survived"] and ours["good"] == _call_host(native, "clean")["good"], stem
        for scenario, calls in theirs["calls"].items():
            for call, result in calls.items():
                if not isinstance(result, dict) or result["status"].startswith("not called"):
                    continue
                mine = ours["calls"][scenario][call]
                assert mine["reason"] == result["reason"], (stem, scenario, call)
                assert mine["status"] == NATIVE_STATUS[result["status"]], (stem, scenario, call)
        steps = [c.get("doStep") for c in ours["calls"].values() if "doStep" in c]
        assert all(s["status"] in ("ok", "error") for s in steps), stem


def _initialization(fmu, parameters, name, read):
    """After ``parameters`` are set in Initialization Mode: the Real outputs read there (``read``), else
    the exitInitializationMode; returns ``(values or None, the instance's own last message or None)``."""
    unit = LoadedFMU(name, fmu)
    unit.instantiate()
    slave = unit.slave
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    setters = {"Real": slave.setReal, "Integer": slave.setInteger, "Boolean": slave.setBoolean,
               "String": slave.setString}
    for key, value in parameters.items():
        setters[unit.variables[key].type]([unit.variables[key].valueReference], [value])
    outputs = [v.valueReference for v in unit.variables.values() if v.causality == "output" and v.type == "Real"]
    values = None
    try:
        values = list(slave.getReal(outputs)) if read else slave.exitInitializationMode()
    except Exception:       # fmpy's FMICallException: the reason is the instance's message
        unit.failed = True
    ours = [m.removeprefix(f"{name}: ") for m in unit.messages if m.startswith(f"{name}: ")]
    return values, ours[-1] if ours else None


def _refusing_parameters(fmu):
    """Parameter values the component must refuse at initialization: each bounded parameter at its
    minimum (refused if the minimum is exclusive) and one below it, NaN, every Integer parameter at -1
    and every String one at a value no component allows; and none."""
    variables = read_model_description(str(fmu)).modelVariables
    bounded = [v for v in variables if v.causality == "parameter" and v.type == "Real" and v.min is not None]
    cases = [{v.name: float(v.min)} for v in bounded] + [{v.name: float(v.min) - 1.0} for v in bounded[:3]]
    cases += [{v.name: -1} for v in variables if v.causality == "parameter" and v.type == "Integer"]
    cases += [{v.name: "?"} for v in variables if v.causality == "parameter" and v.type == "String"]
    names = {v.name for v in variables}
    if "waypoint_count" in names:       # a waypoint outside the workspace, a path too fast, too many waypoints
        cases += [{"waypoint_x[2]": 10.0}, {"duration[1]": 0.02}, {"waypoint_count": 9}, {"samples": 1},
                  {"waypoint_count": 3, "waypoint_y[3]": -10.0}]
    return [*cases, {bounded[-1].name: math.nan}, {}]


@pytest.mark.slow
def test_parameters_are_checked_with_the_same_messages_and_outputs_in_initialization_mode(built, native_built):
    refused = 0
    for stem, python, native in _pairs(built, native_built):
        for k, parameters in enumerate(_refusing_parameters(python)):
            for read in (False, True):
                theirs = _initialization(python, parameters, f"python-{stem}-{k}-{read}", read)
                ours = _initialization(native, parameters, f"native-{stem}-{k}-{read}", read)
                assert ours == theirs, (stem, parameters, read)
            refused += theirs[1] is not None
    assert refused


def _steps(unit, inputs, outputs, first, count):
    """``count`` steps from step ``first`` with ``inputs(k, {})`` set before each; the outputs after each."""
    rows = []
    for k in range(first, first + count):
        for name, value in inputs(k, {}).items():
            unit.slave.setReal([unit.variables[name].valueReference], [value])
        unit.slave.doStep(k * H, H)
        rows.append(unit.slave.getReal(outputs))
    return rows


def test_fmu_state_restores_and_serializes_to_the_same_steps(native_built):
    for stem, native in sorted(native_built["native_fmus"].items()):
        unit = LoadedFMU(f"state-{stem}", native)
        unit.instantiate()
        slave, inputs = unit.slave, _inputs(native)
        outputs = [v.valueReference for v in unit.variables.values() if v.causality == "output" and v.type == "Real"]
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()

        _steps(unit, inputs, outputs, 0, 50)
        saved = slave.getFMUstate()
        serialized = slave.serializeFMUstate(saved)
        first = _steps(unit, inputs, outputs, 50, 50)
        slave.setFMUstate(saved)
        assert _steps(unit, inputs, outputs, 50, 50) == first, stem
        restored = slave.deSerializeFMUstate(serialized)
        slave.setFMUstate(restored)
        assert _steps(unit, inputs, outputs, 50, 50) == first, stem
        slave.freeFMUstate(saved)
        slave.freeFMUstate(restored)
        unit.close()


# -- hosts with nothing installed --------------------------------------------------------------------------

def test_binaries_need_only_the_c_library_and_libm(native_built, tmp_path):
    if shutil.which("ldd") is None:
        pytest.skip("no ldd")
    for stem, native in native_built["native_fmus"].items():
        folder = tmp_path / stem
        shutil.unpack_archive(native, folder, "zip")
        binary = next((folder / "binaries" / "linux64").glob("*.so"))
        libraries = re.findall(r"^\s*(\S+)", subprocess.run(["ldd", str(binary)], capture_output=True,
                                                            text=True, check=True).stdout, re.M)
        names = {Path(name).name.split(".so")[0] for name in libraries}
        assert names <= {"linux-vdso", "libc", "libm", "ld-linux-x86-64"}, (stem, libraries)
        assert {"libc", "libm"} <= names


def _host(tmp_path, flags=()):
    tmp_path.mkdir(parents=True, exist_ok=True)
    binary = tmp_path / "host"
    subprocess.run(["cc", "-Wall", "-Wextra", "-Werror", "-O1", *flags, "-o", str(binary),
                    str(HOST_SOURCE), "-ldl"], check=True)
    return binary


def _held(fmu):
    """Start values for a C host run: the inputs :func:`_inputs` gives after 0.3 s, then held."""
    return _inputs(fmu)(300, {})


def _host_run(host, fmu, tmp_path, environment=("env", "-i"), cycles=2, steps=200, parameters=None):
    """The C host on ``fmu`` under ``environment`` (default: an empty one), the inputs :func:`_held` and
    ``parameters`` (Real or Boolean) set; returns the run, its rows and the outputs' names."""
    outputs = [v.name for v in read_model_description(str(fmu)).modelVariables
               if v.causality == "output" and v.type == "Real"]
    arguments = host_arguments(fmu, tmp_path, _held(fmu) | (parameters or {}), outputs, steps)
    done = subprocess.run([*environment, str(host), "--cycles", str(cycles), *arguments], capture_output=True,
                          text=True, timeout=300)
    return done, rows_of(done), outputs


@needs_cc
@pytest.mark.interop
def test_a_c_host_with_an_empty_environment_runs_every_native_fmu(native_built, tmp_path):
    host = _host(tmp_path)
    for stem, native in sorted(native_built["native_fmus"].items()):
        done, rows, outputs = _host_run(host, native, tmp_path / stem)
        assert done.returncode == 0, (stem, done.stderr)
        first, second = rows[rows[:, 0] == 1, 1:], rows[rows[:, 0] == 2, 1:]
        assert np.array_equal(first, second), stem               # a fresh instance after dlclose and dlopen
        assert re.findall(r"cycle \d: ([a-z ]+)", done.stderr) == ["unloaded"] * 2, done.stderr
        # the same numbers as fmpy gives with the same inputs held
        held = _held(native)
        names, fmpy_rows = drive(native, lambda k, out, held=held: held, held, 200, name=f"host-{stem}")
        reals = [names.index(name) for name in outputs]
        assert np.array_equal(first[:, 1:], fmpy_rows[:, reals]), stem


# parameters for the sanitized runs beyond the defaults: the static start's ports, a saturated rigid-body law
SANITIZED = {"paperB_RigidBodyCDPR": {"start_at_rest": True},
             "paperB_conventional_RigidBodyCDPR": {"start_at_rest": True},
             "paperB_NCGPC": {"T_max": 12.0}}


@needs_cc
@pytest.mark.interop
@pytest.mark.slow
def test_native_fmus_under_address_and_undefined_behaviour_sanitizers(built, native_built, tmp_path):
    """The C host and every native FMU built with -fsanitize=address,undefined: whole life cycles, every
    allocation freed (LeakSanitizer), no undefined behaviour, the same numbers as the plain build."""
    flags = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all")
    host, plain_host = _host(tmp_path, flags), _host(tmp_path / "plain")
    environment = ("env", "-i", "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1",
                   "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
    for stem, plain in sorted(native_built["native_fmus"].items()):
        parameters = SANITIZED.get(stem, {})
        sanitized = build_native_fmu(built["fmus"][stem], tmp_path / "sanitized" / f"{stem}.fmu", flags=flags,
                                     platforms=["linux64"])
        done, rows, _ = _host_run(host, sanitized, tmp_path / "run-sanitized" / stem, environment,
                                  parameters=parameters)
        assert done.returncode == 0, (stem, done.stderr)
        binary = next((tmp_path / "run-sanitized" / stem).glob("*/binaries/linux64/*.so"))
        linked = subprocess.run(["ldd", str(binary)], capture_output=True, text=True).stdout
        assert "libasan" in linked and "libubsan" in linked, linked         # it was the sanitized build that ran
        assert "runtime error" not in done.stderr and "Sanitizer" not in done.stderr, done.stderr
        _, plain_rows, _ = _host_run(plain_host, plain, tmp_path / "run-plain" / stem, parameters=parameters)
        assert np.array_equal(rows, plain_rows), stem


# -- build --native ----------------------------------------------------------------------------------------

@pytest.mark.slow
def test_build_native_writes_native_fmus_for_a_robot_file(triangle, tmp_path):
    out = tmp_path / "out"
    run = cli("build", "--robot", triangle, "--native", "--out", out)
    assert run.returncode == 0, run.stderr
    native = out / "native" / "fmus" / "triangle_PointMassCDPR.fmu"
    assert "native fmu triangle_PointMassCDPR" in run.stdout and native.is_file()
    python = out / "fmus" / "triangle_PointMassCDPR.fmu"
    assert len([v for v in read_model_description(str(native)).modelVariables if v.name.startswith("tau[")]) == 3
    _, theirs = drive(python, _inputs(python), {}, STEPS, name="triangle-python")
    _, ours = drive(native, _inputs(python), {}, STEPS, name="triangle-native")
    assert np.ptp(theirs, axis=0).max() > 1e-4 and np.array_equal(ours, theirs)
