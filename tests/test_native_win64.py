"""The win64 binaries of the native FMUs (issue 18, item 3): every native FMU carries ``binaries/win64/<model>.dll``
cross-compiled with mingw-w64 beside ``binaries/linux64/<model>.so``, importing Windows' own DLLs only and
exporting the fmi2* functions by their plain names; run under wine by the tests' C host, itself
cross-compiled, it gives the linux64 binary's numbers in the same host. Without the cross compiler the
build carries linux64 and ``sources/`` only, and ``build --native`` says so.
"""
import dataclasses
import os
import re
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from test_interop_c_host import HOST_SOURCE, host_arguments, rows_of
from test_native_fmus import _held

import fmus.native.build as native_build
from fmus.build import split_fmu_name
from fmus.native.build import PLATFORMS, NativeBuildError, build_native_fmu
from orchestrator import cli

MINGW = PLATFORMS["win64"].compiler
# what a DLL of Windows' own may be named: the C runtime (msvcrt, or the universal one's API sets) and KERNEL32
SYSTEM_DLLS = re.compile(r"(?i)(kernel32|msvcrt|api-ms-win-crt-[a-z0-9-]+)\.dll")
STEPS = 200
CYCLES = 2

needs_mingw = pytest.mark.skipif(shutil.which(MINGW) is None,
                                 reason=f"no {MINGW} (apt package {PLATFORMS['win64'].package})")
needs_wine = pytest.mark.skipif(shutil.which("wine") is None or shutil.which("wineserver") is None,
                                reason="no wine (apt package wine64)")


def _pe_header(dll):
    return subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True, text=True,
                          check=True).stdout


@needs_mingw
def test_every_native_fmu_carries_linux64_and_win64_binaries_that_need_only_windows_dlls(native_built, tmp_path):
    """Both binaries in every native FMU; the DLL imports KERNEL32 and the C runtime only (libgcc linked in),
    exports by their plain names exactly the functions the linux64 binary does, and has no timestamp."""
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        identifier = read_model_description(str(fmu)).coSimulation.modelIdentifier
        linux, windows = f"binaries/linux64/{identifier}.so", f"binaries/win64/{identifier}.dll"
        with zipfile.ZipFile(fmu) as archive:
            assert sorted(name for name in archive.namelist() if name.startswith("binaries/")) == [linux, windows]
            archive.extractall(tmp_path / stem, [linux, windows])
        header = _pe_header(tmp_path / stem / windows)
        imported = re.findall(r"DLL Name: (\S+)", header)
        assert imported and all(SYSTEM_DLLS.fullmatch(name) for name in imported), (stem, imported)
        exported = set(re.findall(r"^\s*\[\s*\d+\]\s+(\S+)$", header, re.M))
        dynamic = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / stem / linux)], capture_output=True,
                                 text=True, check=True).stdout
        assert exported == set(re.findall(r" T (\S+)$", dynamic, re.M)), stem
        assert {"fmi2Instantiate", "fmi2DoStep", "fmi2SerializeFMUstate"} <= exported, stem
        assert re.search(r"Time/Date\s+Thu Jan  1 00:00:00 1970", header), stem      # no timestamp


def test_without_mingw_the_native_fmu_carries_linux64_and_sources_only(built, tmp_path, monkeypatch):
    real_which = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name: None if name == MINGW else real_which(name))
    assert native_build.unavailable_platforms() == {"win64": f"{MINGW} is not on PATH (apt package "
                                                             f"gcc-mingw-w64-x86-64)"}
    fmu = build_native_fmu(built["fmus"]["paperA_PointMassCDPR"], tmp_path / "linux64.fmu")
    with zipfile.ZipFile(fmu) as archive:
        names = archive.namelist()
    assert [n for n in names if n.startswith("binaries/")] == ["binaries/linux64/PointMassCDPR.so"]
    assert "sources/fmi2.c" in names
    # asked for by name, a platform whose compiler cannot run is an error, not an FMU without its binary
    monkeypatch.setitem(PLATFORMS, "win64", dataclasses.replace(PLATFORMS["win64"], compiler="no-such-mingw-gcc"))
    with pytest.raises(NativeBuildError, match=r"'no-such-mingw-gcc' for win64 could not run.*"
                                               r"\(apt package gcc-mingw-w64-x86-64\)"):
        build_native_fmu(built["fmus"]["paperA_PointMassCDPR"], tmp_path / "win64.fmu", platforms=["win64"])


