"""The component contract of fmus/base.py on the Python classes themselves (no FMU built): the life
cycle's modes, the parameter checks the base does, the step refused on a state that is not finite,
the hook through which a component refreshes its outputs, and the one version number."""
import importlib.metadata
import math
import shutil
from collections import Counter

import pytest

import cdpr
from cdpr import native
from cdpr.robot import robot_path
from fmus.base import Mode
from fmus.build import split_fmu_name
from fmus.controllers.ncgpc import NCGPC
from fmus.controllers.pid_offset import PIDOffset
from fmus.errors import ComponentError, ParameterError
from fmus.plant import carriage_dynamics, point_mass_cdpr, rigid_body_cdpr
from fmus.robot_component import ROBOT_FILE, RobotComponent
from fmus.trajectory.bezier_trajectory import BezierTrajectory
from helpers.paper_fmus import paper_fmu

RESOURCES = {}          # robot -> a folder holding it as an FMU's resources do, set by _resources


@pytest.fixture(scope="module", autouse=True)
def _resources(tmp_path_factory):
    for robot in ("paperA", "paperB"):
        folder = tmp_path_factory.mktemp(robot)
        shutil.copyfile(robot_path(robot), folder / ROBOT_FILE)
        RESOURCES[robot] = str(folder)
H = 1e-3


def _resources_of(model):
    """The folder of the robot the shipped systems run ``model`` on."""
    return RESOURCES[split_fmu_name(paper_fmu(model))[0]]


def _instance(cls, parameters=None, robot=None):
    component = cls(instance_name="unit", resources=RESOURCES[robot] if robot else _resources_of(cls.__name__))
    component.setup_experiment(0.0, None, None)
    component.enter_initialization_mode()
    for name, value in (parameters or {}).items():
        setattr(component, name, value)
    return component


def _vr(component, name):
    return next(vr for vr, v in component.vars.items() if v.name == name)


def _messages(component):
    """What the component logged, less the line a component with kernels logs at instantiation."""
    return [m.msg for m in component.log_queue if m.msg != native.implementation()]


def test_modes_follow_the_fmi_calls_and_outputs_in_initialization_come_from_the_parameters_set():
    plant = point_mass_cdpr.PointMassCDPR(instance_name="unit", resources=_resources_of("PointMassCDPR"))
    assert plant._mode is Mode.INSTANTIATED
    assert plant.do_step(0.0, H) is False
    assert _messages(plant) == ["unit: doStep at t = 0 s refused: called before initialization"]
    plant.setup_experiment(0.0, None, None)
    plant.enter_initialization_mode()
    assert plant._mode is Mode.INITIALIZATION
    plant.set_real([_vr(plant, "x0")], [0.05])
    assert plant.get_real([_vr(plant, "x")]) == [0.05]           # not the start value 0
    assert plant._mode is Mode.PROVISIONAL
    plant.set_real([_vr(plant, "x0")], [0.1])
    assert plant._mode is Mode.INITIALIZATION
    assert plant.get_real([_vr(plant, "x")]) == [0.1]
    plant.exit_initialization_mode()
    assert plant._mode is Mode.STEPPING and plant.do_step(0.0, H)
    with pytest.raises(ParameterError, match="parameter x0 is fixed"):
        plant.set_real([_vr(plant, "x0")], [0.2])
    assert _messages(plant)[-1] == ("unit: setReal at t = 0.001 s refused: parameter x0 is fixed: it cannot be set "
                                    "after initialization")


def test_refused_initialization_leaves_the_instance_unable_to_step():
    plant = _instance(point_mass_cdpr.PointMassCDPR, {"m": -1.0})
    with pytest.raises(ParameterError):
        plant.exit_initialization_mode()
    assert plant._mode is Mode.INSTANTIATED and plant.do_step(0.0, H) is False
    assert _messages(plant) == ["unit: initialization refused: parameter m = -1 kg must be > 0",
                                "unit: doStep at t = 0 s refused: called before initialization"]


@pytest.mark.parametrize("parameters, reason", [
    # before the base checked choices, the plant took any other cable model for 'rigid' and said so
    ({"cable_model": "stiff"}, "parameter cable_model = 'stiff' must be one of 'elastic', 'rigid'"),
])
def test_a_choice_outside_its_list_is_refused_at_initialization_naming_the_choices(parameters, reason):
    plant = _instance(rigid_body_cdpr.RigidBodyCDPR, parameters)
    with pytest.raises(ComponentError, match=reason):
        plant.exit_initialization_mode()
    assert _messages(plant) == [f"unit: initialization refused: {reason}"]


@pytest.mark.parametrize("cls, robot, parameters, reason", [
    (PIDOffset, None, {"tau_min": 2.0, "tau_max": 2.0}, "tau_min = 2 N.m must be below tau_max = 2 N.m"),
    (NCGPC, "paperA", {"tau_max": 0.0}, "tau_min = 0.01 N.m must be below tau_max = 0 N.m"),
    (NCGPC, "paperB", {"T_min": 120.0}, "T_min = 120 N must be below T_max = 100 N"),
    (BezierTrajectory, None, {"T_min": 120.0}, "T_min = 120 N must be below T_max = 100 N"),
])
def test_bounds_out_of_order_are_refused_naming_both(cls, robot, parameters, reason):
    component = _instance(cls, parameters, robot)
    with pytest.raises(ParameterError, match=reason):
        component.exit_initialization_mode()
    assert _messages(component) == [f"unit: initialization refused: {reason}"]


