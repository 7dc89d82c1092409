"""Bad input gives one clear message naming the culprit, a non-zero exit, and keeps what was computed."""
import json
import math
import re
import shutil
import zipfile

import numpy as np
import pytest

from helpers.commands import cli
from orchestrator import SimulationError, SSPError, simulate
from orchestrator.results import read_csv


@pytest.fixture
def ssp_folder(ncgpc_ssp, tmp_path):
    """The NCGPC system unpacked into a folder a test may edit."""
    folder = tmp_path / "system"
    with zipfile.ZipFile(ncgpc_ssp) as archive:
        archive.extractall(folder)
    return folder


def _edit_ssd(folder, old, new):
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    assert old in text
    ssd.write_text(text.replace(old, new, 1))
    return ssd


def _line_of(path, fragment):
    return next(i for i, line in enumerate(path.read_text().splitlines(), start=1) if fragment in line)


def test_malformed_ssd_names_file_and_line(ssp_folder, tmp_path):
    line = _line_of(ssp_folder / "SystemStructure.ssd", "</ssd:Connectors>")
    ssd = _edit_ssd(ssp_folder, "</ssd:Connectors>", "</ssd:Connector>")
    run = cli("run", ssp_folder, "--out", tmp_path / "out")
    assert run.returncode == 1
    assert f"error: {ssd}:{line}: malformed XML" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr


def test_ssd_breaking_the_schema_names_file_and_line(ssp_folder, no_fmu_stepped):
    ssd = _edit_ssd(ssp_folder, 'kind="output"', 'kind="sideways"')
    with pytest.raises(SSPError, match=rf"{re.escape(str(ssd))}:\d+: does not follow the SSP 1.0 schema"):
        simulate(ssp_folder)


def test_inline_parameter_value_that_is_not_a_number_names_file_and_line(ssp_folder, no_fmu_stepped):
    ssd = ssp_folder / "SystemStructure.ssd"
    text = ssd.read_text()
    assert text.count('<ssv:Real value="0.01" unit="s"/>') == 1
    ssd.write_text(text.replace('<ssv:Real value="0.01" unit="s"/>', '<ssv:Real value="0.>01" unit="s"/>'))
    line = 1 + ssd.read_text()[:ssd.read_text().index("0.>01")].count("\n")
    with pytest.raises(SSPError,
                       match=rf"SystemStructure.ssd:{line}: parameter 'horizon': '0.>01' is not a Real value$"):
        simulate(ssp_folder)


def test_connection_to_a_missing_connector_names_it(ssp_folder, tmp_path):
    ssd = _edit_ssd(ssp_folder, 'endElement="controller" endConnector="vx"',
                    'endElement="controller" endConnector="vxx"')
    line = _line_of(ssd, 'endConnector="vxx"')
    run = cli("run", ssp_folder, "--out", tmp_path / "out")
    assert run.returncode == 1
    assert f"{ssd}:{line}: connection to controller.vxx: paperA_NCGPC.fmu has no variable 'vxx'" in run.stderr
    assert not (tmp_path / "out").exists()   # nothing was stepped


def test_connector_the_fmu_does_not_have_is_refused(ssp_folder, no_fmu_stepped):
    _edit_ssd(ssp_folder, '<ssd:Connector name="ax_ref" kind="output">',
              '<ssd:Connector name="jerk_ref" kind="output">')
    with pytest.raises(SSPError, match=re.escape(
            "component 'trajectory': connector 'jerk_ref' is not a variable of paperA_CircleTrajectory.fmu")):
        simulate(ssp_folder)


def test_two_outputs_driving_one_input_are_refused(ssp_folder, no_fmu_stepped):
    _edit_ssd(ssp_folder, 'startElement="plant" startConnector="vx" endElement="controller" endConnector="vx"',
              'startElement="plant" startConnector="vy" endElement="controller" endConnector="vx"/>\n'
              '      <ssd:Connection startElement="plant" startConnector="vx" endElement="controller" '
              'endConnector="vx"')
    with pytest.raises(SSPError, match=r"input controller.vx is driven twice \(plant.vy and plant.vx\)"):
        simulate(ssp_folder)


def test_connection_between_units_is_refused(ssp_folder, no_fmu_stepped):
    _edit_ssd(ssp_folder, 'startElement="plant" startConnector="vx" endElement="controller" endConnector="vx"',
              'startElement="plant" startConnector="x" endElement="controller" endConnector="vx"')
    with pytest.raises(SSPError, match=r"plant.x -> controller.vx joins unit 'm' to unit 'm/s'"):
        simulate(ssp_folder)


