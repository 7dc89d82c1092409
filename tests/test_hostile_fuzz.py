"""Fuzzing the readers: mutated SSDs, SSVs, archives and FMUs give a valid system or an SSPError with
a message, never another exception, a hang or a crash.

Each test mutates the shipped NCGPC system and runs what a user's file goes through before anything
is stepped: ``unpacked``/``extract``, ``read_ssd``, ``read_ssv`` and the master's checks
(``check_ssp``). The example counts are fixed and the examples derandomized, so the suite takes the
same time and finds the same things every run; the number of cases that ran is printed at the end.
"""
import collections
import os
import shutil
import signal
import stat
import zipfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

from cdpr.errors import RobotError
from cdpr.robot import bundled_robots, load_robot, robot_path
from helpers.hostile import files_below, unpack
from orchestrator import SSPError, loading
from orchestrator.binding import check_ssp
from orchestrator.ssp import extract, read_ssd, read_ssv, unpacked
from orchestrator.sweep import SweepError, load_sweep

pytestmark = pytest.mark.slow

HANG_SECONDS = 5           # one case taking longer than this counts as a hang
CASES = collections.Counter()     # (test, outcome) -> cases
# CDPR_FUZZ_SCALE=N runs N times the examples, drawn afresh each run (a campaign, not the suite)
SCALE = int(os.environ.get("CDPR_FUZZ_SCALE", "1"))


def fuzz(examples):
    return settings(max_examples=examples * SCALE, deadline=None, derandomize=SCALE == 1, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                           HealthCheck.data_too_large])


class Hang(BaseException):
    """Raised in a case that took too long (not an Exception, so no reader can swallow it)."""


def _outcome(test, call, errors=SSPError):
    """Run ``call``: valid or refused (``errors``) with a message, counted; anything else fails the test."""
    def stop(signum, frame):
        raise Hang(f"{test}: a case took more than {HANG_SECONDS} s")
    previous = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, HANG_SECONDS)
    try:
        call()
        outcome = "valid"
    except errors as exc:
        assert str(exc).strip(), "an error without a message"
        outcome = "refused"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    CASES[test, outcome] += 1


@pytest.fixture(scope="module", autouse=True)
def report(request):
    yield
    tests = sorted({test for test, _ in CASES})
    lines = [f"  {t}: {CASES[t, 'valid'] + CASES[t, 'refused']} cases ({CASES[t, 'valid']} valid, "
             f"{CASES[t, 'refused']} refused)" for t in tests]
    with request.config.pluginmanager.getplugin("capturemanager").global_and_fixture_disabled():
        print(f"\nfuzzing: {sum(CASES.values())} cases, each valid or refused with our error:\n" + "\n".join(lines))


class _System(dict):
    def __repr__(self):       # what a failing case prints: not the documents' bytes
        return f"<the NCGPC system in {self['folder']}>"


@pytest.fixture(scope="module")
def system(ncgpc_ssp, tmp_path_factory):
    """The shipped NCGPC system unpacked, with its SSD and SSV as bytes (restored before each case)."""
    folder = unpack(ncgpc_ssp, tmp_path_factory.mktemp("fuzz") / "system")
    ssd, ssv = folder / "SystemStructure.ssd", folder / "resources" / "paperA_plant_nominal.ssv"
    return _System(folder=folder, ssd=ssd, ssv=ssv, ssd_bytes=ssd.read_bytes(), ssv_bytes=ssv.read_bytes())


# -- mutations ------------------------------------------------------------------------------------
TOKENS = [b"<", b">", b"/>", b'"', b"'", b"&", b"&amp;", b"&#0;", b"&#x110000;", b"<!--", b"-->", b"<![CDATA[",
          b"]]>", b"<?xml", b"ssd:", b"ssv:", b"ssc:", b"xmlns:ssd=", b'name="x"', b'kind="output"', b"NaN", b"INF",
          b"-INF", b"1e309", b"-1", b"0", b"", b"..", b"/etc/passwd", b"resources/", b"tau[1]", b"plant",
          b"controller", b"\x00", b"\xff", b"\xef\xbb\xbf", b"\n" * 3, b" " * 40, b"<!DOCTYPE x>", b"&e;"]
NAMES = ["plant", "controller", "trajectory", "x", "vx", "tau[1]", "T[1]", "saturated", "horizon", "m", "x0",
         "resources/paperA_NCGPC.fmu", "resources/paperA_CTC.fmu", "resources/paperA_plant_nominal.ssv",
         "SystemStructure.ssd",
         "resources", "../x", "/etc/passwd", "file:///etc/passwd", "", " ", "NaN", "INF", "-1", "0", "1e-300",
         "1e300", "true", "input", "output", "parameter", "inout", "m/s", "N.m", "kg", "unknown", "ordered"]
ATTRIBUTES = ["name", "kind", "source", "startElement", "startConnector", "endElement", "endConnector", "unit",
              "value", "prefix", "startTime", "stopTime", "baseStepSize", "version", "type"]

