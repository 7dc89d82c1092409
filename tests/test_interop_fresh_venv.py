"""Every FMU runs outside the project: in a fresh virtual environment with only fmpy (and the numpy it needs),
``fmpy.simulate_fmu`` gives the same outputs as the same run in the project's environment."""
import sys

import numpy as np
import pytest

from helpers.interop import SPECS, STEP, STOP_TIME, clean_environment, run_fmu, runtime_environment
from helpers.paper_fmus import paper_fmu
from orchestrator import simulate

pytestmark = pytest.mark.interop


@pytest.fixture(scope="module")
def runtime():
    return runtime_environment()


@pytest.mark.parametrize("model", sorted(SPECS))
def test_fmu_outside_the_project_gives_the_same_outputs(built, runtime, model, tmp_path):
    fmu = built["fmus"][paper_fmu(model)]
    outside, visible = run_fmu(runtime, fmu, SPECS[model], tmp_path, env=clean_environment())
    assert visible == []                      # neither this project nor pythonfmu is installed there
    inside, _ = run_fmu(sys.executable, fmu, SPECS[model], tmp_path)
    assert len(outside) == round(STOP_TIME / STEP) + 1
    assert outside.dtype.names == inside.dtype.names
    for name in outside.dtype.names:
        assert np.array_equal(outside[name], inside[name]), name
    moving = [n for n in outside.dtype.names[1:] if np.any(outside[n] != outside[n][0])]
    assert moving                             # the run did something to compare


def test_trajectory_outside_the_project_matches_the_orchestrator(built, runtime, tmp_path):
    outside, _ = run_fmu(runtime, built["fmus"]["paperA_CircleTrajectory"], SPECS["CircleTrajectory"], tmp_path,
                         env=clean_environment())
    ours, _ = simulate(built["ssps"]["paperA_ncgpc_circle"], stop_time=STOP_TIME, scheme="jacobi")
    for name in outside.dtype.names[1:]:       # the hosts' clocks differ in the last bit: 1e-12 of the value
        scale = max(1.0, np.abs(ours[f"trajectory.{name}"]).max())
        assert np.abs(outside[name] - ours[f"trajectory.{name}"]).max() <= 1e-12 * scale, name
