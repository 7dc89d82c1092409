"""The shipped systems: their names, the parameter sets their archives carry, and the ``.ssp`` file a
name stands for.

Apart from the packager: a shipped system not yet built is built by the command line
(``cdpr-cosim build``, in a process of its own), so that running and sweeping import nothing of
:mod:`orchestrator.build` or :mod:`fmus.build`.
"""
import os
import subprocess
import sys
import tomllib
from pathlib import Path

from orchestrator.errors import SSPError
from ssp import SOURCES

BUILD_DIR = Path("build")   # where a shipped system named on the command line is built
NATIVE_DIR = "native"       # build --native: <out>/native/fmus, <out>/native/ssp


def ssp_names() -> list[str]:
    """Names of the systems whose sources (``ssp/<name>.ssd``) ship with the library."""
    return sorted(p.stem for p in SOURCES.glob("*.ssd"))


def shipped_resources() -> dict[str, list[str]]:
    """``{system: [parameter set file, ...]}``: the alternative parameter sets each shipped archive
    carries (``ssp/resources.toml``), checked against the shipped systems and files."""
    manifest = SOURCES / "resources.toml"
    resources = tomllib.loads(manifest.read_text(encoding="utf-8"))
    for system, files in resources.items():
        if system not in ssp_names():
            raise SSPError(f"{manifest}: {system} is not a shipped system ({', '.join(ssp_names())})")
        missing = [f for f in files if not (SOURCES / "parameters" / f).is_file()]
        if missing:
            raise SSPError(f"{manifest}: {system}: no such parameter set in ssp/parameters: {', '.join(missing)}")
    return resources


def resolve_ssp(name_or_path: str | os.PathLike[str], native: bool = False) -> Path:
    """A path to an SSP: the file or folder given, or a shipped system's archive in ``build/``, built
    there first (every shipped system, by ``cdpr-cosim build``) when it is not.

    Parameters
    ----------
    name_or_path : str or path-like
        An ``.ssp`` archive or folder, or the name of a shipped system.
    native : bool
        For a name: the system packed with the native FMUs, ``build/native/ssp/<name>.ssp`` (built by
        ``cdpr-cosim build --native``). A path names its FMUs itself: refused with it.

    Raises
    ------
    SSPError
        For a name that is neither a file nor a shipped system, a path with ``native``, or a build that
        failed (its last message).
    """
    path = Path(name_or_path)
    if path.exists():
        if native:
            raise SSPError(f"{name_or_path}: a native form is chosen by a shipped system's name; "
                           f"an .ssp holds its FMUs itself")
        return path
    if name_or_path not in ssp_names():
        raise SSPError(f"{name_or_path}: no such file, and not a shipped system ({', '.join(ssp_names())})")
    built = (BUILD_DIR / NATIVE_DIR if native else BUILD_DIR) / "ssp" / f"{name_or_path}.ssp"
    if not built.exists():
        done = subprocess.run([sys.executable, "-m", "orchestrator.cli", "build", "--out", str(BUILD_DIR),
                               *(["--native"] if native else [])], capture_output=True, text=True)
        if done.returncode != 0:
            reason = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise SSPError(f"{name_or_path}: building the shipped systems into {BUILD_DIR} failed: {reason}")
    return built
