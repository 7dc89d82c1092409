"""Long runs, each in a process of its own with a temporary directory of its own, measured from
/proc/self: 100 s simulated (100 000 steps) of each paper A system keeps resident memory flat after
warm-up and writes every row; 1000 sequential runs of 5 ms in one process leave no file descriptor,
thread or temporary folder behind, and should leave memory flat. The figures are printed."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.results import read_csv

pytestmark = pytest.mark.slow

HOST = Path(__file__).parent / "helpers" / "long_run_host.py"
PAPER_A = ("paperA_ncgpc_circle", "paperA_ctc_circle")
FLAT_KB = 2048          # growth of resident memory allowed from 10 s to 100 s simulated
KB_PER_RUN = 4          # growth allowed per run over runs 100 to 1000 (4 MB in all)
RUNS = 1000
LOGGED = 2              # messages of a clean run: the plant and the controller say which code they run


@pytest.fixture(scope="module")
def reports(built, tmp_path_factory, request):
    """The hosts' reports: both 100 s runs and the 1000 runs, on the two cores side by side."""
    root = tmp_path_factory.mktemp("long")
    jobs = {name: ["long", str(built["ssps"][name]), str(root / name)] for name in PAPER_A}
    jobs["many"] = ["many", str(RUNS), str(KB_PER_RUN)] + [str(built["ssps"][name]) for name in PAPER_A]
    processes = {}
    for key, arguments in jobs.items():
        temporary = root / f"tmp-{key}"
        temporary.mkdir()
        processes[key] = subprocess.Popen([sys.executable, str(HOST), *arguments], stdout=subprocess.PIPE,
                                          stderr=subprocess.PIPE, text=True,
                                          env={**os.environ, "TMPDIR": str(temporary)})
    results = {}
    for key, process in processes.items():
        stdout, stderr = process.communicate(timeout=600)
        assert process.returncode == 0, f"{key}: exit {process.returncode}: {stderr}"
        results[key] = json.loads(stdout)
    yield results, root
    with request.config.pluginmanager.getplugin("capturemanager").global_and_fixture_disabled():
        for name in PAPER_A:
            r = results[name]
            print(f"\n{name}, 100 s simulated: {r['rows']} rows, stepping {r['wall_time']:.1f} s; resident kB at "
                  f"10/50/100 s: {r['rss_by_time']['10']}/{r['rss_by_time']['50']}/{r['rss_by_time']['100']}; "
                  f"fds {r['before']['fds']} -> {r['after']['fds']}, threads {r['before']['threads']} -> "
                  f"{r['after']['threads']}")
        many = results["many"]
        print(f"sequential runs of 5 ms: {many['runs']} run; after runs "
              + ", ".join(f"{k}: {v['rss_kb']} kB, {v['fds']} fds, {v['threads']} threads"
                          for k, v in many["after_runs"].items()))


@pytest.mark.parametrize("name", PAPER_A)
def test_100_s_run_keeps_memory_flat_and_writes_every_row(reports, name):
    results, root = reports
    report = results[name]
    rss = report["rss_by_time"]
    assert sorted(map(int, rss)) == list(range(10, 101, 10))
    assert max(rss.values()) - rss["10"] < FLAT_KB, rss
    assert report["rows"] == 100_001
    kept = read_csv(root / name / "results.csv")
    assert len(kept) == 100_001 and kept["time"][-1] == pytest.approx(100.0)
    assert json.loads((root / name / "metrics.json").read_text())["status"] == "completed"


@pytest.mark.parametrize("name", PAPER_A)
def test_100_s_run_closes_its_files_and_removes_its_temporary_folders(reports, name):
    report = reports[0][name]
    before, after = report["before"], report["after"]
    assert (after["fds"], after["threads"], after["python_threads"]) == (before["fds"], before["threads"],
                                                                         before["python_threads"])
    assert [t.split("-")[:2] for t in after["temporary"]] == [["cdpr", "fmus"]]   # the FMUs, kept for the process
    assert report["temporary_at_exit"] == [] and after["messages"] == LOGGED


def test_sequential_runs_leave_no_descriptor_thread_or_temporary_folder(reports):
    many = reports[0]["many"]
    samples = list(many["after_runs"].values())
    assert {(s["fds"], s["threads"], s["python_threads"], len(s["temporary"]), s["messages"]) for s in samples} \
        == {(samples[0]["fds"], 1, 1, 1, LOGGED)}
    assert many["temporary_at_exit"] == []


@pytest.mark.xfail(strict=True, reason=(
    "pythonfmu 0.7 runs an FMU's entry module anew at every instantiation and keeps each run's class "
    "(with what it references) alive: ~35 kB per run of three FMUs remain. fmus/isolation.py reuses the "
    "packages an earlier instantiation loaded (before: ~800 kB per run); dropping the new class for the "
    "first one crashed pythonfmu, so the rest needs a change in pythonfmu itself"))
def test_sequential_runs_leave_memory_flat(reports):
    many = reports[0]["many"]
    assert many["runs"] == RUNS
    grown = many["after_runs"][str(RUNS)]["rss_kb"] - many["after_runs"]["100"]["rss_kb"]
    assert grown < KB_PER_RUN * (RUNS - 100), f"{grown} kB over {RUNS - 100} runs"
