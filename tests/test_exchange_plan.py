"""The exchange plan: the feedthrough levels the ordered scheme and the export share, the reads
and writes of each scheme, and the FMI calls per step the master makes on the shipped systems."""
import ctypes
from collections import Counter
from pathlib import Path
from types import SimpleNamespace

import pytest

from orchestrator import SSPError, exchange, simulate
from orchestrator.exchange import (
    Outputs,
    Read,
    Write,
    connector_types,
    direct_feedthrough,
    feedthrough_levels,
    jacobi_plan,
    ordered_plan,
)
from orchestrator.loading import load_fmus
from orchestrator.ssp import Connection, Endpoint, System, read_ssd, unpacked


def _system(*connections):
    """A system of just the connections ``("a.y", "b.u")``, for the plan alone."""
    def endpoint(text):
        return Endpoint(*text.split("."))
    return System(name="s", file=Path("s.ssd"), components={}, system_parameters={}, settings={},
                  connections=[Connection(endpoint(y), endpoint(u), line) for line, (y, u) in enumerate(connections)],
                  start_time=None, stop_time=None, step_size=None)


def _feedthrough(**outputs):
    """``a_y="a.u a.v"``: output a.y depends directly on inputs a.u and a.v."""
    return {Endpoint(*name.split("_")): [Endpoint(*d.split(".")) for d in deps.split()]
            for name, deps in outputs.items()}


def _ends(levels):
    return [[".".join(c.end) for c in level] for level in levels]


def test_an_input_waits_for_every_input_its_source_depends_on():
    # trajectory -> controller -> plant -> controller: the controller's torque feeds through, the plant's state not
    system = _system(("plant.x", "controller.x"), ("controller.tau", "plant.tau"), ("trajectory.r", "controller.r"),
                     ("filter.f", "logger.f"), ("plant.x", "filter.x"))
    levels = feedthrough_levels(system, _feedthrough(controller_tau="controller.x controller.r", filter_f="filter.x"))
    assert _ends(levels) == [["controller.x", "controller.r", "filter.x"], ["plant.tau", "logger.f"]]


def test_an_algebraic_loop_is_refused_naming_only_the_variables_in_the_loop():
    # c.w waits on the loop through a and b, but is not in it
    system = _system(("c.z", "d.w"), ("a.y", "c.w"), ("a.y", "b.v"), ("b.z", "a.u"))
    with pytest.raises(SSPError) as refused:
        feedthrough_levels(system, _feedthrough(a_y="a.u", b_z="b.v", c_z="c.w"))
    assert str(refused.value) == ("s.ssd: algebraic loop a.u -> a.y -> b.v -> b.z -> a.u: each output depends "
                                  "directly on the input before it, so no input can be set first")


def test_the_shipped_closed_loop_sets_the_controller_first_then_the_plant(ncgpc_ssp):
    with unpacked(ncgpc_ssp) as folder:
        system = read_ssd(folder)
        fmus = load_fmus(system)
    levels = feedthrough_levels(system, direct_feedthrough({n: u.description for n, u in fmus.items()}))
    assert [sorted({c.end.component for c in level}) for level in levels] == [["controller"], ["plant"]]
    assert sorted(_ends(levels)[1]) == [f"plant.tau[{i}]" for i in range(1, 5)]
    assert sum(map(len, levels)) == len(system.connections)


def _outputs(**names):
    """``a="y z", a_flags="f"``: the recorded outputs of each component, Real and Boolean."""
    def variables(text):
        return [SimpleNamespace(name=n) for n in text.split()]
    return {c: Outputs(real=variables(names.get(c, "")), boolean=variables(names.get(f"{c}_flags", "")))
            for c in {k.removesuffix("_flags") for k in names}}


def _reals(system):
    return dict.fromkeys([c.start for c in system.connections] + [c.end for c in system.connections], "Real")


