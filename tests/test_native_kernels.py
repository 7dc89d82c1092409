"""The point-mass kernels (cdpr/point_mass/kernels.c) and the bounded minimum-norm distribution's C twin
(cdpr/tension_distribution/minimum_norm.c) give the plain-float code's results to 1e-12 relative: on random
states of random robots with 3 to 8 cables, on random structure matrices of 1 to 3 rows, and in every
shipped paper A system, both schemes, as FMUs built with kernels, the same FMUs told CDPR_NATIVE=0, and
FMUs built without a C compiler."""
import ctypes
import json
import logging
import math
import os
import random
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fmus.build
from cdpr import native
from cdpr.native.layout import offsets, size
from cdpr.point_mass import control, references
from cdpr.point_mass import kernels as point_mass_kernels
from cdpr.point_mass import model as point_mass
from cdpr.point_mass.errors import DomainError
from cdpr.point_mass.layout import CIRCLE_OUTPUTS, DOMAIN_ERROR, JOINT_INPUTS, MODEL
from cdpr.point_mass.model import PointMassModel
from cdpr.tension_distribution import kernels as tension_kernels
from cdpr.tension_distribution import minimum_norm
from cdpr.tension_distribution.layout import HINTED, SATURATED
from cdpr.tension_distribution.minimum_norm import active_sets
from helpers.paper_fmus import paper_fmu
from helpers.refusing_library import RefusingLibrary
from orchestrator import loading, simulate
from orchestrator.build import pack_ssp
from orchestrator.stepping import SCHEMES
from ssp import SOURCES as SSP_SOURCES

RANDOM_CASES = 3000
PAPER_A_SYSTEMS = ("paperA_ncgpc_circle", "paperA_ctc_circle")
PAPER_A_FMUS = ("PointMassCDPR", "CircleTrajectory", "NCGPC", "CTC")
NO_KERNELS = f"plain-float code: no kernel library for {native.platform_tag()}"
RUN_PLAIN = """import json, os, sys
import numpy
from orchestrator import simulate
from orchestrator.loading import remove_unpacked_fmus
for ssp, scheme, out in json.load(open(sys.argv[1])):
    numpy.save(out, simulate(ssp, scheme=scheme)[0])
remove_unpacked_fmus()
os._exit(0)
"""


def _random_model(rng):
    """A robot with 3 to 8 anchors around the origin, at random angles and distances, in a random gravity."""
    n = rng.randint(3, 8)
    angles = sorted(rng.uniform(0.0, 2.0 * math.pi) for _ in range(n))
    radii = [rng.uniform(0.2, 0.6) for _ in range(n)]
    return PointMassModel(rng.uniform(0.005, 0.05), rng.uniform(0.005, 0.02),
                          tuple(r * math.cos(a) for r, a in zip(radii, angles)),
                          tuple(r * math.sin(a) for r, a in zip(radii, angles)),
                          tuple(rng.uniform(0.0, 2e-3) for _ in range(n)),
                          tuple(rng.uniform(0.0, 0.05) for _ in range(n)),
                          (rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)))


def _random_state(rng, model):
    weights = [rng.random() for _ in model.anchors_x]
    total = sum(weights)
    x = 0.9 * sum(w * a for w, a in zip(weights, model.anchors_x)) / total
    y = 0.9 * sum(w * a for w, a in zip(weights, model.anchors_y)) / total
    return (x, y, rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0))


def _random_hint(rng, n):
    """None, an active set the search would find, an edge of the zonotope (one cable free), or none free."""
    kind = rng.randrange(4)
    if kind == 0:
        return None
    if kind == 1:
        return rng.choice(active_sets(n))
    free = rng.randrange(n) if kind == 2 else -1
    return tuple(0 if i == free else rng.choice((-1, 1)) for i in range(n))


def _assert_same(kernel, plain, what):
    """Same structure, same discrete values, floats within 1e-12 relative."""
    assert type(kernel) is type(plain), what
    if isinstance(plain, (tuple, list)):
        assert len(kernel) == len(plain), what
        for k, p in zip(kernel, plain):
            _assert_same(k, p, what)
    elif isinstance(plain, float):
        both_nan = math.isnan(kernel) and math.isnan(plain)
        assert both_nan or math.isclose(kernel, plain, rel_tol=1e-12, abs_tol=0.0), (what, kernel, plain)
    else:
        assert kernel == plain, what


