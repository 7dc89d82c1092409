"""The C of the native FMUs (issue 18, item 8): no state outside an instance, nothing allocated in a step,
nothing kept after an instance is freed, and the kernels under AddressSanitizer and UndefinedBehaviorSanitizer
on random cases against the plain-float Python they follow.

- The binaries hold no writable data of their own: every table is const, every value lives in an instance.
- A host that counts the calls to malloc, calloc, realloc and free sees none from the first input set of
  a step to the last output read of the last step, on every native FMU.
- Many sequential life cycles in one process: no leak under LeakSanitizer, and the process does not grow.
- The kernels' random-case tests (tests/test_native_kernels.py, tests/test_native_carriage.py) again,
  with the kernel library compiled with -fsanitize=address,undefined and the sanitizers' runtimes loaded
  into the Python that runs them.
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import read_model_description
from test_native_fmus import _held, _host, _host_run

from cdpr.native import compile_library
from fmus.native.build import fmi_headers

HOSTS = Path(__file__).parent / "helpers" / "c_host"
LIFECYCLES = HOSTS / "lifecycles.c"
SANITIZERS = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all")
LEAK_CHECKED = ("env", "-i", "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1",
                "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
RUNS, WARM_UP = 1000, 100    # issue 18: 1000 sequential runs in one process, each growing it by under 1 kB
# the C runtime's own objects in any shared library (crtstuff.c), not the FMU's
RUNTIME_OBJECTS = {"completed.0", "__dso_handle", "__TMC_END__"}

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc) on this machine")


def _unpacked(fmu, folder):
    """The unpacked FMU and its linux64 binary."""
    if not folder.is_dir():
        shutil.unpack_archive(fmu, folder, "zip")
    return folder, next((folder / "binaries" / "linux64").glob("*.so"))


def _lifecycles(tmp_path, flags=()):
    binary = tmp_path / "lifecycles"
    subprocess.run(["cc", "-std=c99", "-D_DEFAULT_SOURCE", "-Wall", "-Wextra", "-Werror", "-O1", *flags, "-o",
                    str(binary), str(LIFECYCLES), "-ldl"], check=True)
    return binary


def _run(host, fmu, folder, runs, steps, environment=("env", "-i"), warm_up=0):
    """``lifecycles`` on ``fmu`` with its inputs held (tests/test_native_fmus.py's), every Real output read:
    ``warm_up`` runs, then ``runs``."""
    description = read_model_description(str(fmu))
    variables = {v.name: v for v in description.modelVariables}
    outputs = [str(v.valueReference) for v in variables.values() if v.causality == "output" and v.type == "Real"]
    inputs = [f"{variables[name].valueReference}~{value!r}" for name, value in _held(fmu).items()]
    directory, _ = _unpacked(fmu, folder)
    return subprocess.run([*environment, str(host), "--runs", str(runs), "--warm-up", str(warm_up), str(directory),
                           description.coSimulation.modelIdentifier, description.guid, str(steps), "0.001",
                           *inputs, "--", *outputs], capture_output=True, text=True, timeout=600)


def _resident(done):
    """``{run: resident bytes}`` the host printed."""
    return {int(run): int(size) for run, size in re.findall(r"resident after run (\d+): (\d+) bytes", done.stdout)}


@needs_cc
def test_the_binaries_hold_no_writable_data_of_their_own(native_built, tmp_path):
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        _, binary = _unpacked(fmu, tmp_path / stem)
        table = subprocess.run(["objdump", "-t", str(binary)], capture_output=True, text=True, check=True).stdout
        writable = {fields[-1] for fields in map(str.split, table.splitlines())
                    if len(fields) >= 5 and re.fullmatch(r"\.(data|bss|tdata|tbss)(\..*)?", fields[-3])
                    and not fields[-3].startswith(".data.rel.ro")}
        assert writable <= RUNTIME_OBJECTS, (stem, writable - RUNTIME_OBJECTS)
        assert "VARIABLES" in table, stem                     # the table was looked for where it is: read-only


@needs_cc
@pytest.mark.interop
def test_nothing_is_allocated_in_a_step(native_built, tmp_path):
    host = _lifecycles(tmp_path, ("-DCOUNT_ALLOCATIONS",))
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        done = _run(host, fmu, tmp_path / stem, runs=2, steps=100)
        assert done.returncode == 0, (stem, done.stderr)
        assert "allocations in steps: 0\n" in done.stdout, (stem, done.stdout)


@needs_cc
@pytest.mark.interop
def test_the_allocation_count_sees_an_allocation(native_built, tmp_path):
    """The counting host counts what an FMU allocates: FMU states taken at every step would show."""
    taken = "void *volatile taken = malloc(8);\n            free(taken);"      # volatile: not optimized away
    source = LIFECYCLES.read_text().replace('check(f.get_real(c, get_vr, n_get, value), "fmi2GetReal");\n        }',
                                            f'{taken}\n        }}')
    assert taken in source
    (tmp_path / "allocating.c").write_text(source)
    host = tmp_path / "allocating"
    subprocess.run(["cc", "-std=c99", "-D_DEFAULT_SOURCE", "-O1", "-DCOUNT_ALLOCATIONS", "-I", str(HOSTS),
                    "-o", str(host), str(tmp_path / "allocating.c"), "-ldl"], check=True)
    fmu = native_built["native_fmus"]["paperA_PointMassCDPR"]
    done = _run(host, fmu, tmp_path / "fmu", runs=2, steps=100)
    assert done.returncode == 0 and "allocations in steps: 400\n" in done.stdout, done.stdout + done.stderr


@needs_cc
@pytest.mark.interop
@pytest.mark.slow
def test_a_thousand_life_cycles_keep_no_memory(native_built, tmp_path):
    """1000 sequential runs of every native FMU in one process, after 100 to warm up (the C runtime's and
    the loader's one-off allocations): the process grows by under 1 kB a run; 200 runs in a host built with
    LeakSanitizer, whose allocator serves the FMU's calls too (instrumented or not), leave nothing allocated.
    The FMUs built with the sanitizers are tests/test_native_fmus.py's."""
    for folder in ("plain", "sanitized"):
        (tmp_path / folder).mkdir()
    plain, sanitized = _lifecycles(tmp_path / "plain"), _lifecycles(tmp_path / "sanitized", SANITIZERS)
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        done = _run(plain, fmu, tmp_path / stem, runs=RUNS, steps=10, warm_up=WARM_UP)
        assert done.returncode == 0, (stem, done.stderr)
        resident = _resident(done)
        assert set(resident) == {WARM_UP, WARM_UP + RUNS}, done.stdout
        assert (resident[WARM_UP + RUNS] - resident[WARM_UP]) / RUNS < 1024, (stem, resident)
        done = _run(sanitized, fmu, tmp_path / stem, runs=200, steps=10, environment=LEAK_CHECKED)
        assert done.returncode == 0 and "Sanitizer" not in done.stderr, (stem, done.stderr[-3000:])


@needs_cc
@pytest.mark.interop
def test_the_leak_check_sees_an_instance_not_freed(native_built, tmp_path):
    """The host built with LeakSanitizer reports what a shipped (uninstrumented) FMU allocated and nobody
    freed: here every instance, left by a host that never calls fmi2FreeInstance."""
    source = LIFECYCLES.read_text().replace("f.free_instance(c);", "(void)f.free_instance;")
    assert "(void)f.free_instance;" in source
    (tmp_path / "leaking.c").write_text(source)
    host = tmp_path / "leaking"
    subprocess.run(["cc", "-std=c99", "-D_DEFAULT_SOURCE", "-O1", *SANITIZERS, "-I", str(HOSTS), "-o", str(host),
                    str(tmp_path / "leaking.c"), "-ldl"], check=True)
    done = _run(host, native_built["native_fmus"]["paperA_NCGPC"], tmp_path / "fmu", runs=3, steps=10,
                environment=LEAK_CHECKED)
    assert done.returncode != 0 and "ERROR: LeakSanitizer: detected memory leaks" in done.stderr, done.stderr


@needs_cc
@pytest.mark.slow
def test_the_kernels_random_cases_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    """The random-case tests of the kernels against the plain-float code, with the kernel library built
    with -fsanitize=address,undefined (the CC the kernel build takes) and the sanitizers' runtimes
    preloaded into the Python running them: no error, no undefined behaviour, the same results."""
    runtimes = [subprocess.run(["cc", f"-print-file-name={name}"], capture_output=True, text=True,
                               check=True).stdout.strip() for name in ("libasan.so", "libubsan.so")]
    assert all(Path(runtime).is_file() for runtime in runtimes), runtimes
    environment = {**os.environ, "CC": f"cc {' '.join(SANITIZERS)}", "LD_PRELOAD": " ".join(runtimes),
                   # CPython's own allocations live until exit; the kernels allocate nothing
                   "ASAN_OPTIONS": "detect_leaks=0:halt_on_error=1",
                   "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    tests = Path(__file__).parent
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(tests / "test_native_kernels.py"), str(tests / "test_native_carriage.py"),
                           "-k", "random or c_twin or along or beyond or domain or refusing_a_state"
                                 " or joint_references",
                           "-m", "not slow",
                           "--basetemp", str(tmp_path / "runs")],
                          capture_output=True, text=True, env=environment, cwd=tests.parent, timeout=1800)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output[-5000:]
    assert "Sanitizer" not in output and "runtime error" not in output, output[-5000:]
    assert re.search(r"(\d+) passed", output) and int(re.search(r"(\d+) passed", output)[1]) >= 16, output[-2000:]
    # the library those tests compiled was the sanitized one: the same compiler links the runtimes in
    library = compile_library(tmp_path / "library", compiler=environment["CC"])
    linked = subprocess.run(["ldd", str(library)], capture_output=True, text=True, check=True).stdout
    assert "libasan" in linked and "libubsan" in linked, linked


# what a tool given only the FMU and the FMI headers compiles with: C99, IEEE, no fused multiply-add
SOURCE_BUILD = ("cc", "-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off")


def _compiled_from_sources(fmu, folder):
    """The FMU unpacked into the empty ``folder`` with the FMI headers beside it, its binaries removed and
    built again from its ``sources/`` by :data:`SOURCE_BUILD` alone; returns the unpacked FMU."""
    folder.mkdir(parents=True)
    shutil.copytree(fmi_headers(), folder / "fmi", ignore=shutil.ignore_patterns("*.c", "*.txt", "*.cmake"))
    unpacked = folder / "fmu"
    shutil.unpack_archive(fmu, unpacked, "zip")
    shutil.rmtree(unpacked / "binaries")
    description = read_model_description(str(unpacked / "modelDescription.xml"))
    files = description.buildConfigurations[0].sourceFileSets[0].sourceFiles
    identifier = description.coSimulation.modelIdentifier
    (unpacked / "binaries" / "linux64").mkdir(parents=True)
    subprocess.run([*SOURCE_BUILD, "-I", "fmu/sources", "-I", "fmi", "-o",
                    f"fmu/binaries/linux64/{identifier}.so", *(f"fmu/sources/{name}" for name in files), "-lm"],
                   cwd=folder, check=True, env={"PATH": os.environ["PATH"]})
    return unpacked


def _same_numbers_from_sources(fmu, tmp_path):
    """The C host's rows (tests/test_native_fmus.py's runs, in an empty environment) of ``fmu`` as shipped
    and as built again from its sources."""
    host = _host(tmp_path / "host")
    unpacked = _compiled_from_sources(fmu, tmp_path / "empty")
    rebuilt = Path(shutil.make_archive(str(tmp_path / "rebuilt"), "zip", unpacked)).rename(tmp_path / "rebuilt.fmu")
    (shipped, shipped_rows, _), (ours, rows, _) = (_host_run(host, fmu, tmp_path / "shipped"),
                                                   _host_run(host, rebuilt, tmp_path / "ours"))
    assert shipped.returncode == 0 and ours.returncode == 0, ours.stderr
    return shipped_rows, rows


@needs_cc
@pytest.mark.interop
def test_a_native_fmu_builds_from_its_sources_with_a_c_compiler_alone(native_built, tmp_path):
    shipped, ours = _same_numbers_from_sources(native_built["native_fmus"]["paperB_BezierTrajectory"], tmp_path)
    assert (shipped == ours).all() and len(ours) > 100


@needs_cc
@pytest.mark.interop
@pytest.mark.slow
def test_every_native_fmu_builds_from_its_sources_to_the_same_numbers(native_built, tmp_path):
    for stem, fmu in sorted(native_built["native_fmus"].items()):
        shipped, ours = _same_numbers_from_sources(fmu, tmp_path / stem)
        assert (shipped == ours).all(), stem