def _calls(plan):
    """``{component: ["read Real 0 y z", "write Real 1 a.y", ...]}`` of a plan, in point order."""
    calls = {}
    for item in sorted(plan, key=lambda i: (i.point, isinstance(i, Write))):
        text = (f"read {item.type} {item.point} {' '.join(item.outputs)}" if isinstance(item, Read) else
                f"write {item.type} {item.point} {' '.join('.'.join(c.start) for c in item.connections)}")
        calls.setdefault(item.component, []).append(text)
    return calls


def test_ordered_plan_reads_each_output_once_its_inputs_are_set_and_merges_writes_nothing_reads_between():
    # paper B's shape: the plant's state feeds the controller, its torques the plant; the plant's
    # carriage force f depends on the carriage input x only, its rate g on the torque as well; the
    # carriages' outputs depend on no input, so their writes (f at level 1, g at 2) can wait for g
    system = _system(("plant.alpha", "controller.alpha"), ("controller.tau", "plant.tau"),
                     ("carriages.x", "plant.x"), ("plant.f", "carriages.f"), ("plant.g", "carriages.g"))
    feedthrough = _feedthrough(controller_tau="controller.alpha", plant_f="plant.x", plant_g="plant.x plant.tau",
                               plant_T="plant.x plant.tau", plant_slack="plant.tau")
    levels = feedthrough_levels(system, feedthrough)
    assert _ends(levels) == [["controller.alpha", "plant.x"], ["plant.tau", "carriages.f"], ["carriages.g"]]
    outputs = _outputs(controller="tau", controller_flags="saturated", plant="alpha f g T y",
                       plant_flags="slack", carriages="x")
    types = _reals(system)
    plan = ordered_plan(system, outputs, feedthrough, levels, types)
    assert _calls(plan) == {
        "controller": ["write Real 0 plant.alpha", "read Real 1 tau", "read Boolean 3 saturated"],
        "plant": ["read Real 0 alpha", "write Real 1 controller.tau carriages.x", "read Real 2 f g T y",
                  "read Boolean 3 slack"],
        "carriages": ["read Real 1 x", "write Real 2 plant.f plant.g"],
    }
    # Jacobi: every output read, then each FMU written once
    assert _calls(jacobi_plan(system, outputs, types)) == {
        "controller": ["read Real 0 tau", "read Boolean 0 saturated", "write Real 0 plant.alpha"],
        "plant": ["read Real 0 alpha f g T y", "read Boolean 0 slack", "write Real 0 controller.tau carriages.x"],
        "carriages": ["read Real 0 x", "write Real 0 plant.f plant.g"],
    }


def test_a_write_stays_apart_when_an_output_that_depends_on_it_is_needed_before_the_next():
    # b.u's write cannot wait for b.w's: b.y depends on b.u and is needed to compute a.z, which b.w needs
    system = _system(("a.x", "b.u"), ("b.y", "a.v"), ("a.z", "b.w"))
    feedthrough = _feedthrough(b_y="b.u", a_z="a.v")
    outputs = _outputs(a="x z", b="y")
    types = _reals(system)
    plan = ordered_plan(system, outputs, feedthrough, feedthrough_levels(system, feedthrough), types)
    assert _calls(plan)["b"] == ["write Real 0 a.x", "read Real 1 y", "write Real 2 a.z"]
    assert _calls(plan)["a"] == ["read Real 0 x", "write Real 1 b.y", "read Real 2 z"]


def test_a_boolean_connection_is_read_and_written_as_boolean_apart_from_the_reals():
    system = _system(("a.flag", "b.enable"), ("a.y", "b.u"))
    types = _reals(system) | {Endpoint("a", "flag"): "Boolean", Endpoint("b", "enable"): "Boolean"}
    plan = ordered_plan(system, _outputs(a="y", a_flags="flag"), {}, feedthrough_levels(system, {}), types)
    assert _calls(plan) == {"a": ["read Real 0 y", "read Boolean 0 flag"],
                            "b": ["write Boolean 0 a.flag", "write Real 0 a.y"]}


