"""What the hostile-input tests share: editable copies of a built SSP, hand-made zip archives, a
private temporary directory, and a loopback server that counts who tried to reach it."""
import socket
import struct
import tempfile
import threading
import zipfile
from pathlib import Path

import pytest

from orchestrator import loading


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """A temporary directory of this test's own (``tempfile`` puts new folders there), so that what
    the readers leave behind is seen, not mixed with other processes' files."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    loading._extraction_root()      # the process's folder of unpacked FMUs lives on elsewhere
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


@pytest.fixture
def ssp_folder(ncgpc_ssp, tmp_path):
    """The built NCGPC system unpacked into a folder a test may edit."""
    return unpack(ncgpc_ssp, tmp_path / "system")


@pytest.fixture
def no_fmu_stepped(monkeypatch):
    """Fail the test if an FMU is instantiated, let alone stepped."""
    def refuse(*args, **kwargs):
        raise AssertionError("an FMU was instantiated although the input was refused")
    monkeypatch.setattr(loading, "FMU2Slave", refuse)


def unpack(archive, folder):
    """Unpack a built (trusted) archive into ``folder`` for a test to edit; returns ``folder``."""
    with zipfile.ZipFile(archive) as zf:
        zf.extractall(folder)
    return Path(folder)


def pack(folder, archive):
    """Zip the files below ``folder`` into ``archive``; returns ``archive``."""
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(Path(folder).rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(folder).as_posix())
    return Path(archive)


def edit(path, old, new):
    """Replace the first ``old`` in the text file ``path`` by ``new`` (``old`` must be there)."""
    text = Path(path).read_text()
    assert old in text, old
    Path(path).write_text(text.replace(old, new, 1))
    return Path(path)


def zip_with(archive, entries, method=zipfile.ZIP_DEFLATED):
    """Write ``archive`` from ``entries``: ``(name, data)`` or ``(zipfile.ZipInfo, data)``."""
    with zipfile.ZipFile(archive, "w", method) as zf:
        for name, data in entries:
            zf.writestr(name, data)
    return Path(archive)


def forge_sizes(archive, size):
    """Overwrite every entry's declared uncompressed size (local and central headers) with ``size``."""
    data = bytearray(Path(archive).read_bytes())
    for signature, offset in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        start = data.find(signature)
        while start >= 0:
            data[start + offset:start + offset + 4] = struct.pack("<I", size)
            start = data.find(signature, start + 4)
    Path(archive).write_bytes(bytes(data))
    return Path(archive)


def files_below(folder):
    """Every path below ``folder``, relative, as a sorted list of strings."""
    return sorted(str(p.relative_to(folder)) for p in Path(folder).rglob("*"))


class LoopbackServer:
    """A TCP server on 127.0.0.1 that accepts and counts connections (the XML readers must make none)."""

    def __init__(self):
        self.connections = 0
        self._socket = socket.create_server(("127.0.0.1", 0))
        self._socket.settimeout(0.1)
        self.port = self._socket.getsockname()[1]
        self._running = True
        self._thread = threading.Thread(target=self._serve, daemon=True)

    def _serve(self):
        while self._running:
            try:
                connection, _ = self._socket.accept()
            except OSError:
                continue
            self.connections += 1
            connection.close()

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._running = False
        self._thread.join()
        self._socket.close()
