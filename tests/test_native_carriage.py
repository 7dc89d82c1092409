"""Paper B's native kernels (cdpr/rigid_body/kernels.c, cdpr/trajectory_generation/kernels.c) against the
plain-float code they replace, to 1e-12 relative: on random states of random robots (3 to 6 cables, 0 to 3
carriages, pulleys or fixed anchors, slack and taut cables), on random plans, and in every shipped paper B
system under both schemes, FMUs with the kernels against FMUs run with ``CDPR_NATIVE=0``.

The kernels called directly are this tree's sources, compiled for the test."""
import ctypes
import json
import math
import os
import random
import re
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from cdpr.native import compile_library
from cdpr.rigid_body import kernels as split_kernels
from cdpr.rigid_body import layout as split_layout
from cdpr.rigid_body import split
from cdpr.rigid_body.errors import DomainError
from cdpr.rigid_body.split import SplitPlant
from cdpr.trajectory_generation import kernels as trajectory_kernels
from cdpr.trajectory_generation import layout as trajectory_layout
from cdpr.trajectory_generation import plan as plans
from cdpr.trajectory_generation.plan import Plan, Segment
from helpers.refusing_library import RefusingLibrary
from orchestrator import loading, simulate
from orchestrator.stepping import SCHEMES

RELATIVE = 1e-12
CASES = 3000
H = 1e-3
PAPER_B = ["paperB_case1", "paperB_case2", "paperB_case3", "paperB_case4", "paperB_case5", "paperB_case6",
           "paperB_conventional_case2", "paperB_prototype_horizontal", "paperB_vibration"]
STOP_TIME = 0.6      # s: 600 steps of each system in the time budget; the random states cover every branch


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    """The kernels of ``cdpr/<package>/*.c`` as they are, with the bindings' signatures."""
    path = compile_library(tmp_path_factory.mktemp("kernels"))
    assert path is not None, compile_library.failure
    lib = ctypes.PyDLL(str(path))
    cable_state, force_rates, plant_step = split_kernels.kernels(lib)
    reference, accelerations = trajectory_kernels.kernels(lib)
    return SimpleNamespace(cable_state=cable_state, force_rates=force_rates, plant_step=plant_step,
                           reference=reference, accelerations=accelerations)


def _floats(value):
    if isinstance(value, (list, tuple)):
        return [x for item in value for x in _floats(item)]
    return [value]


def assert_matches(native, plain, what):
    """Same structure and types; every float of ``native`` within :data:`RELATIVE` of ``plain``'s."""
    assert type(native) is type(plain), what
    if isinstance(plain, (list, tuple)):
        assert [type(x) for x in native] == [type(x) for x in plain], what
    ours, theirs = _floats(native), _floats(plain)
    assert len(ours) == len(theirs), what
    for i, (a, b) in enumerate(zip(ours, theirs)):
        assert a == b or abs(a - b) <= RELATIVE * abs(b) or (math.isnan(a) and math.isnan(b)), \
            f"{what}: value {i} is {a!r}, plain floats {b!r}"


def _random_plant(rng):
    """A plant of random size and geometry whose cables, at rest at the origin, are about as long as
    their unstretched lengths (some slack, some taut)."""
    n, n_c = rng.randint(3, 6), rng.randint(0, 3)
    radius = rng.choice([0.0, rng.uniform(0.005, 0.04)]) if n_c else 0.0
    r = rng.uniform(0.01, 0.05)
    cables = []
    for _ in range(n):
        k = rng.randrange(-1, n_c) if n_c else -1
        px, py = rng.uniform(-1.0, 1.0), rng.choice([-1.0, 1.0]) * rng.uniform(0.6, 1.2)
        winch_x = px + rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 0.6)
        run_direction = math.copysign(1.0, px - winch_x)
        run_side = math.copysign(1.0, py)           # the run is on the side away from the end-effector
        cables.append([k, px, py, winch_x, run_direction, run_side, rng.uniform(-0.1, 0.1),
                       rng.uniform(-0.1, 0.1), 10.0, rng.uniform(1e-4, 1e-3), rng.uniform(0.0, 0.01)])
    plant = SplitPlant(tuple(map(tuple, cables)), rng.uniform(1.0, 5.0), rng.uniform(0.01, 0.1), 0.0,
                       -9.81 * rng.uniform(1.0, 5.0), radius, r, rng.uniform(1e4, 1e5), rng.uniform(0.0, 50.0),
                       n_c)
    try:
        details = []
        split._evaluate([0.0] * (6 + 2 * n), [0.0] * n, 0.0, [0.0] * (3 * n_c), plant, details)
    except DomainError:
        return None
    for cable, detail in zip(cables, details):
        cable[8] = (detail[9] + detail[10]) * (1.0 + rng.uniform(-2e-3, 1e-3))   # length and stretch
    return plant._replace(cables=tuple(map(tuple, cables)))


