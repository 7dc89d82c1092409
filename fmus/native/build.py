"""Build the native form of an FMU: the same component as C99, from the same declaration.

For a pythonfmu FMU that :func:`fmus.build.build_fmus` wrote, :func:`build_native_fmu` reads the
declaration (:mod:`fmus.native.declaration`: its model description, its robot, the component's
refusals), writes the native model description and the C table of the variables
(:mod:`fmus.native.generate`), stages the FMU's ``sources/``: the FMI plumbing (``c/fmi2.c``), the
model's equations (``c/models/<model>.c``), the ports (``c/ports/``), the cdpr kernels
(:data:`KERNEL_SOURCES`, with their packages' headers) and the table; compiles them, as any C compiler
given the FMI headers would, into ``binaries/linux64/<model>.so`` and, cross-compiled with mingw-w64 where
it is installed, ``binaries/win64/<model>.dll`` (:data:`PLATFORMS`), and packs them with the pythonfmu
FMU's documentation. The Linux binary needs the C library and libm only, the Windows one KERNEL32 and
msvcrt; the sources, listed in the model description's ``<SourceFiles>``, build it anywhere else. The
build is reproducible: the GUID is a digest of what the FMU is made of, the archive's entries carry a
fixed date and the DLL no timestamp.
"""
import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import fmpy

from cdpr.native import kernel_sources
from cdpr.robot import PointMassRobot, RigidBodyRobot, Robot, load_robot
from fmus.build import CDPR_DIR, ROBOT_FILE
from fmus.native.declaration import declaration, read_model_description
from fmus.native.generate import model_description, variable_sources

C_DIR = Path(__file__).parent / "c"
# the cdpr kernels the models call, as the kernel library compiles them: the one list of them
KERNEL_SOURCES = tuple(CDPR_DIR / source for source in kernel_sources())
# the models that exist natively (c/models/<model>.c), each on the robot models it exists for so far
BOTH = (PointMassRobot, RigidBodyRobot)
MODELS: dict[str, tuple[type[Robot], ...]] = {
    "PointMassCDPR": (PointMassRobot,), "CarriageDynamics": (RigidBodyRobot,), "RigidBodyCDPR": (RigidBodyRobot,),
    "NCGPC": BOTH, "CTC": BOTH, "PIDOffset": BOTH, "CircleTrajectory": BOTH, "BezierTrajectory": BOTH}
# IEEE semantics, no fused multiply-add, as the kernels' own build (cdpr.native.FLAGS): the same bits on
# every platform
FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror")
LIBRARIES = ("-lm",)


@dataclass(frozen=True)
class Platform:
    """A platform a native FMU carries a binary for, ``binaries/<platform>/<model><suffix>``: compiled
    with ``compiler`` (None: the CC environment variable, else ``cc``) given :data:`FLAGS` and ``flags``. A
    binary not ``required`` is built only where its compiler is on PATH; ``package`` is the apt package
    that provides the compiler."""
    suffix: str
    compiler: str | None
    package: str
    flags: tuple[str, ...]
    required: bool


PLATFORMS = {
    "linux64": Platform(".so", None, "gcc", ("-fPIC", "-shared", "-fvisibility=hidden"), True),
    # mingw-w64: libgcc linked in, so that the DLL imports Windows' own DLLs only (KERNEL32, msvcrt); mingw's
    # C99 printf and strtod for the messages (msvcrt's know no %zu and print three-digit exponents); no
    # timestamp in the PE header, no image base hashed from the output's path (the staging folder is a
    # fresh temporary one), no symbol table: the build is reproducible. The exports are the FMI headers'
    # dllexport ones: the fmi2* names, undecorated on x86-64.
    "win64": Platform(".dll", "x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64",
                      ("-shared", "-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc", "-s",
                       "-Wl,--no-insert-timestamp,--disable-auto-image-base"), False),
}
ZIP_DATE = (1980, 1, 1, 0, 0, 0)
StrPath = str | os.PathLike[str]
GUID_NAMESPACE = uuid.UUID("8a1b1f0e-6c2e-4f4e-9d7a-3c5b2f1e0d9c")    # of cdpr-cosim's native FMUs


