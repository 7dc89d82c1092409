"""The pytest plugin of cdpr-cosim (entry point ``pytest11``): fixtures that run systems once per session,
a marker that makes one test per run of a sweep file, and golden results (docs/testing.md).

Fixtures: ``cosim`` (run a system: a shipped name, an ``.ssp`` or an unpacked SSP folder), ``cosim_build``
(``cdpr-cosim build --robot`` once per session), ``cosim_systems`` (override it to name systems of one's own),
``cosim_golden`` (a run against its golden file, pytest-regressions'), ``cosim_sweep_run`` (the run of a test
marked ``cosim_sweep``). Options: ``--cosim-workers N`` or ``--cosim-scheduler ADDRESS`` (sweeps on dask),
``--cosim-build DIR`` (where shipped systems are built or found). Runs are cached on disk in the session's
temporary folder, which pytest-xdist's workers share, and in each process's memory.

This module is loaded into every pytest session of an environment that has the package: it imports only
pytest and the standard library, and the engine when a fixture is first used.
"""
import atexit
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import pytest

if TYPE_CHECKING:       # the engine is imported when a fixture is first used
    from orchestrator.testing.runs import Run

MARKER = "cosim_sweep"
Systems = Mapping[str, str | os.PathLike[str]]      # {name: SSP path}, the cosim_systems fixture's


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("cdpr-cosim", "cdpr-cosim co-simulation tests")
    group.addoption("--cosim-workers", type=int, metavar="N", help="run the cases of sweeps (tests marked "
                    "cosim_sweep) on N local dask worker processes instead of in the test process")
    group.addoption("--cosim-scheduler", metavar="ADDRESS", help="run the cases of sweeps on this dask "
                    "scheduler, e.g. tcp://10.0.0.5:8786")
    group.addoption("--cosim-build", metavar="DIR", type=Path, help="where the shipped systems that tests name "
                    "are built, or found when DIR/ssp/<name>.ssp exists (default: the session's temporary folder)")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", f"{MARKER}(path): one test per run of the sweep file at path (relative to the "
                            "test file's folder, else to the rootdir), its run in the cosim_sweep_run fixture")
    workers, scheduler = config.getoption("cosim_workers"), config.getoption("cosim_scheduler")
    if workers is not None and scheduler is not None:
        raise pytest.UsageError("--cosim-workers and --cosim-scheduler: give one of them")
    if workers is not None and workers < 1:
        raise pytest.UsageError(f"--cosim-workers {workers}: at least 1")


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    marker = metafunc.definition.get_closest_marker(MARKER)
    if marker is None:
        return
    if "cosim_sweep_run" not in metafunc.fixturenames:
        raise pytest.UsageError(f"{metafunc.definition.nodeid}: a test marked {MARKER} takes the cosim_sweep_run "
                                f"fixture (the run of its case)")
    if len(marker.args) != 1:
        raise pytest.UsageError(f"{metafunc.definition.nodeid}: {MARKER}(path) takes one sweep file")
    from orchestrator.testing.sweeps import case_id, cases

    path = _sweep_file(marker.args[0], Path(metafunc.definition.path).parent, metafunc.config.rootpath)
    found = cases(path)
    metafunc.parametrize("cosim_sweep_case", found, ids=[case_id(c) for c in found])


def _sweep_file(given: str, here: Path, root: Path) -> Path:
    for candidate in (Path(given), here / given, root / given):
        if candidate.is_file():
            return candidate
    raise pytest.UsageError(f"{MARKER}({given!r}): no such sweep file here ({here}) or in the rootdir ({root})")


_EXIT_STATUS: list[int] = []   # of every session this process ran, the outermost last


def pytest_sessionfinish(session: pytest.Session, exitstatus: int | pytest.ExitCode) -> None:
    _EXIT_STATUS.append(int(exitstatus))
    if len(_EXIT_STATUS) == 1 and "orchestrator.loading" in sys.modules:
        atexit.register(_exit_without_native_teardown)