def test_a_connection_of_integers_is_refused_naming_it(ssp_folder):
    system = read_ssd(ssp_folder)
    fmus = load_fmus(system)
    first = system.connections[0]
    for end in first.start, first.end:
        fmus[end.component].variables[end.connector].type = "Integer"
    with pytest.raises(SSPError, match=rf"{first.line}: connection {'.'.join(first.start)} -> {'.'.join(first.end)} "
                                       "joins Integer variables: the master exchanges Real and Boolean values only"):
        connector_types(system, fmus)


# the FMI functions' C types: the counters below are C functions, which the compiled loop calls as it calls an FMU's
ACCESS = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
DO_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)


def _fmi_calls_per_step(ssp, scheme, monkeypatch):
    """``{"component.fmi2Function": calls per step}`` the master makes: the calls of a 20-step run
    less those of a 10-step one (initialization and the first exchange cancel out), over 10. Each
    FMI function is wrapped in a counting C callback, so the compiled loop still steps."""
    counts = Counter()
    functions = exchange.fmi_functions
    callbacks = []                      # kept alive while the FMUs are called through them

    def counted(fmu):
        def counting(name, function):
            def call(component, *arguments):
                counts[f"{fmu.name}.{name}"] += 1
                if name == "fmi2DoStep":
                    return function(ctypes.c_void_p(component), *map(ctypes.c_double, arguments[:2]), arguments[2])
                vrs, n, values = arguments
                return function(ctypes.c_void_p(component), ctypes.c_void_p(vrs), ctypes.c_size_t(n),
                                ctypes.c_void_p(values))
            callbacks.append((DO_STEP if name == "fmi2DoStep" else ACCESS)(call))
            return callbacks[-1]
        return {name: counting(name, function) for name, function in functions(fmu).items()}

    monkeypatch.setattr(exchange, "fmi_functions", counted)
    runs = []
    for stop_time in (0.01, 0.02):
        counts.clear()
        assert simulate(ssp, stop_time=stop_time, scheme=scheme)[1]["master"] == "compiled"
        runs.append(Counter(counts))
    return {name: calls / 10 for name, calls in (runs[1] - runs[0]).items()}


# paper A: 3 doSteps, 2 setReals (controller, plant), and 5 reads: the plant's state before the
# torques exist and its tensions after (they depend on the torques), the trajectory, and the
# controller's Real and Boolean outputs (its saturated flag is recorded); Jacobi reads the plant once
PAPER_A = {"trajectory.fmi2GetReal": 1, "trajectory.fmi2DoStep": 1, "controller.fmi2SetReal": 1,
           "controller.fmi2GetReal": 1, "controller.fmi2GetBoolean": 1, "controller.fmi2DoStep": 1,
           "plant.fmi2GetReal": 2, "plant.fmi2SetReal": 1, "plant.fmi2DoStep": 1}
# paper B adds the carriages, read once (no output depends on their inputs) and written once, last;
# the plant is written once (carriage motion and torques together) and reads its slack flags
PAPER_B = {**PAPER_A, "plant.fmi2GetBoolean": 1, "carriages.fmi2GetReal": 1, "carriages.fmi2SetReal": 1,
           "carriages.fmi2DoStep": 1}


@pytest.mark.parametrize("system, scheme, calls", [
    ("paperA_ncgpc_circle", "ordered", PAPER_A), ("paperA_ncgpc_circle", "jacobi", {**PAPER_A, "plant.fmi2GetReal": 1}),
    ("paperB_case1", "ordered", PAPER_B), ("paperB_case1", "jacobi", {**PAPER_B, "plant.fmi2GetReal": 1}),
])
def test_the_master_makes_the_fewest_fmi_calls_per_step_the_scheme_allows(built, monkeypatch, system, scheme, calls):
    assert _fmi_calls_per_step(built["ssps"][system], scheme, monkeypatch) == calls
    assert sum(calls.values()) == {("paperA_ncgpc_circle", "ordered"): 10, ("paperA_ncgpc_circle", "jacobi"): 9,
                                   ("paperB_case1", "ordered"): 14, ("paperB_case1", "jacobi"): 13}[system, scheme]
