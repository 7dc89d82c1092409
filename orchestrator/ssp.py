"""Reading System Structure Packages: the archive or folder, its SSD and its SSV parameter sets.

Every document is read as UTF-8 without a DOCTYPE, so without entities of any kind and without
network access, validated against the SSP 1.0 schemas that fmpy ships, and turned into plain
records (:class:`System` and the records it holds). Archives (SSPs, and the FMUs inside them) are
unpacked by :func:`extract`, which writes nothing outside its folder. Every error is a
:class:`SSPError` naming the file and, where there is one, the line and element.
"""
import contextlib
import math
import numbers
import os
import re
import shutil
import stat
import tempfile
import zipfile
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import NamedTuple

import fmpy.ssp
import numpy as np
from lxml import etree

from orchestrator.errors import OrchestratorError, SSPError

SCHEMA_DIR = Path(fmpy.ssp.__file__).parent / "schema"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
MAX_UNPACKED_BYTES = 1 << 30       # an archive that unpacks to more than this is refused
MAX_ENTRIES = 10_000               # an archive with more entries than this is refused
_CHUNK = 1 << 20                   # bytes unpacked at a time
_ZIP_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, OSError, ValueError)
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")
FMI_TYPES = ("Real", "Integer", "Boolean", "String")     # the types a parameter can be given a value of
INTEGER_RANGE = (-2**31, 2**31 - 1)                      # fmi2Integer is a 32-bit int
BOOLEAN_TEXT = {"true": True, "1": True, "false": False, "0": False}     # as FMI and SSV write them
FMIValue = float | int | bool | str     # a value of one of FMI_TYPES, as Python holds it
StrPath = str | os.PathLike[str]        # a path, as text or path-like


@dataclass(frozen=True, slots=True)
class ParameterValue:
    """A value given to a parameter: by an SSD binding, a parameter set, ``--set`` or a sweep."""
    type: str | None                    # one of TYPES, as given (an Enumeration's value is its item name); None:
    value: FMIValue                     # as the FMU declares the variable (an override, typed where it is bound)
    unit: str | None
    origin: str                         # where it was given, for messages: "file:line", "--set", ...


class Endpoint(NamedTuple):
    """One end of a connection: a component's connector (a variable of its FMU)."""
    component: str
    connector: str


@dataclass(frozen=True, slots=True)
class Connector:
    """A connector an SSD declares for a component (``kind`` input, output, parameter, ...)."""
    kind: str
    type: str | None                    # one of TYPES, None where the SSD gives none
    unit: str | None
    line: int


@dataclass(frozen=True, slots=True)
class Component:
    """An FMU component of an SSD: its FMU file, declared connectors and bound parameter values."""
    source: Path
    connectors: dict[str, Connector]
    parameters: dict[str, ParameterValue]
    line: int


@dataclass(frozen=True, slots=True)
class Connection:
    """A connection of an SSD, from an output (``start``) to an input (``end``)."""
    start: Endpoint
    end: Endpoint
    line: int


@dataclass(frozen=True, slots=True)
class System:
    """The system of an SSD; times in s, finite, None where the SSD gives none."""
    name: str
    file: Path                          # the SSD, for messages
    components: dict[str, Component]
    system_parameters: dict[str, ParameterValue]   # names "component.variable"
    settings: dict[str, list[str]]      # System-level parameters a ParameterMapping spreads over variables
    connections: list[Connection]
    start_time: float | None
    stop_time: float | None
    step_size: float | None             # the osp:FixedStepAlgorithm's baseStepSize


