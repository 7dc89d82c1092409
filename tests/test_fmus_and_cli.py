"""What users import: the built FMUs' model descriptions, and the command line on them."""
import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import cdpr
from fmus.build import COMPONENTS, split_fmu_name
from helpers.commands import cli
from helpers.paper_fmus import paper_fmu
from orchestrator import SSPError, docs, simulate
from orchestrator.build import fmu_sources
from orchestrator.catalogue import ssp_names
from orchestrator.docs import update_catalogue
from orchestrator.results import read_csv
from ssp import SOURCES


def test_every_fmu_passes_fmpy_validation(built):
    assert set(built["fmus"]) >= {paper_fmu(model) for model in COMPONENTS}
    for name, path in built["fmus"].items():
        assert validate_fmu(str(path)) == [], name


def test_every_real_variable_has_a_defined_unit_and_a_description(built):
    for name, path in built["fmus"].items():
        md = read_model_description(str(path))
        defined = {u.name for u in md.unitDefinitions}
        assert md.description and md.defaultExperiment.stepSize == "0.001", name
        for v in md.modelVariables:
            assert v.description, f"{name}.{v.name}"
            if v.type == "Real":
                assert v.unit in defined, f"{name}.{v.name} has unit {v.unit!r}"


def _dependencies(path):
    md = read_model_description(str(path))
    return {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}


def test_output_dependencies_state_the_real_feedthrough(built):
    plant = _dependencies(built["fmus"]["paperA_PointMassCDPR"])
    assert plant["x"] == [] and plant["L[3]"] == []
    assert plant["T[1]"] == ["tau[1]", "tau[2]", "tau[3]", "tau[4]"]
    controller = _dependencies(built["fmus"]["paperA_NCGPC"])
    assert controller["tau[1]"] == sorted(["x", "y", "vx", "vy", "x_ref", "y_ref", "vx_ref", "vy_ref",
                                           "ax_ref", "ay_ref"])
    assert all(deps == [] for deps in _dependencies(built["fmus"]["paperA_CircleTrajectory"]).values())


def test_ncgpc_and_ctc_share_one_port_list(built):
    def ports(path):
        return [(v.name, v.causality, v.unit) for v in read_model_description(str(path)).modelVariables
                if v.causality in ("input", "output")]
    assert ports(built["fmus"]["paperA_NCGPC"]) == ports(built["fmus"]["paperA_CTC"])


def test_parameter_bounds_are_declared(built):
    md = read_model_description(str(built["fmus"]["paperA_PointMassCDPR"]))
    m = next(v for v in md.modelVariables if v.name == "m")
    assert (m.causality, m.variability, float(m.min), m.unit) == ("parameter", "fixed", 0.0, "kg")


def test_validate_command_accepts_everything_built(built):
    paths = list(built["fmus"].values()) + list(built["ssps"].values())
    run = cli("validate", *paths)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.count("valid ") == len(paths)


def test_validate_command_fails_on_a_broken_file(built, tmp_path):
    broken = tmp_path / "broken.ssp"
    broken.write_text("not an archive")
    run = cli("validate", built["fmus"]["paperA_NCGPC"], broken)
    assert run.returncode == 1
    assert f"INVALID  {broken}" in run.stdout and "not a zip archive" in run.stdout


def test_run_command_writes_results_metrics_and_plots(ncgpc_ssp, tmp_path):
    out = tmp_path / "run"
    run = cli("run", ncgpc_ssp, "--stop-time", "0.8", "--scheme", "jacobi", "--window", "0.5:0.8", "--out", out)
    assert run.returncode == 0, run.stderr
    assert set(json.loads((out / "metrics.json").read_text())["tracking_error"]["x"]["intervals"]) == {"0.5-0.8"}
    result = read_csv(out / "results.csv")
    summary = json.loads((out / "metrics.json").read_text())
    assert len(result) == 801 and result["time"][-1] == pytest.approx(0.8)
    assert result.dtype.names[0] == "time" and "plant.T[4]" in result.dtype.names
    error = result["trajectory.x_ref"] - result["plant.x"]
    window = (result["time"] >= 0.5 - 1e-12) & (result["time"] <= 0.8 + 1e-12)
    assert summary["tracking_error"]["x"]["rms"] == pytest.approx(math.sqrt(np.mean(error ** 2)), rel=1e-12)
    assert summary["tracking_error"]["x"]["intervals"]["0.5-0.8"]["max_abs"] == pytest.approx(
        np.max(np.abs(error[window])), rel=1e-12)
    assert summary["scheme"] == "jacobi" and summary["step"] == 0.001 and summary["status"] == "completed"
    tensions = np.concatenate([result[f"plant.T[{i}]"] for i in range(1, 5)])
    assert summary["tension"]["min"] == pytest.approx(tensions.min())
    assert summary["first_saturation_time"] == pytest.approx(0.669, abs=0.002)
    for plot in ("path.png", "errors.png", "torques.png", "tensions.png"):
        assert (out / plot).stat().st_size > 10_000, plot
    line = next(n for n in run.stdout.splitlines() if n.strip().startswith("0.5-0.8 s"))
    assert f"max {summary['tracking_error']['x']['intervals']['0.5-0.8']['max_abs']:.3e} m" in line


