"""Reading an .ssp or .fmu writes nothing outside its own temporary folder, removes that folder, and
refuses hostile or broken archives with the entry's name."""
import hashlib
import os
import re
import stat
import subprocess
import sys
import zipfile

import pytest

from helpers.commands import cli
from helpers.hostile import files_below, forge_sizes, pack, zip_with
from orchestrator import SSPError, loading, ssp
from orchestrator.binding import check_ssp
from orchestrator.ssp import MAX_ENTRIES, MAX_UNPACKED_BYTES, extract, unpacked

SSD = b'<?xml version="1.0" encoding="UTF-8"?><ssd:SystemStructureDescription/>'
LEAVING = ["../outside.txt", "sub/../../outside.txt", "..\\outside.txt", "C:/outside.txt", "C:outside.txt",
           "ABSOLUTE"]


def _link(name, target):
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info, target


def _leaving_name(name, tmp_path):
    return str(tmp_path / "outside.txt") if name == "ABSOLUTE" else name


def _with_fmu_entries(fmu, archive, extra):
    """A copy of the FMU ``fmu`` with the ``(name or ZipInfo, data)`` entries ``extra`` appended."""
    with zipfile.ZipFile(fmu) as zf:
        entries = [(e, zf.read(e)) for e in zf.infolist()]
    return zip_with(archive, entries + extra)


@pytest.mark.parametrize("name", LEAVING)
def test_ssp_entry_leaving_its_folder_is_refused_by_name_and_nothing_is_written(tmp_path, private_tmp, name):
    name = _leaving_name(name, tmp_path)
    archive = zip_with(tmp_path / "evil.ssp", [("SystemStructure.ssd", SSD), (name, b"x")])
    before = files_below(tmp_path)
    with pytest.raises(SSPError, match=re.escape(f"{archive}: entry {name!r} would leave the archive folder")):
        check_ssp(archive)
    assert files_below(tmp_path) == before and not any("outside" in p for p in before)
    assert files_below(private_tmp) == []          # the temporary folder is gone


@pytest.mark.parametrize("name", LEAVING[:3])
def test_fmu_entry_leaving_its_folder_is_refused_by_name(built, ssp_folder, tmp_path, name):
    fmu = ssp_folder / "resources" / "paperA_NCGPC.fmu"
    _with_fmu_entries(built["fmus"]["paperA_NCGPC"], fmu, [(name, b"x")])
    with pytest.raises(SSPError, match=re.escape(f"{fmu}: entry {name!r} would leave the archive folder")):
        check_ssp(ssp_folder)
    assert not list(tmp_path.rglob("outside.txt")) and not (loading._extraction_root() / "outside.txt").exists()
    assert not (loading._extraction_root() / hashlib.sha256(fmu.read_bytes()).hexdigest()[:16]).exists()


@pytest.mark.parametrize("where", ["ssp", "fmu"])
def test_link_entries_are_refused(built, ssp_folder, tmp_path, private_tmp, where):
    if where == "ssp":
        archive = zip_with(tmp_path / "links.ssp",
                           [("SystemStructure.ssd", SSD), _link("resources/x.fmu", "/etc/passwd")])
        target = archive
    else:
        archive = ssp_folder
        target = _with_fmu_entries(built["fmus"]["paperA_NCGPC"], ssp_folder / "resources" / "paperA_NCGPC.fmu",
                                   [_link("resources/data", "/etc")])
    with pytest.raises(SSPError, match=rf"{re.escape(str(target))}: entry 'resources/(x.fmu|data)' is a link, refused"):
        check_ssp(archive)
    assert files_below(private_tmp) == []


def test_archive_declaring_more_than_the_limit_is_refused_before_unpacking(tmp_path, private_tmp):
    archive = forge_sizes(zip_with(tmp_path / "bomb.ssp", [("SystemStructure.ssd", SSD)]), MAX_UNPACKED_BYTES + 1)
    with pytest.raises(SSPError, match=f"declares {MAX_UNPACKED_BYTES + 1} bytes unpacked, more than the limit "
                                       f"of {MAX_UNPACKED_BYTES} bytes"):
        check_ssp(archive)
    assert files_below(private_tmp) == []