@pytest.mark.parametrize("scheme", ["ordered", "jacobi"])
def test_algebraic_loop_is_refused_by_the_master_and_the_export_alike_naming_its_variables(
        built, tmp_path, scheme, no_fmu_stepped):
    folder = tmp_path / "system"
    with zipfile.ZipFile(built["ssps"]["paperB_case1"]) as archive:
        archive.extractall(folder)
    # the PID's torque feeds through from its tension reference, the plant's tensions from its torques
    ssd = _edit_ssd(folder, 'startElement="trajectory" startConnector="T_ref[1]"',
                    'startElement="plant" startConnector="T[1]"')
    message = (f"{ssd}: algebraic loop plant.tau[1] -> plant.T[1] -> controller.T_ref[1] -> controller.tau[1] -> "
               f"plant.tau[1]: each output depends directly on the input before it, so no input can be set first")
    with pytest.raises(SSPError, match=f"^{re.escape(message)}$"):
        simulate(folder, stop_time=0.01, scheme=scheme)
    run = cli("export", folder, "--out", tmp_path / "loop.fmu")
    assert run.returncode == 1 and run.stderr == f"error: {message}\n"
    assert not (tmp_path / "loop.fmu").exists()


def test_missing_source_in_the_archive_is_named(ssp_folder, no_fmu_stepped):
    (ssp_folder / "resources" / "paperA_NCGPC.fmu").unlink()
    with pytest.raises(SSPError,
                       match=r"component 'controller': source 'resources/paperA_NCGPC.fmu' is not in the SSP"):
        simulate(ssp_folder)


# (old text, new text, the fragment of the new text whose line is named, the file edited, message):
# every refusal names the file, the line of the element and the variable, before any FMU exists
MEANING = {
    "inline binding to an output": (
        '<ssv:Parameter name="horizon">', '<ssv:Parameter name="tau[1]">', 'name="tau[1]">', "SystemStructure.ssd",
        "controller.tau[1] is not a parameter (its causality is output)"),
    "inline binding to no variable": (
        '<ssv:Parameter name="horizon">', '<ssv:Parameter name="horizon_s">', 'name="horizon_s"', "SystemStructure.ssd",
        "controller.horizon_s is not a variable of paperA_NCGPC.fmu"),
    "bound .ssv naming no variable": (
        '<ssv:Parameter name="m">', '<ssv:Parameter name="mass">', 'name="mass"', "resources/paperA_plant_nominal.ssv",
        "plant.mass is not a variable of paperA_PointMassCDPR.fmu"),
    "value of another type": (
        '<ssv:Real value="0.01" unit="s"/>', '<ssv:String value="0.01"/>', "ssv:String", "SystemStructure.ssd",
        "controller.horizon is a Real, the value given is a String"),
    "value in another unit": (
        '<ssv:Real value="0.01" unit="s"/>', '<ssv:Real value="0.01" unit="m"/>', 'value="0.01" unit="m"',
        "SystemStructure.ssd",
        "controller.horizon is in s, the value given is in m"),
    "Boolean output into a Real input": (
        'startElement="controller" startConnector="tau[1]"', 'startElement="controller" startConnector="saturated"',
        'startConnector="saturated"', "SystemStructure.ssd",
        "connection controller.saturated -> plant.tau[1] joins a Boolean to a Real"),
    "connector declared of another type": (
        '<ssd:Connector name="vx" kind="output"><ssc:Real unit="m/s"/>',
        '<ssd:Connector name="vx" kind="output"><ssc:Boolean/>',
        '<ssd:Connector name="vx" kind="output"><ssc:Boolean/>', "SystemStructure.ssd",
        "connector plant.vx is declared Boolean but the FMU has it as Real"),
    "connector declared in another unit": (
        '<ssd:Connector name="vx" kind="output"><ssc:Real unit="m/s"/>',
        '<ssd:Connector name="vx" kind="output"><ssc:Real unit="m"/>',
        '<ssd:Connector name="vx" kind="output"><ssc:Real unit="m"/>', "SystemStructure.ssd",
        "connector plant.vx is declared in m but the FMU has it in m/s"),
    "source outside the SSP": (
        'source="resources/paperA_CircleTrajectory.fmu"', 'source="../CircleTrajectory.fmu"', "../CircleTrajectory.fmu",
        "SystemStructure.ssd", "component 'trajectory': source '../CircleTrajectory.fmu' is not in the SSP"),
    "parameter set outside the SSP": (
        'source="resources/paperA_plant_nominal.ssv"', 'source="../paperA_plant_nominal.ssv"',
        "../paperA_plant_nominal",
        "SystemStructure.ssd", "parameter set '../paperA_plant_nominal.ssv' is not in the SSP"),
    "transformation on a connection": (
        'endElement="plant" endConnector="tau[1]"/>', 'endElement="plant" endConnector="tau[1]">'
        '<ssc:LinearTransformation factor="2"/></ssd:Connection>', "LinearTransformation", "SystemStructure.ssd",
        "connection controller.tau[1] -> plant.tau[1]: LinearTransformation is not supported"),
    "transformation in a parameter mapping": (
        '<ssd:ParameterBinding source="resources/paperA_plant_nominal.ssv"/>',
        '<ssd:ParameterBinding source="resources/paperA_plant_nominal.ssv"><ssd:ParameterMapping>'
        '<ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" version="1.0">'
        '<ssm:MappingEntry source="m" target="m"><ssc:LinearTransformation factor="2"/></ssm:MappingEntry>'
        '</ssm:ParameterMapping></ssd:ParameterMapping></ssd:ParameterBinding>', "LinearTransformation factor",
        "SystemStructure.ssd", "mapping entry m -> m: LinearTransformation is not supported"),
    "parameter mapping outside the SSP": (
        '<ssd:ParameterBinding source="resources/paperA_plant_nominal.ssv"/>',
        '<ssd:ParameterBinding source="resources/paperA_plant_nominal.ssv"><ssd:ParameterMapping source="../m.ssm"/>'
        '</ssd:ParameterBinding>', 'source="../m.ssm"', "SystemStructure.ssd",
        "parameter mapping '../m.ssm' is not in the SSP"),
    "sub-system element": (
        "<ssd:Elements>", '<ssd:Elements><ssd:System name="inner"/>', "<ssd:Elements>", "SystemStructure.ssd",
        "System 'inner': only FMU components are supported as elements"),
    "infinite stop time": (
        'stopTime="1"', 'stopTime="INF"', 'stopTime="INF"', "SystemStructure.ssd",
        "DefaultExperiment stopTime='INF' is not a finite number of seconds"),
    "step size that is no number": (
        'baseStepSize="0.001"', 'baseStepSize="fast"', 'baseStepSize="fast"', "SystemStructure.ssd",
        "FixedStepAlgorithm baseStepSize='fast' is not a finite number of seconds"),
}


