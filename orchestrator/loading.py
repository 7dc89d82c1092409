"""Loading FMUs: each unpacked once per process, its model description read, instantiated through
fmpy with one logger that routes every FMU's messages to its instance."""
import atexit
import ctypes
import hashlib
import os
import shutil
import sys
import tempfile
from functools import cache
from pathlib import Path

from fmpy import calloc, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

from orchestrator.errors import SSPError
from orchestrator.ssp import System, extract, parse_xml

_MESSAGES: dict[str, list[str]] = {}   # instance name -> the messages its FMU logged
_WARNINGS: dict[str, list[str]] = {}   # instance name -> the messages its FMU logged with status fmi2Warning
FMI2_WARNING = 1


def _route_message(environment: object, instance: bytes, status: int, category: bytes, message: bytes) -> None:
    name, text = instance.decode(errors="replace"), message.decode(errors="replace")
    _MESSAGES.setdefault(name, []).append(text)
    if status == FMI2_WARNING:
        _WARNINGS.setdefault(name, []).append(text)


# fmpy's native proxy formats the FMUs' printf-style messages; it keeps a single target for the
# whole process, so one logger serves every instance and routes by instance name.
_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_route_message)
_CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
_CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(ctypes.byref(_CALLBACKS))


class LoadedFMU:
    """One FMU of a system: its model description, fmpy slave and the messages it logged."""

    def __init__(self, name: str, source: Path) -> None:
        self.name, self.source = name, source
        self.directory = unpacked_fmu(source)
        try:
            self.description = read_model_description(self.directory, validate=False)
        except Exception as exc:
            raise SSPError(f"{source}: not a usable FMU ({exc})") from None
        if self.description.coSimulation is None:
            raise SSPError(f"{source}: component {name!r} is not a co-simulation FMU")
        self.variables = {v.name: v for v in self.description.modelVariables}
        # what the FMU logged; those of status fmi2Warning
        self.messages: list[str] = []
        self.warnings: list[str] = []
        self.slave: FMU2Slave | None = None
        self.failed = False

    @property
    def instance(self) -> FMU2Slave:
        """The fmpy slave, once :meth:`instantiate` made it (the loop's FMI calls need it)."""
        assert self.slave is not None, f"{self.name} is not instantiated"
        return self.slave

    def instantiate(self) -> None:
        self.slave = FMU2Slave(guid=self.description.guid, unzipDirectory=self.directory,
                               modelIdentifier=self.description.coSimulation.modelIdentifier,
                               instanceName=self.name)
        _MESSAGES[self.name], _WARNINGS[self.name] = self.messages, self.warnings
        self.slave.instantiate(callbacks=_CALLBACKS, loggingOn=True)
        # pythonfmu inserts the resources folder into sys.path at every instantiation: one is enough
        resources = str(Path(self.directory) / "resources")
        while sys.path.count(resources) > 1:
            sys.path.remove(resources)

    def reason(self, what: str) -> str:
        """Explain the failed call ``what`` by the FMU's own last message, which says what failed
        and when (cdpr-cosim FMUs start theirs with the instance name); else by any message.

        The instance is marked failed: it is left allocated, since freeing a pythonfmu instance
        after an error or fatal status was seen to corrupt the process heap.
        """
        self.failed = True
        ours = [m for m in self.messages if m.startswith(f"{self.name}: ")]
        if ours:
            return f"{self.name} ({self.source.name}): {ours[-1].removeprefix(f'{self.name}: ')}"
        detail = self.messages[-1] if self.messages else "the FMU logged no reason"
        return f"{self.name} ({self.source.name}): {what}: {detail}"

    def close(self) -> None:
        if self.slave is not None and not self.failed:
            self.slave.terminate()
            # freeInstance would also dlclose the library, which crashes pythonfmu FMUs loaded again later
            self.slave.fmi2FreeInstance(self.slave.component)
        self.slave = None


def load_fmus(system: System) -> dict[str, LoadedFMU]:
    """The not yet instantiated FMUs of a system, read from their model descriptions, in the
    SSD's order of components."""
    return {name: LoadedFMU(name, c.source) for name, c in system.components.items()}


_EXTRACTED: dict[str, str] = {}   # sha256 of an FMU file -> the folder it was unpacked into, for this process


def unpacked_fmu(source: str | os.PathLike[str]) -> str:
    """The folder of an unpacked FMU, unpacked once per process and content.

    Every unpacked copy of a pythonfmu binary is loaded as a library of its own, with its own
    threads; reusing one copy per FMU keeps a long session to a handful of libraries (hundreds of
    copies were seen to corrupt the heap at process exit) and makes repeated runs start faster.
    The archive is unpacked by :func:`orchestrator.ssp.extract` (nothing outside its folder, a
    byte budget) and its ``modelDescription.xml`` read by our parser first (UTF-8, no DOCTYPE):
    fmpy's parser, which reads it next, substitutes entities. Messages name the files as
    ``X.fmu/inner/path``.
    """
    try:
        with open(source, "rb") as file:
            digest = hashlib.file_digest(file, "sha256").hexdigest()
    except OSError as exc:
        raise SSPError(f"{source}: cannot be read ({exc.strerror})") from None
    if digest not in _EXTRACTED:
        folder = _extraction_root() / digest[:16]
        folder.mkdir()
        try:
            extract(source, folder)
            parse_xml(folder / "modelDescription.xml")
        except SSPError as exc:
            shutil.rmtree(folder, ignore_errors=True)
            exc.args = (str(exc).replace(str(folder), str(source)),)
            raise
        _EXTRACTED[digest] = str(folder)
    return _EXTRACTED[digest]


def remove_unpacked_fmus() -> None:
    """Remove the unpacked FMUs now, for a process about to leave by ``os._exit``, which runs no
    exit handlers (the folder would be left in the temporary directory)."""
    if _extraction_root.cache_info().currsize:
        shutil.rmtree(_extraction_root(), ignore_errors=True)
        _extraction_root.cache_clear()
    _EXTRACTED.clear()


@cache
def _extraction_root() -> Path:
    root = Path(tempfile.mkdtemp(prefix="cdpr-fmus-"))
    atexit.register(shutil.rmtree, root, True)
    return root