def test_many_small_entries_adding_up_past_the_limit_are_refused(tmp_path):
    # 1024 entries declaring 1 MiB + 1 byte each, 1 KiB each on disk: the sum counts, not each entry
    archive = zip_with(tmp_path / "bomb.ssp", [(f"f{i}", b"") for i in range(1024)])
    forge_sizes(archive, (1 << 20) + 1)
    with pytest.raises(SSPError, match="more than the limit of 1073741824 bytes"):
        extract(archive, tmp_path / "out")


def test_entry_larger_than_it_declares_is_refused_and_never_written_past_its_declared_size(tmp_path):
    # 64 MiB of zeros (64 KiB deflated) declaring 1000 bytes: zipfile stops at the declared size and
    # the CRC of the whole entry then fails; the budget would stop it too
    archive = forge_sizes(zip_with(tmp_path / "bomb.ssp", [("big", bytes(64 << 20))]), 1000)
    assert archive.stat().st_size < 200_000
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(SSPError, match=r"bomb.ssp: entry 'big' cannot be unpacked \(Bad CRC-32"):
        extract(archive, out)
    assert (out / "big").stat().st_size <= 1000


def test_more_entries_than_the_limit_are_refused(tmp_path):
    archive = zip_with(tmp_path / "many.ssp", [(f"e{i}", b"") for i in range(MAX_ENTRIES + 1)], zipfile.ZIP_STORED)
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(SSPError, match=f"{MAX_ENTRIES + 1} entries, more than the limit of {MAX_ENTRIES}"):
        extract(archive, out)
    assert files_below(out) == []                  # refused before anything was written


def test_bytes_written_are_counted_against_the_limit(tmp_path, monkeypatch):
    # with the limit below what an honest archive declares, the declared check refuses it first;
    # lowered further only for the copy loop, the count of written bytes refuses it
    archive = zip_with(tmp_path / "a.ssp", [("a", bytes(5000)), ("b", bytes(5000))])
    monkeypatch.setattr(ssp, "_check_entries", lambda archive, entries: None)
    monkeypatch.setattr(ssp, "MAX_UNPACKED_BYTES", 8000)
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(SSPError, match=r"unpacks to more than 8000 bytes \(at entry 'b'\)"):
        extract(archive, out)
    assert (out / "a").stat().st_size == 5000 and (out / "b").stat().st_size <= 3000


@pytest.mark.parametrize("damage", ["truncated", "empty", "not a zip", "flipped byte"])
def test_damaged_ssp_is_refused_clearly(ncgpc_ssp, tmp_path, private_tmp, damage):
    data = ncgpc_ssp.read_bytes()
    archive = tmp_path / "damaged.ssp"
    if damage == "truncated":
        archive.write_bytes(data[:len(data) // 2])
    elif damage == "empty":
        archive.write_bytes(b"")
    elif damage == "not a zip":
        archive.write_bytes(b"<ssd:SystemStructureDescription/>" * 100)
    else:   # a byte in the middle of the first entry's compressed data (the SSD)
        with zipfile.ZipFile(ncgpc_ssp) as zf:
            first = zf.infolist()[0]
        offset = first.header_offset + 30 + len(first.filename) + first.compress_size // 2
        archive.write_bytes(data[:offset] + bytes([data[offset] ^ 0xFF]) + data[offset + 1:])
    expected = ("entry 'SystemStructure.ssd' cannot be unpacked" if damage == "flipped byte"
                else "not a zip archive, or a damaged one")
    with pytest.raises(SSPError, match=rf"^{re.escape(str(archive))}: {expected}"):
        check_ssp(archive)
    assert files_below(private_tmp) == []


def test_truncated_fmu_inside_an_ssp_is_named(built, ssp_folder):
    fmu = ssp_folder / "resources" / "paperA_NCGPC.fmu"
    fmu.write_bytes(built["fmus"]["paperA_NCGPC"].read_bytes()[:100_000])
    with pytest.raises(SSPError, match=rf"^{re.escape(str(fmu))}: not a zip archive, or a damaged one"):
        check_ssp(ssp_folder)


def test_messages_name_files_inside_an_archive_by_the_archive_path(ssp_folder, tmp_path):
    (ssp_folder / "resources" / "paperA_NCGPC.fmu").write_bytes(b"not a zip")
    archive = pack(ssp_folder, tmp_path / "repacked.ssp")
    with pytest.raises(SSPError, match=rf"^{re.escape(str(archive))}/resources/paperA_NCGPC.fmu: not a zip archive"):
        check_ssp(archive)


@pytest.mark.parametrize("flag, method, reason", [(0x1, zipfile.ZIP_STORED, "is encrypted"),
                                                  (0, zipfile.ZIP_BZIP2, "uses compression method 12")])
def test_encrypted_or_unusually_compressed_entries_are_refused(tmp_path, flag, method, reason):
    archive = zip_with(tmp_path / "odd.ssp", [("SystemStructure.ssd", SSD)], method)
    if flag:
        data = bytearray(archive.read_bytes())
        for signature, offset in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8)):
            data[data.find(signature) + offset] |= flag
        archive.write_bytes(bytes(data))
    with pytest.raises(SSPError, match=f"entry 'SystemStructure.ssd' {reason}"):
        extract(archive, tmp_path)