def test_build_native_says_in_one_line_which_binaries_it_did_not_build(monkeypatch, capsys):
    reason = f"{MINGW} is not on PATH (apt package gcc-mingw-w64-x86-64)"
    built = {"native_fmus": {}, "native_not_built": {"win64": reason}}
    monkeypatch.setattr(cli, "build_all", lambda out, native: built)
    assert cli.main(["build", "--native", "--out", "unused"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"not built: the native FMUs' win64 binaries, {reason}: they carry linux64 and sources/ only"]


# -- under wine ----------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def wine(tmp_path_factory):
    """A wine session of its own (a fresh WINEPREFIX, its wineserver kept running until the module ends, so
    that wine starts once): ``run(arguments)`` runs a Windows program in it."""
    prefix = tmp_path_factory.mktemp("wineprefix")
    environment = {"PATH": os.environ["PATH"], "HOME": str(prefix), "WINEPREFIX": str(prefix / "wine"),
                   "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml="}      # no Mono or Gecko offered
    (prefix / "wine").mkdir()
    subprocess.run(["wineserver", "-p"], env=environment, check=True)
    # the prefix filled once (seconds); not through pipes: the services it starts live on with them open
    subprocess.run(["wineboot", "-i"], env=environment, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=300, check=True)

    def run(arguments):
        return subprocess.run(["wine", *map(str, arguments)], capture_output=True, text=True, env=environment,
                              timeout=300)
    yield run
    subprocess.run(["wineserver", "-k"], env=environment)


def _hosts(folder):
    """The C host (tests/helpers/c_host/host.c) for linux64 with ``cc`` and for win64 with mingw-w64."""
    folder.mkdir(parents=True, exist_ok=True)
    linux, windows = folder / "host", folder / "host.exe"
    warnings = ("-std=c99", "-D_DEFAULT_SOURCE", "-Wall", "-Wextra", "-Werror", "-O1")
    subprocess.run(["cc", *warnings, "-o", str(linux), str(HOST_SOURCE), "-ldl"], check=True)
    # mingw's own printf: C99's %.17g, as glibc's
    subprocess.run([MINGW, *warnings, "-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc", "-o", str(windows),
                    str(HOST_SOURCE)], check=True)
    return linux, windows


def _relative_difference(ours, theirs):
    return float(np.max(np.abs(ours - theirs) / np.maximum(np.abs(theirs), np.finfo(float).tiny)))


# the native FMUs whose win64 numbers are not the linux64 ones bit for bit, and why: the C runtime's libm.
# mingw-w64 links its own sin, cos, atan2, exp, expm1 and pow (libmingwex) and imports asin from msvcrt (under
# wine, wine's); they round differently from glibc's now and then (of 100000 random arguments: sin 164,
# cos 162, atan2 59, exp 77, pow 93, expm1 36862, wine's asin 5977). The held inputs meet one such cos: paper
# B's circle at t = 0.099 s, one ulp in vx_ref and ax_ref.
NOT_BIT_IDENTICAL = {"paperB_CircleTrajectory": "cos", "paperB_conventional_CircleTrajectory": "cos"}
# the models whose outputs the held inputs do not move: control laws without a state of their own
MEMORYLESS = {"CTC", "NCGPC"}


@needs_mingw
@needs_wine
@pytest.mark.interop
def test_win64_binaries_under_wine_give_the_linux64_numbers(native_built, wine, tmp_path):
    """Every native FMU of the shipped build, two whole life cycles of 200 steps in the C host with the
    inputs of tests/test_native_fmus.py held: the win64 binary under wine (LoadLibrary to FreeLibrary)
    gives every output of every step within 1e-12 relative of the linux64 binary in the same host built
    with cc. Bit for bit, the same operations compiled by the same GCC with -ffp-contract=off, but where
    the two C runtimes' libm differ (:data:`NOT_BIT_IDENTICAL`)."""
    linux, windows = _hosts(tmp_path / "hosts")
    differing, still = {}, set()
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        outputs = [v.name for v in read_model_description(str(fmu)).modelVariables
                   if v.causality == "output" and v.type == "Real"]
        arguments = host_arguments(fmu, tmp_path / stem, _held(fmu), outputs, STEPS)
        theirs = subprocess.run(["env", "-i", str(linux), "--cycles", str(CYCLES), *arguments], capture_output=True,
                                text=True, timeout=300)
        ours = wine([windows, "--cycles", CYCLES, f"Z:{arguments[0]}", *arguments[1:]])
        assert theirs.returncode == 0, (stem, theirs.stderr)
        assert ours.returncode == 0, (stem, ours.stderr)
        assert re.findall(r"cycle \d: ([a-z ]+)", ours.stderr) == ["unloaded"] * CYCLES, (stem, ours.stderr)
        linux_rows, windows_rows = rows_of(theirs), rows_of(ours)
        assert windows_rows.shape == linux_rows.shape == (CYCLES * (STEPS + 1), len(outputs) + 2), stem
        assert _relative_difference(windows_rows, linux_rows) <= 1e-12, stem
        if not np.array_equal(windows_rows, linux_rows):
            differing[stem] = _relative_difference(windows_rows, linux_rows)
        if np.ptp(linux_rows[:, 2:], axis=0).max() == 0.0:
            still.add(split_fmu_name(stem)[1])
    assert set(differing) <= set(NOT_BIT_IDENTICAL), differing
    assert still <= MEMORYLESS, still