def test_kernels_give_the_plain_float_results_on_random_states(kernels):
    rng = random.Random(20260513)
    saturated = warm = 0
    for case in range(RANDOM_CASES):
        model = _random_model(rng)
        n = len(model.anchors_x)
        state = _random_state(rng, model)
        tau = [rng.uniform(-1.0, 10.0) for _ in range(n)]
        h = rng.choice((1e-3, 1e-4, 5e-3))
        what = (case, model, state, tau, h)
        _assert_same(kernels.step_state(state, tau, h, model), point_mass.step_state(state, tau, h, model), what)
        _assert_same(kernels.cable_outputs(*state, tau, model), point_mass.cable_outputs(*state, tau, model), what)
        # errors from 0.1 mm to 10 cm: forces within the bounds and beyond
        scale = 10.0 ** rng.uniform(-4.0, -1.0)
        reference = (state[0] + rng.uniform(-scale, scale), state[1] + rng.uniform(-scale, scale),
                     *(rng.uniform(-10.0 * scale, 10.0 * scale) for _ in range(4)))
        gains = (rng.uniform(10.0, 2000.0),) * 2, (rng.uniform(1.0, 100.0),) * 2
        lower = [rng.uniform(0.0, 0.5) for _ in range(n)]
        upper = [rng.uniform(1.0, 10.0) for _ in range(n)]
        hint = _random_hint(rng, n)
        arguments = (state, reference, *gains, model, lower, upper)
        plain = control.distributed_torques(*arguments, hint)
        _assert_same(kernels.distributed_torques(*arguments, hint), plain, what + arguments + (hint,))
        # warm-started as in a controller's next step, from the active set just found
        _assert_same(kernels.distributed_torques(*arguments, plain[3]),
                     control.distributed_torques(*arguments, plain[3]), what + arguments)
        saturated += plain[2]
        warm += plain[3] == hint
    assert 0.1 * RANDOM_CASES < saturated < 0.9 * RANDOM_CASES      # both branches well covered
    assert warm > 0.005 * RANDOM_CASES                             # random hints that happen to hold


def _joint_references_kernel(model, reference, lower, upper, hint):
    """``cdpr_point_mass_joint_references`` (the native BezierTrajectory's; no binding calls it) with the
    return values of :func:`cdpr.point_mass.references.joint_references`."""
    n = len(model.anchors_x)
    function = native.library().cdpr_point_mass_joint_references
    function.restype = ctypes.c_int
    sets = active_sets(n)
    parameters = (ctypes.c_double * size(MODEL, n=n))(model.mass, model.drum_radius, *model.anchors_x,
                                                       *model.anchors_y, *model.inertia, *model.damping,
                                                       *model.gravity)
    inputs = (ctypes.c_double * size(JOINT_INPUTS, n=n))(*reference, *lower, *upper)
    outputs, pattern = (ctypes.c_double * size(CIRCLE_OUTPUTS, n=n))(), (ctypes.c_byte * n)()
    found = function(n, parameters, inputs, len(sets), (ctypes.c_byte * (n * len(sets)))(*(c for p in sets for c in p)),
                     None if hint is None else (ctypes.c_byte * n)(*hint), outputs, pattern)
    if found == DOMAIN_ERROR:
        raise DomainError("the kernel refused the reference position")
    at = offsets(CIRCLE_OUTPUTS, n=n)
    part = [list(outputs[at[name]:at[name] + n]) for name in ("alpha", "alpha_dot", "alpha_ddot", "tensions")]
    assert list(outputs[:6]) == list(reference)                  # the reference copied into the outputs
    return (*part, bool(found & SATURATED), hint if found & HINTED else tuple(pattern))