@pytest.mark.parametrize("case", MEANING)
def test_meaningless_system_is_refused_before_any_fmu_exists(ssp_folder, case, no_fmu_stepped):
    old, new, fragment, name, message = MEANING[case]
    path = ssp_folder / name
    # the outside copies exist, so that only their place is refused
    shutil.copy(ssp_folder / "resources" / "paperA_CircleTrajectory.fmu", ssp_folder.parent)
    shutil.copy(ssp_folder / "resources" / "paperA_plant_nominal.ssv", ssp_folder.parent)
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(SSPError) as info:
        simulate(ssp_folder, stop_time=0.01)
    assert str(info.value) == f"{path}:{_line_of(path, fragment)}: {message}"


def test_meaningless_system_exits_non_zero_with_one_message_and_no_results(ssp_folder, tmp_path):
    ssd = _edit_ssd(ssp_folder, '<ssv:Parameter name="horizon">', '<ssv:Parameter name="vx">')
    run = cli("run", ssp_folder, "--out", tmp_path / "out")
    assert run.returncode == 1 and "Traceback" not in run.stderr
    line = _line_of(ssd, '<ssv:Parameter name="vx">')
    assert run.stderr == f"error: {ssd}:{line}: controller.vx is not a parameter (its causality is input)\n"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("arguments, message", [
    (["--stop-time", "inf"], "stop time inf s after start time 0.0 s, all finite"),
    (["--step", "nan"], "step nan s must be > 0"),
    (["--stop-time", "1e9"], "1000000000000 steps of 51 columns need 3.8e+05 GiB for the results, more than the "
                             "limit of 4 GiB"),
])
def test_run_that_cannot_be_held_is_refused_before_it_starts(ncgpc_ssp, tmp_path, arguments, message):
    run = cli("run", ncgpc_ssp, *arguments, "--out", tmp_path / "out")
    assert run.returncode == 1 and "Traceback" not in run.stderr
    assert message in run.stderr, run.stderr
    assert not (tmp_path / "out").exists()


def test_unconnected_input_is_a_warning_naming_its_start_value(ssp_folder, tmp_path):
    _edit_ssd(ssp_folder, '<ssd:Connection startElement="trajectory" startConnector="ax_ref" '
                          'endElement="controller" endConnector="ax_ref"/>', "")
    run = cli("run", ssp_folder, "--stop-time", "0.3", "--no-plots", "--out", tmp_path / "out")
    assert run.returncode == 0, run.stderr
    assert "warning: input controller.ax_ref is not connected; it keeps its start value 0" in run.stderr
    # without the acceleration feed-forward the tracking error grows well past the connected loop's
    error = json.loads((tmp_path / "out" / "metrics.json").read_text())["tracking_error"]["x"]["max_abs"]
    assert error > 1e-5


