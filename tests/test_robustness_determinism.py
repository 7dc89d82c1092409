"""Determinism: the same SSP and parameters give byte-identical results.csv, run after run in one
process (with other systems run in between) and in a fresh process with another hash seed, for
every shipped system and each scheme; the two schemes give different results."""
import json
import os
import subprocess
import sys

import pytest

from orchestrator import simulate
from orchestrator.catalogue import ssp_names
from orchestrator.results import write_csv
from orchestrator.stepping import SCHEMES

pytestmark = pytest.mark.slow

CASES = [(name, scheme) for name in ssp_names() for scheme in SCHEMES]
FRESH_PROCESS = """import json, os, sys
from orchestrator.cli import main
from orchestrator.loading import remove_unpacked_fmus
codes = [main(argv) for argv in json.load(open(sys.argv[1]))]
remove_unpacked_fmus()
sys.stdout.flush()
os._exit(max(codes))
"""


def _stop_time(name):
    # paper A through its torque saturation (0.669 s), where the warm-started distribution carries state
    return 0.8 if name.startswith("paperA") else 0.2


@pytest.fixture(scope="module")
def runs(built, tmp_path_factory):
    """results.csv of every case: ``here`` twice in this process (all cases, then all again), and
    ``fresh`` from ``cdpr-cosim run`` in one new process with PYTHONHASHSEED=12345 (run meanwhile)."""
    out = tmp_path_factory.mktemp("determinism")
    commands = [["run", str(built["ssps"][name]), "--stop-time", str(_stop_time(name)), "--scheme", scheme,
                 "--no-plots", "--out", str(out / f"{name}-{scheme}-fresh")] for name, scheme in CASES]
    (out / "commands.json").write_text(json.dumps(commands))
    process = subprocess.Popen([sys.executable, "-c", FRESH_PROCESS, str(out / "commands.json")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONHASHSEED": "12345"})
    here = {}
    for repeat in (0, 1):
        for name, scheme in CASES:
            result, _ = simulate(built["ssps"][name], stop_time=_stop_time(name), scheme=scheme)
            write_csv(out / f"{name}-{scheme}-{repeat}.csv", result)
            here.setdefault((name, scheme), []).append((out / f"{name}-{scheme}-{repeat}.csv").read_bytes())
    _, stderr = process.communicate(timeout=600)
    assert process.returncode == 0, stderr
    fresh = {case: (out / f"{case[0]}-{case[1]}-fresh" / "results.csv").read_bytes() for case in CASES}
    return here, fresh


@pytest.mark.parametrize("name, scheme", CASES)
def test_results_are_byte_identical_in_one_process_and_in_a_fresh_one(runs, name, scheme):
    here, fresh = runs
    first, again = here[name, scheme]
    rows = round(_stop_time(name) * 1000) + 1
    assert first.count(b"\n") == rows + 1          # the header and every row
    assert again == first and fresh[name, scheme] == first


@pytest.mark.parametrize("name", ssp_names())
def test_the_schemes_give_different_results(runs, name):
    here, _ = runs
    assert here[name, "ordered"][0] != here[name, "jacobi"][0]