class NativeBuildError(RuntimeError):
    """A native FMU could not be built: the message names the FMU and says why (the compiler's output)."""


def fmi_headers() -> Path:
    """The folder of the FMI 2.0 headers (``fmi2Functions.h``), as fmpy ships them."""
    return Path(fmpy.__file__).parent / "c-code"


def source_tree(model: str) -> dict[str, Path]:
    """Every file a native ``model`` is compiled from but its generated table, by its name in the FMU's
    ``sources/``: the plumbing and its headers, the model's equations (``models/``), the ports of the
    plain-float Python the kernels do not cover (``ports/``), and the kernels with their packages' headers
    (``<package>/``, as in ``cdpr/``, so that their relative includes hold)."""
    files = {path.name: path for path in sorted(C_DIR.glob("*.[ch]"))}
    files[f"models/{model}.c"] = C_DIR / "models" / f"{model}.c"
    files |= {f"ports/{path.name}": path for path in sorted((C_DIR / "ports").glob("*.[ch]"))}
    for package in sorted({source.parent for source in KERNEL_SOURCES}):
        files |= {f"{package.name}/{path.name}": path for path in sorted(package.glob("*.[ch]"))}
    return files


def sources(model: str) -> tuple[Path, ...]:
    """Every C source and header a native ``model`` is compiled from, but its generated table."""
    return tuple(source_tree(model).values())


def compilation_units(model: str) -> list[str]:
    """The names in ``sources/`` a native ``model``'s binary is compiled from, its generated table last: the
    FMU's ``<SourceFiles>``."""
    return [name for name in source_tree(model) if name.endswith(".c")] + ["variables.c"]


def stage_sources(folder: StrPath, model: str) -> None:
    """Copy :func:`source_tree` into ``folder`` (beside the generated table): the FMU's ``sources/``."""
    for name, path in source_tree(model).items():
        (Path(folder) / name).parent.mkdir(parents=True, exist_ok=True)
        (Path(folder) / name).write_bytes(path.read_bytes())


def unavailable_platforms() -> dict[str, str]:
    """``{platform: why}`` of the :data:`PLATFORMS` not required whose compiler is not on PATH: the native
    FMUs built here carry no binary for them (``build --native`` says so)."""
    return {name: f"{platform.compiler} is not on PATH (apt package {platform.package})"
            for name, platform in PLATFORMS.items()
            if not platform.required and platform.compiler and shutil.which(platform.compiler) is None}


def _compilation(folder: Path, model: str, target: StrPath, platform: str, compiler: str | None,
                 flags: Sequence[str]) -> list[str]:
    """The command that compiles the native ``model`` in ``folder`` for ``platform`` into ``target``."""
    chosen = PLATFORMS[platform]
    return [*shlex.split(compiler or chosen.compiler or os.environ.get("CC") or "cc"), *FLAGS, *chosen.flags,
            *flags, "-I", str(folder), "-I", str(fmi_headers()), "-o", str(target),
            *(str(folder / name) for name in compilation_units(model)), *LIBRARIES]


