"""Typed kernels of the per-step physics: compiling and loading the C twins of the ``cdpr`` packages.

Each C twin lies beside the plain-float code it follows, in its package (``cdpr/<package>/*.c``, with
the header its ``layout.py`` writes, :mod:`cdpr.native.layout`): plain C99, no Python headers, so the
library depends on no Python version. :func:`compile_library` compiles every one of them into one
shared library named for the platform; the FMU build does that into each FMU's copy of this folder.
:func:`library` loads the library of the running platform from the folder of the ``cdpr`` package
imported, once; where there is none, or ``CDPR_NATIVE=0`` is set, it is None and the plain-float code
runs. A binding per twin (``cdpr/<package>/kernels.py``) exposes each kernel with the signature and
return values of the plain-float function it replaces, or None without the library; its package
exports the one that runs (``cdpr.point_mass.step_state``), and :func:`implementation` says which, for
a component to log once. A kernel that refuses its inputs (a state out of the model's domain) is
answered by :func:`raise_as_plain`, in every binding alike.
"""
import ctypes
import os
import platform
import shlex
import shutil
import struct
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

FOLDER = Path(__file__).parent       # where the library lies
ROOT = FOLDER.parent                 # the cdpr package, whose sub-packages hold the kernel sources
LIBRARY_STEM = "cdpr_kernels"
# IEEE semantics, no fused multiply-add: the kernels then round as the plain-float code does
FLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off")
LIBRARIES = ("-lm",)                  # sqrt and the like, linked rather than found in the host process
COMPILERS = ("cc", "gcc", "clang")    # tried in this order when neither ``compiler`` nor CC is given

_loaded: tuple[ctypes.PyDLL | None, str] | None = None   # (library or None, description), set by the first _load()


def platform_tag() -> str:
    """The running platform as the library's name has it, e.g. ``linux-x86_64`` or ``darwin-arm64``."""
    system = {"win32": "windows", "cygwin": "windows"}.get(sys.platform, platform.system().lower())
    machine = platform.machine().lower()
    machine = {"amd64": "x86_64", "aarch64": "arm64"}.get(machine, machine)
    if struct.calcsize("P") == 4:    # a 32-bit Python on a 64-bit machine loads 32-bit libraries
        machine = {"x86_64": "x86", "arm64": "arm"}.get(machine, machine)
    return f"{system}-{machine}"


def library_name() -> str:
    """File name of the kernel library for the running platform, e.g. ``cdpr_kernels-linux-x86_64.so``."""
    suffix = {"windows": ".dll", "darwin": ".dylib"}.get(platform_tag().partition("-")[0], ".so")
    return f"{LIBRARY_STEM}-{platform_tag()}{suffix}"


def kernel_sources() -> list[str]:
    """The kernel sources of the ``cdpr`` package at :data:`ROOT`: ``<package>/*.c``, relative to it, sorted."""
    return sorted(p.relative_to(ROOT).as_posix() for p in ROOT.glob("*/*.c"))


def compile_library(destination: str | os.PathLike[str], compiler: str | None = None) -> Path | None:
    """Compile every kernel source (:func:`kernel_sources`) into one shared library in ``destination``.

    Parameters
    ----------
    destination : path-like
        Folder to write the library into, created if missing.
    compiler : str, optional
        A C compiler taking gcc's options; default the CC environment variable, else the first of
        :data:`COMPILERS` on the PATH.

    Returns
    -------
    Path or None
        The library (named by :func:`library_name`), or None when no compiler is found or the
        compilation fails: :data:`compile_library.failure` then says why (None after a success).
    """
    # mypy does not model attributes set on a function (python/mypy#2087); this one is the documented API
    folder = Path(destination)
    compile_library.failure = None  # type: ignore[attr-defined]
    target, compile_library.failure = _compile(folder, compiler)  # type: ignore[attr-defined]
    return target


compile_library.failure = None  # type: ignore[attr-defined]


def _compile(destination: Path, compiler: str | None) -> tuple[Path | None, str | None]:
    """:func:`compile_library`: the library, or None and why not."""
    files = kernel_sources()
    if not files:
        return None, f"no kernel sources in {ROOT}"
    return compile_shared(files, ROOT, destination.resolve() / library_name(), compiler)


def compile_shared(files: list[str], folder: Path, target: Path, compiler: str | None = None
                   ) -> tuple[Path | None, str | None]:
    """Compile C sources into the shared library ``target`` with :data:`FLAGS` and :data:`LIBRARIES`.

    Parameters
    ----------
    files : list of str
        The sources, relative to ``folder``, where they are compiled: the library's bytes then do
        not depend on where the folder lies.
    folder, target : Path
        Where the sources lie; the library to write (its folder is created if missing).
    compiler : str, optional
        As :func:`compile_library` takes it.

    Returns
    -------
    (Path, None) or (None, str)
        The library, or None and why not (no compiler, or what it said).
    """
    name = compiler or os.environ.get("CC") or next(filter(shutil.which, COMPILERS), None)
    command = shlex.split(name, posix=os.name != "nt") if name else None   # CC="ccache gcc"
    if command is None:
        return None, f"no C compiler found (CC is not set, none of {', '.join(COMPILERS)} on the PATH)"
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        run = subprocess.run([*command, *FLAGS, "-o", str(target), *files, *LIBRARIES], cwd=folder,
                             capture_output=True, text=True)
    except OSError as exc:
        return None, f"C compiler {shlex.join(command)!r} could not run: {exc}"
    if run.returncode != 0 or not target.is_file():
        target.unlink(missing_ok=True)
        output = (run.stderr or run.stdout).strip() or "no output"
        return None, f"{shlex.join(command)} {' '.join(FLAGS)} failed (exit status {run.returncode}): {output}"
    return target, None


def library() -> ctypes.PyDLL | None:
    """The kernel library of this ``cdpr`` package for the running platform, loaded once; None when
    there is none, it does not load, or the environment sets ``CDPR_NATIVE=0``."""
    return _load()[0]


def implementation() -> str:
    """What runs, in one line for a log: ``native kernels <library>`` or ``plain-float code: <why>``."""
    return _load()[1]


def _load() -> tuple[ctypes.PyDLL | None, str]:
    global _loaded
    if _loaded is None:
        _loaded = _open(FOLDER / library_name())
    return _loaded


def _open(path: Path) -> tuple[ctypes.PyDLL | None, str]:
    if os.environ.get("CDPR_NATIVE") == "0":
        return None, "plain-float code: CDPR_NATIVE=0"
    if not path.is_file():
        return None, f"plain-float code: no kernel library for {platform_tag()}"
    try:
        # PyDLL keeps the GIL over the call: a kernel takes less time than releasing and taking it
        return ctypes.PyDLL(str(path)), f"native kernels {path.name}"
    except OSError as exc:
        return None, f"plain-float code: {path.name} does not load ({exc})"


def raise_as_plain(plain: Callable[..., object], *args: object) -> NoReturn:
    """Where a kernel refused its inputs: run the plain-float function it replaces, which raises the
    error the plain-float code raises there, with its message; a RuntimeError naming both if it does not
    (the kernel and its twin disagree)."""
    plain(*args)
    raise RuntimeError(f"the kernel of {plain.__module__}.{plain.__name__} refused its inputs, the plain-float "
                       f"code did not: {args}")