@pytest.mark.parametrize("module, cls, integrator, broken, shown", [
    (point_mass_cdpr, "PointMassCDPR", "step_state", lambda s: (s[0], s[1], math.inf, s[3]), "vx = inf m/s"),
    (rigid_body_cdpr, "RigidBodyCDPR", "_plant_step", lambda s: (*s[:8], math.nan, *s[9:]), "alpha[3] = nan rad"),
    (carriage_dynamics, "CarriageDynamics", "carriage_step", lambda s: (s[0], -math.inf, s[2]), "v_c[1] = -inf m/s"),
])
def test_a_step_to_a_state_that_is_not_finite_is_discarded_naming_variable_and_time(
        monkeypatch, module, cls, integrator, broken, shown):
    component = _instance(getattr(module, cls))
    component.exit_initialization_mode()
    assert component.do_step(0.0, H)
    before = component.state
    if cls == "CarriageDynamics":
        stepped = getattr(module, integrator)
        monkeypatch.setattr(module, integrator, lambda *args: broken(stepped(*args)))
    else:                          # the plants bind their integrator (native or plain-float) when made
        stepped = getattr(component, integrator)
        monkeypatch.setattr(component, integrator, lambda state, *args: broken(stepped(state, *args)))
    assert component.do_step(H, H) is False
    assert _messages(component) == [f"unit: doStep from t = 0.001 s to 0.002 s failed: state {shown} is not finite"]
    assert component.state == before and component.time == H


def test_a_step_uses_the_inputs_just_set_whether_or_not_the_host_read_the_outputs():
    inputs = {f"alpha_ref[{i}]": 0.01 * i for i in range(1, 5)} | {"alpha_dot[2]": -0.3}

    def integrals_after_one_step(read_first, set_inputs=True):
        pid = _instance(PIDOffset)
        pid.exit_initialization_mode()
        if set_inputs:
            pid.set_real([_vr(pid, n) for n in inputs], list(inputs.values()))
        if read_first:
            pid.get_real([_vr(pid, "tau[1]")])
        assert pid.do_step(0.0, H)
        return pid.integrals

    read = integrals_after_one_step(read_first=True)
    assert integrals_after_one_step(read_first=False) == read
    assert integrals_after_one_step(read_first=False, set_inputs=False) != read


def _counted(component, *methods):
    """Count the calls of ``component``'s ``methods`` (bound at instantiation, replaced on the instance)."""
    calls = Counter()
    for name in methods:
        method = getattr(component, name)
        setattr(component, name, lambda *args, method=method, name=name: (calls.update([name]), method(*args))[1])
    return calls


def test_an_input_set_evaluates_again_only_the_outputs_that_depend_on_it():
    plant = _instance(point_mass_cdpr.PointMassCDPR)
    plant.exit_initialization_mode()
    calls = _counted(plant, "evaluate", "cable_outputs")
    x_and_tension = [_vr(plant, "x"), _vr(plant, "T[1]")]
    x, tension = plant.get_real(x_and_tension)
    plant.set_real([_vr(plant, f"tau[{i}]") for i in range(1, 5)], [0.5, 0.5, 0.5, 0.5])
    x_after, tension_after = plant.get_real(x_and_tension)
    assert x_after == x and tension_after != tension          # the tensions depend on the torques
    assert calls == {"cable_outputs": 2}                         # the state's outputs were not evaluated again
    assert plant.do_step(0.0, H)
    plant.get_real(x_and_tension)
    assert calls == {"cable_outputs": 3, "evaluate": 1}


@pytest.mark.parametrize("reads", [True, False])
def test_the_carriage_plant_computes_its_cables_once_per_step_whether_or_not_the_host_reads_them(reads):
    plant = _instance(rigid_body_cdpr.RigidBodyCDPR)
    plant.exit_initialization_mode()
    calls = _counted(plant, "_cable_state", "_force_rates")
    inputs = [_vr(plant, n) for n in ("tau[1]", "x_c[1]", "t_c")]
    tau, x_c, _ = plant.get_real(inputs)
    for k in range(3):
        plant.get_real([_vr(plant, n) for n in ("alpha[1]", "x")])       # the state, before the inputs are set
        plant.set_real(inputs, [tau + 0.01 * k, x_c, k * H])
        if reads:
            plant.get_real([_vr(plant, n) for n in ("T[1]", "L[2]", "F_c[1]", "dF_c[1]", "dF_c[2]")])
            plant.get_boolean([_vr(plant, "slack[1]")])
        assert plant.do_step(k * H, H)
    assert calls == {"_cable_state": 3, "_force_rates": 3}


def test_one_version_for_the_package_and_every_fmu():
    assert importlib.metadata.version("cdpr-cosim") == cdpr.__version__ == RobotComponent.version == "0.3.0"