def compile_binaries(folder: StrPath, model: str, targets: Mapping[str, StrPath], compiler: str | None = None,
                     flags: Sequence[str] = ()) -> dict[str, Path]:
    """Compile the native ``model`` whose sources are in ``folder`` into a shared library for each platform
    of ``targets``, the compilers running side by side: what any C compiler does with the FMU's
    ``sources/`` and the FMI headers.

    Parameters
    ----------
    folder : path-like
        The sources: :func:`stage_sources`' and the generated ``variables.h`` and ``variables.c``
        (:func:`fmus.native.generate.variable_sources`), the include path.
    model : str
        One of :data:`MODELS`.
    targets : mapping
        ``{platform: library to write}``, platforms of :data:`PLATFORMS`.
    compiler : str, optional
        For the linux64 binary, a C compiler taking gcc's options; default the CC environment variable,
        else ``cc``. Every other platform's is its :attr:`Platform.compiler`.
    flags : sequence of str
        Added to :data:`FLAGS` for the linux64 binary (``-fsanitize=address,undefined`` for a test).

    Returns
    -------
    dict
        ``{platform: Path(library)}``.

    Raises
    ------
    NativeBuildError
        When a compiler cannot run (naming the apt package that provides it) or fails, with its output.
    """
    folder = Path(folder)
    running = {}
    for platform, target in targets.items():
        linux = platform == "linux64"
        command = _compilation(folder, model, target, platform, compiler if linux else None, flags if linux else ())
        try:
            running[platform] = (command, subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                                           text=True))
        except OSError as exc:
            for _, started in running.values():
                started.kill()
                started.wait()
            raise NativeBuildError(f"{model}: the C compiler {command[0]!r} for {platform} could not run: {exc} "
                                   f"(apt package {PLATFORMS[platform].package})") from None
    failures = []
    for command, started in running.values():
        output, errors = started.communicate()
        if started.returncode != 0:
            failures.append(f"{model}: {shlex.join(command)} failed (exit status {started.returncode}):\n"
                            f"{(errors or output).strip()}")
    if failures:
        raise NativeBuildError("\n".join(failures))
    return {platform: Path(target) for platform, target in targets.items()}


def compile_binary(folder: StrPath, model: str, target: StrPath, compiler: str | None = None,
                   flags: Sequence[str] = ()) -> Path:
    """The linux64 binary alone: :func:`compile_binaries` with ``{"linux64": target}``."""
    return compile_binaries(folder, model, {"linux64": target}, compiler, flags)["linux64"]


def _model_identifier(fmu: StrPath) -> str:
    co_simulation = ElementTree.fromstring(read_model_description(fmu)).find("CoSimulation")
    identifier = None if co_simulation is None else co_simulation.get("modelIdentifier")
    if identifier is None:
        raise NativeBuildError(f"{fmu}: its model description has no CoSimulation modelIdentifier")
    return identifier


def robot_of(fmu: StrPath) -> bytes:
    """The robot description a pythonfmu FMU of ours was built for (its ``resources/robot.toml``)."""
    with zipfile.ZipFile(fmu) as archive:
        return archive.read(f"resources/{ROBOT_FILE}")


def _guid(parts: Iterable[bytes]) -> str:
    digest = hashlib.sha256()
    for part in parts:
        digest.update(hashlib.sha256(part).digest())
    return str(uuid.uuid5(GUID_NAMESPACE, digest.hexdigest()))


def generate(fmu: StrPath, folder: StrPath) -> tuple[str, bytes]:
    """Write the native table of the pythonfmu ``fmu`` into ``folder``; returns ``(model, model description)``."""
    folder = Path(folder)
    model = _model_identifier(fmu)
    robot_file = folder / ROBOT_FILE
    robot_file.write_bytes(robot_of(fmu))
    declared = declaration(model, robot_file, fmu)
    robot = load_robot(robot_file)
    placeholder = "00000000-0000-0000-0000-000000000000"
    units = compilation_units(model)
    made_of = [model_description(declared, placeholder, units), *(part.encode() for part in variable_sources(
        declared, model, robot, placeholder)), *(f"{name}\n".encode() + path.read_bytes()
                                                 for name, path in source_tree(model).items())]
    guid = _guid(made_of)
    header, table = variable_sources(declared, model, robot, guid)
    stage_sources(folder / "sources", model)
    (folder / "sources" / "variables.h").write_text(header)
    (folder / "sources" / "variables.c").write_text(table)
    return model, model_description(declared, guid, units)


