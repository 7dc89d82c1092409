"""The master's stepping loop compiled (``master.c`` beside this module), for :class:`orchestrator.exchange.Exchange`.

A call into an FMU through ctypes costs ~0.4 us of Python, whatever the FMU does; with native FMUs
those calls were most of a step. ``master.c`` carries out the same program (the exchange's FMI calls
and copies, then its recorded row, then the doSteps) for a block of communication points in one call
from Python, calling the FMUs' functions directly: the same calls with the same arguments in the
same order, so the same results to the bit.

It is compiled by the C compiler :mod:`cdpr.native` finds (the kernels' flags: IEEE semantics, no
fused multiply-add) once per source, flags and compiler, into the user's cache folder
(``$XDG_CACHE_HOME/cdpr-cosim``, else ``~/.cache/cdpr-cosim``; a temporary folder of the process
where that cannot be written): a compilation takes 0.1-0.4 s, which every process would pay. Where no
compiler is found or it fails, or the environment sets ``CDPR_COMPILED_MASTER=0``, :func:`library` is
None and the exchange steps in Python; :func:`implementation` says which, and why.
"""
import atexit
import ctypes
import hashlib
import os
import shutil
import tempfile
from functools import cache
from pathlib import Path

from cdpr.native import COMPILERS, FLAGS, compile_shared, library_name

SOURCE = Path(__file__).with_name("master.c")
# an instruction's kind, as master.c's enum cdpr_kind
CALL, COPY_REAL, COPY_BOOLEAN, BOOLEAN_TO_REAL = range(4)


class Instruction(ctypes.Structure):
    """master.c's ``cdpr_instruction``: an FMI get or set (``access(component, vrs, n, destination)``,
    its status checked) or a copy of ``n`` values from ``source`` to ``destination``."""
    _fields_ = [("kind", ctypes.c_int), ("access", ctypes.c_void_p), ("component", ctypes.c_void_p),
                ("vrs", ctypes.c_void_p), ("n", ctypes.c_size_t), ("destination", ctypes.c_void_p),
                ("source", ctypes.c_void_p)]


class Stepper(ctypes.Structure):
    """master.c's ``cdpr_stepper``: one FMU's fmi2DoStep and component."""
    _fields_ = [("do_step", ctypes.c_void_p), ("component", ctypes.c_void_p)]


def library() -> ctypes.PyDLL | None:
    """The compiled loop's library, compiled and loaded once per process; None where it cannot be
    (:func:`implementation` says why) or ``CDPR_COMPILED_MASTER=0`` is set."""
    return _load()[0]


def implementation() -> str:
    """Which loop steps, in one line: ``compiled master <library>`` or ``Python master: <why>``."""
    return _load()[1]


@cache
def _load() -> tuple[ctypes.PyDLL | None, str]:
    if os.environ.get("CDPR_COMPILED_MASTER") == "0":
        return None, "Python master: CDPR_COMPILED_MASTER=0"
    compiler = os.environ.get("CC") or next(filter(shutil.which, COMPILERS), None) or ""
    key = hashlib.sha256(b"\0".join([SOURCE.read_bytes(), " ".join(FLAGS).encode(), compiler.encode()]))
    name = library_name().replace("kernels", f"master-{key.hexdigest()[:16]}")
    target = _cache_folder() / name
    if not target.is_file():
        # compiled beside it and renamed: a process loading it meanwhile sees the whole library or none
        scratch = Path(tempfile.mkdtemp(prefix="cdpr-master-", dir=target.parent))
        try:
            built, failure = compile_shared([SOURCE.name], SOURCE.parent, scratch / name, compiler or None)
            if built is None:
                return None, f"Python master: {failure}"
            os.replace(built, target)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
    # PyDLL keeps the interpreter lock over the call, as the Python loop's calls do: a pythonfmu
    # FMU takes it at once, and its logger's callback runs Python
    loaded = ctypes.PyDLL(str(target))
    loaded.cdpr_master_run.restype = ctypes.c_long
    loaded.cdpr_master_run.argtypes = [ctypes.POINTER(Instruction), ctypes.c_size_t, ctypes.POINTER(Stepper),
                                       ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                       ctypes.c_double, ctypes.c_double, ctypes.c_long, ctypes.c_long,
                                       ctypes.POINTER(ctypes.c_long)]
    return loaded, f"compiled master {target}"


def _cache_folder() -> Path:
    """The user's cache folder for the library, made if missing; a temporary one removed at exit
    where it cannot be."""
    folder = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cdpr-cosim"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if os.access(folder, os.W_OK):
            return folder
    except OSError:
        pass
    folder = Path(tempfile.mkdtemp(prefix="cdpr-master-"))
    atexit.register(shutil.rmtree, folder, True)
    return folder
