"""The exchange plan: the feedthrough levels the ordered scheme and the export share."""
from pathlib import Path

import pytest

from orchestrator import SSPError
from orchestrator.exchange import direct_feedthrough, feedthrough_levels
from orchestrator.loading import load_units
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
        units = load_units(system)
    levels = feedthrough_levels(system, direct_feedthrough({n: u.description for n, u in units.items()}))
    assert [sorted({c.end.component for c in level}) for level in levels] == [["controller"], ["plant"]]
    assert sorted(_ends(levels)[1]) == [f"plant.tau[{i}]" for i in range(1, 5)]
    assert sum(map(len, levels)) == len(system.connections)