def test_the_joint_references_kernel_gives_the_plain_float_results(kernels):
    """On random robots and reference motions, from random hints and warm-started: the joint references
    and tensions of :func:`cdpr.point_mass.references.joint_references`, saturated or not."""
    rng, cases = random.Random(20261222), RANDOM_CASES // 3
    saturated = 0
    for case in range(cases):
        model = _random_model(rng)
        n = len(model.anchors_x)
        x, y, vx, vy = _random_state(rng, model)
        reference = (x, y, vx, vy, rng.uniform(-100.0, 100.0), rng.uniform(-100.0, 100.0))
        lower = [rng.uniform(0.0, 0.5) for _ in range(n)]
        upper = [rng.uniform(1.0, 10.0) for _ in range(n)]
        hint = _random_hint(rng, n)
        plain = references.joint_references(reference, model, lower, upper, hint)
        what = (case, model, reference, lower, upper, hint)
        _assert_same(_joint_references_kernel(model, reference, lower, upper, hint), plain, what)
        _assert_same(_joint_references_kernel(model, reference, lower, upper, plain[5]),
                     references.joint_references(reference, model, lower, upper, plain[5]), what)
        saturated += plain[4]
    assert 0.1 * cases < saturated < 0.9 * cases                   # both branches well covered
    with pytest.raises(DomainError):
        _joint_references_kernel(model, (model.anchors_x[0], model.anchors_y[0], 0.0, 0.0, 0.0, 0.0), lower, upper,
                                 None)


def test_kernels_give_the_paper_a_robot_along_a_trajectory(kernels, paper_a_model):
    """Paper A's robot driven by its own controller from rest for 1 s: every step and output alike."""
    state, hint = (0.0, 0.2165, 0.0, 0.0), None
    lower, upper = [0.01] * 4, [10.0] * 4
    gains = (1000.0, 1000.0), (60.0, 60.0)
    for k in range(1000):
        t = k * 1e-3
        reference = (0.1 * math.sin(8 * t), 0.2165 - 0.1 + 0.1 * math.cos(8 * t), 0.8 * math.cos(8 * t),
                     -0.8 * math.sin(8 * t), -6.4 * math.sin(8 * t), -6.4 * math.cos(8 * t))
        arguments = (state, reference, *gains, paper_a_model, lower, upper)
        plain = control.distributed_torques(*arguments, hint)
        _assert_same(kernels.distributed_torques(*arguments, hint), plain, (t, state))
        tau, hint = plain[1], plain[3]
        _assert_same(kernels.cable_outputs(*state, tau, paper_a_model),
                     point_mass.cable_outputs(*state, tau, paper_a_model), (t, state))
        step = point_mass.step_state(state, tau, 1e-3, paper_a_model)
        _assert_same(kernels.step_state(state, tau, 1e-3, paper_a_model), step, (t, state))
        state = step


def _raised(function, *args):
    with pytest.raises(Exception) as raised:
        function(*args)
    return type(raised.value), str(raised.value)


@pytest.mark.parametrize("state, expected", [
    ((math.nan, 0.1, 0.0, 0.0), "end-effector position (nan, 0.1) m is not finite"),
    ((-0.325, 0.325, 0.0, 0.0), "end-effector at (-0.325, 0.325) m is on anchor (-0.325, 0.325) m"),
    ((0.0, 0.1, 1e200, 1e200), "end-effector position (nan, nan) m is not finite"),   # within the step
])
def test_kernels_report_the_plain_float_domain_errors(kernels, paper_a_model, state, expected):
    tau, lower, upper = [1.0] * 4, [0.01] * 4, [10.0] * 4
    reference = (0.0, 0.2, 0.0, 0.0, 0.0, 0.0)
    plain = _raised(point_mass.step_state, state, tau, 1e-3, paper_a_model)
    assert plain == (DomainError, expected)
    assert _raised(kernels.step_state, state, tau, 1e-3, paper_a_model) == plain
    if state[2] < 1e100:
        for kernel, reference_code, args in (
                (kernels.cable_outputs, point_mass.cable_outputs, (*state, tau, paper_a_model)),
                (kernels.distributed_torques, control.distributed_torques,
                 (state, reference, (1e3, 1e3), (60.0, 60.0), paper_a_model, lower, upper))):
            assert _raised(kernel, *args) == _raised(reference_code, *args) == plain