def _random_motion(rng, plant):
    n, n_c = len(plant.cables), plant.n_carriages
    state = (rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.2, 0.2),
             *(rng.uniform(-0.5, 0.5) for _ in range(3)), *(rng.uniform(-0.05, 0.05) for _ in range(n)),
             *(rng.uniform(-5.0, 5.0) for _ in range(n)))
    carriages = (*(rng.uniform(-0.05, 0.05) for _ in range(n_c)), *(rng.uniform(-0.5, 0.5) for _ in range(n_c)),
                 *(rng.uniform(-10.0, 10.0) for _ in range(n_c)))
    tau = [rng.uniform(0.0, 5.0) for _ in range(n)]
    return state, carriages, tau, rng.choice([0.0, H, rng.uniform(0.0, 2 * H)])


def _outcome(function, *args):
    """``function(*args)``, or the type and message of what it raised."""
    try:
        return function(*args)
    except (DomainError, ValueError) as exc:
        return type(exc), str(exc)


def test_plant_kernels_are_the_plain_float_code_on_random_robots_and_states(native):
    rng = random.Random(13)
    evaluated = failed = 0
    tensions = []
    while evaluated + failed < CASES:
        plant = _random_plant(rng)
        if plant is None:
            continue
        state, carriages, tau, lag = _random_motion(rng, plant)
        plain = _outcome(split.cable_state, state, carriages, plant, lag)
        ours = _outcome(native.cable_state, state, carriages, plant, lag)
        what = f"case {evaluated + failed}: {plant}, {state}, {carriages}, lag {lag}"
        if not isinstance(plain[0], list):
            assert ours == plain, what              # the same exception and message
            failed += 1
            continue
        evaluated += 1
        tensions.extend(plain[0])
        assert_matches(ours[:3], plain[:3], f"cable_state, {what}")
        assert_matches(native.force_rates(ours[3], state, tau, carriages, plant),
                       split.force_rates(plain[3], state, tau, carriages, plant), f"force_rates, {what}")
        step = split.plant_step(state, tau, carriages, H, plant, plain[3], lag)
        assert_matches(native.plant_step(state, tau, carriages, H, plant, ours[3], lag), step,
                       f"plant_step from the cable state, {what}")
        assert_matches(native.plant_step(state, tau, carriages, H, plant, None, lag), step, f"plant_step, {what}")
    slack = tensions.count(0.0) / len(tensions)
    assert evaluated > 0.9 * CASES and 0.2 < slack < 0.8, (evaluated, slack)   # slack and taut cables both


@pytest.mark.parametrize("change, message", [
    (lambda s: (*s[:2], math.inf, *s[3:]), "math domain error"),                  # math.cos(inf)
    (lambda s: (*s[:6], 1e3, *s[7:]), "the winch wound in the whole cable"),
    (lambda s: (math.nan, *s[1:]), "is on the pulley"),                          # NaN fails every test
    (lambda s: (s[0], 2.0, *s[2:]), "is behind the run of its cable"),           # above the upper pulleys
])
def test_a_kernel_refusing_a_state_raises_what_the_plain_float_code_raises(native, change, message):
    rng = random.Random(5)
    while (plant := _random_plant(rng)) is None or plant.pulley_radius == 0.0:
        pass
    state, carriages, tau, lag = _random_motion(rng, plant)
    state = change(state)
    for name, args in (("cable_state", (state, carriages, plant, lag)),
                       ("plant_step", (state, tau, carriages, H, plant, None, lag))):
        plain = _outcome(getattr(split, name), *args)
        assert message in plain[1] and _outcome(getattr(native, name), *args) == plain, name