@pytest.mark.parametrize("setting, reason", [
    ("plant.m=-1", "plant (paperA_PointMassCDPR.fmu): initialization refused: parameter m = -1 kg must be > 0"),
    ("controller.horizon=0",
     "controller (paperA_NCGPC.fmu): initialization refused: parameter horizon = 0 s must be > 0"),
    ("plant.J[2]=0", "parameter J[2] = 0 kg.m2 must be > 0"),
    ("controller.tau_max=0", "tau_min = 0.01 N.m must be below tau_max = 0 N.m"),
    ("controller.rho=3", "rho = 3 is not the relative degree of the plant"),
])
def test_unphysical_parameter_is_refused_by_the_fmu_with_its_reason(ncgpc_ssp, tmp_path, setting, reason):
    run = cli("run", ncgpc_ssp, "--set", setting, "--out", tmp_path / "out")
    assert run.returncode == 1
    assert reason in run.stderr, run.stderr
    assert "Traceback" not in run.stderr


@pytest.mark.parametrize("setting, message", [
    ("plant.mass=1", "plant.mass is not a variable of paperA_PointMassCDPR.fmu"),
    ("plant.x=1", "plant.x is not a parameter (its causality is output)"),
    ("robot.m=1", "'robot.m' does not name a component of system 'paperA_ncgpc_circle'"),
    ("plant.m", "--set 'plant.m': expected COMPONENT.VARIABLE=VALUE"),
])
def test_override_of_something_that_is_not_a_parameter_is_refused(ncgpc_ssp, tmp_path, setting, message):
    run = cli("run", ncgpc_ssp, "--set", setting, "--out", tmp_path / "out")
    assert run.returncode == 1 and message in run.stderr, run.stderr


def test_end_effector_on_an_anchor_is_refused_at_initialization(ncgpc_ssp):
    with pytest.raises(SimulationError,
                       match=r"plant .*initialization refused: end-effector at \(-0.325, -0.325\) m is on anchor"):
        simulate(ncgpc_ssp, overrides={"plant.x0": -0.325, "plant.y0": -0.325})


def test_overflowing_reference_stops_the_run_and_keeps_every_step(ncgpc_ssp, tmp_path):
    out = tmp_path / "out"
    run = cli("run", ncgpc_ssp, "--set", "trajectory.angular_acceleration=1e200", "--scheme", "jacobi",
              "--no-plots", "--out", out)
    assert run.returncode == 1
    # refused where the controller reads it, or (with the base's proposed input check) where it is set
    match = re.search(r"controller \(paperA_NCGPC.fmu\): (?:outputs|setReal) at t = ([0-9.e-]+) s (?:could not be "
                      r"evaluated|refused): input ax_ref = inf is not finite", run.stderr)
    assert match, run.stderr
    kept = read_csv(out / "results.csv")
    assert kept["time"][-1] < float(match.group(1)) and len(kept) >= 1
    summary = json.loads((out / "metrics.json").read_text())
    assert summary["status"] == "failed" and "ax_ref = inf" in summary["error"]


def test_non_finite_output_stops_the_run_naming_variable_and_time(built, tmp_path):
    # a system of the trajectory alone, whose x_ref overflows to inf once sin(a) > 0.76; the rigid body's
    # circle, which has no joint references (on a point mass alpha_ref = -L/r would overflow first, at t = 0)
    folder = tmp_path / "alone"
    (folder / "resources").mkdir(parents=True)
    shutil.copy(built["fmus"]["paperB_CircleTrajectory"], folder / "resources")
    (folder / "SystemStructure.ssd").write_text("""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="alone"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="alone">
    <ssd:Elements>
      <ssd:Component name="trajectory" source="resources/paperB_CircleTrajectory.fmu"/>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
""")
    with pytest.raises(SimulationError, match=r"trajectory.x_ref = inf at t = 0.2\d+ s") as info:
        simulate(folder, overrides={"trajectory.radius": 1e306, "trajectory.centre_x": 1.79e308,
                                    "trajectory.start_angle": 0.0, "trajectory.angular_acceleration": 8 * math.pi})
    kept = info.value.result
    assert np.all(np.isfinite(kept["trajectory.x_ref"]))
    t_bad = float(re.search(r"at t = ([0-9.]+) s", str(info.value)).group(1))
    assert kept["time"][-1] == pytest.approx(t_bad - 0.001)


def test_corrupt_archive_is_named(tmp_path):
    bad = tmp_path / "broken.ssp"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(SSPError, match=rf"{re.escape(str(bad))}: not a zip archive"):
        simulate(bad)


def test_archive_entry_leaving_the_folder_is_refused(tmp_path):
    bad = tmp_path / "evil.ssp"
    with zipfile.ZipFile(bad, "w") as archive:
        archive.writestr("../outside.txt", "x")
    with pytest.raises(SSPError, match=r"entry '../outside.txt' would leave the archive folder"):
        simulate(bad)
    assert not (tmp_path / "outside.txt").exists()