def test_values_beyond_floats_come_out_as_from_the_plain_float_code(kernels, paper_a_model):
    """A step ending beyond floats, and a force beyond floats, for the components to refuse."""
    state, tau = (0.0, 0.1, 10 ** 41.17, 0.0), [1.0] * 4        # every stage in the domain, the end not
    stepped = point_mass.step_state(state, tau, 1e-3, paper_a_model)
    assert not all(map(math.isfinite, stepped))
    _assert_same(kernels.step_state(state, tau, 1e-3, paper_a_model), stepped, state)
    args = ((0.0, 0.2, 0.0, 0.0), (1e307, 0.2, 0.0, 0.0, 0.0, 0.0), (1e3, 1e3), (60.0, 60.0), paper_a_model,
            [0.01] * 4, [10.0] * 4)
    plain = control.distributed_torques(*args)
    assert math.isinf(plain[0][0]) and math.isnan(plain[0][1])
    _assert_same(kernels.distributed_torques(*args), plain, args)


@pytest.mark.parametrize("rows", [1, 2, 3])
def test_the_distributions_c_twin_gives_the_plain_float_results(kernels, rows):
    """:func:`cdpr.tension_distribution.minimum_norm.tension_distribution` and its C twin on random
    structure matrices of 1 to 3 rows and 4 to 8 columns, feasible and not, cold and from hints."""
    twin = tension_kernels.kernels(native.library())
    rng = random.Random(rows)
    saturated = hinted = 0
    for case in range(1500):
        n = rng.randint(rows + 1, 8)
        structure = [[rng.uniform(-1.0, 1.0) for _ in range(n)] for _ in range(rows)]
        lower, upper = [rng.uniform(0.0, 0.5) for _ in range(n)], [rng.uniform(1.0, 10.0) for _ in range(n)]
        wrench = [rng.uniform(-6.0, 6.0) for _ in range(rows)]
        plain = minimum_norm.tension_distribution(structure, wrench, lower, upper)
        _assert_same(twin(structure, wrench, lower, upper), plain, (case, structure, wrench))
        for hint in (plain[2], tuple(rng.choice((-1, 0, 1)) for _ in range(n))):
            _assert_same(twin(structure, wrench, lower, upper, hint),
                         minimum_norm.tension_distribution(structure, wrench, lower, upper, hint), (case, hint))
        saturated += plain[1]
        hinted += twin(structure, wrench, lower, upper, plain[2])[2] is plain[2]
    assert 0.1 * 1500 < saturated < 0.9 * 1500 and hinted == 1500
    with pytest.raises(ValueError, match="a structure matrix of 4 rows"):
        twin([[1.0] * 5] * 4, [0.0] * 4, [0.0] * 5, [1.0] * 5)


def test_a_kernel_refusing_what_the_plain_float_code_accepts_is_an_error(paper_a_model, monkeypatch):
    """The one behaviour of every binding (:func:`cdpr.native.raise_as_plain`): where the kernel refuses its
    inputs, the plain-float code's error with its message (above); where that code accepts them, a
    RuntimeError naming the kernel, never the plain-float result in its place."""
    refusing = RefusingLibrary(DOMAIN_ERROR)
    monkeypatch.setattr(point_mass_kernels, "_kernels", lambda n: point_mass_kernels._Kernels(refusing, n))
    monkeypatch.setattr(point_mass_kernels, "_arrays", {})
    state, tau = (0.0, 0.1, 0.0, 0.0), [1.0] * 4
    with pytest.raises(RuntimeError, match=re.escape("the kernel of cdpr.point_mass.model.step_state refused its "
                                                     "inputs, the plain-float code did not")):
        point_mass_kernels._step_state(state, tau, 1e-3, paper_a_model)
    with pytest.raises(RuntimeError,
                       match=re.escape("the kernel of cdpr.point_mass.control.distributed_torques refused")):
        point_mass_kernels._distributed_torques(state, (0.0, 0.1, 0.0, 0.0, 0.0, 0.0), (1e3, 1e3), (60.0, 60.0),
                                                paper_a_model, [0.01] * 4, [10.0] * 4)
    with pytest.raises(RuntimeError,
                       match=re.escape("the kernel of cdpr.point_mass.references.circle_references refused")):
        point_mass_kernels._circle_references(0.0, (0.2, 1.0, 0.0, 0.0, 0.0), paper_a_model, [0.01] * 4, [10.0] * 4)


