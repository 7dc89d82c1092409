"""A fuzz of FMI 2.0 call sequences on every native FMU (issue 18, item 8): random calls in any order with
random and hostile values, under AddressSanitizer and UndefinedBehaviorSanitizer in the slow set.

The driver is C (tests/helpers/c_host/fuzz.c, its header says what it draws and checks): one process per
FMU runs that FMU's share of the cases, each from its own seed. It fails on a call's status that is no
fmi2Status, on a refusal without a logged reason, on an error logged by a call that returned fmi2OK, on a
valid life cycle that does not end fmi2OK (or whose FMU state, restored, steps to other bits), and, built
with the sanitizers, on any report of theirs (LeakSanitizer's included). A failure names the case and the
command that runs it alone (docs/native.md, "The fuzz").
"""
import os
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from test_native_fmus import _held

from fmus.native.build import compile_binary, fmi_headers

FUZZ_SOURCE = Path(__file__).parent / "helpers" / "c_host" / "fuzz.c"
SANITIZERS = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all")
# the sanitizers stop at their first report, aborting so that the driver names the case (its SIGABRT
# handler); huge allocations a hostile parameter asks for return NULL, as malloc does, rather than abort
SANITIZER_ENVIRONMENT = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=1:allocator_may_return_null=1",
                         "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:abort_on_error=1"}
# Integer parameters whose value is the work of initialization (intervals of a Bezier plan): drawn at most the
# driver's BUDGET, since 2^31 of them is an initialization that runs for hours in either form
COSTLY = {"samples"}
CASES, FAST_CASES, SEED = 10_000, 200, 18
KIND = {("Real", "parameter"): "rp", ("Real", "input"): "ri", ("Real", "output"): "ro",
        ("Integer", "parameter"): "ip", ("Boolean", "parameter"): "bp", ("Boolean", "output"): "bo",
        ("String", "parameter"): "sp"}

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc) on this machine")


def _start(variable):
    if variable.type == "Real":
        return repr(float(variable.start))
    return {"true": "1", "false": "0"}.get(str(variable.start).lower(), str(variable.start))


def fuzz_arguments(fmu, folder, binary=None):
    """``BINARY GUID RESOURCES SPEC...`` for the driver on the unpacked ``fmu`` (``binary``: another build of
    its binary): every variable by kind and value reference, with the start value of each parameter and, for
    each input, the value :func:`test_native_fmus._held` holds it at (a value the component runs on)."""
    description = read_model_description(str(fmu))
    model = description.coSimulation.modelIdentifier
    if not folder.is_dir():
        extract(str(fmu), unzipdir=str(folder))
    held = _held(fmu)
    specs = []
    for v in description.modelVariables:
        kind = KIND[v.type, v.causality]
        if kind == "ip" and v.name in COSTLY:
            kind = "ib"
        if v.causality == "input":
            specs.append(f"{kind}:{v.valueReference}={held[v.name]!r}")
        elif v.causality == "parameter":
            specs.append(f"{kind}:{v.valueReference}={_start(v)}")
        else:
            specs.append(f"{kind}:{v.valueReference}")
    binary = binary or folder / "binaries" / "linux64" / f"{model}.so"
    return [str(binary), description.guid, (folder / "resources").as_uri(), *specs]


def _driver(folder, flags=()):
    folder.mkdir(parents=True, exist_ok=True)
    driver = folder / "fuzz"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", *flags, "-I", str(fmi_headers()),
                    "-o", str(driver), str(FUZZ_SOURCE), "-ldl", "-lm"], check=True)
    return driver


def _shares(stems, cases):
    """``{stem: (first case, number of cases)}``: the cases split evenly over the FMUs, numbered apart."""
    each, extra = divmod(cases, len(stems))
    shares, first = {}, 0
    for k, stem in enumerate(stems):
        count = each + (k < extra)
        shares[stem] = (first, count)
        first += count
    return shares


def _fuzz(driver, arguments, first, count, environment=None, timeout=600):
    return subprocess.run([str(driver), "--seed", str(SEED), "--first", str(first), "--cases", str(count),
                           *arguments], capture_output=True, text=True, timeout=timeout,
                          env=None if environment is None else {"PATH": os.environ.get("PATH", "")} | environment)


SUMMARY = re.compile(r"(\d+) cases: (\d+) accepted, (\d+) hostile, (\d+) calls \(statuses: (\d+) ok, (\d+) warning, "
                     r"(\d+) discard, (\d+) error, (\d+) fatal\); hostile cases initialized (\d+) times and took "
                     r"(\d+) steps")


def _check(runs):
    """Every run passed, with accepted and hostile cases; returns the totals of the runs' summaries:
    ``[cases, accepted, hostile, calls, ok, warning, discard, error, fatal, initialized, steps]``."""
    totals = [0] * 11
    for stem, done in runs.items():
        assert done.returncode == 0, f"{stem}:\n{done.stderr[-20000:]}"
        assert "runtime error" not in done.stderr and "Sanitizer" not in done.stderr, (stem, done.stderr[-5000:])
        summary = [int(x) for x in SUMMARY.search(done.stdout).groups()]
        assert summary[1] and summary[2], (stem, done.stdout)
        totals = [a + b for a, b in zip(totals, summary)]
    ok, discard, error = totals[4], totals[6], totals[7]
    assert ok and discard and error, totals               # the draws reach refusals of both kinds
    return totals


@needs_cc
def test_the_fuzz_of_random_call_sequences_passes_on_every_native_fmu(native_built, tmp_path):
    """:data:`FAST_CASES` cases over every native FMU, plain builds, in the fast set."""
    driver = _driver(tmp_path / "driver")
    fmus = native_built["native_fmus"]
    shares = _shares(sorted(fmus), FAST_CASES)
    runs = {stem: _fuzz(driver, fuzz_arguments(fmus[stem], tmp_path / stem), *shares[stem]) for stem in sorted(fmus)}
    _check(runs)


@needs_cc
@pytest.mark.slow
@pytest.mark.interop
def test_ten_thousand_fuzz_cases_under_address_and_undefined_behaviour_sanitizers(native_built, tmp_path):
    """:data:`CASES` cases over every native FMU, the FMUs and the driver built with ASan and UBSan: no
    crash, no report of theirs, no leak; two FMUs at a time (the two cores). The FMUs are compiled at -O0:
    half the time of -O1, which is most of this test's (the cases take seconds)."""
    driver = _driver(tmp_path / "driver", SANITIZERS)
    fmus = native_built["native_fmus"]
    shares = _shares(sorted(fmus), CASES)

    def one(stem):
        folder = tmp_path / stem
        arguments = fuzz_arguments(fmus[stem], folder)
        model = read_model_description(str(fmus[stem])).coSimulation.modelIdentifier
        sanitized = compile_binary(folder / "sources", model, tmp_path / f"{stem}.so", flags=(*SANITIZERS, "-O0"))
        return stem, _fuzz(driver, [str(sanitized), *arguments[1:]], *shares[stem], SANITIZER_ENVIRONMENT)

    with ThreadPoolExecutor(2) as pool:
        runs = dict(pool.map(one, sorted(fmus)))
    totals = _check(runs)
    assert totals[0] == CASES and totals[9] > CASES and totals[10] > CASES, totals   # deep enough: steps taken