def _exit_without_native_teardown() -> NoReturn:
    """Leave with pytest's exit status, skipping the native teardown, once FMUs ran in this process: pythonfmu's
    binaries start a thread per loaded library, and glibc was seen to abort freeing their storage at exit
    ("corrupted double-linked list", status -6) after every test had passed (as orchestrator.cli.console_main).
    The unpacked FMUs are removed first, as their own exit handler would."""
    sys.modules["orchestrator.loading"].remove_unpacked_fmus()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS[-1])


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    sweeps = sys.modules.get("orchestrator.testing.sweeps")
    for line in sweeps.ENGINE_RUNS if sweeps else ():
        terminalreporter.write_line(f"cdpr-cosim: sweep {line}")


@pytest.fixture(scope="session")
def cosim_systems() -> Systems:
    """``{name: SSP path}``: systems of one's own that ``cosim(name)`` and sweep files may name. Empty; override
    it (session scope) in a conftest.py, e.g. with the systems ``cosim_build`` made."""
    return {}


@pytest.fixture(scope="session")
def cosim_cache(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder of the session's runs and builds: in the session's temporary folder, the one pytest-xdist's
    workers share when they run it (a worker's config has ``workerinput``; its environment variables are
    inherited by any pytest it starts, which is no worker)."""
    base = tmp_path_factory.getbasetemp()
    return (base.parent if hasattr(request.config, "workerinput") else base) / "cdpr-cosim"


@pytest.fixture(scope="session")
def _cosim_shipped(request: pytest.FixtureRequest, cosim_cache: Path) -> Path:
    return request.config.getoption("cosim_build") or cosim_cache / "shipped"


@pytest.fixture(scope="session")
def cosim_build(cosim_cache: Path) -> Callable[..., dict[str, Any]]:
    """``cosim_build(robot, ...)``: ``cdpr-cosim build --robot`` of robot files (or bundled names), once per
    session for the same files' contents. Returns ``{"fmus": {stem: path}, "ssps": {system: path}, "refused":
    {system: reason}, "motionless": {system: reason}, "out": folder}``."""
    def build(*robots: str | os.PathLike[str]) -> dict[str, Any]:
        from orchestrator.testing.runs import build_robot_files

        return build_robot_files(robots, cosim_cache)
    return build


@pytest.fixture
def cosim(cosim_systems: Systems, cosim_cache: Path, _cosim_shipped: Path, tmp_path: Path) -> Callable[..., "Run"]:
    """``cosim(system, stop_time=, step=, scheme=, start_time=, ssv=, set=, components=, windows=,
    allow_failure=False)``: the :class:`orchestrator.testing.Run` of a system, run once per session for the same
    system and settings.

    ``system`` is a shipped system's name, an ``.ssp``, an unpacked SSP folder or a name of ``cosim_systems``;
    ``set`` overrides parameters (``{"controller.horizon": 0.02, "controller.preload": False, "plant.cable_model":
    "rigid"}``: values of each variable's FMI type, or text as ``--set`` takes it, ``"false"``);
    ``ssv`` parameter sets as ``cdpr-cosim run --ssv`` (paths, or ``(component, path)``); ``components``
    ``{component: FMU path}`` runs one's own FMU in place of a component; ``windows`` adds metrics.json's error
    windows (s). A run that fails part-way fails the test, saying where and why, unless ``allow_failure``.
    """
    def run_system(system: str | os.PathLike[str], *, stop_time: float | None = None, step: float | None = None,
                   scheme: str = "ordered", start_time: float | None = None,
                   ssv: Sequence[str | os.PathLike[str] | tuple[str, str | os.PathLike[str]]] = (),
                   set: Mapping[str, float | bool | str] | None = None,
                   components: Mapping[str, str | os.PathLike[str]] | None = None,
                   windows: Iterable[tuple[float, float]] = (), allow_failure: bool = False) -> "Run":
        __tracebackhide__ = True
        from orchestrator.testing import runs

        ssp = runs.resolve(system, cosim_systems, _cosim_shipped)
        found = runs.run(runs.settings(ssp, stop_time=stop_time, step=step, scheme=scheme, start_time=start_time,
                                       ssv=ssv, overrides=set, components=components, windows=windows), cosim_cache)
        if not found.completed and not allow_failure:
            pytest.fail(f"the run of {system} stopped at t = {found.time[-1]:.6g} s: {found.metrics['error']}",
                        pytrace=False)
        return runs.for_test(found, tmp_path)
    return run_system


@pytest.fixture
def cosim_golden(request: pytest.FixtureRequest) -> Callable[..., None]:
    """``cosim_golden(run, columns=None, tolerances=None, every=None, rows=101, basename=None)``: the run's
    columns (patterns allowed; all by default) at ``rows`` rows (or every ``every`` s) against the test's golden
    file, written on the first run and by ``--force-regen`` (pytest-regressions' ``num_regression``), with the
    identities of the FMUs that made it beside it; ``tolerances`` ``{column or pattern: atol or {"atol", "rtol"}}``
    (default rtol 1e-9, atol 1e-12)."""
    try:
        num_regression = request.getfixturevalue("num_regression")
    except pytest.FixtureLookupError:
        pytest.fail("cosim_golden needs pytest-regressions (and pandas): pip install 'cdpr-cosim[testing]'",
                    pytrace=False)

    def check(run: "Run", columns: Sequence[str] | None = None,
              tolerances: Mapping[str, float | Mapping[str, float]] | None = None, every: float | None = None,
              rows: int = 101, basename: str | None = None) -> None:
        __tracebackhide__ = True
        from orchestrator.testing.golden import check as golden_check

        golden_check(run, num_regression, request, columns, tolerances, every, rows, basename)
    return check


@pytest.fixture
def cosim_sweep_case() -> dict[str, Any]:
    """The case of a test marked ``cosim_sweep`` (parametrized by the marker, which gives its value)."""
    pytest.fail(f"cosim_sweep_run is the run of a test marked @pytest.mark.{MARKER}(path)", pytrace=False)


_ENGINE_BATCHES: "dict[str, dict[str, Run]]" = {}   # sweep file -> {case id: run}, the cases this process ran on dask


@pytest.fixture
def cosim_sweep_run(request: pytest.FixtureRequest, cosim_sweep_case: Mapping[str, Any], cosim_systems: Systems,
                    cosim_cache: Path, _cosim_shipped: Path, tmp_path: Path) -> "Run":
    """The :class:`orchestrator.testing.Run` of this test's case of its ``cosim_sweep`` file (``.sample`` the
    swept values): in this process, or, with ``--cosim-workers`` or ``--cosim-scheduler``, on dask with every
    other case of the same file collected in this session."""
    from orchestrator.testing import runs, sweeps

    def resolve(system: str) -> Path:
        return runs.resolve(system, cosim_systems, _cosim_shipped)

    workers, scheduler = request.config.getoption("cosim_workers"), request.config.getoption("cosim_scheduler")
    if workers is None and scheduler is None:
        return runs.for_test(sweeps.in_process(cosim_sweep_case, resolve, cosim_cache), tmp_path)
    sweep = cosim_sweep_case["sweep"]
    if sweep not in _ENGINE_BATCHES:
        # the parameters of every collected test (a parametrized test's callspec holds them)
        params = (getattr(getattr(item, "callspec", None), "params", {}) for item in request.session.items)
        batch = [p["cosim_sweep_case"] for p in params
                 if "cosim_sweep_case" in p and p["cosim_sweep_case"]["sweep"] == sweep]
        _ENGINE_BATCHES[sweep] = sweeps.on_engine(batch, resolve, cosim_cache, workers, scheduler)
    return runs.for_test(_ENGINE_BATCHES[sweep][sweeps.case_id(cosim_sweep_case)], tmp_path)