TOML_TOKENS = [b"=", b"[", b"]", b"[[", b"]]", b"{", b"}", b",", b'"', b"'" * 3, b"#", b"\n", b"inf", b"-inf",
               b"nan", b"-1", b"0", b"1e400", b"true", b"[]", b'""', b"x = 1\n", b"[robot]\n", b"[[parameters]]\n",
               b"\xff", b"\x00", b"1979-05-27", b"0x10", b"1_000", b"[1, [2]]", b"{a = 1}"]
text_edits = st.lists(st.tuples(st.sampled_from(["delete", "duplicate", "insert", "replace", "flip"]),
                                st.floats(0, 1), st.integers(0, 200), st.sampled_from(TOKENS)), min_size=1, max_size=4)
toml_edits = st.lists(st.tuples(st.sampled_from(["delete", "duplicate", "insert", "replace", "flip"]),
                                st.floats(0, 1), st.integers(0, 60), st.sampled_from(TOML_TOKENS)),
                      min_size=1, max_size=4)
tree_edits = st.lists(st.tuples(st.sampled_from(["remove", "duplicate", "set", "unset", "move", "rename"]),
                                st.integers(0, 10_000), st.integers(0, 10_000), st.sampled_from(ATTRIBUTES),
                                st.sampled_from(NAMES)), min_size=1, max_size=4)
byte_edits = st.lists(st.tuples(st.sampled_from(["truncate", "flip", "overwrite", "insert", "zero"]),
                                st.floats(0, 1), st.integers(1, 64), st.binary(min_size=1, max_size=16)),
                      min_size=1, max_size=3)


def _edit_text(data, edits):
    for kind, where, length, token in edits:
        i = int(where * len(data))
        if kind == "delete":
            data = data[:i] + data[i + length:]
        elif kind == "duplicate":
            data = data[:i + length] + data[i:]
        elif kind == "insert":
            data = data[:i] + token + data[i:]
        elif kind == "replace":
            data = data[:i] + token + data[i + len(token):]
        elif data:
            i = min(i, len(data) - 1)
            data = data[:i] + bytes([data[i] ^ (1 << length % 8)]) + data[i + 1:]
    return data


def _edit_tree(data, edits):
    root = etree.fromstring(data)
    for kind, which, other, attribute, value in edits:
        elements = [e for e in root.iter(etree.Element)]
        element, target = elements[which % len(elements)], elements[other % len(elements)]
        parent = element.getparent()
        if kind == "remove" and parent is not None:
            parent.remove(element)
        elif kind == "duplicate" and parent is not None:
            parent.append(etree.fromstring(etree.tostring(element)))
        elif kind == "set":
            element.set(attribute, value)
        elif kind == "unset":
            element.attrib.pop(attribute, None)
        elif kind == "move" and parent is not None and element not in target.iterancestors() and element is not target:
            target.append(element)
        elif kind == "rename":
            element.tag = etree.QName(target).text
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8")


def _edit_bytes(data, edits):
    for kind, where, length, chunk in edits:
        i = int(where * len(data))
        if kind == "truncate":
            data = data[:i]
        elif kind == "flip" and data:
            i = min(i, len(data) - 1)
            data = data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1:]
        elif kind == "overwrite":
            data = data[:i] + chunk + data[i + len(chunk):]
        elif kind == "insert":
            data = data[:i] + chunk + data[i:]
        else:
            data = data[:i] + bytes(length) + data[i + length:]
    return data


def _write_case(system, ssd=None, ssv=None):
    system["ssd"].write_bytes(system["ssd_bytes"] if ssd is None else ssd)
    system["ssv"].write_bytes(system["ssv_bytes"] if ssv is None else ssv)


# -- the readers ----------------------------------------------------------------------------------
@fuzz(300)
@given(edits=text_edits)
def test_ssd_with_mutated_text(system, edits):
    _write_case(system, ssd=_edit_text(system["ssd_bytes"], edits))
    _outcome("SSD text", lambda: check_ssp(system["folder"]))


@fuzz(600)
@given(edits=tree_edits)
def test_ssd_with_mutated_elements_and_attributes(system, edits):
    _write_case(system, ssd=_edit_tree(system["ssd_bytes"], edits))
    _outcome("SSD elements", lambda: check_ssp(system["folder"]))


@fuzz(200)
@given(edits=text_edits)
def test_ssv_with_mutated_text(system, edits):
    _write_case(system, ssv=_edit_text(system["ssv_bytes"], edits))
    _outcome("SSV text", lambda: (read_ssv(system["ssv"]), check_ssp(system["folder"])))


@fuzz(300)
@given(edits=tree_edits)
def test_ssv_with_mutated_elements_and_attributes(system, edits):
    _write_case(system, ssv=_edit_tree(system["ssv_bytes"], edits))
    _outcome("SSV elements", lambda: (read_ssv(system["ssv"]), check_ssp(system["folder"])))


