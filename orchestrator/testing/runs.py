"""Runs for tests: a system co-simulated once for the same system and settings, kept on disk and in memory.

A run is keyed by its settings (:func:`settings`): the SSP's content (a digest of the archive or the folder's
files), the parameter sets' and replacement FMUs' contents, every override with its type, the scheme, step,
start and stop time and the metrics' windows. The first request runs it and writes its folder under the cache
(``results.npy``, ``metrics.json``, ``parameters.json``, ``run.json``), holding a lock on it; any later request
with the same key, in this process or another one sharing the cache folder (pytest-xdist's workers), reads
that folder. Without ``fcntl`` (Windows) there is no lock: each process may run it once.
"""
import contextlib
import hashlib
import json
import os
import re
import shutil
import zipfile
from collections import OrderedDict
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import read_model_description
from lxml import etree
from numpy.typing import NDArray

from orchestrator.errors import SimulationError, SSPError
from orchestrator.results import Result, column_names, metrics, write_json
from orchestrator.ssp import NS, FMIValue, extract, read_ssd, required_attribute, unpacked
from orchestrator.stepping import SCHEMES, simulate

_MEMORY: "OrderedDict[str, Run]" = OrderedDict()   # key -> run, this process's most recently read
MEMORY_RUNS = 32                  # runs kept in memory; the others are read again from the cache folder
IDENTITY_SKIPPED = ("documentation/",)   # FMU entries that do not change what it computes
# attributes of a model description that change at every build of the same component
BUILD_STAMPS = re.compile(r'\s(?:guid|generationDateAndTime)="[^"]*"')


@dataclass(frozen=True)
class Run:
    """One co-simulation as a test reads it.

    ``run["plant.x"]`` is a column (``component.variable``, as ``results.csv`` names it), ``run.time`` the time
    (s); ``metrics`` is what ``metrics.json`` holds (:func:`orchestrator.results.metrics`), ``parameters``
    ``{component: {parameter: value}}`` as the run set them (``parameters.json``), ``settings`` what it was
    run with (the cache key), ``fmus`` ``{component: identity}`` of the FMUs that made it (:func:`identities`),
    ``units`` per column. ``output_dir`` is where a failing assertion saves its plot (the test's own
    ``tmp_path`` when the run came from the ``cosim`` fixture); ``sample`` the swept values of a sweep's run.
    """
    system: str
    data: Result = field(repr=False)
    metrics: dict[str, Any] = field(repr=False)
    parameters: dict[str, dict[str, Any]] = field(repr=False)
    settings: dict[str, Any] = field(repr=False)
    fmus: dict[str, dict[str, Any]] = field(repr=False)
    units: dict[str, str] = field(repr=False)
    folder: Path
    output_dir: Path | None = None
    sample: dict[str, float] | None = None

    def __getitem__(self, column: str) -> NDArray[np.float64]:
        if column not in column_names(self.data):
            raise KeyError(f"{column!r} is not a column of the run of {self.system}; its columns: "
                           f"{', '.join(column_names(self.data))}")
        return self.data[column]

    @property
    def time(self) -> NDArray[np.float64]:
        """The communication points, s."""
        return self.data["time"]

    @property
    def columns(self) -> tuple[str, ...]:
        """Every column but ``time``."""
        return column_names(self.data)[1:]

    def matching(self, pattern: str) -> list[str]:
        """The columns matching a shell-style pattern, e.g. ``"plant.T[[]*"`` (``[`` quoted as ``[[]``) or
        ``"controller.tau*"``."""
        return [c for c in self.columns if fnmatchcase(c, pattern)]

    @property
    def completed(self) -> bool:
        """Whether the run reached its stop time (``metrics["status"] == "completed"``)."""
        return self.metrics["status"] == "completed"


def digest(path: str | os.PathLike[str]) -> str:
    """sha256 (hex) of a file's bytes, or of a folder's files (names and bytes, in order)."""
    path = Path(path)
    h = hashlib.sha256()
    if path.is_dir():
        for item in sorted(p for p in path.rglob("*") if p.is_file()):
            h.update(str(item.relative_to(path)).encode() + b"\0")
            h.update(item.read_bytes())
    else:
        h.update(path.read_bytes())
    return h.hexdigest()