@pytest.mark.parametrize("window", ["0.8:0.5", "0.5", "a:b"])
def test_run_refuses_a_window_that_is_not_start_before_stop(ncgpc_ssp, tmp_path, window):
    run = cli("run", ncgpc_ssp, "--window", window, "--out", tmp_path / "w")
    assert run.returncode == 1 and run.stderr.strip() == (
        f"error: --window {window!r}: expected START:STOP in s with START < STOP")
    assert not (tmp_path / "w").exists()


def test_csv_is_byte_identical_across_runs(ncgpc_ssp, tmp_path):
    for name in ("a", "b"):
        assert cli("run", ncgpc_ssp, "--stop-time", "0.2", "--no-plots", "--out", tmp_path / name).returncode == 0
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()


def test_ssv_override_from_inside_the_archive_and_set_are_applied(ncgpc_ssp, tmp_path):
    out = tmp_path / "run"
    run = cli("run", ncgpc_ssp, "--stop-time", "0.01", "--no-plots", "--out", out,
              "--ssv", "plant=resources/paperA_plant_table4_Lb+10.ssv", "--set", "plant.x0=0.01")
    assert run.returncode == 0, run.stderr
    result = read_csv(out / "results.csv")
    assert result["plant.x"][0] == 0.01
    # the +10 % base puts the anchors at 0.3575 m: cable 3 runs from (0.01, 0.2165) to (0.3575, 0.3575)
    assert result["plant.L[3]"][0] == pytest.approx(math.hypot(0.3575 - 0.01, 0.3575 - 0.2165), rel=1e-12)


def test_every_fmu_carries_the_package_version(built):
    assert {read_model_description(str(path)).version for path in built["fmus"].values()} == {cdpr.__version__}


def test_every_fmu_carries_its_documentation_and_the_build_runs_nothing(built):
    for name, path in built["fmus"].items():
        with zipfile.ZipFile(path) as fmu:
            page = fmu.read("documentation/index.html").decode()
            assert [n for n in fmu.namelist() if n.startswith("documentation/")] == ["documentation/index.html"], name
        md = read_model_description(str(path))
        robot, model = split_fmu_name(name)
        assert f"<h1>{model}</h1>" in page
        cables = {"paperA": 4, "paperB": 4, "paperB_conventional": 4}[robot]
        assert f"Built for the robot {robot} (" in page and f"{cables} cables" in page
        for v in md.modelVariables:
            assert f"<code>{v.name}</code>" in page, (name, v.name)


def test_the_docs_build_draws_each_used_fmu_in_the_first_system_that_uses_it(built, tmp_path, monkeypatch):
    # an FMU built for a shipped robot but in no shipped system has no reference run
    used = {Path(source).stem for system in ssp_names() for source in fmu_sources(SOURCES / f"{system}.ssd")}
    assert "paperB_CircleTrajectory" not in used and "paperA_PIDOffset" in used
    runs, drawn = [], {}

    def run(ssp):
        runs.append(Path(ssp).stem)
        return simulate(ssp, stop_time=0.01)

    def draw(result, units, component):
        drawn[len(drawn)] = (runs[-1], component, sorted({n.partition(".")[0] for n in result.dtype.names[1:]}))
        return plot(result, units, component)

    plot = docs.reference_plot_png
    monkeypatch.setattr(docs, "simulate", run)
    monkeypatch.setattr(docs, "reference_plot_png", draw)
    ssps = {name: built["ssps"][name] for name in ("paperB_case2", "paperB_case1", "paperA_pid_circle")}
    plots = docs.reference_plots(ssps, tmp_path / "reference")
    assert runs == ["paperA_pid_circle", "paperB_case1"]       # by name, each once; Case II adds no FMU
    roles = {"paperA_CircleTrajectory": "trajectory", "paperA_PIDOffset": "controller", "paperA_PointMassCDPR": "plant",
             "paperB_BezierTrajectory": "trajectory", "paperB_CarriageDynamics": "carriages",
             "paperB_PIDOffset": "controller", "paperB_RigidBodyCDPR": "plant"}
    assert list(plots) == sorted(roles)
    for k, stem in enumerate(plots):
        system, component, components = drawn[k]
        assert system == ("paperA_pid_circle" if stem.startswith("paperA") else "paperB_case1")
        assert component == roles[stem] and component in components
        assert plots[stem] == tmp_path / "reference" / f"{stem}.png" and plots[stem].read_bytes().startswith(b"\x89PNG")


def test_readme_catalogue_is_the_generated_one(built):
    readme = (Path(__file__).parent.parent / "README.md").read_text()
    generated = (Path(built["fmus"]["paperA_NCGPC"]).parent.parent / "catalogue.md").read_text()
    assert update_catalogue(readme, generated) == readme, \
        "README catalogue is stale: run `cdpr-cosim catalogue --update README.md`"