@contextlib.contextmanager
def unpacked(path: StrPath) -> Iterator[Path]:
    """Yield the folder of an SSP: the folder itself, or an archive unpacked into a temporary folder.

    The archive is unpacked by :func:`extract`; the temporary folder is removed however the body
    ends, and messages name files inside it as ``archive.ssp/inner/path``.
    """
    path = Path(path)
    if path.is_dir():
        yield path
        return
    if not path.is_file():
        raise SSPError(f"{path}: no such SSP file or folder")
    folder = Path(tempfile.mkdtemp(prefix="cdpr-ssp-"))
    try:
        extract(path, folder)
        yield folder
    except OrchestratorError as exc:    # of any kind: the callers' own errors keep their type
        exc.args = (str(exc).replace(str(folder), str(path)),)
        raise
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def extract(archive: StrPath, folder: StrPath) -> None:
    """Unpack the zip ``archive`` (an SSP or an FMU) into the existing, empty ``folder``.

    Refused with the entry's name, before anything is written: entries that would land outside
    ``folder`` (``..``, absolute paths, drive letters, backslashes), links, encrypted entries,
    compression other than stored or deflated (the two FMI and SSP archives use), more than
    :data:`MAX_ENTRIES` entries or more than :data:`MAX_UNPACKED_BYTES` declared. While unpacking,
    the bytes written are counted against the same limit, so the declared sizes are not trusted
    (zipfile itself also stops an entry at its declared size and then fails its CRC check). A
    truncated, damaged or non-zip file is refused as such. On refusal ``folder`` may hold part
    of the archive: the caller removes it.
    """
    try:
        with zipfile.ZipFile(archive) as zf:
            entries = zf.infolist()
            _check_entries(archive, entries)
            budget = MAX_UNPACKED_BYTES
            for entry in entries:
                try:
                    budget = _unpack_entry(archive, zf, entry, Path(folder), budget)
                except SSPError:    # a ValueError too
                    raise
                except _ZIP_ERRORS as exc:
                    raise SSPError(f"{archive}: entry {entry.filename!r} cannot be unpacked "
                                   f"({getattr(exc, 'strerror', None) or exc})") from None
    except SSPError:
        raise
    except _ZIP_ERRORS as exc:
        raise SSPError(f"{archive}: not a zip archive, or a damaged one ({exc})") from None


def _check_entries(archive: StrPath, entries: list[zipfile.ZipInfo]) -> None:
    if len(entries) > MAX_ENTRIES:
        raise SSPError(f"{archive}: {len(entries)} entries, more than the limit of {MAX_ENTRIES}, refused")
    declared = sum(e.file_size for e in entries)
    if declared > MAX_UNPACKED_BYTES:
        raise SSPError(f"{archive}: declares {declared} bytes unpacked, more than the limit of "
                       f"{MAX_UNPACKED_BYTES} bytes, refused")
    for entry in entries:
        name = entry.filename
        parts = PurePosixPath(name).parts
        if not parts or name.startswith("/") or ".." in parts or "\\" in name or PureWindowsPath(name).drive:
            raise SSPError(f"{archive}: entry {name!r} would leave the archive folder, refused")
        if stat.S_ISLNK(entry.external_attr >> 16):
            raise SSPError(f"{archive}: entry {name!r} is a link, refused")
        if entry.flag_bits & 0x1:
            raise SSPError(f"{archive}: entry {name!r} is encrypted, refused")
        if entry.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise SSPError(f"{archive}: entry {name!r} uses compression method {entry.compress_type}; "
                           f"only stored (0) and deflated (8) entries are read")


def _unpack_entry(archive: StrPath, zf: zipfile.ZipFile, entry: zipfile.ZipInfo, folder: Path, budget: int) -> int:
    """Write one entry below ``folder``; returns the bytes left of the budget."""
    target = folder.joinpath(*PurePosixPath(entry.filename).parts)
    if entry.is_dir():
        target.mkdir(parents=True, exist_ok=True)
        return budget
    target.parent.mkdir(parents=True, exist_ok=True)
    with zf.open(entry) as source, open(target, "xb") as sink:    # "x": a repeated name is refused
        while chunk := source.read(min(_CHUNK, budget + 1)):
            budget -= len(chunk)
            if budget < 0:
                raise SSPError(f"{archive}: unpacks to more than {MAX_UNPACKED_BYTES} bytes "
                               f"(at entry {entry.filename!r}), refused")
            sink.write(chunk)
    return budget


@cache
def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(SCHEMA_DIR / name)))