def build_native_fmu(fmu: StrPath, destination: StrPath, compiler: str | None = None,
                     flags: Sequence[str] = (), platforms: Iterable[str] | None = None) -> Path:
    """Build the native form of the pythonfmu FMU ``fmu`` (built by :func:`fmus.build.build_fmus`).

    Parameters
    ----------
    fmu : path-like
        A pythonfmu FMU of a model in :data:`MODELS`.
    destination : path-like
        The native ``.fmu`` to write (its folder is created if missing).
    compiler, flags
        As :func:`compile_binaries`: the linux64 binary's.
    platforms : iterable of str, optional
        The :data:`PLATFORMS` to carry a binary for; default linux64 and every other whose compiler is on
        PATH (not the others: :func:`unavailable_platforms`).

    Returns
    -------
    Path
        ``destination``.

    Raises
    ------
    NativeBuildError
        When the model has no native form for the FMU's robot, or a binary cannot be built.
    """
    destination = Path(destination)
    destination.parent.mkdir(parents=True, exist_ok=True)
    if not has_native_form(fmu):
        raise NativeBuildError(f"{fmu}: its model has no native form yet for its robot ({native_forms()})")
    chosen = [name for name in PLATFORMS if name not in unavailable_platforms()] if platforms is None else list(
        platforms)
    unknown = sorted(set(chosen) - set(PLATFORMS))
    if unknown:
        raise NativeBuildError(f"no platform {', '.join(unknown)}: the platforms are {', '.join(PLATFORMS)}")
    with tempfile.TemporaryDirectory(prefix="cdpr-native-build-") as staging:
        model, description = generate(fmu, staging)
        source_folder = Path(staging) / "sources"
        binaries = compile_binaries(source_folder, model, {
            name: Path(staging) / f"{model}{PLATFORMS[name].suffix}" for name in chosen}, compiler, flags)
        with zipfile.ZipFile(fmu) as archive:
            documentation = [(n, archive.read(n)) for n in archive.namelist() if n.startswith("documentation/")]
        shipped = sorted(path for path in source_folder.rglob("*") if path.is_file())
        entries = [("modelDescription.xml", description),
                   *((f"binaries/{name}/{binary.name}", binary.read_bytes()) for name, binary in binaries.items()),
                   *((f"sources/{path.relative_to(source_folder).as_posix()}", path.read_bytes()) for path in shipped),
                   *documentation]
        with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
            for name, data in entries:
                info = zipfile.ZipInfo(name, ZIP_DATE)
                info.external_attr = 0o644 << 16
                archive.writestr(info, data, zipfile.ZIP_DEFLATED)
    return destination


def native_forms() -> str:
    """What exists natively, in one line: ``PointMassCDPR (point_mass), ...``."""
    return ", ".join(f"{model} ({', '.join(kind.model for kind in robots)})" for model, robots in MODELS.items())


def has_native_form(fmu: StrPath) -> bool:
    """Whether the model of the pythonfmu ``fmu`` exists natively for the robot it was built for."""
    with tempfile.TemporaryDirectory(prefix="cdpr-native-robot-") as folder:
        robot_file = Path(folder, ROBOT_FILE)
        robot_file.write_bytes(robot_of(fmu))
        return isinstance(load_robot(robot_file), MODELS.get(_model_identifier(fmu), ()))


def build_native_fmus(fmus: Mapping[str, StrPath], out_dir: StrPath) -> dict[str, Path]:
    """The native form of every FMU of ``fmus`` (``{stem: pythonfmu FMU}``) whose model exists natively
    for its robot, as ``out_dir/<stem>.fmu``, each with a binary for the same platforms (every one of
    :data:`PLATFORMS` but :func:`unavailable_platforms`, asked once), one compiler per core at a time; returns
    ``{stem: path}``."""
    platforms = [name for name in PLATFORMS if name not in unavailable_platforms()]
    native = [stem for stem, path in fmus.items() if has_native_form(path)]
    with ThreadPoolExecutor(os.cpu_count()) as pool:
        built = pool.map(lambda stem: build_native_fmu(fmus[stem], Path(out_dir) / f"{stem}.fmu", platforms=platforms),
                         native)
        return dict(zip(native, built))