def test_without_a_compiler_the_build_says_why(tmp_path, monkeypatch):
    monkeypatch.setattr(native, "ROOT", Path(native.__file__).parent.parent)   # the sources, whatever a fixture chose
    monkeypatch.setenv("CC", "/bin/false")
    assert native.compile_library(tmp_path) is None
    assert native.compile_library.failure.startswith("/bin/false -O2 -fPIC -shared -std=c99 -ffp-contract=off failed")
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))
    assert native.compile_library(tmp_path) is None
    assert native.compile_library.failure.startswith("no C compiler found")
    assert list(tmp_path.iterdir()) == []
    assert native.compile_library(tmp_path, compiler="/bin/false") is None


def test_cdpr_native_0_forces_the_plain_float_code(kernels, monkeypatch):
    monkeypatch.setenv("CDPR_NATIVE", "0")
    assert native._open(native.FOLDER / native.library_name()) == (None, "plain-float code: CDPR_NATIVE=0")


@pytest.fixture(scope="module")
def plain_build(tmp_path_factory):
    """Paper A's FMUs and systems built where the C compiler fails (CC=/bin/false), with the build's log."""
    out = tmp_path_factory.mktemp("plain-build")
    log = _Messages()
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("CC", "/bin/false")
        fmus.build.LOG.addHandler(log)
        try:
            built = fmus.build.build_fmus(out / "fmus", "paperA", PAPER_A_FMUS)
        finally:
            fmus.build.LOG.removeHandler(log)
    ssps = {name: pack_ssp(SSP_SOURCES / f"{name}.ssd", built, out / f"{name}.ssp") for name in PAPER_A_SYSTEMS}
    return built, ssps, log.messages


class _Messages(logging.Handler):
    def __init__(self):
        super().__init__()
        self.messages = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def _logged(ssp, scheme):
    """Results of a run in this process and what each instance logged."""
    result, _ = simulate(ssp, scheme=scheme)
    return result, {name: list(loading._MESSAGES[name]) for name in ("plant", "controller")}


def test_fmus_bundle_the_kernel_library_and_a_build_without_compiler_bundles_none(built, plain_build):
    library = f"resources/cdpr/native/{native.library_name()}"
    for name in PAPER_A_FMUS:
        assert library in zipfile.ZipFile(built["fmus"][paper_fmu(name)]).namelist()
        assert library not in zipfile.ZipFile(plain_build[0][paper_fmu(name)]).namelist()
    assert plain_build[2] == ["FMUs built without native kernels, they run the plain-float code: /bin/false -O2 "
                              "-fPIC -shared -std=c99 -ffp-contract=off failed (exit status 1): no output"]


@pytest.fixture(scope="module")
def runs_told_plain(built, tmp_path_factory):
    """The kernel build's paper A runs in a new process with CDPR_NATIVE=0."""
    out = tmp_path_factory.mktemp("told-plain")
    cases = [(str(built["ssps"][name]), scheme, str(out / f"{name}-{scheme}.npy"))
             for name in PAPER_A_SYSTEMS for scheme in SCHEMES]
    (out / "cases.json").write_text(json.dumps(cases))
    done = subprocess.run([sys.executable, "-c", RUN_PLAIN, str(out / "cases.json")], capture_output=True,
                          text=True, timeout=300, env={**os.environ, "CDPR_NATIVE": "0"})
    assert done.returncode == 0, done.stderr
    return {(name, scheme): np.load(out / f"{name}-{scheme}.npy") for name in PAPER_A_SYSTEMS for scheme in SCHEMES}


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("system", PAPER_A_SYSTEMS)
def test_fmus_with_kernels_give_the_plain_float_results(built, plain_build, runs_told_plain, system, scheme):
    with_kernels, logged = _logged(built["ssps"][system], scheme)
    assert logged == {name: [f"native kernels {native.library_name()}"] for name in ("plant", "controller")}
    without, logged = _logged(plain_build[1][system], scheme)
    assert logged == {name: [NO_KERNELS] for name in ("plant", "controller")}
    told_plain = runs_told_plain[system, scheme]
    assert with_kernels.dtype.names == without.dtype.names == told_plain.dtype.names
    for name in without.dtype.names:
        assert np.array_equal(told_plain[name], without[name]), name
        if without[name].dtype.kind == "f":
            np.testing.assert_allclose(with_kernels[name], without[name], rtol=1e-12, atol=0.0, err_msg=name)
        else:
            assert np.array_equal(with_kernels[name], without[name]), name
    assert without["controller.saturated"].any() and not without["controller.saturated"].all()
