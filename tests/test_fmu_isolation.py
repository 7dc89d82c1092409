"""FMUs in one process share neither Python modules nor state (pythonfmu's module cache is a trap)."""
import math
import re
import shutil
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import cdpr.tension_distribution.minimum_norm
import cdpr.trajectory
import fmus.build


def _instance(path, name, parameters=()):
    md = read_model_description(str(path))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    for variable, value in parameters:
        slave.setReal([refs[variable]], [value])
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, refs


def _close(slave):
    slave.terminate()
    slave.fmi2FreeInstance(slave.component)   # not freeInstance(): it unloads the library


@pytest.fixture(scope="module")
def altered_trajectory(tmp_path_factory, monkeypatch_module):
    """A CircleTrajectory FMU built from a copy of cdpr whose circle (in the kernel's binding, what a
    point-mass robot's circle runs) has twice the radius."""
    root = tmp_path_factory.mktemp("altered")
    shutil.copytree(fmus.build.CDPR_DIR, root / "cdpr", ignore=shutil.ignore_patterns("__pycache__"))
    source = root / "cdpr" / "point_mass" / "kernels.py"
    text = source.read_text()
    line = "    k.circle_inputs.pack_into(a.circle_inputs, 0, t, *circle, *lower, *upper)\n"
    assert line in text
    source.write_text(text.replace(line, "    circle = (2.0 * circle[0], *circle[1:])\n" + line))
    monkeypatch_module.setattr(fmus.build, "CDPR_DIR", root / "cdpr")
    return fmus.build.build_fmus(root / "fmus", "paperA", ["CircleTrajectory"])["paperA_CircleTrajectory"]


@pytest.fixture(scope="module")
def monkeypatch_module():
    patcher = pytest.MonkeyPatch()
    yield patcher
    patcher.undo()


def test_two_builds_of_one_fmu_run_their_own_code_side_by_side(built, altered_trajectory):
    host_module = sys.modules["cdpr.trajectory"]
    original, refs = _instance(built["fmus"]["paperA_CircleTrajectory"], "original")
    altered, _ = _instance(altered_trajectory, "altered")
    for k in range(50):
        for slave in (original, altered):
            slave.doStep(k * 1e-3, 1e-3)
    x, y = (refs["x_ref"], refs["y_ref"])
    (x1, y1), (x2, y2) = original.getReal([x, y]), altered.getReal([x, y])
    assert math.hypot(x1, y1) == pytest.approx(0.2165, rel=1e-12)
    assert math.hypot(x2, y2) == pytest.approx(2 * 0.2165, rel=1e-12)
    # and the host's own modules are untouched: the test process still sees the project's cdpr
    assert sys.modules["cdpr.trajectory"] is host_module is cdpr.trajectory
    assert cdpr.trajectory.circle_reference(0.0, 0.2165, 8 * math.pi, 0.0, 0.0)[1] == 0.2165
    for slave in (original, altered):
        _close(slave)


def test_instances_of_one_fmu_keep_their_own_state(built):
    path = built["fmus"]["paperA_PointMassCDPR"]

    def run(instances):
        slaves = [_instance(path, name, [("m", mass), ("vx0", 0.1)]) for name, mass in instances]
        tau = [slaves[0][1][f"tau[{i}]"] for i in range(1, 5)]
        for k in range(200):
            for slave, _ in slaves:
                slave.setReal(tau, [0.5, 0.3, 0.2, 0.4])
                slave.doStep(k * 1e-3, 1e-3)
        values = [slave.getReal([refs["x"], refs["y"], refs["T[1]"]]) for slave, refs in slaves]
        for slave, _ in slaves:
            _close(slave)
        return values

    together = run([("light", 0.01), ("heavy", 1.0)])
    assert together[0] == run([("light", 0.01)])[0]
    assert together[1] == run([("heavy", 1.0)])[0]
    assert together[0] != together[1]


def test_fmu_modules_live_under_a_name_of_their_own(built):
    fmu = built["fmus"]["paperA_NCGPC"]
    slave, _ = _instance(fmu, "named")
    # the FMU's entry module, named after its model and bundle (other robots' NCGPC FMUs may be loaded too)
    with zipfile.ZipFile(fmu) as archive:
        [entry] = [Path(n).stem for n in archive.namelist() if re.fullmatch(r"resources/cdpr_cosim_NCGPC_\w+\.py", n)]
    private = [name for name in sys.modules
               if name.startswith(f"{entry}.") and name.endswith(".cdpr.tension_distribution.minimum_norm")]
    assert len(private) == 1
    assert "/resources/cdpr/" in sys.modules[private[0]].__file__
    assert sys.modules["cdpr.tension_distribution.minimum_norm"] is cdpr.tension_distribution.minimum_norm
    assert "/resources/" not in cdpr.tension_distribution.minimum_norm.__file__
    _close(slave)