def parse_xml(path: StrPath, schema_name: str | None = None) -> etree._Element:
    """Parse ``path`` as UTF-8 without a DOCTYPE or network access; validate it against
    ``schema_name`` (an SSP 1.0 schema file) if given.

    A DOCTYPE is refused before parsing, so no entity is ever declared, let alone expanded
    (libxml2 substitutes internal entities in attribute values whatever the parser options). The
    encoding is forced to UTF-8, which SSP and FMI prescribe, and a document declaring another is
    refused, so that no other XML reader (fmpy's, for a model description) sees a different text.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise SSPError(f"{path}: cannot be read ({exc.strerror})") from None
    declared = re.match(rb"(?:\xef\xbb\xbf)?\s*<\?xml[^>]*?encoding\s*=\s*[\"']([^\"']*)", data)
    if declared and declared.group(1).lower() not in (b"utf-8", b"utf8"):
        raise SSPError(f"{path}: declares encoding {declared.group(1).decode(errors='replace')!r}; "
                       f"SSP and FMI documents are UTF-8")
    if b"<!DOCTYPE" in data:
        raise SSPError(f"{path}: a DOCTYPE declaration is not allowed in SSP documents")
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False,
                             encoding="utf-8")
    try:
        root = etree.fromstring(data, parser, base_url=str(path))
    except etree.XMLSyntaxError as exc:
        raise SSPError(f"{path}:{exc.lineno}: malformed XML: {exc.msg}") from None
    if schema_name is not None:
        schema = _schema(schema_name)
        if not schema.validate(root):
            error = schema.error_log.last_error  # type: ignore[attr-defined]  # lxml-stubs declare _ErrorLog empty
            raise SSPError(f"{path}:{error.line}: does not follow the SSP 1.0 schema: {error.message}")
    return root


def typed_value(kind: str, value: object) -> FMIValue:
    """``value`` as a value of the FMI type ``kind`` (one of :data:`FMI_TYPES`): text as FMI and SSV
    write values (``"0.25"``, ``"2"``, ``"true"`` or ``"1"``, ``"false"`` or ``"0"``, any text for a
    String), or a Python value of that type (a number for a Real, a whole number for an Integer, a bool
    or a number 0 or 1 for a Boolean, a str for a String).

    Raises
    ------
    ValueError
        ``value`` is not one of ``kind``'s (an Integer also outside 32 bits).
    """
    if kind == "String":
        if not isinstance(value, str):
            raise ValueError(f"{value!r} is not text")
        return value
    if kind == "Boolean":
        if isinstance(value, str) and value.strip() in BOOLEAN_TEXT:
            return BOOLEAN_TEXT[value.strip()]
        if isinstance(value, numbers.Number | np.bool_) and value in (0, 1):
            return bool(value)
        raise ValueError(f"{value!r} is not true, false, 1 or 0")
    if isinstance(value, bool) or not isinstance(value, str | numbers.Real):
        raise ValueError(f"{value!r} is not a number")
    try:
        number = (float if kind == "Real" else int)(value) if isinstance(value, str) else value
    except ValueError:
        raise ValueError(f"{value!r} is not a {'number' if kind == 'Real' else 'whole number'}") from None
    if kind == "Real":
        return float(number)
    # a Real that is not an Integral is taken at its float value, the value its whole-number check reads
    if isinstance(number, numbers.Integral):
        whole = int(number)
    elif float(number).is_integer():
        whole = int(float(number))
    else:
        raise ValueError(f"{value!r} is not a whole number")
    if not INTEGER_RANGE[0] <= whole <= INTEGER_RANGE[1]:
        raise ValueError(f"{value!r} is outside the 32-bit Integer range")
    return whole


def read_ssv(path: StrPath, prefix: str = "") -> dict[str, ParameterValue]:
    """Read a parameter set (``.ssv``).

    Returns
    -------
    dict
        ``prefix + parameter name`` -> :class:`ParameterValue`, its ``origin`` ``"file:line"`` of
        the parameter.
    """
    return _parameter_set(parse_xml(path, "SystemStructureParameterValues.xsd"), path, prefix)


def _parameter_set(element, path, prefix):
    values = {}
    for parameter in element.iterfind("ssv:Parameters/ssv:Parameter", NS):
        value = next(parameter.iterchildren(etree.Element), None)    # comments skipped
        if value is None:
            raise SSPError(f"{path}:{parameter.sourceline}: parameter {prefix + parameter.get('name')!r} has no value")
        kind = etree.QName(value).localname
        raw = value.get("value")
        try:
            converted = raw if kind not in FMI_TYPES else typed_value(kind, raw)
        except (TypeError, ValueError):
            # an inline set in an SSD is not held to the SSV schema: its values are checked here
            raise SSPError(f"{path}:{value.sourceline}: parameter {prefix + parameter.get('name')!r}: "
                           f"{raw!r} is not a {kind} value") from None
        values[prefix + parameter.get("name")] = ParameterValue(kind, converted, value.get("unit"),
                                                                f"{path}:{parameter.sourceline}")
    return values


def read_ssd(folder: StrPath, ssd_name: str = "SystemStructure.ssd") -> System:
    """Read and validate the system structure of an unpacked SSP.

    Parameters
    ----------
    folder : path-like
        The SSP folder (see :func:`unpacked`).
    ssd_name : str
        The SSD file inside it.

    Returns
    -------
    System
        Its ``settings`` are the System-level parameters a ParameterMapping spreads over several
        variables, ``{name: ["component.variable", ...]}``: one setting for all of them.

    What the master cannot honour is refused rather than ignored: elements other than FMU
    components (sub-systems, signal dictionaries), transformations on connections, parameter
    mappings with transformations, and files referenced from outside the SSP folder.
    """
    folder = Path(folder)
    path = folder / ssd_name
    if not path.is_file():
        raise SSPError(f"{folder}: no {ssd_name} in the SSP")
    root = parse_xml(path, "SystemStructureDescription.xsd")
    system = root.find("ssd:System", NS)
    assert system is not None, "the SSD schema requires a System"
    components: dict[str, Component] = {}
    for element in system.iterfind("ssd:Elements/*", NS):
        if etree.QName(element).localname != "Component":
            raise SSPError(f"{path}:{element.sourceline}: {etree.QName(element).localname} "
                           f"{element.get('name')!r}: only FMU components are supported as elements")
        name = required_attribute(element, "name")
        if name in components:
            raise SSPError(f"{path}:{element.sourceline}: two components named {name!r}")
        components[name] = Component(source=_member(path, element, "source", f"component {name!r}: source"),
                                     connectors=_connectors(element), parameters=_bindings(element, path),
                                     line=_line(element))
    connections = []
    for c in system.iterfind("ssd:Connections/ssd:Connection", NS):
        start, end = c.get("startElement"), c.get("endElement")
        if start is None or end is None:
            raise SSPError(f"{path}:{c.sourceline}: connections to system connectors are not supported")
        for child in c.iterchildren(etree.Element):
            if etree.QName(child).localname.endswith("Transformation"):
                raise SSPError(f"{path}:{child.sourceline}: connection {c.get('startElement')}."
                               f"{c.get('startConnector')} -> {c.get('endElement')}.{c.get('endConnector')}: "
                               f"{etree.QName(child).localname} is not supported")
        connections.append(Connection(start=Endpoint(start, required_attribute(c, "startConnector")),
                                      end=Endpoint(end, required_attribute(c, "endConnector")), line=_line(c)))
    experiment = root.find("ssd:DefaultExperiment", NS)
    fixed = None if experiment is None else experiment.find(".//osp:FixedStepAlgorithm", NS)
    if fixed is not None and fixed.get("baseStepSize") is None:
        raise SSPError(f"{path}:{fixed.sourceline}: FixedStepAlgorithm without a baseStepSize")
    settings: dict[str, list[str]] = {}
    system_parameters = _bindings(system, path, settings)
    return System(name=required_attribute(root, "name"), file=path, components=components,
                  system_parameters=system_parameters, settings=settings, connections=connections,
                  start_time=_seconds(path, experiment, "startTime"), stop_time=_seconds(path, experiment, "stopTime"),
                  step_size=_seconds(path, fixed, "baseStepSize"))


def required_attribute(element: etree._Element, attribute: str) -> str:
    """An attribute the schema requires, so present in a validated document (and in the SSDs the library writes)."""
    value = element.get(attribute)
    assert value is not None, f"the SSP schema requires {attribute}"
    return value


def _line(element: etree._Element) -> int:
    """The line of a parsed element (lxml-stubs leave ``sourceline`` untyped; a parsed element has one)."""
    line: int = element.sourceline   # type: ignore[assignment]  # lxml-stubs: sourceline = ... (Optional[int])
    return line


def _seconds(path, element, name):
    """A time attribute (s) as a finite float, None where absent."""
    raw = None if element is None else element.get(name)
    if raw is None:
        return None
    try:
        value = float(raw)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise SSPError(f"{path}:{element.sourceline}: {etree.QName(element).localname} {name}={raw!r} "
                       f"is not a finite number of seconds")
    return value


def _member(path, element, attribute, what):
    """The file that ``attribute`` of ``element`` names relative to the SSD, which must be inside the
    SSP folder: no absolute path, URI scheme, ``..`` or backslash."""
    reference = element.get(attribute)
    parts = PurePosixPath(reference or "").parts
    if (not parts or reference.startswith("/") or ".." in parts or ":" in reference or "\\" in reference
            or not path.parent.joinpath(*parts).is_file()):
        raise SSPError(f"{path}:{element.sourceline}: {what} {reference!r} is not in the SSP")
    return path.parent.joinpath(*parts)


def _connectors(element):
    connectors = {}
    for c in element.iterfind("ssd:Connectors/ssd:Connector", NS):
        kind_element = next((e for e in c.iterchildren(etree.Element) if etree.QName(e).localname in TYPES), None)
        connectors[c.get("name")] = Connector(
            kind=c.get("kind"), type=None if kind_element is None else etree.QName(kind_element).localname,
            unit=None if kind_element is None else kind_element.get("unit"), line=c.sourceline)
    return connectors


def _bindings(element, path, settings=None):
    """Parameter values of an element's ParameterBindings, later bindings overriding earlier ones.

    A binding's ParameterMapping renames each mapped parameter to its targets (one source may feed
    several); ``settings``, when given, collects ``{source: [targets]}``.
    """
    values = {}
    for binding in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        prefix = binding.get("prefix", "")
        if binding.get("source") is not None:
            if binding.get("sourceBase", "SSD") != "SSD":
                raise SSPError(f"{path}:{binding.sourceline}: sourceBase {binding.get('sourceBase')!r} "
                               f"is not supported (only SSD)")
            found = read_ssv(_member(path, binding, "source", "parameter set"))
        else:
            inline = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            found = {} if inline is None else _parameter_set(inline, path, "")
        targets = _mapping(binding, path)
        for name, value in found.items():
            for target in targets.get(name, [name]):
                values[prefix + target] = value
        if settings is not None:
            settings.update({source: [prefix + t for t in names] for source, names in targets.items()})
    return values


def _mapping(binding, path):
    """``{source: [targets]}`` of a binding's ParameterMapping (inline or a ``.ssm`` file), empty without one."""
    element = binding.find("ssd:ParameterMapping", NS)
    if element is None:
        return {}
    if element.get("source") is not None:
        if element.get("sourceBase", "SSD") != "SSD":
            raise SSPError(f"{path}:{element.sourceline}: sourceBase {element.get('sourceBase')!r} "
                           f"is not supported (only SSD)")
        where = _member(path, element, "source", "parameter mapping")
        mapping = parse_xml(where, "SystemStructureParameterMapping.xsd")
    else:
        where, mapping = path, element.find("ssm:ParameterMapping", NS)
        if mapping is None:
            raise SSPError(f"{path}:{element.sourceline}: ParameterMapping holds no ssm:ParameterMapping")
        schema = _schema("SystemStructureParameterMapping.xsd")
        if not schema.validate(mapping):
            raise SSPError(f"{path}:{schema.error_log.last_error.line}: does not follow the SSP 1.0 schema: "
                           f"{schema.error_log.last_error.message}")
    targets = {}
    for entry in mapping.iterfind("ssm:MappingEntry", NS):
        for child in entry.iterchildren(etree.Element):
            if etree.QName(child).localname.endswith("Transformation"):
                raise SSPError(f"{where}:{child.sourceline}: mapping entry {entry.get('source')} -> "
                               f"{entry.get('target')}: {etree.QName(child).localname} is not supported")
        targets.setdefault(entry.get("source"), []).append(entry.get("target"))
    return targets
