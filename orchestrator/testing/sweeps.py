"""One test per run of a sweep file (:mod:`orchestrator.sweep`): the cases, and their runs, in process or on dask.

A case is one sample on one of the sweep's systems, in the sweep's order (:func:`orchestrator.sweep.samples`,
seeded: every pytest-xdist worker collects the same cases). In process, each case is a run like the ``cosim``
fixture's, with the sample's overrides. On dask (a worker count or a scheduler address), the first case a
process asks for runs every case of the sweep that it collected, on the engine of ``cdpr-cosim sweep``
(:func:`orchestrator.parallel.run_many`, into a folder of the cache keyed by the sweep and the SSPs' contents, under
a lock: the other processes sharing the cache find the runs written), and each case then reads its own.
"""
import hashlib
import json
import os
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from orchestrator.parallel import run_many
from orchestrator.results import write_json
from orchestrator.sweep import load_sweep, overrides, samples, system_values
from orchestrator.testing.runs import Run, digest, identities, locked, read_run, run, settings

ENGINE_RUNS: list[str] = []     # one line per sweep run on dask in this process, for the session's summary
_NOMINAL: dict[tuple[str, str], dict[str, float]] = {}   # (sweep file, SSP digest) -> the swept variables' values


def cases(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The cases of a sweep file: ``{"sweep": path, "system": as the file names it, "index", "sample"}``."""
    sweep = load_sweep(path)
    return [{"sweep": str(Path(path).resolve()), "system": system, "index": index, "sample": sample}
            for system in sweep["systems"] for index, sample in enumerate(samples(sweep))]


def case_id(case: Mapping[str, Any]) -> str:
    """A case's test id: ``<system>-<index>``."""
    return f"{Path(case['system']).stem}-{case['index']:04d}"


def case_settings(case: Mapping[str, Any], resolve: Callable[[str], Path]) -> dict[str, Any]:
    """The run settings of a case (:func:`orchestrator.testing.runs.settings`), the sample applied."""
    sweep = load_sweep(case["sweep"])
    ssp = resolve(case["system"])
    nominal_key = (case["sweep"], digest(ssp))
    if nominal_key not in _NOMINAL:
        _NOMINAL[nominal_key] = system_values(ssp, sweep)
    return settings(ssp, **sweep["options"], overrides=overrides(sweep["parameters"], case["sample"],
                                                                 _NOMINAL[nominal_key]), windows=sweep["windows"])


def in_process(case: Mapping[str, Any], resolve: Callable[[str], Path], cache: str | os.PathLike[str]) -> Run:
    """A case's run in this process (cached as any run)."""
    return replace(run(case_settings(case, resolve), cache), sample=dict(case["sample"]))


def on_engine(batch: Iterable[Mapping[str, Any]], resolve: Callable[[str], Path], cache: str | os.PathLike[str],
              workers: int | None = None, scheduler: str | None = None) -> dict[str, Run]:
    """The runs of the cases ``batch`` (of one sweep file) on dask, ``{case id: run}``: the cases not yet run
    into the sweep's folder of the cache are run there first, all at once."""
    batch = list(batch)
    planned = {case_id(c): (c, case_settings(c, resolve)) for c in batch}
    label = hashlib.sha256(json.dumps(sorted((i, s["ssp_digest"], s["set"]) for i, (_, s) in planned.items()))
                           .encode()).hexdigest()[:16]
    folder = Path(cache) / "sweeps" / label
    engine = {"workers": workers} if scheduler is None else {"scheduler": scheduler}
    with locked(folder.with_suffix(".lock")):
        started = time.perf_counter()
        count = run_many([{"id": i, "ssp": s["ssp"], "options": _options(s), "windows": s["windows"],
                           "files": {"parameters.json": {"sample": c["sample"]}}} for i, (c, s) in planned.items()],
                         folder, workers, scheduler, f"cosim {Path(batch[0]['sweep']).name}")
        if count:
            where = f"scheduler {scheduler}" if scheduler else f"{workers or os.cpu_count()} local workers"
            ENGINE_RUNS.append(f"{Path(batch[0]['sweep']).name}: {count} runs on dask ({where}) in "
                               f"{time.perf_counter() - started:.1f} s -> {folder}")
        described: dict[str, tuple[dict[str, dict[str, Any]], dict[str, str]]] = {}   # ssp -> (identities, units)
        for i, (_, s) in planned.items():
            if not (folder / i / "run.json").is_file():
                if s["ssp"] not in described:
                    described[s["ssp"]] = identities(s["ssp"]), _units(s["ssp"])
                fmus, units = described[s["ssp"]]
                write_json(folder / i / "run.json", {"system": Path(s["ssp"]).stem, "settings": {**s, "engine": engine},
                                                     "fmus": fmus, "units": units})
    return {i: read_run(folder / i) for i in planned}


def _options(run_settings: Mapping[str, Any]) -> dict[str, Any]:
    return {"stop_time": run_settings["stop_time"], "step": run_settings["step"], "scheme": run_settings["scheme"],
            "start_time": run_settings["start_time"], "overrides": run_settings["set"]}


def _units(ssp: str | os.PathLike[str]) -> dict[str, str]:
    """``{column: unit}`` of the outputs an SSP's run records, from its FMUs' model descriptions."""
    from fmpy import read_model_description

    from orchestrator.ssp import read_ssd, unpacked

    units = {"time": "s"}
    with unpacked(ssp) as folder:
        for name, component in read_ssd(folder).components.items():
            for variable in read_model_description(str(component.source), validate=False).modelVariables:
                if variable.causality == "output":
                    units[f"{name}.{variable.name}"] = variable.unit or ""
    return units