def test_unpacked_folder_is_removed_after_use_and_after_an_error(ncgpc_ssp, private_tmp):
    with unpacked(ncgpc_ssp) as folder:
        assert folder.parent == private_tmp and (folder / "SystemStructure.ssd").is_file()
    with pytest.raises(RuntimeError), unpacked(ncgpc_ssp) as folder:
        raise RuntimeError("the reader failed")
    assert files_below(private_tmp) == []
    assert check_ssp(ncgpc_ssp) == [] and files_below(private_tmp) == []


def _isolated_env(tmp_path):
    temp = tmp_path / "process-tmp"
    temp.mkdir()
    return temp, {**os.environ, "TMPDIR": str(temp)}


def test_command_line_leaves_no_temporary_files(ncgpc_ssp, tmp_path):
    temp, env = _isolated_env(tmp_path)
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(ncgpc_ssp), "--stop-time", "0.01",
                          "--no-plots", "--out", str(tmp_path / "out")], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert files_below(temp) == []                 # neither the SSP's folder nor the unpacked FMUs


def test_validate_refuses_a_hostile_fmu_by_entry_and_leaves_nothing(built, tmp_path):
    evil = _with_fmu_entries(built["fmus"]["paperA_NCGPC"], tmp_path / "evil.fmu", [("../../outside.txt", b"x")])
    temp, env = _isolated_env(tmp_path)
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "validate", str(built["fmus"]["paperA_CTC"]),
                          str(evil)], env=env, capture_output=True, text=True)
    assert run.returncode == 1
    assert f"valid    {built['fmus']['paperA_CTC']}" in run.stdout
    assert f"INVALID  {evil}" in run.stdout and "entry '../../outside.txt' would leave the archive folder" in run.stdout
    assert files_below(temp) == [] and not list(tmp_path.rglob("outside.txt"))


def test_command_line_names_a_hostile_archive(tmp_path):
    archive = zip_with(tmp_path / "evil.ssp", [("../outside.txt", b"x")])
    run = cli("run", archive, "--out", tmp_path / "out")
    assert run.returncode == 1 and "Traceback" not in run.stderr
    assert f"error: {archive}: entry '../outside.txt' would leave the archive folder, refused" in run.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "outside.txt").exists()


def test_export_refuses_an_ssp_whose_fmu_is_hostile(built, ssp_folder, tmp_path):
    fmu = _with_fmu_entries(built["fmus"]["paperA_NCGPC"], ssp_folder / "resources" / "paperA_NCGPC.fmu",
                            [("../../x", b"x")])
    run = cli("export", ssp_folder, "--out", tmp_path / "loop.fmu")
    assert run.returncode == 1 and "Traceback" not in run.stderr
    assert f"error: {fmu}: entry '../../x' would leave the archive folder, refused" in run.stderr
    assert not (tmp_path / "loop.fmu").exists()


def test_errors_raised_inside_an_unpacked_archive_keep_their_type_and_name_the_archive(ncgpc_ssp):
    class CallersError(SSPError):
        pass
    with (pytest.raises(CallersError, match=rf"^{re.escape(str(ncgpc_ssp))}/resources/x\.ssv: bad$"),
          unpacked(ncgpc_ssp) as folder):
        raise CallersError(f"{folder}/resources/x.ssv: bad")