# -- --set for every FMI type: typed as the FMU declares the variable, before the run ----------------
def _run_case1(tmp_path, name, *options, cwd=None):
    out = tmp_path / name
    run = cli("run", *options, "--no-plots", "--out", out, cwd=cwd)
    return run, out


def test_set_an_integer_runs_as_its_parameter_set_does_bit_for_bit(built, tmp_path):
    # the shipped name, built on demand into the working folder's build/ (by cdpr-cosim build)
    by_set, out = _run_case1(tmp_path, "set", "paperB_case1", "--set", "controller.feedforward=2", cwd=tmp_path)
    assert by_set.returncode == 0, by_set.stderr
    assert (tmp_path / "build" / "ssp" / "paperB_case1.ssp").is_file()
    with zipfile.ZipFile(built["ssps"]["paperB_case1"]) as archive:
        assert "resources/paperB_feedforward2.ssv" in archive.namelist()
    by_ssv, ssv_out = _run_case1(tmp_path, "ssv", built["ssps"]["paperB_case1"],
                                 "--ssv", "resources/paperB_feedforward2.ssv")
    plain, plain_out = _run_case1(tmp_path, "plain", built["ssps"]["paperB_case1"])
    assert by_ssv.returncode == plain.returncode == 0, by_ssv.stderr + plain.stderr
    assert json.loads((out / "parameters.json").read_text())["components"]["controller"]["feedforward"] == 2
    assert (out / "results.csv").read_bytes() == (ssv_out / "results.csv").read_bytes()
    assert (out / "results.csv").read_bytes() != (plain_out / "results.csv").read_bytes()    # reading 0 by default


def test_set_a_boolean_takes_what_fmi_and_ssv_write_as_python_does(built, tmp_path):
    ssp = built["ssps"]["paperB_case1"]
    runs = {value: _run_case1(tmp_path, value, ssp, "--stop-time", "0.5", "--set", f"controller.preload={value}")
            for value in ("false", "0", "true")}
    assert all(run.returncode == 0 for run, _ in runs.values()), [run.stderr for run, _ in runs.values()]
    cold = read_csv(runs["false"][1] / "results.csv")
    assert (runs["0"][1] / "results.csv").read_bytes() == (runs["false"][1] / "results.csv").read_bytes()
    result, info = simulate(ssp, stop_time=0.5, overrides={"controller.preload": False})    # or 0, or "0"
    assert info["parameters"]["controller"]["preload"] is False
    assert all(np.array_equal(result[name], cold[name]) for name in cold.dtype.names)
    # the preload holds the static torques from the start: without it the end-effector sags
    warm = read_csv(runs["true"][1] / "results.csv")
    assert abs(cold["plant.y"][-1] - warm["plant.y"][-1]) > 1e-4


def test_set_a_string_is_given_as_text(built, tmp_path):
    run, out = _run_case1(tmp_path, "qp", built["ssps"]["paperB_ncgpc_case1"], "--stop-time", "0.05",
                          "--set", "controller.tension_solver=qp")
    assert run.returncode == 0, run.stderr
    assert json.loads((out / "parameters.json").read_text())["components"]["controller"]["tension_solver"] == "qp"


@pytest.mark.parametrize("setting, message", [
    ("controller.feedforward=2.5",
     "--set: controller.feedforward is an Integer parameter of paperB_PIDOffset.fmu; '2.5' is not a whole number"),
    ("plant.start_at_rest=maybe",
     "--set: plant.start_at_rest is a Boolean parameter of paperB_RigidBodyCDPR.fmu; 'maybe' is not true, false, "
     "1 or 0"),
    ("plant.m_e=heavy", "--set: plant.m_e is a Real parameter of paperB_RigidBodyCDPR.fmu; 'heavy' is not a number"),
    ("controller.feedforward=3000000000", "--set: controller.feedforward is an Integer parameter of "
     "paperB_PIDOffset.fmu; '3000000000' is outside the 32-bit Integer range"),
    ("controller.feedfwd=2", "--set: controller.feedfwd is not a variable of paperB_PIDOffset.fmu"),
])
def test_set_a_value_not_of_the_declared_type_is_refused_in_one_message(built, tmp_path, setting, message):
    run, out = _run_case1(tmp_path, "out", built["ssps"]["paperB_case1"], "--set", setting)
    assert run.returncode == 1
    assert run.stderr == f"error: {message}\n"
    assert not (out / "results.csv").exists()


def test_an_override_of_the_wrong_type_is_refused_before_any_fmu_is_instantiated(built, no_fmu_stepped):
    with pytest.raises(SSPError, match=r"^--set: controller.feedforward is an Integer parameter of "
                                       r"paperB_PIDOffset.fmu; 2.5 is not a whole number$"):
        simulate(built["ssps"]["paperB_case1"], overrides={"controller.feedforward": 2.5})
    with pytest.raises(SSPError, match=r"plant.start_at_rest is a Boolean .*; 2 is not true, false, 1 or 0$"):
        simulate(built["ssps"]["paperB_case1"], overrides={"plant.start_at_rest": 2})
