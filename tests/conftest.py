import fcntl
import importlib
import os
import pickle
import shutil
import sys
import tempfile

import pytest

import cdpr.point_mass.kernels
from cdpr import native
from cdpr.point_mass.model import point_mass_model
from cdpr.robot import load_robot
from helpers.commands import cli
from helpers.hostile import unpack
from helpers.robot_files import HELD_TRIANGLE
from orchestrator import loading, simulate
from orchestrator.build import build_all
from orchestrator.results import metrics


def once_per_run(request, tmp_path_factory, name, make):
    """``make(folder)``, a build, made once per test run: under pytest-xdist the
    first worker to ask makes it (with all cores: the builds compile in parallel) while the others wait for
    it, then every worker takes its paths."""
    if not hasattr(request.config, "workerinput"):                  # not a pytest-xdist worker
        return make(tmp_path_factory.mktemp(name))
    root = tmp_path_factory.getbasetemp().parent
    record = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not record.exists():
            record.write_bytes(pickle.dumps(make(root / name)))
    return pickle.loads(record.read_bytes())


@pytest.fixture(scope="session")
def built(request, tmp_path_factory):
    """Every FMU and SSP, built once per test run as a user's ``cdpr-cosim build`` would."""
    return once_per_run(request, tmp_path_factory, "build", build_all)


@pytest.fixture(scope="session")
def ncgpc_ssp(built):
    return built["ssps"]["paperA_ncgpc_circle"]


@pytest.fixture(scope="session")
def ctc_ssp(built):
    return built["ssps"]["paperA_ctc_circle"]


@pytest.fixture(scope="session")
def paper_a_model():
    return point_mass_model(load_robot("paperA"))


@pytest.fixture(scope="session")
def triangle(tmp_path_factory):
    """A user's robot file, not bundled: the held triangle of tests/helpers/robot_files.py."""
    path = tmp_path_factory.mktemp("robot") / "triangle.toml"
    path.write_text(HELD_TRIANGLE)
    return path


@pytest.fixture(scope="session")
def triangle_build(triangle, tmp_path_factory):
    """``cdpr-cosim build --robot`` of :func:`triangle`, once per test session: its FMUs and SSPs."""
    out = tmp_path_factory.mktemp("triangle-build")
    run = cli("build", "--robot", triangle, "--out", out)
    assert run.returncode == 0, run.stderr
    return out


@pytest.fixture(scope="module")
def kernels(tmp_path_factory):
    """:mod:`cdpr.point_mass.kernels` on a kernel library compiled from a copy of the kernel sources
    (every package's ``*.c`` and ``*.h``) into its ``native`` folder, as an FMU's copy of ``cdpr`` holds them."""
    root = tmp_path_factory.mktemp("cdpr")
    for source in (*native.ROOT.glob("*/*.c"), *native.ROOT.glob("*/*.h")):
        (root / source.parent.name).mkdir(exist_ok=True)
        shutil.copy(source, root / source.parent.name)
    saved = native.ROOT, native.FOLDER, native._loaded
    native.ROOT, native.FOLDER, native._loaded = root, root / "native", None
    try:
        assert native.compile_library(native.FOLDER) is not None, native.compile_library.failure
        assert native.implementation() == f"native kernels {native.library_name()}"
        yield importlib.reload(cdpr.point_mass.kernels)
    finally:
        native.ROOT, native.FOLDER, native._loaded = saved
        importlib.reload(cdpr.point_mass.kernels)


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """A temporary directory of this test's own (``tempfile`` puts new folders there), so that what
    the readers leave behind is seen, not mixed with other processes' files."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    loading._extraction_root()      # the process's folder of unpacked FMUs lives on elsewhere
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


@pytest.fixture
def ssp_folder(ncgpc_ssp, tmp_path):
    """The built NCGPC system unpacked into a folder a test may edit."""
    return unpack(ncgpc_ssp, tmp_path / "system")


@pytest.fixture
def no_fmu_stepped(monkeypatch):
    """Fail the test if an FMU is instantiated, let alone stepped."""
    def refuse(*args, **kwargs):
        raise AssertionError("an FMU was instantiated although the input was refused")
    monkeypatch.setattr(loading, "FMU2Slave", refuse)


@pytest.fixture(scope="session")
def paper_b_run(built):
    """``run(system, ssv=(), **options)`` -> ``(result, info, metrics)`` of a built paper B SSP, cached."""
    cache = {}

    def run(system, ssv=(), **options):
        key = (system, tuple(ssv), repr(sorted(options.items())))
        if key not in cache:
            result, info = simulate(built["ssps"][system], ssv=list(ssv), **options)
            cache[key] = result, info, metrics(result, info)
        return cache[key]

    return run


_EXIT_STATUS = []


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS.append(int(exitstatus))


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Leave without native library teardown, as the CLI does (see orchestrator.cli.console_main):
    pythonfmu's per-library threads can make glibc abort at exit after every test has passed."""
    if _EXIT_STATUS:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS[-1])


@pytest.fixture(scope="session")
def native_built(request, built, tmp_path_factory):
    """``build --native`` of the shipped build: ``{"native_fmus": {stem: path}, "native_ssps": {system: path}}``."""
    from orchestrator.build import build_native, shipped_systems
    return once_per_run(request, tmp_path_factory, "native-build",
                        lambda folder: build_native(folder, built["fmus"], shipped_systems()))