@fuzz(200)
@given(edits=byte_edits)
def test_ssp_archive_with_mutated_bytes(ncgpc_ssp, tmp_path_factory, edits):
    archive = tmp_path_factory.getbasetemp() / "fuzzed.ssp"
    archive.write_bytes(_edit_bytes(ncgpc_ssp.read_bytes(), edits))

    def read():
        with unpacked(archive) as folder:
            read_ssd(folder)
        check_ssp(archive)
    _outcome("SSP archive bytes", read)


@fuzz(100)
@given(edits=byte_edits)
def test_fmu_with_mutated_bytes(system, built, tmp_path_factory, monkeypatch, edits):
    # FMUs that survive a mutation are unpacked into a folder of this test's own, not the process's
    root = tmp_path_factory.getbasetemp() / "fuzzed-fmus"
    shutil.rmtree(root, ignore_errors=True)
    root.mkdir()
    monkeypatch.setattr(loading, "_extraction_root", lambda: root)
    monkeypatch.setattr(loading, "_EXTRACTED", {})
    _write_case(system)
    fmu = system["folder"] / "resources" / "paperA_NCGPC.fmu"
    try:
        fmu.write_bytes(_edit_bytes(built["fmus"]["paperA_NCGPC"].read_bytes(), edits))
        _outcome("FMU bytes", lambda: check_ssp(system["folder"]))
    finally:
        shutil.copy(built["fmus"]["paperA_NCGPC"], fmu)


entry_names = st.one_of(
    st.sampled_from(["a", "a/b", "a/", "../a", "a/../../b", "/abs", "\\a", "a\\..\\b", "C:/a", "C:a", ".", "./a",
                     "a//b", "", "/", "..", "a/..", "résumé", "a" * 300, "x/" * 60 + "y", "con", "a\x00b"]),
    st.text(st.characters(blacklist_categories=["Cs"]), max_size=20))
entries = st.lists(st.tuples(entry_names, st.binary(max_size=64), st.sampled_from([0, stat.S_IFLNK, stat.S_IFDIR]),
                             st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED])), max_size=6)


@pytest.mark.filterwarnings("ignore:Duplicate name")
@fuzz(400)
@given(content=entries)
def test_archive_of_arbitrary_entries_is_unpacked_inside_its_folder_or_refused(tmp_path_factory, content):
    sandbox = tmp_path_factory.getbasetemp() / "sandbox"
    shutil.rmtree(sandbox, ignore_errors=True)
    (sandbox / "folder").mkdir(parents=True)
    archive = sandbox / "made.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        for name, data, kind, method in content:
            info = zipfile.ZipInfo(name or "x")
            info.external_attr = (kind | 0o644) << 16
            info.compress_type = method
            zf.writestr(info, data)
    _outcome("zip entries", lambda: extract(archive, sandbox / "folder"))
    # whatever happened, nothing was written beside the folder, and nothing in it is a link
    assert [p for p in files_below(sandbox) if p not in ("made.zip", "folder") and not p.startswith("folder/")] == []
    assert not any(p.is_symlink() for p in Path(sandbox / "folder").rglob("*"))


SWEEP = b"""[sweep]
name = "fuzzed"
systems = ["paperA_ncgpc_circle"]
stop_time = 0.5
samples = 20
seed = 3

[[parameters]]
name = "horizon"
set = ["controller.horizon"]
range = [0.005, 0.05]

[[parameters]]
name = "mass"
relative = ["plant.m"]
range = [0.0, 0.2]
"""


def _utf8(data):
    # TOML files are UTF-8; files that are not are the explicit tests below (they fail today)
    return data.decode(errors="replace").encode()


@fuzz(150)
@given(edits=toml_edits, name=st.sampled_from(sorted(bundled_robots())))
def test_robot_file_with_mutated_text(tmp_path_factory, edits, name):
    path = tmp_path_factory.getbasetemp() / "fuzzed_robot.toml"
    path.write_bytes(_utf8(_edit_text(robot_path(name).read_bytes(), edits)))
    _outcome("robot TOML", lambda: load_robot(path), RobotError)


@fuzz(150)
@given(edits=toml_edits)
def test_sweep_file_with_mutated_text(tmp_path_factory, edits):
    path = tmp_path_factory.getbasetemp() / "fuzzed_sweep.toml"
    path.write_bytes(_utf8(_edit_text(SWEEP, edits)))
    _outcome("sweep TOML", lambda: load_sweep(path), SweepError)


def test_robot_file_not_in_utf8_is_refused(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_bytes(b"\xff" + robot_path("paperA").read_bytes())
    with pytest.raises(RobotError, match=f"{path}: not valid TOML"):
        load_robot(path)


def test_sweep_file_not_in_utf8_is_refused(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_bytes(b"\xff" + SWEEP)
    with pytest.raises(SweepError, match=f"{path}: not valid TOML"):
        load_sweep(path)