def settings(ssp: str | os.PathLike[str], stop_time: float | None = None, step: float | None = None,
             scheme: str = "ordered", start_time: float | None = None, ssv: Sequence = (),
             overrides: Mapping[str, float | bool | str] | None = None,
             components: Mapping[str, str | os.PathLike[str]] | None = None,
             windows: Iterable[tuple[float, float]] = ()) -> dict[str, Any]:
    """The settings of a run as plain data, checked: what it is keyed by and what :func:`run` runs.

    ``overrides`` is ``{component.variable: value}``, each value a Python value of the variable's FMI type
    or text as ``--set`` takes it, typed as the FMU declares the variable when it is bound
    (:func:`orchestrator.binding.override`); ``components`` ``{component: FMU path}`` replaces those
    components' FMUs; ``windows`` are metrics.json's extra error windows (s).

    Raises
    ------
    SSPError
        Naming the setting and the value.
    """
    if scheme not in SCHEMES:
        raise SSPError(f"scheme {scheme!r}: choose one of {', '.join(SCHEMES)}")
    overrides = overrides or {}
    for name, value in overrides.items():
        if not isinstance(value, (bool, str, int, float, np.integer, np.floating)):
            raise SSPError(f"set {name}={value!r}: a value is a number, a bool or a str")
    sets = []
    for entry in ssv:
        component, path = entry if isinstance(entry, tuple) else (None, entry)
        path = Path(path)
        sets.append([component, str(path.resolve() if path.is_file() else path),
                     digest(path) if path.is_file() else None])
    replaced = {}
    for component, fmu in sorted((components or {}).items()):
        if not Path(fmu).is_file():
            raise SSPError(f"components: {component} = {fmu}: no such FMU")
        replaced[component] = [str(Path(fmu).resolve()), digest(fmu)]
    ssp = Path(ssp)
    if not ssp.exists():
        raise SSPError(f"{ssp}: no such SSP file or folder")
    return {"ssp": str(ssp.resolve()), "ssp_digest": digest(ssp), "stop_time": _seconds(stop_time),
            "step": _seconds(step), "scheme": scheme, "start_time": _seconds(start_time), "ssv": sets,
            "set": {name: _plain(value) for name, value in sorted(overrides.items())},
            "set_types": {name: type(_plain(value)).__name__ for name, value in sorted(overrides.items())},
            "components": replaced, "windows": [[float(a), float(b)] for a, b in windows]}


def _seconds(value: float | None) -> float | None:
    return None if value is None else float(value)


def _plain(value: FMIValue | np.integer | np.floating) -> FMIValue:
    """An override as JSON keeps it, as it was given (numpy's numbers as Python's)."""
    if isinstance(value, (bool, str)):
        return value
    return int(value) if isinstance(value, (int, np.integer)) else float(value)


def key(run_settings: Mapping[str, Any]) -> str:
    """The cache key of a run's settings (hex)."""
    return hashlib.sha256(json.dumps(run_settings, sort_keys=True).encode()).hexdigest()[:24]


