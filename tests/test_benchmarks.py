"""Every script under benchmarks/ explains the options they share (``--help``) and refuses an unknown
system before building anything."""
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).parent.parent / "benchmarks").glob("*.py"))
SHARED = ("[--runs RUNS]", "[--stop-time STOP_TIME]", "[--build BUILD]", "[SYSTEM ...]")


def _benchmark(script, *args, cwd=None):
    return subprocess.run([sys.executable, str(script), *map(str, args)], capture_output=True, text=True,
                          timeout=120, cwd=cwd)


def test_the_benchmarks_are_found():
    assert {script.name for script in BENCHMARKS} >= {"bench.py", "bench_libcosim.py", "sweep_speedup.py"}


@pytest.mark.parametrize("script", BENCHMARKS, ids=lambda script: script.name)
def test_every_benchmark_takes_help_with_the_shared_options(script):
    done = _benchmark(script, "--help")
    assert done.returncode == 0, done.stderr
    usage = " ".join(done.stdout.split("\n\n")[0].split())   # the usage lines, joined
    assert usage.startswith(f"usage: {script.name} ")
    for option in SHARED:
        assert option in usage
    assert ("[--samples SAMPLES]" in usage) == (script.name == "sweep_speedup.py")


@pytest.mark.parametrize("script", BENCHMARKS, ids=lambda script: script.name)
def test_every_benchmark_refuses_an_unknown_system_before_building(script, tmp_path):
    done = _benchmark(script, "--build", tmp_path / "build", "paperA_ncgpc_circle", "paperZ_circle", cwd=tmp_path)
    assert done.returncode == 2
    assert "error: paperZ_circle: not a shipped system (paperA_ctc_circle, paperA_ncgpc_circle, " in done.stderr
    assert not (tmp_path / "build").exists()
