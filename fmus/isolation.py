"""Each FMU runs on its own copy of ``cdpr``, ``fmus`` and ``pythonfmu``.

pythonfmu imports an FMU's Python code by module name into the host's one interpreter, so two FMUs
(or an FMU and the host) that bundle packages of the same name would otherwise share the first
copy loaded — silently, whatever version each was built from. An FMU's entry module (generated
by :mod:`fmus.build`) therefore brackets its imports with :func:`enter` and :func:`leave`: the
packages come from its own ``resources`` folder, the loaded modules are then filed under a name
private to that FMU, and the host gets its own back.
"""
import os
import sys
from pathlib import Path
from types import ModuleType

PACKAGES = ("cdpr", "fmus", "pythonfmu")
Entered = tuple[Path, set[str], dict[str, ModuleType]]   # enter(): the folder, the packages bundled, the host's


def enter(resources: str | os.PathLike[str], namespace: str) -> Entered:
    """Make ``resources`` the only source of :data:`PACKAGES`; returns what :func:`leave` restores.

    The bundled ``pythonfmu`` is used unless the host already runs the same version: then the
    component derives from the host's ``Fmi2Slave``, as pythonfmu's builder requires. pythonfmu
    runs the entry module again at every instantiation: the modules filed under ``namespace`` by an
    earlier one are used again rather than loaded anew (which kept ~250 kB alive per instance).
    """
    resources = Path(resources)
    bundled = {p for p in PACKAGES if (resources / p).is_dir()}
    if "pythonfmu" in bundled and _host_has_same_pythonfmu(resources):
        bundled.remove("pythonfmu")
    hosts = {name: sys.modules.pop(name) for name in list(sys.modules) if _top(name) in bundled}
    prefix = namespace + "."
    sys.modules.update({name[len(prefix):]: module for name, module in list(sys.modules.items())
                        if name.startswith(prefix) and _top(name[len(prefix):]) in bundled})
    sys.path.insert(0, str(resources))
    return resources, bundled, hosts


def leave(entered: Entered, namespace: str) -> None:
    """File the modules loaded since :func:`enter` as ``namespace.<name>``; restore the host's."""
    resources, bundled, hosts = entered
    sys.path.remove(str(resources))
    loaded = {name: sys.modules.pop(name) for name in list(sys.modules) if _top(name) in bundled}
    sys.modules.update({f"{namespace}.{name}": module for name, module in loaded.items()})
    sys.modules.update(hosts)


def _top(name: str) -> str:
    return name.partition(".")[0]


def _host_has_same_pythonfmu(resources: Path) -> bool:
    host = sys.modules.get("pythonfmu")
    version = (resources / "pythonfmu" / "_version.py").read_text()
    return host is not None and f'"{getattr(host, "__version__", None)}"' in version
