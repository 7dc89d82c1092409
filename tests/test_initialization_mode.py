"""What a host reads in Initialization Mode (fmus/base.py, mode PROVISIONAL): the outputs computed from the
parameters set so far, not the start values, and computed again after a parameter is set; what it then
reads after fmi2ExitInitializationMode is the same. FMI 2.0 lets a host read the InitialUnknowns there,
and libcosim and fmpy's container FMU propagate them before the first step (docs/interop.md): their runs
match ours from the first step only because of it (tests/test_interop_libcosim.py, test_interop_export.py).
Run through fmpy on the built FMUs, as a host runs them."""
import math

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from helpers.paper_fmus import paper_fmus

FMUS = paper_fmus()


@pytest.fixture(scope="module")
def instances(built, tmp_path_factory):
    """``instance(name) -> (slave, {variable name: model variable})`` of a built FMU, instantiated, its
    experiment set up, each FMU unpacked once; every instance freed at the end."""
    made, unpacked = [], {}

    def instance(name):
        path = str(built["fmus"][name])
        if name not in unpacked:
            unpacked[name] = extract(path, str(tmp_path_factory.mktemp(name)))
        md = read_model_description(path)
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unpacked[name], modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"{name}-{len(made)}")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        made.append(slave)
        return slave, {v.name: v for v in md.modelVariables}

    yield instance
    for slave in made:                  # the instance only: fmpy's freeInstance() also unloads the library
        slave.fmi2FreeInstance(slave.component)


def _read(slave, variables, names):
    return slave.getReal([variables[name].valueReference for name in names])


def _outputs(slave, variables):
    """Every output, Real and Boolean, by name."""
    reals = [v for v in variables.values() if v.causality == "output" and v.type == "Real"]
    flags = [v for v in variables.values() if v.causality == "output" and v.type == "Boolean"]
    values = slave.getReal([v.valueReference for v in reals]) if reals else []
    values += slave.getBoolean([v.valueReference for v in flags]) if flags else []
    return dict(zip([v.name for v in reals + flags], values))


def test_the_circle_reads_the_reference_of_the_parameters_set_so_far(instances):
    """At t = 0 (a = a_0 = 0) the circle's reference is ``(c_x, c_y + R)`` with acceleration ``(R a'', 0)``:
    read before any step, it follows each parameter as it is set."""
    slave, variables = instances("paperA_CircleTrajectory")
    pose = ["x_ref", "y_ref", "ax_ref", "ay_ref"]
    start = {name: float(variables[name].start) for name in ("radius", "centre_y", "start_angle")}
    assert start["start_angle"] == 0.0
    assert _read(slave, variables, ["ax_ref"]) == [0.0]          # instantiated: the start value, not R a''
    slave.enterInitializationMode()
    acceleration = 4 * math.pi
    slave.setReal([variables[name].valueReference for name in ("centre_x", "angular_acceleration")],
                  [0.01, acceleration])
    assert _read(slave, variables, pose) == [0.01, start["centre_y"] + start["radius"],
                                             start["radius"] * acceleration, 0.0]
    slave.setReal([variables["radius"].valueReference], [0.2])               # set again: computed again
    assert _read(slave, variables, pose) == [0.01, start["centre_y"] + 0.2, 0.2 * acceleration, 0.0]
    provisional = _outputs(slave, variables)
    slave.exitInitializationMode()
    assert _outputs(slave, variables) == provisional


def test_the_plant_reads_the_start_position_set_so_far(instances):
    slave, variables = instances("paperA_PointMassCDPR")
    slave.enterInitializationMode()
    assert _read(slave, variables, ["x", "y"]) == [float(variables["x0"].start), float(variables["y0"].start)]
    slave.setReal([variables["x0"].valueReference, variables["y0"].valueReference], [0.01, 0.2])
    assert _read(slave, variables, ["x", "y"]) == [0.01, 0.2]
    slave.setReal([variables["x0"].valueReference], [-0.02])
    assert _read(slave, variables, ["x", "y"]) == [-0.02, 0.2]


@pytest.mark.parametrize("name", FMUS)
def test_every_output_read_in_initialization_mode_is_what_it_reads_after_it(instances, name):
    slave, variables = instances(name)
    slave.enterInitializationMode()
    provisional = _outputs(slave, variables)
    slave.exitInitializationMode()
    assert _outputs(slave, variables) == provisional