def test_a_kernel_refusing_what_the_plain_float_code_accepts_is_an_error():
    """The bindings' one answer (:func:`cdpr.native.raise_as_plain`): the plain-float code's error where it
    raises one (above), a RuntimeError naming the kernel where it accepts the inputs, never its result."""
    rng = random.Random(5)
    while (plant := _random_plant(rng)) is None:
        pass
    state, carriages, tau, lag = _random_motion(rng, plant)
    assert len(split.cable_state(state, carriages, plant, lag)[0]) == len(plant.cables)     # accepted
    cable_state, _, plant_step = split_kernels.kernels(RefusingLibrary(split_layout.DOMAIN_ERROR))
    with pytest.raises(RuntimeError, match=re.escape("the kernel of cdpr.rigid_body.split.cable_state refused its "
                                                     "inputs, the plain-float code did not")):
        cable_state(state, carriages, plant, lag)
    with pytest.raises(RuntimeError, match=re.escape("the kernel of cdpr.rigid_body.split.plant_step refused")):
        plant_step(state, tau, carriages, H, plant, None, lag)
    plan = _random_plan(rng)
    for name, kernel in zip(("reference", "accelerations"),
                            trajectory_kernels.kernels(RefusingLibrary(trajectory_layout.DOMAIN_ERROR))):
        with pytest.raises(RuntimeError, match=f"the kernel of cdpr.trajectory_generation.plan.{name} refused"):
            kernel(plan, plan.starts[0])


def _random_plan(rng):
    n_segments, intervals = rng.randint(1, 4), rng.randint(2, 40)
    n_c, n = rng.randint(0, 3), rng.randint(3, 6)
    segments, start = [], rng.uniform(-1.0, 1.0)
    for _ in range(n_segments):
        duration = rng.uniform(0.1, 5.0)
        coefficients = [tuple(tuple(rng.uniform(-100.0, 100.0) for _ in range(4)) for _ in range(n_c + 2 * n))
                        for _ in range(intervals)]
        segments.append(Segment(start, duration, tuple(rng.uniform(-1.0, 1.0) for _ in range(3)),
                                tuple(rng.uniform(-1.0, 1.0) for _ in range(3)), coefficients))
        start += duration
    return Plan(segments, [s.start for s in segments], start, n_c, n, intervals)


@pytest.mark.parametrize("name", ["reference", "accelerations"])
def test_trajectory_kernels_are_the_plain_float_code_on_random_plans_and_times(native, name):
    rng = random.Random(17)
    ours, plain = getattr(native, name), getattr(plans, name)
    for case in range(CASES // 10):
        plan = _random_plan(rng)
        edges = [*plan.starts, plan.end_time]
        times = [*edges, *(rng.uniform(edges[0] - 1.0, edges[-1] + 1.0) for _ in range(10))]
        for t in times:
            assert_matches(ours(plan, t), plain(plan, t), f"plan {case} at t = {t!r}")
            if name == "accelerations":        # the published alpha_ddot_ref: to the bit
                assert ours(plan, t) == plain(plan, t), f"plan {case} at t = {t!r}"
    refused = _outcome(plain, plan, math.nan)
    assert refused[0] is ValueError and _outcome(ours, plan, math.nan) == refused


# runs every shipped paper B system with the FMUs' plain-float code, writing one .npy per run
PLAIN_RUNS = """
import json, sys
import numpy as np
from orchestrator import loading, simulate
from orchestrator.stepping import SCHEMES
out, stop_time, runs = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3])
for name, ssp, scheme in runs:
    np.save(f"{out}/{name}-{scheme}.npy", simulate(ssp, stop_time=stop_time, scheme=scheme)[0])
print(json.dumps(loading._MESSAGES["plant"][-1]))
"""


@pytest.mark.slow
def test_every_paper_b_system_runs_the_same_with_the_kernels_in_its_fmus(built, tmp_path):
    runs = [(name, str(built["ssps"][name]), scheme) for name in PAPER_B for scheme in SCHEMES]
    plain = subprocess.run([sys.executable, "-c", PLAIN_RUNS, str(tmp_path), str(STOP_TIME), json.dumps(runs)],
                           env={**os.environ, "CDPR_NATIVE": "0"}, capture_output=True, text=True, check=True)
    for name, ssp, scheme in runs:
        result = simulate(ssp, stop_time=STOP_TIME, scheme=scheme)[0]
        reference = np.load(tmp_path / f"{name}-{scheme}.npy")
        assert result.dtype == reference.dtype and len(result) == round(STOP_TIME / H) + 1
        for column in reference.dtype.names:
            np.testing.assert_allclose(result[column], reference[column], rtol=RELATIVE, atol=0.0,
                                       err_msg=f"{name} {scheme} {column}")
    # the FMUs say which code they ran
    assert loading._MESSAGES["plant"][-1].startswith("native kernels cdpr_kernels-")
    assert json.loads(plain.stdout) == "plain-float code: CDPR_NATIVE=0"