@contextlib.contextmanager
def locked(path: str | os.PathLike[str]) -> Iterator[None]:
    """Hold an exclusive lock on the file ``path`` (created) for the time of the block: one process of those
    sharing a cache folder does a piece of work, the others wait and then find it done."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:           # no lock: each process does the work itself
        yield
        return
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def run(run_settings: Mapping[str, Any], cache: str | os.PathLike[str], name: str | None = None) -> Run:
    """The run of ``run_settings`` (:func:`settings`): from this process's memory, else from the cache folder,
    else co-simulated and written there.

    A run that fails part-way is kept too, with ``metrics["status"]`` failed and ``metrics["error"]``; bad
    input raises :class:`SSPError` and is not kept.
    """
    run_key = key(run_settings)
    if run_key in _MEMORY:
        _MEMORY.move_to_end(run_key)
        return _MEMORY[run_key]
    folder = Path(cache) / "runs" / run_key
    with locked(folder.with_suffix(".lock")):
        if not (folder / "run.json").is_file():
            _simulate_into(folder, run_settings, name)
        found = read_run(folder)
    _MEMORY[run_key] = found
    while len(_MEMORY) > MEMORY_RUNS:
        _MEMORY.popitem(last=False)
    return found


def _simulate_into(folder: Path, run_settings: Mapping[str, Any], name: str | None) -> None:
    options = {"stop_time": run_settings["stop_time"], "step": run_settings["step"],
               "scheme": run_settings["scheme"], "start_time": run_settings["start_time"],
               "ssv": [(c, p) if c else p for c, p, _ in run_settings["ssv"]], "overrides": run_settings["set"]}
    partial = folder.with_name(folder.name + ".partial")
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    ssp = Path(run_settings["ssp"])
    if run_settings["components"]:
        ssp = replaced_components(ssp, {c: p for c, (p, _) in run_settings["components"].items()}, partial / "system")
    try:
        result, info = simulate(ssp, **options)
    except SimulationError as exc:
        if exc.result is None:
            raise
        result, info = exc.result, dict(exc.info, status=exc.info.get("status", "failed"), error=str(exc))
    summary = metrics(result, info, [tuple(w) for w in run_settings["windows"]])
    np.save(partial / "results.npy", result)
    write_json(partial / "metrics.json", summary)
    write_json(partial / "parameters.json", {"components": info["parameters"]})
    write_json(partial / "run.json", {"system": name or info["system"] or ssp.stem, "settings": run_settings,
                                      "fmus": identities(ssp), "units": info["units"]})
    shutil.rmtree(folder, ignore_errors=True)
    os.replace(partial, folder)


def read_run(folder: str | os.PathLike[str]) -> Run:
    """A run folder written by :func:`run` (``results.npy``) or by a sweep (``results.csv``) as a :class:`Run`,
    its columns read-only: the tests that read the same run share them."""
    folder = Path(folder)
    described = json.loads((folder / "run.json").read_text())
    if (folder / "results.npy").is_file():
        data = np.load(folder / "results.npy", allow_pickle=False)
    else:
        from orchestrator.results import read_csv
        data = read_csv(folder / "results.csv")
    data.flags.writeable = False
    recorded = json.loads((folder / "parameters.json").read_text())
    return Run(system=described["system"], data=data, metrics=json.loads((folder / "metrics.json").read_text()),
               parameters=recorded["components"], settings=described["settings"], fmus=described["fmus"],
               units=described["units"], folder=folder, sample=recorded.get("sample"))


def for_test(found: Run, output_dir: str | os.PathLike[str]) -> Run:
    """The same run, its failure plots going to ``output_dir``."""
    return replace(found, output_dir=Path(output_dir))


def identities(ssp: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """``{component: identity}`` of the FMUs of an SSP: ``fmu`` (file name), ``guid``, ``version`` (the model
    description's, None where it gives none), ``model`` (its modelName), ``generation_tool`` and ``files``:
    a digest (sha256, 16 hex digits) of every file of the FMU, the model description's without its build
    stamps (GUID and generation time, which change at every build of the same component) and without
    ``documentation/``. Two builds of the same component from the same files have the same ``files``."""
    found = {}
    with unpacked(ssp) as folder:
        system = read_ssd(folder)
        for name, component in system.components.items():
            description = read_model_description(str(component.source), validate=False)
            files = {}
            with zipfile.ZipFile(component.source) as archive:
                for entry in sorted(archive.namelist()):
                    if entry.endswith("/") or entry.startswith(IDENTITY_SKIPPED):
                        continue
                    data = archive.read(entry)
                    if entry == "modelDescription.xml":
                        data = BUILD_STAMPS.sub("", data.decode("utf-8")).encode()
                    files[entry] = hashlib.sha256(data).hexdigest()[:16]
            found[name] = {"fmu": component.source.name, "guid": description.guid, "version": description.version,
                           "model": description.modelName, "generation_tool": description.generationTool,
                           "files": files}
    return found


def replaced_components(ssp: str | os.PathLike[str], components: Mapping[str, str | os.PathLike[str]],
                        destination: str | os.PathLike[str]) -> Path:
    """An unpacked copy of ``ssp`` in ``destination`` whose components ``components`` (``{name: FMU path}``)
    run the given FMUs (``resources/<file name>``), the one ``source`` of each changed in the SSD.

    Raises
    ------
    SSPError
        A component the system does not have.
    """
    destination = Path(destination)
    destination.mkdir(parents=True)
    if Path(ssp).is_dir():
        shutil.copytree(ssp, destination, dirs_exist_ok=True)
    else:
        extract(ssp, destination)
    ssd = destination / "SystemStructure.ssd"
    tree = etree.parse(str(ssd))
    present = {required_attribute(c, "name"): c for c in tree.getroot().iterfind(".//ssd:Component", NS)}
    for name, fmu in components.items():
        if name not in present:
            raise SSPError(f"components: {ssp} has no component {name!r} ({', '.join(present)})")
        (destination / "resources").mkdir(exist_ok=True)
        shutil.copyfile(fmu, destination / "resources" / Path(fmu).name)
        present[name].set("source", f"resources/{Path(fmu).name}")
    tree.write(str(ssd), xml_declaration=True, encoding="UTF-8")
    return destination


def resolve(system: str | os.PathLike[str], named: Mapping[str, str | os.PathLike[str]],
            build_dir: str | os.PathLike[str]) -> Path:
    """The SSP of ``system``: a name of ``named`` (the ``cosim_systems`` fixture), an ``.ssp`` or an unpacked SSP
    folder, or the name of a shipped system, built into ``build_dir`` (:func:`shipped_system`).

    Raises
    ------
    SSPError
        Naming what it is not.
    """
    from orchestrator.catalogue import ssp_names

    if str(system) in named:
        return Path(named[str(system)])
    if Path(system).exists():
        return Path(system)
    if str(system) in ssp_names():
        return shipped_system(str(system), build_dir)
    mine = f"a name of the cosim_systems fixture ({', '.join(named)}), " if named else ""
    raise SSPError(f"{system}: not {mine}an .ssp file or SSP folder, nor a shipped system "
                   f"({', '.join(ssp_names())})")


def shipped_system(name: str, build_dir: str | os.PathLike[str]) -> Path:
    """``build_dir/ssp/<name>.ssp``, built unless it is there: the FMUs of the robots it uses (each robot's
    once, into ``build_dir/fmus``) and the archive, as ``cdpr-cosim build`` packs it. Under a lock: one process
    of those sharing ``build_dir`` builds."""
    from fmus.build import split_fmu_name
    from orchestrator.build import build_fmus_of, fmu_sources, pack_ssp
    from orchestrator.catalogue import shipped_resources
    from ssp import SOURCES

    build_dir = Path(build_dir)
    target = build_dir / "ssp" / f"{name}.ssp"
    with locked(build_dir / "build.lock"):
        if target.is_file():
            return target
        ssd = SOURCES / f"{name}.ssd"
        fmus: dict[str, Path] = {}
        for robot in sorted({parts[0] for source in fmu_sources(ssd) if (parts := split_fmu_name(Path(source).stem))}):
            done = build_dir / "fmus" / f"{robot}.built"
            if done.is_file():
                fmus |= {p.stem: p for p in (build_dir / "fmus").glob(f"{robot}_*.fmu")}
            else:
                fmus |= build_fmus_of([robot], build_dir / "fmus")
                done.write_text("")
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_suffix(".partial")
        pack_ssp(ssd, fmus, partial, [SOURCES / "parameters" / f for f in shipped_resources().get(name, [])])
        os.replace(partial, target)
    return target


def build_robot_files(robots: Sequence[str | os.PathLike[str]], cache: str | os.PathLike[str]) -> dict[str, Any]:
    """``cdpr-cosim build --robot`` of ``robots`` (files or bundled names) into a folder of ``cache`` keyed by
    their contents, once (under a lock): :func:`orchestrator.build.build_robots`'s answer, ``"out"`` the folder."""
    from cdpr.robot import robot_path
    from orchestrator.build import build_robots

    paths = [robot_path(robot) for robot in robots]
    folder = Path(cache) / "robots" / hashlib.sha256("".join(digest(p) for p in paths).encode()).hexdigest()[:16]
    answer = folder / "built.json"
    with locked(folder.with_suffix(".lock")):
        if not answer.is_file():
            shutil.rmtree(folder, ignore_errors=True)
            built = build_robots(paths, folder)
            write_json(answer, {kind: {k: str(v) for k, v in entries.items()} for kind, entries in built.items()})
    built = json.loads(answer.read_text())
    return {"fmus": {k: Path(v) for k, v in built["fmus"].items()},
            "ssps": {k: Path(v) for k, v in built["ssps"].items()},
            "refused": built["refused"], "motionless": built["motionless"], "out": folder}
